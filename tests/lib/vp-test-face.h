/* voicepuppet tests — face sequences with exact ground truth, rendered by
 * moving a real portrait with known motion (shared by tests/lib and
 * tests/elements; header-only, needs cairo for the PNG).
 *
 * The portrait is scikit-image's astronaut (Debian python3-skimage). Its
 * landmarks are found once, at test time, by the tracker's own detector
 * and shape predictor; every frame is then rendered from it by a known
 * map source → frame:
 *
 *   non-rigid deformation (a thin-plate spline through the landmarks'
 *   displacements: mouth opening, brow raising) → head turn (a plane
 *   turned about the vertical axis through the face, in perspective) →
 *   similarity (translation, rotation, scale),
 *
 * so the transformed landmarks are exact truth. Frames are sampled
 * backwards (bilinear). Light mode (VP_TEST_LIGHT=1, or automatically
 * under valgrind) renders smaller frames and shorter sequences. */
#pragma once

#include <cairo.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>

#define VP_TEST_ASTRONAUT "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"
#define VP_TEST_CASCADE   "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml"
#define VP_TEST_PREDICTOR "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"

/* Lighter sequences under valgrind (valgrind preloads its vgpreload_*.so). */
static inline gboolean
vp_test_light (void)
{
  const char *light = g_getenv ("VP_TEST_LIGHT"), *pre = g_getenv ("LD_PRELOAD");

  if (light != NULL && *light != '\0')
    return strcmp (light, "0") != 0;
  return pre != NULL && strstr (pre, "vgpreload") != NULL;
}

/* ---- images ---------------------------------------------------------------- */

typedef struct {
  gint    width, height, stride;   /* packed RGB, stride bytes per row */
  guint8 *data;
} VpTestImage;

static inline VpTestImage *
vp_test_image_new (gint width, gint height, gint stride)
{
  VpTestImage *im = g_new0 (VpTestImage, 1);

  im->width = width;
  im->height = height;
  im->stride = stride > 0 ? stride : 3 * width;
  im->data = (guint8 *) g_malloc0 ((gsize) im->stride * height);
  return im;
}

static inline void
vp_test_image_free (VpTestImage *im)
{
  if (im) {
    g_free (im->data);
    g_free (im);
  }
}

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpTestImage, vp_test_image_free)

/* The PNG as packed RGB (NULL if it cannot be read). */
static inline VpTestImage *
vp_test_image_load_png (const char *path)
{
  cairo_surface_t *s = cairo_image_surface_create_from_png (path);
  VpTestImage *im = NULL;

  if (cairo_surface_status (s) == CAIRO_STATUS_SUCCESS) {
    gint w = cairo_image_surface_get_width (s), h = cairo_image_surface_get_height (s);
    gint st = cairo_image_surface_get_stride (s);
    const guint8 *px;

    cairo_surface_flush (s);
    px = cairo_image_surface_get_data (s);
    im = vp_test_image_new (w, h, 0);
    for (gint y = 0; y < h; y++) {
      for (gint x = 0; x < w; x++) {
        guint32 v = *(const guint32 *) (px + (gsize) y * st + 4 * x);   /* native ARGB */

        im->data[(gsize) y * im->stride + 3 * x] = (v >> 16) & 0xff;
        im->data[(gsize) y * im->stride + 3 * x + 1] = (v >> 8) & 0xff;
        im->data[(gsize) y * im->stride + 3 * x + 2] = v & 0xff;
      }
    }
  }
  cairo_surface_destroy (s);
  return im;
}

/* ---- the motion model ---------------------------------------------------------- */

#define VP_TEST_MAX_CTRL 160

/* Non-rigid part: a thin-plate spline displacement field in source
 * coordinates, D(y) = a + B y + Σ w_i φ(|y − c_i|), φ(r) = r² log r,
 * interpolating displacement d_i at centre c_i = p_i + d_i, so that the
 * backward map y ↦ y − D(y) sends every deformed landmark exactly back to
 * where it was. Outside `radius` round `centre` the field fades to 0. */
typedef struct {
  guint  n;
  double c[2 * VP_TEST_MAX_CTRL];
  double w[2 * VP_TEST_MAX_CTRL];
  double a[6];                      /* affine part: x and y rows (1, x, y) */
  double centre[2], radius;
  /* tabulated on a grid (bilinear lookup), step `step` pixels */
  double x0, y0, step;
  gint   gw, gh;
  double *grid;                     /* 2 × gw × gh */
} VpTestField;

/* Full map source → frame for one rendered copy of the portrait. */
typedef struct {
  const VpTestField *field;   /* NULL: rigid */
  double yaw;                 /* head turn, radians (about the vertical through centre) */
  double yaw_centre[2];       /* source pixels */
  double focal;               /* perspective for the turn, pixels */
  double m[6];                /* similarity source → frame */
} VpTestMotion;

static inline double
vp_test_tps_phi (double r2)
{
  return r2 > 1e-20 ? 0.5 * r2 * log (r2) : 0.0;
}

/* Solves the dense system a x = b (n × n, row-major) by Gaussian
 * elimination with partial pivoting, for nrhs right-hand sides stored as
 * columns of b (n × nrhs). */
static inline gboolean
vp_test_solve (double *a, double *b, guint n, guint nrhs)
{
  for (guint k = 0; k < n; k++) {
    guint p = k;

    for (guint i = k + 1; i < n; i++)
      if (fabs (a[i * n + k]) > fabs (a[p * n + k]))
        p = i;
    if (fabs (a[p * n + k]) < 1e-14)
      return FALSE;
    if (p != k) {
      for (guint j = 0; j < n; j++) {
        double t = a[k * n + j];

        a[k * n + j] = a[p * n + j];
        a[p * n + j] = t;
      }
      for (guint j = 0; j < nrhs; j++) {
        double t = b[k * nrhs + j];

        b[k * nrhs + j] = b[p * nrhs + j];
        b[p * nrhs + j] = t;
      }
    }
    for (guint i = k + 1; i < n; i++) {
      double f = a[i * n + k] / a[k * n + k];

      if (f == 0)
        continue;
      for (guint j = k; j < n; j++)
        a[i * n + j] -= f * a[k * n + j];
      for (guint j = 0; j < nrhs; j++)
        b[i * nrhs + j] -= f * b[k * nrhs + j];
    }
  }
  for (gint k = (gint) n - 1; k >= 0; k--) {
    for (guint j = 0; j < nrhs; j++) {
      double s = b[k * nrhs + j];

      for (guint i = k + 1; i < n; i++)
        s -= a[k * n + i] * b[i * nrhs + j];
      b[k * nrhs + j] = s / a[k * n + k];
    }
  }
  return TRUE;
}

static inline void
vp_test_field_eval_exact (const VpTestField *f, double x, double y, double *dx, double *dy)
{
  double sx = f->a[0] + f->a[1] * x + f->a[2] * y, sy = f->a[3] + f->a[4] * x + f->a[5] * y;
  double r, fade;

  for (guint i = 0; i < f->n; i++) {
    double ex = x - f->c[2 * i], ey = y - f->c[2 * i + 1], p = vp_test_tps_phi (ex * ex + ey * ey);

    sx += f->w[2 * i] * p;
    sy += f->w[2 * i + 1] * p;
  }
  r = hypot (x - f->centre[0], y - f->centre[1]) / f->radius;
  fade = r < 1 ? 1.0 : r > 1.4 ? 0.0 : 0.5 * (1 + cos (G_PI * (r - 1) / 0.4));
  *dx = sx * fade;
  *dy = sy * fade;
}

static inline void
vp_test_field_clear (VpTestField *f)
{
  g_clear_pointer (&f->grid, g_free);
}

/* Sets up the spline through displacements disp (2n) of source points
 * pts (2n), plus a ring of fixed points round centre at `radius`. */
static inline gboolean
vp_test_field_init (VpTestField *f, const double *pts, const double *disp, guint n,
    const double centre[2], double radius, double step)
/* pts: the control points (n), disp their displacements */
{
  const guint ring = 24;
  guint m, sz;
  g_autofree double *a = NULL, *b = NULL;

  memset (f, 0, sizeof (*f));
  m = n + ring;
  g_assert (m <= VP_TEST_MAX_CTRL);
  f->n = m;
  for (guint i = 0; i < n; i++) {
    f->c[2 * i] = pts[2 * i] + disp[2 * i];
    f->c[2 * i + 1] = pts[2 * i + 1] + disp[2 * i + 1];
  }
  for (guint k = 0; k < ring; k++) {
    f->c[2 * (n + k)] = centre[0] + 0.85 * radius * cos (2 * G_PI * k / ring);
    f->c[2 * (n + k) + 1] = centre[1] + 0.85 * radius * sin (2 * G_PI * k / ring);
  }
  sz = m + 3;
  a = g_new0 (double, (gsize) sz * sz);
  b = g_new0 (double, (gsize) sz * 2);
  for (guint i = 0; i < m; i++) {
    for (guint j = 0; j < m; j++) {
      double ex = f->c[2 * i] - f->c[2 * j], ey = f->c[2 * i + 1] - f->c[2 * j + 1];

      a[i * sz + j] = vp_test_tps_phi (ex * ex + ey * ey);
    }
    a[i * sz + m] = a[m * sz + i] = 1;
    a[i * sz + m + 1] = a[(m + 1) * sz + i] = f->c[2 * i];
    a[i * sz + m + 2] = a[(m + 2) * sz + i] = f->c[2 * i + 1];
    if (i < n) {
      b[i * 2] = disp[2 * i];
      b[i * 2 + 1] = disp[2 * i + 1];
    }
  }
  if (!vp_test_solve (a, b, sz, 2))
    return FALSE;
  for (guint i = 0; i < m; i++) {
    f->w[2 * i] = b[i * 2];
    f->w[2 * i + 1] = b[i * 2 + 1];
  }
  f->a[0] = b[m * 2];
  f->a[1] = b[(m + 1) * 2];
  f->a[2] = b[(m + 2) * 2];
  f->a[3] = b[m * 2 + 1];
  f->a[4] = b[(m + 1) * 2 + 1];
  f->a[5] = b[(m + 2) * 2 + 1];
  f->centre[0] = centre[0];
  f->centre[1] = centre[1];
  f->radius = radius;
  /* tabulate over the support */
  f->step = step;
  f->x0 = floor (centre[0] - 1.4 * radius) - step;
  f->y0 = floor (centre[1] - 1.4 * radius) - step;
  f->gw = (gint) ceil (2.8 * radius / step) + 3;
  f->gh = f->gw;
  f->grid = g_new (double, 2 * (gsize) f->gw * f->gh);
  for (gint gy = 0; gy < f->gh; gy++)
    for (gint gx = 0; gx < f->gw; gx++)
      vp_test_field_eval_exact (f, f->x0 + gx * step, f->y0 + gy * step,
          &f->grid[2 * ((gsize) gy * f->gw + gx)], &f->grid[2 * ((gsize) gy * f->gw + gx) + 1]);
  return TRUE;
}

static inline void
vp_test_field_eval (const VpTestField *f, double x, double y, double *dx, double *dy)
{
  double u = (x - f->x0) / f->step, v = (y - f->y0) / f->step, fu, fv;
  gint iu = (gint) floor (u), iv = (gint) floor (v);
  const double *g00, *g01, *g10, *g11;

  if (iu < 0 || iv < 0 || iu + 1 >= f->gw || iv + 1 >= f->gh) {
    *dx = *dy = 0;
    return;
  }
  fu = u - iu;
  fv = v - iv;
  g00 = &f->grid[2 * ((gsize) iv * f->gw + iu)];
  g01 = g00 + 2;
  g10 = g00 + 2 * f->gw;
  g11 = g10 + 2;
  *dx = (1 - fv) * ((1 - fu) * g00[0] + fu * g01[0]) + fv * ((1 - fu) * g10[0] + fu * g11[0]);
  *dy = (1 - fv) * ((1 - fu) * g00[1] + fu * g01[1]) + fv * ((1 - fu) * g10[1] + fu * g11[1]);
}

static inline void
vp_test_motion_init (VpTestMotion *mo)
{
  memset (mo, 0, sizeof (*mo));
  mo->m[0] = mo->m[4] = 1;
  mo->focal = 1000;
}

/* A similarity: scale s, rotation rot about source point (cx, cy), which
 * lands at frame point (fx, fy). */
static inline void
vp_test_motion_similarity (VpTestMotion *mo, double s, double rot, double cx, double cy,
    double fx, double fy)
{
  double c = s * cos (rot), sn = s * sin (rot);

  mo->m[0] = c;
  mo->m[1] = -sn;
  mo->m[3] = sn;
  mo->m[4] = c;
  mo->m[2] = fx - (c * cx - sn * cy);
  mo->m[5] = fy - (sn * cx + c * cy);
}

/* Forward map of source points (exact ground truth): pts (2n) → out. The
 * field's displacements apply only to the points it was built from, which
 * the caller adds itself (disp, may be NULL). */
static inline void
vp_test_motion_forward (const VpTestMotion *mo, const double *pts, const double *disp, guint n,
    double *out)
{
  for (guint i = 0; i < n; i++) {
    double x = pts[2 * i] + (disp ? disp[2 * i] : 0), y = pts[2 * i + 1] + (disp ? disp[2 * i + 1] : 0);

    if (mo->yaw != 0) {
      double u = x - mo->yaw_centre[0], v = y - mo->yaw_centre[1];
      double den = mo->focal - u * sin (mo->yaw);

      x = mo->yaw_centre[0] + mo->focal * u * cos (mo->yaw) / den;
      y = mo->yaw_centre[1] + mo->focal * v / den;
    }
    out[2 * i] = mo->m[0] * x + mo->m[1] * y + mo->m[2];
    out[2 * i + 1] = mo->m[3] * x + mo->m[4] * y + mo->m[5];
  }
}

/* Frame point → source point (the inverse of the map). */
static inline void
vp_test_motion_backward (const VpTestMotion *mo, double fx, double fy, double *sx, double *sy)
{
  double det = mo->m[0] * mo->m[4] - mo->m[1] * mo->m[3];
  double ex = fx - mo->m[2], ey = fy - mo->m[5];
  double x = (mo->m[4] * ex - mo->m[1] * ey) / det, y = (-mo->m[3] * ex + mo->m[0] * ey) / det;

  if (mo->yaw != 0) {
    double xp = x - mo->yaw_centre[0], yp = y - mo->yaw_centre[1];
    double u = xp * mo->focal / (mo->focal * cos (mo->yaw) + xp * sin (mo->yaw));
    double v = yp * (mo->focal - u * sin (mo->yaw)) / mo->focal;

    x = mo->yaw_centre[0] + u;
    y = mo->yaw_centre[1] + v;
  }
  if (mo->field) {
    double dx, dy;

    vp_test_field_eval (mo->field, x, y, &dx, &dy);
    x -= dx;
    y -= dy;
  }
  *sx = x;
  *sy = y;
}

/* Renders copies of src (each with its motion; the first whose source
 * rectangle holds a pixel wins) into the RGB image out, over a grey
 * background. */
static inline void
vp_test_render (const VpTestImage *src, const VpTestMotion *motions, guint n_motions,
    VpTestImage *out)
{
  for (gint y = 0; y < out->height; y++) {
    guint8 *row = out->data + (gsize) y * out->stride;

    for (gint x = 0; x < out->width; x++) {
      double v[3] = { 96, 104, 112 };

      for (guint k = 0; k < n_motions; k++) {
        double sx, sy, fx, fy;
        gint ix, iy;

        vp_test_motion_backward (&motions[k], x, y, &sx, &sy);
        if (!(sx >= 0 && sy >= 0 && sx <= src->width - 1 && sy <= src->height - 1))
          continue;
        ix = MIN ((gint) sx, src->width - 2);
        iy = MIN ((gint) sy, src->height - 2);
        fx = sx - ix;
        fy = sy - iy;
        for (gint c = 0; c < 3; c++) {
          const guint8 *p = src->data + (gsize) iy * src->stride + 3 * ix + c;

          v[c] = (1 - fy) * ((1 - fx) * p[0] + fx * p[3])
              + fy * ((1 - fx) * p[src->stride] + fx * p[src->stride + 3]);
        }
        break;
      }
      for (gint c = 0; c < 3; c++)
        row[3 * x + c] = (guint8) CLAMP (lround (v[c]), 0, 255);
    }
  }
}

/* Adds Gaussian noise of standard deviation sd (grey levels), as a camera. */
static inline void
vp_test_add_noise (VpTestImage *im, double sd, GRand *rand)
{
  for (gint y = 0; y < im->height; y++) {
    guint8 *row = im->data + (gsize) y * im->stride;

    for (gint x = 0; x < 3 * im->width; x += 2) {
      /* Box–Muller: two normal draws per pair of uniforms */
      double u1 = g_rand_double_range (rand, 1e-12, 1.0), u2 = g_rand_double (rand);
      double r = sd * sqrt (-2 * log (u1));

      row[x] = (guint8) CLAMP (lround (row[x] + r * cos (2 * G_PI * u2)), 0, 255);
      if (x + 1 < 3 * im->width)
        row[x + 1] = (guint8) CLAMP (lround (row[x + 1] + r * sin (2 * G_PI * u2)), 0, 255);
    }
  }
}

/* Fills with a flat grey (a "blank" frame). */
static inline void
vp_test_image_fill (VpTestImage *im, guint8 v)
{
  for (gint y = 0; y < im->height; y++)
    memset (im->data + (gsize) y * im->stride, v, 3 * (gsize) im->width);
}

/* ---- landmarks ------------------------------------------------------------------- */

/* Inter-ocular distance: outer eye corners 36 and 45 (as in 300-W). */
static inline double
vp_test_iod (const double *p68)
{
  return hypot (p68[2 * 45] - p68[2 * 36], p68[2 * 45 + 1] - p68[2 * 36 + 1]);
}

/* Mean point error of a against b (n points). */
static inline double
vp_test_mean_error (const double *a, const double *b, guint n)
{
  double s = 0;

  for (guint i = 0; i < n; i++)
    s += hypot (a[2 * i] - b[2 * i], a[2 * i + 1] - b[2 * i + 1]);
  return s / n;
}

/* The expression deformation for mouth opening `open` and brow raising
 * `raise` (both 0…1), scaled to the face by its inter-ocular distance:
 * control points (the 68 landmarks first, then skin that moves with them:
 * forehead above the brows, chin below the jaw) with their displacements,
 * source pixels. Returns the number of control points (≤ 68 + 32). */
static inline guint
vp_test_expression (const double *p68, double open, double raise, double *ctrl, double *disp)
{
  /* downward share of the jaw drop per point */
  static const struct { guint id; double down; } lower[] = {
    { 4, 0.15 }, { 5, 0.4 }, { 6, 0.7 }, { 7, 0.9 }, { 8, 1.0 }, { 9, 0.9 }, { 10, 0.7 },
    { 11, 0.4 }, { 12, 0.15 },
    { 48, 0.25 }, { 54, 0.25 }, { 60, 0.25 }, { 64, 0.25 },
    { 55, 0.75 }, { 56, 0.9 }, { 57, 0.95 }, { 58, 0.9 }, { 59, 0.75 },
    { 65, 0.85 }, { 66, 0.9 }, { 67, 0.85 },
  };
  static const guint upper_lip[] = { 61, 62, 63, 50, 51, 52 };
  double iod = vp_test_iod (p68), cx = 0.5 * (p68[2 * 36] + p68[2 * 45]);
  guint n = 68;

  memcpy (ctrl, p68, sizeof (double) * 2 * 68);
  memset (disp, 0, sizeof (double) * 2 * 68);
  for (gsize k = 0; k < G_N_ELEMENTS (lower); k++)
    disp[2 * lower[k].id + 1] = open * 0.22 * iod * lower[k].down;
  for (gsize k = 0; k < G_N_ELEMENTS (upper_lip); k++)
    disp[2 * upper_lip[k] + 1] = -open * 0.03 * iod;
  /* the corners narrow a little as the mouth opens */
  disp[2 * 48] = disp[2 * 60] = open * 0.04 * iod;
  disp[2 * 54] = disp[2 * 64] = -open * 0.04 * iod;
  for (guint i = 17; i <= 26; i++)
    disp[2 * i + 1] = -raise * 0.10 * iod * (i == 17 || i == 26 ? 0.7 : 1.0);
  /* the forehead follows the brows, fading upwards */
  for (guint i = 17; i <= 26; i++) {
    for (guint r = 1; r <= 2; r++) {
      ctrl[2 * n] = cx + (p68[2 * i] - cx) * (1 + 0.1 * r);
      ctrl[2 * n + 1] = p68[2 * i + 1] - 0.3 * r * iod;
      disp[2 * n] = 0;
      disp[2 * n + 1] = disp[2 * i + 1] * (r == 1 ? 0.9 : 0.6);
      n++;
    }
  }
  /* the chin's skin goes down with the jaw */
  for (guint i = 5; i <= 11; i++) {
    ctrl[2 * n] = p68[2 * i];
    ctrl[2 * n + 1] = p68[2 * i + 1] + 0.25 * iod;
    disp[2 * n] = 0;
    disp[2 * n + 1] = disp[2 * i + 1] * 0.8;
    n++;
  }
  return n;
}

/* Is (x, y) inside the polygon of n vertices (even-odd rule)? */
static inline gboolean
vp_test_inside (const double *poly, guint n, double x, double y)
{
  gboolean in = FALSE;

  for (guint i = 0, j = n - 1; i < n; j = i++) {
    double xi = poly[2 * i], yi = poly[2 * i + 1], xj = poly[2 * j], yj = poly[2 * j + 1];

    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi)
      in = !in;
  }
  return in;
}

/* Darkens the open mouth: the inner lip contour (iBUG 60–67, frame
 * coordinates in truth68) filled with the colour of a mouth's inside. */
static inline void
vp_test_fill_mouth (VpTestImage *im, const double *truth68)
{
  double poly[16], x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;

  memcpy (poly, truth68 + 2 * 60, sizeof poly);
  for (guint i = 0; i < 8; i++) {
    x0 = MIN (x0, poly[2 * i]);
    x1 = MAX (x1, poly[2 * i]);
    y0 = MIN (y0, poly[2 * i + 1]);
    y1 = MAX (y1, poly[2 * i + 1]);
  }
  for (gint y = MAX ((gint) y0, 0); y <= MIN ((gint) y1 + 1, im->height - 1); y++) {
    for (gint x = MAX ((gint) x0, 0); x <= MIN ((gint) x1 + 1, im->width - 1); x++) {
      /* 4× supersampled coverage, for soft edges */
      guint cover = 0;

      for (guint s = 0; s < 4; s++)
        cover += vp_test_inside (poly, 8, x - 0.25 + 0.5 * (s & 1), y - 0.25 + 0.5 * (s >> 1));
      if (cover) {
        guint8 *p = im->data + (gsize) y * im->stride + 3 * x;
        static const double dark[3] = { 60, 25, 30 };

        for (guint c = 0; c < 3; c++)
          p[c] = (guint8) lround (p[c] + (dark[c] - p[c]) * cover / 4.0);
      }
    }
  }
}
