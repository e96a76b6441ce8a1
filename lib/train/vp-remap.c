/* voicepuppet — remapping of the voice onto the facial states (ALGORITHMS §2.4). */
#include "vp-remap.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>

#include "core/vp-error.h"
#include "vp-entropic.h"

void
vp_remap_config_init (VpRemapConfig *cfg)
{
  *cfg = (VpRemapConfig) { .z = 1.0, .shrinkage = 1.0, .loading = 1e-3 };
}

void
vp_zscore_fit (const double *a, guint n, guint V, double *mean, double *std)
{
  memset (mean, 0, sizeof (double) * V);
  memset (std, 0, sizeof (double) * V);
  if (n == 0) {
    for (guint i = 0; i < V; i++)
      std[i] = 1.0;
    return;
  }
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < V; i++)
      mean[i] += a[(gsize) t * V + i];
  for (guint i = 0; i < V; i++)
    mean[i] /= n;
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < V; i++) {
      double e = a[(gsize) t * V + i] - mean[i];

      std[i] += e * e;
    }
  for (guint i = 0; i < V; i++) {
    std[i] = sqrt (std[i] / n);
    if (!(std[i] > 1e-12 * MAX (1.0, fabs (mean[i]))) || !isfinite (std[i]))
      std[i] = 1.0;
  }
}

gboolean
vp_remap_gaussians (const double *gamma, guint n, guint K, const double *a, guint V,
                    const VpRemapConfig *cfg, VpGaussian *out, GError **error)
{
  g_autofree double *sums = g_new0 (double, (gsize) K * V);
  g_autofree double *occ = g_new0 (double, K);
  g_autofree double *w = g_new (double, MAX ((gsize) n * V, 1));
  g_autofree double *scatter = g_new (double, (gsize) V * V);

  for (guint t = 0; t < n; t++)
    for (guint j = 0; j < K; j++)
      occ[j] += gamma[(gsize) t * K + j];
  if (n > 0)
    cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) K, (int) V, (int) n, 1.0,
        gamma, (int) K, a, (int) V, 0.0, sums, (int) V);

  for (guint j = 0; j < K; j++) {
    VpGaussian *g = &out[j];
    double N = occ[j];
    guint rows = 0;
    g_autoptr (GError) local = NULL;

    g_return_val_if_fail (g->dim == V, FALSE);
    memset (scatter, 0, sizeof (double) * V * V);
    for (guint i = 0; i < V; i++)
      g->mean[i] = N > 0.0 ? sums[(gsize) j * V + i] / N : 0.0;
    for (guint t = 0; t < n && N > 0.0; t++) {
      double gt = gamma[(gsize) t * K + j], sg;
      double *wr;

      if (!(gt > 0.0))
        continue;
      sg = sqrt (gt);
      wr = w + (gsize) rows++ * V;
      for (guint i = 0; i < V; i++)
        wr[i] = sg * (a[(gsize) t * V + i] - g->mean[i]);
    }
    if (rows > 0)
      cblas_dsyrk (CblasRowMajor, CblasLower, CblasTrans, (int) V, (int) rows, 1.0, w, (int) V,
          0.0, scatter, (int) V);
    for (guint i = 0; i < V; i++)
      for (guint k = 0; k < i; k++)
        scatter[k * V + i] = scatter[i * V + k];
    for (guint i = 0; i < V; i++)
      scatter[i * V + i] += cfg->shrinkage;
    if (!vp_entropic_gaussian_cov (scatter, N + cfg->shrinkage, cfg->z, V, 0.0, NULL, g->cov)) {
      /* N + κ + z ≤ 0 only for absurd settings: fall back to the prior */
      memset (g->cov, 0, sizeof (double) * V * V);
      for (guint i = 0; i < V; i++)
        g->cov[i * V + i] = 1.0;
    }
    for (guint i = 0; i < V; i++)
      g->cov[i * V + i] += cfg->loading;
    vp_condition_covariance (g->cov, V, 1e-6);
    if (!vp_gaussian_prepare (g, &local)) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC, "voice Gaussian of state %u: %s", j,
          local->message);
      return FALSE;
    }
  }
  return TRUE;
}

gboolean
vp_remap_fit_lda_rows (const double *gamma, guint n, guint K, VpRemapRowsFunc rows,
                       gpointer user_data, guint D, guint out_dim, double reg, double *proj,
                       GError **error)
{
  const guint C = 256;   /* rows per chunk: the scatter is accumulated, x is never whole */
  g_autofree double *occ = g_new0 (double, K);
  g_autofree double *sums = g_new0 (double, (gsize) K * D);
  g_autofree double *sx = g_new0 (double, D);
  g_autofree double *mu = g_new0 (double, D);
  g_autofree double *st = g_new0 (double, (gsize) D * D);   /* total scatter */
  g_autofree double *sb = g_new0 (double, (gsize) D * D);
  g_autofree double *sw = g_new0 (double, (gsize) D * D);
  g_autofree double *xb = g_new (double, (gsize) C * D);
  g_autofree double *w = g_new (double, D);
  double total = 0, tr = 0;
  lapack_int info;

  g_return_val_if_fail (out_dim >= 1 && out_dim <= D, FALSE);
  for (guint t = 0; t < n; t++)
    for (guint j = 0; j < K; j++)
      occ[j] += gamma[(gsize) t * K + j];
  for (guint j = 0; j < K; j++)
    total += occ[j];
  if (n == 0 || !(total > 0)) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC, "LDA: no occupancy");
    return FALSE;
  }
  /* Σ_t γ_tj x_t, and with w_t = Σ_j γ_tj: Σ_t w_t x_t, Σ_t w_t x_t x_tᵀ */
  for (guint t0 = 0; t0 < n; t0 += C) {
    guint nb = MIN (C, n - t0);

    rows (t0, nb, user_data, xb);
    cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) K, (int) D, (int) nb, 1.0,
        gamma + (gsize) t0 * K, (int) K, xb, (int) D, 1.0, sums, (int) D);
    for (guint r = 0; r < nb; r++) {
      double wt = 0, sq;

      for (guint j = 0; j < K; j++)
        wt += gamma[(gsize) (t0 + r) * K + j];
      sq = sqrt (MAX (wt, 0.0));
      for (guint i = 0; i < D; i++) {
        sx[i] += wt * xb[(gsize) r * D + i];
        xb[(gsize) r * D + i] *= sq;
      }
    }
    cblas_dsyrk (CblasRowMajor, CblasLower, CblasTrans, (int) D, (int) nb, 1.0, xb, (int) D, 1.0,
        st, (int) D);
  }
  /* μ = Σ_t w_t x_t / N; S_t = Σ_t w_t (x_t − μ)(x_t − μ)ᵀ = Σ_t w_t x_t x_tᵀ − N μμᵀ */
  for (guint i = 0; i < D; i++)
    mu[i] = sx[i] / total;
  cblas_dsyr (CblasRowMajor, CblasLower, (int) D, -total, mu, 1, st, (int) D);
  /* S_b = Σ_j N_j (μ_j − μ)(μ_j − μ)ᵀ, S_w = S_t − S_b */
  for (guint j = 0; j < K; j++) {
    if (!(occ[j] > 0))
      continue;
    for (guint i = 0; i < D; i++)
      w[i] = sums[(gsize) j * D + i] / occ[j] - mu[i];
    cblas_dsyr (CblasRowMajor, CblasLower, (int) D, occ[j], w, 1, sb, (int) D);
  }
  for (guint i = 0; i < D; i++)
    for (guint k = 0; k <= i; k++) {
      sw[i * D + k] = st[i * D + k] - sb[i * D + k];
      sw[k * D + i] = sw[i * D + k];
      sb[k * D + i] = sb[i * D + k];
    }
  for (guint i = 0; i < D; i++)
    tr += sw[i * D + i];
  for (guint i = 0; i < D; i++)
    sw[i * D + i] += reg * tr / D + 1e-12 * total;
  info = LAPACKE_dsygv (LAPACK_ROW_MAJOR, 1, 'V', 'L', (lapack_int) D, sb, (lapack_int) D, sw,
      (lapack_int) D, w);
  if (info != 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
        "LDA: the within-class scatter is not positive definite (LAPACK %d)", (int) info);
    return FALSE;
  }
  /* ascending eigenvalues: column D−1−r is the r-th most discriminant; the
   * eigenvectors are S_w-orthonormal (scaled by 1/N to unit within-class variance) */
  for (guint r = 0; r < out_dim; r++)
    for (guint i = 0; i < D; i++)
      proj[(gsize) r * D + i] = sb[(gsize) i * D + (D - 1 - r)] * sqrt (total);
  return TRUE;
}

typedef struct {
  const double *x;
  guint D;
} WholeRows;

static void
whole_rows (guint first, guint n, gpointer user_data, double *x)
{
  const WholeRows *wr = user_data;

  memcpy (x, wr->x + (gsize) first * wr->D, sizeof (double) * n * wr->D);
}

gboolean
vp_remap_fit_lda (const double *gamma, guint n, guint K, const double *x, guint D,
                  guint out_dim, double reg, double *proj, GError **error)
{
  WholeRows wr = { x, D };

  return vp_remap_fit_lda_rows (gamma, n, K, whole_rows, &wr, D, out_dim, reg, proj, error);
}
