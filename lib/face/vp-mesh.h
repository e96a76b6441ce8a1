/* voicepuppet — the face mesh facewarp moves (Brand 1999, §4.6, fig. 2C:
 * a photograph texture-mapped onto ~200 triangles).
 *
 * Vertices: the target's 68 iBUG landmarks, a row of forehead points above
 * the brows, a halo round the jaw that keeps the deformation local, and the
 * frame's border. Triangles: Delaunay (OpenCV Subdiv2D) of those points,
 * computed on a copy of the landmarks with mouth and eyes held slightly
 * open, so closed lips and lids still get their own triangles (which may
 * then shrink to nothing: "collapsible" triangles). The mesh's rest
 * positions are where the texture is taken from. */
#pragma once

#include <glib.h>

#include "face/vp-warp.h"

G_BEGIN_DECLS

#define VP_MESH_N_LANDMARKS 68

struct _VpMouthConfig;

typedef enum {
  VP_MESH_LANDMARK,   /* moved by the puppet (retargeting) */
  VP_MESH_FOREHEAD,   /* above the brows: follows the head only */
  VP_MESH_HALO,       /* outside the jaw line: follows the head only */
  VP_MESH_BORDER,     /* the frame's edge: never moves */
} VpMeshVertexKind;

typedef struct {
  gint    width, height;   /* frame the mesh covers */
  guint   n_vertices;      /* landmarks first (0 … 67), then the extra points */
  double *rest;            /* 2 × n_vertices: source positions, pixels */
  guint8 *kind;            /* VpMeshVertexKind per vertex */
  guint   n_triangles;
  guint  *triangles;       /* 3 × n_triangles, counter-clockwise on screen */
  guint8 *collapsible;     /* per triangle: inside the lips or an eye, may shrink to zero */
  double *ref_area;        /* per triangle: signed area (> 0) in the triangulated shape */
  double  face_size;       /* interocular distance at rest, pixels */
} VpMesh;

/* Builds the mesh for a width × height frame and 68 landmarks (pixels,
 * x/y interleaved; points may lie outside the frame). Errors
 * (VP_ERROR_INVALID_ARG): a landmark that is not finite, a face smaller
 * than a few pixels or degenerate, a frame size out of range. */
VpMesh *vp_mesh_new (const double *landmarks, gint width, gint height, GError **error);
void    vp_mesh_free (VpMesh *mesh);

/* Places the extra vertices of dst (2 × n_vertices; the landmarks are left
 * as they are): forehead and halo points at their rest position mapped by
 * head (an affine map x' = h0·x + h1·y + h2, y' = h3·x + h4·y + h5; NULL =
 * identity), border points at rest. */
void vp_mesh_place_extra (const VpMesh *mesh, const double *head, double *dst);

/* Triangles of dst that fold: orientation reversed, or (for triangles that
 * are not collapsible) area below min_ratio of the triangulated shape's.
 * A triangle already that thin at rest is not counted. */
guint vp_mesh_count_folds (const VpMesh *mesh, const double *dst, double min_ratio);

/* Makes dst fold-free by pulling vertices back towards from (a fold-free
 * configuration, e.g. the rest positions): first only the vertices of
 * folding triangles, halving their motion a few times, then, if needed, all
 * motion together by bisection. Returns the smallest fraction of motion
 * kept by any vertex (1 = dst was fine). */
double vp_mesh_unfold (const VpMesh *mesh, const double *from, double *dst, double min_ratio);

/* Default min_ratio used by facewarp. */
#define VP_MESH_MIN_AREA_RATIO 0.05

/* One animated frame, everything facewarp draws: the landmarks go to dst68
 * (pixels of the mesh's frame), forehead and halo follow head (NULL = no
 * head motion), folds are undone (vp_mesh_unfold from rest), src (the
 * mesh's frame size, the texture) is warped into dst (any size: the mesh is
 * scaled to it), and the mouth interior and eyelids are drawn (mouth NULL:
 * none). drawn, when not NULL, receives every vertex as drawn (2 ×
 * n_vertices, dst pixels); its first 68 pairs are the landmarks. Returns
 * the smallest fraction of motion kept (1 = nothing had to be held back). */
double vp_mesh_render (const VpMesh *mesh, const VpImage *src, VpImage *dst, const double *dst68,
                       const double *head, const struct _VpMouthConfig *mouth, double *drawn);

/* ---- image-points files (docs/facewarp.md) ----------------------------------
 *
 * Text, at most VP_MESH_POINTS_MAX_SIZE bytes: one landmark per line as two
 * decimal numbers "x y" (pixels; separated by spaces, tabs or one comma), in
 * iBUG order, exactly 68 of them. '#' starts a comment up to the end of the
 * line; blank lines are ignored; CR LF line ends are accepted. */
#define VP_MESH_POINTS_MAX_SIZE (1024 * 1024)

/* Parses a points file's contents into xy (2 × 68). Every malformed input
 * is VP_ERROR_INVALID_ARG with a message naming the line. */
gboolean vp_mesh_points_parse (const char *text, gsize length, double *xy, GError **error);
/* Reads and parses a points file (G_FILE_ERROR when it cannot be read;
 * parse errors do not repeat the path, the caller names the file). */
gboolean vp_mesh_points_load (const char *path, double *xy, GError **error);
/* Checks that 68 points plausibly belong to a width × height image: every
 * point within half the image's size of it (VP_ERROR_INVALID_ARG). */
gboolean vp_mesh_points_check (const double *xy, gint width, gint height, GError **error);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpMesh, vp_mesh_free)

G_END_DECLS
