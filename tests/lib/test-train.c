/* Tests of the training library (lib/train/vp-baumwelch.c, vp-remap.c,
 * vp-train.c): the E-step and one M-step against brute-force enumeration,
 * the log posterior never decreasing, bit-identical results for a seed, the
 * paper's figure-eight experiment (Brand 1999 §4.2.1, fig. 4) with the
 * entropic-vs-ML contrasts, and whole puppets trained on data drawn from the
 * built-in puppet, with and without the spliced-context voice front end.
 *
 * VP_TEST_LIGHT=1 (automatic under valgrind) shrinks the data sets. */
#include <math.h>
#include <string.h>

#include <glib.h>
#include <glib/gstdio.h>

#if defined(__has_include)
#if __has_include(<valgrind/valgrind.h>)
#include <valgrind/valgrind.h>
#define VP_HAVE_VALGRIND_H 1
#endif
#endif

#include "core/vp-error.h"
#include "export/vp-controls.h"
#include "model/vp-geodesic.h"
#include "model/vp-analyzer.h"
#include "model/vp-hmm.h"
#include "model/vp-puppet.h"
#include "model/vp-sample.h"
#include "train/vp-baumwelch.h"
#include "train/vp-entropic.h"
#include "train/vp-pca.h"
#include "train/vp-remap.h"
#include "train/vp-ridge.h"
#include "train/vp-train.h"

static gboolean
light (void)
{
#ifdef VP_HAVE_VALGRIND_H
  if (RUNNING_ON_VALGRIND)
    return TRUE;
#endif
  return g_getenv ("VP_TEST_LIGHT") != NULL && g_strcmp0 (g_getenv ("VP_TEST_LIGHT"), "0") != 0;
}

static double
randn (GRand *r)
{
  double u1 = 1.0 - g_rand_double (r), u2 = g_rand_double (r);

  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

static double
last (const GArray *a)
{
  return g_array_index (a, double, a->len - 1);
}

/* ---- brute force on a tiny model ------------------------------------------------ */

#define BK 3
#define BD 2

static VpBwModel *
tiny_model_scaled (GRand *r, gboolean sparse, double cov_scale)
{
  VpBwModel *m = vp_bw_model_new (BK, BD);

  for (guint i = 0; i < BK; i++) {
    double s = 0.0;

    m->pi[i] = g_rand_double_range (r, 0.1, 1.0);
    for (guint j = 0; j < BK; j++) {
      m->a[i * BK + j] = g_rand_double_range (r, 0.1, 1.0);
      if (sparse && (i + 1) % BK == j && i != 1)
        m->a[i * BK + j] = 0.0;       /* some exact zeros */
      s += m->a[i * BK + j];
    }
    for (guint j = 0; j < BK; j++)
      m->a[i * BK + j] /= s;
    m->gauss[i].mean[0] = 2.0 * i + 0.3 * randn (r);
    m->gauss[i].mean[1] = 1.0 - i + 0.3 * randn (r);
    m->gauss[i].cov[0] = 1.0 + 0.5 * g_rand_double (r);
    m->gauss[i].cov[3] = 0.7 + 0.5 * g_rand_double (r);
    m->gauss[i].cov[1] = m->gauss[i].cov[2] = 0.2 * (g_rand_double (r) - 0.5);
    for (guint k = 0; k < 4; k++)
      m->gauss[i].cov[k] *= cov_scale;
  }
  {
    double s = 0.0;

    for (guint i = 0; i < BK; i++)
      s += m->pi[i];
    for (guint i = 0; i < BK; i++)
      m->pi[i] /= s;
  }
  g_assert_true (vp_bw_model_prepare (m, NULL));
  return m;
}

static VpBwModel *
tiny_model (GRand *r, gboolean sparse)
{
  return tiny_model_scaled (r, sparse, 1.0);
}

typedef struct {
  double loglik, entropy;
  double gamma[16 * BK];      /* n_frames ≤ 16 */
  double xi[BK * BK], start[BK], occ[BK];
} Brute;

static void
brute_force (const VpBwModel *m, const VpBwData *d, Brute *b)
{
  guint n = vp_bw_data_n_frames (d);
  const double *x = vp_bw_data_frames (d);
  double scratch[BD];

  memset (b, 0, sizeof (*b));
  for (guint s = 0; s < vp_bw_data_n_sequences (d); s++) {
    guint t0 = vp_bw_data_seq_start (d, s), T = vp_bw_data_seq_length (d, s), np = 1;
    g_autofree double *lp = NULL;
    double mx = -INFINITY, z = 0.0;

    for (guint t = 0; t < T; t++)
      np *= BK;
    lp = g_new (double, np);
    for (guint p = 0; p < np; p++) {
      guint path[16] = { 0 }, q = p;
      double l;

      for (guint t = T; t-- > 0;) {
        path[t] = q % BK;
        q /= BK;
      }
      l = log (m->pi[path[0]]);
      for (guint t = 0; t < T; t++) {
        if (t > 0)
          l += log (m->a[path[t - 1] * BK + path[t]]);
        l += vp_gaussian_logpdf (&m->gauss[path[t]], x + (t0 + t) * BD, scratch);
      }
      lp[p] = l;
      mx = MAX (mx, l);
    }
    for (guint p = 0; p < np; p++)
      z += exp (lp[p] - mx);
    b->loglik += mx + log (z);
    for (guint p = 0; p < np; p++) {
      guint path[16] = { 0 }, q = p;
      double w = exp (lp[p] - mx) / z;

      if (w == 0.0)
        continue;
      for (guint t = T; t-- > 0;) {
        path[t] = q % BK;
        q /= BK;
      }
      b->entropy -= w * log (w);
      b->start[path[0]] += w;
      for (guint t = 0; t < T; t++) {
        b->gamma[(t0 + t) * BK + path[t]] += w;
        b->occ[path[t]] += w;
        if (t > 0)
          b->xi[path[t - 1] * BK + path[t]] += w;
      }
    }
  }
  g_assert_cmpuint (n, <=, 16);
}

static VpBwData *
tiny_data (GRand *r)
{
  VpBwData *d = vp_bw_data_new (BD);
  const guint lens[3] = { 6, 4, 1 };

  for (guint s = 0; s < 3; s++) {
    double x[6 * BD];

    for (guint t = 0; t < lens[s]; t++) {
      x[t * BD] = 2.0 * g_rand_double_range (r, 0, 2) + 0.5 * randn (r);
      x[t * BD + 1] = randn (r);
    }
    vp_bw_data_add (d, x, lens[s]);
  }
  return d;
}

static void
test_estep_brute (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (1);

  for (guint trial = 0; trial < 8; trial++) {
    /* the last two: peaked emissions (log-density gaps of hundreds of nats, but under
     * the ~745 where a per-frame-shifted exp underflows, ALGORITHMS §2.1) */
    g_autoptr (VpBwModel) m = tiny_model_scaled (r, trial % 2 == 1, trial >= 6 ? 1e-2 : 1.0);
    g_autoptr (VpBwData) d = tiny_data (r);
    VpBwStats st = { 0 };
    Brute b;
    guint n = vp_bw_data_n_frames (d);

    brute_force (m, d, &b);
    g_assert_true (vp_bw_estep (m, d, &st, NULL));
    g_assert_cmpfloat_with_epsilon (st.loglik, b.loglik, 1e-10 * fabs (b.loglik));
    g_assert_cmpfloat_with_epsilon (st.path_entropy, b.entropy, 1e-10);
    g_assert_cmpfloat (st.marginal_entropy, >=, st.path_entropy / 3 - 1e-12);
    for (guint i = 0; i < n * BK; i++)
      g_assert_cmpfloat_with_epsilon (st.gamma[i], b.gamma[i], 1e-12);
    for (guint i = 0; i < BK * BK; i++) {
      g_assert_cmpfloat_with_epsilon (st.xi[i], b.xi[i], 1e-12);
      if (m->a[i] == 0.0)
        g_assert_cmpfloat (st.xi[i], ==, 0.0);
    }
    for (guint j = 0; j < BK; j++) {
      g_assert_cmpfloat_with_epsilon (st.start[j], b.start[j], 1e-12);
      g_assert_cmpfloat_with_epsilon (st.occ[j], b.occ[j], 1e-12);
    }
    vp_bw_stats_clear (&st);
  }
}

/* One epoch of training equals the M-step computed from brute-force expected counts. */
static void
test_mstep_brute (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (2);

  for (guint trial = 0; trial < 4; trial++) {
    double z = trial < 2 ? 0.0 : 1.0;
    g_autoptr (VpBwModel) m0 = tiny_model (r, trial % 2 == 1);
    g_autoptr (VpBwData) d = tiny_data (r);
    VpBwModel *m = vp_bw_model_copy (m0);
    VpBwConfig cfg;
    VpBwResult res = { 0 };
    Brute b;
    const double *x = vp_bw_data_frames (d);
    guint n = vp_bw_data_n_frames (d);
    double expect[BK];

    brute_force (m0, d, &b);
    vp_bw_config_init (&cfg, z);
    cfg.max_iterations = 1;
    cfg.trim = FALSE;
    cfg.delete_states = FALSE;
    cfg.cov_prior = 0.0;
    cfg.min_occupancy = 1e-9;
    g_assert_true (vp_bw_train (&m, d, &cfg, NULL, NULL, &res, NULL));
    g_assert_cmpuint (res.log_posterior->len, ==, 2);
    /* π and A: the entropic MAP of the expected counts */
    vp_entropic_map (b.start, BK, z, expect);
    for (guint j = 0; j < BK; j++)
      g_assert_cmpfloat_with_epsilon (m->pi[j], expect[j], 1e-10);
    for (guint i = 0; i < BK; i++) {
      vp_entropic_map (b.xi + i * BK, BK, z, expect);
      for (guint j = 0; j < BK; j++) {
        g_assert_cmpfloat_with_epsilon (m->a[i * BK + j], expect[j], 1e-10);
        if (m0->a[i * BK + j] == 0.0)
          g_assert_cmpfloat (m->a[i * BK + j], ==, 0.0);
      }
    }
    /* Gaussians: μ = Σγx/N, K = S/(N + z) */
    for (guint j = 0; j < BK; j++) {
      double N = b.occ[j], mu[BD] = { 0, 0 }, S[BD * BD] = { 0 };

      for (guint t = 0; t < n; t++)
        for (guint i = 0; i < BD; i++)
          mu[i] += b.gamma[t * BK + j] * x[t * BD + i] / N;
      for (guint t = 0; t < n; t++)
        for (guint i = 0; i < BD; i++)
          for (guint k = 0; k < BD; k++)
            S[i * BD + k] += b.gamma[t * BK + j] * (x[t * BD + i] - mu[i]) * (x[t * BD + k] - mu[k]);
      for (guint i = 0; i < BD; i++)
        g_assert_cmpfloat_with_epsilon (m->gauss[j].mean[i], mu[i], 1e-10);
      for (guint i = 0; i < BD * BD; i++)
        g_assert_cmpfloat_with_epsilon (m->gauss[j].cov[i], S[i] / (N + z), 1e-10);
    }
    /* the log posterior did not drop */
    g_assert_cmpfloat (g_array_index (res.log_posterior, double, 1), >=,
        g_array_index (res.log_posterior, double, 0));
    vp_bw_result_clear (&res);
    vp_bw_model_free (m);
  }
}

/* ---- the figure-eight experiment ------------------------------------------------ */

#define F8_AMP 100.0        /* "pixels": positions and velocities in tracker units */

/* Noisy samples of a figure-eight orbit (lemniscate of Gerono, period ≈ 50
 * frames, jittered phase rate) observed as [position, velocity]. */
static VpBwData *
figure_eight_data (guint32 seed, guint n_seq, guint T, double sp, double sv)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (seed);
  VpBwData *d = vp_bw_data_new (4);
  g_autofree double *x = g_new (double, (gsize) T * 4);

  for (guint s = 0; s < n_seq; s++) {
    double ph = g_rand_double (r) * 2 * G_PI, px = sin (ph), py = sin (ph) * cos (ph);

    for (guint t = 0; t < T; t++) {
      double nx, ny;

      ph += 2 * G_PI / 50 * (1.0 + 0.1 * randn (r));
      nx = sin (ph);
      ny = sin (ph) * cos (ph);
      x[t * 4] = F8_AMP * (nx + sp * randn (r));
      x[t * 4 + 1] = F8_AMP * (ny + sp * randn (r));
      x[t * 4 + 2] = F8_AMP * (nx - px + sv * randn (r));
      x[t * 4 + 3] = F8_AMP * (ny - py + sv * randn (r));
      px = nx;
      py = ny;
    }
    vp_bw_data_add (d, x, T);
  }
  return d;
}

typedef struct {
  guint  states, nnz;
  double perplexity, entropy_bits, total_entropy, path_entropy_rate, loglik;
  gboolean monotone;
} F8Stats;

static void
f8_stats (const VpBwModel *m, const VpBwData *d, const VpBwResult *res, F8Stats *out)
{
  VpHmm *hmm = vp_bw_model_to_hmm (m, NULL);
  VpPerplexity pp;
  VpBwStats st = { 0 };
  guint K = m->n_states;

  vp_hmm_perplexity (hmm, NULL, &pp);
  g_assert_true (vp_bw_estep (m, d, &st, NULL));
  out->states = K;
  out->nnz = vp_hmm_nnz (hmm);
  out->perplexity = pp.perplexity;
  out->entropy_bits = pp.entropy_bits;
  out->total_entropy = 0.0;
  for (guint i = 0; i < K; i++)
    out->total_entropy -= vp_neg_entropy (m->a + i * K, K);
  out->path_entropy_rate = st.path_entropy / vp_bw_data_n_frames (d);
  out->loglik = st.loglik;
  out->monotone = TRUE;
  for (guint i = 1; i < res->log_posterior->len; i++)
    if (g_array_index (res->log_posterior, double, i)
        < g_array_index (res->log_posterior, double, i - 1)
        - 1e-9 * fabs (g_array_index (res->log_posterior, double, i - 1)))
      out->monotone = FALSE;
  vp_bw_stats_clear (&st);
  vp_hmm_free (hmm);
}

/* Distance from p to the figure eight (in units of the amplitude). */
static double
f8_distance (const double *p)
{
  double best = INFINITY;

  for (guint k = 0; k < 2000; k++) {
    double ph = 2 * G_PI * k / 2000.0;

    best = MIN (best, hypot (p[0] / F8_AMP - sin (ph), p[1] / F8_AMP - sin (ph) * cos (ph)));
  }
  return best;
}

/* The geodesic through a random walk of the model: fraction of frames near
 * the figure eight, and whether both lobes are visited. */
static double
f8_walk (const VpBwModel *m, guint T, gboolean *both_lobes)
{
  guint K = m->n_states;
  VpHmm *hmm = vp_bw_model_to_hmm (m, NULL);
  g_autoptr (GRand) r = g_rand_new_with_seed (17);
  g_autofree guint *path = g_new (guint, T);
  g_autofree double *means = g_new (double, K * 4), *covs = g_new (double, K * 16);
  g_autofree double *y = g_new (double, T * 2);
  g_autoptr (VpSynth) synth = NULL;
  guint near = 0;
  gboolean left = FALSE, right = FALSE;

  for (guint j = 0; j < K; j++) {
    memcpy (means + j * 4, m->gauss[j].mean, sizeof (double) * 4);
    memcpy (covs + j * 16, m->gauss[j].cov, sizeof (double) * 16);
  }
  synth = vp_synth_new (K, 2, means, covs, NULL);
  g_assert_nonnull (synth);
  vp_hmm_sample_path (hmm, r, T, path);
  g_assert_true (vp_synth_path (synth, path, T, 1.0, NULL, y, NULL));
  for (guint t = 0; t < T; t++) {
    near += f8_distance (y + 2 * t) < 0.2;
    left |= y[2 * t] < -0.6 * F8_AMP;
    right |= y[2 * t] > 0.6 * F8_AMP;
  }
  vp_hmm_free (hmm);
  *both_lobes = left && right;
  return (double) near / T;
}

typedef struct {
  F8Stats ent, ml;
  guint   trimmed_ent, trimmed_ml, pinched;
  double  near_e;
  gboolean lobes_e;
} F8Run;

/* Entropic (Z = 1) and ML (Z = 0) training from one k-means++ start (init_seed). */
static void
f8_run (guint K0, guint S, guint T, guint32 init_seed, gboolean walk, F8Run *out)
{
  g_autoptr (VpBwData) d = figure_eight_data (42, S, T, 0.3, 0.1);
  g_autoptr (VpBwModel) init = vp_bw_model_init (d, K0, init_seed, NULL);
  VpBwModel *ent = vp_bw_model_copy (init), *ml = vp_bw_model_copy (init);
  VpBwConfig ce, cm;
  VpBwResult re = { 0 }, rm = { 0 };

  vp_bw_config_init (&ce, 1.0);
  vp_bw_config_init (&cm, 0.0);
  ce.max_iterations = cm.max_iterations = 200;
  g_assert_true (vp_bw_train (&ent, d, &ce, NULL, NULL, &re, NULL));
  g_assert_true (vp_bw_train (&ml, d, &cm, NULL, NULL, &rm, NULL));
  f8_stats (ent, d, &re, &out->ent);
  f8_stats (ml, d, &rm, &out->ml);
  out->trimmed_ent = re.transitions_trimmed;
  out->trimmed_ml = rm.transitions_trimmed;
  out->pinched = re.states_pinched;
  out->near_e = walk ? f8_walk (ent, 1000, &out->lobes_e) : 0.0;
  if (walk) {
    gboolean lobes_m;
    double near_m = f8_walk (ml, 1000, &lobes_m);

    g_test_message ("  random-walk geodesic on the curve: entropic %.1f%%, ML %.1f%%",
        100 * out->near_e, 100 * near_m);
  }
  g_test_message ("figure eight, %u frames, %u initial states, k-means++ seed %u:", S * T, K0,
      init_seed);
  for (guint k = 0; k < 2; k++) {
    const F8Stats *f = k == 0 ? &out->ent : &out->ml;

    g_test_message ("  %s %u states, %u transitions, perplexity %.3f (H %.3f bits), "
        "sum of row entropies %.2f nats, path entropy %.4f nats/frame, ln L %.1f",
        k == 0 ? "entropic:" : "ML:      ", f->states, f->nnz, f->perplexity, f->entropy_bits,
        f->total_entropy, f->path_entropy_rate, f->loglik);
  }
  if (g_getenv ("VP_TEST_VERBOSE"))
    g_printerr ("seed %u: entropic %u %u %.4f %.4f %.3f %.5f %.1f | ML %u %u %.4f %.4f %.3f %.5f\n",
        init_seed, out->ent.states, out->ent.nnz, out->ent.perplexity, out->ent.entropy_bits,
        out->ent.total_entropy, out->ent.path_entropy_rate, 100 * out->near_e, out->ml.states,
        out->ml.nnz, out->ml.perplexity, out->ml.entropy_bits, out->ml.total_entropy,
        out->ml.path_entropy_rate);
  g_assert_true (out->ent.monotone);
  g_assert_true (out->ml.monotone);
  vp_bw_result_clear (&re);
  vp_bw_result_clear (&rm);
  vp_bw_model_free (ent);
  vp_bw_model_free (ml);
}

static void
test_figure_eight (void)
{
  gboolean lt = light ();
  guint K0 = lt ? 16 : 30;
  F8Run r;
  const F8Stats *fe = &r.ent, *fm = &r.ml;

  f8_run (K0, lt ? 2 : 4, lt ? 200 : 500, 7, TRUE, &r);
  /* the contrasts of Brand's fig. 4, with margins measured on this data
   * (docs/benchmarks.md: entropic 26 states, 88 transitions, perplexity
   * 2.24, row entropies 20.8 nats; ML 30, 479, 2.69, 30.2) */
  g_assert_cmpuint (fm->states, ==, K0);                 /* ML prunes nothing */
  g_assert_cmpuint (fe->states + 2, <=, K0);             /* extinction */
  g_assert_cmpuint (r.pinched, >=, 1);                   /* by extinction trials too */
  g_assert_cmpuint (fe->nnz * 4, <, fm->nnz);            /* a sparse machine */
  g_assert_cmpfloat (fe->perplexity, <, 0.9 * fm->perplexity);
  g_assert_cmpfloat (fe->total_entropy, <, 0.8 * fm->total_entropy);
  g_assert_cmpfloat (fe->path_entropy_rate, <, 0.97 * fm->path_entropy_rate);
  g_assert_cmpuint (r.trimmed_ent, >, 0);
  g_assert_cmpuint (r.trimmed_ml, ==, 0);
  /* the geodesic through a random walk traces the figure eight */
  g_assert_true (r.lobes_e);
  g_assert_cmpfloat (r.near_e, >, 0.9);
}

/* The same from other starts: the k-means++ seeds on which the contrasts
 * were weakest when measured (docs/benchmarks.md), with looser margins. */
static void
test_figure_eight_seeds (void)
{
  static const guint32 seeds[] = { 3, 23, 29 };

  if (light ()) {
    g_test_skip ("light mode (valgrind): the full-size runs take minutes there");
    return;
  }
  for (guint i = 0; i < G_N_ELEMENTS (seeds); i++) {
    F8Run r;

    f8_run (30, 4, 500, seeds[i], FALSE, &r);
    g_assert_cmpuint (r.ml.states, ==, 30);
    g_assert_cmpuint (r.ent.states, <, 30);
    g_assert_cmpuint (r.ent.nnz * 4, <, r.ml.nnz);
    g_assert_cmpfloat (r.ent.perplexity, <, 0.95 * r.ml.perplexity);
    g_assert_cmpfloat (r.ent.total_entropy, <, 0.9 * r.ml.total_entropy);
  }
}

/* ---- monotone log posterior, determinism ---------------------------------------- */

static gboolean
count_epochs (const VpBwProgress *p, gpointer user_data)
{
  (*(guint *) user_data)++;
  return TRUE;
}

static void
test_monotone (void)
{
  g_autoptr (VpBwData) d = figure_eight_data (5, 3, light () ? 120 : 300, 0.4, 0.15);
  const double zs[] = { 1.0, 0.0, 0.5 };

  for (guint c = 0; c < G_N_ELEMENTS (zs); c++) {
    g_autoptr (VpBwModel) m = vp_bw_model_init (d, 20, 3, NULL);
    VpBwConfig cfg;
    VpBwResult res = { 0 };
    guint calls = 0;

    vp_bw_config_init (&cfg, zs[c]);
    cfg.max_iterations = 60;
    g_assert_true (vp_bw_train (&m, d, &cfg, count_epochs, &calls, &res, NULL));
    g_assert_cmpuint (calls, ==, res.iterations + 1);
    g_assert_cmpuint (res.log_posterior->len, >=, 2);
    for (guint i = 1; i < res.log_posterior->len; i++) {
      double a = g_array_index (res.log_posterior, double, i - 1);
      double b = g_array_index (res.log_posterior, double, i);

      g_assert_cmpfloat (b, >=, a - 1e-9 * fabs (a));
    }
    /* the likelihood climbs a lot from the k-means start */
    g_assert_cmpfloat (last (res.log_likelihood), >, g_array_index (res.log_likelihood, double, 0));
    vp_bw_result_clear (&res);
  }
}

static gboolean
cancel_at_3 (const VpBwProgress *p, gpointer user_data)
{
  return p->iteration < 3;
}

static gboolean
record_z (const VpBwProgress *p, gpointer user_data)
{
  g_array_append_val ((GArray *) user_data, p->z);
  return TRUE;
}

static void
test_cancel_and_annealing (void)
{
  g_autoptr (VpBwData) d = figure_eight_data (6, 2, 150, 0.3, 0.1);
  g_autoptr (VpBwModel) m = vp_bw_model_init (d, 10, 3, NULL);
  g_autoptr (GError) err = NULL;
  VpBwConfig cfg;
  VpBwResult res = { 0 };
  double zprev = -10;
  guint n_hot = 0;

  vp_bw_config_init (&cfg, 1.0);
  g_assert_false (vp_bw_train (&m, d, &cfg, cancel_at_3, NULL, &res, &err));
  g_assert_error (err, VP_ERROR, VP_ERROR_FAILED);
  g_assert_nonnull (m);
  g_assert_true (vp_bw_model_prepare (m, NULL));
  vp_bw_result_clear (&res);

  /* annealing: z climbs from −1 to 1, then the history is monotone */
  cfg.anneal = TRUE;
  cfg.max_iterations = 40;
  {
    g_autoptr (VpBwModel) m2 = vp_bw_model_init (d, 10, 3, NULL);
    GArray *zs = g_array_new (FALSE, FALSE, sizeof (double));
    guint first_final = 0;

    g_assert_true (vp_bw_train (&m2, d, &cfg, record_z, zs, &res, NULL));
    for (guint i = 0; i < zs->len; i++) {
      double z = g_array_index (zs, double, i);

      g_assert_cmpfloat (z, >=, zprev);
      zprev = z;
      n_hot += z < 0.0;
      if (first_final == 0 && z == 1.0)
        first_final = i;
    }
    g_assert_cmpfloat (g_array_index (zs, double, 0), ==, -1.0);
    g_assert_cmpuint (n_hot, >, 0);
    g_assert_cmpfloat (zprev, ==, 1.0);
    for (guint i = first_final + 1; i < res.log_posterior->len; i++)
      g_assert_cmpfloat (g_array_index (res.log_posterior, double, i), >=,
          g_array_index (res.log_posterior, double, i - 1) - 1e-9 * fabs (g_array_index (res.log_posterior, double, i - 1)));
    g_array_unref (zs);
    vp_bw_result_clear (&res);
  }
}

static void
test_bw_deterministic (void)
{
  g_autoptr (VpBwData) d = figure_eight_data (8, 2, 200, 0.3, 0.1);
  VpBwModel *m[2];
  VpBwConfig cfg;

  vp_bw_config_init (&cfg, 1.0);
  cfg.max_iterations = 30;
  for (guint k = 0; k < 2; k++) {
    m[k] = vp_bw_model_init (d, 12, 99, NULL);
    g_assert_true (vp_bw_train (&m[k], d, &cfg, NULL, NULL, NULL, NULL));
  }
  g_assert_cmpuint (m[0]->n_states, ==, m[1]->n_states);
  g_assert_cmpmem (m[0]->a, sizeof (double) * m[0]->n_states * m[0]->n_states, m[1]->a,
      sizeof (double) * m[1]->n_states * m[1]->n_states);
  for (guint j = 0; j < m[0]->n_states; j++)
    g_assert_cmpmem (m[0]->gauss[j].cov, sizeof (double) * 16, m[1]->gauss[j].cov,
        sizeof (double) * 16);
  vp_bw_model_free (m[0]);
  vp_bw_model_free (m[1]);
}

/* ---- remapping ------------------------------------------------------------------ */

static void
test_remap (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (4);
  const guint n = 400, K = 2, V = 3;
  g_autofree double *gamma = g_new0 (double, n * K), *a = g_new (double, n * V);
  double mean[3], std[3];
  VpGaussian g[2];
  VpRemapConfig rc;

  for (guint t = 0; t < n; t++) {
    guint s = t % 2;

    gamma[t * K + s] = 1.0;
    for (guint i = 0; i < V; i++)
      a[t * V + i] = (s ? 2.0 : -2.0) * (i == 0) + 0.5 * randn (r) + (i == 2 ? 7.0 : 0.0);
  }
  a[2] = 7.0;
  vp_zscore_fit (a, n, V, mean, std);
  g_assert_cmpfloat_with_epsilon (mean[2], 7.0, 0.1);
  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < V; i++)
      a[t * V + i] = (a[t * V + i] - mean[i]) / std[i];
  for (guint j = 0; j < K; j++)
    vp_gaussian_init (&g[j], V);
  vp_remap_config_init (&rc);
  g_assert_true (vp_remap_gaussians (gamma, n, K, a, V, &rc, g, NULL));
  /* state means on dimension 0 at ±2/std, within-state variance small there */
  g_assert_cmpfloat (g[0].mean[0], <, -0.9);
  g_assert_cmpfloat (g[1].mean[0], >, 0.9);
  g_assert_cmpfloat (g[0].cov[0], <, 0.1);
  g_assert_cmpfloat_with_epsilon (g[0].cov[4], 1.0, 0.2);
  for (guint j = 0; j < K; j++)
    vp_gaussian_clear (&g[j]);
  /* constant features get std 1 */
  {
    const double c[6] = { 5, 5, 5, 5, 5, 5 };
    double m1, s1;

    vp_zscore_fit (c, 6, 1, &m1, &s1);
    g_assert_cmpfloat (m1, ==, 5.0);
    g_assert_cmpfloat (s1, ==, 1.0);
  }
}

/* ---- whole puppets from data drawn from the built-in puppet ---------------------- */

typedef struct {
  guint  T;
  float *points, *pose, *voice;
  double *coef;            /* T × C of the generating part */
} Synthetic;

static void
synthetic_clear (Synthetic *s)
{
  g_free (s->points);
  g_free (s->pose);
  g_free (s->voice);
  g_free (s->coef);
}

/* T frames from the built-in whole-face puppet: a state path from its HMM, the
 * face coefficients along the geodesic through it plus noise, the points, a
 * head pose that follows the states, and the voice from the states' voice
 * Gaussians (un-normalised; the built-in normalisation is the identity). */
static void
synthetic_builtin (const VpPuppet *pp, guint32 seed, guint T, Synthetic *out)
{
  const VpPuppetPart *part = &pp->parts[0];
  guint K = part->n_states, C = part->n_pc, P = pp->n_points, V = pp->voice_dims;
  g_autoptr (GRand) r = g_rand_new_with_seed (seed);
  g_autofree guint *path = g_new (guint, T);
  g_autofree double *means = g_new (double, K * 2 * C), *covs = g_new (double, K * 4 * C * C);
  g_autofree double *v = g_new (double, V);
  g_autoptr (VpSynth) synth = NULL;

  for (guint j = 0; j < K; j++) {
    memcpy (means + j * 2 * C, part->face[j].mean, sizeof (double) * 2 * C);
    memcpy (covs + j * 4 * C * C, part->face[j].cov, sizeof (double) * 4 * C * C);
  }
  synth = vp_synth_new (K, C, means, covs, NULL);
  out->T = T;
  out->coef = g_new (double, T * C);
  out->points = g_new (float, T * 2 * P);
  out->pose = g_new (float, T * 4);
  out->voice = g_new (float, T * V);
  vp_hmm_sample_path (part->hmm, r, T, path);
  g_assert_true (vp_synth_path (synth, path, T, 1.0, NULL, out->coef, NULL));
  for (guint t = 0; t < T; t++) {
    double *c = out->coef + t * C;
    const double *cc[1] = { c };

    for (guint k = 0; k < C; k++)
      c[k] += 0.05 * part->basis_sd[k] * randn (r);
    vp_puppet_points (pp, cc, 1.0, out->points + t * 2 * P);
    for (guint i = 0; i < 2 * P; i++)
      out->points[t * 2 * P + i] += (float) (0.002 * randn (r));
    out->pose[t * 4 + 0] = (float) (320.0 + 8.0 * c[0] / part->basis_sd[0] + 0.5 * randn (r));
    out->pose[t * 4 + 1] = (float) (240.0 + 3.0 * sin (0.05 * t) + 0.5 * randn (r));
    out->pose[t * 4 + 2] = (float) exp (0.02 * c[1] / part->basis_sd[1] + 0.002 * randn (r));
    out->pose[t * 4 + 3] = (float) (0.03 * sin (0.02 * t) + 0.003 * randn (r));
    vp_gaussian_sample (&part->voice[path[t]], r, v);
    for (guint i = 0; i < V; i++)
      out->voice[t * V + i] = (float) (pp->voice_mean[i] + pp->voice_std[i] * v[i]);
  }
}

static void
train_config (VpTrainConfig *cfg, const VpPuppet *pp)
{
  vp_train_config_init (cfg);
  cfg->layout = "ibug68";
  cfg->n_points = pp->n_points;
  cfg->voice_dims = pp->voice_dims;
  cfg->voice_kinds = "builtin";
  cfg->n_states = light () ? 10 : 16;
  cfg->max_iterations = light () ? 15 : 60;
  cfg->seed = 1;
  cfg->n_context = 0;   /* the plain front end; test_puppet_context has the other */
}

static VpPuppet *
train_on (const VpTrainConfig *cfg, Synthetic *seqs, guint n_seqs, GError **error)
{
  g_autoptr (VpTrain) tr = vp_train_new (cfg, error);

  if (tr == NULL)
    return NULL;
  for (guint s = 0; s < n_seqs; s++)
    if (!vp_train_add_sequence (tr, seqs[s].points, seqs[s].pose, seqs[s].voice, seqs[s].T, error))
      return NULL;
  return vp_train_run (tr, NULL, NULL, error);
}

/* Eq. 7 (ratio of sums) of the points predicted from held-out voice, as
 * displacements from the trained mean face: Viterbi on the voice, geodesic,
 * points. */
static double path_error (const VpPuppet *pp, const Synthetic *ho, const guint *path);

static double
held_out_error (const VpPuppet *pp, const Synthetic *ho)
{
  const VpPuppetPart *part = &pp->parts[0];
  guint T = ho->T, V = pp->voice_dims, K = part->n_states;
  g_autofree double *z = g_new (double, T * V), *logb = g_new (double, T * K);
  g_autofree guint *path = g_new (guint, T);

  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < V; i++)
      z[t * V + i] = (ho->voice[t * V + i] - pp->voice_mean[i]) / pp->voice_std[i];
  vp_gaussian_logpdf_frames (part->voice, K, z, T, logb);
  g_assert_cmpfloat (vp_hmm_viterbi (part->hmm, logb, T, path), >, -INFINITY);
  return path_error (pp, ho, path);
}

/* Eq. 7 of the points synthesised along a state path of part 0 (whole-face puppets). */
static double
path_error (const VpPuppet *pp, const Synthetic *ho, const guint *path)
{
  const VpPuppetPart *part = &pp->parts[0];
  guint T = ho->T, K = part->n_states, D = vp_puppet_part_dim (part);
  guint P = pp->n_points;
  g_autofree double *means = g_new (double, K * 2 * D), *covs = g_new (double, K * 4 * D * D);
  g_autofree double *y = g_new (double, T * D);
  g_autofree float *pts = g_new (float, 2 * P);
  g_autoptr (VpSynth) synth = NULL;
  double num = 0.0, den = 0.0;

  for (guint j = 0; j < K; j++) {
    memcpy (means + j * 2 * D, part->face[j].mean, sizeof (double) * 2 * D);
    memcpy (covs + j * 4 * D * D, part->face[j].cov, sizeof (double) * 4 * D * D);
  }
  synth = vp_synth_new (K, D, means, covs, NULL);
  g_assert_nonnull (synth);
  g_assert_true (vp_synth_path (synth, path, T, 1.0, NULL, y, NULL));
  for (guint t = 0; t < T; t++) {
    const double *cc[1] = { y + t * D };

    vp_puppet_points (pp, cc, 1.0, pts);
    for (guint i = 0; i < 2 * P; i++) {
      double xt = ho->points[t * 2 * P + i] - pp->mean_face[i], yt = pts[i] - pp->mean_face[i];

      num += (xt - yt) * (xt - yt);
      den += (xt + yt) * (xt + yt);
    }
  }
  return num / den;
}

static gboolean
has_key (GVariant *dict, const char *key, const char *type)
{
  g_autoptr (GVariant) v = g_variant_lookup_value (dict, key, G_VARIANT_TYPE (type));

  return v != NULL;
}

static void
test_puppet_builtin (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  guint T = light () ? 300 : 900;
  Synthetic seqs[3], ho;
  VpTrainConfig cfg;
  g_autoptr (VpPuppet) pp = NULL;
  g_autoptr (GError) err = NULL;
  g_autoptr (GVariant) lp = NULL, parts = NULL;
  double e;

  for (guint s = 0; s < 3; s++)
    synthetic_builtin (src, 100 + s, T / 3, &seqs[s]);
  synthetic_builtin (src, 999, light () ? 200 : 400, &ho);
  train_config (&cfg, src);
  pp = train_on (&cfg, seqs, 3, &err);
  g_assert_no_error (err);
  g_assert_nonnull (pp);
  g_assert_true (vp_puppet_validate (pp, NULL));
  g_assert_cmpuint (pp->n_parts, ==, 1);
  g_assert_cmpstr (pp->parts[0].name, ==, "face");
  g_assert_cmpuint (pp->parts[0].n_pose, ==, 0);
  g_assert_cmpuint (pp->parts[0].n_pc, >=, 3);
  g_assert_cmpuint (pp->parts[0].n_pc, <=, 8);
  g_assert_cmpuint (pp->voice_dims, ==, 8);
  g_assert_cmpstr (pp->voice_kinds, ==, "builtin");
  g_assert_cmpint (pp->fps_n, ==, 30000);
  g_assert_cmpstr (pp->layout, ==, "ibug68");
  /* metadata */
  g_assert_true (has_key (pp->metadata, "frames", "t"));
  g_assert_true (has_key (pp->metadata, "states-initial", "u"));
  g_assert_true (has_key (pp->metadata, "states-final", "u"));
  g_assert_true (has_key (pp->metadata, "perplexity", "d"));
  g_assert_true (has_key (pp->metadata, "entropy-rate", "d"));
  g_assert_true (has_key (pp->metadata, "context", "d"));
  {
    guint64 frames = 0;
    guint s0 = 0, s1 = 0;

    g_variant_lookup (pp->metadata, "frames", "t", &frames);
    g_variant_lookup (pp->metadata, "states-initial", "u", &s0);
    g_variant_lookup (pp->metadata, "states-final", "u", &s1);
    g_assert_cmpuint (frames, ==, 3 * (T / 3 - 1));
    g_assert_cmpuint (s0, ==, cfg.n_states);
    g_assert_cmpuint (s1, ==, pp->parts[0].n_states);
    g_assert_cmpuint (s1, <=, s0);
  }
  lp = g_variant_lookup_value (pp->metadata, "log-posterior", G_VARIANT_TYPE ("ad"));
  g_assert_nonnull (lp);
  {
    gsize n;
    const double *h = g_variant_get_fixed_array (lp, &n, sizeof (double));

    g_assert_cmpuint (n, >=, 2);
    for (gsize i = 1; i < n; i++)
      g_assert_cmpfloat (h[i], >=, h[i - 1] - 1e-9 * fabs (h[i - 1]));
  }
  parts = g_variant_lookup_value (pp->metadata, "parts", G_VARIANT_TYPE ("aa{sv}"));
  g_assert_nonnull (parts);
  g_assert_cmpuint (g_variant_n_children (parts), ==, 1);
  {
    g_autoptr (GVariant) p0 = g_variant_get_child_value (parts, 0);

    for (guint k = 0; k < 6; k++) {
      static const char *const keys[] = { "perplexity-occupancy", "context-occupancy",
        "marginal-entropy", "transitions", "pca-variance", "log-likelihood" };
      static const char *const types[] = { "d", "d", "d", "u", "d", "ad" };

      g_assert_true (has_key (p0, keys[k], types[k]));
    }
  }
  /* the puppet drives synthesis: Viterbi from held-out voice recovers the face
   * much better than the mean face (Err = 1) */
  e = held_out_error (pp, &ho);
  g_test_message ("held-out Err (eq. 7) from voice: %.4f (mean face: 1)", e);
  g_assert_cmpfloat (e, <, 0.5);
  /* file round trip */
  {
    g_autofree gchar *dir = g_dir_make_tmp ("vp-train-XXXXXX", NULL);
    g_autofree gchar *path = g_build_filename (dir, "t.puppet", NULL);
    g_autoptr (VpPuppet) back = NULL;

    g_assert_true (vp_puppet_save (pp, path, NULL));
    back = vp_puppet_load (path, &err);
    g_assert_no_error (err);
    g_assert_cmpuint (back->parts[0].n_states, ==, pp->parts[0].n_states);
    g_remove (path);
    g_rmdir (dir);
  }
  for (guint s = 0; s < 3; s++)
    synthetic_clear (&seqs[s]);
  synthetic_clear (&ho);
}

/* The voice config of a trained puppet: what the analyzer's silence cuts
 * need, from the feature layout (docs/features.md: groups in the order lpc,
 * lpc-cepstra, rasta-plp, plp, formants, bands; lpc p + 1, lpc-cepstra p,
 * rasta-plp 13, formants 7, bands E_low, E_mid, E_tot, voicing), and a
 * silence threshold that separates the training pauses from the speech. */
typedef struct {
  const char *kinds;
  guint       V;
  gint        energy;     /* expected energy-index, −1: none */
  guint       lpc_order;  /* expected lpc-order, 0: none */
} LayoutCase;

static void
test_puppet_voice_config (void)
{
  static const LayoutCase cases[] = {
    { "lpc-cepstra,rasta-plp,formants,bands", 42, 18 + 13 + 7 + 2, 18 },   /* the default */
    { "lpc,bands", 17, 13 + 2, 12 },
    { "bands", 4, 2, 0 },
    { "rasta-plp,formants", 20, -1, 0 },          /* no energy group */
    { "bands", 5, -1, 0 },                        /* not a vpfeatures vector of that length */
    { "builtin", 8, -1, 0 },
  };
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  const guint T = 300;
  Synthetic syn;

  synthetic_builtin (src, 61, T, &syn);
  for (guint c = 0; c <= G_N_ELEMENTS (cases); c++) {
    /* the last round: a config given by the caller is kept */
    const LayoutCase *lc = &cases[MIN (c, G_N_ELEMENTS (cases) - 1)];
    gboolean given = c == G_N_ELEMENTS (cases);
    guint V = given ? 4 : lc->V;
    g_autoptr (GRand) r = g_rand_new_with_seed (62 + c);
    g_autofree float *voice = g_new (float, T * V);
    g_autoptr (VpPuppet) pp = NULL;
    g_autoptr (GError) err = NULL;
    VpTrainConfig cfg;
    Synthetic seq = syn;
    gint32 idx = -1;
    guint32 order = 0;
    double thr = NAN;
    guint silent_pauses = 0, silent_speech = 0, n_pause = 0;

    for (guint t = 0; t < T; t++) {
      gboolean pause = t % 100 >= 80;

      for (guint i = 0; i < V; i++)
        voice[t * V + i] = (float) (syn.voice[t * 8 + i % 8] + 0.1 * randn (r));
      if (lc->energy >= 0 || given) {
        guint e = given ? 1 : (guint) lc->energy;

        voice[t * V + e] = pause ? (float) (-23.03 + 0.01 * randn (r)) : (float) (-4 + randn (r));
      }
    }
    vp_train_config_init (&cfg);
    cfg.n_points = src->n_points;
    cfg.voice_dims = V;
    cfg.voice_kinds = given ? "bands" : lc->kinds;
    if (given)
      cfg.voice_config = g_variant_new_parsed ("{'energy-index': <int32 1>, "
          "'silence-threshold': <-0.25>, 'lpc-order': <uint32 7>}");
    cfg.n_states = 6;
    cfg.max_iterations = 3;
    cfg.seed = 1;
    cfg.n_context = 0;   /* with it the energy is no model feature (test_puppet_context) */
    seq.voice = voice;
    pp = train_on (&cfg, &seq, 1, &err);
    g_assert_no_error (err);
    if (given) {
      g_assert_true (g_variant_lookup (pp->voice_config, "energy-index", "i", &idx));
      g_assert_cmpint (idx, ==, 1);
      g_assert_true (g_variant_lookup (pp->voice_config, "silence-threshold", "d", &thr));
      g_assert_cmpfloat (thr, ==, -0.25);
      g_assert_true (g_variant_lookup (pp->voice_config, "lpc-order", "u", &order));
      g_assert_cmpuint (order, ==, 7);
      continue;
    }
    {
      g_autofree gchar *txt = g_variant_print (pp->voice_config, TRUE);

      g_test_message ("%s, %u dims: %s", lc->kinds, V, txt);
    }
    if (lc->lpc_order > 0) {
      g_assert_true (g_variant_lookup (pp->voice_config, "lpc-order", "u", &order));
      g_assert_cmpuint (order, ==, lc->lpc_order);
    } else {
      g_assert_false (g_variant_lookup (pp->voice_config, "lpc-order", "u", &order));
    }
    if (lc->energy < 0) {
      g_assert_false (g_variant_lookup (pp->voice_config, "energy-index", "i", &idx));
      g_assert_false (g_variant_lookup (pp->voice_config, "silence-threshold", "d", &thr));
      continue;
    }
    g_assert_true (g_variant_lookup (pp->voice_config, "energy-index", "i", &idx));
    g_assert_cmpint (idx, ==, lc->energy);
    g_assert_true (g_variant_lookup (pp->voice_config, "silence-threshold", "d", &thr));
    g_assert_true (isfinite (thr));
    /* the exports' silence rule with it: every pause frame silent, (nearly) no speech frame */
    for (guint t = 1; t < T; t++) {
      gboolean pause = t % 100 >= 80;
      guint8 sil = vp_puppet_frame_silent (pp, voice + t * V);

      g_assert_cmpuint (sil, <=, 1);
      n_pause += pause;
      silent_pauses += pause && sil;
      silent_speech += !pause && sil;
    }
    g_assert_cmpuint (silent_pauses, ==, n_pause);
    g_assert_cmpuint (silent_speech, ==, 0);
    /* a puppet trained before the voice config recorded "energy-index" (and
     * the threshold): the analyzer still finds the energy through the kinds
     * and cuts the stream once per pause (three pauses of 20 frames) */
    if (!given) {
      GVariantDict d;
      VpAnalyzer *an;
      guint cuts = 0;

      g_variant_dict_init (&d, pp->voice_config);
      g_variant_dict_remove (&d, "energy-index");
      g_variant_dict_remove (&d, "silence-threshold");
      g_variant_unref (pp->voice_config);
      pp->voice_config = g_variant_ref_sink (g_variant_dict_end (&d));
      an = vp_analyzer_new (pp, VP_DECODER_WHOLE, FALSE, 10);
      g_assert_true (vp_analyzer_can_split (an));
      for (guint t = 0; t < T; t++)
        cuts += (vp_analyzer_push (an, voice + t * V) & VP_ANALYZER_UTTERANCE_END) != 0;
      g_assert_cmpuint (cuts, ==, 3);
      vp_analyzer_free (an);
    }
  }
  synthetic_clear (&syn);
}

/* LDA of soft classes (vp_remap_fit_lda, streamed over chunks of rows):
 * three classes in 6 dimensions, separated along two directions, soft
 * memberships. Checked against the scatters computed here from their
 * definitions (centred sums): S_b v = λ S_w' v with S_w' the loaded S_w, λ in
 * decreasing order, vᵀ S_w' v = N (unit within-class variance), different
 * directions S_w'-orthogonal. 600 rows: three chunks of the streamed sums. */
static void
test_remap_lda (void)
{
  const guint n = 600, K = 3, D = 6, od = 2;
  const double reg = 1e-3;
  g_autoptr (GRand) r = g_rand_new_with_seed (31);
  g_autofree double *x = g_new (double, n * D), *g = g_new (double, n * K);
  g_autofree double *proj = g_new (double, od * D);
  double sw[6][6] = { { 0 } }, sb[6][6] = { { 0 } }, mu[6] = { 0 }, mk[3][6] = { { 0 } };
  double occ[3] = { 0 }, total = 0, tr = 0, lam[2];
  g_autoptr (GError) err = NULL;

  for (guint t = 0; t < n; t++) {
    guint c = t % K;
    double soft = 0.1 + 0.2 * g_rand_double (r);

    for (guint j = 0; j < K; j++)
      g[t * K + j] = j == c ? 1.0 - soft : soft / 2;
    for (guint i = 0; i < D; i++)
      x[t * D + i] = randn (r) * (1.0 + 0.3 * i);
    x[t * D + 0] += 3.0 * c;                  /* the classes differ along x0 … */
    x[t * D + 3] += c == 1 ? 2.0 : 0.0;       /* … and x3 */
    x[t * D + 1] += 0.5 * x[t * D + 0];       /* correlated within class */
  }
  g_assert_true (vp_remap_fit_lda (g, n, K, x, D, od, reg, proj, &err));
  g_assert_no_error (err);
  /* the scatters from their definitions */
  for (guint t = 0; t < n; t++)
    for (guint j = 0; j < K; j++) {
      occ[j] += g[t * K + j];
      for (guint i = 0; i < D; i++)
        mk[j][i] += g[t * K + j] * x[t * D + i];
    }
  for (guint j = 0; j < K; j++) {
    total += occ[j];
    for (guint i = 0; i < D; i++) {
      mu[i] += mk[j][i];
      mk[j][i] /= occ[j];
    }
  }
  for (guint i = 0; i < D; i++)
    mu[i] /= total;
  for (guint t = 0; t < n; t++)
    for (guint j = 0; j < K; j++)
      for (guint a = 0; a < D; a++)
        for (guint b = 0; b < D; b++)
          sw[a][b] += g[t * K + j] * (x[t * D + a] - mk[j][a]) * (x[t * D + b] - mk[j][b]);
  for (guint j = 0; j < K; j++)
    for (guint a = 0; a < D; a++)
      for (guint b = 0; b < D; b++)
        sb[a][b] += occ[j] * (mk[j][a] - mu[a]) * (mk[j][b] - mu[b]);
  for (guint a = 0; a < D; a++)
    tr += sw[a][a];
  for (guint a = 0; a < D; a++)
    sw[a][a] += reg * tr / D + 1e-12 * total;
  for (guint q = 0; q < od; q++) {
    const double *v = proj + q * D;
    double bv[6], wv[6], vwv = 0, vbv = 0, res = 0, norm = 0;

    for (guint a = 0; a < D; a++) {
      bv[a] = wv[a] = 0;
      for (guint b = 0; b < D; b++) {
        bv[a] += sb[a][b] * v[b];
        wv[a] += sw[a][b] * v[b];
      }
      vwv += v[a] * wv[a];
      vbv += v[a] * bv[a];
    }
    lam[q] = vbv / vwv;
    for (guint a = 0; a < D; a++) {
      res += (bv[a] - lam[q] * wv[a]) * (bv[a] - lam[q] * wv[a]);
      norm += bv[a] * bv[a];
    }
    g_assert_cmpfloat (sqrt (res), <, 1e-8 * sqrt (norm));
    g_assert_cmpfloat_with_epsilon (vwv, total, 1e-8 * total);
    if (q > 0) {
      double cross = 0;

      for (guint a = 0; a < D; a++)
        for (guint b = 0; b < D; b++)
          cross += proj[a] * sw[a][b] * v[b];
      g_assert_cmpfloat (fabs (cross), <, 1e-8 * total);
    }
  }
  g_assert_cmpfloat (lam[0], >=, lam[1]);
  g_assert_cmpfloat (lam[1], >, 0.05);   /* two real discriminant directions */
  /* the most discriminant direction is mostly x0 − ½ x1 (the within-class correlation removed) */
  g_assert_cmpfloat (fabs (proj[0]), >, fabs (proj[2]) + fabs (proj[4]) + fabs (proj[5]));
}

static void
test_puppet_deterministic (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  Synthetic seqs[2];
  VpTrainConfig cfg;
  g_autoptr (GBytes) b1 = NULL, b2 = NULL, b3 = NULL;

  for (guint s = 0; s < 2; s++)
    synthetic_builtin (src, 7 + s, light () ? 120 : 250, &seqs[s]);
  train_config (&cfg, src);
  cfg.n_states = 8;
  cfg.max_iterations = light () ? 8 : 25;
  for (guint k = 0; k < 3; k++) {
    g_autoptr (VpPuppet) pp = NULL;

    cfg.seed = k < 2 ? 5 : 6;
    pp = train_on (&cfg, seqs, 2, NULL);
    g_assert_nonnull (pp);
    if (k == 0)
      b1 = vp_puppet_serialize (pp);
    else if (k == 1)
      b2 = vp_puppet_serialize (pp);
    else
      b3 = vp_puppet_serialize (pp);
  }
  /* same seed: bit-identical file; another seed: another model */
  g_assert_true (g_bytes_equal (b1, b2));
  g_assert_false (g_bytes_equal (b1, b3));
  for (guint s = 0; s < 2; s++)
    synthetic_clear (&seqs[s]);
}

/* Every training sequence ends in the same distinctive stretch (the
 * sentence-final silence of real data): its state is never left in the
 * training data, so the estimate is absorbing. The stored puppet must let it
 * go: a_ii ≈ 1 − (sequences ending there) / (its frames), not 1. */
static void
test_puppet_final_state_leaves (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) pp = NULL;
  g_autoptr (GRand) r = g_rand_new_with_seed (11);
  const guint n_seq = 3, body = light () ? 120 : 200, tail = 40;
  guint P = src->n_points, V = src->voice_dims, K, end_state = 0;
  Synthetic seqs[3], full[3];
  VpTrainConfig cfg;
  double a_end;

  for (guint s = 0; s < n_seq; s++) {
    Synthetic *f = &full[s];

    synthetic_builtin (src, 21 + s, body, &seqs[s]);
    f->T = body + tail;
    f->coef = NULL;
    f->points = g_new (float, f->T * 2 * P);
    f->pose = g_new (float, f->T * 4);
    f->voice = g_new (float, f->T * V);
    memcpy (f->points, seqs[s].points, sizeof (float) * body * 2 * P);
    memcpy (f->pose, seqs[s].pose, sizeof (float) * body * 4);
    memcpy (f->voice, seqs[s].voice, sizeof (float) * body * V);
    for (guint t = body; t < f->T; t++) {
      /* the mouth moved well away from anything the body does, a loud
       * distinctive voice, a little noise */
      for (guint i = 0; i < 2 * P; i++)
        f->points[t * 2 * P + i] = src->mean_face[i] + (float) (0.002 * randn (r))
            + (i / 2 >= 48 && i % 2 == 1 ? 0.25f : 0.0f);
      memcpy (f->pose + t * 4, seqs[s].pose + (body - 1) * 4, sizeof (float) * 4);
      for (guint i = 0; i < V; i++)
        f->voice[t * V + i] = (float) (src->voice_mean[i] + src->voice_std[i] * (8.0 + randn (r)));
    }
  }
  train_config (&cfg, src);
  cfg.n_states = 8;
  cfg.max_iterations = light () ? 10 : 30;
  pp = train_on (&cfg, full, n_seq, NULL);
  g_assert_nonnull (pp);
  K = pp->parts[0].n_states;
  /* the final stretch's states have the loud voice (z > 1 in dimension 0;
   * EM may give its first frames a state of their own); the one the
   * sequences end in dwells longest */
  a_end = -1;
  for (guint j = 0; j < K; j++) {
    double a = vp_hmm_transition (pp->parts[0].hmm, j, j);

    g_test_message ("state %u: voice %.2f, a_ii %.4f", j, pp->parts[0].voice[j].mean[0], a);
    if (pp->parts[0].voice[j].mean[0] > 1.0 && a > a_end) {
      a_end = a;
      end_state = j;
    }
  }
  g_test_message ("final state %u: a_ii = %.4f", end_state, a_end);
  g_assert_cmpfloat (a_end, >, 0.9);     /* it dwells (40-frame stretches) … */
  g_assert_cmpfloat (a_end, <, 0.999);   /* … and leaves: ≈ 1 − 3/120 */
  for (guint j = 0; j < K; j++) {
    double row = 0;

    for (guint k = 0; k < K; k++)
      row += vp_hmm_transition (pp->parts[0].hmm, j, k);
    g_assert_cmpfloat (fabs (row - 1.0), <, 1e-9);
  }
  for (guint s = 0; s < n_seq; s++) {
    synthetic_clear (&seqs[s]);
    synthetic_clear (&full[s]);
  }
}

static void
test_puppet_split_pose (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  Synthetic seqs[2];
  VpTrainConfig cfg;
  g_autoptr (GError) err = NULL;

  for (guint s = 0; s < 2; s++)
    synthetic_builtin (src, 30 + s, light () ? 200 : 400, &seqs[s]);
  train_config (&cfg, src);
  cfg.n_states = light () ? 8 : 12;
  cfg.max_iterations = light () ? 10 : 30;
  cfg.split = TRUE;
  cfg.pose = TRUE;
  {
    g_autoptr (VpPuppet) pp = train_on (&cfg, seqs, 2, &err);
    const VpPuppetPart *up, *lo;

    g_assert_no_error (err);
    g_assert_cmpuint (pp->n_parts, ==, 2);
    up = &pp->parts[0];
    lo = &pp->parts[1];
    g_assert_cmpstr (up->name, ==, "upper");
    g_assert_cmpstr (lo->name, ==, "lower");
    g_assert_cmpuint (up->n_points, ==, 31);          /* 17–47 */
    g_assert_cmpuint (lo->n_points, ==, 37);          /* 0–16, 48–67 */
    g_assert_cmpuint (up->n_pose, ==, 4);
    g_assert_cmpuint (lo->n_pose, ==, 0);
    g_assert_cmpuint (up->face[0].dim, ==, 2 * (up->n_pc + 4));
    /* the pose means are in the header's units: tx around 320 pixels, ln scale near 0 */
    for (guint j = 0; j < up->n_states; j++) {
      g_assert_cmpfloat_with_epsilon (up->face[j].mean[up->n_pc], 320.0, 30.0);
      g_assert_cmpfloat (fabs (up->face[j].mean[up->n_pc + 2]), <, 0.2);
    }
    g_assert_true (vp_puppet_validate (pp, NULL));
  }
  for (guint s = 0; s < 2; s++)
    synthetic_clear (&seqs[s]);
}

/* The model features of the context front end computed here from the
 * definition (vp-analyzer.h, VpTrainConfig.context_*): z-scored with
 * context-mean/std, spliced at the offsets with neighbours clamped to the
 * sequence, projected (T × dims, before the puppet's voice z-score). */
static double *
context_features (const VpPuppet *pp, const Synthetic *sq)
{
  g_autoptr (GVariant) vo = g_variant_lookup_value (pp->voice_config, "context-offsets", G_VARIANT_TYPE ("ai"));
  g_autoptr (GVariant) vm = g_variant_lookup_value (pp->voice_config, "context-mean", G_VARIANT_TYPE ("ad"));
  g_autoptr (GVariant) vs = g_variant_lookup_value (pp->voice_config, "context-std", G_VARIANT_TYPE ("ad"));
  g_autoptr (GVariant) vp = g_variant_lookup_value (pp->voice_config, "context-projection", G_VARIANT_TYPE ("ad"));
  gsize m, V, np, ns;
  const gint32 *off = g_variant_get_fixed_array (vo, &m, sizeof (gint32));
  const double *mean = g_variant_get_fixed_array (vm, &V, sizeof (double));
  const double *sd = g_variant_get_fixed_array (vs, &ns, sizeof (double));
  const double *proj = g_variant_get_fixed_array (vp, &np, sizeof (double));
  guint od = pp->voice_dims, D = (guint) (m * V);
  double *out = g_new0 (double, (gsize) sq->T * od);

  g_assert_cmpuint (ns, ==, V);
  g_assert_cmpuint (np, ==, (gsize) od * D);
  for (guint t = 0; t < sq->T; t++)
    for (guint r = 0; r < od; r++) {
      double acc = 0;

      for (guint k = 0; k < m; k++) {
        gint tt = CLAMP ((gint) t + off[k], 0, (gint) sq->T - 1);

        for (guint i = 0; i < V; i++)
          acc += proj[(gsize) r * D + k * V + i] * (sq->voice[(gsize) tt * V + i] - mean[i]) / sd[i];
      }
      out[(gsize) t * od + r] = acc;
    }
  return out;
}

/* Frames pushed before the first frame is decided, fixed lag. */
static guint
first_decision (const VpPuppet *pp, const Synthetic *sq, guint lag)
{
  VpAnalyzer *an = vp_analyzer_new (pp, lag, FALSE, 0);
  guint32 st[2];
  guint n = 0;

  while (n < sq->T) {
    vp_analyzer_push (an, sq->voice + (gsize) n * vp_analyzer_input_dims (an));
    n++;
    if (vp_analyzer_pop (an, st, NULL))
      break;
  }
  vp_analyzer_free (an);
  return n;
}

/* The trainer's spliced-context front end (the default): consistent
 * "context-*" keys, train/test agreement, decoding through vp_analyzer, the
 * look-ahead, split puppets. */
static void
test_puppet_context (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  guint T = light () ? 300 : 900, V = src->voice_dims, U = 0;
  Synthetic seqs[3], ho;
  VpTrainConfig cfg, def;
  g_autoptr (VpPuppet) pp = NULL, plain = NULL;
  g_autoptr (GError) err = NULL;
  static const gint want[] = { -4, -2, 0, 2, 4 };

  for (guint s = 0; s < 3; s++)
    synthetic_builtin (src, 100 + s, T / 3, &seqs[s]);
  synthetic_builtin (src, 999, light () ? 200 : 400, &ho);
  vp_train_config_init (&def);
  train_config (&cfg, src);
  /* the default: offsets −4, −2, 0, 2, 4 and 20 dims */
  g_assert_cmpuint (def.n_context, ==, 5);
  g_assert_cmpuint (def.context_dims, ==, 20);
  g_assert_true (vp_train_config_set_context (&cfg, "-4, -2,0,2,4", &err));
  g_assert_no_error (err);
  g_assert_cmpuint (cfg.n_context, ==, 5);
  for (guint k = 0; k < 5; k++)
    g_assert_cmpint (cfg.context_offsets[k], ==, def.context_offsets[k]);
  cfg.context_dims = 20;   /* ≤ 5 · V = 40 */
  pp = train_on (&cfg, seqs, 3, &err);
  g_assert_no_error (err);
  g_assert_true (vp_puppet_validate (pp, NULL));
  g_assert_cmpuint (pp->voice_dims, ==, 20);
  g_assert_cmpuint (pp->parts[0].voice[0].dim, ==, 20);
  {
    g_autoptr (GVariant) vo = g_variant_lookup_value (pp->voice_config, "context-offsets", G_VARIANT_TYPE ("ai"));
    g_autoptr (GVariant) vm = g_variant_lookup_value (pp->voice_config, "context-mean", G_VARIANT_TYPE ("ad"));
    g_autoptr (GVariant) vs = g_variant_lookup_value (pp->voice_config, "context-std", G_VARIANT_TYPE ("ad"));
    g_autoptr (GVariant) vp = g_variant_lookup_value (pp->voice_config, "context-projection", G_VARIANT_TYPE ("ad"));
    gsize n;
    const gint32 *o;
    const double *m, *sd;
    g_autofree double *sum = g_new0 (double, V), *sq = g_new0 (double, V);

    g_assert_nonnull (vo);
    g_assert_nonnull (vm);
    g_assert_nonnull (vs);
    g_assert_nonnull (vp);
    o = g_variant_get_fixed_array (vo, &n, sizeof (gint32));
    g_assert_cmpuint (n, ==, 5);
    for (guint k = 0; k < 5; k++)
      g_assert_cmpint (o[k], ==, want[k]);
    g_assert_cmpuint (g_variant_n_children (vp), ==, 20 * 5 * V);
    /* context-mean/std: the z-score of the raw training voice (frames t ≥ 1) */
    m = g_variant_get_fixed_array (vm, &n, sizeof (double));
    g_assert_cmpuint (n, ==, V);
    sd = g_variant_get_fixed_array (vs, &n, sizeof (double));
    g_assert_cmpuint (n, ==, V);
    for (guint s = 0; s < 3; s++)
      for (guint t = 1; t < seqs[s].T; t++)
        for (guint i = 0; i < V; i++) {
          sum[i] += seqs[s].voice[t * V + i];
          sq[i] += (double) seqs[s].voice[t * V + i] * seqs[s].voice[t * V + i];
        }
    for (guint s = 0; s < 3; s++)
      U += seqs[s].T - 1;
    for (guint i = 0; i < V; i++) {
      double mu = sum[i] / U, var = sq[i] / U - mu * mu;

      g_assert_cmpfloat_with_epsilon (m[i], mu, 1e-6 * (1 + fabs (mu)));
      g_assert_cmpfloat_with_epsilon (sd[i], sqrt (var), 1e-5 * sqrt (var));
    }
  }
  /* no energy dimension among the model features: no silence keys */
  g_assert_false (has_key (pp->voice_config, "energy-index", "i"));
  g_assert_false (has_key (pp->voice_config, "silence-threshold", "d"));
  /* the puppet's voice normalisation is that of the projected training
   * features computed here from the definition: train and run time agree */
  {
    g_autofree double *sum = g_new0 (double, 20), *sq = g_new0 (double, 20);

    for (guint s = 0; s < 3; s++) {
      g_autofree double *f = context_features (pp, &seqs[s]);

      for (guint t = 1; t < seqs[s].T; t++)
        for (guint r = 0; r < 20; r++) {
          sum[r] += f[t * 20 + r];
          sq[r] += f[t * 20 + r] * f[t * 20 + r];
        }
    }
    for (guint r = 0; r < 20; r++) {
      double mu = sum[r] / U, sdv = sqrt (sq[r] / U - mu * mu);

      g_assert_cmpfloat_with_epsilon (pp->voice_mean[r], mu, 1e-6 * (1 + fabs (mu)));
      g_assert_cmpfloat_with_epsilon (pp->voice_std[r], sdv, 1e-6 * sdv);
    }
  }
  /* the analyzer reads the V raw features and decodes a training sequence
   * (whole utterance) as Viterbi on the features computed here */
  {
    const Synthetic *sq = &seqs[0];
    guint K = pp->parts[0].n_states, differ = 0, n = 0;
    VpAnalyzer *an = vp_analyzer_new (pp, VP_DECODER_WHOLE, FALSE, 0);
    g_autofree double *f = context_features (pp, sq), *logb = g_new (double, sq->T * K);
    g_autofree guint *path = g_new (guint, sq->T), *got = g_new (guint, sq->T);
    guint32 st;

    g_assert_cmpuint (vp_analyzer_input_dims (an), ==, V);
    /* the voice network (default offsets −8…8) waits longer than the
     * context front end (−4…4); without it the look-ahead is the context's */
    g_assert_cmpuint (vp_analyzer_context_lookahead (an), ==, 8);
    {
      VpAnalyzer *a2 = vp_analyzer_new_full (pp, VP_DECODER_WHOLE, FALSE, 0, FALSE);

      g_assert_cmpuint (vp_analyzer_context_lookahead (a2), ==, 4);
      g_assert_cmpuint (vp_analyzer_guide_dims (a2), ==, 0);
      vp_analyzer_free (a2);
    }
    g_assert_false (vp_analyzer_can_split (an));
    for (guint t = 0; t < sq->T; t++)
      for (guint r = 0; r < 20; r++)
        f[t * 20 + r] = (f[t * 20 + r] - pp->voice_mean[r]) / pp->voice_std[r];
    vp_gaussian_logpdf_frames (pp->parts[0].voice, K, f, sq->T, logb);
    g_assert_cmpfloat (vp_hmm_viterbi (pp->parts[0].hmm, logb, sq->T, path), >, -INFINITY);
    for (guint t = 0; t < sq->T; t++)
      vp_analyzer_push (an, sq->voice + t * V);
    vp_analyzer_finish (an);
    while (vp_analyzer_pop (an, &st, NULL)) {
      g_assert_cmpuint (n, <, sq->T);
      got[n] = st;
      differ += st != path[n];
      n++;
    }
    g_assert_cmpuint (n, ==, sq->T);
    vp_analyzer_free (an);
    g_test_message ("context analyzer vs Viterbi on the definition: %u of %u frames differ",
        differ, sq->T);
    g_assert_cmpuint (differ, <=, sq->T / 100);
    /* and the decoded training sequence gives its face back */
    g_assert_cmpfloat (path_error (pp, sq, got), <, 0.5);
  }
  /* held-out voice through the analyzer: far better than the mean face */
  {
    VpAnalyzer *an = vp_analyzer_new (pp, VP_DECODER_WHOLE, FALSE, 0);
    g_autofree guint *got = g_new (guint, ho.T);
    guint32 st;
    guint n = 0;
    double e;

    for (guint t = 0; t < ho.T; t++)
      vp_analyzer_push (an, ho.voice + t * V);
    vp_analyzer_finish (an);
    while (n < ho.T && vp_analyzer_pop (an, &st, NULL))
      got[n++] = st;
    g_assert_cmpuint (n, ==, ho.T);
    vp_analyzer_free (an);
    e = path_error (pp, &ho, got);
    g_test_message ("held-out Err (eq. 7) from voice, context front end: %.4f", e);
    g_assert_cmpfloat (e, <, 0.5);
  }
  /* fixed lag: the first frame is decided exactly the look-ahead later
   * than with the plain front end without a voice network: 8 frames, the
   * network's (offsets −8…8), which covers the context's 4 */
  cfg.n_context = 0;
  cfg.network_hidden = 0;
  plain = train_on (&cfg, seqs, 3, &err);
  g_assert_no_error (err);
  cfg.network_hidden = def.network_hidden;
  for (guint lag = 1; lag <= 6; lag += 5)
    g_assert_cmpuint (first_decision (pp, &seqs[0], lag), ==,
        first_decision (plain, &seqs[0], lag) + 8);
  /* bad settings */
  g_assert_false (vp_train_config_set_context (&cfg, "-4,x", &err));
  g_assert_error (err, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&err);
  g_assert_false (vp_train_config_set_context (&cfg, "1,1", &err));
  g_clear_error (&err);
  g_assert_false (vp_train_config_set_context (&cfg, "101", &err));
  g_clear_error (&err);
  g_assert_true (vp_train_config_set_context (&cfg, "", &err));
  g_assert_cmpuint (cfg.n_context, ==, 0);
  /* a split puppet: one projection, both parts' voice Gaussians on it */
  {
    g_autoptr (VpPuppet) sp = NULL;
    VpAnalyzer *an;
    guint32 st[2];
    guint n = 0;

    train_config (&cfg, src);
    g_assert_true (vp_train_config_set_context (&cfg, "-2,0,3", NULL));
    cfg.context_dims = 100;   /* more than 3 · V: clamped to 24 */
    cfg.split = TRUE;
    cfg.n_states = 8;
    cfg.max_iterations = light () ? 8 : 20;
    sp = train_on (&cfg, seqs, 3, &err);
    g_assert_no_error (err);
    g_assert_cmpuint (sp->n_parts, ==, 2);
    g_assert_cmpuint (sp->voice_dims, ==, 3 * V);
    g_assert_cmpuint (sp->parts[1].voice[0].dim, ==, 3 * V);
    an = vp_analyzer_new (sp, VP_DECODER_WHOLE, FALSE, 0);
    g_assert_cmpuint (vp_analyzer_input_dims (an), ==, V);
    g_assert_cmpuint (vp_analyzer_context_lookahead (an), ==, 8);   /* the network's */
    {
      VpAnalyzer *a2 = vp_analyzer_new_full (sp, VP_DECODER_WHOLE, FALSE, 0, FALSE);

      g_assert_cmpuint (vp_analyzer_context_lookahead (a2), ==, 3);   /* the context's */
      vp_analyzer_free (a2);
    }
    /* one network for both parts: its targets are their coefficients side by side */
    g_assert_cmpuint (vp_analyzer_guide_dims (an), ==,
        vp_puppet_part_dim (&sp->parts[0]) + vp_puppet_part_dim (&sp->parts[1]));
    for (guint t = 0; t < seqs[1].T; t++)
      vp_analyzer_push (an, seqs[1].voice + t * V);
    vp_analyzer_finish (an);
    while (vp_analyzer_pop (an, st, NULL)) {
      g_assert_cmpuint (st[0], <, sp->parts[0].n_states);
      g_assert_cmpuint (st[1], >=, sp->parts[0].n_states);
      n++;
    }
    g_assert_cmpuint (n, ==, seqs[1].T);
    vp_analyzer_free (an);
  }
  for (guint s = 0; s < 3; s++)
    synthetic_clear (&seqs[s]);
  synthetic_clear (&ho);
}

static void
test_puppet_errors (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  Synthetic seq;
  VpTrainConfig cfg;

  synthetic_builtin (src, 3, 200, &seq);
  train_config (&cfg, src);
  /* too few frames */
  {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpTrain) tr = vp_train_new (&cfg, NULL);
    g_autoptr (VpPuppet) pp = NULL;

    g_assert_true (vp_train_add_sequence (tr, seq.points, NULL, seq.voice, 8, NULL));
    pp = vp_train_run (tr, NULL, NULL, &err);
    g_assert_null (pp);
    g_assert_error (err, VP_ERROR, VP_ERROR_INVALID_ARG);
    g_assert_nonnull (strstr (err->message, "too few frames"));
  }
  /* no data at all */
  {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpTrain) tr = vp_train_new (&cfg, NULL);

    g_assert_true (vp_train_add_sequence (tr, seq.points, NULL, seq.voice, 1, NULL));
    g_assert_null (vp_train_run (tr, NULL, NULL, &err));
    g_assert_nonnull (strstr (err->message, "no training data"));
  }
  /* a face that never moves: said once, of the whole face (and, split, of the part) */
  for (guint split = 0; split < 2; split++) {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpTrain) tr = NULL;
    g_autofree float *still = g_new (float, 200 * (gsize) src->n_points * 2);

    for (guint t = 0; t < 200; t++)
      memcpy (still + (gsize) t * src->n_points * 2, seq.points, sizeof (float) * src->n_points * 2);
    cfg.split = split;
    tr = vp_train_new (&cfg, NULL);
    g_assert_true (vp_train_add_sequence (tr, still, NULL, seq.voice, 200, NULL));
    g_assert_null (vp_train_run (tr, NULL, NULL, &err));
    g_assert_cmpstr (err->message, ==, split ? "the upper face never moves in the training data "
        "(no shape variation to model)" : "the face never moves in the training data (no shape "
        "variation to model)");
    cfg.split = FALSE;
  }
  /* constant head pose with pose modelling */
  {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpTrain) tr = NULL;
    g_autofree float *pose = g_new (float, 200 * 4);

    for (guint t = 0; t < 200; t++) {
      pose[t * 4] = 1.0f;
      pose[t * 4 + 1] = 2.0f;
      pose[t * 4 + 2] = 1.0f;
      pose[t * 4 + 3] = 0.0f;
    }
    cfg.pose = TRUE;
    tr = vp_train_new (&cfg, NULL);
    g_assert_true (vp_train_add_sequence (tr, seq.points, pose, seq.voice, 200, NULL));
    g_assert_null (vp_train_run (tr, NULL, NULL, &err));
    g_assert_nonnull (strstr (err->message, "head translation never changes"));
    cfg.pose = FALSE;
  }
  /* non-finite input and bad configurations */
  {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpTrain) tr = vp_train_new (&cfg, NULL);

    seq.voice[5] = NAN;
    g_assert_false (vp_train_add_sequence (tr, seq.points, NULL, seq.voice, 10, &err));
    g_assert_error (err, VP_ERROR, VP_ERROR_INVALID_ARG);
    g_clear_error (&err);
    cfg.voice_dims = 0;
    g_assert_null (vp_train_new (&cfg, &err));
    g_assert_error (err, VP_ERROR, VP_ERROR_INVALID_ARG);
    g_clear_error (&err);
    cfg.voice_dims = 8;
    cfg.layout = "mystery";
    cfg.split = TRUE;
    {
      g_autoptr (VpTrain) t2 = vp_train_new (&cfg, NULL);

      seq.voice[5] = 0.0f;
      g_assert_true (vp_train_add_sequence (t2, seq.points, NULL, seq.voice, 200, NULL));
      g_assert_null (vp_train_run (t2, NULL, NULL, &err));
      g_assert_nonnull (strstr (err->message, "cannot split"));
    }
  }
  synthetic_clear (&seq);
}

/* ---- the voice test of the face components ----------------------------------- */

/* Held-out R² against its closed form: targets a linear function of the
 * features at the offsets plus noise of known variance (R² = signal /
 * (signal + noise)), pure noise (≈ 0), a function of a frame outside the
 * offsets (≈ 0), and noise fitted by more regressors than a fold could fit
 * honestly (in-sample it would look predictable; held out it is not). */
static void
test_ridge_r2 (void)
{
  const guint n_seq = 5, L = 800, n = n_seq * L, dx = 3, dy = 4;
  static const gint offs[] = { -4, -2, 0, 2, 4 };
  g_autoptr (GRand) r = g_rand_new_with_seed (7);
  g_autofree double *x = g_new (double, (gsize) n * dx), *y = g_new (double, (gsize) n * dy);
  g_autofree guint *len = g_new (guint, n_seq);
  double r2[4];

  for (guint i = 0; i < n * dx; i++)
    x[i] = randn (r);
  for (guint s = 0; s < n_seq; s++) {
    len[s] = L;
    for (guint i = 0; i < L; i++) {
      guint t = s * L + i;
      /* features of this sequence at i + k (outside it: none, so the
       * closed form holds for all but a few rows per sequence) */
#define X_AT(k, d) ((gint) i + (k) >= 0 && i + (k) < L ? x[(gsize) (t + (k)) * dx + (d)] : 0.0)
      y[t * dy + 0] = 2.0 * X_AT (-2, 1) + randn (r);               /* R² = 4 / 5 */
      y[t * dy + 1] = randn (r);                                    /* 0 */
      y[t * dy + 2] = X_AT (0, 0) + X_AT (4, 2) + 0.5 * randn (r);  /* 2 / 2.25 */
      y[t * dy + 3] = X_AT (6, 0);                                  /* 0: not among the offsets */
#undef X_AT
    }
  }
  g_assert_true (vp_ridge_cv_r2 (x, n, dx, len, n_seq, offs, G_N_ELEMENTS (offs), y, dy, 0.01, 64,
      10.0, r2));
  g_test_message ("held-out R²: %.4f (0.8), %.4f (0), %.4f (0.889), %.4f (0)", r2[0], r2[1], r2[2],
      r2[3]);
  g_assert_cmpfloat (fabs (r2[0] - 0.8), <, 0.03);
  g_assert_cmpfloat (r2[1], <, 0.01);
  g_assert_cmpfloat (r2[1], >, -0.03);
  g_assert_cmpfloat (fabs (r2[2] - 2.0 / 2.25), <, 0.03);
  g_assert_cmpfloat (fabs (r2[3]), <, 0.03);

  /* 40 noise features at 5 offsets (201 regressors) for 2 × 256 rows */
  {
    const guint m = 512, mdx = 40;
    g_autofree double *xn = g_new (double, (gsize) m * mdx), *yn = g_new (double, m);
    guint one = m;
    double rn;

    for (guint i = 0; i < m * mdx; i++)
      xn[i] = randn (r);
    for (guint i = 0; i < m; i++)
      yn[i] = randn (r);
    g_assert_true (vp_ridge_cv_r2 (xn, m, mdx, &one, 1, offs, G_N_ELEMENTS (offs), yn, 1, 0.01, 64,
        1.0, &rn));
    g_test_message ("noise from 201 regressors on 256 rows per fold: held-out R² %.3f", rn);
    g_assert_cmpfloat (rn, <, 0.0);
    /* fewer rows per fold than regressors: no answer */
    one = 300;
    g_assert_false (vp_ridge_cv_r2 (xn, 300, mdx, &one, 1, offs, G_N_ELEMENTS (offs), yn, 1, 0.01,
        64, 1.0, &rn));
    /* enough rows for the regressors, not for min_ratio times them */
    one = m;
    g_assert_false (vp_ridge_cv_r2 (xn, m, mdx, &one, 1, offs, G_N_ELEMENTS (offs), yn, 1, 0.01,
        64, 2.0, &rn));
    /* lengths that do not add up to the rows */
    one = m + 1;
    g_assert_false (vp_ridge_cv_r2 (xn, m, mdx, &one, 1, offs, G_N_ELEMENTS (offs), yn, 1, 0.01,
        64, 1.0, &rn));
  }

}

/* A face whose points also carry what a tracker adds — a placement offset
 * that differs from sequence to sequence and a slow wander, both along one
 * direction of the points and independent of the voice — as large as the
 * face's own motion; and each sequence's voice shifted by a constant of its
 * own (a recording level), which a regression could use to name the
 * sequence and so its offset. By variance that direction is a face
 * component; the voice test leaves it out and keeps what the source puppet
 * moves. (The
 * held-out error is reported, not asserted: with 16 states on 1 400 frames
 * it swings by ±0.1 between data sets either way; the corpus measures the
 * gain, docs/results.md log item 27.) */
/* The largest |cosine| between a component of part's basis and the unit
 * direction u (2P). */
static double
basis_along (const VpPuppetPart *part, const double *u, guint P)
{
  double best = 0;

  for (guint c = 0; c < part->n_pc; c++) {
    double d = 0;

    for (guint i = 0; i < 2 * P; i++)
      d += part->basis[c * 2 * P + i] * u[i];
    best = MAX (best, fabs (d));
  }
  return best;
}

static void
test_puppet_voice_test (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  const guint n_seqs = 6, T = 240, P = src->n_points;
  Synthetic seqs[6], ho;
  VpTrainConfig cfg;
  g_autofree double *u = g_new0 (double, 2 * P);
  g_autoptr (GRand) r = g_rand_new_with_seed (11);
  double amp = src->parts[0].basis_sd[0], norm = 0, e[2], along[2], kept_src[2];
  guint n_pc[2];

  /* the direction: the mouth's points sliding sideways (x of 48–67) */
  for (guint i = 48; i < 68; i++)
    u[2 * i] = 1.0;
  for (guint i = 0; i < 2 * P; i++)
    norm += u[i] * u[i];
  for (guint i = 0; i < 2 * P; i++)
    u[i] /= sqrt (norm);
  for (guint s = 0; s < n_seqs; s++) {
    double off = 0.8 * amp * randn (r), wander = 0;

    synthetic_builtin (src, 300 + s, T, &seqs[s]);
    {
      const guint V = src->voice_dims;
      double level[64];

      g_assert_cmpuint (V, <=, G_N_ELEMENTS (level));
      for (guint i = 0; i < V; i++)
        level[i] = 0.7 * src->voice_std[i] * randn (r);
      for (guint t = 0; t < T; t++)
        for (guint i = 0; i < V; i++)
          seqs[s].voice[t * V + i] += (float) level[i];
    }
    for (guint t = 0; t < T; t++) {
      wander = 0.95 * wander + 0.3 * 0.31 * amp * randn (r);   /* sd ≈ 0.3 amp */
      for (guint i = 0; i < 2 * P; i++)
        seqs[s].points[t * 2 * P + i] += (float) ((off + wander) * u[i]);
    }
  }
  synthetic_builtin (src, 999, light () ? 200 : 400, &ho);
  for (guint k = 0; k < 2; k++) {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpPuppet) pp = NULL;
    const VpPuppetPart *part;

    train_config (&cfg, src);
    if (k == 1)
      cfg.pca_voice_share = 0;     /* by variance alone */
    pp = train_on (&cfg, seqs, n_seqs, &err);
    g_assert_no_error (err);
    part = &pp->parts[0];
    n_pc[k] = part->n_pc;
    along[k] = basis_along (part, u, P);
    /* how much of the source's three largest components the kept basis spans
     * (the least of the three norms of their projections) */
    kept_src[k] = 1.0;
    for (guint q = 0; q < 3; q++) {
      const double *b = src->parts[0].basis + q * 2 * P;
      double ss = 0;

      for (guint c = 0; c < part->n_pc; c++) {
        double d = 0;

        for (guint i = 0; i < 2 * P; i++)
          d += part->basis[c * 2 * P + i] * b[i];
        ss += d * d;
      }
      kept_src[k] = MIN (kept_src[k], sqrt (ss));
    }
    e[k] = held_out_error (pp, &ho);
    if (k == 0) {
      g_autoptr (GVariant) parts = g_variant_lookup_value (pp->metadata, "parts",
          G_VARIANT_TYPE ("aa{sv}"));
      g_autoptr (GVariant) p0 = g_variant_get_child_value (parts, 0);
      g_autoptr (GVariant) r2 = g_variant_lookup_value (p0, "pca-voice-r2", G_VARIANT_TYPE ("ad"));
      guint cand = 0;

      g_assert_nonnull (r2);
      {
        gsize nr;
        const double *rv = g_variant_get_fixed_array (r2, &nr, sizeof (double));
        g_autoptr (GVariant) sh = g_variant_lookup_value (p0, "pca-voice-shares", G_VARIANT_TYPE ("ad"));
        const double *sv = g_variant_get_fixed_array (sh, &nr, sizeof (double));

        for (gsize i = 0; i < nr; i++)
          g_test_message ("candidate %u: R² %.3f, share %.4f", (guint) i, rv[i], sv[i]);
      }
      g_assert_true (g_variant_lookup (p0, "pca-candidates", "u", &cand));
      {
        g_autoptr (GVariant) kv = g_variant_lookup_value (p0, "pca-voice-kept", G_VARIANT_TYPE ("au"));

        g_assert_nonnull (kv);
        g_assert_cmpuint (g_variant_n_children (kv), ==, part->n_pc);
      }
      g_assert_cmpuint (cand, ==, g_variant_n_children (r2));
      g_assert_cmpuint (cand, >, part->n_pc);
    }
  }
  g_test_message ("voice test on / off: %u / %u components, largest along the tracker's "
      "direction %.3f / %.3f, the source's 3 largest spanned at least %.3f / %.3f, held-out Err "
      "%.4f / %.4f", n_pc[0], n_pc[1], along[0], along[1], kept_src[0], kept_src[1], e[0], e[1]);
  g_assert_cmpfloat (along[1], >, 0.7);
  g_assert_cmpfloat (along[0], <, 0.3);
  /* A wider voice (the 8 features and 12 of noise) on the same 1 434 frames:
   * 7 · 20 + 1 regressors would need 1 410 per fold, so the test regresses
   * on as many of the voice's principal components as the frames support,
   * (717 / 10 − 1) / 7 → 10, and still drops the tracker's direction. */
  {
    const guint V = src->voice_dims, W = V + 12;
    g_autoptr (GError) err = NULL;
    g_autoptr (VpPuppet) pp = NULL;
    g_autoptr (GVariant) parts = NULL, p0 = NULL;
    Synthetic wide[6];
    guint dims = 0;

    for (guint s = 0; s < n_seqs; s++) {
      wide[s] = seqs[s];
      wide[s].voice = g_new (float, (gsize) T * W);
      for (guint t = 0; t < T; t++)
        for (guint i = 0; i < W; i++)
          wide[s].voice[t * W + i] = i < V ? seqs[s].voice[t * V + i] : (float) randn (r);
    }
    train_config (&cfg, src);
    cfg.voice_dims = W;
    pp = train_on (&cfg, wide, n_seqs, &err);
    g_assert_no_error (err);
    parts = g_variant_lookup_value (pp->metadata, "parts", G_VARIANT_TYPE ("aa{sv}"));
    p0 = g_variant_get_child_value (parts, 0);
    g_assert_true (g_variant_lookup (p0, "pca-voice-dims", "u", &dims));
    g_test_message ("a 20-dim voice: the test on %u of its principal components, %u face "
        "components, largest along the tracker's direction %.3f", dims, pp->parts[0].n_pc,
        basis_along (&pp->parts[0], u, P));
    g_assert_cmpuint (dims, ==, 10);
    g_assert_cmpfloat (basis_along (&pp->parts[0], u, P), <, 0.3);
    for (guint s = 0; s < n_seqs; s++)
      g_free (wide[s].voice);
  }
  /* A voice that says nothing about the face (noise in place of every
   * frame): the test drops nothing, whatever R² a component gets by chance. */
  {
    g_autoptr (GError) err = NULL;
    g_autoptr (VpPuppet) pp = NULL, ref = NULL;
    const guint V = src->voice_dims;

    for (guint s = 0; s < n_seqs; s++)
      for (guint t = 0; t < T * V; t++)
        seqs[s].voice[t] = (float) (src->voice_mean[t % V] + src->voice_std[t % V] * randn (r));
    train_config (&cfg, src);
    pp = train_on (&cfg, seqs, n_seqs, &err);
    g_assert_no_error (err);
    cfg.pca_voice_share = 0;
    ref = train_on (&cfg, seqs, n_seqs, &err);
    g_assert_no_error (err);
    g_test_message ("a voice of noise: %u components with the test, %u without", pp->parts[0].n_pc,
        ref->parts[0].n_pc);
    g_assert_cmpuint (pp->parts[0].n_pc, ==, ref->parts[0].n_pc);
  }
  /* nothing of the source that the variance's choice had is lost */
  g_assert_cmpfloat (kept_src[0], >, 0.75);
  g_assert_cmpfloat (kept_src[0], >, kept_src[1] - 0.02);
  for (guint s = 0; s < n_seqs; s++)
    synthetic_clear (&seqs[s]);
  synthetic_clear (&ho);
}

static gboolean
cancel_in_em (const VpTrainProgress *p, gpointer user_data)
{
  (*(guint *) user_data)++;
  return !(g_strcmp0 (p->stage, "em") == 0 && p->iteration >= 2);
}

static void
test_puppet_cancel (void)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  Synthetic seq;
  VpTrainConfig cfg;
  g_autoptr (VpTrain) tr = NULL;
  g_autoptr (GError) err = NULL;
  guint calls = 0;

  synthetic_builtin (src, 4, 200, &seq);
  train_config (&cfg, src);
  tr = vp_train_new (&cfg, NULL);
  g_assert_true (vp_train_add_sequence (tr, seq.points, NULL, seq.voice, 200, NULL));
  g_assert_cmpuint (vp_train_n_frames (tr), ==, 199);
  g_assert_null (vp_train_run (tr, cancel_in_em, &calls, &err));
  g_assert_error (err, VP_ERROR, VP_ERROR_FAILED);
  g_assert_cmpuint (calls, >=, 4);
  synthetic_clear (&seq);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/train/estep/brute", test_estep_brute);
  g_test_add_func ("/train/mstep/brute", test_mstep_brute);
  g_test_add_func ("/train/figure-eight", test_figure_eight);
  g_test_add_func ("/train/puppet/final-state-leaves", test_puppet_final_state_leaves);
  g_test_add_func ("/train/figure-eight/seeds", test_figure_eight_seeds);
  g_test_add_func ("/train/monotone", test_monotone);
  g_test_add_func ("/train/cancel-anneal", test_cancel_and_annealing);
  g_test_add_func ("/train/deterministic", test_bw_deterministic);
  g_test_add_func ("/train/remap", test_remap);
  g_test_add_func ("/train/remap/lda", test_remap_lda);
  g_test_add_func ("/train/puppet/builtin", test_puppet_builtin);
  g_test_add_func ("/train/puppet/deterministic", test_puppet_deterministic);
  g_test_add_func ("/train/puppet/voice-config", test_puppet_voice_config);
  g_test_add_func ("/train/puppet/split-pose", test_puppet_split_pose);
  g_test_add_func ("/train/puppet/context", test_puppet_context);
  g_test_add_func ("/train/puppet/errors", test_puppet_errors);
  g_test_add_func ("/train/puppet/cancel", test_puppet_cancel);
  g_test_add_func ("/train/ridge/r2", test_ridge_r2);
  g_test_add_func ("/train/puppet/voice-test", test_puppet_voice_test);
  return g_test_run ();
}
