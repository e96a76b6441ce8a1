/* voicepuppet — benchmark of the acoustic front end (not a test).
 *
 * The same 10 minutes of speech (espeak-ng, tiled to length, with a −65 dB
 * noise floor so that SPTK meets no singular frame, resampled to 16 kHz
 * once, outside the timings) through:
 *   - the analyser with all feature groups, the default groups, and LPC
 *     alone (default 16 kHz analysis with its band-limiting filter, and
 *     native-rate analysis, which is exactly SPTK's computation);
 *   - SPTK 3.9 `frame -l 400 -p 534 | window -l 400 -w 1 -n 0 | lpc -l 400 -m 18`
 *     (spawned, on a float32 file; hop 534 ≈ the NTSC frame at 16 kHz);
 *   - all groups from 48 kHz input (the same speech resampled to 48 kHz);
 *   - the vpfeatures element in gst-launch-1.0, if the plugin is found.
 * Our timings are process CPU time on one thread (OpenBLAS set to one
 * thread), best of --runs; SPTK's are the children's CPU time (user + sys,
 * all pipeline stages) and wall time, best of --sptk-runs.
 *
 * Usage: bench-features [--seconds S] [--runs R] [--sptk-runs R]
 * Needs espeak-ng; SPTK from $VP_SPTK_DIR, else /usr/libexec/sptk/bin. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/resource.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <cblas.h>

#include "audio/vp-features.h"
#include "audio/vp-frame.h"

static gint opt_seconds = 600, opt_runs = 3, opt_sptk_runs = 3;

static GOptionEntry entries[] = {
  { "seconds", 0, 0, G_OPTION_ARG_INT, &opt_seconds, "length of the audio", "S" },
  { "runs", 0, 0, G_OPTION_ARG_INT, &opt_runs, "timed runs of ours (best)", "R" },
  { "sptk-runs", 0, 0, G_OPTION_ARG_INT, &opt_sptk_runs, "timed runs of SPTK (best)", "R" },
  G_OPTION_ENTRY_NULL
};

static const gchar *text =
    "Voice puppetry learns how a face moves while its owner speaks, and then lets any voice "
    "drive that face. The audio is cut into frames at the video rate; every frame gets linear "
    "prediction coefficients, perceptual cepstra filtered in time, the first three formants, "
    "and the energy in the bands where voiced speech lives. A hidden Markov model trained on "
    "the face decides which facial state each frame most likely belongs to, and a smooth "
    "trajectory through those states becomes the animation. Quick brown foxes jump over lazy "
    "dogs while seven silver swans swim slowly southward. ";

static double
cpu_now (void)
{
  struct timespec ts;

  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double
children_cpu (void)
{
  struct rusage ru;

  getrusage (RUSAGE_CHILDREN, &ru);
  return ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec + ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
}

/* Runs cmd; a non-zero exit is fatal unless may_fail. */
static void
run_sh (const gchar *cmd, const gchar *const *envp, gboolean may_fail)
{
  gchar *argv[] = { (gchar *) "/bin/sh", (gchar *) "-c", (gchar *) cmd, NULL };
  gint status;
  gchar *err = NULL;
  GError *error = NULL;

  if (!g_spawn_sync (NULL, argv, (gchar **) envp, G_SPAWN_DEFAULT, NULL, NULL, NULL, &err, &status, &error))
    g_error ("%s: %s", cmd, error->message);
  if (!may_fail && !g_spawn_check_wait_status (status, NULL))
    g_error ("'%s' failed: %s", cmd, err);
  g_free (err);
}

/* espeak-ng speech, 16-bit mono WAV → float, tiled to `seconds`. */
static float *
make_speech (const gchar *dir, double seconds, guint *rate, gsize *n)
{
  gchar *txt = g_build_filename (dir, "text.txt", NULL), *wav = g_build_filename (dir, "s.wav", NULL);
  gchar *cmd, *data;
  gsize len, pos = 12, n16 = 0;
  const guint8 *d16 = NULL;
  GString *t = g_string_new (NULL);
  float *x;
  guint32 s = 1;

  for (guint i = 0; i < 4; i++)
    g_string_append (t, text);
  g_assert_true (g_file_set_contents (txt, t->str, -1, NULL));
  g_string_free (t, TRUE);
  if (!g_find_program_in_path ("espeak-ng"))
    g_error ("espeak-ng not found (Debian package espeak-ng)");
  cmd = g_strdup_printf ("espeak-ng -w '%s' -f '%s'", wav, txt);
  run_sh (cmd, NULL, FALSE);
  g_assert_true (g_file_get_contents (wav, &data, &len, NULL));
  while (pos + 8 <= len) {
    guint32 sz = GUINT32_FROM_LE (*(guint32 *) (data + pos + 4));
    if (!memcmp (data + pos, "fmt ", 4))
      *rate = GUINT32_FROM_LE (*(guint32 *) (data + pos + 12));
    if (!memcmp (data + pos, "data", 4)) {
      d16 = (const guint8 *) data + pos + 8;
      n16 = MIN (sz, len - pos - 8) / 2;
      break;
    }
    pos += 8 + sz + (sz & 1);
  }
  g_assert_true (d16 != NULL && n16 > 0);
  *n = (gsize) (seconds * *rate);
  x = g_new (float, *n);
  for (gsize i = 0; i < *n; i++) {
    gsize j = i % n16;

    /* plus a −65 dB noise floor: SPTK's lpc stops at espeak's digital silence */
    s = s * 1664525u + 1013904223u;
    x[i] = (gint16) (d16[2 * j] | (d16[2 * j + 1] << 8)) / 32768.0f
        + 1e-3f * ((s >> 8) / 8388608.0f - 1.0f);
  }
  g_unlink (wav);
  g_unlink (txt);
  g_free (wav);
  g_free (txt);
  g_free (cmd);
  g_free (data);
  return x;
}

typedef struct {
  const gchar *name;
  guint  rate;
  guint  kinds;
  guint  analysis_rate;
} Case;

/* Best CPU time of `runs` whole-stream analyses, pushed in 4096-sample buffers. */
static double
time_ours (const Case *c, const float *x, gsize n, guint *frames)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  double best = INFINITY;
  float *v;

  vp_features_config_init (&cfg);
  cfg.sample_rate = c->rate;
  cfg.kinds = c->kinds;
  cfg.analysis_rate = c->analysis_rate;
  f = vp_features_new (&cfg, NULL);
  v = g_new (float, vp_features_n_dims (f));
  *frames = 0;
  for (gint r = 0; r < opt_runs; r++) {
    double t0 = cpu_now (), t;
    guint nf = 0;

    vp_features_reset (f);
    for (gsize i = 0; i < n; i += 4096) {
      vp_features_push (f, x + i, MIN (4096, n - i));
      while (vp_features_pull (f, v, NULL))
        nf++;
    }
    vp_features_flush (f);
    while (vp_features_pull (f, v, NULL))
      nf++;
    t = cpu_now () - t0;
    best = MIN (best, t);
    *frames = nf;
  }
  g_free (v);
  vp_features_free (f);
  return best;
}

/* Best (children CPU, wall) of a spawned command. */
static void
time_spawned (const gchar *cmd, const gchar *const *envp, gboolean may_fail, gint runs,
              double *cpu, double *wall)
{
  *cpu = *wall = INFINITY;
  for (gint r = 0; r < runs; r++) {
    double c0 = children_cpu ();
    gint64 w0 = g_get_monotonic_time ();

    run_sh (cmd, envp, may_fail);
    *wall = MIN (*wall, (g_get_monotonic_time () - w0) / 1e6);
    *cpu = MIN (*cpu, children_cpu () - c0);
  }
}

static void
row (const gchar *name, guint frames, double cpu, double wall, double seconds)
{
  if (wall > 0)
    printf ("| %s | %u | %.3f | %.3f | %.0f× |\n", name, frames, cpu, wall, seconds / cpu);
  else
    printf ("| %s | %u | %.3f | – | %.0f× |\n", name, frames, cpu, seconds / cpu);
}

int
main (int argc, char **argv)
{
  GOptionContext *ctx = g_option_context_new ("- benchmark the acoustic front end");
  GError *error = NULL;
  gchar *dir, *f16, *out, *sptk_dir, *cmd;
  guint src_rate = 0, frames;
  gsize n_src, n16, n48;
  float *src, *x16, *x48;
  double seconds, cpu, wall;
  const Case cases[] = {
    { "ours, all 6 groups, 16 kHz in", 16000, VP_FEATURE_ALL, VP_FEATURES_DEFAULT_ANALYSIS_RATE },
    { "ours, default groups (42 dims), 16 kHz in", 16000, VP_FEATURE_DEFAULT, VP_FEATURES_DEFAULT_ANALYSIS_RATE },
    { "ours, LPC alone (order 18), 16 kHz in", 16000, VP_FEATURE_LPC, VP_FEATURES_DEFAULT_ANALYSIS_RATE },
    { "ours, LPC alone, native rate (no band-limit filter)", 16000, VP_FEATURE_LPC, 0 },
    { "ours, all 6 groups, 48 kHz in", 48000, VP_FEATURE_ALL, VP_FEATURES_DEFAULT_ANALYSIS_RATE },
  };

  g_option_context_add_main_entries (ctx, entries, NULL);
  if (!g_option_context_parse (ctx, &argc, &argv, &error))
    g_error ("%s", error->message);
  g_option_context_free (ctx);
  openblas_set_num_threads (1);
  seconds = opt_seconds;

  dir = g_dir_make_tmp ("vp-bench-XXXXXX", NULL);
  src = make_speech (dir, seconds, &src_rate, &n_src);
  x16 = vp_resample (src, n_src, src_rate, 16000, &n16);
  x48 = vp_resample (src, n_src, src_rate, 48000, &n48);
  f16 = g_build_filename (dir, "x16.f32", NULL);
  out = g_build_filename (dir, "out.f32", NULL);
  g_assert_true (g_file_set_contents (f16, (gchar *) x16, (gssize) (n16 * sizeof (float)), NULL));

  printf ("%.0f s of espeak-ng speech (%u Hz source, tiled), 30000/1001 fps output\n\n",
          seconds, src_rate);
  printf ("| contender | frames | CPU s | wall s | × real time (CPU) |\n|---|---|---|---|---|\n");
  for (guint i = 0; i < G_N_ELEMENTS (cases); i++) {
    cpu = time_ours (&cases[i], cases[i].rate == 48000 ? x48 : x16,
                     cases[i].rate == 48000 ? n48 : n16, &frames);
    row (cases[i].name, frames, cpu, 0, seconds);
  }

  /* SPTK, the same 16 kHz float file */
  sptk_dir = g_strdup (g_getenv ("VP_SPTK_DIR") ? g_getenv ("VP_SPTK_DIR") : "/usr/libexec/sptk/bin");
  cmd = g_strdup_printf ("%s/frame -l 400 -p 534 < '%s' | %s/window -l 400 -w 1 -n 0 | "
                         "%s/lpc -l 400 -m 18 > '%s'", sptk_dir, f16, sptk_dir, sptk_dir, out);
  /* SPTK's frame goes on while a frame reads new samples, so its last frame
   * is nearly all zeros and lpc exits there with "singular" after writing
   * every frame before it: allowed, checked by the frame count */
  time_spawned (cmd, NULL, TRUE, opt_sptk_runs, &cpu, &wall);
  {
    gchar *d;
    gsize len;
    g_assert_true (g_file_get_contents (out, &d, &len, NULL));
    frames = (guint) (len / (19 * sizeof (float)));
    g_free (d);
    if (frames + 2 < n16 / 534)
      g_error ("SPTK stopped early: %u frames", frames);
  }
  row ("SPTK `frame \\| window \\| lpc` (order 18)", frames, cpu, wall, seconds);
  g_free (cmd);

  /* the element, when the build's plugin is there */
#ifdef VP_PLUGIN_DIR
  if (g_find_program_in_path ("gst-launch-1.0")
      && g_file_test (VP_PLUGIN_DIR, G_FILE_TEST_IS_DIR)) {
    gchar *reg = g_build_filename (dir, "registry.bin", NULL);
    gchar **envp = g_get_environ ();

    envp = g_environ_setenv (envp, "GST_PLUGIN_PATH_1_0", VP_PLUGIN_DIR, TRUE);
    envp = g_environ_setenv (envp, "GST_REGISTRY", reg, TRUE);
    envp = g_environ_setenv (envp, "OPENBLAS_NUM_THREADS", "1", TRUE);
    cmd = g_strdup_printf ("gst-launch-1.0 -q filesrc location='%s' blocksize=16384 ! "
                           "rawaudioparse use-sink-caps=false format=pcm pcm-format=f32le "
                           "sample-rate=16000 num-channels=1 ! "
                           "vpfeatures kinds=lpc+lpc-cepstra+rasta-plp+plp+formants+bands ! "
                           "fakesink sync=false", f16);
    run_sh (cmd, (const gchar *const *) envp, FALSE);     /* registry warm-up */
    time_spawned (cmd, (const gchar *const *) envp, FALSE, opt_sptk_runs, &cpu, &wall);
    row ("vpfeatures element, all groups (gst-launch-1.0, incl. start-up)",
         (guint) ceil (seconds * 30000 / 1001), cpu, wall, seconds);
    g_strfreev (envp);
    g_free (cmd);
    g_unlink (reg);
    g_free (reg);
  }
#endif

  g_unlink (f16);
  g_unlink (out);
  g_rmdir (dir);
  g_free (f16);
  g_free (out);
  g_free (dir);
  g_free (sptk_dir);
  g_free (src);
  g_free (x16);
  g_free (x48);
  return 0;
}
