/* voicepuppet — face trajectories and state tracks: containers, CSV/JSON/TSV
 * writers, the state-track reader (docs/exports.md). */
#include "vp-track.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/vp-error.h"
#include "face/vp-layout.h"

/* ---- helpers ------------------------------------------------------------- */

gchar *
vp_json_quote (const gchar *s)
{
  GString *str = g_string_new ("\"");

  for (const guchar *p = (const guchar *) (s ? s : ""); *p; p++) {
    switch (*p) {
      case '"': g_string_append (str, "\\\""); break;
      case '\\': g_string_append (str, "\\\\"); break;
      case '\n': g_string_append (str, "\\n"); break;
      case '\r': g_string_append (str, "\\r"); break;
      case '\t': g_string_append (str, "\\t"); break;
      default:
        if (*p < 0x20)
          g_string_append_printf (str, "\\u%04x", *p);
        else
          g_string_append_c (str, (gchar) *p);
    }
  }
  g_string_append_c (str, '"');
  return g_string_free (str, FALSE);
}

void
vp_write_number (FILE *out, double v, guint decimals, gboolean json)
{
  char buf[64];

  if (!isfinite (v)) {
    fputs (json ? "null" : "nan", out);
    return;
  }
  g_snprintf (buf, sizeof buf, "%.*f", (int) decimals, v);
  /* "-0.000" → "0.000" */
  if (buf[0] == '-') {
    gboolean zero = TRUE;

    for (const char *p = buf + 1; *p; p++)
      if (*p != '0' && *p != '.')
        zero = FALSE;
    if (zero) {
      fputs (buf + 1, out);
      return;
    }
  }
  fputs (buf, out);
}

gboolean
vp_write_check (FILE *out, GError **error)
{
  if (ferror (out)) {
    g_set_error (error, G_FILE_ERROR, g_file_error_from_errno (errno), "write failed: %s",
        g_strerror (errno));
    return FALSE;
  }
  return TRUE;
}

/* ---- face tracks --------------------------------------------------------- */

VpFaceTrack *
vp_face_track_new (gint fps_n, gint fps_d, const gchar *layout, guint n_points,
                   const guint *point_ids)
{
  VpFaceTrack *t = g_new0 (VpFaceTrack, 1);

  t->fps_n = fps_n;
  t->fps_d = fps_d;
  t->layout = g_strdup (layout ? layout : "");
  t->n_points = n_points;
  t->point_ids = g_new (guint, MAX (n_points, 1));
  for (guint i = 0; i < n_points; i++)
    t->point_ids[i] = point_ids ? point_ids[i] : i;
  t->frames = g_array_new (FALSE, FALSE, sizeof (VpFaceTrackFrame));
  t->points = g_array_new (FALSE, FALSE, sizeof (float));
  t->states = g_array_new (FALSE, FALSE, sizeof (guint32));
  return t;
}

void
vp_face_track_free (VpFaceTrack *t)
{
  if (t == NULL)
    return;
  g_free (t->layout);
  g_free (t->point_ids);
  g_array_unref (t->frames);
  g_array_unref (t->points);
  g_array_unref (t->states);
  g_free (t);
}

guint
vp_face_track_n_frames (const VpFaceTrack *t)
{
  return t->frames->len;
}

void
vp_face_track_append (VpFaceTrack *t, const VpFaceTrackFrame *frame, const float *points)
{
  g_array_append_vals (t->frames, frame, 1);
  if (points != NULL) {
    g_array_append_vals (t->points, points, 2 * t->n_points);
  } else {
    guint old = t->points->len;

    g_array_set_size (t->points, old + 2 * t->n_points);
    memset (&g_array_index (t->points, float, old), 0, sizeof (float) * 2 * t->n_points);
  }
}

const float *
vp_face_track_points (const VpFaceTrack *t, guint i)
{
  return &g_array_index (t->points, float, (gsize) i * 2 * t->n_points);
}

const VpFaceTrackFrame *
vp_face_track_frame (const VpFaceTrack *t, guint i)
{
  return &g_array_index (t->frames, VpFaceTrackFrame, i);
}

void
vp_face_track_set_states (VpFaceTrack *t, const guint32 *states, guint n_parts, guint n_frames,
                          gint fps_n, gint fps_d)
{
  g_array_set_size (t->states, 0);
  t->n_state_parts = 0;
  if (n_parts == 0 || n_frames == 0)
    return;
  t->n_state_parts = n_parts;
  for (guint i = 0; i < t->frames->len; i++) {
    double time = vp_face_track_frame (t, i)->time;
    /* the state frame that covers this time (small tolerance for rounding) */
    gint64 k = (gint64) floor (time * fps_n / fps_d + 1e-6);

    k = CLAMP (k, 0, (gint64) n_frames - 1);
    g_array_append_vals (t->states, states + (gsize) k * n_parts, n_parts);
  }
}

void
vp_track_write_options_init (VpTrackWriteOptions *opts)
{
  memset (opts, 0, sizeof *opts);
  opts->coords = VP_COORDS_NORMALISED;
  opts->precision = 6;
}

static gboolean
pose_is_identity (const float pose[4])
{
  return pose[0] == 0.0f && pose[1] == 0.0f && pose[2] == 1.0f && pose[3] == 0.0f;
}

void
vp_face_track_get_coords (const VpFaceTrack *t, guint i, const VpTrackWriteOptions *opts,
                          float *out)
{
  const VpFaceTrackFrame *f = vp_face_track_frame (t, i);
  const float *p = vp_face_track_points (t, i);
  double tx, ty, s, c, sn;

  if (opts == NULL || opts->coords == VP_COORDS_NORMALISED) {
    memcpy (out, p, sizeof (float) * 2 * t->n_points);
    return;
  }
  tx = f->pose[0];
  ty = f->pose[1];
  s = f->pose[2];
  c = cos (f->pose[3]);
  sn = sin (f->pose[3]);
  if (opts->place_scale > 0 && pose_is_identity (f->pose)) {
    tx = opts->place_x;
    ty = opts->place_y;
    s = opts->place_scale;
  }
  for (guint k = 0; k < t->n_points; k++) {
    double x = p[2 * k], y = p[2 * k + 1];

    out[2 * k] = (float) (tx + s * (c * x - sn * y));
    out[2 * k + 1] = (float) (ty + s * (sn * x + c * y));
  }
}

gboolean
vp_face_track_write_csv (const VpFaceTrack *t, FILE *out, const VpTrackWriteOptions *opts,
                         GError **error)
{
  VpTrackWriteOptions def;
  g_autofree float *xy = g_new (float, 2 * (gsize) MAX (t->n_points, 1));
  guint prec;

  if (opts == NULL) {
    vp_track_write_options_init (&def);
    opts = &def;
  }
  prec = opts->precision ? opts->precision : 6;
  fprintf (out, "frame,time,found,confidence,tx,ty,scale,rotation");
  for (guint p = 0; p < t->n_state_parts; p++)
    fprintf (out, t->n_state_parts == 1 ? ",state" : ",state%u", p);
  for (guint i = 0; i < t->n_points; i++)
    fprintf (out, ",x%u,y%u", t->point_ids[i], t->point_ids[i]);
  fputc ('\n', out);
  for (guint i = 0; i < t->frames->len; i++) {
    const VpFaceTrackFrame *f = vp_face_track_frame (t, i);

    vp_face_track_get_coords (t, i, opts, xy);
    fprintf (out, "%" G_GUINT64_FORMAT ",", f->index);
    vp_write_number (out, f->time, 6, FALSE);
    fprintf (out, ",%d,", (f->flags & 1) ? 1 : 0);
    vp_write_number (out, f->confidence, 4, FALSE);
    for (guint k = 0; k < 4; k++) {
      fputc (',', out);
      vp_write_number (out, f->pose[k], 6, FALSE);
    }
    for (guint p = 0; p < t->n_state_parts; p++)
      fprintf (out, ",%u", g_array_index (t->states, guint32, (gsize) i * t->n_state_parts + p));
    for (guint k = 0; k < 2 * t->n_points; k++) {
      fputc (',', out);
      vp_write_number (out, xy[k], prec, FALSE);
    }
    fputc ('\n', out);
  }
  return vp_write_check (out, error);
}

gboolean
vp_face_track_write_json (const VpFaceTrack *t, FILE *out, const VpTrackWriteOptions *opts,
                          GError **error)
{
  VpTrackWriteOptions def;
  g_autofree float *xy = g_new (float, 2 * (gsize) MAX (t->n_points, 1));
  g_autofree gchar *layout = vp_json_quote (t->layout);
  guint prec;

  if (opts == NULL) {
    vp_track_write_options_init (&def);
    opts = &def;
  }
  prec = opts->precision ? opts->precision : 6;
  fprintf (out, "{\n  \"format\": \"voicepuppet-trajectory\",\n  \"version\": 1,\n");
  fprintf (out, "  \"framerate\": [%d, %d],\n  \"layout\": %s,\n", t->fps_n, t->fps_d, layout);
  fprintf (out, "  \"coordinates\": \"%s\",\n",
      opts->coords == VP_COORDS_IMAGE ? "image" : "normalised");
  fprintf (out, "  \"point_ids\": [");
  for (guint i = 0; i < t->n_points; i++)
    fprintf (out, "%s%u", i ? ", " : "", t->point_ids[i]);
  fprintf (out, "],\n  \"frames\": [");
  for (guint i = 0; i < t->frames->len; i++) {
    const VpFaceTrackFrame *f = vp_face_track_frame (t, i);

    vp_face_track_get_coords (t, i, opts, xy);
    fprintf (out, "%s\n    {\"frame\": %" G_GUINT64_FORMAT ", \"time\": ", i ? "," : "", f->index);
    vp_write_number (out, f->time, 6, TRUE);
    fprintf (out, ", \"found\": %s, \"tracked\": %s, \"predicted\": %s, \"confidence\": ",
        (f->flags & 1) ? "true" : "false", (f->flags & 2) ? "true" : "false",
        (f->flags & 4) ? "true" : "false");
    vp_write_number (out, f->confidence, 4, TRUE);
    fprintf (out, ",\n     \"pose\": {\"tx\": ");
    vp_write_number (out, f->pose[0], 6, TRUE);
    fprintf (out, ", \"ty\": ");
    vp_write_number (out, f->pose[1], 6, TRUE);
    fprintf (out, ", \"scale\": ");
    vp_write_number (out, f->pose[2], 6, TRUE);
    fprintf (out, ", \"rotation\": ");
    vp_write_number (out, f->pose[3], 6, TRUE);
    fprintf (out, "},");
    if (t->n_state_parts > 0) {
      fprintf (out, " \"states\": [");
      for (guint p = 0; p < t->n_state_parts; p++)
        fprintf (out, "%s%u", p ? ", " : "",
            g_array_index (t->states, guint32, (gsize) i * t->n_state_parts + p));
      fprintf (out, "],");
    }
    fprintf (out, "\n     \"points\": [");
    for (guint k = 0; k < t->n_points; k++) {
      fprintf (out, "%s[", k ? ", " : "");
      vp_write_number (out, xy[2 * k], prec, TRUE);
      fputs (", ", out);
      vp_write_number (out, xy[2 * k + 1], prec, TRUE);
      fputc (']', out);
    }
    fprintf (out, "]}");
  }
  fprintf (out, "\n  ]\n}\n");
  return vp_write_check (out, error);
}

static void
snap_rate (double fps, gint *n, gint *d)
{
  static const gint rates[][2] = { { 30000, 1001 }, { 30, 1 }, { 25, 1 }, { 24, 1 },
                                   { 24000, 1001 }, { 60, 1 }, { 60000, 1001 }, { 50, 1 },
                                   { 15, 1 }, { 120, 1 }, { 100, 1 } };

  for (guint i = 0; i < G_N_ELEMENTS (rates); i++)
    if (fabs (fps - (double) rates[i][0] / rates[i][1]) < 0.002 * fps) {
      *n = rates[i][0];
      *d = rates[i][1];
      return;
    }
  *n = (gint) floor (fps * 1000 + 0.5);
  *d = 1000;
}

/* A frame cell: a whole number ≥ 0, also written as a float ("12.0", as
 * spreadsheets and pandas write integer columns). */
static gboolean
frame_number (gchar *cell, guint64 *out)
{
  gchar *end = NULL;
  double v;

  g_strstrip (cell);
  if (g_ascii_string_to_unsigned (cell, 10, 0, G_MAXUINT64, out, NULL))
    return TRUE;
  v = g_ascii_strtod (cell, &end);
  if (end == cell || *end != '\0' || !(v >= 0 && v < 9007199254740992.0) || v != floor (v))
    return FALSE;
  *out = (guint64) v;
  return TRUE;
}

VpFaceTrack *
vp_face_track_read_csv (const gchar *text, const gchar *name, gint fps_n, gint fps_d,
                        GError **error)
{
  g_auto (GStrv) lines = g_strsplit (text, "\n", -1);
  g_auto (GStrv) header = NULL;
  g_autoptr (GArray) ids = g_array_new (FALSE, FALSE, sizeof (guint));
  g_autoptr (GArray) cx = g_array_new (FALSE, FALSE, sizeof (gint));
  g_autoptr (GArray) cy = g_array_new (FALSE, FALSE, sizeof (gint));
  gint c_frame = -1, c_time = -1, c_found = -1, c_conf = -1, c_pose[4] = { -1, -1, -1, -1 };
  static const char *const pose_names[4] = { "tx", "ty", "scale", "rotation" };
  g_autoptr (GArray) frames = g_array_new (FALSE, FALSE, sizeof (VpFaceTrackFrame));
  g_autoptr (GArray) pts = g_array_new (FALSE, FALSE, sizeof (float));
  const gchar *layout = "custom";
  VpFaceTrack *track;
  guint ln = 0, nh, np;

  while (lines[ln] != NULL && (*g_strstrip (lines[ln]) == '\0' || lines[ln][0] == '#'))
    ln++;
  if (lines[ln] == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: empty file", name);
    return NULL;
  }
  header = g_strsplit (lines[ln], ",", -1);
  nh = g_strv_length (header);
  for (guint c = 0; c < nh; c++) {
    const gchar *h = g_strstrip (header[c]);

    if (g_str_equal (h, "frame"))
      c_frame = (gint) c;
    else if (g_str_equal (h, "time"))
      c_time = (gint) c;
    else if (g_str_equal (h, "found"))
      c_found = (gint) c;
    else if (g_str_equal (h, "confidence"))
      c_conf = (gint) c;
    else if (h[0] == 'x' && g_ascii_isdigit (h[1])) {
      guint id = (guint) strtoul (h + 1, NULL, 10);
      gint ci = (gint) c, cyi = -1;
      g_autofree gchar *yname = g_strdup_printf ("y%u", id);

      for (guint k = 0; k < nh; k++)
        if (g_str_equal (g_strstrip (header[k]), yname))
          cyi = (gint) k;
      if (cyi < 0) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: column x%u has no y%u", name, id,
            id);
        return NULL;
      }
      g_array_append_val (ids, id);
      g_array_append_val (cx, ci);
      g_array_append_val (cy, cyi);
    } else {
      for (guint k = 0; k < 4; k++)
        if (g_str_equal (h, pose_names[k]))
          c_pose[k] = (gint) c;
    }
  }
  np = ids->len;
  if (np == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "%s: no landmark columns (x<id>,y<id>) in the header", name);
    return NULL;
  }
  for (ln++; lines[ln] != NULL; ln++) {
    g_auto (GStrv) f = NULL;
    VpFaceTrackFrame fr = { 0 };
    gboolean lost = FALSE;
    guint nf;

    if (*g_strstrip (lines[ln]) == '\0' || lines[ln][0] == '#')
      continue;
    f = g_strsplit (lines[ln], ",", -1);
    nf = g_strv_length (f);
    for (guint k = 0; k < np; k++)
      if ((guint) g_array_index (cx, gint, k) >= nf || (guint) g_array_index (cy, gint, k) >= nf) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s:%u: %u columns, the header has %u",
            name, ln + 1, nf, nh);
        return NULL;
      }
    fr.index = frames->len;
    if (c_frame >= 0 && (guint) c_frame < nf && !frame_number (f[c_frame], &fr.index)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s:%u: the frame '%s' is not a frame number (0, 1, 2, …)", name, ln + 1, f[c_frame]);
      return NULL;
    }
    fr.time = c_time >= 0 && (guint) c_time < nf ? g_ascii_strtod (f[c_time], NULL) : NAN;
    fr.confidence = c_conf >= 0 && (guint) c_conf < nf ? (float) g_ascii_strtod (f[c_conf], NULL) : 1.0f;
    fr.pose[0] = fr.pose[1] = fr.pose[3] = 0.0f;
    fr.pose[2] = 1.0f;
    for (guint k = 0; k < 4; k++)
      if (c_pose[k] >= 0 && (guint) c_pose[k] < nf)
        fr.pose[k] = (float) g_ascii_strtod (f[c_pose[k]], NULL);
    if (c_found >= 0 && (guint) c_found < nf && g_str_equal (g_strstrip (f[c_found]), "0"))
      lost = TRUE;
    for (guint k = 0; k < np; k++) {
      gchar *e1 = NULL, *e2 = NULL;
      const gchar *sx = f[g_array_index (cx, gint, k)], *sy = f[g_array_index (cy, gint, k)];
      float xy[2];

      xy[0] = (float) g_ascii_strtod (sx, &e1);
      xy[1] = (float) g_ascii_strtod (sy, &e2);
      /* a number, all of the cell (blanks aside), or the frame is lost */
      while (e1 && g_ascii_isspace (*e1))
        e1++;
      while (e2 && g_ascii_isspace (*e2))
        e2++;
      if (e1 == sx || e2 == sy || *e1 != '\0' || *e2 != '\0' || !isfinite (xy[0])
          || !isfinite (xy[1])) {
        lost = TRUE;
        xy[0] = xy[1] = 0.0f;
      }
      g_array_append_vals (pts, xy, 2);
    }
    if (!isfinite (fr.pose[2]) || fr.pose[2] <= 0)
      lost = TRUE;
    fr.flags = lost ? 0 : (1u | 2u);
    if (lost)
      fr.confidence = 0.0f;
    g_array_append_val (frames, fr);
  }
  if (frames->len == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no frames", name);
    return NULL;
  }
  if (fps_n <= 0) {
    const VpFaceTrackFrame *a = &g_array_index (frames, VpFaceTrackFrame, 0);
    const VpFaceTrackFrame *b = &g_array_index (frames, VpFaceTrackFrame, frames->len - 1);

    fps_n = 30000;
    fps_d = 1001;
    if (frames->len > 1 && isfinite (a->time) && isfinite (b->time) && b->time > a->time
        && b->index > a->index)
      snap_rate ((double) (b->index - a->index) / (b->time - a->time), &fps_n, &fps_d);
  }
  {
    const char *const *names = vp_layout_subset_names ();

    for (guint i = 0; names[i] != NULL; i++) {
      guint sub[VP_IBUG68_N_POINTS], n = vp_layout_subset (names[i], sub);
      gboolean same = n == np;

      for (guint k = 0; k < np && same; k++)
        same = sub[k] == g_array_index (ids, guint, k);
      if (same) {
        layout = names[i];
        break;
      }
    }
  }
  track = vp_face_track_new (fps_n, fps_d, layout, np, (const guint *) ids->data);
  for (guint i = 0; i < frames->len; i++) {
    VpFaceTrackFrame *fr = &g_array_index (frames, VpFaceTrackFrame, i);

    if (!isfinite (fr->time))
      fr->time = (double) fr->index * fps_d / fps_n;
    vp_face_track_append (track, fr, &g_array_index (pts, float, (gsize) i * 2 * np));
  }
  return track;
}

/* ---- state tracks -------------------------------------------------------- */

VpStateTrack *
vp_state_track_new (gint fps_n, gint fps_d, guint n_parts, guint n_states,
                    gboolean has_posteriors)
{
  VpStateTrack *t = g_new0 (VpStateTrack, 1);

  t->fps_n = fps_n;
  t->fps_d = fps_d;
  t->n_parts = n_parts;
  t->n_states = n_states;
  t->has_posteriors = has_posteriors;
  t->states = g_array_new (FALSE, FALSE, sizeof (guint32));
  t->posteriors = g_array_new (FALSE, FALSE, sizeof (float));
  t->silent = g_array_new (FALSE, FALSE, sizeof (guint8));
  t->guide = g_array_new (FALSE, FALSE, sizeof (float));
  t->decoded = g_array_new (FALSE, FALSE, sizeof (guint32));
  return t;
}

void
vp_state_track_set_guide_dims (VpStateTrack *t, guint n_guide)
{
  g_return_if_fail (vp_state_track_n_frames (t) == 0);
  t->n_guide = n_guide;
}

void
vp_state_track_append_guided (VpStateTrack *t, const guint32 *states, const float *posteriors,
                              const float *guide, const guint32 *decoded, guint8 silent)
{
  if (t->n_guide > 0) {
    for (guint a = 0; a < t->n_guide; a++) {
      float v = guide != NULL ? guide[a] : NAN;

      g_array_append_val (t->guide, v);
    }
    g_array_append_vals (t->decoded, decoded != NULL ? decoded : states, t->n_parts);
  }
  vp_state_track_append (t, states, posteriors, silent);
}

gboolean
vp_state_track_guide (const VpStateTrack *t, const VpPuppet *puppet, guint i, float *out)
{
  const guint32 *s, *d;
  guint G = 0;
  gboolean keyable;

  if (t->n_guide == 0 || i >= vp_state_track_n_frames (t))
    return FALSE;
  s = vp_state_track_states (t, i);
  d = &g_array_index (t->decoded, guint32, (gsize) i * t->n_parts);
  memcpy (out, &g_array_index (t->guide, float, (gsize) i * t->n_guide),
      sizeof (float) * t->n_guide);
  if (puppet != NULL && puppet->n_parts == t->n_parts)
    for (guint p = 0; p < puppet->n_parts; p++)
      G += vp_puppet_part_dim (&puppet->parts[p]);
  keyable = puppet != NULL && G == t->n_guide;
  for (guint p = 0, off = 0; p < t->n_parts; p++) {
    guint dp = keyable ? vp_puppet_part_dim (&puppet->parts[p]) : 0, j;

    if (s[p] == d[p]) {
      off += dp;
      continue;
    }
    if (!keyable) {   /* no puppet to key with: no target on the frame */
      for (guint a = 0; a < t->n_guide; a++)
        out[a] = NAN;
      return TRUE;
    }
    /* an edit: the part's key is its new state's mean coefficients */
    j = s[p] - vp_puppet_part_state_offset (puppet, p);
    for (guint a = 0; a < dp; a++)
      out[off + a] = j < puppet->parts[p].n_states
          ? (float) puppet->parts[p].face[j].mean[a] : NAN;
    off += dp;
  }
  return TRUE;
}

void
vp_state_track_free (VpStateTrack *t)
{
  if (t == NULL)
    return;
  g_array_unref (t->states);
  g_array_unref (t->posteriors);
  g_array_unref (t->silent);
  g_array_unref (t->guide);
  g_array_unref (t->decoded);
  g_free (t);
}

guint
vp_state_track_n_frames (const VpStateTrack *t)
{
  return t->silent->len;
}

void
vp_state_track_append (VpStateTrack *t, const guint32 *states, const float *posteriors,
                       guint8 silent)
{
  g_array_append_vals (t->states, states, t->n_parts);
  if (t->has_posteriors) {
    if (posteriors != NULL) {
      g_array_append_vals (t->posteriors, posteriors, t->n_states);
    } else {
      guint old = t->posteriors->len;

      g_array_set_size (t->posteriors, old + t->n_states);
      memset (&g_array_index (t->posteriors, float, old), 0, sizeof (float) * t->n_states);
    }
  }
  g_array_append_val (t->silent, silent);
}

const guint32 *
vp_state_track_states (const VpStateTrack *t, guint i)
{
  return &g_array_index (t->states, guint32, (gsize) i * t->n_parts);
}

const float *
vp_state_track_posteriors (const VpStateTrack *t, guint i)
{
  if (!t->has_posteriors)
    return NULL;
  return &g_array_index (t->posteriors, float, (gsize) i * t->n_states);
}

const gchar *
vp_puppet_state_label (const VpPuppet *puppet, guint global_state)
{
  g_autoptr (GVariant) labels = NULL;
  const gchar *label = NULL;

  if (puppet == NULL || puppet->metadata == NULL)
    return NULL;
  labels = g_variant_lookup_value (puppet->metadata, "state-labels", G_VARIANT_TYPE ("as"));
  if (labels == NULL || global_state >= g_variant_n_children (labels))
    return NULL;
  /* the string lives in the metadata (serialised data), which outlives this call */
  g_variant_get_child (labels, global_state, "&s", &label);
  return label;
}

gint
vp_puppet_state_part (const VpPuppet *puppet, guint global_state)
{
  guint off = 0;

  for (guint p = 0; p < puppet->n_parts; p++) {
    if (global_state < off + puppet->parts[p].n_states)
      return (gint) p;
    off += puppet->parts[p].n_states;
  }
  return -1;
}

/* Column suffix of part p: "" for one part, ".name" otherwise. */
static gchar *
part_suffix (const VpPuppet *puppet, guint n_parts, guint p)
{
  if (n_parts == 1)
    return g_strdup ("");
  if (puppet != NULL && p < puppet->n_parts)
    return g_strdup_printf (".%s", puppet->parts[p].name);
  return g_strdup_printf (".%u", p);
}

gboolean
vp_state_track_write_tsv (const VpStateTrack *t, const VpPuppet *puppet, FILE *out,
                          GError **error)
{
  guint n = vp_state_track_n_frames (t);

  fprintf (out, "# voicepuppet state track: framerate=%d/%d n-states=%u n-parts=%u\n",
      t->fps_n, t->fps_d, t->n_states, t->n_parts);
  fprintf (out, "# Edit the state or label columns (a state index or a label), then run\n"
      "# voicepuppet export PUPPET --from-states THIS_FILE -o motion.csv\n");
  fprintf (out, "frame\ttime");
  for (guint p = 0; p < t->n_parts; p++) {
    g_autofree gchar *sfx = part_suffix (puppet, t->n_parts, p);

    fprintf (out, "\tstate%s", sfx);
  }
  for (guint p = 0; p < t->n_parts; p++) {
    g_autofree gchar *sfx = part_suffix (puppet, t->n_parts, p);

    fprintf (out, "\tlabel%s", sfx);
  }
  fprintf (out, "\tsilent");
  if (t->has_posteriors)
    for (guint k = 0; k < t->n_states; k++)
      fprintf (out, "\tp%u", k);
  if (t->n_guide > 0) {
    for (guint p = 0; p < t->n_parts; p++) {
      g_autofree gchar *sfx = part_suffix (puppet, t->n_parts, p);

      fprintf (out, "\tdecoded%s", sfx);
    }
    for (guint a = 0; a < t->n_guide; a++)
      fprintf (out, "\tg%u", a);
  }
  fputc ('\n', out);
  for (guint i = 0; i < n; i++) {
    const guint32 *s = vp_state_track_states (t, i);
    guint8 silent = g_array_index (t->silent, guint8, i);

    fprintf (out, "%u\t", i);
    vp_write_number (out, (double) i * t->fps_d / t->fps_n, 6, FALSE);
    for (guint p = 0; p < t->n_parts; p++)
      fprintf (out, "\t%u", s[p]);
    for (guint p = 0; p < t->n_parts; p++) {
      const gchar *label = vp_puppet_state_label (puppet, s[p]);

      fprintf (out, "\t%s", label && *label && !strpbrk (label, "\t\n") ? label : "-");
    }
    fprintf (out, "\t%s", silent == 1 ? "1" : silent == 0 ? "0" : "-");
    if (t->has_posteriors) {
      const float *post = vp_state_track_posteriors (t, i);

      for (guint k = 0; k < t->n_states; k++) {
        fputc ('\t', out);
        vp_write_number (out, post[k], 4, FALSE);
      }
    }
    if (t->n_guide > 0) {
      const guint32 *d = &g_array_index (t->decoded, guint32, (gsize) i * t->n_parts);
      const float *g = &g_array_index (t->guide, float, (gsize) i * t->n_guide);

      for (guint p = 0; p < t->n_parts; p++)
        fprintf (out, "\t%u", d[p]);
      for (guint a = 0; a < t->n_guide; a++) {
        if (isnan (g[a]))
          fputs ("\t-", out);
        else
          fprintf (out, "\t%.9g", g[a]);   /* 9 digits: a float reads back exactly */
      }
    }
    fputc ('\n', out);
  }
  return vp_write_check (out, error);
}

/* Parses one state for part p: a global index, "part:local" or a label. */
static gboolean
parse_state (const VpPuppet *puppet, guint p, const gchar *field, guint32 *out,
             const gchar *where, GError **error)
{
  guint off = vp_puppet_part_state_offset (puppet, p), k = puppet->parts[p].n_states;
  const gchar *colon = strchr (field, ':');
  gchar *end = NULL;
  guint64 v;

  if (colon != NULL) {
    g_autofree gchar *name = g_strndup (field, colon - field);

    if (g_strcmp0 (name, puppet->parts[p].name) != 0 && !(g_ascii_isdigit (name[0])
        && strtoul (name, NULL, 10) == p)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s: state '%s' names part '%s', but this column is part '%s'", where, field, name,
          puppet->parts[p].name);
      return FALSE;
    }
    v = g_ascii_strtoull (colon + 1, &end, 10);
    if (end == colon + 1 || *end != '\0' || v >= k) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s: '%s' is not a state of part '%s' (0 … %u)", where, field, puppet->parts[p].name,
          k - 1);
      return FALSE;
    }
    *out = (guint32) (off + v);
    return TRUE;
  }
  if (g_ascii_isdigit (field[0])) {
    v = g_ascii_strtoull (field, &end, 10);
    if (*end != '\0' || v < off || v >= off + k) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s: state %s is outside part '%s' (global states %u … %u)", where, field,
          puppet->parts[p].name, off, off + k - 1);
      return FALSE;
    }
    *out = (guint32) v;
    return TRUE;
  }
  for (guint j = 0; j < k; j++) {
    const gchar *label = vp_puppet_state_label (puppet, off + j);

    if (label != NULL && g_strcmp0 (label, field) == 0) {
      *out = off + j;
      return TRUE;
    }
  }
  g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
      "%s: '%s' is neither a state number nor a state label of part '%s'", where, field,
      puppet->parts[p].name);
  return FALSE;
}

typedef struct {
  gint64  frame;        /* per-frame form */
  double  start, end;   /* run form */
  guint32 states[8];
  guint32 decoded[8];   /* with a guide */
  gsize   guide;        /* its first value in the reader's guide array */
  guint8  silent;
} Row;

static gint
row_cmp_frame (gconstpointer a, gconstpointer b)
{
  const Row *ra = a, *rb = b;

  return ra->frame < rb->frame ? -1 : ra->frame > rb->frame;
}

static gint
row_cmp_start (gconstpointer a, gconstpointer b)
{
  const Row *ra = a, *rb = b;

  return ra->start < rb->start ? -1 : ra->start > rb->start;
}

static gboolean
parse_double (const gchar *s, double *v)
{
  gchar *end = NULL;

  *v = g_ascii_strtod (s, &end);
  return end != s && *end == '\0' && isfinite (*v);
}

/* a/b ≠ c/d, exactly (the rates are small integers) */
static gboolean
fraction_differs (gint a, gint b, gint c, gint d)
{
  return (gint64) a * d != (gint64) c * b;
}

VpStateTrack *
vp_state_track_read_tsv (const gchar *text, const VpPuppet *puppet, const gchar *name,
                         GError **error)
{
  g_auto (GStrv) lines = g_strsplit (text, "\n", -1);
  g_autoptr (GArray) rows = g_array_new (FALSE, FALSE, sizeof (Row));
  gint col_frame = -1, col_time = -1, col_start = -1, col_end = -1, col_silent = -1;
  gint col_state[8], col_decoded[8];
  g_autoptr (GArray) col_g = g_array_new (FALSE, TRUE, sizeof (gint));   /* column of g<k> */
  g_autoptr (GArray) gvals = g_array_new (FALSE, FALSE, sizeof (float));
  guint G = 0;
  gboolean have_header = FALSE, run_form, guided = FALSE;
  guint n_parts = puppet->n_parts;
  VpStateTrack *track;

  if (n_parts > G_N_ELEMENTS (col_state)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: too many parts", name);
    return NULL;
  }
  for (guint p = 0; p < n_parts; p++)
    col_state[p] = col_decoded[p] = -1;
  for (guint p = 0; p < n_parts; p++)
    G += vp_puppet_part_dim (&puppet->parts[p]);
  g_array_set_size (col_g, G);
  for (guint a = 0; a < G; a++)
    g_array_index (col_g, gint, a) = -1;

  for (guint ln = 0; lines[ln] != NULL; ln++) {
    g_autofree gchar *where = g_strdup_printf ("%s:%u", name, ln + 1);
    gchar *line = g_strstrip (lines[ln]);
    g_auto (GStrv) f = NULL;
    guint nf;

    if (g_str_has_prefix (line, "# voicepuppet state track:")) {
      /* the header the writer puts first: a track of another puppet, or of this
       * one at another rate, would be re-synthesised at the wrong times */
      gint fn = 0, fd = 0;
      guint ns = 0, np = 0;
      const gchar *fr = strstr (line, "framerate="), *st = strstr (line, "n-states=");
      const gchar *pa = strstr (line, "n-parts=");

      if (fr != NULL && sscanf (fr, "framerate=%d/%d", &fn, &fd) == 2 && fn > 0 && fd > 0
          && fraction_differs (fn, fd, puppet->fps_n, puppet->fps_d)) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "%s: the state track is at %d/%d frames per second, but the puppet's states are at "
            "%d/%d: was it made with another puppet?", where, fn, fd, puppet->fps_n, puppet->fps_d);
        return NULL;
      }
      if (st == NULL || sscanf (st, "n-states=%u", &ns) != 1)
        ns = vp_puppet_total_states (puppet);
      if (pa == NULL || sscanf (pa, "n-parts=%u", &np) != 1)
        np = puppet->n_parts;
      if (ns != vp_puppet_total_states (puppet) || np != puppet->n_parts) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "%s: the state track has %u states in %u part%s, but the puppet has %u in %u: was it "
            "made with another puppet?", where, ns, np, np == 1 ? "" : "s",
            vp_puppet_total_states (puppet), puppet->n_parts);
        return NULL;
      }
      continue;
    }
    if (*line == '\0' || *line == '#')
      continue;
    f = g_strsplit (line, "\t", -1);
    nf = g_strv_length (f);
    for (guint i = 0; i < nf; i++)
      g_strstrip (f[i]);
    if (!have_header) {
      for (guint i = 0; i < nf; i++) {
        const gchar *h = f[i];

        if (g_str_equal (h, "frame"))
          col_frame = (gint) i;
        else if (g_str_equal (h, "time"))
          col_time = (gint) i;
        else if (g_str_equal (h, "start"))
          col_start = (gint) i;
        else if (g_str_equal (h, "end"))
          col_end = (gint) i;
        else if (g_str_equal (h, "silent"))
          col_silent = (gint) i;
        else if (h[0] == 'g' && g_ascii_isdigit (h[1])) {
          gchar *e = NULL;
          guint64 k = g_ascii_strtoull (h + 1, &e, 10);

          if (*e == '\0' && k < G)
            g_array_index (col_g, gint, k) = (gint) i;
        } else if (g_str_has_prefix (h, "decoded")) {
          const gchar *sfx = h + 7;

          for (guint q = 0; q < n_parts; q++)
            if ((n_parts == 1 && *sfx == '\0') || (*sfx == '.' && g_str_equal (sfx + 1,
                    puppet->parts[q].name)))
              col_decoded[q] = (gint) i;
        }
        else if (g_str_has_prefix (h, "state")) {
          const gchar *sfx = h + 5;
          gint p = -1;

          if (*sfx == '\0' && n_parts == 1)
            p = 0;
          else if (*sfx == '.' || (*sfx == '\0' && n_parts > 1)) {
            for (guint q = 0; q < n_parts && *sfx == '.'; q++)
              if (g_str_equal (sfx + 1, puppet->parts[q].name)
                  || (g_ascii_isdigit (sfx[1]) && strtoul (sfx + 1, NULL, 10) == q))
                p = (gint) q;
          }
          if (p < 0) {
            GString *names = g_string_new (NULL);

            for (guint q = 0; q < n_parts; q++)
              g_string_append_printf (names, "%s'state%s%s'", q ? ", " : "",
                  n_parts > 1 ? "." : "", n_parts > 1 ? puppet->parts[q].name : "");
            g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                "%s: column '%s' is no part of this %u-part puppet (its state columns: %s)",
                where, h, n_parts, names->str);
            g_string_free (names, TRUE);
            return NULL;
          }
          col_state[p] = (gint) i;
        }
      }
      for (guint p = 0; p < n_parts; p++)
        if (col_state[p] < 0) {
          g_autofree gchar *sfx = part_suffix (puppet, n_parts, p);

          g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
              "%s: the header has no 'state%s' column", where, sfx);
          return NULL;
        }
      if (col_start >= 0 && col_end < 0) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "%s: a run table needs both 'start' and 'end' columns", where);
        return NULL;
      }
      if (col_frame < 0 && col_time < 0 && col_start < 0) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "%s: the header needs a 'frame', 'time' or 'start' column", where);
        return NULL;
      }
      /* the guide only when it is all there (and not in a run table) */
      guided = G > 0 && col_start < 0;
      for (guint a = 0; guided && a < G; a++)
        guided = g_array_index (col_g, gint, a) >= 0;
      for (guint p = 0; guided && p < n_parts; p++)
        guided = col_decoded[p] >= 0;
      have_header = TRUE;
      continue;
    }
    {
      Row row = { 0 };
      gint need = MAX (MAX (col_frame, col_time), MAX (col_start, col_end));

      for (guint p = 0; p < n_parts; p++)
        need = MAX (need, col_state[p]);
      if ((gint) nf <= need) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "%s: %u columns, the header has at least %d", where, nf, need + 1);
        return NULL;
      }
      row.silent = 2;
      if (col_silent >= 0 && col_silent < (gint) nf) {
        if (g_str_equal (f[col_silent], "1"))
          row.silent = 1;
        else if (g_str_equal (f[col_silent], "0"))
          row.silent = 0;
      }
      for (guint p = 0; p < n_parts; p++)
        if (!parse_state (puppet, p, f[col_state[p]], &row.states[p], where, error))
          return NULL;
      if (guided) {
        row.guide = gvals->len;
        for (guint p = 0; p < n_parts; p++) {
          gint c = col_decoded[p];

          if (c >= (gint) nf || !parse_state (puppet, p, f[c], &row.decoded[p], where, error)) {
            if (error != NULL && *error == NULL)
              g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no decoded state", where);
            return NULL;
          }
        }
        for (guint a = 0; a < G; a++) {
          gint c = g_array_index (col_g, gint, a);
          double v = NAN;

          if (c < (gint) nf && !g_str_equal (f[c], "-") && !parse_double (f[c], &v)) {
            g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                "%s: guide value '%s' is not a number (or '-')", where, c < (gint) nf ? f[c] : "");
            return NULL;
          }
          {
            float fv = (float) v;

            g_array_append_val (gvals, fv);
          }
        }
      }
      if (col_start >= 0) {
        if (!parse_double (f[col_start], &row.start) || !parse_double (f[col_end], &row.end)
            || row.start < 0 || row.end <= row.start) {
          g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
              "%s: start and end must be times in seconds with 0 <= start < end", where);
          return NULL;
        }
      } else if (col_frame >= 0) {
        gchar *end = NULL;
        guint64 v = g_ascii_strtoull (f[col_frame], &end, 10);

        if (end == f[col_frame] || *end != '\0' || v > G_MAXINT32) {
          g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: bad frame number '%s'", where,
              f[col_frame]);
          return NULL;
        }
        row.frame = (gint64) v;
      } else {
        double tm;

        if (!parse_double (f[col_time], &tm) || tm < 0 || tm > 1e7) {
          g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: bad time '%s'", where,
              f[col_time]);
          return NULL;
        }
        row.frame = (gint64) floor (tm * puppet->fps_n / puppet->fps_d + 0.5);
      }
      g_array_append_val (rows, row);
    }
  }
  if (!have_header) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no header line (frame, state…)",
        name);
    return NULL;
  }
  if (rows->len == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s: no states", name);
    return NULL;
  }
  run_form = col_start >= 0;
  {
    /* a day of frames at most: a typo in a hand-written file ("1e9") must
     * not allocate gigabytes or run for hours */
    double max_frames = 24.0 * 3600.0 * puppet->fps_n / puppet->fps_d, need = 0;

    for (guint i = 0; i < rows->len; i++) {
      const Row *rw = &g_array_index (rows, Row, i);

      need = MAX (need, run_form ? ceil (rw->end * puppet->fps_n / puppet->fps_d - 1e-9)
          : (double) rw->frame + 1);
    }
    if (!(need <= max_frames)) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "%s: the track would be %.0f frames long, more than 24 hours at the puppet's frame rate",
          name, need);
      return NULL;
    }
  }
  track = vp_state_track_new (puppet->fps_n, puppet->fps_d, n_parts,
      vp_puppet_total_states (puppet), FALSE);
  if (guided)
    vp_state_track_set_guide_dims (track, G);
  if (run_form) {
    const Row *last;
    guint64 n_frames;
    guint r = 0;

    g_array_sort (rows, row_cmp_start);
    last = &g_array_index (rows, Row, rows->len - 1);
    for (guint i = 0; i < rows->len; i++)
      last = g_array_index (rows, Row, i).end > last->end ? &g_array_index (rows, Row, i) : last;
    n_frames = (guint64) ceil (last->end * puppet->fps_n / puppet->fps_d - 1e-9);
    for (guint64 k = 0; k < n_frames; k++) {
      double tm = (double) k * puppet->fps_d / puppet->fps_n;

      while (r + 1 < rows->len && g_array_index (rows, Row, r + 1).start <= tm + 1e-9)
        r++;
      vp_state_track_append (track, g_array_index (rows, Row, r).states, NULL,
          g_array_index (rows, Row, r).silent);
    }
  } else {
    gint64 n_frames;
    guint r = 0;

    g_array_sort (rows, row_cmp_frame);
    n_frames = g_array_index (rows, Row, rows->len - 1).frame + 1;
    for (gint64 k = 0; k < n_frames; k++) {
      const Row *row;

      while (r + 1 < rows->len && g_array_index (rows, Row, r + 1).frame <= k)
        r++;
      row = &g_array_index (rows, Row, r);
      if (guided)   /* a frame the file leaves out repeats the states, not the guide,
                     * and is no edit (no key: the states alone hold it) */
        vp_state_track_append_guided (track, row->states, NULL,
            row->frame == k ? &g_array_index (gvals, float, row->guide) : NULL,
            row->frame == k ? row->decoded : row->states, row->silent);
      else
        vp_state_track_append (track, row->states, NULL, row->silent);
    }
  }
  return track;
}
