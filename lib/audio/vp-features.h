/* voicepuppet — the acoustic front end (ALGORITHMS §4): a streaming
 * analyser that turns mono float audio into one feature vector per output
 * (video) frame.
 *
 * Output frame k describes the audio centred at t_k = k·fps_d/fps_n +
 * av_offset seconds, t = 0 being the first pushed sample (see also
 * vp_features_restart()). A stream of N input samples gives
 * ⌈N·fps_n / (rate·fps_d)⌉ frames (every frame whose time lies inside the
 * stream); windows reaching past either end of the stream see zeros.
 *
 * The input is converted to a fixed analysis rate (16 kHz by default)
 * through one low-pass filter (−6 dB at 7.4 kHz, flat to 6.8 kHz, ≥ 70 dB
 * from 8 kHz), applied also to input already at that rate, so the same
 * speech at 16 and 48 kHz gives the same features and the same dimensions.
 *
 * Feature groups, in this order in the vector (docs/features.md):
 *   lpc          ln G, a_1..a_p              (SPTK `lpc` with ln of the gain, when
 *                                            lpc_noise_floor = lpc_noise_level = 0)
 *   lpc-cepstra  c_1..c_p                    (SPTK `lpc2c`; c_0 = ln G)
 *   rasta-plp    c_0..c_q, liftered          (rastamat rastaplp, q = 12)
 *   plp          c_0..c_q, liftered          (the same without RASTA)
 *   formants     F1 F2 F3 B1 B2 B3 (kHz), valid (1 or 0)
 *   bands        E_low E_mid E_tot (ln power), voicing (0..1)
 * Outputs are always finite. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef enum {
  VP_FEATURE_LPC         = 1 << 0,
  VP_FEATURE_LPC_CEPSTRA = 1 << 1,
  VP_FEATURE_RASTA_PLP   = 1 << 2,
  VP_FEATURE_PLP         = 1 << 3,
  VP_FEATURE_FORMANTS    = 1 << 4,
  VP_FEATURE_BANDS       = 1 << 5,
} VpFeatureKind;

#define VP_FEATURE_N_KINDS 6
#define VP_FEATURE_ALL     ((1u << VP_FEATURE_N_KINDS) - 1)
/* ALGORITHMS §4.6: LPC cepstra, RASTA-PLP, formants, band energies. */
#define VP_FEATURE_DEFAULT (VP_FEATURE_LPC_CEPSTRA | VP_FEATURE_RASTA_PLP | \
                            VP_FEATURE_FORMANTS | VP_FEATURE_BANDS)

#define VP_FEATURES_DEFAULT_ANALYSIS_RATE 16000
#define VP_FEATURES_DEFAULT_PREEMPHASIS   0.97
/* White-noise correction before Levinson, r_0 ← r_0 (1 + λ) + σ² Σ w²:
 * λ = 1e−4 puts a floor 40 dB under the frame's own spectrum (as ITU-T
 * G.729 does), so that spectral holes (above a resampler's pass band) do not
 * make the coefficients depend on −70 dB leakage; σ = 2^−15 (one 16-bit
 * LSB, −90 dBFS) does the same for frames that are almost silent. Both 0
 * reproduce SPTK `lpc` exactly. */
#define VP_FEATURES_DEFAULT_LPC_NOISE_FLOOR 1e-4
#define VP_FEATURES_DEFAULT_LPC_NOISE_LEVEL (1.0 / 32768.0)
#define VP_FEATURES_LPC_WINDOW_S          0.025

typedef struct {
  guint  sample_rate;    /* input rate, Hz (≥ 1000) */
  guint  analysis_rate;  /* rate the features are computed at; 0 = the input
                          * as it is, unfiltered (for oracle comparisons) */
  gint   fps_n, fps_d;   /* output frame rate */
  guint  kinds;          /* VpFeatureKind bits, at least one */
  guint  lpc_order;      /* 0 = 2 + analysis_rate / 1000 */
  guint  plp_order;      /* all-pole order of (RASTA-)PLP, default 12 */
  double av_offset;      /* seconds added to every frame's analysis time */
  double preemphasis;    /* x[n] − α x[n−1] before LPC and formants (0 = none) */
  double lpc_noise_floor; /* relative white-noise correction λ (0 = none) */
  double lpc_noise_level; /* absolute noise floor σ, rms re full scale (0 = none) */
} VpFeaturesConfig;

/* Defaults: 16 kHz input and analysis, 30000/1001 fps, VP_FEATURE_DEFAULT. */
void vp_features_config_init (VpFeaturesConfig *cfg);

/* Group names ("lpc", "lpc-cepstra", "rasta-plp", "plp", "formants", "bands"). */
const gchar *vp_feature_kind_name (VpFeatureKind kind);
/* "lpc,bands" style list in vector order; g_free. */
gchar *vp_feature_kinds_to_string (guint kinds);
/* Parses a list separated by ',', '+' or '|' (spaces ignored); "all" and
 * "default" are accepted. FALSE with VP_ERROR_INVALID_ARG on unknown names. */
gboolean vp_feature_kinds_from_string (const gchar *str, guint *kinds, GError **error);

/* Vector length for cfg (after defaults are resolved), 0 if cfg is invalid. */
guint vp_features_config_n_dims (const VpFeaturesConfig *cfg);
/* Offset of a group inside cfg's vector (as vp_features_group_offset() of a
 * VpFeatures made from cfg), −1 if not selected or cfg is invalid. */
gint vp_features_config_group_offset (const VpFeaturesConfig *cfg, VpFeatureKind kind);

typedef struct VpFeatures VpFeatures;

VpFeatures *vp_features_new (const VpFeaturesConfig *cfg, GError **error);
void vp_features_free (VpFeatures *f);
/* The resolved configuration (defaults filled in). */
const VpFeaturesConfig *vp_features_get_config (const VpFeatures *f);
guint vp_features_n_dims (const VpFeatures *f);
/* Dimension names, e.g. "lpc.lnG", "rasta-plp.c3", "formants.F1", "bands.voicing". */
const gchar *vp_features_dim_name (const VpFeatures *f, guint i);
/* Offset of a group inside the vector, −1 if not selected. */
gint vp_features_group_offset (const VpFeatures *f, VpFeatureKind kind);

/* Feed n samples (any chunk size: the output does not depend on it).
 * Non-finite samples are replaced by 0; returns how many were. */
gsize vp_features_push (VpFeatures *f, const float *x, gsize n);
/* End of stream: the remaining frames become available. Further pushes are
 * ignored until vp_features_reset(). */
void vp_features_flush (VpFeatures *f);
/* Back to the state after vp_features_new(): frame 0 is at the next sample. */
void vp_features_reset (VpFeatures *f);
/* Reset so that frames are numbered from first_index, frame first_index + j
 * being at lead + j·fps_d/fps_n seconds (+ av_offset) after the next pushed
 * sample (lead ≥ 0). A stream that starts between two frames of a global
 * frame grid (e.g. after a seek) keeps its frames on that grid this way.
 * vp_features_reset() is vp_features_restart (f, 0, 0). */
void vp_features_restart (VpFeatures *f, guint64 first_index, double lead);
/* Frames ready to pull. */
guint vp_features_n_ready (const VpFeatures *f);
/* Copy the next completed vector (n_dims floats) to out; index receives its
 * frame number k. FALSE when none is ready. */
gboolean vp_features_pull (VpFeatures *f, float *out, guint64 *index);
/* Input samples received since the last reset. */
guint64 vp_features_samples_in (const VpFeatures *f);
/* Upper bound, in seconds, of how much input past t_k (without the
 * offset) is needed before frame k is complete. */
double vp_features_latency (const VpFeatures *f);

G_END_DECLS
