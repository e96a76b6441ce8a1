/* voicepuppet — piecewise-affine image warping (Brand 1999, §4.6: the
 * portrait texture-mapped onto a moving low-polygon mesh).
 *
 * Every destination triangle is filled by scan lines; along a line the
 * source position advances by a constant step (the triangle's affine map,
 * in 16.16 fixed point), and the source is sampled bilinearly. A pixel
 * belongs to the triangle that contains its centre, with a half-open rule
 * on shared edges computed identically from both sides, so neighbouring
 * triangles neither overlap nor leave gaps: seams are invisible. Any row
 * stride; packed 4-byte formats and planar I420 (chroma warped at half
 * resolution with the same mesh). No allocation, no global state. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef enum {
  VP_IMAGE_RGBA,   /* bytes R, G, B, A */
  VP_IMAGE_BGRA,   /* bytes B, G, R, A */
  VP_IMAGE_BGRX,   /* bytes B, G, R, padding */
  VP_IMAGE_I420,   /* planar Y, U (½ × ½), V (½ × ½), 8 bits, BT.601 */
} VpImageFormat;

/* A caller-owned image. Packed formats use plane 0 only; I420 planes are
 * width × height and ⌈width/2⌉ × ⌈height/2⌉. Strides are bytes per row and
 * may exceed the row width. */
typedef struct {
  VpImageFormat format;
  gint          width, height;
  guint8       *data[3];
  gint          stride[3];
} VpImage;

#define VP_WARP_MAX_SIDE 16384

guint vp_image_n_planes (const VpImage *image);
/* Size of plane p in pixels and its bytes per pixel (4 or 1). */
void  vp_image_plane_size (const VpImage *image, guint p, gint *width, gint *height,
                           gint *bytes_per_pixel);
/* Copies all pixels (same format and size; strides may differ). */
void  vp_image_copy (const VpImage *src, VpImage *dst);

/* ---- grey patches: how well a track is determined in each direction (the
 * tracker's direction weights, lib/face/vp-tracker.c) ---- */

/* The structure tensor Σ ∇I ∇Iᵀ of an 8-bit grey image over the
 * (2 half + 1)² window round the pixel nearest (x, y), by central
 * differences: g = (Σ Ix², Σ Ix Iy, Σ Iy²). Pixels without all four
 * neighbours in the image are left out (all zero off the image). Its
 * eigenvectors are the directions a patch track is determined best and
 * worst along (Lucas–Kanade's normal matrix): on an edge, not along it. */
void  vp_gray_structure_tensor (const guint8 *data, gint stride, gint width, gint height,
                                double x, double y, gint half, double g[3]);
/* A patch track's direction weights from its structure tensor g: *dir the
 * angle (radians, image axes, y down) of the strongest gradient — the
 * normal of an edge — and *along the weight of the perpendicular direction
 * (along the edge) relative to it, (λ_min / λ_max) / ratio clamped to
 * [min_along, 1]. A patch without gradient gets dir 0 and along 1. */
void  vp_structure_weights (const double g[3], double ratio, double min_along, double *dir,
                            double *along);
/* The 2 × 2 information matrix (h_xx, h_xy, h_yy) of a track weighted w in
 * direction dir + rot and w · along perpendicular to it:
 * w (e eᵀ + along e⊥ e⊥ᵀ), e = (cos, sin) (dir + rot). rot turns a
 * keyframe's directions with the head. */
void  vp_direction_info (double dir, double along, double w, double rot, double h[3]);

/* Warps triangles: each destination pixel whose centre lies in triangle t
 * of dst_xy gets the bilinear sample of src at the matching position of
 * triangle t of src_xy. Coordinates are pixels of the respective image,
 * (0, 0) the top-left corner of the top-left pixel (its centre is at
 * (0.5, 0.5)). tris holds 3 × n_tris vertex indices; skip, when not NULL,
 * marks triangles to leave alone (non-zero). Pixels outside every warped
 * triangle are not touched. src and dst have the same format; sizes may
 * differ. Source positions outside src are clamped to its edge. */
void vp_warp_triangles (const VpImage *src, VpImage *dst, const double *src_xy,
                        const double *dst_xy, const guint *tris, guint n_tris,
                        const guint8 *skip);

/* The usual case: dst shows src warped by the mesh. When src and dst have
 * the same size, triangles whose three vertices do not move are copied
 * exactly (the frame is copied first and only moving triangles are
 * resampled); otherwise every triangle is resampled. Returns the number of
 * triangles resampled. moved, when not NULL, receives a per-triangle flag
 * (n_tris bytes). */
guint vp_warp_mesh (const VpImage *src, VpImage *dst, const double *src_xy,
                    const double *dst_xy, const guint *tris, guint n_tris, guint8 *moved);

/* For tests: adds 1 to count[y · width + x] for every pixel (x, y) of a
 * width × height frame whose centre the rasteriser assigns to a triangle
 * (saturating at 255). With a mesh that covers the frame and does not fold,
 * every count is exactly 1. */
void vp_warp_coverage (const double *xy, const guint *tris, guint n_tris, gint width,
                       gint height, guint8 *count);

G_END_DECLS
