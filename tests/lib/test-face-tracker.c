/* Tests of lib/face/vp-tracker (and the OpenCV/dlib bridge under it) on
 * sequences rendered from a real portrait with known motion: exact ground
 * truth (tests/lib/vp-test-face.h). Light mode (VP_TEST_LIGHT=1, automatic
 * under valgrind): 320×240 frames and shorter sequences. */
#include <math.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>

#include "core/vp-error.h"
#include "cv/vp-cv-landmarks.h"
#include "cv/vp-cv-track.h"
#include "face/vp-layout.h"
#include "face/vp-tracker.h"
#include "vp-test-face.h"

#define GST_ROUND_UP_4_(n) (((n) + 3) & ~3)

/* The scene: the portrait at scale s0 centred in a W×H frame. */
typedef struct {
  gint   width, height;
  double s0;
  double face[2];        /* source point at the frame centre */
  double src68[136];     /* landmarks of the portrait, source coordinates */
  double iod;            /* in frame pixels at s0 */
  guint  frames;         /* sequence length */
} Scene;

static VpCvShapeModel *model;    /* the predictor, loaded once and shared by every tracker */
static VpTestImage *astro;
static Scene scene;

static VpTracker *
new_tracker (const VpTrackerConfig *cfg_in)
{
  VpTrackerConfig cfg;
  GError *error = NULL;
  VpTracker *t;

  if (cfg_in) {
    cfg = *cfg_in;
  } else {
    vp_tracker_config_init (&cfg);
    cfg.cascade = VP_TEST_CASCADE;
    cfg.predictor = VP_TEST_PREDICTOR;
    cfg.shape_model = model;
  }
  t = vp_tracker_new (&cfg, &error);
  g_assert_no_error (error);
  g_assert_nonnull (t);
  return t;
}

static void
view_of (const VpTestImage *im, VpCvView *v)
{
  v->data = im->data;
  v->width = im->width;
  v->height = im->height;
  v->stride = im->stride;
  v->pixels = VP_CV_PIXELS_RGB;
}

/* The reference placement: scale s0 about the face, at the frame centre,
 * turned by rot and moved by (dx, dy), scaled by ds. */
static void
place (VpTestMotion *mo, double ds, double rot, double dx, double dy)
{
  vp_test_motion_init (mo);
  vp_test_motion_similarity (mo, scene.s0 * ds, rot, scene.face[0], scene.face[1],
      0.5 * scene.width + dx, 0.5 * scene.height + dy);
}

static void
scene_init (void)
{
  gboolean light = vp_test_light ();
  g_autoptr (VpTracker) t = NULL;
  g_autoptr (VpTestImage) im = NULL;
  VpTestMotion mo;
  VpTrackResult res;
  VpCvView v;
  GError *error = NULL;
  double inv[6], pts[136];

  astro = vp_test_image_load_png (VP_TEST_ASTRONAUT);
  g_assert_nonnull (astro);
  model = vp_cv_shape_model_load (VP_TEST_PREDICTOR, &error);
  g_assert_no_error (error);
  scene.width = light ? 320 : 640;
  scene.height = light ? 240 : 480;
  scene.s0 = light ? 0.6 : 1.0;
  scene.frames = light ? 24 : 60;
  /* the astronaut's face is round (224, 140) of the 512² portrait */
  scene.face[0] = 224;
  scene.face[1] = 140;

  /* the landmarks, found once by the tracker's own detector and predictor
   * on the portrait in its reference placement */
  t = new_tracker (NULL);
  im = vp_test_image_new (scene.width, scene.height, 0);
  place (&mo, 1, 0, 0, 0);
  vp_test_render (astro, &mo, 1, im);
  view_of (im, &v);
  g_assert_true (vp_tracker_process (t, &v, &res, &error));
  g_assert_no_error (error);
  g_assert_true (res.flags & VP_TRACK_FOUND);
  g_assert_cmpuint (res.n_points, ==, 68);
  memcpy (pts, res.image_points, sizeof pts);
  /* back to the portrait's coordinates */
  {
    double m[6] = { mo.m[0], mo.m[1], mo.m[2], mo.m[3], mo.m[4], mo.m[5] };

    g_assert_true (vp_affine_invert (m, inv));
    vp_affine_apply (inv, pts, 68, scene.src68);
  }
  scene.iod = vp_test_iod (pts);
  g_test_message ("scene %d×%d, inter-ocular distance %.1f px", scene.width, scene.height,
      scene.iod);
}

/* ---- running sequences ------------------------------------------------------- */

typedef struct {
  double mean_err;       /* mean over frames of the mean point error, px */
  double max_frame_err;  /* worst frame's mean point error, px */
  double max_rot_err;    /* degrees, rigid only */
  double max_scale_err;  /* relative, rigid only */
  guint  found;
} SeqStats;

typedef void (*MotionFunc) (guint t, guint T, VpTestMotion *mo, double *disp, VpTestField *f,
                            double *rot, double *scale);

/* Runs T frames of a motion; compares image points with the truth. */
static void
run_sequence (MotionFunc motion, guint T, double noise, SeqStats *st)
{
  g_autoptr (VpTracker) t = new_tracker (NULL);
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (GRand) rand = g_rand_new_with_seed (7);
  double truth[136], disp[136], rot0 = 0, scale0 = 1, sum = 0, perpt[68] = { 0 };
  VpTestField field;

  memset (st, 0, sizeof (*st));
  for (guint k = 0; k < T; k++) {
    VpTestMotion mo;
    VpTrackResult res;
    VpCvView v;
    GError *error = NULL;
    double rot = 0, scale = 1, err;
    gboolean have_field = FALSE;

    memset (disp, 0, sizeof disp);
    memset (&field, 0, sizeof field);
    motion (k, T, &mo, disp, &field, &rot, &scale);
    have_field = field.grid != NULL;
    mo.field = have_field ? &field : NULL;
    vp_test_motion_forward (&mo, scene.src68, disp, 68, truth);
    vp_test_render (astro, &mo, 1, im);
    if (noise > 0)
      vp_test_add_noise (im, noise, rand);
    view_of (im, &v);
    g_assert_true (vp_tracker_process (t, &v, &res, &error));
    g_assert_no_error (error);
    if (have_field)
      vp_test_field_clear (&field);
    if (!(res.flags & VP_TRACK_FOUND))
      continue;
    st->found++;
    err = vp_test_mean_error (res.image_points, truth, 68);
    for (guint i = 0; i < 68; i++)
      perpt[i] += hypot (res.image_points[2 * i] - truth[2 * i], res.image_points[2 * i + 1] - truth[2 * i + 1]);
    if (g_getenv ("VP_TEST_DEBUG")) {
      double worst = 0; guint wi = 0;
      for (guint i = 0; i < 68; i++) {
        double e = hypot (res.image_points[2*i] - truth[2*i], res.image_points[2*i+1] - truth[2*i+1]);
        if (e > worst) { worst = e; wi = i; }
      }
      g_printerr ("frame %u flags %x conf %.2f err %.3f worst %u %.2f\n", k, res.flags, res.confidence, err, wi, worst);
      if (g_getenv ("T_DEBUG")) { guint pi = atoi (g_getenv ("T_DEBUG")); g_printerr ("  truth (%.2f %.2f)\n", truth[2*pi], truth[2*pi+1]); }
    }
    sum += err;
    if (g_getenv ("VP_TEST_DUMP") && (k % 10 == 0)) {
      const gint Z = 4, CW = 160, CH = 120;
      cairo_surface_t *cs = cairo_image_surface_create (CAIRO_FORMAT_RGB24, CW * Z, CH * Z);
      guint8 *px = cairo_image_surface_get_data (cs);
      gint cst = cairo_image_surface_get_stride (cs);
      gint ox = (gint) truth[2 * 30] - CW / 2, oy = (gint) truth[2 * 30 + 1] - CH / 2;
      cairo_t *cr;
      char name[256];
      for (gint yy = 0; yy < CH * Z; yy++)
        for (gint xx = 0; xx < CW * Z; xx++) {
          gint sx = CLAMP (ox + xx / Z, 0, im->width - 1), sy = CLAMP (oy + yy / Z, 0, im->height - 1);
          const guint8 *q = im->data + sy * im->stride + 3 * sx;
          *(guint32 *) (px + yy * cst + 4 * xx) = (q[0] << 16) | (q[1] << 8) | q[2];
        }
      cairo_surface_mark_dirty (cs);
      cr = cairo_create (cs);
      for (guint i = 0; i < 68; i++) {
        cairo_set_source_rgb (cr, 0, 1, 0);
        cairo_arc (cr, Z * (truth[2*i] - ox + 0.5), Z * (truth[2*i+1] - oy + 0.5), 2.5, 0, 2 * G_PI);
        cairo_fill (cr);
        cairo_set_source_rgb (cr, 1, 0, 0);
        cairo_arc (cr, Z * (res.image_points[2*i] - ox + 0.5), Z * (res.image_points[2*i+1] - oy + 0.5), 1.8, 0, 2 * G_PI);
        cairo_fill (cr);
      }
      cairo_destroy (cr);
      g_snprintf (name, sizeof name, "%s/f%03u.png", g_getenv ("VP_TEST_DUMP"), k);
      cairo_surface_write_to_png (cs, name);
      cairo_surface_destroy (cs);
    }
    st->max_frame_err = MAX (st->max_frame_err, err);
    if (k == 0) {
      rot0 = res.pose.rotation;
      scale0 = res.pose.scale;
    } else {
      double re = fabs (remainder (res.pose.rotation - rot0 - rot, 2 * G_PI)) * 180 / G_PI;
      double se = fabs (res.pose.scale / scale0 / scale - 1);

      st->max_rot_err = MAX (st->max_rot_err, re);
      st->max_scale_err = MAX (st->max_scale_err, se);
    }
  }
  st->mean_err = st->found ? sum / st->found : INFINITY;
  if (g_getenv ("VP_TEST_PERPOINT")) {
    for (guint i = 0; i < 68; i++)
      g_printerr ("%2u:%5.2f%s", i, perpt[i] / MAX (st->found, 1), i % 10 == 9 ? "\n" : " ");
    g_printerr ("\n");
  }
}

/* ---- motions ----------------------------------------------------------------- */

static void
motion_rigid (guint t, guint T, VpTestMotion *mo, double *disp, VpTestField *f, double *rot,
    double *scale)
{
  double ph = (double) t / (T - 1), amp = 0.05 * scene.width;

  *rot = 8 * G_PI / 180 * sin (2 * G_PI * ph);
  *scale = 1 + 0.1 * sin (2 * G_PI * ph + 1.0) - 0.1 * sin (1.0);
  place (mo, *scale, *rot, amp * sin (2 * G_PI * ph), 0.5 * amp * sin (4 * G_PI * ph));
}

static void
motion_turn (guint t, guint T, VpTestMotion *mo, double *disp, VpTestField *f, double *rot,
    double *scale)
{
  double ph = (double) t / (T - 1);

  place (mo, 1, 0, 0.02 * scene.width * sin (2 * G_PI * ph), 0);
  mo->yaw = 8 * G_PI / 180 * sin (2 * G_PI * ph);
  mo->yaw_centre[0] = scene.face[0];
  mo->yaw_centre[1] = scene.face[1];
  mo->focal = 4 * 512;
}

static void
motion_expression (guint t, guint T, VpTestMotion *mo, double *disp, VpTestField *f,
    double *rot, double *scale)
{
  double ph = (double) t / (T - 1);
  double open = 0.5 - 0.5 * cos (2 * G_PI * ph), raise = 0.5 - 0.5 * cos (4 * G_PI * ph);
  double iod_src = vp_test_iod (scene.src68), ctrl[2 * VP_TEST_MAX_CTRL], cd[2 * VP_TEST_MAX_CTRL];
  guint n;

  place (mo, 1, 3 * G_PI / 180 * sin (2 * G_PI * ph), 0.02 * scene.width * sin (2 * G_PI * ph),
      0);
  n = vp_test_expression (scene.src68, open, raise, ctrl, cd);
  memcpy (disp, cd, sizeof (double) * 136);
  g_assert_true (vp_test_field_init (f, ctrl, cd, n, scene.face, 2.2 * iod_src, 3));
}

/* ---- tests ------------------------------------------------------------------- */

static void
test_rigid (void)
{
  SeqStats st;

  run_sequence (motion_rigid, scene.frames, 1.0, &st);
  g_test_message ("rigid (±%.0f px, ±8°, ±10%% scale), %u frames: mean error %.2f px = %.2f%% IOD "
      "(worst frame %.2f%%), pose: rotation within %.3f°, scale within %.3f%%",
      0.05 * scene.width, scene.frames, st.mean_err, 100 * st.mean_err / scene.iod,
      100 * st.max_frame_err / scene.iod, st.max_rot_err, 100 * st.max_scale_err);
  g_assert_cmpuint (st.found, ==, scene.frames);
  g_assert_cmpfloat (st.mean_err / scene.iod, <, 0.02);
  g_assert_cmpfloat (st.max_rot_err, <, 1.0);
  g_assert_cmpfloat (st.max_scale_err, <, 0.01);
}

static void
test_head_turn (void)
{
  SeqStats st;

  run_sequence (motion_turn, scene.frames, 1.0, &st);
  g_test_message ("head turn (±8° yaw), %u frames: mean error %.2f px = %.2f%% IOD (worst frame "
      "%.2f%%)", scene.frames, st.mean_err, 100 * st.mean_err / scene.iod,
      100 * st.max_frame_err / scene.iod);
  g_assert_cmpuint (st.found, ==, scene.frames);
  g_assert_cmpfloat (st.mean_err / scene.iod, <, 0.02);
}

static void
test_expression (void)
{
  SeqStats st;

  run_sequence (motion_expression, scene.frames, 1.0, &st);
  g_test_message ("mouth opening + brow raising, %u frames: mean error %.2f px = %.2f%% IOD "
      "(worst frame %.2f%%)", scene.frames, st.mean_err, 100 * st.mean_err / scene.iod,
      100 * st.max_frame_err / scene.iod);
  g_assert_cmpuint (st.found, ==, scene.frames);
  g_assert_cmpfloat (st.mean_err / scene.iod, <, 0.02);
}

/* Runs one frame through t; returns the result (asserting success). */
static void
process (VpTracker *t, const VpTestImage *im, VpCvPixels pixels, VpTrackResult *res)
{
  VpCvView v;
  GError *error = NULL;

  view_of (im, &v);
  v.pixels = pixels;
  g_assert_true (vp_tracker_process (t, &v, res, &error));
  g_assert_no_error (error);
}

static void
test_static_jitter (void)
{
  g_autoptr (VpTracker) t = new_tracker (NULL);
  g_autoptr (VpTestImage) clean = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (GRand) rand = g_rand_new_with_seed (11);
  const guint T = vp_test_light () ? 16 : 40;
  double s1[136] = { 0 }, s2[136] = { 0 }, jitter = 0, worst = 0;
  VpTestMotion mo;

  place (&mo, 1, 0, 0, 0);
  vp_test_render (astro, &mo, 1, clean);
  for (guint k = 0; k < T; k++) {
    VpTrackResult res;

    memcpy (im->data, clean->data, (gsize) im->stride * im->height);
    /* camera noise: 2 grey levels */
    vp_test_add_noise (im, 2.0, rand);
    process (t, im, VP_CV_PIXELS_RGB, &res);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    for (guint i = 0; i < 136; i++) {
      s1[i] += res.image_points[i];
      s2[i] += res.image_points[i] * res.image_points[i];
    }
  }
  for (guint i = 0; i < 68; i++) {
    double vx = s2[2 * i] / T - (s1[2 * i] / T) * (s1[2 * i] / T);
    double vy = s2[2 * i + 1] / T - (s1[2 * i + 1] / T) * (s1[2 * i + 1] / T);
    double sd = sqrt (MAX (0.5 * (vx + vy), 0));

    jitter += sd * sd;
    worst = MAX (worst, sd);
  }
  jitter = sqrt (jitter / 68);
  g_test_message ("static face, noise σ = 2, %u frames: jitter %.3f px RMS standard deviation "
      "(worst point %.3f px)", T, jitter, worst);
  g_assert_cmpfloat (jitter, <, 0.2);
}

/* Frames with the face, then blank ones, then the face again elsewhere. */
/* (run in the scene as it is; the tracker's zoom at the end in *zoom) */
static void
recovery_run (gint *zoom)
{
  g_autoptr (VpTracker) t = new_tracker (NULL);
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  const guint before = vp_test_light () ? 5 : 10, blank = 10, after = vp_test_light () ? 6 : 10;
  guint recovered_at = G_MAXUINT;
  double err_after = 0;

  for (guint k = 0; k < before + blank + after; k++) {
    VpTestMotion mo;
    VpTrackResult res;
    double truth[136];
    gboolean face = k < before || k >= before + blank;
    double dx = k < before ? 0 : 0.08 * scene.width;

    place (&mo, k < before ? 1.0 : 0.95, k < before ? 0 : 0.05, dx, 0.02 * scene.height);
    if (face)
      vp_test_render (astro, &mo, 1, im);
    else
      vp_test_image_fill (im, 100);
    process (t, im, VP_CV_PIXELS_RGB, &res);
    if (!face) {
      g_assert_false (res.flags & VP_TRACK_FOUND);
      g_assert_cmpfloat (res.confidence, ==, 0.0);
      continue;
    }
    if (k < before) {
      /* tracked before the face goes */
      g_assert_true (res.flags & VP_TRACK_FOUND);
      continue;
    }
    if (recovered_at == G_MAXUINT && (res.flags & VP_TRACK_FOUND))
      recovered_at = k - before - blank;
    if (recovered_at == G_MAXUINT)
      continue;
    /* once back, it stays found and on the face */
    g_assert_true (res.flags & VP_TRACK_FOUND);
    vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth);
    err_after = MAX (err_after, vp_test_mean_error (res.image_points, truth, 68));
  }
  g_test_message ("after %u blank frames: face found again on frame %u of its return, then "
      "error at most %.2f%% IOD", blank, recovered_at, 100 * err_after / scene.iod);
  g_assert_cmpuint (recovered_at, <=, 2);
  g_assert_cmpfloat (err_after / scene.iod, <, 0.05);
  *zoom = vp_tracker_zoom (t);
}

static void
test_recovery (void)
{
  gint zoom;

  recovery_run (&zoom);
}

/* No face, one face, two faces in one frame. */
static void
test_face_count (void)
{
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (GRand) rand = g_rand_new_with_seed (3);
  VpTestMotion two[2];
  VpTrackResult res;
  VpTrackerConfig cfg;
  double truth[2][136];

  /* zero: noise and a blank frame */
  {
    g_autoptr (VpTracker) t = new_tracker (NULL);

    vp_test_image_fill (im, 128);
    vp_test_add_noise (im, 30, rand);
    for (guint k = 0; k < 3; k++) {
      process (t, im, VP_CV_PIXELS_RGB, &res);
      g_assert_false (res.flags & VP_TRACK_FOUND);
      g_assert_cmpint (res.n_faces, ==, 0);
    }
  }
  /* two: side by side, the left one larger */
  vp_test_motion_init (&two[0]);
  vp_test_motion_init (&two[1]);
  vp_test_motion_similarity (&two[0], 0.6 * scene.s0, 0, scene.face[0], scene.face[1],
      0.27 * scene.width, 0.5 * scene.height);
  vp_test_motion_similarity (&two[1], 0.5 * scene.s0, 0, scene.face[0], scene.face[1],
      0.73 * scene.width, 0.5 * scene.height);
  /* each copy only inside its half */
  vp_test_render (astro, two, 1, im);
  {
    g_autoptr (VpTestImage) right = vp_test_image_new (scene.width, scene.height, 0);

    vp_test_render (astro, two + 1, 1, right);
    for (gint y = 0; y < im->height; y++)
      memcpy (im->data + (gsize) y * im->stride + 3 * (im->width / 2),
          right->data + (gsize) y * right->stride + 3 * (right->width / 2),
          3 * (gsize) (im->width - im->width / 2));
  }
  vp_test_motion_forward (&two[0], scene.src68, NULL, 68, truth[0]);
  vp_test_motion_forward (&two[1], scene.src68, NULL, 68, truth[1]);
  for (gint which = -1; which <= 2; which++) {
    g_autoptr (VpTracker) t = NULL;
    double e0, e1;

    vp_tracker_config_init (&cfg);
    cfg.cascade = VP_TEST_CASCADE;
    cfg.shape_model = model;
    cfg.face_index = which;
    cfg.min_face_size = 20;
    t = new_tracker (&cfg);
    for (guint k = 0; k < 3; k++)
      process (t, im, VP_CV_PIXELS_RGB, &res);
    if (which == 2) {
      /* there is no third face */
      g_assert_false (res.flags & VP_TRACK_FOUND);
      continue;
    }
    g_assert_true (res.flags & VP_TRACK_FOUND);
    e0 = vp_test_mean_error (res.image_points, truth[0], 68);
    e1 = vp_test_mean_error (res.image_points, truth[1], 68);
    g_test_message ("two faces, face-index %d: errors to the left/right face %.1f / %.1f px",
        which, e0, e1);
    /* the largest (-1) and the first from the left (0) is the left one */
    if (which <= 0)
      g_assert_cmpfloat (e0, <, 0.1 * vp_test_iod (truth[0]));
    else
      g_assert_cmpfloat (e1, <, 0.1 * vp_test_iod (truth[1]));
  }
}

/* Copies RGB into a frame of another layout with the given row stride. */
static guint8 *
convert (const VpTestImage *im, VpCvPixels pixels, gint stride)
{
  guint8 *out = g_malloc0 ((gsize) stride * im->height);

  for (gint y = 0; y < im->height; y++) {
    for (gint x = 0; x < im->width; x++) {
      const guint8 *p = im->data + (gsize) y * im->stride + 3 * x;
      guint8 *q = out + (gsize) y * stride;

      switch (pixels) {
        case VP_CV_PIXELS_GRAY8:
          q[x] = (guint8) ((p[0] * 4899 + p[1] * 9617 + p[2] * 1868 + 8192) >> 14);
          break;
        case VP_CV_PIXELS_RGB:
          memcpy (q + 3 * x, p, 3);
          break;
        case VP_CV_PIXELS_BGRX:
          q[4 * x] = p[2];
          q[4 * x + 1] = p[1];
          q[4 * x + 2] = p[0];
          q[4 * x + 3] = 255;
          break;
        case VP_CV_PIXELS_XRGB:
          q[4 * x] = 255;
          memcpy (q + 4 * x + 1, p, 3);
          break;
        default:
          g_assert_not_reached ();
      }
    }
  }
  return out;
}

/* Odd widths (GStreamer pads the rows) track exactly like packed rows, and
 * like an even width showing the same scene. */
static void
test_strides (void)
{
  const guint T = vp_test_light () ? 8 : 20;
  const gint w_odd = scene.width - 1 + (scene.width % 2 == 0 ? 0 : 1);
  VpTrackResult res;
  double max_packed = 0, max_even = 0;
  g_autofree double *prev = g_new (double, 136 * T);
  VpTracker *ts[3];

  for (guint k = 0; k < 3; k++)
    ts[k] = new_tracker (NULL);
  for (guint f = 0; f < T; f++) {
    g_autoptr (VpTestImage) even = vp_test_image_new (w_odd + 1, scene.height, 0);
    g_autoptr (VpTestImage) odd = vp_test_image_new (w_odd, scene.height, 0);
    g_autoptr (VpTestImage) padded = vp_test_image_new (w_odd, scene.height,
        GST_ROUND_UP_4_ (3 * w_odd));
    VpTestMotion mo;
    double pts[3][136];
    VpTestImage *frames[3] = { odd, padded, even };

    motion_rigid (f, T, &mo, NULL, NULL, &(double) { 0 }, &(double) { 0 });
    vp_test_render (astro, &mo, 1, even);
    for (gint y = 0; y < scene.height; y++) {
      memcpy (odd->data + (gsize) y * odd->stride, even->data + (gsize) y * even->stride, 3 * w_odd);
      memcpy (padded->data + (gsize) y * padded->stride, even->data + (gsize) y * even->stride,
          3 * w_odd);
      /* garbage in the padding must not matter */
      memset (padded->data + (gsize) y * padded->stride + 3 * w_odd, 0xa5,
          padded->stride - 3 * w_odd);
    }
    g_assert_cmpint (padded->stride, !=, 3 * w_odd);
    for (guint k = 0; k < 3; k++) {
      process (ts[k], frames[k], VP_CV_PIXELS_RGB, &res);
      g_assert_true (res.flags & VP_TRACK_FOUND);
      memcpy (pts[k], res.image_points, sizeof pts[k]);
    }
    for (guint i = 0; i < 136; i++) {
      max_packed = MAX (max_packed, fabs (pts[1][i] - pts[0][i]));
      max_even = MAX (max_even, fabs (pts[2][i] - pts[0][i]));
    }
  }
  for (guint k = 0; k < 3; k++)
    vp_tracker_free (ts[k]);
  g_test_message ("width %d: padded rows (stride %d) vs packed: max difference %.2g px; "
      "vs width %d: %.2g px", w_odd, GST_ROUND_UP_4_ (3 * w_odd), max_packed, w_odd + 1,
      max_even);
  g_assert_cmpfloat (max_packed, ==, 0.0);
  g_assert_cmpfloat (max_even, <, 0.01);
}

/* Every pixel layout gives the same grey frame, hence the same points. */
static void
test_pixel_layouts (void)
{
  static const VpCvPixels layouts[] = { VP_CV_PIXELS_RGB, VP_CV_PIXELS_BGRX, VP_CV_PIXELS_XRGB,
                                        VP_CV_PIXELS_GRAY8 };
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  double ref[136], worst = 0;
  VpTestMotion mo;

  place (&mo, 1, 0.05, 3, 2);
  vp_test_render (astro, &mo, 1, im);
  for (gsize l = 0; l < G_N_ELEMENTS (layouts); l++) {
    g_autoptr (VpTracker) t = new_tracker (NULL);
    gint bpp = layouts[l] == VP_CV_PIXELS_GRAY8 ? 1 : layouts[l] == VP_CV_PIXELS_RGB ? 3 : 4;
    gint stride = GST_ROUND_UP_4_ (bpp * scene.width) + 4;
    g_autofree guint8 *data = convert (im, layouts[l], stride);
    VpCvView v = { data, scene.width, scene.height, stride, layouts[l] };
    VpTrackResult res;
    GError *error = NULL;

    g_assert_true (vp_tracker_process (t, &v, &res, &error));
    g_assert_no_error (error);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    if (l == 0)
      memcpy (ref, res.image_points, sizeof ref);
    for (guint i = 0; i < 136; i++) {
      double d = fabs (res.image_points[i] - ref[i]);

      /* RGB and BGRx go through the same conversion: the same grey */
      if (layouts[l] == VP_CV_PIXELS_BGRX)
        g_assert_cmpfloat (d, ==, 0.0);
      worst = MAX (worst, d);
    }
  }
  /* xRGB and GRAY8 may round a grey level differently here and there */
  g_test_message ("RGB, BGRx, xRGB, GRAY8: points differ by at most %.2g px", worst);
  g_assert_cmpfloat (worst, <, 0.25);
}

/* A new frame size starts again. */
static void
test_resize (void)
{
  g_autoptr (VpTracker) t = new_tracker (NULL);
  g_autoptr (VpTestImage) a = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (VpTestImage) b = vp_test_image_new (scene.width / 2 * 2 + 38, scene.height + 20, 0);
  VpTestMotion mo;
  VpTrackResult res;
  double truth[136];

  place (&mo, 1, 0, 0, 0);
  vp_test_render (astro, &mo, 1, a);
  process (t, a, VP_CV_PIXELS_RGB, &res);
  process (t, a, VP_CV_PIXELS_RGB, &res);
  g_assert_true (res.flags & VP_TRACK_TRACKED);
  vp_test_motion_similarity (&mo, scene.s0 * 0.9, 0, scene.face[0], scene.face[1],
      0.5 * b->width + 10, 0.5 * b->height);
  vp_test_render (astro, &mo, 1, b);
  process (t, b, VP_CV_PIXELS_RGB, &res);
  g_assert_true (res.flags & VP_TRACK_FOUND);
  g_assert_true (res.flags & VP_TRACK_DETECTED);
  vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth);
  g_assert_cmpfloat (vp_test_mean_error (res.image_points, truth, 68), <, 0.05 * scene.iod);
}

/* A loaded predictor is shared: trackers hold their own reference (the
 * caller may drop its own at once), and give the same points as a tracker
 * that loads the file itself. */
static void
test_shared_model (void)
{
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (VpTracker) by_path = NULL;
  VpTracker *shared[2];
  VpTrackerConfig cfg;
  VpTestMotion mo;
  double truth[136], pts[3][136];

  vp_tracker_config_init (&cfg);
  cfg.cascade = VP_TEST_CASCADE;
  cfg.shape_model = vp_cv_shape_model_ref (model);
  shared[0] = new_tracker (&cfg);
  shared[1] = new_tracker (&cfg);
  vp_cv_shape_model_unref (cfg.shape_model);
  g_assert_cmpstr (vp_cv_shape_model_path (model), ==, VP_TEST_PREDICTOR);
  g_assert_cmpuint (vp_cv_shape_model_n_points (model), ==, 68);
  cfg.shape_model = NULL;
  cfg.predictor = VP_TEST_PREDICTOR;
  by_path = new_tracker (&cfg);

  place (&mo, 0.95, 0.04, 4, -3);
  vp_test_render (astro, &mo, 1, im);
  vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth);
  for (guint k = 0; k < 3; k++) {
    VpTrackResult res;

    process (k < 2 ? shared[k] : by_path, im, VP_CV_PIXELS_RGB, &res);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    memcpy (pts[k], res.image_points, sizeof pts[k]);
    if (k < 2)
      vp_tracker_free (shared[k]);
  }
  for (guint i = 0; i < 136; i++) {
    g_assert_cmpfloat (pts[0][i], ==, pts[1][i]);
    g_assert_cmpfloat (pts[0][i], ==, pts[2][i]);
  }
  g_assert_cmpfloat (vp_test_mean_error (pts[0], truth, 68), <, 0.02 * scene.iod);
}

/* Points for the first frame: all 68 from a file, or a creature's own. */
static void
test_init_points (void)
{
  g_autofree gchar *dir = g_dir_make_tmp ("vp-face-XXXXXX", NULL);
  g_autofree gchar *path = g_build_filename (dir, "points.txt", NULL);
  GString *text = g_string_new ("# x y, pixels\n");
  double truth0[136], *pts;
  guint n;
  GError *error = NULL;
  VpTestMotion mo;
  SeqStats st = { 0 };
  /* custom: 12 points on texture (eye corners, nostrils, brows, mouth corners, chin) */
  static const guint custom_ids[] = { 36, 39, 42, 45, 31, 35, 19, 24, 48, 54, 8, 30 };

  place (&mo, 1, 0, 0, 0);
  vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth0);
  for (guint i = 0; i < 68; i++)
    g_string_append_printf (text, "%.3f %.3f\n", truth0[2 * i], truth0[2 * i + 1]);
  g_assert_true (g_file_set_contents (path, text->str, -1, NULL));
  g_string_free (text, TRUE);
  pts = vp_shape_load_points (path, &n, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (n, ==, 68);
  for (guint i = 0; i < 136; i++)
    g_assert_cmpfloat (fabs (pts[i] - truth0[i]), <, 1e-3);

  for (guint mode = 0; mode < 2; mode++) {
    g_autoptr (VpTracker) t = NULL;
    g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
    VpTrackerConfig cfg;
    double cpts[2 * G_N_ELEMENTS (custom_ids)], sum = 0;
    guint T = vp_test_light () ? 12 : 30, nc = G_N_ELEMENTS (custom_ids);

    vp_tracker_config_init (&cfg);
    cfg.cascade = VP_TEST_CASCADE;
    if (mode == 0) {
      cfg.shape_model = model;
      cfg.init_points = pts;
      cfg.n_init_points = n;
    } else {
      for (guint i = 0; i < nc; i++) {
        cpts[2 * i] = truth0[2 * custom_ids[i]];
        cpts[2 * i + 1] = truth0[2 * custom_ids[i] + 1];
      }
      cfg.init_points = cpts;
      cfg.n_init_points = nc;
      cfg.custom_points = TRUE;
    }
    t = new_tracker (&cfg);
    g_assert_cmpuint (vp_tracker_n_points (t), ==, mode == 0 ? 68 : nc);
    memset (&st, 0, sizeof st);
    for (guint k = 0; k < T; k++) {
      VpTrackResult res;
      double truth[136], tc[2 * G_N_ELEMENTS (custom_ids)];

      motion_rigid (k, T, &mo, NULL, NULL, &(double) { 0 }, &(double) { 0 });
      vp_test_render (astro, &mo, 1, im);
      process (t, im, VP_CV_PIXELS_RGB, &res);
      g_assert_true (res.flags & VP_TRACK_FOUND);
      vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth);
      if (k == 0)
        g_assert_true (res.flags & VP_TRACK_DETECTED);
      if (mode == 0) {
        sum += vp_test_mean_error (res.image_points, truth, 68);
      } else {
        for (guint i = 0; i < nc; i++) {
          tc[2 * i] = truth[2 * custom_ids[i]];
          tc[2 * i + 1] = truth[2 * custom_ids[i] + 1];
        }
        sum += vp_test_mean_error (res.image_points, tc, nc);
      }
    }
    g_test_message ("init-points (%s): mean error %.2f%% IOD over %u rigid frames",
        mode == 0 ? "68 iBUG points" : "12 custom points, no predictor", 100 * sum / T / scene.iod, T);
    g_assert_cmpfloat (sum / T / scene.iod, <, 0.02);
  }
  g_free (pts);
  g_unlink (path);
  g_rmdir (dir);
}

/* A layout subset: its points, its mean shape, a normalised frame. */
static void
test_layout (void)
{
  guint ids[68], n = vp_layout_subset ("paper26", ids);
  g_autoptr (VpTracker) t = NULL;
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  VpTrackerConfig cfg;
  VpTrackResult res, full;
  VpTestMotion mo;
  double cx = 0, cy = 0, r2 = 0;

  vp_tracker_config_init (&cfg);
  cfg.cascade = VP_TEST_CASCADE;
  cfg.shape_model = model;
  cfg.ids = ids;
  cfg.n_ids = n;
  t = new_tracker (&cfg);
  g_assert_cmpuint (vp_tracker_n_points (t), ==, n);
  place (&mo, 1, 0.1, 0, 0);
  vp_test_render (astro, &mo, 1, im);
  process (t, im, VP_CV_PIXELS_RGB, &res);
  g_assert_true (res.flags & VP_TRACK_FOUND);
  g_assert_cmpuint (res.n_points, ==, n);
  for (guint i = 0; i < n; i++) {
    cx += res.points[2 * i];
    cy += res.points[2 * i + 1];
    r2 += res.points[2 * i] * res.points[2 * i] + res.points[2 * i + 1] * res.points[2 * i + 1];
  }
  g_assert_cmpfloat (fabs (cx / n), <, 1e-9);
  g_assert_cmpfloat (fabs (cy / n), <, 1e-9);
  g_assert_cmpfloat (fabs (sqrt (r2 / n) - 1), <, 1e-9);
  /* the same image points as the full layout's */
  {
    g_autoptr (VpTracker) tf = new_tracker (NULL);

    process (tf, im, VP_CV_PIXELS_RGB, &full);
    for (guint i = 0; i < n; i++) {
      g_assert_cmpfloat (fabs (res.image_points[2 * i] - full.image_points[2 * ids[i]]), <, 1e-6);
      g_assert_cmpfloat (fabs (res.image_points[2 * i + 1] - full.image_points[2 * ids[i] + 1]), <,
          1e-6);
    }
  }
  /* rotation: the portrait tilts a little; the placement adds 0.1 rad */
  g_assert_cmpfloat (fabs (res.pose.rotation - full.pose.rotation), <, 0.05);
}

static void
test_errors (void)
{
  VpTrackerConfig cfg;
  GError *error = NULL;
  guint ids[2] = { 3, 99 };

  vp_tracker_config_init (&cfg);
  cfg.cascade = "/nonexistent/cascade.xml";
  cfg.predictor = VP_TEST_PREDICTOR;
  g_assert_null (vp_tracker_new (&cfg, &error));
  g_assert_nonnull (error);
  g_assert_nonnull (strstr (error->message, "/nonexistent/cascade.xml"));
  g_clear_error (&error);

  cfg.cascade = VP_TEST_CASCADE;
  cfg.predictor = VP_TEST_CASCADE;   /* not a predictor */
  g_assert_null (vp_tracker_new (&cfg, &error));
  g_assert_nonnull (error);
  g_test_message ("wrong predictor file: %s", error->message);
  g_clear_error (&error);

  cfg.predictor = NULL;
  g_assert_null (vp_tracker_new (&cfg, &error));
  g_assert_nonnull (strstr (error->message, "init-points"));
  g_clear_error (&error);

  cfg.shape_model = model;
  cfg.ids = ids;
  cfg.n_ids = 2;
  g_assert_null (vp_tracker_new (&cfg, &error));
  g_assert_nonnull (error);
  g_clear_error (&error);

  /* a frame that is not one */
  {
    g_autoptr (VpTracker) t = new_tracker (NULL);
    guint8 px[16] = { 0 };
    VpCvView v = { px, 4, 4, 2, VP_CV_PIXELS_RGB };
    VpTrackResult res;

    g_assert_false (vp_tracker_process (t, &v, &res, &error));
    g_assert_nonnull (error);
    g_clear_error (&error);
  }
}

/* Strong mouth articulation (a talking face opening its mouth by up to a
 * third of the inter-ocular distance, twice): the tracked lip opening must
 * follow the true one with its amplitude, not damped by springs and
 * predictor towards the rest shape. Amplitude: the regression slope of the
 * tracked opening on the true one (1 = undamped). */
static double
opening (const double *p, const guint (*pairs)[2], guint n)
{
  double o = 0;

  for (guint k = 0; k < n; k++)
    o += hypot (p[2 * pairs[k][1]] - p[2 * pairs[k][0]], p[2 * pairs[k][1] + 1] - p[2 * pairs[k][0] + 1]);
  return o / n;
}

static void
motion_talk (guint t, guint T, VpTestMotion *mo, double *disp, VpTestField *f, double *rot,
    double *scale)
{
  double ph = (double) t / (T - 1);
  double open = 1.5 * (0.5 - 0.5 * cos (4 * G_PI * ph));
  double iod_src = vp_test_iod (scene.src68), ctrl[2 * VP_TEST_MAX_CTRL], cd[2 * VP_TEST_MAX_CTRL];
  guint n;

  place (mo, 1, 2 * G_PI / 180 * sin (2 * G_PI * ph), 0.02 * scene.width * sin (2 * G_PI * ph), 0);
  n = vp_test_expression (scene.src68, open, 0, ctrl, cd);
  memcpy (disp, cd, sizeof (double) * 136);
  g_assert_true (vp_test_field_init (f, ctrl, cd, n, scene.face, 2.2 * iod_src, 3));
}

/* Tracks the talking sequence (T frames) in the current scene; the tracked
 * amplitude of the inner lips', outer lips' and chin's opening (regression
 * slope on the truth) in slope, and the mean landmark error (% of the IOD)
 * in err if not NULL. */
static void
track_talking (VpTracker *t, guint T, double slope[3], double *err, double bias[2])
{
  static const guint inner[][2] = { { 61, 67 }, { 62, 66 }, { 63, 65 } };
  static const guint outer[][2] = { { 50, 58 }, { 51, 57 }, { 52, 56 } };
  static const guint jaw[][2] = { { 33, 8 }, { 33, 7 }, { 33, 9 } };
  static const struct { const char *name; const guint (*pairs)[2]; } parts[] = {
    { "inner lips", inner }, { "outer lips", outer }, { "chin", jaw } };
  g_autoptr (VpTestImage) im = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (GRand) rand = g_rand_new_with_seed (5);
  double sg[3] = { 0 }, so[3] = { 0 }, sgg[3] = { 0 }, sgo[3] = { 0 }, se = 0, sb[2] = { 0 };

  for (guint k = 0; k < T; k++) {
    VpTestMotion mo;
    VpTestField field;
    VpTrackResult res;
    double truth[136], disp[136], rot, scale;

    memset (&field, 0, sizeof field);
    motion_talk (k, T, &mo, disp, &field, &rot, &scale);
    mo.field = &field;
    vp_test_motion_forward (&mo, scene.src68, disp, 68, truth);
    vp_test_render (astro, &mo, 1, im);
    vp_test_add_noise (im, 1.0, rand);
    process (t, im, VP_CV_PIXELS_RGB, &res);
    vp_test_field_clear (&field);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    for (guint p = 0; p < 3; p++) {
      double g = opening (truth, parts[p].pairs, 3), o = opening (res.image_points, parts[p].pairs, 3);

      sg[p] += g;
      so[p] += o;
      sgg[p] += g * g;
      sgo[p] += g * o;
    }
    for (guint i = 0; i < 68; i++) {
      se += hypot (res.image_points[2 * i] - truth[2 * i],
          res.image_points[2 * i + 1] - truth[2 * i + 1]) / 68;
      sb[0] += (res.image_points[2 * i] - truth[2 * i]) / 68;
      sb[1] += (res.image_points[2 * i + 1] - truth[2 * i + 1]) / 68;
    }
  }
  for (guint p = 0; p < 3; p++) {
    double vg = sgg[p] / T - (sg[p] / T) * (sg[p] / T), cgo = sgo[p] / T - (sg[p] / T) * (so[p] / T);

    slope[p] = cgo / vg;
    g_test_message ("talking (mouth opening up to %.0f px), %s: true opening %.1f +- %.1f px, "
        "tracked amplitude %.3f of the true one", 1.5 * 0.228 * scene.iod, parts[p].name,
        sg[p] / T, sqrt (vg), slope[p]);
  }
  if (err)
    *err = 100 * se / T / scene.iod;
  if (bias) {
    bias[0] = sb[0] / T;
    bias[1] = sb[1] / T;
  }
}

static void
test_mouth_amplitude (void)
{
  g_autoptr (VpTracker) t = new_tracker (NULL);
  double slope[3];

  track_talking (t, vp_test_light () ? 40 : 90, slope, NULL, NULL);
  /* Springs with a 2 × 2 covariance per edge: 0.93, 0.92, 0.85 at 640×480.
   * Tracks weighted by direction (across an edge more than along it): 0.91,
   * 0.91, 0.88. Before, springs that follow the last frame (β
   * 0.45, not on the jaw line): 0.91, 0.91, 0.85 (light mode, a 36 px face, tracked at zoom 2:
   * 0.90, 0.94, 0.88; at zoom 1 0.65, 0.82, 1.05). Springs that pull to the
   * rest shape, outliers at 4.5 σ: 0.74, 0.88, 0.88 (zoom 1: 0.48, 0.71,
   * 0.87); outliers at 3 σ: 0.54, 0.85, 0.79 (0.33, 0.62, 0.70). The inner
   * lips' bound fails with the rest-shape springs. */
  {
    const gboolean light = vp_test_light ();

    g_assert_cmpfloat (slope[0], >, light ? 0.80 : 0.85);
    g_assert_cmpfloat (slope[1], >, light ? 0.85 : 0.85);
    g_assert_cmpfloat (slope[2], >, light ? 0.80 : 0.83);
  }
  for (guint p = 0; p < 3; p++)
    g_assert_cmpfloat (slope[p], <, 1.25);
}

/* A face of 30 px between the eyes (the corpus's are 28) is tracked on the
 * frame enlarged twice: a lip is then more than a few pixels of texture,
 * and the tracker's pixel constants (windows, noise, margins) act as at
 * the sizes they were tuned at. Against the same tracker kept at zoom 1 the
 * inner lips' amplitude must rise clearly and the error must not grow. */
static void
test_small_face (void)
{
  const Scene saved = scene;
  const guint T = vp_test_light () ? 30 : 60;
  double slope[2][3], err[2], bias[2][2];

  scene.width = 320;
  scene.height = 240;
  scene.s0 = 0.5;
  scene.iod = saved.iod * scene.s0 / saved.s0;
  for (guint z = 0; z < 2; z++) {
    VpTrackerConfig cfg;
    g_autoptr (VpTracker) t = NULL;

    vp_tracker_config_init (&cfg);
    cfg.cascade = VP_TEST_CASCADE;
    cfg.predictor = VP_TEST_PREDICTOR;
    cfg.shape_model = model;
    cfg.max_zoom = z == 0 ? 1 : 0;
    t = new_tracker (&cfg);
    g_test_message ("a %.0f px face, %s:", scene.iod, z == 0 ? "max-zoom 1" : "default zoom");
    track_talking (t, T, slope[z], &err[z], bias[z]);
    g_assert_cmpint (vp_tracker_zoom (t), ==, (z == 0 ? 1 : 2));
    g_test_message ("  mean error %.2f %% of the IOD; mean offset of all points (%.3f, %.3f) px",
        err[z], bias[z][0], bias[z][1]);
  }
  /* and found again after a loss at the zoom it wants */
  {
    gint zoom;

    recovery_run (&zoom);
    g_assert_cmpint (zoom, ==, 2);
  }
  scene = saved;
  /* the zoomed points are where the unzoomed are, on average: a wrong
   * pixel-centre mapping would move them all by a quarter pixel */
  g_assert_cmpfloat (fabs (bias[1][0] - bias[0][0]), <, 0.1);
  g_assert_cmpfloat (fabs (bias[1][1] - bias[0][1]), <, 0.1);
  g_assert_cmpfloat (slope[1][0], >, slope[0][0] + 0.1);
  g_assert_cmpfloat (slope[1][0], >, 0.7);
  g_assert_cmpfloat (slope[1][1], >, 0.8);
  for (guint p = 0; p < 3; p++)
    g_assert_cmpfloat (slope[1][p], <, 1.25);
  g_assert_cmpfloat (err[1], <, err[0] * 1.1);
  g_assert_cmpfloat (err[1], <, 5.0);
}

/* A face that grows from 30 to 78 px between the eyes and back while being
 * tracked: the zoom follows it (2 → 1 → 2, chosen again at the keyframes its
 * scale brings), and every frame stays accurate. */
static void
test_zoom_follows (void)
{
  const Scene saved = scene;
  const guint T = vp_test_light () ? 40 : 80;
  g_autoptr (VpTracker) t = new_tracker (NULL);
  g_autoptr (VpTestImage) im = NULL;
  double worst = 0;
  gint zooms[3] = { 0 };

  scene.width = 320;
  scene.height = 240;
  scene.s0 = 0.5;
  scene.iod = saved.iod * scene.s0 / saved.s0;
  im = vp_test_image_new (scene.width, scene.height, 0);
  for (guint k = 0; k < T; k++) {
    double ph = (double) k / (T - 1), ds = 1.0 + 1.6 * (0.5 - 0.5 * cos (2 * G_PI * ph));
    double truth[136];
    VpTestMotion mo;
    VpTrackResult res;

    place (&mo, ds, 0, 0, 0);
    vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth);
    vp_test_render (astro, &mo, 1, im);
    process (t, im, VP_CV_PIXELS_RGB, &res);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    worst = MAX (worst, vp_test_mean_error (res.image_points, truth, 68) / (scene.iod * ds));
    if (k == 0)
      zooms[0] = vp_tracker_zoom (t);
    if (k == T / 2)
      zooms[1] = vp_tracker_zoom (t);
    if (k == T - 1)
      zooms[2] = vp_tracker_zoom (t);
  }
  scene = saved;
  g_test_message ("a face growing from 30 to 78 px and back: zoom %d → %d → %d, worst frame "
      "%.2f %% of its IOD", zooms[0], zooms[1], zooms[2], 100 * worst);
  g_assert_cmpint (zooms[0], ==, 2);
  g_assert_cmpint (zooms[1], ==, 1);
  g_assert_cmpint (zooms[2], ==, 2);
  g_assert_cmpfloat (worst, <, 0.02);
}

/* The zoom follows the size of the face, not of the points tracked: init
 * points of the mouth layout alone, on a 60 px face, get the whole face's
 * zoom 1 (taken as the mouth's own size, 3). The face's size is estimated
 * from the mouth's with the mean face's proportions — this portrait's mouth
 * is 30 % larger than the mean's, so on its 30 px face the mouth alone
 * gets zoom 1 where the whole face gets 2: an estimate, documented. */
static void
test_zoom_layout (void)
{
  const Scene saved = scene;
  guint ids[68], n = vp_layout_subset ("mouth", ids);

  {
    g_autoptr (VpTestImage) im = NULL;
    g_autoptr (VpTracker) tf = new_tracker (NULL);
    g_autoptr (VpTracker) tm = NULL;
    double truth[136], init[136];
    VpTrackerConfig cfg;
    VpTrackResult res;
    VpTestMotion mo;

    scene.width = 640;
    scene.height = 480;
    scene.s0 = 1.0;
    scene.iod = saved.iod * scene.s0 / saved.s0;
    im = vp_test_image_new (scene.width, scene.height, 0);
    place (&mo, 1, 0, 0, 0);
    vp_test_motion_forward (&mo, scene.src68, NULL, 68, truth);
    for (guint i = 0; i < n; i++) {
      init[2 * i] = truth[2 * ids[i]];
      init[2 * i + 1] = truth[2 * ids[i] + 1];
    }
    vp_tracker_config_init (&cfg);
    cfg.cascade = VP_TEST_CASCADE;
    cfg.shape_model = model;
    cfg.ids = ids;
    cfg.n_ids = n;
    cfg.init_points = init;
    cfg.n_init_points = n;
    tm = new_tracker (&cfg);
    vp_test_render (astro, &mo, 1, im);
    process (tf, im, VP_CV_PIXELS_RGB, &res);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    process (tm, im, VP_CV_PIXELS_RGB, &res);
    g_assert_true (res.flags & VP_TRACK_FOUND);
    g_test_message ("a %.0f px face: zoom %d with all 68 points, %d with the %u mouth points",
        scene.iod, vp_tracker_zoom (tf), vp_tracker_zoom (tm), n);
    g_assert_cmpint (vp_tracker_zoom (tf), ==, 1);
    g_assert_cmpint (vp_tracker_zoom (tm), ==, vp_tracker_zoom (tf));
  }
  scene = saved;
}

/* The enlarged grey frame: the source pixel centre x lands on zoom·x +
 * (zoom − 1)/2 (a linear ramp is reproduced by the bicubic), and a region
 * converted alone has the whole enlarged frame's pixels — exactly at zoom
 * 2; at zoom 3 OpenCV's single-precision source positions may round a pixel
 * differently by one grey level far from the region's origin. */
static void
zoomed_grey_case (gint W, gint H, const VpCvRect *rois, guint n_rois)
{
  g_autofree guint8 *px = g_new (guint8, W * H);
  g_autoptr (GRand) rand = g_rand_new_with_seed (11);
  VpCvView v = { px, W, H, W, VP_CV_PIXELS_GRAY8 };
  GError *error = NULL;

  for (gint zoom = 2; zoom <= 3; zoom++) {
    VpCvGray *full = vp_cv_gray_new (), *part = vp_cv_gray_new ();
    const guint8 *pf, *pp;
    gint sf, sp, worst = 0;
    guint64 n_diff = 0, n_all = 0;

    /* a ramp (across the first 97 × 61 pixels, then flat) */
    for (gint y = 0; y < H; y++)
      for (gint x = 0; x < W; x++)
        px[y * W + x] = (guint8) (20 + MIN (x, 96) + 2 * MIN (y, 60));
    g_assert_true (vp_cv_gray_set_zoomed (full, &v, zoom, NULL, &error));
    g_assert_no_error (error);
    g_assert_cmpint (vp_cv_gray_width (full), ==, zoom * W);
    g_assert_cmpint (vp_cv_gray_height (full), ==, zoom * H);
    pf = vp_cv_gray_data (full, &sf);
    for (gint Y = 2 * zoom; Y < zoom * (MIN (H, 61) - 2); Y++) {
      for (gint X = 2 * zoom; X < zoom * (MIN (W, 97) - 2); X++) {
        double x = (X - 0.5 * (zoom - 1)) / zoom, y = (Y - 0.5 * (zoom - 1)) / zoom;

        g_assert_cmpfloat (fabs (pf[Y * sf + X] - (20 + x + 2 * y)), <=, 0.51);
      }
    }
    /* texture: regions against the whole */
    for (gint i = 0; i < W * H; i++)
      px[i] = (guint8) g_rand_int_range (rand, 0, 256);
    g_assert_true (vp_cv_gray_set_zoomed (full, &v, zoom, NULL, &error));
    pf = vp_cv_gray_data (full, &sf);
    for (guint r = 0; r < n_rois; r++) {
      const VpCvRect *q = &rois[r];

      g_assert_true (vp_cv_gray_set_zoomed (part, &v, zoom, q, &error));
      g_assert_no_error (error);
      pp = vp_cv_gray_data (part, &sp);
      for (gint Y = MAX (q->y, 0); Y < MIN (q->y + q->height, zoom * H); Y++) {
        for (gint X = MAX (q->x, 0); X < MIN (q->x + q->width, zoom * W); X++) {
          gint d = abs (pp[Y * sp + X] - pf[Y * sf + X]);

          worst = MAX (worst, d);
          n_diff += d != 0;
          n_all++;
        }
      }
    }
    g_test_message ("%d×%d at zoom %d: %" G_GUINT64_FORMAT " of %" G_GUINT64_FORMAT
        " region pixels differ from the whole frame's, by at most %d", W, H, zoom, n_diff, n_all,
        worst);
    g_assert_cmpuint (n_all, >, 0);
    g_assert_cmpint (worst, <=, zoom == 2 ? 0 : 1);
    vp_cv_gray_free (full);
    vp_cv_gray_free (part);
  }
}

static void
test_zoomed_grey (void)
{
  const VpCvRect small[] = { { 10, 7, 40, 30 }, { -5, -9, 30, 22 }, { 150, 90, 200, 200 },
                             { 1, 1, 1, 1 }, { 0, 0, 400, 400 } };
  const VpCvRect large[] = { { 1500, 1000, 300, 300 }, { 1203, 77, 150, 200 },
                             { 37, 1301, 260, 180 }, { 1380, 980, 900, 900 } };

  zoomed_grey_case (97, 61, small, G_N_ELEMENTS (small));
  zoomed_grey_case (700, 500, large, G_N_ELEMENTS (large));
}

static void
test_flow_previous (void)
{
  const double shift[2] = { 2.6, -1.7 };
  g_autoptr (VpTestImage) ia = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (VpTestImage) ib = vp_test_image_new (scene.width, scene.height, 0);
  g_autoptr (VpCvFlow) flow = NULL;
  VpCvGray *ga = vp_cv_gray_new (), *gb = vp_cv_gray_new ();
  VpCvFlowParams fp;
  VpTestMotion mo;
  VpCvView v;
  GError *error = NULL;
  double pa[136], pb[136], x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  float from[136], to_prev[136], to_again[136], to_direct[136], ncc_a[68], ncc_b[68];
  guint8 st_prev[68], st_direct[68];
  double err = 0, agree = 0;
  VpCvRect ra, rb, rc;
  guint used = 0;

  place (&mo, 1, 0, 0, 0);
  vp_test_motion_forward (&mo, scene.src68, NULL, 68, pa);
  vp_test_render (astro, &mo, 1, ia);
  place (&mo, 1, 0, shift[0], shift[1]);
  vp_test_motion_forward (&mo, scene.src68, NULL, 68, pb);
  vp_test_render (astro, &mo, 1, ib);
  view_of (ia, &v);
  g_assert_true (vp_cv_gray_set (ga, &v, &error));
  view_of (ib, &v);
  g_assert_true (vp_cv_gray_set (gb, &v, &error));
  g_assert_no_error (error);
  for (guint i = 0; i < 68; i++) {
    x0 = MIN (x0, pa[2 * i]);
    x1 = MAX (x1, pa[2 * i]);
    y0 = MIN (y0, pa[2 * i + 1]);
    y1 = MAX (y1, pa[2 * i + 1]);
  }
  /* two regions of one size, 16 px apart (the pyramids sample alike) */
  ra.x = (gint) x0 - 40;
  ra.y = (gint) y0 - 40;
  ra.width = (gint) (x1 - x0) + 80;
  ra.height = (gint) (y1 - y0) + 80;
  rb = ra;
  rb.x += 16;
  rb.y -= 16;

  vp_cv_flow_params_init (&fp);
  fp.window = 15;
  fp.levels = 3;
  fp.keep_previous = TRUE;
  flow = vp_cv_flow_new (&fp);
  g_assert_true (vp_cv_flow_set_target (flow, ga, &ra, &error));
  for (guint i = 0; i < 136; i++)
    from[i] = to_prev[i] = to_direct[i] = (float) pa[i];
  /* nothing kept yet */
  g_assert_false (vp_cv_flow_track_previous (flow, 68, from, to_prev, st_prev, NULL, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);

  g_assert_true (vp_cv_flow_set_target (flow, gb, &rb, &error));
  g_assert_true (vp_cv_flow_track_previous (flow, 68, from, to_prev, st_prev, NULL, &error));
  g_assert_no_error (error);
  g_assert_true (vp_cv_flow_last_ncc (flow, 68, ncc_a, &error));
  memcpy (to_again, from, sizeof to_again);
  g_assert_true (vp_cv_flow_track_previous (flow, 68, from, to_again, st_prev, ncc_b, &error));
  g_assert_no_error (error);
  /* the same track, and the same correlations asked for afterwards or with it */
  g_assert_cmpmem (to_again, sizeof to_again, to_prev, sizeof to_prev);
  g_assert_cmpmem (ncc_a, sizeof ncc_a, ncc_b, sizeof ncc_b);
  g_assert_true (vp_cv_flow_track (flow, ga, NULL, 68, from, to_direct, st_direct, ncc_a,
          &error));
  g_assert_no_error (error);
  for (guint i = 0; i < 68; i++) {
    if (!st_prev[i] || !st_direct[i])
      continue;
    err += hypot (to_prev[2 * i] - pb[2 * i], to_prev[2 * i + 1] - pb[2 * i + 1]);
    agree = MAX (agree, hypot (to_prev[2 * i] - to_direct[2 * i],
            to_prev[2 * i + 1] - to_direct[2 * i + 1]));
    g_assert_cmpfloat (fabs (ncc_a[i] - ncc_b[i]), <, 0.02);
    used++;
  }
  err /= MAX (used, 1);
  g_test_message ("previous-frame LK from the kept pyramid: %u/68 points, mean error %.3f px "
      "against the true shift (%.1f, %.1f), at most %.4f px from tracking the frame itself",
      used, err, shift[0], shift[1], agree);
  g_assert_cmpuint (used, >=, 60);
  g_assert_cmpfloat (err, <, 0.2);
  g_assert_cmpfloat (agree, <, 0.05);

  /* a region of another size: refused, not an OpenCV assertion */
  rc = rb;
  rc.width += 16;
  g_assert_true (vp_cv_flow_set_target (flow, ga, &rc, &error));
  g_assert_false (vp_cv_flow_track_previous (flow, 68, from, to_prev, st_prev, NULL, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);
  vp_cv_gray_free (ga);
  vp_cv_gray_free (gb);
}

int
main (int argc, char **argv)
{
  int ret;

  g_test_init (&argc, &argv, NULL);
  scene_init ();
  g_test_add_func ("/face/tracker/rigid", test_rigid);
  g_test_add_func ("/face/tracker/head-turn", test_head_turn);
  g_test_add_func ("/face/tracker/expression", test_expression);
  g_test_add_func ("/face/tracker/static-jitter", test_static_jitter);
  g_test_add_func ("/face/tracker/recovery", test_recovery);
  g_test_add_func ("/face/tracker/face-count", test_face_count);
  g_test_add_func ("/face/tracker/strides", test_strides);
  g_test_add_func ("/face/tracker/pixel-layouts", test_pixel_layouts);
  g_test_add_func ("/face/tracker/resize", test_resize);
  g_test_add_func ("/face/tracker/init-points", test_init_points);
  g_test_add_func ("/face/tracker/shared-model", test_shared_model);
  g_test_add_func ("/face/tracker/layout", test_layout);
  g_test_add_func ("/face/tracker/errors", test_errors);
  g_test_add_func ("/face/tracker/flow-previous", test_flow_previous);
  g_test_add_func ("/face/tracker/mouth-amplitude", test_mouth_amplitude);
  g_test_add_func ("/face/tracker/small-face", test_small_face);
  g_test_add_func ("/face/tracker/zoomed-grey", test_zoomed_grey);
  g_test_add_func ("/face/tracker/zoom-follows", test_zoom_follows);
  g_test_add_func ("/face/tracker/zoom-layout", test_zoom_layout);
  ret = g_test_run ();
  vp_cv_shape_model_unref (model);
  vp_test_image_free (astro);
  return ret;
}
