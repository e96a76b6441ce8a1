/* voicepuppet — shapes and head pose: similarity (Procrustes) alignment of
 * landmark sets, and the split of tracked points into head pose and the
 * normalised non-rigid shape.
 *
 * A shape is n points, x/y interleaved (2n doubles). The normalised face
 * frame (docs/caps.md, vp-layout.h) has the centroid at the origin, RMS
 * distance from it 1 and y pointing down; the head pose maps it to the
 * image: x_image = scale · R(rotation) · x_normalised + (tx, ty). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef struct {
  double tx, ty;     /* pixels: the centroid of the points */
  double scale;      /* pixels per normalised unit: the RMS radius */
  double rotation;   /* radians; positive turns x towards y (clockwise on screen) */
} VpPose;

/* The identity pose (scale 1, no rotation, no translation). */
void vp_pose_init (VpPose *pose);

/* x_out = pose(x_in) and its inverse; in and out may be the same array. */
void vp_pose_apply (const VpPose *pose, const double *in, guint n, double *out);
void vp_pose_remove (const VpPose *pose, const double *in, guint n, double *out);

/* The 2×3 row-major affine map of a pose. */
void vp_pose_to_affine (const VpPose *pose, double m[6]);

/* Centroid 0, RMS radius 1 (out may be pts). FALSE if all points coincide
 * or a value is not finite (out is then untouched). */
gboolean vp_shape_normalise (const double *pts, guint n, double *out);

/* Splits image points into head pose and the normalised shape: tx, ty the
 * centroid, scale the RMS radius, rotation the angle that best aligns the
 * mean shape (normalised, centroid 0) with the points (orthogonal
 * Procrustes). norm (may be NULL) receives vp_pose_remove(pose, pts): it
 * has centroid 0 and RMS radius 1 exactly. FALSE for degenerate input. */
gboolean vp_shape_pose (const double *pts, const double *mean, guint n, VpPose *pose,
                        double *norm);

/* Weighted least-squares similarity dst ≈ s R src + t (weights NULL = all
 * 1, negative weights count as 0), as a 2×3 row-major affine m. FALSE if
 * fewer than two distinct weighted points. */
gboolean vp_similarity_fit (const double *src, const double *dst, const double *weights,
                            guint n, double m[6]);

/* Scale, rotation (radians) and translation of a similarity m. */
void vp_similarity_decompose (const double m[6], double *scale, double *rotation, double *tx,
                              double *ty);

/* out = m(in) for n points; in and out may be the same array. */
void vp_affine_apply (const double m[6], const double *in, guint n, double *out);

/* Composition: out = a ∘ b (apply b, then a). out may alias a or b. */
void vp_affine_compose (const double a[6], const double b[6], double out[6]);

/* Inverse of an affine map; FALSE if singular. */
gboolean vp_affine_invert (const double m[6], double out[6]);

/* Reads a points file: one "x y" pair per line (pixels), blank lines and
 * lines starting with '#' ignored. Returns 2 × *n doubles (free with
 * g_free), or NULL with error set. */
double *vp_shape_load_points (const char *path, guint *n, GError **error);

/* FALSE, with an error naming the first such point (VP_ERROR_INVALID_ARG),
 * when a point (pixels) lies further than half the image's size outside a
 * width × height image: points for another image, not a face at its edge
 * (facetrack's init-points; vp_mesh_points_check for a portrait's 68). */
gboolean vp_shape_points_fit_frame (const double *pts, guint n, gint width, gint height,
                                    GError **error);

G_END_DECLS
