/* voicepuppet — GstHarness tests of facetrack, on frames rendered from a
 * real portrait with known motion (tests/lib/vp-test-face.h). */
#include "vp-test-util.h"

#include <math.h>
#include <unistd.h>
#include <glib/gstdio.h>
#include <gst/video/video.h>

#include "../lib/vp-test-face.h"
#include "cv/vp-cv-landmarks.h"
#include "face/vp-tracker.h"
#include "vp-face-meta.h"

#define W 320
#define H 240
#define S0 0.6
#define FACE_X 224.0
#define FACE_Y 140.0

/* A facetrack kept in READY for the whole run: the elements of a process
 * share one predictor model per file, so the tests load it once. */
static GstElement *keeper;
static VpTestImage *astro;
static double src68[136];        /* the portrait's landmarks, found once */
static double iod;

static void
place (VpTestMotion *mo, gint w, gint h, double ds, double rot, double dx, double dy)
{
  vp_test_motion_init (mo);
  vp_test_motion_similarity (mo, S0 * ds, rot, FACE_X, FACE_Y, 0.5 * w + dx, 0.5 * h + dy);
}

/* (outside any test: plain GLib assertions) */
static void
scene_setup (void)
{
  VpTrackerConfig cfg;
  VpTracker *t;
  VpTestImage *im;
  VpTestMotion mo;
  VpTrackResult res;
  VpCvView v;
  double inv[6];

  astro = vp_test_image_load_png (VP_TEST_ASTRONAUT);
  g_assert_nonnull (astro);
  keeper = gst_element_factory_make ("facetrack", NULL);
  g_assert_nonnull (keeper);
  g_object_set (keeper, "predictor", VP_TEST_PREDICTOR, "cascade", VP_TEST_CASCADE, NULL);
  g_assert_cmpint (gst_element_set_state (keeper, GST_STATE_READY), ==, GST_STATE_CHANGE_SUCCESS);
  vp_tracker_config_init (&cfg);
  cfg.cascade = VP_TEST_CASCADE;
  cfg.predictor = VP_TEST_PREDICTOR;
  t = vp_tracker_new (&cfg, NULL);
  g_assert_nonnull (t);
  im = vp_test_image_new (W, H, 0);
  place (&mo, W, H, 1, 0, 0, 0);
  vp_test_render (astro, &mo, 1, im);
  v = (VpCvView) { im->data, W, H, im->stride, VP_CV_PIXELS_RGB };
  g_assert_true (vp_tracker_process (t, &v, &res, NULL));
  g_assert_true (res.flags & VP_TRACK_FOUND);
  g_assert_true (vp_affine_invert (mo.m, inv));
  vp_affine_apply (inv, res.image_points, 68, src68);
  iod = vp_test_iod (res.image_points);
  vp_tracker_free (t);
  vp_test_image_free (im);
}

static void
scene_teardown (void)
{
  gst_element_set_state (keeper, GST_STATE_NULL);
  gst_object_unref (keeper);
  vp_test_image_free (astro);
}

/* A frame of the given format holding im (converted from RGB), timestamped. */
static GstBuffer *
frame_buffer (const VpTestImage *im, GstVideoFormat format, guint index)
{
  GstVideoInfo rgb, out;
  GstVideoFrame fin, fout;
  GstBuffer *src, *dst;

  gst_video_info_set_format (&rgb, GST_VIDEO_FORMAT_RGB, im->width, im->height);
  src = gst_buffer_new_allocate (NULL, rgb.size, NULL);
  fail_unless (gst_video_frame_map (&fin, &rgb, src, GST_MAP_WRITE));
  for (gint y = 0; y < im->height; y++)
    memcpy ((guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&fin, 0) + y * GST_VIDEO_FRAME_PLANE_STRIDE (&fin, 0),
        im->data + (gsize) y * im->stride, 3 * (gsize) im->width);
  gst_video_frame_unmap (&fin);
  if (format == GST_VIDEO_FORMAT_RGB) {
    dst = src;
  } else {
    GstVideoConverter *conv;

    gst_video_info_set_format (&out, format, im->width, im->height);
    dst = gst_buffer_new_allocate (NULL, out.size, NULL);
    fail_unless (gst_video_frame_map (&fin, &rgb, src, GST_MAP_READ));
    fail_unless (gst_video_frame_map (&fout, &out, dst, GST_MAP_WRITE));
    conv = gst_video_converter_new (&rgb, &out, NULL);
    gst_video_converter_frame (conv, &fin, &fout);
    gst_video_converter_free (conv);
    gst_video_frame_unmap (&fin);
    gst_video_frame_unmap (&fout);
    gst_buffer_unref (src);
  }
  GST_BUFFER_PTS (dst) = vp_frame_to_time (index, 30, 1);
  GST_BUFFER_DURATION (dst) = vp_frame_duration (index, 30, 1);
  GST_BUFFER_OFFSET (dst) = index;
  return dst;
}

static gchar *
caps_string (GstVideoFormat format, gint w, gint h)
{
  return g_strdup_printf ("video/x-raw,format=%s,width=%d,height=%d,framerate=30/1",
      gst_video_format_to_string (format), w, h);
}

/* Renders frame k of a small rigid motion (face present unless blank). */
static void
render (VpTestImage *im, guint k, gboolean blank, double *truth)
{
  VpTestMotion mo;

  place (&mo, im->width, im->height, 1 + 0.04 * sin (0.3 * k), 0.05 * sin (0.2 * k),
      6 * sin (0.25 * k), 3 * sin (0.15 * k));
  if (blank)
    vp_test_image_fill (im, 90);
  else
    vp_test_render (astro, &mo, 1, im);
  if (truth)
    vp_test_motion_forward (&mo, src68, NULL, 68, truth);
}

static void
read_face (GstBuffer *b, guint n, VpFaceHeader *h, float *pts)
{
  fail_unless_equals_int (gst_buffer_get_size (b), sizeof (VpFaceHeader) + 8 * n);
  gst_buffer_extract (b, 0, h, sizeof (*h));
  gst_buffer_extract (b, sizeof (*h), pts, 8 * n);
}

static double
meta_error (GstBuffer *b, const double *truth)
{
  VpFaceMetaInfo info;
  double img[136];

  fail_unless (vp_face_meta_get (b, &info));
  fail_unless_equals_int (info.n_points, 68);
  for (guint i = 0; i < 136; i++)
    img[i] = info.image_points[i];
  return vp_test_mean_error (img, truth, 68);
}

/* A harness round a facetrack with one property set before it starts
 * (the harness sets filters playing at once). */
static GstHarness *
new_harness (const gchar *prop, ...)
{
  GstElement *e = gst_element_factory_make ("facetrack", NULL);
  GstHarness *h;
  va_list args;

  fail_unless (e != NULL);
  va_start (args, prop);
  g_object_set_valist (G_OBJECT (e), prop, args);
  va_end (args);
  h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  return h;
}

/* ---- tests ------------------------------------------------------------------ */

GST_START_TEST (test_passthrough_and_meta)
{
  GstHarness *h = gst_harness_new ("facetrack");
  g_autofree gchar *caps = caps_string (GST_VIDEO_FORMAT_RGB, W, H);
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  const guint T = 8;
  double worst = 0;

  gst_harness_set_src_caps_str (h, caps);
  for (guint k = 0; k < T; k++) {
    double truth[136];
    GstBuffer *in, *out;
    GstVideoRegionOfInterestMeta *roi;
    VpFaceMetaInfo info;
    GstMapInfo a, b;

    render (im, k, FALSE, truth);
    in = frame_buffer (im, GST_VIDEO_FORMAT_RGB, k);
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (in)), GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (out != NULL);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), GST_BUFFER_PTS (in));
    /* the pixels pass unchanged */
    fail_unless (gst_buffer_map (in, &a, GST_MAP_READ));
    fail_unless (gst_buffer_map (out, &b, GST_MAP_READ));
    fail_unless_equals_int (a.size, b.size);
    fail_unless (memcmp (a.data, b.data, a.size) == 0);
    gst_buffer_unmap (in, &a);
    gst_buffer_unmap (out, &b);
    /* the landmarks ride along */
    fail_unless (vp_face_meta_get (out, &info));
    fail_unless_equals_string (info.layout, "ibug68");
    fail_unless (info.header.flags & VP_FACE_FLAG_FOUND);
    fail_unless (info.header.flags & VP_FACE_FLAG_TRACKED);
    fail_unless (info.header.confidence > 0.4 && info.header.confidence <= 1.0);
    fail_unless (info.box_w > 0 && info.box_h > 0);
    worst = MAX (worst, meta_error (out, truth) / iod);
    roi = gst_buffer_get_video_region_of_interest_meta (out);
    fail_unless (roi != NULL);
    fail_unless_equals_string (g_quark_to_string (roi->roi_type), "face");
    fail_unless_equals_int (roi->w, info.box_w);
    gst_buffer_unref (in);
    gst_buffer_unref (out);
  }
  GST_INFO ("worst frame error %.2f%% IOD", 100 * worst);
  fail_unless (worst < 0.02, "worst frame error %.2f%% IOD", 100 * worst);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* max-zoom: this scene's 36 px face is tracked enlarged by default; with
 * max-zoom=1 it is not — the points differ, both follow the face. */
GST_START_TEST (test_max_zoom)
{
  g_autofree gchar *caps = caps_string (GST_VIDEO_FORMAT_RGB, W, H);
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  const guint T = 4;
  double pts[2][T][136], err[2] = { 0 }, diff = 0;
  guint zoom = 0;

  {
    GstElement *e = gst_element_factory_make ("facetrack", NULL);

    g_object_get (e, "max-zoom", &zoom, NULL);
    fail_unless_equals_int (zoom, VP_TRACKER_MAX_ZOOM);
    gst_object_unref (e);
  }
  for (guint z = 0; z < 2; z++) {
    GstHarness *h = z == 0 ? new_harness ("max-zoom", 1u, NULL) : new_harness (NULL, NULL);

    gst_harness_set_src_caps_str (h, caps);
    for (guint k = 0; k < T; k++) {
      double truth[136];
      VpFaceMetaInfo info;
      GstBuffer *out;

      render (im, k, FALSE, truth);
      fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, GST_VIDEO_FORMAT_RGB, k)),
          GST_FLOW_OK);
      out = gst_harness_pull (h);
      fail_unless (vp_face_meta_get (out, &info));
      fail_unless (info.header.flags & VP_FACE_FLAG_FOUND);
      for (guint i = 0; i < 136; i++)
        pts[z][k][i] = info.image_points[i];
      err[z] = MAX (err[z], meta_error (out, truth) / iod);
      gst_buffer_unref (out);
    }
    gst_harness_teardown (h);
  }
  for (guint k = 0; k < T; k++)
    for (guint i = 0; i < 136; i++)
      diff = MAX (diff, fabs (pts[0][k][i] - pts[1][k][i]));
  GST_INFO ("worst frame error %.2f%% / %.2f%% IOD, points up to %.2f px apart", 100 * err[0],
      100 * err[1], diff);
  fail_unless (err[0] < 0.02 && err[1] < 0.02, "errors %.2f%%, %.2f%% IOD", 100 * err[0],
      100 * err[1]);
  fail_unless (diff > 0.01, "max-zoom changed nothing (%.3f px)", diff);
}
GST_END_TEST;

/* The face pad: one buffer per video frame with its timestamps; GAP and
 * the found flag cleared while the face is away; back afterwards. */
GST_START_TEST (test_face_pad_gaps_recovery)
{
  GstHarness *h = gst_harness_new ("facetrack");
  GstHarness *hf = gst_harness_new_with_element (h->element, NULL, "face");
  g_autofree gchar *caps = caps_string (GST_VIDEO_FORMAT_BGRx, W, H);
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  const guint before = 4, blank = 10, after = 4;
  float pts[136];
  GstCaps *fcaps;
  VpFaceInfo finfo;

  gst_harness_set_src_caps_str (h, caps);
  for (guint k = 0; k < before + blank + after; k++) {
    gboolean is_blank = k >= before && k < before + blank;
    double truth[136];
    GstBuffer *v, *f;
    VpFaceHeader hdr;
    VpFaceMetaInfo info;

    render (im, k, is_blank, truth);
    fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, GST_VIDEO_FORMAT_BGRx, k)),
        GST_FLOW_OK);
    v = gst_harness_pull (h);
    f = gst_harness_pull (hf);
    fail_unless (v != NULL && f != NULL);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (f), GST_BUFFER_PTS (v));
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (f), GST_BUFFER_DURATION (v));
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (f), k);
    read_face (f, 68, &hdr, pts);
    fail_unless (vp_face_meta_get (v, &info));
    if (is_blank) {
      fail_unless (GST_BUFFER_FLAG_IS_SET (f, GST_BUFFER_FLAG_GAP));
      fail_if (hdr.flags & VP_FACE_FLAG_FOUND);
      fail_if (info.header.flags & VP_FACE_FLAG_FOUND);
      fail_unless (gst_buffer_get_video_region_of_interest_meta (v) == NULL);
    } else {
      fail_if (GST_BUFFER_FLAG_IS_SET (f, GST_BUFFER_FLAG_GAP));
      fail_unless (hdr.flags & VP_FACE_FLAG_FOUND);
      /* the payload is the meta's normalised shape and pose */
      fail_unless (memcmp (pts, info.points, sizeof pts) == 0);
      fail_unless_equals_float (hdr.scale, info.header.scale);
      fail_unless_equals_float (hdr.rotation, info.header.rotation);
      fail_unless (meta_error (v, truth) < 0.03 * iod, "frame %u: error %.2f px", k,
          meta_error (v, truth));
    }
    gst_buffer_unref (v);
    gst_buffer_unref (f);
  }
  fcaps = gst_pad_get_current_caps (hf->sinkpad);
  fail_unless (fcaps != NULL);
  vp_face_info_init (&finfo);
  fail_unless (vp_face_info_from_caps (&finfo, fcaps));
  fail_unless_equals_int (finfo.n_points, 68);
  fail_unless_equals_string (finfo.layout, "ibug68");
  fail_unless_equals_int (finfo.fps_n, 30);
  vp_face_info_clear (&finfo);
  gst_caps_unref (fcaps);
  gst_harness_teardown (hf);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Odd width (GStreamer pads RGB rows: 319 × 3 = 957 → stride 960) tracks
 * exactly like the even width beside it. */
GST_START_TEST (test_odd_width)
{
  const gint wo = W - 1;
  GstHarness *ho = gst_harness_new ("facetrack"), *he = gst_harness_new ("facetrack");
  g_autofree gchar *co = caps_string (GST_VIDEO_FORMAT_RGB, wo, H);
  g_autofree gchar *ce = caps_string (GST_VIDEO_FORMAT_RGB, W, H);
  g_autoptr (VpTestImage) even = vp_test_image_new (W, H, 0);
  g_autoptr (VpTestImage) odd = vp_test_image_new (wo, H, 0);
  GstVideoInfo vi;
  double worst = 0;

  gst_video_info_set_format (&vi, GST_VIDEO_FORMAT_RGB, wo, H);
  fail_unless (GST_VIDEO_INFO_PLANE_STRIDE (&vi, 0) != 3 * wo);
  gst_harness_set_src_caps_str (ho, co);
  gst_harness_set_src_caps_str (he, ce);
  for (guint k = 0; k < 6; k++) {
    GstBuffer *bo, *be;
    VpFaceMetaInfo io, ie;

    render (even, k, FALSE, NULL);
    for (gint y = 0; y < H; y++)
      memcpy (odd->data + (gsize) y * odd->stride, even->data + (gsize) y * even->stride, 3 * wo);
    fail_unless_equals_int (gst_harness_push (ho, frame_buffer (odd, GST_VIDEO_FORMAT_RGB, k)),
        GST_FLOW_OK);
    fail_unless_equals_int (gst_harness_push (he, frame_buffer (even, GST_VIDEO_FORMAT_RGB, k)),
        GST_FLOW_OK);
    bo = gst_harness_pull (ho);
    be = gst_harness_pull (he);
    fail_unless (vp_face_meta_get (bo, &io));
    fail_unless (vp_face_meta_get (be, &ie));
    fail_unless (io.header.flags & VP_FACE_FLAG_FOUND);
    for (guint i = 0; i < 136; i++)
      worst = MAX (worst, fabs (io.image_points[i] - ie.image_points[i]));
    gst_buffer_unref (bo);
    gst_buffer_unref (be);
  }
  fail_unless (worst == 0.0, "odd and even widths differ by %g px", worst);
  gst_harness_teardown (ho);
  gst_harness_teardown (he);
}
GST_END_TEST;

/* Common raw formats all find the face at the same place. */
GST_START_TEST (test_formats)
{
  static const GstVideoFormat formats[] = {
    GST_VIDEO_FORMAT_I420, GST_VIDEO_FORMAT_NV12, GST_VIDEO_FORMAT_GRAY8, GST_VIDEO_FORMAT_YUY2,
    GST_VIDEO_FORMAT_UYVY, GST_VIDEO_FORMAT_BGR, GST_VIDEO_FORMAT_RGBA, GST_VIDEO_FORMAT_xRGB,
    GST_VIDEO_FORMAT_ABGR, GST_VIDEO_FORMAT_Y444,
  };
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  double truth[136];
  /* under valgrind, every other one */
  gsize step = vp_test_light () ? 2 : 1;

  render (im, 0, FALSE, truth);
  for (gsize f = 0; f < G_N_ELEMENTS (formats); f += step) {
    GstHarness *h = gst_harness_new ("facetrack");
    g_autofree gchar *caps = caps_string (formats[f], W, H);
    GstBuffer *out;
    double err;

    gst_harness_set_src_caps_str (h, caps);
    fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, formats[f], 0)), GST_FLOW_OK);
    out = gst_harness_pull (h);
    err = meta_error (out, truth);
    GST_INFO ("%s: error %.2f px", gst_video_format_to_string (formats[f]), err);
    fail_unless (err < 0.03 * iod, "%s: error %.2f px", gst_video_format_to_string (formats[f]),
        err);
    gst_buffer_unref (out);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* Zero, one and two faces: no crash, the right one chosen. */
GST_START_TEST (test_face_count)
{
  g_autoptr (VpTestImage) im = vp_test_image_new (2 * W, H, 0);
  g_autoptr (VpTestImage) right = vp_test_image_new (2 * W, H, 0);
  VpTestMotion mo[2];
  double truth[2][136];

  for (gint which = -1; which <= 1; which++) {
    GstHarness *h = new_harness ("face-index", which, NULL);
    g_autofree gchar *caps = caps_string (GST_VIDEO_FORMAT_RGB, 2 * W, H);
    GstBuffer *out;
    VpFaceMetaInfo info;
    double img[136];

    gst_harness_set_src_caps_str (h, caps);
    /* none */
    vp_test_image_fill (im, 70);
    fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, GST_VIDEO_FORMAT_RGB, 0)),
        GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (vp_face_meta_get (out, &info));
    fail_if (info.header.flags & VP_FACE_FLAG_FOUND);
    gst_buffer_unref (out);
    /* two, the left one larger */
    place (&mo[0], W, H, 1.0, 0, 0, 0);
    place (&mo[1], W, H, 0.8, 0, 0, 0);
    mo[1].m[2] += W;
    vp_test_render (astro, &mo[0], 1, im);
    vp_test_render (astro, &mo[1], 1, right);
    for (gint y = 0; y < H; y++)
      memcpy (im->data + (gsize) y * im->stride + 3 * W, right->data + (gsize) y * right->stride
          + 3 * W, 3 * W);
    vp_test_motion_forward (&mo[0], src68, NULL, 68, truth[0]);
    vp_test_motion_forward (&mo[1], src68, NULL, 68, truth[1]);
    for (guint k = 1; k < 3; k++) {
      fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, GST_VIDEO_FORMAT_RGB, k)),
          GST_FLOW_OK);
      out = gst_harness_pull (h);
      fail_unless (vp_face_meta_get (out, &info));
      fail_unless (info.header.flags & VP_FACE_FLAG_FOUND);
      for (guint i = 0; i < 136; i++)
        img[i] = info.image_points[i];
      fail_unless (vp_test_mean_error (img, truth[which <= 0 ? 0 : 1], 68) < 0.05 * iod);
      gst_buffer_unref (out);
    }
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* A new frame size mid-stream: re-initialised, still tracking. */
GST_START_TEST (test_resolution_change)
{
  GstHarness *h = gst_harness_new ("facetrack");
  GstHarness *hf = gst_harness_new_with_element (h->element, NULL, "face");
  g_autofree gchar *c1 = caps_string (GST_VIDEO_FORMAT_RGB, W, H);
  g_autofree gchar *c2 = caps_string (GST_VIDEO_FORMAT_RGB, W + 38, H + 22);
  g_autoptr (VpTestImage) a = vp_test_image_new (W, H, 0);
  g_autoptr (VpTestImage) b = vp_test_image_new (W + 38, H + 22, 0);
  double truth[136];

  gst_harness_set_src_caps_str (h, c1);
  for (guint k = 0; k < 3; k++) {
    render (a, k, FALSE, NULL);
    fail_unless_equals_int (gst_harness_push (h, frame_buffer (a, GST_VIDEO_FORMAT_RGB, k)),
        GST_FLOW_OK);
  }
  gst_harness_set_src_caps_str (h, c2);
  for (guint k = 3; k < 6; k++) {
    render (b, k, FALSE, truth);
    fail_unless_equals_int (gst_harness_push (h, frame_buffer (b, GST_VIDEO_FORMAT_RGB, k)),
        GST_FLOW_OK);
  }
  for (guint k = 0; k < 6; k++) {
    GstBuffer *v = gst_harness_pull (h), *f = gst_harness_pull (hf);
    VpFaceHeader hdr;
    float pts[136];

    read_face (f, 68, &hdr, pts);
    fail_unless (hdr.flags & VP_FACE_FLAG_FOUND);
    if (k == 5)
      fail_unless (meta_error (v, truth) < 0.03 * iod);
    gst_buffer_unref (v);
    gst_buffer_unref (f);
  }
  gst_harness_teardown (hf);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* draw=true paints on formats Cairo can draw on, and warns on others. */
GST_START_TEST (test_draw)
{
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  static const GstVideoFormat formats[] = { GST_VIDEO_FORMAT_BGRx, GST_VIDEO_FORMAT_I420,
                                            GST_VIDEO_FORMAT_RGB };

  render (im, 0, FALSE, NULL);
  for (gsize f = 0; f < G_N_ELEMENTS (formats); f++) {
    GstHarness *h = new_harness ("draw", TRUE, NULL);
    g_autofree gchar *caps = caps_string (formats[f], W, H);
    GstBus *bus = vp_test_attach_bus (h->element);
    GstBuffer *in = frame_buffer (im, formats[f], 0), *out;
    GstMapInfo a, b;
    GstMessage *msg;
    gsize changed = 0;

    gst_harness_set_src_caps_str (h, caps);
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (in)), GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (gst_buffer_map (in, &a, GST_MAP_READ));
    fail_unless (gst_buffer_map (out, &b, GST_MAP_READ));
    for (gsize i = 0; i < a.size; i++)
      changed += a.data[i] != b.data[i];
    gst_buffer_unmap (in, &a);
    gst_buffer_unmap (out, &b);
    msg = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING);
    if (formats[f] == GST_VIDEO_FORMAT_RGB) {
      fail_unless (changed == 0);
      fail_unless (msg != NULL, "no warning for drawing on RGB");
    } else {
      fail_unless (changed > 200, "%s: only %" G_GSIZE_FORMAT " bytes drawn",
          gst_video_format_to_string (formats[f]), changed);
      fail_unless (msg == NULL);
    }
    if (msg)
      gst_message_unref (msg);
    gst_buffer_unref (in);
    gst_buffer_unref (out);
    gst_element_set_bus (h->element, NULL);
    gst_object_unref (bus);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* message=true: one "facetrack" element message per frame. */
GST_START_TEST (test_messages)
{
  GstHarness *h = new_harness ("message", TRUE, NULL);
  g_autofree gchar *caps = caps_string (GST_VIDEO_FORMAT_RGB, W, H);
  GstBus *bus = vp_test_attach_bus (h->element);
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  guint n = 0;
  GstMessage *msg;

  gst_harness_set_src_caps_str (h, caps);
  for (guint k = 0; k < 3; k++) {
    render (im, k, k == 2, NULL);
    fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, GST_VIDEO_FORMAT_RGB, k)),
        GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (h));
  }
  while ((msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT)) != NULL) {
    const GstStructure *s = gst_message_get_structure (msg);
    gboolean found;
    guint64 ts, rt;
    gdouble scale;
    gint zoom;

    if (gst_structure_has_name (s, "facetrack")) {
      fail_unless (gst_structure_get_boolean (s, "found", &found));
      fail_unless (gst_structure_get_uint64 (s, "timestamp", &ts));
      fail_unless (gst_structure_get_uint64 (s, "running-time", &rt));
      fail_unless (gst_structure_get_double (s, "scale", &scale));
      fail_unless_equals_uint64 (ts, vp_frame_to_time (n, 30, 1));
      fail_unless (found == (n != 2));
      if (found)
        fail_unless (scale > 5);
      /* this scene's 36 px face is tracked at zoom 2 (said only while found) */
      fail_unless_equals_int (gst_structure_get_int (s, "zoom", &zoom), found);
      if (found)
        fail_unless_equals_int (zoom, 2);
      n++;
    }
    gst_message_unref (msg);
  }
  fail_unless_equals_int (n, 3);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* layout=paper26: 26 points on the face pad and in the meta. */
GST_START_TEST (test_layout)
{
  GstHarness *h = new_harness ("layout", "paper26", NULL);
  GstHarness *hf = gst_harness_new_with_element (h->element, NULL, "face");
  g_autofree gchar *caps = caps_string (GST_VIDEO_FORMAT_RGB, W, H);
  g_autoptr (VpTestImage) im = vp_test_image_new (W, H, 0);
  GstBuffer *v, *f;
  VpFaceMetaInfo info;
  VpFaceHeader hdr;
  float pts[52];
  GstCaps *fc;

  gst_harness_set_src_caps_str (h, caps);
  render (im, 0, FALSE, NULL);
  fail_unless_equals_int (gst_harness_push (h, frame_buffer (im, GST_VIDEO_FORMAT_RGB, 0)),
      GST_FLOW_OK);
  v = gst_harness_pull (h);
  f = gst_harness_pull (hf);
  fail_unless (vp_face_meta_get (v, &info));
  fail_unless_equals_int (info.n_points, 26);
  fail_unless_equals_string (info.layout, "paper26");
  read_face (f, 26, &hdr, pts);
  fail_unless (hdr.flags & VP_FACE_FLAG_FOUND);
  fc = gst_pad_get_current_caps (hf->sinkpad);
  fail_unless (gst_structure_has_field (gst_caps_get_structure (fc, 0), "layout"));
  fail_unless_equals_string (gst_structure_get_string (gst_caps_get_structure (fc, 0), "layout"),
      "paper26");
  gst_caps_unref (fc);
  gst_buffer_unref (v);
  gst_buffer_unref (f);
  gst_harness_teardown (hf);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Missing files and bad settings fail the state change with a sentence. */
GST_START_TEST (test_errors)
{
  static const struct { const gchar *prop, *value, *expect; } cases[] = {
    { "cascade", "/nonexistent/cascade.xml", "does not exist" },
    { "predictor", "/nonexistent/predictor.dat", "does not exist" },
    { "layout", "tentacles", "no landmark layout" },
    { "init-points", "/nonexistent/points.txt", "initial points" },
  };

  for (gsize c = 0; c < G_N_ELEMENTS (cases); c++) {
    GstElement *e = gst_element_factory_make ("facetrack", NULL);
    GstBus *bus = vp_test_attach_bus (e);
    GError *err;

    g_object_set (e, cases[c].prop, cases[c].value, NULL);
    fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
    err = vp_test_pop_error (bus);
    fail_unless (err != NULL);
    fail_unless (strstr (err->message, cases[c].expect) != NULL, "%s: \"%s\"", cases[c].prop,
        err->message);
    g_error_free (err);
    gst_element_set_state (e, GST_STATE_NULL);
    gst_element_set_bus (e, NULL);
    gst_object_unref (bus);
    gst_object_unref (e);
  }
  /* a malformed points file: the message says what is wrong in it */
  {
    GstElement *e = gst_element_factory_make ("facetrack", NULL);
    GstBus *bus = vp_test_attach_bus (e);
    gchar *path = NULL;
    gint fd = g_file_open_tmp ("vp-points-XXXXXX.txt", &path, NULL);
    GError *err;

    fail_unless (fd >= 0);
    close (fd);
    fail_unless (g_file_set_contents (path, "hello world\n", -1, NULL));
    g_object_set (e, "init-points", path, NULL);
    fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
    err = vp_test_pop_error (bus);
    fail_unless (err != NULL);
    fail_unless (strstr (err->message, "line 1: expected two numbers") != NULL, "%s", err->message);
    g_error_free (err);
    gst_element_set_state (e, GST_STATE_NULL);
    gst_element_set_bus (e, NULL);
    gst_object_unref (bus);
    gst_object_unref (e);
    g_unlink (path);
    g_free (path);
  }
  /* init-points for another image size (far outside the frame): refused at the
   * caps, with the file and the point named; a frame rate the face stream cannot
   * carry: a warning, and the face stream says 30/1 */
  for (guint c = 0; c < 2; c++) {
    GstElement *e = gst_element_factory_make ("facetrack", NULL);
    GstBus *bus = vp_test_attach_bus (e);
    GstHarness *h;
    gchar *path = NULL;
    gint fd = g_file_open_tmp ("vp-points-XXXXXX.txt", &path, NULL);
    GstMessage *msg;

    fail_unless (fd >= 0);
    close (fd);
    fail_unless (g_file_set_contents (path, c == 0 ? "580 487\n620 487\n600 530\n"
            : "80 87\n120 87\n100 130\n", -1, NULL));
    g_object_set (e, "init-points", path, "layout", "custom", "cascade", "", "predictor", "",
        NULL);
    h = gst_harness_new_with_element (e, "sink", "src");
    gst_harness_set_src_caps_str (h, c == 0
        ? "video/x-raw,format=GRAY8,width=256,height=256,framerate=30/1"
        : "video/x-raw,format=GRAY8,width=256,height=256,framerate=1/2");
    if (c == 0) {
      GError *err = vp_test_pop_error (bus);

      fail_unless (err != NULL);
      fail_unless (strstr (err->message, "do not fit this video: landmark 0 (580.0, 487.0) lies "
              "far outside the 256 × 256 image") != NULL, "%s", err->message);
      g_error_free (err);
      /* said once, not again with each frame that follows */
      for (guint k = 0; k < 3; k++) {
        GstBuffer *frame = gst_harness_create_buffer (h, 256 * 256);

        gst_buffer_memset (frame, 0, 128, 256 * 256);
        fail_unless_equals_int (gst_harness_push (h, frame), GST_FLOW_NOT_NEGOTIATED);
      }
      fail_unless (vp_test_pop_error (bus) == NULL);
    } else {
      GError *err = NULL;
      GstCaps *caps;
      gint n = 0, d = 0;

      msg = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING);
      fail_unless (msg != NULL);
      gst_message_parse_warning (msg, &err, NULL);
      fail_unless (strstr (err->message, "frame rate 1/2 is outside") != NULL, "%s", err->message);
      g_error_free (err);
      gst_message_unref (msg);
      fail_unless (vp_test_pop_error (bus) == NULL);
      /* the face caps (sent with the first frame) say 30/1 */
      {
        GstPad *fp = gst_element_request_pad_simple (e, "face");
        GstHarness *hf = gst_harness_new_with_element (e, NULL, "face");

        GstBuffer *frame = gst_harness_create_buffer (h, 256 * 256);

        gst_buffer_memset (frame, 0, 128, 256 * 256);
        gst_harness_push (h, frame);
        caps = gst_pad_get_current_caps (hf->sinkpad);
        fail_unless (caps != NULL);
        fail_unless (gst_structure_get_fraction (gst_caps_get_structure (caps, 0), "framerate",
                &n, &d));
        fail_unless (n == 30 && d == 1, "%d/%d", n, d);
        gst_caps_unref (caps);
        gst_harness_teardown (hf);
        gst_object_unref (fp);
      }
    }
    gst_harness_teardown (h);
    gst_element_set_bus (e, NULL);
    gst_object_unref (bus);
    gst_object_unref (e);
    g_unlink (path);
    g_free (path);
  }
  /* layout=custom needs points */
  {
    GstElement *e = gst_element_factory_make ("facetrack", NULL);

    g_object_set (e, "layout", "custom", NULL);
    fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
    gst_element_set_state (e, GST_STATE_NULL);
    gst_object_unref (e);
  }
}
GST_END_TEST;

/* Only one face pad; it can be released and requested again. */
GST_START_TEST (test_request_pad)
{
  GstElement *e = gst_element_factory_make ("facetrack", NULL);
  GstPad *p = gst_element_request_pad_simple (e, "face"), *q;

  fail_unless (p != NULL);
  fail_unless_equals_string (GST_PAD_NAME (p), "face");
  /* any other name is refused */
  fail_unless (gst_element_request_pad_simple (e, "faces") == NULL);
  gst_element_release_request_pad (e, p);
  gst_object_unref (p);
  q = gst_element_request_pad_simple (e, "face");
  fail_unless (q != NULL);
  gst_element_release_request_pad (e, q);
  gst_object_unref (q);
  gst_object_unref (e);
}
GST_END_TEST;

static Suite *
facetrack_suite (void)
{
  Suite *s = suite_create ("facetrack");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_set_timeout (tc, 600);
  tcase_add_test (tc, test_passthrough_and_meta);
  tcase_add_test (tc, test_max_zoom);
  tcase_add_test (tc, test_face_pad_gaps_recovery);
  tcase_add_test (tc, test_odd_width);
  tcase_add_test (tc, test_formats);
  tcase_add_test (tc, test_face_count);
  tcase_add_test (tc, test_resolution_change);
  tcase_add_test (tc, test_draw);
  tcase_add_test (tc, test_messages);
  tcase_add_test (tc, test_layout);
  tcase_add_test (tc, test_errors);
  tcase_add_test (tc, test_request_pad);
  return s;
}

int
main (int argc, char **argv)
{
  int failed;

  gst_check_init (&argc, &argv);
  /* the portrait, its landmarks and the predictor model: once per run
   * (forked tests inherit them) */
  scene_setup ();
  failed = gst_check_run_suite (facetrack_suite (), "facetrack", __FILE__);
  scene_teardown ();
  return failed;
}
