/* Tests of lib/face/vp-layout: the iBUG-68 mean face and the named subsets. */
#include <math.h>
#include <string.h>
#include <glib.h>

#include "face/vp-layout.h"

#define X(i) (mean[2 * (i)])
#define Y(i) (mean[2 * (i) + 1])

/* iBUG left/right mirror of every point (self for the midline). */
static guint
mirror_of (guint i)
{
  static const guint pairs[][2] = {
    { 17, 26 }, { 18, 25 }, { 19, 24 }, { 20, 23 }, { 21, 22 }, { 31, 35 }, { 32, 34 },
    { 36, 45 }, { 37, 44 }, { 38, 43 }, { 39, 42 }, { 40, 47 }, { 41, 46 },
    { 48, 54 }, { 49, 53 }, { 50, 52 }, { 55, 59 }, { 56, 58 }, { 60, 64 }, { 61, 63 },
    { 65, 67 },
  };

  if (i <= 16)
    return 16 - i;
  for (gsize k = 0; k < G_N_ELEMENTS (pairs); k++) {
    if (pairs[k][0] == i)
      return pairs[k][1];
    if (pairs[k][1] == i)
      return pairs[k][0];
  }
  return i;
}

static void
test_mean_normalised (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  double cx = 0, cy = 0, r2 = 0;

  for (guint i = 0; i < VP_IBUG68_N_POINTS; i++) {
    g_assert_true (isfinite (X (i)) && isfinite (Y (i)));
    cx += X (i);
    cy += Y (i);
  }
  cx /= VP_IBUG68_N_POINTS;
  cy /= VP_IBUG68_N_POINTS;
  g_assert_cmpfloat_with_epsilon (cx, 0.0, 1e-12);
  g_assert_cmpfloat_with_epsilon (cy, 0.0, 1e-12);
  for (guint i = 0; i < VP_IBUG68_N_POINTS; i++)
    r2 += (X (i) - cx) * (X (i) - cx) + (Y (i) - cy) * (Y (i) - cy);
  g_assert_cmpfloat_with_epsilon (sqrt (r2 / VP_IBUG68_N_POINTS), 1.0, 1e-12);
  /* the same pointer every time (immutable static data) */
  g_assert_true (vp_layout_ibug68_mean () == mean);
}

static void
test_mean_symmetric (void)
{
  const double *mean = vp_layout_ibug68_mean ();

  for (guint i = 0; i < VP_IBUG68_N_POINTS; i++) {
    guint j = mirror_of (i);

    g_assert_cmpfloat (X (i), ==, -X (j));
    g_assert_cmpfloat (Y (i), ==, Y (j));
  }
  g_assert_cmpuint (mirror_of (0), ==, 16);
  g_assert_cmpuint (mirror_of (36), ==, 45);
  g_assert_cmpuint (mirror_of (48), ==, 54);
  for (guint i = 27; i <= 30; i++)
    g_assert_cmpfloat (X (i), ==, 0.0);
}

/* iBUG conventions and a plausible face: image left is the subject's right, y down. */
static void
test_mean_geometry (void)
{
  const double *mean = vp_layout_ibug68_mean ();
  double eye_y = 0.5 * (Y (36) + Y (45));

  /* point 0 on the image left, jaw runs down to the chin and back up */
  g_assert_cmpfloat (X (0), <, 0.0);
  g_assert_cmpfloat (X (16), >, 0.0);
  for (guint i = 0; i < 8; i++) {
    g_assert_cmpfloat (Y (i + 1), >, Y (i));
    g_assert_cmpfloat (X (i + 1), >, X (i));
  }
  for (guint i = 0; i < VP_IBUG68_N_POINTS; i++)
    g_assert_cmpfloat (Y (i), <=, Y (8));               /* chin lowest */
  /* vertical order: brows above eyes above nose tip above mouth above chin */
  g_assert_cmpfloat (Y (19), <, Y (37));
  g_assert_cmpfloat (eye_y, <, Y (30));
  g_assert_cmpfloat (Y (30), <, Y (33));
  g_assert_cmpfloat (Y (33), <, Y (51));
  g_assert_cmpfloat (Y (51), <, Y (62));
  g_assert_cmpfloat (Y (62), <, Y (66));
  g_assert_cmpfloat (Y (66), <, Y (57));
  g_assert_cmpfloat (Y (57), <, Y (8));
  /* eyes: corners in iBUG order, upper lid above lower lid */
  g_assert_cmpfloat (X (36), <, X (39));
  g_assert_cmpfloat (X (39), <, X (42));
  g_assert_cmpfloat (X (42), <, X (45));
  g_assert_cmpfloat (Y (37), <, Y (41));
  g_assert_cmpfloat (Y (38), <, Y (40));
  g_assert_cmpfloat (Y (43), <, Y (47));
  g_assert_cmpfloat (Y (44), <, Y (46));
  /* brows run outer → inner on the left, inner → outer on the right */
  for (guint i = 17; i < 26; i++)
    g_assert_cmpfloat (X (i), <, X (i + 1));
  /* lips: outer corners outside inner corners, upper lip clockwise to 54 */
  g_assert_cmpfloat (X (48), <, X (60));
  g_assert_cmpfloat (X (64), <, X (54));
  for (guint i = 48; i < 54; i++)
    g_assert_cmpfloat (X (i), <, X (i + 1));
  for (guint i = 54; i < 59; i++)
    g_assert_cmpfloat (X (i), >, X (i + 1));
  /* the face is wider than the mouth, eyes apart by more than an eye width */
  g_assert_cmpfloat (X (16) - X (0), >, 2.0 * (X (54) - X (48)));
  g_assert_cmpfloat (X (42) - X (39), >, 0.5 * (X (39) - X (36)));
}

static void
check_subset (const char *name, guint expected_n, guint first, guint last)
{
  guint ids[VP_IBUG68_N_POINTS + 1];
  guint n = vp_layout_subset (name, ids);

  g_assert_cmpuint (n, ==, expected_n);
  g_assert_cmpuint (vp_layout_subset (name, NULL), ==, n);
  g_assert_cmpuint (ids[0], ==, first);
  g_assert_cmpuint (ids[n - 1], ==, last);
  for (guint i = 1; i < n; i++)
    g_assert_cmpuint (ids[i], >, ids[i - 1]);
  g_assert_cmpuint (ids[n - 1], <, VP_IBUG68_N_POINTS);
}

static gboolean
has (const guint *ids, guint n, guint id)
{
  for (guint i = 0; i < n; i++)
    if (ids[i] == id)
      return TRUE;
  return FALSE;
}

static void
test_subsets (void)
{
  const char *const *names = vp_layout_subset_names ();
  guint ids[VP_IBUG68_N_POINTS], n, n_names = 0;

  check_subset ("ibug68", 68, 0, 67);
  check_subset ("mouth", 20, 48, 67);
  check_subset ("lower", 37, 0, 67);
  check_subset ("upper", 31, 17, 47);
  check_subset ("eyes", 12, 36, 47);
  check_subset ("brows", 10, 17, 26);
  check_subset ("jaw", 17, 0, 16);
  check_subset ("nose", 9, 27, 35);
  check_subset ("paper26", 26, 8, 66);
  g_assert_cmpuint (vp_layout_subset ("nonsense", ids), ==, 0);
  g_assert_cmpuint (vp_layout_subset ("", ids), ==, 0);
  g_assert_cmpuint (vp_layout_subset (NULL, ids), ==, 0);

  /* lower = jaw + mouth, exactly */
  n = vp_layout_subset ("lower", ids);
  for (guint i = 0; i < VP_IBUG68_N_POINTS; i++)
    g_assert_cmpint (has (ids, n, i), ==, i <= 16 || i >= 48);
  /* upper and lower are disjoint */
  {
    guint up[VP_IBUG68_N_POINTS], n_up = vp_layout_subset ("upper", up);

    for (guint i = 0; i < n_up; i++)
      g_assert_false (has (ids, n, up[i]));
  }
  /* paper26 covers mouth, eyes and brows, symmetric under the mirror */
  n = vp_layout_subset ("paper26", ids);
  for (guint i = 0; i < n; i++)
    g_assert_true (has (ids, n, mirror_of (ids[i])));
  g_assert_true (has (ids, n, 48) && has (ids, n, 54) && has (ids, n, 62) && has (ids, n, 66));
  g_assert_true (has (ids, n, 36) && has (ids, n, 39) && has (ids, n, 42) && has (ids, n, 45));
  g_assert_true (has (ids, n, 17) && has (ids, n, 21) && has (ids, n, 22) && has (ids, n, 26));

  /* every listed name resolves */
  for (; names[n_names] != NULL; n_names++)
    g_assert_cmpuint (vp_layout_subset (names[n_names], NULL), >, 0);
  g_assert_cmpuint (n_names, ==, 9);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/layout/mean/normalised", test_mean_normalised);
  g_test_add_func ("/layout/mean/symmetric", test_mean_symmetric);
  g_test_add_func ("/layout/mean/geometry", test_mean_geometry);
  g_test_add_func ("/layout/subsets", test_subsets);
  return g_test_run ();
}
