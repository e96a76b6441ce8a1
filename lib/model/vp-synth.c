/* voicepuppet — per-state synthesis model on top of the geodesic solver
 * (ALGORITHMS §3.1, §3.4).
 *
 * Everything that depends only on the states is computed once here:
 * P_j = K_j⁻¹, η_j = P_j [μ_j; μ̇_j] (the solver's information form), and the
 * marginal position precision Ã_j = (K_j,xx)⁻¹ (= A_j − B_j D_j⁻¹ B_jᵀ) with
 * Ã_j μ_j. A state path then feeds pointers into these tables; the posterior
 * variant forms P̄_t = Σ_j w_j P_j and η̄_t = Σ_j w_j η_j (= P̄_t m̄_t), w the
 * normalised γ row, in the solver's scratch buffers. */
#include "vp-geodesic.h"

#include <math.h>
#include <string.h>
#include <cblas.h>

#include "core/vp-error.h"
#include "core/vp-linalg.h"

struct _VpSynth {
  guint    n_states;
  guint    dim;
  gboolean diagonal;
  double  *prec;       /* K × (2D × 2D), row-major, exactly symmetric */
  double  *info;       /* K × 2D: P_j [μ_j; μ̇_j] */
  double  *marg_prec;  /* K × (D × D): Ã_j */
  double  *marg_info;  /* K × D: Ã_j μ_j */
};

void
vp_synth_free (VpSynth *synth)
{
  if (synth == NULL)
    return;
  g_free (synth->prec);
  g_free (synth->info);
  g_free (synth->marg_prec);
  g_free (synth->marg_info);
  g_free (synth);
}

guint
vp_synth_dim (const VpSynth *synth)
{
  g_return_val_if_fail (synth != NULL, 0);
  return synth->dim;
}

guint
vp_synth_n_states (const VpSynth *synth)
{
  g_return_val_if_fail (synth != NULL, 0);
  return synth->n_states;
}

gboolean
vp_synth_is_diagonal (const VpSynth *synth)
{
  g_return_val_if_fail (synth != NULL, FALSE);
  return synth->diagonal;
}

/* Symmetric positive-definite inverse via Cholesky: out = a⁻¹ (n×n, exactly
 * symmetric). a is overwritten. FALSE if a is not SPD. */
static gboolean
vp_synth_spd_inverse (double *a, guint n, double *out)
{
  if (!vp_cholesky (a, n))
    return FALSE;
  vp_cholesky_inverse (a, n, out);
  return vp_all_finite (out, (gsize) n * n);
}

VpSynth *
vp_synth_new (guint n_states, guint dim, const double *means, const double *covs,
              GError **error)
{
  g_autoptr (VpSynth) synth = NULL;
  const guint n = 2 * dim;
  const gsize nn = (gsize) n * n;
  g_autofree double *cov = NULL, *cxx = NULL;

  g_return_val_if_fail (error == NULL || *error == NULL, NULL);
  if (n_states == 0 || dim == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                 "synth: need at least one state and one dimension (got %u states, dim %u)",
                 n_states, dim);
    return NULL;
  }
  g_return_val_if_fail (means != NULL && covs != NULL, NULL);

  synth = g_new0 (VpSynth, 1);
  synth->n_states = n_states;
  synth->dim = dim;
  synth->prec = g_new0 (double, n_states * nn);
  synth->info = g_new0 (double, (gsize) n_states * n);
  synth->marg_prec = g_new0 (double, (gsize) n_states * dim * dim);
  synth->marg_info = g_new0 (double, (gsize) n_states * dim);
  cov = g_new (double, nn);
  cxx = g_new (double, (gsize) dim * dim);

  /* Diagonal iff every off-diagonal covariance entry of every state is 0. */
  synth->diagonal = TRUE;
  for (guint j = 0; j < n_states && synth->diagonal; j++)
    for (guint a = 0; a < n && synth->diagonal; a++)
      for (guint b = 0; b < n; b++)
        if (a != b && covs[j * nn + (gsize) a * n + b] != 0.0) {
          synth->diagonal = FALSE;
          break;
        }

  for (guint j = 0; j < n_states; j++) {
    const double *mu = means + (gsize) j * n, *kj = covs + j * nn;
    double *pj = synth->prec + j * nn, *aj = synth->marg_prec + (gsize) j * dim * dim;

    if (!vp_all_finite (mu, n) || !vp_all_finite (kj, nn)) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                   "synth: state %u has a NaN or infinite value in its mean or covariance", j);
      return NULL;
    }
    if (vp_asymmetry (kj, n) > 1e-9) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                   "synth: the covariance of state %u is not symmetric", j);
      return NULL;
    }

    if (synth->diagonal) {
      /* Exact reciprocals, as SPTK's variance → precision. */
      for (guint a = 0; a < n; a++) {
        const double var = kj[(gsize) a * n + a];
        if (!(var > 0.0) || !isfinite (1.0 / var)) {
          g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                       "synth: the covariance of state %u is not positive definite "
                       "(variance %u is %g)", j, a, var);
          return NULL;
        }
        pj[(gsize) a * n + a] = 1.0 / var;
        if (a < dim)
          aj[(gsize) a * dim + a] = 1.0 / var;
      }
    } else {
      /* Symmetrise, then P_j = K_j⁻¹ and Ã_j = (K_j,xx)⁻¹. */
      for (guint a = 0; a < n; a++)
        for (guint b = 0; b < n; b++)
          cov[(gsize) a * n + b] = 0.5 * (kj[(gsize) a * n + b] + kj[(gsize) b * n + a]);
      for (guint a = 0; a < dim; a++)
        memcpy (cxx + (gsize) a * dim, cov + (gsize) a * n, sizeof (double) * dim);
      if (!vp_synth_spd_inverse (cov, n, pj) || !vp_synth_spd_inverse (cxx, dim, aj)) {
        g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                     "synth: the covariance of state %u is not positive definite "
                     "(or too ill-conditioned to invert)", j);
        return NULL;
      }
    }
    cblas_dsymv (CblasRowMajor, CblasUpper, (int) n, 1.0, pj, (int) n, mu, 1, 0.0,
                 synth->info + (gsize) j * n, 1);
    cblas_dsymv (CblasRowMajor, CblasUpper, (int) dim, 1.0, aj, (int) dim, mu, 1, 0.0,
                 synth->marg_info + (gsize) j * dim, 1);
  }
  return g_steal_pointer (&synth);
}

/* ---- state path ---- */

typedef struct {
  const VpSynth *synth;
  const guint   *states;
} VpSynthPathCtx;

static void
vp_synth_path_frame (guint t, gpointer data, const double **prec, const double **info,
                     double *scratch_prec, double *scratch_info)
{
  const VpSynthPathCtx *c = data;
  const guint s = c->states[t], n = 2 * c->synth->dim;

  *prec = c->synth->prec + (gsize) s * n * n;
  *info = c->synth->info + (gsize) s * n;
}

static gboolean
vp_synth_check_states (const VpSynth *synth, const guint *states, guint T, GError **error)
{
  for (guint t = 0; t < T; t++)
    if (states[t] >= synth->n_states) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                   "synth: state %u at frame %u is out of range (the model has %u states)",
                   states[t], t, synth->n_states);
      return FALSE;
    }
  return TRUE;
}

gboolean
vp_synth_path (const VpSynth *synth, const guint *states, guint T, double alpha,
               const double *y_prev, double *y, GError **error)
{
  VpGeodesicParams params;
  VpSynthPathCtx ctx;

  g_return_val_if_fail (synth != NULL, FALSE);
  g_return_val_if_fail (T == 0 || (states != NULL && y != NULL), FALSE);

  if (!vp_synth_check_states (synth, states, T, error))
    return FALSE;
  params.dim = synth->dim;
  params.alpha = alpha;
  params.diagonal = synth->diagonal;
  ctx.synth = synth;
  ctx.states = states;
  return vp_geodesic_solve_info (&params, T, vp_synth_path_frame, &ctx, y_prev, y, error);
}

/* ---- posterior weighting ---- */

typedef struct {
  const VpSynth *synth;
  const double  *gamma;
  gboolean       marginal_first;  /* no y_prev: frame 0 uses Σ w_j Ã_j */
} VpSynthPostCtx;

static void
vp_synth_posterior_frame (guint t, gpointer data, const double **prec, const double **info,
                          double *sp, double *si)
{
  const VpSynthPostCtx *c = data;
  const VpSynth *sy = c->synth;
  const guint K = sy->n_states, D = sy->dim, n = 2 * D;
  const gsize nn = (gsize) n * n;
  const double *row = c->gamma + (gsize) t * K;
  double sum = 0.0;
  guint nz = 0, last = 0;

  for (guint j = 0; j < K; j++)
    if (row[j] > 0.0) {
      sum += row[j];
      nz++;
      last = j;
    }
  if (nz == 1) {
    /* A single state: exactly what vp_synth_path feeds. */
    *prec = sy->prec + last * nn;
    *info = sy->info + (gsize) last * n;
    return;
  }

  if (sy->diagonal) {
    for (guint i = 0; i < n; i++)
      sp[(gsize) i * n + i] = 0.0;
  } else {
    memset (sp, 0, sizeof (double) * nn);
  }
  memset (si, 0, sizeof (double) * n);

  if (t == 0 && c->marginal_first) {
    /* P_0 = blockdiag(Σ w Ã_j, I), η_0 = [Σ w Ã_j μ_j; 0]: the solver's Schur
     * complement of this is Σ w Ã_j and its g_0 is Σ w Ã_j μ_j. */
    for (guint j = 0; j < K; j++) {
      const double w = row[j] / sum;
      const double *aj = sy->marg_prec + (gsize) j * D * D, *bj = sy->marg_info + (gsize) j * D;
      if (!(row[j] > 0.0))
        continue;
      for (guint a = 0; a < D; a++) {
        if (sy->diagonal)
          sp[(gsize) a * n + a] += w * aj[(gsize) a * D + a];
        else
          cblas_daxpy ((int) D, w, aj + (gsize) a * D, 1, sp + (gsize) a * n, 1);
      }
      cblas_daxpy ((int) D, w, bj, 1, si, 1);
    }
    for (guint a = D; a < n; a++)
      sp[(gsize) a * n + a] = 1.0;
  } else {
    for (guint j = 0; j < K; j++) {
      const double w = row[j] / sum;
      const double *pj = sy->prec + j * nn;
      if (!(row[j] > 0.0))
        continue;
      if (sy->diagonal)
        cblas_daxpy ((int) n, w, pj, (int) n + 1, sp, (int) n + 1);
      else
        cblas_daxpy ((int) nn, w, pj, 1, sp, 1);
      cblas_daxpy ((int) n, w, sy->info + (gsize) j * n, 1, si, 1);
    }
  }
  *prec = sp;
  *info = si;
}

static gboolean
vp_synth_check_gamma (const VpSynth *synth, const double *gamma, guint T, GError **error)
{
  const guint K = synth->n_states;

  for (guint t = 0; t < T; t++) {
    const double *row = gamma + (gsize) t * K;
    double sum = 0.0;
    for (guint j = 0; j < K; j++) {
      if (!isfinite (row[j])) {
        g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                     "synth: posterior γ at frame %u, state %u is NaN or infinite", t, j);
        return FALSE;
      }
      if (row[j] < 0.0) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                     "synth: posterior γ at frame %u, state %u is negative (%g)", t, j, row[j]);
        return FALSE;
      }
      sum += row[j];
    }
    if (!(sum > 0.0)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                   "synth: posterior γ at frame %u is zero for every state", t);
      return FALSE;
    }
  }
  return TRUE;
}

gboolean
vp_synth_posterior (const VpSynth *synth, const double *gamma, guint T,
                    double alpha, const double *y_prev, double *y, GError **error)
{
  VpGeodesicParams params;
  VpSynthPostCtx ctx;

  g_return_val_if_fail (synth != NULL, FALSE);
  g_return_val_if_fail (T == 0 || (gamma != NULL && y != NULL), FALSE);

  if (!vp_synth_check_gamma (synth, gamma, T, error))
    return FALSE;
  params.dim = synth->dim;
  params.alpha = alpha;
  params.diagonal = synth->diagonal;
  ctx.synth = synth;
  ctx.gamma = gamma;
  ctx.marginal_first = (y_prev == NULL);
  return vp_geodesic_solve_info (&params, T, vp_synth_posterior_frame, &ctx, y_prev, y, error);
}

/* ---- guided ---- */

typedef struct {
  VpSynthPathCtx      path;
  VpSynthPostCtx      post;
  const VpSynthGuide *guide;
} VpSynthGuidedCtx;

static void
vp_synth_guided_frame (guint t, gpointer data, const double **prec, const double **info,
                       double *sp, double *si)
{
  const VpSynthGuidedCtx *c = data;
  const VpSynth *sy = c->path.synth;
  const guint D = sy->dim, n = 2 * D;
  const double *tg = c->guide->target + (gsize) t * D;

  if (c->post.gamma != NULL)
    vp_synth_posterior_frame (t, (gpointer) &c->post, prec, info, sp, si);
  else
    vp_synth_path_frame (t, (gpointer) &c->path, prec, info, sp, si);
  /* the state tables are shared: copy before adding the guide */
  if (*prec != sp) {
    if (sy->diagonal)
      for (guint i = 0; i < n; i++)
        sp[(gsize) i * n + i] = (*prec)[(gsize) i * n + i];
    else
      memcpy (sp, *prec, sizeof (double) * n * n);
  }
  if (*info != si)
    memcpy (si, *info, sizeof (double) * n);
  for (guint a = 0; a < D; a++)
    if (!isnan (tg[a])) {   /* NaN: this coefficient has no target at this frame */
      sp[(gsize) a * n + a] += c->guide->prec[a];
      si[a] += c->guide->prec[a] * tg[a];
    }
  *prec = sp;
  *info = si;
}

gboolean
vp_synth_guided (const VpSynth *synth, const guint *states, const double *gamma,
                 const VpSynthGuide *guide, guint T, double alpha,
                 const double *y_prev, double *y, GError **error)
{
  VpGeodesicParams params;
  VpSynthGuidedCtx ctx;

  g_return_val_if_fail (synth != NULL, FALSE);
  g_return_val_if_fail (T == 0 || ((states != NULL || gamma != NULL) && y != NULL), FALSE);

  if (guide == NULL)
    return gamma != NULL ? vp_synth_posterior (synth, gamma, T, alpha, y_prev, y, error)
        : vp_synth_path (synth, states, T, alpha, y_prev, y, error);
  g_return_val_if_fail (guide->prec != NULL && (T == 0 || guide->target != NULL), FALSE);
  for (guint a = 0; a < synth->dim; a++)
    if (!isfinite (guide->prec[a]) || guide->prec[a] < 0.0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                   "synth: guide precision %u is %g (must be finite and ≥ 0)", a, guide->prec[a]);
      return FALSE;
    }
  for (gsize i = 0; i < (gsize) T * synth->dim; i++)
    if (isinf (guide->target[i])) {   /* NaN: no target there */
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                   "synth: guide target at frame %u is infinite", (guint) (i / synth->dim));
      return FALSE;
    }
  if (gamma != NULL) {
    if (!vp_synth_check_gamma (synth, gamma, T, error))
      return FALSE;
  } else if (!vp_synth_check_states (synth, states, T, error)) {
    return FALSE;
  }
  params.dim = synth->dim;
  params.alpha = alpha;
  params.diagonal = synth->diagonal;
  ctx.path = (VpSynthPathCtx) { synth, states };
  ctx.post = (VpSynthPostCtx) { synth, gamma, y_prev == NULL };
  ctx.guide = guide;
  return vp_geodesic_solve_info (&params, T, vp_synth_guided_frame, &ctx, y_prev, y, error);
}
