/* voicepuppet — PCA by the eigendecomposition of the (population)
 * covariance, which for face shapes (2 × 68 = 136 dimensions at most) is
 * much cheaper than an SVD of the data matrix. */
#include "vp-pca.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>

void
vp_pca_free (VpPca *pca)
{
  if (pca == NULL)
    return;
  g_free (pca->mean);
  g_free (pca->basis);
  g_free (pca->variance);
  g_free (pca);
}

VpPca *
vp_pca_fit (const double *x, guint n, guint p, guint n_comp, double var_fraction,
            guint max_comp)
{
  g_autofree double *xc = NULL, *cov = NULL, *w = NULL, *z = NULL;
  g_autofree lapack_int *isuppz = NULL;
  lapack_int found = 0;
  VpPca *pca;
  double total = 0.0, acc = 0.0;
  guint k;

  if (n < 2 || p == 0)
    return NULL;
  pca = g_new0 (VpPca, 1);
  pca->dim = p;
  pca->mean = g_new0 (double, p);
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < p; i++)
      pca->mean[i] += x[(gsize) t * p + i];
  for (guint i = 0; i < p; i++)
    pca->mean[i] /= n;
  xc = g_new (double, (gsize) n * p);
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < p; i++)
      xc[(gsize) t * p + i] = x[(gsize) t * p + i] - pca->mean[i];
  cov = g_new0 (double, (gsize) p * p);
  cblas_dsyrk (CblasRowMajor, CblasLower, CblasTrans, (int) p, (int) n, 1.0 / n, xc, (int) p,
      0.0, cov, (int) p);

  w = g_new (double, p);
  z = g_new (double, (gsize) p * p);
  isuppz = g_new (lapack_int, 2 * (gsize) p);
  if (LAPACKE_dsyevr (LAPACK_ROW_MAJOR, 'V', 'A', 'L', (lapack_int) p, cov, (lapack_int) p,
          0.0, 0.0, 0, 0, 0.0, &found, w, z, (lapack_int) p, isuppz) != 0 || found < 1) {
    vp_pca_free (pca);
    return NULL;
  }
  /* eigenvalues ascending: component c is column p − 1 − c */
  for (guint i = 0; i < p; i++)
    total += MAX (w[i], 0.0);
  if (!(w[p - 1] > 0.0)) {
    vp_pca_free (pca);
    return NULL;
  }
  for (k = 0; k < p; k++) {
    double lam = w[p - 1 - k];

    if (!(lam > 1e-12 * w[p - 1]))
      break;
    if (n_comp > 0 && k >= n_comp)
      break;
    if (n_comp == 0 && k > 0 && acc >= var_fraction * total)
      break;
    if (max_comp > 0 && k >= max_comp)
      break;
    acc += lam;
  }
  pca->n_comp = k;
  pca->total_variance = total;
  pca->kept_fraction = acc / total;
  pca->basis = g_new (double, (gsize) k * p);
  pca->variance = g_new (double, k);
  for (guint c = 0; c < k; c++) {
    guint col = p - 1 - c, big = 0;
    double *row = pca->basis + (gsize) c * p, sign;

    for (guint i = 0; i < p; i++) {
      row[i] = z[(gsize) i * p + col];
      if (fabs (row[i]) > fabs (row[big]))
        big = i;
    }
    sign = row[big] < 0.0 ? -1.0 : 1.0;
    for (guint i = 0; i < p; i++)
      row[i] *= sign;
    pca->variance[c] = w[col];
  }
  return pca;
}

void
vp_pca_project (const VpPca *pca, const double *x, guint m, double *out)
{
  guint p = pca->dim, k = pca->n_comp;
  g_autofree double *xc = g_new (double, (gsize) m * p);

  if (m == 0 || k == 0)
    return;
  for (guint t = 0; t < m; t++)
    for (guint i = 0; i < p; i++)
      xc[(gsize) t * p + i] = x[(gsize) t * p + i] - pca->mean[i];
  cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) m, (int) k, (int) p, 1.0, xc,
      (int) p, pca->basis, (int) p, 0.0, out, (int) k);
}

void
vp_pca_keep (VpPca *pca, const gboolean *keep)
{
  guint k = 0;
  double acc = 0.0;

  g_return_if_fail (pca != NULL && keep != NULL);
  for (guint c = 0; c < pca->n_comp; c++) {
    if (!keep[c])
      continue;
    if (k != c) {
      memmove (pca->basis + (gsize) k * pca->dim, pca->basis + (gsize) c * pca->dim,
          sizeof (double) * pca->dim);
      pca->variance[k] = pca->variance[c];
    }
    acc += pca->variance[k];
    k++;
  }
  pca->n_comp = k;
  pca->kept_fraction = pca->total_variance > 0 ? acc / pca->total_variance : 0.0;
}
