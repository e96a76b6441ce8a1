/* voicepuppet — the puppet: everything synthesis needs, in one file
 * (DESIGN §4, docs/model-format.md).
 *
 * A puppet has a landmark layout with its mean face (normalised face frame),
 * one or more parts (the paper's split: one model for the whole face, or
 * separate upper- and lower-face models), each with its own PCA face basis,
 * HMM, per-state face Gaussians over [coefficients, velocity] and per-state
 * voice Gaussians, and a voice side shared by all parts (feature layout and
 * z-score normalisation). Face Gaussians are in PCA-coefficient units per
 * training frame. */
#pragma once

#include <glib.h>

#include "vp-gaussian.h"
#include "vp-hmm.h"

G_BEGIN_DECLS

#define VP_PUPPET_VERSION 1
#define VP_PUPPET_MAGIC "VPUPPET"  /* 7 chars + NUL = 8 bytes at file start */
/* File header: magic (8), u32 LE version, u32 LE flags (0), u64 LE payload
 * length, SHA-256 of the payload (32). The payload follows. */
#define VP_PUPPET_HEADER_SIZE 56
/* vp_puppet_load() refuses larger files (and anything not a regular file). */
#define VP_PUPPET_MAX_FILE_SIZE (G_GUINT64_CONSTANT (1) << 30)
/* GVariant type of the payload (little-endian, normal form; docs/model-format.md):
 * ( (ii)                                   training framerate n/d
 *   (sauad)                                layout: name, iBUG point ids, mean face 2P
 *   a(sauuuadadadauauada(adad)a(adad))     parts: name, points, n_pc, n_pose, basis,
 *                                          basis_sd, π, A row_ptr, A col, A val,
 *                                          face Gaussians (mean, cov), voice Gaussians
 *   (sadada{sv})                           voice: kinds, mean, std, front-end config
 *   a{sv} )                                training metadata */
#define VP_PUPPET_PAYLOAD_TYPE \
  "((ii)(sauad)a(sauuuadadadauauada(adad)a(adad))(sadada{sv})a{sv})"

typedef struct {
  gchar      *name;       /* "face", "upper", "lower", ... */
  guint       n_points;   /* points of the layout this part moves */
  guint      *points;     /* n_points indices into the layout, ascending */
  guint       n_pc;       /* PCA components */
  guint       n_pose;     /* 0, or 4: (tx, ty, ln scale, rotation) appended to the coefficients */
  guint       n_states;   /* K: length of face[] and voice[]; equals hmm->n_states */
  double     *basis;      /* n_pc × (2·n_points) row-major, orthonormal rows, x/y interleaved */
  double     *basis_sd;   /* n_pc: standard deviation of each coefficient in training */
  VpHmm      *hmm;        /* K states (owned; NULL until set) */
  VpGaussian *face;       /* K Gaussians, dim 2·(n_pc + n_pose): [coefficients, velocity] */
  VpGaussian *voice;      /* K Gaussians, dim voice_dims, over z-scored features */
} VpPuppetPart;

typedef struct {
  guint    version;
  gint     fps_n, fps_d;    /* training frame rate */
  /* layout */
  gchar   *layout;          /* e.g. "ibug68" */
  guint    n_points;        /* P */
  guint   *point_ids;       /* P iBUG point numbers (0-based) */
  double  *mean_face;       /* 2P, x/y interleaved, normalised face frame */
  /* parts */
  guint         n_parts;
  VpPuppetPart *parts;
  /* voice side */
  guint    voice_dims;
  gchar   *voice_kinds;     /* feature groups, as in x-vp-features caps (may be "") */
  double  *voice_mean;      /* voice_dims: z-score normalisation */
  double  *voice_std;       /* voice_dims, > 0 */
  GVariant *voice_config;   /* a{sv}: the front end's settings (sample-rate independent) */
  /* training metadata: a{sv} (frames, log-posterior history, perplexity, ...) */
  GVariant *metadata;
} VpPuppet;

/* An empty puppet (version VP_PUPPET_VERSION, no layout, no parts). Every
 * pointer in it is owned by the puppet and released by vp_puppet_free(). */
VpPuppet *vp_puppet_new (void);
void vp_puppet_free (VpPuppet *puppet);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpPuppet, vp_puppet_free)

/* Replaces the parts array with n_parts zeroed parts (to be set up with vp_puppet_part_init). */
void vp_puppet_alloc_parts (VpPuppet *puppet, guint n_parts);

/* Allocates part arrays (points, basis, sd, K face and voice Gaussians,
 * zeroed) for the given sizes; part must be zeroed or cleared. The HMM is
 * left NULL: set part->hmm (e.g. vp_hmm_new_sparse) with n_states states. */
void vp_puppet_part_init (VpPuppetPart *part, const char *name, guint n_points, guint n_pc,
                          guint n_pose, guint n_states, guint voice_dims);
/* Frees everything a part owns and zeroes it. */
void vp_puppet_part_clear (VpPuppetPart *part);
guint vp_puppet_part_dim (const VpPuppetPart *part);   /* n_pc + n_pose */
/* Total states over all parts (global state index = part offset + local index). */
guint vp_puppet_total_states (const VpPuppet *puppet);
guint vp_puppet_part_state_offset (const VpPuppet *puppet, guint part);

/* Full validation (every dimension, probability row, covariance); prepares
 * the HMMs and Gaussians (Cholesky factors) so the puppet is ready to use.
 * FALSE with VP_ERROR_INVALID_MODEL and a message naming the part, state
 * and field. */
gboolean vp_puppet_validate (VpPuppet *puppet, GError **error);

/* Serialise (header + checksum + GVariant) / parse. Serialising does not
 * validate (a puppet must only be self-consistent in its array sizes); load
 * checks header, checksum, payload type and then validates. Errors: VP_ERROR
 * BAD_MAGIC, VERSION, TRUNCATED, CORRUPT, INVALID_MODEL; vp_puppet_load()
 * also G_FILE_ERROR from reading the file. */
GBytes *vp_puppet_serialize (const VpPuppet *puppet);
VpPuppet *vp_puppet_load_bytes (GBytes *bytes, GError **error);
VpPuppet *vp_puppet_load (const char *path, GError **error);
/* Atomic: writes a temporary file beside path, syncs, renames. On failure
 * the previous file at path is untouched and no temporary is left. A
 * symbolic link is followed (its target replaced); a character device or
 * FIFO is written to, not replaced; other non-regular paths are refused. */
gboolean vp_puppet_save (const VpPuppet *puppet, const char *path, GError **error);

/* Face points (2P, normalised frame) for per-part coefficient vectors:
 * coeffs[p] has vp_puppet_part_dim(part p) entries (pose entries ignored
 * here; a NULL coeffs[p] counts as zeros). mean face + exaggeration ·
 * Σ_parts basisᵀ·coeffs. */
void vp_puppet_points (const VpPuppet *puppet, const double *const *coeffs,
                       double exaggeration, float *points_out);

/* A small, fully specified puppet built in code (no training, no file): an
 * iBUG-68 face with hand-made articulation modes (jaw, lip width, rounding,
 * brows, blink), a ring-like 8-state HMM per part and separable voice
 * Gaussians. n_parts is 1 (whole face) or 2 (upper/lower split). Used by the
 * tests and the README's demo. */
VpPuppet *vp_puppet_new_builtin (guint n_parts);

/* The voice dimension holding log energy (for silence cuts): the voice
 * config's energy-index, else (puppets from before it was recorded) the
 * total energy of vpfeatures' bands group where the puppet's kinds place
 * it; −1 when unknown. With the context front end it indexes the raw
 * features. */
gint vp_puppet_energy_index (const VpPuppet *puppet);

/* A voice network for vp_puppet_set_network (the "network-*" keys of the
 * voice config, docs/model-format.md): frame offsets, the input z-score
 * (in_dims values each: the raw features' context-mean/std, or the plain
 * voice_mean/std), weights w1 (hidden × n_offsets·in_dims), b1 (hidden),
 * w2 (outputs × hidden), b2, out_mean, out_scale and residual (outputs each;
 * outputs = Σ_p n_pc + n_pose), and the default guide weight. */
typedef struct {
  guint         n_offsets;
  const gint32 *offsets;
  guint         in_dims;
  const double *in_mean, *in_std;
  guint         hidden, outputs;
  const double *w1, *b1, *w2, *b2;
  const double *out_mean, *out_scale, *residual;
  double        weight;
} VpPuppetNetwork;

/* Writes (replaces) the network's keys in the puppet's voice config. */
void vp_puppet_set_network (VpPuppet *puppet, const VpPuppetNetwork *net);

/* The guide's precisions for a puppet with a voice network (voice config
 * "network-residual", "network-weight"): prec[a] = weight / residual[a] for
 * the Σ_p n_pc + n_pose coefficients. weight < 0 takes the puppet's
 * "network-weight". FALSE (prec untouched) without a usable network. */
gboolean vp_puppet_guide_precision (const VpPuppet *puppet, double weight, double *prec);
/* The puppet's default guide weight (0 without a network). */
double vp_puppet_guide_weight (const VpPuppet *puppet);

G_END_DECLS
