/* voicepuppet — maximum-likelihood trajectory through a sequence of
 * position–velocity Gaussians (Brand's "geodesic", ALGORITHMS §3).
 *
 * Frame t has a precision matrix P_t (2D × 2D, row-major, symmetric) over
 * [position, velocity] and a mean [μ_t, μ̇_t] (2D). The trajectory y (T × D)
 * maximises Σ_t ln N([y_t − μ_t, α(y_t − y_{t−1}) − μ̇_t]; P_t⁻¹).
 * The first frame uses the marginal position precision (Schur complement
 * Ã_0 = A_0 − B_0 D_0⁻¹ B_0ᵀ of P_0 = [A B; Bᵀ D]) unless y_prev (the already
 * fixed frame before t = 0) is given, in which case frame 0 keeps its full
 * velocity term against y_prev. The system is block tridiagonal SPD and
 * solved by block Cholesky in O(T·D³), or per dimension in O(T·D) when every
 * P_t is diagonal. Memory: T·D(D+1) doubles (T·D for the diagonal path),
 * allocated once per call; nothing is kept between calls, so concurrent
 * calls from several threads are safe. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* Supplies frame t's parameters, called exactly once per frame, in order
 * t = 0..T−1 (no further calls once an error is found). Either point
 * *prec / *mean at storage that stays valid until the next call, or fill
 * scratch_prec (2D×2D) / scratch_mean (2D) and point at them (*prec and
 * *mean already point at the scratch buffers on entry).
 * P_t must be exactly symmetric. With params->diagonal only the diagonal
 * entries prec[i·2D + i] are read (off-diagonals are taken as 0), so a
 * callback may fill just those. */
typedef void (*VpGeodesicFrameFunc) (guint t, gpointer user_data,
                                     const double **prec, const double **mean,
                                     double *scratch_prec, double *scratch_mean);

typedef struct {
  guint    dim;       /* D: position dimension (P_t is 2D × 2D) */
  double   alpha;     /* f_out / f_train (> 0); 1.0 at the training rate */
  gboolean diagonal;  /* every P_t is diagonal: use the O(T·D) path */
} VpGeodesicParams;

/* Solves for y (T × D). T = 0 returns TRUE. Returns FALSE with
 * VP_ERROR_INVALID_ARG for dim = 0 or α not finite and > 0, with
 * VP_ERROR_NUMERIC if a frame holds NaN/Inf, a negative diagonal precision,
 * or a block of the system is not positive definite (which only happens for
 * invalid precisions). An indefinite P_t that still leaves the whole system
 * positive definite is not detected here: callers validate their precisions
 * once (VpSynth does). y is unspecified after a failure. */
gboolean vp_geodesic_solve (const VpGeodesicParams *params, guint T,
                            VpGeodesicFrameFunc frame_func, gpointer user_data,
                            const double *y_prev, double *y, GError **error);

/* Information form of the same solver: the callback gives P_t and
 * η_t = P_t [μ_t; μ̇_t] (2D) instead of the mean. The normal equations depend
 * on the means only through η (g_t = η_x,t + α η_v,t − α η_v,t+1, and for a
 * marginal first frame g_0 = η_x,0 − B_0 D_0⁻¹ η_v,0 = Ã_0 μ_0), so this
 * saves a 2D×2D solve per frame when P_t is a combination of precisions
 * (vp_synth_posterior). Same contract and errors as vp_geodesic_solve. */
typedef void (*VpGeodesicInfoFunc) (guint t, gpointer user_data,
                                    const double **prec, const double **info,
                                    double *scratch_prec, double *scratch_info);

gboolean vp_geodesic_solve_info (const VpGeodesicParams *params, guint T,
                                 VpGeodesicInfoFunc frame_func, gpointer user_data,
                                 const double *y_prev, double *y, GError **error);

/* Per-state synthesis model prepared from K Gaussians over [position, velocity]:
 * precisions, and the posterior-weighted combination of ALGORITHMS §3.4.
 * Immutable after creation: one VpSynth may be used from several threads. */
typedef struct _VpSynth VpSynth;

/* means: K × 2D, covs: K × (2D × 2D) row-major. Copies what it needs.
 * Precomputes per state P_j = K_j⁻¹ (symmetrised), η_j = P_j [μ_j; μ̇_j],
 * the marginal position precision Ã_j = (K_j,xx)⁻¹ and Ã_j μ_j, and whether
 * every covariance is diagonal (then the O(T·D) path is used). NULL with
 * VP_ERROR_NUMERIC for NaN/Inf or a covariance that is not symmetric positive
 * definite, VP_ERROR_INVALID_ARG for K = 0 or D = 0. */
VpSynth *vp_synth_new (guint n_states, guint dim, const double *means,
                       const double *covs, GError **error);
void vp_synth_free (VpSynth *synth);
guint vp_synth_dim (const VpSynth *synth);
guint vp_synth_n_states (const VpSynth *synth);
gboolean vp_synth_is_diagonal (const VpSynth *synth);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpSynth, vp_synth_free)

/* Trajectory for a state path (states[t] in 0..K−1, else
 * VP_ERROR_INVALID_ARG). The solver reads the per-state precisions in place
 * (no per-frame copy). */
gboolean vp_synth_path (const VpSynth *synth, const guint *states, guint T, double alpha,
                        const double *y_prev, double *y, GError **error);

/* Posterior-weighted trajectory: gamma is T × K (rows sum to 1; each row is
 * normalised by its sum, entries must be finite and ≥ 0, a row must not be
 * all zero). Frame t uses P̄_t = Σ_j γ_t(j) P_j and
 * m̄_t = P̄_t⁻¹ Σ_j γ_t(j) P_j [μ_j; μ̇_j], states with γ = 0 skipped. A row
 * with a single non-zero entry uses that state exactly as vp_synth_path does.
 * First frame without y_prev: the γ-weighted marginal precisions
 * Σ_j γ_0(j) Ã_j with information Σ_j γ_0(j) Ã_j μ_j, i.e. the expected
 * log-likelihood of the marginal position densities (not the Schur complement
 * of P̄_0, which would mix in the velocity terms that frame 0 drops). */
gboolean vp_synth_posterior (const VpSynth *synth, const double *gamma, guint T,
                             double alpha, const double *y_prev, double *y,
                             GError **error);

/* A per-frame target for the positions next to the states: frame t adds
 * ½ Σ_a prec[a] (y_t,a − target[t·D + a])² to the objective, i.e. prec to
 * the position block's diagonal of P_t and prec ⊙ target_t to its
 * information. This is how a continuous voice → face regression (the
 * puppet's voice network) steers the state trajectory: the states keep the
 * dynamics, the target pulls the positions. prec: D values ≥ 0, finite. A
 * NaN target value means no target for that coefficient at that frame (a
 * frame a state track leaves out, a frame the network could not see). */
typedef struct {
  const double *target;   /* T × D */
  const double *prec;     /* D */
} VpSynthGuide;

/* vp_synth_path (gamma NULL) or vp_synth_posterior (states ignored) with a
 * guide (may be NULL: then exactly those). VP_ERROR_INVALID_ARG for a
 * negative or non-finite guide precision, VP_ERROR_NUMERIC for an infinite
 * target value. */
gboolean vp_synth_guided (const VpSynth *synth, const guint *states, const double *gamma,
                          const VpSynthGuide *guide, guint T, double alpha,
                          const double *y_prev, double *y, GError **error);

G_END_DECLS
