/* voicepuppet — C bridge to OpenCV: pyramidal Lucas–Kanade point trackers
 * and patch correlation. */
#include "vp-cv-track.h"

#include <algorithm>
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
  params->keep_previous = FALSE;
}

struct _VpCvFlow {
  VpCvFlowParams p;
  int build_window, build_levels;     /* what the pyramids are built for */
  const VpCvGray *target = NULL;
  cv::Rect roi, prev_roi;
  std::vector<cv::Mat> pyramid, prev_pyramid;  /* with derivatives when keep_previous */
  bool have_prev = false;
  cv::Mat warped, patch_a, patch_b, map;
  std::vector<cv::Point2f> a, b;
  std::vector<uchar> status, ok;
  std::vector<float> err;
  cv::Mat last_src0;                  /* the last track's source image (full resolution) */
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
  flow->build_window = flow->p.window;
  flow->build_levels = flow->p.levels;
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
  if (flow->p.keep_previous && flow->target != NULL) {
    std::swap (flow->pyramid, flow->prev_pyramid);
    flow->prev_roi = flow->roi;
    flow->have_prev = true;
  } else {
    flow->have_prev = false;
  }
  flow->target = NULL;
  VP_CV_TRY (error, FALSE, "building an image pyramid",
    cv::Rect r = roi ? vp_cv_clip_rect (to->mat, roi->x, roi->y, roi->width, roi->height)
        : cv::Rect (0, 0, to->mat.cols, to->mat.rows);

    if (r.width < flow->build_window || r.height < flow->build_window) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the tracking region (%d×%d) is smaller than the tracker window", r.width, r.height);
      return FALSE;
    }
    flow->roi = r;
    vp_cv_serial ([&] {
      cv::buildOpticalFlowPyramid (to->mat (r), flow->pyramid,
          cv::Size (flow->build_window, flow->build_window), flow->build_levels,
          flow->p.keep_previous != FALSE);
    });
    flow->target = to;
  )
  return TRUE;
}

extern "C" void
vp_cv_flow_set_window (VpCvFlow *flow, gint window, gint levels)
{
  flow->p.window = CLAMP (window | 1, 5, flow->build_window);
  flow->p.levels = CLAMP (levels, 0, flow->build_levels);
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

/* The correlation of the patches round the last track's points (a, in
 * last_src0) and its results (b, in the target), for the points it kept. */
static void
patch_ncc (VpCvFlow *flow, guint n, float *ncc)
{
  for (guint i = 0; i < n; i++) {
    ncc[i] = 0.f;
    if (i >= flow->ok.size () || !flow->ok[i])
      continue;
    cv::getRectSubPix (flow->last_src0, cv::Size (flow->p.patch, flow->p.patch), flow->a[i],
        flow->patch_a, CV_32F);
    cv::getRectSubPix (flow->pyramid[0], cv::Size (flow->p.patch, flow->p.patch), flow->b[i],
        flow->patch_b, CV_32F);
    ncc[i] = ncc_of (flow->patch_a, flow->patch_b);
  }
}

/* LK from `src` (an image, or a pyramid as buildOpticalFlowPyramid makes
 * it; points a in its coordinates) into the target; results (frame
 * coordinates) into pts_to, status and ncc. src0 is src's full-resolution
 * image. */
static void
track_region (VpCvFlow *flow, cv::InputArray src, const cv::Mat &src0, guint n, float *pts_to,
    guint8 *status, float *ncc)
{
  const cv::Rect r = flow->roi;
  const float ox = (float) r.x, oy = (float) r.y;
  const int half = flow->p.patch / 2;

  vp_cv_serial ([&] {
    cv::calcOpticalFlowPyrLK (src, flow->pyramid, flow->a, flow->b, flow->status, flow->err,
        cv::Size (flow->p.window, flow->p.window), flow->p.levels,
        cv::TermCriteria (cv::TermCriteria::COUNT | cv::TermCriteria::EPS, flow->p.iterations,
            flow->p.epsilon),
        cv::OPTFLOW_USE_INITIAL_FLOW, 1e-4);
  });
  flow->ok.resize (n);
  for (guint i = 0; i < n; i++) {
    const cv::Point2f &q = flow->b[i];
    bool ok = flow->status[i] && std::isfinite (q.x) && std::isfinite (q.y)
        && q.x >= half && q.y >= half && q.x < r.width - half && q.y < r.height - half;

    status[i] = flow->ok[i] = ok ? 1 : 0;
    if (ok) {
      pts_to[2 * i] = q.x + ox;
      pts_to[2 * i + 1] = q.y + oy;
    }
  }
  flow->last_src0 = src0;
  if (ncc)
    patch_ncc (flow, n, ncc);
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
    cv::Mat src;

    if (warp) {
      cv::Matx23d m (warp[0], warp[1], warp[2] - r.x, warp[3], warp[4], warp[5] - r.y);

      vp_cv_serial ([&] {
        cv::warpAffine (from->mat, flow->warped, m, r.size (), cv::INTER_LINEAR,
            cv::BORDER_REPLICATE);
      });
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
    track_region (flow, src, src, n, pts_to, status, ncc);
  )
  return TRUE;
}

extern "C" gboolean
vp_cv_flow_last_ncc (VpCvFlow *flow, guint n, float *ncc, GError **error)
{
  g_return_val_if_fail (flow != NULL && ncc != NULL, FALSE);
  if (flow->target == NULL || flow->last_src0.empty ()) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no track to correlate the patches of");
    return FALSE;
  }
  VP_CV_TRY (error, FALSE, "correlating patches",
    patch_ncc (flow, std::min ((size_t) n, flow->a.size ()), ncc);
    for (guint i = (guint) std::min ((size_t) n, flow->a.size ()); i < n; i++)
      ncc[i] = 0.f;
  )
  return TRUE;
}

extern "C" gboolean
vp_cv_flow_track_previous (VpCvFlow *flow, guint n, const float *pts_from, float *pts_to,
    guint8 *status, float *ncc, GError **error)
{
  g_return_val_if_fail (flow != NULL, FALSE);
  if (flow->target == NULL || !flow->have_prev) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no previous target frame to track from");
    return FALSE;
  }
  if (flow->prev_roi.size () != flow->roi.size ()) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the previous target region (%d×%d) differs in size from the current one (%d×%d)",
        flow->prev_roi.width, flow->prev_roi.height, flow->roi.width, flow->roi.height);
    return FALSE;
  }
  if (n == 0)
    return TRUE;
  VP_CV_TRY (error, FALSE, "tracking points",
    const cv::Rect r = flow->roi, pr = flow->prev_roi;

    flow->a.resize (n);
    flow->b.resize (n);
    for (guint i = 0; i < n; i++) {
      flow->a[i].x = pts_from[2 * i] - pr.x;
      flow->a[i].y = pts_from[2 * i + 1] - pr.y;
      flow->b[i].x = pts_to[2 * i] - r.x;
      flow->b[i].y = pts_to[2 * i + 1] - r.y;
    }
    track_region (flow, flow->prev_pyramid, flow->prev_pyramid[0], n, pts_to, status, ncc);
  )
  return TRUE;
}

/* Affine map of triangle (p0, p1, p2) onto (q0, q1, q2); false if degenerate. */
static bool
triangle_affine (const cv::Point2f p[3], const cv::Point2f q[3], double m[6])
{
  double ax = p[1].x - p[0].x, ay = p[1].y - p[0].y, bx = p[2].x - p[0].x, by = p[2].y - p[0].y;
  double det = ax * by - bx * ay;
  double ux = q[1].x - q[0].x, uy = q[1].y - q[0].y, vx = q[2].x - q[0].x, vy = q[2].y - q[0].y;

  if (std::fabs (det) < 1e-9)
    return false;
  /* [ux vx; uy vy] [ax bx; ay by]⁻¹ */
  m[0] = (ux * by - vx * ay) / det;
  m[1] = (vx * ax - ux * bx) / det;
  m[3] = (uy * by - vy * ay) / det;
  m[4] = (vy * ax - uy * bx) / det;
  m[2] = q[0].x - (m[0] * p[0].x + m[1] * p[0].y);
  m[5] = q[0].y - (m[3] * p[0].x + m[4] * p[0].y);
  return true;
}

static inline double
orient (const cv::Point2f &a, const cv::Point2f &b, const cv::Point2f &c)
{
  return (double) (b.x - a.x) * (c.y - a.y) - (double) (b.y - a.y) * (c.x - a.x);
}

/* Whether pixel (x, y) is inside triangle q (on an edge counts), for a
 * triangle of signed area `area` (the orientation). */
static inline bool
in_triangle (const cv::Point2f q[3], double area, int x, int y)
{
  cv::Point2f c ((float) x, (float) y);
  double e0 = orient (q[0], q[1], c), e1 = orient (q[1], q[2], c), e2 = orient (q[2], q[0], c);

  if (area < 0) {
    e0 = -e0;
    e1 = -e1;
    e2 = -e2;
  }
  return e0 >= 0 && e1 >= 0 && e2 >= 0;
}

/* The pixels of row y inside triangle q, within [x0, x1]: [*xa, *xb], the
 * same set as in_triangle() on every pixel (each edge test is monotone in
 * x, so the set is one span). False when empty. */
static bool
triangle_span (const cv::Point2f q[3], double area, int y, int x0, int x1, int *xa, int *xb)
{
  double lo = x0, hi = x1;
  int a, b;

  for (int k = 0; k < 3; k++) {
    const cv::Point2f &p = q[k], &r = q[(k + 1) % 3];
    /* the edge test as A + B x, oriented so that inside is >= 0 */
    double sgn = area < 0 ? -1.0 : 1.0;
    double B = -sgn * ((double) r.y - p.y);
    double A = sgn * (((double) r.x - p.x) * ((double) y - p.y) + ((double) r.y - p.y) * p.x);

    if (B > 0)
      lo = std::max (lo, -A / B);
    else if (B < 0)
      hi = std::min (hi, -A / B);
    else if (A < 0)
      return false;
  }
  if (!(lo <= hi + 2))
    return false;
  a = (int) std::ceil (std::max (lo, (double) x0 - 1));
  b = (int) std::floor (std::min (hi, (double) x1 + 1));
  a = std::max (a, x0);
  b = std::min (b, x1);
  /* settle the ends with the exact test (rounding in -A / B) */
  while (a > x0 && in_triangle (q, area, a - 1, y))
    a--;
  while (a <= b && !in_triangle (q, area, a, y))
    a++;
  while (b < x1 && b >= a && in_triangle (q, area, b + 1, y))
    b++;
  while (b >= a && !in_triangle (q, area, b, y))
    b--;
  if (a > b)
    return false;
  *xa = a;
  *xb = b;
  return true;
}

extern "C" gboolean
vp_cv_flow_track_mesh (VpCvFlow *flow, const VpCvGray *from, const double *outside, guint n,
    const float *src, const float *dst, const guint *tri, guint n_tri, guint n_track,
    float *pts_to, guint8 *status, float *ncc, GError **error)
{
  g_return_val_if_fail (flow != NULL && from != NULL && outside != NULL, FALSE);
  if (flow->target == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no target frame to track into");
    return FALSE;
  }
  if (n == 0)
    return TRUE;
  VP_CV_TRY (error, FALSE, "tracking points through a mesh",
    const cv::Rect r = flow->roi;
    double inv[6], det;

    /* backward map, target region → from: the outside affine first ... */
    det = outside[0] * outside[4] - outside[1] * outside[3];
    if (!(std::fabs (det) > 1e-12)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "a singular warp");
      return FALSE;
    }
    inv[0] = outside[4] / det;
    inv[1] = -outside[1] / det;
    inv[3] = -outside[3] / det;
    inv[4] = outside[0] / det;
    inv[2] = -(inv[0] * outside[2] + inv[1] * outside[5]);
    inv[5] = -(inv[3] * outside[2] + inv[4] * outside[5]);
    flow->map.create (r.size (), CV_32FC2);
    for (int y = 0; y < r.height; y++) {
      cv::Vec2f *row = flow->map.ptr<cv::Vec2f> (y);
      const double fy = y + r.y;

      for (int x = 0; x < r.width; x++) {
        const double fx = x + r.x;

        row[x][0] = (float) (inv[0] * fx + inv[1] * fy + inv[2]);
        row[x][1] = (float) (inv[3] * fx + inv[4] * fy + inv[5]);
      }
    }
    /* ... then each triangle, rasterised over its target-side footprint */
    for (guint k = 0; k < n_tri; k++) {
      cv::Point2f p[3], q[3];
      double m[6], area_src, area_dst;
      int x0, x1, y0, y1;

      for (int v = 0; v < 3; v++) {
        guint i = tri[3 * k + v];

        if (i >= n)
          goto next;
        p[v] = cv::Point2f (src[2 * i], src[2 * i + 1]);
        q[v] = cv::Point2f (dst[2 * i] - r.x, dst[2 * i + 1] - r.y);
      }
      area_src = orient (p[0], p[1], p[2]);
      area_dst = orient (q[0], q[1], q[2]);
      /* a fold (or a collapse) keeps the outside map there */
      if (area_src * area_dst <= 0 || std::fabs (area_dst) < 1e-3)
        continue;
      if (!triangle_affine (q, p, m))
        continue;
      x0 = std::max (0, (int) std::floor (std::min ({ q[0].x, q[1].x, q[2].x })));
      x1 = std::min (r.width - 1, (int) std::ceil (std::max ({ q[0].x, q[1].x, q[2].x })));
      y0 = std::max (0, (int) std::floor (std::min ({ q[0].y, q[1].y, q[2].y })));
      y1 = std::min (r.height - 1, (int) std::ceil (std::max ({ q[0].y, q[1].y, q[2].y })));
      for (int y = y0; y <= y1; y++) {
        cv::Vec2f *row = flow->map.ptr<cv::Vec2f> (y);
        int xa, xb;

        /* the row's pixels inside the triangle: a span (the edge tests are
         * monotone in x), found from the edge lines, then settled with the
         * exact per-pixel test at its ends */
        if (!triangle_span (q, area_dst, y, x0, x1, &xa, &xb))
          continue;
        for (int x = xa; x <= xb; x++) {
          row[x][0] = (float) (m[0] * x + m[1] * y + m[2]);
          row[x][1] = (float) (m[3] * x + m[4] * y + m[5]);
        }
      }
    next:
      ;
    }
    vp_cv_serial ([&] {
      cv::remap (from->mat, flow->warped, flow->map, cv::noArray (), cv::INTER_LINEAR,
          cv::BORDER_REPLICATE);
    });
    n_track = std::min (n_track, n);
    flow->a.resize (n_track);
    flow->b.resize (n_track);
    for (guint i = 0; i < n_track; i++) {
      flow->a[i].x = dst[2 * i] - r.x;
      flow->a[i].y = dst[2 * i + 1] - r.y;
      flow->b[i] = flow->a[i];
    }
    if (n_track > 0)
      track_region (flow, flow->warped, flow->warped, n_track, pts_to, status, ncc);
  )
  return TRUE;
}

extern "C" gint
vp_cv_triangulate (const float *pts, guint n, guint *tri, guint max_tri, GError **error)
{
  if (n < 3)
    return 0;
  VP_CV_TRY (error, -1, "triangulating points",
    float x0 = pts[0], x1 = pts[0], y0 = pts[1], y1 = pts[1];
    std::vector<cv::Vec6f> tris;
    guint count = 0;

    for (guint i = 1; i < n; i++) {
      x0 = std::min (x0, pts[2 * i]);
      x1 = std::max (x1, pts[2 * i]);
      y0 = std::min (y0, pts[2 * i + 1]);
      y1 = std::max (y1, pts[2 * i + 1]);
    }
    {
      float mx = 0.1f * (x1 - x0) + 1, my = 0.1f * (y1 - y0) + 1;
      cv::Subdiv2D sub (cv::Rect ((int) std::floor (x0 - mx), (int) std::floor (y0 - my),
          (int) std::ceil (x1 - x0 + 2 * mx), (int) std::ceil (y1 - y0 + 2 * my)));

      for (guint i = 0; i < n; i++)
        sub.insert (cv::Point2f (pts[2 * i], pts[2 * i + 1]));
      sub.getTriangleList (tris);
    }
    for (const cv::Vec6f &t : tris) {
      guint idx[3];
      bool ok = true;

      /* back to point numbers (Subdiv2D merges duplicates: nearest match) */
      for (int v = 0; v < 3 && ok; v++) {
        float best = 0.25f;
        idx[v] = G_MAXUINT;
        for (guint i = 0; i < n; i++) {
          float dx = pts[2 * i] - t[2 * v], dy = pts[2 * i + 1] - t[2 * v + 1];
          float d2 = dx * dx + dy * dy;

          if (d2 < best) {
            best = d2;
            idx[v] = i;
          }
        }
        ok = idx[v] != G_MAXUINT;
      }
      if (!ok || idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2])
        continue;
      if (count < max_tri) {
        tri[3 * count] = idx[0];
        tri[3 * count + 1] = idx[1];
        tri[3 * count + 2] = idx[2];
      }
      count++;
    }
    return (gint) MIN (count, max_tri);
  )
}
