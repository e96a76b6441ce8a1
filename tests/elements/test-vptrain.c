/* voicepuppet — GstHarness tests of vptrain: face and voice streams drawn
 * from the built-in puppet go in through two harnesses on the one element,
 * a puppet file comes out, loads, validates and drives vpviterbi !
 * vpgeodesic better than the mean face; GAPs and segments split sequences;
 * errors leave an existing file untouched. Puppets get the spliced-context
 * voice front end by default (#GstVpTrain:context): 20 model features from
 * the stream's 8 or 16, which vpviterbi reads raw.
 *
 * VP_TEST_LIGHT=1 (automatic under valgrind) shrinks the data. */
#include "vp-test-util.h"

#include <math.h>
#include <string.h>
#include <glib/gstdio.h>

#if defined(__has_include)
#if __has_include(<valgrind/valgrind.h>)
#include <valgrind/valgrind.h>
#define VP_HAVE_VALGRIND_H 1
#endif
#endif

#include "model/vp-geodesic.h"
#include "vp-common.h"

#define FPS_N 30000
#define FPS_D 1001
#define FACE_CAPS "application/x-vp-face,format=F32LE,n-points=68,layout=ibug68,framerate=30000/1001"
#define VOICE_CAPS "application/x-vp-features,format=F32LE,n-dims=8,kinds=builtin,framerate=30000/1001"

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

/* T frames drawn from the built-in whole-face puppet: states from its HMM,
 * face coefficients along the geodesic through them plus noise, points, and
 * voice features from the states' voice Gaussians. */
typedef struct {
  guint  T;
  float *points;   /* T × 136 */
  float *voice;    /* T × 8 */
  float *pose;     /* T × 4: tx, ty, scale, rotation following the jaw */
} Data;

static void
data_make (const VpPuppet *pp, guint32 seed, guint T, Data *out)
{
  const VpPuppetPart *part = &pp->parts[0];
  guint K = part->n_states, C = part->n_pc, P = pp->n_points, V = pp->voice_dims;
  g_autoptr (GRand) r = g_rand_new_with_seed (seed);
  g_autofree guint *path = g_new (guint, T);
  g_autofree double *means = g_new (double, K * 2 * C), *covs = g_new (double, K * 4 * C * C);
  g_autofree double *coef = g_new (double, T * C), *v = g_new (double, V);
  g_autoptr (VpSynth) synth = NULL;

  for (guint j = 0; j < K; j++) {
    memcpy (means + j * 2 * C, part->face[j].mean, sizeof (double) * 2 * C);
    memcpy (covs + j * 4 * C * C, part->face[j].cov, sizeof (double) * 4 * C * C);
  }
  synth = vp_synth_new (K, C, means, covs, NULL);
  out->T = T;
  out->points = g_new (float, T * 2 * P);
  out->voice = g_new (float, T * V);
  out->pose = g_new (float, T * 4);
  vp_hmm_sample_path (part->hmm, r, T, path);
  fail_unless (vp_synth_path (synth, path, T, 1.0, NULL, coef, NULL));
  for (guint t = 0; t < T; t++) {
    double *c = coef + t * C;
    const double *cc[1] = { c };

    for (guint k = 0; k < C; k++)
      c[k] += 0.05 * part->basis_sd[k] * randn (r);
    vp_puppet_points (pp, cc, 1.0, out->points + t * 2 * P);
    for (guint i = 0; i < 2 * P; i++)
      out->points[t * 2 * P + i] += (float) (0.002 * randn (r));
    vp_gaussian_sample (&part->voice[path[t]], r, v);
    for (guint i = 0; i < V; i++)
      out->voice[t * V + i] = (float) v[i];
    out->pose[t * 4 + 0] = (float) (320.0 + 10.0 * c[0] / part->basis_sd[0] + 0.3 * randn (r));
    out->pose[t * 4 + 1] = (float) (240.0 + 2.0 * sin (0.05 * t) + 0.3 * randn (r));
    out->pose[t * 4 + 2] = (float) exp (0.02 * c[1] / part->basis_sd[1] + 0.002 * randn (r));
    out->pose[t * 4 + 3] = (float) (0.02 * sin (0.02 * t) + 0.002 * randn (r));
  }
}

static void
data_clear (Data *d)
{
  g_free (d->points);
  g_free (d->voice);
  g_free (d->pose);
}

static GstBuffer *
face_buffer_pose (const float *points, const float *pose, guint P, gboolean found, guint64 n)
{
  VpFaceHeader hdr = { found ? VP_FACE_FLAG_FOUND | VP_FACE_FLAG_TRACKED : 0, 1.0f,
    pose ? pose[0] : 0.0f, pose ? pose[1] : 0.0f, pose ? pose[2] : 1.0f, pose ? pose[3] : 0.0f };
  GstBuffer *buf = gst_buffer_new_allocate (NULL, sizeof hdr + 8 * P, NULL);

  gst_buffer_fill (buf, 0, &hdr, sizeof hdr);
  gst_buffer_fill (buf, sizeof hdr, points, 8 * P);
  GST_BUFFER_PTS (buf) = vp_frame_to_time (n, FPS_N, FPS_D);
  GST_BUFFER_DURATION (buf) = vp_frame_duration (n, FPS_N, FPS_D);
  GST_BUFFER_OFFSET (buf) = n;
  if (!found)
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_GAP);
  return buf;
}

static GstBuffer *
face_buffer (const float *points, guint P, gboolean found, guint64 n)
{
  return face_buffer_pose (points, NULL, P, found, n);
}

static GstBuffer *
voice_buffer (const float *feat, guint V, guint64 n)
{
  GstBuffer *buf = gst_buffer_new_memdup (feat, sizeof (float) * V);

  GST_BUFFER_PTS (buf) = vp_frame_to_time (n, FPS_N, FPS_D);
  GST_BUFFER_DURATION (buf) = vp_frame_duration (n, FPS_N, FPS_D);
  GST_BUFFER_OFFSET (buf) = n;
  return buf;
}

typedef struct {
  GstHarness *face, *voice;
  GstBus     *bus;
  gchar      *dir, *location;
} Rig;

static void rig_setup_caps (Rig *rig, const gchar *props, const gchar *voice_caps);

static void
rig_setup (Rig *rig, const gchar *props)
{
  rig_setup_caps (rig, props, VOICE_CAPS);
}

static void
rig_setup_caps (Rig *rig, const gchar *props, const gchar *voice_caps)
{
  GError *err = NULL;

  rig->face = gst_harness_new_with_padnames ("vptrain", "face", NULL);
  rig->voice = gst_harness_new_with_element (rig->face->element, "voice", NULL);
  rig->bus = vp_test_attach_bus (rig->face->element);
  rig->dir = g_dir_make_tmp ("vp-vptrain-XXXXXX", &err);
  fail_unless (rig->dir != NULL);
  rig->location = g_build_filename (rig->dir, "actor.puppet", NULL);
  g_object_set (rig->face->element, "location", rig->location, NULL);
  if (props != NULL && *props) {
    gchar **kv = g_strsplit_set (props, " =", -1);

    for (guint i = 0; kv[i] && kv[i + 1]; i += 2)
      gst_util_set_object_arg (G_OBJECT (rig->face->element), kv[i], kv[i + 1]);
    g_strfreev (kv);
  }
  gst_harness_set_src_caps_str (rig->face, FACE_CAPS);
  gst_harness_set_src_caps_str (rig->voice, voice_caps);
}

static void
rig_teardown (Rig *rig)
{
  gst_element_set_bus (rig->face->element, NULL);
  gst_object_unref (rig->bus);
  gst_harness_teardown (rig->voice);
  gst_harness_teardown (rig->face);
  g_unlink (rig->location);
  g_rmdir (rig->dir);
  g_free (rig->location);
  g_free (rig->dir);
}

/* Pushes frames [from, to) of d (frames listed in lost[] as faces not found). */
static void
rig_push_full (Rig *rig, const Data *d, guint from, guint to, guint64 n0, const guint *lost,
    guint n_lost, gboolean with_pose)
{
  for (guint t = from; t < to; t++) {
    gboolean found = TRUE;

    for (guint k = 0; k < n_lost; k++)
      found &= lost[k] != t;
    fail_unless_equals_int (gst_harness_push (rig->face,
            face_buffer_pose (d->points + t * 136, with_pose ? d->pose + t * 4 : NULL, 68, found,
                n0 + t - from)), GST_FLOW_OK);
    fail_unless_equals_int (gst_harness_push (rig->voice,
            voice_buffer (d->voice + t * 8, 8, n0 + t - from)), GST_FLOW_OK);
  }
}

static void
rig_push (Rig *rig, const Data *d, guint from, guint to, guint64 n0, const guint *lost,
    guint n_lost)
{
  rig_push_full (rig, d, from, to, n0, lost, n_lost, FALSE);
}

static gboolean
rig_eos (Rig *rig)
{
  fail_unless (gst_harness_push_event (rig->face, gst_event_new_eos ()));
  return gst_harness_push_event (rig->voice, gst_event_new_eos ());
}

/* Pops every message: counts the vptrain progress messages, notes the final
 * one, EOS and errors. */
static guint
count_progress (GstBus *bus, gboolean *written, gboolean *eos, guint *errors)
{
  GstMessage *msg;
  guint n = 0;

  *written = *eos = FALSE;
  *errors = 0;
  while ((msg = gst_bus_pop (bus)) != NULL) {
    const GstStructure *s = gst_message_get_structure (msg);

    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS)
      *eos = TRUE;
    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR)
      (*errors)++;
    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ELEMENT && gst_structure_has_name (s, "vptrain")) {
      const gchar *stage = gst_structure_get_string (s, "stage");

      n++;
      if (g_strcmp0 (stage, "written") == 0)
        *written = TRUE;
      if (g_strcmp0 (stage, "em") == 0) {
        guint it, states;
        gdouble lp;

        fail_unless (gst_structure_get_uint (s, "iteration", &it));
        fail_unless (gst_structure_get_uint (s, "states", &states));
        fail_unless (gst_structure_get_double (s, "log-posterior", &lp));
        fail_unless (states > 0 && isfinite (lp));
      }
    }
    gst_message_unref (msg);
  }
  return n;
}

/* vpviterbi ! vpgeodesic with the trained puppet on held-out voice: Err (eq. 7,
 * displacements from the puppet's mean face) against the true points. */
static double
drive_error (const gchar *location, const VpPuppet *pp, const Data *ho)
{
  g_autofree gchar *desc = g_strdup_printf ("vpviterbi puppet=%s ! vpgeodesic puppet=%s",
      location, location);
  GstHarness *h = gst_harness_new_parse (desc);
  GPtrArray *out;
  double num = 0.0, den = 0.0;
  float pts[136];

  gst_harness_set_src_caps_str (h,
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001");
  fail_unless_equals_int (vp_test_push_frames (h, ho->voice, ho->T, 8, FPS_N, FPS_D),
      GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, ho->T);
  for (guint t = 0; t < out->len; t++) {
    GstBuffer *b = g_ptr_array_index (out, t);
    VpFaceHeader hdr;

    fail_unless_equals_int (gst_buffer_get_size (b), sizeof hdr + sizeof pts);
    gst_buffer_extract (b, 0, &hdr, sizeof hdr);
    gst_buffer_extract (b, sizeof hdr, pts, sizeof pts);
    fail_unless (hdr.flags & VP_FACE_FLAG_PREDICTED);
    for (guint i = 0; i < 136; i++) {
      double x = ho->points[t * 136 + i] - pp->mean_face[i], y = pts[i] - pp->mean_face[i];

      num += (x - y) * (x - y);
      den += (x + y) * (x + y);
    }
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  return num / den;
}

GST_START_TEST (test_end_to_end)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) pp = NULL;
  GError *err = NULL;
  guint T = light () ? 360 : 900;
  Data d, ho;
  Rig rig;
  gboolean written, eos;
  guint n_msgs, n_errors, seqs = 0, s0 = 0, s1 = 0;
  guint64 frames = 0;
  double e;
  g_autofree gchar *props = g_strdup_printf ("states=%u max-iterations=%u seed=3",
      light () ? 10 : 16, light () ? 15 : 60);

  data_make (src, 11, T, &d);
  data_make (src, 12, light () ? 200 : 400, &ho);
  rig_setup (&rig, props);
  rig_push (&rig, &d, 0, T, 0, NULL, 0);
  fail_unless (rig_eos (&rig));

  /* progress messages, the final one, and EOS on the bus */
  n_msgs = count_progress (rig.bus, &written, &eos, &n_errors);
  fail_unless (n_msgs >= 4, "only %u progress messages", n_msgs);
  fail_unless (written);
  fail_unless (eos, "no EOS message after training");
  fail_unless_equals_int (n_errors, 0);

  /* the file loads and validates */
  pp = vp_puppet_load (rig.location, &err);
  fail_unless (pp != NULL, "%s", err ? err->message : "");
  fail_unless_equals_int (pp->n_parts, 1);
  fail_unless_equals_int (pp->n_points, 68);
  /* the default context front end: 5 offsets × 8 features reduced to 20 */
  fail_unless_equals_int (pp->voice_dims, 20);
  {
    g_autoptr (GVariant) vo = g_variant_lookup_value (pp->voice_config, "context-offsets",
        G_VARIANT_TYPE ("ai"));
    g_autoptr (GVariant) vm = g_variant_lookup_value (pp->voice_config, "context-mean",
        G_VARIANT_TYPE ("ad"));
    g_autoptr (GVariant) vp = g_variant_lookup_value (pp->voice_config, "context-projection",
        G_VARIANT_TYPE ("ad"));

    fail_unless (vo != NULL && vm != NULL && vp != NULL);
    fail_unless_equals_int (g_variant_n_children (vo), 5);
    fail_unless_equals_int (g_variant_n_children (vm), 8);
    fail_unless_equals_int (g_variant_n_children (vp), 20 * 5 * 8);
  }
  fail_unless_equals_string (pp->voice_kinds, "builtin");
  fail_unless_equals_int (pp->fps_n, FPS_N);
  fail_unless_equals_int (pp->fps_d, FPS_D);
  fail_unless (g_variant_lookup (pp->metadata, "frames", "t", &frames));
  fail_unless (g_variant_lookup (pp->metadata, "sequences", "u", &seqs));
  fail_unless (g_variant_lookup (pp->metadata, "states-initial", "u", &s0));
  fail_unless (g_variant_lookup (pp->metadata, "states-final", "u", &s1));
  fail_unless_equals_uint64 (frames, T - 1);
  fail_unless_equals_int (seqs, 1);
  fail_unless (s1 >= 2 && s1 <= s0);
  /* "builtin" features are no vpfeatures layout: no energy to cut utterances at */
  fail_if (g_variant_lookup (pp->voice_config, "energy-index", "i", NULL));

  /* and drives vpviterbi ! vpgeodesic (fed the 8 raw features) from held-out
   * voice far better than the mean face */
  e = drive_error (rig.location, pp, &ho);
  GST_INFO ("held-out Err through vpviterbi ! vpgeodesic: %.4f", e);
  fail_unless (e < 0.5, "held-out error %.3f (mean face: 1)", e);

  rig_teardown (&rig);
  data_clear (&d);
  data_clear (&ho);
}
GST_END_TEST;

GST_START_TEST (test_gaps_and_segments_split)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) pp = NULL;
  const guint T = 240, lost[2] = { 60, 61 };
  guint seqs = 0;
  guint64 frames = 0;
  Data d;
  Rig rig;
  GstSegment seg;

  data_make (src, 21, T, &d);
  rig_setup (&rig, "states=6 max-iterations=5");
  /* 0..119 with a lost face at 60-61, then a new segment on both pads */
  rig_push (&rig, &d, 0, 120, 0, lost, 2);
  gst_segment_init (&seg, GST_FORMAT_TIME);
  seg.base = vp_frame_to_time (120, FPS_N, FPS_D);
  fail_unless (gst_harness_push_event (rig.face, gst_event_new_segment (&seg)));
  fail_unless (gst_harness_push_event (rig.voice, gst_event_new_segment (&seg)));
  rig_push (&rig, &d, 120, T, 0, NULL, 0);
  fail_unless (rig_eos (&rig));
  fail_unless (vp_test_pop_error (rig.bus) == NULL);
  pp = vp_puppet_load (rig.location, NULL);
  fail_unless (pp != NULL);
  fail_unless (g_variant_lookup (pp->metadata, "sequences", "u", &seqs));
  fail_unless (g_variant_lookup (pp->metadata, "frames", "t", &frames));
  /* [0, 60), [62, 120), [120, 240): three sequences, first frames dropped */
  fail_unless_equals_int (seqs, 3);
  fail_unless_equals_uint64 (frames, (60 - 1) + (58 - 1) + (120 - 1));
  rig_teardown (&rig);
  data_clear (&d);
}
GST_END_TEST;

/* pose=true: the puppet models the head pose and vpgeodesic outputs it */
GST_START_TEST (test_pose_predicted)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) pp = NULL;
  guint T = light () ? 300 : 600;
  Data d, ho;
  Rig rig;
  GstHarness *h;
  GPtrArray *out;
  gchar *desc;
  double txmin = 1e9, txmax = -1e9;

  data_make (src, 41, T, &d);
  data_make (src, 42, 150, &ho);
  rig_setup (&rig, "states=10 max-iterations=20 pose=true split=true");
  rig_push_full (&rig, &d, 0, T, 0, NULL, 0, TRUE);
  fail_unless (rig_eos (&rig));
  fail_unless (vp_test_pop_error (rig.bus) == NULL);
  pp = vp_puppet_load (rig.location, NULL);
  fail_unless (pp != NULL);
  fail_unless_equals_int (pp->n_parts, 2);
  fail_unless_equals_int (pp->parts[0].n_pose, 4);

  desc = g_strdup_printf ("vpviterbi puppet=%s ! vpgeodesic puppet=%s", rig.location,
      rig.location);
  h = gst_harness_new_parse (desc);
  g_free (desc);
  gst_harness_set_src_caps_str (h,
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001");
  fail_unless_equals_int (vp_test_push_frames (h, ho.voice, ho.T, 8, FPS_N, FPS_D), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, ho.T);
  for (guint t = 0; t < out->len; t++) {
    VpFaceHeader hdr;

    gst_buffer_extract (g_ptr_array_index (out, t), 0, &hdr, sizeof hdr);
    fail_unless (hdr.tx > 280.0f && hdr.tx < 360.0f, "tx %f", hdr.tx);
    fail_unless (hdr.ty > 230.0f && hdr.ty < 250.0f, "ty %f", hdr.ty);
    fail_unless (hdr.scale > 0.8f && hdr.scale < 1.25f, "scale %f", hdr.scale);
    txmin = MIN (txmin, hdr.tx);
    txmax = MAX (txmax, hdr.tx);
  }
  /* the head moves with the predicted jaw */
  fail_unless (txmax - txmin > 3.0, "tx range %f..%f", txmin, txmax);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  rig_teardown (&rig);
  data_clear (&d);
  data_clear (&ho);
}
GST_END_TEST;

/* Voice features in vpfeatures' layout for kinds lpc-cepstra,bands at LPC
 * order 12 (docs/features.md: 12 cepstra, then bands.E_low, E_mid, E_tot,
 * voicing; 16 dimensions): the built-in voice in the cepstra, speech at
 * E_tot ≈ −4 (ln power), digital silence at its floor −23.03 in the frames
 * [p0, p0 + plen) of every period (plen = 0: no pause). */
static float *
voice_with_pauses (const Data *d, guint32 seed, guint period, guint p0, guint plen)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (seed);
  float *f = g_new (float, d->T * 16);

  for (guint t = 0; t < d->T; t++) {
    float *v = f + t * 16;
    gboolean pause = plen > 0 && t % period >= p0 && t % period < p0 + plen;

    for (guint i = 0; i < 8; i++)
      v[i] = d->voice[t * 8 + i];
    for (guint i = 8; i < 12; i++)
      v[i] = (float) (0.1 * randn (r));
    v[14] = pause ? (float) (-23.03 + 0.01 * randn (r)) : (float) (-4.0 + randn (r));
    v[12] = v[14] - 0.5f;
    v[13] = v[14] - 1.5f;
    v[15] = pause ? 0.0f : (float) (0.6 + 0.1 * randn (r));
  }
  return f;
}

#define LAYOUT_CAPS "application/x-vp-features,format=F32LE,n-dims=16," \
  "kinds=(string)\"lpc-cepstra,bands\",framerate=30000/1001"

/* A puppet trained on vpfeatures' layout records what the analyzer needs
 * for silence cuts: the LPC order the caps imply, where the energy is, and a
 * silence threshold between the training pauses and speech; vpviterbi
 * with it cuts new speech into utterances at a pause. */
GST_START_TEST (test_voice_config_silence_split)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) pp = NULL;
  const guint T = light () ? 360 : 600, H = 300, cut_start = 100, cut_len = 60;
  g_autofree float *train = NULL, *held = NULL;
  g_autofree gchar *desc = NULL;
  GError *err = NULL;
  Data d, ho;
  Rig rig;
  gboolean written, eos;
  guint n_errors, ends = 0, before_eos;
  guint32 order = 0;
  gint32 idx = -1;
  double thr = NAN, raw;
  GstHarness *h;
  GstEvent *ev;

  data_make (src, 41, T, &d);
  data_make (src, 42, H, &ho);
  train = voice_with_pauses (&d, 43, 150, 120, 25);
  held = voice_with_pauses (&ho, 44, H, cut_start, cut_len);
  rig_setup_caps (&rig, "states=10 max-iterations=20 seed=5", LAYOUT_CAPS);
  for (guint t = 0; t < T; t++) {
    fail_unless_equals_int (gst_harness_push (rig.face, face_buffer (d.points + t * 136, 68,
                TRUE, t)), GST_FLOW_OK);
    fail_unless_equals_int (gst_harness_push (rig.voice, voice_buffer (train + t * 16, 16, t)),
        GST_FLOW_OK);
  }
  fail_unless (rig_eos (&rig));
  count_progress (rig.bus, &written, &eos, &n_errors);
  fail_unless (written && eos);
  fail_unless_equals_int (n_errors, 0);

  pp = vp_puppet_load (rig.location, &err);
  fail_unless (pp != NULL, "%s", err ? err->message : "");
  fail_unless_equals_int (pp->voice_dims, 20);   /* the default context front end */
  fail_unless (g_variant_lookup (pp->voice_config, "lpc-order", "u", &order));
  fail_unless_equals_int (order, 12);
  fail_unless (g_variant_lookup (pp->voice_config, "energy-index", "i", &idx));
  fail_unless_equals_int (idx, 12 + 2);
  fail_unless (g_variant_lookup (pp->voice_config, "silence-threshold", "d", &thr));
  fail_unless (isfinite (thr));
  /* with the context front end the threshold is in z units of the raw features */
  {
    g_autoptr (GVariant) cm = g_variant_lookup_value (pp->voice_config, "context-mean",
        G_VARIANT_TYPE ("ad"));
    g_autoptr (GVariant) cs = g_variant_lookup_value (pp->voice_config, "context-std",
        G_VARIANT_TYPE ("ad"));
    gsize n;
    const double *m, *sd;

    fail_unless (cm != NULL && cs != NULL);
    m = g_variant_get_fixed_array (cm, &n, sizeof (double));
    fail_unless_equals_int (n, 16);
    sd = g_variant_get_fixed_array (cs, &n, sizeof (double));
    raw = m[idx] + thr * sd[idx];
  }
  GST_INFO ("silence threshold %.3f z = %.2f ln power", thr, raw);
  fail_unless (raw > -21.0 && raw < -8.0, "threshold %.2f is not between pause and speech", raw);

  /* new speech with one pause of 60 frames: 1000 ms = 30 frames of it end an utterance */
  desc = g_strdup_printf ("vpviterbi puppet=%s silence=1000", rig.location);
  h = gst_harness_new_parse (desc);
  gst_harness_set_src_caps_str (h, LAYOUT_CAPS);
  fail_unless_equals_int (vp_test_push_frames (h, held, H, 16, FPS_N, FPS_D), GST_FLOW_OK);
  before_eos = gst_harness_buffers_received (h);
  fail_unless_equals_int (before_eos, cut_start + 30);
  while ((ev = gst_harness_try_pull_event (h)) != NULL) {
    ends += vp_event_is_utterance_end (ev);
    gst_event_unref (ev);
  }
  fail_unless_equals_int (ends, 1);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), H);
  gst_harness_teardown (h);

  rig_teardown (&rig);
  data_clear (&d);
  data_clear (&ho);
}
GST_END_TEST;

static void
write_sentinel (const gchar *path)
{
  fail_unless (g_file_set_contents (path, "previous puppet", -1, NULL));
}

static void
check_sentinel (const gchar *path)
{
  g_autofree gchar *contents = NULL;

  fail_unless (g_file_get_contents (path, &contents, NULL, NULL));
  fail_unless_equals_string (contents, "previous puppet");
}

/* After the data pushed into rig: no EOS, an error whose message holds
 * expect, the sentinel puppet untouched; tears the rig down. */
static void
expect_error_keeps_file (Rig *rig, const gchar *expect)
{
  GError *err;

  fail_if (rig_eos (rig));
  err = vp_test_pop_error (rig->bus);
  fail_unless (err != NULL);
  fail_unless (strstr (err->message, expect) != NULL, "%s", err->message);
  g_error_free (err);
  fail_unless (gst_bus_pop_filtered (rig->bus, GST_MESSAGE_EOS) == NULL);
  check_sentinel (rig->location);
  rig_teardown (rig);
}

GST_START_TEST (test_errors_keep_existing_file)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  Data d;

  data_make (src, 31, 40, &d);
  /* too few frames */
  {
    Rig rig;

    rig_setup (&rig, NULL);
    write_sentinel (rig.location);
    rig_push (&rig, &d, 0, 6, 0, NULL, 0);
    expect_error_keeps_file (&rig, "too few frames");
  }
  /* no voice at all */
  {
    Rig rig;

    rig_setup (&rig, NULL);
    write_sentinel (rig.location);
    for (guint t = 0; t < 30; t++)
      gst_harness_push (rig.face, face_buffer (d.points + t * 136, 68, TRUE, t));
    expect_error_keeps_file (&rig, "no voice frames");
  }
  /* face frames but no face found in any (a video without a face): says so,
   * not that the streams do not overlap */
  {
    static const guint all[20] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17,
      18, 19 };
    Rig rig;

    rig_setup (&rig, NULL);
    write_sentinel (rig.location);
    rig_push (&rig, &d, 0, 20, 0, all, 20);
    expect_error_keeps_file (&rig, "no face was found in any of the 20 face frames");
  }
  /* one stream ends while the other pad is not linked: an error at that
   * EOS, not a wait for the other EOS for ever */
  for (guint voice = 0; voice < 2; voice++) {
    GstHarness *h = gst_harness_new_with_padnames ("vptrain", voice ? "voice" : "face", NULL);
    GstBus *bus = vp_test_attach_bus (h->element);
    GError *err;

    gst_harness_set_src_caps_str (h, voice ? VOICE_CAPS : FACE_CAPS);
    for (guint t = 0; t < 30; t++)
      fail_unless_equals_int (gst_harness_push (h, voice ? voice_buffer (d.voice + t * 8, 8, t)
              : face_buffer (d.points + t * 136, 68, TRUE, t)), GST_FLOW_OK);
    fail_if (gst_harness_push_event (h, gst_event_new_eos ()));
    err = vp_test_pop_error (bus);
    fail_unless (err != NULL);
    fail_unless (strstr (err->message, voice ? "the voice stream ended, but the face pad is not"
            : "the face stream ended, but the voice pad is not") != NULL, "%s", err->message);
    g_error_free (err);
    gst_element_set_bus (h->element, NULL);
    gst_object_unref (bus);
    gst_harness_teardown (h);
  }
  /* no location */
  {
    Rig rig;
    GError *err;

    rig_setup (&rig, NULL);
    g_object_set (rig.face->element, "location", NULL, NULL);
    rig_push (&rig, &d, 0, 20, 0, NULL, 0);
    fail_if (rig_eos (&rig));
    err = vp_test_pop_error (rig.bus);
    fail_unless (err != NULL);
    fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND));
    g_error_free (err);
    rig_teardown (&rig);
  }
  data_clear (&d);
}
GST_END_TEST;

/* context="" trains the plain front end (the puppet reads its 8 features
 * as its model features); other offsets and dims are used; a context that is
 * no list of offsets is an error that leaves an existing file alone. */
GST_START_TEST (test_context_property)
{
  g_autoptr (VpPuppet) src = vp_puppet_new_builtin (1);
  const guint T = 200;
  Data d;

  data_make (src, 51, T, &d);
  for (guint c = 0; c < 3; c++) {
    static const char *const ctx[] = { "", "-1,0,1", "-1,oops" };
    g_autoptr (VpPuppet) pp = NULL;
    g_autoptr (GVariant) vo = NULL;
    Rig rig;
    GError *err = NULL;

    rig_setup (&rig, "states=6 max-iterations=5 seed=2");
    g_object_set (rig.face->element, "context", ctx[c], "context-dims", 12, NULL);
    if (c == 2)
      write_sentinel (rig.location);
    rig_push (&rig, &d, 0, T, 0, NULL, 0);
    if (c == 2) {
      fail_if (rig_eos (&rig));
      err = vp_test_pop_error (rig.bus);
      fail_unless (err != NULL);
      fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_SETTINGS));
      fail_unless (strstr (err->message, "context") != NULL, "%s", err->message);
      g_error_free (err);
      check_sentinel (rig.location);
      rig_teardown (&rig);
      continue;
    }
    fail_unless (rig_eos (&rig));
    pp = vp_puppet_load (rig.location, &err);
    fail_unless (pp != NULL, "%s", err ? err->message : "");
    vo = g_variant_lookup_value (pp->voice_config, "context-offsets", G_VARIANT_TYPE ("ai"));
    if (c == 0) {
      fail_unless_equals_int (pp->voice_dims, 8);
      fail_unless (vo == NULL);
    } else {
      fail_unless_equals_int (pp->voice_dims, 12);
      fail_unless (vo != NULL);
      fail_unless_equals_int (g_variant_n_children (vo), 3);
    }
    rig_teardown (&rig);
  }
  data_clear (&d);
}
GST_END_TEST;

GST_START_TEST (test_framerate_mismatch)
{
  GstHarness *hf = gst_harness_new_with_padnames ("vptrain", "face", NULL);
  GstHarness *hv = gst_harness_new_with_element (hf->element, "voice", NULL);
  GstBus *bus = vp_test_attach_bus (hf->element);
  GError *err;

  gst_harness_set_src_caps_str (hf, FACE_CAPS);
  gst_harness_set_src_caps_str (hv,
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=25/1");
  err = vp_test_pop_error (bus);
  fail_unless (err != NULL);
  fail_unless (g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION));
  fail_unless (strstr (err->message, "frames per second") != NULL, "%s", err->message);
  g_error_free (err);
  gst_element_set_bus (hf->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (hv);
  gst_harness_teardown (hf);
}
GST_END_TEST;

GST_START_TEST (test_properties)
{
  GstElement *e = gst_element_factory_make ("vptrain", NULL);
  guint states, seed, it, pcs;
  gdouble var, share;
  gint prior;
  gboolean split, pose;

  fail_unless (e != NULL);
  g_object_get (e, "states", &states, "seed", &seed, "max-iterations", &it,
      "pca-components", &pcs, "pca-variance", &var, "pca-voice-share", &share, "split", &split,
      "pose", &pose, NULL);
  fail_unless_equals_int (states, 60);   /* docs/training.md */
  fail_unless_equals_int (seed, 0);
  fail_unless_equals_int (it, 100);
  fail_unless_equals_int (pcs, 0);
  fail_unless_equals_float (var, 0.97);
  fail_unless_equals_float (share, 0.01);
  fail_if (split);
  fail_if (pose);
  {
    g_autofree gchar *ctx = NULL;
    guint dims;

    g_object_get (e, "context", &ctx, "context-dims", &dims, NULL);
    fail_unless_equals_string (ctx, "-4,-2,0,2,4");
    fail_unless_equals_int (dims, 20);
  }
  gst_util_set_object_arg (G_OBJECT (e), "prior", "ml");
  g_object_get (e, "prior", &prior, NULL);
  fail_unless_equals_int (prior, 1);
  fail_unless (GST_OBJECT_FLAG_IS_SET (e, GST_ELEMENT_FLAG_SINK));
  gst_object_unref (e);
}
GST_END_TEST;

static Suite *
vptrain_suite (void)
{
  Suite *s = suite_create ("vptrain");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 240);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_properties);
  tcase_add_test (tc, test_framerate_mismatch);
  tcase_add_test (tc, test_context_property);
  tcase_add_test (tc, test_errors_keep_existing_file);
  tcase_add_test (tc, test_gaps_and_segments_split);
  tcase_add_test (tc, test_end_to_end);
  tcase_add_test (tc, test_pose_predicted);
  tcase_add_test (tc, test_voice_config_silence_split);
  return s;
}

GST_CHECK_MAIN (vptrain);
