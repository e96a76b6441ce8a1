/* voicepuppet — remapping (Brand 1999 §4.3; ALGORITHMS §2.4): per-state
 * output densities of a second, synchronised feature stream (the voice)
 * estimated from the occupancy γ of an HMM trained on the first (the face). */
#pragma once

#include <glib.h>

#include "model/vp-gaussian.h"

G_BEGIN_DECLS

typedef struct {
  double z;          /* exponent of the MAP covariance, as in training (1 entropic, 0 ML) */
  double shrinkage;  /* κ: pseudo-frames of unit (z-scored) variance, default 1 */
  double loading;    /* ε: diagonal loading added afterwards, default 1e-3 */
} VpRemapConfig;

void vp_remap_config_init (VpRemapConfig *config);

/* Gaussians over features a (n × V, already z-scored) for K states with
 * occupancy gamma (n × K): N_j = Σ_t γ_tj, μ_j = Σ_t γ_tj a_t / N_j,
 * K_j = (S_j + κI) / (N_j + z + κ) + εI (S_j the γ-weighted scatter about
 * μ_j), conditioned as in ALGORITHMS §1.5 and prepared. A state with no
 * occupancy gets mean 0 and covariance (1 + ε)I (the z-scored prior).
 * out: K Gaussians initialised with dimension V. FALSE with VP_ERROR_NUMERIC
 * if a covariance is not positive definite (e.g. non-finite features). */
gboolean vp_remap_gaussians (const double *gamma, guint n, guint K, const double *a, guint V,
                             const VpRemapConfig *config, VpGaussian *out, GError **error);

/* z-score statistics of n × V features: mean and standard deviation
 * (population); a constant dimension gets std 1 (it is only centred). */
void vp_zscore_fit (const double *a, guint n, guint V, double *mean, double *std);

/* Linear discriminant analysis of features x (n × D) for K classes with soft
 * memberships gamma (n × K, e.g. the facial occupancy): the out_dim
 * directions v maximising vᵀ S_b v / vᵀ S_w v (S_b between-class, S_w
 * within-class scatter, S_w loaded with reg·tr(S_w)/D), from the generalised
 * symmetric eigenproblem (LAPACK dsygv), most discriminant first, scaled so
 * that vᵀ S_w v = 1. proj: out_dim × D, row-major. out_dim ≤ D. FALSE with
 * VP_ERROR_NUMERIC if S_w is not positive definite. Used to reduce a spliced
 * context window of voice frames to voice_dims (docs/training.md). */
gboolean vp_remap_fit_lda (const double *gamma, guint n, guint K, const double *x, guint D,
                           guint out_dim, double reg, double *proj, GError **error);

/* The same, with the rows of x supplied in chunks by a callback (rows
 * first … first + n − 1 into x, n × D), so x need never be held whole: the
 * trainer's spliced context matrix is frames × m·V doubles (≈ 180 MB for an
 * hour of video at 5 × 42). Memory: O(K·D + D²). */
typedef void (*VpRemapRowsFunc) (guint first, guint n, gpointer user_data, double *x);

gboolean vp_remap_fit_lda_rows (const double *gamma, guint n, guint K, VpRemapRowsFunc rows,
                                gpointer user_data, guint D, guint out_dim, double reg,
                                double *proj, GError **error);

G_END_DECLS
