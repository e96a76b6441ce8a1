/* voicepuppet — synthesis: facial states in, face points out (DESIGN §1.6).
 *
 * Wraps everything vpgeodesic needs: per-part geodesic solvers (VpSynth),
 * resampling the state path to the output frame rate with velocity scaling
 * α = f_out / f_train (ALGORITHMS §3.1, pitfall 15), whole-utterance or
 * fixed-lag (sliding window) solving, the posterior-weighted variant, and
 * mapping PCA coefficients back to landmarks with an exaggeration factor. */
#pragma once

#include <glib.h>

#include "vp-decoder.h"
#include "vp-puppet.h"

G_BEGIN_DECLS

typedef struct _VpSynthesizer VpSynthesizer;

typedef struct {
  gint     in_fps_n, in_fps_d;    /* rate of the state frames (the puppet's training rate) */
  gint     out_fps_n, out_fps_d;  /* rate of the output face frames */
  guint    lag;                   /* output frames of look-ahead, or VP_DECODER_WHOLE */
  gboolean use_posteriors;        /* posterior-weighted synthesis (needs posteriors pushed) */
  double   exaggeration;          /* scales displacement from the mean face; 1 = as learned */
} VpSynthesizerConfig;

/* puppet must be validated and outlive the synthesizer. */
VpSynthesizer *vp_synthesizer_new (const VpPuppet *puppet, const VpSynthesizerConfig *config,
                                   GError **error);
void vp_synthesizer_free (VpSynthesizer *sy);
void vp_synthesizer_set_exaggeration (VpSynthesizer *sy, double exaggeration);
guint vp_synthesizer_n_points (const VpSynthesizer *sy);

/* One state frame: n_parts global state indices; posteriors (total states)
 * may be NULL unless use_posteriors. Returns FALSE (with error) for a state
 * index outside the puppet. */
gboolean vp_synthesizer_push (VpSynthesizer *sy, const guint32 *states, const float *posteriors,
                              GError **error);

/* The guide (vp_synth_guided): a per-frame target for the coefficients of
 * every part (Σ_p n_pc + n_pose values, parts in order), for example the
 * puppet's voice network. prec: one precision per coefficient (copied;
 * NULL or all zero switches the guide off). While it is on, every frame must
 * be pushed with vp_synthesizer_push_guided. Switched on during an utterance
 * it applies from the next one; a NaN (or infinite) target value means no
 * target for that coefficient at that frame. */
void vp_synthesizer_set_guide (VpSynthesizer *sy, const double *prec);
gboolean vp_synthesizer_has_guide (const VpSynthesizer *sy);
guint vp_synthesizer_guide_dims (const VpSynthesizer *sy);
/* vp_synthesizer_push with the frame's guide target (guide_dims floats, may
 * be NULL only while the guide is off). */
gboolean vp_synthesizer_push_guided (VpSynthesizer *sy, const guint32 *states,
                                     const float *posteriors, const float *guide,
                                     GError **error);

typedef struct {
  guint64 index;        /* output frame index since the last reset */
  float   confidence;   /* posterior of the chosen states when known, else 1 */
  float   pose[4];      /* tx, ty, scale, rotation (identity unless the puppet models pose) */
} VpSynthFrame;

/* Next finished output frame; points: 2 × n_points floats. */
gboolean vp_synthesizer_pop (VpSynthesizer *sy, VpSynthFrame *frame, float *points);
/* End of utterance: solves and releases every pending frame. The next
 * utterance starts continuously from the last output frame. */
gboolean vp_synthesizer_finish (VpSynthesizer *sy, GError **error);
/* Forgets everything, including continuity and the output frame counter. */
void vp_synthesizer_reset (VpSynthesizer *sy);
guint vp_synthesizer_pending (const VpSynthesizer *sy);

G_END_DECLS
