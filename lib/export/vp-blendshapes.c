/* voicepuppet — ARKit-style blendshape weights from iBUG-68 landmarks.
 *
 * Each face is first made upright and unit-sized: rotated so that its eye
 * line (the midpoints of the eyes' corners, which the lids do not move) is
 * level, moved so that the line's centre is the origin, and scaled so that
 * the eyes are one apart. Every measure is then a distance in that frame (y
 * down), minus the same measure on the reference, over a full-scale span;
 * the weight is that, clamped to 0…1. So neither the head's roll nor the
 * face's size or place (pixels or the normalised frame) change a weight.
 * The spans (in inter-ocular distances) are the shape changes a weight of 1
 * stands for; docs/exports.md lists them. */
#include "vp-blendshapes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/vp-error.h"

/* ARKit's order (alphabetical within the face regions, as Apple lists them). */
static const gchar *const names[VP_N_BLENDSHAPES] = {
  "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
  "eyeSquintLeft", "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight",
  "eyeLookOutRight", "eyeLookUpRight", "eyeSquintRight", "eyeWideRight", "jawForward",
  "jawLeft", "jawRight", "jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft",
  "mouthRight", "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
  "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
  "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft",
  "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft",
  "mouthUpperUpRight", "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft",
  "browOuterUpRight", "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft",
  "noseSneerRight", "tongueOut",
};

enum {
  EYE_BLINK_L = 0, EYE_WIDE_L = 6, EYE_BLINK_R = 7, EYE_WIDE_R = 13, JAW_LEFT = 15, JAW_RIGHT,
  JAW_OPEN, MOUTH_CLOSE, MOUTH_FUNNEL, MOUTH_PUCKER, MOUTH_LEFT, MOUTH_RIGHT, SMILE_L, SMILE_R,
  FROWN_L, FROWN_R, STRETCH_L = 29, STRETCH_R, LOWER_DOWN_L = 37, LOWER_DOWN_R, UPPER_UP_L,
  UPPER_UP_R, BROW_DOWN_L, BROW_DOWN_R, BROW_INNER_UP, BROW_OUTER_UP_L, BROW_OUTER_UP_R,
};

/* Full-scale spans, in inter-ocular distances. */
#define SPAN_JAW       0.30   /* chin drop of a wide-open jaw */
#define SPAN_LIPS      0.25   /* inner-lip gap of lips that follow a wide-open jaw */
#define SPAN_ROUND     0.25   /* narrowing of the mouth, as a fraction of its width */
#define SPAN_OPEN      0.12   /* lip gap from which narrowed lips are a funnel, not a pucker */
#define SPAN_CORNER_UP 0.06   /* corner raise (smile) or drop (frown) against the nose tip, jaw aside */
#define SPAN_STRETCH   0.08   /* corner pulled out sideways */
#define SPAN_SHIFT     0.08   /* mouth or chin moved sideways */
#define SPAN_LIP       0.06   /* upper lip raised, lower lip pulled down, beyond the jaw */
#define SPAN_BROW_UP   0.12   /* brow raise */
#define SPAN_BROW_DOWN 0.06   /* brow lowering */
#define SPAN_WIDE      0.40   /* eye aperture grown by this fraction */
/* Corner (and lower-lip) drop per chin drop where the faces cannot tell (a
 * typical jaw: they lag the chin by about a quarter of its drop). */
#define DEFAULT_DRAG   0.27
/* A face whose rigid points (the nose 27–35 and the eyes' corners, which no
 * expression moves) lie further than this from the neutral face's, as an RMS
 * in inter-ocular distances (upright, unit-sized), is not measured: collapsed
 * or broken points, or a head turned far aside (the nose's parallax; about
 * 45 degrees, estimated, not measured). A yawn, a shout or raised brows do
 * not count against it. */
#define SHAPE_MAX      0.25

/* The measures on one upright, unit-sized face. */
typedef struct {
  double chin;          /* chin (8) below the eye line */
  double chin_x;        /* chin towards the subject's left (+x) of the nose tip (33) */
  double gap;           /* inner-lip gap: mean of 65–67 below mean of 61–63 */
  double width;         /* mouth corner to corner (48–54) */
  double mouth_x;       /* corners' midpoint towards the subject's left of the nose tip */
  double corner_up[2];  /* [subject right 48, left 54]: above the nose tip (negative) */
  double corner_out[2]; /* distance from the lips' centre line (51, 57) */
  double upper_lip[2];  /* [50, 52]: above the nose tip, negated (a raise is +) */
  double lower_lip[2];  /* [58, 56]: below the chin's line, i.e. 58/56 minus chin */
  double brow_inner[2]; /* [21, 22] above the eye line */
  double brow_outer[2]; /* [17, 26] */
  double brow_mid[2];   /* [19–21, 22–24] mean */
  double aperture[2];   /* [right 36–41, left 42–47] lower lid below upper lid */
} Measures;

/* An upright, unit-sized face: the iBUG points 8 and 17–67 (q[i] for point i). */
typedef struct {
  double x[68], y[68];
} Upright;

struct _VpBlendRef {
  guint     n_points;
  guint    *ids;
  gint      idx[68];    /* iBUG number → index into the points */
  Upright   neutral;    /* the neutral face, upright and unit-sized */
  double    drag[2];    /* how far the corners drop with the chin (a jaw opening is no frown) */
  double    lip_drag[2];/* how far the lower lip lags the chin (a jaw closing is no lowerDown) */
  Measures  rest;
};

const gchar *
vp_blendshape_name (guint k)
{
  return k < VP_N_BLENDSHAPES ? names[k] : NULL;
}

gint
vp_blendshape_index (const gchar *name)
{
  for (guint k = 0; k < VP_N_BLENDSHAPES; k++)
    if (g_strcmp0 (names[k], name) == 0)
      return (gint) k;
  return -1;
}


/* Makes p upright and unit-sized (the file's comment); FALSE when a point it
 * needs is not finite or the eyes coincide. */
static gboolean
upright (const VpBlendRef *ref, const float *p, Upright *q)
{
#define PX(i) ((double) p[2 * ref->idx[i]])
#define PY(i) ((double) p[2 * ref->idx[i] + 1])
  const double rx = 0.5 * (PX (36) + PX (39)), ry = 0.5 * (PY (36) + PY (39));
  const double lx = 0.5 * (PX (42) + PX (45)), ly = 0.5 * (PY (42) + PY (45));
  const double cx = 0.5 * (rx + lx), cy = 0.5 * (ry + ly), u = hypot (lx - rx, ly - ry);
  double c, s;

  if (!(u > 0.0) || !isfinite (u))
    return FALSE;
  c = (lx - rx) / u;
  s = (ly - ry) / u;
  for (guint i = 8; i < 68; i = i == 8 ? 17 : i + 1) {
    const double dx = PX (i) - cx, dy = PY (i) - cy;

    /* rotated by minus the eye line's angle, so the line is level */
    q->x[i] = (c * dx + s * dy) / u;
    q->y[i] = (-s * dx + c * dy) / u;
    if (!isfinite (q->x[i]) || !isfinite (q->y[i]))
      return FALSE;
  }
  /* the nose below the eyes: a face mirrored with its labels kept, or points
   * with y up, are upside down once the eye line is level; reflected about
   * it, the channels follow the points' labels */
  if (q->y[33] < 0.0)
    for (guint i = 8; i < 68; i = i == 8 ? 17 : i + 1)
      q->y[i] = -q->y[i];
  return TRUE;
#undef PX
#undef PY
}

static double
mean_y (const Upright *q, guint from, guint to)
{
  double s = 0.0;

  for (guint i = from; i <= to; i++)
    s += q->y[i];
  return s / (to - from + 1);
}

/* The measures of an upright face (the eye line is y = 0). */
static void
measure (const Upright *q, Measures *m)
{
  const double nose_x = q->x[33], nose_y = q->y[33];
  const double mid_x = 0.5 * (q->x[51] + q->x[57]);
  static const guint corner[2] = { 48, 54 }, upper[2] = { 50, 52 }, lower[2] = { 58, 56 };
  static const guint inner[2] = { 21, 22 }, outer[2] = { 17, 26 }, mid0[2] = { 19, 22 };
  static const guint lid[2][4] = { { 37, 41, 38, 40 }, { 43, 47, 44, 46 } };

  m->chin = q->y[8];
  m->chin_x = q->x[8] - nose_x;
  m->gap = mean_y (q, 65, 67) - mean_y (q, 61, 63);
  m->width = hypot (q->x[54] - q->x[48], q->y[54] - q->y[48]);
  m->mouth_x = 0.5 * (q->x[48] + q->x[54]) - nose_x;
  for (guint s = 0; s < 2; s++) {
    m->corner_up[s] = nose_y - q->y[corner[s]];
    m->corner_out[s] = fabs (q->x[corner[s]] - mid_x);
    m->upper_lip[s] = nose_y - q->y[upper[s]];
    m->lower_lip[s] = q->y[lower[s]] - q->y[8];
    m->brow_inner[s] = -q->y[inner[s]];
    m->brow_outer[s] = -q->y[outer[s]];
    m->brow_mid[s] = -mean_y (q, mid0[s], mid0[s] + 2);
    m->aperture[s] = 0.5 * (q->y[lid[s][1]] - q->y[lid[s][0]] + q->y[lid[s][3]]
        - q->y[lid[s][2]]);
  }
}

/* RMS distance of q's rigid points from the neutral face's. */
static double
shape_distance (const Upright *q, const Upright *neutral)
{
  static const guint rigid[] = { 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45 };
  double ss = 0.0;

  for (guint k = 0; k < G_N_ELEMENTS (rigid); k++) {
    const guint i = rigid[k];

    ss += (q->x[i] - neutral->x[i]) * (q->x[i] - neutral->x[i])
        + (q->y[i] - neutral->y[i]) * (q->y[i] - neutral->y[i]);
  }
  return sqrt (ss / G_N_ELEMENTS (rigid));
}

static int
cmp_double (gconstpointer a, gconstpointer b)
{
  double x = *(const double *) a, y = *(const double *) b;

  return (x > y) - (x < y);
}

/* Median of v[0..n), n ≥ 1 (reorders v). */
static double
median (double *v, guint n)
{
  g_assert (n > 0);
  qsort (v, n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The least-squares slope of y on x, clamped to 0…1; DEFAULT_DRAG when x
 * hardly varies (a single face, a still jaw). */
static double
fit_drag (const double *x, const double *y, guint n)
{
  double mx = 0, my = 0, sxx = 0, sxy = 0;

  for (guint k = 0; k < n; k++) {
    mx += x[k] / n;
    my += y[k] / n;
  }
  for (guint k = 0; k < n; k++) {
    sxx += (x[k] - mx) * (x[k] - mx);
    sxy += (x[k] - mx) * (y[k] - my);
  }
  return sxx > n * 1e-4 ? CLAMP (sxy / sxx, 0.0, 1.0) : DEFAULT_DRAG;
}

static gboolean
measures_finite (const Measures *m)
{
  const double *d = (const double *) m;

  for (guint i = 0; i < sizeof *m / sizeof (double); i++)
    if (!isfinite (d[i]))
      return FALSE;
  return TRUE;
}

gboolean
vp_blendshapes_layout_ok (const guint *ids, guint n_points, GError **error)
{
  /* the jaw line is not needed but for the chin */
  for (guint i = 8; i < 68; i = i == 8 ? 17 : i + 1) {
    gboolean have = FALSE;

    for (guint k = 0; k < n_points && !have; k++)
      have = ids[k] == i;
    if (!have) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "blendshapes need the iBUG-68 face points 17–67 and the chin (8): point %u is missing",
          i);
      return FALSE;
    }
  }
  return TRUE;
}

VpBlendRef *
vp_blend_ref_new (const guint *ids, guint n_points, const float *faces, guint n_faces,
                  GError **error)
{
  g_autoptr (VpBlendRef) ref = g_new0 (VpBlendRef, 1);
  g_autofree double *v = NULL, *x = NULL, *y = NULL, *gaps = NULL;
  g_autofree Upright *qs = NULL;
  g_autofree Measures *ms = NULL;
  guint n_use = 0, n_ok = 0, n_closed;

  if (!vp_blendshapes_layout_ok (ids, n_points, error))
    return NULL;
  ref->n_points = n_points;
  ref->ids = g_memdup2 (ids, sizeof *ids * n_points);
  for (guint i = 0; i < 68; i++)
    ref->idx[i] = -1;
  for (guint k = 0; k < n_points; k++)
    if (ids[k] < 68)
      ref->idx[ids[k]] = (gint) k;
  /* every face upright (faces with a point not finite, or whose eyes
   * coincide — a tracker's 0, 0 for a failed detection — are left out) */
  qs = g_new (Upright, MAX (n_faces, 1));
  for (guint f = 0; f < n_faces; f++)
    n_use += upright (ref, faces + (gsize) f * 2 * n_points, &qs[n_use]);
  if (n_use == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no face to take the neutral face from");
    return NULL;
  }
  /* the neutral face: the median of every coordinate of the upright faces,
   * then again without those not shaped like it (collapsed or broken points) */
  v = g_new (double, n_use);
  for (guint pass = 0; pass < 2; pass++) {
    if (pass == 1) {
      for (guint k = 0; k < n_use; k++)
        if (shape_distance (&qs[k], &ref->neutral) < SHAPE_MAX)
          qs[n_ok++] = qs[k];
      if (n_ok == 0) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "no usable face to take the neutral face from (their points are not shaped alike)");
        return NULL;
      }
    }
    for (guint i = 8; i < 68; i = i == 8 ? 17 : i + 1) {
      guint n = pass ? n_ok : n_use;

      for (guint k = 0; k < n; k++)
        v[k] = qs[k].x[i];
      ref->neutral.x[i] = median (v, n);
      for (guint k = 0; k < n; k++)
        v[k] = qs[k].y[i];
      ref->neutral.y[i] = median (v, n);
    }
  }
  measure (&ref->neutral, &ref->rest);
  if (!(ref->rest.width > 1e-6) || !(ref->rest.aperture[0] > 0) || !(ref->rest.aperture[1] > 0)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the neutral face has its mouth corners "
        "on top of each other or its eyes closed: it cannot be the face at rest");
    return NULL;
  }
  ms = g_new (Measures, n_ok);
  for (guint k = 0; k < n_ok; k++)
    measure (&qs[k], &ms[k]);
  x = g_new (double, n_ok);
  y = g_new (double, n_ok);
  gaps = g_new (double, n_ok);
  /* the jaw at rest: as high as it goes (the 5th percentile of the chin's
   * drop; lips also shut with the jaw part open, as for m, b, p in speech) */
  for (guint k = 0; k < n_ok; k++)
    x[k] = ms[k].chin;
  qsort (x, n_ok, sizeof *x, cmp_double);
  ref->rest.chin = x[(n_ok - 1) / 20];
  /* The corners and the lower lip ride on the jaw: how far they drop as it
   * opens is the least-squares slope of their height on the chin's over
   * these faces (speech is mostly jaw), DEFAULT_DRAG when the chin hardly
   * moves here. */
  for (guint k = 0; k < n_ok; k++)
    x[k] = ms[k].chin;
  for (guint s = 0; s < 2; s++) {
    for (guint k = 0; k < n_ok; k++)
      y[k] = -ms[k].corner_up[s];
    ref->drag[s] = fit_drag (x, y, n_ok);
    for (guint k = 0; k < n_ok; k++)
      y[k] = -ms[k].lower_lip[s];
    ref->lip_drag[s] = fit_drag (x, y, n_ok);
  }
  /* the lips and the corners at rest: over the tenth of the faces with the
   * smallest lip gap (at least one), each taken back to the jaw at rest */
  for (guint k = 0; k < n_ok; k++)
    gaps[k] = ms[k].gap;
  qsort (gaps, n_ok, sizeof *gaps, cmp_double);
  n_closed = MAX (1, n_ok / 10);
  ref->rest.gap = median (gaps, n_closed);
  for (guint s = 0; s < 2; s++) {
    guint n = 0, m = 0;

    for (guint k = 0; k < n_ok; k++)
      if (ms[k].gap <= gaps[n_closed - 1]) {
        double back = ms[k].chin - ref->rest.chin;

        x[n++] = ms[k].corner_up[s] + ref->drag[s] * back;
        y[m++] = ms[k].lower_lip[s] + ref->lip_drag[s] * back;
      }
    ref->rest.corner_up[s] = median (x, n);
    ref->rest.lower_lip[s] = median (y, m);
  }
  return g_steal_pointer (&ref);
}

VpBlendRef *
vp_blend_ref_new_from_puppet (const VpPuppet *puppet, GError **error)
{
  guint K = vp_puppet_total_states (puppet), f = 0;
  gsize size = 2 * (gsize) puppet->n_points;
  g_autofree float *faces = g_new (float, size * MAX (K, 1));
  g_autofree const double **coeffs = g_new0 (const double *, puppet->n_parts);

  for (guint p = 0; p < puppet->n_parts; p++)
    for (guint j = 0; j < puppet->parts[p].n_states; j++) {
      coeffs[p] = puppet->parts[p].face[j].mean;
      vp_puppet_points (puppet, coeffs, 1.0, faces + size * f++);
      coeffs[p] = NULL;
    }
  return vp_blend_ref_new (puppet->point_ids, puppet->n_points, faces, f, error);
}

VpBlendRef *
vp_blend_ref_new_from_track (const VpFaceTrack *track, GError **error)
{
  guint n = vp_face_track_n_frames (track);
  gsize size = 2 * (gsize) track->n_points;
  g_autofree float *faces = g_new (float, size * MAX (n, 1));

  for (guint i = 0; i < n; i++) {
    if (vp_face_track_frame (track, i)->flags & 1)
      memcpy (faces + size * i, vp_face_track_points (track, i), sizeof (float) * size);
    else
      for (gsize j = 0; j < size; j++)
        faces[size * i + j] = NAN;   /* no face: skipped */
  }
  return vp_blend_ref_new (track->point_ids, track->n_points, faces, n, error);
}

void
vp_blend_ref_free (VpBlendRef *ref)
{
  if (ref == NULL)
    return;
  g_free (ref->ids);
  g_free (ref);
}

static float
unit (double x)
{
  return (float) CLAMP (x, 0.0, 1.0);
}

gboolean
vp_blendshapes (const VpBlendRef *ref, const float *points, float out[VP_N_BLENDSHAPES])
{
  const Measures *r = &ref->rest;
  Measures m;
  Upright q;
  double jaw, lips, narrow, open;

  memset (out, 0, sizeof (float) * VP_N_BLENDSHAPES);
  if (!upright (ref, points, &q) || !(shape_distance (&q, &ref->neutral) < SHAPE_MAX))
    return FALSE;   /* not finite, collapsed or broken points */
  measure (&q, &m);
  if (!measures_finite (&m))
    return FALSE;

  jaw = (m.chin - r->chin) / SPAN_JAW;
  lips = (m.gap - r->gap) / SPAN_LIPS;
  out[JAW_OPEN] = unit (jaw);
  /* ARKit's mouthClose closes the lips against an open jaw */
  out[MOUTH_CLOSE] = unit (MIN (jaw, 1.0) - MAX (lips, 0.0));
  narrow = unit ((1.0 - m.width / r->width) / SPAN_ROUND);
  open = unit ((m.gap - r->gap) / SPAN_OPEN);
  out[MOUTH_PUCKER] = (float) (narrow * (1.0 - open));
  out[MOUTH_FUNNEL] = (float) (narrow * open);
  out[MOUTH_LEFT] = unit ((m.mouth_x - r->mouth_x) / SPAN_SHIFT);
  out[MOUTH_RIGHT] = unit (-(m.mouth_x - r->mouth_x) / SPAN_SHIFT);
  out[JAW_LEFT] = unit ((m.chin_x - r->chin_x) / SPAN_SHIFT);
  out[JAW_RIGHT] = unit (-(m.chin_x - r->chin_x) / SPAN_SHIFT);
  for (guint s = 0; s < 2; s++) {
    /* s = 0: the subject's right (ARKit "Right"), s = 1: left */
    const guint R = s == 0;
    double up = m.corner_up[s] - r->corner_up[s] + ref->drag[s] * (m.chin - r->chin);

    out[R ? SMILE_R : SMILE_L] = unit (up / SPAN_CORNER_UP);
    out[R ? FROWN_R : FROWN_L] = unit (-up / SPAN_CORNER_UP);
    out[R ? STRETCH_R : STRETCH_L] = unit ((m.corner_out[s] - r->corner_out[s]) / SPAN_STRETCH);
    out[R ? UPPER_UP_R : UPPER_UP_L] = unit ((m.upper_lip[s] - r->upper_lip[s]) / SPAN_LIP);
    out[R ? LOWER_DOWN_R : LOWER_DOWN_L] = unit ((m.lower_lip[s] - r->lower_lip[s]
            + ref->lip_drag[s] * (m.chin - r->chin)) / SPAN_LIP);
    out[R ? BROW_OUTER_UP_R : BROW_OUTER_UP_L] =
        unit ((m.brow_outer[s] - r->brow_outer[s]) / SPAN_BROW_UP);
    out[R ? BROW_DOWN_R : BROW_DOWN_L] = unit (-(m.brow_mid[s] - r->brow_mid[s]) / SPAN_BROW_DOWN);
    if (r->aperture[s] > 1e-9) {
      out[R ? EYE_BLINK_R : EYE_BLINK_L] = unit (1.0 - m.aperture[s] / r->aperture[s]);
      out[R ? EYE_WIDE_R : EYE_WIDE_L] = unit ((m.aperture[s] / r->aperture[s] - 1.0) / SPAN_WIDE);
    }
  }
  out[BROW_INNER_UP] = unit (0.5 * (m.brow_inner[0] - r->brow_inner[0] + m.brow_inner[1]
          - r->brow_inner[1]) / SPAN_BROW_UP);
  return TRUE;
}

gboolean
vp_face_track_write_blendshapes_csv (const VpFaceTrack *track, const VpBlendRef *ref, FILE *out,
                                     GError **error)
{
  float w[VP_N_BLENDSHAPES];

  if (track->n_points != ref->n_points
      || memcmp (track->point_ids, ref->ids, sizeof (guint) * ref->n_points) != 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the track's points are not those of the blendshapes' neutral face");
    return FALSE;
  }
  fprintf (out, "frame,time,found");
  for (guint k = 0; k < VP_N_BLENDSHAPES; k++)
    fprintf (out, ",%s", names[k]);
  fputc ('\n', out);
  for (guint i = 0; i < vp_face_track_n_frames (track); i++) {
    const VpFaceTrackFrame *f = vp_face_track_frame (track, i);
    gboolean found = (f->flags & 1) != 0
        && vp_blendshapes (ref, vp_face_track_points (track, i), w);

    if (!found)
      memset (w, 0, sizeof w);
    fprintf (out, "%" G_GUINT64_FORMAT ",", f->index);
    vp_write_number (out, f->time, 6, FALSE);
    fprintf (out, ",%d", found ? 1 : 0);
    for (guint k = 0; k < VP_N_BLENDSHAPES; k++) {
      fputc (',', out);
      vp_write_number (out, w[k], 4, FALSE);
    }
    fputc ('\n', out);
  }
  return vp_write_check (out, error);
}
