/* voicepuppet — mouth measures, shapes A–H/X and Rhubarb-compatible cues. */
#include "vp-cues.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"

static gint
find_id (const guint *ids, guint n, guint id)
{
  for (guint i = 0; i < n; i++)
    if (ids[i] == id)
      return (gint) i;
  return -1;
}

/* mean y of the given ids (all must exist), −1 result flag via *ok */
static double
mean_y (const guint *ids, guint n, const float *pf, const double *pd, const guint *which,
        guint n_which, gboolean *ok)
{
  double s = 0.0;

  for (guint i = 0; i < n_which; i++) {
    gint k = find_id (ids, n, which[i]);

    if (k < 0) {
      *ok = FALSE;
      return 0.0;
    }
    s += pf ? pf[2 * k + 1] : pd[2 * k + 1];
  }
  return s / n_which;
}

gboolean
vp_mouth_measure (const guint *ids, guint n, const float *p, const double *ref,
                  VpMouthMeasure *out)
{
  static const guint upper_inner[] = { 61, 62, 63 }, lower_inner[] = { 65, 66, 67 };
  gint i48 = find_id (ids, n, 48), i54 = find_id (ids, n, 54);
  gint i51 = find_id (ids, n, 51), i57 = find_id (ids, n, 57), i8 = find_id (ids, n, 8);
  gboolean inner = TRUE;
  double w0, wd, h, h0, gap = 0.0, gap0 = 0.0;

  memset (out, 0, sizeof *out);
  if (i48 < 0 || i54 < 0 || i51 < 0 || i57 < 0)
    return FALSE;
  w0 = hypot (ref[2 * i54] - ref[2 * i48], ref[2 * i54 + 1] - ref[2 * i48 + 1]);
  if (!(w0 > 1e-9))
    return FALSE;
  wd = hypot (p[2 * i54] - p[2 * i48], p[2 * i54 + 1] - p[2 * i48 + 1]);
  h = p[2 * i57 + 1] - p[2 * i51 + 1];
  h0 = ref[2 * i57 + 1] - ref[2 * i51 + 1];
  gap = mean_y (ids, n, p, NULL, lower_inner, 3, &inner)
      - mean_y (ids, n, p, NULL, upper_inner, 3, &inner);
  if (inner)
    gap0 = mean_y (ids, n, NULL, ref, lower_inner, 3, &inner)
        - mean_y (ids, n, NULL, ref, upper_inner, 3, &inner);

  out->width = wd / w0 - 1.0;
  if (inner) {
    double lips = h - MAX (gap, 0.0), lips0 = h0 - MAX (gap0, 0.0);

    out->opening = MAX (gap, 0.0) / w0;
    out->rounding = (lips0 > 1e-9 && wd > 1e-9) ? (lips / wd) / (lips0 / w0) - 1.0 : -out->width;
  } else {
    out->opening = MAX (h - h0, 0.0) / w0;
    out->rounding = -out->width;
  }
  out->jaw = i8 >= 0 ? (p[2 * i8 + 1] - ref[2 * i8 + 1]) / w0 : out->opening;
  return TRUE;
}

void
vp_cue_rules_init (VpCueRules *r)
{
  r->closed = 0.03;
  r->open = 0.14;
  r->wide_open = 0.28;
  r->rounded = 0.10;
  r->puckered = 0.25;
  r->tucked_jaw = 0.06;
  r->shapes = "GHX";
}

VpMouthShape
vp_mouth_shape_allowed (VpMouthShape s, const VpCueRules *r)
{
  const gchar *allowed = r && r->shapes ? r->shapes : "GHX";

  if (s >= 'A' && s <= 'F')
    return s;
  if (strchr (allowed, s) != NULL)
    return s;
  switch (s) {
    case 'G': return 'B';
    case 'H': return 'C';
    default: return 'A';
  }
}

VpMouthShape
vp_mouth_shape_classify (const VpMouthMeasure *m, const VpCueRules *rules)
{
  VpCueRules def;
  VpMouthShape s;

  if (rules == NULL) {
    vp_cue_rules_init (&def);
    rules = &def;
  }
  if (m->opening < rules->closed)
    /* lips together while the jaw hangs open: the lower lip is tucked under the upper teeth */
    s = m->jaw >= rules->tucked_jaw ? 'G' : 'A';
  else if (m->rounding >= rules->puckered)
    s = m->opening < rules->open ? 'F' : 'E';
  else if (m->rounding >= rules->rounded)
    s = 'E';
  else if (m->opening >= rules->wide_open)
    s = 'D';
  else if (m->opening >= rules->open)
    /* lips apart but the jaw barely dropped and the mouth not widened: tongue-raised L */
    s = (m->jaw < 0.4 * m->opening && m->width < 0.0) ? 'H' : 'C';
  else
    s = 'B';
  return vp_mouth_shape_allowed (s, rules);
}

gint
vp_puppet_mouth_part (const VpPuppet *puppet)
{
  gint i48 = find_id (puppet->point_ids, puppet->n_points, 48);

  if (i48 < 0)
    return -1;
  for (guint p = 0; p < puppet->n_parts; p++)
    for (guint i = 0; i < puppet->parts[p].n_points; i++)
      if (puppet->parts[p].points[i] == (guint) i48)
        return (gint) p;
  return -1;
}

gboolean
vp_puppet_state_shapes (const VpPuppet *puppet, const VpCueRules *rules,
                        VpMouthMeasure *measures, VpMouthShape *shapes)
{
  guint K = vp_puppet_total_states (puppet);
  gint mp = vp_puppet_mouth_part (puppet);
  g_autofree float *pts = g_new (float, 2 * (gsize) puppet->n_points);
  g_autofree const double **coeffs = g_new0 (const double *, puppet->n_parts);
  g_autofree VpMouthMeasure *m = NULL;
  double rest = G_MAXDOUBLE;
  guint off, n;

  for (guint j = 0; j < K; j++) {
    if (measures)
      memset (&measures[j], 0, sizeof measures[j]);
    shapes[j] = '\0';
  }
  if (mp < 0)
    return FALSE;
  off = vp_puppet_part_state_offset (puppet, (guint) mp);
  n = puppet->parts[mp].n_states;
  m = g_new (VpMouthMeasure, n);
  for (guint j = 0; j < n; j++) {
    coeffs[mp] = puppet->parts[mp].face[j].mean;
    vp_puppet_points (puppet, coeffs, 1.0, pts);
    if (!vp_mouth_measure (puppet->point_ids, puppet->n_points, pts, puppet->mean_face, &m[j]))
      return FALSE;
    rest = MIN (rest, m[j].opening);
  }
  /* openings count from the puppet's most closed state: a tracker's or a
   * drawn face's lips that never quite meet still close */
  for (guint j = 0; j < n; j++) {
    m[j].opening -= rest;
    if (measures)
      measures[off + j] = m[j];
    shapes[off + j] = vp_mouth_shape_classify (&m[j], rules);
  }
  return TRUE;
}

double
vp_puppet_mouth_rest_opening (const VpPuppet *puppet)
{
  gint mp = vp_puppet_mouth_part (puppet);
  g_autofree float *pts = g_new (float, 2 * (gsize) puppet->n_points);
  g_autofree const double **coeffs = g_new0 (const double *, puppet->n_parts);
  double rest = G_MAXDOUBLE;

  if (mp < 0)
    return 0.0;
  for (guint j = 0; j < puppet->parts[mp].n_states; j++) {
    VpMouthMeasure m;

    coeffs[mp] = puppet->parts[mp].face[j].mean;
    vp_puppet_points (puppet, coeffs, 1.0, pts);
    if (vp_mouth_measure (puppet->point_ids, puppet->n_points, pts, puppet->mean_face, &m))
      rest = MIN (rest, m.opening);
  }
  return rest == G_MAXDOUBLE ? 0.0 : rest;
}

gboolean
vp_cue_map_parse (const VpPuppet *puppet, const gchar *spec, VpMouthShape *shapes,
                  GError **error)
{
  g_auto (GStrv) items = g_strsplit (spec, ",", -1);
  guint K = vp_puppet_total_states (puppet);

  for (guint i = 0; items[i] != NULL; i++) {
    gchar *item = g_strstrip (items[i]), *eq = strrchr (item, '=');
    gchar *key, *val, *end = NULL;
    gint64 state = -1;

    if (*item == '\0')
      continue;
    if (eq == NULL) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "cue map entry '%s' is not STATE=SHAPE", item);
      return FALSE;
    }
    *eq = '\0';
    key = g_strstrip (item);
    val = g_strstrip (eq + 1);
    if (strlen (val) != 1 || !((val[0] >= 'A' && val[0] <= 'H') || val[0] == 'X')) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "cue map entry '%s': '%s' is not a mouth shape (A-H or X)", key, val);
      return FALSE;
    }
    if (g_ascii_isdigit (key[0])) {
      state = g_ascii_strtoll (key, &end, 10);
      if (*end != '\0' || state >= K)
        state = -1;
    } else {
      for (guint j = 0; j < K; j++) {
        const gchar *label = vp_puppet_state_label (puppet, j);

        if (label && g_str_equal (label, key)) {
          if (state >= 0) {
            g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                "cue map: label '%s' names several states; use state numbers", key);
            return FALSE;
          }
          state = j;
        }
      }
    }
    if (state < 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "cue map: '%s' is not a state of the puppet (0 … %u or a label)", key, K - 1);
      return FALSE;
    }
    shapes[state] = val[0];
  }
  return TRUE;
}

GArray *
vp_mouth_cues_from_shapes (const VpMouthShape *shapes, guint n, gint fps_n, gint fps_d,
                           double min_duration)
{
  GArray *runs = g_array_new (FALSE, FALSE, sizeof (VpMouthCue));
  GArray *out = g_array_new (FALSE, FALSE, sizeof (VpMouthCue));

  for (guint i = 0; i < n;) {
    guint j = i;
    VpMouthCue c;

    while (j < n && shapes[j] == shapes[i])
      j++;
    c.start = (double) i * fps_d / fps_n;
    c.end = (double) j * fps_d / fps_n;
    c.shape = shapes[i];
    g_array_append_val (runs, c);
    i = j;
  }
  /* merge short runs into their predecessor (the first into its successor) */
  for (guint i = 0; i < runs->len; i++) {
    VpMouthCue c = g_array_index (runs, VpMouthCue, i);

    if (out->len > 0) {
      VpMouthCue *prev = &g_array_index (out, VpMouthCue, out->len - 1);

      if (c.shape == prev->shape || c.end - c.start < min_duration - 1e-9) {
        prev->end = c.end;
        continue;
      }
      if (out->len == 1 && prev->end - prev->start < min_duration - 1e-9) {
        /* a too-short first cue becomes part of this one */
        c.start = prev->start;
        g_array_index (out, VpMouthCue, 0) = c;
        continue;
      }
    }
    g_array_append_val (out, c);
  }
  g_array_unref (runs);
  return out;
}

GArray *
vp_mouth_cues_from_states (const VpStateTrack *track, const VpPuppet *puppet,
                           const VpMouthShape *state_shapes, double min_duration)
{
  guint n = vp_state_track_n_frames (track);
  gint mp = vp_puppet_mouth_part (puppet);
  g_autofree VpMouthShape *shapes = g_new (VpMouthShape, MAX (n, 1));

  for (guint i = 0; i < n; i++) {
    const guint32 *s = vp_state_track_states (track, i);
    guint8 silent = g_array_index (track->silent, guint8, i);
    VpMouthShape sh = 'X';

    if (mp >= 0 && (guint) mp < track->n_parts && s[mp] < track->n_states)
      sh = state_shapes[s[mp]] ? state_shapes[s[mp]] : 'X';
    if (silent == 1)
      sh = 'X';
    shapes[i] = sh;
  }
  return vp_mouth_cues_from_shapes (shapes, n, track->fps_n, track->fps_d, min_duration);
}

GArray *
vp_mouth_cues_from_faces (const VpFaceTrack *faces, const VpStateTrack *states,
                          const VpPuppet *puppet, const VpCueRules *rules, double min_duration)
{
  guint n = vp_face_track_n_frames (faces), ns = states ? vp_state_track_n_frames (states) : 0;
  g_autofree VpMouthShape *shapes = g_new (VpMouthShape, MAX (n, 1));
  double rest = vp_puppet_mouth_rest_opening (puppet);
  VpCueRules def;

  if (rules == NULL) {
    vp_cue_rules_init (&def);
    rules = &def;
  }
  /* measured against the puppet's mean face: the same points, in the same order */
  if (faces->n_points != puppet->n_points || faces->fps_n <= 0 || faces->fps_d <= 0
      || (states != NULL && (states->fps_n <= 0 || states->fps_d <= 0)))
    return NULL;
  for (guint k = 0; k < faces->n_points; k++)
    if (faces->point_ids[k] != puppet->point_ids[k])
      return NULL;
  for (guint i = 0; i < n; i++) {
    VpMouthMeasure m;

    if (!vp_mouth_measure (puppet->point_ids, puppet->n_points, vp_face_track_points (faces, i),
            puppet->mean_face, &m))
      return NULL;
    m.opening -= rest;
    if (isfinite (m.opening) && isfinite (m.width) && isfinite (m.rounding) && isfinite (m.jaw))
      shapes[i] = vp_mouth_shape_classify (&m, rules);
    else   /* a lost frame: the shape before it, or rest */
      shapes[i] = i > 0 ? shapes[i - 1] : 'X';
    if (ns > 0) {
      /* the state frame covering this face frame's time, as vp_face_track_set_states */
      gint64 j = (gint64) floor (vp_face_track_frame (faces, i)->time * states->fps_n
          / states->fps_d + 1e-6);

      j = CLAMP (j, 0, (gint64) ns - 1);
      if (g_array_index (states->silent, guint8, j) == 1)
        shapes[i] = 'X';   /* as vp_mouth_cues_from_states */
    }
  }
  return vp_mouth_cues_from_shapes (shapes, n, faces->fps_n, faces->fps_d, min_duration);
}

gboolean
vp_mouth_cues_write_tsv (const GArray *cues, FILE *out, GError **error)
{
  double end = 0.0;

  for (guint i = 0; i < cues->len; i++) {
    const VpMouthCue *c = &g_array_index (cues, VpMouthCue, i);

    fprintf (out, "%.2f\t%c\n", c->start, c->shape);
    end = c->end;
  }
  fprintf (out, "%.2f\tX\n", end);
  return vp_write_check (out, error);
}

gboolean
vp_mouth_cues_write_json (const GArray *cues, const gchar *sound_file, FILE *out,
                          GError **error)
{
  g_autofree gchar *sf = vp_json_quote (sound_file ? sound_file : "");
  double end = cues->len ? g_array_index (cues, VpMouthCue, cues->len - 1).end : 0.0;

  fprintf (out, "{\n  \"metadata\": {\n    \"soundFile\": %s,\n    \"duration\": %.2f\n  },\n"
      "  \"mouthCues\": [\n", sf, end);
  for (guint i = 0; i < cues->len; i++) {
    const VpMouthCue *c = &g_array_index (cues, VpMouthCue, i);

    fprintf (out, "    { \"start\": %.2f, \"end\": %.2f, \"value\": \"%c\" }%s\n", c->start,
        c->end, c->shape, i + 1 < cues->len ? "," : "");
  }
  fprintf (out, "  ]\n}\n");
  return vp_write_check (out, error);
}
