/* voicepuppet — C bridge to OpenCV: pyramidal Lucas–Kanade point trackers
 * and patch correlation. */
#include "vp-cv-track.h"

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "vp-cv-track-internal.hpp"

extern "C" void
vp_cv_flow_params_init (VpCvFlowParams *params)
{
  params->window = 21;
  params->levels = 3;
  params->patch = 15;
  params->iterations = 20;
  params->epsilon = 0.01;
}

struct _VpCvFlow {
  VpCvFlowParams p;
  const VpCvGray *target = NULL;
  cv::Rect roi;
  std::vector<cv::Mat> pyramid;
  cv::Mat warped, patch_a, patch_b;
  std::vector<cv::Point2f> a, b;
  std::vector<uchar> status;
  std::vector<float> err;
};

extern "C" VpCvFlow *
vp_cv_flow_new (const VpCvFlowParams *params)
{
  VpCvFlow *flow;

  try {
    flow = new _VpCvFlow ();
  } catch (...) {
    return NULL;
  }
  if (params)
    flow->p = *params;
  else
    vp_cv_flow_params_init (&flow->p);
  flow->p.window = MAX (flow->p.window | 1, 5);
  flow->p.patch = MAX (flow->p.patch | 1, 3);
  flow->p.levels = CLAMP (flow->p.levels, 0, 8);
  flow->p.iterations = MAX (flow->p.iterations, 1);
  return flow;
}

extern "C" void
vp_cv_flow_free (VpCvFlow *flow)
{
  delete flow;
}

extern "C" gboolean
vp_cv_flow_set_target (VpCvFlow *flow, const VpCvGray *to, const VpCvRect *roi, GError **error)
{
  g_return_val_if_fail (flow != NULL && to != NULL, FALSE);
  flow->target = NULL;
  VP_CV_TRY (error, FALSE, "building an image pyramid",
    cv::Rect r = roi ? vp_cv_clip_rect (to->mat, roi->x, roi->y, roi->width, roi->height)
        : cv::Rect (0, 0, to->mat.cols, to->mat.rows);

    if (r.width < flow->p.window || r.height < flow->p.window) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the tracking region (%d×%d) is smaller than the tracker window", r.width, r.height);
      return FALSE;
    }
    flow->roi = r;
    cv::buildOpticalFlowPyramid (to->mat (r), flow->pyramid,
        cv::Size (flow->p.window, flow->p.window), flow->p.levels, false);
    flow->target = to;
  )
  return TRUE;
}

/* Normalised cross-correlation of two float patches; 0 if either is flat. */
static float
ncc_of (const cv::Mat &a, const cv::Mat &b)
{
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, n = (double) a.total (), va, vb;

  for (int y = 0; y < a.rows; y++) {
    const float *pa = a.ptr<float> (y), *pb = b.ptr<float> (y);

    for (int x = 0; x < a.cols; x++) {
      sa += pa[x];
      sb += pb[x];
      saa += (double) pa[x] * pa[x];
      sbb += (double) pb[x] * pb[x];
      sab += (double) pa[x] * pb[x];
    }
  }
  va = saa - sa * sa / n;
  vb = sbb - sb * sb / n;
  /* below ~1 grey level of contrast there is nothing to correlate */
  if (va < n || vb < n)
    return 0.f;
  return (float) ((sab - sa * sb / n) / std::sqrt (va * vb));
}

extern "C" gboolean
vp_cv_flow_track (VpCvFlow *flow, const VpCvGray *from, const double *warp, guint n,
    const float *pts_from, float *pts_to, guint8 *status, float *ncc, GError **error)
{
  g_return_val_if_fail (flow != NULL && from != NULL, FALSE);
  if (flow->target == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no target frame to track into");
    return FALSE;
  }
  if (n == 0)
    return TRUE;
  VP_CV_TRY (error, FALSE, "tracking points",
    const cv::Rect r = flow->roi;
    const float ox = (float) r.x, oy = (float) r.y;
    const int half = flow->p.patch / 2;
    cv::Mat src;

    if (warp) {
      cv::Matx23d m (warp[0], warp[1], warp[2] - r.x, warp[3], warp[4], warp[5] - r.y);

      cv::warpAffine (from->mat, flow->warped, m, r.size (), cv::INTER_LINEAR,
          cv::BORDER_REPLICATE);
      src = flow->warped;
    } else {
      if (from->mat.size () != flow->target->mat.size ()) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "the frames to track between differ in size (%d×%d, %d×%d)", from->mat.cols,
            from->mat.rows, flow->target->mat.cols, flow->target->mat.rows);
        return FALSE;
      }
      src = from->mat (r);
    }
    flow->a.resize (n);
    flow->b.resize (n);
    for (guint i = 0; i < n; i++) {
      float x = pts_from[2 * i], y = pts_from[2 * i + 1];

      if (warp) {
        flow->a[i].x = (float) (warp[0] * x + warp[1] * y + warp[2]) - ox;
        flow->a[i].y = (float) (warp[3] * x + warp[4] * y + warp[5]) - oy;
      } else {
        flow->a[i].x = x - ox;
        flow->a[i].y = y - oy;
      }
      flow->b[i].x = pts_to[2 * i] - ox;
      flow->b[i].y = pts_to[2 * i + 1] - oy;
    }
    cv::calcOpticalFlowPyrLK (src, flow->pyramid, flow->a, flow->b, flow->status, flow->err,
        cv::Size (flow->p.window, flow->p.window), flow->p.levels,
        cv::TermCriteria (cv::TermCriteria::COUNT | cv::TermCriteria::EPS, flow->p.iterations,
            flow->p.epsilon),
        cv::OPTFLOW_USE_INITIAL_FLOW, 1e-4);
    for (guint i = 0; i < n; i++) {
      const cv::Point2f &q = flow->b[i];
      bool ok = flow->status[i] && std::isfinite (q.x) && std::isfinite (q.y)
          && q.x >= half && q.y >= half && q.x < r.width - half && q.y < r.height - half;

      status[i] = ok ? 1 : 0;
      if (ok) {
        pts_to[2 * i] = q.x + ox;
        pts_to[2 * i + 1] = q.y + oy;
      }
      if (ncc == NULL)
        continue;
      ncc[i] = 0.f;
      if (!ok)
        continue;
      cv::getRectSubPix (src, cv::Size (flow->p.patch, flow->p.patch), flow->a[i], flow->patch_a,
          CV_32F);
      cv::getRectSubPix (flow->pyramid[0], cv::Size (flow->p.patch, flow->p.patch), q,
          flow->patch_b, CV_32F);
      ncc[i] = ncc_of (flow->patch_a, flow->patch_b);
    }
  )
  return TRUE;
}
