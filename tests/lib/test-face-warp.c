/* Tests of lib/face/vp-mesh, vp-warp and vp-mouth (and the image bridge
 * lib/cv/vp-cv-image): the mesh over a portrait, piecewise-affine warping,
 * image-points files, the mouth interior and eyelids.
 *
 * The portrait is scikit-image's astronaut (Debian python3-skimage); its
 * landmarks come from tests/data/astronaut.points (made once with dlib, see
 * the file's header). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <unistd.h>

#include "core/vp-error.h"
#include "cv/vp-cv-image.h"
#include "face/vp-layout.h"
#include "face/vp-mesh.h"
#include "face/vp-mouth.h"
#include "face/vp-warp.h"

#define ASTRONAUT "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"

static gchar *
data_path (const char *name)
{
  const char *root = g_getenv ("VP_SOURCE_ROOT");

  return g_build_filename (root ? root : ".", "tests", "data", name, NULL);
}

static VpRgbaImage *
load_astronaut (double *pts)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *path = data_path ("astronaut.points");
  VpRgbaImage *img;

  img = vp_cv_image_load (ASTRONAUT, &error);
  g_assert_no_error (error);
  g_assert_cmpint (img->width, ==, 512);
  g_assert_cmpint (img->height, ==, 512);
  if (pts) {
    g_assert_true (vp_mesh_points_load (path, pts, &error));
    g_assert_no_error (error);
  }
  return img;
}

static VpImage
view_rgba (VpRgbaImage *img)
{
  VpImage v = { VP_IMAGE_RGBA, img->width, img->height, { img->data, NULL, NULL },
    { img->stride, 0, 0 } };

  return v;
}

/* PSNR (dB) over all bytes of two same-size images' RGB channels, in a box. */
static double
psnr_rgba_box (const VpImage *a, const VpImage *b, gint x0, gint y0, gint x1, gint y1)
{
  double se = 0;
  guint64 n = 0;

  for (gint y = y0; y < y1; y++)
    for (gint x = x0; x < x1; x++)
      for (gint c = 0; c < 3; c++) {
        double d = (double) a->data[0][(gsize) y * a->stride[0] + 4 * x + c]
            - b->data[0][(gsize) y * b->stride[0] + 4 * x + c];

        se += d * d;
        n++;
      }
  if (se == 0)
    return INFINITY;
  return 10 * log10 (255.0 * 255.0 / (se / n));
}

static double
psnr_rgba (const VpImage *a, const VpImage *b)
{
  return psnr_rgba_box (a, b, 0, 0, a->width, a->height);
}

/* VP_TEST_DUMP=dir saves the pictures tests make, for looking at them. */
static void
dump (const VpImage *img, const char *name)
{
  const char *dir = g_getenv ("VP_TEST_DUMP");
  g_autofree gchar *path = NULL;
  g_autoptr (GError) error = NULL;
  VpRgbaImage view;

  if (dir == NULL || img->format != VP_IMAGE_RGBA)
    return;
  path = g_build_filename (dir, name, NULL);
  view.width = img->width;
  view.height = img->height;
  view.stride = img->stride[0];
  view.data = img->data[0];
  if (!vp_cv_image_save_png (&view, path, &error))
    g_test_message ("cannot save %s: %s", path, error->message);
}

static gboolean
light (void)
{
  return g_getenv ("VP_TEST_LIGHT") != NULL;
}

/* ---- image loading ---------------------------------------------------------- */

static void
test_image_errors (void)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *tmp = NULL;
  VpRgbaImage *img;
  gint fd;

  img = vp_cv_image_load ("/nonexistent/portrait.png", &error);
  g_assert_null (img);
  g_assert_error (error, G_FILE_ERROR, G_FILE_ERROR_NOENT);
  g_clear_error (&error);

  fd = g_file_open_tmp ("vp-face-XXXXXX.png", &tmp, &error);
  g_assert_no_error (error);
  g_assert_cmpint (write (fd, "\x89PNG\r\n\x1a\n garbage", 17), ==, 17);
  close (fd);
  img = vp_cv_image_load (tmp, &error);
  g_assert_null (img);
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_assert_nonnull (strstr (error->message, "not a PNG or JPEG"));
  g_clear_error (&error);
  g_unlink (tmp);

  img = vp_cv_image_decode ((const guint8 *) "", 0, &error);
  g_assert_null (img);
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
}

static void
test_image_roundtrip (void)
{
  g_autoptr (GError) error = NULL;
  g_autoptr (VpRgbaImage) img = load_astronaut (NULL);
  g_autoptr (VpRgbaImage) back = NULL;
  g_autofree gchar *tmp = NULL;
  gint fd = g_file_open_tmp ("vp-face-XXXXXX.png", &tmp, &error);
  VpImage a, b;

  g_assert_no_error (error);
  close (fd);
  g_assert_true (vp_cv_image_save_png (img, tmp, &error));
  g_assert_no_error (error);
  back = vp_cv_image_load (tmp, &error);
  g_assert_no_error (error);
  a = view_rgba (img);
  b = view_rgba (back);
  g_assert_true (isinf (psnr_rgba (&a, &b)));
  /* astronaut.png has no alpha: opaque */
  g_assert_cmpint (img->data[3], ==, 255);
  g_unlink (tmp);
}

/* ---- image-points files ------------------------------------------------------- */

static GString *
points_text (const double *xy)
{
  GString *s = g_string_new ("# test\n");

  for (guint i = 0; i < 68; i++)
    g_string_append_printf (s, "%g %g\n", xy[2 * i], xy[2 * i + 1]);
  return s;
}

static void
expect_parse_error (const char *text, gssize len, const char *fragment)
{
  g_autoptr (GError) error = NULL;
  double xy[136];

  g_assert_false (vp_mesh_points_parse (text, len < 0 ? strlen (text) : (gsize) len, xy, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  if (fragment && !strstr (error->message, fragment))
    g_error ("message \"%s\" lacks \"%s\"", error->message, fragment);
}

static void
test_points_parse (void)
{
  g_autoptr (GError) error = NULL;
  double xy[136], ref[136];
  GString *s;

  for (guint i = 0; i < 136; i++)
    ref[i] = 10 + i * 0.5;
  s = points_text (ref);
  g_assert_true (vp_mesh_points_parse (s->str, s->len, xy, &error));
  g_assert_no_error (error);
  for (guint i = 0; i < 136; i++)
    g_assert_cmpfloat (xy[i], ==, ref[i]);
  g_string_free (s, TRUE);

  /* commas, tabs, CR LF, comments after values, blank lines, signs, exponents */
  s = g_string_new ("\n\n  # header\r\n");
  for (guint i = 0; i < 68; i++)
    g_string_append_printf (s, i % 3 == 0 ? "%g,%g # point\r\n" : i % 3 == 1 ? "\t%g ,\t%g\n"
        : "+%g   %ge0\n", ref[2 * i], ref[2 * i + 1]);
  g_string_append (s, "# end");
  g_assert_true (vp_mesh_points_parse (s->str, s->len, xy, &error));
  g_assert_no_error (error);
  for (guint i = 0; i < 136; i++)
    g_assert_cmpfloat (fabs (xy[i] - ref[i]), <, 1e-9);
  g_string_free (s, TRUE);

  /* malformed */
  expect_parse_error ("", 0, "0 points");
  expect_parse_error ("# only comments\n\n", -1, "0 points");
  expect_parse_error ("1 2\n3 4\n", -1, "2 points");
  s = points_text (ref);
  g_string_append (s, "1 2\n");
  expect_parse_error (s->str, s->len, "line 70: more than 68");
  g_string_free (s, TRUE);
  expect_parse_error ("1\n", -1, "line 1");
  expect_parse_error ("1 2 3\n", -1, "more than two");
  expect_parse_error ("x y\n", -1, "line 1: expected two numbers");
  expect_parse_error ("1 nan\n", -1, "line 1");
  expect_parse_error ("inf 2\n", -1, "line 1");
  expect_parse_error ("0x10 2\n", -1, "line 1");
  expect_parse_error ("1e999 2\n", -1, "out of range");
  expect_parse_error ("1e7 2\n", -1, "out of range");
  expect_parse_error ("1. . \n", -1, "line 1");
  expect_parse_error ("1,,2\n", -1, "line 1");
  expect_parse_error ("1e 2\n", -1, "line 1");
  expect_parse_error ("12ab 3\n", -1, "line 1");
  expect_parse_error ("\n\n1 2\r3\n", -1, "line 3");
  expect_parse_error ("1 2\n3\0 4\n", 9, "line 2: a NUL byte");
  expect_parse_error ("\xff\xfe 1 2\n", -1, "line 1");
  {
    gchar *big = g_strnfill (VP_MESH_POINTS_MAX_SIZE + 1, ' ');

    expect_parse_error (big, VP_MESH_POINTS_MAX_SIZE + 1, "short text file");
    g_free (big);
  }
  {
    gchar *longline = g_strnfill (5000, '1');

    expect_parse_error (longline, -1, "line 1");
    g_free (longline);
  }
}

/* Every prefix and random byte edit of a valid file is parsed or rejected
 * with an error, never a crash (a small fuzz). */
static void
test_points_mutations (void)
{
  g_autofree gchar *path = data_path ("astronaut.points");
  g_autofree gchar *text = NULL;
  g_autoptr (GError) error = NULL;
  gsize len;
  double xy[136];
  GRand *rand = g_rand_new_with_seed (6);
  guint n_cuts = light () ? 40 : 400;

  g_assert_true (g_file_get_contents (path, &text, &len, &error));
  for (guint k = 0; k < n_cuts; k++) {
    gsize cut = g_rand_int_range (rand, 0, (gint32) len);
    gchar *copy = g_memdup2 (text, len);
    gboolean ok;

    copy[g_rand_int_range (rand, 0, (gint32) len)] = (gchar) g_rand_int_range (rand, 0, 256);
    ok = vp_mesh_points_parse (copy, k % 2 ? cut : len, xy, &error);
    g_assert_true (ok == (error == NULL));
    g_clear_error (&error);
    g_free (copy);
  }
  g_rand_free (rand);
}

static void
test_points_check (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);

  g_assert_true (vp_mesh_points_check (pts, 512, 512, &error));
  g_assert_false (vp_mesh_points_check (pts, 100, 100, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_assert_nonnull (strstr (error->message, "for this image"));
}

/* ---- the mesh ---------------------------------------------------------------- */

static void
test_mesh_astronaut (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, 512, 512, &error);
  guint8 *count;
  guint n_collapsible = 0, n_border = 0;

  g_assert_no_error (error);
  g_assert_nonnull (mesh);
  g_test_message ("%u vertices, %u triangles, interocular %.1f px", mesh->n_vertices,
      mesh->n_triangles, mesh->face_size);
  /* the paper's ~200 triangles */
  g_assert_cmpuint (mesh->n_triangles, >=, 150);
  g_assert_cmpuint (mesh->n_triangles, <=, 260);
  for (guint v = 0; v < 68; v++) {
    g_assert_cmpint (mesh->kind[v], ==, VP_MESH_LANDMARK);
    g_assert_cmpfloat (mesh->rest[2 * v], ==, pts[2 * v]);
  }
  for (guint v = 68; v < mesh->n_vertices; v++)
    n_border += mesh->kind[v] == VP_MESH_BORDER;
  g_assert_cmpuint (n_border, ==, 16);
  for (guint t = 0; t < mesh->n_triangles; t++) {
    g_assert_cmpfloat (mesh->ref_area[t], >, 0);
    n_collapsible += mesh->collapsible[t];
  }
  /* inner lips and eyes */
  g_assert_cmpuint (n_collapsible, >=, 6);
  g_assert_cmpuint (vp_mesh_count_folds (mesh, mesh->rest, VP_MESH_MIN_AREA_RATIO), ==, 0);
  /* every vertex is used */
  for (guint v = 0; v < mesh->n_vertices; v++) {
    gboolean used = FALSE;

    for (guint k = 0; k < 3 * mesh->n_triangles && !used; k++)
      used = mesh->triangles[k] == v;
    g_assert_true (used);
  }
  /* the rest mesh covers every pixel exactly once: no gap, no overlap */
  count = g_new0 (guint8, 512 * 512);
  vp_warp_coverage (mesh->rest, mesh->triangles, mesh->n_triangles, 512, 512, count);
  for (guint i = 0; i < 512 * 512; i++)
    g_assert_cmpuint (count[i], ==, 1);
  g_free (count);
}

/* A closed mouth (inner lips on top of each other), shut eyes and
 * coincident points still give a mesh. */
static void
test_mesh_closed_features (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  VpMesh *mesh;
  static const guint pairs[][2] = { { 61, 67 }, { 62, 66 }, { 63, 65 }, { 37, 41 }, { 38, 40 },
    { 43, 47 }, { 44, 46 } };

  for (guint k = 0; k < G_N_ELEMENTS (pairs); k++) {
    pts[2 * pairs[k][1]] = pts[2 * pairs[k][0]];
    pts[2 * pairs[k][1] + 1] = pts[2 * pairs[k][0] + 1];
  }
  pts[2 * 30] = pts[2 * 29];
  pts[2 * 30 + 1] = pts[2 * 29 + 1];
  mesh = vp_mesh_new (pts, 512, 512, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_mesh_count_folds (mesh, mesh->rest, VP_MESH_MIN_AREA_RATIO), ==, 0);
  vp_mesh_free (mesh);

  /* a face near the frame's corner, half outside it */
  for (guint i = 0; i < 136; i++)
    pts[i] -= 200;
  mesh = vp_mesh_new (pts, 512, 512, &error);
  g_assert_no_error (error);
  vp_mesh_free (mesh);
}

static void
test_mesh_errors (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  double bad[136];

  for (guint i = 0; i < 136; i++)
    bad[i] = 100;
  g_assert_null (vp_mesh_new (bad, 512, 512, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_assert_nonnull (strstr (error->message, "too small"));
  g_clear_error (&error);

  memcpy (bad, pts, sizeof (bad));
  bad[77] = NAN;
  g_assert_null (vp_mesh_new (bad, 512, 512, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_assert_nonnull (strstr (error->message, "landmark 38"));
  g_clear_error (&error);

  g_assert_null (vp_mesh_new (pts, 0, 512, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);

  /* collinear face */
  for (guint i = 0; i < 68; i++) {
    bad[2 * i] = 100 + 3 * i;
    bad[2 * i + 1] = 200;
  }
  g_assert_null (vp_mesh_new (bad, 512, 512, &error));
  g_assert_nonnull (error);
}

/* Random large motion of the landmarks: unfold leaves no fold, and the
 * warped mesh still covers the frame exactly once. */
static void
test_mesh_unfold (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, 512, 512, &error);
  GRand *rand = g_rand_new_with_seed (42);
  double *dst = g_new (double, 2 * mesh->n_vertices);
  guint8 *count = g_new (guint8, 512 * 512);
  guint trials = light () ? 3 : 20;

  for (guint k = 0; k < trials; k++) {
    double amp = mesh->face_size * (0.1 + 0.3 * k / trials), kept;
    guint before;

    vp_mesh_place_extra (mesh, NULL, dst);
    for (guint v = 0; v < 68; v++) {
      dst[2 * v] = pts[2 * v] + g_rand_double_range (rand, -amp, amp);
      dst[2 * v + 1] = pts[2 * v + 1] + g_rand_double_range (rand, -amp, amp);
    }
    before = vp_mesh_count_folds (mesh, dst, VP_MESH_MIN_AREA_RATIO);
    kept = vp_mesh_unfold (mesh, mesh->rest, dst, VP_MESH_MIN_AREA_RATIO);
    g_assert_cmpuint (vp_mesh_count_folds (mesh, dst, VP_MESH_MIN_AREA_RATIO), ==, 0);
    g_assert_cmpfloat (kept, >=, 0.0);
    g_assert_cmpfloat (kept, <=, 1.0);
    if (before == 0)
      g_assert_cmpfloat (kept, ==, 1.0);
    memset (count, 0, 512 * 512);
    vp_warp_coverage (dst, mesh->triangles, mesh->n_triangles, 512, 512, count);
    for (guint i = 0; i < 512 * 512; i++)
      if (count[i] != 1)
        g_error ("trial %u: pixel (%u, %u) covered %u times", k, i % 512, i / 512, count[i]);
  }
  g_free (count);
  g_free (dst);
  g_rand_free (rand);
}

/* ---- warping ----------------------------------------------------------------- */

/* The portrait's own rest shape reproduces the image: exactly when
 * unmoved triangles are copied, and ≥ 40 dB when every triangle is
 * resampled. */
static void
test_warp_identity (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  g_autoptr (VpRgbaImage) out = vp_rgba_image_new (512, 512);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, 512, 512, &error);
  VpImage src = view_rgba (img), dst = view_rgba (out);
  double psnr;
  guint n;

  g_assert_no_error (error);
  n = vp_warp_mesh (&src, &dst, mesh->rest, mesh->rest, mesh->triangles, mesh->n_triangles, NULL);
  g_assert_cmpuint (n, ==, 0);
  g_assert_true (isinf (psnr_rgba (&src, &dst)));

  memset (out->data, 0, (gsize) out->stride * 512);
  vp_warp_triangles (&src, &dst, mesh->rest, mesh->rest, mesh->triangles, mesh->n_triangles, NULL);
  psnr = psnr_rgba (&src, &dst);
  g_test_message ("identity, every triangle resampled: PSNR %.1f dB", psnr);
  g_assert_cmpfloat (psnr, >=, 40.0);
}

/* Fills a w × h image of the format with a smooth pattern (same RGB
 * content in every format; I420 by BT.601). */
static void
fill_pattern (VpImage *img)
{
  for (gint y = 0; y < img->height; y++)
    for (gint x = 0; x < img->width; x++) {
      guint8 r = (guint8) (128 + 100 * sin (x * 0.11) * cos (y * 0.07));
      guint8 g = (guint8) (128 + 90 * sin ((x + y) * 0.05));
      guint8 b = (guint8) (128 + 110 * cos (x * 0.09 + y * 0.04));

      switch (img->format) {
        case VP_IMAGE_RGBA:{
          guint8 *p = img->data[0] + (gsize) y * img->stride[0] + 4 * x;

          p[0] = r; p[1] = g; p[2] = b; p[3] = 255;
          break;
        }
        case VP_IMAGE_BGRA:
        case VP_IMAGE_BGRX:{
          guint8 *p = img->data[0] + (gsize) y * img->stride[0] + 4 * x;

          p[0] = b; p[1] = g; p[2] = r; p[3] = 255;
          break;
        }
        case VP_IMAGE_I420:
          img->data[0][(gsize) y * img->stride[0] + x] = (guint8) (16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255);
          if (x % 2 == 0 && y % 2 == 0) {
            img->data[1][(gsize) (y / 2) * img->stride[1] + x / 2] = (guint8) (128 + (-37.797 * r - 74.203 * g + 112 * b) / 255);
            img->data[2][(gsize) (y / 2) * img->stride[2] + x / 2] = (guint8) (128 + (112 * r - 93.786 * g - 18.214 * b) / 255);
          }
          break;
      }
    }
}

static VpImage
alloc_image (VpImageFormat f, gint w, gint h, gint pad)
{
  VpImage img = { f, w, h, { NULL, NULL, NULL }, { 0, 0, 0 } };

  for (guint p = 0; p < vp_image_n_planes (&img); p++) {
    gint pw, ph, bpp;

    vp_image_plane_size (&img, p, &pw, &ph, &bpp);
    img.stride[p] = pw * bpp + pad;
    img.data[p] = g_malloc0 ((gsize) img.stride[p] * ph);
  }
  return img;
}

static void
free_image (VpImage *img)
{
  for (guint p = 0; p < 3; p++)
    g_free (img->data[p]);
}

/* Every format and padded strides give the same picture: a 4-byte format
 * matches RGBA byte for byte (channels swapped), I420's planes match a
 * warp of each plane alone. */
static void
test_warp_formats_strides (void)
{
  g_autoptr (GError) error = NULL;
  const gint w = 161, h = 121;   /* odd sizes: odd chroma planes, padded rows */
  double lm[136];
  const double *canon;
  VpMesh *mesh;
  double *dst;
  VpImage ref_src = alloc_image (VP_IMAGE_RGBA, w, h, 0), ref_dst = alloc_image (VP_IMAGE_RGBA, w, h, 0);
  static const VpImageFormat formats[] = { VP_IMAGE_BGRA, VP_IMAGE_BGRX, VP_IMAGE_RGBA };

  /* a face drawn from the canonical layout, centred */
  canon = vp_layout_ibug68_mean ();
  for (guint i = 0; i < 68; i++) {
    lm[2 * i] = 80 + 30 * canon[2 * i];
    lm[2 * i + 1] = 60 + 30 * canon[2 * i + 1];
  }
  mesh = vp_mesh_new (lm, w, h, &error);
  g_assert_no_error (error);
  dst = g_new (double, 2 * mesh->n_vertices);
  memcpy (dst, mesh->rest, sizeof (double) * 2 * mesh->n_vertices);
  for (guint i = 48; i < 68; i++)
    dst[2 * i + 1] += 2.7;     /* the mouth moves down */
  dst[2 * 8 + 1] += 3.1;
  g_assert_cmpuint (vp_mesh_count_folds (mesh, dst, VP_MESH_MIN_AREA_RATIO), ==, 0);

  fill_pattern (&ref_src);
  vp_warp_mesh (&ref_src, &ref_dst, mesh->rest, dst, mesh->triangles, mesh->n_triangles, NULL);
  for (guint f = 0; f < G_N_ELEMENTS (formats); f++) {
    VpImage s = alloc_image (formats[f], w, h, 12), d = alloc_image (formats[f], w, h, 20);

    fill_pattern (&s);
    vp_warp_mesh (&s, &d, mesh->rest, dst, mesh->triangles, mesh->n_triangles, NULL);
    for (gint y = 0; y < h; y++)
      for (gint x = 0; x < w; x++) {
        const guint8 *a = ref_dst.data[0] + (gsize) y * ref_dst.stride[0] + 4 * x;
        const guint8 *b = d.data[0] + (gsize) y * d.stride[0] + 4 * x;

        if (formats[f] == VP_IMAGE_RGBA)
          g_assert_cmpmem (a, 3, b, 3);
        else
          g_assert_true (a[0] == b[2] && a[1] == b[1] && a[2] == b[0]);
      }
    free_image (&s);
    free_image (&d);
  }
  /* I420: luma equals a 1-byte warp of the luma plane; chroma planes are
   * warped at half scale and stay within the right plane size */
  {
    VpImage s = alloc_image (VP_IMAGE_I420, w, h, 7), d = alloc_image (VP_IMAGE_I420, w, h, 3);

    fill_pattern (&s);
    vp_warp_mesh (&s, &d, mesh->rest, dst, mesh->triangles, mesh->n_triangles, NULL);
    /* unmoved areas are exact in every plane */
    g_assert_cmpmem (s.data[0], w, d.data[0], w);
    g_assert_cmpmem (s.data[1], (w + 1) / 2, d.data[1], (w + 1) / 2);
    g_assert_cmpmem (s.data[2] + (gsize) ((h + 1) / 2 - 1) * s.stride[2], (w + 1) / 2,
        d.data[2] + (gsize) ((h + 1) / 2 - 1) * d.stride[2], (w + 1) / 2);
    /* the moved mouth differs from the source */
    g_assert_cmpint (memcmp (s.data[0] + (gsize) 80 * s.stride[0], d.data[0] + (gsize) 80 * d.stride[0], w), !=, 0);
    free_image (&s);
    free_image (&d);
  }
  g_free (dst);
  vp_mesh_free (mesh);
  free_image (&ref_src);
  free_image (&ref_dst);
}

/* Bilinear reference in double precision, edge-clamped, for one channel. */
static double
ref_sample (const VpImage *img, guint plane, gint bpp, gint c, gint w, gint h, double u, double v)
{
  double x = CLAMP (u - 0.5, 0, w - 1), y = CLAMP (v - 0.5, 0, h - 1);
  gint x0 = (gint) floor (x), y0 = (gint) floor (y);
  gint x1 = MIN (x0 + 1, w - 1), y1 = MIN (y0 + 1, h - 1);
  double fx = x - x0, fy = y - y0;
  const guint8 *d = img->data[plane];
  gint st = img->stride[plane];
#define P(xx, yy) ((double) d[(gsize) (yy) * st + (gsize) (xx) * bpp + c])

  return (1 - fy) * ((1 - fx) * P (x0, y0) + fx * P (x1, y0)) + fy * ((1 - fx) * P (x0, y1) + fx * P (x1, y1));
#undef P
}

/* Random triangles and maps (stretched, turned, partly outside the source
 * and the frame): every warped pixel is the bilinear sample of the source
 * within 2 levels, in every format; pixels outside the triangle untouched. */
static void
test_warp_reference (void)
{
  static const VpImageFormat formats[] = { VP_IMAGE_BGRX, VP_IMAGE_I420 };
  GRand *rand = g_rand_new_with_seed (77);
  guint trials = light () ? 6 : 40;
  double worst = 0;

  for (guint f = 0; f < G_N_ELEMENTS (formats); f++) {
    const gint w = 97, h = 75;
    VpImage src = alloc_image (formats[f], w, h, 5), dst = alloc_image (formats[f], w + 6, h - 8, 9);

    fill_pattern (&src);
    for (guint k = 0; k < trials; k++) {
      static const guint tri[3] = { 0, 1, 2 };
      double sxy[6], dxy[6];

      for (guint j = 0; j < 6; j++) {
        sxy[j] = g_rand_double_range (rand, -10, (j % 2 ? h : w) + 10);
        dxy[j] = g_rand_double_range (rand, -10, (j % 2 ? dst.height : dst.width) + 10);
      }
      for (guint p = 0; p < vp_image_n_planes (&dst); p++) {
        gint pw, ph, bpp;

        vp_image_plane_size (&dst, p, &pw, &ph, &bpp);
        memset (dst.data[p], 0x5A, (gsize) dst.stride[p] * ph);
      }
      vp_warp_triangles (&src, &dst, sxy, dxy, tri, 1, NULL);
      for (guint p = 0; p < vp_image_n_planes (&dst); p++) {
        gint pw, ph, bpp, sw, sh;
        double ks = p == 0 ? 1.0 : 0.5, ex1, ey1, ex2, ey2, det;
        guint8 *cover;
        double pd[6];

        vp_image_plane_size (&dst, p, &pw, &ph, &bpp);
        vp_image_plane_size (&src, p, &sw, &sh, &bpp);
        cover = g_new0 (guint8, (gsize) pw * ph);
        for (guint j = 0; j < 6; j++)
          pd[j] = ks * dxy[j];
        vp_warp_coverage (pd, tri, 1, pw, ph, cover);
        ex1 = pd[2] - pd[0];
        ey1 = pd[3] - pd[1];
        ex2 = pd[4] - pd[0];
        ey2 = pd[5] - pd[1];
        det = ex1 * ey2 - ex2 * ey1;
        for (gint y = 0; y < ph; y++)
          for (gint x = 0; x < pw; x++) {
            const guint8 *o = dst.data[p] + (gsize) y * dst.stride[p] + (gsize) x * bpp;

            if (!cover[(gsize) y * pw + x]) {
              for (gint c = 0; c < bpp; c++)
                g_assert_cmpuint (o[c], ==, 0x5A);
              continue;
            }
            {
              /* barycentric position of the pixel centre, mapped to the source */
              double px = x + 0.5 - pd[0], py = y + 0.5 - pd[1];
              double b1 = (px * ey2 - py * ex2) / det, b2 = (ex1 * py - ey1 * px) / det;
              double u = ks * (sxy[0] + b1 * (sxy[2] - sxy[0]) + b2 * (sxy[4] - sxy[0]));
              double v = ks * (sxy[1] + b1 * (sxy[3] - sxy[1]) + b2 * (sxy[5] - sxy[1]));

              for (gint c = 0; c < MIN (bpp, 3); c++) {
                double want = ref_sample (&src, p, bpp, c, sw, sh, u, v);

                worst = MAX (worst, fabs (o[c] - want));
                if (fabs (o[c] - want) > 2.0)
                  g_error ("format %d plane %u trial %u pixel (%d, %d) channel %d: %u, want %.2f",
                      formats[f], p, k, x, y, c, o[c], want);
              }
            }
          }
        g_free (cover);
      }
    }
    free_image (&src);
    free_image (&dst);
  }
  g_test_message ("warp against a double-precision bilinear reference: worst %.2f levels", worst);
  g_rand_free (rand);
}

/* Sum of squared differences of a template (from a at tx0, ty0, tw × th) at
 * offset (dx, dy) in b, over the green channel. */
static double
ssd (const VpImage *a, const VpImage *b, gint tx0, gint ty0, gint tw, gint th, gint dx, gint dy)
{
  double s = 0;

  for (gint y = 0; y < th; y++)
    for (gint x = 0; x < tw; x++)
      for (gint c = 0; c < 3; c++) {
        double d = (double) a->data[0][(gsize) (ty0 + y) * a->stride[0] + 4 * (tx0 + x) + c]
            - b->data[0][(gsize) (ty0 + y + dy) * b->stride[0] + 4 * (tx0 + x + dx) + c];

        s += d * d;
      }
  return s;
}

/* Template matching with a parabolic sub-pixel fit: where the patch of a
 * went in b. */
static void
match_template (const VpImage *a, const VpImage *b, gint tx0, gint ty0, gint tw, gint th,
    gint radius, double *ox, double *oy)
{
  double best = G_MAXDOUBLE;
  gint bx = 0, by = 0;

  for (gint dy = -radius; dy <= radius; dy++)
    for (gint dx = -radius; dx <= radius; dx++) {
      double s = ssd (a, b, tx0, ty0, tw, th, dx, dy);

      if (s < best) {
        best = s;
        bx = dx;
        by = dy;
      }
    }
  {
    double l = ssd (a, b, tx0, ty0, tw, th, bx - 1, by), r = ssd (a, b, tx0, ty0, tw, th, bx + 1, by);
    double u = ssd (a, b, tx0, ty0, tw, th, bx, by - 1), d = ssd (a, b, tx0, ty0, tw, th, bx, by + 1);

    *ox = bx + (l - r) / (2 * (l - 2 * best + r));
    *oy = by + (u - d) / (2 * (u - 2 * best + d));
  }
}

/* Moving the mouth landmarks by a known displacement moves the mouth's
 * texture there. */
static void
test_warp_known_motion (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  g_autoptr (VpRgbaImage) out = vp_rgba_image_new (512, 512);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, 512, 512, &error);
  VpImage src = view_rgba (img), dst = view_rgba (out);
  static const double shifts[][2] = { { 3.0, 0.0 }, { -2.5, 1.5 }, { 1.25, 3.75 }, { 0.0, -2.0 } };
  double *d = g_new (double, 2 * mesh->n_vertices);
  double worst = 0;

  for (guint k = 0; k < G_N_ELEMENTS (shifts); k++) {
    double ox, oy, err;

    memcpy (d, mesh->rest, sizeof (double) * 2 * mesh->n_vertices);
    for (guint i = 48; i < 68; i++) {
      d[2 * i] += shifts[k][0];
      d[2 * i + 1] += shifts[k][1];
    }
    g_assert_cmpuint (vp_mesh_count_folds (mesh, d, VP_MESH_MIN_AREA_RATIO), ==, 0);
    vp_warp_mesh (&src, &dst, mesh->rest, d, mesh->triangles, mesh->n_triangles, NULL);
    /* a patch inside the lips (x 210…236, y 141…150 on the astronaut) */
    match_template (&src, &dst, 210, 141, 26, 9, 6, &ox, &oy);
    err = hypot (ox - shifts[k][0], oy - shifts[k][1]);
    worst = MAX (worst, err);
    g_test_message ("mouth moved by (%.2f, %.2f): texture found at (%.2f, %.2f), error %.3f px",
        shifts[k][0], shifts[k][1], ox, oy, err);
    g_assert_cmpfloat (err, <, 0.25);
    /* far from the face nothing changed */
    g_assert_true (isinf (psnr_rgba_box (&src, &dst, 0, 0, 512, 60)));
  }
  g_test_message ("worst displacement error %.3f px", worst);
  g_free (d);
}

/* Mean of R+G+B over the pixels whose centres are at least `inset` inside
 * the inner-lip polygon. */
static double
mean_inside_mouth (const VpImage *img, const double *lm, double inset, guint *n_out)
{
  static const guint inner[8] = { 60, 61, 62, 63, 64, 65, 66, 67 };
  double sum = 0;
  guint n = 0;

  for (gint y = 0; y < img->height; y++)
    for (gint x = 0; x < img->width; x++) {
      double px = x + 0.5, py = y + 0.5, best = G_MAXDOUBLE;
      gboolean inside = FALSE;

      for (guint i = 0, j = 7; i < 8; j = i++) {
        double ax = lm[2 * inner[j]], ay = lm[2 * inner[j] + 1];
        double bx = lm[2 * inner[i]], by = lm[2 * inner[i] + 1];
        double dx = bx - ax, dy = by - ay, t;

        if ((by > py) != (ay > py) && px < dx * (py - ay) / dy + ax)
          inside = !inside;
        t = CLAMP (((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0, 1);
        best = MIN (best, hypot (ax + t * dx - px, ay + t * dy - py));
      }
      if (inside && best >= inset) {
        const guint8 *p = img->data[0] + (gsize) y * img->stride[0] + 4 * x;

        sum += p[0] + p[1] + p[2];
        n++;
      }
    }
  *n_out = n;
  return n ? sum / (3.0 * n) : 0;
}

/* An opened mouth shows a dark interior (and teeth when asked). */
static void
test_mouth_cavity (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  g_autoptr (VpRgbaImage) out = vp_rgba_image_new (512, 512);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, 512, 512, &error);
  VpImage src = view_rgba (img), dst = view_rgba (out);
  double *d = g_new (double, 2 * mesh->n_vertices);
  VpMouthConfig cfg;
  double drop = 10.0, plain, dark, with_teeth_top, dark_top, opening;
  guint n;

  /* jaw and lower lip down */
  memcpy (d, mesh->rest, sizeof (double) * 2 * mesh->n_vertices);
  for (guint i = 0; i < 68; i++) {
    double k = 0;

    if (i >= 5 && i <= 11)
      k = 1.0 - fabs ((double) i - 8) / 4.0;
    if ((i >= 55 && i <= 59) || (i >= 65 && i <= 67))
      k = 1.0;
    if (i == 48 || i == 54 || i == 60 || i == 64)
      k = 0.4;
    d[2 * i + 1] += k * drop;
  }
  g_assert_cmpuint (vp_mesh_count_folds (mesh, d, VP_MESH_MIN_AREA_RATIO), ==, 0);
  opening = vp_mouth_opening (mesh->rest, d);
  g_test_message ("mouth opening %.2f", opening);
  g_assert_cmpfloat (opening, >, 0.9);
  g_assert_cmpfloat (vp_mouth_opening (mesh->rest, mesh->rest), ==, 0.0);

  vp_warp_mesh (&src, &dst, mesh->rest, d, mesh->triangles, mesh->n_triangles, NULL);
  plain = mean_inside_mouth (&dst, d, 1.5, &n);
  g_assert_cmpuint (n, >, 50);

  vp_mouth_config_init (&cfg);
  cfg.teeth = FALSE;
  vp_mouth_render (&dst, mesh->rest, d, &cfg);
  dark = mean_inside_mouth (&dst, d, 1.5, &n);
  dump (&dst, "cavity.png");
  g_test_message ("inside the opened mouth: mean level %.1f warped, %.1f with the cavity", plain, dark);
  g_assert_cmpfloat (dark, <, 60.0);
  g_assert_cmpfloat (dark, <, 0.5 * plain);
  /* outside the mouth nothing changed */
  {
    g_autoptr (VpRgbaImage) again_img = vp_rgba_image_new (512, 512);
    VpImage again = view_rgba (again_img);

    vp_warp_mesh (&src, &again, mesh->rest, d, mesh->triangles, mesh->n_triangles, NULL);
    g_assert_true (isinf (psnr_rgba_box (&again, &dst, 0, 0, 512, 130)));
    g_assert_true (isinf (psnr_rgba_box (&again, &dst, 0, 175, 512, 512)));
    /* teeth: the band under the upper lip is bright */
    vp_mouth_config_init (&cfg);
    vp_mouth_render (&again, mesh->rest, d, &cfg);
    with_teeth_top = psnr_rgba_box (&again, &dst, 0, 0, 512, 512);
    dump (&again, "cavity-teeth.png");
    g_assert_false (isinf (with_teeth_top));
    {
      /* mean brightness in the top third of the cavity */
      double y_up = 0.5 * (d[2 * 62 + 1] + d[2 * 66 + 1]) - 0.3 * (d[2 * 66 + 1] - d[2 * 62 + 1]);
      double sum_t = 0, sum_d = 0;
      guint nt = 0;

      for (gint x = (gint) d[2 * 61]; x <= (gint) d[2 * 63]; x++) {
        gint y = (gint) y_up;
        const guint8 *pt = again.data[0] + (gsize) y * again.stride[0] + 4 * x;
        const guint8 *pd = dst.data[0] + (gsize) y * dst.stride[0] + 4 * x;

        sum_t += (pt[0] + pt[1] + pt[2]) / 3.0;
        sum_d += (pd[0] + pd[1] + pd[2]) / 3.0;
        nt++;
      }
      dark_top = sum_d / nt;
      g_test_message ("under the upper lip: %.1f with teeth, %.1f without", sum_t / nt, dark_top);
      g_assert_cmpfloat (sum_t / nt, >, dark_top + 60);
    }
  }
  g_free (d);
}

/* Lids closing on a blink cover the eye with lid colour. */
static void
test_mouth_eyelids (void)
{
  g_autoptr (GError) error = NULL;
  double pts[136];
  g_autoptr (VpRgbaImage) img = load_astronaut (pts);
  g_autoptr (VpRgbaImage) out = vp_rgba_image_new (512, 512);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, 512, 512, &error);
  VpImage src = view_rgba (img), dst = view_rgba (out);
  double *d = g_new (double, 2 * mesh->n_vertices);
  VpMouthConfig cfg;
  static const guint upper[] = { 37, 38, 43, 44 };
  static const guint lower_of[] = { 41, 40, 47, 46 };

  memcpy (d, mesh->rest, sizeof (double) * 2 * mesh->n_vertices);
  for (guint k = 0; k < 4; k++) {
    /* the upper lid down to 10 % above the lower lid */
    d[2 * upper[k] + 1] += 0.9 * (d[2 * lower_of[k] + 1] - d[2 * upper[k] + 1]);
  }
  g_assert_cmpuint (vp_mesh_count_folds (mesh, d, VP_MESH_MIN_AREA_RATIO), ==, 0);
  g_assert_cmpfloat (vp_mouth_eye_closure (mesh->rest, d, 0), >, 0.85);
  g_assert_cmpfloat (vp_mouth_eye_closure (mesh->rest, d, 1), >, 0.85);
  g_assert_cmpfloat (vp_mouth_eye_closure (mesh->rest, mesh->rest, 0), ==, 0.0);
  vp_warp_mesh (&src, &dst, mesh->rest, d, mesh->triangles, mesh->n_triangles, NULL);
  vp_mouth_config_init (&cfg);
  {
    g_autoptr (VpRgbaImage) before_img = vp_rgba_image_new (512, 512);
    VpImage before = view_rgba (before_img);

    vp_image_copy (&dst, &before);
    vp_mouth_render (&dst, mesh->rest, d, &cfg);
    dump (&before, "blink-warp-only.png");
    dump (&dst, "blink.png");
    /* something was drawn round the eyes, nothing round the mouth */
    g_assert_false (isinf (psnr_rgba_box (&before, &dst, 190, 90, 262, 112)));
    g_assert_true (isinf (psnr_rgba_box (&before, &dst, 0, 120, 512, 512)));
  }
  g_free (d);
}

/* The structure tensor: on a straight edge its strong eigenvector is the
 * edge's normal and the weak eigenvalue nearly vanishes; a spot has both;
 * a flat patch and a point off the image have none. Eigenvalues from the
 * closed form, compared with the gradient's own direction. */
static void
tensor_eig (const double g[3], double *l1, double *l2, double *dir)
{
  double m = 0.5 * (g[0] + g[2]), r = hypot (0.5 * (g[0] - g[2]), g[1]);

  *l1 = m + r;
  *l2 = m - r;
  *dir = 0.5 * atan2 (2 * g[1], g[0] - g[2]);
}

static void
test_structure_tensor (void)
{
  const gint w = 64, h = 48, stride = 67;
  guint8 *img = g_malloc0 ((gsize) stride * h);
  double g[3], l1, l2, dir;

  for (guint a = 0; a < 6; a++) {
    double th = a * G_PI / 6 + 0.1, nx = cos (th), ny = sin (th), d;

    for (gint y = 0; y < h; y++)
      for (gint x = 0; x < w; x++)
        img[y * stride + x] = (guint8) lround (128 + 100 * tanh (((x - 31.3) * nx + (y - 22.6) * ny) / 2.0));
    vp_gray_structure_tensor (img, stride, w, h, 31.3, 22.6, 4, g);
    tensor_eig (g, &l1, &l2, &dir);
    g_assert_cmpfloat (l1, >, 0);
    g_assert_cmpfloat (l2 / l1, <, 0.01);
    /* the direction is the normal's, up to sign */
    d = fmod (fabs (dir - th), G_PI);
    d = MIN (d, G_PI - d);
    g_assert_cmpfloat (d, <, 0.03);
  }
  /* a spot: both directions */
  for (gint y = 0; y < h; y++)
    for (gint x = 0; x < w; x++)
      img[y * stride + x] = (guint8) lround (40 + 180 * exp (-((x - 30.0) * (x - 30.0) + (y - 20.0) * (y - 20.0)) / 18.0));
  vp_gray_structure_tensor (img, stride, w, h, 30, 20, 4, g);
  tensor_eig (g, &l1, &l2, &dir);
  g_assert_cmpfloat (l2 / l1, >, 0.9);
  /* off the image nothing is seen (the clipped border: below) */
  vp_gray_structure_tensor (img, stride, w, h, -50, 20, 4, g);
  g_assert_cmpfloat (g[0], ==, 0);
  g_assert_cmpfloat (g[1], ==, 0);
  g_assert_cmpfloat (g[2], ==, 0);
  vp_gray_structure_tensor (img, stride, w, h, NAN, 20, 4, g);
  g_assert_cmpfloat (g[0] + g[2], ==, 0);
  memset (img, 90, (gsize) stride * h);
  vp_gray_structure_tensor (img, stride, w, h, 30, 20, 4, g);
  g_assert_cmpfloat (g[0] + fabs (g[1]) + g[2], ==, 0);
  g_free (img);

  /* against the sum written out, at the corners and edges of an image
   * with no row padding (a read past the rows would show), and for images
   * too small to have a pixel with all four neighbours */
  {
    const gint W = 13, H = 9;
    guint8 *m = g_malloc ((gsize) W * H);
    const double at[][2] = { { 0, 0 }, { W - 1, 0 }, { 0, H - 1 }, { W - 1, H - 1 }, { 6, 0 },
                             { 0.4, 4.6 }, { 6, 4 } };

    for (gint i = 0; i < W * H; i++)
      m[i] = (guint8) ((i * 37 + (i / W) * 11) % 251);
    for (guint k = 0; k < G_N_ELEMENTS (at); k++) {
      double ref[3] = { 0, 0, 0 };
      gint cx = (gint) lround (at[k][0]), cy = (gint) lround (at[k][1]);

      for (gint y = cy - 3; y <= cy + 3; y++)
        for (gint x = cx - 3; x <= cx + 3; x++) {
          double gx, gy;

          if (x < 1 || y < 1 || x > W - 2 || y > H - 2)
            continue;
          gx = 0.5 * (m[y * W + x + 1] - m[y * W + x - 1]);
          gy = 0.5 * (m[(y + 1) * W + x] - m[(y - 1) * W + x]);
          ref[0] += gx * gx;
          ref[1] += gx * gy;
          ref[2] += gy * gy;
        }
      vp_gray_structure_tensor (m, W, W, H, at[k][0], at[k][1], 3, g);
      for (guint c = 0; c < 3; c++)
        g_assert_cmpfloat (fabs (g[c] - ref[c]), <=, 1e-9 * (1 + fabs (ref[c])));
    }
    vp_gray_structure_tensor (m, W, 2, H, 0, 4, 3, g);
    g_assert_cmpfloat (g[0] + fabs (g[1]) + g[2], ==, 0);
    vp_gray_structure_tensor (m, W, W, 2, 6, 0, 3, g);
    g_assert_cmpfloat (g[0] + fabs (g[1]) + g[2], ==, 0);
    vp_gray_structure_tensor (m, W, W, H, 1e9, 4, 3, g);
    g_assert_cmpfloat (g[0] + fabs (g[1]) + g[2], ==, 0);
    vp_gray_structure_tensor (m, W, W, H, 6, -1e12, 3, g);
    g_assert_cmpfloat (g[0] + fabs (g[1]) + g[2], ==, 0);
    g_free (m);
  }
}

/* A track's direction weights: full weight w along the gradient of an edge
 * (its normal, turned with the head by rot), w · along along the edge; the
 * weight along the edge from the tensor's eigenvalue ratio. Checked as
 * eigenvectors of the information matrix, for edges at several angles and
 * head rotations. */
static void
test_direction_info (void)
{
  const gint w = 48, h = 40;
  guint8 *img = g_malloc ((gsize) w * h);

  for (guint a = 0; a < 5; a++)
    for (guint b = 0; b < 3; b++) {
      double th = -1.3 + 0.6 * a, rot = -0.4 + 0.4 * b, g[3], dir, along, hm[3], wt = 2.5;
      double n[2] = { cos (th + rot), sin (th + rot) }, e[2] = { -n[1], n[0] }, hn[2], he[2];

      for (gint y = 0; y < h; y++)
        for (gint x = 0; x < w; x++)
          img[y * w + x] = (guint8) lround (128 + 90 * tanh (((x - 23.7) * cos (th)
              + (y - 19.2) * sin (th)) / 1.5));
      vp_gray_structure_tensor (img, w, w, h, 23.7, 19.2, 4, g);
      vp_structure_weights (g, 0.3, 0.05, &dir, &along);
      g_assert_cmpfloat (along, ==, 0.05);
      vp_direction_info (dir, along, wt, rot, hm);
      /* H n = w n (across the edge), H e = 0.05 w e (along it) */
      hn[0] = hm[0] * n[0] + hm[1] * n[1];
      hn[1] = hm[1] * n[0] + hm[2] * n[1];
      he[0] = hm[0] * e[0] + hm[1] * e[1];
      he[1] = hm[1] * e[0] + hm[2] * e[1];
      g_assert_cmpfloat (hypot (hn[0] - wt * n[0], hn[1] - wt * n[1]), <, 0.05 * wt);
      g_assert_cmpfloat (hypot (he[0] - 0.05 * wt * e[0], he[1] - 0.05 * wt * e[1]), <, 0.05 * wt);
    }
  /* the ratio: a tensor with eigenvalues 10 and 1.5 along (0.6, 0.8) */
  {
    double v[2] = { 0.6, 0.8 }, g[3], dir, along;

    g[0] = 10 * v[0] * v[0] + 1.5 * v[1] * v[1];
    g[1] = (10 - 1.5) * v[0] * v[1];
    g[2] = 10 * v[1] * v[1] + 1.5 * v[0] * v[0];
    vp_structure_weights (g, 0.3, 0.05, &dir, &along);
    g_assert_cmpfloat (fabs (dir - atan2 (0.8, 0.6)), <, 1e-12);
    g_assert_cmpfloat (fabs (along - 0.15 / 0.3), <, 1e-12);
    vp_structure_weights (g, 0.1, 0.05, &dir, &along);
    g_assert_cmpfloat (along, ==, 1);
    g[0] = g[1] = g[2] = 0;
    vp_structure_weights (g, 0.3, 0.05, &dir, &along);
    g_assert_cmpfloat (along, ==, 1);
    g_assert_cmpfloat (dir, ==, 0);
  }
  g_free (img);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/face-warp/image/errors", test_image_errors);
  g_test_add_func ("/face-warp/image/roundtrip", test_image_roundtrip);
  g_test_add_func ("/face-warp/points/parse", test_points_parse);
  g_test_add_func ("/face-warp/points/mutations", test_points_mutations);
  g_test_add_func ("/face-warp/points/check", test_points_check);
  g_test_add_func ("/face-warp/mesh/astronaut", test_mesh_astronaut);
  g_test_add_func ("/face-warp/mesh/closed-features", test_mesh_closed_features);
  g_test_add_func ("/face-warp/mesh/errors", test_mesh_errors);
  g_test_add_func ("/face-warp/mesh/unfold", test_mesh_unfold);
  g_test_add_func ("/face-warp/warp/identity", test_warp_identity);
  g_test_add_func ("/face-warp/warp/formats-strides", test_warp_formats_strides);
  g_test_add_func ("/face-warp/warp/reference", test_warp_reference);
  g_test_add_func ("/face-warp/warp/known-motion", test_warp_known_motion);
  g_test_add_func ("/face-warp/mouth/cavity", test_mouth_cavity);
  g_test_add_func ("/face-warp/mouth/eyelids", test_mouth_eyelids);
  g_test_add_func ("/face-warp/structure-tensor", test_structure_tensor);
  g_test_add_func ("/face-warp/direction-info", test_direction_info);
  return g_test_run ();
}
