/* voicepuppet — the built-in puppet: a small, fully specified model made in
 * code (no training, no blob), for tests and demos.
 *
 * Face: the iBUG-68 mean face of vp-layout.c with five hand-made
 * articulation modes (jaw open, lip width, lip rounding, brow raise, blink),
 * orthonormalised by Gram–Schmidt in that order. Each part gets the modes
 * whose points it moves. Every part has 8 states on a sticky ring (self 0.7,
 * next 0.2, opposite 0.1) with full-covariance face Gaussians over
 * [coefficients, velocity] and voice Gaussians 5 sd apart over 8 z-scored
 * dimensions, so Viterbi on features sampled from them recovers the states. */
#include "vp-puppet.h"

#include <math.h>
#include <string.h>

#include "face/vp-layout.h"

#define N_STATES 8
#define VOICE_DIMS 8
#define N_MODES 5

typedef struct {
  guint8 point;
  double dx, dy;        /* image frame: x right, y down */
} Move;

typedef struct {
  const char *name;
  double sd;            /* basis_sd: training-like spread of the coefficient */
  const Move *moves;
  guint n_moves;
} Mode;

/* Points 48/54 and 60/64 are the outer and inner mouth corners; 48 is on the
 * image left, so "outwards" is −x for it. */
static const Move jaw_open[] = {
  { 5, 0, 0.4 }, { 6, 0, 0.7 }, { 7, 0, 0.9 }, { 8, 0, 1.0 }, { 9, 0, 0.9 }, { 10, 0, 0.7 },
  { 11, 0, 0.4 },
  { 48, 0, 0.3 }, { 54, 0, 0.3 }, { 60, 0, 0.3 }, { 64, 0, 0.3 },
  { 55, 0, 0.5 }, { 56, 0, 0.75 }, { 57, 0, 0.8 }, { 58, 0, 0.75 }, { 59, 0, 0.5 },
  { 65, 0, 0.7 }, { 66, 0, 0.75 }, { 67, 0, 0.7 },
};
static const Move lip_width[] = {
  { 48, -1.0, -0.2 }, { 54, 1.0, -0.2 }, { 60, -0.9, -0.15 }, { 64, 0.9, -0.15 },
  { 49, -0.5, 0 }, { 53, 0.5, 0 }, { 59, -0.5, 0 }, { 55, 0.5, 0 },
  { 61, -0.4, 0 }, { 63, 0.4, 0 }, { 67, -0.4, 0 }, { 65, 0.4, 0 },
};
static const Move lip_round[] = {
  { 48, 0.8, 0 }, { 54, -0.8, 0 }, { 60, 0.7, 0 }, { 64, -0.7, 0 },
  { 49, 0.4, -0.1 }, { 53, -0.4, -0.1 }, { 59, 0.4, 0.1 }, { 55, -0.4, 0.1 },
  { 50, 0.1, -0.25 }, { 51, 0, -0.3 }, { 52, -0.1, -0.25 },
  { 56, -0.1, 0.25 }, { 57, 0, 0.3 }, { 58, 0.1, 0.25 },
  { 61, 0.1, -0.2 }, { 62, 0, -0.2 }, { 63, -0.1, -0.2 },
  { 65, -0.1, 0.2 }, { 66, 0, 0.2 }, { 67, 0.1, 0.2 },
};
static const Move brow_raise[] = {
  { 17, 0, -0.7 }, { 18, 0, -0.9 }, { 19, 0, -1.0 }, { 20, 0, -0.9 }, { 21, 0, -0.8 },
  { 22, 0, -0.8 }, { 23, 0, -0.9 }, { 24, 0, -1.0 }, { 25, 0, -0.9 }, { 26, 0, -0.7 },
};
static const Move blink[] = {
  { 37, 0, 1.0 }, { 38, 0, 1.0 }, { 43, 0, 1.0 }, { 44, 0, 1.0 },
};

static const Mode modes[N_MODES] = {
  { "jaw-open", 0.25, jaw_open, G_N_ELEMENTS (jaw_open) },
  { "lip-width", 0.12, lip_width, G_N_ELEMENTS (lip_width) },
  { "lip-round", 0.10, lip_round, G_N_ELEMENTS (lip_round) },
  { "brow-raise", 0.08, brow_raise, G_N_ELEMENTS (brow_raise) },
  { "blink", 0.10, blink, G_N_ELEMENTS (blink) },
};
enum { JAW, WIDTH, ROUND, BROW, BLINK };

/* A state: label, mean coefficient and velocity per mode (modes the part
 * lacks are skipped). */
typedef struct {
  const char *label;
  double pos[N_MODES], vel[N_MODES];
} State;

/* Whole face (1 part): jaw, width, round, brow, blink. */
static const State face_states[N_STATES] = {
  { "closed", { 0.00, 0.00, 0.00, 0.00, 0.00 }, { 0 } },
  { "opening", { 0.30, 0.02, 0.00, 0.03, 0.00 }, { 0.06, 0.00, 0.00, 0.01, 0.00 } },
  { "open", { 0.60, 0.05, 0.00, 0.06, 0.00 }, { 0 } },
  { "wide", { 0.20, 0.30, -0.05, 0.02, 0.00 }, { 0.00, 0.02, 0.00, 0.00, 0.00 } },
  { "round", { 0.20, -0.20, 0.25, 0.00, 0.00 }, { 0.00, -0.02, 0.02, 0.00, 0.00 } },
  { "closing", { 0.25, 0.00, 0.05, 0.02, 0.00 }, { -0.06, 0.00, -0.01, -0.01, 0.00 } },
  { "emphasis", { 0.40, 0.05, 0.00, 0.20, 0.00 }, { 0.00, 0.00, 0.00, 0.02, 0.00 } },
  { "blink", { 0.05, 0.00, 0.00, -0.03, 0.20 }, { 0.00, 0.00, 0.00, 0.00, 0.03 } },
};
/* Upper face (brow, blink). */
static const State upper_states[N_STATES] = {
  { "neutral", { [BROW] = 0.00, [BLINK] = 0.00 }, { 0 } },
  { "raising", { [BROW] = 0.08 }, { [BROW] = 0.02 } },
  { "raised", { [BROW] = 0.18 }, { 0 } },
  { "lowering", { [BROW] = 0.08 }, { [BROW] = -0.02 } },
  { "frown", { [BROW] = -0.08 }, { 0 } },
  { "blink", { [BLINK] = 0.20 }, { [BLINK] = 0.03 } },
  { "half-lid", { [BLINK] = 0.08 }, { 0 } },
  { "attentive", { [BROW] = 0.05, [BLINK] = -0.03 }, { 0 } },
};
/* Lower face (jaw, width, round). */
static const State lower_states[N_STATES] = {
  { "closed", { 0 }, { 0 } },
  { "opening", { [JAW] = 0.30, [WIDTH] = 0.02 }, { [JAW] = 0.06 } },
  { "open", { [JAW] = 0.60, [WIDTH] = 0.05 }, { 0 } },
  { "wide", { [JAW] = 0.20, [WIDTH] = 0.30, [ROUND] = -0.05 }, { [WIDTH] = 0.02 } },
  { "round", { [JAW] = 0.20, [WIDTH] = -0.20, [ROUND] = 0.25 }, { [WIDTH] = -0.02, [ROUND] = 0.02 } },
  { "closing", { [JAW] = 0.25, [ROUND] = 0.05 }, { [JAW] = -0.06, [ROUND] = -0.01 } },
  { "half-open", { [JAW] = 0.35, [WIDTH] = 0.10 }, { 0 } },
  { "pressed", { [JAW] = -0.05, [WIDTH] = 0.10, [ROUND] = -0.05 }, { 0 } },
};

typedef struct {
  const char *name;
  const char *subset;           /* vp_layout_subset() name */
  const State *states;
} PartSpec;

static const PartSpec whole_face = { "face", "ibug68", face_states };
static const PartSpec split[2] = {
  { "upper", "upper", upper_states },   /* brows, nose, eyes: 17-47 */
  { "lower", "lower", lower_states },   /* jaw contour 0-16, mouth 48-67 */
};

/* Index of point pt in the part (-1 if absent). */
static gint
local_index (const VpPuppetPart *part, guint pt)
{
  for (guint i = 0; i < part->n_points; i++)
    if (part->points[i] == pt)
      return (gint) i;
  return -1;
}

static gboolean
mode_in_part (const Mode *mode, const VpPuppetPart *part)
{
  for (guint m = 0; m < mode->n_moves; m++)
    if (local_index (part, mode->moves[m].point) < 0)
      return FALSE;
  return TRUE;
}

/* Modified Gram–Schmidt on the rows of basis (n × len), in place. */
static void
orthonormalise (double *basis, guint n, guint len)
{
  for (guint a = 0; a < n; a++) {
    double *ra = basis + (gsize) a * len, norm = 0.0;

    for (guint b = 0; b < a; b++) {
      const double *rb = basis + (gsize) b * len;
      double dot = 0.0;

      for (guint i = 0; i < len; i++)
        dot += ra[i] * rb[i];
      for (guint i = 0; i < len; i++)
        ra[i] -= dot * rb[i];
    }
    for (guint i = 0; i < len; i++)
      norm += ra[i] * ra[i];
    norm = sqrt (norm);
    g_assert (norm > 1e-6);
    for (guint i = 0; i < len; i++)
      ra[i] /= norm;
  }
}

/* cov = D R D with D = diag (sd) and R = I plus a few correlations whose
 * absolute row sums stay below 1 (diagonally dominant, hence PD). */
static void
face_covariance (double *cov, const double *sd, guint n_pc, guint state)
{
  guint d = 2 * n_pc;
  double rho = (state % 2 == 0) ? 0.1 : -0.1;     /* neighbouring coefficients */

  memset (cov, 0, sizeof (double) * d * d);
  for (guint i = 0; i < d; i++)
    cov[i * d + i] = 1.0;
  for (guint blk = 0; blk < 2; blk++)
    for (guint k = 0; k + 1 < n_pc; k++) {
      guint i = blk * n_pc + k;

      cov[i * d + i + 1] = cov[(i + 1) * d + i] = rho;
    }
  for (guint k = 0; k < n_pc; k++)          /* position ↔ its own velocity */
    cov[k * d + n_pc + k] = cov[(n_pc + k) * d + k] = 0.3;
  for (guint i = 0; i < d; i++)
    for (guint j = 0; j < d; j++)
      cov[i * d + j] *= sd[i] * sd[j];
}

static void
build_part (VpPuppetPart *part, const PartSpec *spec, guint part_index)
{
  guint points[VP_IBUG68_N_POINTS], n_points = vp_layout_subset (spec->subset, points);
  guint mode_ids[N_MODES], n_pc = 0, len;
  double pi[N_STATES], a[N_STATES * N_STATES], sd[2 * N_MODES];

  /* modes that only move this part's points */
  {
    VpPuppetPart probe = { .n_points = n_points, .points = points };

    for (guint m = 0; m < N_MODES; m++)
      if (mode_in_part (&modes[m], &probe))
        mode_ids[n_pc++] = m;
  }
  vp_puppet_part_init (part, spec->name, n_points, n_pc, 0, N_STATES, VOICE_DIMS);
  memcpy (part->points, points, sizeof (guint) * n_points);

  len = 2 * n_points;
  for (guint k = 0; k < n_pc; k++) {
    const Mode *mode = &modes[mode_ids[k]];

    for (guint m = 0; m < mode->n_moves; m++) {
      gint i = local_index (part, mode->moves[m].point);

      part->basis[k * len + 2 * i] = mode->moves[m].dx;
      part->basis[k * len + 2 * i + 1] = mode->moves[m].dy;
    }
    part->basis_sd[k] = mode->sd;
  }
  orthonormalise (part->basis, n_pc, len);

  /* sticky ring: self 0.7, next 0.2, opposite 0.1 */
  for (guint i = 0; i < N_STATES; i++) {
    pi[i] = 1.0 / N_STATES;
    for (guint j = 0; j < N_STATES; j++)
      a[i * N_STATES + j] = 0.0;
    a[i * N_STATES + i] = 0.7;
    a[i * N_STATES + (i + 1) % N_STATES] = 0.2;
    a[i * N_STATES + (i + N_STATES / 2) % N_STATES] = 0.1;
  }
  part->hmm = vp_hmm_new_dense (N_STATES, pi, a);

  /* face Gaussians: position sd ¼ of the coefficient's spread, velocity 0.4 of that */
  for (guint k = 0; k < n_pc; k++) {
    sd[k] = 0.25 * part->basis_sd[k];
    sd[n_pc + k] = 0.4 * sd[k];
  }
  for (guint j = 0; j < N_STATES; j++) {
    VpGaussian *g = &part->face[j];

    for (guint k = 0; k < n_pc; k++) {
      g->mean[k] = spec->states[j].pos[mode_ids[k]];
      g->mean[n_pc + k] = spec->states[j].vel[mode_ids[k]];
    }
    face_covariance (g->cov, sd, n_pc, j);
  }

  /* voice Gaussians: +2.5 on one dimension, −2.5 on another (codes shifted
   * per part), sd about 1 with a 0.2 correlation between neighbours */
  for (guint j = 0; j < N_STATES; j++) {
    VpGaussian *g = &part->voice[j];
    double s = 0.9 + 0.05 * (j % 3);

    g->mean[(j + part_index) % VOICE_DIMS] = 2.5;
    g->mean[(j + part_index + 3) % VOICE_DIMS] = -2.5;
    for (guint i = 0; i < VOICE_DIMS; i++) {
      g->cov[i * VOICE_DIMS + i] = s * s;
      if (i + 1 < VOICE_DIMS)
        g->cov[i * VOICE_DIMS + i + 1] = g->cov[(i + 1) * VOICE_DIMS + i] = 0.2 * s * s;
    }
  }
}

VpPuppet *
vp_puppet_new_builtin (guint n_parts)
{
  g_autoptr (VpPuppet) pp = NULL;
  const PartSpec *specs[2] = { &whole_face, NULL };
  GVariantDict meta;
  GPtrArray *labels;

  g_return_val_if_fail (n_parts == 1 || n_parts == 2, NULL);
  if (n_parts == 2) {
    specs[0] = &split[0];
    specs[1] = &split[1];
  }

  pp = vp_puppet_new ();
  pp->fps_n = 30000;
  pp->fps_d = 1001;
  pp->layout = g_strdup ("ibug68");
  pp->n_points = VP_IBUG68_N_POINTS;
  pp->point_ids = g_new (guint, VP_IBUG68_N_POINTS);
  for (guint i = 0; i < VP_IBUG68_N_POINTS; i++)
    pp->point_ids[i] = i;
  pp->mean_face = g_memdup2 (vp_layout_ibug68_mean (), sizeof (double) * 2 * VP_IBUG68_N_POINTS);

  pp->voice_dims = VOICE_DIMS;
  pp->voice_kinds = g_strdup ("builtin");
  pp->voice_mean = g_new0 (double, VOICE_DIMS);
  pp->voice_std = g_new (double, VOICE_DIMS);
  for (guint i = 0; i < VOICE_DIMS; i++)
    pp->voice_std[i] = 1.0;
  pp->voice_config = g_variant_ref_sink (g_variant_new_array (G_VARIANT_TYPE ("{sv}"), NULL, 0));

  vp_puppet_alloc_parts (pp, n_parts);
  labels = g_ptr_array_new ();
  for (guint p = 0; p < n_parts; p++) {
    build_part (&pp->parts[p], specs[p], p);
    for (guint j = 0; j < N_STATES; j++)
      g_ptr_array_add (labels, (gpointer) specs[p]->states[j].label);
  }

  g_variant_dict_init (&meta, NULL);
  g_variant_dict_insert (&meta, "source", "s", "builtin");
  g_variant_dict_insert (&meta, "frames", "t", (guint64) 0);
  g_variant_dict_insert (&meta, "states-initial", "u", N_STATES * n_parts);
  g_variant_dict_insert (&meta, "states-final", "u", N_STATES * n_parts);
  g_variant_dict_insert_value (&meta, "state-labels",
      g_variant_new_strv ((const gchar *const *) labels->pdata, labels->len));
  pp->metadata = g_variant_ref_sink (g_variant_dict_end (&meta));
  g_ptr_array_unref (labels);

  /* Also prepares the HMMs and Gaussians. Cannot fail: the data above is fixed. */
  {
    g_autoptr (GError) error = NULL;

    if (!vp_puppet_validate (pp, &error))
      g_error ("built-in puppet is invalid: %s", error->message);
  }
  return g_steal_pointer (&pp);
}
