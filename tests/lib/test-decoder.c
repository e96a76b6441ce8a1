/* Tests of lib/model/vp-decoder.c: whole mode against the batch algorithms
 * (bit for bit), fixed-lag mode against whole mode and against a
 * test-local Viterbi that detects where the survivor paths merged. */
#include <math.h>
#include <string.h>

#include <glib.h>

#include "model/vp-decoder.h"
#include "model/vp-hmm.h"

static double
randn (GRand *r)
{
  double u1 = g_rand_double (r), u2 = g_rand_double (r);

  return sqrt (-2.0 * log (1.0 - u1)) * cos (2.0 * G_PI * u2);
}

/* K states on a line, 1-D unit-variance Gaussians with means sep·j. Each
 * state stays with `stay`, else moves to its two ring neighbours (so A has
 * exact zeros for K > 3). */
typedef struct {
  VpHmm *hmm;
  guint K;
  double sep;
} Model;

static Model
model_new (guint K, double stay, double sep)
{
  double *a = g_new0 (double, K * K), *pi = g_new (double, K);
  Model m = { NULL, K, sep };
  GError *error = NULL;

  for (guint i = 0; i < K; i++) {
    pi[i] = 1.0 / K;
    a[i * K + i] = stay;
    a[i * K + (i + 1) % K] += (1.0 - stay) / 2;
    a[i * K + (i + K - 1) % K] += (1.0 - stay) / 2;
  }
  m.hmm = vp_hmm_new_dense (K, pi, a);
  g_assert_true (vp_hmm_prepare (m.hmm, 1e-9, &error));
  g_assert_no_error (error);
  g_free (a);
  g_free (pi);
  return m;
}

/* Samples T frames of log-densities (T × K). */
static double *
model_sample (const Model *m, guint T, guint32 seed)
{
  GRand *r = g_rand_new_with_seed (seed);
  guint *path = g_new (guint, T);
  double *logb = g_new (double, (gsize) T * m->K);

  vp_hmm_sample_path (m->hmm, r, T, path);
  for (guint t = 0; t < T; t++) {
    double x = m->sep * path[t] + randn (r);

    for (guint j = 0; j < m->K; j++) {
      double d = x - m->sep * j;

      logb[(gsize) t * m->K + j] = -0.5 * d * d - 0.5 * log (2 * G_PI);
    }
  }
  g_free (path);
  g_rand_free (r);
  return logb;
}

typedef struct {
  guint T;
  guint *states;
  double *post;  /* T × K, or NULL */
  guint max_pending;
} Run;

/* Pushes frames [0, T) popping as it goes; checks pending ≤ lag throughout. */
static Run
run_decoder (VpDecoder *dec, guint K, guint lag, gboolean posteriors, const double *logb, guint T)
{
  Run run = { T, g_new (guint, MAX (T, 1)), posteriors ? g_new (double, (gsize) MAX (T, 1) * K) : NULL, 0 };
  guint n_out = 0;

  for (guint t = 0; t < T; t++) {
    vp_decoder_push (dec, logb + (gsize) t * K);
    run.max_pending = MAX (run.max_pending, vp_decoder_pending (dec));
    if (lag == VP_DECODER_WHOLE)
      g_assert_cmpuint (vp_decoder_pending (dec), ==, t + 1);
    else
      g_assert_cmpuint (vp_decoder_pending (dec), ==, MIN (t + 1, lag));
    while (vp_decoder_pop (dec, &run.states[n_out], posteriors ? run.post + (gsize) n_out * K : NULL))
      n_out++;
    /* frame t − lag is decided exactly when t is pushed */
    g_assert_cmpuint (n_out, ==, lag == VP_DECODER_WHOLE || t < lag ? 0 : t - lag + 1);
  }
  vp_decoder_finish (dec);
  g_assert_cmpuint (vp_decoder_pending (dec), ==, 0);
  while (n_out < T &&
         vp_decoder_pop (dec, &run.states[n_out], posteriors ? run.post + (gsize) n_out * K : NULL))
    n_out++;
  g_assert_cmpuint (n_out, ==, T);
  g_assert_false (vp_decoder_pop (dec, NULL, NULL));
  return run;
}

static Run
decode (const Model *m, guint lag, gboolean posteriors, const double *logb, guint T, VpFbStats *stats)
{
  VpDecoder *dec = vp_decoder_new (m->hmm, lag, posteriors);
  Run run = run_decoder (dec, m->K, lag, posteriors, logb, T);
  guint n;

  if (stats != NULL) {
    g_assert_true (vp_decoder_get_stats (dec, &n, stats));
    g_assert_cmpuint (n, ==, T);
  }
  vp_decoder_free (dec);
  return run;
}

static void
run_clear (Run *run)
{
  g_free (run->states);
  g_free (run->post);
}

static void
test_whole_exact (void)
{
  const guint T = 2000;
  Model m = model_new (5, 0.8, 2.0);
  double *logb = model_sample (&m, T, 1), *gamma = g_new (double, T * m.K);
  guint *path = g_new (guint, T);
  VpFbStats fb, st;
  GError *error = NULL;

  vp_hmm_viterbi (m.hmm, logb, T, path);
  g_assert_true (vp_hmm_forward_backward (m.hmm, logb, T, gamma, &fb, &error));
  g_assert_no_error (error);
  for (int posteriors = 0; posteriors <= 1; posteriors++) {
    Run run = decode (&m, VP_DECODER_WHOLE, posteriors, logb, T, &st);

    g_assert_cmpmem (run.states, sizeof (guint) * T, path, sizeof (guint) * T);
    if (posteriors)
      g_assert_cmpmem (run.post, sizeof (double) * T * m.K, gamma, sizeof (double) * T * m.K);
    g_assert_true (memcmp (&st, &fb, sizeof st) == 0);
    run_clear (&run);
  }
  g_free (logb);
  g_free (gamma);
  g_free (path);
  vp_hmm_free (m.hmm);
}

/* Large lags on a well-separated model: identical to whole mode. */
static void
test_large_lag (void)
{
  const guint T = 2000, lags[] = { 200, 1999, 2000, 5000, G_MAXUINT - 1 };
  Model m = model_new (5, 0.8, 3.0);
  double *logb = model_sample (&m, T, 2);
  Run whole = decode (&m, VP_DECODER_WHOLE, TRUE, logb, T, NULL);

  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    Run run = decode (&m, lags[l], TRUE, logb, T, NULL);
    double maxdiff = 0.0;

    g_assert_cmpmem (run.states, sizeof (guint) * T, whole.states, sizeof (guint) * T);
    for (gsize i = 0; i < (gsize) T * m.K; i++)
      maxdiff = MAX (maxdiff, fabs (run.post[i] - whole.post[i]));
    g_assert_cmpfloat (maxdiff, <, 1e-12);
    run_clear (&run);
  }
  run_clear (&whole);
  g_free (logb);
  vp_hmm_free (m.hmm);
}

/* Test-local Viterbi (dense, plain logs): δ and ψ of every frame. */
static void
reference_viterbi (const Model *m, const double *logb, guint T, double *delta, guint *psi)
{
  guint K = m->K;

  for (guint j = 0; j < K; j++) {
    delta[j] = log (m->hmm->pi[j]) + logb[j];
    psi[j] = 0;
  }
  for (guint t = 1; t < T; t++)
    for (guint j = 0; j < K; j++) {
      double best = -INFINITY;
      guint arg = 0;

      for (guint i = 0; i < K; i++) {
        double v = delta[(gsize) (t - 1) * K + i] + log (vp_hmm_transition (m->hmm, i, j));

        if (v > best) {
          best = v;
          arg = i;
        }
      }
      delta[(gsize) t * K + j] = best + logb[(gsize) t * K + j];
      psi[(gsize) t * K + j] = arg;
    }
}

/* Small lags on a sticky, ambiguous model: agreement with whole mode, and
 * exact agreement wherever all survivors at t+lag pass through one state at t. */
static void
test_small_lag (void)
{
  const guint T = 2000, lags[] = { 0, 1, 2, 5, 10, 20, 30 };
  Model m = model_new (6, 0.95, 1.5);
  double *logb = model_sample (&m, T, 3), *delta = g_new (double, T * m.K);
  guint *psi = g_new (guint, T * m.K);
  Run whole = decode (&m, VP_DECODER_WHOLE, FALSE, logb, T, NULL);

  reference_viterbi (&m, logb, T, delta, psi);
  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    guint lag = lags[l], agree = 0, merged = 0;
    Run run = decode (&m, lag, FALSE, logb, T, NULL);

    g_assert_cmpuint (run.max_pending, <=, lag);
    for (guint t = 0; t < T; t++)
      agree += run.states[t] == whole.states[t];
    for (guint t = 0; t + lag < T; t++) {
      guint at_t = G_MAXUINT;
      gboolean coalesced = TRUE;

      for (guint j = 0; j < m.K && coalesced; j++) {
        guint s = j;

        if (delta[(gsize) (t + lag) * m.K + j] == -INFINITY)
          continue;
        for (guint tau = t + lag; tau > t; tau--)
          s = psi[(gsize) tau * m.K + s];
        if (at_t == G_MAXUINT)
          at_t = s;
        coalesced = s == at_t;
      }
      if (coalesced) {
        merged++;
        g_assert_cmpuint (run.states[t], ==, whole.states[t]);
      }
    }
    g_test_message ("lag %2u: %.2f %% of %u frames agree with whole-utterance Viterbi; "
                    "paths merged within the lag at %.2f %% of the frames", lag,
                    100.0 * agree / T, T, 100.0 * merged / (T - MIN (lag, T)));
    if (lag >= 30)
      g_assert_cmpfloat ((double) agree / T, >=, 0.99);
    run_clear (&run);
  }
  run_clear (&whole);
  g_free (logb);
  g_free (delta);
  g_free (psi);
  vp_hmm_free (m.hmm);
}

static double
max_post_diff (const Run *a, const Run *b, guint K, guint from, guint to)
{
  double d = 0.0;

  for (gsize i = (gsize) from * K; i < (gsize) to * K; i++)
    d = MAX (d, fabs (a->post[i] - b->post[i]));
  return d;
}

static void
test_lag_posteriors (void)
{
  const guint T = 2000, lags[] = { 30, 60 };
  Model sep = model_new (5, 0.8, 3.0), sticky = model_new (6, 0.95, 1.5);
  double *logb = model_sample (&sep, T, 4), *logb2 = model_sample (&sticky, T, 5);
  Run whole = decode (&sep, VP_DECODER_WHOLE, TRUE, logb, T, NULL);
  Run whole2 = decode (&sticky, VP_DECODER_WHOLE, TRUE, logb2, T, NULL);
  VpFbStats fb;

  g_assert_true (vp_hmm_forward_backward (sep.hmm, logb, T, NULL, &fb, NULL));
  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    VpFbStats st;
    Run run = decode (&sep, lags[l], TRUE, logb, T, &st);
    Run run2 = decode (&sticky, lags[l], TRUE, logb2, T, NULL);
    double d = max_post_diff (&run, &whole, sep.K, 0, T);
    double tail = max_post_diff (&run, &whole, sep.K, T - lags[l], T);

    g_test_message ("lag %u: max |gamma_lag - gamma| = %.2e (separated model), %.2e over the last "
                    "lag frames, %.2e (sticky model)", lags[l], d, tail,
                    max_post_diff (&run2, &whole2, sticky.K, 0, T));
    g_assert_cmpfloat (d, <, 1e-6);
    g_assert_cmpfloat (tail, <, 1e-12);  /* decided by finish(): full backward pass */
    /* posteriors are distributions */
    for (guint t = 0; t < T; t++) {
      double s = 0.0;

      for (guint j = 0; j < sep.K; j++)
        s += run.post[(gsize) t * sep.K + j];
      g_assert_cmpfloat_with_epsilon (s, 1.0, 1e-12);
    }
    /* filtered ln P(X) is the exact ln P(X); no entropies in fixed-lag mode */
    g_assert_cmpfloat_with_epsilon (st.loglik, fb.loglik, 1e-9 * fabs (fb.loglik));
    g_assert_cmpfloat (st.path_entropy, ==, 0.0);
    g_assert_cmpfloat (st.marginal_entropy, ==, 0.0);
    run_clear (&run);
    run_clear (&run2);
  }
  run_clear (&whole);
  run_clear (&whole2);
  g_free (logb);
  g_free (logb2);
  vp_hmm_free (sep.hmm);
  vp_hmm_free (sticky.hmm);
}

/* lag 0: the filter. State = argmax δ_t, posterior = α_t. */
static void
test_lag_zero (void)
{
  const guint T = 300;
  Model m = model_new (4, 0.9, 1.0);
  double *logb = model_sample (&m, T, 6), *alpha = g_new (double, T * m.K), b[4], c, mm;
  Run run = decode (&m, 0, TRUE, logb, T, NULL);

  for (guint t = 0; t < T; t++) {
    g_assert_true (vp_hmm_forward_step (m.hmm, t ? alpha + (t - 1) * m.K : NULL,
        logb + t * m.K, alpha + t * m.K, b, &c, &mm));
    for (guint j = 0; j < m.K; j++)
      g_assert_cmpfloat_with_epsilon (run.post[t * m.K + j], alpha[t * m.K + j], 1e-14);
  }
  run_clear (&run);
  g_free (alpha);
  g_free (logb);
  vp_hmm_free (m.hmm);
}

/* Utterances in a row (finish between, pops interleaved) equal fresh decoders. */
static void
test_utterances (void)
{
  const guint lens[] = { 300, 1, 0, 500, 7 }, lags[] = { VP_DECODER_WHOLE, 0, 10, 1000 };
  Model m = model_new (5, 0.85, 1.5);
  double *logb[G_N_ELEMENTS (lens)];

  for (guint u = 0; u < G_N_ELEMENTS (lens); u++)
    logb[u] = model_sample (&m, MAX (lens[u], 1), 100 + u);
  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    VpDecoder *dec = vp_decoder_new (m.hmm, lags[l], TRUE);

    g_assert_false (vp_decoder_get_stats (dec, NULL, NULL));
    for (guint u = 0; u < G_N_ELEMENTS (lens); u++) {
      VpFbStats s1, s2;
      guint n;
      Run run = run_decoder (dec, m.K, lags[l], TRUE, logb[u], lens[u]);
      Run fresh = decode (&m, lags[l], TRUE, logb[u], lens[u], &s2);

      g_assert_cmpmem (run.states, sizeof (guint) * lens[u], fresh.states, sizeof (guint) * lens[u]);
      g_assert_cmpmem (run.post, sizeof (double) * lens[u] * m.K,
          fresh.post, sizeof (double) * lens[u] * m.K);
      g_assert_true (vp_decoder_get_stats (dec, &n, &s1));
      g_assert_cmpuint (n, ==, lens[u]);
      g_assert_true (memcmp (&s1, &s2, sizeof s1) == 0);
      if (lens[u] == 0)
        g_assert_cmpfloat (s1.loglik, ==, 0.0);
      run_clear (&run);
      run_clear (&fresh);
    }
    /* finish() without popping: the frames of both utterances queue up in order */
    for (guint u = 0; u < 2; u++) {
      for (guint t = 0; t < lens[u]; t++)
        vp_decoder_push (dec, logb[u] + t * m.K);
      vp_decoder_finish (dec);
    }
    for (guint u = 0; u < 2; u++) {
      Run fresh = decode (&m, lags[l], TRUE, logb[u], lens[u], NULL);

      for (guint t = 0; t < lens[u]; t++) {
        guint s;
        double post[5];

        g_assert_true (vp_decoder_pop (dec, &s, post));
        g_assert_cmpuint (s, ==, fresh.states[t]);
        g_assert_cmpmem (post, sizeof post, fresh.post + t * m.K, sizeof post);
      }
      run_clear (&fresh);
    }
    g_assert_false (vp_decoder_pop (dec, NULL, NULL));
    vp_decoder_free (dec);
  }
  for (guint u = 0; u < G_N_ELEMENTS (lens); u++)
    g_free (logb[u]);
  vp_hmm_free (m.hmm);
}

/* Whole mode without posteriors computes the utterance stats only when asked:
 * they must still be exactly vp_hmm_forward_backward()'s of the last finished
 * utterance, however late they are asked (after the next utterance has begun,
 * twice, after a finish nobody asked about) and none after reset(). */
static void
test_lazy_stats (void)
{
  const guint lens[] = { 400, 250, 1 };
  Model m = model_new (5, 0.85, 1.5);
  double *logb[G_N_ELEMENTS (lens)];
  VpFbStats want[G_N_ELEMENTS (lens)], got;
  VpDecoder *dec = vp_decoder_new (m.hmm, VP_DECODER_WHOLE, FALSE);
  guint n;

  for (guint u = 0; u < G_N_ELEMENTS (lens); u++) {
    logb[u] = model_sample (&m, lens[u], 300 + u);
    memset (&want[u], 0, sizeof want[u]);
    g_assert_true (vp_hmm_forward_backward (m.hmm, logb[u], lens[u], NULL, &want[u], NULL));
  }
  for (guint u = 0; u < 2; u++) {
    for (guint t = 0; t < lens[u]; t++)
      vp_decoder_push (dec, logb[u] + (gsize) t * m.K);
    vp_decoder_finish (dec);
  }
  /* utterance 0's stats were never asked for: these are utterance 1's */
  for (guint t = 0; t < 100; t++)
    vp_decoder_push (dec, logb[0] + (gsize) t * m.K);
  g_assert_true (vp_decoder_get_stats (dec, &n, NULL));
  g_assert_cmpuint (n, ==, lens[1]);
  for (int i = 0; i < 2; i++) {
    g_assert_true (vp_decoder_get_stats (dec, &n, &got));
    g_assert_cmpuint (n, ==, lens[1]);
    g_assert_true (memcmp (&got, &want[1], sizeof got) == 0);
  }
  /* the 100 pushed frames are a new utterance; replace them by utterance 2 */
  vp_decoder_reset (dec);
  g_assert_false (vp_decoder_get_stats (dec, NULL, &got));
  vp_decoder_push (dec, logb[2]);
  vp_decoder_finish (dec);
  g_assert_true (vp_decoder_get_stats (dec, &n, &got));
  g_assert_cmpuint (n, ==, 1);
  g_assert_true (memcmp (&got, &want[2], sizeof got) == 0);
  g_assert_cmpfloat (want[1].loglik, <, 0.0);
  g_assert_cmpfloat (want[1].path_entropy, >, 0.0);
  vp_decoder_free (dec);
  for (guint u = 0; u < G_N_ELEMENTS (lens); u++)
    g_free (logb[u]);
  vp_hmm_free (m.hmm);
}

static void
test_reset (void)
{
  const guint lags[] = { VP_DECODER_WHOLE, 10 };
  Model m = model_new (5, 0.85, 1.5);
  double *logb = model_sample (&m, 200, 7);

  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    VpDecoder *dec = vp_decoder_new (m.hmm, lags[l], TRUE);
    Run run, fresh;

    for (guint t = 0; t < 50; t++)
      vp_decoder_push (dec, logb + (150 + t) * m.K);
    vp_decoder_finish (dec);
    for (guint t = 0; t < 30; t++)
      vp_decoder_push (dec, logb + (100 + t) * m.K);
    g_assert_true (vp_decoder_pop (dec, NULL, NULL));
    vp_decoder_reset (dec);
    g_assert_cmpuint (vp_decoder_pending (dec), ==, 0);
    g_assert_false (vp_decoder_pop (dec, NULL, NULL));
    g_assert_false (vp_decoder_get_stats (dec, NULL, NULL));

    run = run_decoder (dec, m.K, lags[l], TRUE, logb, 100);
    fresh = decode (&m, lags[l], TRUE, logb, 100, NULL);
    g_assert_cmpmem (run.states, sizeof (guint) * 100, fresh.states, sizeof (guint) * 100);
    g_assert_cmpmem (run.post, sizeof (double) * 100 * m.K, fresh.post, sizeof (double) * 100 * m.K);
    run_clear (&run);
    run_clear (&fresh);
    vp_decoder_free (dec);
  }
  g_free (logb);
  vp_hmm_free (m.hmm);
}

/* A long stream never holds more than lag frames, whatever the lag. */
static void
test_pending_bound (void)
{
  const guint lags[] = { 0, 1, 7, 30, 100 };
  const guint T = 20000;
  Model m = model_new (5, 0.9, 1.5);
  double *logb = model_sample (&m, T, 8);

  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    for (int posteriors = 0; posteriors <= 1; posteriors++) {
      Run run = decode (&m, lags[l], posteriors, logb, T, NULL);

      g_assert_cmpuint (run.max_pending, ==, lags[l]);
      for (guint t = 0; t < T; t++)
        g_assert_cmpuint (run.states[t], <, m.K);
      run_clear (&run);
    }
  }
  g_free (logb);
  vp_hmm_free (m.hmm);
}

/* NaN / impossible frames: no crash, whole mode as vp_hmm_viterbi (all 0,
 * loglik −∞); fixed-lag mode restarts and keeps producing distributions. */
static void
test_bad_input (void)
{
  const guint T = 400, lags[] = { VP_DECODER_WHOLE, 0, 5, 30 };
  Model m = model_new (5, 0.85, 1.5);
  double *logb = model_sample (&m, T, 9), *ninf = g_new (double, T * m.K);
  Run clean = decode (&m, VP_DECODER_WHOLE, TRUE, logb, T, NULL);

  /* one NaN entry equals −∞ there */
  memcpy (ninf, logb, sizeof (double) * T * m.K);
  logb[50 * m.K + 2] = NAN;
  ninf[50 * m.K + 2] = -INFINITY;
  {
    Run a = decode (&m, VP_DECODER_WHOLE, TRUE, logb, T, NULL);
    Run b = decode (&m, VP_DECODER_WHOLE, TRUE, ninf, T, NULL);

    g_assert_cmpmem (a.states, sizeof (guint) * T, b.states, sizeof (guint) * T);
    g_assert_cmpmem (a.post, sizeof (double) * T * m.K, b.post, sizeof (double) * T * m.K);
    g_assert_cmpfloat (a.post[50 * m.K + 2], ==, 0.0);
    run_clear (&a);
    run_clear (&b);
  }
  /* an all-NaN frame makes the utterance impossible */
  for (guint j = 0; j < m.K; j++)
    logb[200 * m.K + j] = NAN;
  for (guint l = 0; l < G_N_ELEMENTS (lags); l++) {
    VpFbStats st;
    Run run = decode (&m, lags[l], TRUE, logb, T, &st);
    guint agree = 0;

    g_assert_cmpfloat (st.loglik, ==, -INFINITY);
    for (guint t = 0; t < T; t++) {
      double s = 0.0;

      g_assert_cmpuint (run.states[t], <, m.K);
      for (guint j = 0; j < m.K; j++) {
        g_assert_true (isfinite (run.post[t * m.K + j]));
        s += run.post[t * m.K + j];
      }
      g_assert_cmpfloat_with_epsilon (s, 1.0, 1e-12);
      agree += run.states[t] == clean.states[t];
    }
    if (lags[l] == VP_DECODER_WHOLE) {
      for (guint t = 0; t < T; t++) {
        g_assert_cmpuint (run.states[t], ==, 0);
        g_assert_cmpfloat (run.post[t * m.K], ==, 1.0);
      }
    } else {
      g_test_message ("lag %u with an all-NaN frame: %u of %u states as without it",
                      lags[l], agree, T);
      /* the filter (lag 0) is noisier; with a lag only frames near the NaN differ */
      g_assert_cmpuint (agree, >=, lags[l] == 0 ? T * 6 / 10 : T * 98 / 100);
    }
    run_clear (&run);
  }
  /* T = 0 */
  {
    VpDecoder *dec = vp_decoder_new (m.hmm, 5, TRUE);
    VpFbStats st;
    guint n = 99;

    vp_decoder_finish (dec);
    g_assert_true (vp_decoder_get_stats (dec, &n, &st));
    g_assert_cmpuint (n, ==, 0);
    g_assert_cmpfloat (st.loglik, ==, 0.0);
    g_assert_false (vp_decoder_pop (dec, NULL, NULL));
    vp_decoder_free (dec);
  }
  run_clear (&clean);
  g_free (logb);
  g_free (ninf);
  vp_hmm_free (m.hmm);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/decoder/whole-exact", test_whole_exact);
  g_test_add_func ("/decoder/large-lag", test_large_lag);
  g_test_add_func ("/decoder/small-lag", test_small_lag);
  g_test_add_func ("/decoder/lag-posteriors", test_lag_posteriors);
  g_test_add_func ("/decoder/lag-zero", test_lag_zero);
  g_test_add_func ("/decoder/utterances", test_utterances);
  g_test_add_func ("/decoder/reset", test_reset);
  g_test_add_func ("/decoder/lazy-stats", test_lazy_stats);
  g_test_add_func ("/decoder/pending-bound", test_pending_bound);
  g_test_add_func ("/decoder/bad-input", test_bad_input);
  return g_test_run ();
}
