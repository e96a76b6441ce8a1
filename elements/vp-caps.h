/* voicepuppet — the custom media types and their payloads (docs/caps.md).
 *
 * Like GstAudioInfo/GstVideoInfo: parse caps into an info struct with
 * *_from_caps(), build caps with *_to_caps(). One buffer carries one frame,
 * with PTS, DURATION and OFFSET (frame index) set. */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define VP_FEATURES_MEDIA_TYPE "application/x-vp-features"
#define VP_STATES_MEDIA_TYPE   "application/x-vp-states"
#define VP_FACE_MEDIA_TYPE     "application/x-vp-face"

/* Template caps strings (all fields free). */
#define VP_FEATURES_CAPS_ANY VP_FEATURES_MEDIA_TYPE ", format=(string)F32LE, " \
  "n-dims=(int)[1,4096], framerate=(fraction)[1/1,1000/1]"
#define VP_STATES_CAPS_ANY VP_STATES_MEDIA_TYPE ", n-states=(int)[1,65535], " \
  "framerate=(fraction)[1/1,1000/1]"
#define VP_FACE_CAPS_ANY VP_FACE_MEDIA_TYPE ", format=(string)F32LE, " \
  "n-points=(int)[1,1024], framerate=(fraction)[1/1,1000/1]"

/* ---- application/x-vp-features: n-dims float32 per frame ---------------- */
typedef struct {
  gint   n_dims;
  gint   fps_n, fps_d;
  gchar *kinds;          /* optional comma-separated feature groups, NULL if absent */
} VpFeaturesInfo;

void vp_features_info_init (VpFeaturesInfo *info);
void vp_features_info_clear (VpFeaturesInfo *info);
/* FALSE if caps are not fixed x-vp-features caps with valid fields. */
gboolean vp_features_info_from_caps (VpFeaturesInfo *info, const GstCaps *caps);
GstCaps *vp_features_info_to_caps (const VpFeaturesInfo *info);
#define VP_FEATURES_INFO_FRAME_SIZE(info) ((gsize) (info)->n_dims * sizeof (gfloat))

/* ---- application/x-vp-states: u32 state per part [+ f32 posteriors] [+ f32 guide] */
typedef struct {
  gint     n_states;     /* total states (over all parts) */
  gint     n_parts;      /* state indices per frame; field "n-parts", default 1 */
  gboolean posteriors;   /* payload also carries n_states f32 posteriors */
  gint     guide;        /* then this many f32 guide targets (the puppet's voice network's
                            prediction of the face coefficients); field "guide", default 0 */
  gint     fps_n, fps_d;
} VpStatesInfo;

void vp_states_info_init (VpStatesInfo *info);
gboolean vp_states_info_from_caps (VpStatesInfo *info, const GstCaps *caps);
GstCaps *vp_states_info_to_caps (const VpStatesInfo *info);
gsize vp_states_info_frame_size (const VpStatesInfo *info);

/* ---- application/x-vp-face: header + n-points (x, y) float32 ----------- */
typedef enum {
  VP_FACE_FLAG_FOUND     = 1 << 0,  /* a face is present */
  VP_FACE_FLAG_TRACKED   = 1 << 1,  /* points come from tracking video */
  VP_FACE_FLAG_PREDICTED = 1 << 2,  /* points were synthesised from audio */
} VpFaceFlags;

/* Payload layout, little-endian, all 4-byte fields. */
typedef struct {
  guint32 flags;        /* VpFaceFlags */
  gfloat  confidence;   /* 0..1 */
  gfloat  tx, ty;       /* head pose: translation (pixels, or 0 when synthesised) */
  gfloat  scale;        /* head pose: scale (1 when synthesised) */
  gfloat  rotation;     /* head pose: rotation, radians */
  /* followed by n_points × (x, y) gfloat in the normalised face frame */
} VpFaceHeader;

typedef struct {
  gint   n_points;
  gint   fps_n, fps_d;
  gchar *layout;        /* e.g. "ibug68", or a subset name */
} VpFaceInfo;

void vp_face_info_init (VpFaceInfo *info);
void vp_face_info_clear (VpFaceInfo *info);
gboolean vp_face_info_from_caps (VpFaceInfo *info, const GstCaps *caps);
GstCaps *vp_face_info_to_caps (const VpFaceInfo *info);
#define VP_FACE_INFO_FRAME_SIZE(info) (sizeof (VpFaceHeader) + (gsize) (info)->n_points * 2 * sizeof (gfloat))

/* Timestamps for frame index n at fps (n · fps_d / fps_n seconds). */
GstClockTime vp_frame_to_time (guint64 n, gint fps_n, gint fps_d);
GstClockTime vp_frame_duration (guint64 n, gint fps_n, gint fps_d);

G_END_DECLS
