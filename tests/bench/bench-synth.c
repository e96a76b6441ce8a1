/* voicepuppet — benchmark of end-to-end synthesis speed (issue 7; not a test).
 *
 * How many times faster than real time the whole voice-driven chain runs on
 * one core (this thread's CPU time, so other load on the machine does not
 * count), with real time itself as the anchor (× real time = seconds of
 * audio / CPU seconds):
 *
 *  - features:     vpfeatures' analyser on the audio (vp_features_*);
 *  - analysis:     the puppet's analyzer, z-scoring, emissions and
 *                  whole-utterance Viterbi (vp_analyzer_*), and the puppet's
 *                  voice network when it has one (--no-guide: without);
 *  - synthesis:    the geodesic (vp_synthesizer_*) to face points at the
 *                  puppet's frame rate, guided by the network's prediction;
 *  - trajectories: the three together (target ≥ 1000× real time);
 *  - 720p video:   trajectories, then every frame drawn by facewarp's mesh
 *                  warp on the astronaut portrait at 1280×720 BGRx, still
 *                  mode (vp_retarget_apply + vp_mesh_render), as the
 *                  facewarp element does (target ≥ 5× real time). Encoding
 *                  is not included.
 *
 * Median of 5 runs. The audio is a WAV file (--wav, e.g. a vp-corpus
 * utterance, repeated to --seconds) or, without one, a synthetic vowel-like
 * signal (pulse train through two resonators, syllable-rate amplitude).
 * The puppet is --puppet FILE (e.g. from vp-eval --save-puppet; its voice
 * dimensions must be vpfeatures' default) or the built-in puppet, which
 * is then driven by the first 8 feature dimensions.
 *
 * --dump PREFIX writes what the last run computed, raw little-endian, for
 * checking that a speed-up changed nothing: PREFIX.features (T × V float32),
 * PREFIX.states (T × n_parts uint32), PREFIX.points (T × 2·n_points float32).
 *
 * Usage: bench-synth [--puppet FILE] [--wav FILE] [--seconds S] [--no-video]
 *                    [--runs N] [--dump PREFIX] [--stats] [--no-guide]
 * Run from the source root (tests/data/astronaut.points) or set VP_SOURCE_ROOT. */
#define _GNU_SOURCE
#include <math.h>
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>

#include "audio/vp-features.h"
#include "cv/vp-cv-image.h"
#include "face/vp-mesh.h"
#include "face/vp-mouth.h"
#include "face/vp-retarget.h"
#include "face/vp-warp.h"
#include "model/vp-analyzer.h"
#include "model/vp-puppet.h"
#include "model/vp-synthesizer.h"

#define ASTRONAUT "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"
#define N68 68
#define RATE 16000

static gchar *opt_puppet = NULL, *opt_wav = NULL;
static double opt_seconds = 60.0;
static gboolean opt_no_video = FALSE;
static gint opt_runs = 5;
static gchar *opt_dump = NULL;
static gboolean opt_stats = FALSE, opt_no_guide = FALSE;

static GOptionEntry entries[] = {
  { "puppet", 0, 0, G_OPTION_ARG_FILENAME, &opt_puppet, "puppet file (default: built-in)", "FILE" },
  { "wav", 0, 0, G_OPTION_ARG_FILENAME, &opt_wav, "16-bit mono WAV (default: synthetic)", "FILE" },
  { "seconds", 0, 0, G_OPTION_ARG_DOUBLE, &opt_seconds, "seconds of audio (default 60)", "S" },
  { "no-video", 0, 0, G_OPTION_ARG_NONE, &opt_no_video, "skip the 720p video rows", NULL },
  { "runs", 0, 0, G_OPTION_ARG_INT, &opt_runs, "runs, the median is reported (default 5)", "N" },
  { "no-guide", 0, 0, G_OPTION_ARG_NONE, &opt_no_guide,
    "leave out the puppet's voice network and its guide (vpviterbi guide=false)", NULL },
  { "stats", 0, 0, G_OPTION_ARG_NONE, &opt_stats,
    "also compute the utterance statistics, as vpviterbi does for its bus message", NULL },
  { "dump", 0, 0, G_OPTION_ARG_FILENAME, &opt_dump,
    "write the last run's features, states and points to PREFIX.{features,states,points}", "PREFIX" },
  G_OPTION_ENTRY_NULL
};

static double
cpu_seconds (void)
{
  struct timespec ts;

  clock_gettime (CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int
cmp_double (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;

  return x < y ? -1 : x > y;
}

static float *
load_audio (guint *n, guint *rate)
{
  float *out;

  if (opt_wav != NULL) {
    g_autofree gchar *data = NULL;
    gsize len;
    const guint8 *p, *end;
    guint32 r, sz;
    guint m;

    if (!g_file_get_contents (opt_wav, &data, &len, NULL) || len < 44
        || memcmp (data, "RIFF", 4) != 0)
      return NULL;
    memcpy (&r, data + 24, 4);
    *rate = GUINT32_FROM_LE (r);
    p = (const guint8 *) data + 12;
    end = (const guint8 *) data + len;
    while (p + 8 <= end && memcmp (p, "data", 4) != 0) {
      memcpy (&sz, p + 4, 4);
      p += 8 + GUINT32_FROM_LE (sz);
    }
    if (p + 8 > end)
      return NULL;
    memcpy (&sz, p + 4, 4);
    m = MIN (GUINT32_FROM_LE (sz), (guint32) (end - p - 8)) / 2;
    if (m == 0)
      return NULL;
    *n = (guint) (opt_seconds * *rate);
    out = g_new (float, *n);
    for (guint i = 0; i < *n; i++) {   /* the utterance, repeated */
      gint16 s;

      memcpy (&s, p + 8 + 2 * (i % m), 2);
      out[i] = GINT16_FROM_LE (s) / 32768.0f;
    }
    return out;
  }
  *rate = RATE;
  *n = (guint) (opt_seconds * RATE);
  out = g_new (float, *n);
  {
    double y1[2] = { 0, 0 }, y2[2] = { 0, 0 };

    for (guint i = 0; i < *n; i++) {
      double t = (double) i / RATE, f1 = 500 + 250 * sin (2 * G_PI * 3.1 * t);
      double f2 = 1500 + 600 * sin (2 * G_PI * 1.7 * t), x = (i % 133) == 0 ? 1.0 : 0.0, y = x;
      double env = 0.5 + 0.5 * sin (2 * G_PI * 4.0 * t);

      for (int k = 0; k < 2; k++) {   /* two resonators, bandwidth 100 Hz */
        double f = k == 0 ? f1 : f2, rr = exp (-G_PI * 100.0 / RATE);
        double yk = y + 2 * rr * cos (2 * G_PI * f / RATE) * y1[k] - rr * rr * y2[k];

        y2[k] = y1[k];
        y1[k] = yk;
        y = yk;
      }
      out[i] = (float) (0.02 * env * y);
    }
  }
  return out;
}

/* PREFIX.what ← n bytes (the machine is little-endian x86-64). */
static gboolean
dump (const gchar *prefix, const gchar *what, gconstpointer data, gsize n)
{
  g_autofree gchar *path = g_strdup_printf ("%s.%s", prefix, what);
  g_autoptr (GError) error = NULL;

  if (!g_file_set_contents (path, data, (gssize) n, &error)) {
    g_printerr ("%s\n", error->message);
    return FALSE;
  }
  return TRUE;
}

/* Features of the whole signal: T × V. */
static float *
features (const float *pcm, guint n, guint rate, guint *T, guint *V)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  GArray *out;
  guint64 idx;

  vp_features_config_init (&cfg);
  cfg.sample_rate = rate;
  f = vp_features_new (&cfg, NULL);
  g_assert (f != NULL);
  *V = vp_features_n_dims (f);
  out = g_array_new (FALSE, FALSE, sizeof (float));
  vp_features_push (f, pcm, n);
  vp_features_flush (f);
  {
    g_autofree float *frame = g_new (float, *V);

    while (vp_features_pull (f, frame, &idx))
      g_array_append_vals (out, frame, *V);
  }
  *T = out->len / *V;
  vp_features_free (f);
  return (float *) g_array_free (out, FALSE);
}

/* Voice frames (T × dims, the puppet's) → states (T × n_parts) and, with
 * the puppet's voice network, *guide (T × *G; else NULL, *G = 0). */
static guint32 *
analyse (const VpPuppet *pp, const float *voice, guint T, guint stride, float **guide, guint *G)
{
  VpAnalyzer *an = vp_analyzer_new_full (pp, VP_DECODER_WHOLE, FALSE, 0, !opt_no_guide);
  guint32 *st = g_new (guint32, (gsize) T * pp->n_parts);
  guint n = 0;

  *G = vp_analyzer_guide_dims (an);
  *guide = *G > 0 ? g_new (float, (gsize) T * *G) : NULL;

  for (guint t = 0; t < T; t++)
    vp_analyzer_push (an, voice + (gsize) t * stride);
  vp_analyzer_finish (an);
  if (opt_stats) {
    VpFbStats fs;
    guint nf;

    vp_analyzer_get_stats (an, &nf, &fs);
  }
  while (n < T && vp_analyzer_pop_guided (an, st + (gsize) n * pp->n_parts, NULL,
          *guide != NULL ? *guide + (gsize) n * *G : NULL))
    n++;
  g_assert (n == T);
  vp_analyzer_free (an);
  return st;
}

static float *
synthesise (const VpPuppet *pp, const guint32 *st, const float *guide, guint G, guint T,
    float *pose)
{
  VpSynthesizerConfig cfg = { pp->fps_n, pp->fps_d, pp->fps_n, pp->fps_d, VP_DECODER_WHOLE,
    FALSE, 1.0 };
  VpSynthesizer *sy = vp_synthesizer_new (pp, &cfg, NULL);
  float *out = g_new (float, (gsize) T * 2 * pp->n_points);
  VpSynthFrame fr;
  guint n = 0;

  g_assert (sy != NULL);
  if (guide != NULL) {
    g_autofree double *prec = g_new (double, G);

    g_assert (vp_synthesizer_guide_dims (sy) == G && vp_puppet_guide_precision (pp, -1, prec));
    vp_synthesizer_set_guide (sy, prec);
  }
  for (guint t = 0; t < T; t++)
    vp_synthesizer_push_guided (sy, st + (gsize) t * pp->n_parts, NULL,
        guide != NULL ? guide + (gsize) t * G : NULL, NULL);
  vp_synthesizer_finish (sy, NULL);
  while (n < T && vp_synthesizer_pop (sy, &fr, out + (gsize) n * 2 * pp->n_points)) {
    memcpy (pose + 4 * n, fr.pose, sizeof (fr.pose));
    n++;
  }
  g_assert (n == T);
  vp_synthesizer_free (sy);
  return out;
}

int
main (int argc, char **argv)
{
  g_autoptr (GOptionContext) ctx = g_option_context_new ("- end-to-end synthesis speed");
  g_autoptr (GError) error = NULL;
  g_autoptr (VpPuppet) pp = NULL;
  g_autofree float *pcm = NULL;
  guint n = 0, rate = 0, T = 0, V = 0, stride;
  double *t_feat, *t_an, *t_syn, *t_traj, *t_video, secs;
  const char *root = g_getenv ("VP_SOURCE_ROOT");
  g_autofree gchar *ptsfile = g_build_filename (root ? root : ".", "tests", "data",
      "astronaut.points", NULL);
  g_autoptr (VpRgbaImage) src = NULL;
  double pts[2 * N68];
  gboolean guided = FALSE;

  g_option_context_add_main_entries (ctx, entries, NULL);
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    g_printerr ("%s\n", error->message);
    return 2;
  }
  if (opt_runs < 1 || opt_runs > 1000) {
    g_printerr ("--runs must be 1..1000\n");
    return 2;
  }
  t_feat = g_new0 (double, opt_runs);
  t_an = g_new0 (double, opt_runs);
  t_syn = g_new0 (double, opt_runs);
  t_traj = g_new0 (double, opt_runs);
  t_video = g_new0 (double, opt_runs);
  pp = opt_puppet ? vp_puppet_load (opt_puppet, &error) : vp_puppet_new_builtin (1);
  if (pp == NULL || !vp_puppet_validate (pp, &error)) {
    g_printerr ("%s\n", error->message);
    return 1;
  }
  pcm = load_audio (&n, &rate);
  if (pcm == NULL) {
    g_printerr ("cannot read %s (16-bit mono WAV)\n", opt_wav);
    return 1;
  }
  secs = (double) n / rate;
  if (!opt_no_video) {
    src = vp_cv_image_load (ASTRONAUT, &error);
    if (src == NULL || !vp_mesh_points_load (ptsfile, pts, &error)) {
      g_printerr ("%s (run from the source root or set VP_SOURCE_ROOT; or --no-video)\n",
          error->message);
      return 1;
    }
  }

  for (int r = 0; r < opt_runs; r++) {
    double c0 = cpu_seconds (), c1, c2, c3;
    g_autofree float *voice = features (pcm, n, rate, &T, &V);
    g_autofree guint32 *st = NULL;
    g_autofree float *guide = NULL;
    guint G = 0;
    g_autofree float *faces = NULL, *pose = g_new (float, 4 * (gsize) T);

    c1 = cpu_seconds ();
    if (V < pp->voice_dims) {
      g_printerr ("the puppet wants %u voice dimensions, the features have %u\n", pp->voice_dims, V);
      return 1;
    }
    stride = V;   /* the built-in puppet reads the first voice_dims features */
    st = analyse (pp, voice, T, stride, &guide, &G);
    c2 = cpu_seconds ();
    faces = synthesise (pp, st, guide, G, T, pose);
    if (r == 0)
      guided = G > 0;
    c3 = cpu_seconds ();
    t_feat[r] = c1 - c0;
    t_an[r] = c2 - c1;
    t_syn[r] = c3 - c2;
    t_traj[r] = c3 - c0;
    if (opt_dump && r == opt_runs - 1 &&
        !(dump (opt_dump, "features", voice, (gsize) T * V * sizeof (float)) &&
          dump (opt_dump, "states", st, (gsize) T * pp->n_parts * sizeof (guint32)) &&
          dump (opt_dump, "points", faces, (gsize) T * 2 * pp->n_points * sizeof (float))))
      return 1;

    if (!opt_no_video) {
      static const guint tris[6] = { 0, 1, 2, 0, 2, 3 };
      const gint w = 1280, h = 720;
      VpImage s = { VP_IMAGE_RGBA, src->width, src->height, { src->data, NULL, NULL },
        { src->stride, 0, 0 } };
      double sxy[8] = { 0, 0, src->width, 0, src->width, src->height, 0, src->height };
      double dxy[8] = { 0, 0, w, 0, w, h, 0, h }, ipts[2 * N68], dst68[2 * N68], head[6];
      gint stride_px = w * 4;
      g_autofree guint8 *rgba = g_malloc0 ((gsize) stride_px * h);
      g_autofree guint8 *bgrx = g_malloc0 ((gsize) stride_px * h);
      g_autofree guint8 *out = g_malloc0 ((gsize) stride_px * h);
      VpImage ri = { VP_IMAGE_RGBA, w, h, { rgba, NULL, NULL }, { stride_px, 0, 0 } };
      VpImage portrait = { VP_IMAGE_BGRX, w, h, { bgrx, NULL, NULL }, { stride_px, 0, 0 } };
      VpImage dst = { VP_IMAGE_BGRX, w, h, { out, NULL, NULL }, { stride_px, 0, 0 } };
      g_autoptr (VpRetarget) rt = NULL;
      g_autoptr (VpMesh) mesh = NULL;
      VpRetargetConfig rc;
      VpMouthConfig mouth;
      double v0;

      /* the portrait at 720p (setup, not timed) */
      vp_warp_triangles (&s, &ri, sxy, dxy, tris, 2, NULL);
      for (gsize i = 0; i < (gsize) w * h; i++) {
        bgrx[4 * i] = rgba[4 * i + 2];
        bgrx[4 * i + 1] = rgba[4 * i + 1];
        bgrx[4 * i + 2] = rgba[4 * i];
        bgrx[4 * i + 3] = 255;
      }
      for (guint i = 0; i < N68; i++) {
        ipts[2 * i] = pts[2 * i] * w / src->width;
        ipts[2 * i + 1] = pts[2 * i + 1] * h / src->height;
      }
      rt = vp_retarget_new (pp->n_points, pp->point_ids, pp->mean_face, &error);
      mesh = vp_mesh_new (ipts, w, h, &error);
      g_assert (rt != NULL && mesh != NULL);
      vp_retarget_set_target (rt, ipts);
      vp_retarget_config_init (&rc);
      vp_mouth_config_init (&mouth);
      v0 = cpu_seconds ();
      for (guint t = 0; t < T; t++) {
        vp_retarget_apply (rt, &rc, faces + (gsize) t * 2 * pp->n_points, pose + 4 * t, dst68, head);
        vp_mesh_render (mesh, &portrait, &dst, dst68, rc.head_motion ? head : NULL, &mouth, NULL);
      }
      t_video[r] = t_traj[r] + (cpu_seconds () - v0);
    }
  }
  qsort (t_feat, opt_runs, sizeof (double), cmp_double);
  qsort (t_an, opt_runs, sizeof (double), cmp_double);
  qsort (t_syn, opt_runs, sizeof (double), cmp_double);
  qsort (t_traj, opt_runs, sizeof (double), cmp_double);
  qsort (t_video, opt_runs, sizeof (double), cmp_double);

  printf ("bench-synth: %.1f s of audio (%s), %u frames at %.3f fps, puppet %s "
      "(%u part(s), %u states, %u voice dims, %s), one core, median of %d\n\n", secs,
      opt_wav ? opt_wav : "synthetic", T, (double) pp->fps_n / pp->fps_d,
      opt_puppet ? opt_puppet : "built-in", pp->n_parts, vp_puppet_total_states (pp),
      pp->voice_dims, guided ? "guided by its voice network" : "states only", opt_runs);
  printf ("| stage | CPU s | × real time |\n|---|---|---|\n");
  printf ("| features (vpfeatures) | %.3f | %.0f |\n", t_feat[opt_runs / 2], secs / t_feat[opt_runs / 2]);
  printf ("| analysis (z-score, emissions, Viterbi) | %.3f | %.0f |\n", t_an[opt_runs / 2], secs / t_an[opt_runs / 2]);
  printf ("| synthesis (geodesic → points) | %.3f | %.0f |\n", t_syn[opt_runs / 2], secs / t_syn[opt_runs / 2]);
  printf ("| **trajectories: audio → face points** (target ≥ 1000×) | %.3f | %.0f |\n", t_traj[opt_runs / 2],
      secs / t_traj[opt_runs / 2]);
  if (!opt_no_video)
    printf ("| **720p video: + facewarp, BGRx, still** (target ≥ 5×) | %.3f | %.1f |\n",
        t_video[opt_runs / 2], secs / t_video[opt_runs / 2]);
  g_free (t_feat);
  g_free (t_an);
  g_free (t_syn);
  g_free (t_traj);
  g_free (t_video);
  return 0;
}
