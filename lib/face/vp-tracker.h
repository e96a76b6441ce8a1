/* voicepuppet — the facial landmark tracker (Brand 1999 §4.1, DESIGN §6).
 *
 * Finds a face (OpenCV cascade detection), initialises its landmarks
 * (dlib's 68-point shape predictor, or points given for the first frame),
 * then tracks them the paper's way: a mesh of SSD / pyramidal Lucas–Kanade
 * point trackers joined by springs whose rest lengths and stiffnesses are
 * estimated from the sequence and re-estimated (vp-springs.h). Each frame:
 *
 *  1. every point is tracked from the previous frame (prediction);
 *  2. the global head motion since the keyframe is fitted to those tracks
 *     (a robust similarity), the keyframe is warped by it, and every point
 *     is tracked again against the warped keyframe — Hager's SSD tracking
 *     with a motion model: no drift while the face stays like its
 *     keyframe; a point whose patch no longer correlates loses weight;
 *  3. the shape predictor, seeded with the box the tracked points imply
 *     (rotated boxes are handled), adds a weak, drift-free measurement
 *     calibrated against the tracker at each keyframe;
 *  4. the spring mesh is relaxed against those measurements, with points
 *     far from their springs' prediction down-weighted (a slipping tracker
 *     is pulled back by its neighbours);
 *  5. confidence combines patch correlation and the predictor's agreement;
 *     below min_confidence the face is searched again, first round the
 *     last position, then in the whole frame; the keyframe is renewed when
 *     the face has turned, scaled or changed too much.
 *
 * The head pose (vp-shape.h) is the similarity to the layout's mean shape;
 * the output points are the normalised shape. Every frame size works (a
 * new size restarts); rows may be padded. No GStreamer here. */
#pragma once

#include <glib.h>

#include "cv/vp-cv-detect.h"
#include "cv/vp-cv-landmarks.h"
#include "face/vp-shape.h"

G_BEGIN_DECLS

typedef struct {
  const char   *cascade;        /* OpenCV cascade file; NULL: no detection */
  const char   *predictor;      /* dlib shape predictor file; NULL: none */
  /* An already loaded predictor (the tracker takes a reference), used
   * instead of loading the predictor file: several trackers share one. */
  VpCvShapeModel *shape_model;
  /* Points for the first frame (pixels), NULL to detect. With iBUG ids
   * (below) the file holds either all 68 points or exactly the layout's. */
  const double *init_points;
  guint         n_init_points;
  /* iBUG 68 numbers of the output points (the layout), NULL for all 68;
   * custom_points ignores them: the points are init_points' own (faces or
   * creatures the predictor does not know), and all are output. */
  const guint  *ids;
  guint         n_ids;
  gboolean      custom_points;
  gint          face_index;     /* -1: the largest face; k ≥ 0: the k-th from the left */
  gint          min_face_size;  /* pixels; 0: 1/12 of the shorter side (at least 24) */
  double        min_confidence; /* re-detect below this, 0…1 */
  gboolean      use_predictor;  /* combine the predictor while tracking (if loaded) */
  guint         detect_interval;/* while no face is found, detect on every n-th frame */
  /* Faces with fewer than about 40 px between the outer eye corners are
   * tracked on the frame enlarged up to this many times (0:
   * VP_TRACKER_MAX_ZOOM; 1: never); the zoom is chosen whenever a face is
   * found and at keyframes its scale brings. Custom points are not zoomed. */
  guint         max_zoom;
} VpTrackerConfig;

#define VP_TRACKER_MAX_ZOOM 3

/* Defaults: largest face, min_confidence 0.4, predictor on, detect every frame. */
void vp_tracker_config_init (VpTrackerConfig *config);

typedef enum {
  VP_TRACK_FOUND      = 1 << 0,  /* a face is present and its points are valid */
  VP_TRACK_TRACKED    = 1 << 1,  /* points followed from the previous frame */
  VP_TRACK_DETECTED   = 1 << 2,  /* the face was (re)initialised on this frame */
  VP_TRACK_NEW_KEY    = 1 << 3,  /* this frame became the keyframe */
} VpTrackFlags;

typedef struct {
  guint          flags;          /* VpTrackFlags */
  double         confidence;     /* 0…1 */
  VpPose         pose;           /* of the output points (0 / identity if not found) */
  guint          n_points;       /* output points */
  const double  *points;         /* 2 × n_points, normalised face frame */
  const double  *image_points;   /* 2 × n_points, pixels */
  VpCvRect       box;            /* bounding box of all tracked points (0 size if not found) */
  gint           n_faces;        /* faces the detector saw, when it ran on this frame; else −1 */
} VpTrackResult;

typedef struct _VpTracker VpTracker;

/* Loads the cascade and the predictor (unless shape_model is given); errors
 * name the file that failed. At
 * least one way to find points (predictor, or init_points) is needed. */
VpTracker *vp_tracker_new (const VpTrackerConfig *config, GError **error);
void       vp_tracker_free (VpTracker *tracker);

/* Forgets the face (the next frame detects again, or uses init_points
 * again) and the spring statistics. */
void vp_tracker_reset (VpTracker *tracker);

/* Processes one frame. result's arrays belong to the tracker and stay
 * valid until the next call. FALSE only for errors (the frame is then
 * skipped); a frame without a face is success with FOUND cleared. */
gboolean vp_tracker_process (VpTracker *tracker, const VpCvView *frame, VpTrackResult *result,
                             GError **error);

/* Number of output points, and the normalised mean shape they are aligned
 * to for the pose (2 × n values). */
guint         vp_tracker_n_points (const VpTracker *tracker);
const double *vp_tracker_mean_shape (const VpTracker *tracker);

/* The spring mesh, for drawing: pairs of indices into all_points. */
guint         vp_tracker_n_all_points (const VpTracker *tracker);
const double *vp_tracker_all_points (const VpTracker *tracker);
/* How many times the frames are enlarged for the face now tracked (1: not). */
gint          vp_tracker_zoom (const VpTracker *tracker);
guint         vp_tracker_mesh (const VpTracker *tracker, const guint **pairs);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpTracker, vp_tracker_free)

G_END_DECLS
