/* voicepuppet — how much of a target a ridge regression predicts on data it
 * was not fitted to: the trainer's test of which face components the voice
 * drives (docs/training.md, "Shapes"). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* Held-out R² of each of dy targets under a ridge regression from features,
 * by two-fold cross-validation.
 *
 * x (n × dx) and y (n × dy) are row-major; the rows form sequences of
 * lengths seq_len[0..n_seq−1] (summing to n). Row t's regressors are the
 * features of rows t + offsets[k] of its own sequence (clamped at its
 * ends), k = 0..n_off−1, and a constant. The folds are alternating blocks
 * of `block` rows, so each sequence is in both: what is constant within a
 * sequence (a clip's placement offset) is predicted from what else is
 * (its recording level) — remove each sequence's means first where that is
 * not wanted, as the trainer's voice test does. Each fold's
 * weights minimise |Y − Z W|² + ridge · rows · |W|² (the constant not
 * penalised), so ridge is a penalty per row for features of unit variance.
 * r2[j] = 1 − SSE/SST over both held-out folds, SST about each fold's own
 * mean: 1 for a target the features determine; for one they do not
 * predict, below 0 by about the regressors' number over a fold's rows.
 * FALSE (r2 untouched) if the lengths do not sum to n, either fold has
 * fewer rows than min_ratio (at least 1) times the regressors (n_off · dx
 * + 1), or a solve fails. */
gboolean vp_ridge_cv_r2 (const double *x, guint n, guint dx, const guint *seq_len, guint n_seq,
                         const gint *offsets, guint n_off, const double *y, guint dy,
                         double ridge, guint block, double min_ratio, double *r2);

G_END_DECLS
