/* voicepuppet — entropic MAP estimators (Brand 1999; ALGORITHMS §1.1, §1.3, §1.5).
 *
 * The entropic prior P_e(θ) ∝ exp(−Z·H(θ)) favours low-entropy (sparse,
 * concise) parameters. Z = 1 is the paper's prior, Z = 0 is maximum
 * likelihood, Z < 0 is the "hot" maximum-entropy regime used early in an
 * annealing schedule. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* Entropic MAP multinomial: θ maximising Σ ω_i ln θ_i + Z Σ θ_i ln θ_i on
 * the simplex, for evidence ω_i ≥ 0 (expected counts). Entries with
 * ω_i ≤ 0 (or NaN) get θ_i = 0 (already extinct; they stay zero); one
 * remaining entry gives the spike; none gives the uniform distribution over
 * all n. Z > 0 uses the W₋₁ branch in log form with the weak-evidence
 * branch (every ω_i < Z), Z < 0 the W₀ branch, Z = 0 gives ω/Σω. theta may
 * alias omega. Returns the number of non-zero entries of θ. */
guint vp_entropic_map (const double *omega, guint n, double z, double *theta);

/* The objective above, Σ ω_i ln θ_i + Z Σ θ_i ln θ_i, with 0·ln 0 = 0
 * (−∞ if some ω_i > 0 has θ_i = 0). */
double vp_entropic_objective (const double *omega, const double *theta, guint n, double z);

/* Σ θ_i ln θ_i (the negative entropy, nats; 0·ln 0 = 0). */
double vp_neg_entropy (const double *theta, guint n);

/* The trimming test of ALGORITHMS §1.3: TRUE when θ ≤ exp(−G/Z), i.e. the
 * parameter's contribution to the prior's entropy outweighs its first-order
 * contribution G·θ to the log-likelihood (G = ∂ ln P(X|θ)/∂θ at the E-step
 * parameters, e.g. ξ_ij / A_ij for a transition). Always FALSE for Z ≤ 0
 * or θ ≤ 0 (nothing to trim). */
gboolean vp_entropic_trim_test (double theta, double gradient, double z);

/* MAP covariance under exp(−Z·H(N(μ, K))) (∝ |K|^{−Z/2}) with an optional
 * conjugate floor: K = (S + prior_scale·diag(prior_diag)) / (N + Z), where S
 * is the weighted scatter about the mean and N the total weight (d × d,
 * row-major; prior_diag may be NULL when prior_scale is 0). K is exactly
 * symmetrised. FALSE when N + Z ≤ 0. */
gboolean vp_entropic_gaussian_cov (const double *scatter, double n, double z, guint d,
                                   double prior_scale, const double *prior_diag, double *cov);

/* Conditioning of ALGORITHMS §1.5 (after Brand's fix_covariances): when
 * the reciprocal condition number of the symmetric matrix cov (d × d,
 * row-major; LAPACK's 1-norm estimate, as MATLAB's rcond, and then
 * λ_min/λ_max) is ≤ rcond_min, every eigenvalue is floored at
 * rcond_min·λ_max and all of them are rescaled by one factor that restores
 * the original log-volume Σ ln λ (floored at ln(4·DBL_MIN)). The result is
 * exactly symmetric. Returns TRUE if the matrix was changed, FALSE if it was
 * already well conditioned (or not finite, in which case it is left alone;
 * the caller's Cholesky will report it). */
gboolean vp_condition_covariance (double *cov, guint d, double rcond_min);

/* Differential entropy of N(μ, K) from ln |K|: ½ (d ln(2πe) + ln |K|). */
double vp_gaussian_entropy (guint d, double logdet);

G_END_DECLS
