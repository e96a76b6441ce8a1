/* voicepuppet — the spring mesh of Brand 1999 §4.1. */
#include "vp-springs.h"

#include <math.h>
#include <lapacke.h>
#include <string.h>

#include "core/vp-linalg.h"


typedef struct {
  guint  i, j;
  double rest[2];    /* rest vector x_j − x_i, normalised frame */
  double var;        /* σ_e², normalised units (per coordinate, the mean of cov's diagonal) */
  double info[3];    /* the inverse of the edge vector's covariance: xx, xy, yy */
  double follow;     /* β_e: share of the pull towards the last observed vector */
  double last[2];    /* the edge as last observed (valid when has_last) */
  gboolean has_last;
  /* running statistics, exponentially weighted */
  double sw, mean[2], m2[3];
} Edge;

struct _VpSprings {
  guint   n;
  GArray *edges;     /* Edge */
  double  prior_var, floor_var;
  guint   n_observed;
  gboolean full;     /* a 2 × 2 covariance per edge (else one variance) */
  /* the relaxation's systems are banded once the points are renumbered
   * (reverse Cuthill–McKee over the springs): rank[i] is point i's place,
   * bw the largest |rank[i] − rank[j]| over the springs (15 for the
   * tracker's iBUG mesh, against 53 in iBUG order) */
  guint  *rank, bw;
  /* scratch: LAPACK band storage (2 bw + 2 rows × 2n) and right-hand sides */
  double *ab, *b, *h;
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

/* Reverse Cuthill–McKee: breadth first from a least-connected point,
 * neighbours by increasing degree, each component in turn, the order
 * reversed. Fills rank (point → place) and returns the bandwidth. */
static guint
order_points (const GArray *edges, guint n, guint *rank)
{
  g_autofree guint *deg = g_new0 (guint, n), *start = g_new0 (guint, n + 1);
  g_autofree guint *adj = g_new (guint, 2 * edges->len + 1), *fill = g_new0 (guint, n);
  g_autofree guint *queue = g_new (guint, n);
  g_autofree gboolean *seen = g_new0 (gboolean, n);
  guint head = 0, tail = 0, bw = 0;

  for (guint e = 0; e < edges->len; e++) {
    const Edge *ed = &g_array_index (edges, Edge, e);

    deg[ed->i]++;
    deg[ed->j]++;
  }
  for (guint i = 0; i < n; i++)
    start[i + 1] = start[i] + deg[i];
  for (guint e = 0; e < edges->len; e++) {
    const Edge *ed = &g_array_index (edges, Edge, e);

    adj[start[ed->i] + fill[ed->i]++] = ed->j;
    adj[start[ed->j] + fill[ed->j]++] = ed->i;
  }
  while (tail < n) {
    guint root = n;

    for (guint i = 0; i < n; i++)
      if (!seen[i] && (root == n || deg[i] < deg[root]))
        root = i;
    seen[root] = TRUE;
    queue[tail++] = root;
    while (head < tail) {
      guint p = queue[head++], first = tail;

      for (guint a = start[p]; a < start[p + 1]; a++)
        if (!seen[adj[a]]) {
          seen[adj[a]] = TRUE;
          queue[tail++] = adj[a];
        }
      /* this point's new neighbours by degree (insertion sort, stable) */
      for (guint u = first + 1; u < tail; u++) {
        guint v = queue[u], w = u;

        while (w > first && deg[queue[w - 1]] > deg[v]) {
          queue[w] = queue[w - 1];
          w--;
        }
        queue[w] = v;
      }
    }
  }
  for (guint i = 0; i < n; i++)
    rank[queue[i]] = n - 1 - i;
  for (guint e = 0; e < edges->len; e++) {
    const Edge *ed = &g_array_index (edges, Edge, e);
    guint a = rank[ed->i], b = rank[ed->j];

    bw = MAX (bw, a > b ? a - b : b - a);
  }
  return bw;
}

/* Adds v at (r, c) of the symmetric banded matrix (LAPACK lower band
 * storage, column-major, ldab rows); (r, c) and (c, r) are one entry. */
static inline void
band_add (double *ab, guint ldab, guint r, guint c, double v)
{
  if (r < c) {
    guint t = r;

    r = c;
    c = t;
  }
  g_assert (r - c < ldab);
  ab[(r - c) + (gsize) c * ldab] += v;
}

/* Sets the edge's covariance (xx, xy, yy) and what follows from it. */
static void
edge_set_cov (Edge *e, double cxx, double cxy, double cyy)
{
  double det = cxx * cyy - cxy * cxy;

  e->var = 0.5 * (cxx + cyy);
  e->info[0] = cyy / det;
  e->info[1] = -cxy / det;
  e->info[2] = cxx / det;
}

static void
edge_restart (Edge *e, const double *shape, double prior_var)
{
  e->rest[0] = shape[2 * e->j] - shape[2 * e->i];
  e->rest[1] = shape[2 * e->j + 1] - shape[2 * e->i + 1];
  edge_set_cov (e, prior_var, 0, prior_var);
  e->has_last = FALSE;
  e->sw = 0;
  e->mean[0] = e->mean[1] = 0;
  e->m2[0] = e->m2[1] = e->m2[2] = 0;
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
  s->rank = g_new (guint, n);
  s->bw = order_points (s->edges, n, s->rank);
  s->ab = g_new (double, (2 * (gsize) s->bw + 2) * 2 * n);
  s->b = g_new (double, 2 * (gsize) n);
  s->h = g_new (double, 3 * (gsize) n);
  return s;
}

void
vp_springs_free (VpSprings *s)
{
  if (s == NULL)
    return;
  g_array_unref (s->edges);
  g_free (s->rank);
  g_free (s->ab);
  g_free (s->b);
  g_free (s->h);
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
    f = 1.0 / ed->sw;
    d0 = v[0] - ed->mean[0];
    d1 = v[1] - ed->mean[1];
    ed->mean[0] += f * d0;
    ed->mean[1] += f * d1;
    ed->m2[0] = keep * ed->m2[0] + (1.0 - f) * d0 * d0;
    ed->m2[1] = keep * ed->m2[1] + (1.0 - f) * d0 * d1;
    ed->m2[2] = keep * ed->m2[2] + (1.0 - f) * d1 * d1;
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
    double w, den, cxx, cxy, cyy;

    if (ed->sw <= 0)
      continue;
    /* posterior mean of the rest vector (prior: the current rest state)
     * and covariance (prior: prior_var I), plus the floor */
    w = ed->sw / (ed->sw + prior_frames);
    ed->rest[0] = w * ed->mean[0] + (1 - w) * ed->rest[0];
    ed->rest[1] = w * ed->mean[1] + (1 - w) * ed->rest[1];
    den = ed->sw + prior_frames;
    cxx = (ed->m2[0] + prior_frames * s->prior_var) / den + s->floor_var;
    cyy = (ed->m2[2] + prior_frames * s->prior_var) / den + s->floor_var;
    cxy = ed->m2[1] / den;
    if (s->full)
      edge_set_cov (ed, cxx, cxy, cyy);
    else
      edge_set_cov (ed, 0.5 * (cxx + cyy), 0, 0.5 * (cxx + cyy));
  }
}

void
vp_springs_set_full_covariance (VpSprings *s, gboolean full)
{
  s->full = full;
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

/* The target of edge e in the image, s R ((1 − β) r_e + β v_e). */
static void
edge_target (const Edge *ed, double c, double sn, double *vx, double *vy)
{
  double f = ed->has_last ? ed->follow : 0.0;
  double r0 = f > 0 ? (1 - f) * ed->rest[0] + f * ed->last[0] : ed->rest[0];
  double r1 = f > 0 ? (1 - f) * ed->rest[1] + f * ed->last[1] : ed->rest[1];

  *vx = c * r0 - sn * r1;
  *vy = sn * r0 + c * r1;
}

/* Edge e's information matrix in the image, (s R) J (s R)ᵀ / s⁴ for J its
 * inverse covariance in the normalised frame, c = s cos θ, sn = s sin θ. */
static void
edge_info_image (const Edge *ed, double c, double sn, double s2, double k[2][2])
{
  const double *J = ed->info, q = s2 * s2;

  k[0][0] = (c * c * J[0] - 2 * c * sn * J[1] + sn * sn * J[2]) / q;
  k[1][0] = k[0][1] = (c * sn * (J[0] - J[2]) + (c * c - sn * sn) * J[1]) / q;
  k[1][1] = (sn * sn * J[0] + 2 * c * sn * J[1] + c * c * J[2]) / q;
}

/* Solves the banded SPD system in ab (m unknowns, kd sub-diagonals) for
 * nrhs right-hand sides in b (m each). */
static gboolean
band_solve (double *ab, guint m, guint kd, guint nrhs, double *b)
{
  if (!vp_all_finite (ab, (gsize) (kd + 1) * m) || !vp_all_finite (b, (gsize) m * nrhs))
    return FALSE;
  return LAPACKE_dpbsv_work (LAPACK_COL_MAJOR, 'L', (lapack_int) m, (lapack_int) kd,
      (lapack_int) nrhs, ab, (lapack_int) (kd + 1), b, (lapack_int) m) == 0;
}

/* A relaxation's start: the pose's s cos, s sin and s² (FALSE for a
 * degenerate pose), the band's first n_band values and the right-hand
 * sides cleared. */
static gboolean
relax_start (VpSprings *s, const VpPose *pose, gsize n_band, double *c, double *sn, double *s2)
{
  if (!(pose->scale > 0) || !isfinite (pose->scale) || !isfinite (pose->rotation))
    return FALSE;
  *c = pose->scale * cos (pose->rotation);
  *sn = pose->scale * sin (pose->rotation);
  *s2 = pose->scale * pose->scale;
  memset (s->ab, 0, sizeof (double) * n_band);
  memset (s->b, 0, sizeof (double) * 2 * s->n);
  return TRUE;
}

gboolean
vp_springs_relax (VpSprings *s, const VpPose *pose, const double *z, const double *w,
    double *x)
{
  const guint n = s->n, kd = s->bw, ld = kd + 1;
  const guint *rk = s->rank;
  double *ab = s->ab, *b = s->b;
  double c, sn, s2;
  gboolean any = FALSE;

  if (s->full) {
    /* the springs couple x and y: the 2n system, each track isotropic */
    for (guint i = 0; i < n; i++) {
      s->h[3 * i] = s->h[3 * i + 2] = isfinite (w[i]) && w[i] > 0 ? w[i] : 0.0;
      s->h[3 * i + 1] = 0;
    }
    return vp_springs_relax_info (s, pose, z, s->h, x);
  }
  /* one system for both coordinates: columns x and y of b, in rank order */
  if (!relax_start (s, pose, ld * n, &c, &sn, &s2))
    return FALSE;
  for (guint i = 0; i < n; i++) {
    double wi = isfinite (w[i]) && w[i] > 0 ? w[i] : 0.0;

    if (wi > 0 && (!isfinite (z[2 * i]) || !isfinite (z[2 * i + 1])))
      wi = 0.0;
    if (wi > 0) {
      band_add (ab, ld, rk[i], rk[i], wi);
      b[rk[i]] += wi * z[2 * i];
      b[n + rk[i]] += wi * z[2 * i + 1];
      any = TRUE;
    }
  }
  if (!any)
    return FALSE;
  for (guint e = 0; e < s->edges->len; e++) {
    const Edge *ed = &g_array_index (s->edges, Edge, e);
    double k = 1.0 / (s2 * ed->var), vx, vy;
    guint p = rk[ed->i], q = rk[ed->j];

    edge_target (ed, c, sn, &vx, &vy);
    band_add (ab, ld, p, p, k);
    band_add (ab, ld, q, q, k);
    band_add (ab, ld, p, q, -k);
    b[q] += k * vx;
    b[p] -= k * vx;
    b[n + q] += k * vy;
    b[n + p] -= k * vy;
  }
  if (!band_solve (ab, n, kd, 2, b))
    return FALSE;
  for (guint i = 0; i < n; i++) {
    x[2 * i] = b[rk[i]];
    x[2 * i + 1] = b[n + rk[i]];
  }
  return TRUE;
}

/* The same with a 2 × 2 information matrix per point (h: hxx, hxy, hyy,
 * px⁻²): one system of 2n unknowns, x and y of each point side by side. */
gboolean
vp_springs_relax_info (VpSprings *s, const VpPose *pose, const double *z, const double *h,
    double *x)
{
  const guint n = s->n, m = 2 * n, kd = 2 * s->bw + 1, ld = kd + 1;
  const guint *rk = s->rank;
  double *ab = s->ab, *b = s->b;
  double c, sn, s2;
  gboolean any = FALSE;

  if (!relax_start (s, pose, ld * m, &c, &sn, &s2))
    return FALSE;
  for (guint i = 0; i < n; i++) {
    double hxx = h[3 * i], hxy = h[3 * i + 1], hyy = h[3 * i + 2];
    guint u = 2 * rk[i], v = u + 1;

    if (!(isfinite (hxx) && isfinite (hxy) && isfinite (hyy)) || !(hxx > 0) || !(hyy > 0)
        || !(hxx * hyy - hxy * hxy > 0) || !isfinite (z[2 * i]) || !isfinite (z[2 * i + 1]))
      continue;
    band_add (ab, ld, u, u, hxx);
    band_add (ab, ld, v, u, hxy);
    band_add (ab, ld, v, v, hyy);
    b[u] += hxx * z[2 * i] + hxy * z[2 * i + 1];
    b[v] += hxy * z[2 * i] + hyy * z[2 * i + 1];
    any = TRUE;
  }
  if (!any)
    return FALSE;
  for (guint e = 0; e < s->edges->len; e++) {
    const Edge *ed = &g_array_index (s->edges, Edge, e);
    double k[2][2], t[2];
    guint p = 2 * rk[ed->i], q = 2 * rk[ed->j];

    edge_target (ed, c, sn, &t[0], &t[1]);
    edge_info_image (ed, c, sn, s2, k);
    for (guint a = 0; a < 2; a++) {
      for (guint d = 0; d <= a; d++) {
        band_add (ab, ld, p + a, p + d, k[a][d]);
        band_add (ab, ld, q + a, q + d, k[a][d]);
      }
      for (guint d = 0; d < 2; d++) {
        band_add (ab, ld, q + a, p + d, -k[a][d]);
        b[q + a] += k[a][d] * t[d];
        b[p + a] -= k[a][d] * t[d];
      }
    }
  }
  if (!band_solve (ab, m, kd, 1, b))
    return FALSE;
  for (guint i = 0; i < n; i++) {
    x[2 * i] = b[2 * rk[i]];
    x[2 * i + 1] = b[2 * rk[i] + 1];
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
    double k[2][2];

    edge_info_image (ed, c, sn, s2, k);
    sum += k[0][0] * dx * dx + 2 * k[0][1] * dx * dy + k[1][1] * dy * dy;
  }
  return sum / s->edges->len;
}
