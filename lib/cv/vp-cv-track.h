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

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvFlow, vp_cv_flow_free)

G_END_DECLS
