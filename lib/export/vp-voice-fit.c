/* voicepuppet — a voice side fitted to audio by loudness ranks (see the header). */
#include "vp-voice-fit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/vp-error.h"
#include "vp-cues.h"

typedef struct {
  double key;
  guint  index;
} Ranked;

static gint
ranked_cmp (gconstpointer a, gconstpointer b)
{
  const Ranked *ra = a, *rb = b;

  if (ra->key != rb->key)
    return ra->key < rb->key ? -1 : 1;
  return ra->index < rb->index ? -1 : ra->index > rb->index;
}

/* How far state j of part p is from rest: mouth opening and jaw for the
 * mouth part, the norm of the coefficients in training sds otherwise. */
static double
state_activity (const VpPuppet *puppet, guint p, guint j)
{
  const VpPuppetPart *part = &puppet->parts[p];

  if ((gint) p == vp_puppet_mouth_part (puppet)) {
    g_autofree float *pts = g_new (float, 2 * (gsize) puppet->n_points);
    g_autofree const double **coeffs = g_new0 (const double *, puppet->n_parts);
    VpMouthMeasure m;

    coeffs[p] = part->face[j].mean;
    vp_puppet_points (puppet, coeffs, 1.0, pts);
    if (vp_mouth_measure (puppet->point_ids, puppet->n_points, pts, puppet->mean_face, &m))
      return m.opening + 0.5 * MAX (m.jaw, 0.0) + 0.1 * fabs (m.width);
  }
  {
    double s = 0.0;

    for (guint k = 0; k < part->n_pc; k++) {
      double sd = part->basis_sd[k] > 0 ? part->basis_sd[k] : 1.0;

      s += (part->face[j].mean[k] / sd) * (part->face[j].mean[k] / sd);
    }
    return sqrt (s);
  }
}

static double
quantile (const Ranked *sorted, guint n, double q)
{
  guint i = (guint) floor (q * (n - 1) + 0.5);

  return sorted[MIN (i, n - 1)].key;
}

gboolean
vp_puppet_fit_voice_by_energy (VpPuppet *puppet, const float *features, guint T, guint V,
                               const gchar *kinds, guint energy_index, GError **error)
{
  g_autofree double *mean = g_new0 (double, V);
  g_autofree double *sd = g_new0 (double, V);
  g_autofree Ranked *frames = NULL;
  GVariantDict cfg, meta;
  double thr_raw;

  if (V == 0 || energy_index >= V) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "energy dimension %u is outside the %u features", energy_index, V);
    return FALSE;
  }
  for (guint p = 0; p < puppet->n_parts; p++)
    if (T < 2 * puppet->parts[p].n_states) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%u voice frames are too few for %u states (need at least %u)", T,
          puppet->parts[p].n_states, 2 * puppet->parts[p].n_states);
      return FALSE;
    }

  /* z-score statistics */
  for (guint t = 0; t < T; t++)
    for (guint d = 0; d < V; d++)
      mean[d] += features[(gsize) t * V + d];
  for (guint d = 0; d < V; d++)
    mean[d] /= T;
  for (guint t = 0; t < T; t++)
    for (guint d = 0; d < V; d++) {
      double x = features[(gsize) t * V + d] - mean[d];

      sd[d] += x * x;
    }
  for (guint d = 0; d < V; d++) {
    sd[d] = sqrt (sd[d] / T);
    if (!(sd[d] > 1e-6))
      sd[d] = 1.0;   /* a constant feature: leave it unscaled */
  }

  /* frames by loudness */
  frames = g_new (Ranked, T);
  for (guint t = 0; t < T; t++) {
    frames[t].key = features[(gsize) t * V + energy_index];
    frames[t].index = t;
  }
  qsort (frames, T, sizeof (Ranked), ranked_cmp);
  thr_raw = quantile (frames, T, 0.1) + 0.25 * (quantile (frames, T, 0.9) - quantile (frames, T, 0.1));

  for (guint p = 0; p < puppet->n_parts; p++) {
    VpPuppetPart *part = &puppet->parts[p];
    guint K = part->n_states;
    g_autofree Ranked *states = g_new (Ranked, K);

    for (guint j = 0; j < K; j++) {
      states[j].key = state_activity (puppet, p, j);
      states[j].index = j;
    }
    qsort (states, K, sizeof (Ranked), ranked_cmp);
    for (guint r = 0; r < K; r++) {
      VpGaussian *g = &part->voice[states[r].index];
      guint a = (guint) ((guint64) T * r / K), b = (guint) ((guint64) T * (r + 1) / K);

      vp_gaussian_clear (g);
      vp_gaussian_init (g, V);
      for (guint i = a; i < b; i++)
        for (guint d = 0; d < V; d++)
          g->mean[d] += (features[(gsize) frames[i].index * V + d] - mean[d]) / sd[d];
      for (guint d = 0; d < V; d++)
        g->mean[d] /= (b - a);
      for (guint i = a; i < b; i++)
        for (guint d = 0; d < V; d++) {
          double z = (features[(gsize) frames[i].index * V + d] - mean[d]) / sd[d] - g->mean[d];

          g->cov[d * V + d] += z * z;
        }
      for (guint d = 0; d < V; d++)
        g->cov[d * V + d] = g->cov[d * V + d] / (b - a) + 0.05;
    }
  }

  g_free (puppet->voice_mean);
  g_free (puppet->voice_std);
  puppet->voice_mean = g_steal_pointer (&mean);
  puppet->voice_std = g_steal_pointer (&sd);
  puppet->voice_dims = V;
  g_free (puppet->voice_kinds);
  puppet->voice_kinds = g_strdup (kinds ? kinds : "");

  g_variant_dict_init (&cfg, puppet->voice_config);
  /* the new voice side reads the plain features: no context front end */
  g_variant_dict_remove (&cfg, "context-offsets");
  g_variant_dict_remove (&cfg, "context-mean");
  g_variant_dict_remove (&cfg, "context-std");
  g_variant_dict_remove (&cfg, "context-projection");
  g_variant_dict_insert (&cfg, "energy-index", "i", (gint32) energy_index);
  g_variant_dict_insert (&cfg, "silence-threshold", "d",
      (thr_raw - puppet->voice_mean[energy_index]) / puppet->voice_std[energy_index]);
  g_clear_pointer (&puppet->voice_config, g_variant_unref);
  puppet->voice_config = g_variant_ref_sink (g_variant_dict_end (&cfg));

  g_variant_dict_init (&meta, puppet->metadata);
  g_variant_dict_insert (&meta, "voice-source", "s", "loudness ranks (make-puppet --voice-from)");
  g_variant_dict_insert (&meta, "voice-frames", "t", (guint64) T);
  g_clear_pointer (&puppet->metadata, g_variant_unref);
  puppet->metadata = g_variant_ref_sink (g_variant_dict_end (&meta));

  return vp_puppet_validate (puppet, error);
}
