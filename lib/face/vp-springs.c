/* voicepuppet — the spring mesh of Brand 1999 §4.1. */
#include "vp-springs.h"

#include <math.h>
#include <string.h>

#include "core/vp-linalg.h"


typedef struct {
  guint  i, j;
  double rest[2];    /* rest vector x_j − x_i, normalised frame */
  double var;        /* σ_e², normalised units (per coordinate) */
  double follow;     /* β_e: share of the pull towards the last observed vector */
  double last[2];    /* the edge as last observed (valid when has_last) */
  gboolean has_last;
  /* running statistics, exponentially weighted */
  double sw, mean[2], m2;
} Edge;

struct _VpSprings {
  guint   n;
  GArray *edges;     /* Edge */
  double  prior_var, floor_var;
  guint   n_observed;
  /* scratch for relax (n×n system) */
  double *a, *b;
};

static gboolean
has_edge (GArray *edges, guint i, guint j)
{
  for (guint e = 0; e < edges->len; e++) {
    const Edge *ed = &g_array_index (edges, Edge, e);

    if ((ed->i == i && ed->j == j) || (ed->i == j && ed->j == i))
      return TRUE;
  }
  return FALSE;
}

static void
edge_restart (Edge *e, const double *shape, double prior_var)
{
  e->rest[0] = shape[2 * e->j] - shape[2 * e->i];
  e->rest[1] = shape[2 * e->j + 1] - shape[2 * e->i + 1];
  e->var = prior_var;
  e->has_last = FALSE;
  e->sw = 0;
  e->mean[0] = e->mean[1] = 0;
  e->m2 = 0;
}

VpSprings *
vp_springs_new (const double *shape, guint n, guint k, double prior_sigma, double floor_sigma)
{
  VpSprings *s;
  g_autofree double *d2 = NULL;
  g_autofree guint *order = NULL;

  g_return_val_if_fail (shape != NULL && n >= 2, NULL);
  s = g_new0 (VpSprings, 1);
  s->n = n;
  s->floor_var = MAX (floor_sigma * floor_sigma, 1e-12);
  s->prior_var = MAX (prior_sigma * prior_sigma, s->floor_var);
  s->edges = g_array_new (FALSE, FALSE, sizeof (Edge));
  k = CLAMP (k, 1, n - 1);
  d2 = g_new (double, n);
  order = g_new (guint, n);
  for (guint i = 0; i < n; i++) {
    /* the k nearest other points, by partial selection */
    for (guint j = 0; j < n; j++) {
      double dx = shape[2 * j] - shape[2 * i], dy = shape[2 * j + 1] - shape[2 * i + 1];

      d2[j] = j == i ? INFINITY : dx * dx + dy * dy;
      order[j] = j;
    }
    for (guint m = 0; m < k; m++) {
      guint best = m, t;

      for (guint j = m + 1; j < n; j++)
        if (d2[order[j]] < d2[order[best]])
          best = j;
      t = order[m];
      order[m] = order[best];
      order[best] = t;
      if (!has_edge (s->edges, i, order[m])) {
        Edge e = { .i = MIN (i, order[m]), .j = MAX (i, order[m]) };

        edge_restart (&e, shape, s->prior_var);
        g_array_append_val (s->edges, e);
      }
    }
  }
  s->a = g_new (double, (gsize) n * n);
  s->b = g_new (double, 2 * (gsize) n);
  return s;
}

void
vp_springs_free (VpSprings *s)
{
  if (s == NULL)
    return;
  g_array_unref (s->edges);
  g_free (s->a);
  g_free (s->b);
  g_free (s);
}

guint
vp_springs_n_points (const VpSprings *s)
{
  return s->n;
}

guint
vp_springs_n_edges (const VpSprings *s)
{
  return s->edges->len;
}

void
vp_springs_edge (const VpSprings *s, guint e, guint *i, guint *j)
{
  const Edge *ed = &g_array_index (s->edges, Edge, e);

  *i = ed->i;
  *j = ed->j;
}

double
vp_springs_rest_length (const VpSprings *s, guint e)
{
  const Edge *ed = &g_array_index (s->edges, Edge, e);

  return hypot (ed->rest[0], ed->rest[1]);
}

double
vp_springs_sigma (const VpSprings *s, guint e)
{
  return sqrt (g_array_index (s->edges, Edge, e).var);
}

void
vp_springs_observe (VpSprings *s, const double *shape, guint horizon)
{
  /* exponentially weighted mean and variance (West's update) */
  double keep = horizon > 1 ? 1.0 - 1.0 / horizon : 0.0;

  for (guint e = 0; e < s->edges->len; e++) {
    Edge *ed = &g_array_index (s->edges, Edge, e);
    double v[2] = { shape[2 * ed->j] - shape[2 * ed->i],
                    shape[2 * ed->j + 1] - shape[2 * ed->i + 1] };
    double d0, d1, f;

    if (!isfinite (v[0]) || !isfinite (v[1]))
      continue;
    ed->last[0] = v[0];
    ed->last[1] = v[1];
    ed->has_last = TRUE;
    ed->sw = keep * ed->sw + 1.0;
    ed->m2 *= keep;
    f = 1.0 / ed->sw;
    d0 = v[0] - ed->mean[0];
    d1 = v[1] - ed->mean[1];
    ed->mean[0] += f * d0;
    ed->mean[1] += f * d1;
    ed->m2 += (1.0 - f) * (d0 * d0 + d1 * d1);
  }
  s->n_observed++;
}

guint
vp_springs_n_observed (const VpSprings *s)
{
  return s->n_observed;
}

void
vp_springs_reestimate (VpSprings *s, double prior_frames)
{
  prior_frames = MAX (prior_frames, 0.0);
  for (guint e = 0; e < s->edges->len; e++) {
    Edge *ed = &g_array_index (s->edges, Edge, e);
    double w, var;

    if (ed->sw <= 0)
      continue;
    /* posterior mean of the rest vector (prior: the current rest state)
     * and per-coordinate variance (prior: prior_var) */
    w = ed->sw / (ed->sw + prior_frames);
    ed->rest[0] = w * ed->mean[0] + (1 - w) * ed->rest[0];
    ed->rest[1] = w * ed->mean[1] + (1 - w) * ed->rest[1];
    var = (0.5 * ed->m2 + prior_frames * s->prior_var) / (ed->sw + prior_frames);
    ed->var = var + s->floor_var;
  }
}

void
vp_springs_set_follow (VpSprings *s, double follow, const gboolean *anchored)
{
  if (!isfinite (follow))
    follow = 0.0;
  follow = CLAMP (follow, 0.0, 0.99);
  for (guint e = 0; e < s->edges->len; e++) {
    Edge *ed = &g_array_index (s->edges, Edge, e);

    ed->follow = anchored != NULL && (anchored[ed->i] || anchored[ed->j]) ? 0.0 : follow;
  }
}

void
vp_springs_forget_last (VpSprings *s)
{
  for (guint e = 0; e < s->edges->len; e++)
    g_array_index (s->edges, Edge, e).has_last = FALSE;
}

void
vp_springs_restart (VpSprings *s, const double *shape)
{
  for (guint e = 0; e < s->edges->len; e++)
    edge_restart (&g_array_index (s->edges, Edge, e), shape, s->prior_var);
  s->n_observed = 0;
}

gboolean
vp_springs_relax (VpSprings *s, const VpPose *pose, const double *z, const double *w,
    double *x)
{
  const guint n = s->n;
  double *a = s->a, *b = s->b;
  double c, sn, s2;
  gboolean any = FALSE;

  if (!(pose->scale > 0) || !isfinite (pose->scale) || !isfinite (pose->rotation))
    return FALSE;
  c = pose->scale * cos (pose->rotation);
  sn = pose->scale * sin (pose->rotation);
  s2 = pose->scale * pose->scale;
  memset (a, 0, sizeof (double) * n * n);
  memset (b, 0, sizeof (double) * 2 * n);
  for (guint i = 0; i < n; i++) {
    double wi = isfinite (w[i]) && w[i] > 0 ? w[i] : 0.0;

    if (wi > 0 && (!isfinite (z[2 * i]) || !isfinite (z[2 * i + 1])))
      wi = 0.0;
    a[i * n + i] += wi;
    if (wi > 0) {
      b[i] += wi * z[2 * i];
      b[n + i] += wi * z[2 * i + 1];
      any = TRUE;
    }
  }
  if (!any)
    return FALSE;
  for (guint e = 0; e < s->edges->len; e++) {
    const Edge *ed = &g_array_index (s->edges, Edge, e);
    double k = 1.0 / (s2 * ed->var);
    double f = ed->has_last ? ed->follow : 0.0;
    double r0 = f > 0 ? (1 - f) * ed->rest[0] + f * ed->last[0] : ed->rest[0];
    double r1 = f > 0 ? (1 - f) * ed->rest[1] + f * ed->last[1] : ed->rest[1];
    /* the target vector in the image: s R r */
    double vx = c * r0 - sn * r1, vy = sn * r0 + c * r1;

    a[ed->i * n + ed->i] += k;
    a[ed->j * n + ed->j] += k;
    a[ed->i * n + ed->j] -= k;
    a[ed->j * n + ed->i] -= k;
    b[ed->j] += k * vx;
    b[ed->i] -= k * vx;
    b[n + ed->j] += k * vy;
    b[n + ed->i] -= k * vy;
  }
  /* a is the same for both coordinates: one factorisation, two solves */
  if (!vp_cholesky (a, n))
    return FALSE;
  vp_cholesky_solve (a, n, b);
  vp_cholesky_solve (a, n, b + n);
  for (guint i = 0; i < n; i++) {
    x[2 * i] = b[i];
    x[2 * i + 1] = b[n + i];
  }
  return TRUE;
}

double
vp_springs_energy (const VpSprings *s, const VpPose *pose, const double *x)
{
  double c = pose->scale * cos (pose->rotation), sn = pose->scale * sin (pose->rotation);
  double s2 = pose->scale * pose->scale, sum = 0;

  if (s->edges->len == 0)
    return 0;
  for (guint e = 0; e < s->edges->len; e++) {
    const Edge *ed = &g_array_index (s->edges, Edge, e);
    double vx = c * ed->rest[0] - sn * ed->rest[1], vy = sn * ed->rest[0] + c * ed->rest[1];
    double dx = x[2 * ed->j] - x[2 * ed->i] - vx, dy = x[2 * ed->j + 1] - x[2 * ed->i + 1] - vy;

    sum += (dx * dx + dy * dy) / (s2 * ed->var);
  }
  return sum / s->edges->len;
}
