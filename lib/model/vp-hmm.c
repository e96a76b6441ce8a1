/* voicepuppet — HMM structure: π and a sparse (CSR) transition matrix.
 * Inference lives in vp-hmm-infer.c. */
#include "vp-hmm.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"

static VpHmm *
vp_hmm_alloc (guint n_states, guint nnz)
{
  VpHmm *hmm = g_new0 (VpHmm, 1);

  hmm->n_states = n_states;
  hmm->pi = g_new0 (double, n_states);
  hmm->log_pi = g_new0 (double, n_states);
  hmm->row_ptr = g_new0 (guint, n_states + 1);
  hmm->col = g_new0 (guint, MAX (nnz, 1));
  hmm->val = g_new0 (double, MAX (nnz, 1));
  hmm->log_val = g_new0 (double, MAX (nnz, 1));
  return hmm;
}

VpHmm *
vp_hmm_new_dense (guint n_states, const double *pi, const double *a)
{
  guint nnz = 0, k = 0;
  VpHmm *hmm;

  for (gsize i = 0; i < (gsize) n_states * n_states; i++)
    if (a[i] != 0.0)
      nnz++;
  hmm = vp_hmm_alloc (n_states, nnz);
  memcpy (hmm->pi, pi, sizeof (double) * n_states);
  for (guint i = 0; i < n_states; i++) {
    hmm->row_ptr[i] = k;
    for (guint j = 0; j < n_states; j++) {
      double v = a[(gsize) i * n_states + j];

      if (v != 0.0) {
        hmm->col[k] = j;
        hmm->val[k] = v;
        k++;
      }
    }
  }
  hmm->row_ptr[n_states] = k;
  return hmm;
}

VpHmm *
vp_hmm_new_sparse (guint n_states, const double *pi, const guint *row_ptr,
                   const guint *col, const double *val)
{
  guint nnz = row_ptr[n_states];
  VpHmm *hmm = vp_hmm_alloc (n_states, nnz);

  memcpy (hmm->pi, pi, sizeof (double) * n_states);
  memcpy (hmm->row_ptr, row_ptr, sizeof (guint) * (n_states + 1));
  if (nnz > 0) {
    memcpy (hmm->col, col, sizeof (guint) * nnz);
    memcpy (hmm->val, val, sizeof (double) * nnz);
  }
  return hmm;
}

VpHmm *
vp_hmm_copy (const VpHmm *hmm)
{
  VpHmm *copy = vp_hmm_new_sparse (hmm->n_states, hmm->pi, hmm->row_ptr, hmm->col, hmm->val);
  guint nnz = vp_hmm_nnz (hmm);

  memcpy (copy->log_pi, hmm->log_pi, sizeof (double) * hmm->n_states);
  if (nnz > 0)
    memcpy (copy->log_val, hmm->log_val, sizeof (double) * nnz);
  return copy;
}

void
vp_hmm_free (VpHmm *hmm)
{
  if (hmm == NULL)
    return;
  g_free (hmm->pi);
  g_free (hmm->log_pi);
  g_free (hmm->row_ptr);
  g_free (hmm->col);
  g_free (hmm->val);
  g_free (hmm->log_val);
  g_free (hmm);
}

guint
vp_hmm_nnz (const VpHmm *hmm)
{
  return hmm->row_ptr[hmm->n_states];
}

double
vp_hmm_transition (const VpHmm *hmm, guint i, guint j)
{
  for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
    if (hmm->col[k] == j)
      return hmm->val[k];
  return 0.0;
}

static gboolean
check_distribution (const double *p, const guint *idx, guint n, guint n_states, double tol,
                    const char *what, GError **error)
{
  double sum = 0.0;

  for (guint k = 0; k < n; k++) {
    if (!isfinite (p[k]) || p[k] < 0.0 || p[k] > 1.0 + tol) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL,
          "%s has an invalid probability %g (entry %u)", what, p[k], idx ? idx[k] : k);
      return FALSE;
    }
    if (idx != NULL) {
      if (idx[k] >= n_states) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL,
            "%s refers to state %u, but the model has %u states", what, idx[k], n_states);
        return FALSE;
      }
      if (k > 0 && idx[k] <= idx[k - 1]) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL,
            "%s has unsorted or repeated successor states", what);
        return FALSE;
      }
    }
    sum += p[k];
  }
  if (fabs (sum - 1.0) > tol) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL,
        "%s sums to %.9g instead of 1", what, sum);
    return FALSE;
  }
  return TRUE;
}

gboolean
vp_hmm_prepare (VpHmm *hmm, double tol, GError **error)
{
  guint k_states = hmm->n_states;

  if (k_states == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL, "the model has no states");
    return FALSE;
  }
  if (hmm->row_ptr[0] != 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL, "transition row pointers do not start at 0");
    return FALSE;
  }
  for (guint i = 0; i < k_states; i++)
    if (hmm->row_ptr[i + 1] < hmm->row_ptr[i]) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL,
          "transition row pointers decrease at row %u", i);
      return FALSE;
    }
  if (!check_distribution (hmm->pi, NULL, k_states, k_states, tol, "the initial distribution π", error))
    return FALSE;
  for (guint i = 0; i < k_states; i++) {
    guint start = hmm->row_ptr[i], n = hmm->row_ptr[i + 1] - start;
    g_autofree gchar *what = g_strdup_printf ("transition row %u", i);

    if (n == 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL,
          "transition row %u is empty (state %u has no successor)", i, i);
      return FALSE;
    }
    if (!check_distribution (hmm->val + start, hmm->col + start, n, k_states, tol, what, error))
      return FALSE;
  }
  for (guint i = 0; i < k_states; i++)
    hmm->log_pi[i] = hmm->pi[i] > 0.0 ? log (hmm->pi[i]) : -INFINITY;
  for (guint k = 0; k < vp_hmm_nnz (hmm); k++)
    hmm->log_val[k] = log (hmm->val[k]);
  return TRUE;
}
