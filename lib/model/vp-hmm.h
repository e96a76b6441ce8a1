/* voicepuppet — hidden Markov model structure (π and a sparse transition
 * matrix) and the log/scaled inference algorithms of ALGORITHMS §2.
 *
 * Emissions are not part of the structure: every algorithm takes a
 * frame-major matrix logb (T × K) of per-state log-densities, computed by the
 * caller (e.g. vp_gaussian_logpdf_frames() on the face or the voice
 * Gaussians). Exact zeros in π and A stay zero (−∞ in log space) and are
 * skipped by every loop. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef struct {
  guint   n_states;  /* K */
  double *pi;        /* K initial probabilities */
  /* A in compressed sparse rows: row i's successors are col[row_ptr[i] .. row_ptr[i+1]),
   * ascending, with probabilities val[..]; only non-zero entries are stored. */
  guint  *row_ptr;   /* K + 1 */
  guint  *col;       /* nnz */
  double *val;       /* nnz */
  double *log_pi;    /* K, ln π (−∞ for zeros): filled by vp_hmm_prepare() */
  double *log_val;   /* nnz, ln A */
} VpHmm;

/* From dense π (K) and A (K × K row-major); entries that are exactly 0 are dropped. */
VpHmm *vp_hmm_new_dense (guint n_states, const double *pi, const double *a);
/* From CSR arrays (copied). */
VpHmm *vp_hmm_new_sparse (guint n_states, const double *pi, const guint *row_ptr,
                          const guint *col, const double *val);
VpHmm *vp_hmm_copy (const VpHmm *hmm);
void vp_hmm_free (VpHmm *hmm);
guint vp_hmm_nnz (const VpHmm *hmm);
/* A_ij (0 when not stored). */
double vp_hmm_transition (const VpHmm *hmm, guint i, guint j);

/* Checks π and every row of A: finite, within [0,1], summing to 1 within
 * tol, column indices in range, strictly ascending; fills log_pi/log_val.
 * The message names the offending row. */
gboolean vp_hmm_prepare (VpHmm *hmm, double tol, GError **error);

/* Most likely state path (ALGORITHMS §2.3). path: T entries. Returns
 * ln P(X, path), or −∞ when every path has probability 0 (path then all 0).
 * Ties go to the lowest state index. Needs vp_hmm_prepare(). */
double vp_hmm_viterbi (const VpHmm *hmm, const double *logb, guint T, guint *path);

typedef struct {
  double loglik;             /* ln P(X) */
  double path_entropy;       /* H(S | X), nats, for the whole sequence (ALGORITHMS §2.6) */
  double entropy_rate;       /* path_entropy / T, nats per frame */
  double marginal_entropy;   /* −(1/T) Σ_t Σ_j γ ln γ, nats per frame */
} VpFbStats;

/* Scaled forward–backward (ALGORITHMS §2.2), O(T·nnz), with the exact path
 * entropy from ξ (§2.6). gamma (T × K, may be NULL) receives the
 * posteriors. Returns FALSE with VP_ERROR_NUMERIC if the observations are
 * impossible under the model (gamma then undefined, stats->loglik = −∞,
 * entropies 0). T = 0 gives TRUE and all-zero stats. */
gboolean vp_hmm_forward_backward (const VpHmm *hmm, const double *logb, guint T,
                                  double *gamma, VpFbStats *stats, GError **error);

/* Joint log-probability ln P(X, path) of a given path (−∞ if it uses an
 * absent transition, a zero of π, or a state ≥ K; 0 for T = 0). */
double vp_hmm_path_logprob (const VpHmm *hmm, const double *logb, guint T, const guint *path);

typedef struct {
  double entropy_bits;      /* H_A = −Σ_i p_i Σ_j A_ij log₂ A_ij */
  double perplexity;        /* 2^H_A */
  double context;           /* ln K / ln perplexity (frames); +∞ when perplexity is 1 */
} VpPerplexity;

/* Perplexity with p the stationary distribution of A (weights == NULL) or
 * the given occupancy weights (K, e.g. Σ_t γ_t; normalised internally,
 * negative/NaN entries count as 0, a zero total is a programming error). */
void vp_hmm_perplexity (const VpHmm *hmm, const double *weights, VpPerplexity *out);

/* Stationary distribution (left eigenvector for eigenvalue 1) by power
 * iteration on the lazy chain ½(I + A), from the uniform distribution (so it
 * converges on periodic chains; for a reducible A it is the limit from that
 * start); p: K. */
void vp_hmm_stationary (const VpHmm *hmm, double *p);

/* Samples a state path of length T with the given GRand (deterministic for a seeded GRand). */
void vp_hmm_sample_path (const VpHmm *hmm, GRand *rand, guint T, guint *path);

/* Streaming building blocks, one frame at a time. VpDecoder and
 * vp_hmm_viterbi()/vp_hmm_forward_backward() are built on them, so the
 * results agree bit for bit. logb_t: the K log-densities of one frame.
 *
 * Bad inputs, everywhere in this API: NaN and +∞ in logb are treated as −∞
 * (that state cannot emit that frame). A frame no reachable state can emit
 * makes the sequence impossible (−∞ / VP_ERROR_NUMERIC), never a crash. */

/* δ_t(j) = max_i [δ_{t−1}(i) + ln A_ij] + ln b_j(x_t); delta_prev == NULL is
 * the first frame (δ_1 = ln π + ln b). psi (K, may be NULL) receives the
 * argmax predecessors: lowest index on ties, 0 where δ_t(j) = −∞. */
void vp_hmm_viterbi_step (const VpHmm *hmm, const double *delta_prev, const double *logb_t,
                          double *delta, guint *psi);

/* Scaled forward step: normalised α_t from α_{t−1} (NULL: first frame, π).
 * m_t is the max of ln b over the states the prediction α_{t−1}A reaches;
 * b (K) receives B_t = exp(ln b − m_t) there and 0 elsewhere, so B ≤ 1 and
 * 0 · B never meets an overflow; c receives c_t = Σ α̂_t.
 * ln P(x_t | x_1..x_{t−1}) = ln c_t + m_t. Returns FALSE (α, b, c zeroed,
 * m = −∞) if no reachable state can emit the frame. */
gboolean vp_hmm_forward_step (const VpHmm *hmm, const double *alpha_prev, const double *logb_t,
                              double *alpha, double *b, double *c, double *m);

/* β_t(i) = Σ_j A_ij b_{t+1}(j) β_{t+1}(j) / c_{t+1} (b, c from
 * vp_hmm_forward_step of frame t+1; any c_next > 0 gives β up to a scale). */
void vp_hmm_backward_step (const VpHmm *hmm, const double *b_next, const double *beta_next,
                           double c_next, double *beta);

G_END_DECLS
