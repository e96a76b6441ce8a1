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
                              const VpPuppet *puppet, float *points, GError **error)
{
  g_auto (GStrv) lines = g_strsplit (text, "\n", -1);
  g_auto (GStrv) header = NULL;
  g_autofree gint *col_x = g_new (gint, puppet->n_points);
  g_autofree gint *col_y = g_new (gint, puppet->n_points);
  gint col_frame = -1;
  guint nh, ln = 0;

  while (lines[ln] != NULL && (*g_strstrip (lines[ln]) == '\0' || lines[ln][0] == '#'))
    ln++;
  if (lines[ln] == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: empty file", name);
    return FALSE;
  }
  header = g_strsplit (lines[ln], ",", -1);
  nh = g_strv_length (header);
  for (guint i = 0; i < puppet->n_points; i++)
    col_x[i] = col_y[i] = -1;
  for (guint c = 0; c < nh; c++) {
    const gchar *h = g_strstrip (header[c]);

    if (g_str_equal (h, "frame"))
      col_frame = (gint) c;
    else if ((h[0] == 'x' || h[0] == 'y') && g_ascii_isdigit (h[1])) {
      guint id = (guint) strtoul (h + 1, NULL, 10);

      for (guint i = 0; i < puppet->n_points; i++)
        if (puppet->point_ids[i] == id)
          (h[0] == 'x' ? col_x : col_y)[i] = (gint) c;
    }
  }
  if (col_frame < 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no 'frame' column", name);
    return FALSE;
  }
  for (guint i = 0; i < puppet->n_points; i++)
    if (col_x[i] < 0 || col_y[i] < 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s: no columns x%u/y%u for point %u of the puppet's layout", name,
          puppet->point_ids[i], puppet->point_ids[i], puppet->point_ids[i]);
      return FALSE;
    }
  for (ln++; lines[ln] != NULL; ln++) {
    g_auto (GStrv) f = NULL;
    guint nf;

    if (*g_strstrip (lines[ln]) == '\0')
      continue;
    f = g_strsplit (lines[ln], ",", -1);
    nf = g_strv_length (f);
    if ((gint) nf <= col_frame || g_ascii_strtoull (f[col_frame], NULL, 10) != frame)
      continue;
    for (guint i = 0; i < puppet->n_points; i++) {
      gchar *e1 = NULL, *e2 = NULL;
      double x, y;

      if ((guint) MAX (col_x[i], col_y[i]) >= nf) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s:%u: too few columns", name, ln + 1);
        return FALSE;
      }
      x = g_ascii_strtod (f[col_x[i]], &e1);
      y = g_ascii_strtod (f[col_y[i]], &e2);
      if (e1 == f[col_x[i]] || e2 == f[col_y[i]] || !isfinite (x) || !isfinite (y)) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "%s:%u: point %u is not a number (face lost in this frame?)", name, ln + 1,
            puppet->point_ids[i]);
        return FALSE;
      }
      points[2 * i] = (float) x;
      points[2 * i + 1] = (float) y;
    }
    return TRUE;
  }
  g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no frame %" G_GUINT64_FORMAT, name,
      frame);
  return FALSE;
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
