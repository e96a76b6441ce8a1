/* voicepuppet — similarity alignment and head-pose separation. */
#include "vp-shape.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/vp-error.h"
#include "core/vp-file.h"

/* a points file larger than this is refused before it is read */
#define VP_POINTS_MAX_FILE_SIZE (G_GUINT64_CONSTANT (16) << 20)

void
vp_pose_init (VpPose *pose)
{
  pose->tx = pose->ty = 0.0;
  pose->scale = 1.0;
  pose->rotation = 0.0;
}

void
vp_pose_to_affine (const VpPose *pose, double m[6])
{
  double c = pose->scale * cos (pose->rotation), s = pose->scale * sin (pose->rotation);

  m[0] = c;
  m[1] = -s;
  m[2] = pose->tx;
  m[3] = s;
  m[4] = c;
  m[5] = pose->ty;
}

void
vp_pose_apply (const VpPose *pose, const double *in, guint n, double *out)
{
  double m[6];

  vp_pose_to_affine (pose, m);
  vp_affine_apply (m, in, n, out);
}

void
vp_pose_remove (const VpPose *pose, const double *in, guint n, double *out)
{
  double c = cos (pose->rotation) / pose->scale, s = sin (pose->rotation) / pose->scale;

  for (guint i = 0; i < n; i++) {
    double x = in[2 * i] - pose->tx, y = in[2 * i + 1] - pose->ty;

    out[2 * i] = c * x + s * y;
    out[2 * i + 1] = -s * x + c * y;
  }
}

static gboolean
centroid_radius (const double *pts, guint n, double *cx, double *cy, double *r)
{
  double sx = 0, sy = 0, ss = 0;

  if (n == 0)
    return FALSE;
  for (guint i = 0; i < n; i++) {
    sx += pts[2 * i];
    sy += pts[2 * i + 1];
  }
  sx /= n;
  sy /= n;
  for (guint i = 0; i < n; i++) {
    double dx = pts[2 * i] - sx, dy = pts[2 * i + 1] - sy;

    ss += dx * dx + dy * dy;
  }
  *cx = sx;
  *cy = sy;
  *r = sqrt (ss / n);
  return isfinite (*r) && *r > 1e-12;
}

gboolean
vp_shape_normalise (const double *pts, guint n, double *out)
{
  double cx, cy, r;

  if (!centroid_radius (pts, n, &cx, &cy, &r))
    return FALSE;
  for (guint i = 0; i < n; i++) {
    out[2 * i] = (pts[2 * i] - cx) / r;
    out[2 * i + 1] = (pts[2 * i + 1] - cy) / r;
  }
  return TRUE;
}

gboolean
vp_shape_pose (const double *pts, const double *mean, guint n, VpPose *pose, double *norm)
{
  double cx, cy, r, mx = 0, my = 0, a = 0, b = 0;

  if (!centroid_radius (pts, n, &cx, &cy, &r))
    return FALSE;
  for (guint i = 0; i < n; i++) {
    mx += mean[2 * i];
    my += mean[2 * i + 1];
  }
  mx /= n;
  my /= n;
  /* the rotation θ maximising Σ (R(θ) m_i) · p_i: tan θ = Σ m × p / Σ m · p */
  for (guint i = 0; i < n; i++) {
    double ux = mean[2 * i] - mx, uy = mean[2 * i + 1] - my;
    double px = pts[2 * i] - cx, py = pts[2 * i + 1] - cy;

    a += ux * px + uy * py;
    b += ux * py - uy * px;
  }
  if (!isfinite (a) || !isfinite (b) || (a == 0 && b == 0))
    return FALSE;
  pose->tx = cx;
  pose->ty = cy;
  pose->scale = r;
  pose->rotation = atan2 (b, a);
  if (norm)
    vp_pose_remove (pose, pts, n, norm);
  return TRUE;
}

gboolean
vp_similarity_fit (const double *src, const double *dst, const double *weights, guint n,
    double m[6])
{
  double sw = 0, sx = 0, sy = 0, dx = 0, dy = 0, suu = 0, a = 0, b = 0;

  for (guint i = 0; i < n; i++) {
    double w = weights ? MAX (weights[i], 0.0) : 1.0;

    sw += w;
    sx += w * src[2 * i];
    sy += w * src[2 * i + 1];
    dx += w * dst[2 * i];
    dy += w * dst[2 * i + 1];
  }
  if (!(sw > 0))
    return FALSE;
  sx /= sw;
  sy /= sw;
  dx /= sw;
  dy /= sw;
  for (guint i = 0; i < n; i++) {
    double w = weights ? MAX (weights[i], 0.0) : 1.0;
    double ux = src[2 * i] - sx, uy = src[2 * i + 1] - sy;
    double vx = dst[2 * i] - dx, vy = dst[2 * i + 1] - dy;

    suu += w * (ux * ux + uy * uy);
    a += w * (ux * vx + uy * vy);
    b += w * (ux * vy - uy * vx);
  }
  if (!(suu > 1e-12 * sw) || !isfinite (a) || !isfinite (b))
    return FALSE;
  a /= suu;
  b /= suu;
  m[0] = a;
  m[1] = -b;
  m[3] = b;
  m[4] = a;
  m[2] = dx - (a * sx - b * sy);
  m[5] = dy - (b * sx + a * sy);
  return TRUE;
}

void
vp_similarity_decompose (const double m[6], double *scale, double *rotation, double *tx,
    double *ty)
{
  /* the similarity part of m: average the two column estimates */
  double a = 0.5 * (m[0] + m[4]), b = 0.5 * (m[3] - m[1]);

  if (scale)
    *scale = sqrt (a * a + b * b);
  if (rotation)
    *rotation = atan2 (b, a);
  if (tx)
    *tx = m[2];
  if (ty)
    *ty = m[5];
}

void
vp_affine_apply (const double m[6], const double *in, guint n, double *out)
{
  for (guint i = 0; i < n; i++) {
    double x = in[2 * i], y = in[2 * i + 1];

    out[2 * i] = m[0] * x + m[1] * y + m[2];
    out[2 * i + 1] = m[3] * x + m[4] * y + m[5];
  }
}

void
vp_affine_compose (const double a[6], const double b[6], double out[6])
{
  double r[6];

  r[0] = a[0] * b[0] + a[1] * b[3];
  r[1] = a[0] * b[1] + a[1] * b[4];
  r[2] = a[0] * b[2] + a[1] * b[5] + a[2];
  r[3] = a[3] * b[0] + a[4] * b[3];
  r[4] = a[3] * b[1] + a[4] * b[4];
  r[5] = a[3] * b[2] + a[4] * b[5] + a[5];
  memcpy (out, r, sizeof r);
}

gboolean
vp_affine_invert (const double m[6], double out[6])
{
  double det = m[0] * m[4] - m[1] * m[3], r[6];

  if (!isfinite (det) || fabs (det) < 1e-300)
    return FALSE;
  r[0] = m[4] / det;
  r[1] = -m[1] / det;
  r[3] = -m[3] / det;
  r[4] = m[0] / det;
  r[2] = -(r[0] * m[2] + r[1] * m[5]);
  r[5] = -(r[3] * m[2] + r[4] * m[5]);
  memcpy (out, r, sizeof r);
  return TRUE;
}

double *
vp_shape_load_points (const char *path, guint *n, GError **error)
{
  g_autoptr (GBytes) bytes = NULL;
  g_auto (GStrv) lines = NULL;
  GArray *pts;
  guint line_no = 0;

  *n = 0;
  bytes = vp_file_read (path, VP_POINTS_MAX_FILE_SIZE, "a points file", error);
  if (bytes == NULL)
    return NULL;
  pts = g_array_new (FALSE, FALSE, sizeof (double));
  lines = g_strsplit (g_bytes_get_data (bytes, NULL), "\n", -1);
  for (gchar **l = lines; *l; l++) {
    gchar *s = g_strstrip (*l), *end;
    double x, y;

    line_no++;
    if (*s == '\0' || *s == '#')
      continue;
    errno = 0;
    x = g_ascii_strtod (s, &end);
    if (end == s)
      goto bad;
    s = end;
    while (*s == ' ' || *s == '\t' || *s == ',')
      s++;
    y = g_ascii_strtod (s, &end);
    if (end == s || errno != 0 || !isfinite (x) || !isfinite (y))
      goto bad;
    while (*end == ' ' || *end == '\t' || *end == '\r')
      end++;
    if (*end != '\0')
      goto bad;
    g_array_append_val (pts, x);
    g_array_append_val (pts, y);
  }
  if (pts->len < 6) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "%s holds %u points; at least 3 are needed", path, pts->len / 2);
    g_array_free (pts, TRUE);
    return NULL;
  }
  *n = pts->len / 2;
  return (double *) g_array_free (pts, FALSE);

bad:
  g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
      "%s, line %u: expected two numbers “x y” (pixels)", path, line_no);
  g_array_free (pts, TRUE);
  return NULL;
}

gboolean
vp_shape_points_fit_frame (const double *pts, guint n, gint width, gint height, GError **error)
{
  for (guint i = 0; i < n; i++) {
    double x = pts[2 * i], y = pts[2 * i + 1];

    if (!(x >= -0.5 * width && x <= 1.5 * width && y >= -0.5 * height && y <= 1.5 * height)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "landmark %u (%.1f, %.1f) lies far outside the %d × %d image: are the points "
          "for this image?", i, x, y, width, height);
      return FALSE;
    }
  }
  return TRUE;
}
