/* voicepuppet — training a puppet from synchronised face and voice
 * sequences (Brand 1999 §3–§4.3; ALGORITHMS §0, §1, §2.4, §2.6).
 *
 * For every part (the whole face, or the upper and lower face with split):
 * PCA of the normalised face shapes, observations [coefficients (+ head
 * pose), velocity] with velocities as backward differences (the first frame
 * of each sequence has none and is not used), each block scaled by one
 * global factor per group (coefficients; translation; log scale; rotation),
 * an entropic (or ML) HMM from a k-means++ start, then the voice Gaussians
 * remapped from the facial occupancy γ on the z-scored voice features. The
 * puppet stores the face Gaussians un-scaled, in PCA-coefficient (and pose)
 * units per training frame (docs/model-format.md). Diagnostics go into the
 * puppet's metadata (docs/training.md).
 *
 * Deterministic: the same data, configuration and seed give a
 * bit-identical puppet. Nothing is shared between VpTrain instances. */
#pragma once

#include <glib.h>

#include "model/vp-puppet.h"

G_BEGIN_DECLS

typedef enum {
  VP_TRAIN_PRIOR_ENTROPIC,   /* entropic MAP with extinction (the paper) */
  VP_TRAIN_PRIOR_ML,         /* conventional maximum-likelihood Baum–Welch, same code with z = 0 */
} VpTrainPrior;

#define VP_TRAIN_MAX_CONTEXT 16
#define VP_TRAIN_MAX_NETWORK_CONTEXT 32

typedef struct {
  /* the streams */
  gint         fps_n, fps_d;    /* frame rate of both streams */
  const gchar *layout;          /* face layout (vp_layout_subset() name, e.g. "ibug68"); other
                                   names are kept, with point ids 0..P−1 (no split then) */
  guint        n_points;        /* P: points per face frame */
  guint        voice_dims;      /* V: features per voice frame */
  const gchar *voice_kinds;     /* feature groups (x-vp-features "kinds"), may be NULL */
  GVariant    *voice_config;    /* a{sv} front-end settings to store, may be NULL; the puppet
                                   gets them completed with lpc-order, energy-index and
                                   silence-threshold where the kinds (vpfeatures groups)
                                   and V locate the energy (docs/training.md) */
  /* the model */
  guint        n_states;        /* initial states per part (default 60) */
  VpTrainPrior prior;
  double       z;               /* entropic exponent (default 1) */
  guint32      seed;
  guint        max_iterations;  /* EM epochs per part (default 100) */
  guint        pca_components;  /* 0: choose by pca_variance */
  double       pca_variance;    /* fraction of shape variance to keep (default 0.97) */
  guint        pca_max;         /* choosing by variance: at most this many components (default 20) */
  double       pca_voice_share; /* choosing by variance: then keep only the components that carry
                                   at least this share of the face variance the voice predicts
                                   within the training sequences (held-out R² of a ridge
                                   regression from the voice, ±8 frames, times the component's
                                   variance; the voice test, docs/training.md; default 0.01;
                                   0: keep all) */
  gboolean     split;           /* separate 'upper' and 'lower' face parts */
  gboolean     pose;            /* model the head pose (tx, ty, ln scale, rotation) in the
                                   first part */
  gboolean     anneal;          /* anneal z from z − 2 (ALGORITHMS §1.2) */
  double       cov_prior;       /* covariance floor ε (default 1e-3) */
  double       voice_loading;   /* diagonal loading of the voice covariances (default 1e-3) */
  /* spliced-context voice front end (docs/training.md, vp-analyzer.h):
   * after the face model of each part is trained, the z-scored voice is
   * spliced at these frame offsets (clamped to each sequence's frames),
   * reduced by LDA on the facial occupancy γ (of all parts together) to
   * context_dims dimensions, and the voice Gaussians are remapped on that;
   * the puppet stores the projection in its voice config ("context-*") and
   * has voice_dims = context_dims. n_context = 0 turns it off. Default
   * -4, -2, 0, 2, 4 and 20 dims (at most n_context · V). */
  gint         context_offsets[VP_TRAIN_MAX_CONTEXT];   /* each in [−100, 100] */
  guint        n_context;
  guint        context_dims;
  double       context_reg;     /* LDA within-class loading (default 1e-3) */
  /* the voice network (docs/training.md, "The guide"): a regression from the
   * z-scored voice spliced at network_offsets straight to the coefficients
   * of every part (one hidden layer of network_hidden ReLU units, dropout,
   * Adam, network_epochs passes), stored in the voice config ("network-*")
   * with its residual variance on the training frames and the default guide
   * weight network_weight. At synthesis it pulls the state trajectory
   * towards its prediction (vp_synth_guided). network_hidden = 0 turns it
   * off. Default offsets −8, −6, −4, −3 … 3, 4, 6, 8 (13 frames), 128 units,
   * 30 epochs, weight 8. */
  gint         network_offsets[VP_TRAIN_MAX_NETWORK_CONTEXT];   /* each in [−100, 100] */
  guint        n_network;
  guint        network_hidden;
  guint        network_epochs;
  double       network_weight;
} VpTrainConfig;

void vp_train_config_init (VpTrainConfig *config);

/* Parses comma-separated context offsets ("-4,-2,0,2,4"; "" or NULL: none)
 * into config->context_offsets / n_context. FALSE with VP_ERROR_INVALID_ARG
 * (config unchanged) for something that is not a list of at most
 * VP_TRAIN_MAX_CONTEXT distinct integers in [−100, 100]. */
gboolean vp_train_config_set_context (VpTrainConfig *config, const gchar *offsets, GError **error);

typedef struct _VpTrain VpTrain;

/* Copies the configuration. NULL with VP_ERROR_INVALID_ARG for an
 * unusable one (no points, no voice dimensions, a bad frame rate, …). */
VpTrain *vp_train_new (const VpTrainConfig *config, GError **error);
void vp_train_free (VpTrain *train);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpTrain, vp_train_free)

/* One sequence of T synchronised frames: points (T × 2P, the normalised
 * face frame of x-vp-face), pose (T × 4: tx, ty, scale, rotation as in
 * VpFaceHeader; may be NULL unless config.pose) and voice (T × V raw
 * features). Copied. FALSE with VP_ERROR_INVALID_ARG for non-finite values
 * or a non-positive scale with pose. Sequences shorter than 2 frames are
 * accepted and ignored (no velocity). */
gboolean vp_train_add_sequence (VpTrain *train, const float *points, const float *pose,
                                const float *voice, guint T, GError **error);

guint vp_train_n_sequences (const VpTrain *train);
guint64 vp_train_n_frames (const VpTrain *train);        /* usable: Σ (T − 1) over T ≥ 2 */

typedef struct {
  const gchar *stage;          /* "pca", "init", "em", "extinction" (an epoch of an extinction
                                  trial: a candidate with a state removed), "remap", "network"
                                  (iteration: the network's epoch), "done" */
  guint        part, n_parts;
  const gchar *part_name;
  guint        iteration, max_iterations;
  guint        n_states;
  double       z;
  double       log_posterior, log_likelihood;
} VpTrainProgress;

/* Return FALSE to cancel. */
typedef gboolean (*VpTrainProgressFunc) (const VpTrainProgress *progress, gpointer user_data);

/* Trains and returns a validated puppet, or NULL with VP_ERROR_INVALID_ARG
 * (too few frames, constant data, a split the layout cannot do, a constant
 * head pose with pose, …; the message says why), VP_ERROR_NUMERIC, or
 * VP_ERROR_FAILED "cancelled". May be called again (e.g. after adding data). */
VpPuppet *vp_train_run (VpTrain *train, VpTrainProgressFunc func, gpointer user_data,
                        GError **error);

G_END_DECLS
