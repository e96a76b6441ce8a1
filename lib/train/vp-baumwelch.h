/* voicepuppet — entropic Baum–Welch for Gaussian-output HMMs over several
 * sequences (Brand 1999 §3; ALGORITHMS §1.2–§1.7, §2.1–§2.2).
 *
 * The same code does conventional maximum-likelihood training (z = 0) and
 * entropic MAP training (z > 0, paper: z = 1): the M-step uses the entropic
 * MAP multinomial for π and every row of A (vp_entropic_map) and the MAP
 * covariance K = (S + ε·diag(v)) / (N + z) (v: the data's per-dimension
 * variance, ε: cov_prior, a conjugate floor that keeps covariances
 * estimable), exact zeros of A stay zero, and the structural moves of
 * entropic estimation (trimming transitions, deleting states) are accepted
 * only when the exact log posterior does not drop.
 *
 * The monitored log posterior of a model θ is
 *
 *   ln P(X|θ) + z Σ_i Σ_j A_ij ln A_ij + z Σ_j π_j ln π_j
 *             + Σ_j [ −z H(N_j) − ½ ε tr(K_j⁻¹ diag(v)) ]
 *
 * (H: the Gaussian's differential entropy), which is exactly what the
 * M-step maximises given the E-step, so it never decreases from one epoch to
 * the next while z is fixed. */
#pragma once

#include <glib.h>

#include "model/vp-gaussian.h"
#include "model/vp-hmm.h"

G_BEGIN_DECLS

/* ---- training data: several sequences of D-dimensional frames ---------- */

typedef struct _VpBwData VpBwData;

VpBwData *vp_bw_data_new (guint dim);
void vp_bw_data_free (VpBwData *data);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpBwData, vp_bw_data_free)
/* Appends a sequence of T ≥ 1 frames (T × dim, copied). */
void vp_bw_data_add (VpBwData *data, const double *x, guint T);
guint vp_bw_data_dim (const VpBwData *data);
guint vp_bw_data_n_sequences (const VpBwData *data);
guint vp_bw_data_n_frames (const VpBwData *data);            /* over all sequences */
/* All frames, sequence after sequence (n_frames × dim). */
const double *vp_bw_data_frames (const VpBwData *data);
/* First frame and length of sequence s. */
guint vp_bw_data_seq_start (const VpBwData *data, guint s);
guint vp_bw_data_seq_length (const VpBwData *data, guint s);

/* ---- the model ---------------------------------------------------------- */

typedef struct {
  guint       n_states;  /* K */
  guint       dim;       /* D */
  double     *pi;        /* K */
  double     *a;         /* K × K row-major; exact zeros are absent transitions */
  VpGaussian *gauss;     /* K output densities (prepared) */
} VpBwModel;

VpBwModel *vp_bw_model_new (guint n_states, guint dim);    /* zeroed */
VpBwModel *vp_bw_model_copy (const VpBwModel *model);
void vp_bw_model_free (VpBwModel *model);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpBwModel, vp_bw_model_free)
/* Prepares every Gaussian (Cholesky). FALSE with VP_ERROR_NUMERIC naming the state. */
gboolean vp_bw_model_prepare (VpBwModel *model, GError **error);
/* The transition structure as a prepared sparse HMM (zeros dropped). */
VpHmm *vp_bw_model_to_hmm (const VpBwModel *model, GError **error);
/* A copy without state j: row and column j dropped, the rows of A and π
 * renormalised. NULL if that would leave π or a row of A without mass. */
VpBwModel *vp_bw_model_without_state (const VpBwModel *model, guint j);

/* Initial model (ALGORITHMS §1.7): means from k-means++ on all frames
 * (deterministic for a seed, 3 restarts), covariances = within-cluster
 * covariance + 1e-3·diag(data variance) (the global covariance for clusters
 * of fewer than D + 1 frames), conditioned; A = 0.9·uniform + 0.1·random
 * stochastic (dense), π uniform. FALSE/NULL with VP_ERROR_INVALID_ARG if
 * there are fewer frames than states or the data are constant. */
VpBwModel *vp_bw_model_init (const VpBwData *data, guint n_states, guint32 seed,
                             GError **error);

/* ---- E-step ------------------------------------------------------------- */

typedef struct {
  guint   n_states, n_frames;
  double  loglik;    /* ln P(X | θ), summed over sequences */
  double *gamma;     /* n_frames × K state posteriors (frames as in vp_bw_data_frames) */
  double *xi;        /* K × K expected transition counts Σ_t ξ_t(i, j) */
  double *start;     /* K: Σ over sequences of γ at the first frame */
  double *occ;       /* K: Σ_t γ_t (state occupancy, frames) */
  /* vp_bw_estep() only (NAN in the training's internal E-steps): */
  double  path_entropy;      /* Σ over sequences of H(S | X), nats (ALGORITHMS §2.6) */
  double  marginal_entropy;  /* −Σ_t Σ_j γ ln γ, nats (≥ path_entropy) */
} VpBwStats;

/* Scaled forward–backward (per-frame max shift, Rabiner scaling) over every
 * sequence, O(T·nnz(A)) plus the emissions, with the exact posterior path
 * entropy. stats is (re)allocated. FALSE
 * with VP_ERROR_NUMERIC when a sequence is impossible under the model. */
gboolean vp_bw_estep (const VpBwModel *model, const VpBwData *data, VpBwStats *stats,
                      GError **error);
void vp_bw_stats_clear (VpBwStats *stats);

/* ---- training ----------------------------------------------------------- */

typedef struct {
  double   z;              /* entropic exponent (1 = the paper's prior; 0 = ML) */
  gboolean trim;           /* trim transitions and start probabilities (only while z > 0) */
  gboolean delete_states;  /* delete extinct and unreachable states, and (z > 0) extinction
                              trials after convergence */
  gboolean anneal;         /* z_k = z − T_k, T_0 = 2, T_{k+1} = 0.7 T_k until T < 0.01 */
  guint    max_iterations; /* EM epochs */
  double   tolerance;      /* stop when |Δpost| ≤ tolerance·|post − post_0| (Brand: 1e-4) */
  double   min_occupancy;  /* a state below this many frames is extinct; 0 = D + 1 */
  double   cov_prior;      /* ε of the covariance floor (default 1e-3) */
  guint    pinch_trials;   /* extinction trials: stop after this many rejected in a row (4) */
  guint    refit_iterations; /* EM epochs of re-convergence per extinction trial (30) */
} VpBwConfig;

/* Defaults for exponent z: everything on, 100 epochs, tolerance 1e-4. */
void vp_bw_config_init (VpBwConfig *config, double z);

typedef struct {
  guint  iteration;        /* 0 = the initial model */
  guint  n_states;
  double z;
  double log_posterior, log_likelihood;
  guint  trimmed, deleted; /* structural changes accepted in this epoch */
  gboolean trial;          /* an epoch of an extinction trial (not the model's own history) */
} VpBwProgress;

/* Called after every epoch; return FALSE to cancel the training. */
typedef gboolean (*VpBwProgressFunc) (const VpBwProgress *progress, gpointer user_data);

typedef struct {
  GArray   *log_posterior;   /* double per epoch of the model's own path, from the initial model
                                on; an accepted extinction trial adds one entry (its refit) */
  GArray   *log_likelihood;  /* double per epoch */
  guint     states_initial, states_final;
  guint     iterations;      /* EM epochs run, including extinction trials */
  guint     transitions_trimmed, states_deleted;
  guint     states_pinched;  /* of states_deleted: by extinction trials */
  gboolean  converged;       /* FALSE: max_iterations reached or stopped on a numerical decrease */
  VpBwStats stats;           /* E-step of the final model (γ for remapping) */
} VpBwResult;

void vp_bw_result_clear (VpBwResult *result);

/* Trains *model (replaced by the trained model; it may lose states) on data.
 * result (may be NULL) receives the history and the final E-step. FALSE
 * with an error if the data are impossible under the initial model, a
 * numerical failure occurs, or the callback cancels (VP_ERROR_FAILED,
 * "cancelled"); *model is then the last good model. Deterministic: no
 * random numbers after the initialisation, every sum in a fixed order. */
gboolean vp_bw_train (VpBwModel **model, const VpBwData *data, const VpBwConfig *config,
                      VpBwProgressFunc func, gpointer user_data, VpBwResult *result,
                      GError **error);

/* The log prior of the formula above (prior_diag: D per-dimension
 * variances, may be NULL when cov_prior is 0). */
double vp_bw_log_prior (const VpBwModel *model, double z, double cov_prior,
                        const double *prior_diag);

/* Per-dimension variance of all frames (population), each floored at 1e-6
 * of the largest; out: D. */
void vp_bw_data_variance (const VpBwData *data, double *out);

G_END_DECLS
