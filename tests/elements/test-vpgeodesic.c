/* voicepuppet — GstHarness tests of vpgeodesic. */
#include "vp-test-util.h"

#include <math.h>
#include <unistd.h>
#include <glib/gstdio.h>

#include "model/vp-geodesic.h"

#define FPS_N 30000
#define FPS_D 1001
#define STATE_CAPS "application/x-vp-states,n-states=8,n-parts=1,posteriors=false,framerate=30000/1001"

static VpPuppet *
builtin (void)
{
  VpPuppet *pp = vp_puppet_new_builtin (1);

  fail_unless (vp_puppet_validate (pp, NULL));
  return pp;
}

/* A sampled state path of the built-in puppet. */
static guint *
sample_path (const VpPuppet *pp, guint T, guint32 seed)
{
  g_autoptr (GRand) rand = g_rand_new_with_seed (seed);
  guint *path = g_new (guint, T);

  vp_hmm_sample_path (pp->parts[0].hmm, rand, T, path);
  return path;
}

/* Reference trajectory straight from the library: points (T × 2P). */
static float *
reference_points (const VpPuppet *pp, const guint *path, guint T, double alpha, double exag)
{
  const VpPuppetPart *part = &pp->parts[0];
  guint d = vp_puppet_part_dim (part), k = part->hmm->n_states, P = pp->n_points;
  g_autofree double *means = g_new (double, k * 2 * d);
  g_autofree double *covs = g_new (double, k * 4 * d * d);
  g_autofree double *y = g_new (double, T * d);
  float *pts = g_new (float, (gsize) T * 2 * P);
  VpSynth *synth;

  for (guint j = 0; j < k; j++) {
    memcpy (means + j * 2 * d, part->face[j].mean, sizeof (double) * 2 * d);
    memcpy (covs + j * 4 * d * d, part->face[j].cov, sizeof (double) * 4 * d * d);
  }
  synth = vp_synth_new (k, d, means, covs, NULL);
  fail_unless (synth != NULL);
  fail_unless (vp_synth_path (synth, path, T, alpha, NULL, y, NULL));
  for (guint t = 0; t < T; t++) {
    const double *c = y + t * d;

    vp_puppet_points (pp, &c, exag, pts + (gsize) t * 2 * P);
  }
  vp_synth_free (synth);
  return pts;
}

static GPtrArray *
run_geodesic (const gchar *props, const gchar *sink_caps, const guint *path, guint T)
{
  g_autofree gchar *desc = g_strdup_printf ("vpgeodesic puppet=builtin %s", props);
  GstHarness *h = gst_harness_new_parse (desc);
  GPtrArray *out;

  if (sink_caps)
    gst_harness_set_sink_caps_str (h, sink_caps);
  gst_harness_set_src_caps_str (h, STATE_CAPS);
  for (guint t = 0; t < T; t++) {
    guint32 s = path[t];
    GstBuffer *buf = gst_buffer_new_memdup (&s, sizeof s);

    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, FPS_N, FPS_D);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (t, FPS_N, FPS_D);
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = vp_test_pull_all (h);
  gst_harness_teardown (h);
  return out;
}

static void
buffer_points (GstBuffer *b, guint P, float *pts, VpFaceHeader *hdr)
{
  fail_unless_equals_int (gst_buffer_get_size (b), sizeof (VpFaceHeader) + 8 * P);
  gst_buffer_extract (b, 0, hdr, sizeof (*hdr));
  gst_buffer_extract (b, sizeof (*hdr), pts, 8 * P);
}

static double
max_abs_diff (const float *a, const float *b, gsize n)
{
  double m = 0;

  for (gsize i = 0; i < n; i++)
    m = MAX (m, fabs ((double) a[i] - b[i]));
  return m;
}

GST_START_TEST (test_trajectory_matches_library)
{
  g_autoptr (VpPuppet) pp = builtin ();
  const guint T = 300, P = pp->n_points;
  g_autofree guint *path = sample_path (pp, T, 3);
  g_autofree float *ref = reference_points (pp, path, T, 1.0, 1.0);
  g_autofree float *pts = g_new (float, 2 * P);
  GPtrArray *out = run_geodesic ("", NULL, path, T);
  double moved = 0;

  fail_unless_equals_int (out->len, T);
  for (guint t = 0; t < T; t++) {
    GstBuffer *b = g_ptr_array_index (out, t);
    VpFaceHeader hdr;

    buffer_points (b, P, pts, &hdr);
    fail_unless (hdr.flags & VP_FACE_FLAG_FOUND);
    fail_unless (hdr.flags & VP_FACE_FLAG_PREDICTED);
    fail_unless_equals_float (hdr.scale, 1.0f);
    fail_unless (max_abs_diff (pts, ref + t * 2 * P, 2 * P) < 1e-5);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), vp_frame_to_time (t, FPS_N, FPS_D));
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (b), t);
    moved = MAX (moved, max_abs_diff (pts, (const float *) ref, 2 * P));
  }
  /* the face really moves (the test would pass for a frozen face otherwise) */
  fail_unless (moved > 0.01, "face moved only %g", moved);
  g_ptr_array_unref (out);
}
GST_END_TEST;

GST_START_TEST (test_output_caps_and_rate_change)
{
  g_autoptr (VpPuppet) pp = builtin ();
  const guint T = 200, P = pp->n_points;
  g_autofree guint *path = sample_path (pp, T, 4);
  GPtrArray *out = run_geodesic ("", "application/x-vp-face,framerate=60/1", path, T);
  guint expect = (guint) ceil (T * 60.0 * FPS_D / FPS_N);
  g_autofree guint *path60 = g_new (guint, expect);
  g_autofree float *ref = NULL;
  g_autofree float *pts = g_new (float, 2 * P);

  /* nearest state frame in time for each 60 fps frame */
  for (guint k = 0; k < expect; k++)
    path60[k] = path[MIN ((guint) floor (k * (30000.0 / 1001.0) / 60.0 + 0.5), T - 1)];
  ref = reference_points (pp, path60, expect, 60.0 / (30000.0 / 1001.0), 1.0);
  fail_unless_equals_int (out->len, expect);
  for (guint k = 0; k < out->len; k++) {
    GstBuffer *b = g_ptr_array_index (out, k);
    VpFaceHeader hdr;

    buffer_points (b, P, pts, &hdr);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), vp_frame_to_time (k, 60, 1));
    fail_unless (max_abs_diff (pts, ref + k * 2 * P, 2 * P) < 1e-5, "frame %u", k);
  }
  g_ptr_array_unref (out);
}
GST_END_TEST;

GST_START_TEST (test_negotiated_caps)
{
  GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin");
  GstCaps *caps;
  VpFaceInfo info;

  gst_harness_set_src_caps_str (h, STATE_CAPS);
  caps = gst_pad_get_current_caps (h->sinkpad);
  vp_face_info_init (&info);
  fail_unless (vp_face_info_from_caps (&info, caps));
  fail_unless_equals_int (info.n_points, 68);
  fail_unless_equals_string (info.layout, "ibug68");
  fail_unless_equals_int (info.fps_n, FPS_N);
  fail_unless_equals_int (info.fps_d, FPS_D);
  vp_face_info_clear (&info);
  gst_caps_unref (caps);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_exaggeration_scales_motion)
{
  g_autoptr (VpPuppet) pp = builtin ();
  const guint T = 120, P = pp->n_points;
  g_autofree guint *path = sample_path (pp, T, 6);
  GPtrArray *one = run_geodesic ("exaggeration=1", NULL, path, T);
  GPtrArray *two = run_geodesic ("exaggeration=2", NULL, path, T);
  GPtrArray *zero = run_geodesic ("exaggeration=0", NULL, path, T);
  g_autofree float *a = g_new (float, 2 * P);
  g_autofree float *b = g_new (float, 2 * P);
  g_autofree float *c = g_new (float, 2 * P);

  for (guint t = 0; t < T; t++) {
    VpFaceHeader hdr;

    buffer_points (g_ptr_array_index (one, t), P, a, &hdr);
    buffer_points (g_ptr_array_index (two, t), P, b, &hdr);
    buffer_points (g_ptr_array_index (zero, t), P, c, &hdr);
    for (guint i = 0; i < 2 * P; i++) {
      fail_unless (fabs (c[i] - pp->mean_face[i]) < 1e-6);
      /* displacement from the mean doubles */
      fail_unless (fabs ((b[i] - pp->mean_face[i]) - 2 * (a[i] - pp->mean_face[i])) < 1e-5);
    }
  }
  g_ptr_array_unref (one);
  g_ptr_array_unref (two);
  g_ptr_array_unref (zero);
}
GST_END_TEST;

GST_START_TEST (test_window_mode_matches_whole)
{
  g_autoptr (VpPuppet) pp = builtin ();
  const guint T = 400, P = pp->n_points;
  g_autofree guint *path = sample_path (pp, T, 8);
  GPtrArray *whole = run_geodesic ("", NULL, path, T);
  GPtrArray *win = run_geodesic ("latency=1000", NULL, path, T);
  g_autofree float *a = g_new (float, 2 * P);
  g_autofree float *b = g_new (float, 2 * P);
  double worst = 0;

  fail_unless_equals_int (win->len, T);
  for (guint t = 0; t < T; t++) {
    VpFaceHeader hdr;

    buffer_points (g_ptr_array_index (whole, t), P, a, &hdr);
    buffer_points (g_ptr_array_index (win, t), P, b, &hdr);
    fail_unless_equals_uint64 (GST_BUFFER_PTS ((GstBuffer *) g_ptr_array_index (whole, t)),
        GST_BUFFER_PTS ((GstBuffer *) g_ptr_array_index (win, t)));
    worst = MAX (worst, max_abs_diff (a, b, 2 * P));
  }
  /* one second of look-ahead: the geodesic's influence has decayed */
  fail_unless (worst < 1e-4, "window mode differs by %g", worst);
  g_ptr_array_unref (whole);
  g_ptr_array_unref (win);
}
GST_END_TEST;

GST_START_TEST (test_weighted_needs_posteriors)
{
  GstElement *e = gst_element_factory_make ("vpgeodesic", NULL);
  GstHarness *h;
  GstBus *bus;
  GError *err;
  GstCaps *caps;

  g_object_set (e, "puppet", "builtin", "weighted", TRUE, NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_play (h);
  gst_harness_push_event (h, gst_event_new_stream_start ("test"));
  caps = gst_caps_from_string (STATE_CAPS);
  /* a sticky event is stored even when refused, so check the error instead */
  gst_harness_push_event (h, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  err = vp_test_pop_error (bus);
  fail_unless (err != NULL && strstr (err->message, "posteriors=true") != NULL);
  g_error_free (err);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A copy of the built-in puppet with a (constant) voice network, saved to a
 * temporary file: vpgeodesic only reads its residual and weight, the
 * targets come with the states. *G: the guide dims. */
static gchar *
guided_puppet_file (guint *G)
{
  g_autoptr (VpPuppet) pp = builtin ();
  g_autoptr (GError) error = NULL;
  guint V = pp->voice_dims, g = vp_puppet_part_dim (&pp->parts[0]);
  gint32 off = 0;
  double one = 1.0;
  g_autofree double *w1 = g_new0 (double, V), *w2 = g_new0 (double, g);
  g_autofree double *zero = g_new0 (double, g), *ones = g_new (double, g);
  gchar *path = NULL;
  gint fd = g_file_open_tmp ("vp-guided-XXXXXX.puppet", &path, &error);

  fail_unless (fd >= 0);
  close (fd);
  for (guint a = 0; a < g; a++)
    ones[a] = 1e-4;   /* residual variance */
  vp_puppet_set_network (pp, &(VpPuppetNetwork) {
      .n_offsets = 1, .offsets = &off, .in_dims = V, .in_mean = pp->voice_mean,
      .in_std = pp->voice_std, .hidden = 1, .outputs = g, .w1 = w1, .b1 = &one, .w2 = w2,
      .b2 = zero, .out_mean = zero, .out_scale = ones, .residual = ones, .weight = 8.0 });
  fail_unless (vp_puppet_save (pp, path, &error), "%s", error ? error->message : "");
  *G = g;
  return path;
}

/* Runs vpgeodesic on a state path with a guide target per frame. */
static GPtrArray *
run_guided (const gchar *puppet, const gchar *props, const guint *path, const float *guide,
            guint G, guint T)
{
  g_autofree gchar *desc = g_strdup_printf ("vpgeodesic puppet=%s %s", puppet, props);
  g_autofree gchar *caps = g_strdup_printf ("%s,guide=%u", STATE_CAPS, G);
  GstHarness *h = gst_harness_new_parse (desc);
  GPtrArray *out;

  gst_harness_set_src_caps_str (h, caps);
  for (guint t = 0; t < T; t++) {
    guint32 s = path[t];
    GstBuffer *buf = gst_buffer_new_allocate (NULL, 4 + 4 * (gsize) G, NULL);

    gst_buffer_fill (buf, 0, &s, 4);
    gst_buffer_fill (buf, 4, guide + (gsize) t * G, 4 * (gsize) G);
    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, FPS_N, FPS_D);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (t, FPS_N, FPS_D);
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = vp_test_pull_all (h);
  gst_harness_teardown (h);
  return out;
}

GST_START_TEST (test_guide_follows_the_stream)
{
  g_autoptr (VpPuppet) pp = builtin ();
  const guint T = 120, P = pp->n_points;
  guint G = 0;
  g_autofree gchar *file = guided_puppet_file (&G);
  g_autofree guint *path = sample_path (pp, T, 5);
  g_autofree float *ref = reference_points (pp, path, T, 1.0, 1.0);
  g_autofree float *guide = g_new (float, (gsize) T * G), *target = g_new (float, (gsize) T * 2 * P);
  g_autofree float *pts = g_new (float, 2 * P);
  g_autofree double *c = g_new (double, G);
  GPtrArray *off, *strong, *dflt, *plain;
  double d_off = 0, d_strong = 0, d_dflt_ref = 0, d_dflt_tg = 0, d_plain = 0;

  for (guint t = 0; t < T; t++) {
    const double *cc[1] = { c };

    for (guint a = 0; a < G; a++)
      c[a] = guide[t * G + a] = (float) (pp->parts[0].basis_sd[MIN (a, pp->parts[0].n_pc - 1)]
          * sin (0.1 * t + a));
    vp_puppet_points (pp, cc, 1.0, target + (gsize) t * 2 * P);
  }
  off = run_guided (file, "guide-weight=0", path, guide, G, T);
  strong = run_guided (file, "guide-weight=1000000", path, guide, G, T);
  dflt = run_guided (file, "", path, guide, G, T);
  plain = run_guided ("builtin", "", path, guide, G, T);   /* no network: the guide is ignored */
  fail_unless_equals_int (off->len, T);
  fail_unless_equals_int (strong->len, T);
  fail_unless_equals_int (dflt->len, T);
  fail_unless_equals_int (plain->len, T);
  for (guint t = 0; t < T; t++) {
    VpFaceHeader hdr;

    buffer_points (g_ptr_array_index (off, t), P, pts, &hdr);
    d_off = MAX (d_off, max_abs_diff (pts, ref + (gsize) t * 2 * P, 2 * P));
    buffer_points (g_ptr_array_index (plain, t), P, pts, &hdr);
    d_plain = MAX (d_plain, max_abs_diff (pts, ref + (gsize) t * 2 * P, 2 * P));
    buffer_points (g_ptr_array_index (strong, t), P, pts, &hdr);
    d_strong = MAX (d_strong, max_abs_diff (pts, target + (gsize) t * 2 * P, 2 * P));
    buffer_points (g_ptr_array_index (dflt, t), P, pts, &hdr);
    d_dflt_ref = MAX (d_dflt_ref, max_abs_diff (pts, ref + (gsize) t * 2 * P, 2 * P));
    d_dflt_tg = MAX (d_dflt_tg, max_abs_diff (pts, target + (gsize) t * 2 * P, 2 * P));
  }
  /* weight 0 and a puppet without a network: the states' own trajectory */
  fail_unless (d_off < 1e-5, "guide-weight=0 differs from the states by %g", d_off);
  fail_unless (d_plain < 1e-5, "a puppet without a network followed the guide (%g)", d_plain);
  /* a huge weight pins the face to the targets; the default lies between */
  fail_unless (d_strong < 1e-4, "guide-weight=1e6 is %g from the targets", d_strong);
  fail_unless (d_dflt_ref > 10 * d_strong && d_dflt_tg > 10 * d_strong,
      "the default guide (%g from the states, %g from the targets)", d_dflt_ref, d_dflt_tg);
  g_ptr_array_unref (off);
  g_ptr_array_unref (strong);
  g_ptr_array_unref (dflt);
  g_ptr_array_unref (plain);
  g_unlink (file);
}
GST_END_TEST;

GST_START_TEST (test_guide_of_another_puppet_fails)
{
  GError *err = vp_test_caps_error ("vpgeodesic", "builtin", STATE_CAPS ",guide=97");

  fail_unless (err != NULL && g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION));
  fail_unless (strstr (err->message, "guide values") != NULL, "%s", err->message);
  g_error_free (err);
}
GST_END_TEST;

GST_START_TEST (test_wrong_state_count_fails)
{
  GError *err = vp_test_caps_error ("vpgeodesic", "builtin",
      "application/x-vp-states,n-states=5,framerate=30000/1001");

  fail_unless (err != NULL && g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION));
  fail_unless (strstr (err->message, "same puppet") != NULL, "%s", err->message);
  g_error_free (err);
}
GST_END_TEST;

GST_START_TEST (test_bad_state_index_is_an_error)
{
  GstElement *e = gst_element_factory_make ("vpgeodesic", NULL);
  GstHarness *h;
  GstBus *bus;
  GError *err;
  guint32 s = 99;

  g_object_set (e, "puppet", "builtin", NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_set_src_caps_str (h, STATE_CAPS);
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (&s, sizeof s)),
      GST_FLOW_ERROR);
  err = vp_test_pop_error (bus);
  fail_unless (err != NULL && g_error_matches (err, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT));
  g_error_free (err);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_eos_without_data)
{
  GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin");

  gst_harness_set_src_caps_str (h, STATE_CAPS);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), 0);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_utterance_end_keeps_face_continuous)
{
  g_autoptr (VpPuppet) pp = builtin ();
  const guint T = 120, P = pp->n_points;
  g_autofree guint *path = sample_path (pp, T, 12);
  GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin");
  GPtrArray *out;
  g_autofree float *a = g_new (float, 2 * P);
  g_autofree float *b = g_new (float, 2 * P);
  VpFaceHeader hdr;

  gst_harness_set_src_caps_str (h, STATE_CAPS);
  for (guint t = 0; t < T; t++) {
    guint32 s = path[t];
    GstBuffer *buf = gst_buffer_new_memdup (&s, sizeof s);

    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, FPS_N, FPS_D);
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
    if (t == T / 2 - 1) {
      /* vpviterbi's silence split */
      gst_harness_push_event (h, gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM,
              gst_structure_new_empty ("vp-utterance-end")));
      fail_unless_equals_int (gst_harness_buffers_received (h), T / 2);
    }
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, T);
  for (guint t = 1; t < T; t++) {
    fail_unless_equals_uint64 (GST_BUFFER_PTS ((GstBuffer *) g_ptr_array_index (out, t)),
        vp_frame_to_time (t, FPS_N, FPS_D));
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET ((GstBuffer *) g_ptr_array_index (out, t)), t);
  }
  /* no jump at the cut larger than the largest step elsewhere */
  {
    double cut = 0, biggest = 0;

    for (guint t = 1; t < T; t++) {
      double step;

      buffer_points (g_ptr_array_index (out, t - 1), P, a, &hdr);
      buffer_points (g_ptr_array_index (out, t), P, b, &hdr);
      step = max_abs_diff (a, b, 2 * P);
      if (t == T / 2)
        cut = step;
      else
        biggest = MAX (biggest, step);
    }
    fail_unless (cut <= biggest, "jump %g at the cut, largest step elsewhere %g", cut, biggest);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Downstream asks for another frame rate while the stream runs (a
 * reconfigure, as a capsfilter whose caps change): vpgeodesic keeps its
 * format, and says so once, instead of streaming under caps downstream no
 * longer accepts without a word. */
GST_START_TEST (test_reconfigure_mid_stream_warns)
{
  GstElement *e = gst_element_factory_make ("vpgeodesic", NULL);
  g_autoptr (VpPuppet) pp = builtin ();
  g_autofree guint *path = sample_path (pp, 40, 4);
  GstHarness *h;
  GstBus *bus;
  GstMessage *msg;
  guint warnings = 0;

  g_object_set (e, "puppet", "builtin", "latency", 100, NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_set_sink_caps_str (h, "application/x-vp-face,framerate=30000/1001");
  gst_harness_set_src_caps_str (h, STATE_CAPS);
  for (guint t = 0; t < 40; t++) {
    guint32 st = path[t];
    GstBuffer *buf = gst_buffer_new_memdup (&st, sizeof st);

    if (t == 20)   /* downstream now wants 60/1 */
      gst_harness_set_sink_caps_str (h, "application/x-vp-face,framerate=60/1");
    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, FPS_N, FPS_D);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (t, FPS_N, FPS_D);
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
    if (t == 19)
      fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING) == NULL);
  }
  while ((msg = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING)) != NULL) {
    GError *err = NULL;

    gst_message_parse_warning (msg, &err, NULL);
    fail_unless (strstr (err->message, "keeps its output format") != NULL, "%s", err->message);
    g_error_free (err);
    gst_message_unref (msg);
    warnings++;
  }
  fail_unless_equals_int (warnings, 1);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
}
GST_END_TEST;

static Suite *
vpgeodesic_suite (void)
{
  Suite *s = suite_create ("vpgeodesic");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_trajectory_matches_library);
  tcase_add_test (tc, test_output_caps_and_rate_change);
  tcase_add_test (tc, test_negotiated_caps);
  tcase_add_test (tc, test_exaggeration_scales_motion);
  tcase_add_test (tc, test_window_mode_matches_whole);
  tcase_add_test (tc, test_weighted_needs_posteriors);
  tcase_add_test (tc, test_wrong_state_count_fails);
  tcase_add_test (tc, test_guide_follows_the_stream);
  tcase_add_test (tc, test_guide_of_another_puppet_fails);
  tcase_add_test (tc, test_bad_state_index_is_an_error);
  tcase_add_test (tc, test_eos_without_data);
  tcase_add_test (tc, test_reconfigure_mid_stream_warns);
  tcase_add_test (tc, test_utterance_end_keeps_face_continuous);
  return s;
}

GST_CHECK_MAIN (vpgeodesic);
