/* voicepuppet — the per-frame landmark metadata facetrack attaches to video
 * buffers (a GstCustomMeta named "VpFaceMeta" carrying a GstStructure
 * "vp-face"), read by facewarp in dubbing mode and by applications. */
#pragma once

#include <gst/gst.h>

#include "vp-caps.h"

G_BEGIN_DECLS

#define VP_FACE_META_NAME "VpFaceMeta"

typedef struct {
  gint         n_points;
  const gchar *layout;          /* owned by the meta */
  VpFaceHeader header;          /* flags, confidence, pose (tx, ty in pixels) */
  const gfloat *points;         /* 2 × n_points, normalised face frame (pose removed) */
  const gfloat *image_points;   /* 2 × n_points, pixel coordinates in this frame */
  gint box_x, box_y, box_w, box_h;  /* face box in pixels (0 size when not found) */
} VpFaceMetaInfo;

/* Registers the custom meta (idempotent; call from plugin/element init). */
void vp_face_meta_register (void);

/* Attaches (or replaces) the face meta on a writable buffer; copies everything. */
void vp_face_meta_set (GstBuffer *buffer, const VpFaceMetaInfo *info);

/* Reads the face meta; pointers stay valid while the buffer is alive and
 * unmodified. FALSE when the buffer has none. */
gboolean vp_face_meta_get (GstBuffer *buffer, VpFaceMetaInfo *info);

G_END_DECLS
