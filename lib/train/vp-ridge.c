/* voicepuppet — cross-validated ridge regression (vp-ridge.h). */
#include "vp-ridge.h"

#include <string.h>
#include <cblas.h>
#include <lapacke.h>

#define CHUNK 256   /* rows per BLAS call */

typedef struct {
  const double *x, *y;
  guint dx, dy, D, block;
  const gint *offsets;
  guint n_off;
  double *z[2], *t[2];     /* per fold: CHUNK rows of regressors and targets */
  guint rows[2];
} Pass;

/* Row `row` (global index), at position i of a sequence of length T
 * starting at global row first, into its fold's chunk. */
static guint
put_row (Pass *ps, guint first, guint T, guint i, guint row)
{
  guint f = (row / ps->block) % 2;
  double *z = ps->z[f] + (gsize) ps->rows[f] * ps->D;

  for (guint k = 0; k < ps->n_off; k++) {
    gint at = (gint) i + ps->offsets[k];

    at = CLAMP (at, 0, (gint) T - 1);
    memcpy (z + (gsize) k * ps->dx, ps->x + (gsize) (first + (guint) at) * ps->dx,
        sizeof (double) * ps->dx);
  }
  z[ps->D - 1] = 1.0;
  memcpy (ps->t[f] + (gsize) ps->rows[f] * ps->dy, ps->y + (gsize) row * ps->dy,
      sizeof (double) * ps->dy);
  ps->rows[f]++;
  return f;
}

/* pass 1: Gram matrices and cross products per fold */
static void
flush_gram (Pass *ps, guint f, double *G, double *B)
{
  if (ps->rows[f] == 0)
    return;
  cblas_dsyrk (CblasRowMajor, CblasUpper, CblasTrans, (int) ps->D, (int) ps->rows[f], 1.0,
      ps->z[f], (int) ps->D, 1.0, G, (int) ps->D);
  cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) ps->D, (int) ps->dy,
      (int) ps->rows[f], 1.0, ps->z[f], (int) ps->D, ps->t[f], (int) ps->dy, 1.0, B, (int) ps->dy);
  ps->rows[f] = 0;
}

/* pass 2: the held-out errors of fold f under the other fold's weights W,
 * and its targets' sums and sums of squares */
static void
flush_error (Pass *ps, guint f, const double *W, double *pred, double *sse, double *sum,
             double *sum2)
{
  guint m = ps->rows[f];

  if (m == 0)
    return;
  cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasNoTrans, (int) m, (int) ps->dy, (int) ps->D,
      1.0, ps->z[f], (int) ps->D, W, (int) ps->dy, 0.0, pred, (int) ps->dy);
  for (guint r = 0; r < m; r++)
    for (guint j = 0; j < ps->dy; j++) {
      double v = ps->t[f][(gsize) r * ps->dy + j], e = v - pred[(gsize) r * ps->dy + j];

      sse[j] += e * e;
      sum[j] += v;
      sum2[j] += v * v;
    }
  ps->rows[f] = 0;
}

gboolean
vp_ridge_cv_r2 (const double *x, guint n, guint dx, const guint *seq_len, guint n_seq,
                const gint *offsets, guint n_off, const double *y, guint dy,
                double ridge, guint block, double min_ratio, double *r2)
{
  const guint D = n_off * dx + 1;
  Pass ps = { x, y, dx, dy, D, MAX (block, 1u), offsets, n_off, { NULL, NULL }, { NULL, NULL },
      { 0, 0 } };
  g_autofree double *G = NULL, *B = NULL, *pred = NULL, *acc = NULL;
  guint64 total = 0;
  guint n_fold[2] = { 0, 0 }, first;
  gboolean ok = TRUE;

  g_return_val_if_fail (x != NULL && y != NULL && seq_len != NULL && offsets != NULL, FALSE);
  g_return_val_if_fail (n_off > 0 && dx > 0 && dy > 0 && ridge >= 0, FALSE);
  for (guint s = 0; s < n_seq; s++)
    total += seq_len[s];
  if (total != n)
    return FALSE;
  for (guint r = 0; r < n; r++)
    n_fold[(r / ps.block) % 2]++;
  if (n_fold[0] < MAX (min_ratio, 1.0) * D || n_fold[1] < MAX (min_ratio, 1.0) * D)
    return FALSE;
  for (guint f = 0; f < 2; f++) {
    ps.z[f] = g_new (double, (gsize) CHUNK * D);
    ps.t[f] = g_new (double, (gsize) CHUNK * dy);
  }
  G = g_new0 (double, 2 * (gsize) D * D);
  B = g_new0 (double, 2 * (gsize) D * dy);

  first = 0;
  for (guint s = 0; s < n_seq; s++) {
    for (guint i = 0; i < seq_len[s]; i++) {
      guint f = put_row (&ps, first, seq_len[s], i, first + i);

      if (ps.rows[f] == CHUNK)
        flush_gram (&ps, f, G + (gsize) f * D * D, B + (gsize) f * D * dy);
    }
    first += seq_len[s];
  }
  for (guint f = 0; f < 2; f++) {
    double *Gf = G + (gsize) f * D * D;

    flush_gram (&ps, f, Gf, B + (gsize) f * D * dy);
    for (guint i = 0; i + 1 < D; i++)
      Gf[(gsize) i * D + i] += ridge * n_fold[f];
    /* W_f, in place of B_f */
    if (LAPACKE_dposv (LAPACK_ROW_MAJOR, 'U', (lapack_int) D, (lapack_int) dy, Gf,
            (lapack_int) D, B + (gsize) f * D * dy, (lapack_int) dy) != 0)
      ok = FALSE;
  }

  if (ok) {
    /* per fold: sse, sum, sum of squares (dy each) */
    double *st[2];

    pred = g_new (double, (gsize) CHUNK * dy);
    acc = g_new0 (double, 6 * (gsize) dy);
    st[0] = acc;
    st[1] = acc + 3 * dy;
    first = 0;
    for (guint s = 0; s < n_seq; s++) {
      for (guint i = 0; i < seq_len[s]; i++) {
        guint f = put_row (&ps, first, seq_len[s], i, first + i);

        if (ps.rows[f] == CHUNK)
          flush_error (&ps, f, B + (gsize) (1 - f) * D * dy, pred, st[f], st[f] + dy,
              st[f] + 2 * dy);
      }
      first += seq_len[s];
    }
    for (guint f = 0; f < 2; f++)
      flush_error (&ps, f, B + (gsize) (1 - f) * D * dy, pred, st[f], st[f] + dy, st[f] + 2 * dy);
    for (guint j = 0; j < dy; j++) {
      double sse = 0, sst = 0;

      for (guint f = 0; f < 2; f++) {
        double m = st[f][dy + j] / n_fold[f];

        sse += st[f][j];
        sst += st[f][2 * dy + j] - n_fold[f] * m * m;
      }
      r2[j] = sst > 0 ? 1.0 - sse / sst : 0.0;
    }
  }
  for (guint f = 0; f < 2; f++) {
    g_free (ps.z[f]);
    g_free (ps.t[f]);
  }
  return ok;
}
