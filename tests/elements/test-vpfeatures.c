/* voicepuppet — GstHarness tests of vpfeatures. */
#include "vp-test-util.h"

#include <math.h>
#include <string.h>
#include <glib/gstdio.h>

#include "audio/vp-features.h"

#define NTSC_N 30000
#define NTSC_D 1001

static gchar *
audio_caps (guint rate)
{
  return g_strdup_printf ("audio/x-raw,format=F32LE,layout=interleaved,channels=1,rate=%u", rate);
}

/* Deterministic voiced/unvoiced test audio, defined in continuous time
 * (the same signal at every rate): harmonics of a gliding f0 under a moving
 * formant envelope, alternating with a band of random-phase sines, 6.5 kHz
 * band limit. */
static float *
make_audio (guint rate, double seconds, gsize *n)
{
  gsize len = (gsize) (seconds * rate);
  float *x = g_new (float, len);
  double fr[40], ph[40];
  guint32 s = 77;

  for (guint i = 0; i < 40; i++) {
    s = s * 1664525u + 1013904223u;
    fr[i] = 2500.0 + 4000.0 * (s >> 8) / 16777216.0;
    s = s * 1664525u + 1013904223u;
    ph[i] = 2 * G_PI * (s >> 8) / 16777216.0;
  }
  for (gsize i = 0; i < len; i++) {
    double t = (double) i / rate, seg = fmod (t, 0.5), v = 0.0;
    double ramp = sin (G_PI * seg / 0.5);

    if (fmod (t, 1.0) < 0.5) {
      double f1 = 500 + 300 * sin (2 * G_PI * 0.7 * t), f2 = 1500 + 600 * sin (2 * G_PI * 0.4 * t);
      double f0 = 110 + 20 * sin (2 * G_PI * 0.9 * t);
      double phase = 2 * G_PI * (110 * t - 20 / (2 * G_PI * 0.9) * cos (2 * G_PI * 0.9 * t));

      for (guint h = 1; h * f0 < 6500; h++) {
        double f = h * f0;
        double g = 1.0 / (1.0 + pow ((f - f1) / 100.0, 2)) + 0.5 / (1.0 + pow ((f - f2) / 120.0, 2));
        v += g * cos (h * phase) / sqrt (h);
      }
      v *= 0.1;
    } else {
      for (guint k = 0; k < 40; k++)
        v += sin (2 * G_PI * fr[k] * t + ph[k]);
      v *= 0.01;
    }
    x[i] = (float) (ramp * ramp * v);
  }
  *n = len;
  return x;
}

static GstBuffer *
audio_buffer (const float *x, gsize n, GstClockTime pts, guint rate)
{
  GstBuffer *b = gst_buffer_new_memdup (x, n * sizeof (float));

  GST_BUFFER_PTS (b) = pts;
  GST_BUFFER_DURATION (b) = gst_util_uint64_scale (n, GST_SECOND, rate);
  return b;
}

/* Pushes x in chunks (sizes from `seed`, or `chunk` fixed), timestamped from `start`. */
static void
push_audio (GstHarness *h, const float *x, gsize n, guint rate, GstClockTime start,
    guint32 seed, gsize chunk)
{
  gsize pos = 0;
  guint32 s = seed;

  while (pos < n) {
    gsize m;

    if (chunk) {
      m = chunk;
    } else {
      s = s * 1664525u + 1013904223u;
      m = 1 + (s >> 8) % 4000;
    }
    m = MIN (m, n - pos);
    fail_unless_equals_int (gst_harness_push (h, audio_buffer (x + pos, m,
                start + gst_util_uint64_scale (pos, GST_SECOND, rate), rate)), GST_FLOW_OK);
    pos += m;
  }
}

static GstHarness *
new_harness (const gchar *launch, guint rate)
{
  GstHarness *h = gst_harness_new_parse (launch);
  gchar *caps = audio_caps (rate);

  gst_harness_set_src_caps_str (h, caps);
  g_free (caps);
  return h;
}

/* Every output buffer: one frame on the grid of fps, consecutive from first. */
static void
check_frames (GPtrArray *out, guint64 first_k, gint fps_n, gint fps_d, gsize frame_bytes)
{
  for (guint i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    guint64 k = first_k + i;

    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (b), k);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET_END (b), k + 1);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), vp_frame_to_time (k, fps_n, fps_d));
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (b), vp_frame_duration (k, fps_n, fps_d));
    fail_unless_equals_int (gst_buffer_get_size (b), frame_bytes);
  }
}

static gboolean
same_data (GPtrArray *a, GPtrArray *b)
{
  if (a->len != b->len)
    return FALSE;
  for (guint i = 0; i < a->len; i++) {
    GstBuffer *x = g_ptr_array_index (a, i), *y = g_ptr_array_index (b, i);
    GstMapInfo mx, my;
    gboolean same;

    if (GST_BUFFER_PTS (x) != GST_BUFFER_PTS (y) || GST_BUFFER_OFFSET (x) != GST_BUFFER_OFFSET (y))
      return FALSE;
    gst_buffer_map (x, &mx, GST_MAP_READ);
    gst_buffer_map (y, &my, GST_MAP_READ);
    same = mx.size == my.size && memcmp (mx.data, my.data, mx.size) == 0;
    gst_buffer_unmap (x, &mx);
    gst_buffer_unmap (y, &my);
    if (!same)
      return FALSE;
  }
  return TRUE;
}

static GPtrArray *
run (const gchar *launch, guint rate, const float *x, gsize n, guint32 seed, gsize chunk)
{
  GstHarness *h = new_harness (launch, rate);
  GPtrArray *out;

  push_audio (h, x, n, rate, 0, seed, chunk);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = vp_test_pull_all (h);
  gst_harness_teardown (h);
  return out;
}

/* ---- tests ------------------------------------------------------------------- */

GST_START_TEST (test_output_caps)
{
  GstHarness *h = new_harness ("vpfeatures", 44100);
  gsize n;
  g_autofree float *x = make_audio (44100, 0.5, &n);
  GstCaps *caps;
  VpFeaturesInfo info;
  GPtrArray *out;

  push_audio (h, x, n, 44100, 0, 0, 4410);
  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (caps != NULL);
  vp_features_info_init (&info);
  fail_unless (vp_features_info_from_caps (&info, caps));
  fail_unless_equals_int (info.n_dims, 18 + 13 + 7 + 4);
  fail_unless_equals_int (info.fps_n, NTSC_N);
  fail_unless_equals_int (info.fps_d, NTSC_D);
  fail_unless_equals_string (info.kinds, "lpc-cepstra,rasta-plp,formants,bands");
  vp_features_info_clear (&info);
  gst_caps_unref (caps);
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, 15);                 /* ⌈0.5 s · 29.97⌉ */
  check_frames (out, 0, NTSC_N, NTSC_D, 42 * sizeof (float));
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_properties_set_layout)
{
  GstHarness *h = new_harness ("vpfeatures kinds=lpc+bands lpc-order=12", 16000);
  gsize n;
  g_autofree float *x = make_audio (16000, 0.2, &n);
  GstCaps *caps;
  VpFeaturesInfo info;
  guint kinds;
  guint order;
  gint64 off;

  GstElement *e = gst_harness_find_element (h, "vpfeatures");

  g_object_get (e, "kinds", &kinds, "lpc-order", &order, "av-offset", &off, NULL);
  gst_object_unref (e);
  fail_unless_equals_int (kinds, VP_FEATURE_LPC | VP_FEATURE_BANDS);
  fail_unless_equals_int (order, 12);
  fail_unless_equals_int64 (off, 0);
  push_audio (h, x, n, 16000, 0, 0, 1600);
  caps = gst_pad_get_current_caps (h->sinkpad);
  vp_features_info_init (&info);
  fail_unless (vp_features_info_from_caps (&info, caps));
  fail_unless_equals_int (info.n_dims, 13 + 4);
  fail_unless_equals_string (info.kinds, "lpc,bands");
  vp_features_info_clear (&info);
  gst_caps_unref (caps);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Downstream picks the frame rate; timestamps are exact on its grid. */
GST_START_TEST (test_framerates)
{
  const gint rates[][2] = { { 25, 1 }, { 30, 1 }, { 50, 1 }, { 60, 1 }, { 100, 1 }, { 30000, 1001 } };
  gsize n;
  g_autofree float *x = make_audio (16000, 1.3, &n);

  for (guint r = 0; r < G_N_ELEMENTS (rates); r++) {
    g_autofree gchar *launch = g_strdup_printf ("vpfeatures kinds=bands ! "
        "capsfilter caps=application/x-vp-features,framerate=%d/%d", rates[r][0], rates[r][1]);
    GPtrArray *out = run (launch, 16000, x, n, 3, 0);
    guint expect = (guint) gst_util_uint64_scale_ceil (n, rates[r][0], 16000ull * rates[r][1]);

    fail_unless_equals_int (out->len, expect);
    check_frames (out, 0, rates[r][0], rates[r][1], 4 * sizeof (float));
    g_ptr_array_unref (out);
  }
}
GST_END_TEST;

/* Any buffer split gives byte-identical frames, at 16 and 44.1 kHz. */
GST_START_TEST (test_buffer_splits_identical)
{
  const guint rates[] = { 16000, 44100 };

  for (guint r = 0; r < G_N_ELEMENTS (rates); r++) {
    gsize n;
    g_autofree float *x = make_audio (rates[r], 2.0, &n);
    GPtrArray *ref = run ("vpfeatures kinds=lpc+lpc-cepstra+rasta-plp+plp+formants+bands",
        rates[r], x, n, 0, n);
    const gsize chunks[] = { 1, 441, 1024, 0 };

    fail_unless_equals_int (ref->len, 60);
    for (guint c = 0; c < G_N_ELEMENTS (chunks); c++) {
      GPtrArray *out = run ("vpfeatures kinds=lpc+lpc-cepstra+rasta-plp+plp+formants+bands",
          rates[r], x, n, 11 + c, chunks[c]);

      fail_unless (same_data (ref, out), "split %" G_GSIZE_FORMAT " at %u Hz differs",
          chunks[c], rates[r]);
      g_ptr_array_unref (out);
    }
    g_ptr_array_unref (ref);
  }
}
GST_END_TEST;

/* The element gives exactly what the library analyser gives. */
GST_START_TEST (test_matches_library)
{
  gsize n;
  g_autofree float *x = make_audio (48000, 1.0, &n);
  GPtrArray *out = run ("vpfeatures", 48000, x, n, 5, 0);
  VpFeaturesConfig cfg;
  VpFeatures *f;
  float v[64];
  guint64 k;
  guint i = 0;

  vp_features_config_init (&cfg);
  cfg.sample_rate = 48000;
  f = vp_features_new (&cfg, NULL);
  vp_features_push (f, x, n);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    GstBuffer *b;

    fail_unless (i < out->len);
    b = g_ptr_array_index (out, i++);
    fail_unless (gst_buffer_memcmp (b, 0, v, 42 * sizeof (float)) == 0, "frame %u", i - 1);
  }
  fail_unless_equals_int (i, out->len);
  vp_features_free (f);
  g_ptr_array_unref (out);
}
GST_END_TEST;

/* A stream starting at 10 s (between frames 299 and 300) stays on the grid. */
GST_START_TEST (test_start_offset_on_grid)
{
  GstHarness *h = new_harness ("vpfeatures kinds=bands", 16000);
  gsize n;
  g_autofree float *x = make_audio (16000, 1.0, &n);
  GstSegment seg;
  GPtrArray *out;
  guint64 first_k = 300;   /* ⌈10 s · 30000/1001⌉ */

  gst_segment_init (&seg, GST_FORMAT_TIME);
  seg.start = seg.time = seg.position = 10 * GST_SECOND;
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
  push_audio (h, x, n, 16000, 10 * GST_SECOND, 9, 0);
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  /* frames 300 .. 329 have their time inside [10 s, 11 s) */
  fail_unless_equals_int (out->len, 30);
  check_frames (out, first_k, NTSC_N, NTSC_D, 4 * sizeof (float));
  fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 0), GST_BUFFER_FLAG_DISCONT));
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A timestamp jump: the frames before it, then the frames of the new
 * stretch, on the grid, the first marked DISCONT. */
GST_START_TEST (test_discont)
{
  GstHarness *h = new_harness ("vpfeatures kinds=bands", 16000);
  gsize n;
  g_autofree float *x = make_audio (16000, 1.0, &n);
  GPtrArray *out;
  GstClockTime jump = 5 * GST_SECOND + 123 * GST_MSECOND;
  guint64 k_after = gst_util_uint64_scale_ceil (jump, NTSC_N, NTSC_D * GST_SECOND);

  push_audio (h, x, n / 2, 16000, 0, 0, 800);               /* 0 .. 0.5 s */
  push_audio (h, x + n / 2, n / 2, 16000, jump, 0, 800);    /* 5.123 .. 5.623 s */
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, 15 + 15);
  {
    GPtrArray *a = g_ptr_array_new (), *b = g_ptr_array_new ();

    for (guint i = 0; i < out->len; i++)
      g_ptr_array_add (i < 15 ? a : b, g_ptr_array_index (out, i));
    check_frames (a, 0, NTSC_N, NTSC_D, 16);
    check_frames (b, k_after, NTSC_N, NTSC_D, 16);
    fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (b, 0), GST_BUFFER_FLAG_DISCONT));
    fail_if (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (a, 1), GST_BUFFER_FLAG_DISCONT));
    g_ptr_array_unref (a);
    g_ptr_array_unref (b);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Input rate changes mid-stream: the element re-configures, frames go on
 * without a gap or a repeat, the output format stays. */
GST_START_TEST (test_rate_change_renegotiates)
{
  GstHarness *h = new_harness ("vpfeatures", 16000);
  gsize n16, n48;
  g_autofree float *x16 = make_audio (16000, 1.0, &n16);
  g_autofree float *x48 = make_audio (48000, 1.0, &n48);
  GstCaps *before, *after;
  GPtrArray *out;
  GstBus *bus = vp_test_attach_bus (h->element);

  push_audio (h, x16, n16 / 2, 16000, 0, 0, 1600);
  before = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_set_src_caps_str (h, "audio/x-raw,format=F32LE,layout=interleaved,channels=1,rate=48000");
  push_audio (h, x48 + n48 / 2, n48 / 2, 48000, GST_SECOND / 2, 0, 4800);
  gst_harness_push_event (h, gst_event_new_eos ());
  after = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (gst_caps_is_equal (before, after));
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, 30);
  check_frames (out, 0, NTSC_N, NTSC_D, 42 * sizeof (float));
  fail_unless (vp_test_pop_error (bus) == NULL);
  gst_caps_unref (before);
  gst_caps_unref (after);
  g_ptr_array_unref (out);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* The same sound at 16 and 48 kHz gives nearly the same features. */
GST_START_TEST (test_16k_48k_agree)
{
  gsize n16, n48;
  g_autofree float *x16 = make_audio (16000, 2.0, &n16);
  g_autofree float *x48 = make_audio (48000, 2.0, &n48);
  const gchar *launch = "vpfeatures kinds=lpc-cepstra+rasta-plp+plp+formants+bands";
  GPtrArray *a = run (launch, 16000, x16, n16, 1, 0), *b = run (launch, 48000, x48, n48, 2, 0);
  double worst = 0.0;

  fail_unless_equals_int (a->len, b->len);
  for (guint i = 0; i < a->len; i++) {
    float va[60], vb[60];

    gst_buffer_extract (g_ptr_array_index (a, i), 0, va, sizeof va);
    gst_buffer_extract (g_ptr_array_index (b, i), 0, vb, sizeof vb);
    for (guint d = 0; d < 18 + 13 + 13 + 7 + 4; d++)
      worst = MAX (worst, fabs (va[d] - vb[d]));
  }
  GST_INFO ("16 vs 48 kHz: max |diff| %.2e", worst);
  fail_unless (worst < 2e-3, "16 and 48 kHz features differ by %g", worst);
  g_ptr_array_unref (a);
  g_ptr_array_unref (b);
}
GST_END_TEST;

static void
collect_handoff (GstElement *sink, GstBuffer *b, GstPad *pad, gpointer data)
{
  GArray *a = data;
  GstMapInfo m;

  gst_buffer_map (b, &m, GST_MAP_READ);
  g_array_append_vals (a, m.data, m.size / sizeof (float));
  gst_buffer_unmap (b, &m);
}

/* Real speech (espeak-ng, required) through GStreamer's own resampler to
 * 16 and 48 kHz: the features agree closely. */
GST_START_TEST (test_speech_16k_48k_agree)
{
  gchar *espeak = g_find_program_in_path ("espeak-ng");
  gchar *dir, *wav, *cmd;
  guint rates[2] = { 16000, 48000 };
  GArray *feats[2];
  guint nd = 0;
  double worst[5] = { 0 }, spread[5] = { 0 };
  const guint group_start[6] = { 0, 18, 31, 44, 51, 55 };
  const gchar *group_name[5] = { "lpc-cepstra", "rasta-plp", "plp", "formants", "bands" };

  fail_unless (espeak != NULL, "espeak-ng not found (install Debian package espeak-ng)");
  dir = g_dir_make_tmp ("vp-feat-XXXXXX", NULL);
  wav = g_build_filename (dir, "s.wav", NULL);
  cmd = g_strdup_printf ("'%s' -w '%s' 'Voice puppetry turns any voice into the motion of a face.'",
      espeak, wav);
  fail_unless (g_spawn_command_line_sync (cmd, NULL, NULL, NULL, NULL));

  for (guint r = 0; r < 2; r++) {
    g_autofree gchar *desc = g_strdup_printf ("filesrc location=\"%s\" ! wavparse ! audioconvert ! "
        "audioresample quality=10 ! audio/x-raw,format=F32LE,channels=1,rate=%u ! "
        "vpfeatures kinds=lpc-cepstra+rasta-plp+plp+formants+bands ! "
        "fakesink name=out sync=false signal-handoffs=true", wav, rates[r]);
    GstElement *pipe = gst_parse_launch (desc, NULL);
    GstElement *sink;
    GstBus *bus;
    GstMessage *msg;

    fail_unless (pipe != NULL);
    sink = gst_bin_get_by_name (GST_BIN (pipe), "out");
    feats[r] = g_array_new (FALSE, FALSE, sizeof (float));
    g_signal_connect (sink, "handoff", G_CALLBACK (collect_handoff), feats[r]);
    fail_unless (gst_element_set_state (pipe, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
    bus = gst_element_get_bus (pipe);
    msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND, GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
    fail_unless (msg != NULL && GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS);
    gst_message_unref (msg);
    gst_object_unref (bus);
    gst_element_set_state (pipe, GST_STATE_NULL);
    gst_object_unref (sink);
    gst_object_unref (pipe);
    nd = 55;
  }
  fail_unless_equals_int (nd, 55);
  fail_unless_equals_int (feats[0]->len, feats[1]->len);
  for (guint g = 0; g < 5; g++) {
    double mean = 0.0, cnt = 0.0;
    guint frames = feats[0]->len / nd;

    for (guint k = 0; k < frames; k++)
      for (guint d = group_start[g]; d < group_start[g + 1]; d++) {
        mean += g_array_index (feats[0], float, k * nd + d);
        cnt++;
      }
    mean /= cnt;
    for (guint k = 0; k < frames; k++) {
      /* formant frames compared only where both are valid */
      if (g == 3 && (g_array_index (feats[0], float, k * nd + 50) != 1.0f
              || g_array_index (feats[1], float, k * nd + 50) != 1.0f))
        continue;
      for (guint d = group_start[g]; d < group_start[g + 1]; d++) {
        double a = g_array_index (feats[0], float, k * nd + d);
        double b = g_array_index (feats[1], float, k * nd + d);
        spread[g] += (a - mean) * (a - mean);
        worst[g] = MAX (worst[g], fabs (a - b));
      }
    }
    spread[g] = sqrt (spread[g] / cnt);
    GST_INFO ("speech 16 vs 48 kHz via audioresample, %s: max |diff| %.3g, spread %.3g",
        group_name[g], worst[g], spread[g]);
  }
  /* measured (docs/features.md): max |diff| / spread 1.2e-2 (lpc-cepstra),
   * 9e-5 (rasta-plp), 4e-5 (plp), 3e-3 (formants), 7e-5 (bands) */
  for (guint g = 0; g < 5; g++)
    fail_unless (worst[g] < 0.05 * spread[g], "%s: %g vs spread %g", group_name[g], worst[g],
        spread[g]);

  g_array_unref (feats[0]);
  g_array_unref (feats[1]);
  g_unlink (wav);
  g_rmdir (dir);
  g_free (wav);
  g_free (dir);
  g_free (cmd);
  g_free (espeak);
}
GST_END_TEST;

GST_START_TEST (test_eos_without_data)
{
  GstHarness *h = new_harness ("vpfeatures", 16000);

  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), 0);
  {
    GstEvent *ev;
    gboolean eos = FALSE;

    while ((ev = gst_harness_try_pull_event (h)) != NULL) {
      eos |= GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
      gst_event_unref (ev);
    }
    fail_unless (eos);
  }
  gst_harness_teardown (h);

  /* and without caps at all */
  h = gst_harness_new ("vpfeatures");
  gst_harness_play (h);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), 0);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* NaN/Inf samples: a warning, silence in their place, finite output. */
GST_START_TEST (test_nonfinite_input_warns)
{
  GstHarness *h = new_harness ("vpfeatures", 16000);
  GstBus *bus = vp_test_attach_bus (h->element);
  gsize n;
  g_autofree float *x = make_audio (16000, 0.5, &n);
  GstMessage *msg;
  GPtrArray *out;

  x[100] = NAN;
  x[2000] = INFINITY;
  push_audio (h, x, n, 16000, 0, 0, 1000);
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, 15);
  for (guint i = 0; i < out->len; i++) {
    float v[42];

    gst_buffer_extract (g_ptr_array_index (out, i), 0, v, sizeof v);
    for (guint d = 0; d < 42; d++)
      fail_unless (isfinite (v[d]));
  }
  msg = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING);
  fail_unless (msg != NULL);
  {
    GError *err = NULL;

    gst_message_parse_warning (msg, &err, NULL);
    fail_unless (g_error_matches (err, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT));
    g_error_free (err);
  }
  gst_message_unref (msg);
  /* only once per stream */
  fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING) == NULL);
  fail_unless (vp_test_pop_error (bus) == NULL);
  g_ptr_array_unref (out);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* FLUSH_STOP drops what was pending; the next data starts afresh. */
GST_START_TEST (test_flush_resets)
{
  GstHarness *h = new_harness ("vpfeatures kinds=bands", 16000);
  gsize n;
  g_autofree float *x = make_audio (16000, 1.0, &n);
  GPtrArray *ref = run ("vpfeatures kinds=bands", 16000, x, n, 0, n), *out;
  GstSegment seg;

  push_audio (h, x, n / 3, 16000, 0, 0, 700);
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_start ()));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_stop (TRUE)));
  while (gst_harness_buffers_in_queue (h) > 0)
    gst_buffer_unref (gst_harness_pull (h));
  gst_segment_init (&seg, GST_FORMAT_TIME);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
  push_audio (h, x, n, 16000, 0, 0, 700);
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless (same_data (ref, out));
  g_ptr_array_unref (ref);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A GAP event is analysed as silence: frames keep coming, at the energy floor. */
GST_START_TEST (test_gap_is_silence)
{
  GstHarness *h = new_harness ("vpfeatures kinds=bands", 16000);
  gsize n;
  g_autofree float *x = make_audio (16000, 0.5, &n);
  GPtrArray *out;

  push_audio (h, x, n, 16000, 0, 0, 1600);
  fail_unless (gst_harness_push_event (h, gst_event_new_gap (GST_SECOND / 2, GST_SECOND / 2)));
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, 30);
  check_frames (out, 0, NTSC_N, NTSC_D, 16);
  {
    float v[4];

    gst_buffer_extract (g_ptr_array_index (out, 25), 0, v, sizeof v);
    fail_unless (fabs (v[2] - log (1e-10)) < 1e-3, "E_tot in the gap = %g", v[2]);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* The analysis look-ahead is reported as latency, and frames come out as
 * soon as their audio is in. */
GST_START_TEST (test_latency)
{
  GstHarness *h = new_harness ("vpfeatures", 16000);
  gsize n;
  g_autofree float *x = make_audio (16000, 1.0, &n);
  GstQuery *q;
  GstClockTime min, max;
  gboolean live;

  push_audio (h, x, n, 16000, 0, 0, 160);
  /* 1 s in: every frame with t_k <= 1 s - latency is out */
  fail_unless (gst_harness_buffers_received (h) >= 29);
  q = gst_query_new_latency ();
  fail_unless (gst_pad_peer_query (h->sinkpad, q));
  gst_query_parse_latency (q, &live, &min, &max);
  fail_unless (min >= 20 * GST_MSECOND && min <= 40 * GST_MSECOND, "latency %" GST_TIME_FORMAT,
      GST_TIME_ARGS (min));
  gst_query_unref (q);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* av-offset moves the analysis, not the timestamps: a click at 0.5 s shows
 * in frame 15 (t = 0.5005 s) without offset, in frame 12 with +0.1 s. */
GST_START_TEST (test_av_offset)
{
  const gint64 offsets[] = { 0, 100 * GST_MSECOND };
  const guint expect[] = { 15, 12 };
  gsize n = 16000;
  g_autofree float *x = g_new0 (float, n);

  for (gsize i = 7960; i < 8040; i++)
    x[i] = (float) (0.5 * sin (2 * G_PI * 1000 * i / 16000.0));
  for (guint o = 0; o < G_N_ELEMENTS (offsets); o++) {
    g_autofree gchar *launch = g_strdup_printf ("vpfeatures kinds=bands av-offset=%" G_GINT64_FORMAT,
        offsets[o]);
    GPtrArray *out = run (launch, 16000, x, n, 0, 1600);
    guint best = 0;
    float e_best = -1e30f;

    for (guint i = 0; i < out->len; i++) {
      float v[4];
      gst_buffer_extract (g_ptr_array_index (out, i), 0, v, sizeof v);
      if (v[2] > e_best) {
        e_best = v[2];
        best = i;
      }
    }
    fail_unless_equals_int (best, expect[o]);
    check_frames (out, 0, NTSC_N, NTSC_D, 16);
    g_ptr_array_unref (out);
  }
}
GST_END_TEST;

/* The end of a segment seek's segment (SEGMENT_DONE) brings out the last
 * frames before it, as EOS does, so vpviterbi after it ends the utterance
 * with every frame: the 15 frames of 0.5 s, then the event. */
GST_START_TEST (test_segment_done_drains)
{
  GstHarness *h = new_harness ("vpfeatures", 44100);
  gsize n;
  g_autofree float *x = make_audio (44100, 0.5, &n);
  GstEvent *ev, *last = NULL;

  push_audio (h, x, n, 44100, 0, 0, 4410);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment_done (GST_FORMAT_TIME,
              GST_SECOND / 2)));
  fail_unless_equals_int (gst_harness_buffers_received (h), 15);
  while ((ev = gst_harness_try_pull_event (h)) != NULL) {
    if (last != NULL)
      gst_event_unref (last);
    last = ev;
  }
  fail_unless (last != NULL && GST_EVENT_TYPE (last) == GST_EVENT_SEGMENT_DONE);
  gst_event_unref (last);
  gst_harness_teardown (h);
}
GST_END_TEST;

static Suite *
vpfeatures_suite (void)
{
  Suite *s = suite_create ("vpfeatures");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_output_caps);
  tcase_add_test (tc, test_properties_set_layout);
  tcase_add_test (tc, test_framerates);
  tcase_add_test (tc, test_buffer_splits_identical);
  tcase_add_test (tc, test_matches_library);
  tcase_add_test (tc, test_start_offset_on_grid);
  tcase_add_test (tc, test_discont);
  tcase_add_test (tc, test_rate_change_renegotiates);
  tcase_add_test (tc, test_16k_48k_agree);
  tcase_add_test (tc, test_speech_16k_48k_agree);
  tcase_add_test (tc, test_eos_without_data);
  tcase_add_test (tc, test_segment_done_drains);
  tcase_add_test (tc, test_nonfinite_input_warns);
  tcase_add_test (tc, test_flush_resets);
  tcase_add_test (tc, test_gap_is_silence);
  tcase_add_test (tc, test_latency);
  tcase_add_test (tc, test_av_offset);
  return s;
}

GST_CHECK_MAIN (vpfeatures);
