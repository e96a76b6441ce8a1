/* voicepuppet — GstHarness tests of facewarp: still portraits (identity,
 * known motion, the mouth interior, formats, scaling, no folds at
 * exaggeration 2, show-mesh), aggregation with a video stream (face
 * faster and slower than video, GAP, EOS on either pad, renegotiation,
 * frames without a face) and errors (missing or unreadable image or
 * points, wrong caps).
 *
 * The portrait is scikit-image's astronaut with the landmarks of
 * tests/data/astronaut.points (made once with dlib). VP_TEST_LIGHT=1 (set
 * for valgrind runs) uses fewer frames and a smaller video; when it is not
 * set, one more test finds the portrait's landmarks with the face detector
 * and dlib's predictor. */
#include "vp-test-util.h"

#include <math.h>
#include <string.h>

#include <gst/video/video.h>
#include <glib/gstdio.h>
#include <unistd.h>

#include "cv/vp-cv-image.h"
#include "face/vp-layout.h"
#include "face/vp-mesh.h"
#include "face/vp-retarget.h"
#include "vp-face-meta.h"

#define ASTRONAUT "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"
#define N68 68
#define FACE_CAPS(fps) "application/x-vp-face,format=F32LE,n-points=68,layout=ibug68,framerate=" fps

static gboolean
light (void)
{
  return g_getenv ("VP_TEST_LIGHT") != NULL;
}

static gchar *
points_path (void)
{
  const char *root = g_getenv ("VP_SOURCE_ROOT");

  return g_build_filename (root ? root : ".", "tests", "data", "astronaut.points", NULL);
}

static void
astronaut_points (double *pts)
{
  g_autofree gchar *path = points_path ();
  g_autoptr (GError) error = NULL;

  fail_unless (vp_mesh_points_load (path, pts, &error), "%s", error ? error->message : "");
}

static VpRgbaImage *
astronaut_image (void)
{
  g_autoptr (GError) error = NULL;
  VpRgbaImage *img = vp_cv_image_load (ASTRONAUT, &error);

  fail_unless (img != NULL, "%s", error ? error->message : "");
  return img;
}

/* ---- face frames ------------------------------------------------------------- */

/* A face frame: the canonical mean face plus disp (2 × 68, may be NULL). */
static GstBuffer *
face_buffer (const float *disp, guint32 flags, GstClockTime pts, GstClockTime dur)
{
  const double *mean = vp_layout_ibug68_mean ();
  gsize size = sizeof (VpFaceHeader) + sizeof (float) * 2 * N68;
  GstBuffer *buf = gst_buffer_new_allocate (NULL, size, NULL);
  VpFaceHeader hdr = { flags, 1.0f, 0, 0, 1.0f, 0 };
  float pts_n[2 * N68];

  for (guint i = 0; i < 2 * N68; i++)
    pts_n[i] = (float) mean[i] + (disp ? disp[i] : 0.0f);
  gst_buffer_fill (buf, 0, &hdr, sizeof (hdr));
  gst_buffer_fill (buf, sizeof (hdr), pts_n, sizeof (pts_n));
  GST_BUFFER_PTS (buf) = pts;
  GST_BUFFER_DURATION (buf) = dur;
  if (!(flags & VP_FACE_FLAG_FOUND))
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_GAP);
  return buf;
}

#define FOUND (VP_FACE_FLAG_FOUND | VP_FACE_FLAG_PREDICTED)
#define FRAME(k, fps) ((GstClockTime) (k) * GST_SECOND / (fps))

/* Jaw and lower lip down by amount (normalised units). */
static void
open_mouth (float *d, double amount)
{
  memset (d, 0, sizeof (float) * 2 * N68);
  for (guint i = 0; i < N68; i++) {
    double k = 0;

    if (i >= 5 && i <= 11)
      k = 1.0 - fabs ((double) i - 8) / 4.0;
    if ((i >= 55 && i <= 59) || (i >= 65 && i <= 67))
      k = 1.0;
    if (i == 48 || i == 54 || i == 60 || i == 64)
      k = 0.35;
    d[2 * i + 1] = (float) (k * amount);
  }
}

static gboolean
meta_image_points (GstBuffer *b, float *xy)
{
  VpFaceMetaInfo info;

  if (!vp_face_meta_get (b, &info) || info.n_points != N68)
    return FALSE;
  memcpy (xy, info.image_points, sizeof (float) * 2 * N68);
  return TRUE;
}

/* facetrack's landmark meta on a video frame. The test builds it by hand:
 * vp_face_meta_set() from the test's own copy of elements/vp-face-meta.c
 * would register the custom meta a second time next to the plugin's copy
 * (a GLib critical). Same fields as vp_face_meta_set(). */
static void
attach_face_meta (GstBuffer *b, const float *image_points, const float *points)
{
  GstCustomMeta *meta = gst_buffer_add_custom_meta (b, "VpFaceMeta");
  GstStructure *s;
  GBytes *pts, *img;

  fail_unless (meta != NULL, "the plugin has not registered VpFaceMeta");
  s = gst_custom_meta_get_structure (meta);
  pts = g_bytes_new (points, sizeof (float) * 2 * N68);
  img = g_bytes_new (image_points, sizeof (float) * 2 * N68);
  gst_structure_set (s, "n-points", G_TYPE_INT, N68, "layout", G_TYPE_STRING, "ibug68",
      "flags", G_TYPE_UINT, (guint) (VP_FACE_FLAG_FOUND | VP_FACE_FLAG_TRACKED),
      "confidence", G_TYPE_FLOAT, 1.0f, "tx", G_TYPE_FLOAT, 0.0f, "ty", G_TYPE_FLOAT, 0.0f,
      "scale", G_TYPE_FLOAT, 1.0f, "rotation", G_TYPE_FLOAT, 0.0f,
      "points", G_TYPE_BYTES, pts, "image-points", G_TYPE_BYTES, img,
      "box-x", G_TYPE_INT, 0, "box-y", G_TYPE_INT, 0, "box-w", G_TYPE_INT, 0,
      "box-h", G_TYPE_INT, 0, NULL);
  g_bytes_unref (pts);
  g_bytes_unref (img);
}

/* ---- still harness ----------------------------------------------------------- */

/* A harness on the face pad of a facewarp made from a description. */
static GstHarness *
harness_parse (const gchar *desc)
{
  GstElement *e = gst_parse_launch (desc, NULL);
  GstHarness *h;

  fail_unless (e != NULL && GST_IS_AGGREGATOR (e), "cannot make %s", desc);
  h = gst_harness_new_with_element (e, "face", "src");
  gst_object_unref (e);
  return h;
}

static GstHarness *
still_harness (const gchar *props, const gchar *sink_caps, const gchar *face_caps)
{
  g_autofree gchar *points = points_path ();
  g_autofree gchar *desc = g_strdup_printf ("facewarp image=%s image-points=%s %s", ASTRONAUT,
      points, props ? props : "");
  GstHarness *h = harness_parse (desc);

  gst_harness_set_sink_caps_str (h, sink_caps ? sink_caps : "video/x-raw,format=RGBA");
  gst_harness_set_src_caps_str (h, face_caps ? face_caps : FACE_CAPS ("30/1"));
  return h;
}

static GstBuffer *
push_pull (GstHarness *h, GstBuffer *in)
{
  fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
  return gst_harness_pull (h);
}

static void
frame_info (GstBuffer *b, GstHarness *h, GstVideoInfo *info)
{
  GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);

  fail_unless (caps != NULL);
  fail_unless (gst_video_info_from_caps (info, caps));
  gst_caps_unref (caps);
  fail_unless (gst_buffer_get_size (b) >= GST_VIDEO_INFO_SIZE (info));
}

/* PSNR over R, G, B between an RGBA output frame and the portrait. */
static double
psnr_vs_image (GstBuffer *b, const GstVideoInfo *info, const VpRgbaImage *img, gint x0, gint y0,
    gint x1, gint y1)
{
  GstVideoFrame f;
  double se = 0;
  guint64 n = 0;

  fail_unless (gst_video_frame_map (&f, info, b, GST_MAP_READ));
  for (gint y = y0; y < y1; y++) {
    const guint8 *row = (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0)
        + (gsize) y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0);

    for (gint x = x0; x < x1; x++)
      for (gint c = 0; c < 3; c++) {
        double d = (double) row[4 * x + c] - img->data[(gsize) y * img->stride + 4 * x + c];

        se += d * d;
        n++;
      }
  }
  gst_video_frame_unmap (&f);
  return se == 0 ? INFINITY : 10 * log10 (255.0 * 255.0 * n / se);
}

/* The portrait converted to format by GstVideoConverter. */
static GstBuffer *
convert_image (const VpRgbaImage *img, GstVideoFormat format, gint w, gint h, GstVideoInfo *out_info)
{
  GstVideoInfo in_info;
  GstVideoFrame fi, fo;
  GstBuffer *in, *out;
  GstVideoConverter *conv;
  gsize size = (gsize) img->stride * img->height;

  gst_video_info_set_format (&in_info, GST_VIDEO_FORMAT_RGBA, img->width, img->height);
  gst_video_info_set_format (out_info, format, w, h);
  in = gst_buffer_new_memdup (img->data, size);
  out = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (out_info), NULL);
  fail_unless (gst_video_frame_map (&fi, &in_info, in, GST_MAP_READ));
  fail_unless (gst_video_frame_map (&fo, out_info, out, GST_MAP_WRITE));
  conv = gst_video_converter_new (&in_info, out_info, NULL);
  gst_video_converter_frame (conv, &fi, &fo);
  gst_video_converter_free (conv);
  gst_video_frame_unmap (&fo);
  gst_video_frame_unmap (&fi);
  gst_buffer_unref (in);
  return out;
}

/* ---- still mode ------------------------------------------------------------------ */

/* The portrait's own rest shape (the mean face, zero displacement)
 * reproduces the image, in every output format. */
GST_START_TEST (test_identity)
{
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  static const gchar *formats[] = { "RGBA", "BGRx", "BGRA", "I420" };

  for (guint f = 0; f < G_N_ELEMENTS (formats); f++) {
    g_autofree gchar *caps = g_strdup_printf ("video/x-raw,format=%s", formats[f]);
    GstHarness *h = still_harness (NULL, caps, NULL);
    GstBuffer *out = push_pull (h, face_buffer (NULL, FOUND, 0, FRAME (1, 30)));
    GstVideoInfo info, ref_info;
    GstBuffer *ref;
    GstMapInfo a, b;

    frame_info (out, h, &info);
    fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&info), 512);
    fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&info), 512);
    fail_unless_equals_int (GST_BUFFER_PTS (out), 0);
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (out), FRAME (1, 30));
    if (f == 0) {
      double psnr = psnr_vs_image (out, &info, img, 0, 0, 512, 512);

      GST_INFO ("identity PSNR %.1f dB", psnr);
      fail_unless (psnr >= 40.0, "identity PSNR %.1f dB", psnr);
    }
    /* byte-exact against the same conversion done outside */
    ref = convert_image (img, GST_VIDEO_INFO_FORMAT (&info), 512, 512, &ref_info);
    fail_unless (gst_buffer_map (out, &a, GST_MAP_READ));
    fail_unless (gst_buffer_map (ref, &b, GST_MAP_READ));
    fail_unless (GST_VIDEO_INFO_SIZE (&info) == GST_VIDEO_INFO_SIZE (&ref_info));
    fail_unless (memcmp (a.data, b.data, GST_VIDEO_INFO_SIZE (&info)) == 0,
        "%s identity differs from the image", formats[f]);
    gst_buffer_unmap (ref, &b);
    gst_buffer_unmap (out, &a);
    gst_buffer_unref (ref);
    gst_buffer_unref (out);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* SSD template matching with a parabolic sub-pixel fit on RGBA frames. */
static double
ssd_at (const guint8 *a, gint as, const guint8 *b, gint bs, gint x0, gint y0, gint w, gint h,
    gint dx, gint dy)
{
  double s = 0;

  for (gint y = 0; y < h; y++)
    for (gint x = 0; x < w; x++)
      for (gint c = 0; c < 3; c++) {
        double d = (double) a[(gsize) (y0 + y) * as + 4 * (x0 + x) + c]
            - b[(gsize) (y0 + y + dy) * bs + 4 * (x0 + x + dx) + c];

        s += d * d;
      }
  return s;
}

static void
match (const guint8 *a, gint as, const guint8 *b, gint bs, gint x0, gint y0, gint w, gint h,
    gint r, double *ox, double *oy)
{
  double best = G_MAXDOUBLE;
  gint bx = 0, by = 0;

  for (gint dy = -r; dy <= r; dy++)
    for (gint dx = -r; dx <= r; dx++) {
      double s = ssd_at (a, as, b, bs, x0, y0, w, h, dx, dy);

      if (s < best) {
        best = s;
        bx = dx;
        by = dy;
      }
    }
  {
    double l = ssd_at (a, as, b, bs, x0, y0, w, h, bx - 1, by);
    double rr = ssd_at (a, as, b, bs, x0, y0, w, h, bx + 1, by);
    double u = ssd_at (a, as, b, bs, x0, y0, w, h, bx, by - 1);
    double d = ssd_at (a, as, b, bs, x0, y0, w, h, bx, by + 1);

    *ox = bx + (l - rr) / (2 * (l - 2 * best + rr));
    *oy = by + (u - d) / (2 * (u - 2 * best + d));
  }
}

/* Moving the mouth by a known displacement in the face stream moves the
 * mouth's texture where the output's landmarks say. */
GST_START_TEST (test_known_motion)
{
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  double rest[2 * N68];
  GstHarness *h = still_harness ("teeth=false mouth-interior=false", NULL, NULL);
  static const float shifts[][2] = { { 0.08f, 0.0f }, { -0.05f, 0.06f }, { 0.03f, -0.07f } };

  astronaut_points (rest);
  for (guint k = 0; k < G_N_ELEMENTS (shifts); k++) {
    float d[2 * N68] = { 0 }, drawn[2 * N68];
    GstBuffer *out;
    GstVideoInfo info;
    GstVideoFrame f;
    double ex = 0, ey = 0, ox, oy, err;

    for (guint i = 48; i < 68; i++) {
      d[2 * i] = shifts[k][0];
      d[2 * i + 1] = shifts[k][1];
    }
    out = push_pull (h, face_buffer (d, FOUND, FRAME (k, 30), FRAME (1, 30)));
    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), FRAME (k, 30));
    frame_info (out, h, &info);
    fail_unless (meta_image_points (out, drawn));
    for (guint i = 48; i < 68; i++) {
      ex += (drawn[2 * i] - rest[2 * i]) / 20;
      ey += (drawn[2 * i + 1] - rest[2 * i + 1]) / 20;
    }
    /* untouched landmarks stay */
    fail_unless (fabs (drawn[2 * 30] - rest[2 * 30]) < 1e-3);
    fail_unless (gst_video_frame_map (&f, &info, out, GST_MAP_READ));
    match (img->data, img->stride, GST_VIDEO_FRAME_PLANE_DATA (&f, 0),
        GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0), 210, 141, 26, 9, 6, &ox, &oy);
    gst_video_frame_unmap (&f);
    err = hypot (ox - ex, oy - ey);
    GST_INFO ("mouth moved (%.2f, %.2f) px by the landmarks, texture (%.2f, %.2f): error %.3f px",
        ex, ey, ox, oy, err);
    fail_unless (hypot (ex, ey) > 1.5, "the mouth hardly moved");
    fail_unless (err < 0.3, "texture moved (%.2f, %.2f), landmarks (%.2f, %.2f)", ox, oy, ex, ey);
    /* far from the face the picture is the portrait */
    fail_unless (isinf (psnr_vs_image (out, &info, img, 0, 0, 512, 60)));
    gst_buffer_unref (out);
  }
  gst_harness_teardown (h);
}
GST_END_TEST;

static double
mean_inside_inner_lips (GstBuffer *b, const GstVideoInfo *info, const float *lm)
{
  static const guint inner[8] = { 60, 61, 62, 63, 64, 65, 66, 67 };
  GstVideoFrame f;
  double sum = 0;
  guint n = 0;

  fail_unless (gst_video_frame_map (&f, info, b, GST_MAP_READ));
  for (gint y = 100; y < 220; y++)
    for (gint x = 170; x < 280; x++) {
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
      if (inside && best > 1.5) {
        const guint8 *p = (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0)
            + (gsize) y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0) + 4 * x;

        sum += (p[0] + p[1] + p[2]) / 3.0;
        n++;
      }
    }
  gst_video_frame_unmap (&f);
  fail_unless (n > 30, "only %u pixels inside the mouth", n);
  return sum / n;
}

/* An opened mouth shows a dark interior. */
GST_START_TEST (test_open_mouth_dark)
{
  GstHarness *h = still_harness ("teeth=false", NULL, NULL);
  float d[2 * N68], drawn[2 * N68];
  GstBuffer *out;
  GstVideoInfo info;
  double level;

  open_mouth (d, 0.3);
  out = push_pull (h, face_buffer (d, FOUND, 0, FRAME (1, 30)));
  frame_info (out, h, &info);
  fail_unless (meta_image_points (out, drawn));
  level = mean_inside_inner_lips (out, &info, drawn);
  GST_INFO ("opened mouth: mean level %.1f inside the lips", level);
  fail_unless (level < 60.0, "the mouth interior is not dark (%.1f)", level);
  gst_buffer_unref (out);

  /* without the interior, the stretched teeth of the photo show */
  g_object_set (h->element, "mouth-interior", FALSE, NULL);
  out = push_pull (h, face_buffer (d, FOUND, FRAME (1, 30), FRAME (1, 30)));
  fail_unless (meta_image_points (out, drawn));
  fail_unless (mean_inside_inner_lips (out, &info, drawn) > 100.0);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* The built-in puppet driven far at exaggeration 2 never folds the mesh:
 * the drawn landmarks (with the mesh's extra points) keep every triangle's
 * orientation. */
GST_START_TEST (test_no_folds_exaggeration_2)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autoptr (VpMesh) mesh = NULL;
  GstHarness *h = still_harness ("puppet=builtin exaggeration=2.0", NULL, NULL);
  double rest[2 * N68], *pos;
  g_autoptr (GRand) rand = g_rand_new_with_seed (9);
  guint frames = light () ? 4 : 24;
  float *pts = g_new (float, 2 * N68);

  fail_unless (vp_puppet_validate (pp, NULL));
  astronaut_points (rest);
  mesh = vp_mesh_new (rest, 512, 512, NULL);
  fail_unless (mesh != NULL);
  pos = g_new (double, 2 * mesh->n_vertices);
  for (guint k = 0; k < frames; k++) {
    const VpPuppetPart *part = &pp->parts[0];
    double c[16] = { 0 };
    const double *coeffs[1] = { c };
    float disp[2 * N68], drawn[2 * N68];
    const double *mean = vp_layout_ibug68_mean ();
    GstBuffer *out;

    for (guint j = 0; j < part->n_pc; j++)
      c[j] = part->basis_sd[j] * g_rand_double_range (rand, -3, 3);
    vp_puppet_points (pp, coeffs, 1.0, pts);
    for (guint i = 0; i < 2 * N68; i++)
      disp[i] = pts[i] - (float) mean[i];
    out = push_pull (h, face_buffer (disp, FOUND, FRAME (k, 30), FRAME (1, 30)));
    fail_unless (meta_image_points (out, drawn));
    vp_mesh_place_extra (mesh, NULL, pos);
    for (guint i = 0; i < 2 * N68; i++)
      pos[i] = drawn[i];
    /* float rounding in the meta: allow a hair */
    for (guint t = 0; t < mesh->n_triangles; t++) {
      const guint *tri = mesh->triangles + 3 * t;
      double a = (pos[2 * tri[1]] - pos[2 * tri[0]]) * (pos[2 * tri[2] + 1] - pos[2 * tri[0] + 1])
          - (pos[2 * tri[1] + 1] - pos[2 * tri[0] + 1]) * (pos[2 * tri[2]] - pos[2 * tri[0]]);

      if (!mesh->collapsible[t])
        fail_unless (a > 0, "frame %u: triangle %u (%u %u %u) folded", k, t, tri[0], tri[1], tri[2]);
    }
    gst_buffer_unref (out);
  }
  g_free (pos);
  g_free (pts);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Downstream may ask for another size: the portrait is scaled. */
GST_START_TEST (test_scaled_output)
{
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  GstHarness *h = still_harness (NULL, "video/x-raw,format=RGBA,width=256,height=192", NULL);
  GstBuffer *out = push_pull (h, face_buffer (NULL, FOUND, 0, FRAME (1, 30)));
  GstVideoInfo info;
  GstVideoFrame f;
  float drawn[2 * N68];
  double rest[2 * N68];

  frame_info (out, h, &info);
  fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&info), 256);
  fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&info), 192);
  astronaut_points (rest);
  fail_unless (meta_image_points (out, drawn));
  fail_unless (fabs (drawn[2 * 30] - rest[2 * 30] * 0.5) < 0.01);
  fail_unless (fabs (drawn[2 * 30 + 1] - rest[2 * 30 + 1] * 0.375) < 0.01);
  /* a pixel in a flat area matches the portrait there */
  fail_unless (gst_video_frame_map (&f, &info, out, GST_MAP_READ));
  {
    const guint8 *p = (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0)
        + (gsize) 20 * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0) + 4 * 230;
    const guint8 *q = img->data + (gsize) 53 * img->stride + 4 * 460;

    for (gint c = 0; c < 3; c++)
      fail_unless (abs (p[c] - q[c]) < 40, "channel %d: %u vs %u", c, p[c], q[c]);
  }
  gst_video_frame_unmap (&f);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* show-mesh draws green lines over the picture. */
GST_START_TEST (test_show_mesh)
{
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  static const gchar *formats[] = { "RGBA", "BGRx", "I420" };

  for (guint k = 0; k < G_N_ELEMENTS (formats); k++) {
    g_autofree gchar *caps = g_strdup_printf ("video/x-raw,format=%s", formats[k]);
    GstHarness *h = still_harness ("show-mesh=true", caps, NULL);
    GstBuffer *out = push_pull (h, face_buffer (NULL, FOUND, 0, FRAME (1, 30)));
    GstVideoInfo info, ref_info;
    GstBuffer *ref = NULL;
    GstMapInfo a, b;
    gsize differ = 0;

    frame_info (out, h, &info);
    ref = convert_image (img, GST_VIDEO_INFO_FORMAT (&info), 512, 512, &ref_info);
    fail_unless (gst_buffer_map (out, &a, GST_MAP_READ));
    fail_unless (gst_buffer_map (ref, &b, GST_MAP_READ));
    for (gsize i = 0; i < GST_VIDEO_INFO_SIZE (&info); i++)
      differ += a.data[i] != b.data[i];
    gst_buffer_unmap (ref, &b);
    gst_buffer_unmap (out, &a);
    GST_INFO ("%s: show-mesh changed %" G_GSIZE_FORMAT " bytes", formats[k], differ);
    fail_unless (differ > 2000, "%s: the mesh was not drawn", formats[k]);
    gst_buffer_unref (ref);
    gst_buffer_unref (out);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* One output frame per face frame at its timestamp; GAP frames and GAP
 * events hold the last pose. */
GST_START_TEST (test_timestamps_and_gaps)
{
  GstHarness *h = still_harness (NULL, NULL, FACE_CAPS ("25/1"));
  float d[2 * N68], a[2 * N68], b[2 * N68];
  GstBuffer *o1, *o2, *o3;
  GstMapInfo m1, m2;

  open_mouth (d, 0.2);
  o1 = push_pull (h, face_buffer (d, FOUND, FRAME (0, 25), FRAME (1, 25)));
  /* lost frame: the found flag cleared, GAP set */
  o2 = push_pull (h, face_buffer (NULL, 0, FRAME (1, 25), FRAME (1, 25)));
  fail_unless_equals_uint64 (GST_BUFFER_PTS (o2), FRAME (1, 25));
  fail_unless (meta_image_points (o1, a) && meta_image_points (o2, b));
  fail_unless (memcmp (a, b, sizeof (a)) == 0, "a lost face frame did not hold the pose");
  fail_unless (gst_buffer_map (o1, &m1, GST_MAP_READ) && gst_buffer_map (o2, &m2, GST_MAP_READ));
  fail_unless (m1.size == m2.size && memcmp (m1.data, m2.data, m1.size) == 0);
  gst_buffer_unmap (o1, &m1);
  gst_buffer_unmap (o2, &m2);
  /* a GAP event of two frames: two frames of the same pose */
  fail_unless (gst_harness_push_event (h, gst_event_new_gap (FRAME (2, 25), FRAME (2, 25))));
  o3 = gst_harness_pull (h);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (o3), FRAME (2, 25));
  fail_unless (meta_image_points (o3, b) && memcmp (a, b, sizeof (a)) == 0);
  gst_buffer_unref (o3);
  o3 = gst_harness_pull (h);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (o3), FRAME (3, 25));
  gst_buffer_unref (o3);
  /* several frames in one buffer: one output each */
  {
    GstBuffer *f1 = face_buffer (NULL, FOUND, FRAME (4, 25), FRAME (1, 25));
    GstBuffer *f2 = face_buffer (d, FOUND, FRAME (5, 25), FRAME (1, 25));
    GstBuffer *both = gst_buffer_append (f1, f2);

    GST_BUFFER_PTS (both) = FRAME (4, 25);
    GST_BUFFER_DURATION (both) = FRAME (2, 25);
    fail_unless_equals_int (gst_harness_push (h, both), GST_FLOW_OK);
    o3 = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (o3), FRAME (4, 25));
    gst_buffer_unref (o3);
    o3 = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (o3), FRAME (5, 25));
    fail_unless (meta_image_points (o3, b) && memcmp (a, b, sizeof (a)) == 0);
    gst_buffer_unref (o3);
  }
  /* EOS on the face pad ends the stream */
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  {
    GstEvent *ev;
    gboolean eos = FALSE;

    while (!eos && (ev = gst_harness_pull_event (h)) != NULL) {
      eos = GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
      gst_event_unref (ev);
    }
    fail_unless (eos);
  }
  gst_buffer_unref (o1);
  gst_buffer_unref (o2);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A new face frame rate renegotiates the output. */
GST_START_TEST (test_still_renegotiation)
{
  GstHarness *h = still_harness (NULL, NULL, FACE_CAPS ("25/1"));
  GstBuffer *out;
  GstCaps *caps;
  gint n, d;

  out = push_pull (h, face_buffer (NULL, FOUND, 0, FRAME (1, 25)));
  gst_buffer_unref (out);
  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (gst_structure_get_fraction (gst_caps_get_structure (caps, 0), "framerate", &n, &d));
  fail_unless (n == 25 && d == 1);
  gst_caps_unref (caps);
  gst_harness_set_src_caps_str (h, FACE_CAPS ("50/1"));
  out = push_pull (h, face_buffer (NULL, FOUND, FRAME (1, 25), FRAME (1, 50)));
  gst_buffer_unref (out);
  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (gst_structure_get_fraction (gst_caps_get_structure (caps, 0), "framerate", &n, &d));
  fail_unless (n == 50 && d == 1, "framerate %d/%d", n, d);
  gst_caps_unref (caps);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* ---- errors ------------------------------------------------------------------------- */

static GError *
state_change_error (const gchar *props)
{
  g_autofree gchar *desc = g_strdup_printf ("facewarp %s", props);
  GstElement *e = gst_parse_launch (desc, NULL);
  GstBus *bus;
  GError *err;

  fail_unless (e != NULL);
  bus = vp_test_attach_bus (e);
  fail_unless (gst_element_set_state (e, GST_STATE_READY) == GST_STATE_CHANGE_FAILURE);
  err = vp_test_pop_error (bus);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  fail_unless (err != NULL);
  return err;
}

GST_START_TEST (test_missing_or_bad_files)
{
  g_autofree gchar *points = points_path ();
  g_autofree gchar *tmp = NULL;
  g_autofree gchar *props = NULL;
  GError *err;
  gint fd;

  err = state_change_error ("image=/nonexistent/portrait.png");
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND));
  fail_unless (strstr (err->message, "/nonexistent/portrait.png") != NULL, "%s", err->message);
  g_error_free (err);

  /* not an image */
  props = g_strdup_printf ("image=%s", points);
  err = state_change_error (props);
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_READ));
  fail_unless (strstr (err->message, "not a PNG or JPEG") != NULL, "%s", err->message);
  g_error_free (err);
  g_free (props);

  /* missing points file */
  props = g_strdup_printf ("image=%s image-points=/nonexistent/points.txt", ASTRONAUT);
  err = state_change_error (props);
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND));
  fail_unless (strstr (err->message, "/nonexistent/points.txt") != NULL, "%s", err->message);
  g_error_free (err);
  g_free (props);

  /* malformed points file */
  fd = g_file_open_tmp ("facewarp-XXXXXX.points", &tmp, NULL);
  fail_unless (fd >= 0);
  fail_unless (write (fd, "10 20\n30 forty\n", 15) == 15);
  close (fd);
  props = g_strdup_printf ("image=%s image-points=%s", ASTRONAUT, tmp);
  err = state_change_error (props);
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_READ));
  fail_unless (strstr (err->message, "line 2") != NULL, "%s", err->message);
  g_error_free (err);
  g_free (props);
  g_unlink (tmp);

  /* points of another image */
  {
    double pts[2 * N68];
    GString *s = g_string_new (NULL);

    astronaut_points (pts);
    for (guint i = 0; i < N68; i++)
      g_string_append_printf (s, "%g %g\n", pts[2 * i] * 10, pts[2 * i + 1] * 10);
    fail_unless (g_file_set_contents (tmp, s->str, -1, NULL));
    g_string_free (s, TRUE);
  }
  props = g_strdup_printf ("image=%s image-points=%s", ASTRONAUT, tmp);
  err = state_change_error (props);
  fail_unless (strstr (err->message, "do not fit") != NULL, "%s", err->message);
  g_error_free (err);
  g_unlink (tmp);

  /* a missing puppet */
  err = state_change_error ("puppet=/nonexistent/actor.puppet");
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND));
  g_error_free (err);
}
GST_END_TEST;

/* Neither an image nor a video: a clear error when data arrives. */
GST_START_TEST (test_no_image_no_video)
{
  GstHarness *h = gst_harness_new_with_padnames ("facewarp", "face", "src");
  GstBus *bus = vp_test_attach_bus (h->element);
  GError *err;

  gst_harness_set_sink_caps_str (h, "video/x-raw,format=RGBA");
  gst_harness_set_src_caps_str (h, FACE_CAPS ("30/1"));
  gst_harness_push (h, face_buffer (NULL, FOUND, 0, FRAME (1, 30)));
  err = NULL;
  for (guint i = 0; i < 200 && err == NULL; i++) {
    err = vp_test_pop_error (bus);
    if (err == NULL)
      g_usleep (10000);
  }
  fail_unless (err != NULL);
  fail_unless (strstr (err->message, "No portrait") != NULL, "%s", err->message);
  g_error_free (err);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A face stream that does not fit the puppet or is no iBUG layout. */
GST_START_TEST (test_wrong_face_caps)
{
  static const gchar *cases[][2] = {
    { "puppet=builtin", "application/x-vp-face,format=F32LE,n-points=26,layout=paper26,framerate=30/1" },
    { "", "application/x-vp-face,format=F32LE,n-points=12,layout=dots,framerate=30/1" },
  };

  for (guint k = 0; k < G_N_ELEMENTS (cases); k++) {
    g_autofree gchar *points = points_path ();
    GstElement *e = gst_element_factory_make ("facewarp", NULL);
    GstHarness *h;
    GstBus *bus;
    GError *err;
    GstCaps *caps;

    g_object_set (e, "image", ASTRONAUT, "image-points", points, NULL);
    if (*cases[k][0])
      g_object_set (e, "puppet", "builtin", NULL);
    h = gst_harness_new_with_element (e, "face", "src");
    bus = vp_test_attach_bus (e);
    gst_harness_play (h);
    gst_harness_push_event (h, gst_event_new_stream_start ("test"));
    caps = gst_caps_from_string (cases[k][1]);
    gst_harness_push_event (h, gst_event_new_caps (caps));
    gst_caps_unref (caps);
    err = NULL;
    for (guint i = 0; i < 200 && err == NULL; i++) {
      err = vp_test_pop_error (bus);
      if (err == NULL)
        g_usleep (10000);
    }
    fail_unless (err != NULL && g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION));
    GST_INFO ("%s", err->message);
    g_error_free (err);
    gst_element_set_bus (e, NULL);
    gst_object_unref (bus);
    gst_object_unref (e);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* A subset layout (the paper's 26 points) animates the whole face. */
GST_START_TEST (test_subset_layout)
{
  GstHarness *h = still_harness (NULL, NULL,
      "application/x-vp-face,format=F32LE,n-points=26,layout=paper26,framerate=30/1");
  guint ids[N68], n = vp_layout_subset ("paper26", ids);
  const double *mean = vp_layout_ibug68_mean ();
  gsize size = sizeof (VpFaceHeader) + sizeof (float) * 2 * n;
  GstBuffer *buf = gst_buffer_new_allocate (NULL, size, NULL);
  VpFaceHeader hdr = { FOUND, 1.0f, 0, 0, 1.0f, 0 };
  float pts[2 * N68], drawn[2 * N68];
  double rest[2 * N68];
  GstBuffer *out;

  for (guint k = 0; k < n; k++) {
    pts[2 * k] = (float) mean[2 * ids[k]];
    pts[2 * k + 1] = (float) mean[2 * ids[k] + 1] + (ids[k] >= 56 && ids[k] <= 58 ? 0.15f : 0.0f);
  }
  gst_buffer_fill (buf, 0, &hdr, sizeof (hdr));
  gst_buffer_fill (buf, sizeof (hdr), pts, sizeof (float) * 2 * n);
  GST_BUFFER_PTS (buf) = 0;
  out = push_pull (h, buf);
  astronaut_points (rest);
  fail_unless (meta_image_points (out, drawn));
  /* 57 (in the layout) and 55 (not) both move down */
  fail_unless (drawn[2 * 57 + 1] - rest[2 * 57 + 1] > 3.0);
  fail_unless (drawn[2 * 55 + 1] - rest[2 * 55 + 1] > 1.0);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* The portrait's landmarks found by facetrack's detector and dlib (skipped
 * in light runs: loading the predictor under valgrind takes minutes). */
GST_START_TEST (test_automatic_landmarks)
{
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  g_autofree gchar *desc = NULL;
  GstHarness *h;
  GstBuffer *out;
  GstVideoInfo info;
  float drawn[2 * N68];
  double rest[2 * N68], err = 0;

  if (light () || !g_file_test ("/usr/share/dlib/shape_predictor_68_face_landmarks.dat",
          G_FILE_TEST_EXISTS))
    return;
  desc = g_strdup_printf ("facewarp image=%s", ASTRONAUT);
  h = harness_parse (desc);
  gst_harness_set_sink_caps_str (h, "video/x-raw,format=RGBA");
  gst_harness_set_src_caps_str (h, FACE_CAPS ("30/1"));
  out = push_pull (h, face_buffer (NULL, FOUND, 0, FRAME (1, 30)));
  frame_info (out, h, &info);
  fail_unless (isinf (psnr_vs_image (out, &info, img, 0, 0, 512, 512)));
  astronaut_points (rest);
  fail_unless (meta_image_points (out, drawn));
  for (guint i = 0; i < N68; i++)
    err = MAX (err, hypot (drawn[2 * i] - rest[2 * i], drawn[2 * i + 1] - rest[2 * i + 1]));
  GST_INFO ("automatic landmarks within %.1f px of the committed ones", err);
  fail_unless (err < 8.0, "automatic landmarks %.1f px from the committed ones", err);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* ---- video (dubbing) mode ------------------------------------------------------------ */

typedef struct {
  GstHarness *h;          /* face pad → src */
  GstHarness *v;          /* video pad */
  gint size;
  GstBuffer *frame;       /* the astronaut at size × size, RGBA */
  float actor[2 * N68];   /* its landmarks */
} Dub;

static void
dub_setup (Dub *dub, const gchar *props, const gchar *face_fps, gint size, gint video_fps)
{
  g_autofree gchar *desc = g_strdup_printf ("facewarp latency=10000000000 %s", props ? props : "");
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  g_autofree gchar *vcaps = NULL;
  GstVideoInfo info;
  GstPad *pad;
  double pts[2 * N68];

  dub->size = size;
  dub->frame = convert_image (img, GST_VIDEO_FORMAT_RGBA, size, size, &info);
  astronaut_points (pts);
  for (guint i = 0; i < 2 * N68; i++)
    dub->actor[i] = (float) (pts[i] * size / 512.0);
  dub->h = harness_parse (desc);
  dub->v = gst_harness_new_with_element (dub->h->element, NULL, NULL);
  pad = gst_element_request_pad_simple (dub->h->element, "video");
  fail_unless (pad != NULL);
  gst_harness_add_element_sink_pad (dub->v, pad);
  gst_object_unref (pad);
  gst_harness_set_sink_caps_str (dub->h, "video/x-raw,format=RGBA");
  vcaps = g_strdup_printf ("video/x-raw,format=RGBA,width=%d,height=%d,framerate=%d/1", size,
      size, video_fps);
  gst_harness_set_src_caps_str (dub->v, vcaps);
  gst_harness_set_src_caps_str (dub->h, face_fps);
}

static void
dub_teardown (Dub *dub)
{
  gst_buffer_unref (dub->frame);
  gst_harness_teardown (dub->v);
  gst_harness_teardown (dub->h);
}

/* A video frame of the actor with facetrack's meta (with_meta FALSE: none). */
static GstBuffer *
dub_video (Dub *dub, GstClockTime pts, GstClockTime dur, gboolean with_meta)
{
  GstBuffer *b = gst_buffer_copy_deep (dub->frame);

  GST_BUFFER_PTS (b) = pts;
  GST_BUFFER_DURATION (b) = dur;
  if (with_meta) {
    float norm[2 * N68];
    const double *mean = vp_layout_ibug68_mean ();

    for (guint i = 0; i < 2 * N68; i++)
      norm[i] = (float) mean[i];
    attach_face_meta (b, dub->actor, norm);
  }
  return b;
}

/* Lower lip down by 0.01 · code: tells which face frame a video frame used. */
static GstBuffer *
coded_face (guint code, GstClockTime pts, GstClockTime dur)
{
  float d[2 * N68];

  open_mouth (d, 0.01 * code);
  return face_buffer (d, FOUND, pts, dur);
}

/* The code a frame was drawn with: lower lip drop over the drop of code 1. */
static double
frame_code (Dub *dub, GstBuffer *out, double unit)
{
  float drawn[2 * N68];

  fail_unless (meta_image_points (out, drawn));
  return (drawn[2 * 57 + 1] - dub->actor[2 * 57 + 1]) / unit;
}

/* Pixel drop of the lower lip for code 1 (from the library, same inputs). */
static double
code_unit (Dub *dub)
{
  g_autoptr (VpRetarget) rt = NULL;
  guint ids[N68];
  float pts[2 * N68];
  double src[2 * N68], dst[2 * N68];
  float d[2 * N68];
  const double *mean = vp_layout_ibug68_mean ();
  VpRetargetConfig cfg;

  for (guint i = 0; i < N68; i++)
    ids[i] = i;
  rt = vp_retarget_new (N68, ids, mean, NULL);
  vp_retarget_config_init (&cfg);
  cfg.regions = VP_REGIONS_LOWER;
  open_mouth (d, 0.01);
  for (guint i = 0; i < 2 * N68; i++)
    pts[i] = (float) mean[i] + d[i];
  vp_retarget_apply_video (rt, &cfg, dub->actor, pts, src, dst);
  return dst[2 * 57 + 1] - dub->actor[2 * 57 + 1];
}

static gint
round_code (double c)
{
  return (gint) lround (c);
}

/* Face stream faster than the video (60 vs 30 fps): each video frame
 * takes the last face frame that starts before its middle. */
GST_START_TEST (test_dub_face_faster)
{
  Dub dub;
  guint frames = light () ? 4 : 10;
  double unit;

  dub_setup (&dub, NULL, FACE_CAPS ("60/1"), light () ? 128 : 256, 30);
  unit = code_unit (&dub);
  for (guint k = 0; k < 2 * frames + 2; k++)
    fail_unless_equals_int (gst_harness_push (dub.h, coded_face (k % 20, FRAME (k, 60),
                FRAME (1, 60))), GST_FLOW_OK);
  for (guint t = 0; t < frames; t++)
    fail_unless_equals_int (gst_harness_push (dub.v, dub_video (&dub, FRAME (t, 30),
                FRAME (1, 30), TRUE)), GST_FLOW_OK);
  for (guint t = 0; t < frames; t++) {
    GstBuffer *out = gst_harness_pull (dub.h);
    double code = frame_code (&dub, out, unit);

    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), FRAME (t, 30));
    /* the last face frame that starts by the video frame's middle (pts +
     * duration / 2, so ties fall as the element's arithmetic has them) */
    {
      GstClockTime mid = FRAME (t, 30) + FRAME (1, 30) / 2;
      guint k = 0;

      while (FRAME (k + 1, 60) <= mid)
        k++;
      fail_unless_equals_int (round_code (code), k % 20);
    }
    gst_buffer_unref (out);
  }
  dub_teardown (&dub);
}
GST_END_TEST;

/* Face stream slower than the video (15 vs 30 fps): each face frame holds
 * for two video frames. The actor's own upper face stays. */
GST_START_TEST (test_dub_face_slower)
{
  Dub dub;
  guint frames = light () ? 4 : 10;
  double unit;

  dub_setup (&dub, NULL, FACE_CAPS ("15/1"), light () ? 128 : 256, 30);
  unit = code_unit (&dub);
  for (guint k = 0; k < frames / 2 + 2; k++)
    fail_unless_equals_int (gst_harness_push (dub.h, coded_face (k + 1, FRAME (k, 15),
                FRAME (1, 15))), GST_FLOW_OK);
  for (guint t = 0; t < frames; t++)
    fail_unless_equals_int (gst_harness_push (dub.v, dub_video (&dub, FRAME (t, 30),
                FRAME (1, 30), TRUE)), GST_FLOW_OK);
  for (guint t = 0; t < frames; t++) {
    GstBuffer *out = gst_harness_pull (dub.h);
    float drawn[2 * N68];

    fail_unless_equals_int (round_code (frame_code (&dub, out, unit)), t / 2 + 1);
    fail_unless (meta_image_points (out, drawn));
    for (guint i = 17; i < 48; i++)
      fail_unless (drawn[2 * i] == dub.actor[2 * i] && drawn[2 * i + 1] == dub.actor[2 * i + 1]);
    gst_buffer_unref (out);
  }
  dub_teardown (&dub);
}
GST_END_TEST;

/* GAP face frames hold the last pose; after the face stream's EOS the
 * regions rest; the video goes on to its own EOS. */
GST_START_TEST (test_dub_gap_and_face_eos)
{
  Dub dub;
  double unit;
  GstEvent *ev;
  gboolean eos = FALSE;

  dub_setup (&dub, NULL, FACE_CAPS ("30/1"), light () ? 128 : 256, 30);
  unit = code_unit (&dub);
  fail_unless_equals_int (gst_harness_push (dub.h, coded_face (5, FRAME (0, 30), FRAME (1, 30))),
      GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_push (dub.h, face_buffer (NULL, 0, FRAME (1, 30),
              FRAME (1, 30))), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (dub.h, gst_event_new_gap (FRAME (2, 30), FRAME (1, 30))));
  fail_unless (gst_harness_push_event (dub.h, gst_event_new_eos ()));
  for (guint t = 0; t < 5; t++)
    fail_unless_equals_int (gst_harness_push (dub.v, dub_video (&dub, FRAME (t, 30),
                FRAME (1, 30), TRUE)), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (dub.v, gst_event_new_eos ()));
  for (guint t = 0; t < 5; t++) {
    GstBuffer *out = gst_harness_pull (dub.h);
    gint code = round_code (frame_code (&dub, out, unit));

    fail_unless (out != NULL);
    /* 0: the face frame, 1: lost (GAP buffer), 2: GAP event, 3, 4: after EOS */
    GST_INFO ("frame %u code %d", t, code);
    fail_unless_equals_int (code, t < 3 ? 5 : 0);
    gst_buffer_unref (out);
  }
  while (!eos && (ev = gst_harness_pull_event (dub.h)) != NULL) {
    eos = GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
    gst_event_unref (ev);
  }
  fail_unless (eos);
  dub_teardown (&dub);
}
GST_END_TEST;

/* EOS on the video ends the output even while faces keep coming. */
GST_START_TEST (test_dub_video_eos)
{
  Dub dub;
  GstEvent *ev;
  gboolean eos = FALSE;
  GstBuffer *out;

  dub_setup (&dub, NULL, FACE_CAPS ("30/1"), 128, 30);
  fail_unless_equals_int (gst_harness_push (dub.v, dub_video (&dub, 0, FRAME (1, 30), TRUE)),
      GST_FLOW_OK);
  fail_unless (gst_harness_push_event (dub.v, gst_event_new_eos ()));
  for (guint k = 0; k < 3; k++)
    gst_harness_push (dub.h, coded_face (1, FRAME (k, 30), FRAME (1, 30)));
  out = gst_harness_pull (dub.h);
  fail_unless (out != NULL);
  gst_buffer_unref (out);
  while (!eos && (ev = gst_harness_pull_event (dub.h)) != NULL) {
    eos = GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
    gst_event_unref (ev);
  }
  fail_unless (eos);
  fail_unless (gst_harness_try_pull (dub.h) == NULL);
  dub_teardown (&dub);
}
GST_END_TEST;

/* Frames without a tracked face pass through unchanged; a new video size
 * renegotiates the output. */
GST_START_TEST (test_dub_passthrough_and_renegotiation)
{
  Dub dub;
  GstBuffer *out, *in;
  GstMapInfo a, b;
  GstCaps *caps;
  GstVideoInfo info;
  double unit;
  gint small = 96;

  dub_setup (&dub, NULL, FACE_CAPS ("30/1"), 128, 30);
  unit = code_unit (&dub);
  for (guint k = 0; k < 4; k++)
    gst_harness_push (dub.h, coded_face (7, FRAME (k, 30), FRAME (1, 30)));
  in = dub_video (&dub, 0, FRAME (1, 30), FALSE);
  gst_harness_push (dub.v, gst_buffer_ref (in));
  out = gst_harness_pull (dub.h);
  fail_unless (gst_buffer_map (in, &a, GST_MAP_READ) && gst_buffer_map (out, &b, GST_MAP_READ));
  fail_unless (a.size == b.size && memcmp (a.data, b.data, a.size) == 0);
  gst_buffer_unmap (in, &a);
  gst_buffer_unmap (out, &b);
  gst_buffer_unref (in);
  gst_buffer_unref (out);

  gst_harness_push (dub.v, dub_video (&dub, FRAME (1, 30), FRAME (1, 30), TRUE));
  out = gst_harness_pull (dub.h);
  fail_unless_equals_int (round_code (frame_code (&dub, out, unit)), 7);
  gst_buffer_unref (out);

  /* the video shrinks */
  {
    g_autoptr (VpRgbaImage) img = astronaut_image ();
    gchar *vcaps = g_strdup_printf ("video/x-raw,format=RGBA,width=%d,height=%d,framerate=30/1",
        small, small);

    gst_buffer_unref (dub.frame);
    dub.frame = convert_image (img, GST_VIDEO_FORMAT_RGBA, small, small, &info);
    for (guint i = 0; i < 2 * N68; i++)
      dub.actor[i] *= (float) small / 128.0f;
    gst_harness_set_src_caps_str (dub.v, vcaps);
    g_free (vcaps);
  }
  gst_harness_push (dub.v, dub_video (&dub, FRAME (2, 30), FRAME (1, 30), TRUE));
  out = gst_harness_pull (dub.h);
  caps = gst_pad_get_current_caps (dub.h->sinkpad);
  fail_unless (gst_video_info_from_caps (&info, caps));
  gst_caps_unref (caps);
  fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&info), small);
  fail_unless (gst_buffer_get_size (out) >= GST_VIDEO_INFO_SIZE (&info));
  gst_buffer_unref (out);
  dub_teardown (&dub);
}
GST_END_TEST;

/* Video in I420 keeps its format; the mouth opens in the picture. */
GST_START_TEST (test_dub_i420)
{
  g_autoptr (VpRgbaImage) img = astronaut_image ();
  g_autofree gchar *desc = g_strdup ("facewarp latency=10000000000");
  GstHarness *h = harness_parse (desc);
  GstHarness *v = gst_harness_new_with_element (h->element, NULL, NULL);
  GstPad *pad = gst_element_request_pad_simple (h->element, "video");
  GstVideoInfo info;
  GstBuffer *frame, *out;
  double pts[2 * N68];
  float actor[2 * N68], norm[2 * N68], d[2 * N68];
  GstMapInfo a, b;
  gsize differ = 0;

  gst_harness_add_element_sink_pad (v, pad);
  gst_object_unref (pad);
  gst_harness_set_sink_caps_str (h, "video/x-raw,format=I420");
  gst_harness_set_src_caps_str (v, "video/x-raw,format=I420,width=256,height=256,framerate=30/1");
  gst_harness_set_src_caps_str (h, FACE_CAPS ("30/1"));
  frame = convert_image (img, GST_VIDEO_FORMAT_I420, 256, 256, &info);
  astronaut_points (pts);
  for (guint i = 0; i < 2 * N68; i++) {
    actor[i] = (float) (pts[i] / 2);
    norm[i] = (float) vp_layout_ibug68_mean ()[i];
  }
  open_mouth (d, 0.3);
  gst_harness_push (h, face_buffer (d, FOUND, 0, FRAME (1, 30)));
  gst_harness_push (h, face_buffer (d, FOUND, FRAME (1, 30), FRAME (1, 30)));
  {
    GstBuffer *in = gst_buffer_copy_deep (frame);

    GST_BUFFER_PTS (in) = 0;
    GST_BUFFER_DURATION (in) = FRAME (1, 30);
    attach_face_meta (in, actor, norm);
    gst_harness_push (v, in);
  }
  out = gst_harness_pull (h);
  fail_unless (gst_buffer_map (frame, &a, GST_MAP_READ) && gst_buffer_map (out, &b, GST_MAP_READ));
  fail_unless (a.size == b.size);
  for (gsize i = 0; i < a.size; i++)
    differ += a.data[i] != b.data[i];
  gst_buffer_unmap (frame, &a);
  gst_buffer_unmap (out, &b);
  GST_INFO ("I420 dub changed %" G_GSIZE_FORMAT " bytes", differ);
  fail_unless (differ > 100);
  /* the top of the frame is untouched */
  fail_unless (gst_buffer_map (frame, &a, GST_MAP_READ) && gst_buffer_map (out, &b, GST_MAP_READ));
  fail_unless (memcmp (a.data, b.data, 256 * 40) == 0);
  gst_buffer_unmap (frame, &a);
  gst_buffer_unmap (out, &b);
  gst_buffer_unref (out);
  gst_buffer_unref (frame);
  gst_harness_teardown (v);
  gst_harness_teardown (h);
}
GST_END_TEST;

static Suite *
facewarp_suite (void)
{
  Suite *s = suite_create ("facewarp");
  TCase *still = tcase_create ("still");
  TCase *errors = tcase_create ("errors");
  TCase *dub = tcase_create ("dub");

  suite_add_tcase (s, still);
  tcase_add_test (still, test_identity);
  tcase_add_test (still, test_known_motion);
  tcase_add_test (still, test_open_mouth_dark);
  tcase_add_test (still, test_no_folds_exaggeration_2);
  tcase_add_test (still, test_scaled_output);
  tcase_add_test (still, test_show_mesh);
  tcase_add_test (still, test_timestamps_and_gaps);
  tcase_add_test (still, test_still_renegotiation);
  tcase_add_test (still, test_subset_layout);
  tcase_add_test (still, test_automatic_landmarks);
  suite_add_tcase (s, errors);
  tcase_add_test (errors, test_missing_or_bad_files);
  tcase_add_test (errors, test_no_image_no_video);
  tcase_add_test (errors, test_wrong_face_caps);
  suite_add_tcase (s, dub);
  tcase_add_test (dub, test_dub_face_faster);
  tcase_add_test (dub, test_dub_face_slower);
  tcase_add_test (dub, test_dub_gap_and_face_eos);
  tcase_add_test (dub, test_dub_video_eos);
  tcase_add_test (dub, test_dub_passthrough_and_renegotiation);
  tcase_add_test (dub, test_dub_i420);
  return s;
}

GST_CHECK_MAIN (facewarp);
