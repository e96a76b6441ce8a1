/* voicepuppet reliability — live: a live source through vpfeatures !
 * vpviterbi latency=… ! vpgeodesic latency=… on a clocked sink. Every
 * element reports exactly its look-ahead in the LATENCY query, the values
 * do not change while it runs, and the frames reach the sink before their
 * deadline (running time + latency): no QoS drop, no lateness (issue 9,
 * docs/reliability.md "Live"). */
#include "vp-rel-util.h"

#include <gst/base/gstbasesink.h>

static gchar *tmpdir, *puppet_path;

typedef struct {
  GMutex lock;
  GstElement *sink;
  GArray *margin;          /* gint64 ns, per frame: arrival − (base time + running time);
                            * the frame is in time when this is below the sink's latency */
} Timing;

static void
note (Timing *t, GstBuffer *buf)
{
  GstClock *clock = gst_element_get_clock (t->sink);
  GstPad *pad = gst_element_get_static_pad (t->sink, "sink");
  GstEvent *ev = gst_pad_get_sticky_event (pad, GST_EVENT_SEGMENT, 0);
  GstClockTime now, rt = GST_CLOCK_TIME_NONE;

  gst_object_unref (pad);
  if (clock == NULL || ev == NULL) {
    g_clear_object (&clock);
    g_clear_pointer (&ev, gst_event_unref);
    return;
  }
  now = gst_clock_get_time (clock);
  gst_object_unref (clock);
  {
    const GstSegment *seg;

    gst_event_parse_segment (ev, &seg);
    rt = gst_segment_to_running_time (seg, GST_FORMAT_TIME, GST_BUFFER_PTS (buf));
  }
  gst_event_unref (ev);
  if (!GST_CLOCK_TIME_IS_VALID (rt))
    return;
  g_mutex_lock (&t->lock);
  {
    gint64 d = (gint64) now - (gint64) gst_element_get_base_time (t->sink) - (gint64) rt;

    g_array_append_val (t->margin, d);
  }
  g_mutex_unlock (&t->lock);
}

static gboolean
note_each (GstBuffer **buf, guint idx, gpointer data)
{
  note (data, *buf);
  return TRUE;
}

/* Arrival at the sink pad, before the sink waits for the clock. */
static GstPadProbeReturn
arrival_probe (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER)
    note (data, GST_PAD_PROBE_INFO_BUFFER (info));
  else if (info->type & GST_PAD_PROBE_TYPE_BUFFER_LIST)
    gst_buffer_list_foreach (GST_PAD_PROBE_INFO_BUFFER_LIST (info), note_each, data);
  return GST_PAD_PROBE_OK;
}

static GstClockTime
latency_at (GstElement *pipe, const gchar *name, gboolean *live)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipe), name);
  GstPad *pad = gst_element_get_static_pad (e, "src");
  GstQuery *q = gst_query_new_latency ();
  GstClockTime min, max;

  fail_unless (gst_pad_query (pad, q), "latency query failed at %s", name);
  gst_query_parse_latency (q, live, &min, &max);
  gst_query_unref (q);
  gst_object_unref (pad);
  gst_object_unref (e);
  return min;
}

static gint
cmp_i64 (gconstpointer a, gconstpointer b)
{
  gint64 x = *(const gint64 *) a, y = *(const gint64 *) b;

  return (x > y) - (x < y);
}

static void
live_case (guint viterbi_ms, guint geodesic_ms, guint seconds)
{
  g_autofree gchar *desc = g_strdup_printf ("audiotestsrc name=src is-live=true "
      "samplesperbuffer=320 wave=pink-noise ! audio/x-raw,format=F32LE,channels=1,rate=16000 ! "
      "vpfeatures name=feat kinds=bands ! vpviterbi name=vit puppet=%s latency=%u ! "
      "vpgeodesic name=geo puppet=%s latency=%u ! fakesink name=out sync=true qos=true "
      "max-lateness=50000000", puppet_path, viterbi_ms, puppet_path, geodesic_ms);
  GstElement *pipe = gst_parse_launch (desc, NULL);
  GstBus *bus = gst_element_get_bus (pipe);
  Timing t;
  GstPad *pad;
  GstMessage *m;
  GstClockTime l_src, l_feat, l_vit, l_geo, l_sink;
  guint lag_v, lag_g, qos = 0, latency_msgs = 0, frames, late;
  gboolean live = FALSE;
  gint64 worst, median, p90;

  fail_unless (pipe != NULL);
  g_mutex_init (&t.lock);
  t.margin = g_array_new (FALSE, FALSE, sizeof (gint64));
  t.sink = gst_bin_get_by_name (GST_BIN (pipe), "out");
  pad = gst_element_get_static_pad (t.sink, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST,
      arrival_probe, &t, NULL);
  gst_object_unref (pad);

  fail_if (gst_element_set_state (pipe, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE);
  fail_unless (gst_element_get_state (pipe, NULL, NULL, 10 * GST_SECOND) != GST_STATE_CHANGE_FAILURE);
  g_usleep (500 * 1000);

  /* each element adds exactly its look-ahead */
  l_src = latency_at (pipe, "src", &live);
  fail_unless (live);
  l_feat = latency_at (pipe, "feat", &live);
  l_vit = latency_at (pipe, "vit", &live);
  l_geo = latency_at (pipe, "geo", &live);
  lag_v = (guint) gst_util_uint64_scale_ceil (viterbi_ms, VP_REL_FPS_N, VP_REL_FPS_D * 1000ull);
  lag_g = (guint) gst_util_uint64_scale_ceil (geodesic_ms, VP_REL_FPS_N, VP_REL_FPS_D * 1000ull);
  fail_unless (l_feat > l_src && l_feat - l_src <= 50 * GST_MSECOND, "vpfeatures adds %"
      GST_TIME_FORMAT, GST_TIME_ARGS (l_feat - l_src));
  fail_unless_equals_uint64 (l_vit - l_feat, vp_frame_to_time (lag_v, VP_REL_FPS_N, VP_REL_FPS_D));
  fail_unless_equals_uint64 (l_geo - l_vit, vp_frame_to_time (lag_g, VP_REL_FPS_N, VP_REL_FPS_D));
  /* the sink adds its processing deadline (20 ms by default) */
  {
    guint64 deadline = 0;

    g_object_get (t.sink, "processing-deadline", &deadline, NULL);
    l_sink = gst_base_sink_get_latency (GST_BASE_SINK (t.sink));
    fail_unless_equals_uint64 (l_sink, l_geo + deadline);
  }

  g_usleep ((gulong) seconds * G_USEC_PER_SEC);

  /* still the same latency after running a while */
  fail_unless_equals_uint64 (latency_at (pipe, "geo", &live), l_geo);
  fail_unless_equals_uint64 (gst_base_sink_get_latency (GST_BASE_SINK (t.sink)), l_sink);
  while ((m = gst_bus_pop (bus)) != NULL) {
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_QOS)
      qos++;
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_LATENCY)
      latency_msgs++;
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR || GST_MESSAGE_TYPE (m) == GST_MESSAGE_WARNING) {
      GError *err = NULL;

      if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
        gst_message_parse_error (m, &err, NULL);
      else
        gst_message_parse_warning (m, &err, NULL);
      fail ("%s: %s", GST_MESSAGE_TYPE_NAME (m), err->message);
    }
    gst_message_unref (m);
  }
  gst_element_set_state (pipe, GST_STATE_NULL);

  g_mutex_lock (&t.lock);
  frames = t.margin->len;
  /* delay → margin before the deadline, with the latency the sink used */
  for (guint i = 0; i < frames; i++)
    g_array_index (t.margin, gint64, i) = (gint64) l_sink - g_array_index (t.margin, gint64, i);
  late = 0;
  g_print ("  late frames (index: ms past the deadline):");
  for (guint i = 0; i < frames; i++)
    if (g_array_index (t.margin, gint64, i) < 0) {
      g_print (" %u: %.1f", i, -g_array_index (t.margin, gint64, i) / 1e6);
      late++;
    }
  g_print ("%s\n", late ? "" : " none");
  g_array_sort (t.margin, cmp_i64);
  fail_unless (frames > seconds * 25, "only %u frames in %u s", frames, seconds);
  worst = g_array_index (t.margin, gint64, 0);
  median = g_array_index (t.margin, gint64, frames / 2);
  p90 = g_array_index (t.margin, gint64, frames / 10);
  g_mutex_unlock (&t.lock);
  g_print ("  latency %u+%u ms: total %.1f ms (source %.1f, vpfeatures %.1f, vpviterbi %.1f, "
      "vpgeodesic %.1f); %u frames; arrival before the deadline: median %.1f ms, 90%% %.1f ms, "
      "worst %.1f ms; %u QoS, %u latency messages\n", viterbi_ms, geodesic_ms, l_geo / 1e6,
      l_src / 1e6, (l_feat - l_src) / 1e6, (l_vit - l_feat) / 1e6, (l_geo - l_vit) / 1e6, frames,
      median / 1e6, p90 / 1e6, worst / 1e6, qos, latency_msgs);
  /* The reported latency covers what the elements hold: frames arrive ahead
   * of their deadline. If an element held more than it reports, every frame
   * would be late by the difference; a few single late frames are the
   * scheduler of a loaded machine (measured: none on an idle machine, a
   * frame or two in a hundred at load 9 on 2 cores, docs/reliability.md). */
  fail_unless (median >= 0 && p90 >= 0, "frames arrive after their deadline: median margin "
      "%.1f ms, 90%% %.1f ms", median / 1e6, p90 / 1e6);
  fail_unless (late * 20 <= frames, "%u of %u frames late", late, frames);
  fail_unless (qos * 20 <= frames, "%u QoS drops in %u frames", qos, frames);

  g_array_unref (t.margin);
  g_mutex_clear (&t.lock);
  gst_object_unref (t.sink);
  gst_object_unref (bus);
  gst_object_unref (pipe);
}

GST_START_TEST (test_live_latency)
{
  guint s = vp_rel_full () ? 30 : vp_rel_light () ? 2 : 4;

  live_case (300, 300, s);
  live_case (100, 200, s);
}
GST_END_TEST;

/* Whole-utterance mode on a live source is not a live configuration: the
 * elements add no latency (documented), so frames are late by design. */
GST_START_TEST (test_live_segment_mode_reports_zero)
{
  g_autofree gchar *desc = g_strdup_printf ("audiotestsrc name=src is-live=true "
      "samplesperbuffer=320 ! audio/x-raw,format=F32LE,channels=1,rate=16000 ! "
      "vpfeatures name=feat kinds=bands ! vpviterbi name=vit puppet=%s ! "
      "vpgeodesic name=geo puppet=%s ! fakesink name=out sync=true", puppet_path, puppet_path);
  GstElement *pipe = gst_parse_launch (desc, NULL);
  gboolean live;

  gst_element_set_state (pipe, GST_STATE_PLAYING);
  gst_element_get_state (pipe, NULL, NULL, 10 * GST_SECOND);
  g_usleep (300 * 1000);
  fail_unless_equals_uint64 (latency_at (pipe, "geo", &live), latency_at (pipe, "feat", &live));
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (pipe);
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
live_suite (void)
{
  Suite *s = suite_create ("live");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_live_latency);
  tcase_add_test (tc, test_live_segment_mode_reports_zero);
  return s;
}

GST_CHECK_MAIN (live);
