/* voicepuppet — facetrack: video → facial landmarks, head pose separated. */
#pragma once

#include <gst/gst.h>
#include <gst/base/gstflowcombiner.h>
#include <gst/video/video.h>

#include "face/vp-tracker.h"
#include "vp-caps.h"

G_BEGIN_DECLS

#define GST_TYPE_FACE_TRACK (gst_face_track_get_type ())
G_DECLARE_FINAL_TYPE (GstFaceTrack, gst_face_track, GST, FACE_TRACK, GstElement)

struct _GstFaceTrack {
  GstElement parent;

  GstPad *sinkpad, *srcpad;
  GstPad *facepad;            /* request pad, under the object lock */
  GstFlowCombiner *combiner;  /* src and face flows, under the stream lock */

  /* properties, under the object lock */
  gchar   *cascade;
  gchar   *predictor;
  gchar   *init_points;
  gchar   *layout;
  gint     face_index;
  gint     min_face_size;
  gdouble  min_confidence;
  guint    max_zoom;
  gboolean refine;
  gboolean draw;
  gboolean post_messages;

  /* streaming state, under the stream lock */
  VpTracker    *tracker;
  VpCvShapeModel *shape_model; /* shared by the elements of the process (READY and up) */
  gchar        *layout_name;  /* what the face caps say */
  gdouble      *init_xy;      /* the init-points (pixels), checked against the first frame size */
  guint         n_init;
  gboolean      init_checked;
  GstCaps      *refused_caps; /* vp_caps_note: refused once, not reported again */
  GstVideoInfo  vinfo;
  gboolean      negotiated;
  VpFaceInfo    face_info;
  GstSegment    segment;
  gchar        *stream_id;
  gboolean      face_need_start, face_need_caps, face_need_segment;
  guint64       frame_index;
  gboolean      warned_draw, warned_track, warned_rate;
  gfloat       *points_f, *image_f;
  guint8       *face_payload;
};

GST_ELEMENT_REGISTER_DECLARE (facetrack);

G_END_DECLS
