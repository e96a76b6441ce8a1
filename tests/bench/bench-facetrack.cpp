/* voicepuppet — benchmark of facetrack (not a test), side by side in one run:
 *
 *  - facetrack (this project; the element, through a GstHarness),
 *  - GStreamer's OpenCV `facedetect` (gst-plugins-bad, Debian
 *    gstreamer1.0-opencv; boxes only, display=false),
 *  - per-frame dlib: frontal face detector (HOG) + the 68-point shape
 *    predictor on every frame, the usual way to get landmarks from video,
 *
 * on the same video: the astronaut portrait (scikit-image) rendered with
 * known head motion (±6 % translation, ±6° rotation, ±8 % scale) and mouth
 * and brow motion, camera noise σ = 1, at 640×480 and 1280×720. Reports
 * frames per second from the second frame on (the first one detects, for
 * facetrack; every one does for the others), by the wall clock and per
 * second of process CPU time (all threads; stable on a busy machine), landmark
 * error against the exact truth (% of the inter-ocular distance) and
 * jitter on a static face with noise σ = 2 (px standard deviation).
 *
 * Usage: bench-facetrack [--frames N] [--static N] [--sizes 640x480,1280x720]
 *                        [--runs R] [--max-zoom Z] [--face-scale F] [--seed S | --seeds N]
 *                        [--no-facedetect] [--no-dlib] [--no-element] [--digest]
 * OpenBLAS runs single-threaded, as the plugin sets it.
 * Needs the build's plugin (found through VP_PLUGIN_DIR) and, for the
 * facedetect row, gstreamer1.0-opencv. */
#include <ctime>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <cblas.h>
#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include "cv/vp-cv-landmarks.h"
#include "face/vp-shape.h"
#include "face/vp-tracker.h"
#include "vp-face-meta.h"
#include "../lib/vp-test-face.h"

static gint opt_frames = 120, opt_static = 40, opt_runs = 3, opt_base_runs = 1;
static gchar *opt_sizes = NULL;
static gboolean opt_no_facedetect = FALSE, opt_no_dlib = FALSE, opt_no_element = FALSE;
static gboolean opt_digest = FALSE;
static gint opt_max_zoom = 0;
static gdouble opt_face_scale = 1.0;
static gint opt_seed = 0;
static gint opt_seeds = 0;

static GOptionEntry entries[] = {
  { "frames", 0, 0, G_OPTION_ARG_INT, &opt_frames, "frames of the moving sequence", "N" },
  { "static", 0, 0, G_OPTION_ARG_INT, &opt_static, "frames of the static (jitter) sequence", "N" },
  { "runs", 0, 0, G_OPTION_ARG_INT, &opt_runs, "timed runs of facetrack (best is reported)", "R" },
  { "baseline-runs", 0, 0, G_OPTION_ARG_INT, &opt_base_runs,
    "timed runs of facedetect and dlib (slow; best is reported)", "R" },
  { "sizes", 0, 0, G_OPTION_ARG_STRING, &opt_sizes, "frame sizes, e.g. 640x480,1280x720", "LIST" },
  { "face-scale", 0, 0, G_OPTION_ARG_DOUBLE, &opt_face_scale, "the face's size relative to the "
    "default (60 px between the outer eye corners per 480 rows); e.g. 0.25 for a wide shot", "F" },
  { "seed", 0, 0, G_OPTION_ARG_INT, &opt_seed, "other sequences: the moving one's phases and "
    "amplitudes, and both sequences' noise, drawn from S (default 0: the documented ones)", "S" },
  { "seeds", 0, 0, G_OPTION_ARG_INT, &opt_seeds, "accuracy only: facetrack's error on the moving "
    "sequences of seeds 1..N, per seed and their mean (one run each, nothing timed)", "N" },
  { "max-zoom", 0, 0, G_OPTION_ARG_INT, &opt_max_zoom, "facetrack's max-zoom (default: the "
    "tracker's; 1: small faces are not enlarged)", "Z" },
  { "no-facedetect", 0, 0, G_OPTION_ARG_NONE, &opt_no_facedetect, "skip facedetect", NULL },
  { "no-dlib", 0, 0, G_OPTION_ARG_NONE, &opt_no_dlib, "skip per-frame dlib", NULL },
  { "no-element", 0, 0, G_OPTION_ARG_NONE, &opt_no_element, "skip the facetrack element (core only, "
    "e.g. for profiling)", NULL },
  { "digest", 0, 0, G_OPTION_ARG_NONE, &opt_digest, "print a SHA-256 of the core's points on "
    "every frame (to check that a speed-up changes nothing)", NULL },
  { NULL, 0, 0, G_OPTION_ARG_NONE, NULL, NULL, NULL },
};

struct Sequence {
  gint width, height;
  std::vector<GstBuffer *> frames;        /* RGB, GStreamer strides */
  std::vector<std::vector<double>> truth; /* 136 per frame */
  double iod;
};

static VpTestImage *astro;
static VpCvShapeModel *model;   /* loaded once, shared by every tracker */
static double src68[136];

static void
place (VpTestMotion *mo, gint w, gint h, double s, double rot, double dx, double dy)
{
  vp_test_motion_init (mo);
  vp_test_motion_similarity (mo, s, rot, 224, 140, 0.5 * w + dx, 0.5 * h + dy);
}

/* The portrait's landmarks, once, with the tracker's own detector and predictor. */
static void
find_landmarks (void)
{
  VpTrackerConfig cfg;
  VpTracker *t;
  VpTestImage *im = vp_test_image_new (640, 480, 0);
  VpTestMotion mo;
  VpTrackResult res;
  double inv[6];

  vp_tracker_config_init (&cfg);
  cfg.cascade = VP_TEST_CASCADE;
  cfg.shape_model = model;
  cfg.max_zoom = (guint) MAX (opt_max_zoom, 0);
  t = vp_tracker_new (&cfg, NULL);
  g_assert (t != NULL);
  place (&mo, 640, 480, 1, 0, 0, 0);
  vp_test_render (astro, &mo, 1, im);
  VpCvView v = { im->data, im->width, im->height, im->stride, VP_CV_PIXELS_RGB };
  g_assert (vp_tracker_process (t, &v, &res, NULL) && (res.flags & VP_TRACK_FOUND));
  g_assert (vp_affine_invert (mo.m, inv));
  vp_affine_apply (inv, res.image_points, 68, src68);
  vp_tracker_free (t);
  vp_test_image_free (im);
}

static GstBuffer *
to_buffer (const VpTestImage *im, guint k)
{
  GstVideoInfo info;
  GstVideoFrame f;
  GstBuffer *b;

  gst_video_info_set_format (&info, GST_VIDEO_FORMAT_RGB, im->width, im->height);
  b = gst_buffer_new_allocate (NULL, info.size, NULL);
  gst_video_frame_map (&f, &info, b, GST_MAP_WRITE);
  for (gint y = 0; y < im->height; y++)
    memcpy ((guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0) + y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0),
        im->data + (gsize) y * im->stride, 3 * (gsize) im->width);
  gst_video_frame_unmap (&f);
  GST_BUFFER_PTS (b) = gst_util_uint64_scale (k, GST_SECOND, 30);
  GST_BUFFER_DURATION (b) = gst_util_uint64_scale (k + 1, GST_SECOND, 30) - GST_BUFFER_PTS (b);
  return b;
}

/* moving: rigid + expression; static: the reference placement with noise */
static Sequence
render_sequence (gint w, gint h, guint T, gboolean moving)
{
  Sequence seq;
  VpTestImage *im = vp_test_image_new (w, h, 0);
  GRand *rand = g_rand_new_with_seed ((moving ? 1 : 2) + 1000 * (guint32) opt_seed);
  double s0 = opt_face_scale * h / 480.0, ctrl[2 * VP_TEST_MAX_CTRL], cd[2 * VP_TEST_MAX_CTRL];
  const double face_centre[2] = { 224, 140 };
  /* --seed S ≠ 0: per motion component a phase and an amplitude of 0.6–1.4
   * times seed 0's, so that results can be averaged over sequences */
  double phase[6] = { 0 }, amp[6] = { 1, 1, 1, 1, 1, 1 };

  if (opt_seed != 0) {
    GRand *mr = g_rand_new_with_seed (7919 * (guint32) opt_seed);

    for (guint i = 0; i < 6; i++) {
      phase[i] = g_rand_double_range (mr, 0, 2 * G_PI);
      amp[i] = g_rand_double_range (mr, 0.6, 1.4);
    }
    g_rand_free (mr);
  }

  seq.width = w;
  seq.height = h;
  for (guint k = 0; k < T; k++) {
    VpTestMotion mo;
    VpTestField field;
    std::vector<double> truth (136);
    double ph = (double) k / MAX (T - 1, 1u), disp[136] = { 0 };

    memset (&field, 0, sizeof field);
    if (moving) {
      double open = 0.5 - 0.5 * cos (4 * G_PI * ph + phase[0]);
      double raise = 0.5 - 0.5 * cos (6 * G_PI * ph + phase[1]);
      guint n = vp_test_expression (src68, open, raise, ctrl, cd);

      place (&mo, w, h, s0 * (1 + amp[2] * 0.08 * sin (2 * G_PI * ph + phase[2])),
          amp[3] * 6 * G_PI / 180 * sin (4 * G_PI * ph + phase[3]),
          amp[4] * 0.06 * w * sin (2 * G_PI * ph + phase[4]),
          amp[5] * 0.03 * h * sin (6 * G_PI * ph + phase[5]));
      memcpy (disp, cd, sizeof disp);
      vp_test_field_init (&field, ctrl, cd, n, face_centre, 2.2 * vp_test_iod (src68), 3);
      mo.field = &field;
    } else {
      place (&mo, w, h, s0, 0, 0, 0);
    }
    vp_test_motion_forward (&mo, src68, disp, 68, truth.data ());
    vp_test_render (astro, &mo, 1, im);
    vp_test_add_noise (im, moving ? 1.0 : 2.0, rand);
    vp_test_field_clear (&field);
    seq.frames.push_back (to_buffer (im, k));
    seq.truth.push_back (truth);
  }
  seq.iod = vp_test_iod (seq.truth[0].data ());
  g_rand_free (rand);
  vp_test_image_free (im);
  return seq;
}

/* CPU seconds of the whole process (all threads): a machine shared with
 * other work inflates wall-clock time, not this. */
static double
cpu_seconds (void)
{
  struct timespec ts;

  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Result {
  double fps = 0, cpu_fps = 0, err = NAN, jitter = NAN;
  guint found = 0;
};

static double
mean_error (const std::vector<std::vector<double>> &pts, const Sequence &seq, guint *found)
{
  double sum = 0;

  *found = 0;
  for (size_t k = 0; k < pts.size (); k++) {
    if (pts[k].empty ())
      continue;
    sum += vp_test_mean_error (pts[k].data (), seq.truth[k].data (), 68);
    (*found)++;
  }
  return *found ? 100 * sum / *found / seq.iod : NAN;
}

static double
jitter_of (const std::vector<std::vector<double>> &pts)
{
  double s1[136] = { 0 }, s2[136] = { 0 }, j = 0;
  guint n = 0;

  for (const auto &p : pts) {
    if (p.empty ())
      continue;
    for (guint i = 0; i < 136; i++) {
      s1[i] += p[i];
      s2[i] += p[i] * p[i];
    }
    n++;
  }
  if (n < 2)
    return NAN;
  for (guint i = 0; i < 68; i++) {
    double vx = s2[2 * i] / n - (s1[2 * i] / n) * (s1[2 * i] / n);
    double vy = s2[2 * i + 1] / n - (s1[2 * i + 1] / n) * (s1[2 * i + 1] / n);

    j += 0.5 * (std::max (vx, 0.0) + std::max (vy, 0.0));
  }
  return std::sqrt (j / 68);
}

/* An element through a harness: best wall-clock fps over the runs; the
 * landmarks of the last run when it is facetrack. */
static double
run_element (const char *name, const Sequence &seq, std::vector<std::vector<double>> *pts,
    double *cpu_fps)
{
  double best = 0, best_cpu = 0;
  gchar *caps = g_strdup_printf ("video/x-raw,format=RGB,width=%d,height=%d,framerate=30/1",
      seq.width, seq.height);

  const gint runs = strcmp (name, "facetrack") == 0 ? opt_runs : opt_base_runs;

  for (gint r = 0; r < runs; r++) {
    GstElement *e = gst_element_factory_make (name, NULL);
    GstHarness *h;
    gint64 t0, t1;
    double c0, c1;

    if (e == NULL) {
      g_free (caps);
      return NAN;
    }
    /* facedetect finds boxes only: Debian's opencv-data has none of the
     * nose, mouth and eye-pair cascades at its default paths (it says so
     * on stderr when created) */
    if (g_object_class_find_property (G_OBJECT_GET_CLASS (e), "display"))
      g_object_set (e, "display", FALSE, NULL);
    if (opt_max_zoom > 0 && g_object_class_find_property (G_OBJECT_GET_CLASS (e), "max-zoom"))
      g_object_set (e, "max-zoom", (guint) opt_max_zoom, NULL);
    h = gst_harness_new_with_element (e, "sink", "src");
    gst_object_unref (e);
    gst_harness_set_src_caps_str (h, caps);
    if (pts)
      pts->clear ();
    t0 = g_get_monotonic_time ();
    c0 = cpu_seconds ();
    for (size_t k = 0; k < seq.frames.size (); k++) {
      GstBuffer *b = seq.frames[k], *out;
      VpFaceMetaInfo info;

      if (k == 1) {
        /* steady state: from the second frame (the first one detects) */
        t0 = g_get_monotonic_time ();
        c0 = cpu_seconds ();
      }
      gst_harness_push (h, gst_buffer_ref (b));
      out = gst_harness_pull (h);
      if (pts) {
        std::vector<double> p;

        if (vp_face_meta_get (out, &info) && (info.header.flags & VP_FACE_FLAG_FOUND))
          p.assign (info.image_points, info.image_points + 136);
        pts->push_back (p);
      }
      gst_buffer_unref (out);
    }
    t1 = g_get_monotonic_time ();
    c1 = cpu_seconds ();
    best = std::max (best, (seq.frames.size () - 1) * 1e6 / (t1 - t0));
    best_cpu = std::max (best_cpu, (seq.frames.size () - 1) / (c1 - c0));
    gst_harness_teardown (h);
  }
  g_free (caps);
  if (cpu_fps)
    *cpu_fps = best_cpu;
  return best;
}

/* The tracking core alone (lib/face/vp-tracker.h, no GStreamer). */
static double
run_core (const Sequence &seq, double *cpu_fps)
{
  double best = 0, best_cpu = 0;

  for (gint r = 0; r < opt_runs; r++) {
    VpTrackerConfig cfg;
    VpTracker *t;
    gint64 t0 = 0, t1;
    double c0 = 0, c1;

    vp_tracker_config_init (&cfg);
    cfg.cascade = VP_TEST_CASCADE;
    cfg.shape_model = model;
    cfg.max_zoom = (guint) MAX (opt_max_zoom, 0);
    t = vp_tracker_new (&cfg, NULL);
    GChecksum *sum = g_checksum_new (G_CHECKSUM_SHA256);
    for (size_t k = 0; k < seq.frames.size (); k++) {
      GstVideoInfo info;
      GstVideoFrame f;
      VpTrackResult res;

      if (k == 1) {
        t0 = g_get_monotonic_time ();
        c0 = cpu_seconds ();
      }
      gst_video_info_set_format (&info, GST_VIDEO_FORMAT_RGB, seq.width, seq.height);
      gst_video_frame_map (&f, &info, seq.frames[k], GST_MAP_READ);
      VpCvView v = { (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0), seq.width, seq.height,
                     GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0), VP_CV_PIXELS_RGB };
      vp_tracker_process (t, &v, &res, NULL);
      gst_video_frame_unmap (&f);
      if (opt_digest)
        g_checksum_update (sum, (const guchar *) res.image_points,
            sizeof (double) * 2 * res.n_points);
    }
    t1 = g_get_monotonic_time ();
    c1 = cpu_seconds ();
    best = std::max (best, (seq.frames.size () - 1) * 1e6 / (t1 - t0));
    best_cpu = std::max (best_cpu, (seq.frames.size () - 1) / (c1 - c0));
    vp_tracker_free (t);
    if (opt_digest && r == 0)
      g_print ("# core points, %dx%d, %zu frames: sha256 %s\n", seq.width, seq.height,
          seq.frames.size (), g_checksum_get_string (sum));
    g_checksum_free (sum);
  }
  *cpu_fps = best_cpu;
  return best;
}

/* The shape predictor alone (lib/cv, the dearest single step of tracking):
 * fits per CPU second on the first frame, in the box of the true points. */
static double
run_predictor (const Sequence &seq, guint fits)
{
  VpCvLandmarker *lm = vp_cv_landmarker_new (model);
  VpCvGray *g = vp_cv_gray_new ();
  GstVideoInfo info;
  GstVideoFrame f;
  VpCvFaceBox box;
  float pts[136], truth[136];
  double c0, c1;

  gst_video_info_set_format (&info, GST_VIDEO_FORMAT_RGB, seq.width, seq.height);
  gst_video_frame_map (&f, &info, seq.frames[0], GST_MAP_READ);
  VpCvView v = { (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0), seq.width, seq.height,
                 GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0), VP_CV_PIXELS_RGB };
  vp_cv_gray_set (g, &v, NULL);
  gst_video_frame_unmap (&f);
  for (guint i = 0; i < 136; i++)
    truth[i] = (float) seq.truth[0][i];
  vp_cv_landmarker_box_of (lm, truth, NULL, 68, &box);
  vp_cv_landmarker_fit (lm, g, &box, pts, NULL);
  c0 = cpu_seconds ();
  for (guint k = 0; k < fits; k++) {
    VpCvFaceBox b = box;

    /* a slightly different box each time, as in tracking */
    b.cx += 0.01 * box.size * ((k % 5) - 2.0);
    vp_cv_landmarker_fit (lm, g, &b, pts, NULL);
  }
  c1 = cpu_seconds ();
  vp_cv_gray_free (g);
  vp_cv_landmarker_free (lm);
  return fits / (c1 - c0);
}

/* Per-frame dlib: HOG detector + shape predictor on every frame. */
static double
run_dlib (const Sequence &seq, std::vector<std::vector<double>> *pts, double *cpu_fps)
{
  static dlib::frontal_face_detector detector = dlib::get_frontal_face_detector ();
  static dlib::shape_predictor sp;
  static bool loaded = false;
  double best = 0, best_cpu = 0;

  if (!loaded) {
    dlib::deserialize (VP_TEST_PREDICTOR) >> sp;
    loaded = true;
  }
  for (gint r = 0; r < opt_base_runs; r++) {
    gint64 t0 = g_get_monotonic_time (), t1;
    double c0 = cpu_seconds (), c1;

    pts->clear ();
    for (size_t k = 0; k < seq.frames.size (); k++) {
      GstBuffer *b = seq.frames[k];
      GstVideoInfo info;
      GstVideoFrame f;
      dlib::array2d<unsigned char> gray (seq.height, seq.width);
      std::vector<double> p;

      gst_video_info_set_format (&info, GST_VIDEO_FORMAT_RGB, seq.width, seq.height);
      gst_video_frame_map (&f, &info, b, GST_MAP_READ);
      for (gint y = 0; y < seq.height; y++) {
        const guint8 *row = (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0)
            + y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0);

        for (gint x = 0; x < seq.width; x++)
          gray[y][x] = (unsigned char) ((row[3 * x] * 4899 + row[3 * x + 1] * 9617
                  + row[3 * x + 2] * 1868 + 8192) >> 14);
      }
      gst_video_frame_unmap (&f);
      if (k == 1) {
        t0 = g_get_monotonic_time ();
        c0 = cpu_seconds ();
      }
      std::vector<dlib::rectangle> faces = detector (gray);
      if (!faces.empty ()) {
        auto largest = *std::max_element (faces.begin (), faces.end (),
            [] (const dlib::rectangle &a, const dlib::rectangle &c) { return a.area () < c.area (); });
        dlib::full_object_detection d = sp (gray, largest);

        for (unsigned long i = 0; i < d.num_parts (); i++) {
          p.push_back (d.part (i).x ());
          p.push_back (d.part (i).y ());
        }
      }
      pts->push_back (p);
    }
    t1 = g_get_monotonic_time ();
    c1 = cpu_seconds ();
    best = std::max (best, (seq.frames.size () - 1) * 1e6 / (t1 - t0));
    best_cpu = std::max (best_cpu, (seq.frames.size () - 1) / (c1 - c0));
  }
  if (cpu_fps)
    *cpu_fps = best_cpu;
  return best;
}

/* Our reimplementation of dlib's shape predictor (lib/cv/vp-cv-landmarks.cpp:
 * bilinear sampling, sub-pixel output, 16-bit leaves) against dlib's own, in
 * dlib's boxes: how far apart the points are. */
static void
check_predictor (const Sequence &seq)
{
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector ();
  dlib::shape_predictor sp;
  VpCvLandmarker *lm = vp_cv_landmarker_new (model);
  VpCvGray *g = vp_cv_gray_new ();
  double worst = 0, sum = 0;
  guint n = 0;

  dlib::deserialize (VP_TEST_PREDICTOR) >> sp;
  for (size_t k = 0; k < seq.frames.size (); k += 10) {
    GstVideoInfo info;
    GstVideoFrame f;
    dlib::array2d<unsigned char> gray (seq.height, seq.width);
    float pts[136];

    gst_video_info_set_format (&info, GST_VIDEO_FORMAT_RGB, seq.width, seq.height);
    gst_video_frame_map (&f, &info, seq.frames[k], GST_MAP_READ);
    VpCvView v = { (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0), seq.width, seq.height,
                   GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0), VP_CV_PIXELS_RGB };
    vp_cv_gray_set (g, &v, NULL);
    gst_video_frame_unmap (&f);
    {
      gint stride;
      const guint8 *d = vp_cv_gray_data (g, &stride);

      for (gint y = 0; y < seq.height; y++)
        for (gint x = 0; x < seq.width; x++)
          gray[y][x] = d[y * stride + x];
    }
    std::vector<dlib::rectangle> faces = detector (gray);
    if (faces.empty ())
      continue;
    dlib::full_object_detection det = sp (gray, faces[0]);
    VpCvFaceBox box = { 0.5 * (faces[0].left () + faces[0].right ()),
                        0.5 * (faces[0].top () + faces[0].bottom ()),
                        (double) (faces[0].right () - faces[0].left ()), 0.0 };
    vp_cv_landmarker_fit (lm, g, &box, pts, NULL);
    for (guint i = 0; i < 68; i++) {
      double e = hypot (pts[2 * i] - det.part (i).x (), pts[2 * i + 1] - det.part (i).y ());

      worst = std::max (worst, e);
      sum += e;
      n++;
    }
  }
  if (n)
    g_print ("Shape predictor, ours vs dlib's own on %u faces in dlib's boxes: mean %.2f px, "
        "at most %.2f px apart (dlib rounds to whole pixels).\n\n", n / 68, sum / n, worst);
  vp_cv_gray_free (g);
  vp_cv_landmarker_free (lm);
}

static void
free_sequence (Sequence &seq)
{
  for (GstBuffer *b : seq.frames)
    gst_buffer_unref (b);
  seq.frames.clear ();
}

/* --seeds N: facetrack's error on the moving sequences of seeds 1..N and
 * their mean (one sequence decides little near a threshold:
 * docs/facetrack.md, "Small faces"). A seed without a face in any frame
 * has no error; it is counted, not averaged. */
static void
seeds_table (gchar **sizes)
{
  opt_runs = 1;
  g_print ("| size | seed | landmark error (%% IOD) | frames with a face |\n|---|---:|---:|---:|\n");
  for (gchar **sz = sizes; *sz; sz++) {
    gint w = 0, h = 0, with_face = 0;
    double sum = 0;
    guint lost = 0;

    if (sscanf (*sz, "%dx%d", &w, &h) != 2 || w < 64 || h < 64)
      continue;
    for (gint seed = 1; seed <= opt_seeds; seed++) {
      std::vector<std::vector<double>> pts;
      Sequence mov;
      guint found;
      double err;

      opt_seed = seed;
      mov = render_sequence (w, h, opt_frames, TRUE);
      run_element ("facetrack", mov, &pts, NULL);
      err = mean_error (pts, mov, &found);
      g_print ("| %dx%d | %d | %.3f | %u/%d |\n", w, h, seed, err, found, opt_frames);
      if (found > 0) {
        sum += err;
        with_face++;
      }
      lost += (guint) opt_frames - found;
      free_sequence (mov);
    }
    g_print ("| %dx%d | **mean of %d** | **%.3f** | %u frames without a face |\n", w, h,
        with_face, with_face ? sum / with_face : NAN, lost);
  }
  opt_seed = 0;
}

int
main (int argc, char **argv)
{
  GOptionContext *ctx = g_option_context_new ("- facetrack against facedetect and per-frame dlib");
  GError *error = NULL;
  gchar **sizes;
  gchar *reg = g_build_filename (g_get_tmp_dir (), "vp-bench-facetrack-registry.bin", NULL);

  g_option_context_add_main_entries (ctx, entries, NULL);
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    g_printerr ("%s\n", error->message);
    return 2;
  }
  g_option_context_free (ctx);
  if (!(opt_face_scale > 0.05 && opt_face_scale <= 4.0)) {
    g_printerr ("--face-scale takes 0.05 to 4\n");
    return 2;
  }
  if (opt_seeds < 0 || opt_seeds > 1000 || (opt_seeds > 0 && opt_seed != 0)) {
    g_printerr ("--seeds takes 1 to 1000, and not with --seed\n");
    return 2;
  }
  if (opt_max_zoom < 0 || opt_max_zoom > VP_TRACKER_MAX_ZOOM) {
    g_printerr ("--max-zoom takes 1 to %d (0: the tracker's default)\n", VP_TRACKER_MAX_ZOOM);
    return 2;
  }
#ifdef VP_PLUGIN_DIR
  if (g_getenv ("GST_PLUGIN_PATH_1_0") == NULL && g_file_test (VP_PLUGIN_DIR, G_FILE_TEST_IS_DIR)) {
    g_setenv ("GST_PLUGIN_PATH_1_0", VP_PLUGIN_DIR, TRUE);
    g_setenv ("GST_REGISTRY", reg, TRUE);
  }
#endif
  gst_init (&argc, &argv);
  openblas_set_num_threads (1);
  model = vp_cv_shape_model_load (VP_TEST_PREDICTOR, &error);
  if (model == NULL) {
    g_printerr ("%s (Debian package libdlib-data)\n", error->message);
    return 1;
  }
  astro = vp_test_image_load_png (VP_TEST_ASTRONAUT);
  if (astro == NULL) {
    g_printerr ("cannot read %s (Debian package python3-skimage)\n", VP_TEST_ASTRONAUT);
    return 1;
  }
  find_landmarks ();
  sizes = g_strsplit (opt_sizes ? opt_sizes : "640x480,1280x720", ",", -1);
  g_print ("# facetrack benchmark: %d moving frames (rigid + mouth/brows, noise 1), %d static "
      "frames (noise 2), best of %d runs (facedetect, dlib: %d), %u CPU threads\n\n", opt_frames,
      opt_static, opt_runs, opt_base_runs,
      g_get_num_processors ());
  {
    Sequence chk = render_sequence (640, 480, 40, TRUE);

    check_predictor (chk);
    free_sequence (chk);
  }
  if (opt_seeds > 0) {
    seeds_table (sizes);
    g_strfreev (sizes);
    vp_cv_shape_model_unref (model);
    vp_test_image_free (astro);
    return 0;
  }
  g_print ("| size | method | fps (wall) | fps (per CPU second) | landmark error (%% IOD) | "
      "static jitter (px) | frames with a face |\n");
  g_print ("|---|---|---:|---:|---:|---:|---:|\n");
  struct Row {
    gint w, h;
    Result ft, core, fd, dl;
  };
  std::vector<Row> rows;
  for (gchar **sz = sizes; *sz; sz++) {
    Row row;
    Sequence mov, sta;
    std::vector<std::vector<double>> pts;
    gint w = 0, h = 0;

    if (sscanf (*sz, "%dx%d", &w, &h) != 2 || w < 64 || h < 64)
      continue;
    row.w = w;
    row.h = h;
    mov = render_sequence (w, h, opt_frames, TRUE);
    sta = render_sequence (w, h, opt_static, FALSE);

    Result &ft = row.ft, &core = row.core, &fd = row.fd, &dl = row.dl;
    if (!opt_no_element) {
      ft.fps = run_element ("facetrack", mov, &pts, &ft.cpu_fps);
      ft.err = mean_error (pts, mov, &ft.found);
      run_element ("facetrack", sta, &pts, NULL);
      ft.jitter = jitter_of (pts);
      g_print ("| %dx%d | facetrack (this project) | %.0f | %.0f | %.3f | %.4f | %u/%d |\n", w, h,
          ft.fps, ft.cpu_fps, ft.err, ft.jitter, ft.found, opt_frames);
    }
    core.fps = run_core (mov, &core.cpu_fps);
    g_print ("| %dx%d | facetrack's core alone (lib/, no GStreamer) | %.0f | %.0f | | | |\n", w, h,
        core.fps, core.cpu_fps);
    g_print ("| %dx%d | shape predictor alone (one fit; every fourth frame in tracking) | | %.0f | | | "
        "|\n", w, h, run_predictor (mov, 300));
    if (!opt_no_facedetect) {
      fd.fps = run_element ("facedetect", mov, NULL, &fd.cpu_fps);
      if (std::isnan (fd.fps))
        g_print ("| %dx%d | facedetect (gst-plugins-bad OpenCV) | not installed | | | | |\n", w, h);
      else
        g_print ("| %dx%d | facedetect (gst-plugins-bad OpenCV; boxes only) | %.1f | %.1f | - | - "
            "| - |\n", w, h, fd.fps, fd.cpu_fps);
    }
    if (!opt_no_dlib) {
      dl.fps = run_dlib (mov, &pts, &dl.cpu_fps);
      dl.err = mean_error (pts, mov, &dl.found);
      run_dlib (sta, &pts, NULL);
      dl.jitter = jitter_of (pts);
      g_print ("| %dx%d | per-frame dlib (HOG detector + shape predictor) | %.1f | %.1f | %.2f | "
          "%.3f | %u/%d |\n", w, h, dl.fps, dl.cpu_fps, dl.err, dl.jitter, dl.found, opt_frames);
    }
    rows.push_back (row);
    free_sequence (mov);
    free_sequence (sta);
  }

  /* ratios: the element against the others (NaN when a row was skipped) */
  g_print ("\n| size | facetrack / facedetect, fps per CPU s (wall) | facetrack / per-frame dlib, "
      "fps per CPU s (wall) | error, dlib / facetrack | jitter, dlib / facetrack |\n");
  g_print ("|---|---:|---:|---:|---:|\n");
  for (const Row &r : rows)
    g_print ("| %dx%d | %.1fx (%.1fx) | %.1fx (%.1fx) | %.2fx | %.1fx |\n", r.w, r.h,
        r.ft.cpu_fps / r.fd.cpu_fps, r.ft.fps / r.fd.fps, r.ft.cpu_fps / r.dl.cpu_fps,
        r.ft.fps / r.dl.fps, r.dl.err / r.ft.err, r.dl.jitter / r.ft.jitter);

  /* the issue's targets, at 640x480 */
  for (const Row &r : rows) {
    double fps, ratio;
    char miss_fps[64], miss_ratio[64];

    if (r.w != 640 || r.h != 480 || opt_no_element)
      continue;
    fps = r.ft.cpu_fps;
    ratio = r.ft.cpu_fps / r.fd.cpu_fps;
    g_snprintf (miss_fps, sizeof miss_fps, "MISSED by %.0f %%", 100 * (1 - fps / 300));
    g_snprintf (miss_ratio, sizeof miss_ratio, "MISSED by %.0f %%", 100 * (1 - ratio / 20));
    g_print ("\nTargets at 640x480 (fps per CPU second):\n");
    g_print ("- tracking >= 300 fps: %.0f fps, %s\n", fps, fps >= 300 ? "met" : miss_fps);
    if (!std::isnan (ratio))
      g_print ("- >= 20x facedetect: %.1fx, %s\n", ratio, ratio >= 20 ? "met" : miss_ratio);
    if (!std::isnan (r.dl.err)) {
      g_print ("- accuracy at least per-frame dlib's: %.2f %% vs %.2f %% IOD, %s\n", r.ft.err,
          r.dl.err, r.ft.err <= r.dl.err ? "met" : "MISSED");
      g_print ("- lower jitter than per-frame dlib: %.3f px vs %.3f px, %s\n", r.ft.jitter,
          r.dl.jitter, r.ft.jitter < r.dl.jitter ? "met" : "MISSED");
    }
  }
  g_strfreev (sizes);
  vp_cv_shape_model_unref (model);
  vp_test_image_free (astro);
  g_free (reg);
  return 0;
}
