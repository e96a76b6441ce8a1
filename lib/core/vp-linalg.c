/* voicepuppet — LAPACKE/CBLAS wrappers. */
#include "vp-linalg.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>

gboolean
vp_cholesky (double *a, guint n)
{
  lapack_int info;

  if (!vp_all_finite (a, (gsize) n * n))
    return FALSE;
  info = LAPACKE_dpotrf (LAPACK_ROW_MAJOR, 'L', (lapack_int) n, a, (lapack_int) n);
  if (info != 0)
    return FALSE;
  for (guint i = 0; i < n; i++)
    for (guint j = i + 1; j < n; j++)
      a[i * n + j] = 0.0;
  return TRUE;
}

double
vp_cholesky_logdet (const double *l, guint n)
{
  double s = 0.0;

  for (guint i = 0; i < n; i++)
    s += log (l[i * n + i]);
  return 2.0 * s;
}

void
vp_cholesky_solve_lower (const double *l, guint n, double *b)
{
  cblas_dtrsv (CblasRowMajor, CblasLower, CblasNoTrans, CblasNonUnit, (int) n, l, (int) n, b, 1);
}

void
vp_cholesky_solve (const double *l, guint n, double *b)
{
  cblas_dtrsv (CblasRowMajor, CblasLower, CblasNoTrans, CblasNonUnit, (int) n, l, (int) n, b, 1);
  cblas_dtrsv (CblasRowMajor, CblasLower, CblasTrans, CblasNonUnit, (int) n, l, (int) n, b, 1);
}

void
vp_cholesky_inverse (const double *l, guint n, double *out)
{
  memcpy (out, l, sizeof (double) * n * n);
  LAPACKE_dpotri (LAPACK_ROW_MAJOR, 'L', (lapack_int) n, out, (lapack_int) n);
  for (guint i = 0; i < n; i++)
    for (guint j = i + 1; j < n; j++)
      out[i * n + j] = out[j * n + i];
}

gboolean
vp_all_finite (const double *x, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (!isfinite (x[i]))
      return FALSE;
  return TRUE;
}

double
vp_asymmetry (const double *a, guint n)
{
  double amax = 0.0, dmax = 0.0;

  for (guint i = 0; i < n; i++)
    for (guint j = 0; j < n; j++) {
      amax = MAX (amax, fabs (a[i * n + j]));
      dmax = MAX (dmax, fabs (a[i * n + j] - a[j * n + i]));
    }
  return amax > 0.0 ? dmax / amax : 0.0;
}
