/* voicepuppet — streaming state decoder: whole-utterance or fixed-lag Viterbi,
 * with optional per-frame posteriors (forward–backward, or fixed-lag
 * smoothing over the same lag).
 *
 * Usage: push one frame of K log-densities at a time; pop decided frames in
 * order; call finish() at the end of an utterance to decide the rest. In
 * whole-utterance mode (lag == VP_DECODER_WHOLE) nothing is decided before
 * finish(), and the result is exactly vp_hmm_viterbi()/forward_backward()
 * of the utterance. In fixed-lag mode frame t is decided once frame t+lag has
 * been pushed: the Viterbi state is the one on the best partial path ending
 * at t+lag, the posterior is α_t ⊙ β_{t|t+lag}, normalised; finish()
 * backtracks the rest from the best final state. lag 0 is the filter.
 *
 * Memory: whole mode keeps ln b and ψ of the utterance (linear in T), and
 * without posteriors also the last finished utterance's ln b until its stats
 * are asked for or the next utterance finishes; fixed
 * lag keeps at most lag+1 frames (O(lag·K), allocated as the window fills),
 * plus the decided frames not yet popped.
 *
 * Bad input: NaN/+∞ in logb count as −∞ (vp-hmm.h). If a frame is
 * impossible (no state that the model can reach there can emit it):
 * whole mode behaves as vp_hmm_viterbi() (path all 0) with one-hot
 * posteriors on it; fixed-lag mode restarts at that frame with a flat prior
 * and carries on. Either way the utterance's stats have loglik = −∞. */
#pragma once

#include <glib.h>
#include "vp-hmm.h"

G_BEGIN_DECLS

#define VP_DECODER_WHOLE G_MAXUINT

typedef struct _VpDecoder VpDecoder;

/* hmm must be prepared and outlive the decoder. */
VpDecoder *vp_decoder_new (const VpHmm *hmm, guint lag, gboolean posteriors);
void vp_decoder_free (VpDecoder *dec);

void vp_decoder_push (VpDecoder *dec, const double *logb);
/* Next decided frame in order: its state and (if enabled and posterior != NULL) K posteriors. */
gboolean vp_decoder_pop (VpDecoder *dec, guint *state, double *posterior);
/* End of utterance: decides every pending frame. The next push starts a new
 * utterance (from π). */
void vp_decoder_finish (VpDecoder *dec);
/* Drops everything (flush): pending and undelivered frames, and the stats. */
void vp_decoder_reset (VpDecoder *dec);
/* Frames pushed but not yet decided. */
guint vp_decoder_pending (const VpDecoder *dec);

/* Statistics of the last finished utterance: in whole mode those of
 * vp_hmm_forward_backward(); in fixed-lag mode loglik is the filtered
 * ln P(X) = Σ_t ln P(x_t | x_1..x_{t−1}) and the entropies are 0. n_frames:
 * the utterance's length. Returns FALSE if no utterance has finished since
 * creation or reset(). In whole mode without posteriors the forward–backward
 * runs here, on the first call that asks for stats after finish() (the
 * decoder keeps that utterance's ln b until then), not in finish(). */
gboolean vp_decoder_get_stats (VpDecoder *dec, guint *n_frames, VpFbStats *stats);

G_END_DECLS
