/* voicepuppet — k-means++ clustering with a deterministic seed (used to
 * initialise the HMM states, ALGORITHMS §1.7). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef struct {
  guint   k;           /* clusters requested (≤ number of points) */
  guint   restarts;    /* independent k-means++ seedings; the lowest distortion wins (≥ 1) */
  guint   max_iter;    /* Lloyd iterations per restart */
  guint32 seed;        /* GRand seed: the same seed gives bit-identical results */
} VpKmeansConfig;

/* Clusters n points x (n × d, row-major). centres: k × d; assign (n, may be
 * NULL): the cluster of each point. Returns the distortion Σ ‖x − c‖², or a
 * negative value when k is 0 or exceeds n. A cluster that empties during
 * Lloyd's iterations is re-seeded at the point farthest from its centre, so
 * every cluster ends with at least one point. Nothing is kept between calls. */
double vp_kmeans (const double *x, guint n, guint d, const VpKmeansConfig *config,
                  double *centres, guint *assign);

G_END_DECLS
