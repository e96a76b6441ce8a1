/* Tests of lib/face/vp-shape (similarity alignment, head-pose separation,
 * points files) and lib/face/vp-springs (the spring mesh). */
#include <math.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>

#include "core/vp-linalg.h"
#include "face/vp-layout.h"
#include "face/vp-shape.h"
#include "face/vp-springs.h"

#define N VP_IBUG68_N_POINTS

static double
max_diff (const double *a, const double *b, guint n)
{
  double m = 0;

  for (guint i = 0; i < n; i++)
    m = MAX (m, fabs (a[i] - b[i]));
  return m;
}

static void
test_pose_roundtrip (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  VpPose pose = { 312.5, 201.25, 47.0, 0.3 }, est;
  double img[2 * N], norm[2 * N], back[2 * N], m[6], inv[6], id[6];

  vp_pose_apply (&pose, mean, N, img);
  g_assert_true (vp_shape_pose (img, mean, N, &est, norm));
  g_assert_cmpfloat_with_epsilon (est.tx, pose.tx, 1e-9);
  g_assert_cmpfloat_with_epsilon (est.ty, pose.ty, 1e-9);
  g_assert_cmpfloat_with_epsilon (est.scale, pose.scale, 1e-9);
  g_assert_cmpfloat_with_epsilon (est.rotation, pose.rotation, 1e-12);
  /* the normalised shape of a posed mean is the mean */
  g_assert_cmpfloat (max_diff (norm, mean, 2 * N), <, 1e-12);
  vp_pose_remove (&est, img, N, back);
  g_assert_cmpfloat (max_diff (back, mean, 2 * N), <, 1e-12);
  /* affine forms agree and invert */
  vp_pose_to_affine (&pose, m);
  vp_affine_apply (m, mean, N, back);
  g_assert_cmpfloat (max_diff (back, img, 2 * N), <, 1e-9);
  g_assert_true (vp_affine_invert (m, inv));
  vp_affine_compose (m, inv, id);
  g_assert_cmpfloat (fabs (id[0] - 1) + fabs (id[1]) + fabs (id[2]) + fabs (id[3])
      + fabs (id[4] - 1) + fabs (id[5]), <, 1e-9);
}

/* Pose of a deformed shape: normalised frame exactly (centroid 0, RMS 1),
 * rotation unchanged by a symmetric deformation. */
static void
test_pose_nonrigid (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  VpPose pose = { 100, 80, 30, -0.2 }, est;
  double shape[2 * N], img[2 * N], norm[2 * N], cx = 0, cy = 0, r2 = 0;

  memcpy (shape, mean, sizeof shape);
  /* open the mouth symmetrically: lower lip and chin down */
  for (guint i = 55; i <= 59; i++)
    shape[2 * i + 1] += 0.1;
  for (guint i = 65; i <= 67; i++)
    shape[2 * i + 1] += 0.1;
  for (guint i = 6; i <= 10; i++)
    shape[2 * i + 1] += 0.08;
  vp_pose_apply (&pose, shape, N, img);
  g_assert_true (vp_shape_pose (img, mean, N, &est, norm));
  for (guint i = 0; i < N; i++) {
    cx += norm[2 * i];
    cy += norm[2 * i + 1];
    r2 += norm[2 * i] * norm[2 * i] + norm[2 * i + 1] * norm[2 * i + 1];
  }
  g_assert_cmpfloat (fabs (cx / N), <, 1e-12);
  g_assert_cmpfloat (fabs (cy / N), <, 1e-12);
  g_assert_cmpfloat (fabs (sqrt (r2 / N) - 1), <, 1e-12);
  g_assert_cmpfloat (fabs (est.rotation - pose.rotation), <, 1e-9);
}

static void
test_similarity_fit (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  double m[6] = { 0 }, dst[2 * N], w[N], est[6], s, r, tx, ty;
  double c = 1.7 * cos (0.4), sn = 1.7 * sin (0.4);

  m[0] = c;
  m[1] = -sn;
  m[2] = 5;
  m[3] = sn;
  m[4] = c;
  m[5] = -3;
  vp_affine_apply (m, mean, N, dst);
  g_assert_true (vp_similarity_fit (mean, dst, NULL, N, est));
  g_assert_cmpfloat (max_diff (est, m, 6), <, 1e-12);
  vp_similarity_decompose (est, &s, &r, &tx, &ty);
  g_assert_cmpfloat_with_epsilon (s, 1.7, 1e-12);
  g_assert_cmpfloat_with_epsilon (r, 0.4, 1e-12);
  g_assert_cmpfloat_with_epsilon (tx, 5, 1e-12);
  g_assert_cmpfloat_with_epsilon (ty, -3, 1e-12);
  /* weights: a wild outlier with weight 0 changes nothing */
  for (guint i = 0; i < N; i++)
    w[i] = 1;
  dst[2 * 30] += 100;
  w[30] = 0;
  g_assert_true (vp_similarity_fit (mean, dst, w, N, est));
  g_assert_cmpfloat (max_diff (est, m, 6), <, 1e-12);
  /* degenerate input */
  memset (w, 0, sizeof w);
  g_assert_false (vp_similarity_fit (mean, dst, w, N, est));
  {
    double same[6] = { 1, 1, 1, 1, 1, 1 };
    VpPose p;

    g_assert_false (vp_similarity_fit (same, same, NULL, 3, est));
    g_assert_false (vp_shape_pose (same, mean, 3, &p, NULL));
    g_assert_false (vp_shape_normalise (same, 3, same));
  }
}

static void
test_points_file (void)
{
  g_autofree gchar *dir = g_dir_make_tmp ("vp-shape-XXXXXX", NULL);
  g_autofree gchar *path = g_build_filename (dir, "p.txt", NULL);
  GError *error = NULL;
  double *pts;
  guint n;

  g_assert_true (g_file_set_contents (path, "# comment\n1 2\n\n 3.5\t4.25 \r\n5,6\n", -1, NULL));
  pts = vp_shape_load_points (path, &n, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (n, ==, 3);
  g_assert_cmpfloat (pts[2], ==, 3.5);
  g_assert_cmpfloat (pts[3], ==, 4.25);
  g_assert_cmpfloat (pts[5], ==, 6);
  g_free (pts);
  g_assert_true (g_file_set_contents (path, "1 2\n3 x\n", -1, NULL));
  g_assert_null (vp_shape_load_points (path, &n, &error));
  g_assert_error (error, g_quark_from_static_string ("vp-error-quark"), 1);
  g_assert_nonnull (strstr (error->message, "line 2"));
  g_clear_error (&error);
  g_assert_true (g_file_set_contents (path, "1 2\n3 4\n", -1, NULL));
  g_assert_null (vp_shape_load_points (path, &n, &error));
  g_assert_nonnull (strstr (error->message, "at least 3"));
  g_clear_error (&error);
  g_unlink (path);
  g_assert_null (vp_shape_load_points (path, &n, &error));
  g_assert_error (error, G_FILE_ERROR, G_FILE_ERROR_NOENT);
  g_clear_error (&error);
  g_rmdir (dir);
}

/* Springs: a point whose tracker slipped (no weight) is put back where its
 * neighbours hold it; well-measured points stay put. */
static void
test_springs_pull_back (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  VpPose pose = { 320, 240, 50, 0.1 };
  VpSprings *s = vp_springs_new (mean, N, 4, 0.05, 0.005);
  double img[2 * N], z[2 * N], w[N], x[2 * N], e;

  g_assert_cmpuint (vp_springs_n_points (s), ==, N);
  g_assert_cmpuint (vp_springs_n_edges (s), >=, N * 2);
  for (guint e2 = 0; e2 < vp_springs_n_edges (s); e2++) {
    guint i, j;

    vp_springs_edge (s, e2, &i, &j);
    g_assert_cmpuint (i, <, j);
    g_assert_cmpuint (j, <, N);
    g_assert_cmpfloat (vp_springs_rest_length (s, e2), >, 0);
  }
  vp_pose_apply (&pose, mean, N, img);
  /* exact measurements are a fixed point */
  for (guint i = 0; i < N; i++)
    w[i] = 4;
  g_assert_true (vp_springs_relax (s, &pose, img, w, x));
  g_assert_cmpfloat (max_diff (x, img, 2 * N), <, 1e-9);
  /* point 48 (mouth corner) slips 8 px and loses its weight */
  memcpy (z, img, sizeof z);
  z[2 * 48] += 8;
  w[48] = 0;
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  e = hypot (x[2 * 48] - img[2 * 48], x[2 * 48 + 1] - img[2 * 48 + 1]);
  g_assert_cmpfloat (e, <, 1e-6);
  /* with a little weight left it is pulled most of the way back */
  w[48] = 0.05;
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  e = hypot (x[2 * 48] - img[2 * 48], x[2 * 48 + 1] - img[2 * 48 + 1]);
  g_assert_cmpfloat (e, <, 4);
  /* no measurement at all: nothing to solve */
  memset (w, 0, sizeof w);
  g_assert_false (vp_springs_relax (s, &pose, z, w, x));
  vp_springs_free (s);
}

/* Two points, one spring: the relaxed edge is (w dz + 2k t)/(w + 2k), dz the
 * measured edge, k = 1/(s² σ²) and t = s R ((1 − β) r + β v): r the rest
 * vector, v the edge as last observed, β the follow share (0 on an anchored
 * point, before any observation and after a restart). */
static void
follow_expect (const VpPose *pose, double k, double w, const double *z, const double *r,
    const double *v, double beta, double *d)
{
  double c = pose->scale * cos (pose->rotation), sn = pose->scale * sin (pose->rotation);
  double tr[2] = { (1 - beta) * r[0] + beta * v[0], (1 - beta) * r[1] + beta * v[1] };
  double t[2] = { c * tr[0] - sn * tr[1], sn * tr[0] + c * tr[1] };

  for (guint a = 0; a < 2; a++)
    d[a] = (w * (z[2 + a] - z[a]) + 2 * k * t[a]) / (w + 2 * k);
}

/* Full covariances: an edge observed stretching up and down only (its
 * vector (1, ±a), face frame) gets covariance diag(f², a² + f²) (f the
 * floor) and the relaxed edge of two equally weighted points is
 * (w I + 2K)⁻¹ (w dz + 2K t) with K = R C⁻¹ Rᵀ / s² turned with the head;
 * the isotropic mesh uses the mean variance instead. So the measured
 * stretch is followed up and down and resisted across. */
static void
springs_two_point_expect (const VpPose *pose, const double *C, double w, const double *z,
    const double *t_face, double *d)
{
  double co = cos (pose->rotation), si = sin (pose->rotation), s2 = pose->scale * pose->scale;
  double R[2][2] = { { co, -si }, { si, co } }, det_c = C[0] * C[2] - C[1] * C[1];
  double Ci[2][2] = { { C[2] / det_c, -C[1] / det_c }, { -C[1] / det_c, C[0] / det_c } };
  double K[2][2] = { { 0 } }, t[2] = { 0 }, dz[2] = { z[2] - z[0], z[3] - z[1] }, r[2], a, b, c, det;

  /* K = R C⁻¹ Rᵀ / s², t = s R t_face */
  for (guint i = 0; i < 2; i++) {
    for (guint j = 0; j < 2; j++)
      for (guint k = 0; k < 2; k++)
        for (guint l = 0; l < 2; l++)
          K[i][j] += R[i][k] * Ci[k][l] * R[j][l] / s2;
    for (guint k = 0; k < 2; k++)
      t[i] += pose->scale * R[i][k] * t_face[k];
  }
  for (guint i = 0; i < 2; i++)
    r[i] = w * dz[i] + 2 * (K[i][0] * t[0] + K[i][1] * t[1]);
  a = w + 2 * K[0][0];
  b = 2 * K[0][1];
  c = w + 2 * K[1][1];
  det = a * c - b * b;
  d[0] = (c * r[0] - b * r[1]) / det;
  d[1] = (a * r[1] - b * r[0]) / det;
}

static void
test_springs_full_covariance (void)
{
  const double rest[4] = { -0.5, 0, 0.5, 0 }, r[2] = { 1, 0 }, a = 0.1, floor = 0.01;
  const double m[4] = { -0.5, 0, 0.55, 0.08 };    /* stretched across (x) and along (y) */
  const VpPose pose = { 100, 50, 40, 0.3 };
  double z[4], x[4], d[2], w[2] = { 2, 2 }, h[6] = { 2, 0, 2, 2, 0, 2 }, moved[2][2];

  vp_pose_apply (&pose, m, 2, z);
  for (guint full = 0; full < 2; full++) {
    VpSprings *s = vp_springs_new (rest, 2, 1, 0.05, floor);
    double C[3] = { floor * floor, 0, a * a + floor * floor };

    vp_springs_set_full_covariance (s, full);
    for (guint it = 0; it < 400; it++) {
      const double shape[4] = { -0.5, 0, 0.5, it % 2 ? a : -a };

      vp_springs_observe (s, shape, 1000000);
    }
    vp_springs_reestimate (s, 0);
    if (!full)
      C[0] = C[2] = 0.5 * (C[0] + C[2]);
    springs_two_point_expect (&pose, C, w[0], z, r, d);
    g_assert_true (vp_springs_relax (s, &pose, z, w, x));
    g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-6 * hypot (d[0], d[1]));
    /* the information-matrix form is the same system */
    g_assert_true (vp_springs_relax_info (s, &pose, z, h, x));
    g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-6 * hypot (d[0], d[1]));
    g_assert_cmpfloat_with_epsilon (vp_springs_sigma (s, 0), sqrt (0.5 * (a * a + 2 * floor * floor)),
        1e-3 * a);
    /* the stretch kept, in the face frame: (x, y) of the relaxed edge minus the rest */
    {
      VpPose p0 = pose;
      double e[4] = { 0, 0, x[2] - x[0], x[3] - x[1] }, en[4];

      p0.tx = p0.ty = 0;
      vp_pose_remove (&p0, e, 2, en);
      moved[full][0] = en[2] - r[0];
      moved[full][1] = en[3] - r[1];
    }
    vp_springs_free (s);
  }
  /* an edge that stretches along the diagonal, (1 ± a, ± a): covariance
   * a² [[1, 1], [1, 1]] + f² I, its cross term too */
  {
    VpSprings *s = vp_springs_new (rest, 2, 1, 0.05, floor);
    const double C[3] = { a * a + floor * floor, a * a, a * a + floor * floor };

    vp_springs_set_full_covariance (s, TRUE);
    for (guint it = 0; it < 400; it++) {
      const double u = it % 2 ? 1 : -1, shape[4] = { -0.5, 0, 0.5 + a * u, a * u };

      vp_springs_observe (s, shape, 1000000);
    }
    vp_springs_reestimate (s, 0);
    springs_two_point_expect (&pose, C, w[0], z, r, d);
    g_assert_true (vp_springs_relax (s, &pose, z, w, x));
    g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-6 * hypot (d[0], d[1]));
    vp_springs_free (s);
  }
  g_test_message ("stretch kept of (0.05, 0.08): isotropic (%.4f, %.4f), full (%.4f, %.4f)",
      moved[0][0], moved[0][1], moved[1][0], moved[1][1]);
  /* followed up and down, resisted across */
  g_assert_cmpfloat (moved[1][1], >, moved[0][1]);
  g_assert_cmpfloat (moved[1][0], <, 0.5 * moved[0][0]);
  g_assert_cmpfloat (moved[1][1], >, 0.9 * 0.08);
}

static void
test_springs_follow (void)
{
  const double rest[4] = { -0.5, 0, 0.5, 0 }, seen[4] = { -0.5, -0.1, 0.5, 0.2 };
  const double r[2] = { 1, 0 }, v[2] = { 1, 0.3 };
  const double sigma = 0.05;
  VpPose pose = { 100, 50, 40, 0.3 };
  double z[4], x[4], w[2] = { 2, 2 }, d[2], k = 1.0 / (40.0 * 40.0 * sigma * sigma);
  const gboolean anchor1[2] = { FALSE, TRUE };
  VpSprings *s = vp_springs_new (rest, 2, 1, sigma, 0.0);

  g_assert_cmpuint (vp_springs_n_edges (s), ==, 1);
  /* measurements: the rest pose with the edge stretched and turned */
  {
    const double m[4] = { -0.6, 0.05, 0.7, 0.35 };

    vp_pose_apply (&pose, m, 2, z);
  }
  /* following, but nothing observed yet: the plain spring */
  vp_springs_set_follow (s, 0.5, NULL);
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  follow_expect (&pose, k, w[0], z, r, v, 0.0, d);
  g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-9);
  /* observed once: pulled halfway towards the observed edge */
  vp_springs_observe (s, seen, 300);
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  follow_expect (&pose, k, w[0], z, r, v, 0.5, d);
  g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-9);
  /* the mean of the two points follows the measurements either way */
  g_assert_cmpfloat (fabs (x[0] + x[2] - z[0] - z[2]) + fabs (x[1] + x[3] - z[1] - z[3]), <, 1e-9);
  /* an anchored end keeps the rest target */
  vp_springs_set_follow (s, 0.5, anchor1);
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  follow_expect (&pose, k, w[0], z, r, v, 0.0, d);
  g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-9);
  /* out-of-range shares are clamped; a restart forgets the observed edge */
  vp_springs_set_follow (s, 7.0, NULL);
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  follow_expect (&pose, k, w[0], z, r, v, 0.99, d);
  g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-9);
  vp_springs_restart (s, rest);
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  follow_expect (&pose, k, w[0], z, r, v, 0.0, d);
  g_assert_cmpfloat (fabs (x[2] - x[0] - d[0]) + fabs (x[3] - x[1] - d[1]), <, 1e-9);
  vp_springs_free (s);
}

/* A slip that is held settles, under springs that follow, where the plain
 * mesh with σ / √(1 − β) puts it: following frees slow articulation and
 * weakens the pull-back of slow slips by the same share. Still pulled back
 * part of the way; more than that only with the plain springs. */
static void
test_springs_follow_slip (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  const double sigma = 0.05, beta = 0.45;
  VpPose pose = { 320, 240, 50, 0.1 };
  VpSprings *s = vp_springs_new (mean, N, 4, sigma, 0.0);
  VpSprings *soft = vp_springs_new (mean, N, 4, sigma / sqrt (1 - beta), 0.0);
  VpSprings *plain = vp_springs_new (mean, N, 4, sigma, 0.0);
  double img[2 * N], z[2 * N], w[N], x[2 * N], ref[2 * N], x0[2 * N], shape[2 * N];
  double moved, moved0, slipped;

  vp_pose_apply (&pose, mean, N, img);
  memcpy (z, img, sizeof z);
  z[2 * 48] += 6;
  z[2 * 48 + 1] -= 2;
  for (guint i = 0; i < N; i++)
    w[i] = 4;
  w[48] = 0.5;
  vp_springs_set_follow (s, beta, NULL);
  for (guint it = 0; it < 400; it++) {
    g_assert_true (vp_springs_relax (s, &pose, z, w, x));
    vp_pose_remove (&pose, x, N, shape);
    vp_springs_observe (s, shape, 300);
  }
  g_assert_true (vp_springs_relax (soft, &pose, z, w, ref));
  g_assert_cmpfloat (max_diff (x, ref, 2 * N), <, 1e-6);
  g_assert_true (vp_springs_relax (plain, &pose, z, w, x0));
  moved = hypot (x[2 * 48] - img[2 * 48], x[2 * 48 + 1] - img[2 * 48 + 1]);
  moved0 = hypot (x0[2 * 48] - img[2 * 48], x0[2 * 48 + 1] - img[2 * 48 + 1]);
  slipped = hypot (6, 2);
  g_assert_cmpfloat (moved0, <, moved);
  g_assert_cmpfloat (moved, <, 0.8 * slipped);
  /* found again (forget_last): the first relaxation is the plain mesh's */
  vp_springs_forget_last (s);
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  g_assert_cmpfloat (max_diff (x, x0, 2 * N), <, 1e-9);
  vp_springs_free (s);
  vp_springs_free (soft);
  vp_springs_free (plain);
}

static gboolean
moves (guint i)
{
  return (i >= 56 && i <= 58) || (i >= 65 && i <= 67);
}

/* Statistics: rest vectors and stiffnesses from a sequence — edges that
 * never change get stiff, edges that stretch get soft, rest = the mean. */
static void
test_springs_estimate (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  g_autoptr (GRand) rand = g_rand_new_with_seed (9);
  VpSprings *s = vp_springs_new (mean, N, 4, 0.05, 0.002);
  double shape[2 * N], sig_fixed = 0, sig_stretch = 0, worst_rest = 0;
  guint n_fixed = 0, n_stretch = 0;

  for (guint f = 0; f < 400; f++) {
    /* the lower lip opens and closes: mean offset 0.05 */
    double open = 0.1 * (0.5 + 0.5 * sin (f * 0.3));

    memcpy (shape, mean, sizeof shape);
    for (guint i = 0; i < N; i++)
      if (moves (i))
        shape[2 * i + 1] += open;
    for (guint i = 0; i < 2 * N; i++)
      shape[i] += g_rand_double_range (rand, -1e-4, 1e-4);
    vp_springs_observe (s, shape, 1000);
    if (vp_springs_n_observed (s) % 30 == 0)
      vp_springs_reestimate (s, 3);
  }
  vp_springs_reestimate (s, 3);
  g_assert_cmpuint (vp_springs_n_observed (s), ==, 400);
  for (guint e = 0; e < vp_springs_n_edges (s); e++) {
    guint i, j;
    double dy, expect;

    vp_springs_edge (s, e, &i, &j);
    if (moves (i) == moves (j)) {
      sig_fixed += vp_springs_sigma (s, e);
      n_fixed++;
      continue;
    }
    sig_stretch += vp_springs_sigma (s, e);
    n_stretch++;
    /* rest vector: the mean edge, with the lip's mean offset 0.05 */
    dy = mean[2 * j + 1] - mean[2 * i + 1] + (moves (j) ? 0.05 : -0.05);
    expect = hypot (mean[2 * j] - mean[2 * i], dy);
    worst_rest = MAX (worst_rest, fabs (vp_springs_rest_length (s, e) - expect));
  }
  g_assert_cmpuint (n_fixed, >, 0);
  g_assert_cmpuint (n_stretch, >, 0);
  sig_fixed /= n_fixed;
  sig_stretch /= n_stretch;
  g_test_message ("edge σ: rigid %.4f, stretching %.4f (normalised units); rest lengths within "
      "%.4f of the mean", sig_fixed, sig_stretch, worst_rest);
  g_assert_cmpfloat (sig_stretch, >, 3 * sig_fixed);
  g_assert_cmpfloat (worst_rest, <, 0.01);
  /* restart forgets */
  vp_springs_restart (s, mean);
  g_assert_cmpuint (vp_springs_n_observed (s), ==, 0);
  g_assert_cmpfloat_with_epsilon (vp_springs_sigma (s, 0), 0.05, 1e-12);
  vp_springs_free (s);
}

/* Springs with a 2 × 2 information matrix per point (a track that is
 * precise across an edge only). Isotropic matrices give the scalar
 * relaxation; otherwise the result is where the energy's gradient
 * vanishes, and a track is followed across its edge, not along it. */
static void
test_springs_info (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  VpPose pose = { 320, 240, 50, 0.1 };
  VpSprings *s = vp_springs_new (mean, N, 4, 0.05, 0.005);
  double img[2 * N], z[2 * N], w[N], h[3 * N], x[2 * N], xi[2 * N];
  GRand *rand = g_rand_new_with_seed (11);

  vp_pose_apply (&pose, mean, N, img);
  for (guint i = 0; i < N; i++) {
    z[2 * i] = img[2 * i] + g_rand_double_range (rand, -2, 2);
    z[2 * i + 1] = img[2 * i + 1] + g_rand_double_range (rand, -2, 2);
    w[i] = g_rand_double_range (rand, 0.1, 4);
    h[3 * i] = h[3 * i + 2] = w[i];
    h[3 * i + 1] = 0;
  }
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  g_assert_true (vp_springs_relax_info (s, &pose, z, h, xi));
  g_assert_cmpfloat (max_diff (x, xi, 2 * N), <, 1e-9);
  /* a matrix that is not positive definite leaves the point unmeasured */
  w[48] = 0;
  h[3 * 48 + 1] = 2 * w[48 + 1];
  h[3 * 48] = h[3 * 48 + 2] = w[48 + 1];
  g_assert_true (vp_springs_relax (s, &pose, z, w, x));
  g_assert_true (vp_springs_relax_info (s, &pose, z, h, xi));
  g_assert_cmpfloat (max_diff (x, xi, 2 * N), <, 1e-9);
  for (guint i = 0; i < N; i++)
    h[3 * i] = h[3 * i + 1] = h[3 * i + 2] = 0;
  g_assert_false (vp_springs_relax_info (s, &pose, z, h, xi));
  g_rand_free (rand);
  vp_springs_free (s);

  /* two points, one spring of stiffness k; point 1 is measured across the
   * direction e only (weight 1e-4 of it along e⊥), 5 px off along e⊥ */
  {
    const double rest[4] = { -0.5, 0, 0.5, 0 }, sigma = 0.05;
    VpPose p2 = { 100, 50, 40, 0.3 };
    VpSprings *s2 = vp_springs_new (rest, 2, 1, sigma, 0.0);
    double k = 1.0 / (40.0 * 40.0 * sigma * sigma), th = 0.7, wa = 3, a = 1e-4;
    double e[2] = { cos (th), sin (th) }, ep[2] = { -sin (th), cos (th) };
    double r0[4], z2[4], h2[6], x2[4], t[2], g[4], d[2], along, across;

    vp_pose_apply (&p2, rest, 2, r0);
    t[0] = r0[2] - r0[0];
    t[1] = r0[3] - r0[1];
    memcpy (z2, r0, sizeof z2);
    z2[2] += 5 * ep[0] + 1 * e[0];
    z2[3] += 5 * ep[1] + 1 * e[1];
    h2[0] = h2[2] = 2;
    h2[1] = 0;
    h2[3] = wa * (e[0] * e[0] + a * ep[0] * ep[0]);
    h2[4] = wa * (1 - a) * e[0] * e[1];
    h2[5] = wa * (e[1] * e[1] + a * ep[1] * ep[1]);
    g_assert_true (vp_springs_relax_info (s2, &p2, z2, h2, x2));
    /* ∇E = 0: E = Σ (x_i − z_i)ᵀ H_i (x_i − z_i) + k |x_1 − x_0 − t|² */
    d[0] = x2[2] - x2[0] - t[0];
    d[1] = x2[3] - x2[1] - t[1];
    for (guint i = 0; i < 2; i++) {
      const double *hh = h2 + 3 * i;
      double ux = x2[2 * i] - z2[2 * i], uy = x2[2 * i + 1] - z2[2 * i + 1];
      double sg = i == 0 ? -1 : 1;

      g[2 * i] = hh[0] * ux + hh[1] * uy + sg * k * d[0];
      g[2 * i + 1] = hh[1] * ux + hh[2] * uy + sg * k * d[1];
    }
    for (guint i = 0; i < 4; i++)
      g_assert_cmpfloat (fabs (g[i]), <, 1e-9 * (k + wa));
    /* point 1 moved from the rest shape: along e⊥ hardly (the spring
     * decides), along e as a scalar weight wa would have moved it */
    along = (x2[2] - r0[2]) * ep[0] + (x2[3] - r0[3]) * ep[1];
    across = (x2[2] - r0[2]) * e[0] + (x2[3] - r0[3]) * e[1];
    g_assert_cmpfloat (fabs (along), <, 0.01 * 5);
    g_assert_cmpfloat (across, >, 0.2 * 1);
    g_assert_cmpfloat (across, <, 1);
    vp_springs_free (s2);
  }
}

/* The relaxation against the normal equations written out densely here
 * (both coordinates, isotropic weights): point sets whose springs form one
 * component or several (k = 1), in any numbering. */
static void
test_springs_dense (void)
{
  GRand *rand = g_rand_new_with_seed (5);

  for (guint trial = 0; trial < 6; trial++) {
    guint n = 6 + 7 * trial, k = trial % 3 == 0 ? 1 : 2 + trial % 3;
    g_autofree double *shape = g_new (double, 2 * n), *z = g_new (double, 2 * n);
    g_autofree double *w = g_new (double, n), *x = g_new (double, 2 * n);
    g_autofree double *a = g_new0 (double, n * n), *b = g_new0 (double, 2 * n);
    VpPose pose = { 10, 20, 30, g_rand_double_range (rand, -0.5, 0.5) };
    double c = pose.scale * cos (pose.rotation), sn = pose.scale * sin (pose.rotation);
    VpSprings *s;

    for (guint i = 0; i < 2 * n; i++)
      shape[i] = g_rand_double_range (rand, -1, 1);
    s = vp_springs_new (shape, n, k, 0.05, 0.01);
    for (guint i = 0; i < n; i++) {
      z[2 * i] = g_rand_double_range (rand, -40, 40);
      z[2 * i + 1] = g_rand_double_range (rand, -40, 40);
      w[i] = g_rand_double_range (rand, 0.01, 3);
      a[i * n + i] += w[i];
      b[i] += w[i] * z[2 * i];
      b[n + i] += w[i] * z[2 * i + 1];
    }
    for (guint e = 0; e < vp_springs_n_edges (s); e++) {
      guint i, j;
      double kk = 1.0 / (pose.scale * pose.scale * 0.05 * 0.05);
      double rx, ry, vx, vy;

      vp_springs_edge (s, e, &i, &j);
      rx = shape[2 * j] - shape[2 * i];
      ry = shape[2 * j + 1] - shape[2 * i + 1];
      vx = c * rx - sn * ry;
      vy = sn * rx + c * ry;
      a[i * n + i] += kk;
      a[j * n + j] += kk;
      a[i * n + j] -= kk;
      a[j * n + i] -= kk;
      b[j] += kk * vx;
      b[i] -= kk * vx;
      b[n + j] += kk * vy;
      b[n + i] -= kk * vy;
    }
    g_assert_true (vp_cholesky (a, n));
    vp_cholesky_solve (a, n, b);
    vp_cholesky_solve (a, n, b + n);
    g_assert_true (vp_springs_relax (s, &pose, z, w, x));
    for (guint i = 0; i < n; i++) {
      g_assert_cmpfloat (fabs (x[2 * i] - b[i]), <, 1e-9);
      g_assert_cmpfloat (fabs (x[2 * i + 1] - b[n + i]), <, 1e-9);
    }
    vp_springs_free (s);
  }
  g_rand_free (rand);
}

/* vp_springs_relax_info() against the normal equations of the 2n unknowns
 * written out densely here: random positive definite 2 × 2 matrices on
 * random meshes (one component or several), and on the iBUG mesh with some
 * points unmeasured. */
static void
test_springs_info_dense (void)
{
  GRand *rand = g_rand_new_with_seed (9);

  for (guint trial = 0; trial < 5; trial++) {
    guint n = trial == 4 ? N : 8 + 9 * trial, k = trial == 4 ? 4 : 1 + trial % 3, m = 2 * n;
    g_autofree double *shape = g_new (double, m), *z = g_new (double, m);
    g_autofree double *h = g_new (double, 3 * n), *x = g_new (double, m);
    g_autofree double *a = g_new0 (double, m * m), *b = g_new0 (double, m);
    VpPose pose = { 10, 20, 30, g_rand_double_range (rand, -0.5, 0.5) };
    double c = pose.scale * cos (pose.rotation), sn = pose.scale * sin (pose.rotation);
    VpSprings *s;

    for (guint i = 0; i < m; i++)
      shape[i] = trial == 4 ? vp_layout_ibug68_mean ()[i] : g_rand_double_range (rand, -1, 1);
    s = vp_springs_new (shape, n, k, 0.05, 0.01);
    for (guint i = 0; i < n; i++) {
      double l1 = g_rand_double_range (rand, 0.05, 3), l2 = g_rand_double_range (rand, 0.001, 1);
      double th = g_rand_double_range (rand, -G_PI, G_PI), co = cos (th), si = sin (th);

      z[2 * i] = g_rand_double_range (rand, -40, 40);
      z[2 * i + 1] = g_rand_double_range (rand, -40, 40);
      h[3 * i] = l1 * co * co + l2 * si * si;
      h[3 * i + 1] = (l1 - l2) * co * si;
      h[3 * i + 2] = l1 * si * si + l2 * co * co;
      if (trial == 4 && i % 5 == 3)   /* unmeasured (the iBUG mesh is connected) */
        h[3 * i] = h[3 * i + 1] = h[3 * i + 2] = 0;
      a[(2 * i) * m + 2 * i] += h[3 * i];
      a[(2 * i) * m + 2 * i + 1] += h[3 * i + 1];
      a[(2 * i + 1) * m + 2 * i] += h[3 * i + 1];
      a[(2 * i + 1) * m + 2 * i + 1] += h[3 * i + 2];
      b[2 * i] += h[3 * i] * z[2 * i] + h[3 * i + 1] * z[2 * i + 1];
      b[2 * i + 1] += h[3 * i + 1] * z[2 * i] + h[3 * i + 2] * z[2 * i + 1];
    }
    for (guint e = 0; e < vp_springs_n_edges (s); e++) {
      guint i, j;
      double kk = 1.0 / (pose.scale * pose.scale * 0.05 * 0.05), r[2], v[2];

      vp_springs_edge (s, e, &i, &j);
      r[0] = shape[2 * j] - shape[2 * i];
      r[1] = shape[2 * j + 1] - shape[2 * i + 1];
      v[0] = c * r[0] - sn * r[1];
      v[1] = sn * r[0] + c * r[1];
      for (guint d = 0; d < 2; d++) {
        guint p = 2 * i + d, q = 2 * j + d;

        a[p * m + p] += kk;
        a[q * m + q] += kk;
        a[p * m + q] -= kk;
        a[q * m + p] -= kk;
        b[q] += kk * v[d];
        b[p] -= kk * v[d];
      }
    }
    g_assert_true (vp_cholesky (a, m));
    vp_cholesky_solve (a, m, b);
    g_assert_true (vp_springs_relax_info (s, &pose, z, h, x));
    for (guint i = 0; i < m; i++)
      g_assert_cmpfloat (fabs (x[i] - b[i]), <, 1e-8);
    vp_springs_free (s);
  }
  g_rand_free (rand);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/face/shape/pose-roundtrip", test_pose_roundtrip);
  g_test_add_func ("/face/shape/pose-nonrigid", test_pose_nonrigid);
  g_test_add_func ("/face/shape/similarity-fit", test_similarity_fit);
  g_test_add_func ("/face/shape/points-file", test_points_file);
  g_test_add_func ("/face/springs/pull-back", test_springs_pull_back);
  g_test_add_func ("/face/springs/estimate", test_springs_estimate);
  g_test_add_func ("/face/springs/follow", test_springs_follow);
  g_test_add_func ("/face/springs/full-covariance", test_springs_full_covariance);
  g_test_add_func ("/face/springs/follow-slip", test_springs_follow_slip);
  g_test_add_func ("/face/springs/info", test_springs_info);
  g_test_add_func ("/face/springs/dense", test_springs_dense);
  g_test_add_func ("/face/springs/info-dense", test_springs_info_dense);
  return g_test_run ();
}
