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
 * at t+lag, the posterior is α_t ⊙ β_{t|t+lag}. */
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
/* Drops everything (flush). */
void vp_decoder_reset (VpDecoder *dec);
/* Frames pushed but not yet decided. */
guint vp_decoder_pending (const VpDecoder *dec);

/* Statistics of the last finished utterance (whole mode; in fixed-lag mode
 * loglik is the filtered ln P(X) and the entropies are 0). Returns FALSE if
 * no utterance has finished yet. */
gboolean vp_decoder_get_stats (const VpDecoder *dec, guint *n_frames, VpFbStats *stats);

G_END_DECLS
