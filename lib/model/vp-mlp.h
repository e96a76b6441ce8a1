/* voicepuppet — a small regression network: the puppet's voice network,
 * which predicts the face coefficients from spliced voice frames and guides
 * the state trajectory (vp-train.h, vp_synth_guided; docs/design-notes.md),
 * and vp-eval's reference row "voice network".
 *
 * One hidden layer of rectified linear units, y = W2 relu(W1 x + b1) + b2,
 * trained by minibatch Adam on the squared error with dropout on the hidden
 * units and L2 weight decay, deterministic for a seed. Input rows come from
 * a callback, so callers need not hold a large spliced matrix. BLAS does the
 * products; nothing is kept between calls. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef struct {
  guint   n_in, n_hidden, n_out;
  double *w1;   /* n_hidden × n_in, row-major */
  double *b1;   /* n_hidden */
  double *w2;   /* n_out × n_hidden, row-major */
  double *b2;   /* n_out */
} VpMlp;

typedef struct {
  guint   hidden;         /* hidden units (default 128) */
  guint   epochs;         /* passes over the rows (default 30) */
  guint   batch;          /* rows per Adam step (default 128) */
  double  learning_rate;  /* Adam step (default 1e-3) */
  double  weight_decay;   /* L2 on the weights, not the biases (default 1e-4) */
  double  dropout;        /* probability of dropping a hidden unit in training (default 0.3) */
  guint32 seed;
  /* called after each epoch (1-based); returning FALSE cancels the training
   * (VP_ERROR_FAILED "cancelled"). May be NULL. */
  gboolean (*progress) (guint epoch, gpointer user_data);
  gpointer progress_data;
} VpMlpConfig;

void vp_mlp_config_init (VpMlpConfig *config);

/* Fills x (n_in) with input row `row` (0 ≤ row < n_rows). */
typedef void (*VpMlpRowFunc) (guint64 row, gpointer user_data, double *x);

/* Trains on n_rows rows with targets (n_rows × n_out, row-major). NULL with
 * VP_ERROR_INVALID_ARG for an empty problem or a bad configuration, with
 * VP_ERROR_NUMERIC if the weights stop being finite, VP_ERROR_FAILED when
 * the progress callback cancels. */
VpMlp *vp_mlp_train (const VpMlpConfig *config, guint n_in, guint n_out, guint64 n_rows,
                     VpMlpRowFunc rows, gpointer user_data, const double *targets,
                     GError **error);

/* y (n × n_out) for x (n × n_in); hidden: scratch of n × n_hidden doubles. */
void vp_mlp_forward (const VpMlp *mlp, const double *x, guint n, double *y, double *hidden);

void vp_mlp_free (VpMlp *mlp);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpMlp, vp_mlp_free)

/* The same network in single precision, for synthesis (sgemm: half the
 * time of the double forward pass; outputs agree to float rounding). */
typedef struct {
  guint  n_in, n_hidden, n_out;
  float *w1, *b1, *w2, *b2;
} VpMlpF32;

VpMlpF32 *vp_mlp_f32_new (guint n_in, guint n_hidden, guint n_out, const double *w1,
                          const double *b1, const double *w2, const double *b2);
void vp_mlp_f32_forward (const VpMlpF32 *mlp, const float *x, guint n, float *y, float *hidden);
void vp_mlp_f32_free (VpMlpF32 *mlp);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpMlpF32, vp_mlp_f32_free)

G_END_DECLS
