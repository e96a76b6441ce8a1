/* voicepuppet — multivariate Gaussian with full covariance, log-space density. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef struct {
  guint   dim;
  double *mean;     /* dim */
  double *cov;      /* dim × dim, row-major, symmetric */
  double *chol;     /* dim × dim lower Cholesky factor of cov (filled by prepare) */
  double  log_norm; /* −½ (dim ln 2π + ln |cov|) */
  gboolean diagonal;/* TRUE when every off-diagonal covariance entry is exactly 0 */
} VpGaussian;

/* Allocates mean/cov/chol (zeroed) for a Gaussian of the given dimension. */
void vp_gaussian_init (VpGaussian *g, guint dim);
void vp_gaussian_clear (VpGaussian *g);
void vp_gaussian_copy (VpGaussian *dst, const VpGaussian *src);

/* Factorises cov, computes log_norm and the diagonal flag. FALSE (with
 * VP_ERROR_NUMERIC) when cov is not symmetric positive definite or not finite. */
gboolean vp_gaussian_prepare (VpGaussian *g, GError **error);

/* ln N(x; mean, cov). scratch: dim doubles. Needs vp_gaussian_prepare(). */
double vp_gaussian_logpdf (const VpGaussian *g, const double *x, double *scratch);

/* Log-densities of n_frames row vectors x (n_frames × dim) under each of the
 * n_gauss Gaussians: out is n_frames × n_gauss, row-major (frame-major), the
 * layout vp_viterbi()/vp_forward_backward() take. Batched with BLAS. */
void vp_gaussian_logpdf_frames (const VpGaussian *gs, guint n_gauss,
                                const double *x, guint n_frames, double *out);

G_END_DECLS
