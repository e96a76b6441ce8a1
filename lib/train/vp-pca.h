/* voicepuppet — principal component analysis of face shapes (ALGORITHMS §0). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef struct {
  guint   dim;         /* p: input dimension */
  guint   n_comp;      /* k: components kept */
  double *mean;        /* p */
  double *basis;       /* k × p, orthonormal rows, in order of decreasing variance */
  double *variance;    /* k: variance of each coefficient (eigenvalues, population) */
  double  total_variance;  /* trace of the covariance */
  double  kept_fraction;   /* Σ variance / total_variance */
} VpPca;

/* PCA of n rows x (n × p, row-major) by the symmetric eigensolver (LAPACK
 * dsyevr) on the covariance. Keeps n_comp components if n_comp > 0, else the
 * fewest whose variance reaches the fraction var_fraction of the total; in
 * both cases at most max_comp (0 = no limit) and only components with
 * variance above 1e-12 of the largest (so no direction the data never
 * moves in). Each basis row's largest-magnitude entry is made positive
 * (a deterministic sign). NULL for n < 2 or constant data. */
VpPca *vp_pca_fit (const double *x, guint n, guint p, guint n_comp, double var_fraction,
                   guint max_comp);
void vp_pca_free (VpPca *pca);
/* Keeps only the components c with keep[c] (n_comp flags), in their order;
 * kept_fraction follows. */
void vp_pca_keep (VpPca *pca, const gboolean *keep);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpPca, vp_pca_free)

/* Coefficients of m rows (m × p) into out (m × k): basis · (x − mean). */
void vp_pca_project (const VpPca *pca, const double *x, guint m, double *out);

G_END_DECLS
