/* voicepuppet — benchmark of the geodesic solver (not a test).
 *
 * 1. Diagonal covariances, one hour at 29.97 fps (108,000 frames) × 16 dims
 *    on a random dwell-time state path: SPTK `mlpg -s 60` (spawned, with its
 *    float32 file I/O) against vp_synth_path (O(T·D) path) and the full block
 *    solver forced on the same data; outputs compared.
 * 2. Full covariances, D = 16 and D = 32, random SPD per-state covariances:
 *    time and frames/s of the O(T·D³) block solver.
 *
 * Usage: bench-geodesic [--frames N] [--dims D] [--runs R] [--sptk-runs R]
 *                       [--sptk-range S] [--full-frames N] [--states K]
 *                       [--only diagonal|full16|full32]
 * SPTK is looked up in $VP_SPTK_DIR, else /usr/libexec/sptk/bin. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <cblas.h>

#include "model/vp-geodesic.h"

static gint opt_frames = 108000, opt_dims = 16, opt_runs = 7, opt_sptk_runs = 3;
static gint opt_range = 60, opt_full_frames = 108000, opt_states = 40;
static gint opt_check_range = 120;
static gchar *opt_only = NULL;

static GOptionEntry entries[] = {
  { "frames", 0, 0, G_OPTION_ARG_INT, &opt_frames, "frames of the diagonal problem", "N" },
  { "dims", 0, 0, G_OPTION_ARG_INT, &opt_dims, "dimensions of the diagonal problem", "D" },
  { "runs", 0, 0, G_OPTION_ARG_INT, &opt_runs, "timed runs of our solver (median)", "R" },
  { "sptk-runs", 0, 0, G_OPTION_ARG_INT, &opt_sptk_runs, "timed runs of SPTK (median)", "R" },
  { "sptk-range", 0, 0, G_OPTION_ARG_INT, &opt_range, "SPTK mlpg -s", "S" },
  { "full-frames", 0, 0, G_OPTION_ARG_INT, &opt_full_frames, "frames of the full problems", "N" },
  { "states", 0, 0, G_OPTION_ARG_INT, &opt_states, "HMM states", "K" },
  { "check-range", 0, 0, G_OPTION_ARG_INT, &opt_check_range,
    "also run SPTK once with this -s, to see its truncation error (0: off)", "S" },
  { "only", 0, 0, G_OPTION_ARG_STRING, &opt_only, "run one part: diagonal, full16, full32", "PART" },
  G_OPTION_ENTRY_NULL
};

static double
randn (GRand *r)
{
  double u1 = 1.0 - g_rand_double (r), u2 = g_rand_double (r);
  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

static void
rand_path (GRand *r, guint T, guint K, guint *states)
{
  guint t = 0;
  while (t < T) {
    guint s = (guint) g_rand_int_range (r, 0, (gint32) K);
    guint len = (guint) g_rand_int_range (r, 2, 11);
    for (guint k = 0; k < len && t < T; k++)
      states[t++] = s;
  }
}

static int
cmp_double (const void *a, const void *b)
{
  const double x = *(const double *) a, y = *(const double *) b;
  return (x > y) - (x < y);
}

static double
median (double *v, guint n)
{
  qsort (v, n, sizeof (double), cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Runs a shell command, returns its wall time in seconds (< 0 on failure). */
static double
time_command (const char *cmd)
{
  const char *argv[] = { "/bin/sh", "-c", cmd, NULL };
  g_autoptr (GError) error = NULL;
  g_autofree char *err = NULL;
  gint status;
  gint64 t0 = g_get_monotonic_time (), t1;

  if (!g_spawn_sync (NULL, (char **) argv, NULL, G_SPAWN_DEFAULT, NULL, NULL, NULL, &err,
                     &status, &error) || !g_spawn_check_wait_status (status, &error)) {
    g_printerr ("command failed: %s: %s %s\n", cmd, error->message, err ? err : "");
    return -1.0;
  }
  t1 = g_get_monotonic_time ();
  return (t1 - t0) / 1e6;
}

/* Per-frame diagonal precisions/means for the forced full solver. */
typedef struct {
  guint         n;
  const guint  *states;
  const double *prec;   /* K × n×n */
  const double *means;  /* K × n */
} PathFrames;

static void
path_frames_cb (guint t, gpointer data, const double **prec, const double **mean,
                double *scratch_prec, double *scratch_mean)
{
  const PathFrames *p = data;
  *prec = p->prec + (gsize) p->states[t] * p->n * p->n;
  *mean = p->means + (gsize) p->states[t] * p->n;
}

static void
bench_diagonal (GRand *rng, const char *mlpg, const char *x2x)
{
  const guint T = (guint) opt_frames, D = (guint) opt_dims, K = (guint) opt_states, n = 2 * D;
  g_autofree double *means = g_new (double, K * n), *covs = g_new0 (double, K * n * n);
  g_autofree double *prec = g_new0 (double, K * n * n);
  g_autofree double *y = g_new (double, (gsize) T * D), *yf = g_new (double, (gsize) T * D);
  g_autofree double *times = g_new (double, MAX (opt_runs, opt_sptk_runs));
  g_autofree guint *states = g_new (guint, T);
  g_autofree float *rec = g_new (float, (gsize) T * 4 * D);
  g_autofree char *in_path = NULL, *out_path = NULL, *cmd = NULL, *iocmd = NULL, *data = NULL;
  g_autoptr (VpSynth) synth = NULL;
  g_autoptr (GError) error = NULL;
  VpGeodesicParams params = { D, 1.0, FALSE };
  PathFrames pf = { n, states, prec, means };
  double t_sptk, t_io, t_ours, t_full, dmax = 0.0, dmax_full = 0.0, ymax = 0.0;
  gsize len;
  gint fd;

  /* Float32-representable parameters, so that both solvers see the same input. */
  for (guint j = 0; j < K; j++)
    for (guint i = 0; i < D; i++) {
      means[j * n + i] = (float) (2.0 * randn (rng));
      means[j * n + D + i] = (float) (0.3 * randn (rng));
      covs[j * n * n + i * n + i] = (float) g_rand_double_range (rng, 0.2, 1.0);
      covs[j * n * n + (D + i) * n + D + i] = (float) g_rand_double_range (rng, 0.01, 0.2);
      prec[j * n * n + i * n + i] = 1.0 / covs[j * n * n + i * n + i];
      prec[j * n * n + (D + i) * n + D + i] = 1.0 / covs[j * n * n + (D + i) * n + D + i];
    }
  rand_path (rng, T, K, states);
  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < D; i++) {
      const guint s = states[t];
      rec[(gsize) t * 4 * D + i] = (float) means[s * n + i];
      rec[(gsize) t * 4 * D + D + i] = (float) means[s * n + D + i];
      rec[(gsize) t * 4 * D + 2 * D + i] = (float) covs[s * n * n + i * n + i];
      rec[(gsize) t * 4 * D + 3 * D + i] = (float) covs[s * n * n + (D + i) * n + D + i];
    }

  fd = g_file_open_tmp ("vp-bench-XXXXXX.f32", &in_path, &error);
  g_assert_no_error (error);
  g_assert_true (write (fd, rec, sizeof (float) * 4 * D * T) == (ssize_t) (sizeof (float) * 4 * D * T));
  close (fd);
  fd = g_file_open_tmp ("vp-bench-out-XXXXXX.f32", &out_path, &error);
  g_assert_no_error (error);
  close (fd);

  printf ("== Diagonal: %u frames x %u dims, %u states, random dwell 2..10 frames ==\n", T, D, K);
  cmd = g_strdup_printf ("exec '%s' -l %u -d -1 1 -i 0 -s %d '%s' > '%s'", mlpg, D, opt_range,
                         in_path, out_path);
  iocmd = g_strdup_printf ("exec '%s' +ff '%s' > /dev/null", x2x, in_path);
  printf ("SPTK: %s\n", cmd);
  for (gint r = 0; r < opt_sptk_runs; r++) {
    times[r] = time_command (cmd);
    if (times[r] < 0)
      goto out;
  }
  t_sptk = median (times, (guint) opt_sptk_runs);
  for (gint r = 0; r < 3; r++)
    times[r] = time_command (iocmd);
  t_io = median (times, 3);

  synth = vp_synth_new (K, D, means, covs, &error);
  g_assert_no_error (error);
  g_assert_true (vp_synth_is_diagonal (synth));
  for (gint r = 0; r < opt_runs; r++) {
    gint64 t0 = g_get_monotonic_time ();
    g_assert_true (vp_synth_path (synth, states, T, 1.0, NULL, y, &error));
    times[r] = (g_get_monotonic_time () - t0) / 1e6;
  }
  t_ours = median (times, (guint) opt_runs);
  for (gint r = 0; r < opt_runs; r++) {
    gint64 t0 = g_get_monotonic_time ();
    g_assert_true (vp_geodesic_solve (&params, T, path_frames_cb, &pf, NULL, yf, &error));
    times[r] = (g_get_monotonic_time () - t0) / 1e6;
  }
  t_full = median (times, (guint) opt_runs);

  g_assert_true (g_file_get_contents (out_path, &data, &len, &error));
  g_assert_cmpuint (len, ==, sizeof (float) * T * D);
  for (gsize k = 0; k < (gsize) T * D; k++) {
    const float s = ((const float *) data)[k];
    dmax = MAX (dmax, fabs (y[k] - s));
    dmax_full = MAX (dmax_full, fabs (y[k] - yf[k]));
    ymax = MAX (ymax, fabs (y[k]));
  }
  printf ("SPTK mlpg -s %d (median of %d, incl. process start and float32 file I/O): %.3f s\n",
          opt_range, opt_sptk_runs, t_sptk);
  printf ("  reading the same input with SPTK x2x +ff alone: %.3f s -> mlpg excluding input "
          "~%.3f s\n", t_io, t_sptk - t_io);
  printf ("ours, vp_synth_path diagonal O(T*D) (median of %d): %.4f s  (%.0f frames/s)\n",
          opt_runs, t_ours, T / t_ours);
  printf ("ours, full block solver forced on the same data (median of %d): %.4f s  (%.0f frames/s)\n",
          opt_runs, t_full, T / t_full);
  printf ("speed-up vs SPTK: diagonal path %.0fx (%.0fx excluding SPTK's input), full solver %.1fx\n",
          t_sptk / t_ours, (t_sptk - t_io) / t_ours, t_sptk / t_full);
  printf ("accuracy: max |ours - SPTK| = %.3g (max |y| = %.3g, float32 rel. eps 6e-8); "
          "max |diagonal - full| = %.3g\n", dmax, ymax, dmax_full);
  if (opt_check_range > 0) {
    /* SPTK's -s is a truncated recursion: a longer range shows how much of
     * the difference is SPTK's truncation and how much float32 output. */
    g_autofree char *cmd2 = g_strdup_printf ("exec '%s' -l %u -d -1 1 -i 0 -s %d '%s' > '%s'",
                                             mlpg, D, opt_check_range, in_path, out_path);
    g_autofree char *data2 = NULL;
    double t2 = time_command (cmd2), d2 = 0.0;
    if (t2 >= 0 && g_file_get_contents (out_path, &data2, &len, NULL) && len == sizeof (float) * T * D) {
      for (gsize k = 0; k < (gsize) T * D; k++)
        d2 = MAX (d2, fabs (y[k] - ((const float *) data2)[k]));
      printf ("check: SPTK mlpg -s %d (one run): %.3f s, max |ours - SPTK| = %.3g\n",
              opt_check_range, t2, d2);
    }
  }
out:
  g_unlink (in_path);
  g_unlink (out_path);
}

static void
bench_full (GRand *rng, guint D)
{
  const guint T = (guint) opt_full_frames, K = (guint) opt_states, n = 2 * D;
  g_autofree double *means = g_new (double, K * n), *covs = g_new (double, K * n * n);
  g_autofree double *q = g_new (double, n * n);
  g_autofree double *y = g_new (double, (gsize) T * D), *times = g_new (double, opt_runs);
  g_autofree guint *states = g_new (guint, T);
  g_autofree double *gamma = NULL;
  g_autoptr (VpSynth) synth = NULL;
  g_autoptr (GError) error = NULL;
  double t_ours, t_post;

  for (guint j = 0; j < K; j++) {
    double *c = covs + j * n * n;
    for (guint i = 0; i < n * n; i++)
      q[i] = randn (rng);
    /* K_j = 0.1 (Q Qᵀ/n + 0.2 I): SPD, condition number O(10²). */
    cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) n, (int) n, (int) n, 0.1 / n, q,
                 (int) n, q, (int) n, 0.0, c, (int) n);
    for (guint a = 0; a < n; a++) {
      c[a * n + a] += 0.02;
      for (guint b = 0; b < a; b++)
        c[a * n + b] = c[b * n + a];
    }
    for (guint i = 0; i < D; i++) {
      means[j * n + i] = 2.0 * randn (rng);
      means[j * n + D + i] = 0.3 * randn (rng);
    }
  }
  rand_path (rng, T, K, states);
  synth = vp_synth_new (K, D, means, covs, &error);
  g_assert_no_error (error);
  g_assert_false (vp_synth_is_diagonal (synth));
  for (gint r = 0; r < opt_runs; r++) {
    gint64 t0 = g_get_monotonic_time ();
    if (!vp_synth_path (synth, states, T, 1.0, NULL, y, &error)) {
      g_printerr ("full D=%u failed: %s\n", D, error->message);
      return;
    }
    times[r] = (g_get_monotonic_time () - t0) / 1e6;
  }
  t_ours = median (times, (guint) opt_runs);
  printf ("== Full covariance D=%u (P_t %ux%u), %u frames, %u states ==\n", D, n, n, T, K);
  printf ("ours, vp_synth_path block Cholesky (median of %d): %.3f s  (%.0f frames/s, %.2f us/frame), "
          "workspace %.0f MB\n", opt_runs, t_ours, T / t_ours, 1e6 * t_ours / T,
          (double) T * D * (D + 1) * sizeof (double) / 1e6);

  /* Posterior weighting with 3 states per frame (the path's state + 2 others). */
  gamma = g_new0 (double, (gsize) T * K);
  for (guint t = 0; t < T; t++) {
    gamma[(gsize) t * K + states[t]] += 0.6;
    gamma[(gsize) t * K + (guint) g_rand_int_range (rng, 0, (gint32) K)] += 0.3;
    gamma[(gsize) t * K + (guint) g_rand_int_range (rng, 0, (gint32) K)] += 0.1;
  }
  for (gint r = 0; r < opt_runs; r++) {
    gint64 t0 = g_get_monotonic_time ();
    if (!vp_synth_posterior (synth, gamma, T, 1.0, NULL, y, &error)) {
      g_printerr ("posterior D=%u failed: %s\n", D, error->message);
      return;
    }
    times[r] = (g_get_monotonic_time () - t0) / 1e6;
  }
  t_post = median (times, (guint) opt_runs);
  printf ("ours, vp_synth_posterior, 3 states/frame (median of %d): %.3f s  (%.0f frames/s)\n",
          opt_runs, t_post, T / t_post);
}

int
main (int argc, char **argv)
{
  g_autoptr (GOptionContext) ctx = g_option_context_new ("- geodesic solver benchmark");
  g_autoptr (GError) error = NULL;
  g_autoptr (GRand) rng = g_rand_new_with_seed (1999);
  const char *dir = g_getenv ("VP_SPTK_DIR");
  g_autofree char *mlpg = NULL, *x2x = NULL;

  g_option_context_add_main_entries (ctx, entries, NULL);
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    g_printerr ("%s\n", error->message);
    return 2;
  }
  if (opt_frames < 2 || opt_dims < 1 || opt_runs < 1 || opt_sptk_runs < 1 || opt_full_frames < 2
      || opt_states < 1 || opt_range < 1) {
    g_printerr ("bad option value\n");
    return 2;
  }
  mlpg = g_build_filename (dir ? dir : "/usr/libexec/sptk/bin", "mlpg", NULL);
  x2x = g_build_filename (dir ? dir : "/usr/libexec/sptk/bin", "x2x", NULL);
  if (!g_file_test (mlpg, G_FILE_TEST_IS_EXECUTABLE)) {
    g_printerr ("SPTK mlpg not found at %s (set VP_SPTK_DIR)\n", mlpg);
    return 1;
  }
  printf ("OPENBLAS_NUM_THREADS=%s\n", g_getenv ("OPENBLAS_NUM_THREADS") ? g_getenv ("OPENBLAS_NUM_THREADS") : "(unset)");
  if (opt_only == NULL || g_str_equal (opt_only, "diagonal"))
    bench_diagonal (rng, mlpg, x2x);
  if (opt_only == NULL || g_str_equal (opt_only, "full16"))
    bench_full (rng, 16);
  if (opt_only == NULL || g_str_equal (opt_only, "full32"))
    bench_full (rng, 32);
  g_free (opt_only);
  return 0;
}
