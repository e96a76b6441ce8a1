/* voicepuppet — animator controls: expression vectors, silence rule. */
#include "vp-controls.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/vp-error.h"

gboolean
vp_expression_from_state (const VpPuppet *puppet, guint global_state, float *delta)
{
  gint p = vp_puppet_state_part (puppet, global_state);
  g_autofree const double **coeffs = NULL;

  if (p < 0)
    return FALSE;
  coeffs = g_new0 (const double *, puppet->n_parts);
  coeffs[p] = puppet->parts[p].face[global_state - vp_puppet_part_state_offset (puppet, p)].mean;
  vp_puppet_points (puppet, coeffs, 1.0, delta);
  for (gsize i = 0; i < 2 * (gsize) puppet->n_points; i++)
    delta[i] = (float) (delta[i] - puppet->mean_face[i]);
  return TRUE;
}

void
vp_expression_from_points (const VpPuppet *puppet, const float *points, gboolean project,
                           float *delta)
{
  gsize n2 = 2 * (gsize) puppet->n_points;

  if (!project) {
    for (gsize i = 0; i < n2; i++)
      delta[i] = (float) (points[i] - puppet->mean_face[i]);
    return;
  }
  memset (delta, 0, sizeof (float) * n2);
  for (guint p = 0; p < puppet->n_parts; p++) {
    const VpPuppetPart *part = &puppet->parts[p];
    gsize len = 2 * (gsize) part->n_points;
    g_autofree double *d = g_new (double, len);

    for (guint i = 0; i < part->n_points; i++)
      for (guint xy = 0; xy < 2; xy++) {
        gsize out = 2 * (gsize) part->points[i] + xy;

        d[2 * i + xy] = points[out] - puppet->mean_face[out];
      }
    for (guint k = 0; k < part->n_pc; k++) {
      const double *row = part->basis + k * len;
      double c = 0.0;

      for (gsize i = 0; i < len; i++)
        c += row[i] * d[i];
      for (guint i = 0; i < part->n_points; i++)
        for (guint xy = 0; xy < 2; xy++)
          delta[2 * (gsize) part->points[i] + xy] += (float) (c * row[2 * i + xy]);
    }
  }
}

void
vp_face_track_add_expression (VpFaceTrack *track, const float *delta, double weight)
{
  gsize n2 = 2 * (gsize) track->n_points;

  for (guint f = 0; f < vp_face_track_n_frames (track); f++) {
    float *p = &g_array_index (track->points, float, f * n2);

    for (gsize i = 0; i < n2; i++)
      p[i] += (float) (weight * delta[i]);
  }
}

gboolean
vp_trajectory_csv_read_frame (const gchar *text, const gchar *name, guint64 frame,
                              const guint *ids, guint n_points, float *points, GError **error)
{
  g_autoptr (VpFaceTrack) track = vp_face_track_read_csv (text, name, 0, 1, error);
  const float *p;
  guint row;

  if (track == NULL)
    return FALSE;
  for (row = 0; row < vp_face_track_n_frames (track); row++)
    if (vp_face_track_frame (track, row)->index == frame)
      break;
  if (row == vp_face_track_n_frames (track)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no frame %" G_GUINT64_FORMAT, name,
        frame);
    return FALSE;
  }
  if (!(vp_face_track_frame (track, row)->flags & 1)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "%s: frame %" G_GUINT64_FORMAT " has no face (found 0, or a point is not a number)", name,
        frame);
    return FALSE;
  }
  p = vp_face_track_points (track, row);
  /* the points by their iBUG numbers, in the caller's order */
  for (guint k = 0; k < n_points; k++) {
    guint j = 0;

    while (j < track->n_points && track->point_ids[j] != ids[k])
      j++;
    if (j == track->n_points) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no columns x%u/y%u for point %u",
          name, ids[k], ids[k], ids[k]);
      return FALSE;
    }
    points[2 * k] = p[2 * j];
    points[2 * k + 1] = p[2 * j + 1];
  }
  return TRUE;
}

guint8
vp_puppet_frame_silent (const VpPuppet *puppet, const float *features)
{
  gint idx = vp_puppet_energy_index (puppet);
  double thr = -1.0, z;

  if (idx < 0)
    return 2;
  if (puppet->voice_config == NULL
      || !g_variant_lookup (puppet->voice_config, "silence-threshold", "d", &thr) || !isfinite (thr))
    thr = -1.0;
  {
    g_autoptr (GVariant) cm = g_variant_lookup_value (puppet->voice_config, "context-mean",
        G_VARIANT_TYPE ("ad"));
    g_autoptr (GVariant) cs = g_variant_lookup_value (puppet->voice_config, "context-std",
        G_VARIANT_TYPE ("ad"));

    if (cm != NULL && cs != NULL && g_variant_n_children (cs) == g_variant_n_children (cm)) {
      gsize nm, ns;
      const double *m = g_variant_get_fixed_array (cm, &nm, sizeof (double));
      const double *sd = g_variant_get_fixed_array (cs, &ns, sizeof (double));

      z = (features[idx] - m[idx]) / sd[idx];
    } else {
      z = (features[idx] - puppet->voice_mean[idx]) / puppet->voice_std[idx];
    }
  }
  return z < thr ? 1 : 0;
}
