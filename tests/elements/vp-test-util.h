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
