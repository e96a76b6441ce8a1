/* voicepuppet — mouth interior and eyelids. */
#include "vp-mouth.h"

#include <math.h>
#include <string.h>

#define N68 68

/* Cavity colours (sRGB): near the lips, and deep inside. */
static const double cavity_edge[3] = { 92, 34, 38 };
static const double cavity_deep[3] = { 22, 7, 11 };
static const double teeth_upper[3] = { 232, 226, 212 };
static const double teeth_lower[3] = { 208, 202, 188 };

void
vp_mouth_config_init (VpMouthConfig *config)
{
  config->cavity = TRUE;
  config->teeth = TRUE;
  config->eyelids = TRUE;
}

static inline double
smoothstep (double e0, double e1, double x)
{
  double t = CLAMP ((x - e0) / (e1 - e0), 0.0, 1.0);

  return t * t * (3 - 2 * t);
}

/* The face's axes from the eyes: lateral ex, down u. */
static void
face_axes (const double *xy, double *ex, double *ey, double *ux, double *uy)
{
  double lx = 0, ly = 0, rx = 0, ry = 0, d;

  for (guint i = 36; i < 42; i++) {
    lx += xy[2 * i] / 6;
    ly += xy[2 * i + 1] / 6;
    rx += xy[2 * (i + 6)] / 6;
    ry += xy[2 * (i + 6) + 1] / 6;
  }
  d = hypot (rx - lx, ry - ly);
  if (!(d > 0)) {
    *ex = 1;
    *ey = 0;
  } else {
    *ex = (rx - lx) / d;
    *ey = (ry - ly) / d;
  }
  *ux = -*ey;
  *uy = *ex;
}

static double
pair_gap (const double *xy, const guint (*pairs)[2], guint n, double ux, double uy)
{
  double g = 0;

  for (guint k = 0; k < n; k++) {
    const double *a = xy + 2 * pairs[k][0], *b = xy + 2 * pairs[k][1];

    g += (b[0] - a[0]) * ux + (b[1] - a[1]) * uy;
  }
  return g / n;
}

static const guint lip_pairs[3][2] = { { 61, 67 }, { 62, 66 }, { 63, 65 } };
static const guint lid_pairs[2][2][2] = {
  { { 37, 41 }, { 38, 40 } },
  { { 43, 47 }, { 44, 46 } },
};

static double
mouth_width (const double *xy)
{
  return hypot (xy[2 * 54] - xy[2 * 48], xy[2 * 54 + 1] - xy[2 * 48 + 1]);
}

double
vp_mouth_opening (const double *src68, const double *dst68)
{
  double ex, ey, ux, uy, w = mouth_width (dst68), gs, gd;

  face_axes (dst68, &ex, &ey, &ux, &uy);
  gd = pair_gap (dst68, lip_pairs, 3, ux, uy);
  face_axes (src68, &ex, &ey, &ux, &uy);
  gs = pair_gap (src68, lip_pairs, 3, ux, uy);
  if (!(w > 0) || !isfinite (gd) || !isfinite (gs) || gd < 1.0)
    return 0.0;
  return smoothstep (0.0, 0.08 * w, gd - MAX (gs, 0.0));
}

double
vp_mouth_eye_closure (const double *src68, const double *dst68, guint e)
{
  double ex, ey, ux, uy, gs, gd;

  g_return_val_if_fail (e < 2, 0.0);
  face_axes (src68, &ex, &ey, &ux, &uy);
  gs = pair_gap (src68, lid_pairs[e], 2, ux, uy);
  face_axes (dst68, &ex, &ey, &ux, &uy);
  gd = pair_gap (dst68, lid_pairs[e], 2, ux, uy);
  if (!(gs > 1.0) || !isfinite (gd))
    return 0.0;
  return CLAMP (1.0 - gd / gs, 0.0, 1.0);
}

/* ---- painting ---------------------------------------------------------------- */

/* A shape to paint: returns FALSE outside, else opacity and colour (sRGB
 * 0…255) at the point (x, y) in luma-plane pixel coordinates. */
typedef gboolean (*Shader) (double x, double y, gconstpointer data, double *alpha,
    double *rgb);

static inline void
rgb_to_yuv (const double *rgb, double *yuv)
{
  yuv[0] = 16.0 + (65.481 * rgb[0] + 128.553 * rgb[1] + 24.966 * rgb[2]) / 255.0;
  yuv[1] = 128.0 + (-37.797 * rgb[0] - 74.203 * rgb[1] + 112.0 * rgb[2]) / 255.0;
  yuv[2] = 128.0 + (112.0 * rgb[0] - 93.786 * rgb[1] - 18.214 * rgb[2]) / 255.0;
}

static inline void
yuv_to_rgb (double y, double u, double v, double *rgb)
{
  double c = 1.164383 * (y - 16.0), d = u - 128.0, e = v - 128.0;

  rgb[0] = CLAMP (c + 1.596027 * e, 0, 255);
  rgb[1] = CLAMP (c - 0.391762 * d - 0.812968 * e, 0, 255);
  rgb[2] = CLAMP (c + 2.017232 * d, 0, 255);
}

static inline guint8
mix8 (guint8 dst, double src, double a)
{
  double v = dst + a * (src - dst);

  return (guint8) CLAMP (lround (v), 0, 255);
}

/* Byte offsets of R, G, B in a packed pixel. */
static void
rgb_offsets (VpImageFormat f, gint *r, gint *g, gint *b)
{
  if (f == VP_IMAGE_RGBA) {
    *r = 0; *g = 1; *b = 2;
  } else {
    *r = 2; *g = 1; *b = 0;
  }
}

static void
paint (VpImage *img, double bx0, double by0, double bx1, double by1, Shader shader,
    gconstpointer data)
{
  gint x0, y0, x1, y1;
  double alpha, rgb[3], yuv[3];

  if (!(bx0 <= bx1 && by0 <= by1))
    return;
  bx0 = CLAMP (bx0, 0.0, (double) img->width);
  bx1 = CLAMP (bx1, 0.0, (double) img->width);
  by0 = CLAMP (by0, 0.0, (double) img->height);
  by1 = CLAMP (by1, 0.0, (double) img->height);
  x0 = (gint) floor (bx0);
  y0 = (gint) floor (by0);
  x1 = MIN (img->width, (gint) ceil (bx1) + 1);
  y1 = MIN (img->height, (gint) ceil (by1) + 1);
  if (x1 <= x0 || y1 <= y0)
    return;
  if (img->format != VP_IMAGE_I420) {
    gint ro, go, bo;

    rgb_offsets (img->format, &ro, &go, &bo);
    for (gint y = y0; y < y1; y++) {
      guint8 *row = img->data[0] + (gsize) y * img->stride[0];

      for (gint x = x0; x < x1; x++) {
        guint8 *p = row + 4 * x;

        if (!shader (x + 0.5, y + 0.5, data, &alpha, rgb) || alpha <= 0)
          continue;
        p[ro] = mix8 (p[ro], rgb[0], alpha);
        p[go] = mix8 (p[go], rgb[1], alpha);
        p[bo] = mix8 (p[bo], rgb[2], alpha);
      }
    }
    return;
  }
  for (gint y = y0; y < y1; y++) {
    guint8 *row = img->data[0] + (gsize) y * img->stride[0];

    for (gint x = x0; x < x1; x++) {
      if (!shader (x + 0.5, y + 0.5, data, &alpha, rgb) || alpha <= 0)
        continue;
      rgb_to_yuv (rgb, yuv);
      row[x] = mix8 (row[x], yuv[0], alpha);
    }
  }
  {
    gint cw = (img->width + 1) / 2, ch = (img->height + 1) / 2;
    gint cx0 = x0 / 2, cy0 = y0 / 2, cx1 = MIN (cw, (x1 + 1) / 2), cy1 = MIN (ch, (y1 + 1) / 2);

    for (gint y = cy0; y < cy1; y++) {
      guint8 *urow = img->data[1] + (gsize) y * img->stride[1];
      guint8 *vrow = img->data[2] + (gsize) y * img->stride[2];

      for (gint x = cx0; x < cx1; x++) {
        if (!shader (2.0 * x + 1.0, 2.0 * y + 1.0, data, &alpha, rgb) || alpha <= 0)
          continue;
        rgb_to_yuv (rgb, yuv);
        urow[x] = mix8 (urow[x], yuv[1], alpha);
        vrow[x] = mix8 (vrow[x], yuv[2], alpha);
      }
    }
  }
}

/* Mean colour (sRGB) of the pixels in a small box. */
static gboolean
sample_rgb (const VpImage *img, double cx, double cy, double r, double *rgb)
{
  gint x0, x1, y0, y1;
  double acc[3] = { 0, 0, 0 }, one[3];
  guint n = 0;

  if (!isfinite (cx) || !isfinite (cy) || !isfinite (r))
    return FALSE;
  r = MIN (r, 64.0);
  x0 = (gint) floor (CLAMP (cx - r, 0.0, img->width - 1.0));
  x1 = (gint) ceil (CLAMP (cx + r, 0.0, img->width - 1.0));
  y0 = (gint) floor (CLAMP (cy - r, 0.0, img->height - 1.0));
  y1 = (gint) ceil (CLAMP (cy + r, 0.0, img->height - 1.0));

  for (gint y = y0; y <= y1; y++)
    for (gint x = x0; x <= x1; x++) {
      if (img->format == VP_IMAGE_I420) {
        const guint8 *yy = img->data[0] + (gsize) y * img->stride[0] + x;
        const guint8 *u = img->data[1] + (gsize) (y / 2) * img->stride[1] + x / 2;
        const guint8 *v = img->data[2] + (gsize) (y / 2) * img->stride[2] + x / 2;

        yuv_to_rgb (*yy, *u, *v, one);
      } else {
        const guint8 *p = img->data[0] + (gsize) y * img->stride[0] + 4 * x;
        gint ro, go, bo;

        rgb_offsets (img->format, &ro, &go, &bo);
        one[0] = p[ro];
        one[1] = p[go];
        one[2] = p[bo];
      }
      acc[0] += one[0];
      acc[1] += one[1];
      acc[2] += one[2];
      n++;
    }
  if (n == 0)
    return FALSE;
  for (gint c = 0; c < 3; c++)
    rgb[c] = acc[c] / n;
  return TRUE;
}

/* ---- polygons in the face's frame ------------------------------------------------ */

#define MAX_POLY 8

typedef struct {
  guint  n;
  double x[MAX_POLY], y[MAX_POLY];   /* image pixels */
} Poly;

static void
poly_from (Poly *p, const double *xy, const guint *ids, guint n)
{
  p->n = n;
  for (guint i = 0; i < n; i++) {
    p->x[i] = xy[2 * ids[i]];
    p->y[i] = xy[2 * ids[i] + 1];
  }
}

static void
poly_bounds (const Poly *p, double *x0, double *y0, double *x1, double *y1)
{
  *x0 = *y0 = G_MAXDOUBLE;
  *x1 = *y1 = -G_MAXDOUBLE;
  for (guint i = 0; i < p->n; i++) {
    *x0 = MIN (*x0, p->x[i]);
    *x1 = MAX (*x1, p->x[i]);
    *y0 = MIN (*y0, p->y[i]);
    *y1 = MAX (*y1, p->y[i]);
  }
}

/* Distance from (x, y) to the polygon's outline, positive inside, negative outside. */
static double
poly_depth (const Poly *p, double x, double y)
{
  gboolean inside = FALSE;
  double best = G_MAXDOUBLE;

  for (guint i = 0, j = p->n - 1; i < p->n; j = i++) {
    double ax = p->x[j], ay = p->y[j], bx = p->x[i], by = p->y[i];
    double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy, t, qx, qy;

    if ((by > y) != (ay > y) && x < dx * (y - ay) / dy + ax)
      inside = !inside;
    t = l2 > 0 ? CLAMP (((x - ax) * dx + (y - ay) * dy) / l2, 0.0, 1.0) : 0.0;
    qx = ax + t * dx - x;
    qy = ay + t * dy - y;
    best = MIN (best, qx * qx + qy * qy);
  }
  return inside ? sqrt (best) : -sqrt (best);
}

/* The face-frame height (along the down vector) of a polyline at lateral
 * position s (polyline given by lateral/vertical coordinates, any order). */
static double
polyline_at (const double *ls, const double *lv, guint n, double s)
{
  gint best = -1;
  double lo = G_MAXDOUBLE, hi = -G_MAXDOUBLE;
  gint ilo = 0, ihi = 0;

  for (guint i = 0; i + 1 < n; i++) {
    double a = ls[i], b = ls[i + 1];

    if ((s >= a && s <= b) || (s >= b && s <= a)) {
      best = (gint) i;
      break;
    }
  }
  if (best >= 0) {
    double a = ls[best], b = ls[best + 1];
    double t = b != a ? (s - a) / (b - a) : 0.5;

    return lv[best] + t * (lv[best + 1] - lv[best]);
  }
  for (guint i = 0; i < n; i++) {
    if (ls[i] < lo) { lo = ls[i]; ilo = (gint) i; }
    if (ls[i] > hi) { hi = ls[i]; ihi = (gint) i; }
  }
  return s < lo ? lv[ilo] : lv[ihi];
}

/* ---- the cavity ------------------------------------------------------------------ */

typedef struct {
  Poly poly;              /* inner lips 60…67 */
  double opacity;
  double feather;         /* soft edge width, pixels */
  double depth_scale;     /* distance inside at which the cavity is darkest */
  gboolean teeth;
  double cx, cy, ex, ey, ux, uy;   /* mouth centre and face axes */
  double half_width;      /* half the inner mouth width */
  double up_s[5], up_v[5], lo_s[5], lo_v[5];   /* upper / lower inner lip lines */
  double upper_teeth, lower_teeth;             /* visible heights */
} Cavity;

static gboolean
cavity_shader (double x, double y, gconstpointer data, double *alpha, double *rgb)
{
  const Cavity *c = data;
  double d = poly_depth (&c->poly, x, y), t;

  if (d <= 0)
    return FALSE;
  *alpha = c->opacity * smoothstep (0.0, c->feather, d);
  t = smoothstep (0.0, c->depth_scale, d);
  for (gint k = 0; k < 3; k++)
    rgb[k] = cavity_edge[k] + t * (cavity_deep[k] - cavity_edge[k]);
  if (c->teeth) {
    double s = (x - c->cx) * c->ex + (y - c->cy) * c->ey;
    double v = (x - c->cx) * c->ux + (y - c->cy) * c->uy;
    double lat = fabs (s) / MAX (c->half_width, 1e-6);
    double below_upper = v - polyline_at (c->up_s, c->up_v, 5, s);
    double above_lower = polyline_at (c->lo_s, c->lo_v, 5, s) - v;
    double shade = 1.0 - 0.55 * lat * lat;
    double edge;

    if (lat < 0.85 && below_upper < c->upper_teeth) {
      edge = smoothstep (c->upper_teeth, c->upper_teeth - 1.0, below_upper)
          * smoothstep (0.85, 0.7, lat);
      for (gint k = 0; k < 3; k++)
        rgb[k] += edge * (teeth_upper[k] * shade - rgb[k]);
    } else if (lat < 0.75 && above_lower < c->lower_teeth) {
      edge = smoothstep (c->lower_teeth, c->lower_teeth - 1.0, above_lower)
          * smoothstep (0.75, 0.6, lat);
      for (gint k = 0; k < 3; k++)
        rgb[k] += edge * (teeth_lower[k] * shade - rgb[k]);
    }
  }
  return TRUE;
}

static void
render_cavity (VpImage *dst, const double *src68, const double *dst68, gboolean teeth)
{
  static const guint inner[8] = { 60, 61, 62, 63, 64, 65, 66, 67 };
  static const guint upper[5] = { 60, 61, 62, 63, 64 };
  static const guint lower[5] = { 60, 67, 66, 65, 64 };
  double opening = vp_mouth_opening (src68, dst68);
  double w, gap, x0, y0, x1, y1;
  Cavity c;

  if (opening <= 0)
    return;
  memset (&c, 0, sizeof (c));
  poly_from (&c.poly, dst68, inner, 8);
  face_axes (dst68, &c.ex, &c.ey, &c.ux, &c.uy);
  w = mouth_width (dst68);
  gap = pair_gap (dst68, lip_pairs, 3, c.ux, c.uy);
  c.opacity = opening;
  c.feather = CLAMP (0.2 * gap, 0.75, 0.04 * w + 1.0);
  c.depth_scale = MAX (1.0, 0.4 * gap);
  c.teeth = teeth;
  c.cx = c.cy = 0;
  for (guint i = 0; i < 8; i++) {
    c.cx += c.poly.x[i] / 8;
    c.cy += c.poly.y[i] / 8;
  }
  for (guint i = 0; i < 5; i++) {
    double ax = dst68[2 * upper[i]] - c.cx, ay = dst68[2 * upper[i] + 1] - c.cy;
    double bx = dst68[2 * lower[i]] - c.cx, by = dst68[2 * lower[i] + 1] - c.cy;

    c.up_s[i] = ax * c.ex + ay * c.ey;
    c.up_v[i] = ax * c.ux + ay * c.uy;
    c.lo_s[i] = bx * c.ex + by * c.ey;
    c.lo_v[i] = bx * c.ux + by * c.uy;
  }
  c.half_width = 0.5 * hypot (dst68[2 * 64] - dst68[2 * 60], dst68[2 * 64 + 1] - dst68[2 * 60 + 1]);
  c.upper_teeth = MIN (0.16 * w, 0.40 * gap);
  c.lower_teeth = MIN (0.08 * w, 0.18 * gap);
  poly_bounds (&c.poly, &x0, &y0, &x1, &y1);
  paint (dst, x0 - 1, y0 - 1, x1 + 1, y1 + 1, cavity_shader, &c);
}

/* ---- eyelids --------------------------------------------------------------------- */

typedef struct {
  Poly poly;              /* eye contour 36…41 or 42…47 */
  double opacity;
  double feather;
  double lid[3];          /* lid colour */
  double cx, cy, ex, ey, ux, uy;
  double lo_s[4], lo_v[4];   /* lower lid line, corner to corner */
  double lash;            /* lash line thickness */
} Lid;

static gboolean
lid_shader (double x, double y, gconstpointer data, double *alpha, double *rgb)
{
  const Lid *l = data;
  double d = poly_depth (&l->poly, x, y), s, v, above, dark;

  if (d <= -l->feather)
    return FALSE;
  *alpha = l->opacity * smoothstep (-l->feather, l->feather, d);
  s = (x - l->cx) * l->ex + (y - l->cy) * l->ey;
  v = (x - l->cx) * l->ux + (y - l->cy) * l->uy;
  above = polyline_at (l->lo_s, l->lo_v, 4, s) - v;
  dark = 0.55 * smoothstep (l->lash, 0.0, fabs (above)) * smoothstep (0.8, 1.0, l->opacity);
  for (gint k = 0; k < 3; k++)
    rgb[k] = l->lid[k] * (1.0 - dark);
  return TRUE;
}

static void
render_lid (VpImage *dst, const double *src68, const double *dst68, guint e)
{
  static const guint contour[2][6] = { { 36, 37, 38, 39, 40, 41 }, { 42, 43, 44, 45, 46, 47 } };
  static const guint lower[2][4] = { { 36, 41, 40, 39 }, { 42, 47, 46, 45 } };
  double closure = vp_mouth_eye_closure (src68, dst68, e);
  double w, x0, y0, x1, y1, sx, sy;
  const guint *ids = contour[e];
  Lid l;

  if (closure <= 0.5)
    return;
  memset (&l, 0, sizeof (l));
  poly_from (&l.poly, dst68, ids, 6);
  face_axes (dst68, &l.ex, &l.ey, &l.ux, &l.uy);
  w = hypot (dst68[2 * ids[3]] - dst68[2 * ids[0]], dst68[2 * ids[3] + 1] - dst68[2 * ids[0] + 1]);
  l.opacity = smoothstep (0.5, 0.95, closure);
  l.feather = CLAMP (0.05 * w, 0.5, 3.0);
  l.lash = MAX (0.8, 0.06 * w);
  for (guint i = 0; i < 6; i++) {
    l.cx += l.poly.x[i] / 6;
    l.cy += l.poly.y[i] / 6;
  }
  for (guint i = 0; i < 4; i++) {
    double ax = dst68[2 * lower[e][i]] - l.cx, ay = dst68[2 * lower[e][i] + 1] - l.cy;

    l.lo_s[i] = ax * l.ex + ay * l.ey;
    l.lo_v[i] = ax * l.ux + ay * l.uy;
  }
  /* the lid's colour: the skin just above the upper lid */
  sx = 0.5 * (dst68[2 * ids[1]] + dst68[2 * ids[2]]) - 0.30 * w * l.ux;
  sy = 0.5 * (dst68[2 * ids[1] + 1] + dst68[2 * ids[2] + 1]) - 0.30 * w * l.uy;
  if (!sample_rgb (dst, sx, sy, MAX (1.0, 0.08 * w), l.lid))
    return;
  poly_bounds (&l.poly, &x0, &y0, &x1, &y1);
  paint (dst, x0 - l.feather - 1, y0 - l.feather - 1, x1 + l.feather + 1, y1 + l.feather + 1,
      lid_shader, &l);
}

void
vp_mouth_render (VpImage *dst, const double *src68, const double *dst68,
    const VpMouthConfig *config)
{
  for (guint i = 0; i < 2 * N68; i++)
    if (!isfinite (src68[i]) || !isfinite (dst68[i]))
      return;
  if (config->cavity)
    render_cavity (dst, src68, dst68, config->teeth);
  if (config->eyelids) {
    render_lid (dst, src68, dst68, 0);
    render_lid (dst, src68, dst68, 1);
  }
}
