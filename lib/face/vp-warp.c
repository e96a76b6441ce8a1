/* voicepuppet — piecewise-affine image warping. */
#include "vp-warp.h"

#include <math.h>
#include <stdint.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

guint
vp_image_n_planes (const VpImage *image)
{
  return image->format == VP_IMAGE_I420 ? 3 : 1;
}

void
vp_image_plane_size (const VpImage *image, guint p, gint *width, gint *height,
    gint *bytes_per_pixel)
{
  if (image->format == VP_IMAGE_I420) {
    *width = p == 0 ? image->width : (image->width + 1) / 2;
    *height = p == 0 ? image->height : (image->height + 1) / 2;
    *bytes_per_pixel = 1;
  } else {
    *width = image->width;
    *height = image->height;
    *bytes_per_pixel = 4;
  }
}

void
vp_gray_structure_tensor (const guint8 *data, gint stride, gint width, gint height, double x,
    double y, gint half, double g[3])
{
  gint cx, cy, x0, x1, y0, y1;

  g[0] = g[1] = g[2] = 0;
  if (!isfinite (x) || !isfinite (y) || fabs (x) > VP_WARP_MAX_SIDE || fabs (y) > VP_WARP_MAX_SIDE)
    return;
  cx = (gint) lround (x);
  cy = (gint) lround (y);
  x0 = MAX (cx - half, 1);
  x1 = MIN (cx + half, width - 2);
  y0 = MAX (cy - half, 1);
  y1 = MIN (cy + half, height - 2);
  for (gint v = y0; v <= y1; v++) {
    const guint8 *r = data + (gsize) v * stride;

    for (gint u = x0; u <= x1; u++) {
      double gx = 0.5 * ((double) r[u + 1] - r[u - 1]);
      double gy = 0.5 * ((double) r[u + stride] - r[u - stride]);

      g[0] += gx * gx;
      g[1] += gx * gy;
      g[2] += gy * gy;
    }
  }
}

void
vp_structure_weights (const double g[3], double ratio, double min_along, double *dir,
    double *along)
{
  double m = 0.5 * (g[0] + g[2]), r = hypot (0.5 * (g[0] - g[2]), g[1]);
  double l1 = m + r, l2 = m - r;

  *dir = 0;
  *along = 1;
  if (!(l1 > 0) || !isfinite (l1) || !(ratio > 0))
    return;
  *dir = 0.5 * atan2 (2 * g[1], g[0] - g[2]);
  *along = CLAMP (MAX (l2, 0.0) / l1 / ratio, min_along, 1.0);
}

void
vp_direction_info (double dir, double along, double w, double rot, double h[3])
{
  double th = dir + rot, c = cos (th), s = sin (th);

  h[0] = w * (c * c + along * s * s);
  h[1] = w * (1 - along) * c * s;
  h[2] = w * (s * s + along * c * c);
}

void
vp_image_copy (const VpImage *src, VpImage *dst)
{
  g_return_if_fail (src->format == dst->format && src->width == dst->width
      && src->height == dst->height);
  for (guint p = 0; p < vp_image_n_planes (src); p++) {
    gint w, h, bpp;

    vp_image_plane_size (src, p, &w, &h, &bpp);
    for (gint y = 0; y < h; y++)
      memcpy (dst->data[p] + (gsize) y * dst->stride[p], src->data[p] + (gsize) y * src->stride[p],
          (gsize) w * bpp);
  }
}

/* ---- rasterisation --------------------------------------------------------- */

/* x of the edge a–b at height y. The endpoints are put in a canonical order
 * first, so the two triangles sharing an edge compute bit-identical x. */
static inline double
edge_x (double ax, double ay, double bx, double by, double y)
{
  if (ay > by || (ay == by && ax > bx)) {
    double t;

    t = ax; ax = bx; bx = t;
    t = ay; ay = by; by = t;
  }
  return ax + (y - ay) * (bx - ax) / (by - ay);
}

typedef void (*SpanFunc) (gint y, gint x0, gint x1, gpointer data);

/* Calls span(y, x0, x1) for every row y whose pixel centres x0 … x1−1 lie
 * in the triangle (half-open on the right and at the bottom), clipped to
 * width × height. */
static void
rasterise (const double *p0, const double *p1, const double *p2, gint width, gint height,
    SpanFunc span, gpointer data)
{
  const double *v[3] = { p0, p1, p2 }, *t;
  gint y_first, y_end;

  if (!isfinite (p0[0]) || !isfinite (p0[1]) || !isfinite (p1[0]) || !isfinite (p1[1])
      || !isfinite (p2[0]) || !isfinite (p2[1]))
    return;
  /* sort by y (then x) */
  if (v[0][1] > v[1][1] || (v[0][1] == v[1][1] && v[0][0] > v[1][0])) { t = v[0]; v[0] = v[1]; v[1] = t; }
  if (v[1][1] > v[2][1] || (v[1][1] == v[2][1] && v[1][0] > v[2][0])) { t = v[1]; v[1] = v[2]; v[2] = t; }
  if (v[0][1] > v[1][1] || (v[0][1] == v[1][1] && v[0][0] > v[1][0])) { t = v[0]; v[0] = v[1]; v[1] = t; }
  if (v[2][1] <= v[0][1])
    return;
  if (v[0][1] > height + 1.0 || v[2][1] < -1.0)
    return;
  y_first = (gint) ceil (MAX (v[0][1], -1.0) - 0.5);
  y_end = (gint) ceil (MIN (v[2][1], height + 1.0) - 0.5);
  y_first = MAX (y_first, 0);
  y_end = MIN (y_end, height);
  for (gint y = y_first; y < y_end; y++) {
    double yc = y + 0.5, xa, xb;
    gint x0, x1;

    xa = edge_x (v[0][0], v[0][1], v[2][0], v[2][1], yc);
    if (yc < v[1][1])
      xb = edge_x (v[0][0], v[0][1], v[1][0], v[1][1], yc);
    else
      xb = edge_x (v[1][0], v[1][1], v[2][0], v[2][1], yc);
    if (xa > xb) {
      double tt = xa;

      xa = xb;
      xb = tt;
    }
    if (xb <= 0.0 || xa >= width)
      continue;
    x0 = (gint) ceil (MAX (xa, -1.0) - 0.5);
    x1 = (gint) ceil (MIN (xb, width + 1.0) - 0.5);
    x0 = MAX (x0, 0);
    x1 = MIN (x1, width);
    if (x1 > x0)
      span (y, x0, x1, data);
  }
}

/* ---- sampling ---------------------------------------------------------------- */

typedef struct {
  const guint8 *src;
  gint src_stride, src_w, src_h;
  guint8 *dst;
  gint dst_stride;
  gint bpp;
  /* source position (source pixel-index space, i.e. centre of pixel 0 at 0)
   * of destination pixel centre (x + ½, y + ½): u = a·x + b·y + c */
  double a, b, c, d, e, f;
} WarpSpan;

#define FIX 65536.0

static inline guint32
load32 (const guint8 *p)
{
  guint32 v;

  memcpy (&v, p, 4);
  return v;
}

/* Bilinear blend of four packed 4-byte pixels, two channels at a time. */
static inline guint32
blend4 (guint32 p00, guint32 p01, guint32 p10, guint32 p11, guint32 fx, guint32 fy)
{
  const guint32 m = 0x00FF00FFu, r = 0x00800080u;
  guint32 gx = 256 - fx, gy = 256 - fy;
  guint32 rb0 = ((((p00 & m) * gx + (p01 & m) * fx) + r) >> 8) & m;
  guint32 ga0 = (((((p00 >> 8) & m) * gx + ((p01 >> 8) & m) * fx) + r) >> 8) & m;
  guint32 rb1 = ((((p10 & m) * gx + (p11 & m) * fx) + r) >> 8) & m;
  guint32 ga1 = (((((p10 >> 8) & m) * gx + ((p11 >> 8) & m) * fx) + r) >> 8) & m;
  guint32 rb = (((rb0 * gy + rb1 * fy) + r) >> 8) & m;
  guint32 ga = (((ga0 * gy + ga1 * fy) + r) >> 8) & m;

  return rb | (ga << 8);
}

static inline guint8
blend1 (guint p00, guint p01, guint p10, guint p11, guint fx, guint fy)
{
  guint gx = 256 - fx, gy = 256 - fy;

  return (guint8) (((p00 * gx + p01 * fx) * gy + (p10 * gx + p11 * fx) * fy + 32768) >> 16);
}

/* Pixels i of a span (u = u0 + i·du) for which lo ≤ u < hi: [*first, *end). */
static void
valid_range (int64_t u0, int64_t du, int64_t lo, int64_t hi, gint n, gint *first, gint *end)
{
  int64_t a = 0, b = n;     /* half-open candidate range */

  if (du == 0) {
    if (u0 < lo || u0 >= hi)
      a = b = 0;
  } else if (du > 0) {
    /* u0 + i du ≥ lo ⇔ i ≥ ⌈(lo − u0) / du⌉;  u0 + i du < hi ⇔ i < ⌈(hi − u0) / du⌉ */
    int64_t l = lo - u0, h = hi - u0;

    a = l <= 0 ? 0 : (l + du - 1) / du;
    b = h <= 0 ? 0 : (h + du - 1) / du;
  } else {
    int64_t d = -du, l = u0 - hi, h = u0 - lo;   /* u0 − i d < hi ⇔ i > (u0 − hi) / d */

    a = l < 0 ? 0 : l / d + 1;
    b = h < 0 ? 0 : h / d + 1;
  }
  a = CLAMP (a, 0, n);
  b = CLAMP (b, 0, n);
  *first = (gint) a;
  *end = (gint) MAX (a, b);
}

/* Clamped samples (near the source's edges), pixels [i0, i1) of a span. */
static void
span_clamped (const WarpSpan *w, guint8 *out, int64_t u0, int64_t v0, int64_t du, int64_t dv,
    gint i0, gint i1)
{
  const int64_t u_lim = (int64_t) (w->src_w - 1) << 16, v_lim = (int64_t) (w->src_h - 1) << 16;

  for (gint i = i0; i < i1; i++) {
    int64_t u = u0 + du * i, v = v0 + dv * i;
    int64_t uc = CLAMP (u, 0, u_lim), vc = CLAMP (v, 0, v_lim);
    gint ix = (gint) (uc >> 16), iy = (gint) (vc >> 16);
    gint ix1 = MIN (ix + 1, w->src_w - 1), iy1 = MIN (iy + 1, w->src_h - 1);
    guint fx = (guint) (uc >> 8) & 0xFF, fy = (guint) (vc >> 8) & 0xFF;
    const guint8 *r0 = w->src + (gsize) iy * w->src_stride;
    const guint8 *r1 = w->src + (gsize) iy1 * w->src_stride;

    if (w->bpp == 4) {
      guint32 p = blend4 (load32 (r0 + 4 * ix), load32 (r0 + 4 * ix1), load32 (r1 + 4 * ix),
          load32 (r1 + 4 * ix1), fx, fy);

      memcpy (out + 4 * i, &p, 4);
    } else {
      out[i] = blend1 (r0[ix], r0[ix1], r1[ix], r1[ix1], fx, fy);
    }
  }
}

/* Unclamped samples: every sample and its right and lower neighbours lie
 * inside the source. */
static void
span_fast4 (const WarpSpan *w, guint8 *out, int32_t u, int32_t v, int32_t du, int32_t dv, gint n)
{
  const guint8 *src = w->src;
  const gsize stride = (gsize) w->src_stride;
#ifdef __SSE2__
  const __m128i zero = _mm_setzero_si128 (), round = _mm_set1_epi16 (128);
  const __m128i c256 = _mm_set1_epi16 (256);

  for (gint i = 0; i < n; i++, u += du, v += dv) {
    const guint8 *s = src + (gsize) (v >> 16) * stride + (gsize) (u >> 16) * 4;
    const __m128i fy = _mm_set1_epi16 ((short) (((guint32) v >> 8) & 0xFF));
    const short fx = (short) (((guint32) u >> 8) & 0xFF);
    /* weights (256 − fx) for the left pixel's lanes, fx for the right's */
    const __m128i wx = _mm_setr_epi16 (256 - fx, 256 - fx, 256 - fx, 256 - fx, fx, fx, fx, fx);
    __m128i top = _mm_unpacklo_epi8 (_mm_loadl_epi64 ((const __m128i *) s), zero);
    __m128i bot = _mm_unpacklo_epi8 (_mm_loadl_epi64 ((const __m128i *) (s + stride)), zero);
    __m128i col, row;

    /* vertical: top·(256 − fy) + bottom·fy, then horizontal on the halves */
    col = _mm_add_epi16 (_mm_mullo_epi16 (top, _mm_sub_epi16 (c256, fy)), _mm_mullo_epi16 (bot, fy));
    col = _mm_srli_epi16 (_mm_add_epi16 (col, round), 8);
    row = _mm_mullo_epi16 (col, wx);
    row = _mm_add_epi16 (row, _mm_srli_si128 (row, 8));
    row = _mm_srli_epi16 (_mm_add_epi16 (row, round), 8);
    {
      guint32 p = (guint32) _mm_cvtsi128_si32 (_mm_packus_epi16 (row, zero));

      memcpy (out + 4 * i, &p, 4);
    }
  }
#else
  for (gint i = 0; i < n; i++, u += du, v += dv) {
    const guint8 *s = src + (gsize) (v >> 16) * stride + (gsize) (u >> 16) * 4;
    guint32 p = blend4 (load32 (s), load32 (s + 4), load32 (s + stride), load32 (s + stride + 4),
        ((guint32) u >> 8) & 0xFF, ((guint32) v >> 8) & 0xFF);

    memcpy (out + 4 * i, &p, 4);
  }
#endif
}

static void
span_fast1 (const WarpSpan *w, guint8 *out, int32_t u, int32_t v, int32_t du, int32_t dv, gint n)
{
  const guint8 *src = w->src;
  const gsize stride = (gsize) w->src_stride;

  for (gint i = 0; i < n; i++, u += du, v += dv) {
    const guint8 *s = src + (gsize) (v >> 16) * stride + (gsize) (u >> 16);
    const guint fx = ((guint) u >> 8) & 0xFF, fy = ((guint) v >> 8) & 0xFF;
    guint c0 = (s[0] * (256 - fy) + s[stride] * fy + 128) >> 8;
    guint c1 = (s[1] * (256 - fy) + s[stride + 1] * fy + 128) >> 8;

    out[i] = (guint8) ((c0 * (256 - fx) + c1 * fx + 128) >> 8);
  }
}

static void
warp_span (gint y, gint x0, gint x1, gpointer data)
{
  const WarpSpan *w = data;
  const double xc = x0 + 0.5, yc = y + 0.5;
  const gint n = x1 - x0;
  const int64_t u0 = llround ((w->a * xc + w->b * yc + w->c) * FIX);
  const int64_t v0 = llround ((w->d * xc + w->e * yc + w->f) * FIX);
  const int64_t du = llround (w->a * FIX), dv = llround (w->d * FIX);
  const int64_t u_lim = (int64_t) (w->src_w - 1) << 16, v_lim = (int64_t) (w->src_h - 1) << 16;
  guint8 *out = w->dst + (gsize) y * w->dst_stride + (gsize) x0 * w->bpp;
  gint a0, a1, b0, b1, f0, f1;

  /* the fast middle: pixels whose sample and its right/lower neighbours are inside */
  valid_range (u0, du, 0, u_lim, n, &a0, &a1);
  valid_range (v0, dv, 0, v_lim, n, &b0, &b1);
  f0 = MAX (a0, b0);
  f1 = MIN (a1, b1);
  if (f1 <= f0 || llabs (du) >= (1 << 30) || llabs (dv) >= (1 << 30)) {
    span_clamped (w, out, u0, v0, du, dv, 0, n);
    return;
  }
  span_clamped (w, out, u0, v0, du, dv, 0, f0);
  if (w->bpp == 4)
    span_fast4 (w, out + 4 * f0, (int32_t) (u0 + du * f0), (int32_t) (v0 + dv * f0),
        (int32_t) du, (int32_t) dv, f1 - f0);
  else
    span_fast1 (w, out + f0, (int32_t) (u0 + du * f0), (int32_t) (v0 + dv * f0), (int32_t) du,
        (int32_t) dv, f1 - f0);
  span_clamped (w, out, u0, v0, du, dv, f1, n);
}

/* Affine map from destination continuous coordinates to source index
 * coordinates for one triangle; FALSE when the destination is degenerate. */
static gboolean
triangle_affine (const double *s0, const double *s1, const double *s2, const double *d0,
    const double *d1, const double *d2, WarpSpan *w)
{
  double ex1 = d1[0] - d0[0], ey1 = d1[1] - d0[1];
  double ex2 = d2[0] - d0[0], ey2 = d2[1] - d0[1];
  double det = ex1 * ey2 - ex2 * ey1;
  double su1 = s1[0] - s0[0], sv1 = s1[1] - s0[1];
  double su2 = s2[0] - s0[0], sv2 = s2[1] - s0[1];

  if (!(fabs (det) > 1e-12))
    return FALSE;
  /* [u v]ᵀ = S E⁻¹ ([x y]ᵀ − d0) + s0 − ½ */
  w->a = (su1 * ey2 - su2 * ey1) / det;
  w->b = (su2 * ex1 - su1 * ex2) / det;
  w->d = (sv1 * ey2 - sv2 * ey1) / det;
  w->e = (sv2 * ex1 - sv1 * ex2) / det;
  w->c = s0[0] - 0.5 - w->a * d0[0] - w->b * d0[1];
  w->f = s0[1] - 0.5 - w->d * d0[0] - w->e * d0[1];
  return isfinite (w->a) && isfinite (w->b) && isfinite (w->c) && isfinite (w->d)
      && isfinite (w->e) && isfinite (w->f);
}

void
vp_warp_triangles (const VpImage *src, VpImage *dst, const double *src_xy,
    const double *dst_xy, const guint *tris, guint n_tris, const guint8 *skip)
{
  g_return_if_fail (src != NULL && dst != NULL && src->format == dst->format);
  g_return_if_fail (src->width > 0 && src->height > 0 && src->width <= VP_WARP_MAX_SIDE
      && src->height <= VP_WARP_MAX_SIDE);
  g_return_if_fail (dst->width > 0 && dst->height > 0 && dst->width <= VP_WARP_MAX_SIDE
      && dst->height <= VP_WARP_MAX_SIDE);

  for (guint p = 0; p < vp_image_n_planes (src); p++) {
    /* chroma planes: the same mesh at half scale (chroma sites centred) */
    const double k = p == 0 ? 1.0 : 0.5;
    gint sw, sh, dw, dh, bpp;
    WarpSpan w;

    vp_image_plane_size (src, p, &sw, &sh, &bpp);
    vp_image_plane_size (dst, p, &dw, &dh, &bpp);
    w.src = src->data[p];
    w.src_stride = src->stride[p];
    w.src_w = sw;
    w.src_h = sh;
    w.dst = dst->data[p];
    w.dst_stride = dst->stride[p];
    w.bpp = bpp;
    for (guint t = 0; t < n_tris; t++) {
      const guint *tri = tris + 3 * t;
      double s[3][2], d[3][2];

      if (skip != NULL && skip[t])
        continue;
      for (gint j = 0; j < 3; j++) {
        s[j][0] = k * src_xy[2 * tri[j]];
        s[j][1] = k * src_xy[2 * tri[j] + 1];
        d[j][0] = k * dst_xy[2 * tri[j]];
        d[j][1] = k * dst_xy[2 * tri[j] + 1];
      }
      if (!triangle_affine (s[0], s[1], s[2], d[0], d[1], d[2], &w))
        continue;
      rasterise (d[0], d[1], d[2], dw, dh, warp_span, &w);
    }
  }
}

guint
vp_warp_mesh (const VpImage *src, VpImage *dst, const double *src_xy, const double *dst_xy,
    const guint *tris, guint n_tris, guint8 *moved)
{
  gboolean same = src->width == dst->width && src->height == dst->height;
  guint8 stack_flags[512];
  guint8 *skip = moved != NULL ? moved : n_tris <= sizeof (stack_flags) ? stack_flags
      : g_malloc (n_tris);
  guint n_moved = 0;

  for (guint t = 0; t < n_tris; t++) {
    gboolean m = !same;

    for (gint j = 0; j < 3 && !m; j++) {
      guint v = tris[3 * t + j];

      m = src_xy[2 * v] != dst_xy[2 * v] || src_xy[2 * v + 1] != dst_xy[2 * v + 1];
    }
    skip[t] = m ? 0 : 1;
    n_moved += m ? 1 : 0;
  }
  if (same)
    vp_image_copy (src, dst);
  vp_warp_triangles (src, dst, src_xy, dst_xy, tris, n_tris, skip);
  if (moved != NULL)
    for (guint t = 0; t < n_tris; t++)
      moved[t] = !skip[t];
  else if (skip != stack_flags)
    g_free (skip);
  return n_moved;
}

typedef struct {
  guint8 *count;
  gint width;
} CoverSpan;

static void
cover_span (gint y, gint x0, gint x1, gpointer data)
{
  const CoverSpan *c = data;
  guint8 *row = c->count + (gsize) y * c->width;

  for (gint x = x0; x < x1; x++)
    if (row[x] < 255)
      row[x]++;
}

void
vp_warp_coverage (const double *xy, const guint *tris, guint n_tris, gint width, gint height,
    guint8 *count)
{
  CoverSpan c = { count, width };

  for (guint t = 0; t < n_tris; t++) {
    const guint *tri = tris + 3 * t;

    rasterise (xy + 2 * tri[0], xy + 2 * tri[1], xy + 2 * tri[2], width, height, cover_span, &c);
  }
}
