/* voicepuppet — linear prediction (ALGORITHMS §4.2): autocorrelation,
 * Levinson–Durbin, LPC cepstra, polynomial roots.
 *
 * Convention: A(z) = a_0 + Σ_{i=1..p} a_i z^{−i}, a_0 = 1, model
 * H(z) = G / A(z) with G = √e_p (SPTK `lpc` output [G, a_1..a_p]). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

#define VP_LPC_MAX_ORDER 64

/* r[k] = Σ_{i=0}^{n−1−k} x_i x_{i+k}, k = 0..p (p < n). */
void vp_autocorr (const double *x, guint n, guint p, double *r);

/* Levinson–Durbin recursion on r[0..p]: a[0..p] (a[0] = 1), optional
 * reflection coefficients k[0..p−1] (k_i at k[i−1]). Returns the final
 * prediction error e_p ≥ 0. If r[0] ≤ 0, or the recursion meets |k_i| ≥ 1
 * or a non-positive error (singular or non-finite input), it stops there:
 * the remaining a_i and k_i are 0 and the last valid error is returned. */
double vp_levinson (const double *r, guint p, double *a, double *k);

/* Cepstrum of G/A(z) (SPTK `lpc2c`): c[0] = ln G, then
 * c_n = −a_n − Σ_{k=1}^{n−1} (k/n) c_k a_{n−k} (a_n = 0 for n > p), n = 1..n_c−1. */
void vp_lpc_to_cepstrum (const double *a, guint p, double ln_gain, double *c, guint n_c);

/* Roots of z^p A(z) = a_0 z^p + a_1 z^{p−1} + … + a_p (a_0 ≠ 0), p ≤
 * VP_LPC_MAX_ORDER. Aberth–Ehrlich iteration, with the companion-matrix
 * eigenvalues (LAPACK dhseqr) as fallback. Returns FALSE if both fail. */
gboolean vp_poly_roots (const double *a, guint p, double *re, double *im);
/* The same, starting the iteration from the p guesses in re/im (e.g. the
 * previous frame's roots); from scratch if that does not converge. */
gboolean vp_poly_roots_warm (const double *a, guint p, double *re, double *im);

G_END_DECLS
