/* voicepuppet tests — shared helpers for element tests. */
#pragma once

#include <gst/gst.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>

#include "model/vp-puppet.h"
#include "model/vp-sample.h"
#include "vp-caps.h"

/* A private bus on a harnessed element so errors can be inspected. */
static inline GstBus *
vp_test_attach_bus (GstElement *element)
{
  GstBus *bus = gst_bus_new ();

  gst_element_set_bus (element, bus);
  return bus;
}

/* First error on the bus (NULL if none); *message gets its text. */
static inline GError *
vp_test_pop_error (GstBus *bus)
{
  GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  GError *err = NULL;

  if (msg == NULL)
    return NULL;
  gst_message_parse_error (msg, &err, NULL);
  gst_message_unref (msg);
  return err;
}

/* The error an element posts when it refuses caps_str on its sink pad
 * (NULL if none): factory with puppet=puppet, stream-start, caps. A sticky
 * caps event is stored even when refused, so the bus is what tells. */
static inline GError *
vp_test_caps_error (const gchar *factory, const gchar *puppet, const gchar *caps_str)
{
  GstElement *e = gst_element_factory_make (factory, NULL);
  GstHarness *h;
  GstBus *bus;
  GstCaps *caps = gst_caps_from_string (caps_str);
  GError *err;

  g_object_set (e, "puppet", puppet, NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_play (h);
  gst_harness_push_event (h, gst_event_new_stream_start ("test"));
  gst_harness_push_event (h, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  err = vp_test_pop_error (bus);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
  return err;
}

/* Pushes T frames (one buffer each, timestamped) of dims floats. */
static inline GstFlowReturn
vp_test_push_frames (GstHarness *h, const float *frames, guint T, guint dims, gint fps_n,
    gint fps_d)
{
  GstFlowReturn ret = GST_FLOW_OK;

  for (guint t = 0; t < T && ret == GST_FLOW_OK; t++) {
    GstBuffer *buf = gst_buffer_new_memdup (frames + (gsize) t * dims, sizeof (float) * dims);

    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, fps_n, fps_d);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (t, fps_n, fps_d);
    GST_BUFFER_OFFSET (buf) = t;
    ret = gst_harness_push (h, buf);
  }
  return ret;
}

/* Pulls every buffer the harness holds into a new GPtrArray (owns them). */
static inline GPtrArray *
vp_test_pull_all (GstHarness *h)
{
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
  GstBuffer *buf;

  while ((buf = gst_harness_try_pull (h)) != NULL)
    g_ptr_array_add (out, buf);
  return out;
}

static inline guint32
vp_test_buffer_state (GstBuffer *buf, guint part)
{
  guint32 s = G_MAXUINT32;

  gst_buffer_extract (buf, part * sizeof (guint32), &s, sizeof (s));
  return s;
}
