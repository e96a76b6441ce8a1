/* voicepuppet — analysis: feature frames in, facial states out (DESIGN §1.5).
 *
 * Wraps everything vpviterbi needs so the element holds no numerics:
 * z-scoring with the puppet's normalisation, per-part voice emissions, one
 * VpDecoder per part (whole utterance or fixed lag), and the optional split
 * of utterances at long silences (when the puppet's voice config names an
 * energy dimension).
 *
 * Spliced-context front end (optional, docs/results.md): when the puppet's
 * voice config has "context-offsets" (ai: o_1..o_m), "context-mean" and
 * "context-std" (ad: V_in each) and "context-projection" (ad: voice_dims ×
 * m·V_in, row-major), each pushed frame has V_in raw features; they are
 * z-scored with context-mean/std, frame t's model features are
 * projection · [z_{t+o_1}; …; z_{t+o_m}] (neighbours clamped to the
 * utterance's first and last frames), then z-scored with the puppet's
 * voice_mean/std as usual. Frame t is decided max(o) frames later than
 * without it (vp_analyzer_context_lookahead()). The voice config's
 * energy-index and silence-threshold then refer to the raw input features
 * (z-scored with context-mean/std); finishing an utterance (a silence cut,
 * vp_analyzer_finish()) clamps its last frames' neighbours to its last frame,
 * as training clamps at the ends of its sequences. */
#pragma once

#include <glib.h>

#include "vp-decoder.h"
#include "vp-puppet.h"

G_BEGIN_DECLS

typedef struct _VpAnalyzer VpAnalyzer;

typedef enum {
  VP_ANALYZER_UTTERANCE_END = 1 << 0, /* this frame closed an utterance (silence split) */
  VP_ANALYZER_BAD_INPUT     = 1 << 1, /* non-finite features were replaced by the training mean */
} VpAnalyzerPushFlags;

/* puppet must be validated and outlive the analyzer. lag in frames or
 * VP_DECODER_WHOLE. silence_frames: split after this many consecutive silent
 * frames (0 = never; ignored when the puppet has no energy dimension). */
VpAnalyzer *vp_analyzer_new (const VpPuppet *puppet, guint lag, gboolean posteriors,
                             guint silence_frames);
/* network = FALSE ignores the puppet's voice network (no guide targets, and
 * its look-ahead is not waited for). vp_analyzer_new uses TRUE. */
VpAnalyzer *vp_analyzer_new_full (const VpPuppet *puppet, guint lag, gboolean posteriors,
                                  guint silence_frames, gboolean network);
void vp_analyzer_free (VpAnalyzer *an);

guint vp_analyzer_n_parts (const VpAnalyzer *an);
guint vp_analyzer_n_states (const VpAnalyzer *an);  /* total over parts */
/* TRUE when silence splitting is possible with this puppet. */
gboolean vp_analyzer_can_split (const VpAnalyzer *an);

/* Features per pushed frame: voice_dims, or V_in with the context front end. */
guint vp_analyzer_input_dims (const VpAnalyzer *an);
/* Extra frames of look-ahead of the context front end and the voice network
 * (the larger of their last offsets; 0 without either). */
guint vp_analyzer_context_lookahead (const VpAnalyzer *an);
/* vp_analyzer_input_dims() of an analyzer of this (validated) puppet: the
 * raw features per frame it must be fed (what vpfeatures must produce). */
guint vp_puppet_input_dims (const VpPuppet *puppet);

/* One frame of vp_analyzer_input_dims() raw (un-normalised) features. Returns VpAnalyzerPushFlags. */
guint vp_analyzer_push (VpAnalyzer *an, const float *features);
/* Next decided frame: n_parts global state indices, and (if enabled and
 * posteriors != NULL) n_states posteriors (each part's block sums to 1). */
gboolean vp_analyzer_pop (VpAnalyzer *an, guint32 *states, float *posteriors);
/* The puppet's voice network, when it has one (voice config "network-*",
 * vp-train.h): its prediction of the coefficients of every part (Σ_p n_pc +
 * n_pose values, parts in order) for each frame, the guide targets of
 * vp_synthesizer_push_guided. 0: no network (or network = FALSE). */
guint vp_analyzer_guide_dims (const VpAnalyzer *an);
/* vp_analyzer_pop, and the frame's guide target (guide_dims floats) when
 * guide != NULL and the analyzer has a network. */
gboolean vp_analyzer_pop_guided (VpAnalyzer *an, guint32 *states, float *posteriors,
                                 float *guide);
void vp_analyzer_finish (VpAnalyzer *an);
void vp_analyzer_reset (VpAnalyzer *an);
guint vp_analyzer_pending (const VpAnalyzer *an);
/* Emission weight κ: the decoders see κ · ln p(features | state). The
 * default is the puppet's voice config "emission-scale" (a double in
 * (0, 1]), else 1 (the plain HMM). Consecutive feature frames overlap and
 * are far from independent, so full-covariance voice likelihoods are
 * over-confident and swamp the transition probabilities that carry the
 * context; κ < 1 (an "acoustic scale", as speech recognisers use) lets
 * the state machine's context count (docs/results.md). Takes effect from
 * the next pushed frame; non-finite or non-positive values are ignored. */
void vp_analyzer_set_emission_scale (VpAnalyzer *an, double scale);
double vp_analyzer_get_emission_scale (const VpAnalyzer *an);
/* Diagnostics: keep every part's emissions of the current utterance, so
 * that after it finishes vp_analyzer_path_logprob gives
 * ln P(path | features) = ln P(X, path) − ln P(X) of any state path (T
 * frames of n_parts global states, as vp_analyzer_pop gives them). With the
 * true states this is the decoder's log-score, which an over-confident
 * decoder pays for (docs/results.md). Costs T·K doubles per part. NaN when
 * nothing was kept, T is not the utterance's length, a state is out of its
 * part's range, or the utterance was impossible; −∞ for a path the model
 * cannot take. */
void vp_analyzer_keep_emissions (VpAnalyzer *an);
double vp_analyzer_path_logprob (const VpAnalyzer *an, const guint32 *states, guint T);
/* Stats of the last finished utterance, summed over parts (whole mode). */
gboolean vp_analyzer_get_stats (const VpAnalyzer *an, guint *n_frames, VpFbStats *stats);

G_END_DECLS
