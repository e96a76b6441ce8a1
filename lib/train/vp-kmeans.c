/* voicepuppet — k-means++ (Arthur & Vassilvitskii 2007) followed by Lloyd's
 * iterations. Every random draw comes from one GRand seeded by the caller,
 * and every sum runs in a fixed order, so results are reproducible bit for
 * bit. */
#include "vp-kmeans.h"

#include <math.h>
#include <string.h>

static inline double
sqdist (const double *a, const double *b, guint d)
{
  double s = 0.0;

  for (guint i = 0; i < d; i++) {
    double t = a[i] - b[i];

    s += t * t;
  }
  return s;
}

/* Index i with probability w_i / Σw (w ≥ 0, Σw > 0). */
static guint
draw_weighted (GRand *rand, const double *w, guint n, double total)
{
  double r = g_rand_double (rand) * total, c = 0.0;
  guint last = 0;

  for (guint i = 0; i < n; i++) {
    if (w[i] <= 0.0)
      continue;
    last = i;
    c += w[i];
    if (r < c)
      return i;
  }
  return last;
}

static void
seed_plusplus (const double *x, guint n, guint d, guint k, GRand *rand, double *centres,
               double *dist)
{
  guint first = (guint) g_rand_int_range (rand, 0, (gint32) n);

  memcpy (centres, x + (gsize) first * d, sizeof (double) * d);
  for (guint i = 0; i < n; i++)
    dist[i] = sqdist (x + (gsize) i * d, centres, d);
  for (guint c = 1; c < k; c++) {
    double total = 0.0;
    guint pick;

    for (guint i = 0; i < n; i++)
      total += dist[i];
    if (total > 0.0)
      pick = draw_weighted (rand, dist, n, total);
    else
      pick = (guint) g_rand_int_range (rand, 0, (gint32) n);   /* all points coincide */
    memcpy (centres + (gsize) c * d, x + (gsize) pick * d, sizeof (double) * d);
    for (guint i = 0; i < n; i++) {
      double dd = sqdist (x + (gsize) i * d, centres + (gsize) c * d, d);

      if (dd < dist[i])
        dist[i] = dd;
    }
  }
}

/* Lloyd's iterations; returns the final distortion. */
static double
lloyd (const double *x, guint n, guint d, guint k, guint max_iter, double *centres,
       guint *assign, double *dist, double *sums, guint *counts)
{
  double sse = 0.0;

  for (guint i = 0; i < n; i++)
    assign[i] = G_MAXUINT;
  for (guint it = 0; it <= max_iter; it++) {
    gboolean changed = FALSE;

    sse = 0.0;
    for (guint i = 0; i < n; i++) {
      const double *xi = x + (gsize) i * d;
      guint best = 0;
      double bd = sqdist (xi, centres, d);

      for (guint c = 1; c < k; c++) {
        double dd = sqdist (xi, centres + (gsize) c * d, d);

        if (dd < bd) {
          bd = dd;
          best = c;
        }
      }
      if (assign[i] != best) {
        assign[i] = best;
        changed = TRUE;
      }
      dist[i] = bd;
      sse += bd;
    }
    if (!changed || it == max_iter)
      break;
    memset (sums, 0, sizeof (double) * k * d);
    memset (counts, 0, sizeof (guint) * k);
    for (guint i = 0; i < n; i++) {
      double *s = sums + (gsize) assign[i] * d;

      counts[assign[i]]++;
      for (guint j = 0; j < d; j++)
        s[j] += x[(gsize) i * d + j];
    }
    for (guint c = 0; c < k; c++) {
      if (counts[c] == 0) {
        /* re-seed an empty cluster at the worst-fitted point */
        guint far = 0;

        for (guint i = 1; i < n; i++)
          if (dist[i] > dist[far])
            far = i;
        memcpy (centres + (gsize) c * d, x + (gsize) far * d, sizeof (double) * d);
        dist[far] = 0.0;
        assign[far] = c;
        continue;
      }
      for (guint j = 0; j < d; j++)
        centres[(gsize) c * d + j] = sums[(gsize) c * d + j] / counts[c];
    }
  }
  return sse;
}

double
vp_kmeans (const double *x, guint n, guint d, const VpKmeansConfig *config,
           double *centres, guint *assign)
{
  guint k = config->k, restarts = MAX (config->restarts, 1);
  g_autoptr (GRand) rand = NULL;
  g_autofree double *cur = NULL, *dist = NULL, *sums = NULL;
  g_autofree guint *cur_assign = NULL, *counts = NULL;
  double best = INFINITY;

  if (k == 0 || k > n || d == 0)
    return -1.0;
  rand = g_rand_new_with_seed (config->seed);
  cur = g_new (double, (gsize) k * d);
  dist = g_new (double, n);
  sums = g_new (double, (gsize) k * d);
  cur_assign = g_new (guint, n);
  counts = g_new (guint, k);

  for (guint r = 0; r < restarts; r++) {
    double sse;

    seed_plusplus (x, n, d, k, rand, cur, dist);
    sse = lloyd (x, n, d, k, config->max_iter, cur, cur_assign, dist, sums, counts);
    if (sse < best) {
      best = sse;
      memcpy (centres, cur, sizeof (double) * k * d);
      if (assign != NULL)
        memcpy (assign, cur_assign, sizeof (guint) * n);
    }
  }
  return best;
}
