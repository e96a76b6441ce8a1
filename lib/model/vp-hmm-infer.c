/* voicepuppet — HMM inference (ALGORITHMS §2): log-domain Viterbi, scaled
 * forward–backward with the exact path entropy, perplexity, stationary
 * distribution, sampling.
 *
 * Every loop walks the CSR rows of A, so a sequence costs O(T·nnz); absent
 * transitions are never touched. Nothing here keeps state between calls.
 *
 * Scaling detail: the per-frame shift m_t (§2.1) is the max of ln b over the
 * states the prediction α_{t−1}A actually reaches, not over all states. With
 * the plain max, a frame whose best state is unreachable could underflow c_t
 * to 0 although the sequence is possible; restricted to the support, the
 * best reachable state has B = 1, so c_t ≥ its predicted mass > 0. */
#include "vp-hmm.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"

/* NaN and +∞ become −∞ (documented in vp-hmm.h). */
static inline double
clean_logb (double x)
{
  return x < INFINITY ? x : -INFINITY;
}

/* Index of the largest entry, lowest index on ties (and 0 if all are −∞). */
static guint
argmax (const double *x, guint n)
{
  guint best = 0;

  for (guint j = 1; j < n; j++)
    if (x[j] > x[best])
      best = j;
  return best;
}

void
vp_hmm_viterbi_step (const VpHmm *hmm, const double *delta_prev, const double *logb_t,
                     double *delta, guint *psi)
{
  guint K = hmm->n_states;

  if (delta_prev == NULL) {
    for (guint j = 0; j < K; j++) {
      delta[j] = hmm->log_pi[j] + clean_logb (logb_t[j]);
      if (psi != NULL)
        psi[j] = 0;
    }
    return;
  }
  for (guint j = 0; j < K; j++) {
    delta[j] = -INFINITY;
    if (psi != NULL)
      psi[j] = 0;
  }
  /* Rows in ascending i with a strict '>' keep the lowest predecessor on ties. */
  for (guint i = 0; i < K; i++) {
    double d = delta_prev[i];

    if (d == -INFINITY)
      continue;
    for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++) {
      double v = d + hmm->log_val[k];
      guint j = hmm->col[k];

      if (v > delta[j]) {
        delta[j] = v;
        if (psi != NULL)
          psi[j] = i;
      }
    }
  }
  for (guint j = 0; j < K; j++)
    delta[j] += clean_logb (logb_t[j]);
}

double
vp_hmm_viterbi (const VpHmm *hmm, const double *logb, guint T, guint *path)
{
  guint K, best;
  double score, *buf, *prev, *cur;
  guint *psi;

  g_return_val_if_fail (hmm != NULL && hmm->log_pi != NULL, -INFINITY);
  if (T == 0)
    return 0.0;
  g_return_val_if_fail (logb != NULL && path != NULL, -INFINITY);

  K = hmm->n_states;
  psi = g_new (guint, (gsize) T * K);
  buf = g_new (double, 2 * (gsize) K);
  prev = buf;
  cur = buf + K;

  vp_hmm_viterbi_step (hmm, NULL, logb, cur, psi);
  for (guint t = 1; t < T; t++) {
    double *tmp = prev;

    prev = cur;
    cur = tmp;
    vp_hmm_viterbi_step (hmm, prev, logb + (gsize) t * K, cur, psi + (gsize) t * K);
  }
  best = argmax (cur, K);
  score = cur[best];
  if (score == -INFINITY) {
    memset (path, 0, sizeof (guint) * T);
  } else {
    path[T - 1] = best;
    for (guint t = T - 1; t > 0; t--)
      path[t - 1] = psi[(gsize) t * K + path[t]];
  }
  g_free (buf);
  g_free (psi);
  return score;
}

gboolean
vp_hmm_forward_step (const VpHmm *hmm, const double *alpha_prev, const double *logb_t,
                     double *alpha, double *b, double *c, double *m)
{
  guint K = hmm->n_states;
  double mx = -INFINITY, sum = 0.0;

  /* Prediction α_{t−1} A (or π) into alpha. */
  if (alpha_prev == NULL) {
    memcpy (alpha, hmm->pi, sizeof (double) * K);
  } else {
    memset (alpha, 0, sizeof (double) * K);
    for (guint i = 0; i < K; i++) {
      double a = alpha_prev[i];

      if (a == 0.0)
        continue;
      for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
        alpha[hmm->col[k]] += a * hmm->val[k];
    }
  }
  for (guint j = 0; j < K; j++)
    if (alpha[j] > 0.0 && clean_logb (logb_t[j]) > mx)
      mx = clean_logb (logb_t[j]);
  if (mx == -INFINITY)
    goto impossible;
  for (guint j = 0; j < K; j++) {
    double bj = alpha[j] > 0.0 ? exp (clean_logb (logb_t[j]) - mx) : 0.0;

    b[j] = bj;
    alpha[j] *= bj;
    sum += alpha[j];
  }
  if (!(sum > 0.0))
    goto impossible;
  for (guint j = 0; j < K; j++)
    alpha[j] /= sum;
  *c = sum;
  *m = mx;
  return TRUE;

impossible:
  memset (alpha, 0, sizeof (double) * K);
  memset (b, 0, sizeof (double) * K);
  *c = 0.0;
  *m = -INFINITY;
  return FALSE;
}

void
vp_hmm_backward_step (const VpHmm *hmm, const double *b_next, const double *beta_next,
                      double c_next, double *beta)
{
  guint K = hmm->n_states;

  for (guint i = 0; i < K; i++) {
    double s = 0.0;

    for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++) {
      guint j = hmm->col[k];

      s += hmm->val[k] * b_next[j] * beta_next[j];
    }
    beta[i] = s / c_next;
  }
}

/* −Σ p ln p over p > 0. */
static double
entropy_nats (const double *p, guint n)
{
  double h = 0.0;

  for (guint j = 0; j < n; j++)
    if (p[j] > 0.0)
      h -= p[j] * log (p[j]);
  return h;
}

gboolean
vp_hmm_forward_backward (const VpHmm *hmm, const double *logb, guint T,
                         double *gamma, VpFbStats *stats, GError **error)
{
  guint K;
  double *alpha, *b, *c, *buf, *beta, *beta_next, *bb, *log_bb;
  double loglik = 0.0, h_path = 0.0, h_marg = 0.0;
  gboolean ok = TRUE;

  g_return_val_if_fail (hmm != NULL && hmm->log_pi != NULL, FALSE);
  g_return_val_if_fail (error == NULL || *error == NULL, FALSE);
  if (T == 0) {
    if (stats != NULL)
      *stats = (VpFbStats) { 0.0, 0.0, 0.0, 0.0 };
    return TRUE;
  }
  g_return_val_if_fail (logb != NULL, FALSE);

  K = hmm->n_states;
  /* α lives in gamma when the caller gives one and becomes γ in place. */
  alpha = gamma != NULL ? gamma : g_new (double, (gsize) T * K);
  b = g_new (double, (gsize) T * K);
  c = g_new (double, T);
  buf = g_new (double, 4 * (gsize) K);
  beta = buf;
  beta_next = buf + K;
  bb = buf + 2 * K;
  log_bb = buf + 3 * K;

  for (guint t = 0; t < T; t++) {
    double m;

    if (!vp_hmm_forward_step (hmm, t > 0 ? alpha + (gsize) (t - 1) * K : NULL,
            logb + (gsize) t * K, alpha + (gsize) t * K, b + (gsize) t * K, &c[t], &m)) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
          "the observations are impossible under the model (frame %u of %u)", t, T);
      ok = FALSE;
      goto out;
    }
    loglik += log (c[t]) + m;
  }

  /* Backward pass, turning α into γ and accumulating the entropies:
   * H(S|X) = H(γ_1) + Σ_t Σ_ij ξ_t(i,j) (−ln P(s_{t+1}=j | s_t=i, X)), with
   * w_ij = A_ij B_{t+1}(j) β_{t+1}(j) / c_{t+1}, β_t(i) = Σ_j w_ij,
   * ξ_t(i,j) = α_t(i) w_ij and P(j | i, X) = w_ij / β_t(i).
   * ln w_ij = ln A_ij + ln bb_j − ln β_t(i): 2K logarithms per frame
   * instead of nnz. */
  for (guint j = 0; j < K; j++)
    beta_next[j] = 1.0;
  h_marg = entropy_nats (alpha + (gsize) (T - 1) * K, K);  /* γ_T = α_T */
  for (guint t = T - 1; t > 0; t--) {
    const double *bn = b + (gsize) t * K;
    double *g = alpha + (gsize) (t - 1) * K;
    double *tmp;

    for (guint j = 0; j < K; j++) {
      bb[j] = bn[j] * beta_next[j] / c[t];
      log_bb[j] = bb[j] > 0.0 ? log (bb[j]) : -INFINITY;
    }
    /* β is renormalised every frame (its scale cancels in γ, ξ and
     * P(j | i, X)): with peaked emissions an unnormalised β_t(i) can reach
     * 1/α_t(i) and overflow for states the filter has all but ruled out. */
    {
      double z = 0.0, bmax = 0.0;

      for (guint i = 0; i < K; i++) {
        guint k0 = hmm->row_ptr[i], k1 = hmm->row_ptr[i + 1];
        double s = 0.0;

        for (guint k = k0; k < k1; k++)
          s += hmm->val[k] * bb[hmm->col[k]];
        beta[i] = s;
        z += g[i] * s;
        bmax = MAX (bmax, s);
      }
      for (guint i = 0; i < K; i++) {
        guint k0 = hmm->row_ptr[i], k1 = hmm->row_ptr[i + 1];
        double a = g[i], s = beta[i];

        if (a > 0.0 && s > 0.0 && z > 0.0) {
          double hrow = 0.0, log_s = log (s);   /* H(s_{t+1} | s_t = i, X) */

          for (guint k = k0; k < k1; k++) {
            guint j = hmm->col[k];
            double w = hmm->val[k] * bb[j] / s;

            if (w > 0.0)
              hrow -= w * (hmm->log_val[k] + log_bb[j] - log_s);
          }
          h_path += a * s / z * hrow;
        }
        g[i] = z > 0.0 ? a * s / z : 0.0;
      }
      if (bmax > 0.0)
        for (guint i = 0; i < K; i++)
          beta[i] /= bmax;
    }
    h_marg += entropy_nats (g, K);
    tmp = beta_next;
    beta_next = beta;
    beta = tmp;
  }
  h_path += entropy_nats (alpha, K);  /* H(γ_1) */

out:
  if (stats != NULL) {
    if (ok)
      *stats = (VpFbStats) { loglik, h_path, h_path / T, h_marg / T };
    else
      *stats = (VpFbStats) { -INFINITY, 0.0, 0.0, 0.0 };
  }
  if (alpha != gamma)
    g_free (alpha);
  g_free (b);
  g_free (c);
  g_free (buf);
  return ok;
}

/* ln A_ij, −∞ when not stored (binary search: columns are ascending). */
static double
log_transition (const VpHmm *hmm, guint i, guint j)
{
  guint lo = hmm->row_ptr[i], hi = hmm->row_ptr[i + 1];

  while (lo < hi) {
    guint mid = lo + (hi - lo) / 2;

    if (hmm->col[mid] < j)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < hmm->row_ptr[i + 1] && hmm->col[lo] == j ? hmm->log_val[lo] : -INFINITY;
}

double
vp_hmm_path_logprob (const VpHmm *hmm, const double *logb, guint T, const guint *path)
{
  guint K;
  double lp;

  g_return_val_if_fail (hmm != NULL && hmm->log_pi != NULL, -INFINITY);
  if (T == 0)
    return 0.0;
  g_return_val_if_fail (logb != NULL && path != NULL, -INFINITY);

  K = hmm->n_states;
  for (guint t = 0; t < T; t++)
    if (path[t] >= K)
      return -INFINITY;
  lp = hmm->log_pi[path[0]] + clean_logb (logb[path[0]]);
  for (guint t = 1; t < T && lp > -INFINITY; t++)
    lp += log_transition (hmm, path[t - 1], path[t]) + clean_logb (logb[(gsize) t * K + path[t]]);
  return lp;
}

void
vp_hmm_stationary (const VpHmm *hmm, double *p)
{
  /* Lazy chain p ← ½(p + pA): same fixed points as A, but aperiodic, so the
   * iteration converges on rings too. Stops when the geometric tail
   * estimate d·ρ/(1−ρ) of the remaining change is below 1e-15. For a
   * reducible A the result is the limit from the uniform start. */
  guint K;
  double *q, d_prev = 0.0;

  g_return_if_fail (hmm != NULL && p != NULL);
  K = hmm->n_states;
  if (K == 0)
    return;
  q = g_new (double, K);
  for (guint j = 0; j < K; j++)
    p[j] = 1.0 / K;
  for (guint iter = 0; iter < 1000000; iter++) {
    double d = 0.0, sum = 0.0;

    for (guint j = 0; j < K; j++)
      q[j] = 0.5 * p[j];
    for (guint i = 0; i < K; i++)
      for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
        q[hmm->col[k]] += 0.5 * p[i] * hmm->val[k];
    for (guint j = 0; j < K; j++)
      sum += q[j];
    for (guint j = 0; j < K; j++) {
      q[j] /= sum;
      d += fabs (q[j] - p[j]);
      p[j] = q[j];
    }
    if (d == 0.0)
      break;
    if (iter > 0 && d < d_prev) {
      double rho = d / d_prev;

      if (d * rho / (1.0 - rho) < 1e-15)
        break;
    }
    d_prev = d;
  }
  g_free (q);
}

void
vp_hmm_perplexity (const VpHmm *hmm, const double *weights, VpPerplexity *out)
{
  guint K;
  double *p, h = 0.0, wsum = 0.0;

  g_return_if_fail (hmm != NULL && out != NULL);
  K = hmm->n_states;
  p = g_new (double, MAX (K, 1));
  if (weights == NULL) {
    vp_hmm_stationary (hmm, p);
  } else {
    for (guint i = 0; i < K; i++)
      wsum += weights[i] > 0.0 ? weights[i] : 0.0;
    if (!(wsum > 0.0) || !isfinite (wsum)) {
      g_free (p);
      *out = (VpPerplexity) { NAN, NAN, NAN };
      g_return_if_reached ();
    }
    for (guint i = 0; i < K; i++)
      p[i] = weights[i] > 0.0 ? weights[i] / wsum : 0.0;
  }
  for (guint i = 0; i < K; i++) {
    double row = 0.0;

    if (p[i] == 0.0)
      continue;
    for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++)
      if (hmm->val[k] > 0.0)
        row -= hmm->val[k] * log2 (hmm->val[k]);
    h += p[i] * row;
  }
  g_free (p);
  out->entropy_bits = h;
  out->perplexity = exp2 (h);
  out->context = h > 0.0 ? log ((double) K) / (h * G_LN2) : INFINITY;
}

void
vp_hmm_sample_path (const VpHmm *hmm, GRand *rand, guint T, guint *path)
{
  guint s = 0;

  g_return_if_fail (hmm != NULL && rand != NULL);
  if (T == 0)
    return;
  g_return_if_fail (path != NULL);

  for (guint t = 0; t < T; t++) {
    double u = g_rand_double (rand), cum = 0.0;

    if (t == 0) {
      guint last = 0;

      for (s = 0; s < hmm->n_states; s++) {
        if (hmm->pi[s] > 0.0)
          last = s;
        cum += hmm->pi[s];
        if (u < cum && hmm->pi[s] > 0.0)
          break;
      }
      if (s == hmm->n_states)  /* rounding: Σπ slightly below u */
        s = last;
    } else {
      guint k0 = hmm->row_ptr[s], k1 = hmm->row_ptr[s + 1], k, last = k0;

      for (k = k0; k < k1; k++) {
        if (hmm->val[k] > 0.0)
          last = k;
        cum += hmm->val[k];
        if (u < cum && hmm->val[k] > 0.0)
          break;
      }
      if (k == k1)
        k = last;
      if (k < k1)
        s = hmm->col[k];  /* else an empty row (not prepared): stay */
    }
    path[t] = s;
  }
}
