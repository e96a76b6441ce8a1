/* Tests of lib/model/vp-hmm-infer.c against independent truth: brute-force
 * enumeration of all K^T paths, the golden figures of
 * shared/oracles/hmm_oracles.out, closed forms and sampling statistics. */
#include <math.h>
#include <string.h>

#include <glib.h>

#include "core/vp-error.h"
#include "model/vp-hmm.h"

#define TOL 1e-10

static VpHmm *
hmm_from_dense (guint K, const double *pi, const double *a)
{
  GError *error = NULL;
  VpHmm *hmm = vp_hmm_new_dense (K, pi, a);

  g_assert_true (vp_hmm_prepare (hmm, 1e-9, &error));
  g_assert_no_error (error);
  return hmm;
}

static double
randn (GRand *r)
{
  double u1 = g_rand_double (r), u2 = g_rand_double (r);

  return sqrt (-2.0 * log (1.0 - u1)) * cos (2.0 * G_PI * u2);
}

/* Random row-stochastic A (K×K) and π; entries listed in `zeros` (pairs
 * i,j; i == K means π_j) are exactly 0. */
static void
random_model (GRand *r, guint K, const guint *zeros, guint n_zeros, double *pi, double *a)
{
  for (guint i = 0; i <= K; i++) {
    double *row = i < K ? a + i * K : pi, sum = 0.0;

    for (guint j = 0; j < K; j++)
      row[j] = g_rand_double_range (r, 0.05, 1.0);
    for (guint z = 0; z < n_zeros; z++)
      if (zeros[2 * z] == i)
        row[zeros[2 * z + 1]] = 0.0;
    for (guint j = 0; j < K; j++)
      sum += row[j];
    for (guint j = 0; j < K; j++)
      row[j] /= sum;
  }
}

/* ---- brute force over all K^T paths (dense π, A, plain logs) ---- */

typedef struct {
  double loglik, viterbi_score, entropy, marginal_entropy;
  guint *viterbi;   /* T */
  double *gamma;    /* T × K */
  double *path_lp;  /* K^T, path index = Σ s_t K^(T−1−t) */
} Brute;

static void
brute_force (guint K, guint T, const double *pi, const double *a, const double *logb, Brute *out)
{
  guint n_paths = 1, *s = g_new0 (guint, T);
  double mx = -INFINITY, sum = 0.0;

  for (guint t = 0; t < T; t++)
    n_paths *= K;
  out->viterbi = g_new0 (guint, T);
  out->gamma = g_new0 (double, T * K);
  out->path_lp = g_new (double, n_paths);
  for (guint p = 0; p < n_paths; p++) {
    double lp;
    guint q = p;

    for (guint t = T; t-- > 0;) {
      s[t] = q % K;
      q /= K;
    }
    lp = log (pi[s[0]]) + logb[s[0]];   /* log 0 = −∞ */
    for (guint t = 1; t < T; t++)
      lp += log (a[s[t - 1] * K + s[t]]) + logb[t * K + s[t]];
    out->path_lp[p] = lp;
    if (lp > mx) {
      mx = lp;
      memcpy (out->viterbi, s, sizeof (guint) * T);
    }
  }
  for (guint p = 0; p < n_paths; p++)
    sum += exp (out->path_lp[p] - mx);
  out->loglik = mx + log (sum);
  out->viterbi_score = mx;
  out->entropy = 0.0;
  for (guint p = 0; p < n_paths; p++) {
    double post = exp (out->path_lp[p] - out->loglik);
    guint q = p;

    if (post > 0.0)
      out->entropy -= post * (out->path_lp[p] - out->loglik);
    for (guint t = T; t-- > 0;) {
      out->gamma[t * K + q % K] += post;
      q /= K;
    }
  }
  out->marginal_entropy = 0.0;
  for (guint i = 0; i < T * K; i++)
    if (out->gamma[i] > 0.0)
      out->marginal_entropy -= out->gamma[i] * log (out->gamma[i]) / T;
  g_free (s);
}

static void
brute_clear (Brute *b)
{
  g_free (b->viterbi);
  g_free (b->gamma);
  g_free (b->path_lp);
}

/* Compares every algorithm with brute force on one model and observation set. */
static void
check_against_brute (guint K, guint T, const double *pi, const double *a, const double *logb)
{
  VpHmm *hmm = hmm_from_dense (K, pi, a);
  Brute br;
  VpFbStats st;
  GError *error = NULL;
  double *gamma = g_new (double, T * K), score, maxdiff = 0.0;
  guint *path = g_new (guint, T), *s = g_new (guint, T), n_paths = 1;

  brute_force (K, T, pi, a, logb, &br);

  g_assert_true (vp_hmm_forward_backward (hmm, logb, T, gamma, &st, &error));
  g_assert_no_error (error);
  g_assert_cmpfloat_with_epsilon (st.loglik, br.loglik, TOL);
  for (guint i = 0; i < T * K; i++)
    maxdiff = MAX (maxdiff, fabs (gamma[i] - br.gamma[i]));
  g_assert_cmpfloat (maxdiff, <=, TOL);
  g_assert_cmpfloat_with_epsilon (st.path_entropy, br.entropy, TOL);
  g_assert_cmpfloat_with_epsilon (st.entropy_rate, br.entropy / T, TOL);
  g_assert_cmpfloat_with_epsilon (st.marginal_entropy, br.marginal_entropy, TOL);
  g_assert_cmpfloat (st.marginal_entropy, >=, st.entropy_rate - TOL);  /* subadditivity */

  /* gamma == NULL gives the same statistics */
  {
    VpFbStats st2;

    g_assert_true (vp_hmm_forward_backward (hmm, logb, T, NULL, &st2, NULL));
    g_assert_true (memcmp (&st, &st2, sizeof st) == 0);
  }

  score = vp_hmm_viterbi (hmm, logb, T, path);
  for (guint t = 0; t < T; t++)
    g_assert_cmpuint (path[t], ==, br.viterbi[t]);
  g_assert_cmpfloat_with_epsilon (score, br.viterbi_score, TOL);
  g_assert_cmpfloat_with_epsilon (vp_hmm_path_logprob (hmm, logb, T, path), score, TOL);

  for (guint t = 0; t < T; t++)
    n_paths *= K;
  for (guint p = 0; p < n_paths; p++) {
    guint q = p;
    double lp;

    for (guint t = T; t-- > 0;) {
      s[t] = q % K;
      q /= K;
    }
    lp = vp_hmm_path_logprob (hmm, logb, T, s);
    if (br.path_lp[p] == -INFINITY)
      g_assert_cmpfloat (lp, ==, -INFINITY);
    else
      g_assert_cmpfloat_with_epsilon (lp, br.path_lp[p], TOL);
  }

  brute_clear (&br);
  g_free (gamma);
  g_free (path);
  g_free (s);
  vp_hmm_free (hmm);
}

static void
test_brute_random (gconstpointer data)
{
  const double level = *(const double *) data;
  const guint K = 3, T = 7;
  /* sparse variant: A_02 = A_11 = 0 and π_1 = 0 */
  const guint zeros[] = { 0, 2, 1, 1, 3, 1 };
  GRand *r = g_rand_new_with_seed (1999);

  for (guint rep = 0; rep < 6; rep++) {
    double pi[3], a[9], logb[7 * 3];
    gboolean sparse = rep % 2 == 1;

    random_model (r, K, zeros, sparse ? G_N_ELEMENTS (zeros) / 2 : 0, pi, a);
    for (guint i = 0; i < T * K; i++)
      logb[i] = level + 2.0 * randn (r);
    check_against_brute (K, T, pi, a, logb);
  }
  g_rand_free (r);
}

/* The exact model of hmm_oracles.py (numpy RandomState(3), printed to 17
 * digits), with the figures of hmm_oracles.out. */
static void
test_oracle_golden (void)
{
  static const double a[9] = {
    0.39388041818446978, 0.60611958181553016, 0,
    0.13709494665374614, 0.42840825980005576, 0.43449679354619813,
    0.32007545057654463, 0.55390092484015363, 0.12602362458330174,
  };
  static const double pi[3] = { 0.47569235713309294, 0.024822571764609672, 0.49948507110229734 };
  static const double logb[21] = {
    -52.627729506725366, -48.230755239000828, -48.237363915584943,
    -46.580853872694107, -49.89993271564628, -50.80935482920178,
    -51.090719895239062, -53.092954631165938, -48.035265131483683,
    -52.202135260222953, -52.370093054040346, -50.411299798845079,
    -47.02770328985082, -49.526567465546172, -52.047570279852934,
    -51.425986400224097, -48.749510067674343, -50.321026726373844,
    -51.53767270063846, -50.460061444555876, -48.509887467189259,
  };
  static const guint vpath[7] = { 2, 1, 2, 2, 0, 1, 2 };
  VpHmm *hmm = hmm_from_dense (3, pi, a);
  VpFbStats st;
  guint path[7];
  double score;

  g_assert_true (vp_hmm_forward_backward (hmm, logb, 7, NULL, &st, NULL));
  g_assert_cmpfloat_with_epsilon (st.loglik, -346.097211499013, 1e-11);
  g_assert_cmpfloat_with_epsilon (st.path_entropy, 2.988654356592, 1e-11);
  g_assert_cmpfloat_with_epsilon (st.entropy_rate, 0.426951, 5e-7);
  g_assert_cmpfloat_with_epsilon (st.marginal_entropy, 0.551357, 5e-7);
  score = vp_hmm_viterbi (hmm, logb, 7, path);
  g_assert_cmpmem (path, sizeof path, vpath, sizeof vpath);
  g_assert_cmpfloat_with_epsilon (score, -347.5342052309, 1e-9);
  /* Viterbi dominance P(V|X) */
  g_assert_cmpfloat_with_epsilon (exp (score - st.loglik), 0.237641, 5e-7);
  vp_hmm_free (hmm);
  check_against_brute (3, 7, pi, a, logb);
}

/* ---- perplexity, stationary distribution ---- */

/* As in hmm_oracles.py: self-loop `stay`, exits to i+1..i+n_exits (mod n), each (1−stay)/n_exits. */
static VpHmm *
ring (guint n, double stay, guint n_exits)
{
  double *a = g_new0 (double, n * n), *pi = g_new (double, n);
  VpHmm *hmm;

  for (guint i = 0; i < n; i++) {
    pi[i] = 1.0 / n;
    a[i * n + i] = stay;
    for (guint k = 1; k <= n_exits; k++)
      a[i * n + (i + k) % n] += (1.0 - stay) / n_exits;
  }
  hmm = hmm_from_dense (n, pi, a);
  g_free (a);
  g_free (pi);
  return hmm;
}

static void
test_ring_perplexity (void)
{
  /* hmm_oracles.out: H (bits, 4 dp), perplexity (3 dp), context log_PP(26) (2 dp) */
  static const struct { double stay; guint exits; double h, pp, ctx; } golden[] = {
    { 0.75, 1, 0.8113, 1.755, 5.79 },
    { 0.75, 2, 1.0613, 2.087, 4.43 },
    { 0.60, 2, 1.3710, 2.586, 3.43 },
    { 0.50, 3, 1.7925, 3.464, 2.62 },
  };

  for (guint g = 0; g < G_N_ELEMENTS (golden); g++) {
    VpHmm *hmm = ring (26, golden[g].stay, golden[g].exits);
    double p[26], w[26], stay = golden[g].stay, e = golden[g].exits, h;
    VpPerplexity pp, pw;

    vp_hmm_perplexity (hmm, NULL, &pp);
    g_assert_cmpfloat_with_epsilon (pp.entropy_bits, golden[g].h, 0.5e-4);
    g_assert_cmpfloat_with_epsilon (pp.perplexity, golden[g].pp, 0.5e-3);
    g_assert_cmpfloat_with_epsilon (pp.context, golden[g].ctx, 0.5e-2);
    /* closed form: every row has the same entropy */
    h = -(stay * log2 (stay) + (1.0 - stay) * log2 ((1.0 - stay) / e));
    g_assert_cmpfloat_with_epsilon (pp.entropy_bits, h, 1e-12);
    g_assert_cmpfloat_with_epsilon (pp.perplexity, exp2 (h), 1e-12);
    g_assert_cmpfloat_with_epsilon (pp.context, log (26.0) / (h * G_LN2), 1e-12);

    vp_hmm_stationary (hmm, p);
    for (guint i = 0; i < 26; i++)
      g_assert_cmpfloat_with_epsilon (p[i], 1.0 / 26, 1e-14);
    /* occupancy weights, un-normalised: any weights give the same H here */
    for (guint i = 0; i < 26; i++)
      w[i] = 1.0 + i;
    vp_hmm_perplexity (hmm, w, &pw);
    g_assert_cmpfloat_with_epsilon (pw.entropy_bits, h, 1e-12);
    vp_hmm_free (hmm);
  }
}

static void
test_perplexity_weights (void)
{
  /* rows with different entropies, so the weighting matters */
  static const double a[9] = { 0.9, 0.1, 0.0, 0.2, 0.5, 0.3, 0.0, 0.5, 0.5 };
  static const double pi[3] = { 1.0, 0.0, 0.0 };
  static const double w[3] = { 2.0, 6.0, 2.0 };  /* normalised: 0.2 0.6 0.2 */
  VpHmm *hmm = hmm_from_dense (3, pi, a);
  double rowh[3] = { 0.0, 0.0, 0.0 }, h, hs, p[3];
  VpPerplexity out;

  for (guint i = 0; i < 3; i++)
    for (guint j = 0; j < 3; j++)
      if (a[i * 3 + j] > 0.0)
        rowh[i] -= a[i * 3 + j] * log2 (a[i * 3 + j]);
  h = 0.2 * rowh[0] + 0.6 * rowh[1] + 0.2 * rowh[2];
  vp_hmm_perplexity (hmm, w, &out);
  g_assert_cmpfloat_with_epsilon (out.entropy_bits, h, 1e-14);
  g_assert_cmpfloat_with_epsilon (out.perplexity, exp2 (h), 1e-14);
  g_assert_cmpfloat_with_epsilon (out.context, log (3.0) / log (exp2 (h)), 1e-12);

  /* stationary of this chain by hand: p0 = 2 p1, p2 = 0.6 p1 (detailed balance) */
  vp_hmm_stationary (hmm, p);
  g_assert_cmpfloat_with_epsilon (p[0], 2.0 / 3.6, 1e-13);
  g_assert_cmpfloat_with_epsilon (p[1], 1.0 / 3.6, 1e-13);
  g_assert_cmpfloat_with_epsilon (p[2], 0.6 / 3.6, 1e-13);
  hs = (2.0 * rowh[0] + rowh[1] + 0.6 * rowh[2]) / 3.6;
  vp_hmm_perplexity (hmm, NULL, &out);
  g_assert_cmpfloat_with_epsilon (out.entropy_bits, hs, 1e-13);
  vp_hmm_free (hmm);
}

static void
test_stationary (void)
{
  /* slowly mixing two-state chain: p = (b, a)/(a + b) */
  {
    static const double a[4] = { 1.0 - 1e-3, 1e-3, 3e-3, 1.0 - 3e-3 };
    static const double pi[2] = { 0.5, 0.5 };
    VpHmm *hmm = hmm_from_dense (2, pi, a);
    double p[2];

    vp_hmm_stationary (hmm, p);
    g_assert_cmpfloat_with_epsilon (p[0], 0.75, 1e-12);
    g_assert_cmpfloat_with_epsilon (p[1], 0.25, 1e-12);
    vp_hmm_free (hmm);
  }
  /* periodic deterministic cycle (plain power iteration would oscillate from
   * a non-uniform start; also perplexity 1 ⇒ context +∞) */
  {
    static const double a[9] = { 0, 1, 0, 0, 0, 1, 1, 0, 0 };
    static const double pi[3] = { 1, 0, 0 };
    VpHmm *hmm = hmm_from_dense (3, pi, a);
    double p[3];
    VpPerplexity out;

    vp_hmm_stationary (hmm, p);
    for (guint i = 0; i < 3; i++)
      g_assert_cmpfloat_with_epsilon (p[i], 1.0 / 3, 1e-14);
    vp_hmm_perplexity (hmm, NULL, &out);
    g_assert_cmpfloat (out.entropy_bits, ==, 0.0);
    g_assert_cmpfloat (out.perplexity, ==, 1.0);
    g_assert_true (isinf (out.context) && out.context > 0);
    vp_hmm_free (hmm);
  }
  /* random dense chains: p A = p, Σ p = 1 */
  {
    GRand *r = g_rand_new_with_seed (7);

    for (guint rep = 0; rep < 5; rep++) {
      double pi[6], a[36], p[6], sum = 0.0;
      VpHmm *hmm;

      random_model (r, 6, NULL, 0, pi, a);
      hmm = hmm_from_dense (6, pi, a);
      vp_hmm_stationary (hmm, p);
      for (guint j = 0; j < 6; j++) {
        double q = 0.0;

        for (guint i = 0; i < 6; i++)
          q += p[i] * a[i * 6 + j];
        g_assert_cmpfloat_with_epsilon (q, p[j], 1e-14);
        sum += p[j];
      }
      g_assert_cmpfloat_with_epsilon (sum, 1.0, 1e-14);
      vp_hmm_free (hmm);
    }
    g_rand_free (r);
  }
}

/* ---- sparse structure and bad inputs ---- */

/* Left-to-right: π = e_0, i → i (0.6), i → i+1 (0.4), last state absorbing. */
static VpHmm *
left_to_right (guint K, double *pi, double *a)
{
  memset (a, 0, sizeof (double) * K * K);
  memset (pi, 0, sizeof (double) * K);
  pi[0] = 1.0;
  for (guint i = 0; i + 1 < K; i++) {
    a[i * K + i] = 0.6;
    a[i * K + i + 1] = 0.4;
  }
  a[K * K - 1] = 1.0;
  return hmm_from_dense (K, pi, a);
}

static void
test_sparse_zeros (void)
{
  const guint K = 4, T = 6;
  double pi[4], a[16], logb[6 * 4], gamma[6 * 4];
  guint path[6];
  VpHmm *hmm = left_to_right (K, pi, a);
  GRand *r = g_rand_new_with_seed (42);

  g_assert_cmpuint (vp_hmm_nnz (hmm), ==, 7);
  for (guint i = 0; i < K; i++)
    for (guint j = 0; j < K; j++)
      g_assert_cmpfloat (vp_hmm_transition (hmm, i, j), ==, a[i * K + j]);

  for (guint i = 0; i < T * K; i++)
    logb[i] = -50.0 + 3.0 * randn (r);
  g_assert_true (vp_hmm_forward_backward (hmm, logb, T, gamma, NULL, NULL));
  /* state j cannot be reached before frame j: exactly zero */
  for (guint t = 0; t < T; t++)
    for (guint j = t + 1; j < K; j++)
      g_assert_cmpfloat (gamma[t * K + j], ==, 0.0);
  check_against_brute (K, T, pi, a, logb);

  /* Evidence pulling towards absent transitions: state 3 at frame 0 (π_3 = 0)
   * and back to state 0 afterwards (no backward moves). */
  for (guint t = 0; t < T; t++)
    for (guint j = 0; j < K; j++)
      logb[t * K + j] = (t == 0 ? j == 3 : j == 0) ? 0.0 : -30.0;
  g_assert_cmpfloat (vp_hmm_viterbi (hmm, logb, T, path), >, -INFINITY);
  g_assert_cmpfloat (pi[path[0]], >, 0.0);
  for (guint t = 1; t < T; t++)
    g_assert_cmpfloat (vp_hmm_transition (hmm, path[t - 1], path[t]), >, 0.0);
  check_against_brute (K, T, pi, a, logb);

  vp_hmm_free (hmm);
  g_rand_free (r);
}

static void
test_impossible (void)
{
  const guint K = 4, T = 3;
  double pi[4], a[16], logb[3 * 4], gamma[3 * 4];
  guint path[3] = { 7, 7, 7 };
  VpHmm *hmm = left_to_right (K, pi, a);
  VpFbStats st;
  GError *error = NULL;

  /* only state 3 at frame 1: three steps from state 0 are needed */
  for (guint i = 0; i < T * K; i++)
    logb[i] = -1.0;
  for (guint j = 0; j < 3; j++)
    logb[1 * K + j] = -INFINITY;
  g_assert_cmpfloat (vp_hmm_viterbi (hmm, logb, T, path), ==, -INFINITY);
  for (guint t = 0; t < T; t++)
    g_assert_cmpuint (path[t], ==, 0);
  g_assert_false (vp_hmm_forward_backward (hmm, logb, T, gamma, &st, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_NUMERIC);
  g_clear_error (&error);
  g_assert_cmpfloat (st.loglik, ==, -INFINITY);
  for (guint p = 0; p < 64; p++) {
    guint s[3] = { p / 16, (p / 4) % 4, p % 4 };

    g_assert_cmpfloat (vp_hmm_path_logprob (hmm, logb, T, s), ==, -INFINITY);
  }
  /* out-of-range states are impossible, not a crash */
  {
    guint s[3] = { 0, 9, 0 };

    g_assert_cmpfloat (vp_hmm_path_logprob (hmm, logb, T, s), ==, -INFINITY);
  }
  vp_hmm_free (hmm);
}

static void
test_nan_and_empty (void)
{
  const guint K = 3, T = 7;
  double pi[3], a[9], logb[21], ninf[21], g1[21], g2[21];
  guint p1[7], p2[7];
  VpFbStats s1, s2;
  GRand *r = g_rand_new_with_seed (5);
  VpHmm *hmm;
  GError *error = NULL;

  random_model (r, K, NULL, 0, pi, a);
  hmm = hmm_from_dense (K, pi, a);
  for (guint i = 0; i < T * K; i++)
    logb[i] = -20.0 + randn (r);
  memcpy (ninf, logb, sizeof logb);
  logb[4] = NAN;
  ninf[4] = -INFINITY;
  logb[10] = INFINITY;
  ninf[10] = -INFINITY;
  /* NaN and +∞ behave exactly as −∞ */
  g_assert_true (vp_hmm_forward_backward (hmm, logb, T, g1, &s1, NULL));
  g_assert_true (vp_hmm_forward_backward (hmm, ninf, T, g2, &s2, NULL));
  g_assert_cmpmem (g1, sizeof g1, g2, sizeof g2);
  g_assert_true (memcmp (&s1, &s2, sizeof s1) == 0);
  g_assert_cmpfloat (g1[4], ==, 0.0);
  g_assert_cmpfloat (vp_hmm_viterbi (hmm, logb, T, p1), ==, vp_hmm_viterbi (hmm, ninf, T, p2));
  g_assert_cmpmem (p1, sizeof p1, p2, sizeof p2);
  g_assert_cmpfloat (vp_hmm_path_logprob (hmm, logb, T, p1), ==,
      vp_hmm_path_logprob (hmm, ninf, T, p2));
  check_against_brute (K, T, pi, a, ninf);

  /* an all-NaN frame is impossible */
  for (guint j = 0; j < K; j++)
    logb[3 * K + j] = NAN;
  g_assert_false (vp_hmm_forward_backward (hmm, logb, T, g1, &s1, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_NUMERIC);
  g_clear_error (&error);
  g_assert_cmpfloat (vp_hmm_viterbi (hmm, logb, T, p1), ==, -INFINITY);

  /* T = 0 */
  g_assert_true (vp_hmm_forward_backward (hmm, NULL, 0, NULL, &s1, NULL));
  g_assert_cmpfloat (s1.loglik, ==, 0.0);
  g_assert_cmpfloat (s1.path_entropy, ==, 0.0);
  g_assert_cmpfloat (s1.entropy_rate, ==, 0.0);
  g_assert_cmpfloat (s1.marginal_entropy, ==, 0.0);
  g_assert_cmpfloat (vp_hmm_viterbi (hmm, NULL, 0, NULL), ==, 0.0);
  g_assert_cmpfloat (vp_hmm_path_logprob (hmm, NULL, 0, NULL), ==, 0.0);
  /* T = 1 */
  check_against_brute (K, 1, pi, a, ninf);

  vp_hmm_free (hmm);
  g_rand_free (r);
}

/* The streaming steps chain to exactly the batch results. */
static void
test_steps (void)
{
  const guint K = 3, T = 9;
  double pi[3], a[9], logb[27], gamma[27], alpha[27], b[27], c[9], beta[3], bn[3], ll = 0.0, m;
  GRand *r = g_rand_new_with_seed (11);
  VpHmm *hmm;
  VpFbStats st;

  random_model (r, K, NULL, 0, pi, a);
  hmm = hmm_from_dense (K, pi, a);
  for (guint i = 0; i < T * K; i++)
    logb[i] = -300.0 + 5.0 * randn (r);
  g_assert_true (vp_hmm_forward_backward (hmm, logb, T, gamma, &st, NULL));
  for (guint t = 0; t < T; t++) {
    g_assert_true (vp_hmm_forward_step (hmm, t ? alpha + (t - 1) * K : NULL, logb + t * K,
        alpha + t * K, b + t * K, &c[t], &m));
    ll += log (c[t]) + m;
  }
  g_assert_cmpfloat (ll, ==, st.loglik);
  for (guint j = 0; j < K; j++)
    bn[j] = 1.0;
  for (guint t = T - 1; t-- > 0;) {
    vp_hmm_backward_step (hmm, b + (t + 1) * K, bn, c[t + 1], beta);
    for (guint j = 0; j < K; j++)
      g_assert_cmpfloat_with_epsilon (alpha[t * K + j] * beta[j], gamma[t * K + j], 1e-15);
    memcpy (bn, beta, sizeof beta);
  }
  vp_hmm_free (hmm);
  g_rand_free (r);
}

/* Exact ties go to the lowest index, in ψ and in the final argmax. */
static void
test_viterbi_ties (void)
{
  static const double a[9] = { 0.5, 0.25, 0.25, 0.25, 0.5, 0.25, 0.25, 0.25, 0.5 };
  static const double pi[3] = { 0.25, 0.5, 0.25 };
  VpHmm *hmm = hmm_from_dense (3, pi, a);
  double logb[5 * 3];
  guint path[5];

  /* all states equally likely everywhere, π favours 1: staying in 1 wins */
  for (guint i = 0; i < 15; i++)
    logb[i] = -3.0;
  vp_hmm_viterbi (hmm, logb, 5, path);
  for (guint t = 0; t < 5; t++)
    g_assert_cmpuint (path[t], ==, 1);
  /* frame 0 forbids state 1: staying in 0 and staying in 2 tie; 0 wins */
  logb[1] = -INFINITY;
  vp_hmm_viterbi (hmm, logb, 5, path);
  for (guint t = 0; t < 5; t++)
    g_assert_cmpuint (path[t], ==, 0);
  /* last frame allows only 1, reached equally from 0 and 2 */
  logb[12] = logb[14] = -INFINITY;
  vp_hmm_viterbi (hmm, logb, 5, path);
  g_assert_cmpuint (path[4], ==, 1);
  g_assert_cmpuint (path[3], ==, 0);
  vp_hmm_free (hmm);
}

/* ---- sampling ---- */

static void
test_sample_path (void)
{
  static const double a[9] = { 0.7, 0.3, 0.0, 0.1, 0.6, 0.3, 0.25, 0.25, 0.5 };
  static const double pi[3] = { 0.2, 0.0, 0.8 };
  const guint T = 300000, n_starts = 40000;
  VpHmm *hmm = hmm_from_dense (3, pi, a);
  GRand *r1 = g_rand_new_with_seed (123), *r2 = g_rand_new_with_seed (123);
  guint *p1 = g_new (guint, T), *p2 = g_new (guint, T);
  guint counts[9] = { 0 }, from[3] = { 0 }, starts[3] = { 0 };

  vp_hmm_sample_path (hmm, r1, T, p1);
  vp_hmm_sample_path (hmm, r2, T, p2);
  g_assert_cmpmem (p1, sizeof (guint) * T, p2, sizeof (guint) * T);
  for (guint t = 1; t < T; t++) {
    g_assert_cmpuint (p1[t], <, 3);
    counts[p1[t - 1] * 3 + p1[t]]++;
    from[p1[t - 1]]++;
  }
  for (guint i = 0; i < 3; i++)
    for (guint j = 0; j < 3; j++) {
      double pij = a[i * 3 + j], f = (double) counts[i * 3 + j] / from[i];

      if (pij == 0.0)
        g_assert_cmpuint (counts[i * 3 + j], ==, 0);
      else  /* 5 binomial standard deviations */
        g_assert_cmpfloat (fabs (f - pij), <, 5.0 * sqrt (pij * (1 - pij) / from[i]));
    }
  for (guint k = 0; k < n_starts; k++) {
    guint s;

    vp_hmm_sample_path (hmm, r1, 1, &s);
    starts[s]++;
  }
  g_assert_cmpuint (starts[1], ==, 0);
  g_assert_cmpfloat (fabs ((double) starts[0] / n_starts - 0.2), <, 5.0 * sqrt (0.16 / n_starts));
  vp_hmm_sample_path (hmm, r1, 0, NULL);

  g_free (p1);
  g_free (p2);
  g_rand_free (r1);
  g_rand_free (r2);
  vp_hmm_free (hmm);
}

int
main (int argc, char **argv)
{
  static const double level50 = -50.0, level700 = -700.0, level0 = 0.0;

  g_test_init (&argc, &argv, NULL);
  g_test_add_data_func ("/hmm/brute/logb-0", &level0, test_brute_random);
  g_test_add_data_func ("/hmm/brute/logb-50", &level50, test_brute_random);
  g_test_add_data_func ("/hmm/brute/logb-700", &level700, test_brute_random);
  g_test_add_func ("/hmm/brute/oracle-golden", test_oracle_golden);
  g_test_add_func ("/hmm/perplexity/ring", test_ring_perplexity);
  g_test_add_func ("/hmm/perplexity/weights", test_perplexity_weights);
  g_test_add_func ("/hmm/stationary", test_stationary);
  g_test_add_func ("/hmm/sparse/zeros", test_sparse_zeros);
  g_test_add_func ("/hmm/sparse/impossible", test_impossible);
  g_test_add_func ("/hmm/bad-input/nan-and-empty", test_nan_and_empty);
  g_test_add_func ("/hmm/steps", test_steps);
  g_test_add_func ("/hmm/viterbi-ties", test_viterbi_ties);
  g_test_add_func ("/hmm/sample-path", test_sample_path);
  return g_test_run ();
}
