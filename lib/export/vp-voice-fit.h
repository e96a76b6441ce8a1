/* voicepuppet — a rough voice side for a puppet from audio alone, without
 * video: `voicepuppet make-puppet --voice-from speech.wav`.
 *
 * Gives a face-only puppet (the built-in one) voice Gaussians of the front
 * end's real features, so it can be driven by audio end to end: frames are
 * ranked by loudness, states by how far their mean face is from rest (for
 * the mouth part: mouth opening plus jaw), and the frames of the r-th
 * loudness quantile train the voice Gaussian of the r-th state. The result
 * opens the mouth with loudness and closes it in silence; it is a stand-in
 * for a trained puppet (tests, quick previews), not a model of a speaker. */
#pragma once

#include <glib.h>

#include "model/vp-puppet.h"

G_BEGIN_DECLS

/* features: T × V raw frames; kinds: the x-vp-features kinds they have
 * (stored); energy_index: the dimension holding log energy. Replaces the
 * voice side of every part (diagonal covariances), sets voice_config
 * energy-index and silence-threshold, records metadata "voice-source" and
 * revalidates. FALSE with VP_ERROR_INVALID_ARG when there are fewer frames
 * than twice the states of a part or a dimension is out of range. */
gboolean vp_puppet_fit_voice_by_energy (VpPuppet *puppet, const float *features, guint T,
                                        guint V, const gchar *kinds, guint energy_index,
                                        GError **error);

G_END_DECLS
