/* voicepuppet reliability — the soak run shared by tests/reliability/test-memory.c
 * (minutes) and tests/bench/bench-soak.c (an hour): test audio pushed through
 * appsrc ! vpfeatures kinds=bands ! vpviterbi ! vpgeodesic ! fakesink as
 * fast as the pipeline takes it (appsrc blocks when its queue is full), with
 * the process's resident memory sampled as the audio goes in. */
#pragma once

#include <gst/gst.h>
#include <gst/app/gstappsrc.h>

#include "vp-rel-data.h"

typedef struct {
  double  audio_s;     /* audio pushed so far, seconds */
  double  wall_s;      /* since the start */
  gsize   rss_kib;     /* resident set size */
  guint64 frames;      /* face frames out */
} VpSoakSample;

typedef struct {
  GMutex  lock;
  guint64 frames;
} VpSoakCount;

static inline void
vp_soak_handoff (GstElement *sink, GstBuffer *buf, GstPad *pad, gpointer data)
{
  VpSoakCount *c = data;

  g_mutex_lock (&c->lock);
  c->frames++;
  g_mutex_unlock (&c->lock);
}

static inline guint64
vp_soak_frames (VpSoakCount *c)
{
  guint64 n;

  g_mutex_lock (&c->lock);
  n = c->frames;
  g_mutex_unlock (&c->lock);
  return n;
}

/* The usual chain for puppet, with extra vpviterbi / vpgeodesic properties. */
static inline gchar *
vp_rel_soak_chain (const gchar *puppet, const gchar *viterbi_props, const gchar *geodesic_props)
{
  return g_strdup_printf ("vpfeatures kinds=bands ! vpviterbi puppet=%s %s ! "
      "vpgeodesic puppet=%s %s", puppet, viterbi_props, puppet, geodesic_props);
}

/* Pushes `seconds` of test audio (with pauses or continuous) through
 * `appsrc ! chain ! fakesink` and samples RSS every `every_s` seconds of
 * audio. Returns the samples (the last one after EOS) or NULL with *error
 * set to the pipeline's error message. */
static inline GArray *
vp_rel_soak (const gchar *chain, gboolean pauses, double seconds, double every_s, gchar **error)
{
  gchar *desc = g_strdup_printf ("appsrc name=src format=time block=true max-bytes=128000 "
      "caps=audio/x-raw,format=F32LE,layout=interleaved,channels=1,rate=16000 ! %s ! "
      "fakesink name=out sync=false signal-handoffs=true", chain);
  GError *perr = NULL;
  GstElement *pipe = gst_parse_launch (desc, &perr), *src, *sink;
  GArray *samples = g_array_new (FALSE, FALSE, sizeof (VpSoakSample));
  const gsize chunk = VP_REL_RATE / 10;                   /* 100 ms */
  guint64 total = (guint64) (seconds * VP_REL_RATE), pos = 0;
  guint64 every = (guint64) (every_s * VP_REL_RATE), next = 0;
  gint64 t0 = g_get_monotonic_time ();
  VpSoakCount count;
  GstBus *bus;
  GstMessage *msg = NULL;

  g_free (desc);
  if (pipe == NULL) {
    *error = g_strdup (perr ? perr->message : "no pipeline");
    g_clear_error (&perr);
    g_array_unref (samples);
    return NULL;
  }
  g_mutex_init (&count.lock);
  count.frames = 0;
  src = gst_bin_get_by_name (GST_BIN (pipe), "src");
  sink = gst_bin_get_by_name (GST_BIN (pipe), "out");
  g_signal_connect (sink, "handoff", G_CALLBACK (vp_soak_handoff), &count);
  bus = gst_element_get_bus (pipe);
  gst_element_set_state (pipe, GST_STATE_PLAYING);

  while (pos < total) {
    gsize n = (gsize) MIN (chunk, total - pos);
    GstBuffer *b = gst_buffer_new_allocate (NULL, n * sizeof (float), NULL);
    GstMapInfo m;

    if (pos >= next) {
      VpSoakSample s = { pos / (double) VP_REL_RATE, (g_get_monotonic_time () - t0) / 1e6,
        vp_rel_rss_kib (), vp_soak_frames (&count) };

      g_array_append_val (samples, s);
      next += every;
      /* an error stops the run */
      if ((msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR)) != NULL)
        break;
    }
    gst_buffer_map (b, &m, GST_MAP_WRITE);
    vp_rel_audio (pos, n, pauses, (float *) m.data);
    gst_buffer_unmap (b, &m);
    GST_BUFFER_PTS (b) = gst_util_uint64_scale (pos, GST_SECOND, VP_REL_RATE);
    GST_BUFFER_DURATION (b) = gst_util_uint64_scale (n, GST_SECOND, VP_REL_RATE);
    if (gst_app_src_push_buffer (GST_APP_SRC (src), b) != GST_FLOW_OK)
      break;
    pos += n;
  }
  if (msg == NULL) {
    gst_app_src_end_of_stream (GST_APP_SRC (src));
    msg = gst_bus_timed_pop_filtered (bus, 600 * GST_SECOND, GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  }
  if (msg == NULL || GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    GError *err = NULL;

    if (msg != NULL)
      gst_message_parse_error (msg, &err, NULL);
    *error = g_strdup (err ? err->message : "no EOS after 600 s");
    g_clear_error (&err);
    g_array_unref (samples);
    samples = NULL;
  } else {
    VpSoakSample s = { pos / (double) VP_REL_RATE, (g_get_monotonic_time () - t0) / 1e6,
      vp_rel_rss_kib (), vp_soak_frames (&count) };

    g_array_append_val (samples, s);
  }
  if (msg != NULL)
    gst_message_unref (msg);
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (src);
  gst_object_unref (sink);
  gst_object_unref (pipe);
  g_mutex_clear (&count.lock);
  return samples;
}

/* Growth of RSS from the sample at `from` (fraction of the run, after the
 * warm-up) to the end, KiB; and the largest RSS seen. */
static inline gssize
vp_soak_growth_kib (GArray *s, double from, gsize *peak)
{
  guint i0 = (guint) (from * (s->len - 1));
  gsize lo = g_array_index (s, VpSoakSample, i0).rss_kib;
  gsize hi = 0;

  for (guint i = 0; i < s->len; i++)
    hi = MAX (hi, g_array_index (s, VpSoakSample, i).rss_kib);
  if (peak)
    *peak = hi;
  return (gssize) g_array_index (s, VpSoakSample, s->len - 1).rss_kib - (gssize) lo;
}
