/* voicepuppet reliability — bad streams through vpfeatures → vpviterbi →
 * vpgeodesic (issue 9, docs/reliability.md "Streams").
 *
 * Each case asserts the exact outcome: the GStreamer error (domain, code, a
 * human message) or the documented degraded output (how many frames, on
 * which timestamps, all values finite, which warning, posted once). */
#include "vp-rel-util.h"

#include <float.h>

#include "vp-common.h"

static gchar *tmpdir, *puppet_path;

#define FACE_BYTES (sizeof (VpFaceHeader) + 68 * 2 * sizeof (float))

static guint
frames_for (gsize samples)
{
  return (guint) gst_util_uint64_scale_ceil (samples, VP_REL_FPS_N, (guint64) VP_REL_RATE * VP_REL_FPS_D);
}

static GstHarness *
chain (const gchar *viterbi_props, const gchar *geodesic_props)
{
  g_autofree gchar *desc = g_strdup_printf ("vpfeatures kinds=bands ! vpviterbi puppet=%s %s ! "
      "vpgeodesic puppet=%s %s", puppet_path, viterbi_props, puppet_path, geodesic_props);
  GstHarness *h = gst_harness_new_parse (desc);

  gst_harness_set_src_caps_str (h, VP_REL_AUDIO_CAPS);
  return h;
}

static GstBus *
attach_bus (GstHarness *h)
{
  GstBus *bus = gst_bus_new ();

  gst_element_set_bus (h->element, bus);
  return bus;
}

static void
done (GstHarness *h, GstBus *bus)
{
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}

static GstFlowReturn
push (GstHarness *h, const float *x, gsize n, GstClockTime pts, gboolean discont)
{
  GstBuffer *b = n > 0 ? gst_buffer_new_memdup (x, n * sizeof (float)) : gst_buffer_new ();

  GST_BUFFER_PTS (b) = pts;
  if (GST_CLOCK_TIME_IS_VALID (pts))
    GST_BUFFER_DURATION (b) = gst_util_uint64_scale (n, GST_SECOND, VP_REL_RATE);
  if (discont)
    GST_BUFFER_FLAG_SET (b, GST_BUFFER_FLAG_DISCONT);
  return gst_harness_push (h, b);
}

/* Pushes x[0..n) in 20 ms buffers timestamped from start. */
static void
push_audio (GstHarness *h, const float *x, gsize n, GstClockTime start)
{
  for (gsize pos = 0; pos < n; pos += 320) {
    gsize m = MIN (320, n - pos);

    fail_unless_equals_int (push (h, x + pos, m,
            start + gst_util_uint64_scale (pos, GST_SECOND, VP_REL_RATE), FALSE), GST_FLOW_OK);
  }
}

static GPtrArray *
finish (GstHarness *h)
{
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  return vp_test_pull_all (h);
}

/* Output frames: face buffers of the right size, found/predicted, finite. */
static void
check_faces (GPtrArray *out, guint expect)
{
  fail_unless_equals_int (out->len, expect);
  for (guint i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    VpFaceHeader hdr;

    fail_unless_equals_int (gst_buffer_get_size (b), FACE_BYTES);
    gst_buffer_extract (b, 0, &hdr, sizeof hdr);
    fail_unless_equals_int (hdr.flags, VP_FACE_FLAG_FOUND | VP_FACE_FLAG_PREDICTED);
    fail_unless (hdr.confidence >= 0.0f && hdr.confidence <= 1.0f);
  }
  fail_unless (vp_rel_face_finite (out), "non-finite face values");
}

/* Output PTS on the 30000/1001 grid, consecutive frames first_k.. Within
 * `tol` ns: vpgeodesic's timestamps after an utterance split can be 1 ns
 * below the grid (known bug, tcase bug-geodesic-grid checks it exactly). */
static void
check_grid_tol (GPtrArray *out, guint from, guint n, guint64 first_k, GstClockTime tol)
{
  for (guint i = 0; i < n; i++) {
    GstBuffer *b = g_ptr_array_index (out, from + i);
    GstClockTime want = vp_frame_to_time (first_k + i, VP_REL_FPS_N, VP_REL_FPS_D);
    GstClockTime pts = GST_BUFFER_PTS (b);

    fail_unless (pts + tol >= want && pts <= want + tol,
        "frame %u: PTS %" G_GUINT64_FORMAT ", grid %" G_GUINT64_FORMAT, from + i, pts, want);
  }
}

static void
check_grid (GPtrArray *out, guint from, guint n, guint64 first_k)
{
  check_grid_tol (out, from, n, first_k, 1);
}

static float *
speech (double seconds, gsize *n)
{
  float *x;

  *n = (gsize) (seconds * VP_REL_RATE);
  x = g_new (float, *n);
  vp_rel_audio (0, *n, TRUE, x);
  return x;
}

/* The warning `needle` was posted exactly once (domain/code given), and no error. */
static void
expect_one_warning (GstBus *bus, GQuark domain, gint code, const gchar *needle)
{
  GstMessage *m = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING);
  GError *err = NULL;

  fail_unless (m != NULL, "no warning");
  gst_message_parse_warning (m, &err, NULL);
  fail_unless (g_error_matches (err, domain, code), "%s %d: %s", g_quark_to_string (err->domain),
      err->code, err->message);
  vp_rel_assert_human (err->message);
  fail_unless (strstr (err->message, needle) != NULL, "%s", err->message);
  g_print ("  warning: %s\n", err->message);
  g_error_free (err);
  gst_message_unref (m);
  fail_unless_equals_int (vp_rel_count_messages (bus, GST_MESSAGE_WARNING), 0);
  fail_unless_equals_int (vp_rel_count_messages (bus, GST_MESSAGE_ERROR), 0);
}

static void
expect_clean (GstBus *bus)
{
  GstMessage *m = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING | GST_MESSAGE_ERROR);

  if (m != NULL) {
    GError *err = NULL;

    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
      gst_message_parse_error (m, &err, NULL);
    else
      gst_message_parse_warning (m, &err, NULL);
    fail ("unexpected %s: %s", GST_MESSAGE_TYPE_NAME (m), err->message);
  }
}

/* ---- reference ---------------------------------------------------------------- */

GST_START_TEST (test_clean_reference)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n;
  g_autofree float *x = speech (3.0, &n);
  GPtrArray *out;

  push_audio (h, x, n, 0);
  out = finish (h);
  check_faces (out, frames_for (n));
  check_grid (out, 0, out->len, 0);
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

/* ---- sample values ------------------------------------------------------------- */

static void
nonfinite_case (float value, gboolean whole_buffer)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n;
  g_autofree float *x = speech (3.0, &n);
  GPtrArray *out;

  if (whole_buffer)
    for (gsize i = VP_REL_RATE; i < VP_REL_RATE + 320; i++)
      x[i] = value;
  else {
    x[1000] = value;
    x[20000] = -value;
    x[40001] = value;
  }
  push_audio (h, x, n, 0);
  out = finish (h);
  check_faces (out, frames_for (n));
  check_grid (out, 0, out->len, 0);
  expect_one_warning (bus, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
      "The audio contains samples that are not finite numbers (NaN or Inf); they are treated as "
      "silence.");
  g_ptr_array_unref (out);
  done (h, bus);
}

GST_START_TEST (test_nan_samples)
{
  nonfinite_case (NAN, FALSE);
  nonfinite_case (NAN, TRUE);
}
GST_END_TEST;

GST_START_TEST (test_inf_samples)
{
  nonfinite_case (INFINITY, FALSE);
  nonfinite_case (INFINITY, TRUE);
}
GST_END_TEST;

/* A whole stream of one value: silence, denormals, full-scale DC, clipped
 * square waves, and values far beyond full scale. Finite output, the right
 * number of frames, no warning, in bounded time. */
static GPtrArray *
constant_stream (float value, gboolean square)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n = 3 * VP_REL_RATE;
  g_autofree float *x = g_new (float, n);
  GPtrArray *out;
  gint64 t0 = g_get_monotonic_time ();

  for (gsize i = 0; i < n; i++)
    x[i] = square && (i / 40) % 2 ? -value : value;
  push_audio (h, x, n, 0);
  out = finish (h);
  check_faces (out, frames_for (n));
  check_grid (out, 0, out->len, 0);
  expect_clean (bus);
  fail_unless (g_get_monotonic_time () - t0 < 60 * G_USEC_PER_SEC);
  done (h, bus);
  return out;
}

/* The face (nearly) holds still: the largest frame-to-frame step of any
 * point and its whole range over the stream, in face radii. */
static void
check_still (GPtrArray *out, double max_step, double max_range)
{
  float a[2 * 68], b[2 * 68], first[2 * 68];
  double step = 0, range = 0;

  gst_buffer_extract (g_ptr_array_index (out, 0), sizeof (VpFaceHeader), first, sizeof first);
  memcpy (a, first, sizeof a);
  for (guint i = 1; i < out->len; i++) {
    gst_buffer_extract (g_ptr_array_index (out, i), sizeof (VpFaceHeader), b, sizeof b);
    for (guint k = 0; k < 2 * 68; k++) {
      step = MAX (step, fabs ((double) a[k] - b[k]));
      range = MAX (range, fabs ((double) first[k] - b[k]));
    }
    memcpy (a, b, sizeof a);
  }
  g_print ("  silence: largest step %.2e, range %.2e face radii over %u frames\n", step, range,
      out->len);
  fail_unless (step <= max_step, "a point moves %g in one frame", step);
  fail_unless (range <= max_range, "a point moves %g over the stream", range);
}

GST_START_TEST (test_digital_silence)
{
  GPtrArray *out = constant_stream (0.0f, FALSE);

  /* documented: silence decodes to the puppet's silent state (here state
   * 0, "closed", no mean velocity): the face holds still */
  check_still (out, 1e-4, 1e-4);
  g_ptr_array_unref (out);
}
GST_END_TEST;

GST_START_TEST (test_denormal_samples)
{
  GPtrArray *out = constant_stream (1e-40f, TRUE), *silent = constant_stream (0.0f, FALSE);
  guint diff;

  /* below the analysis' noise floor: the same as silence */
  fail_unless (vp_rel_same_buffers (out, silent, &diff), "denormals differ from silence at %u",
      diff);
  g_ptr_array_unref (out);
  g_ptr_array_unref (silent);
  out = constant_stream (FLT_MIN / 4, FALSE);
  g_ptr_array_unref (out);
}
GST_END_TEST;

GST_START_TEST (test_clipping)
{
  gsize n;
  g_autofree float *x = speech (3.0, &n);
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  GPtrArray *out;

  /* 30 dB of overdrive, hard-clipped at full scale */
  for (gsize i = 0; i < n; i++)
    x[i] = CLAMP (x[i] * 30.0f, -1.0f, 1.0f);
  push_audio (h, x, n, 0);
  out = finish (h);
  check_faces (out, frames_for (n));
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);

  g_ptr_array_unref (constant_stream (1.0f, FALSE));    /* full-scale DC */
  g_ptr_array_unref (constant_stream (1.0f, TRUE));     /* full-scale square wave */
}
GST_END_TEST;

/* Float audio is not bounded by full scale: 1e6 and 1e30 are legal floats. */
GST_START_TEST (test_beyond_full_scale)
{
  g_ptr_array_unref (constant_stream (1e6f, TRUE));
  g_ptr_array_unref (constant_stream (1e30f, TRUE));
  g_ptr_array_unref (constant_stream (FLT_MAX, TRUE));
}
GST_END_TEST;

/* ---- buffers and events -------------------------------------------------------- */

GST_START_TEST (test_zero_length_buffers)
{
  gsize n;
  g_autofree float *x = speech (2.0, &n);
  GstHarness *ref = chain ("", ""), *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  GPtrArray *a, *b;
  guint diff;

  push_audio (ref, x, n, 0);
  a = finish (ref);
  for (gsize pos = 0; pos < n; pos += 320) {
    GstClockTime pts = gst_util_uint64_scale (pos, GST_SECOND, VP_REL_RATE);

    /* an empty buffer (with and without a timestamp) before every real one */
    fail_unless_equals_int (push (h, x, 0, pos % 640 ? pts : GST_CLOCK_TIME_NONE, FALSE),
        GST_FLOW_OK);
    fail_unless_equals_int (push (h, x + pos, MIN (320, n - pos), pts, FALSE), GST_FLOW_OK);
  }
  b = finish (h);
  fail_unless (vp_rel_same_buffers (a, b, &diff), "empty buffers change frame %u", diff);
  expect_clean (bus);
  g_ptr_array_unref (a);
  g_ptr_array_unref (b);
  gst_harness_teardown (ref);
  done (h, bus);
}
GST_END_TEST;

/* A buffer that is not a whole number of samples: the partial sample is ignored. */
GST_START_TEST (test_partial_sample_buffer)
{
  gsize n;
  g_autofree float *x = speech (1.0, &n);
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  GstBuffer *b = gst_buffer_new_memdup (x, 6);
  GPtrArray *out;

  GST_BUFFER_PTS (b) = 0;
  fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  push_audio (h, x + 1, n - 1, gst_util_uint64_scale (1, GST_SECOND, VP_REL_RATE));
  out = finish (h);
  check_faces (out, frames_for (n));
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

static gboolean
saw_eos (GstHarness *h)
{
  GstEvent *ev;
  gboolean eos = FALSE;

  while ((ev = gst_harness_try_pull_event (h)) != NULL) {
    eos |= GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
    gst_event_unref (ev);
  }
  return eos;
}

GST_START_TEST (test_eos_before_data)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);

  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), 0);
  fail_unless (saw_eos (h));
  expect_clean (bus);
  done (h, bus);

  /* and before any caps */
  {
    g_autofree gchar *desc = g_strdup_printf ("vpfeatures kinds=bands ! vpviterbi puppet=%s ! "
        "vpgeodesic puppet=%s", puppet_path, puppet_path);

    h = gst_harness_new_parse (desc);
    bus = attach_bus (h);
    gst_harness_play (h);
    fail_unless (gst_harness_push_event (h, gst_event_new_stream_start ("rel")));
    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
    fail_unless_equals_int (gst_harness_buffers_received (h), 0);
    fail_unless (saw_eos (h));
    expect_clean (bus);
    done (h, bus);
  }
}
GST_END_TEST;

/* Zero-length input: caps, a segment, EOS, nothing else. And a stream of
 * only empty buffers. */
GST_START_TEST (test_zero_length_stream)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  float dummy = 0;

  for (guint i = 0; i < 5; i++)
    fail_unless_equals_int (push (h, &dummy, 0, i * GST_MSECOND, FALSE), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), 0);
  fail_unless (saw_eos (h));
  expect_clean (bus);
  done (h, bus);
}
GST_END_TEST;

/* A GAP event is silence: frames keep coming through it, on the grid. */
GST_START_TEST (test_gap_event)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n;
  g_autofree float *x = speech (1.0, &n);
  GPtrArray *out;

  push_audio (h, x, n, 0);
  fail_unless (gst_harness_push_event (h, gst_event_new_gap (GST_SECOND, GST_SECOND)));
  push_audio (h, x, n, 2 * GST_SECOND);
  out = finish (h);
  check_faces (out, frames_for (3 * VP_REL_RATE));
  check_grid (out, 0, out->len, 0);
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

/* A timestamp jump without a GAP (lost packets): the frames of both
 * stretches, each on the grid, none invented for the hole. */
GST_START_TEST (test_timestamp_jump)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n;
  g_autofree float *x = speech (1.0, &n);
  GPtrArray *out;
  guint first = frames_for (n);

  push_audio (h, x, n, 0);
  push_audio (h, x, n, 3 * GST_SECOND);
  out = finish (h);
  check_faces (out, 2 * first);
  check_grid (out, 0, first, 0);
  check_grid (out, first, first, gst_util_uint64_scale_ceil (3 * GST_SECOND, VP_REL_FPS_N,
          (guint64) VP_REL_FPS_D * GST_SECOND));
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

/* DISCONT on continuous timestamps: the analysis restarts (the frame at the
 * boundary is computed from the new run), timestamps stay on the grid. */
GST_START_TEST (test_discont_flag)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n;
  g_autofree float *x = speech (2.0, &n);
  GPtrArray *out;

  for (gsize pos = 0; pos < n; pos += 320)
    fail_unless_equals_int (push (h, x + pos, MIN (320, n - pos),
            gst_util_uint64_scale (pos, GST_SECOND, VP_REL_RATE), pos == n / 2), GST_FLOW_OK);
  out = finish (h);
  check_faces (out, frames_for (n));
  check_grid (out, 0, out->len, 0);
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

/* Timestamps going backwards (a source restarting, a bad muxer): the
 * repeated stretch is analysed again; the output repeats its timestamps like
 * the input did, without an error. */
GST_START_TEST (test_timestamps_backwards)
{
  GstHarness *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  gsize n;
  g_autofree float *x = speech (2.0, &n);
  GPtrArray *out;
  guint all = frames_for (n), half = frames_for (n / 2);

  push_audio (h, x, n, 0);                       /* 0 .. 2 s */
  push_audio (h, x + n / 2, n / 2, GST_SECOND);  /* 1 .. 2 s again */
  out = finish (h);
  check_faces (out, all + (all - half));
  check_grid (out, 0, all, 0);
  check_grid (out, all, all - half, half);
  expect_clean (bus);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

/* Buffers without timestamps: counted from the segment start. */
GST_START_TEST (test_no_timestamps)
{
  gsize n;
  g_autofree float *x = speech (2.0, &n);
  GstHarness *ref = chain ("", ""), *h = chain ("", "");
  GstBus *bus = attach_bus (h);
  GPtrArray *a, *b;
  guint diff;

  push_audio (ref, x, n, 0);
  a = finish (ref);
  for (gsize pos = 0; pos < n; pos += 320)
    fail_unless_equals_int (push (h, x + pos, MIN (320, n - pos), GST_CLOCK_TIME_NONE, FALSE),
        GST_FLOW_OK);
  b = finish (h);
  fail_unless (vp_rel_same_buffers (a, b, &diff), "untimestamped input differs at frame %u", diff);
  expect_clean (bus);
  g_ptr_array_unref (a);
  g_ptr_array_unref (b);
  gst_harness_teardown (ref);
  done (h, bus);
}
GST_END_TEST;

/* ---- wrong formats ------------------------------------------------------------- */

/* Audio vpfeatures cannot take, in a real pipeline: the pipeline stops with
 * a negotiation error (from the source, which cannot push). */
GST_START_TEST (test_unusable_audio_caps)
{
  const gchar *caps[] = {
    "audio/x-raw,format=F32LE,rate=16000,channels=2",
    "audio/x-raw,format=S16LE,rate=16000,channels=1",
    "audio/x-raw,format=F32LE,rate=4000,channels=1",
    "audio/x-raw,format=F32LE,rate=96000,channels=1",
  };

  for (guint i = 0; i < G_N_ELEMENTS (caps); i++) {
    g_autofree gchar *desc = g_strdup_printf ("audiotestsrc num-buffers=5 ! %s ! "
        "vpfeatures kinds=bands ! fakesink", caps[i]);
    GstElement *pipe = gst_parse_launch (desc, NULL);
    GstMessage *m = vp_rel_run (pipe, 60);
    GError *err = NULL;
    gchar *dbg = NULL;

    fail_unless (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR, "%s accepted", caps[i]);
    gst_message_parse_error (m, &err, &dbg);
    fail_unless (g_error_matches (err, GST_STREAM_ERROR, GST_STREAM_ERROR_FAILED)
        || g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION)
        || g_error_matches (err, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT),
        "%s: %s %d %s", caps[i], g_quark_to_string (err->domain), err->code, err->message);
    /* caps that cannot even link (a format outside vpfeatures' template)
     * stop the source with not-linked, the others with not-negotiated */
    fail_unless (dbg != NULL && (strstr (dbg, "not-negotiated") != NULL
            || strstr (dbg, "not-linked") != NULL), "%s", dbg);
    vp_rel_assert_human (err->message);
    g_print ("  %-48s %s [%s]\n", caps[i], err->message, GST_OBJECT_NAME (GST_MESSAGE_SRC (m)));
    g_error_free (err);
    g_free (dbg);
    gst_message_unref (m);
    gst_element_set_state (pipe, GST_STATE_NULL);
    gst_object_unref (pipe);
  }
}
GST_END_TEST;

/* Data before any caps: a NEGOTIATION error from the first element. */
GST_START_TEST (test_data_before_caps)
{
  const gchar *launch[] = { "vpfeatures", "vpviterbi puppet=builtin", "vpgeodesic puppet=builtin" };
  const gchar *needle[] = {
    "No audio format was negotiated before data arrived.",
    "No voice feature format was negotiated before data arrived.",
    "No facial state format was negotiated before data arrived.",
  };

  for (guint i = 0; i < G_N_ELEMENTS (launch); i++) {
    GstHarness *h = gst_harness_new_parse (launch[i]);
    GstBus *bus = attach_bus (h);
    guint32 zeros[64] = { 0 };
    GstSegment seg;
    g_autofree gchar *msg = NULL;

    gst_harness_play (h);
    gst_harness_push_event (h, gst_event_new_stream_start ("rel"));
    gst_segment_init (&seg, GST_FORMAT_TIME);
    gst_harness_push_event (h, gst_event_new_segment (&seg));
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (zeros, 32)),
        GST_FLOW_NOT_NEGOTIATED);
    msg = vp_rel_expect_error (bus, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION, needle[i]);
    done (h, bus);
  }
}
GST_END_TEST;

/* Frames cut in half in the custom types: STREAM/FORMAT errors. */
GST_START_TEST (test_partial_frames)
{
  struct {
    const gchar *launch, *caps;
    gsize size;
    const gchar *needle;
  } c[] = {
    { "vpviterbi puppet=builtin",
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001", 20,
      "A feature buffer of 20 bytes does not hold whole frames of 8 features (32 bytes each)." },
    { "vpgeodesic puppet=builtin",
      "application/x-vp-states,n-states=8,n-parts=1,posteriors=false,framerate=30000/1001", 6,
      "A state buffer of 6 bytes does not hold whole frames (4 bytes each)." },
  };

  for (guint i = 0; i < G_N_ELEMENTS (c); i++) {
    GstHarness *h = gst_harness_new_parse (c[i].launch);
    GstBus *bus = attach_bus (h);
    guint8 zeros[64] = { 0 };
    g_autofree gchar *msg = NULL;

    gst_harness_set_src_caps_str (h, c[i].caps);
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (zeros, c[i].size)),
        GST_FLOW_ERROR);
    msg = vp_rel_expect_error (bus, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT, c[i].needle);
    done (h, bus);
  }
}
GST_END_TEST;

/* Non-finite features straight into vpviterbi: one warning, decoding goes on. */
GST_START_TEST (test_nonfinite_features)
{
  GstHarness *h = gst_harness_new_parse ("vpviterbi puppet=builtin");
  GstBus *bus = attach_bus (h);
  g_autoptr (VpPuppet) pp = vp_rel_builtin (1);
  const guint T = 60;
  g_autofree float *feat = g_new (float, T * 8);

  vp_puppet_sample_voice (pp, 4, T, feat, NULL);
  feat[8 * 10 + 2] = NAN;
  feat[8 * 20 + 0] = INFINITY;
  feat[8 * 30 + 7] = -INFINITY;
  for (guint d = 0; d < 8; d++)
    feat[8 * 40 + d] = NAN;
  gst_harness_set_src_caps_str (h, "application/x-vp-features,format=F32LE,n-dims=8,"
      "framerate=30000/1001");
  fail_unless_equals_int (vp_test_push_frames (h, feat, T, 8, VP_REL_FPS_N, VP_REL_FPS_D),
      GST_FLOW_OK);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_received (h), T);
  expect_one_warning (bus, GST_STREAM_ERROR, GST_STREAM_ERROR_DECODE,
      "Some voice features are not finite numbers (NaN or Inf); they were replaced by the "
      "training mean.");
  done (h, bus);
}
GST_END_TEST;

/* A state index outside the puppet: STREAM/FORMAT error naming it. */
GST_START_TEST (test_state_out_of_range)
{
  GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin");
  GstBus *bus = attach_bus (h);
  guint32 s[3] = { 1, 2, 99 };
  g_autofree gchar *msg = NULL;

  gst_harness_set_src_caps_str (h, "application/x-vp-states,n-states=8,n-parts=1,"
      "posteriors=false,framerate=30000/1001");
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (s, sizeof s)),
      GST_FLOW_ERROR);
  msg = vp_rel_expect_error (bus, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
      "Invalid facial state");
  fail_unless (strstr (msg, "99") != NULL, "%s", msg);
  g_print ("  %s\n", msg);
  done (h, bus);
}
GST_END_TEST;

/* Broken posteriors (NaN, negative, not summing to 1) into weighted
 * synthesis: finite faces, no crash. */
GST_START_TEST (test_bad_posteriors)
{
  GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin weighted=true");
  GstBus *bus = attach_bus (h);
  const guint T = 40;
  GPtrArray *out;

  gst_harness_set_src_caps_str (h, "application/x-vp-states,n-states=8,n-parts=1,"
      "posteriors=true,framerate=30000/1001");
  for (guint t = 0; t < T; t++) {
    struct { guint32 s; float p[8]; } f;
    GstBuffer *b;

    f.s = t % 8;
    for (guint j = 0; j < 8; j++)
      f.p[j] = t % 4 == 0 ? NAN : t % 4 == 1 ? -1.0f : t % 4 == 2 ? 0.0f : 5.0f;
    b = gst_buffer_new_memdup (&f, sizeof f);
    GST_BUFFER_PTS (b) = vp_frame_to_time (t, VP_REL_FPS_N, VP_REL_FPS_D);
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, T);
  fail_unless (vp_rel_face_finite (out));
  fail_unless_equals_int (vp_rel_count_messages (bus, GST_MESSAGE_ERROR), 0);
  g_ptr_array_unref (out);
  done (h, bus);
}
GST_END_TEST;

/* ---- known bugs (docs/reliability.md): each its own tcase, registered in
 * meson with should_fail, so a fix shows up as an unexpected pass ---------- */

static GPtrArray *
bad_posteriors_output (void)
{
  GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin weighted=true");
  const guint T = 40;
  GPtrArray *out;

  gst_harness_set_src_caps_str (h, "application/x-vp-states,n-states=8,n-parts=1,"
      "posteriors=true,framerate=30000/1001");
  for (guint t = 0; t < T; t++) {
    struct { guint32 s; float p[8]; } f;
    GstBuffer *b;

    f.s = t % 8;
    for (guint j = 0; j < 8; j++)
      f.p[j] = t % 4 == 0 ? NAN : t % 4 == 1 ? -1.0f : t % 4 == 2 ? 0.0f : 5.0f;
    b = gst_buffer_new_memdup (&f, sizeof f);
    GST_BUFFER_PTS (b) = vp_frame_to_time (t, VP_REL_FPS_N, VP_REL_FPS_D);
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  gst_harness_teardown (h);
  return out;
}

/* vpgeodesic weighted=true copies the raw posterior of the chosen state into
 * the face confidence: NaN, negative or > 1 (lib/model/vp-synthesizer.c). */
GST_START_TEST (test_bug_confidence_range)
{
  GPtrArray *out = bad_posteriors_output ();
  guint bad = 0;

  fail_unless (vp_rel_confidence_ok (out, &bad), "frame %u: confidence outside [0, 1]", bad);
  g_ptr_array_unref (out);
}
GST_END_TEST;

/* The first frame after a timestamp jump or a DISCONT buffer must carry
 * DISCONT through the whole chain. */
static void
discont_case (const gchar *viterbi_props, gboolean backwards)
{
  GstHarness *h = chain (viterbi_props, "");
  gsize n;
  g_autofree float *x = speech (1.0, &n);
  GPtrArray *out;
  guint first = frames_for (n);

  push_audio (h, x, n, 0);
  push_audio (h, x, n, backwards ? GST_SECOND / 2 : 3 * GST_SECOND);
  out = finish (h);
  for (guint i = 0; i < out->len; i++) {
    gboolean want = i == 0 || i == first;

    fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, i), GST_BUFFER_FLAG_DISCONT)
        == want, "%s: DISCONT %s on frame %u (%u frames, the jump at %u)", viterbi_props,
        want ? "missing" : "set", i, out->len, first);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}

GST_START_TEST (test_bug_discont_lost)
{
  discont_case ("", FALSE);
  discont_case ("latency=300", FALSE);
  discont_case ("", TRUE);
}
GST_END_TEST;

/* After an utterance split, vpgeodesic stamps utterance start + k frames,
 * each rounded down on its own: 1 ns below the grid now and then. */
GST_START_TEST (test_bug_geodesic_grid)
{
  GPtrArray *out = constant_stream (1.0f, FALSE);

  check_grid_tol (out, 0, out->len, 0, 0);
  g_ptr_array_unref (out);
}
GST_END_TEST;

static void
setup (void)
{
  g_autoptr (VpPuppet) pp = vp_rel_bands_puppet (1);

  tmpdir = vp_rel_tmpdir ();
  puppet_path = g_build_filename (tmpdir, "bands.puppet", NULL);
  vp_rel_save (pp, puppet_path);
}

static void
teardown (void)
{
  vp_rel_rmtree (tmpdir);
  g_clear_pointer (&tmpdir, g_free);
  g_clear_pointer (&puppet_path, g_free);
}

static Suite *
streams_suite (void)
{
  Suite *s = suite_create ("streams");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_clean_reference);
  tcase_add_test (tc, test_nan_samples);
  tcase_add_test (tc, test_inf_samples);
  tcase_add_test (tc, test_digital_silence);
  tcase_add_test (tc, test_denormal_samples);
  tcase_add_test (tc, test_clipping);
  tcase_add_test (tc, test_beyond_full_scale);
  tcase_add_test (tc, test_zero_length_buffers);
  tcase_add_test (tc, test_partial_sample_buffer);
  tcase_add_test (tc, test_eos_before_data);
  tcase_add_test (tc, test_zero_length_stream);
  tcase_add_test (tc, test_gap_event);
  tcase_add_test (tc, test_timestamp_jump);
  tcase_add_test (tc, test_discont_flag);
  tcase_add_test (tc, test_timestamps_backwards);
  tcase_add_test (tc, test_no_timestamps);
  tcase_add_test (tc, test_unusable_audio_caps);
  tcase_add_test (tc, test_data_before_caps);
  tcase_add_test (tc, test_partial_frames);
  tcase_add_test (tc, test_nonfinite_features);
  tcase_add_test (tc, test_state_out_of_range);
  tcase_add_test (tc, test_bad_posteriors);

  tc = tcase_create ("bug-confidence-range");
  tcase_add_test (tc, test_bug_confidence_range);
  suite_add_tcase (s, tc);
  tc = tcase_create ("bug-discont-lost");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_bug_discont_lost);
  suite_add_tcase (s, tc);
  tc = tcase_create ("bug-geodesic-grid");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_bug_geodesic_grid);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (streams);
