/* voicepuppet — C bridge to OpenCV: Delaunay triangulation. */
#include "vp-cv-delaunay.h"

#include <cmath>
#include <exception>
#include <map>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/vp-error.h"

/* Subdiv2D works in float: the points are shifted so the bounding box
 * starts at (margin, margin), which keeps small coordinates exact. */
static gboolean
triangulate (const double *xy, guint n, double min_distance, guint **triangles,
    guint *n_triangles, GError **error)
{
  double x0 = xy[0], y0 = xy[1], x1 = xy[0], y1 = xy[1];

  for (guint i = 0; i < n; i++) {
    if (!std::isfinite (xy[2 * i]) || !std::isfinite (xy[2 * i + 1])) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "point %u is not finite", i);
      return FALSE;
    }
    x0 = std::min (x0, xy[2 * i]);
    x1 = std::max (x1, xy[2 * i]);
    y0 = std::min (y0, xy[2 * i + 1]);
    y1 = std::max (y1, xy[2 * i + 1]);
  }
  if (x1 - x0 > 1e6 || y1 - y0 > 1e6) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the points spread over more than a million pixels");
    return FALSE;
  }
  /* distinct points, so every point becomes its own vertex */
  for (guint i = 0; i < n; i++)
    for (guint j = i + 1; j < n; j++) {
      double dx = xy[2 * i] - xy[2 * j], dy = xy[2 * i + 1] - xy[2 * j + 1];

      if (dx * dx + dy * dy < min_distance * min_distance || (dx == 0 && dy == 0)) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "points %u and %u coincide (%.2f, %.2f)", i, j, xy[2 * i], xy[2 * i + 1]);
        return FALSE;
      }
    }

  const float margin = 8.0f;
  cv::Rect2f rect (0.0f, 0.0f, (float) (x1 - x0) + 2 * margin + 1, (float) (y1 - y0) + 2 * margin + 1);
  cv::Subdiv2D subdiv (cv::Rect ((int) rect.x, (int) rect.y, (int) std::ceil (rect.width),
          (int) std::ceil (rect.height)));
  std::map<std::pair<float, float>, guint> index;
  std::vector<cv::Point2f> pts (n);

  for (guint i = 0; i < n; i++) {
    pts[i] = cv::Point2f ((float) (xy[2 * i] - x0) + margin, (float) (xy[2 * i + 1] - y0) + margin);
    if (!index.emplace (std::make_pair (pts[i].x, pts[i].y), i).second) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "point %u coincides with another", i);
      return FALSE;
    }
  }
  subdiv.insert (pts);

  std::vector<cv::Vec6f> list;
  subdiv.getTriangleList (list);
  std::vector<guint> out;
  out.reserve (list.size () * 3);
  for (const cv::Vec6f &t : list) {
    guint v[3];
    bool ok = true;

    for (int k = 0; k < 3 && ok; k++) {
      auto it = index.find (std::make_pair (t[2 * k], t[2 * k + 1]));
      if (it == index.end ())
        ok = false;     /* a virtual vertex of the enclosing triangle */
      else
        v[k] = it->second;
    }
    if (!ok)
      continue;
    double ax = xy[2 * v[0]], ay = xy[2 * v[0] + 1];
    double cross = (xy[2 * v[1]] - ax) * (xy[2 * v[2] + 1] - ay)
        - (xy[2 * v[1] + 1] - ay) * (xy[2 * v[2]] - ax);
    if (cross == 0)
      continue;         /* a flat sliver along collinear hull points */
    if (cross < 0)
      std::swap (v[1], v[2]);
    out.insert (out.end (), v, v + 3);
  }
  if (out.empty ()) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the points all lie on one line");
    return FALSE;
  }
  *n_triangles = (guint) (out.size () / 3);
  *triangles = (guint *) g_memdup2 (out.data (), out.size () * sizeof (guint));
  return TRUE;
}

extern "C" gboolean
vp_cv_delaunay (const double *xy, guint n, double min_distance, guint **triangles,
    guint *n_triangles, GError **error)
{
  g_return_val_if_fail (triangles != NULL && n_triangles != NULL, FALSE);
  *triangles = NULL;
  *n_triangles = 0;
  if (n < 3 || xy == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "a triangulation needs at least 3 points");
    return FALSE;
  }
  try {
    return triangulate (xy, n, min_distance, triangles, n_triangles, error);
  } catch (const cv::Exception &e) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "Delaunay triangulation: OpenCV: %s", e.what ());
  } catch (const std::exception &e) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "Delaunay triangulation: %s", e.what ());
  } catch (...) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "Delaunay triangulation: unknown C++ exception");
  }
  return FALSE;
}
