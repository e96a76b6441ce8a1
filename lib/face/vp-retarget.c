/* voicepuppet — retargeting the puppet's motion onto another face. */
#include "vp-retarget.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"
#include "face/vp-layout.h"

#define N68 VP_IBUG68_N_POINTS
/* Frames after which the running rest shape becomes an exponential mean. */
#define ACTOR_WINDOW 300

/* Features with their own scale. */
typedef enum {
  FEAT_NONE,
  FEAT_MOUTH,
  FEAT_EYE_L,
  FEAT_EYE_R,
  FEAT_BROW_L,
  FEAT_BROW_R,
  N_FEATS
} Feature;

/* Groups for filling in missing points: jaw, brow L, brow R, nose, eye L,
 * eye R, outer lips, inner lips. */
static guint
group_of (guint id)
{
  if (id <= 16) return 0;
  if (id <= 21) return 1;
  if (id <= 26) return 2;
  if (id <= 35) return 3;
  if (id <= 41) return 4;
  if (id <= 47) return 5;
  if (id <= 59) return 6;
  return 7;
}

static Feature
feature_of (guint id)
{
  if (id >= 48) return FEAT_MOUTH;
  if (id >= 42) return FEAT_EYE_R;
  if (id >= 36) return FEAT_EYE_L;
  if (id >= 22 && id <= 26) return FEAT_BROW_R;
  if (id >= 17 && id <= 21) return FEAT_BROW_L;
  return FEAT_NONE;
}

/* Points rigid with the skull, for placing a moving face: nose, eye
 * corners, the ends of the jaw line. */
static const guint stable_ids[] = { 0, 16, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45 };

struct _VpRetarget {
  guint    n_points;
  guint   *ids;             /* n_points iBUG numbers */
  double  *mean;            /* 2 × n_points */
  double   mean68[2 * N68]; /* the puppet's mean, completed */
  gint     slot[N68];       /* index into the stream's points, −1 when missing */
  /* missing points: displacement = w0·D[nb0] + w1·D[nb1] (stream indices, −1 = none) */
  gint     nb[N68][2];
  double   nw[N68][2];

  /* still mode target */
  gboolean     have_target;
  double       target[2 * N68];
  VpRetargetSim sim;         /* puppet frame → target (last used) */
  double       kx[N_FEATS], ky[N_FEATS];

  /* head motion reference */
  gboolean have_ref;
  double   ref_tx, ref_ty, ref_scale, ref_rot;

  /* video mode: running rest shape in the puppet frame */
  guint64  actor_frames;
  double   actor_mean[2 * N68];
};

void
vp_retarget_config_init (VpRetargetConfig *config)
{
  config->exaggeration = 1.0;
  config->regions = VP_REGIONS_FACE;
  config->region_scale = TRUE;
  config->head_motion = FALSE;
}

/* ---- similarities ------------------------------------------------------ */

gboolean
vp_retarget_sim_fit (const double *src, const double *dst, const guint *ids, guint n,
    VpRetargetSim *sim)
{
  double msx = 0, msy = 0, mdx = 0, mdy = 0, ss = 0, pa = 0, pb = 0;

  if (n == 0)
    return FALSE;
  for (guint k = 0; k < n; k++) {
    guint i = ids ? ids[k] : k;

    msx += src[2 * i];
    msy += src[2 * i + 1];
    mdx += dst[2 * i];
    mdy += dst[2 * i + 1];
  }
  msx /= n;
  msy /= n;
  mdx /= n;
  mdy /= n;
  for (guint k = 0; k < n; k++) {
    guint i = ids ? ids[k] : k;
    double sx = src[2 * i] - msx, sy = src[2 * i + 1] - msy;
    double dx = dst[2 * i] - mdx, dy = dst[2 * i + 1] - mdy;

    ss += sx * sx + sy * sy;
    pa += sx * dx + sy * dy;
    pb += sx * dy - sy * dx;
  }
  if (!(ss > 1e-12) || !isfinite (ss))
    return FALSE;
  sim->a = pa / ss;
  sim->b = pb / ss;
  sim->tx = mdx - (sim->a * msx - sim->b * msy);
  sim->ty = mdy - (sim->b * msx + sim->a * msy);
  return isfinite (sim->a) && isfinite (sim->b) && (sim->a != 0 || sim->b != 0);
}

void
vp_retarget_sim_apply (const VpRetargetSim *sim, double x, double y, double *ox, double *oy)
{
  *ox = sim->a * x - sim->b * y + sim->tx;
  *oy = sim->b * x + sim->a * y + sim->ty;
}

gboolean
vp_retarget_sim_invert (const VpRetargetSim *sim, VpRetargetSim *inv)
{
  double s2 = sim->a * sim->a + sim->b * sim->b;

  if (!(s2 > 0))
    return FALSE;
  inv->a = sim->a / s2;
  inv->b = -sim->b / s2;
  inv->tx = -(inv->a * sim->tx - inv->b * sim->ty);
  inv->ty = -(inv->b * sim->tx + inv->a * sim->ty);
  return TRUE;
}

/* ---- the puppet's side ------------------------------------------------- */

VpRetarget *
vp_retarget_new (guint n_points, const guint *ids, const double *mean, GError **error)
{
  const double *canon = vp_layout_ibug68_mean ();
  VpRetarget *rt;
  VpRetargetSim sim;

  double canon_subset[2 * N68];

  if (n_points < 3 || n_points > N68 || ids == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "retargeting needs 3 to %d face points, not %u", N68, n_points);
    return NULL;
  }
  if (mean == NULL) {
    for (guint k = 0; k < n_points; k++) {
      if (ids[k] >= N68) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "face point %u has iBUG number %u, which is out of range", k, ids[k]);
        return NULL;
      }
      canon_subset[2 * k] = canon[2 * ids[k]];
      canon_subset[2 * k + 1] = canon[2 * ids[k] + 1];
    }
    mean = canon_subset;
  }
  rt = g_new0 (VpRetarget, 1);
  for (guint i = 0; i < N68; i++)
    rt->slot[i] = -1;
  for (guint k = 0; k < n_points; k++) {
    if (ids[k] >= N68 || rt->slot[ids[k]] >= 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "face point %u has iBUG number %u, which is out of range or repeated", k, ids[k]);
      g_free (rt);
      return NULL;
    }
    if (!isfinite (mean[2 * k]) || !isfinite (mean[2 * k + 1])) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the mean face's point %u is not finite", k);
      g_free (rt);
      return NULL;
    }
    rt->slot[ids[k]] = (gint) k;
  }
  /* the canonical face fitted to the present points fills the rest */
  {
    double tmp[2 * N68];
    guint present[N68];

    for (guint k = 0; k < n_points; k++) {
      present[k] = ids[k];
      tmp[2 * ids[k]] = mean[2 * k];
      tmp[2 * ids[k] + 1] = mean[2 * k + 1];
    }
    if (!vp_retarget_sim_fit (canon, tmp, present, n_points, &sim)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the puppet's mean face is degenerate (its points coincide)");
      g_free (rt);
      return NULL;
    }
  }
  rt->n_points = n_points;
  rt->ids = g_memdup2 (ids, sizeof (guint) * n_points);
  rt->mean = g_memdup2 (mean, sizeof (double) * 2 * n_points);
  for (guint i = 0; i < N68; i++) {
    if (rt->slot[i] >= 0) {
      rt->mean68[2 * i] = mean[2 * rt->slot[i]];
      rt->mean68[2 * i + 1] = mean[2 * rt->slot[i] + 1];
    } else {
      vp_retarget_sim_apply (&sim, canon[2 * i], canon[2 * i + 1], &rt->mean68[2 * i],
          &rt->mean68[2 * i + 1]);
    }
  }
  /* neighbours of missing points: the two nearest present points of the
   * same group (lips fall back on the other lip contour) */
  for (guint i = 0; i < N68; i++) {
    double best[2] = { G_MAXDOUBLE, G_MAXDOUBLE };

    rt->nb[i][0] = rt->nb[i][1] = -1;
    rt->nw[i][0] = rt->nw[i][1] = 0;
    if (rt->slot[i] >= 0)
      continue;
    for (guint pass = 0; pass < 2 && rt->nb[i][0] < 0; pass++)
      for (guint j = 0; j < N68; j++) {
        gboolean same = pass == 0 ? group_of (j) == group_of (i)
            : (group_of (i) >= 6 && group_of (j) >= 6);
        double d;

        if (rt->slot[j] < 0 || !same)
          continue;
        d = hypot (rt->mean68[2 * j] - rt->mean68[2 * i], rt->mean68[2 * j + 1] - rt->mean68[2 * i + 1]);
        if (d < best[0]) {
          best[1] = best[0];
          rt->nb[i][1] = rt->nb[i][0];
          best[0] = d;
          rt->nb[i][0] = rt->slot[j];
        } else if (d < best[1]) {
          best[1] = d;
          rt->nb[i][1] = rt->slot[j];
        }
      }
    if (rt->nb[i][0] >= 0 && rt->nb[i][1] >= 0) {
      double w0 = 1.0 / MAX (best[0], 1e-9), w1 = 1.0 / MAX (best[1], 1e-9);

      rt->nw[i][0] = w0 / (w0 + w1);
      rt->nw[i][1] = w1 / (w0 + w1);
    } else if (rt->nb[i][0] >= 0) {
      rt->nw[i][0] = 1.0;
    }
  }
  for (guint f = 0; f < N_FEATS; f++)
    rt->kx[f] = rt->ky[f] = 1.0;
  rt->sim.a = 1;
  return rt;
}

void
vp_retarget_free (VpRetarget *rt)
{
  if (rt == NULL)
    return;
  g_free (rt->ids);
  g_free (rt->mean);
  g_free (rt);
}

guint
vp_retarget_n_points (const VpRetarget *rt)
{
  return rt->n_points;
}

const double *
vp_retarget_mean68 (const VpRetarget *rt)
{
  return rt->mean68;
}

void
vp_retarget_similarity (const VpRetarget *rt, VpRetargetSim *sim)
{
  *sim = rt->sim;
}

/* ---- per-feature scale ---------------------------------------------------- */

static void
extent (const double *xy, guint first, guint last, double *w, double *h)
{
  double x0 = G_MAXDOUBLE, x1 = -G_MAXDOUBLE, y0 = G_MAXDOUBLE, y1 = -G_MAXDOUBLE;

  for (guint i = first; i <= last; i++) {
    x0 = MIN (x0, xy[2 * i]);
    x1 = MAX (x1, xy[2 * i]);
    y0 = MIN (y0, xy[2 * i + 1]);
    y1 = MAX (y1, xy[2 * i + 1]);
  }
  *w = x1 - x0;
  *h = y1 - y0;
}

/* Lid opening of an eye: lower lid below upper lid, averaged. */
static double
eye_opening (const double *xy, guint first)
{
  return 0.5 * ((xy[2 * (first + 5) + 1] - xy[2 * (first + 1) + 1])
      + (xy[2 * (first + 4) + 1] - xy[2 * (first + 2) + 1]));
}

static double
ratio (double target, double puppet, double lo, double hi)
{
  if (!(puppet > 1e-9) || !isfinite (target))
    return 1.0;
  return CLAMP (target / puppet, lo, hi);
}

/* shape: the target's landmarks in the puppet's frame (pose removed). */
static void
feature_scales (VpRetarget *rt, const double *shape)
{
  const double *m = rt->mean68;
  double tw, th, pw, ph;

  extent (shape, 48, 59, &tw, &th);
  extent (m, 48, 59, &pw, &ph);
  rt->kx[FEAT_MOUTH] = ratio (tw, pw, 0.5, 2.0);
  rt->ky[FEAT_MOUTH] = ratio (th, ph, 0.5, 2.0);
  for (guint e = 0; e < 2; e++) {
    guint first = e == 0 ? 36 : 42;
    Feature f = e == 0 ? FEAT_EYE_L : FEAT_EYE_R;

    extent (shape, first, first + 5, &tw, &th);
    extent (m, first, first + 5, &pw, &ph);
    rt->kx[f] = ratio (tw, pw, 0.5, 2.0);
    rt->ky[f] = ratio (eye_opening (shape, first), eye_opening (m, first), 0.25, 4.0);
  }
  for (guint e = 0; e < 2; e++) {
    guint first = e == 0 ? 17 : 22;
    Feature f = e == 0 ? FEAT_BROW_L : FEAT_BROW_R;

    extent (shape, first, first + 4, &tw, &th);
    extent (m, first, first + 4, &pw, &ph);
    rt->kx[f] = rt->ky[f] = ratio (tw, pw, 0.5, 2.0);
  }
}

static void
shape_in_puppet_frame (const VpRetargetSim *sim, const double *xy, double *out)
{
  VpRetargetSim inv;

  vp_retarget_sim_invert (sim, &inv);
  for (guint i = 0; i < N68; i++)
    vp_retarget_sim_apply (&inv, xy[2 * i], xy[2 * i + 1], &out[2 * i], &out[2 * i + 1]);
}

gboolean
vp_retarget_set_target (VpRetarget *rt, const double *rest68)
{
  double shape[2 * N68];

  for (guint i = 0; i < 2 * N68; i++)
    if (!isfinite (rest68[i]))
      return FALSE;
  if (!vp_retarget_sim_fit (rt->mean68, rest68, NULL, N68, &rt->sim))
    return FALSE;
  memcpy (rt->target, rest68, sizeof (rt->target));
  shape_in_puppet_frame (&rt->sim, rest68, shape);
  feature_scales (rt, shape);
  rt->have_target = TRUE;
  rt->have_ref = FALSE;
  return TRUE;
}

/* ---- displacement ---------------------------------------------------------- */

static gboolean
selected (VpRegions regions, guint id)
{
  switch (regions) {
    case VP_REGIONS_MOUTH:
      return id >= 48;
    case VP_REGIONS_LOWER:
      return id >= 48 || id <= 16;
    case VP_REGIONS_FACE:
    default:
      return TRUE;
  }
}

/* The puppet's displacement of every iBUG point, in its frame. */
static void
puppet_displacement (const VpRetarget *rt, const float *points, double *d)
{
  double own[2 * N68];

  for (guint k = 0; k < rt->n_points; k++) {
    double dx = (double) points[2 * k] - rt->mean[2 * k];
    double dy = (double) points[2 * k + 1] - rt->mean[2 * k + 1];

    own[2 * k] = isfinite (dx) ? dx : 0;
    own[2 * k + 1] = isfinite (dy) ? dy : 0;
  }
  for (guint i = 0; i < N68; i++) {
    if (rt->slot[i] >= 0) {
      d[2 * i] = own[2 * rt->slot[i]];
      d[2 * i + 1] = own[2 * rt->slot[i] + 1];
    } else {
      d[2 * i] = d[2 * i + 1] = 0;
      for (guint j = 0; j < 2; j++)
        if (rt->nb[i][j] >= 0) {
          d[2 * i] += rt->nw[i][j] * own[2 * rt->nb[i][j]];
          d[2 * i + 1] += rt->nw[i][j] * own[2 * rt->nb[i][j] + 1];
        }
    }
  }
}

/* Keeps lips and lids from passing through each other: along the face's
 * down vector, each upper/lower pair keeps a small gap (or the source's gap
 * when that is smaller). Lips that would cross are moved apart as wholes
 * (upper lip up, lower lip down, corners in place), so they keep their
 * thickness; a lid that would cross stops at the lower lid. */
static void
keep_apart (double *dst, const double *src, const VpRetargetSim *sim)
{
  static const guint lip_pairs[3][2] = { { 61, 67 }, { 62, 66 }, { 63, 65 } };
  static const guint upper_lip[8] = { 49, 50, 51, 52, 53, 61, 62, 63 };
  static const guint lower_lip[8] = { 55, 56, 57, 58, 59, 65, 66, 67 };
  static const guint lid_pairs[2][2][2] = { { { 37, 41 }, { 38, 40 } }, { { 43, 47 }, { 44, 46 } } };
  double s = hypot (sim->a, sim->b);
  double ux = -sim->b / s, uy = sim->a / s;
  double mouth_w = hypot (src[2 * 54] - src[2 * 48], src[2 * 54 + 1] - src[2 * 48 + 1]);
  double excess = 0;

#define GAP(xy, a, b) (((xy)[2 * (b)] - (xy)[2 * (a)]) * ux + ((xy)[2 * (b) + 1] - (xy)[2 * (a) + 1]) * uy)
  for (guint k = 0; k < 3; k++) {
    guint a = lip_pairs[k][0], b = lip_pairs[k][1];
    double min_gap = MIN (GAP (src, a, b), MAX (0.5, 0.015 * mouth_w));

    excess = MAX (excess, min_gap - GAP (dst, a, b));
  }
  if (excess > 0) {
    for (guint k = 0; k < 8; k++) {
      dst[2 * upper_lip[k]] -= 0.5 * excess * ux;
      dst[2 * upper_lip[k] + 1] -= 0.5 * excess * uy;
      dst[2 * lower_lip[k]] += 0.5 * excess * ux;
      dst[2 * lower_lip[k] + 1] += 0.5 * excess * uy;
    }
  }
  for (guint e = 0; e < 2; e++) {
    guint c0 = e == 0 ? 36 : 42, c3 = c0 + 3;
    double eye_w = hypot (src[2 * c3] - src[2 * c0], src[2 * c3 + 1] - src[2 * c0 + 1]);

    excess = 0;
    for (guint k = 0; k < 2; k++) {
      guint a = lid_pairs[e][k][0], b = lid_pairs[e][k][1];
      double min_gap = MIN (GAP (src, a, b), MAX (0.5, 0.04 * eye_w));

      excess = MAX (excess, min_gap - GAP (dst, a, b));
    }
    if (excess > 0)
      for (guint k = 0; k < 2; k++) {
        guint a = lid_pairs[e][k][0];

        dst[2 * a] -= excess * ux;
        dst[2 * a + 1] -= excess * uy;
      }
  }
#undef GAP
}

/* dst[i] = rest[i] + exaggeration · S_lin(K · D[i]) over the selected points. */
static void
displace (const VpRetarget *rt, const VpRetargetConfig *config, const double *rest,
    const double *d, double *dst)
{
  const VpRetargetSim *s = &rt->sim;
  double ex = config->exaggeration;

  for (guint i = 0; i < N68; i++) {
    double dx, dy;
    Feature f;

    dst[2 * i] = rest[2 * i];
    dst[2 * i + 1] = rest[2 * i + 1];
    if (!selected (config->regions, i))
      continue;
    f = config->region_scale ? feature_of (i) : FEAT_NONE;
    dx = ex * (f == FEAT_NONE ? 1.0 : rt->kx[f]) * d[2 * i];
    dy = ex * (f == FEAT_NONE ? 1.0 : rt->ky[f]) * d[2 * i + 1];
    dst[2 * i] += s->a * dx - s->b * dy;
    dst[2 * i + 1] += s->b * dx + s->a * dy;
  }
}

void
vp_retarget_reset_head (VpRetarget *rt)
{
  rt->have_ref = FALSE;
}

static void
identity (double *head)
{
  head[0] = 1;
  head[1] = 0;
  head[2] = 0;
  head[3] = 0;
  head[4] = 1;
  head[5] = 0;
}

/* Head motion relative to the first pose: rotation and scale about the
 * target's face centre, translation in face units. */
static void
head_motion (VpRetarget *rt, const float *pose, double *head)
{
  double tx = pose[0], ty = pose[1], sc = pose[2], rot = pose[3];
  double rho, dth, s_t, cx, cy, c, sn, mx, my;

  identity (head);
  if (!isfinite (tx) || !isfinite (ty) || !isfinite (sc) || !isfinite (rot) || !(sc > 1e-6))
    return;
  if (!rt->have_ref) {
    rt->have_ref = TRUE;
    rt->ref_tx = tx;
    rt->ref_ty = ty;
    rt->ref_scale = sc;
    rt->ref_rot = rot;
    return;
  }
  rho = CLAMP (sc / rt->ref_scale, 0.5, 2.0);
  dth = CLAMP (rot - rt->ref_rot, -G_PI / 3, G_PI / 3);
  s_t = hypot (rt->sim.a, rt->sim.b);
  mx = CLAMP ((tx - rt->ref_tx) / rt->ref_scale, -2.0, 2.0) * s_t;
  my = CLAMP ((ty - rt->ref_ty) / rt->ref_scale, -2.0, 2.0) * s_t;
  cx = rt->sim.tx;      /* the image of the puppet frame's origin: the face centre */
  cy = rt->sim.ty;
  c = rho * cos (dth);
  sn = rho * sin (dth);
  head[0] = c;
  head[1] = -sn;
  head[2] = cx - c * cx + sn * cy + mx;
  head[3] = sn;
  head[4] = c;
  head[5] = cy - sn * cx - c * cy + my;
}

void
vp_retarget_apply (VpRetarget *rt, const VpRetargetConfig *config, const float *points,
    const float *pose, double *dst68, double *head)
{
  double d[2 * N68];
  double h[6];

  identity (h);
  if (!rt->have_target) {
    memset (dst68, 0, sizeof (double) * 2 * N68);
    if (head)
      memcpy (head, h, sizeof (h));
    return;
  }
  if (points != NULL)
    puppet_displacement (rt, points, d);
  else
    memset (d, 0, sizeof (d));
  displace (rt, config, rt->target, d, dst68);
  keep_apart (dst68, rt->target, &rt->sim);
  if (config->head_motion && pose != NULL) {
    head_motion (rt, pose, h);
    for (guint i = 0; i < N68; i++) {
      double x = dst68[2 * i], y = dst68[2 * i + 1];

      dst68[2 * i] = h[0] * x + h[1] * y + h[2];
      dst68[2 * i + 1] = h[3] * x + h[4] * y + h[5];
    }
  }
  if (head)
    memcpy (head, h, sizeof (h));
}

/* ---- video mode ------------------------------------------------------------ */

void
vp_retarget_reset_actor (VpRetarget *rt)
{
  rt->actor_frames = 0;
}

gboolean
vp_retarget_apply_video (VpRetarget *rt, const VpRetargetConfig *config,
    const float *actor, const float *points, double *src68, double *dst68)
{
  double shape[2 * N68], rest[2 * N68], d[2 * N68], actor68[2 * N68];
  double k;
  gboolean finite = TRUE;

  for (guint i = 0; i < 2 * N68; i++) {
    actor68[i] = actor[i];
    finite = finite && isfinite (actor68[i]) && fabs (actor68[i]) < 1e6;
  }
  memcpy (src68, actor68, sizeof (actor68));
  memcpy (dst68, actor68, sizeof (actor68));
  if (!finite)
    return FALSE;
  if (!vp_retarget_sim_fit (rt->mean68, actor68, stable_ids, G_N_ELEMENTS (stable_ids), &rt->sim))
    return FALSE;
  shape_in_puppet_frame (&rt->sim, actor68, shape);
  rt->actor_frames++;
  k = 1.0 / (double) MIN (rt->actor_frames, ACTOR_WINDOW);
  for (guint i = 0; i < 2 * N68; i++)
    rt->actor_mean[i] = rt->actor_frames == 1 ? shape[i]
        : rt->actor_mean[i] + k * (shape[i] - rt->actor_mean[i]);
  feature_scales (rt, rt->actor_mean);

  /* rest: the frame's own points, the selected regions at their mean shape */
  for (guint i = 0; i < N68; i++) {
    if (selected (config->regions, i)) {
      vp_retarget_sim_apply (&rt->sim, rt->actor_mean[2 * i], rt->actor_mean[2 * i + 1],
          &rest[2 * i], &rest[2 * i + 1]);
    } else {
      rest[2 * i] = actor68[2 * i];
      rest[2 * i + 1] = actor68[2 * i + 1];
    }
  }
  if (points != NULL)
    puppet_displacement (rt, points, d);
  else
    memset (d, 0, sizeof (d));
  displace (rt, config, rest, d, dst68);
  keep_apart (dst68, actor68, &rt->sim);
  return TRUE;
}

void
vp_retarget_describe (const VpRetarget *rt, const double *xy68, float *pose, float *points,
    float *image_points, gint *box)
{
  VpRetargetSim sim, inv;
  double x0 = G_MAXDOUBLE, y0 = G_MAXDOUBLE, x1 = -G_MAXDOUBLE, y1 = -G_MAXDOUBLE;

  for (guint i = 0; i < N68; i++) {
    image_points[2 * i] = (float) xy68[2 * i];
    image_points[2 * i + 1] = (float) xy68[2 * i + 1];
    x0 = MIN (x0, xy68[2 * i]);
    x1 = MAX (x1, xy68[2 * i]);
    y0 = MIN (y0, xy68[2 * i + 1]);
    y1 = MAX (y1, xy68[2 * i + 1]);
  }
  if (x0 <= x1 && y0 <= y1 && fabs (x0) < 1e7 && fabs (x1) < 1e7 && fabs (y0) < 1e7
      && fabs (y1) < 1e7) {
    box[0] = (gint) floor (x0);
    box[1] = (gint) floor (y0);
    box[2] = (gint) ceil (x1) - box[0];
    box[3] = (gint) ceil (y1) - box[1];
  } else {
    box[0] = box[1] = box[2] = box[3] = 0;
  }
  if (!vp_retarget_sim_fit (rt->mean68, xy68, NULL, N68, &sim) || !vp_retarget_sim_invert (&sim, &inv)) {
    pose[0] = pose[1] = pose[3] = 0;
    pose[2] = 1;
    memset (points, 0, sizeof (float) * 2 * N68);
    return;
  }
  pose[0] = (float) sim.tx;
  pose[1] = (float) sim.ty;
  pose[2] = (float) hypot (sim.a, sim.b);
  pose[3] = (float) atan2 (sim.b, sim.a);
  for (guint i = 0; i < N68; i++) {
    double x, y;

    vp_retarget_sim_apply (&inv, xy68[2 * i], xy68[2 * i + 1], &x, &y);
    points[2 * i] = (float) x;
    points[2 * i + 1] = (float) y;
  }
}
