/* voicepuppet — the puppet: struct management, validation, face points.
 * File I/O is in vp-puppet-io.c, the built-in puppet in vp-builtin.c. */
#include "vp-puppet.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "audio/vp-features.h"
#include "core/vp-error.h"
#include "core/vp-linalg.h"

/* Tolerances of vp_puppet_validate(). */
#define PROB_TOL 1e-6        /* π and rows of A sum to 1 */
#define ORTHO_TOL 1e-6       /* basis rows: |bᵢ·bⱼ − δᵢⱼ| */

VpPuppet *
vp_puppet_new (void)
{
  VpPuppet *puppet = g_new0 (VpPuppet, 1);

  puppet->version = VP_PUPPET_VERSION;
  return puppet;
}

void
vp_puppet_part_clear (VpPuppetPart *part)
{
  g_free (part->name);
  g_free (part->points);
  g_free (part->basis);
  g_free (part->basis_sd);
  vp_hmm_free (part->hmm);
  for (guint j = 0; j < part->n_states; j++) {
    if (part->face != NULL)
      vp_gaussian_clear (&part->face[j]);
    if (part->voice != NULL)
      vp_gaussian_clear (&part->voice[j]);
  }
  g_free (part->face);
  g_free (part->voice);
  memset (part, 0, sizeof (*part));
}

void
vp_puppet_free (VpPuppet *puppet)
{
  if (puppet == NULL)
    return;
  for (guint p = 0; p < puppet->n_parts; p++)
    vp_puppet_part_clear (&puppet->parts[p]);
  g_free (puppet->parts);
  g_free (puppet->layout);
  g_free (puppet->point_ids);
  g_free (puppet->mean_face);
  g_free (puppet->voice_kinds);
  g_free (puppet->voice_mean);
  g_free (puppet->voice_std);
  g_clear_pointer (&puppet->voice_config, g_variant_unref);
  g_clear_pointer (&puppet->metadata, g_variant_unref);
  g_free (puppet);
}

void
vp_puppet_alloc_parts (VpPuppet *puppet, guint n_parts)
{
  for (guint p = 0; p < puppet->n_parts; p++)
    vp_puppet_part_clear (&puppet->parts[p]);
  g_free (puppet->parts);
  puppet->parts = g_new0 (VpPuppetPart, n_parts);
  puppet->n_parts = n_parts;
}

void
vp_puppet_part_init (VpPuppetPart *part, const char *name, guint n_points, guint n_pc,
                     guint n_pose, guint n_states, guint voice_dims)
{
  guint d = 2 * (n_pc + n_pose);

  part->name = g_strdup (name != NULL ? name : "");
  part->n_points = n_points;
  part->points = g_new0 (guint, n_points);
  part->n_pc = n_pc;
  part->n_pose = n_pose;
  part->basis = g_new0 (double, (gsize) n_pc * 2 * n_points);
  part->basis_sd = g_new0 (double, n_pc);
  part->hmm = NULL;
  part->n_states = n_states;
  part->face = g_new0 (VpGaussian, n_states);
  part->voice = g_new0 (VpGaussian, n_states);
  for (guint j = 0; j < n_states; j++) {
    vp_gaussian_init (&part->face[j], d);
    vp_gaussian_init (&part->voice[j], voice_dims);
  }
}

guint
vp_puppet_part_dim (const VpPuppetPart *part)
{
  return part->n_pc + part->n_pose;
}

guint
vp_puppet_total_states (const VpPuppet *puppet)
{
  return vp_puppet_part_state_offset (puppet, puppet->n_parts);
}

guint
vp_puppet_part_state_offset (const VpPuppet *puppet, guint part)
{
  guint offset = 0;

  for (guint p = 0; p < part && p < puppet->n_parts; p++)
    offset += puppet->parts[p].n_states;
  return offset;
}

/* ---- validation -------------------------------------------------------- */

static gboolean G_GNUC_PRINTF (2, 3)
invalid (GError **error, const char *format, ...)
{
  va_list args;

  va_start (args, format);
  g_propagate_error (error, g_error_new_valist (VP_ERROR, VP_ERROR_INVALID_MODEL, format, args));
  va_end (args);
  return FALSE;
}

/* Index of the first non-finite entry, or -1. */
static gssize
first_non_finite (const double *x, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (!isfinite (x[i]))
      return (gssize) i;
  return -1;
}

static int
cmp_guint (const void *a, const void *b)
{
  guint x = *(const guint *) a, y = *(const guint *) b;

  return (x > y) - (x < y);
}

static gboolean
validate_gaussian (VpGaussian *g, guint expected_dim, const char *part, guint state,
                   const char *what, GError **error)
{
  g_autoptr (GError) local = NULL;
  gssize bad;

  if (g->dim != expected_dim)
    return invalid (error, "part '%s', state %u: %s Gaussian has dimension %u, expected %u",
        part, state, what, g->dim, expected_dim);
  if (g->mean == NULL || g->cov == NULL || g->chol == NULL)
    return invalid (error, "part '%s', state %u: %s Gaussian is not allocated", part, state, what);
  if ((bad = first_non_finite (g->mean, g->dim)) >= 0)
    return invalid (error, "part '%s', state %u: %s mean entry %" G_GSSIZE_FORMAT " is not finite",
        part, state, what, bad);
  if ((bad = first_non_finite (g->cov, (gsize) g->dim * g->dim)) >= 0)
    return invalid (error, "part '%s', state %u: %s covariance entry (%" G_GSSIZE_FORMAT
        ", %" G_GSSIZE_FORMAT ") is not finite", part, state, what,
        bad / (gssize) g->dim, bad % (gssize) g->dim);
  if (!vp_gaussian_prepare (g, &local))
    /* "covariance is not symmetric" / "covariance is not positive definite" */
    return invalid (error, "part '%s', state %u: %s %s", part, state, what, local->message);
  return TRUE;
}

static gboolean
validate_part (VpPuppet *puppet, guint p, guint *owner, GError **error)
{
  VpPuppetPart *part = &puppet->parts[p];
  const char *name = part->name;
  guint d, two_p;
  gssize bad;
  g_autoptr (GError) local = NULL;

  if (name == NULL || *name == '\0')
    return invalid (error, "part %u has no name", p);
  for (guint q = 0; q < p; q++)
    if (g_strcmp0 (puppet->parts[q].name, name) == 0)
      return invalid (error, "two parts are named '%s'", name);

  /* points: ascending indices into the layout, no point in two parts */
  if (part->n_points == 0 || part->points == NULL)
    return invalid (error, "part '%s' moves no points", name);
  for (guint i = 0; i < part->n_points; i++) {
    guint pt = part->points[i];

    if (pt >= puppet->n_points)
      return invalid (error, "part '%s': point %u (entry %u) is outside the layout (%u points)",
          name, pt, i, puppet->n_points);
    if (i > 0 && pt <= part->points[i - 1])
      return invalid (error, "part '%s': points are not strictly ascending (%u after %u)",
          name, pt, part->points[i - 1]);
    if (owner[pt] != 0)
      return invalid (error, "parts '%s' and '%s' overlap: both move layout point %u",
          puppet->parts[owner[pt] - 1].name, name, pt);
    owner[pt] = p + 1;
  }

  /* basis */
  two_p = 2 * part->n_points;
  if (part->n_pc == 0)
    return invalid (error, "part '%s': n_pc is 0 (no face components)", name);
  if (part->n_pc > two_p)
    return invalid (error, "part '%s': n_pc %u exceeds 2*n_points = %u", name, part->n_pc, two_p);
  if (part->n_pose != 0 && part->n_pose != 4)
    return invalid (error, "part '%s': n_pose must be 0 or 4, not %u", name, part->n_pose);
  if (part->basis == NULL || part->basis_sd == NULL)
    return invalid (error, "part '%s': basis is not allocated", name);
  if ((bad = first_non_finite (part->basis, (gsize) part->n_pc * two_p)) >= 0)
    return invalid (error, "part '%s': basis entry %" G_GSSIZE_FORMAT " is not finite", name, bad);
  for (guint a = 0; a < part->n_pc; a++)
    for (guint b = 0; b <= a; b++) {
      const double *ra = part->basis + (gsize) a * two_p, *rb = part->basis + (gsize) b * two_p;
      double dot = 0.0;

      for (guint i = 0; i < two_p; i++)
        dot += ra[i] * rb[i];
      if (fabs (dot - (a == b ? 1.0 : 0.0)) > ORTHO_TOL)
        return invalid (error, "part '%s': basis rows are not orthonormal (row %u . row %u = %.9g)",
            name, a, b, dot);
    }
  for (guint k = 0; k < part->n_pc; k++)
    if (!isfinite (part->basis_sd[k]) || part->basis_sd[k] < 0.0)
      return invalid (error, "part '%s': basis_sd entry %u is %g (must be finite and >= 0)",
          name, k, part->basis_sd[k]);

  /* HMM */
  if (part->hmm == NULL)
    return invalid (error, "part '%s' has no HMM", name);
  if (part->n_states == 0 || part->hmm->n_states != part->n_states)
    return invalid (error, "part '%s': the HMM has %u states, the part %u Gaussians",
        name, part->hmm->n_states, part->n_states);
  if (!vp_hmm_prepare (part->hmm, PROB_TOL, &local))
    return invalid (error, "part '%s': %s", name, local->message);

  /* Gaussians */
  if (part->face == NULL || part->voice == NULL)
    return invalid (error, "part '%s': Gaussians are not allocated", name);
  d = 2 * vp_puppet_part_dim (part);
  for (guint j = 0; j < part->n_states; j++) {
    if (!validate_gaussian (&part->face[j], d, name, j, "face", error))
      return FALSE;
    if (!validate_gaussian (&part->voice[j], puppet->voice_dims, name, j, "voice", error))
      return FALSE;
  }
  return TRUE;
}

gboolean
vp_puppet_validate (VpPuppet *puppet, GError **error)
{
  g_autofree guint *owner = NULL;
  gssize bad;

  g_return_val_if_fail (puppet != NULL, FALSE);

  if (puppet->fps_n <= 0 || puppet->fps_d <= 0)
    return invalid (error, "framerate %d/%d is not positive", puppet->fps_n, puppet->fps_d);

  /* layout */
  if (puppet->layout == NULL)
    return invalid (error, "layout: no name");
  if (puppet->n_points == 0 || puppet->point_ids == NULL || puppet->mean_face == NULL)
    return invalid (error, "layout: no points");
  {
    g_autofree guint *ids = g_memdup2 (puppet->point_ids, sizeof (guint) * puppet->n_points);

    qsort (ids, puppet->n_points, sizeof (guint), cmp_guint);
    for (guint i = 1; i < puppet->n_points; i++)
      if (ids[i] == ids[i - 1])
        return invalid (error, "layout: point id %u appears twice", ids[i]);
  }
  if ((bad = first_non_finite (puppet->mean_face, 2 * (gsize) puppet->n_points)) >= 0)
    return invalid (error, "layout: mean face entry %" G_GSSIZE_FORMAT " is not finite", bad);

  /* voice side */
  if (puppet->voice_dims == 0 || puppet->voice_mean == NULL || puppet->voice_std == NULL)
    return invalid (error, "voice: no feature dimensions");
  if (puppet->voice_kinds == NULL)
    return invalid (error, "voice: no feature kinds");
  if ((bad = first_non_finite (puppet->voice_mean, puppet->voice_dims)) >= 0)
    return invalid (error, "voice: mean entry %" G_GSSIZE_FORMAT " is not finite", bad);
  for (guint i = 0; i < puppet->voice_dims; i++)
    if (!isfinite (puppet->voice_std[i]) || puppet->voice_std[i] <= 0.0)
      return invalid (error, "voice: std entry %u is %g (must be finite and > 0)",
          i, puppet->voice_std[i]);
  if (puppet->voice_config != NULL
      && !g_variant_is_of_type (puppet->voice_config, G_VARIANT_TYPE_VARDICT))
    return invalid (error, "voice: config is not of type a{sv}");
  if (puppet->metadata != NULL && !g_variant_is_of_type (puppet->metadata, G_VARIANT_TYPE_VARDICT))
    return invalid (error, "metadata is not of type a{sv}");

  /* parts */
  if (puppet->n_parts == 0 || puppet->parts == NULL)
    return invalid (error, "the puppet has no parts");
  owner = g_new0 (guint, puppet->n_points);
  for (guint p = 0; p < puppet->n_parts; p++)
    if (!validate_part (puppet, p, owner, error))
      return FALSE;
  return TRUE;
}

/* ---- face points ------------------------------------------------------- */

void
vp_puppet_points (const VpPuppet *puppet, const double *const *coeffs,
                  double exaggeration, float *points_out)
{
  /* Parts do not overlap (validated), so each point gets its mean plus at
   * most one part's displacement, rounded to float once. */
  for (gsize i = 0; i < 2 * (gsize) puppet->n_points; i++)
    points_out[i] = (float) puppet->mean_face[i];
  for (guint p = 0; p < puppet->n_parts; p++) {
    const VpPuppetPart *part = &puppet->parts[p];
    const double *c = coeffs != NULL ? coeffs[p] : NULL;
    gsize two_p = 2 * (gsize) part->n_points;

    if (c == NULL)
      continue;
    for (guint i = 0; i < part->n_points; i++)
      for (guint xy = 0; xy < 2; xy++) {
        gsize col = 2 * (gsize) i + xy, out = 2 * (gsize) part->points[i] + xy;
        double disp = 0.0;

        for (guint k = 0; k < part->n_pc; k++)
          disp += part->basis[k * two_p + col] * c[k];
        points_out[out] = (float) (puppet->mean_face[out] + exaggeration * disp);
      }
  }
}

gint
vp_puppet_energy_index (const VpPuppet *puppet)
{
  gint32 idx;
  guint kinds = 0;
  guint32 order = 0;
  VpFeaturesConfig cfg;
  gint off;

  if (puppet->voice_config != NULL
      && g_variant_lookup (puppet->voice_config, "energy-index", "i", &idx)) {
    g_autoptr (GVariant) cm = g_variant_lookup_value (puppet->voice_config, "context-mean",
        G_VARIANT_TYPE ("ad"));
    /* with the context front end it indexes the raw features (context-mean/std) */
    guint n = cm != NULL ? (guint) g_variant_n_children (cm) : puppet->voice_dims;

    return idx >= 0 && (guint) idx < n ? idx : -1;
  }
  /* not recorded: the total energy of vpfeatures' bands group, when the kinds say where it is */
  if (puppet->voice_kinds == NULL || !vp_feature_kinds_from_string (puppet->voice_kinds, &kinds, NULL)
      || !(kinds & VP_FEATURE_BANDS))
    return -1;
  vp_features_config_init (&cfg);
  cfg.kinds = kinds;
  if (puppet->voice_config != NULL && g_variant_lookup (puppet->voice_config, "lpc-order", "u", &order))
    cfg.lpc_order = order;
  if (vp_features_config_n_dims (&cfg) != puppet->voice_dims)
    return -1;
  off = vp_features_config_group_offset (&cfg, VP_FEATURE_BANDS);
  return off >= 0 ? off + 2 : -1;   /* E_low, E_mid, E_tot, voicing */
}

double
vp_puppet_guide_weight (const VpPuppet *puppet)
{
  double w;
  g_autoptr (GVariant) r = puppet->voice_config != NULL
      ? g_variant_lookup_value (puppet->voice_config, "network-residual", G_VARIANT_TYPE ("ad"))
      : NULL;

  if (r == NULL || !g_variant_lookup (puppet->voice_config, "network-weight", "d", &w)
      || !isfinite (w) || w < 0.0)
    return 0.0;
  return w;
}

gboolean
vp_puppet_guide_precision (const VpPuppet *puppet, double weight, double *prec)
{
  g_autoptr (GVariant) r = NULL;
  const double *res;
  gsize n;
  guint G = 0;

  if (puppet->voice_config == NULL)
    return FALSE;
  r = g_variant_lookup_value (puppet->voice_config, "network-residual", G_VARIANT_TYPE ("ad"));
  if (r == NULL)
    return FALSE;
  for (guint p = 0; p < puppet->n_parts; p++)
    G += vp_puppet_part_dim (&puppet->parts[p]);
  res = g_variant_get_fixed_array (r, &n, sizeof (double));
  if (n != G)
    return FALSE;
  if (weight < 0.0)
    weight = vp_puppet_guide_weight (puppet);
  if (!isfinite (weight))
    return FALSE;
  for (guint a = 0; a < G; a++)
    if (!(res[a] > 0.0) || !isfinite (res[a]) || !isfinite (weight / res[a]))
      return FALSE;
  for (guint a = 0; a < G; a++)
    prec[a] = weight / res[a];
  return TRUE;
}

static void
dict_put_doubles (GVariantDict *d, const char *key, const double *v, gsize n)
{
  g_variant_dict_insert_value (d, key,
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, v, n, sizeof (double)));
}

void
vp_puppet_set_network (VpPuppet *puppet, const VpPuppetNetwork *net)
{
  GVariantDict d;
  gsize din = (gsize) net->n_offsets * net->in_dims;

  g_variant_dict_init (&d, puppet->voice_config);
  g_variant_dict_insert_value (&d, "network-offsets",
      g_variant_new_fixed_array (G_VARIANT_TYPE_INT32, net->offsets, net->n_offsets,
          sizeof (gint32)));
  dict_put_doubles (&d, "network-mean", net->in_mean, net->in_dims);
  dict_put_doubles (&d, "network-std", net->in_std, net->in_dims);
  dict_put_doubles (&d, "network-w1", net->w1, (gsize) net->hidden * din);
  dict_put_doubles (&d, "network-b1", net->b1, net->hidden);
  dict_put_doubles (&d, "network-w2", net->w2, (gsize) net->outputs * net->hidden);
  dict_put_doubles (&d, "network-b2", net->b2, net->outputs);
  dict_put_doubles (&d, "network-out-mean", net->out_mean, net->outputs);
  dict_put_doubles (&d, "network-out-scale", net->out_scale, net->outputs);
  dict_put_doubles (&d, "network-residual", net->residual, net->outputs);
  g_variant_dict_insert (&d, "network-weight", "d", net->weight);
  g_clear_pointer (&puppet->voice_config, g_variant_unref);
  puppet->voice_config = g_variant_ref_sink (g_variant_dict_end (&d));
}
