/* voicepuppet — the face mesh facewarp moves. */
#include "vp-mesh.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"
#include "core/vp-file.h"

/* a points file larger than this is refused before it is read */
#define VP_POINTS_MAX_FILE_SIZE (G_GUINT64_CONSTANT (16) << 20)
#include "cv/vp-cv-delaunay.h"
#include "face/vp-mouth.h"
#include "face/vp-shape.h"
#include "face/vp-warp.h"

/* Geometry of the extra points, in interocular distances. */
#define FOREHEAD_RISE   0.70   /* brow → forehead point */
#define TEMPLE_RISE     0.65   /* jaw ends (ear level) → temple */
#define TEMPLE_OUT      0.10
#define HALO_OUT        0.55   /* jaw contour → halo, away from the face centre */
#define EXTRA_MIN_SEP   0.06   /* extra points closer than this to another vertex are dropped */
/* Openings forced before triangulating, as fractions of the mouth / eye width. */
#define MOUTH_MIN_GAP   0.12
#define EYE_MIN_GAP     0.25
#define COLLAPSE_TOLERANCE 0.02   /* collapsible triangles may invert by this much of their area */
#define BORDER_SPLITS   4      /* border points: corners and 3 more per edge */

static const guint inner_lips[8] = { 60, 61, 62, 63, 64, 65, 66, 67 };
static const guint eye_left[6] = { 36, 37, 38, 39, 40, 41 };
static const guint eye_right[6] = { 42, 43, 44, 45, 46, 47 };

typedef struct {
  double cx, cy;       /* face centre (mean of the landmarks) */
  double ex, ey;       /* unit vector from the image-left eye to the image-right eye */
  double ux, uy;       /* unit "down the face" vector (ex rotated +90° on screen) */
  double size;         /* interocular distance */
} FaceFrame;

static void
mean_of (const double *xy, const guint *ids, guint n, double *mx, double *my)
{
  *mx = *my = 0;
  for (guint i = 0; i < n; i++) {
    *mx += xy[2 * ids[i]];
    *my += xy[2 * ids[i] + 1];
  }
  *mx /= n;
  *my /= n;
}

static gboolean
face_frame (const double *lm, FaceFrame *f)
{
  double lx, ly, rx, ry, dx, dy;

  f->cx = f->cy = 0;
  for (guint i = 0; i < VP_MESH_N_LANDMARKS; i++) {
    f->cx += lm[2 * i];
    f->cy += lm[2 * i + 1];
  }
  f->cx /= VP_MESH_N_LANDMARKS;
  f->cy /= VP_MESH_N_LANDMARKS;
  mean_of (lm, eye_left, 6, &lx, &ly);
  mean_of (lm, eye_right, 6, &rx, &ry);
  dx = rx - lx;
  dy = ry - ly;
  f->size = hypot (dx, dy);
  if (!(f->size > 0))
    return FALSE;
  f->ex = dx / f->size;
  f->ey = dy / f->size;
  f->ux = -f->ey;
  f->uy = f->ex;
  return TRUE;
}

/* Moves the points of the pairs apart along the face's down vector until
 * each pair's gap (second below first) is at least min_gap. */
static void
open_pairs (double *xy, const guint (*pairs)[2], guint n_pairs, const FaceFrame *f,
    double min_gap)
{
  for (guint k = 0; k < n_pairs; k++) {
    double *a = xy + 2 * pairs[k][0], *b = xy + 2 * pairs[k][1];
    double gap = (b[0] - a[0]) * f->ux + (b[1] - a[1]) * f->uy;

    if (gap < min_gap) {
      double h = 0.5 * (min_gap - gap);

      a[0] -= h * f->ux;
      a[1] -= h * f->uy;
      b[0] += h * f->ux;
      b[1] += h * f->uy;
    }
  }
}

static gboolean
point_in_polygon (double x, double y, const double *xy, const guint *ids, guint n)
{
  gboolean inside = FALSE;

  for (guint i = 0, j = n - 1; i < n; j = i++) {
    double xi = xy[2 * ids[i]], yi = xy[2 * ids[i] + 1];
    double xj = xy[2 * ids[j]], yj = xy[2 * ids[j] + 1];

    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi)
      inside = !inside;
  }
  return inside;
}

static gboolean
all_in (const guint *tri, const guint *ids, guint n)
{
  for (gint j = 0; j < 3; j++) {
    gboolean found = FALSE;

    for (guint i = 0; i < n && !found; i++)
      found = tri[j] == ids[i];
    if (!found)
      return FALSE;
  }
  return TRUE;
}

static inline double
signed_area (const double *xy, const guint *tri)
{
  const double *a = xy + 2 * tri[0], *b = xy + 2 * tri[1], *c = xy + 2 * tri[2];

  return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

typedef struct {
  GArray *xy;      /* double pairs */
  GArray *kind;    /* guint8 */
  double min_sep2;
} Builder;

static void
add_extra (Builder *b, double x, double y, VpMeshVertexKind kind)
{
  const double *xy = (const double *) (gpointer) b->xy->data;
  guint8 k = (guint8) kind;

  for (guint i = 0; i < b->xy->len / 2; i++) {
    double dx = xy[2 * i] - x, dy = xy[2 * i + 1] - y;

    if (dx * dx + dy * dy < b->min_sep2)
      return;
  }
  g_array_append_val (b->xy, x);
  g_array_append_val (b->xy, y);
  g_array_append_val (b->kind, k);
}

VpMesh *
vp_mesh_new (const double *landmarks, gint width, gint height, GError **error)
{
  static const guint mouth_pairs[3][2] = { { 61, 67 }, { 62, 66 }, { 63, 65 } };
  static const guint eye_pairs[4][2] = { { 37, 41 }, { 38, 40 }, { 43, 47 }, { 44, 46 } };
  g_autoptr (GError) local = NULL;
  FaceFrame f;
  Builder b;
  double *tri_shape;
  double mouth_w, eye_w;
  guint n, *tris = NULL, n_tris = 0;
  VpMesh *mesh;

  g_return_val_if_fail (landmarks != NULL, NULL);
  if (width < 1 || height < 1 || width > VP_WARP_MAX_SIDE || height > VP_WARP_MAX_SIDE) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "a %d × %d frame is not supported",
        width, height);
    return NULL;
  }
  for (guint i = 0; i < 2 * VP_MESH_N_LANDMARKS; i++)
    if (!isfinite (landmarks[i]) || fabs (landmarks[i]) > 4.0 * VP_WARP_MAX_SIDE) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "landmark %u has an unusable coordinate", i / 2);
      return NULL;
    }
  if (!face_frame (landmarks, &f) || f.size < 4.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the face is too small or degenerate (the eyes are %.1f pixels apart)", f.size);
    return NULL;
  }

  {
    double lo = G_MAXDOUBLE, hi = -G_MAXDOUBLE;

    for (guint i = 0; i < VP_MESH_N_LANDMARKS; i++) {
      double v = landmarks[2 * i] * f.ux + landmarks[2 * i + 1] * f.uy;

      lo = MIN (lo, v);
      hi = MAX (hi, v);
    }
    if (hi - lo < 0.5 * f.size) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the landmarks are degenerate: the face is %.1f pixels wide between the eyes but "
          "only %.1f pixels high", f.size, hi - lo);
      return NULL;
    }
  }

  b.xy = g_array_new (FALSE, FALSE, sizeof (double));
  b.kind = g_array_new (FALSE, FALSE, sizeof (guint8));
  b.min_sep2 = pow (MAX (2.0, EXTRA_MIN_SEP * f.size), 2);

  /* the triangulated shape: rest landmarks with lips and lids held open,
   * coincident points nudged apart */
  g_array_append_vals (b.xy, landmarks, 2 * VP_MESH_N_LANDMARKS);
  for (guint i = 0; i < VP_MESH_N_LANDMARKS; i++) {
    guint8 k = VP_MESH_LANDMARK;

    g_array_append_val (b.kind, k);
  }
  tri_shape = (double *) (gpointer) b.xy->data;
  mouth_w = hypot (landmarks[2 * 54] - landmarks[2 * 48], landmarks[2 * 54 + 1] - landmarks[2 * 48 + 1]);
  eye_w = 0.5 * (hypot (landmarks[2 * 39] - landmarks[2 * 36], landmarks[2 * 39 + 1] - landmarks[2 * 36 + 1])
      + hypot (landmarks[2 * 45] - landmarks[2 * 42], landmarks[2 * 45 + 1] - landmarks[2 * 42 + 1]));
  open_pairs (tri_shape, mouth_pairs, 3, &f, MOUTH_MIN_GAP * mouth_w);
  open_pairs (tri_shape, eye_pairs, 4, &f, EYE_MIN_GAP * eye_w);
  for (guint pass = 0; pass < 8; pass++) {
    gboolean moved = FALSE;

    for (guint i = 0; i < VP_MESH_N_LANDMARKS; i++)
      for (guint j = i + 1; j < VP_MESH_N_LANDMARKS; j++) {
        double dx = tri_shape[2 * j] - tri_shape[2 * i], dy = tri_shape[2 * j + 1] - tri_shape[2 * i + 1];

        if (dx * dx + dy * dy < 0.25) {
          /* push j away from the face centre by half a pixel (or sideways) */
          double ox = tri_shape[2 * j] - f.cx, oy = tri_shape[2 * j + 1] - f.cy, r = hypot (ox, oy);

          if (r < 1e-6) {
            ox = f.ex;
            oy = f.ey;
            r = 1;
          }
          tri_shape[2 * j] += 0.5 * ox / r + 0.1 * (j % 3);
          tri_shape[2 * j + 1] += 0.5 * oy / r + 0.1 * (j % 2);
          moved = TRUE;
        }
      }
    if (!moved)
      break;
  }

  /* forehead: above the brows and the temples */
  {
    static const guint brows[6] = { 17, 19, 21, 22, 24, 26 };

    for (guint i = 0; i < 6; i++) {
      const double *p = landmarks + 2 * brows[i];
      double out = brows[i] == 17 ? -0.15 : brows[i] == 26 ? 0.15 : 0.0;

      add_extra (&b, p[0] - FOREHEAD_RISE * f.size * f.ux + out * f.size * f.ex,
          p[1] - FOREHEAD_RISE * f.size * f.uy + out * f.size * f.ey, VP_MESH_FOREHEAD);
    }
    for (guint i = 0; i < 2; i++) {
      const double *p = landmarks + 2 * (i == 0 ? 0 : 16);
      double out = i == 0 ? -TEMPLE_OUT : TEMPLE_OUT;

      add_extra (&b, p[0] - TEMPLE_RISE * f.size * f.ux + out * f.size * f.ex,
          p[1] - TEMPLE_RISE * f.size * f.uy + out * f.size * f.ey, VP_MESH_FOREHEAD);
    }
  }
  /* halo round the jaw */
  for (guint i = 0; i <= 16; i += 2) {
    const double *p = landmarks + 2 * i;
    double ox = p[0] - f.cx, oy = p[1] - f.cy, r = hypot (ox, oy);

    if (r < 1e-6)
      continue;
    add_extra (&b, p[0] + HALO_OUT * f.size * ox / r, p[1] + HALO_OUT * f.size * oy / r,
        VP_MESH_HALO);
  }
  /* the frame's border */
  for (guint k = 0; k < BORDER_SPLITS; k++) {
    double tx = (double) width * k / BORDER_SPLITS, ty = (double) height * k / BORDER_SPLITS;

    add_extra (&b, tx, 0, VP_MESH_BORDER);
    add_extra (&b, width, ty, VP_MESH_BORDER);
    add_extra (&b, width - tx, height, VP_MESH_BORDER);
    add_extra (&b, 0, height - ty, VP_MESH_BORDER);
  }

  n = b.xy->len / 2;
  tri_shape = (double *) (gpointer) b.xy->data;
  if (!vp_cv_delaunay (tri_shape, n, 0.05, &tris, &n_tris, &local)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the landmarks cannot be triangulated: %s", local->message);
    g_array_unref (b.xy);
    g_array_unref (b.kind);
    return NULL;
  }

  mesh = g_new0 (VpMesh, 1);
  mesh->width = width;
  mesh->height = height;
  mesh->n_vertices = n;
  mesh->face_size = f.size;
  mesh->rest = g_new (double, 2 * (gsize) n);
  memcpy (mesh->rest, tri_shape, sizeof (double) * 2 * n);
  memcpy (mesh->rest, landmarks, sizeof (double) * 2 * VP_MESH_N_LANDMARKS);
  mesh->kind = (guint8 *) g_array_free (b.kind, FALSE);
  mesh->n_triangles = n_tris;
  mesh->triangles = tris;
  mesh->collapsible = g_new0 (guint8, n_tris);
  mesh->ref_area = g_new (double, n_tris);
  for (guint t = 0; t < n_tris; t++) {
    const guint *tri = tris + 3 * t;
    double gx = (tri_shape[2 * tri[0]] + tri_shape[2 * tri[1]] + tri_shape[2 * tri[2]]) / 3;
    double gy = (tri_shape[2 * tri[0] + 1] + tri_shape[2 * tri[1] + 1] + tri_shape[2 * tri[2] + 1]) / 3;

    mesh->ref_area[t] = signed_area (tri_shape, tri);
    if ((all_in (tri, inner_lips, 8) && point_in_polygon (gx, gy, tri_shape, inner_lips, 8))
        || (all_in (tri, eye_left, 6) && point_in_polygon (gx, gy, tri_shape, eye_left, 6))
        || (all_in (tri, eye_right, 6) && point_in_polygon (gx, gy, tri_shape, eye_right, 6)))
      mesh->collapsible[t] = 1;
  }
  g_array_unref (b.xy);
  return mesh;
}

void
vp_mesh_free (VpMesh *mesh)
{
  if (mesh == NULL)
    return;
  g_free (mesh->rest);
  g_free (mesh->kind);
  g_free (mesh->triangles);
  g_free (mesh->collapsible);
  g_free (mesh->ref_area);
  g_free (mesh);
}

void
vp_mesh_place_extra (const VpMesh *mesh, const double *head, double *dst)
{
  for (guint v = VP_MESH_N_LANDMARKS; v < mesh->n_vertices; v++) {
    const double x = mesh->rest[2 * v], y = mesh->rest[2 * v + 1];

    if (head != NULL && mesh->kind[v] != VP_MESH_BORDER) {
      dst[2 * v] = head[0] * x + head[1] * y + head[2];
      dst[2 * v + 1] = head[3] * x + head[4] * y + head[5];
    } else {
      dst[2 * v] = x;
      dst[2 * v + 1] = y;
    }
  }
}

/* Smallest area triangle t may have, given a fold-free reference
 * configuration it starts from. */
static inline double
allowed_area (const VpMesh *mesh, guint t, double from_area, double min_ratio)
{
  /* a closed mouth or eye may leave its inner triangles a hair inverted */
  if (mesh->collapsible[t])
    return MIN (0.0, from_area) - COLLAPSE_TOLERANCE * mesh->ref_area[t];
  return MIN (min_ratio * mesh->ref_area[t], from_area);
}

guint
vp_mesh_count_folds (const VpMesh *mesh, const double *dst, double min_ratio)
{
  guint folds = 0;

  for (guint t = 0; t < mesh->n_triangles; t++) {
    const guint *tri = mesh->triangles + 3 * t;
    double a = signed_area (dst, tri);

    if (!(a >= allowed_area (mesh, t, signed_area (mesh->rest, tri), min_ratio)))
      folds++;
  }
  return folds;
}

static gboolean
any_fold (const VpMesh *mesh, const double *pos, const double *from_area, double min_ratio,
    guint8 *mark, const double *from, const double *to)
{
  gboolean any = FALSE;

  for (guint t = 0; t < mesh->n_triangles; t++) {
    const guint *tri = mesh->triangles + 3 * t;

    if (signed_area (pos, tri) >= allowed_area (mesh, t, from_area[t], min_ratio))
      continue;
    any = TRUE;
    if (mark == NULL)
      return TRUE;
    for (gint j = 0; j < 3; j++) {
      guint v = tri[j];

      if (from[2 * v] != to[2 * v] || from[2 * v + 1] != to[2 * v + 1])
        mark[v] = 1;
    }
  }
  return any;
}

double
vp_mesh_unfold (const VpMesh *mesh, const double *from, double *dst, double min_ratio)
{
  const guint n = mesh->n_vertices;
  double *to, *pos, *lambda, *from_area;
  guint8 *mark;
  double kept = 1.0, g = 1.0;

  to = g_new (double, 2 * (gsize) n);
  pos = g_new (double, 2 * (gsize) n);
  lambda = g_new (double, n);
  mark = g_new0 (guint8, n);
  from_area = g_new (double, mesh->n_triangles);
  for (guint v = 0; v < 2 * n; v++)
    if (!isfinite (dst[v]))
      dst[v] = from[v];
  memcpy (to, dst, sizeof (double) * 2 * n);
  memcpy (pos, dst, sizeof (double) * 2 * n);
  for (guint v = 0; v < n; v++)
    lambda[v] = 1.0;
  for (guint t = 0; t < mesh->n_triangles; t++)
    from_area[t] = signed_area (from, mesh->triangles + 3 * t);

  /* local: halve the motion of the vertices of folding triangles */
  for (guint iter = 0; iter < 12; iter++) {
    memset (mark, 0, n);
    if (!any_fold (mesh, pos, from_area, min_ratio, mark, from, to))
      goto done;
    for (guint v = 0; v < n; v++)
      if (mark[v]) {
        lambda[v] *= 0.5;
        pos[2 * v] = from[2 * v] + lambda[v] * (to[2 * v] - from[2 * v]);
        pos[2 * v + 1] = from[2 * v + 1] + lambda[v] * (to[2 * v + 1] - from[2 * v + 1]);
      }
  }
  /* global: scale all remaining motion by the largest feasible g */
  {
    double lo = 0.0, hi = 1.0;

    for (guint iter = 0; iter < 24; iter++) {
      double mid = iter == 0 ? 1.0 : 0.5 * (lo + hi);

      for (guint v = 0; v < n; v++) {
        pos[2 * v] = from[2 * v] + mid * lambda[v] * (to[2 * v] - from[2 * v]);
        pos[2 * v + 1] = from[2 * v + 1] + mid * lambda[v] * (to[2 * v + 1] - from[2 * v + 1]);
      }
      if (!any_fold (mesh, pos, from_area, min_ratio, NULL, from, to)) {
        lo = mid;
        if (iter == 0)
          break;
      } else {
        hi = mid;
      }
    }
    g = lo;
    for (guint v = 0; v < n; v++) {
      pos[2 * v] = from[2 * v] + g * lambda[v] * (to[2 * v] - from[2 * v]);
      pos[2 * v + 1] = from[2 * v + 1] + g * lambda[v] * (to[2 * v + 1] - from[2 * v + 1]);
    }
  }
done:
  for (guint v = 0; v < n; v++)
    if (from[2 * v] != to[2 * v] || from[2 * v + 1] != to[2 * v + 1])
      kept = MIN (kept, g * lambda[v]);
  memcpy (dst, pos, sizeof (double) * 2 * n);
  g_free (to);
  g_free (pos);
  g_free (lambda);
  g_free (mark);
  g_free (from_area);
  return kept;
}

/* ---- image-points files ------------------------------------------------------ */

/* A strict decimal number: [+-] digits [. digits] [e [+-] digits], at
 * least one mantissa digit. Returns its length (0 = not a number). */
static gsize
scan_number (const char *s, gsize n)
{
  gsize i = 0, digits = 0;

  if (i < n && (s[i] == '+' || s[i] == '-'))
    i++;
  while (i < n && g_ascii_isdigit (s[i])) {
    i++;
    digits++;
  }
  if (i < n && s[i] == '.') {
    i++;
    while (i < n && g_ascii_isdigit (s[i])) {
      i++;
      digits++;
    }
  }
  if (digits == 0)
    return 0;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    gsize j = i + 1, exp_digits = 0;

    if (j < n && (s[j] == '+' || s[j] == '-'))
      j++;
    while (j < n && g_ascii_isdigit (s[j])) {
      j++;
      exp_digits++;
    }
    if (exp_digits == 0)
      return 0;
    i = j;
  }
  return i;
}

/* A short printable excerpt of a line for error messages. */
static gchar *
excerpt (const char *s, gsize n)
{
  GString *out = g_string_new (NULL);

  for (gsize i = 0; i < n && out->len < 40; i++)
    g_string_append_c (out, g_ascii_isprint (s[i]) ? s[i] : '?');
  if (n > 40)
    g_string_append (out, "…");
  return g_string_free (out, FALSE);
}

static gboolean
parse_line (const char *s, gsize n, guint line, double *x, double *y, GError **error)
{
  double v[2];
  gsize i = 0;

  for (gint k = 0; k < 2; k++) {
    gsize len;
    gchar buf[64];

    while (i < n && (s[i] == ' ' || s[i] == '\t'))
      i++;
    if (k == 1 && i < n && s[i] == ',') {
      i++;
      while (i < n && (s[i] == ' ' || s[i] == '\t'))
        i++;
    }
    len = scan_number (s + i, n - i);
    if (len == 0 || len >= sizeof (buf)
        || (i + len < n && s[i + len] != ' ' && s[i + len] != '\t' && (k == 1 || s[i + len] != ','))) {
      g_autofree gchar *ex = excerpt (s, n);

      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "line %u: expected two numbers \"x y\", found \"%s\"", line, ex);
      return FALSE;
    }
    memcpy (buf, s + i, len);
    buf[len] = '\0';
    v[k] = g_ascii_strtod (buf, NULL);
    if (!isfinite (v[k]) || fabs (v[k]) > 1e6) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "line %u: the coordinate %s is out of range (at most a million pixels)", line, buf);
      return FALSE;
    }
    i += len;
  }
  while (i < n && (s[i] == ' ' || s[i] == '\t'))
    i++;
  if (i < n) {
    g_autofree gchar *ex = excerpt (s, n);

    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "line %u: expected two numbers \"x y\", found \"%s\" (more than two values?)", line, ex);
    return FALSE;
  }
  *x = v[0];
  *y = v[1];
  return TRUE;
}

gboolean
vp_mesh_points_parse (const char *text, gsize length, double *xy, GError **error)
{
  guint line = 0, n = 0;
  gsize pos = 0;

  g_return_val_if_fail (xy != NULL, FALSE);
  g_return_val_if_fail (text != NULL || length == 0, FALSE);
  if (length > VP_MESH_POINTS_MAX_SIZE) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "a points file is a short text file, not %" G_GSIZE_FORMAT " bytes", length);
    return FALSE;
  }
  while (pos < length) {
    const char *s = text + pos;
    const char *nl = memchr (s, '\n', length - pos);
    gsize n_line = nl ? (gsize) (nl - s) : length - pos;
    gsize end = n_line, start = 0;
    const char *nul = memchr (s, '\0', n_line);

    pos += n_line + (nl ? 1 : 0);
    line++;
    if (nul != NULL) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "line %u: a NUL byte; a points file is text", line);
      return FALSE;
    }
    for (gsize i = 0; i < end; i++)
      if (s[i] == '#') {
        end = i;
        break;
      }
    while (end > 0 && (s[end - 1] == '\r' || s[end - 1] == ' ' || s[end - 1] == '\t'))
      end--;
    while (start < end && (s[start] == ' ' || s[start] == '\t'))
      start++;
    if (start == end)
      continue;
    for (gsize i = start; i < end; i++)
      if (s[i] == '\r') {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "line %u: a carriage return inside the line", line);
        return FALSE;
      }
    if (n == VP_MESH_N_LANDMARKS) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "line %u: more than %d points (the file must list the 68 iBUG landmarks)", line,
          VP_MESH_N_LANDMARKS);
      return FALSE;
    }
    if (!parse_line (s + start, end - start, line, &xy[2 * n], &xy[2 * n + 1], error))
      return FALSE;
    n++;
  }
  if (n != VP_MESH_N_LANDMARKS) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the file lists %u points; it must list the %d iBUG landmarks, one \"x y\" per line",
        n, VP_MESH_N_LANDMARKS);
    return FALSE;
  }
  return TRUE;
}

gboolean
vp_mesh_points_load (const char *path, double *xy, GError **error)
{
  g_autoptr (GBytes) bytes = NULL;
  gsize length = 0;
  const gchar *text;

  g_return_val_if_fail (path != NULL, FALSE);
  bytes = vp_file_read (path, VP_POINTS_MAX_FILE_SIZE, "a points file", error);
  if (bytes == NULL)
    return FALSE;
  text = g_bytes_get_data (bytes, &length);
  return vp_mesh_points_parse (text, length, xy, error);
}

gboolean
vp_mesh_points_check (const double *xy, gint width, gint height, GError **error)
{
  return vp_shape_points_fit_frame (xy, VP_MESH_N_LANDMARKS, width, height, error);
}

/* ---- one frame ------------------------------------------------------------------ */

double
vp_mesh_render (const VpMesh *mesh, const VpImage *src, VpImage *dst, const double *dst68,
    const double *head, const VpMouthConfig *mouth, double *drawn)
{
  const guint n = mesh->n_vertices;
  double *pos = g_new (double, 2 * (gsize) n);
  double kept;
  gboolean same;

  g_return_val_if_fail (src->width == mesh->width && src->height == mesh->height, 0.0);
  memcpy (pos, dst68, sizeof (double) * 2 * VP_MESH_N_LANDMARKS);
  vp_mesh_place_extra (mesh, head, pos);
  kept = vp_mesh_unfold (mesh, mesh->rest, pos, VP_MESH_MIN_AREA_RATIO);
  same = dst->width == src->width && dst->height == src->height;
  if (!same) {
    const double sx = (double) dst->width / src->width, sy = (double) dst->height / src->height;

    for (guint v = 0; v < n; v++) {
      pos[2 * v] *= sx;
      pos[2 * v + 1] *= sy;
    }
  }
  vp_warp_mesh (src, dst, mesh->rest, pos, mesh->triangles, mesh->n_triangles, NULL);
  if (mouth != NULL) {
    double src68[2 * VP_MESH_N_LANDMARKS];
    const double sx = (double) dst->width / src->width, sy = (double) dst->height / src->height;

    for (guint v = 0; v < VP_MESH_N_LANDMARKS; v++) {
      src68[2 * v] = mesh->rest[2 * v] * sx;
      src68[2 * v + 1] = mesh->rest[2 * v + 1] * sy;
    }
    vp_mouth_render (dst, src68, pos, mouth);
  }
  if (drawn != NULL)
    memcpy (drawn, pos, sizeof (double) * 2 * n);
  g_free (pos);
  return kept;
}
