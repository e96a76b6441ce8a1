/* voicepuppet — analysis: feature frames in, facial states out (DESIGN §1.5).
 *
 * Wraps everything vpviterbi needs so the element holds no numerics:
 * z-scoring with the puppet's normalisation, per-part voice emissions, one
 * VpDecoder per part (whole utterance or fixed lag), and the optional split
 * of utterances at long silences (when the puppet's voice config names an
 * energy dimension). */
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
void vp_analyzer_free (VpAnalyzer *an);

guint vp_analyzer_n_parts (const VpAnalyzer *an);
guint vp_analyzer_n_states (const VpAnalyzer *an);  /* total over parts */
/* TRUE when silence splitting is possible with this puppet. */
gboolean vp_analyzer_can_split (const VpAnalyzer *an);

/* One frame of voice_dims raw (un-normalised) features. Returns VpAnalyzerPushFlags. */
guint vp_analyzer_push (VpAnalyzer *an, const float *features);
/* Next decided frame: n_parts global state indices, and (if enabled and
 * posteriors != NULL) n_states posteriors (each part's block sums to 1). */
gboolean vp_analyzer_pop (VpAnalyzer *an, guint32 *states, float *posteriors);
void vp_analyzer_finish (VpAnalyzer *an);
void vp_analyzer_reset (VpAnalyzer *an);
guint vp_analyzer_pending (const VpAnalyzer *an);
/* Stats of the last finished utterance, summed over parts (whole mode). */
gboolean vp_analyzer_get_stats (const VpAnalyzer *an, guint *n_frames, VpFbStats *stats);

G_END_DECLS
