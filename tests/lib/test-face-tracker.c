/* Tests of lib/face/vp-tracker (and the OpenCV/dlib bridge under it) on
 * sequences rendered from a real portrait with known motion: exact ground
 * truth (tests/lib/vp-test-face.h). Light mode (VP_TEST_LIGHT=1, automatic
 * under valgrind): 320×240 frames and shorter sequences. */
#include <math.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>

#include "cv/vp-cv-landmarks.h"
#include "face/vp-layout.h"
#include "face/vp-tracker.h"
#include "vp-test-face.h"

/* The scene: the portrait at scale s0 centred in a W×H frame. */
typedef struct {
  gint   width, height;
  double s0;
  double face[2];        /* source point at the frame centre */
  double src68[136];     /* landmarks of the portrait, source coordinates */
  double iod;            /* in frame pixels at s0 */
  guint  frames;         /* sequence length */
} Scene;

static VpCvLandmarker *keeper;   /* keeps the predictor model loaded for the whole run */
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
  keeper = vp_cv_landmarker_new (VP_TEST_PREDICTOR, &error);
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
  double truth[136], disp[136], rot0 = 0, scale0 = 1, sum = 0;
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
    if (have_field)
      vp_test_fill_mouth (im, truth);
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
    if (g_getenv ("VP_TEST_DEBUG")) {
      double worst = 0; guint wi = 0;
      for (guint i = 0; i < 68; i++) {
        double e = hypot (res.image_points[2*i] - truth[2*i], res.image_points[2*i+1] - truth[2*i+1]);
        if (e > worst) { worst = e; wi = i; }
      }
      g_printerr ("frame %u flags %x conf %.2f err %.3f worst %u %.2f\n", k, res.flags, res.confidence, err, wi, worst);
    }
    sum += err;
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

static void
motion_static (guint t, guint T, VpTestMotion *mo, double *disp, VpTestField *f, double *rot,
    double *scale)
{
  place (mo, 1, 0, 0, 0);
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

int
main (int argc, char **argv)
{
  int ret;

  g_test_init (&argc, &argv, NULL);
  scene_init ();
  g_test_add_func ("/face/tracker/rigid", test_rigid);
  g_test_add_func ("/face/tracker/head-turn", test_head_turn);
  g_test_add_func ("/face/tracker/expression", test_expression);
  (void) motion_static;
  ret = g_test_run ();
  vp_cv_landmarker_free (keeper);
  vp_test_image_free (astro);
  return ret;
}
