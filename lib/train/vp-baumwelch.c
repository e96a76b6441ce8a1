/* voicepuppet — entropic Baum–Welch (ALGORITHMS §1.6).
 *
 * One epoch:
 *   1. M-step from the E-step of the current model: π and every row of A by
 *      the entropic MAP (zeros stay zero), Gaussians by K = (S + εV)/(N + z)
 *      with the §1.5 conditioning; a state with less than min_occupancy
 *      frames keeps its Gaussian (generalised EM: never worse).
 *   2. Structural moves on the new model, each accepted only if the exact
 *      log posterior (one forward pass over all data, emissions reused) does
 *      not drop: trimming of transitions and start probabilities with
 *      θ ≤ exp(−G/z), G = ξ/θ_old (§1.3), least supported first; deletion of
 *      extinct states (occupancy below min_occupancy) and of unreachable
 *      states (§1.4 a, b).
 *   3. E-step of the resulting model (scaled forward–backward over every
 *      sequence, §2.2); its log posterior is the epoch's history entry.
 *
 * After convergence (z > 0), extinction trials (§1.4 c): the least occupied
 * state is deleted and EM re-converges from the smaller model (at most
 * refit_iterations epochs); the smaller model is kept only if its exact log
 * posterior beats the current one, else the next candidate is tried, until
 * pinch_trials candidates in a row fail. Deleting a live state and scoring
 * it without the re-fit (one forward pass) practically never wins — the
 * neighbours have not yet absorbed its frames — although the re-converged
 * smaller model often has the higher posterior.
 *
 * EM makes step 1 non-decreasing, step 2 is non-decreasing by construction,
 * so the history never decreases while z is fixed; a decrease beyond
 * rounding (which conditioning can cause in principle) restores the previous
 * model and stops, as Brand's code does. Convergence: |Δpost| ≤ tolerance ·
 * |post − post_first| in an epoch without structural change.
 *
 * Emissions are computed once per M-step for all frames (n × K); deleted
 * states are dropped from the forward passes through a column map, so a
 * trial costs O(n·nnz(A)). */
#include "vp-baumwelch.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>

#include "core/vp-error.h"
#include "core/vp-linalg.h"
#include "vp-entropic.h"
#include "vp-kmeans.h"

#define RCOND_MIN 1e-6
#define INIT_NOISE 0.1
#define INIT_COV_FLOOR 1e-3
/* Transition and start probabilities below 1e-300 are flushed to exact
 * zeros after the M-step: such a transition carries no evidence, and
 * subnormal arithmetic in the recursions is two orders of magnitude slower.
 * (Emission ratios are not flushed: the per-frame maximum is not the best
 * path's, so a locally tiny emission can lie on the dominant path.) */
#define FLUSH_PROB 1e-300
/* Frames whose posterior for a state is below this are left out of that
 * state's scatter: their total weight is below 1e-8 frames for any data set
 * under 10⁴ frames, far under the covariance floor. */
#define GAMMA_EPS 1e-12

/* ---- data ------------------------------------------------------------------ */

struct _VpBwData {
  guint   dim;
  GArray *x;       /* double */
  GArray *start;   /* guint, first frame of each sequence */
  GArray *len;     /* guint */
};

VpBwData *
vp_bw_data_new (guint dim)
{
  VpBwData *data = g_new0 (VpBwData, 1);

  g_return_val_if_fail (dim > 0, NULL);
  data->dim = dim;
  data->x = g_array_new (FALSE, FALSE, sizeof (double));
  data->start = g_array_new (FALSE, FALSE, sizeof (guint));
  data->len = g_array_new (FALSE, FALSE, sizeof (guint));
  return data;
}

void
vp_bw_data_free (VpBwData *data)
{
  if (data == NULL)
    return;
  g_array_unref (data->x);
  g_array_unref (data->start);
  g_array_unref (data->len);
  g_free (data);
}

void
vp_bw_data_add (VpBwData *data, const double *x, guint T)
{
  guint start = vp_bw_data_n_frames (data);

  g_return_if_fail (T > 0);
  g_array_append_vals (data->x, x, (guint) ((gsize) T * data->dim));
  g_array_append_val (data->start, start);
  g_array_append_val (data->len, T);
}

guint
vp_bw_data_dim (const VpBwData *data)
{
  return data->dim;
}

guint
vp_bw_data_n_sequences (const VpBwData *data)
{
  return data->len->len;
}

guint
vp_bw_data_n_frames (const VpBwData *data)
{
  return data->x->len / data->dim;
}

const double *
vp_bw_data_frames (const VpBwData *data)
{
  return (const double *) data->x->data;
}

guint
vp_bw_data_seq_start (const VpBwData *data, guint s)
{
  return g_array_index (data->start, guint, s);
}

guint
vp_bw_data_seq_length (const VpBwData *data, guint s)
{
  return g_array_index (data->len, guint, s);
}

void
vp_bw_data_variance (const VpBwData *data, double *out)
{
  guint n = vp_bw_data_n_frames (data), d = data->dim;
  const double *x = vp_bw_data_frames (data);
  g_autofree double *mean = g_new0 (double, d);
  double vmax = 0.0;

  memset (out, 0, sizeof (double) * d);
  if (n == 0)
    return;
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < d; i++)
      mean[i] += x[(gsize) t * d + i];
  for (guint i = 0; i < d; i++)
    mean[i] /= n;
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < d; i++) {
      double e = x[(gsize) t * d + i] - mean[i];

      out[i] += e * e;
    }
  for (guint i = 0; i < d; i++) {
    out[i] /= n;
    vmax = MAX (vmax, out[i]);
  }
  for (guint i = 0; i < d; i++)
    out[i] = MAX (out[i], 1e-6 * vmax);
}

/* ---- model ----------------------------------------------------------------- */

VpBwModel *
vp_bw_model_new (guint n_states, guint dim)
{
  VpBwModel *m = g_new0 (VpBwModel, 1);

  m->n_states = n_states;
  m->dim = dim;
  m->pi = g_new0 (double, MAX (n_states, 1));
  m->a = g_new0 (double, MAX ((gsize) n_states * n_states, 1));
  m->gauss = g_new0 (VpGaussian, MAX (n_states, 1));
  for (guint j = 0; j < n_states; j++)
    vp_gaussian_init (&m->gauss[j], dim);
  return m;
}

void
vp_bw_model_free (VpBwModel *m)
{
  if (m == NULL)
    return;
  for (guint j = 0; j < m->n_states; j++)
    vp_gaussian_clear (&m->gauss[j]);
  g_free (m->gauss);
  g_free (m->pi);
  g_free (m->a);
  g_free (m);
}

VpBwModel *
vp_bw_model_copy (const VpBwModel *src)
{
  VpBwModel *m = g_new0 (VpBwModel, 1);
  guint K = src->n_states;

  m->n_states = K;
  m->dim = src->dim;
  m->pi = g_memdup2 (src->pi, sizeof (double) * MAX (K, 1));
  m->a = g_memdup2 (src->a, sizeof (double) * MAX ((gsize) K * K, 1));
  m->gauss = g_new0 (VpGaussian, MAX (K, 1));
  for (guint j = 0; j < K; j++)
    vp_gaussian_copy (&m->gauss[j], &src->gauss[j]);
  return m;
}

gboolean
vp_bw_model_prepare (VpBwModel *m, GError **error)
{
  for (guint j = 0; j < m->n_states; j++) {
    g_autoptr (GError) local = NULL;

    if (!vp_gaussian_prepare (&m->gauss[j], &local)) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC, "state %u: %s", j, local->message);
      return FALSE;
    }
  }
  return TRUE;
}

VpHmm *
vp_bw_model_to_hmm (const VpBwModel *m, GError **error)
{
  VpHmm *hmm = vp_hmm_new_dense (m->n_states, m->pi, m->a);

  if (!vp_hmm_prepare (hmm, 1e-6, error)) {
    vp_hmm_free (hmm);
    return NULL;
  }
  return hmm;
}

/* Rescales a probability vector to sum 1; FALSE if it has no mass. */
static gboolean
renormalise (double *p, guint n)
{
  double s = 0.0;

  for (guint i = 0; i < n; i++)
    s += p[i];
  if (!(s > 0.0))
    return FALSE;
  for (guint i = 0; i < n; i++)
    p[i] /= s;
  return TRUE;
}

VpBwModel *
vp_bw_model_without_state (const VpBwModel *src, guint del)
{
  guint K = src->n_states, K1 = K - 1;
  VpBwModel *m;

  g_return_val_if_fail (del < K && K > 1, NULL);
  m = g_new0 (VpBwModel, 1);
  m->n_states = K1;
  m->dim = src->dim;
  m->pi = g_new (double, K1);
  m->a = g_new (double, (gsize) K1 * K1);
  m->gauss = g_new0 (VpGaussian, K1);
  for (guint i = 0, ii = 0; i < K; i++) {
    if (i == del)
      continue;
    m->pi[ii] = src->pi[i];
    for (guint j = 0, jj = 0; j < K; j++)
      if (j != del)
        m->a[(gsize) ii * K1 + jj++] = src->a[(gsize) i * K + j];
    vp_gaussian_copy (&m->gauss[ii], &src->gauss[i]);
    ii++;
  }
  if (!renormalise (m->pi, K1))
    goto fail;
  for (guint i = 0; i < K1; i++)
    if (!renormalise (m->a + (gsize) i * K1, K1))
      goto fail;
  return m;

fail:
  vp_bw_model_free (m);
  return NULL;
}

/* Population covariance of rows idx[0..m) of x (or all rows when idx is NULL). */
static void
covariance_of (const double *x, guint d, const guint *idx, guint m, double *mean, double *cov)
{
  memset (mean, 0, sizeof (double) * d);
  memset (cov, 0, sizeof (double) * d * d);
  for (guint r = 0; r < m; r++) {
    const double *xr = x + (gsize) (idx ? idx[r] : r) * d;

    for (guint i = 0; i < d; i++)
      mean[i] += xr[i];
  }
  for (guint i = 0; i < d; i++)
    mean[i] /= m;
  for (guint r = 0; r < m; r++) {
    const double *xr = x + (gsize) (idx ? idx[r] : r) * d;

    for (guint i = 0; i < d; i++) {
      double ei = xr[i] - mean[i];

      for (guint j = 0; j <= i; j++)
        cov[i * d + j] += ei * (xr[j] - mean[j]);
    }
  }
  for (guint i = 0; i < d; i++)
    for (guint j = 0; j <= i; j++)
      cov[j * d + i] = cov[i * d + j] = cov[i * d + j] / m;
}

VpBwModel *
vp_bw_model_init (const VpBwData *data, guint K, guint32 seed, GError **error)
{
  guint n = vp_bw_data_n_frames (data), d = data->dim;
  const double *x = vp_bw_data_frames (data);
  VpKmeansConfig kc = { .k = K, .restarts = 3, .max_iter = 50, .seed = seed };
  g_autoptr (VpBwModel) m = NULL;
  g_autoptr (GRand) rand = NULL;
  g_autofree double *centres = NULL, *var = NULL, *gmean = NULL, *gcov = NULL, *mean = NULL;
  g_autofree guint *assign = NULL, *idx = NULL;

  if (K == 0 || n < K) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "cannot initialise %u states from %u frames", K, n);
    return NULL;
  }
  var = g_new (double, d);
  vp_bw_data_variance (data, var);
  if (!(var[0] > 0.0) && d == 1) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the training data are constant");
    return NULL;
  }
  {
    double vmax = 0.0;

    for (guint i = 0; i < d; i++)
      vmax = MAX (vmax, var[i]);
    if (!(vmax > 0.0) || !isfinite (vmax)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the training data are constant or not finite");
      return NULL;
    }
  }

  centres = g_new (double, (gsize) K * d);
  assign = g_new (guint, n);
  if (vp_kmeans (x, n, d, &kc, centres, assign) < 0.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "k-means failed");
    return NULL;
  }
  gmean = g_new (double, d);
  gcov = g_new (double, (gsize) d * d);
  mean = g_new (double, d);
  idx = g_new (guint, n);
  covariance_of (x, d, NULL, n, gmean, gcov);

  m = vp_bw_model_new (K, d);
  rand = g_rand_new_with_seed (seed ^ 0x9e3779b9u);
  for (guint j = 0; j < K; j++) {
    VpGaussian *g = &m->gauss[j];
    guint cnt = 0;

    for (guint t = 0; t < n; t++)
      if (assign[t] == j)
        idx[cnt++] = t;
    memcpy (g->mean, centres + (gsize) j * d, sizeof (double) * d);
    if (cnt >= d + 1) {
      covariance_of (x, d, idx, cnt, mean, g->cov);
      for (guint i = 0; i < d; i++)
        g->cov[i * d + i] += INIT_COV_FLOOR * var[i];
    } else {
      memcpy (g->cov, gcov, sizeof (double) * d * d);
      for (guint i = 0; i < d; i++)
        g->cov[i * d + i] += INIT_COV_FLOOR * var[i];
    }
    vp_condition_covariance (g->cov, d, RCOND_MIN);
  }
  for (guint i = 0; i < K; i++) {
    double *row = m->a + (gsize) i * K, s = 0.0;

    m->pi[i] = 1.0 / K;
    for (guint j = 0; j < K; j++) {
      row[j] = g_rand_double (rand);
      s += row[j];
    }
    for (guint j = 0; j < K; j++)
      row[j] = (1.0 - INIT_NOISE) / K + INIT_NOISE * row[j] / s;
  }
  if (!vp_bw_model_prepare (m, error))
    return NULL;
  return g_steal_pointer (&m);
}

/* ---- forward–backward ----------------------------------------------------- */

/* Emissions of the model's states: logb (n × stride) read through map
 * (state → column; NULL = identity). */
typedef struct {
  const double *logb;
  guint stride;
  const guint *map;
} Emis;

static inline double
emis (const Emis *e, gsize t, guint j)
{
  return e->logb[t * e->stride + (e->map != NULL ? e->map[j] : j)];
}

/* Scaled forward pass over frames [t0, t0 + T). With store, alpha and b are
 * T × K and c is T; otherwise alpha is 2K and b is K (rolling) and c may be
 * NULL. Returns ln P(x_t0..) or −∞ if impossible. */
static double
forward_seq (const VpHmm *hmm, const Emis *e, gsize t0, guint T, gboolean store,
             double *alpha, double *b, double *c)
{
  guint K = hmm->n_states;
  double ll = 0.0;

  for (guint t = 0; t < T; t++) {
    double *al = store ? alpha + (gsize) t * K : alpha + (gsize) (t & 1) * K;
    const double *prev = t == 0 ? NULL
        : store ? alpha + (gsize) (t - 1) * K : alpha + (gsize) ((t - 1) & 1) * K;
    double *bt = store ? b + (gsize) t * K : b;
    double mx = -INFINITY, sum = 0.0;

    if (prev == NULL) {
      memcpy (al, hmm->pi, sizeof (double) * K);
    } else {
      memset (al, 0, sizeof (double) * K);
      for (guint i = 0; i < K; i++) {
        double p = prev[i];

        if (p == 0.0)
          continue;
        for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
          al[hmm->col[k]] += p * hmm->val[k];
      }
    }
    for (guint j = 0; j < K; j++)
      if (al[j] > 0.0) {
        double l = emis (e, t0 + t, j);

        if (l > mx)
          mx = l;
      }
    if (!(mx > -INFINITY) || !isfinite (mx))
      return -INFINITY;
    for (guint j = 0; j < K; j++) {
      double bj = al[j] > 0.0 ? exp (emis (e, t0 + t, j) - mx) : 0.0;

      bt[j] = bj;
      al[j] *= bj;
      sum += al[j];
    }
    if (!(sum > 0.0))
      return -INFINITY;
    for (guint j = 0; j < K; j++)
      al[j] /= sum;
    if (c != NULL)
      c[t] = sum;
    ll += log (sum) + mx;
  }
  return ll;
}

/* Backward pass after forward_seq (store): turns alpha into γ and adds the
 * expected transition counts to xi (one per CSR entry). scratch: 3K. */
static double
entropy_of (const double *p, guint n)
{
  double h = 0.0;

  for (guint j = 0; j < n; j++)
    if (p[j] > 0.0)
      h -= p[j] * log (p[j]);
  return h;
}

/* With entropy != NULL, also adds H(S | X) of the sequence: H(γ_1) +
 * Σ_t Σ_i γ_t(i) Σ_j q_ij (−ln q_ij), q_ij = w_ij / β_t(i), w_ij = A_ij B_{t+1}(j)
 * β_{t+1}(j) / c_{t+1} (the posterior path is a Markov chain), and the
 * marginal entropies to *marginal.
 *
 * β is renormalised every frame (to max 1): its scale cancels in γ, ξ and
 * q, while an unnormalised β_t(i) can reach 1/α_t(i) and overflow for
 * states the filter has all but ruled out (peaked emissions). γ_t and ξ_t
 * are therefore normalised by z_t = Σ_i α_t(i) β_t(i). */
static void
backward_seq (const VpHmm *hmm, guint T, double *alpha, const double *b, const double *c,
              double *xi, double *scratch, double *entropy, double *marginal)
{
  guint K = hmm->n_states;
  double *beta = scratch, *beta_next = scratch + K, *bb = scratch + 2 * K;
  double h = 0.0, hm = 0.0;

  for (guint j = 0; j < K; j++)
    beta_next[j] = 1.0;
  for (guint t = T - 1; t > 0; t--) {
    const double *bn = b + (gsize) t * K;
    const double *ap = alpha + (gsize) (t - 1) * K;
    double *gt = alpha + (gsize) t * K, *tmp;
    double z = 0.0, zt = 0.0, bmax = 0.0;

    for (guint j = 0; j < K; j++)
      bb[j] = bn[j] * beta_next[j] / c[t];
    for (guint i = 0; i < K; i++) {
      double sum = 0.0;

      for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
        sum += hmm->val[k] * bb[hmm->col[k]];
      beta[i] = sum;
      z += ap[i] * sum;
      bmax = MAX (bmax, sum);
    }
    for (guint i = 0; i < K; i++) {
      double a = ap[i], sum = beta[i];

      if (a == 0.0 || !(z > 0.0))
        continue;
      for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
        xi[k] += a * (hmm->val[k] * bb[hmm->col[k]]) / z;
      if (entropy != NULL && sum > 0.0) {
        double hr = 0.0;

        for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++) {
          double q = hmm->val[k] * bb[hmm->col[k]] / sum;

          if (q > 0.0)           /* may underflow: its term is then < 1e-300 */
            hr -= q * log (q);
        }
        h += a * sum / z * hr;
      }
    }
    /* γ_t = α_t ⊙ β_t / z_t */
    for (guint j = 0; j < K; j++)
      zt += gt[j] * beta_next[j];
    for (guint j = 0; j < K; j++)
      gt[j] = zt > 0.0 ? gt[j] * beta_next[j] / zt : 0.0;
    if (marginal != NULL)
      hm += entropy_of (gt, K);
    if (bmax > 0.0)
      for (guint i = 0; i < K; i++)
        beta[i] /= bmax;
    tmp = beta_next;
    beta_next = beta;
    beta = tmp;
  }
  {
    double z0 = 0.0;

    for (guint j = 0; j < K; j++)
      z0 += alpha[j] * beta_next[j];
    for (guint j = 0; j < K; j++)
      alpha[j] = z0 > 0.0 ? alpha[j] * beta_next[j] / z0 : 0.0;
  }
  if (entropy != NULL)
    *entropy += h + entropy_of (alpha, K);
  if (marginal != NULL)
    *marginal += hm + entropy_of (alpha, K);
}

static void
stats_alloc (VpBwStats *st, guint K, guint n)
{
  if (st->gamma != NULL && st->n_states == K && st->n_frames == n) {
    /* same shape: reuse (γ is overwritten, the sums are zeroed) */
    memset (st->xi, 0, sizeof (double) * MAX ((gsize) K * K, 1));
    memset (st->start, 0, sizeof (double) * MAX (K, 1));
    memset (st->occ, 0, sizeof (double) * MAX (K, 1));
    st->loglik = 0.0;
    return;
  }
  vp_bw_stats_clear (st);
  st->n_states = K;
  st->n_frames = n;
  st->gamma = g_new (double, MAX ((gsize) n * K, 1));
  st->xi = g_new0 (double, MAX ((gsize) K * K, 1));
  st->start = g_new0 (double, MAX (K, 1));
  st->occ = g_new0 (double, MAX (K, 1));
}

void
vp_bw_stats_clear (VpBwStats *st)
{
  g_clear_pointer (&st->gamma, g_free);
  g_clear_pointer (&st->xi, g_free);
  g_clear_pointer (&st->start, g_free);
  g_clear_pointer (&st->occ, g_free);
  st->n_states = st->n_frames = 0;
  st->loglik = 0.0;
}

/* E-step with the emissions e. */
static gboolean
estep_emis (const VpHmm *hmm, const VpBwData *data, const Emis *e, gboolean with_entropy,
            VpBwStats *st, GError **error)
{
  guint K = hmm->n_states, n = vp_bw_data_n_frames (data), S = vp_bw_data_n_sequences (data);
  guint tmax = 0, nnz = vp_hmm_nnz (hmm);
  g_autofree double *b = NULL, *c = NULL, *xi = NULL, *scratch = NULL;

  stats_alloc (st, K, n);
  st->path_entropy = with_entropy ? 0.0 : NAN;
  st->marginal_entropy = with_entropy ? 0.0 : NAN;
  for (guint s = 0; s < S; s++)
    tmax = MAX (tmax, vp_bw_data_seq_length (data, s));
  b = g_new (double, (gsize) tmax * K);
  c = g_new (double, tmax);
  xi = g_new0 (double, MAX (nnz, 1));
  scratch = g_new (double, 3 * (gsize) K);

  for (guint s = 0; s < S; s++) {
    guint t0 = vp_bw_data_seq_start (data, s), T = vp_bw_data_seq_length (data, s);
    double *gam = st->gamma + (gsize) t0 * K;
    double ll = forward_seq (hmm, e, t0, T, TRUE, gam, b, c);

    if (!(ll > -INFINITY)) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
          "training sequence %u is impossible under the model", s);
      return FALSE;
    }
    st->loglik += ll;
    backward_seq (hmm, T, gam, b, c, xi, scratch,
        with_entropy ? &st->path_entropy : NULL, with_entropy ? &st->marginal_entropy : NULL);
    for (guint j = 0; j < K; j++)
      st->start[j] += gam[j];
  }
  for (guint t = 0; t < n; t++)
    for (guint j = 0; j < K; j++)
      st->occ[j] += st->gamma[(gsize) t * K + j];
  for (guint i = 0; i < K; i++)
    for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
      st->xi[(gsize) i * K + hmm->col[k]] = xi[k];
  return TRUE;
}

/* Emissions of every state for every frame: out n × K (frame-major).
 * ln b_j(x) = c_j − ½‖L_j⁻¹(x − μ_j)‖² evaluated for all states at once as
 * one GEMM per block of frames, Z = X̃ [L_1⁻¹ … L_K⁻¹]ᵀ, minus L_j⁻¹ μ̃_j,
 * with frames and means centred on the data mean x̄ (no cancellation
 * between large offsets). */
#define EMIS_BLOCK 64

static void
compute_logb (const VpBwModel *m, const VpBwData *data, const double *xbar, double *out)
{
  guint K = m->n_states, D = m->dim, KD = K * D, n = vp_bw_data_n_frames (data);
  const double *x = vp_bw_data_frames (data);
  g_autofree double *W = g_new (double, (gsize) KD * D);
  g_autofree double *off = g_new (double, KD), *c = g_new (double, K);
  g_autofree double *blk = g_new (double, (gsize) EMIS_BLOCK * D);
  g_autofree double *Z = g_new (double, (gsize) EMIS_BLOCK * KD);

  for (guint k = 0; k < K; k++) {
    const VpGaussian *g = &m->gauss[k];
    double *Wk = W + (gsize) k * D * D;

    memcpy (Wk, g->chol, sizeof (double) * D * D);
    LAPACKE_dtrtri (LAPACK_ROW_MAJOR, 'L', 'N', (lapack_int) D, Wk, (lapack_int) D);
    for (guint i = 0; i < D; i++) {
      double acc = 0.0;

      for (guint j = 0; j < D; j++)
        Wk[i * D + j] = j <= i ? Wk[i * D + j] : 0.0;
      for (guint j = 0; j <= i; j++)
        acc += Wk[i * D + j] * (g->mean[j] - xbar[j]);
      off[k * D + i] = acc;
    }
    c[k] = g->log_norm;
  }
  for (guint t0 = 0; t0 < n; t0 += EMIS_BLOCK) {
    guint B = MIN (EMIS_BLOCK, n - t0);

    for (guint t = 0; t < B; t++)
      for (guint i = 0; i < D; i++)
        blk[t * D + i] = x[(gsize) (t0 + t) * D + i] - xbar[i];
    cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) B, (int) KD, (int) D, 1.0, blk,
        (int) D, W, (int) D, 0.0, Z, (int) KD);
    for (guint t = 0; t < B; t++) {
      const double *zt = Z + (gsize) t * KD;
      double *o = out + (gsize) (t0 + t) * K;

      for (guint k = 0; k < K; k++) {
        const double *zk = zt + (gsize) k * D, *ok = off + (gsize) k * D;
        double q = 0.0;

        for (guint i = 0; i < D; i++) {
          double e = zk[i] - ok[i];

          q += e * e;
        }
        o[k] = c[k] - 0.5 * q;
      }
    }
  }
}

/* Mean of all frames (D). */
static void
data_mean (const VpBwData *data, double *mean)
{
  guint n = vp_bw_data_n_frames (data), D = data->dim;
  const double *x = vp_bw_data_frames (data);

  memset (mean, 0, sizeof (double) * D);
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < D; i++)
      mean[i] += x[(gsize) t * D + i];
  for (guint i = 0; i < D; i++)
    mean[i] /= MAX (n, 1);
}

gboolean
vp_bw_estep (const VpBwModel *m, const VpBwData *data, VpBwStats *st, GError **error)
{
  guint n = vp_bw_data_n_frames (data), K = m->n_states;
  g_autofree double *logb = g_new (double, MAX ((gsize) n * K, 1));
  g_autofree double *xbar = g_new (double, data->dim);
  VpHmm *hmm;
  Emis e = { logb, K, NULL };
  gboolean ok;

  g_return_val_if_fail (m->dim == data->dim, FALSE);
  hmm = vp_bw_model_to_hmm (m, error);
  if (hmm == NULL)
    return FALSE;
  data_mean (data, xbar);
  compute_logb (m, data, xbar, logb);
  ok = estep_emis (hmm, data, &e, TRUE, st, error);
  vp_hmm_free (hmm);
  return ok;
}

/* ---- priors ---------------------------------------------------------------- */

static double
gauss_term (const VpGaussian *g, double z, double eps, const double *var, double *scratch)
{
  guint d = g->dim;
  double t = -z * vp_gaussian_entropy (d, vp_cholesky_logdet (g->chol, d));

  if (eps != 0.0 && var != NULL) {
    double tr = 0.0;

    vp_cholesky_inverse (g->chol, d, scratch);
    for (guint i = 0; i < d; i++)
      tr += var[i] * scratch[i * d + i];
    t -= 0.5 * eps * tr;
  }
  return t;
}

static double
trans_prior (const VpBwModel *m, double z)
{
  double s;

  if (z == 0.0)
    return 0.0;
  s = vp_neg_entropy (m->pi, m->n_states);
  for (guint i = 0; i < m->n_states; i++)
    s += vp_neg_entropy (m->a + (gsize) i * m->n_states, m->n_states);
  return z * s;
}

double
vp_bw_log_prior (const VpBwModel *m, double z, double eps, const double *var)
{
  g_autofree double *scratch = g_new (double, (gsize) m->dim * m->dim);
  double lp = trans_prior (m, z);

  for (guint j = 0; j < m->n_states; j++)
    lp += gauss_term (&m->gauss[j], z, eps, var, scratch);
  return lp;
}

/* ---- M-step ---------------------------------------------------------------- */

typedef struct {
  const VpBwData    *data;
  const VpBwConfig  *cfg;
  guint              n, d;
  double             min_occ;
  double            *var;     /* d */
  double            *logb;    /* n × K0: emissions of the model right after the M-step */
  guint              stride;  /* columns of logb (states of that model) */
  double            *gterm;   /* per logb column: Gaussian prior term */
  guint             *cols;    /* current state → logb column */
  double            *sums;    /* K0 × d */
  double            *w;       /* n × d weighted centred rows */
  double            *scatter; /* d × d */
  double            *fw;      /* 3 K0 forward scratch */
  double            *mu;      /* d */
  double            *xbar;    /* d: data mean (centre of the emission GEMMs) */
} Ctx;

/* Zeroes probabilities below FLUSH_PROB (keeping the largest) and renormalises. */
static void
flush_tiny (double *p, guint n)
{
  gboolean any = FALSE;
  guint big = 0;

  for (guint i = 0; i < n; i++) {
    if (p[i] > p[big])
      big = i;
    if (p[i] > 0.0 && p[i] < FLUSH_PROB)
      any = TRUE;
  }
  if (!any)
    return;
  for (guint i = 0; i < n; i++)
    if (i != big && p[i] < FLUSH_PROB)
      p[i] = 0.0;
  renormalise (p, n);
}

static void
mstep (Ctx *ctx, VpBwModel *m, const VpBwStats *st, double z)
{
  guint K = m->n_states, d = ctx->d, n = ctx->n;
  const double *x = vp_bw_data_frames (ctx->data);
  g_autofree double *row = g_new (double, K);

  /* π and the rows of A: zeros in the support give zero evidence and stay zero */
  {
    double s = 0.0;

    for (guint j = 0; j < K; j++)
      s += st->start[j];
    if (s > 0.0) {
      for (guint j = 0; j < K; j++)
        row[j] = m->pi[j] > 0.0 ? st->start[j] : 0.0;
      vp_entropic_map (row, K, z, m->pi);
      flush_tiny (m->pi, K);
    }
  }
  for (guint i = 0; i < K; i++) {
    const double *xi = st->xi + (gsize) i * K;
    double *ai = m->a + (gsize) i * K, s = 0.0;

    for (guint j = 0; j < K; j++) {
      row[j] = ai[j] > 0.0 ? xi[j] : 0.0;
      s += row[j];
    }
    if (s > 0.0) {
      vp_entropic_map (row, K, z, ai);
      flush_tiny (ai, K);
    }
  }

  /* Gaussians: μ from Γᵀ X, scatter about μ by a weighted syrk */
  cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) K, (int) d, (int) n, 1.0,
      st->gamma, (int) K, x, (int) d, 0.0, ctx->sums, (int) d);
  for (guint j = 0; j < K; j++) {
    VpGaussian *g = &m->gauss[j];
    double N = st->occ[j], *mu = ctx->mu;
    guint rows = 0;
    g_autoptr (GError) err = NULL;
    g_autofree double *old_mean = NULL, *old_cov = NULL;

    if (!(N >= ctx->min_occ))
      continue;                       /* extinct: keep (generalised EM) */
    for (guint i = 0; i < d; i++)
      mu[i] = ctx->sums[(gsize) j * d + i] / N;
    for (guint t = 0; t < n; t++) {
      double gt = st->gamma[(gsize) t * K + j], sg;
      const double *xt = x + (gsize) t * d;
      double *wr;

      if (!(gt > GAMMA_EPS))
        continue;
      sg = sqrt (gt);
      wr = ctx->w + (gsize) rows++ * d;
      for (guint i = 0; i < d; i++)
        wr[i] = sg * (xt[i] - mu[i]);
    }
    cblas_dsyrk (CblasRowMajor, CblasLower, CblasTrans, (int) d, (int) rows, 1.0, ctx->w,
        (int) d, 0.0, ctx->scatter, (int) d);
    for (guint i = 0; i < d; i++)
      for (guint k = 0; k < i; k++)
        ctx->scatter[k * d + i] = ctx->scatter[i * d + k];

    old_mean = g_memdup2 (g->mean, sizeof (double) * d);
    old_cov = g_memdup2 (g->cov, sizeof (double) * d * d);
    memcpy (g->mean, mu, sizeof (double) * d);
    if (!vp_entropic_gaussian_cov (ctx->scatter, N, z, d, ctx->cfg->cov_prior, ctx->var, g->cov))
      memcpy (g->cov, old_cov, sizeof (double) * d * d);
    vp_condition_covariance (g->cov, d, RCOND_MIN);
    if (!vp_gaussian_prepare (g, &err)) {
      /* cannot happen with a positive floor; keep the old density */
      memcpy (g->mean, old_mean, sizeof (double) * d);
      memcpy (g->cov, old_cov, sizeof (double) * d * d);
      vp_gaussian_prepare (g, NULL);
    }
  }
}

/* Emissions and Gaussian prior terms of m (right after an M-step); resets the column map. */
static void
refresh_emissions (Ctx *ctx, const VpBwModel *m, double z)
{
  g_autofree double *scratch = g_new (double, (gsize) ctx->d * ctx->d);

  compute_logb (m, ctx->data, ctx->xbar, ctx->logb);
  ctx->stride = m->n_states;
  for (guint j = 0; j < m->n_states; j++) {
    ctx->cols[j] = j;
    ctx->gterm[j] = gauss_term (&m->gauss[j], z, ctx->cfg->cov_prior, ctx->var, scratch);
  }
}

/* Exact log posterior of m whose states use the logb columns map. */
static double
eval_post (Ctx *ctx, const VpBwModel *m, const guint *map, double z)
{
  VpHmm *hmm = vp_bw_model_to_hmm (m, NULL);
  Emis e = { ctx->logb, ctx->stride, map };
  double ll = 0.0, lp;
  guint S = vp_bw_data_n_sequences (ctx->data);

  if (hmm == NULL)
    return -INFINITY;
  for (guint s = 0; s < S && ll > -INFINITY; s++)
    ll += forward_seq (hmm, &e, vp_bw_data_seq_start (ctx->data, s),
        vp_bw_data_seq_length (ctx->data, s), FALSE, ctx->fw, ctx->fw + 2 * m->n_states, NULL);
  vp_hmm_free (hmm);
  if (!(ll > -INFINITY))
    return -INFINITY;
  lp = trans_prior (m, z);
  for (guint j = 0; j < m->n_states; j++)
    lp += ctx->gterm[map[j]];
  return ll + lp;
}

/* ---- structural moves ------------------------------------------------------ */

typedef struct {
  guint  row;    /* K = π */
  guint  col;
  double grad;
} Cand;

static int
cand_cmp (const void *pa, const void *pb)
{
  const Cand *a = pa, *b = pb;

  if (a->grad != b->grad)
    return a->grad < b->grad ? -1 : 1;
  if (a->row != b->row)
    return a->row < b->row ? -1 : 1;
  return (a->col > b->col) - (a->col < b->col);
}

/* Trimming candidates in one probability vector p (new) with evidence w and
 * the E-step values old; never all of the support (the largest stays). */
static void
trim_candidates (GArray *cands, guint row, const double *p, const double *w, const double *old,
                 guint K, double z)
{
  guint first = cands->len, support = 0, keep = 0;

  for (guint j = 0; j < K; j++) {
    if (!(p[j] > 0.0))
      continue;
    support++;
    if (p[j] > p[keep] || !(p[keep] > 0.0))
      keep = j;
  }
  for (guint j = 0; j < K; j++) {
    double grad;

    if (!(p[j] > 0.0))
      continue;
    grad = old[j] > 0.0 ? w[j] / old[j] : 0.0;
    if (vp_entropic_trim_test (p[j], grad, z)) {
      Cand c = { row, j, grad };

      g_array_append_val (cands, c);
    }
  }
  if (cands->len - first == support) {
    for (guint k = first; k < cands->len; k++)
      if (g_array_index (cands, Cand, k).col == keep) {
        g_array_remove_index (cands, k);
        break;
      }
  }
}

static VpBwModel *
apply_trims (const VpBwModel *m, const Cand *c, guint n)
{
  VpBwModel *t = vp_bw_model_copy (m);
  guint K = m->n_states;

  for (guint k = 0; k < n; k++) {
    if (c[k].row == K)
      t->pi[c[k].col] = 0.0;
    else
      t->a[(gsize) c[k].row * K + c[k].col] = 0.0;
  }
  renormalise (t->pi, K);
  for (guint i = 0; i < K; i++)
    renormalise (t->a + (gsize) i * K, K);
  return t;
}

/* Trims as many of the least supported candidates as the posterior allows
 * (all, then the first half, quarter, …). Returns the number trimmed. */
static guint
try_trims (Ctx *ctx, VpBwModel **m, const VpBwStats *st, const VpBwModel *old, double z,
           double *post)
{
  guint K = (*m)->n_states;
  g_autoptr (GArray) cands = g_array_new (FALSE, FALSE, sizeof (Cand));

  for (guint i = 0; i < K; i++)
    trim_candidates (cands, i, (*m)->a + (gsize) i * K, st->xi + (gsize) i * K,
        old->a + (gsize) i * K, K, z);
  trim_candidates (cands, K, (*m)->pi, st->start, old->pi, K, z);
  if (cands->len == 0)
    return 0;
  qsort (cands->data, cands->len, sizeof (Cand), cand_cmp);
  for (guint len = cands->len; len >= 1; len /= 2) {
    VpBwModel *t = apply_trims (*m, (const Cand *) cands->data, len);
    double p = eval_post (ctx, t, ctx->cols, z);

    if (p >= *post) {
      vp_bw_model_free (*m);
      *m = t;
      *post = p;
      return len;
    }
    vp_bw_model_free (t);
  }
  return 0;
}

/* Deletes the states del[0..n) (current indices, ascending) if the posterior
 * does not drop (strict: only if it rises). */
static gboolean
try_delete (Ctx *ctx, VpBwModel **m, const guint *del, guint n, double z, gboolean strict,
            double *post)
{
  VpBwModel *t = vp_bw_model_copy (*m);
  guint K = (*m)->n_states;
  g_autofree guint *map = g_memdup2 (ctx->cols, sizeof (guint) * K);
  guint kk = K;
  double p;

  if (n == 0 || n >= K) {
    vp_bw_model_free (t);
    return FALSE;
  }
  for (guint r = n; r-- > 0;) {
    VpBwModel *u = vp_bw_model_without_state (t, del[r]);

    vp_bw_model_free (t);
    if (u == NULL)
      return FALSE;
    t = u;
    memmove (map + del[r], map + del[r] + 1, sizeof (guint) * (kk - del[r] - 1));
    kk--;
  }
  p = eval_post (ctx, t, map, z);
  if (strict ? p > *post : p >= *post) {
    vp_bw_model_free (*m);
    *m = t;
    memcpy (ctx->cols, map, sizeof (guint) * kk);
    *post = p;
    return TRUE;
  }
  vp_bw_model_free (t);
  return FALSE;
}

static int
occ_cmp (const void *pa, const void *pb, gpointer user_data)
{
  const double *occ = user_data;
  guint a = *(const guint *) pa, b = *(const guint *) pb;

  if (occ[a] != occ[b])
    return occ[a] < occ[b] ? -1 : 1;
  return (a > b) - (a < b);
}

static int
guint_cmp (const void *pa, const void *pb)
{
  guint a = *(const guint *) pa, b = *(const guint *) pb;

  return (a > b) - (a < b);
}

/* Extinct and unreachable states. occ: occupancy per current state
 * (the M-step's E-step; no state has been deleted yet). Returns the number deleted. */
static guint
try_deletions (Ctx *ctx, VpBwModel **m, const double *occ_in, double z, double *post)
{
  guint K = (*m)->n_states, deleted = 0, n_dead = 0;
  g_autofree guint *order = g_new (guint, K);
  g_autofree guint *dead = g_new (guint, K);
  g_autofree double *occ = g_memdup2 (occ_in, sizeof (double) * K);

  for (guint j = 0; j < K; j++)
    order[j] = j;
  g_qsort_with_data (order, (gint) K, sizeof (guint), occ_cmp, occ);

  /* extinct: all together, else one at a time (the two emptiest) */
  for (guint r = 0; r < K; r++)
    if (occ[order[r]] < ctx->min_occ)
      dead[n_dead++] = order[r];
  if (n_dead > 0) {
    g_autofree guint *sorted = g_memdup2 (dead, sizeof (guint) * n_dead);

    qsort (sorted, n_dead, sizeof (guint), guint_cmp);
    if (try_delete (ctx, m, sorted, n_dead, z, FALSE, post)) {
      deleted += n_dead;
    } else {
      for (guint r = 0; r < MIN (n_dead, 2); r++) {
        /* indices shift as states go: find dead[r]'s current index */
        guint cur = G_MAXUINT, one;

        for (guint j = 0; j < (*m)->n_states; j++)
          if (ctx->cols[j] == dead[r])
            cur = j;
        if (cur == G_MAXUINT)
          continue;
        one = cur;
        if (try_delete (ctx, m, &one, 1, z, FALSE, post))
          deleted++;
      }
    }
  }

  /* unreachable: π_j = 0 and no transition into j from another state */
  {
    guint Kc = (*m)->n_states, n_un = 0;
    g_autofree guint *un = g_new (guint, Kc);

    for (guint j = 0; j < Kc; j++) {
      gboolean reach = (*m)->pi[j] > 0.0;

      for (guint i = 0; i < Kc && !reach; i++)
        reach = i != j && (*m)->a[(gsize) i * Kc + j] > 0.0;
      if (!reach)
        un[n_un++] = j;
    }
    if (n_un > 0 && try_delete (ctx, m, un, n_un, z, FALSE, post))
      deleted += n_un;
  }

  return deleted;
}

/* ---- training -------------------------------------------------------------- */

void
vp_bw_config_init (VpBwConfig *cfg, double z)
{
  *cfg = (VpBwConfig) {
    .z = z,
    .trim = TRUE,
    .delete_states = TRUE,
    .anneal = FALSE,
    .max_iterations = 100,
    .tolerance = 1e-4,
    .min_occupancy = 0.0,
    .cov_prior = 1e-3,
    .pinch_trials = 4,
    .refit_iterations = 30,
  };
}

void
vp_bw_result_clear (VpBwResult *r)
{
  if (r == NULL)
    return;
  g_clear_pointer (&r->log_posterior, g_array_unref);
  g_clear_pointer (&r->log_likelihood, g_array_unref);
  vp_bw_stats_clear (&r->stats);
}

static double
schedule_z (const VpBwConfig *cfg, guint k)
{
  double T = 2.0;

  if (!cfg->anneal)
    return cfg->z;
  for (guint i = 0; i < k; i++) {
    T *= 0.7;
    if (T < 0.01)
      return cfg->z;
  }
  return cfg->z - T;
}

/* E-step of m with the context's emissions and column map; returns the log posterior. */
static gboolean
ctx_estep (Ctx *ctx, const VpBwModel *m, double z, VpBwStats *st, double *post, GError **error)
{
  VpHmm *hmm = vp_bw_model_to_hmm (m, error);
  Emis e = { ctx->logb, ctx->stride, ctx->cols };
  double lp;
  gboolean ok;

  if (hmm == NULL)
    return FALSE;
  ok = estep_emis (hmm, ctx->data, &e, FALSE, st, error);
  vp_hmm_free (hmm);
  if (!ok)
    return FALSE;
  lp = trans_prior (m, z);
  for (guint j = 0; j < m->n_states; j++)
    lp += ctx->gterm[ctx->cols[j]];
  *post = st->loglik + lp;
  return TRUE;
}

static void
stats_swap (VpBwStats *a, VpBwStats *b)
{
  VpBwStats t = *a;

  *a = *b;
  *b = t;
}

/* One run of EM epochs: the main training or a trial refit. */
typedef struct {
  VpBwProgressFunc func;
  gpointer         user_data;
  GArray          *hist_post, *hist_ll;  /* NULL for a trial */
  guint            iteration;            /* epochs so far (all runs), for progress */
  guint            sched;                /* annealing epochs so far */
  gboolean         trial;
  guint            trimmed, deleted;     /* accepted in this run */
} Run;

/* Epochs on *mp, whose E-step is *st with log posterior *post (at exponent
 * *z_prev), until convergence or max_epochs. anneal: follow the schedule.
 * FALSE on an error or cancellation (*mp stays a valid model). */
static gboolean
em_epochs (Ctx *ctx, Run *run, VpBwModel **mp, VpBwStats *st, VpBwStats *st_prev,
           double *post, double *z_prev, guint max_epochs, gboolean anneal, guint *epochs,
           gboolean *converged, GError **error)
{
  const VpBwConfig *cfg = ctx->cfg;
  double post_first = *post;

  *converged = FALSE;
  *epochs = 0;
  for (guint e = 0; e < max_epochs; e++) {
    double z = anneal ? schedule_z (cfg, run->sched + 1) : cfg->z, base, post_new;
    VpBwModel *prev = vp_bw_model_copy (*mp);
    guint trimmed = 0, deleted = 0;

    mstep (ctx, *mp, st, z);
    refresh_emissions (ctx, *mp, z);
    if ((cfg->trim && z > 0.0) || cfg->delete_states) {
      base = eval_post (ctx, *mp, ctx->cols, z);
      if (cfg->trim && z > 0.0)
        trimmed = try_trims (ctx, mp, st, prev, z, &base);
      if (cfg->delete_states && (*mp)->n_states > 1)
        deleted = try_deletions (ctx, mp, st->occ, z, &base);
    }
    stats_swap (st, st_prev);
    if (!ctx_estep (ctx, *mp, z, st, &post_new, error)) {
      /* cannot happen for an accepted model; fall back to the previous one */
      vp_bw_model_free (*mp);
      *mp = prev;
      stats_swap (st, st_prev);
      return FALSE;
    }
    if (z == *z_prev && post_new < *post - 1e-9 * MAX (1.0, fabs (*post))) {
      /* a decrease beyond rounding: keep the previous model and stop */
      g_debug ("log posterior decreased from %.12g to %.12g; stopping", *post, post_new);
      vp_bw_model_free (*mp);
      *mp = prev;
      stats_swap (st, st_prev);
      refresh_emissions (ctx, *mp, z);
      return TRUE;
    }
    vp_bw_model_free (prev);
    if (anneal)
      run->sched++;
    run->iteration++;
    (*epochs)++;
    run->trimmed += trimmed;
    run->deleted += deleted;
    if (run->hist_post != NULL) {
      g_array_append_val (run->hist_post, post_new);
      g_array_append_val (run->hist_ll, st->loglik);
    }
    if (run->func != NULL) {
      VpBwProgress p = { run->iteration, (*mp)->n_states, z, post_new, st->loglik, trimmed,
          deleted, run->trial };

      if (!run->func (&p, run->user_data)) {
        *post = post_new;
        *z_prev = z;
        g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "cancelled");
        return FALSE;
      }
    }
    if (z != *z_prev) {
      post_first = post_new;      /* the objective changed: restart the criterion */
    } else if (trimmed == 0 && deleted == 0
        && fabs (post_new - *post) <= cfg->tolerance * fabs (post_new - post_first)) {
      *post = post_new;
      *converged = TRUE;
      return TRUE;
    }
    *post = post_new;
    *z_prev = z;
  }
  return TRUE;
}

gboolean
vp_bw_train (VpBwModel **model, const VpBwData *data, const VpBwConfig *cfg,
             VpBwProgressFunc func, gpointer user_data, VpBwResult *result, GError **error)
{
  VpBwModel *m = *model;
  guint K0 = m->n_states, d = data->dim, n = vp_bw_data_n_frames (data), epochs = 0;
  Ctx ctx = { 0 };
  VpBwStats st = { 0 }, st_prev = { 0 };
  Run run = { func, user_data, NULL, NULL, 0, 0, FALSE, 0, 0 };
  double post, z_prev;
  gboolean ok = FALSE, converged = FALSE;
  guint pinch_deleted = 0;

  g_return_val_if_fail (m->dim == d && n > 0, FALSE);
  run.hist_post = g_array_new (FALSE, FALSE, sizeof (double));
  run.hist_ll = g_array_new (FALSE, FALSE, sizeof (double));
  ctx.data = data;
  ctx.cfg = cfg;
  ctx.n = n;
  ctx.d = d;
  ctx.min_occ = cfg->min_occupancy > 0.0 ? cfg->min_occupancy : d + 1.0;
  ctx.var = g_new (double, d);
  vp_bw_data_variance (data, ctx.var);
  ctx.logb = g_new (double, (gsize) n * K0);
  ctx.gterm = g_new (double, K0);
  ctx.cols = g_new (guint, K0);
  ctx.sums = g_new (double, (gsize) K0 * d);
  ctx.w = g_new (double, (gsize) n * d);
  ctx.scatter = g_new (double, (gsize) d * d);
  ctx.fw = g_new (double, 3 * (gsize) K0);
  ctx.mu = g_new (double, d);
  ctx.xbar = g_new (double, d);
  data_mean (data, ctx.xbar);

  z_prev = schedule_z (cfg, 0);
  refresh_emissions (&ctx, m, z_prev);
  if (!ctx_estep (&ctx, m, z_prev, &st, &post, error))
    goto out;
  g_array_append_val (run.hist_post, post);
  g_array_append_val (run.hist_ll, st.loglik);
  if (func != NULL) {
    VpBwProgress p = { 0, m->n_states, z_prev, post, st.loglik, 0, 0, FALSE };

    if (!func (&p, user_data)) {
      g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "cancelled");
      goto out;
    }
  }

  if (!em_epochs (&ctx, &run, &m, &st, &st_prev, &post, &z_prev, cfg->max_iterations, TRUE,
          &epochs, &converged, error))
    goto out;

  /* Extinction trials (§1.4 c): delete the least occupied state, let EM
   * re-converge from there, keep the smaller model only if its log
   * posterior beats the current one. Only with the final exponent. */
  if (cfg->delete_states && cfg->z > 0.0 && z_prev == cfg->z && cfg->pinch_trials > 0) {
    guint fails = 0, tried = 0;

    while (fails < cfg->pinch_trials && m->n_states > 1 && tried < K0) {
      guint K = m->n_states, cand, tr_epochs;
      g_autofree guint *order = g_new (guint, K);
      g_autofree guint *saved_cols = g_memdup2 (ctx.cols, sizeof (guint) * K);
      VpBwModel *trial;
      VpBwStats tst = { 0 }, tst_prev = { 0 };
      Run trun = { func, user_data, NULL, NULL, run.iteration, run.sched, TRUE, 0, 0 };
      double tpost, tz = cfg->z;
      gboolean tconv, tok;
      GError *terr = NULL;

      for (guint j = 0; j < K; j++)
        order[j] = j;
      g_qsort_with_data (order, (gint) K, sizeof (guint), occ_cmp, st.occ);
      if (fails >= K)
        break;
      cand = order[fails];
      tried++;
      trial = vp_bw_model_without_state (m, cand);
      if (trial == NULL) {
        fails++;
        continue;
      }
      memmove (ctx.cols + cand, ctx.cols + cand + 1, sizeof (guint) * (K - cand - 1));
      tok = ctx_estep (&ctx, trial, tz, &tst, &tpost, &terr)
          && em_epochs (&ctx, &trun, &trial, &tst, &tst_prev, &tpost, &tz,
              cfg->refit_iterations, FALSE, &tr_epochs, &tconv, &terr);
      run.iteration = trun.iteration;
      if (!tok && g_error_matches (terr, VP_ERROR, VP_ERROR_FAILED)) {
        /* cancelled */
        g_propagate_error (error, terr);
        vp_bw_model_free (trial);
        vp_bw_stats_clear (&tst);
        vp_bw_stats_clear (&tst_prev);
        refresh_emissions (&ctx, m, cfg->z);
        goto out;
      }
      g_clear_error (&terr);
      if (tok && tpost > post) {
        vp_bw_model_free (m);
        m = trial;
        stats_swap (&st, &tst);
        post = tpost;
        g_array_append_val (run.hist_post, post);
        g_array_append_val (run.hist_ll, st.loglik);
        run.trimmed += trun.trimmed;
        run.deleted += trun.deleted + 1;
        pinch_deleted++;
        fails = 0;
      } else {
        vp_bw_model_free (trial);
        memcpy (ctx.cols, saved_cols, sizeof (guint) * K);
        refresh_emissions (&ctx, m, cfg->z);
        fails++;
      }
      vp_bw_stats_clear (&tst);
      vp_bw_stats_clear (&tst_prev);
    }
  }
  ok = TRUE;

out:
  *model = m;
  if (result != NULL) {
    vp_bw_result_clear (result);
    result->log_posterior = run.hist_post;
    result->log_likelihood = run.hist_ll;
    result->states_initial = K0;
    result->states_final = m->n_states;
    result->iterations = run.iteration;
    result->transitions_trimmed = run.trimmed;
    result->states_deleted = run.deleted;
    result->states_pinched = pinch_deleted;
    result->converged = converged;
    result->stats = st;
  } else {
    g_array_unref (run.hist_post);
    g_array_unref (run.hist_ll);
    vp_bw_stats_clear (&st);
  }
  vp_bw_stats_clear (&st_prev);
  g_free (ctx.var);
  g_free (ctx.logb);
  g_free (ctx.gterm);
  g_free (ctx.cols);
  g_free (ctx.sums);
  g_free (ctx.w);
  g_free (ctx.scatter);
  g_free (ctx.fw);
  g_free (ctx.mu);
  g_free (ctx.xbar);
  return ok;
}
