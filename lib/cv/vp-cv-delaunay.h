/* voicepuppet — C bridge to OpenCV: Delaunay triangulation (cv::Subdiv2D).
 *
 * C++ stays behind this header: every C++ exception is caught at the
 * boundary and becomes a GError. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* Triangulates n points (x, y interleaved, 2n values, any finite
 * coordinates). On success *triangles holds 3 × *n_triangles point indices
 * (g_free it), each triangle counter-clockwise on screen (positive signed
 * area with y pointing down: (b−a) × (c−a) > 0), covering the convex hull.
 * Errors (VP_ERROR_INVALID_ARG): fewer than 3 points, a coordinate that is
 * not finite, two points closer than min_distance (the message names them),
 * all points on one line. */
gboolean vp_cv_delaunay (const double *xy, guint n, double min_distance, guint **triangles,
                         guint *n_triangles, GError **error);

G_END_DECLS
