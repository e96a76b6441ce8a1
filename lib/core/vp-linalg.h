/* voicepuppet — thin wrappers over LAPACKE/CBLAS used everywhere in lib/.
 *
 * All matrices are dense, row-major, double precision. Functions never keep
 * state between calls; scratch memory is passed in or allocated per call. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* In-place Cholesky factorisation a = L Lᵀ of an n×n SPD matrix (row-major).
 * On success the lower triangle holds L and the strict upper triangle is
 * zeroed. Returns FALSE (a unchanged in its upper part, lower part undefined)
 * if the matrix is not positive definite or contains NaN/Inf. */
gboolean vp_cholesky (double *a, guint n);

/* ln |A| from its Cholesky factor L: 2 Σ ln L_ii. */
double vp_cholesky_logdet (const double *l, guint n);

/* Solve L z = b in place (b := L⁻¹ b), L lower triangular n×n row-major. */
void vp_cholesky_solve_lower (const double *l, guint n, double *b);

/* Solve A x = b in place given A's Cholesky factor L (b := A⁻¹ b). */
void vp_cholesky_solve (const double *l, guint n, double *b);

/* Inverse of an SPD matrix from its Cholesky factor: out = (L Lᵀ)⁻¹, full
 * symmetric n×n. */
void vp_cholesky_inverse (const double *l, guint n, double *out);

/* TRUE if every element of x[0..n) is finite. */
gboolean vp_all_finite (const double *x, gsize n);

/* Largest |a_ij − a_ji|, relative to max |a_ij|: 0 for an exactly symmetric matrix. */
double vp_asymmetry (const double *a, guint n);

G_END_DECLS
