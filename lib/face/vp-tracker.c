/* voicepuppet — the facial landmark tracker. */
#include "vp-tracker.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"
#include "cv/vp-cv-landmarks.h"
#include "cv/vp-cv-track.h"
#include "face/vp-layout.h"
#include "face/vp-springs.h"
#include "face/vp-warp.h"

/* Tracker noise model (pixels) and the predictor's (normalised units). */
#define MEAS_SIGMA       0.5    /* a well-correlated patch track */
#define PRED_SIGMA       0.04   /* the shape predictor, relative to the face size */
#define NCC_FLOOR        0.5    /* below: a patch is no evidence */
#define NCC_GOOD         0.9    /* above: full weight */
#define FF_WEIGHT        0.25   /* previous-frame tracks count this much (they drift) */
#define OUTLIER_SIGMAS   4.5    /* a measurement further from the relaxed mesh is down-weighted */
/* A track counts fully in the direction of its keyframe patch's strongest
 * gradient (across an edge) and, perpendicular to it (along the edge), by
 * (λ_min / λ_max) / ANISO_RATIO, at least ANISO_FLOOR and at most 1 (patches
 * with λ_min ≥ 0.3 λ_max count fully both ways). On
 * the corpus this took the tracker's moving error from 0.0256 to 0.0212
 * face units, mostly the lips sliding along their own edge
 * (docs/facetrack.md, "Tracks along an edge"). */
#define ANISO_RATIO      0.3
#define ANISO_FLOOR      0.05
#define RING             12     /* points round the face that follow the head motion */
#define RING_RADIUS      1.8    /* × the RMS radius of the face */
#define MESH_ITERS       2      /* keyframe warps through the mesh per frame, at most */
#define MESH_AGAIN       0.25   /* warp again if the points moved this much (px, mean) */
#define MESH_WINDOW      9      /* LK window after the mesh warp (residual motion is small) */
#define MESH_LEVELS      1
#define MESH_MARGIN      16     /* pixels round the points the mesh passes look at */
#define REGION_EXTRA     16     /* pixels converted beyond the tracking region */
#define PREDICT_EVERY    4      /* frames between predictor measurements while tracking */
#define FLOW_WINDOW      15     /* LK window from the previous frame */
#define FLOW_LEVELS      2
#define SPRING_K         4      /* neighbours per point */
#define SPRING_PRIOR     0.05   /* edge σ before statistics (soft) */
#define SPRING_FLOOR     0.006  /* added to every estimate */
#define SPRING_HORIZON   300    /* frames of memory */
#define SPRING_EVERY     30     /* re-estimate this often */
#define SPRING_FULL      TRUE   /* a 2 × 2 covariance per edge */
#define SPRING_FOLLOW    0.45   /* springs follow the last frame this much (not the jaw line) */
#define KEY_MAX_ROTATION 0.17   /* radians (~10°) */
#define KEY_MAX_SCALE    1.15
#define KEY_MIN_NCC      0.80
#define BOX_ITERATIONS   4
/* Small faces are tracked on the frame enlarged (bicubic) until the face
 * has at least ZOOM_SCALE pixels per face unit (≈ 40 px between the outer
 * eye corners; the constants above were tuned at 36–60 px). On the corpus's
 * 28 px faces this took the inner-lip slope from 0.38 to 0.62 and the
 * product trained through facetrack from 0.453 to 0.385 (docs/facetrack.md,
 * "Small faces"). Not higher: over eight sequences 47 px faces gained 0.7 %
 * (720p) and 5 % (1080p) from zoom 2, for 9–37 % of the speed and about
 * twice the jitter. */
#define ZOOM_SCALE       26.0
#define ZOOM_HYSTERESIS  0.9    /* keep the zoom while the face is within this of it */

struct _VpTracker {
  /* configuration */
  gint     face_index, min_face_size;
  gint     max_zoom;
  double   face_spread;     /* the whole face's RMS radius over the tracked points' */
  double   min_confidence;
  gboolean use_predictor;
  guint    detect_interval;
  double  *init_points;     /* 2 n, or NULL */
  gboolean init_pending;

  VpCvDetector   *det;
  VpCvLandmarker *lm;
  VpCvFlow       *flow, *flow_mesh;
  VpCvGray       *gray, *prev, *key;
  gint            frame_w, frame_h; /* the frames' size */
  gint            zoom;             /* the frames are tracked enlarged this many times */
  gint            width, height;    /* the enlarged frames' size: all pixel coordinates below */

  guint   n;                /* tracked points */
  guint  *model_ids;        /* per tracked point its predictor point, or NULL */
  guint   n_out;
  guint  *out;              /* output point → tracked point */
  double *mean_out;         /* 2 n_out: pose reference */
  double *mean_all;         /* 2 n: springs' first rest state */
  gboolean have_mean;
  double *rel_init;         /* 2 n: points relative to the detection box (no predictor) */
  gboolean have_rel;
  VpSprings *springs;
  guint   *mesh;
  guint    n_mesh;
  guint   *tri;             /* triangulation of the keyframe points and ring */
  guint    n_tri;
  double   key_ring[2 * RING];

  /* state */
  gboolean tracking;
  guint    lost_frames;
  double  *x;               /* 2 n: current points */
  double  *key_pts;         /* 2 n: keyframe points */
  double  *offset;          /* 2 n: tracker − predictor at the keyframe, key-normalised */
  double  *key_dir;         /* n: the keyframe patch's strongest gradient direction (rad) */
  double  *key_along;       /* n: how much a track counts along the other direction (0…1) */
  VpPose   key_pose;        /* similarity of the key points to mean_all */

  /* scratch */
  float   *f_from, *f_ff, *f_ff2, *f_kf, *ncc_ff, *ncc_kf, *f_pred, *f_all;
  guint8  *st_ff, *st_kf;
  double  *z, *w, *h, *d, *dc, *tmp;
  gboolean new_key;
  guint    steps;           /* tracking steps since (re)initialisation */
  gboolean gray_full;       /* gray holds the whole frame (else the tracking region) */
  VpCvRect roi;             /* this frame's tracking region */
  VpCvRect face_box;        /* the box the face was last started from */
  VpCvRect target_roi;      /* the region of flow's last target */
  gint     roi_w, roi_h;    /* its size (kept while it fits) */
  gboolean target_now;      /* flow's target was set on this frame */
  gboolean target_ok;       /* flow's target is the frame now in prev (set at the swap) */
  gboolean target_prev;     /* on this frame: flow's previous target is prev */
  double   agreement;       /* the predictor's, at its last measurement (0…1) */

  /* result (frame pixels, not enlarged) */
  double  *res_norm, *res_img, *res_all;
};

static void zoom_to (VpTracker *t, gint zoom);

void
vp_tracker_config_init (VpTrackerConfig *c)
{
  memset (c, 0, sizeof (*c));
  c->face_index = -1;
  c->min_confidence = 0.4;
  c->use_predictor = TRUE;
  c->detect_interval = 1;
}

static void
alloc_points (VpTracker *t)
{
  guint n = t->n;

  t->x = g_new0 (double, 2 * n);
  t->key_pts = g_new0 (double, 2 * n);
  t->offset = g_new0 (double, 2 * n);
  t->key_dir = g_new0 (double, n);
  t->key_along = g_new0 (double, n);
  t->mean_all = g_new0 (double, 2 * n);
  t->rel_init = g_new0 (double, 2 * n);
  t->f_from = g_new (float, 2 * (n + RING));
  t->f_ff = g_new (float, 2 * n);
  t->f_ff2 = g_new (float, 2 * n);
  t->f_kf = g_new (float, 2 * (n + RING));
  t->f_pred = g_new (float, 2 * VP_IBUG68_N_POINTS);
  t->f_all = g_new (float, 2 * n);
  t->ncc_ff = g_new (float, n);
  t->ncc_kf = g_new (float, n);
  t->st_ff = g_new (guint8, n);
  t->st_kf = g_new (guint8, n);
  t->z = g_new (double, 2 * n);
  t->w = g_new (double, n);
  t->h = g_new (double, 3 * n);
  t->d = g_new (double, 2 * n);
  t->dc = g_new (double, 2 * n);
  t->tmp = g_new (double, 2 * n);
  t->out = g_new (guint, t->n_out);
  t->tri = g_new (guint, 9 * (n + RING));
  t->mean_out = g_new0 (double, 2 * t->n_out);
  t->res_norm = g_new0 (double, 2 * t->n_out);
  t->res_img = g_new0 (double, 2 * t->n_out);
  t->res_all = g_new0 (double, 2 * n);
}

/* The normalised mean shape of the given iBUG points. */
static void
ibug_mean (const guint *ids, guint n, double *out)
{
  const double *mean = vp_layout_ibug68_mean ();

  for (guint i = 0; i < n; i++) {
    out[2 * i] = mean[2 * ids[i]];
    out[2 * i + 1] = mean[2 * ids[i] + 1];
  }
  vp_shape_normalise (out, n, out);
}

static void
build_mesh (VpTracker *t)
{
  guint ne;

  t->springs = vp_springs_new (t->mean_all, t->n, SPRING_K, SPRING_PRIOR, SPRING_FLOOR);
  vp_springs_set_full_covariance (t->springs, SPRING_FULL);
  /* the springs follow the face's slow deformations (docs/facetrack.md,
   * "Mouth articulation") except on the jaw line (iBUG 0–16), whose points
   * slide along the face's outline without the rest shape; custom points
   * (no iBUG ids) keep the plain mesh */
  if (t->model_ids != NULL) {
    g_autofree gboolean *jaw = g_new0 (gboolean, t->n);

    for (guint i = 0; i < t->n; i++)
      jaw[i] = t->model_ids[i] < 17;
    vp_springs_set_follow (t->springs, SPRING_FOLLOW, jaw);
  }
  ne = vp_springs_n_edges (t->springs);
  t->mesh = g_new (guint, 2 * ne);
  for (guint e = 0; e < ne; e++)
    vp_springs_edge (t->springs, e, &t->mesh[2 * e], &t->mesh[2 * e + 1]);
  t->n_mesh = ne;
}

VpTracker *
vp_tracker_new (const VpTrackerConfig *c, GError **error)
{
  g_autoptr (VpTracker) t = g_new0 (VpTracker, 1);
  guint all_ids[VP_IBUG68_N_POINTS];
  const guint *ids = c->ids;
  guint n_ids = c->n_ids;

  t->face_index = c->face_index;
  t->min_face_size = MAX (c->min_face_size, 0);
  t->max_zoom = c->max_zoom == 0 ? VP_TRACKER_MAX_ZOOM : CLAMP (c->max_zoom, 1, VP_TRACKER_MAX_ZOOM);
  t->zoom = 1;
  t->min_confidence = CLAMP (c->min_confidence, 0.0, 1.0);
  t->use_predictor = c->use_predictor;
  t->detect_interval = MAX (c->detect_interval, 1);
  t->gray = vp_cv_gray_new ();
  t->prev = vp_cv_gray_new ();
  t->key = vp_cv_gray_new ();
  {
    VpCvFlowParams fp;

    vp_cv_flow_params_init (&fp);
    fp.window = FLOW_WINDOW;
    fp.levels = FLOW_LEVELS + 2;        /* the pyramid for zoom 3 (zoom_to) */
    fp.keep_previous = TRUE;
    t->flow = vp_cv_flow_new (&fp);
    fp.window = MESH_WINDOW;
    fp.levels = MESH_LEVELS;
    fp.keep_previous = FALSE;
    t->flow_mesh = vp_cv_flow_new (&fp);
  }
  if (!t->gray || !t->prev || !t->key || !t->flow || !t->flow_mesh) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "out of memory");
    return NULL;
  }
  vp_cv_flow_set_window (t->flow, FLOW_WINDOW, FLOW_LEVELS);

  if (ids == NULL) {
    for (guint i = 0; i < VP_IBUG68_N_POINTS; i++)
      all_ids[i] = i;
    ids = all_ids;
    n_ids = VP_IBUG68_N_POINTS;
  }
  for (guint i = 0; i < n_ids && !c->custom_points; i++) {
    if (ids[i] >= VP_IBUG68_N_POINTS) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%u is not an iBUG 68 point number",
          ids[i]);
      return NULL;
    }
  }
  if (n_ids == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the layout has no points");
    return NULL;
  }

  /* which points are tracked, and which of them are output */
  if (c->custom_points) {
    if (c->init_points == NULL || c->n_init_points < 3) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "custom points need an init-points file with at least 3 points");
      return NULL;
    }
    t->n = t->n_out = c->n_init_points;
    alloc_points (t);
    for (guint i = 0; i < t->n; i++)
      t->out[i] = i;
    if (!vp_shape_normalise (c->init_points, t->n, t->mean_all)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the init points all coincide");
      return NULL;
    }
    memcpy (t->mean_out, t->mean_all, sizeof (double) * 2 * t->n);
  } else if (c->init_points && c->n_init_points == n_ids && n_ids != VP_IBUG68_N_POINTS) {
    /* the layout's points only */
    t->n = t->n_out = n_ids;
    alloc_points (t);
    t->model_ids = g_memdup2 (ids, sizeof (guint) * n_ids);
    for (guint i = 0; i < t->n; i++)
      t->out[i] = i;
    ibug_mean (ids, n_ids, t->mean_all);
    ibug_mean (ids, n_ids, t->mean_out);
  } else if (c->init_points && c->n_init_points != VP_IBUG68_N_POINTS) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the init-points file holds %u points; the layout needs %u (or all 68)",
        c->n_init_points, n_ids);
    return NULL;
  } else {
    t->n = VP_IBUG68_N_POINTS;
    t->n_out = n_ids;
    alloc_points (t);
    t->model_ids = g_new (guint, VP_IBUG68_N_POINTS);
    for (guint i = 0; i < VP_IBUG68_N_POINTS; i++)
      t->model_ids[i] = i;
    for (guint i = 0; i < n_ids; i++)
      t->out[i] = ids[i];
    ibug_mean (t->model_ids, t->n, t->mean_all);
    ibug_mean (ids, n_ids, t->mean_out);
  }
  if (c->init_points) {
    t->init_points = g_memdup2 (c->init_points, sizeof (double) * 2 * t->n);
    t->init_pending = TRUE;
  }

  if (c->cascade && !(t->det = vp_cv_detector_new (c->cascade, error)))
    return NULL;
  if ((c->shape_model || c->predictor) && t->model_ids) {
    g_autoptr (VpCvShapeModel) sm = c->shape_model ? vp_cv_shape_model_ref (c->shape_model)
        : vp_cv_shape_model_load (c->predictor, error);

    if (sm == NULL)
      return NULL;
    if (vp_cv_shape_model_n_points (sm) != VP_IBUG68_N_POINTS) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s predicts %u points, not the 68 of the iBUG layout", vp_cv_shape_model_path (sm),
          vp_cv_shape_model_n_points (sm));
      return NULL;
    }
    if (!(t->lm = vp_cv_landmarker_new (sm))) {
      g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "out of memory for the shape predictor");
      return NULL;
    }
  }
  if (t->init_points == NULL && (t->lm == NULL || t->det == NULL)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s",
        t->lm == NULL
        ? "without a shape predictor, the first frame's points must be given (init-points)"
        : "without a face detector (cascade), the first frame's points must be given "
          "(init-points)");
    return NULL;
  }
  /* the zoom is chosen from the size of the face: for a subset of the 68
   * points (init points of a layout) their spread is scaled to the whole
   * face's; custom points say nothing of a face's size and are not zoomed */
  if (t->model_ids != NULL) {
    const double *mean = vp_layout_ibug68_mean ();
    g_autofree double *sub = g_new (double, 2 * t->n);
    VpPose p_all, p_sub;

    for (guint i = 0; i < t->n; i++) {
      sub[2 * i] = mean[2 * t->model_ids[i]];
      sub[2 * i + 1] = mean[2 * t->model_ids[i] + 1];
    }
    t->face_spread = vp_shape_pose (mean, vp_layout_ibug68_mean (), VP_IBUG68_N_POINTS, &p_all, NULL)
        && vp_shape_pose (sub, t->mean_all, t->n, &p_sub, NULL) && p_sub.scale > 0
        ? p_all.scale / p_sub.scale : 1.0;
  } else {
    t->face_spread = 1.0;
    t->max_zoom = 1;
  }
  build_mesh (t);
  return g_steal_pointer (&t);
}

void
vp_tracker_free (VpTracker *t)
{
  if (t == NULL)
    return;
  vp_cv_detector_free (t->det);
  vp_cv_landmarker_free (t->lm);
  vp_cv_flow_free (t->flow);
  vp_cv_flow_free (t->flow_mesh);
  vp_cv_gray_free (t->gray);
  vp_cv_gray_free (t->prev);
  vp_cv_gray_free (t->key);
  vp_springs_free (t->springs);
  g_free (t->mesh);
  g_free (t->tri);
  g_free (t->init_points);
  g_free (t->model_ids);
  g_free (t->out);
  g_free (t->mean_out);
  g_free (t->mean_all);
  g_free (t->rel_init);
  g_free (t->x);
  g_free (t->key_pts);
  g_free (t->offset);
  g_free (t->f_from);
  g_free (t->f_ff);
  g_free (t->f_ff2);
  g_free (t->f_kf);
  g_free (t->f_pred);
  g_free (t->f_all);
  g_free (t->ncc_ff);
  g_free (t->ncc_kf);
  g_free (t->st_ff);
  g_free (t->st_kf);
  g_free (t->z);
  g_free (t->w);
  g_free (t->h);
  g_free (t->key_dir);
  g_free (t->key_along);
  g_free (t->d);
  g_free (t->dc);
  g_free (t->tmp);
  g_free (t->res_norm);
  g_free (t->res_img);
  g_free (t->res_all);
  g_free (t);
}

void
vp_tracker_reset (VpTracker *t)
{
  t->tracking = FALSE;
  t->lost_frames = 0;
  t->init_pending = t->init_points != NULL;
  t->have_rel = FALSE;
  t->target_now = t->target_ok = t->target_prev = FALSE;
  zoom_to (t, 1);
  vp_springs_restart (t->springs, t->mean_all);
}

guint
vp_tracker_n_points (const VpTracker *t)
{
  return t->n_out;
}

const double *
vp_tracker_mean_shape (const VpTracker *t)
{
  return t->mean_out;
}

guint
vp_tracker_n_all_points (const VpTracker *t)
{
  return t->n;
}

const double *
vp_tracker_all_points (const VpTracker *t)
{
  return t->res_all;
}

gint
vp_tracker_zoom (const VpTracker *t)
{
  return t->zoom;
}

guint
vp_tracker_mesh (const VpTracker *t, const guint **pairs)
{
  *pairs = t->mesh;
  return t->n_mesh;
}

/* ---- helpers --------------------------------------------------------------- */

static void
to_float (const double *in, guint n, float *out)
{
  for (guint i = 0; i < 2 * n; i++)
    out[i] = (float) in[i];
}

static void
bounds_of (const double *x, guint n, double *x0, double *y0, double *x1, double *y1)
{
  *x0 = *y0 = INFINITY;
  *x1 = *y1 = -INFINITY;
  for (guint i = 0; i < n; i++) {
    *x0 = MIN (*x0, x[2 * i]);
    *x1 = MAX (*x1, x[2 * i]);
    *y0 = MIN (*y0, x[2 * i + 1]);
    *y1 = MAX (*y1, x[2 * i + 1]);
  }
}

static gint
auto_min_face (const VpTracker *t)
{
  if (t->min_face_size > 0)
    return t->min_face_size * t->zoom;
  return MAX (24 * t->zoom, MIN (t->width, t->height) / 12);
}

/* Tracks on frames enlarged zoom times from now on. The previous-frame
 * tracks look one pyramid level higher per doubling, so that they still
 * follow the same motion in frame pixels. */
static void
zoom_to (VpTracker *t, gint zoom)
{
  if (zoom != t->zoom) {
    /* the flow's pyramids and the region's size are of the old zoom */
    t->target_now = t->target_prev = FALSE;
    t->roi_w = t->roi_h = 0;
  }
  t->zoom = zoom;
  t->width = t->frame_w * zoom;
  t->height = t->frame_h * zoom;
  vp_cv_flow_set_window (t->flow, FLOW_WINDOW, FLOW_LEVELS + (zoom > 1) + (zoom > 2));
}

/* Frame pixels ↔ the enlarged frame's (the pixel centre x lands on
 * zoom·x + (zoom − 1)/2, as vp_cv_gray_set_zoomed enlarges). */
static void
to_source (const VpTracker *t, const double *in, guint n, double *out)
{
  const double k = t->zoom, c = 0.5 * (t->zoom - 1);

  for (guint i = 0; i < 2 * n; i++)
    out[i] = (in[i] - c) / k;
}

static void
to_work (const VpTracker *t, const double *in, guint n, double *out)
{
  const double k = t->zoom, c = 0.5 * (t->zoom - 1);

  for (guint i = 0; i < 2 * n; i++)
    out[i] = k * in[i] + c;
}

/* Predictor points of the face in box, for the tracked points (d, 2n). */
static gboolean
predict (VpTracker *t, const VpCvFaceBox *box, double *d, GError **error)
{
  if (!vp_cv_landmarker_fit (t->lm, t->gray, box, t->f_pred, error))
    return FALSE;
  for (guint i = 0; i < t->n; i++) {
    d[2 * i] = t->f_pred[2 * t->model_ids[i]];
    d[2 * i + 1] = t->f_pred[2 * t->model_ids[i] + 1];
  }
  return TRUE;
}

/* The predictor's points averaged over the box and four boxes shifted by
 * 2 % of its size: the cascade of trees is piecewise constant in the box,
 * the average much less so — initialisations from slightly different
 * detections agree (~0.15 px instead of ~0.6 px). */
static gboolean
predict_smooth (VpTracker *t, const VpCvFaceBox *box, double *d, GError **error)
{
  static const double shifts[5][2] = { { 0, 0 }, { 1, 0 }, { -1, 0 }, { 0, 1 }, { 0, -1 } };

  memset (t->dc, 0, sizeof (double) * 2 * t->n);
  for (guint k = 0; k < G_N_ELEMENTS (shifts); k++) {
    VpCvFaceBox b = *box;

    b.cx += 0.02 * box->size * shifts[k][0];
    b.cy += 0.02 * box->size * shifts[k][1];
    if (!predict (t, &b, d, error))
      return FALSE;
    for (guint i = 0; i < 2 * t->n; i++)
      t->dc[i] += d[i] / G_N_ELEMENTS (shifts);
  }
  memcpy (d, t->dc, sizeof (double) * 2 * t->n);
  return TRUE;
}

static void
box_of_points (VpTracker *t, const double *x, VpCvFaceBox *box)
{
  to_float (x, t->n, t->f_all);
  vp_cv_landmarker_box_of (t->lm, t->f_all, t->model_ids, t->n, box);
}

/* Each key point's patch: its strongest gradient's direction (the normal of
 * an edge) and the weight a track gets along the edge (ANISO_* above). */
static void
key_structure (VpTracker *t)
{
  gint stride, width = vp_cv_gray_width (t->key), height = vp_cv_gray_height (t->key);
  const guint8 *d = vp_cv_gray_data (t->key, &stride);

  for (guint i = 0; i < t->n; i++) {
    double g[3];

    t->key_dir[i] = 0;
    t->key_along[i] = 1;
    if (!d)
      continue;
    vp_gray_structure_tensor (d, stride, width, height, t->key_pts[2 * i], t->key_pts[2 * i + 1],
        MESH_WINDOW / 2, g);
    vp_structure_weights (g, ANISO_RATIO, ANISO_FLOOR, &t->key_dir[i], &t->key_along[i]);
  }
}

/* The keyframe becomes the current frame, with points x. With calibrate
 * (raw predictor points for this frame), the predictor is calibrated
 * against x: later predictions count with offset = x − calibrate, carried
 * in the face frame. Renewed keyframes keep the offsets of the face's
 * initialisation, so the predictor keeps pulling back whatever drift the
 * keyframes accumulate. */
static gboolean
set_keyframe (VpTracker *t, const double *calibrate, GError **error)
{
  if (!vp_cv_gray_copy (t->key, t->gray, error))
    return FALSE;
  memcpy (t->key_pts, t->x, sizeof (double) * 2 * t->n);
  if (!vp_shape_pose (t->x, t->mean_all, t->n, &t->key_pose, NULL))
    vp_pose_init (&t->key_pose);
  key_structure (t);
  /* the mesh for warping the keyframe: the points, and a ring round them
   * that moves with the head (so the warp fades into the head motion) */
  to_float (t->x, t->n, t->f_from);
  for (guint k = 0; k < RING; k++) {
    double a = 2 * G_PI * (k + 0.5) / RING;

    t->key_ring[2 * k] = t->key_pose.tx + RING_RADIUS * t->key_pose.scale * cos (a);
    t->key_ring[2 * k + 1] = t->key_pose.ty + RING_RADIUS * t->key_pose.scale * sin (a);
    t->f_from[2 * (t->n + k)] = (float) t->key_ring[2 * k];
    t->f_from[2 * (t->n + k) + 1] = (float) t->key_ring[2 * k + 1];
  }
  {
    gint nt = vp_cv_triangulate (t->f_from, t->n + RING, t->tri, 3 * (t->n + RING), error);

    if (nt < 0)
      return FALSE;
    t->n_tri = (guint) nt;
  }
  if (calibrate) {
    VpPose p = t->key_pose;

    for (guint i = 0; i < 2 * t->n; i++)
      t->tmp[i] = t->x[i] - calibrate[i];
    p.tx = p.ty = 0;
    vp_pose_remove (&p, t->tmp, t->n, t->offset);
  }
  return TRUE;
}

/* ---- initialisation ---------------------------------------------------------- */

/* A face starts (or starts again): the predictor's schedule restarts, and
 * until the mesh has statistics of its own its rest state is this face's
 * shape (not the generic mean). */
static void
start_face (VpTracker *t)
{
  VpPose p;

  t->steps = 0;
  t->agreement = 1.0;
  /* the last frame's edges may be another face's, or an old expression */
  vp_springs_forget_last (t->springs);
  if (vp_springs_n_observed (t->springs) >= SPRING_EVERY)
    return;
  if (vp_shape_pose (t->x, t->mean_all, t->n, &p, t->tmp))
    vp_springs_restart (t->springs, t->tmp);
}

/* Starts tracking the face in the detection box r. */
static gboolean
init_from_box (VpTracker *t, const VpCvRect *r, GError **error)
{
  t->face_box = *r;
  if (t->lm) {
    /* the detector's box convention differs from the predictor's: iterate
     * predict → fit the predictor's box to the points → predict */
    VpCvFaceBox box = { r->x + 0.5 * r->width, r->y + 0.5 * r->height, r->width, 0.0 };

    for (guint it = 0; it < BOX_ITERATIONS; it++) {
      VpCvFaceBox nb;

      if (!predict_smooth (t, &box, t->d, error))
        return FALSE;
      box_of_points (t, t->d, &nb);
      if (!(nb.size >= 8.0))
        break;
      box = nb;
    }
    if (!predict_smooth (t, &box, t->d, error))
      return FALSE;
    memcpy (t->x, t->d, sizeof (double) * 2 * t->n);
  } else {
    /* the first frame's points, carried to the new box */
    if (!t->have_rel)
      return TRUE;
    for (guint i = 0; i < t->n; i++) {
      t->x[2 * i] = r->x + r->width * t->rel_init[2 * i];
      t->x[2 * i + 1] = r->y + r->height * t->rel_init[2 * i + 1];
    }
  }
  if (!set_keyframe (t, t->lm ? t->d : NULL, error))
    return FALSE;
  start_face (t);
  t->tracking = TRUE;
  return TRUE;
}

/* Runs the detector (roi NULL: whole frame); picks the configured face. */
static gint
detect (VpTracker *t, const VpCvRect *roi, VpCvRect *face, GError **error)
{
  VpCvRect found[16];
  gint n, k, m;

  if (t->det == NULL)
    return 0;
  n = vp_cv_detector_detect (t->det, t->gray, roi, auto_min_face (t), found,
      G_N_ELEMENTS (found), error);
  if (n <= 0)
    return n;
  m = MIN (n, (gint) G_N_ELEMENTS (found));
  if (t->face_index < 0) {
    *face = found[0];
    return n;
  }
  if (t->face_index >= m)
    return 0;
  /* the k-th from the left: selection by x */
  for (k = 0; k <= t->face_index; k++) {
    gint best = k;

    for (gint j = k + 1; j < m; j++)
      if (found[j].x < found[best].x)
        best = j;
    *face = found[best];
    found[best] = found[k];
    found[k] = *face;
  }
  return n;
}

static gboolean
init_from_points (VpTracker *t, gint *n_faces, GError **error)
{
  VpCvRect face;
  double x0, y0, x1, y1;
  gint n = 0;

  to_work (t, t->init_points, t->n, t->x);
  t->init_pending = FALSE;
  /* remember the points relative to a box (the detector's, if it sees the
   * face) for re-initialisation without a predictor */
  bounds_of (t->x, t->n, &x0, &y0, &x1, &y1);
  if (t->det) {
    VpCvRect roi = { (gint) (x0 - (x1 - x0)), (gint) (y0 - (y1 - y0)),
                     (gint) (3 * (x1 - x0)), (gint) (3 * (y1 - y0)) };

    n = detect (t, &roi, &face, error);
    if (n < 0)
      return FALSE;
    *n_faces = n;
  }
  if (n == 0) {
    face.x = (gint) floor (x0);
    face.y = (gint) floor (y0);
    face.width = MAX ((gint) ceil (x1 - x0), 1);
    face.height = MAX ((gint) ceil (y1 - y0), 1);
  }
  for (guint i = 0; i < t->n; i++) {
    t->rel_init[2 * i] = (t->x[2 * i] - face.x) / face.width;
    t->rel_init[2 * i + 1] = (t->x[2 * i + 1] - face.y) / face.height;
  }
  t->have_rel = TRUE;
  if (t->lm) {
    VpCvFaceBox box;

    box_of_points (t, t->x, &box);
    if (!predict (t, &box, t->d, error))
      return FALSE;
  }
  if (!set_keyframe (t, t->lm ? t->d : NULL, error))
    return FALSE;
  start_face (t);
  t->tracking = TRUE;
  return TRUE;
}

/* ---- tracking ---------------------------------------------------------------- */

static double
ncc_weight (float ncc)
{
  double g = CLAMP ((ncc - NCC_FLOOR) / (NCC_GOOD - NCC_FLOOR), 0.0, 1.0);

  return g * g;
}

static int
cmp_float (const void *a, const void *b)
{
  float x = *(const float *) a, y = *(const float *) b;

  return (x > y) - (x < y);
}

/* The region round the current points that tracking looks at: the face's
 * bounding box, 60 % of its size and 24 pixels more on each side. Its size
 * is kept from frame to frame while that is enough and at most 32 pixels
 * more (else rounded up to a multiple of 16), and it is moved inside the
 * frame rather than clipped: the previous frame's pyramid, built when it
 * was the target, can then be tracked from again (LK wants both the same
 * size). Clipped to the frame only when the frame is smaller. */
static void
track_region (VpTracker *t, VpCvRect *roi)
{
  double x0, y0, x1, y1, margin;
  gint w, h;

  bounds_of (t->x, t->n, &x0, &y0, &x1, &y1);
  margin = 0.6 * MAX (x1 - x0, y1 - y0) + 24;
  w = (gint) ceil (x1 - x0 + 2 * margin);
  h = (gint) ceil (y1 - y0 + 2 * margin);
  w = t->roi_w >= w && t->roi_w <= w + 32 ? t->roi_w : (w + 15) / 16 * 16;
  h = t->roi_h >= h && t->roi_h <= h + 32 ? t->roi_h : (h + 15) / 16 * 16;
  t->roi_w = w;
  t->roi_h = h;
  roi->x = (gint) floor (0.5 * (x0 + x1) - 0.5 * w);
  roi->y = (gint) floor (0.5 * (y0 + y1) - 0.5 * h);
  roi->width = w;
  roi->height = h;
  roi->x = CLAMP (roi->x, 0, MAX (t->width - w, 0));
  roi->y = CLAMP (roi->y, 0, MAX (t->height - h, 0));
  roi->width = MIN (roi->x + w, t->width) - roi->x;
  roi->height = MIN (roi->y + h, t->height) - roi->y;
}

/* One tracking step from the previous frame; returns the confidence, or a
 * negative value on error. */
static double
track_step (VpTracker *t, GError **error)
{
  const guint n = t->n;
  double m_key[6], w_glob[VP_IBUG68_N_POINTS * 4];
  double *wg = n <= G_N_ELEMENTS (w_glob) ? w_glob : NULL;
  g_autofree double *wg_heap = NULL;
  VpCvRect roi;
  VpPose pose;
  double scale_ratio, rot_diff, median_ncc, confidence, agree = 0;
  gboolean have_pred = FALSE, use_prev;

  if (wg == NULL)
    wg = wg_heap = g_new (double, n);

  /* the region round the face, with room for motion */
  roi = t->roi;
  if (roi.width < 32 || roi.height < 32)
    return 0.0;
  if (!vp_cv_flow_set_target (t->flow, t->gray, &roi, error))
    return -1.0;
  t->target_now = TRUE;
  use_prev = t->target_prev && t->target_roi.width == roi.width
      && t->target_roi.height == roi.height;
  t->target_roi = roi;

  /* 1. from the previous frame (through its pyramid, built then, when it
   * was the target) */
  to_float (t->x, n, t->f_from);
  memcpy (t->f_ff, t->f_from, sizeof (float) * 2 * n);
  if (use_prev
      ? !vp_cv_flow_track_previous (t->flow, n, t->f_from, t->f_ff, t->st_ff, t->ncc_ff, error)
      : !vp_cv_flow_track (t->flow, t->prev, NULL, n, t->f_from, t->f_ff, t->st_ff, t->ncc_ff,
          error))
    return -1.0;

  /* 2. global motion since the keyframe (robust similarity), then every
   * point against the keyframe warped by it */
  for (guint i = 0; i < n; i++) {
    t->tmp[2 * i] = t->f_ff[2 * i];
    t->tmp[2 * i + 1] = t->f_ff[2 * i + 1];
    wg[i] = t->st_ff[i] ? ncc_weight (t->ncc_ff[i]) : 0.0;
  }
  if (!vp_similarity_fit (t->key_pts, t->tmp, wg, n, m_key))
    return 0.0;
  for (guint it = 0; it < 2; it++) {
    /* Huber-like reweighting of points that do not follow the head */
    double pred[2], r, c = 2.0 + 0.02 * t->key_pose.scale;

    for (guint i = 0; i < n; i++) {
      vp_affine_apply (m_key, t->key_pts + 2 * i, 1, pred);
      r = hypot (pred[0] - t->tmp[2 * i], pred[1] - t->tmp[2 * i + 1]);
      wg[i] = (t->st_ff[i] ? ncc_weight (t->ncc_ff[i]) : 0.0) * (r > c ? c / r : 1.0);
    }
    if (!vp_similarity_fit (t->key_pts, t->tmp, wg, n, m_key))
      return 0.0;
  }
  to_float (t->key_pts, n, t->f_from);
  if (t->n_tri == 0) {
    memcpy (t->f_kf, t->f_ff, sizeof (float) * 2 * n);
    if (!vp_cv_flow_track (t->flow, t->key, m_key, n, t->f_from, t->f_kf, t->st_kf, t->ncc_kf,
            error))
      return -1.0;
  } else {
    /* the keyframe warped by the mesh through the current estimates — the
     * previous-frame tracks held by the springs — tracked, and again
     * through the refined estimates */
    VpPose p0;
    double ks, kr;
    gboolean have_ncc = FALSE;

    vp_similarity_decompose (m_key, &ks, &kr, NULL, NULL);
    p0.scale = t->key_pose.scale * ks;
    p0.rotation = t->key_pose.rotation + kr;
    p0.tx = p0.ty = 0;
    for (guint i = 0; i < n; i++) {
      double wf = t->st_ff[i] ? ncc_weight (t->ncc_ff[i]) : 0.0;

      if (wf > 0) {
        t->z[2 * i] = t->f_ff[2 * i];
        t->z[2 * i + 1] = t->f_ff[2 * i + 1];
      } else {
        vp_affine_apply (m_key, t->key_pts + 2 * i, 1, t->z + 2 * i);
      }
      t->w[i] = wf / (MEAS_SIGMA * MEAS_SIGMA);
    }
    if (!vp_springs_relax (t->springs, &p0, t->z, t->w, t->tmp))
      vp_affine_apply (m_key, t->key_pts, n, t->tmp);
    to_float (t->tmp, n, t->f_kf);
    for (guint k = 0; k < RING; k++) {
      double q[2];

      t->f_from[2 * (n + k)] = (float) t->key_ring[2 * k];
      t->f_from[2 * (n + k) + 1] = (float) t->key_ring[2 * k + 1];
      vp_affine_apply (m_key, t->key_ring + 2 * k, 1, q);
      t->f_kf[2 * (n + k)] = (float) q[0];
      t->f_kf[2 * (n + k) + 1] = (float) q[1];
    }
    /* the mesh passes only look close to the points: a tighter region */
    {
      double mx0, my0, mx1, my1;
      VpCvRect mr;

      bounds_of (t->tmp, n, &mx0, &my0, &mx1, &my1);
      mr.x = (gint) floor (mx0) - MESH_MARGIN;
      mr.y = (gint) floor (my0) - MESH_MARGIN;
      mr.width = (gint) ceil (mx1) + MESH_MARGIN - mr.x;
      mr.height = (gint) ceil (my1) + MESH_MARGIN - mr.y;
      mr.width = MIN (mr.x + mr.width, t->width) - MAX (mr.x, 0);
      mr.height = MIN (mr.y + mr.height, t->height) - MAX (mr.y, 0);
      mr.x = MAX (mr.x, 0);
      mr.y = MAX (mr.y, 0);
      if (mr.width < 2 * MESH_MARGIN || mr.height < 2 * MESH_MARGIN)
        return 0.0;
      if (!vp_cv_flow_set_target (t->flow_mesh, t->gray, &mr, error))
        return -1.0;
    }
    /* once, and again through the refined estimates if they moved (the
     * face deformed more than the estimates knew) */
    for (guint it = 0; it < MESH_ITERS; it++) {
      double moved = 0;
      guint used = 0;

      /* (patch correlation only for the pass that is kept: below) */
      have_ncc = it + 1 == MESH_ITERS;
      memcpy (t->f_ff2, t->f_kf, sizeof (float) * 2 * n);
      if (!vp_cv_flow_track_mesh (t->flow_mesh, t->key, m_key, n + RING, t->f_from, t->f_kf,
              t->tri, t->n_tri, n, t->f_kf, t->st_kf, have_ncc ? t->ncc_kf : NULL, error))
        return -1.0;
      for (guint i = 0; i < n; i++) {
        if (t->st_kf[i]) {
          moved += hypot (t->f_kf[2 * i] - t->f_ff2[2 * i], t->f_kf[2 * i + 1] - t->f_ff2[2 * i + 1]);
          used++;
        }
      }
      if (used == 0 || moved / used < MESH_AGAIN)
        break;
    }
    if (!have_ncc && !vp_cv_flow_last_ncc (t->flow_mesh, n, t->ncc_kf, error))
      return -1.0;
  }

  /* measurements: the keyframe track and the previous-frame track, each
   * weighted by how well its patches correlate (the previous-frame track
   * less: it drifts, but it follows changes of appearance the keyframe
   * does not know) */
  for (guint i = 0; i < n; i++) {
    double wk = t->st_kf[i] ? ncc_weight (t->ncc_kf[i]) : 0.0;
    double wf = t->st_ff[i] ? FF_WEIGHT * ncc_weight (t->ncc_ff[i]) : 0.0;

    if (wk + wf > 0) {
      t->z[2 * i] = (wk * t->f_kf[2 * i] + wf * t->f_ff[2 * i]) / (wk + wf);
      t->z[2 * i + 1] = (wk * t->f_kf[2 * i + 1] + wf * t->f_ff[2 * i + 1]) / (wk + wf);
      t->w[i] = (wk + wf) / (MEAS_SIGMA * MEAS_SIGMA);
    } else {
      /* no evidence: the head motion's prediction, unweighted */
      vp_affine_apply (m_key, t->key_pts + 2 * i, 1, t->z + 2 * i);
      t->w[i] = 0.0;
    }
  }
  {
    double kr;

    vp_similarity_decompose (m_key, NULL, &kr, NULL, NULL);
    for (guint i = 0; i < n; i++)
      vp_direction_info (t->key_dir[i], t->key_along[i], t->w[i], kr, t->h + 3 * i);
  }

  /* the pose the springs hold the shape in: the head motion applied to
   * the keyframe pose */
  {
    double ks, kr, ms, mr, tx, ty;

    vp_similarity_decompose (m_key, &ms, &mr, &tx, &ty);
    ks = t->key_pose.scale;
    kr = t->key_pose.rotation;
    pose.scale = ks * ms;
    pose.rotation = kr + mr;
    pose.tx = pose.ty = 0;
  }

  /* 3. the shape predictor, seeded with the box the measurements imply
   * (on every fourth frame: it is the dearest step, and a weak pull) */
  if (t->lm && t->use_predictor && t->steps++ % PREDICT_EVERY == 0) {
    VpCvFaceBox box;
    VpPose p = pose;
    double wd = 1.0 / (PRED_SIGMA * PRED_SIGMA * pose.scale * pose.scale);

    box_of_points (t, t->z, &box);
    if (box.size >= 8.0) {
      if (!predict (t, &box, t->d, error))
        return -1.0;
      /* plus the keyframe calibration, in the current pose */
      vp_pose_apply (&p, t->offset, n, t->tmp);
      for (guint i = 0; i < n; i++) {
        double dx = t->d[2 * i] + t->tmp[2 * i], dy = t->d[2 * i + 1] + t->tmp[2 * i + 1];
        double *h = t->h + 3 * i, bx, by, det;

        t->dc[2 * i] = dx;
        t->dc[2 * i + 1] = dy;
        /* z = (H + wd I)⁻¹ (H z + wd d) */
        bx = h[0] * t->z[2 * i] + h[1] * t->z[2 * i + 1] + wd * dx;
        by = h[1] * t->z[2 * i] + h[2] * t->z[2 * i + 1] + wd * dy;
        h[0] += wd;
        h[2] += wd;
        det = h[0] * h[2] - h[1] * h[1];
        t->z[2 * i] = (h[2] * bx - h[1] * by) / det;
        t->z[2 * i + 1] = (h[0] * by - h[1] * bx) / det;
        t->w[i] += wd;
      }
      have_pred = TRUE;
    }
  }

  /* 4. relax the spring mesh; points far from where it holds them are
   * down-weighted and it is relaxed again. (Far: 4.5 σ of the measurement.
   * The relaxed mesh is pulled towards the springs' rest shape, so where
   * the face really deforms — an opening mouth — a good measurement lies
   * off it too; at 3 σ those were taken for slips and the lip opening came
   * out at 0.54 of the true one on /face/tracker/mouth-amplitude, at 4.5 σ
   * 0.74, with the same error elsewhere.) */
  if (!vp_springs_relax_info (t->springs, &pose, t->z, t->h, t->tmp))
    return 0.0;
  for (guint it = 0; it < 2; it++) {
    gboolean changed = FALSE;

    for (guint i = 0; i < n; i++) {
      double r, lim, dx, dy, *h = t->h + 3 * i;

      if (t->w[i] <= 0)
        continue;
      /* the distance as the information matrix sees it, in units of its
       * strongest direction (w): along an edge a track may be far off */
      dx = t->tmp[2 * i] - t->z[2 * i];
      dy = t->tmp[2 * i + 1] - t->z[2 * i + 1];
      r = sqrt (MAX (h[0] * dx * dx + 2 * h[1] * dx * dy + h[2] * dy * dy, 0.0) / t->w[i]);
      lim = MAX (OUTLIER_SIGMAS / sqrt (t->w[i]), 1.0);
      if (r > lim) {
        double f = (lim / r) * (lim / r);

        t->w[i] *= f;
        h[0] *= f;
        h[1] *= f;
        h[2] *= f;
        changed = TRUE;
      }
    }
    if (!changed || !vp_springs_relax_info (t->springs, &pose, t->z, t->h, t->tmp))
      break;
  }
  memcpy (t->x, t->tmp, sizeof (double) * 2 * n);

  /* 5. confidence: patch correlation against the keyframe, and agreement
   * with the predictor */
  memcpy (t->f_all, t->ncc_kf, sizeof (float) * n);
  qsort (t->f_all, n, sizeof (float), cmp_float);
  median_ncc = t->f_all[n / 2];
  confidence = CLAMP ((median_ncc - 0.3) / 0.5, 0.0, 1.0);
  if (have_pred) {
    double ss = 0;

    for (guint i = 0; i < n; i++) {
      double dx = t->x[2 * i] - t->dc[2 * i], dy = t->x[2 * i + 1] - t->dc[2 * i + 1];

      ss += dx * dx + dy * dy;
    }
    agree = sqrt (ss / n) / pose.scale;
    t->agreement = exp (-(agree / 0.1) * (agree / 0.1));
  }
  confidence *= t->agreement;

  /* renew the keyframe when the face no longer looks like it */
  scale_ratio = pose.scale / t->key_pose.scale;
  rot_diff = fabs (remainder (pose.rotation - t->key_pose.rotation, 2 * G_PI));
  if (confidence >= t->min_confidence
      && (scale_ratio > KEY_MAX_SCALE || scale_ratio < 1.0 / KEY_MAX_SCALE
          || rot_diff > KEY_MAX_ROTATION || median_ncc < KEY_MIN_NCC)) {
    if (!set_keyframe (t, NULL, error))
      return -1.0;
    t->new_key = TRUE;
  }
  return confidence;
}

/* ---- the frame loop ---------------------------------------------------------- */

static void
fill_result (VpTracker *t, guint flags, double confidence, VpTrackResult *res)
{
  res->flags = flags;
  res->confidence = confidence;
  res->n_points = t->n_out;
  res->points = t->res_norm;
  res->image_points = t->res_img;
  memset (&res->box, 0, sizeof (res->box));
  if (!(flags & VP_TRACK_FOUND)) {
    /* nothing seen: the mean shape, identity pose, no image points */
    vp_pose_init (&res->pose);
    memcpy (t->res_norm, t->mean_out, sizeof (double) * 2 * t->n_out);
    memset (t->res_img, 0, sizeof (double) * 2 * t->n_out);
    res->confidence = 0.0;
    return;
  }
  to_source (t, t->x, t->n, t->res_all);
  for (guint i = 0; i < t->n_out; i++) {
    t->res_img[2 * i] = t->res_all[2 * t->out[i]];
    t->res_img[2 * i + 1] = t->res_all[2 * t->out[i] + 1];
  }
  if (!vp_shape_pose (t->res_img, t->mean_out, t->n_out, &res->pose, t->res_norm)) {
    vp_pose_init (&res->pose);
    memcpy (t->res_norm, t->mean_out, sizeof (double) * 2 * t->n_out);
  }
  {
    double x0, y0, x1, y1;

    bounds_of (t->res_all, t->n, &x0, &y0, &x1, &y1);
    res->box.x = (gint) floor (x0);
    res->box.y = (gint) floor (y0);
    res->box.width = (gint) ceil (x1) - res->box.x;
    res->box.height = (gint) ceil (y1) - res->box.y;
  }
}

/* Learns the spring mesh from a well-tracked frame. */
static void
observe_springs (VpTracker *t)
{
  VpPose p;

  if (!vp_shape_pose (t->x, t->mean_all, t->n, &p, t->tmp))
    return;
  vp_springs_observe (t->springs, t->tmp, SPRING_HORIZON);
  if (vp_springs_n_observed (t->springs) % SPRING_EVERY == 0)
    vp_springs_reestimate (t->springs, SPRING_EVERY);
}

/* Searches the frame for the face: round roi first when given, then all of
 * it. Starts tracking when found. Returns the faces seen, −1 on error. */
static gint
search (VpTracker *t, const VpCvView *frame, const VpCvRect *roi, GError **error)
{
  VpCvRect face;
  gint n = 0;

  if (roi) {
    /* round the last position: at the zoom the face was tracked at */
    if (!vp_cv_gray_set_zoomed (t->gray, frame, t->zoom, roi, error))
      return -1;
    n = detect (t, roi, &face, error);
  }
  if (n == 0) {
    /* everywhere: at the frame's own size (the zoom is chosen again when
     * the face is found) */
    if (t->zoom != 1)
      zoom_to (t, 1);
    if (!t->gray_full) {
      if (!vp_cv_gray_set_zoomed (t->gray, frame, 1, NULL, error))
        return -1;
      t->gray_full = TRUE;
    }
    n = detect (t, NULL, &face, error);
  }
  if (n > 0 && t->face_index >= n)
    return n;
  if (n > 0 && !init_from_box (t, &face, error))
    return -1;
  return n;
}

/* The zoom for a face that has just been found: the current one while it
 * gives the face ZOOM_SCALE pixels per face unit and one less would not
 * (each within ZOOM_HYSTERESIS), else the least that gives it
 * ZOOM_HYSTERESIS · ZOOM_SCALE. */
static gint
wanted_zoom (const VpTracker *t)
{
  /* frame pixels per face unit */
  double s = t->key_pose.scale * t->face_spread / t->zoom;
  gint z;

  if (!(s > 0) || !isfinite (s))
    return t->zoom;
  if (s * t->zoom >= ZOOM_HYSTERESIS * ZOOM_SCALE
      && (t->zoom == 1 || s * (t->zoom - 1) < ZOOM_SCALE / ZOOM_HYSTERESIS))
    return t->zoom;
  z = (gint) ceil (ZOOM_HYSTERESIS * ZOOM_SCALE / s);
  return CLAMP (z, 1, t->max_zoom);
}

/* Tracks at another zoom from this frame on: the frame is converted again,
 * and the detection box carried over to start the face again in it. */
static gboolean
set_zoom (VpTracker *t, gint zoom, const VpCvView *frame, GError **error)
{
  /* (pixel edges scale by the ratio: a frame pixel is zoom² work pixels) */
  const double r = (double) zoom / t->zoom;
  VpCvRect *b = &t->face_box, around;

  zoom_to (t, zoom);
  b->x = (gint) lround (b->x * r);
  b->y = (gint) lround (b->y * r);
  b->width = MAX ((gint) lround (b->width * r), 1);
  b->height = MAX ((gint) lround (b->height * r), 1);
  t->tracking = FALSE;
  /* only round the face: the predictor and the keyframe look no further */
  around.x = b->x - b->width - REGION_EXTRA;
  around.y = b->y - b->height - REGION_EXTRA;
  around.width = 3 * b->width + 2 * REGION_EXTRA;
  around.height = 3 * b->height + 2 * REGION_EXTRA;
  t->gray_full = FALSE;
  return vp_cv_gray_set_zoomed (t->gray, frame, zoom, &around, error);
}

/* A tracked face whose keyframe was just renewed, at another zoom: its
 * points carried over, this frame converted again and made the keyframe
 * (the previous frame's pyramid is of the old zoom: not tracked from). */
static gboolean
rezoom_tracking (VpTracker *t, gint zoom, const VpCvView *frame, GError **error)
{
  VpCvRect r;

  to_source (t, t->x, t->n, t->tmp);
  zoom_to (t, zoom);
  to_work (t, t->tmp, t->n, t->x);
  /* the pixels the next frame's tracking looks at, as every frame does */
  track_region (t, &r);
  r.x -= REGION_EXTRA;
  r.y -= REGION_EXTRA;
  r.width += 2 * REGION_EXTRA;
  r.height += 2 * REGION_EXTRA;
  t->gray_full = FALSE;
  if (!vp_cv_gray_set_zoomed (t->gray, frame, zoom, &r, error))
    return FALSE;
  return set_keyframe (t, NULL, error);
}

gboolean
vp_tracker_process (VpTracker *t, const VpCvView *frame, VpTrackResult *res, GError **error)
{
  guint flags = 0;
  double confidence = 0.0;
  gboolean from_points = FALSE;

  g_return_val_if_fail (t != NULL && frame != NULL && res != NULL, FALSE);
  memset (res, 0, sizeof (*res));
  res->n_faces = -1;
  t->target_prev = t->target_ok;
  t->target_ok = t->target_now = FALSE;
  if (frame->width != t->frame_w || frame->height != t->frame_h) {
    if (t->frame_w != 0) {
      /* a new frame size: the points and keyframe mean nothing any more
       * (the first frame's points neither) — detect again */
      t->tracking = FALSE;
      t->init_pending = FALSE;
      t->lost_frames = 0;
    }
    t->frame_w = frame->width;
    t->frame_h = frame->height;
    zoom_to (t, 1);
  }
  if (!t->tracking && !t->init_pending && t->zoom != 1)
    zoom_to (t, 1);     /* a search of the whole frame: at its own size */
  if (t->tracking) {
    /* only the pixels round the face (with room for the next frame's
     * region too), the rest is not looked at */
    VpCvRect r;

    track_region (t, &t->roi);
    r.x = t->roi.x - REGION_EXTRA;
    r.y = t->roi.y - REGION_EXTRA;
    r.width = t->roi.width + 2 * REGION_EXTRA;
    r.height = t->roi.height + 2 * REGION_EXTRA;
    if (!vp_cv_gray_set_zoomed (t->gray, frame, t->zoom, &r, error))
      return FALSE;
    t->gray_full = FALSE;
  } else {
    if (!vp_cv_gray_set_zoomed (t->gray, frame, t->zoom, NULL, error))
      return FALSE;
    t->gray_full = TRUE;
  }
  t->new_key = FALSE;

  if (t->tracking) {
    double c = track_step (t, error);

    if (c < 0)
      return FALSE;
    if (c >= t->min_confidence && c > 0) {
      flags = VP_TRACK_FOUND | VP_TRACK_TRACKED;
      confidence = c;
      /* the face has grown or shrunk (a keyframe for its new scale): the
       * zoom it wants now */
      if (t->new_key) {
        gint z = wanted_zoom (t);

        if (z != t->zoom && !rezoom_tracking (t, z, frame, error))
          return FALSE;
      }
    } else {
      /* lost it: look again round the last position, then everywhere */
      double x0, y0, x1, y1, w, h;
      VpCvRect roi;

      t->tracking = FALSE;
      bounds_of (t->x, t->n, &x0, &y0, &x1, &y1);
      w = x1 - x0;
      h = y1 - y0;
      roi.x = (gint) (x0 - w);
      roi.y = (gint) (y0 - 1.5 * h);
      roi.width = (gint) (3 * w);
      roi.height = (gint) (3.5 * h);
      res->n_faces = search (t, frame, &roi, error);
      if (res->n_faces < 0)
        return FALSE;
    }
  } else if (t->init_pending) {
    gint n = -1;

    from_points = TRUE;
    if (!init_from_points (t, &n, error))
      return FALSE;
    res->n_faces = n;
  } else if (t->lost_frames % t->detect_interval == 0 && (t->lm || t->have_rel)) {
    res->n_faces = search (t, frame, NULL, error);
    if (res->n_faces < 0)
      return FALSE;
  }
  /* a face found on this frame: at the zoom its size wants (once; the
   * face is found again in the frame converted at that zoom) */
  if (!(flags & VP_TRACK_FOUND) && t->tracking) {
    gint z = wanted_zoom (t);

    if (z != t->zoom) {
      if (!set_zoom (t, z, frame, error))
        return FALSE;
      if (from_points) {
        gint n = -1;

        if (!init_from_points (t, &n, error))
          return FALSE;
        res->n_faces = n;
      } else if (!init_from_box (t, &t->face_box, error)) {
        return FALSE;
      }
    }
  }
  if (!(flags & VP_TRACK_FOUND) && t->tracking) {
    /* (re)initialised on this frame */
    flags = VP_TRACK_FOUND | VP_TRACK_DETECTED | VP_TRACK_NEW_KEY;
    confidence = 1.0;
  }
  if (t->new_key)
    flags |= VP_TRACK_NEW_KEY;

  if (flags & VP_TRACK_FOUND) {
    t->lost_frames = 0;
    if ((flags & VP_TRACK_TRACKED) && confidence >= 0.5)
      observe_springs (t);
  } else {
    t->lost_frames++;
  }
  fill_result (t, flags, confidence, res);
  /* this frame is the next one's previous */
  vp_cv_gray_swap (t->prev, t->gray);
  t->target_ok = t->target_now;
  return TRUE;
}
