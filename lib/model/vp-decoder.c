/* voicepuppet — streaming state decoder (see vp-decoder.h).
 *
 * Whole mode stores every frame's ln b and ψ (T × K each) and runs the same
 * vp_hmm_viterbi_step() sequence as vp_hmm_viterbi(), without any
 * renormalisation, so the path is bit-identical; finish() backtracks and
 * calls vp_hmm_forward_backward() on the stored ln b. Without posteriors the
 * forward–backward only serves vp_decoder_get_stats(), so finish() keeps
 * that utterance's ln b aside (s_logb) and get_stats() runs it on demand:
 * a caller that never asks (e.g. synthesis to trajectories) never pays.
 * Until it asks (or the next utterance finishes) the decoder holds two
 * utterances' ln b, the finished one and the current one.
 *
 * Fixed-lag mode keeps only the undecided frames first..n−1 (at most lag+1
 * while pushing) in a ring: ψ_t, filtered α_t and the shifted emissions B_t.
 * δ is renormalised (max 0) at every frame so it never drifts. Deciding
 * frame t backtracks from the best state of the newest frame and runs the
 * backward recursion over t..n−1 (β renormalised by its max per step, as
 * only the direction matters). Cost per frame O(nnz + lag·nnz), memory
 * O(lag·K) grown on demand (a huge lag costs only what is pending).
 *
 * Impossible input in fixed-lag mode (no partial path/forward mass reaches
 * a frame, e.g. an all-NaN frame): the decoder restarts at that frame with a
 * flat prior (δ = ln b, α ∝ B; uniform if the frame itself is impossible),
 * the path before it continues from the previous best state, the backward
 * pass treats the frame as a segment boundary (β = 1 before it), and the
 * utterance's loglik becomes −∞. So one bad frame never poisons a stream.
 * Whole mode instead matches vp_hmm_viterbi() exactly: path all 0, loglik
 * −∞, posteriors one-hot on the decided state. */
#include "vp-decoder.h"

#include <math.h>
#include <string.h>

struct _VpDecoder {
  const VpHmm *hmm;
  guint K;
  guint lag;
  gboolean whole;
  gboolean posteriors;

  /* Current utterance. */
  guint n;                /* frames pushed */
  guint first;            /* oldest undecided frame (always 0 in whole mode) */
  double *delta;          /* K: δ of frame n−1 */
  double *delta_tmp;      /* K */
  double *alpha_last;     /* K: α of frame n−1 (fixed lag) */
  double *beta, *beta_tmp;/* K each (fixed lag) */
  double loglik;          /* fixed lag: Σ ln c_t + m_t so far */
  gboolean broken;        /* fixed lag: restarted at an impossible frame */

  /* Whole mode: T × K each. */
  GArray *w_logb;         /* double */
  GArray *w_psi;          /* guint */

  /* Fixed lag: frame t ≥ first lives at slot (head + t − first) % cap. */
  guint cap, head;
  guint *r_psi;           /* cap × K */
  double *r_alpha;        /* cap × K */
  double *r_b;            /* cap × K */
  gboolean *r_restart;    /* cap: forward restarted at this frame */

  /* Decided frames not yet popped, from out_head on. */
  GArray *out_states;     /* guint */
  GArray *out_post;       /* double, K per frame (posteriors only) */
  guint out_head;

  gboolean has_stats;
  guint stats_frames;
  VpFbStats stats;
  /* Whole mode without posteriors: the finished utterance's ln b
   * (stats_frames × K) while its stats are still to be computed. */
  GArray *s_logb;         /* double */
  gboolean stats_pending;
};

static inline double
clean_logb (double x)
{
  return x < INFINITY ? x : -INFINITY;
}

static guint
argmax (const double *x, guint n)
{
  guint best = 0;

  for (guint j = 1; j < n; j++)
    if (x[j] > x[best])
      best = j;
  return best;
}

VpDecoder *
vp_decoder_new (const VpHmm *hmm, guint lag, gboolean posteriors)
{
  VpDecoder *dec;
  guint K;

  g_return_val_if_fail (hmm != NULL && hmm->log_pi != NULL && hmm->n_states > 0, NULL);
  K = hmm->n_states;
  dec = g_new0 (VpDecoder, 1);
  dec->hmm = hmm;
  dec->K = K;
  dec->lag = lag;
  dec->whole = lag == VP_DECODER_WHOLE;
  dec->posteriors = posteriors;
  dec->delta = g_new0 (double, K);
  dec->delta_tmp = g_new0 (double, K);
  if (dec->whole) {
    dec->w_logb = g_array_new (FALSE, FALSE, sizeof (double));
    dec->w_psi = g_array_new (FALSE, FALSE, sizeof (guint));
    dec->s_logb = g_array_new (FALSE, FALSE, sizeof (double));
  } else {
    dec->alpha_last = g_new0 (double, K);
    dec->beta = g_new0 (double, K);
    dec->beta_tmp = g_new0 (double, K);
  }
  dec->out_states = g_array_new (FALSE, FALSE, sizeof (guint));
  dec->out_post = g_array_new (FALSE, FALSE, sizeof (double));
  return dec;
}

void
vp_decoder_free (VpDecoder *dec)
{
  if (dec == NULL)
    return;
  g_free (dec->delta);
  g_free (dec->delta_tmp);
  g_free (dec->alpha_last);
  g_free (dec->beta);
  g_free (dec->beta_tmp);
  if (dec->w_logb != NULL)
    g_array_unref (dec->w_logb);
  if (dec->w_psi != NULL)
    g_array_unref (dec->w_psi);
  if (dec->s_logb != NULL)
    g_array_unref (dec->s_logb);
  g_free (dec->r_psi);
  g_free (dec->r_alpha);
  g_free (dec->r_b);
  g_free (dec->r_restart);
  g_array_unref (dec->out_states);
  g_array_unref (dec->out_post);
  g_free (dec);
}

static inline guint
slot (const VpDecoder *dec, guint t)
{
  return (guint) (((gsize) dec->head + (t - dec->first)) % dec->cap);
}

/* Room for `need` frames in the ring (need ≤ lag + 1), keeping their order. */
static void
ring_reserve (VpDecoder *dec, guint need)
{
  guint K = dec->K, count = dec->n - dec->first, new_cap;
  guint *psi;
  double *alpha, *b;
  gboolean *restart;

  if (need <= dec->cap)
    return;
  new_cap = dec->cap < 8 ? 8 : (dec->cap > G_MAXUINT / 2 ? G_MAXUINT : dec->cap * 2);
  new_cap = MAX (need, MIN (new_cap, dec->lag + 1));
  psi = g_new (guint, (gsize) new_cap * K);
  alpha = g_new (double, (gsize) new_cap * K);
  b = g_new (double, (gsize) new_cap * K);
  restart = g_new (gboolean, new_cap);
  for (guint k = 0; k < count; k++) {
    guint s = slot (dec, dec->first + k);

    memcpy (psi + (gsize) k * K, dec->r_psi + (gsize) s * K, sizeof (guint) * K);
    memcpy (alpha + (gsize) k * K, dec->r_alpha + (gsize) s * K, sizeof (double) * K);
    memcpy (b + (gsize) k * K, dec->r_b + (gsize) s * K, sizeof (double) * K);
    restart[k] = dec->r_restart[s];
  }
  g_free (dec->r_psi);
  g_free (dec->r_alpha);
  g_free (dec->r_b);
  g_free (dec->r_restart);
  dec->r_psi = psi;
  dec->r_alpha = alpha;
  dec->r_b = b;
  dec->r_restart = restart;
  dec->cap = new_cap;
  dec->head = 0;
}

/* Appends `count` undecided output frames; returns the index of the first. */
static guint
out_reserve (VpDecoder *dec, guint count)
{
  guint base = dec->out_states->len;

  g_array_set_size (dec->out_states, base + count);
  if (dec->posteriors)
    g_array_set_size (dec->out_post, ((gsize) base + count) * dec->K);
  return base;
}

/* β_{t} from β_{t+1} in the ring (normalised by its max); resets to 1 across
 * a restart at frame t+1. */
static void
ring_backward (VpDecoder *dec, guint t_next)
{
  guint K = dec->K, s = slot (dec, t_next);
  double mx = 0.0, *tmp;

  if (!dec->r_restart[s]) {
    vp_hmm_backward_step (dec->hmm, dec->r_b + (gsize) s * K, dec->beta, 1.0, dec->beta_tmp);
    for (guint i = 0; i < K; i++)
      mx = MAX (mx, dec->beta_tmp[i]);
  }
  if (mx > 0.0) {
    for (guint i = 0; i < K; i++)
      dec->beta_tmp[i] /= mx;
  } else {
    for (guint i = 0; i < K; i++)
      dec->beta_tmp[i] = 1.0;
  }
  tmp = dec->beta;
  dec->beta = dec->beta_tmp;
  dec->beta_tmp = tmp;
}

/* post = α_t ⊙ β (current dec->beta), normalised; α_t alone if that vanishes. */
static void
ring_posterior (VpDecoder *dec, guint t, double *post)
{
  guint K = dec->K;
  const double *alpha = dec->r_alpha + (gsize) slot (dec, t) * K;
  double sum = 0.0;

  for (guint j = 0; j < K; j++) {
    post[j] = alpha[j] * dec->beta[j];
    sum += post[j];
  }
  if (!(sum > 0.0) || !isfinite (sum)) {
    memcpy (post, alpha, sizeof (double) * K);
    return;
  }
  for (guint j = 0; j < K; j++)
    post[j] /= sum;
}

/* Fixed lag: decides the oldest pending frame from frames first..n−1. */
static void
decide_oldest (VpDecoder *dec)
{
  guint K = dec->K, t = dec->first, j = argmax (dec->delta, K), idx;

  for (guint tau = dec->n - 1; tau > t; tau--)
    j = dec->r_psi[(gsize) slot (dec, tau) * K + j];
  idx = out_reserve (dec, 1);
  g_array_index (dec->out_states, guint, idx) = j;
  if (dec->posteriors) {
    for (guint i = 0; i < K; i++)
      dec->beta[i] = 1.0;
    for (guint tau = dec->n - 1; tau > t; tau--)
      ring_backward (dec, tau);
    ring_posterior (dec, t, &g_array_index (dec->out_post, double, (gsize) idx * K));
  }
  dec->head = (dec->head + 1) % dec->cap;
  dec->first++;
}

static void
push_fixed_lag (VpDecoder *dec, const double *logb)
{
  const VpHmm *hmm = dec->hmm;
  guint K = dec->K, n = dec->n, s;
  guint *psi;
  double *alpha, *b, *tmp, mx, c, m;

  ring_reserve (dec, n - dec->first + 1);
  s = slot (dec, n);
  psi = dec->r_psi + (gsize) s * K;
  alpha = dec->r_alpha + (gsize) s * K;
  b = dec->r_b + (gsize) s * K;

  /* Viterbi, δ renormalised to max 0. */
  vp_hmm_viterbi_step (hmm, n > 0 ? dec->delta : NULL, logb, dec->delta_tmp, psi);
  mx = dec->delta_tmp[argmax (dec->delta_tmp, K)];
  if (mx == -INFINITY) {
    guint from = n > 0 ? argmax (dec->delta, K) : 0;

    for (guint j = 0; j < K; j++) {
      psi[j] = from;
      dec->delta_tmp[j] = clean_logb (logb[j]);
    }
    mx = dec->delta_tmp[argmax (dec->delta_tmp, K)];
    if (mx == -INFINITY) {
      for (guint j = 0; j < K; j++)
        dec->delta_tmp[j] = 0.0;
      mx = 0.0;
    }
    dec->broken = TRUE;
  }
  for (guint j = 0; j < K; j++)
    dec->delta_tmp[j] -= mx;
  tmp = dec->delta;
  dec->delta = dec->delta_tmp;
  dec->delta_tmp = tmp;

  /* Filtering. */
  dec->r_restart[s] = FALSE;
  if (vp_hmm_forward_step (hmm, n > 0 ? dec->alpha_last : NULL, logb, alpha, b, &c, &m)) {
    dec->loglik += log (c) + m;
  } else {
    double sum = 0.0;

    m = -INFINITY;
    for (guint j = 0; j < K; j++)
      m = MAX (m, clean_logb (logb[j]));
    for (guint j = 0; j < K; j++) {
      b[j] = m > -INFINITY ? exp (clean_logb (logb[j]) - m) : 1.0;
      sum += b[j];
    }
    for (guint j = 0; j < K; j++)
      alpha[j] = b[j] / sum;
    dec->r_restart[s] = TRUE;
    dec->broken = TRUE;
  }
  memcpy (dec->alpha_last, alpha, sizeof (double) * K);
  dec->n++;

  if (dec->n - dec->first > dec->lag)
    decide_oldest (dec);
}

static void
push_whole (VpDecoder *dec, const double *logb)
{
  guint K = dec->K, n = dec->n;
  guint *psi;
  double *tmp;

  g_array_append_vals (dec->w_logb, logb, K);
  g_array_set_size (dec->w_psi, ((gsize) n + 1) * K);
  psi = &g_array_index (dec->w_psi, guint, (gsize) n * K);
  vp_hmm_viterbi_step (dec->hmm, n > 0 ? dec->delta : NULL, logb, dec->delta_tmp, psi);
  tmp = dec->delta;
  dec->delta = dec->delta_tmp;
  dec->delta_tmp = tmp;
  dec->n++;
}

void
vp_decoder_push (VpDecoder *dec, const double *logb)
{
  g_return_if_fail (dec != NULL && logb != NULL);
  if (dec->whole)
    push_whole (dec, logb);
  else
    push_fixed_lag (dec, logb);
}

gboolean
vp_decoder_pop (VpDecoder *dec, guint *state, double *posterior)
{
  guint K, len;

  g_return_val_if_fail (dec != NULL, FALSE);
  K = dec->K;
  len = dec->out_states->len;
  if (dec->out_head >= len)
    return FALSE;
  if (state != NULL)
    *state = g_array_index (dec->out_states, guint, dec->out_head);
  if (posterior != NULL && dec->posteriors)
    memcpy (posterior, &g_array_index (dec->out_post, double, (gsize) dec->out_head * K),
        sizeof (double) * K);
  dec->out_head++;
  if (dec->out_head == len) {
    g_array_set_size (dec->out_states, 0);
    g_array_set_size (dec->out_post, 0);
    dec->out_head = 0;
  } else if (dec->out_head >= 1024 && dec->out_head * 2 >= len) {
    /* Compact so a consumer that pops regularly keeps the queue small. */
    g_array_remove_range (dec->out_states, 0, dec->out_head);
    if (dec->posteriors)
      g_array_remove_range (dec->out_post, 0, dec->out_head * K);
    dec->out_head = 0;
  }
  return TRUE;
}

static void
utterance_clear (VpDecoder *dec)
{
  dec->n = 0;
  dec->first = 0;
  dec->head = 0;
  dec->loglik = 0.0;
  dec->broken = FALSE;
  if (dec->whole) {
    g_array_set_size (dec->w_logb, 0);
    g_array_set_size (dec->w_psi, 0);
  }
}

static void
finish_whole (VpDecoder *dec)
{
  guint K = dec->K, T = dec->n, base;
  guint *path;
  double *gamma;
  VpFbStats st = { 0.0, 0.0, 0.0, 0.0 };

  dec->stats_pending = FALSE;
  if (T > 0) {
    const guint *psi = (const guint *) dec->w_psi->data;
    guint best = argmax (dec->delta, K);

    base = out_reserve (dec, T);
    path = &g_array_index (dec->out_states, guint, base);
    if (dec->delta[best] == -INFINITY) {
      memset (path, 0, sizeof (guint) * T);
    } else {
      path[T - 1] = best;
      for (guint t = T - 1; t > 0; t--)
        path[t - 1] = psi[(gsize) t * K + path[t]];
    }
    if (!dec->posteriors) {
      /* stats on demand: keep this ln b, the next utterance fills the other array */
      GArray *tmp = dec->s_logb;

      dec->s_logb = dec->w_logb;
      dec->w_logb = tmp;
      dec->stats_pending = TRUE;
      return;
    }
    gamma = &g_array_index (dec->out_post, double, (gsize) base * K);
    if (!vp_hmm_forward_backward (dec->hmm, (const double *) dec->w_logb->data, T, gamma,
            &st, NULL)) {
      memset (gamma, 0, sizeof (double) * T * K);
      for (guint t = 0; t < T; t++)
        gamma[(gsize) t * K + path[t]] = 1.0;
    }
  }
  dec->stats = st;
}

/* The pending utterance statistics of finish_whole(), as it would have
 * computed them (same ln b, same call). */
static void
stats_compute (VpDecoder *dec)
{
  VpFbStats st = { 0.0, 0.0, 0.0, 0.0 };

  vp_hmm_forward_backward (dec->hmm, (const double *) dec->s_logb->data, dec->stats_frames,
      NULL, &st, NULL);
  dec->stats = st;
  dec->stats_pending = FALSE;
  /* give the memory back: the decoder then holds what it held before lazy stats */
  g_array_unref (dec->s_logb);
  dec->s_logb = g_array_new (FALSE, FALSE, sizeof (double));
}

static void
finish_fixed_lag (VpDecoder *dec)
{
  guint K = dec->K, count = dec->n - dec->first, base, j;

  if (count > 0) {
    base = out_reserve (dec, count);
    j = argmax (dec->delta, K);
    for (guint i = 0; i < K; i++)
      dec->beta[i] = 1.0;
    for (guint tau = dec->n - 1;; tau--) {
      gsize idx = base + (tau - dec->first);

      g_array_index (dec->out_states, guint, idx) = j;
      if (dec->posteriors)
        ring_posterior (dec, tau, &g_array_index (dec->out_post, double, idx * K));
      if (tau == dec->first)
        break;
      j = dec->r_psi[(gsize) slot (dec, tau) * K + j];
      if (dec->posteriors)
        ring_backward (dec, tau);
    }
  }
  dec->stats = (VpFbStats) { dec->broken ? -INFINITY : dec->loglik, 0.0, 0.0, 0.0 };
}

void
vp_decoder_finish (VpDecoder *dec)
{
  g_return_if_fail (dec != NULL);
  if (dec->whole)
    finish_whole (dec);
  else
    finish_fixed_lag (dec);
  dec->stats_frames = dec->n;
  dec->has_stats = TRUE;
  utterance_clear (dec);
}

void
vp_decoder_reset (VpDecoder *dec)
{
  g_return_if_fail (dec != NULL);
  utterance_clear (dec);
  g_array_set_size (dec->out_states, 0);
  g_array_set_size (dec->out_post, 0);
  dec->out_head = 0;
  dec->has_stats = FALSE;
  dec->stats_pending = FALSE;
  if (dec->s_logb != NULL)
    g_array_set_size (dec->s_logb, 0);
}

guint
vp_decoder_pending (const VpDecoder *dec)
{
  g_return_val_if_fail (dec != NULL, 0);
  return dec->n - dec->first;
}

gboolean
vp_decoder_get_stats (VpDecoder *dec, guint *n_frames, VpFbStats *stats)
{
  g_return_val_if_fail (dec != NULL, FALSE);
  if (!dec->has_stats)
    return FALSE;
  if (dec->stats_pending && stats != NULL)
    stats_compute (dec);
  if (n_frames != NULL)
    *n_frames = dec->stats_frames;
  if (stats != NULL)
    *stats = dec->stats;
  return TRUE;
}
