/* voicepuppet — multivariate Gaussian with full covariance. */
#include "vp-gaussian.h"

#include <math.h>
#include <string.h>
#include <cblas.h>

#include "core/vp-error.h"
#include "core/vp-linalg.h"

void
vp_gaussian_init (VpGaussian *g, guint dim)
{
  g->dim = dim;
  g->mean = g_new0 (double, dim);
  g->cov = g_new0 (double, (gsize) dim * dim);
  g->chol = g_new0 (double, (gsize) dim * dim);
  g->log_norm = 0.0;
  g->diagonal = FALSE;
}

void
vp_gaussian_clear (VpGaussian *g)
{
  g_clear_pointer (&g->mean, g_free);
  g_clear_pointer (&g->cov, g_free);
  g_clear_pointer (&g->chol, g_free);
  g->dim = 0;
}

void
vp_gaussian_copy (VpGaussian *dst, const VpGaussian *src)
{
  gsize d2 = (gsize) src->dim * src->dim;

  vp_gaussian_init (dst, src->dim);
  memcpy (dst->mean, src->mean, sizeof (double) * src->dim);
  memcpy (dst->cov, src->cov, sizeof (double) * d2);
  memcpy (dst->chol, src->chol, sizeof (double) * d2);
  dst->log_norm = src->log_norm;
  dst->diagonal = src->diagonal;
}

gboolean
vp_gaussian_prepare (VpGaussian *g, GError **error)
{
  guint d = g->dim;

  if (!vp_all_finite (g->mean, d) || !vp_all_finite (g->cov, (gsize) d * d)) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC, "mean or covariance is not finite");
    return FALSE;
  }
  if (vp_asymmetry (g->cov, d) > 1e-9) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC, "covariance is not symmetric");
    return FALSE;
  }
  memcpy (g->chol, g->cov, sizeof (double) * d * d);
  if (!vp_cholesky (g->chol, d)) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC, "covariance is not positive definite");
    return FALSE;
  }
  g->log_norm = -0.5 * (d * log (2.0 * G_PI) + vp_cholesky_logdet (g->chol, d));
  g->diagonal = TRUE;
  for (guint i = 0; i < d && g->diagonal; i++)
    for (guint j = 0; j < d; j++)
      if (i != j && g->cov[i * d + j] != 0.0) {
        g->diagonal = FALSE;
        break;
      }
  return TRUE;
}

double
vp_gaussian_logpdf (const VpGaussian *g, const double *x, double *scratch)
{
  guint d = g->dim;
  double q = 0.0;

  for (guint i = 0; i < d; i++)
    scratch[i] = x[i] - g->mean[i];
  vp_cholesky_solve_lower (g->chol, d, scratch);
  for (guint i = 0; i < d; i++)
    q += scratch[i] * scratch[i];
  return g->log_norm - 0.5 * q;
}

void
vp_gaussian_logpdf_frames (const VpGaussian *gs, guint n_gauss,
                           const double *x, guint n_frames, double *out)
{
  guint d;
  double *diff;

  if (n_gauss == 0 || n_frames == 0)
    return;
  d = gs[0].dim;
  diff = g_new (double, (gsize) n_frames * d);
  for (guint j = 0; j < n_gauss; j++) {
    const VpGaussian *g = &gs[j];

    for (guint t = 0; t < n_frames; t++)
      for (guint i = 0; i < d; i++)
        diff[(gsize) t * d + i] = x[(gsize) t * d + i] - g->mean[i];
    /* Rows of diff are (x−μ)ᵀ; solve Z Lᵀ = diff, i.e. each row z = L⁻¹ (x−μ). */
    cblas_dtrsm (CblasRowMajor, CblasRight, CblasLower, CblasTrans, CblasNonUnit,
        (int) n_frames, (int) d, 1.0, g->chol, (int) d, diff, (int) d);
    for (guint t = 0; t < n_frames; t++) {
      const double *z = diff + (gsize) t * d;
      double q = 0.0;

      for (guint i = 0; i < d; i++)
        q += z[i] * z[i];
      out[(gsize) t * n_gauss + j] = g->log_norm - 0.5 * q;
    }
  }
  g_free (diff);
}
