/* voicepuppet — C bridge to OpenCV: point trackers (pyramidal Lucas–Kanade
 * on the SSD of image patches, Brand 1999 §4.1 after Hager) and patch
 * correlation, for lib/face/vp-tracker.c. */
#pragma once

#include <glib.h>

#include "cv/vp-cv-detect.h"

G_BEGIN_DECLS

typedef struct {
  gint   window;      /* LK window side in pixels (odd); default 21 */
  gint   levels;      /* pyramid levels above full resolution; default 3 */
  gint   patch;       /* side of the patches compared by correlation (odd); default 15 */
  gint   iterations;  /* Gauss–Newton iterations per level; default 20 */
  double epsilon;     /* stop when a step is below this many pixels; default 0.01 */
  gboolean keep_previous;  /* keep the target before the current one, with its image
                            * derivatives, for vp_cv_flow_track_previous(); default FALSE */
} VpCvFlowParams;

void vp_cv_flow_params_init (VpCvFlowParams *params);

/* A tracking workspace: the target frame's pyramid and scratch images. */
typedef struct _VpCvFlow VpCvFlow;

VpCvFlow *vp_cv_flow_new (const VpCvFlowParams *params);
void      vp_cv_flow_free (VpCvFlow *flow);

/* Makes `to` the frame points are tracked into, restricted to roi (clipped
 * to the frame; NULL = all of it), and builds its pyramid. `to` must stay
 * alive and unchanged until the next call. */
gboolean vp_cv_flow_set_target (VpCvFlow *flow, const VpCvGray *to, const VpCvRect *roi,
                                GError **error);

/* Tracks n points from `from` into the target frame. pts_from are (x, y)
 * pixel coordinates in `from`; pts_to holds the initial guesses (target
 * frame coordinates) on entry and the tracked positions on exit. With warp
 * (a 2×3 row-major affine map from `from` to target coordinates), `from`
 * is first resampled by it, so the patches are matched after undoing that
 * global motion; without, the warp is the identity. status[i] is 1 where
 * the tracker converged inside the region, 0 where it was lost (pts_to[i]
 * then keeps the guess). ncc[i] (may be NULL) gets the normalised cross
 * correlation (−1…1) between the patch round the source point and the
 * patch round the tracked point, 0 when lost. */
gboolean vp_cv_flow_track (VpCvFlow *flow, const VpCvGray *from, const double *warp, guint n,
                           const float *pts_from, float *pts_to, guint8 *status, float *ncc,
                           GError **error);

/* Like vp_cv_flow_track() without a warp, from the frame that was the
 * target before the current one (the flow needs keep_previous): its
 * pyramid and derivatives, built then, are used again instead of being
 * built from the frame once more. pts_from are coordinates in that frame.
 * The caller knows whether that target is the frame it means (it set the
 * targets); FALSE with an error when there is none, or when its region
 * differs in size from the current one (LK needs the same size). */
gboolean vp_cv_flow_track_previous (VpCvFlow *flow, guint n, const float *pts_from, float *pts_to,
                                    guint8 *status, float *ncc, GError **error);

/* Like vp_cv_flow_track(), but `from` is resampled by a piecewise-affine
 * warp: each triangle of tri (n_tri × 3 point indices) carries src (points
 * in `from`) onto dst (the same points in target coordinates); pixels
 * outside every triangle, and inside triangles that fold over, follow the
 * affine `outside` (from → target). A point's patch is thus matched after
 * undoing the deformation of the mesh round it, not just the global
 * motion. The first n_track ≤ n points are tracked, starting at dst;
 * pts_to receives the results (pts_to may be dst). */
gboolean vp_cv_flow_track_mesh (VpCvFlow *flow, const VpCvGray *from, const double *outside,
                                guint n, const float *src, const float *dst, const guint *tri,
                                guint n_tri, guint n_track, float *pts_to, guint8 *status,
                                float *ncc, GError **error);

/* The ncc of the last track call (vp_cv_flow_track*(), as they would give
 * it), for a call made with ncc NULL: a caller that may track again
 * computes it only for the track it keeps. n: that call's number of
 * tracked points. Needs the source frame of that call alive, unchanged. */
gboolean vp_cv_flow_last_ncc (VpCvFlow *flow, guint n, float *ncc, GError **error);

/* Changes the LK window and pyramid levels used by later track calls; at
 * most those the flow was created with (its pyramids are built for them). */
void vp_cv_flow_set_window (VpCvFlow *flow, gint window, gint levels);

/* Delaunay triangulation of n points (2n values): writes at most max_tri
 * triangles (3 indices each) to tri, returns how many (−1 with error). */
gint vp_cv_triangulate (const float *pts, guint n, guint *tri, guint max_tri, GError **error);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvFlow, vp_cv_flow_free)

G_END_DECLS
