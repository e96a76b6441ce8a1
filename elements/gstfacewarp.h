/* voicepuppet — facewarp: animate a portrait, or re-animate a face in
 * video, from synthesized face motion. */
#pragma once

#include <gst/gst.h>
#include <gst/base/gstaggregator.h>
#include <gst/video/video.h>

#include "cv/vp-cv-image.h"
#include "face/vp-mesh.h"
#include "face/vp-mouth.h"
#include "face/vp-retarget.h"
#include "face/vp-warp.h"
#include "model/vp-puppet.h"
#include "vp-caps.h"

G_BEGIN_DECLS

typedef enum {
  GST_FACE_WARP_REGIONS_AUTO,    /* still: face; video: lower */
  GST_FACE_WARP_REGIONS_MOUTH,
  GST_FACE_WARP_REGIONS_LOWER,
  GST_FACE_WARP_REGIONS_FACE,
} GstFaceWarpRegions;

#define GST_TYPE_FACE_WARP_REGIONS (gst_face_warp_regions_get_type ())
GType gst_face_warp_regions_get_type (void);

#define GST_TYPE_FACE_WARP (gst_face_warp_get_type ())
G_DECLARE_FINAL_TYPE (GstFaceWarp, gst_face_warp, GST, FACE_WARP, GstAggregator)

struct _GstFaceWarp {
  GstAggregator parent;

  GstAggregatorPad *face_pad;
  GstAggregatorPad *video_pad;     /* request pad, NULL in still mode (object lock) */

  /* properties, under the object lock */
  gchar   *image_location;
  gchar   *points_location;
  gchar   *puppet_location;
  gchar   *cascade;
  gchar   *predictor;
  GstFaceWarpRegions regions;
  gdouble  exaggeration;
  gboolean region_scale;
  gboolean head_motion;
  gboolean mouth_interior;
  gboolean teeth;
  gboolean eyelids;
  gboolean show_mesh;

  /* READY and up */
  VpPuppet    *puppet;             /* NULL: the layout's canonical mean face */
  VpRgbaImage *image;              /* the portrait (still mode) */
  double       image_points[2 * VP_MESH_N_LANDMARKS];
  VpMesh      *image_mesh;

  /* streaming state, under the aggregator's stream lock */
  VpFaceInfo   face_info;
  gboolean     have_face_caps;
  VpRetarget  *retarget;
  gboolean     video_mode;         /* negotiated for the video pad */
  GstVideoInfo out_info;
  gboolean     have_out_info;
  GstCaps     *refused_caps[2];    /* [face, video]: vp_caps_note, refused once and said once */
  GstBuffer   *source;             /* the portrait in the output format, image size */
  GstVideoInfo source_info;
  gint         video_fps_n, video_fps_d;

  /* the current pose (last face frame) */
  gfloat      *pose_points;        /* 2 × n_points; NULL until a face frame arrived */
  gfloat       pose_head[4];
  gfloat       pose_confidence;
  gboolean     have_pose;
  guint        face_sub;           /* frames of the peeked face buffer already used */
  GstClockTime face_end;           /* video mode: running time where the face data used ends */
  guint64      n_out;
  GstClockTime next_pts;           /* still mode: for face buffers without timestamps */
  gboolean     warned_points;      /* video mode: told once that meta lacks 68 points */
  gboolean     warned_image;       /* video mode: told once that image is ignored */

  /* scratch */
  double      *dst;                /* 2 × mesh vertices */
  gsize        dst_len;
};

GST_ELEMENT_REGISTER_DECLARE (facewarp);

G_END_DECLS
