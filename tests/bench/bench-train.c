/* voicepuppet — benchmark of training (not a test).
 *
 * 1. Per-iteration time of conventional (maximum-likelihood) Baum–Welch on
 *    identical data and the identical initial model: T = 5400 frames,
 *    D = 52 dimensions, 26 states, full covariances, dense transitions.
 *    Ours (vp_bw_train with z = 0, no trimming or deletion), GHMM
 *    (libghmm-dev, ghmm_cmodel_baum_welch, multivariate normal; when found at
 *    build time) and pomegranate (python3-pomegranate 0.14, spawned on the
 *    same data via bench-train-pomegranate.py), in one run.
 * 2. Full entropic training of 3 minutes of 30 fps face + voice data
 *    (vp_train_run: PCA, k-means++, entropic EM with extinction, remapping),
 *    from the built-in puppet's generative model.
 *
 * Usage: bench-train [--frames N] [--dim D] [--states K] [--iterations I] [--runs R]
 *                    [--full-frames N] [--full-states K] [--components C]
 *                    [--skip-ghmm] [--skip-pomegranate] [--only bw|full] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <lapacke.h>
#include <sys/resource.h>
#include <time.h>

#include "model/vp-geodesic.h"
#include "model/vp-puppet.h"
#include "model/vp-sample.h"
#include "train/vp-baumwelch.h"
#include "train/vp-train.h"

#ifdef VP_HAVE_GHMM
#include <ghmm/ghmm.h>
#include <ghmm/rng.h>
#include <ghmm/smodel.h>
#include <ghmm/sfoba.h>
#include <ghmm/sreestimate.h>
#endif

#ifndef VP_BENCH_DIR
#define VP_BENCH_DIR "."
#endif

static gint opt_frames = 5400, opt_dim = 52, opt_states = 26, opt_iters = 10, opt_runs = 3;
static gdouble opt_scale = 1.0;
static gint opt_full_frames = 5400, opt_full_states = 40, opt_components = 12;
static gboolean opt_skip_ghmm = FALSE, opt_skip_pom = FALSE;
static gchar *opt_only = NULL;

static GOptionEntry entries[] = {
  { "frames", 0, 0, G_OPTION_ARG_INT, &opt_frames, "frames of the Baum-Welch problem", "N" },
  { "dim", 0, 0, G_OPTION_ARG_INT, &opt_dim, "dimensions", "D" },
  { "states", 0, 0, G_OPTION_ARG_INT, &opt_states, "states", "K" },
  { "scale", 0, 0, G_OPTION_ARG_DOUBLE, &opt_scale,
    "scale of the data (GHMM keeps covariance determinants in linear space)", "S" },
  { "iterations", 0, 0, G_OPTION_ARG_INT, &opt_iters, "Baum-Welch iterations per run", "I" },
  { "runs", 0, 0, G_OPTION_ARG_INT, &opt_runs, "runs of ours (median)", "R" },
  { "full-frames", 0, 0, G_OPTION_ARG_INT, &opt_full_frames, "frames of the full training", "N" },
  { "full-states", 0, 0, G_OPTION_ARG_INT, &opt_full_states, "initial states of the full training",
    "K" },
  { "components", 0, 0, G_OPTION_ARG_INT, &opt_components, "PCA components of the full training",
    "C" },
  { "skip-ghmm", 0, 0, G_OPTION_ARG_NONE, &opt_skip_ghmm, "do not run GHMM", NULL },
  { "skip-pomegranate", 0, 0, G_OPTION_ARG_NONE, &opt_skip_pom, "do not run pomegranate", NULL },
  { "only", 0, 0, G_OPTION_ARG_STRING, &opt_only, "run one part: bw or full", "PART" },
  { NULL }
};

static double
randn (GRand *r)
{
  double u1 = 1.0 - g_rand_double (r), u2 = g_rand_double (r);

  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

/* CPU seconds of this process (all threads). */
static double
cpu_seconds (void)
{
  struct rusage ru;

  getrusage (RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

static int
cmp_double (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;

  return (x > y) - (x < y);
}

/* T frames of a random sticky K-state HMM in D dimensions with full
 * covariances, and the shared initial model: the generating model perturbed
 * (means + N(0, 0.5²), covariances × 1.5, A halfway to uniform, π uniform),
 * so that every state starts with enough frames for a full covariance and
 * all three implementations train from the same well-posed start. */
static double *
make_data (guint T, guint D, guint K, guint32 seed, VpBwModel **init)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (seed);
  double *x = g_new (double, (gsize) T * D);
  g_autofree double *mu = g_new (double, (gsize) K * D), *L = g_new0 (double, (gsize) K * D * D);
  g_autofree double *B = g_new (double, (gsize) D * D), *z = g_new (double, D);
  guint s = 0;

  for (guint k = 0; k < K; k++) {
    double *Lk = L + (gsize) k * D * D;

    for (guint i = 0; i < D; i++)
      mu[k * D + i] = 2.0 * randn (r);
    for (guint i = 0; i < D * D; i++)
      B[i] = randn (r);
    /* cov = 0.3 I + B Bᵀ / D, factorised */
    for (guint i = 0; i < D; i++)
      for (guint j = 0; j < D; j++) {
        double acc = i == j ? 0.3 : 0.0;

        for (guint m = 0; m < D; m++)
          acc += B[i * D + m] * B[j * D + m] / D;
        Lk[i * D + j] = acc;
      }
    if (init != NULL) {
      if (*init == NULL)
        *init = vp_bw_model_new (K, D);
      for (guint i = 0; i < D; i++)
        (*init)->gauss[k].mean[i] = opt_scale * (mu[k * D + i] + 0.5 * randn (r));
      for (guint i = 0; i < D * D; i++)
        (*init)->gauss[k].cov[i] = 1.5 * opt_scale * opt_scale * Lk[i];
    }
    LAPACKE_dpotrf (LAPACK_ROW_MAJOR, 'L', (lapack_int) D, Lk, (lapack_int) D);
    for (guint i = 0; i < D; i++)
      for (guint j = i + 1; j < D; j++)
        Lk[i * D + j] = 0.0;
  }
  if (init != NULL) {
    for (guint i = 0; i < K; i++) {
      (*init)->pi[i] = 1.0 / K;
      for (guint j = 0; j < K; j++)
        (*init)->a[i * K + j] = 0.5 / K + 0.5 * ((j == i ? 0.85 : 0.0)
            + (j == (i + 1) % K ? 0.10 : 0.0) + 0.05 / K);
    }
    vp_bw_model_prepare (*init, NULL);
  }
  for (guint t = 0; t < T; t++) {
    double u = g_rand_double (r);
    const double *Lk;

    if (t > 0)
      s = u < 0.85 ? s : u < 0.95 ? (s + 1) % K : (guint) g_rand_int_range (r, 0, (gint32) K);
    Lk = L + (gsize) s * D * D;
    for (guint i = 0; i < D; i++)
      z[i] = randn (r);
    for (guint i = 0; i < D; i++) {
      double acc = mu[s * D + i];

      for (guint j = 0; j <= i; j++)
        acc += Lk[i * D + j] * z[j];
      x[(gsize) t * D + i] = opt_scale * acc;
    }
  }
  return x;
}

#ifdef VP_HAVE_GHMM
/* Debian's libghmm.so was built against ATLAS and calls its clapack_*
 * routines, which the OpenBLAS liblapack.so.3 does not have: three shims
 * over LAPACKE (ATLAS enum values: row major 101, upper 121). ATLAS pivots
 * are 0-based (GHMM reads them for the determinant's sign). */
int clapack_dgetrf (int order, int m, int n, double *a, int lda, int *ipiv);
int clapack_dgetri (int order, int n, double *a, int lda, const int *ipiv);
int clapack_dpotrf (int order, int uplo, int n, double *a, int lda);

int
clapack_dgetrf (int order, int m, int n, double *a, int lda, int *ipiv)
{
  int info = LAPACKE_dgetrf (order == 101 ? LAPACK_ROW_MAJOR : LAPACK_COL_MAJOR, m, n, a, lda,
      ipiv);

  for (int i = 0; i < MIN (m, n); i++)
    ipiv[i]--;
  return info;
}

int
clapack_dgetri (int order, int n, double *a, int lda, const int *ipiv)
{
  g_autofree int *p1 = g_new (int, MAX (n, 1));

  for (int i = 0; i < n; i++)
    p1[i] = ipiv[i] + 1;
  return LAPACKE_dgetri (order == 101 ? LAPACK_ROW_MAJOR : LAPACK_COL_MAJOR, n, a, lda, p1);
}

int
clapack_dpotrf (int order, int uplo, int n, double *a, int lda)
{
  return LAPACKE_dpotrf (order == 101 ? LAPACK_ROW_MAJOR : LAPACK_COL_MAJOR,
      uplo == 121 ? 'U' : 'L', n, a, lda);
}

/* Per-iteration seconds of GHMM's Baum–Welch from the same initial model. */
static double
run_ghmm (const VpBwModel *m0, const double *x, guint T, guint iters, double *loglik, double *cpu)
{
  guint K = m0->n_states, D = m0->dim;
  ghmm_cmodel *smo;
  ghmm_cseq *sq;
  ghmm_cmodel_baum_welch_context ctx;
  double logp = 0.0;
  gint64 t0;
  double secs;

  ghmm_rng_init ();
  smo = ghmm_cmodel_calloc ((int) K, GHMM_kContinuousHMM | GHMM_kMultivariate);
  smo->M = 1;
  smo->dim = (int) D;
  smo->cos = 1;
  smo->prior = -1;
  for (guint i = 0; i < K; i++) {
    ghmm_cstate *s = &smo->s[i];
    ghmm_c_emission *e;
    double *chol = g_new (double, D * D);

    ghmm_cstate_alloc (s, 1, (int) K, (int) K, 1);
    s->M = 1;
    s->pi = m0->pi[i];
    s->c[0] = 1.0;
    s->fix = 0;
    s->out_states = s->in_states = (int) K;
    for (guint j = 0; j < K; j++) {
      s->out_id[j] = (int) j;
      s->out_a[0][j] = m0->a[i * K + j];
      s->in_id[j] = (int) j;
      s->in_a[0][j] = m0->a[j * K + i];
    }
    e = &s->e[0];
    e->type = multinormal;
    e->dimension = (int) D;
    e->fixed = 0;
    if (e->mean.vec == NULL)
      ghmm_c_emission_alloc (e, (int) D);
    /* (GHMM frees these with free()) */
    if (e->mean.vec == NULL)
      e->mean.vec = malloc (sizeof (double) * D);
    if (e->variance.mat == NULL)
      e->variance.mat = malloc (sizeof (double) * D * D);
    if (e->sigmainv == NULL)
      e->sigmainv = malloc (sizeof (double) * D * D);
    if (e->sigmacd == NULL)
      e->sigmacd = malloc (sizeof (double) * D * D);
    memcpy (e->mean.vec, m0->gauss[i].mean, sizeof (double) * D);
    memcpy (e->variance.mat, m0->gauss[i].cov, sizeof (double) * D * D);
    memcpy (chol, m0->gauss[i].cov, sizeof (double) * D * D);
    LAPACKE_dpotrf (LAPACK_ROW_MAJOR, 'L', (lapack_int) D, chol, (lapack_int) D);
    e->det = 1.0;
    for (guint a = 0; a < D; a++) {
      e->det *= chol[a * D + a] * chol[a * D + a];
      for (guint b = 0; b < D; b++)
        e->sigmacd[a * D + b] = b <= a ? chol[a * D + b] : 0.0;
    }
    memcpy (e->sigmainv, chol, sizeof (double) * D * D);
    LAPACKE_dpotri (LAPACK_ROW_MAJOR, 'L', (lapack_int) D, e->sigmainv, (lapack_int) D);
    for (guint a = 0; a < D; a++)
      for (guint b = a + 1; b < D; b++)
        e->sigmainv[a * D + b] = e->sigmainv[b * D + a];
    g_free (chol);
  }
  if (ghmm_cmodel_check (smo) != 0)
    g_printerr ("GHMM: the model does not pass ghmm_cmodel_check\n");
  sq = ghmm_cseq_calloc (1);
  sq->seq[0] = malloc (sizeof (double) * T * D);
  memcpy (sq->seq[0], x, sizeof (double) * T * D);
  sq->seq_len[0] = (int) (T * D);      /* in doubles for multivariate data */
  sq->seq_w[0] = 1.0;
  sq->total_w = 1.0;
  sq->dim = (int) D;
  if (g_getenv ("VP_BENCH_DEBUG")) {
    double lp0 = NAN;
    int rc = ghmm_cmodel_logp (smo, sq->seq[0], (int) (T * D), &lp0);

    printf ("GHMM initial ln L %.4f (rc %d)\n", lp0, rc);
  }
  ctx.smo = smo;
  ctx.sqd = sq;
  ctx.logp = &logp;
  ctx.eps = 0.0;
  ctx.max_iter = (int) iters;
  t0 = g_get_monotonic_time ();
  *cpu = cpu_seconds ();
  if (ghmm_cmodel_baum_welch (&ctx) != 0)
    printf ("GHMM: ghmm_cmodel_baum_welch failed\n");
  secs = (g_get_monotonic_time () - t0) / 1e6;
  *cpu = (cpu_seconds () - *cpu) / iters;
  if (g_getenv ("VP_BENCH_DEBUG"))
    for (int i = 0; i < (int) K; i++)
      if (!(smo->s[i].e[0].det > 0.0) || i < 2)
      printf ("GHMM state %d: pi %g a00 %g det %g cov00 %g mean0 %g c %g M %d\n", i, smo->s[i].pi,
          smo->s[i].out_a[0][0], smo->s[i].e[0].det, smo->s[i].e[0].variance.mat[0],
          smo->s[i].e[0].mean.vec[0], smo->s[i].c[0], smo->s[i].M);
  /* the context's logp is not the final likelihood in this GHMM version: recompute */
  if (ghmm_cmodel_logp (smo, sq->seq[0], (int) (T * D), &logp) != 0)
    logp = NAN;
  *loglik = logp;
  ghmm_cseq_free (&sq);
  ghmm_cmodel_free (&smo);
  return secs / iters;
}
#endif

static void
write_doubles (GString *buf, const double *x, gsize n)
{
  g_string_append_len (buf, (const gchar *) x, (gssize) (sizeof (double) * n));
}

static void
bench_bw (void)
{
  guint T = (guint) opt_frames, D = (guint) opt_dim, K = (guint) opt_states;
  g_autoptr (VpBwModel) m0 = NULL;
  g_autofree double *x = make_data (T, D, K, 1, &m0);
  g_autoptr (VpBwData) data = vp_bw_data_new (D);
  g_autofree double *times = g_new (double, opt_runs), *cpus = g_new (double, opt_runs);
  g_autofree gchar *dir = NULL;
  double ours, ll_ours = 0.0, ghmm = NAN, ll_ghmm = NAN, pom = NAN, ll_pom = NAN;
  double ours_cpu, ghmm_cpu = NAN, pom_cpu = NAN;
  VpBwConfig cfg;

  vp_bw_data_add (data, x, T);
  g_assert (m0 != NULL);
  vp_bw_config_init (&cfg, 0.0);
  cfg.trim = FALSE;
  cfg.delete_states = FALSE;
  cfg.tolerance = 0.0;
  cfg.min_occupancy = 1e-9;      /* plain Baum–Welch, as the others: every state re-estimated, */
  cfg.cov_prior = 0.0;           /* no covariance floor */
  cfg.max_iterations = (guint) opt_iters;
  for (gint r = 0; r < opt_runs; r++) {
    VpBwModel *m = vp_bw_model_copy (m0);
    VpBwResult res = { 0 };
    gint64 t0 = g_get_monotonic_time ();
    double c0 = cpu_seconds ();

    vp_bw_train (&m, data, &cfg, NULL, NULL, &res, NULL);
    /* opt_iters M-steps + (opt_iters + 1) E-steps */
    times[r] = (g_get_monotonic_time () - t0) / 1e6 / opt_iters;
    cpus[r] = (cpu_seconds () - c0) / opt_iters;
    ll_ours = g_array_index (res.log_likelihood, double, res.log_likelihood->len - 1);
    vp_bw_result_clear (&res);
    vp_bw_model_free (m);
  }
  qsort (times, opt_runs, sizeof (double), cmp_double);
  qsort (cpus, opt_runs, sizeof (double), cmp_double);
  ours = times[opt_runs / 2];
  ours_cpu = cpus[opt_runs / 2];

#ifdef VP_HAVE_GHMM
  /* (GHMM keeps each covariance determinant in linear space: with a start
   * where a 52-D state is very tight it underflows to 0 and its likelihood
   * turns NaN; the well-posed start above avoids that.) */
  if (!opt_skip_ghmm) {
    g_autofree double *gt = g_new (double, opt_runs);

    g_autofree double *gc = g_new (double, opt_runs);

    for (gint r = 0; r < opt_runs; r++)
      gt[r] = run_ghmm (m0, x, T, (guint) opt_iters, &ll_ghmm, &gc[r]);
    qsort (gt, opt_runs, sizeof (double), cmp_double);
    qsort (gc, opt_runs, sizeof (double), cmp_double);
    ghmm = gt[opt_runs / 2];
    ghmm_cpu = gc[opt_runs / 2];
  }
#endif
  if (!opt_skip_pom) {
    GString *buf = g_string_new (NULL);
    g_autofree gchar *dpath = NULL, *ipath = NULL, *script = NULL, *out = NULL, *err = NULL;
    g_autofree gchar *cmd = NULL;
    gint status = 0;

    dir = g_dir_make_tmp ("vp-bench-train-XXXXXX", NULL);
    dpath = g_build_filename (dir, "data.f64", NULL);
    ipath = g_build_filename (dir, "init.f64", NULL);
    g_file_set_contents (dpath, (const gchar *) x, (gssize) (sizeof (double) * T * D), NULL);
    write_doubles (buf, m0->pi, K);
    write_doubles (buf, m0->a, (gsize) K * K);
    for (guint k = 0; k < K; k++)
      write_doubles (buf, m0->gauss[k].mean, D);
    for (guint k = 0; k < K; k++)
      write_doubles (buf, m0->gauss[k].cov, (gsize) D * D);
    g_file_set_contents (ipath, buf->str, (gssize) buf->len, NULL);
    g_string_free (buf, TRUE);
    script = g_build_filename (VP_BENCH_DIR, "bench-train-pomegranate.py", NULL);
    cmd = g_strdup_printf ("/usr/bin/python3 %s %s %u %u %u %d", script, dir, K, D, T, opt_iters);
    if (g_spawn_command_line_sync (cmd, &out, &err, &status, NULL) && status == 0)
      sscanf (out, "%lf %lf %lf", &pom, &pom_cpu, &ll_pom);
    else
      g_printerr ("pomegranate did not run: %s\n", err ? err : "");
    if (g_getenv ("VP_BENCH_KEEP") == NULL) {
      g_unlink (dpath);
      g_unlink (ipath);
      g_rmdir (dir);
    } else {
      g_printerr ("data kept in %s\n", dir);
    }
  }

  printf ("## Baum-Welch, T = %u, D = %u, %u states, full covariance, %d iterations\n\n", T, D,
      K, opt_iters);
  printf ("OpenBLAS threads: %s; load average at start: see `uptime`\n\n",
      g_getenv ("OPENBLAS_NUM_THREADS") ? g_getenv ("OPENBLAS_NUM_THREADS") : "default");
  printf ("| implementation | wall s / iteration | CPU s / iteration | ours faster (wall) | "
      "ours faster (CPU) | ln L after |\n");
  printf ("|---|---:|---:|---:|---:|---:|\n");
  printf ("| voicepuppet (vp_bw_train, z = 0) | %.4f | %.4f | 1 | 1 | %.2f |\n", ours, ours_cpu,
      ll_ours);
  if (!isnan (ghmm))
    printf ("| GHMM 0.9~rc3 (ghmm_cmodel_baum_welch) | %.4f | %.4f | %.1f× | %.1f× | "
        "%.2f |\n", ghmm, ghmm_cpu, ghmm / ours, ghmm_cpu / ours_cpu, ll_ghmm);
  if (!isnan (pom))
    printf ("| pomegranate 0.14.8 (fit, n_jobs=1) | %.4f | %.4f | %.1f× | %.1f× | %.2f |\n", pom,
        pom_cpu, pom / ours, pom_cpu / ours_cpu, ll_pom);
  printf ("\n");
}

static gboolean
count_epochs (const VpTrainProgress *p, gpointer user_data)
{
  if (g_strcmp0 (p->stage, "em") == 0)
    (*(guint *) user_data)++;
  return TRUE;
}

static void
bench_full (gboolean split)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  const VpPuppetPart *part = &src->parts[0];
  guint T = (guint) opt_full_frames, K = part->n_states, C = part->n_pc, P = src->n_points, V = 8;
  g_autoptr (GRand) r = g_rand_new_with_seed (3);
  g_autofree guint *path = g_new (guint, T);
  g_autofree double *means = g_new (double, K * 2 * C), *covs = g_new (double, K * 4 * C * C);
  g_autofree double *coef = g_new (double, T * C), *v = g_new (double, V);
  g_autofree float *points = g_new (float, T * 2 * P), *voice = g_new (float, T * V);
  g_autoptr (VpSynth) synth = NULL;
  g_autoptr (VpTrain) tr = NULL;
  g_autoptr (VpPuppet) pp = NULL;
  g_autoptr (GError) error = NULL;
  VpTrainConfig cfg;
  guint epochs = 0, s1 = 0;
  gint64 t0;
  double secs, cpu, pplx = 0.0;

  for (guint j = 0; j < K; j++) {
    memcpy (means + j * 2 * C, part->face[j].mean, sizeof (double) * 2 * C);
    memcpy (covs + j * 4 * C * C, part->face[j].cov, sizeof (double) * 4 * C * C);
  }
  synth = vp_synth_new (K, C, means, covs, NULL);
  vp_hmm_sample_path (part->hmm, r, T, path);
  vp_synth_path (synth, path, T, 1.0, NULL, coef, NULL);
  for (guint t = 0; t < T; t++) {
    const double *cc[1] = { coef + t * C };

    for (guint k = 0; k < C; k++)
      coef[t * C + k] += 0.05 * part->basis_sd[k] * randn (r);
    vp_puppet_points (src, cc, 1.0, points + t * 2 * P);
    for (guint i = 0; i < 2 * P; i++)
      points[t * 2 * P + i] += (float) (0.003 * randn (r));
    vp_gaussian_sample (&part->voice[path[t]], r, v);
    for (guint i = 0; i < V; i++)
      voice[t * V + i] = (float) v[i];
  }
  vp_train_config_init (&cfg);
  cfg.n_points = P;
  cfg.voice_dims = V;
  cfg.n_states = (guint) opt_full_states;
  cfg.pca_components = (guint) opt_components;
  cfg.split = split;
  tr = vp_train_new (&cfg, NULL);
  vp_train_add_sequence (tr, points, NULL, voice, T, NULL);
  t0 = g_get_monotonic_time ();
  cpu = cpu_seconds ();
  pp = vp_train_run (tr, count_epochs, &epochs, &error);
  secs = (g_get_monotonic_time () - t0) / 1e6;
  cpu = cpu_seconds () - cpu;
  if (pp == NULL) {
    g_printerr ("training failed: %s\n", error->message);
    return;
  }
  g_variant_lookup (pp->metadata, "states-final", "u", &s1);
  g_variant_lookup (pp->metadata, "perplexity", "d", &pplx);
  printf ("| %u frames (%.0f s at 29.97 fps), %s, %d PCA components%s, %d initial states | %.2f s | "
      "%.2f s | %u | %u | %.3f |\n", T, T * 1001.0 / 30000.0, split ? "split" : "whole face",
      opt_components, split ? " per part" : "", opt_full_states, secs, cpu, epochs, s1, pplx);
}

int
main (int argc, char **argv)
{
  g_autoptr (GOptionContext) ctx = g_option_context_new ("— training benchmark");
  g_autoptr (GError) error = NULL;

  g_option_context_add_main_entries (ctx, entries, NULL);
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    g_printerr ("%s\n", error->message);
    return 1;
  }
  if (opt_only == NULL || strcmp (opt_only, "bw") == 0)
    bench_bw ();
  if (opt_only == NULL || strcmp (opt_only, "full") == 0) {
    printf ("## Full entropic training (vp_train_run)\n\n");
    printf ("| data | wall | CPU | EM epochs (incl. extinction trials) | final states | "
        "perplexity |\n");
    printf ("|---|---:|---:|---:|---:|---:|\n");
    bench_full (FALSE);
    bench_full (TRUE);
    printf ("\n");
  }
  return 0;
}
