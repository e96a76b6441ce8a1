/* Unit tests of lib/export: mouth measures and Rhubarb cues, the state-track
 * TSV (write, read back, edit forms, errors), trajectory CSV round trips and
 * image coordinates, expression vectors, the loudness-ranked voice fit,
 * blendshape weights. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>

#include "core/vp-error.h"
#include "export/vp-blendshapes.h"
#include "export/vp-controls.h"
#include "export/vp-cues.h"
#include "export/vp-track.h"
#include "export/vp-voice-fit.h"
#include "face/vp-layout.h"
#include "model/vp-puppet.h"

static gchar *
to_string (gboolean (*write) (gconstpointer, FILE *, gpointer), gconstpointer obj, gpointer data)
{
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream (&buf, &len);
  gchar *out;

  g_assert_true (write (obj, f, data));
  fclose (f);
  out = g_strdup (buf);
  free (buf);
  return out;
}

static gboolean
write_states (gconstpointer t, FILE *f, gpointer puppet)
{
  return vp_state_track_write_tsv (t, puppet, f, NULL);
}

static gboolean
write_csv (gconstpointer t, FILE *f, gpointer opts)
{
  return vp_face_track_write_csv (t, f, opts, NULL);
}

static gboolean
write_json (gconstpointer t, FILE *f, gpointer opts)
{
  return vp_face_track_write_json (t, f, opts, NULL);
}

static gboolean
write_cues_tsv (gconstpointer c, FILE *f, gpointer unused)
{
  return vp_mouth_cues_write_tsv (c, f, NULL);
}

static gboolean
write_cues_json (gconstpointer c, FILE *f, gpointer unused)
{
  return vp_mouth_cues_write_json (c, "a \"quoted\" name.wav", f, NULL);
}

/* ---- shapes and cues ----------------------------------------------------- */

static void
test_classify (void)
{
  VpCueRules r;
  struct { VpMouthMeasure m; char shape; } cases[] = {
    { { 0.00, 0.00, 0.00, 0.00 }, 'A' },
    { { 0.01, 0.00, 0.00, 0.10 }, 'G' },   /* lips together, jaw dropped */
    { { 0.08, 0.05, 0.00, 0.08 }, 'B' },
    { { 0.20, 0.05, 0.00, 0.20 }, 'C' },
    { { 0.40, 0.05, 0.00, 0.40 }, 'D' },
    { { 0.10, -0.05, 0.15, 0.10 }, 'E' },
    { { 0.08, -0.20, 0.40, 0.08 }, 'F' },
    { { 0.20, -0.05, 0.00, 0.02 }, 'H' },  /* lips apart, jaw barely moved, narrow */
  };

  vp_cue_rules_init (&r);
  for (guint i = 0; i < G_N_ELEMENTS (cases); i++)
    g_assert_cmpint (vp_mouth_shape_classify (&cases[i].m, &r), ==, cases[i].shape);
  /* without the extended shapes Rhubarb falls back: G→B, H→C, X→A */
  r.shapes = "";
  g_assert_cmpint (vp_mouth_shape_classify (&cases[1].m, &r), ==, 'B');
  g_assert_cmpint (vp_mouth_shape_classify (&cases[7].m, &r), ==, 'C');
  g_assert_cmpint (vp_mouth_shape_allowed ('X', &r), ==, 'A');
  r.shapes = "X";
  g_assert_cmpint (vp_mouth_shape_allowed ('X', &r), ==, 'X');
}

static void
test_builtin_shapes (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) split = vp_puppet_new_builtin (2);
  VpMouthShape s[16];
  VpMouthMeasure m[16];

  g_assert_true (vp_puppet_state_shapes (p, NULL, m, s));
  /* closed → A; open → the most open (C); round → rounded (E or F); wide: widest */
  g_assert_cmpint (s[0], ==, 'A');
  g_assert_cmpint (s[2], ==, 'C');
  g_assert_true (s[4] == 'E' || s[4] == 'F');
  g_assert_cmpfloat (m[0].opening, ==, 0.0);
  g_assert_cmpfloat (m[2].opening, >, m[1].opening);
  g_assert_cmpfloat (m[3].width, >, 0.2);
  g_assert_cmpfloat (m[4].rounding, >, 0.3);
  for (guint j = 0; j < 8; j++)
    g_assert_nonnull (strchr ("ABCDEFGH", s[j]));

  /* split: the upper part has no mouth; the lower part has the same shapes */
  g_assert_cmpint (vp_puppet_mouth_part (split), ==, 1);
  g_assert_true (vp_puppet_state_shapes (split, NULL, NULL, s));
  for (guint j = 0; j < 8; j++)
    g_assert_cmpint (s[j], ==, '\0');
  g_assert_cmpint (s[8], ==, 'A');
  g_assert_cmpint (s[10], ==, 'C');
}

static void
test_cue_map (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (GError) error = NULL;
  VpMouthShape s[8] = { 0 };

  g_assert_true (vp_cue_map_parse (p, "3=D, closed=X", s, &error));
  g_assert_cmpint (s[3], ==, 'D');
  g_assert_cmpint (s[0], ==, 'X');
  g_assert_false (vp_cue_map_parse (p, "3=Q", s, &error));
  g_assert_nonnull (strstr (error->message, "mouth shape"));
  g_clear_error (&error);
  g_assert_false (vp_cue_map_parse (p, "99=A", s, &error));
  g_clear_error (&error);
  g_assert_false (vp_cue_map_parse (p, "nolabel=A", s, &error));
  g_clear_error (&error);
  g_assert_false (vp_cue_map_parse (p, "3", s, &error));
}

static void
test_cues (void)
{
  /* 10 fps: AAA B CCCC X X X, min duration 0.15 s → the single B merges into A */
  const VpMouthShape shapes[] = { 'A', 'A', 'A', 'B', 'C', 'C', 'C', 'C', 'X', 'X', 'X' };
  g_autoptr (GArray) cues = vp_mouth_cues_from_shapes (shapes, G_N_ELEMENTS (shapes), 10, 1, 0.15);
  g_autoptr (GArray) all = vp_mouth_cues_from_shapes (shapes, G_N_ELEMENTS (shapes), 10, 1, 0);
  g_autofree gchar *tsv = NULL, *json = NULL;

  g_assert_cmpuint (all->len, ==, 4);
  g_assert_cmpuint (cues->len, ==, 3);
  g_assert_cmpint (g_array_index (cues, VpMouthCue, 0).shape, ==, 'A');
  g_assert_cmpfloat_with_epsilon (g_array_index (cues, VpMouthCue, 0).end, 0.4, 1e-9);
  g_assert_cmpint (g_array_index (cues, VpMouthCue, 1).shape, ==, 'C');
  g_assert_cmpfloat_with_epsilon (g_array_index (cues, VpMouthCue, 2).end, 1.1, 1e-9);
  for (guint i = 1; i < cues->len; i++)
    g_assert_cmpfloat (g_array_index (cues, VpMouthCue, i).start, ==,
        g_array_index (cues, VpMouthCue, i - 1).end);

  tsv = to_string (write_cues_tsv, cues, NULL);
  g_assert_cmpstr (tsv, ==, "0.00\tA\n0.40\tC\n0.80\tX\n1.10\tX\n");
  json = to_string (write_cues_json, cues, NULL);
  g_assert_nonnull (strstr (json, "\"soundFile\": \"a \\\"quoted\\\" name.wav\""));
  g_assert_nonnull (strstr (json, "\"duration\": 1.10"));
  g_assert_nonnull (strstr (json, "{ \"start\": 0.40, \"end\": 0.80, \"value\": \"C\" },"));

  /* a too-short first cue joins the next */
  {
    const VpMouthShape s2[] = { 'B', 'C', 'C', 'C' };
    g_autoptr (GArray) c2 = vp_mouth_cues_from_shapes (s2, 4, 10, 1, 0.15);

    g_assert_cmpuint (c2->len, ==, 1);
    g_assert_cmpint (g_array_index (c2, VpMouthCue, 0).shape, ==, 'C');
    g_assert_cmpfloat (g_array_index (c2, VpMouthCue, 0).start, ==, 0.0);
  }
}

static void
test_cues_from_states (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (VpStateTrack) t = vp_state_track_new (30000, 1001, 1, 8, FALSE);
  g_autoptr (GArray) cues = NULL;
  VpMouthShape s[8];

  vp_puppet_state_shapes (p, NULL, NULL, s);
  for (guint i = 0; i < 30; i++) {
    guint32 st = i < 10 ? 0 : 2;

    vp_state_track_append (t, &st, NULL, i >= 20 ? 1 : 0);   /* last third silent */
  }
  cues = vp_mouth_cues_from_states (t, p, s, 0);
  g_assert_cmpuint (cues->len, ==, 3);
  g_assert_cmpint (g_array_index (cues, VpMouthCue, 0).shape, ==, 'A');
  g_assert_cmpint (g_array_index (cues, VpMouthCue, 1).shape, ==, 'C');
  g_assert_cmpint (g_array_index (cues, VpMouthCue, 2).shape, ==, 'X');
}

/* Cues from the face: a face track holding each state's mean face gives the
 * states' own shapes (the same measure); silence comes from the state track
 * at the same time, also at another frame rate; another layout is refused. */
static void
test_cues_from_faces (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  const VpPuppetPart *part = &p->parts[0];
  guint P = p->n_points, D = vp_puppet_part_dim (part);
  VpMouthShape s[8];

  vp_puppet_state_shapes (p, NULL, NULL, s);
  for (guint rate = 1; rate <= 2; rate++) {   /* faces at 1× and 2× the states' rate */
    g_autoptr (VpStateTrack) t = vp_state_track_new (30000, 1001, 1, 8, FALSE);
    g_autoptr (VpFaceTrack) f = vp_face_track_new (30000 * rate, 1001, "ibug68", P, p->point_ids);
    g_autoptr (GArray) cues = NULL;
    g_autofree float *pts = g_new (float, 2 * P);

    for (guint i = 0; i < 40; i++) {
      guint32 st = (i / 5) % 8;

      vp_state_track_append (t, &st, NULL, i >= 35 ? 1 : 0);   /* the last 5 silent */
    }
    for (guint i = 0; i < 40 * rate; i++) {
      guint32 st = (i / rate / 5) % 8;
      const double *cc[1] = { part->face[st].mean };
      VpFaceTrackFrame fr = { i, i * 1.001 / (30.0 * rate), 5, 1.0f, { 0, 0, 1, 0 } };

      g_assert_cmpuint (D, <=, part->face[st].dim);
      vp_puppet_points (p, cc, 1.0, pts);
      vp_face_track_append (f, &fr, pts);
    }
    cues = vp_mouth_cues_from_faces (f, t, p, NULL, 0);
    g_assert_nonnull (cues);
    /* run by run: the state shapes of states 0…6 (merged where equal), then X */
    {
      GString *want = g_string_new (NULL), *got = g_string_new (NULL);

      for (guint i = 0; i < 35; i += 5) {
        VpMouthShape sh = s[(i / 5) % 8];

        if (want->len == 0 || want->str[want->len - 1] != sh)
          g_string_append_c (want, sh);
      }
      g_string_append_c (want, 'X');
      for (guint i = 0; i < cues->len; i++)
        g_string_append_c (got, g_array_index (cues, VpMouthCue, i).shape);
      g_assert_cmpstr (got->str, ==, want->str);
      g_string_free (want, TRUE);
      g_string_free (got, TRUE);
    }
    /* the silence starts at the state track's time: frame 35 of 30 fps */
    g_assert_cmpfloat_with_epsilon (g_array_index (cues, VpMouthCue, cues->len - 1).start,
        35 * 1001.0 / 30000.0, 0.5 * 1001.0 / (30000.0 * rate) + 1e-9);
  }
  {   /* a track of another layout cannot be measured against this puppet */
    g_autoptr (VpFaceTrack) f = vp_face_track_new (30000, 1001, "custom", 5, NULL);
    float pts[10] = { 0 };
    VpFaceTrackFrame fr = { 0, 0, 5, 1.0f, { 0, 0, 1, 0 } };

    vp_face_track_append (f, &fr, pts);
    g_assert_null (vp_mouth_cues_from_faces (f, NULL, p, NULL, 0));
  }
  {   /* nor one with the same number of points in another order */
    g_autofree guint *ids = g_memdup2 (p->point_ids, sizeof (guint) * P);
    g_autoptr (VpFaceTrack) f = NULL;
    g_autofree float *pts = g_new0 (float, 2 * P);
    VpFaceTrackFrame fr = { 0, 0, 5, 1.0f, { 0, 0, 1, 0 } };
    guint tmp = ids[48];

    ids[48] = ids[54];
    ids[54] = tmp;
    f = vp_face_track_new (30000, 1001, "ibug68", P, ids);
    vp_face_track_append (f, &fr, pts);
    g_assert_null (vp_mouth_cues_from_faces (f, NULL, p, NULL, 0));
  }
  {   /* a lost frame (NaN points) keeps the shape before it */
    g_autoptr (VpFaceTrack) f = vp_face_track_new (30000, 1001, "ibug68", P, p->point_ids);
    g_autoptr (GArray) cues = NULL;
    g_autofree float *pts = g_new (float, 2 * P), *lost = g_new (float, 2 * P);
    const double *open[1] = { part->face[2].mean };

    vp_puppet_points (p, open, 1.0, pts);
    for (guint k = 0; k < 2 * P; k++)
      lost[k] = NAN;
    for (guint i = 0; i < 6; i++) {
      VpFaceTrackFrame fr = { i, i / 30.0, 5, 1.0f, { 0, 0, 1, 0 } };

      vp_face_track_append (f, &fr, i == 3 ? lost : pts);
    }
    cues = vp_mouth_cues_from_faces (f, NULL, p, NULL, 0);
    g_assert_nonnull (cues);
    g_assert_cmpuint (cues->len, ==, 1);
    g_assert_cmpint (g_array_index (cues, VpMouthCue, 0).shape, ==, s[2]);
  }
}

/* ---- state tracks -------------------------------------------------------- */

static void
test_state_tsv_roundtrip (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (2);
  g_autoptr (VpStateTrack) t = vp_state_track_new (30000, 1001, 2, 16, TRUE);
  g_autoptr (VpStateTrack) back = NULL;
  g_autoptr (GError) error = NULL;
  g_autofree gchar *tsv = NULL, *tsv2 = NULL;
  float post[16];

  for (guint i = 0; i < 40; i++) {
    guint32 st[2] = { i % 8, 8 + (i / 5) % 8 };

    for (guint k = 0; k < 16; k++)
      post[k] = (k == st[0] || k == st[1]) ? 1.0f : 0.0f;
    vp_state_track_append (t, st, post, i % 3 == 0);
  }
  tsv = to_string (write_states, t, p);
  g_assert_nonnull (strstr (tsv, "frame\ttime\tstate.upper\tstate.lower\tlabel.upper\tlabel.lower\tsilent\tp0"));
  back = vp_state_track_read_tsv (tsv, p, "t.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_state_track_n_frames (back), ==, 40);
  g_assert_false (back->has_posteriors);
  for (guint i = 0; i < 40; i++) {
    g_assert_cmpuint (vp_state_track_states (back, i)[0], ==, vp_state_track_states (t, i)[0]);
    g_assert_cmpuint (vp_state_track_states (back, i)[1], ==, vp_state_track_states (t, i)[1]);
    g_assert_cmpuint (g_array_index (back->silent, guint8, i), ==, i % 3 == 0);
  }
  /* written again without posteriors, it reads back the same */
  tsv2 = to_string (write_states, back, p);
  g_clear_pointer (&back, vp_state_track_free);
  back = vp_state_track_read_tsv (tsv2, p, "t2.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_state_track_n_frames (back), ==, 40);
}

/* A state track of two parts with every guide column: rows[k] ("frame
 * \tstate.upper\tstate.lower\tdecoded.upper\tdecoded.lower") each followed
 * by G copies of vals[k]. */
static gchar *
guide_tsv (guint G, const char *const *rows, const char *const *vals)
{
  GString *s = g_string_new ("frame\tstate.upper\tstate.lower\tdecoded.upper\tdecoded.lower");

  for (guint a = 0; a < G; a++)
    g_string_append_printf (s, "\tg%u", a);
  for (guint k = 0; rows[k] != NULL; k++) {
    g_string_append_printf (s, "\n%s", rows[k]);
    for (guint a = 0; a < G; a++)
      g_string_append_printf (s, "\t%s", vals[k]);
  }
  g_string_append (s, "\n");
  return g_string_free (s, FALSE);
}

/* The guide in the state track: written (decoded states, g<k>), read back
 * exactly; a part whose state was edited is keyed to its new state's mean
 * coefficients (NaN without a puppet that fits), the other parts and frames
 * keep their guide; rows left out (also after an edited row) have none; frames the file leaves out, a run table, or a file with only
 * some of the g columns have none. */
static void
test_state_tsv_guide (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (2);
  guint G = vp_puppet_part_dim (&p->parts[0]) + vp_puppet_part_dim (&p->parts[1]);
  g_autoptr (VpStateTrack) t = vp_state_track_new (30000, 1001, 2, 16, FALSE);
  g_autoptr (VpStateTrack) back = NULL;
  g_autoptr (GError) error = NULL;
  g_autofree gchar *tsv = NULL;
  g_autofree float *g = g_new (float, G), *got = g_new (float, G);
  GString *edited = g_string_new (NULL);
  g_auto (GStrv) lines = NULL;

  vp_state_track_set_guide_dims (t, G);
  for (guint i = 0; i < 20; i++) {
    guint32 st[2] = { i % 8, 8 + (i / 5) % 8 };

    for (guint a = 0; a < G; a++)
      g[a] = (float) (sin (0.37 * i + a) / 3.0);
    if (i == 7)
      g[1] = NAN;   /* a frame with one value missing */
    vp_state_track_append_guided (t, st, NULL, g, NULL, 0);
  }
  tsv = to_string (write_states, t, p);
  g_assert_nonnull (strstr (tsv, "\tdecoded.upper\tdecoded.lower\tg0\t"));
  back = vp_state_track_read_tsv (tsv, p, "g.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (back->n_guide, ==, G);
  for (guint i = 0; i < 20; i++) {
    const float *orig = &g_array_index (t->guide, float, (gsize) i * G);

    g_assert_true (vp_state_track_guide (back, p, i, got));
    for (guint a = 0; a < G; a++)
      if (isnan (orig[a]))
        g_assert_true (isnan (got[a]));
      else
        g_assert_cmpfloat (got[a], ==, orig[a]);   /* the float reads back exactly */
  }
  /* edit the upper state of frame 5: only that part of that frame changes */
  lines = g_strsplit (tsv, "\n", -1);
  for (guint l = 0; lines[l] != NULL; l++) {
    if (g_str_has_prefix (lines[l], "5\t")) {
      g_auto (GStrv) f = g_strsplit (lines[l], "\t", -1);

      g_free (f[2]);
      f[2] = g_strdup ("3");   /* was 5 */
      g_free (lines[l]);
      lines[l] = g_strjoinv ("\t", f);
    }
    g_string_append_printf (edited, "%s%s", lines[l], lines[l + 1] ? "\n" : "");
  }
  g_clear_pointer (&back, vp_state_track_free);
  back = vp_state_track_read_tsv (edited->str, p, "e.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_state_track_states (back, 5)[0], ==, 3);
  for (guint i = 0; i < 20; i++) {
    const float *orig = &g_array_index (t->guide, float, (gsize) i * G);
    guint du = vp_puppet_part_dim (&p->parts[0]);

    g_assert_true (vp_state_track_guide (back, p, i, got));
    for (guint a = 0; a < G; a++) {
      float want = i == 5 && a < du ? (float) p->parts[0].face[3].mean[a] : orig[a];

      if (isnan (want))
        g_assert_true (isnan (got[a]));
      else
        g_assert_cmpfloat (got[a], ==, want);
    }
    /* without the puppet an edited frame has no target */
    g_assert_true (vp_state_track_guide (back, NULL, i, got));
    g_assert_cmpint (isnan (got[0]), ==, i == 5);
    g_assert_cmpint (isnan (got[G - 1]), ==, i == 5);
  }
  /* rows left out: states repeat, guides do not */
  g_clear_pointer (&back, vp_state_track_free);
  {
    static const char *const rows[] = { "0\t0\t8\t0\t8", "3\t1\t9\t1\t9", NULL };
    static const char *const vals[] = { "0.5", "-" };
    g_autofree gchar *tsv2 = guide_tsv (G, rows, vals);

    back = vp_state_track_read_tsv (tsv2, p, "gap.tsv", &error);
    g_assert_no_error (error);
    g_assert_cmpuint (vp_state_track_n_frames (back), ==, 4);
    g_assert_true (vp_state_track_guide (back, p, 0, got));
    g_assert_cmpfloat (got[0], ==, 0.5f);
    g_assert_true (vp_state_track_guide (back, p, 1, got));
    g_assert_true (isnan (got[0]));   /* left out */
    g_assert_true (vp_state_track_guide (back, p, 3, got));
    g_assert_true (isnan (got[G - 1]));   /* "-" */
  }
  /* rows left out after an edited row repeat its states but are no keys */
  g_clear_pointer (&back, vp_state_track_free);
  {
    static const char *const rows[] = { "0\t2\t8\t0\t8" /* upper edited 0 → 2 */, "3\t1\t9\t1\t9", NULL };
    static const char *const vals[] = { "0.25", "0.5" };
    g_autofree gchar *tsv2 = guide_tsv (G, rows, vals);
    guint du = vp_puppet_part_dim (&p->parts[0]);

    back = vp_state_track_read_tsv (tsv2, p, "gap2.tsv", &error);
    g_assert_no_error (error);
    g_assert_true (vp_state_track_guide (back, p, 0, got));
    for (guint a = 0; a < G; a++)
      g_assert_cmpfloat (got[a], ==, a < du ? (float) p->parts[0].face[2].mean[a] : 0.25f);
    for (guint k = 1; k <= 2; k++) {
      g_assert_cmpuint (vp_state_track_states (back, k)[0], ==, 2);
      g_assert_true (vp_state_track_guide (back, p, k, got));
      for (guint a = 0; a < G; a++)
        g_assert_true (isnan (got[a]));
    }
  }
  /* a puppet whose parts do not make the track's guide cannot key: NaN */
  {
    g_autoptr (VpPuppet) one = vp_puppet_new_builtin (1);

    g_assert_true (vp_state_track_guide (back, one, 0, got));
    g_assert_true (isnan (got[0]) && isnan (got[G - 1]));
    g_assert_true (vp_state_track_guide (back, one, 3, got));
    g_assert_cmpfloat (got[0], ==, 0.5f);   /* unedited frames keep their guide */
  }
  /* a run table, or only part of the g columns: no guide */
  g_clear_pointer (&back, vp_state_track_free);
  back = vp_state_track_read_tsv ("start\tend\tstate.upper\tstate.lower\n0\t1\t0\t8\n", p, "r.tsv",
      &error);
  g_assert_no_error (error);
  g_assert_false (vp_state_track_guide (back, p, 0, got));
  g_clear_pointer (&back, vp_state_track_free);
  back = vp_state_track_read_tsv ("frame\tstate.upper\tstate.lower\tdecoded.upper\tdecoded.lower\tg0\n"
      "0\t0\t8\t0\t8\t0.5\n", p, "p.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (back->n_guide, ==, G > 1 ? 0 : G);
  /* a guide value that is not a number is an error naming the line */
  g_clear_pointer (&back, vp_state_track_free);
  {
    GString *s3 = g_string_new ("frame\tstate.upper\tstate.lower\tdecoded.upper\tdecoded.lower");

    for (guint a = 0; a < G; a++)
      g_string_append_printf (s3, "\tg%u", a);
    g_string_append (s3, "\n0\t0\t8\t0\t8\tbanana");
    for (guint a = 1; a < G; a++)
      g_string_append (s3, "\t0");
    g_string_append (s3, "\n");
    g_assert_null (vp_state_track_read_tsv (s3->str, p, "bad.tsv", &error));
    g_assert_nonnull (strstr (error->message, "bad.tsv:2"));
    g_string_free (s3, TRUE);
  }
  g_string_free (edited, TRUE);
}

/* vp_state_track_read_tsv refuses text with an error whose message contains want. */
static void
assert_tsv_error (const gchar *text, const VpPuppet *p, const gchar *name, const gchar *want)
{
  g_autoptr (GError) error = NULL;
  VpStateTrack *t = vp_state_track_read_tsv (text, p, name, &error);

  g_assert_null (t);
  g_assert_nonnull (error);
  if (strstr (error->message, want) == NULL)
    g_error ("'%s' does not say '%s'", error->message, want);
}

static void
test_state_tsv_edits (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (VpStateTrack) t = NULL;
  g_autoptr (GError) error = NULL;

  /* labels, gaps filled with the previous state, unsorted rows */
  t = vp_state_track_read_tsv ("# comment\nframe\tstate\n4\topen\n0\tclosed\n2\t3\n", p, "e.tsv",
      &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_state_track_n_frames (t), ==, 5);
  g_assert_cmpuint (vp_state_track_states (t, 0)[0], ==, 0);
  g_assert_cmpuint (vp_state_track_states (t, 1)[0], ==, 0);
  g_assert_cmpuint (vp_state_track_states (t, 2)[0], ==, 3);
  g_assert_cmpuint (vp_state_track_states (t, 3)[0], ==, 3);
  g_assert_cmpuint (vp_state_track_states (t, 4)[0], ==, 2);
  g_clear_pointer (&t, vp_state_track_free);

  /* the run form: 1 s at 30000/1001 fps = 30 frames */
  t = vp_state_track_read_tsv ("start\tend\tstate\n0\t0.5\tclosed\n0.5\t1.0\tface:2\n", p,
      "runs.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_state_track_n_frames (t), ==, 30);
  g_assert_cmpuint (vp_state_track_states (t, 14)[0], ==, 0);
  g_assert_cmpuint (vp_state_track_states (t, 15)[0], ==, 2);
  g_assert_cmpuint (vp_state_track_states (t, 29)[0], ==, 2);
  g_clear_pointer (&t, vp_state_track_free);

  /* errors name the file and line */
  assert_tsv_error ("frame\tstate\n0\t1\n1\tnosuchstate\n", p, "bad.tsv", "bad.tsv:3");
  assert_tsv_error ("frame\tstate\n0\t99\n", p, "bad.tsv", "outside");
  assert_tsv_error ("frame\tlabel\n0\topen\n", p, "bad.tsv", "'state'");
  assert_tsv_error ("start\tend\tstate\n1\t0.5\t0\n", p, "bad.tsv", "start < end");
  assert_tsv_error ("", p, "empty.tsv", "empty.tsv");
  /* a typo must not make a track of years: more than 24 hours is an error
   * (a day at 30000/1001 fps is 2 589 410.6 frames: frame 2 589 409 is the last) */
  assert_tsv_error ("start\tend\tstate\n0\t1e9\t0\n", p, "long.tsv", "24 hours");
  assert_tsv_error ("frame\tstate\n2000000000\t1\n", p, "long.tsv", "long.tsv: the track would be");
  assert_tsv_error ("frame\tstate\n2589410\t1\n", p, "day.tsv", "24 hours");
  t = vp_state_track_read_tsv ("frame\tstate\n2589409\t1\n", p, "day.tsv", &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_state_track_n_frames (t), ==, 2589410);
}

/* ---- trajectories -------------------------------------------------------- */

static VpFaceTrack *
make_track (const VpPuppet *p, guint n)
{
  VpFaceTrack *t = vp_face_track_new (30000, 1001, "ibug68", p->n_points, p->point_ids);
  g_autofree float *pts = g_new (float, 2 * p->n_points);

  for (guint i = 0; i < n; i++) {
    VpFaceTrackFrame f = { .index = i, .time = i * 1001.0 / 30000, .flags = i == 3 ? 0 : 3,
                           .confidence = 0.5f, .pose = { 100.0f + i, 50.0f, 40.0f, 0.1f } };

    for (guint k = 0; k < 2 * p->n_points; k++)
      pts[k] = (float) (p->mean_face[k] + 0.01 * sin (i + k));
    vp_face_track_append (t, &f, pts);
  }
  return t;
}

static void
test_csv_roundtrip (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (VpFaceTrack) t = make_track (p, 10);
  g_autoptr (VpFaceTrack) back = NULL;
  g_autoptr (GError) error = NULL;
  g_autofree gchar *csv = to_string (write_csv, t, NULL);

  g_assert_true (g_str_has_prefix (csv, "frame,time,found,confidence,tx,ty,scale,rotation,x0,y0,x1,y1"));
  back = vp_face_track_read_csv (csv, "t.csv", 0, 1, &error);
  g_assert_no_error (error);
  g_assert_cmpstr (back->layout, ==, "ibug68");
  g_assert_cmpint (back->fps_n, ==, 30000);
  g_assert_cmpint (back->fps_d, ==, 1001);
  g_assert_cmpuint (vp_face_track_n_frames (back), ==, 10);
  for (guint i = 0; i < 10; i++) {
    const VpFaceTrackFrame *a = vp_face_track_frame (t, i), *b = vp_face_track_frame (back, i);

    g_assert_cmpuint (b->flags & 1, ==, a->flags & 1);
    for (guint k = 0; k < 4; k++)
      g_assert_cmpfloat_with_epsilon (b->pose[k], a->pose[k], 1e-5);
    for (guint k = 0; k < 2 * p->n_points; k++)
      g_assert_cmpfloat_with_epsilon (vp_face_track_points (back, i)[k],
          vp_face_track_points (t, i)[k], 2e-6);
  }
  /* the expression reader takes a frame of it */
  {
    g_autofree float *pts = g_new (float, 2 * p->n_points);

    g_assert_true (vp_trajectory_csv_read_frame (csv, "t.csv", 7, p->point_ids, p->n_points, pts, &error));
    g_assert_cmpfloat_with_epsilon (pts[5], vp_face_track_points (t, 7)[5], 2e-6);
    g_assert_false (vp_trajectory_csv_read_frame (csv, "t.csv", 70, p->point_ids, p->n_points, pts, &error));
    g_assert_nonnull (strstr (error->message, "no frame 70"));
    g_clear_error (&error);
  }
  /* a subset layout is recognised */
  {
    g_autoptr (VpFaceTrack) m = vp_face_track_read_csv ("x48,y48,x49,y49,x50,y50,x51,y51,x52,y52,"
        "x53,y53,x54,y54,x55,y55,x56,y56,x57,y57,x58,y58,x59,y59,x60,y60,x61,y61,x62,y62,x63,y63,"
        "x64,y64,x65,y65,x66,y66,x67,y67\n" "1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,"
        "1,1,1,1,1,1,1,1,1,1,1,1\n", "m.csv", 25, 1, &error);

    g_assert_no_error (error);
    g_assert_cmpstr (m->layout, ==, "mouth");
    g_assert_cmpuint (m->n_points, ==, 20);
  }
  g_assert_null (vp_face_track_read_csv ("frame,time\n0,0\n", "n.csv", 0, 1, &error));
  g_assert_nonnull (strstr (error->message, "no landmark columns"));
}

static void
test_image_coords (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (VpFaceTrack) t = make_track (p, 2);
  VpTrackWriteOptions o;
  float xy[136];
  const float *n = vp_face_track_points (t, 1);
  double c = cos (0.1), s = sin (0.1);

  vp_track_write_options_init (&o);
  o.coords = VP_COORDS_IMAGE;
  vp_face_track_get_coords (t, 1, &o, xy);
  g_assert_cmpfloat_with_epsilon (xy[0], 101 + 40 * (c * n[0] - s * n[1]), 1e-3);
  g_assert_cmpfloat_with_epsilon (xy[1], 50 + 40 * (s * n[0] + c * n[1]), 1e-3);
  /* identity pose: placed */
  {
    VpFaceTrackFrame *f = &g_array_index (t->frames, VpFaceTrackFrame, 0);

    f->pose[0] = f->pose[1] = f->pose[3] = 0;
    f->pose[2] = 1;
    o.place_x = 320;
    o.place_y = 240;
    o.place_scale = 96;
    vp_face_track_get_coords (t, 0, &o, xy);
    g_assert_cmpfloat_with_epsilon (xy[2], 320 + 96 * vp_face_track_points (t, 0)[2], 1e-3);
  }
  {
    g_autofree gchar *json = to_string (write_json, t, &o);

    g_assert_nonnull (strstr (json, "\"coordinates\": \"image\""));
    g_assert_nonnull (strstr (json, "\"format\": \"voicepuppet-trajectory\""));
  }
}

/* ---- expressions --------------------------------------------------------- */

static void
test_expression (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (VpFaceTrack) t = vp_face_track_new (30, 1, "ibug68", 68, NULL);
  g_autofree float *delta = g_new (float, 136), *proj = g_new (float, 136), *pts = g_new (float, 136);
  const double *coeffs[1] = { p->parts[0].face[3].mean };
  VpFaceTrackFrame f = { 0 };
  double off = 0;

  g_assert_true (vp_expression_from_state (p, 3, delta));
  g_assert_false (vp_expression_from_state (p, 8, delta));
  vp_puppet_points (p, coeffs, 1.0, pts);
  for (guint k = 0; k < 136; k++)
    g_assert_cmpfloat_with_epsilon (delta[k], pts[k] - p->mean_face[k], 1e-6);
  /* a state's expression lies in the face space: projecting keeps it */
  vp_expression_from_points (p, pts, TRUE, proj);
  for (guint k = 0; k < 136; k++)
    g_assert_cmpfloat_with_epsilon (proj[k], delta[k], 1e-5);
  /* a nose moved sideways is outside it (no mode moves the nose): projection drops it */
  for (guint k = 0; k < 136; k++)
    pts[k] = (float) p->mean_face[k];
  pts[2 * 30] += 0.2f;
  vp_expression_from_points (p, pts, TRUE, proj);
  for (guint k = 0; k < 136; k++)
    off = MAX (off, fabs (proj[k]));
  g_assert_cmpfloat (off, <, 1e-6);
  vp_expression_from_points (p, pts, FALSE, proj);
  g_assert_cmpfloat_with_epsilon (proj[60], 0.2, 1e-6);

  /* added with a weight to every frame */
  for (guint k = 0; k < 136; k++)
    pts[k] = (float) p->mean_face[k];
  vp_face_track_append (t, &f, pts);
  vp_face_track_append (t, &f, pts);
  vp_face_track_add_expression (t, delta, 0.5);
  for (guint k = 0; k < 136; k++)
    g_assert_cmpfloat_with_epsilon (vp_face_track_points (t, 1)[k], p->mean_face[k] + 0.5 * delta[k], 1e-6);
}

/* ---- voice fit ----------------------------------------------------------- */

static void
test_voice_fit (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (1);
  g_autoptr (GError) error = NULL;
  const guint T = 400, V = 5, E = 3;
  g_autofree float *x = g_new (float, T * V);
  VpMouthMeasure m[8];
  VpMouthShape s[8];
  guint most_open = 0, least_open = 0;
  gint32 idx = -1;
  double thr = 0;
  GRand *r = g_rand_new_with_seed (7);

  for (guint t = 0; t < T; t++)
    for (guint d = 0; d < V; d++)
      x[t * V + d] = (float) (d == E ? (t % 4 == 0 ? -10 : g_rand_double_range (r, -3, 0))
          : g_rand_double_range (r, -1, 1) + d);
  g_rand_free (r);
  g_assert_true (vp_puppet_fit_voice_by_energy (p, x, T, V, "bands", E, &error));
  g_assert_no_error (error);
  g_assert_cmpuint (p->voice_dims, ==, V);
  g_assert_cmpstr (p->voice_kinds, ==, "bands");
  g_assert_true (g_variant_lookup (p->voice_config, "energy-index", "i", &idx));
  g_assert_cmpint (idx, ==, E);
  g_assert_true (g_variant_lookup (p->voice_config, "silence-threshold", "d", &thr));
  vp_puppet_state_shapes (p, NULL, m, s);
  for (guint j = 0; j < 8; j++) {
    if (m[j].opening + 0.5 * MAX (m[j].jaw, 0) > m[most_open].opening + 0.5 * MAX (m[most_open].jaw, 0))
      most_open = j;
    if (m[j].opening < m[least_open].opening)
      least_open = j;
  }
  /* the loudest frames train the most open state, the quietest the closed one */
  g_assert_cmpfloat (p->parts[0].voice[most_open].mean[E], >, p->parts[0].voice[least_open].mean[E]);
  g_assert_cmpfloat (p->parts[0].voice[least_open].mean[E], <, 0);
  /* silence from the same rule as vpviterbi's */
  {
    float quiet[5] = { 0, 1, 2, -10, 4 }, loud[5] = { 0, 1, 2, 0, 4 };

    g_assert_cmpuint (vp_puppet_frame_silent (p, quiet), ==, 1);
    g_assert_cmpuint (vp_puppet_frame_silent (p, loud), ==, 0);
  }
  /* too few frames */
  g_assert_false (vp_puppet_fit_voice_by_energy (p, x, 10, V, "bands", E, &error));
  g_assert_nonnull (strstr (error->message, "too few"));
  g_clear_error (&error);
  g_assert_false (vp_puppet_fit_voice_by_energy (p, x, T, V, "bands", V, &error));
  {
    g_autoptr (VpPuppet) b = vp_puppet_new_builtin (1);
    float f[8] = { 0 };

    g_assert_cmpuint (vp_puppet_frame_silent (b, f), ==, 2);
    g_assert_cmpint (vp_puppet_energy_index (b), ==, -1);
    /* no energy-index recorded (puppets trained before vptrain stored it): found from the kinds */
    g_free (b->voice_kinds);
    b->voice_kinds = g_strdup ("lpc-cepstra,bands");
    g_assert_cmpint (vp_puppet_energy_index (b), ==, -1);   /* 18 + 4 ≠ 8 dimensions */
    b->voice_dims = 22;
    g_assert_cmpint (vp_puppet_energy_index (b), ==, 20);
    b->voice_dims = 8;
  }
}

static void
test_labels (void)
{
  g_autoptr (VpPuppet) p = vp_puppet_new_builtin (2);

  g_assert_cmpstr (vp_puppet_state_label (p, 0), ==, "neutral");
  g_assert_cmpstr (vp_puppet_state_label (p, 8), ==, "closed");
  g_assert_null (vp_puppet_state_label (p, 16));
  g_assert_cmpint (vp_puppet_state_part (p, 9), ==, 1);
  g_assert_cmpint (vp_puppet_state_part (p, 16), ==, -1);
}

/* ---- blendshapes ---------------------------------------------------------- */

/* The iBUG mean face, with point displacements in inter-ocular distances. */
typedef struct {
  float p[136];
  double iod;
} BsFace;

static void
bs_neutral (BsFace *f)
{
  const double *m = vp_layout_ibug68_mean ();
  double lx, ly, rx, ry;

  for (guint i = 0; i < 136; i++)
    f->p[i] = (float) m[i];
  /* between the midpoints of the eyes' corners */
  rx = (m[2 * 36] + m[2 * 39]) / 2;
  ry = (m[2 * 36 + 1] + m[2 * 39 + 1]) / 2;
  lx = (m[2 * 42] + m[2 * 45]) / 2;
  ly = (m[2 * 42 + 1] + m[2 * 45 + 1]) / 2;
  f->iod = hypot (lx - rx, ly - ry);
}

static void
bs_move (BsFace *f, guint id, double dx, double dy)
{
  f->p[2 * id] += (float) (dx * f->iod);
  f->p[2 * id + 1] += (float) (dy * f->iod);
}

static double
bs_weight (const float *w, const gchar *name)
{
  gint k = vp_blendshape_index (name);

  g_assert_cmpint (k, >=, 0);
  return w[k];
}

/* Every weight below 'small' but those named (NULL-terminated). */
static void
bs_assert_only (const float *w, double small, ...)
{
  va_list ap;
  const gchar *name;
  gboolean named[VP_N_BLENDSHAPES] = { FALSE };

  va_start (ap, small);
  while ((name = va_arg (ap, const gchar *)) != NULL)
    named[vp_blendshape_index (name)] = TRUE;
  va_end (ap);
  for (guint k = 0; k < VP_N_BLENDSHAPES; k++)
    if (!named[k] && w[k] >= small)
      g_error ("%s = %g, expected below %g", vp_blendshape_name (k), w[k], small);
}

static void
test_blendshapes (void)
{
  guint ids[68];
  BsFace n, f;
  float w[VP_N_BLENDSHAPES];
  g_autoptr (VpBlendRef) ref = NULL;
  g_autoptr (GError) err = NULL;
  GHashTable *seen = g_hash_table_new (g_str_hash, g_str_equal);

  /* 52 distinct names, ARKit's spelling */
  for (guint k = 0; k < VP_N_BLENDSHAPES; k++) {
    g_assert_nonnull (vp_blendshape_name (k));
    g_assert_false (g_hash_table_contains (seen, vp_blendshape_name (k)));
    g_hash_table_add (seen, (gpointer) vp_blendshape_name (k));
    g_assert_cmpint (vp_blendshape_index (vp_blendshape_name (k)), ==, k);
  }
  g_hash_table_unref (seen);
  g_assert_null (vp_blendshape_name (VP_N_BLENDSHAPES));
  g_assert_cmpint (vp_blendshape_index ("jawOpen"), >=, 0);
  g_assert_cmpint (vp_blendshape_index ("mouthSmileLeft"), >=, 0);
  g_assert_cmpint (vp_blendshape_index ("tongueOut"), >=, 0);
  g_assert_cmpint (vp_blendshape_index ("JawOpen"), ==, -1);

  for (guint i = 0; i < 68; i++)
    ids[i] = i;
  bs_neutral (&n);
  ref = vp_blend_ref_new (ids, 68, n.p, 1, &err);
  g_assert_no_error (err);

  /* the neutral face: nothing */
  g_assert_true (vp_blendshapes (ref, n.p, w));
  bs_assert_only (w, 1e-5, NULL);

  /* the jaw drops 0.3 (the chin most, the lower lip and the corners with it) */
  f = n;
  for (guint i = 3; i <= 13; i++)
    bs_move (&f, i, 0, 0.30 * exp (-pow ((i - 8) / 3.0, 2)));
  for (guint i = 55; i <= 59; i++)
    bs_move (&f, i, 0, 0.22);
  for (guint i = 65; i <= 67; i++)
    bs_move (&f, i, 0, 0.22);
  bs_move (&f, 48, 0, 0.08);
  bs_move (&f, 54, 0, 0.08);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (bs_weight (w, "jawOpen"), >, 0.95);
  bs_assert_only (w, 0.15, "jawOpen", "mouthClose", NULL);
  /* half of it: half the weight */
  f = n;
  bs_move (&f, 8, 0, 0.15);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (fabs (bs_weight (w, "jawOpen") - 0.5), <, 0.01);
  /* the jaw down with the lips kept together: mouthClose */
  g_assert_cmpfloat (bs_weight (w, "mouthClose"), >, 0.45);

  /* the subject's left eye (42–47, image right) closes: eyeBlinkLeft only */
  f = n;
  bs_move (&f, 43, 0, (n.p[2 * 47 + 1] - n.p[2 * 43 + 1]) / n.iod);
  bs_move (&f, 44, 0, (n.p[2 * 46 + 1] - n.p[2 * 44 + 1]) / n.iod);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (bs_weight (w, "eyeBlinkLeft"), >, 0.99);
  bs_assert_only (w, 1e-5, "eyeBlinkLeft", NULL);
  /* the right eye's aperture a fifth larger: eyeWide 0.2 / 0.4 */
  f = n;
  bs_move (&f, 37, 0, -0.2 * (n.p[2 * 41 + 1] - n.p[2 * 37 + 1]) / n.iod);
  bs_move (&f, 38, 0, -0.2 * (n.p[2 * 40 + 1] - n.p[2 * 38 + 1]) / n.iod);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (fabs (bs_weight (w, "eyeWideRight") - 0.5), <, 0.01);
  bs_assert_only (w, 1e-5, "eyeWideRight", NULL);

  /* the subject's left mouth corner (54) lifts: a one-sided smile */
  f = n;
  bs_move (&f, 54, 0, -0.06);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (bs_weight (w, "mouthSmileLeft"), >, 0.95);
  bs_assert_only (w, 0.05, "mouthSmileLeft", NULL);
  /* the right corner (48) drops: a frown */
  f = n;
  bs_move (&f, 48, 0, 0.03);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (fabs (bs_weight (w, "mouthFrownRight") - 0.5), <, 0.02);
  bs_assert_only (w, 0.05, "mouthFrownRight", NULL);
  /* both corners out: stretch */
  f = n;
  bs_move (&f, 48, -0.08, 0);
  bs_move (&f, 54, 0.08, 0);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (bs_weight (w, "mouthStretchLeft"), >, 0.95);
  g_assert_cmpfloat (bs_weight (w, "mouthStretchRight"), >, 0.95);
  bs_assert_only (w, 0.05, "mouthStretchLeft", "mouthStretchRight", NULL);

  /* corners in by a quarter of the mouth's width: a pucker; with the lips
   * apart: a funnel */
  {
    double half = (n.p[2 * 54] - n.p[2 * 48]) / n.iod / 2;

    f = n;
    bs_move (&f, 48, 0.25 * half, 0);
    bs_move (&f, 54, -0.25 * half, 0);
    g_assert_true (vp_blendshapes (ref, f.p, w));
    g_assert_cmpfloat (bs_weight (w, "mouthPucker"), >, 0.95);
    g_assert_cmpfloat (bs_weight (w, "mouthFunnel"), <, 0.01);
    for (guint i = 65; i <= 67; i++)
      bs_move (&f, i, 0, 0.15);
    g_assert_true (vp_blendshapes (ref, f.p, w));
    g_assert_cmpfloat (bs_weight (w, "mouthFunnel"), >, 0.95);
    g_assert_cmpfloat (bs_weight (w, "mouthPucker"), <, 0.01);
  }

  /* brows up 0.12: inner and outer raises, nothing down */
  f = n;
  for (guint i = 17; i <= 26; i++)
    bs_move (&f, i, 0, -0.12);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (bs_weight (w, "browInnerUp"), >, 0.99);
  g_assert_cmpfloat (bs_weight (w, "browOuterUpLeft"), >, 0.99);
  g_assert_cmpfloat (bs_weight (w, "browOuterUpRight"), >, 0.99);
  bs_assert_only (w, 1e-5, "browInnerUp", "browOuterUpLeft", "browOuterUpRight", NULL);
  /* the subject's right brow lowered */
  f = n;
  for (guint i = 17; i <= 21; i++)
    bs_move (&f, i, 0, 0.06);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (bs_weight (w, "browDownRight"), >, 0.99);
  g_assert_cmpfloat (bs_weight (w, "browDownLeft"), <, 1e-5);

  /* the mouth and the chin moved to the subject's left (image right) */
  f = n;
  for (guint i = 48; i <= 67; i++)
    bs_move (&f, i, 0.04, 0);
  g_assert_true (vp_blendshapes (ref, f.p, w));
  g_assert_cmpfloat (fabs (bs_weight (w, "mouthLeft") - 0.5), <, 0.01);
  g_assert_cmpfloat (bs_weight (w, "mouthRight"), <, 1e-5);

  /* the head's roll, the face's size and place change nothing: the jaw-and-
   * smile face, turned 10 degrees, ×200 and moved (pixels), against the
   * reference of the normalised neutral face; and the other way round */
  {
    BsFace t = n;
    float w2[VP_N_BLENDSHAPES], moved[136];
    const double a = 10 * G_PI / 180, k = 200;
    g_autoptr (VpBlendRef) pix = NULL;

    bs_move (&t, 8, 0, 0.2);
    bs_move (&t, 54, 0.02, -0.04);
    g_assert_true (vp_blendshapes (ref, t.p, w));
    g_assert_cmpfloat (bs_weight (w, "jawOpen"), >, 0.5);
    g_assert_cmpfloat (bs_weight (w, "mouthSmileLeft"), >, 0.5);
    for (guint i = 0; i < 68; i++) {
      moved[2 * i] = (float) (k * (cos (a) * t.p[2 * i] - sin (a) * t.p[2 * i + 1]) + 320);
      moved[2 * i + 1] = (float) (k * (sin (a) * t.p[2 * i] + cos (a) * t.p[2 * i + 1]) + 240);
    }
    g_assert_true (vp_blendshapes (ref, moved, w2));
    for (guint j = 0; j < VP_N_BLENDSHAPES; j++)
      g_assert_cmpfloat (fabs (w[j] - w2[j]), <, 1e-4);
    for (guint i = 0; i < 68; i++) {
      moved[2 * i] = (float) (k * (cos (a) * n.p[2 * i] - sin (a) * n.p[2 * i + 1]) + 320);
      moved[2 * i + 1] = (float) (k * (sin (a) * n.p[2 * i] + cos (a) * n.p[2 * i + 1]) + 240);
    }
    pix = vp_blend_ref_new (ids, 68, moved, 1, &err);   /* a neutral face in pixels */
    g_assert_no_error (err);
    g_assert_true (vp_blendshapes (pix, t.p, w2));
    for (guint j = 0; j < VP_N_BLENDSHAPES; j++)
      g_assert_cmpfloat (fabs (w[j] - w2[j]), <, 1e-4);
  }

  /* mirrored with its labels kept (x → −x, no point swapped: an un-mirrored
   * selfie video) or with y up: upside down once the eye line is level, then
   * reflected: the same weights */
  {
    BsFace t = n, m = n, u = n;
    float w2[VP_N_BLENDSHAPES];

    bs_move (&t, 8, 0, 0.2);
    bs_move (&t, 54, 0.02, -0.04);
    bs_move (&t, 22, 0, -0.05);
    for (guint i = 0; i < 136; i += 2) {
      m.p[i] = -t.p[i];
      m.p[i + 1] = t.p[i + 1];
      u.p[i] = t.p[i];
      u.p[i + 1] = -t.p[i + 1];
    }
    g_assert_true (vp_blendshapes (ref, t.p, w));
    g_assert_true (vp_blendshapes (ref, m.p, w2));
    for (guint j = 0; j < VP_N_BLENDSHAPES; j++)
      g_assert_cmpfloat (fabs (w[j] - w2[j]), <, 1e-4);
    g_assert_true (vp_blendshapes (ref, u.p, w2));
    for (guint j = 0; j < VP_N_BLENDSHAPES; j++)
      g_assert_cmpfloat (fabs (w[j] - w2[j]), <, 1e-4);
  }

  /* a face that is not finite: FALSE, all zero */
  f = n;
  f.p[2 * 66 + 1] = NAN;
  g_assert_false (vp_blendshapes (ref, f.p, w));
  bs_assert_only (w, 1e-30, NULL);

  /* a layout without the mouth: refused */
  {
    g_autoptr (GError) e2 = NULL;

    g_assert_null (vp_blend_ref_new (ids, 48, n.p, 1, &e2));
    g_assert_error (e2, VP_ERROR, VP_ERROR_INVALID_ARG);
    g_assert_nonnull (strstr (e2->message, "point 48 is missing"));
  }
}

/* The reference from many faces: neutral = the median, the jaw and lips at
 * rest = the faces with the smallest lip gaps. */
static void
test_blendshapes_reference (void)
{
  guint ids[68];
  BsFace n, open;
  float faces[20 * 136], w[VP_N_BLENDSHAPES];
  g_autoptr (VpBlendRef) ref = NULL;
  g_autoptr (GError) err = NULL;

  for (guint i = 0; i < 68; i++)
    ids[i] = i;
  bs_neutral (&n);
  open = n;
  bs_move (&open, 8, 0, 0.15);
  for (guint i = 65; i <= 67; i++)
    bs_move (&open, i, 0, 0.10);
  /* 18 faces talking (jaw half open), 2 with the mouth shut, one lost */
  for (guint k = 0; k < 20; k++)
    memcpy (faces + 136 * k, k < 2 ? n.p : open.p, sizeof n.p);
  faces[136 * 5] = NAN;
  ref = vp_blend_ref_new (ids, 68, faces, 20, &err);
  g_assert_no_error (err);
  g_assert_true (vp_blendshapes (ref, open.p, w));
  g_assert_cmpfloat (fabs (bs_weight (w, "jawOpen") - 0.5), <, 0.01);
  g_assert_true (vp_blendshapes (ref, n.p, w));
  bs_assert_only (w, 1e-5, NULL);

  /* speech-like faces with the generator's jaw (the corners and the lower lip
   * follow the chin part of the way): 5 at rest, 10 with the lips shut over a
   * slightly open jaw (m, b, p), 85 talking. The rest reads nothing, no frame
   * reads a smile or a pulled-down lower lip the geometry does not have, and
   * the jaw reads its own drop. */
  {
    float set[100 * 136];
    g_autoptr (VpBlendRef) sp = NULL;

    for (guint k = 0; k < 100; k++) {
      BsFace f = n;
      double jaw = k < 5 ? 0.0 : k < 15 ? 0.05 : 0.05 + 0.6 * ((k * 37) % 85) / 85.0;
      double lips = k < 15 ? -0.22 * jaw : 0.0;   /* shut lips: the inner lips do not part */

      for (guint i = 3; i <= 13; i++)
        bs_move (&f, i, 0, jaw * 0.30 * exp (-pow ((i - 8) / 3.0, 2)));
      for (guint i = 55; i <= 59; i++)
        bs_move (&f, i, 0, jaw * 0.22);
      for (guint i = 65; i <= 67; i++)
        bs_move (&f, i, 0, jaw * 0.22 + lips);
      bs_move (&f, 48, 0, jaw * 0.08);
      bs_move (&f, 54, 0, jaw * 0.08);
      memcpy (set + 136 * k, f.p, sizeof f.p);
    }
    sp = vp_blend_ref_new (ids, 68, set, 100, &err);
    g_assert_no_error (err);
    for (guint k = 0; k < 100; k++) {
      g_assert_true (vp_blendshapes (sp, set + 136 * k, w));
      bs_assert_only (w, 0.02, "jawOpen", "mouthClose", NULL);
      if (k < 5)
        bs_assert_only (w, 1e-4, NULL);
    }
  }
  /* a face whose points collapse (a tracker's 0, 0 for a failed detection) in
   * the set: left out, not a crash or NaN; measured alone: not usable */
  {
    float set[20 * 136];
    g_autoptr (VpBlendRef) sp = NULL;

    for (guint k = 0; k < 20; k++)
      memcpy (set + 136 * k, k < 2 ? n.p : open.p, sizeof n.p);
    memset (set, 0, sizeof (float) * 136);
    sp = vp_blend_ref_new (ids, 68, set, 20, &err);
    g_assert_no_error (err);
    g_assert_true (vp_blendshapes (sp, open.p, w));
    for (guint k = 0; k < VP_N_BLENDSHAPES; k++)
      g_assert_true (isfinite (w[k]) && w[k] >= 0 && w[k] <= 1);
    g_assert_false (vp_blendshapes (sp, set, w));
    bs_assert_only (w, 1e-30, NULL);
    /* and they do not move the neutral face: 8 of 20 collapsed (zeros, or
     * only the eyes' corners where they belong) give the weights of the 12 */
    {
      float clean[12 * 136], w2[VP_N_BLENDSHAPES];
      g_autoptr (VpBlendRef) sc = NULL, sz = NULL;

      for (guint k = 0; k < 20; k++)
        memcpy (set + 136 * k, k < 3 ? n.p : open.p, sizeof n.p);
      for (guint k = 0; k < 12; k++)
        memcpy (clean + 136 * k, set + 136 * (k < 2 ? k : k + 8), sizeof n.p);
      for (guint k = 2; k < 10; k++) {
        if (k % 2)
          memset (set + 136 * k, 0, sizeof n.p);
        else
          for (guint i = 17; i < 68; i++)
            if (i != 36 && i != 39 && i != 42 && i != 45)
              set[136 * k + 2 * i] = set[136 * k + 2 * i + 1] = 0;
      }
      sc = vp_blend_ref_new (ids, 68, clean, 12, &err);
      g_assert_no_error (err);
      sz = vp_blend_ref_new (ids, 68, set, 20, &err);
      g_assert_no_error (err);
      g_assert_true (vp_blendshapes (sc, open.p, w));
      g_assert_true (vp_blendshapes (sz, open.p, w2));
      for (guint j = 0; j < VP_N_BLENDSHAPES; j++)
        g_assert_cmpfloat (fabs (w[j] - w2[j]), <, 1e-6);
    }
    /* nothing but collapsed faces: an error */
    memset (set, 0, sizeof set);
    g_assert_null (vp_blend_ref_new (ids, 68, set, 20, &err));
    g_assert_error (err, VP_ERROR, VP_ERROR_INVALID_ARG);
    g_clear_error (&err);
  }
  /* an asymmetric neutral face (the lower lip lower on one side) weighs
   * nothing against itself */
  {
    BsFace a = n;
    g_autoptr (VpBlendRef) sp = NULL;

    bs_move (&a, 58, 0, 0.01);
    bs_move (&a, 48, 0, -0.01);
    sp = vp_blend_ref_new (ids, 68, a.p, 1, &err);
    g_assert_no_error (err);
    g_assert_true (vp_blendshapes (sp, a.p, w));
    bs_assert_only (w, 1e-5, NULL);
  }

  /* the CSV: frame, time, found and the 52 names; a lost frame is all zero */
  {
    g_autoptr (VpFaceTrack) t = vp_face_track_new (30, 1, "ibug68", 68, ids);
    VpFaceTrackFrame fr = { 0, 0.0, 1, 1.0f, { 0, 0, 1, 0 } };
    char *buf = NULL;
    size_t len = 0;
    FILE *out = open_memstream (&buf, &len);
    g_auto (GStrv) lines = NULL, head = NULL, row = NULL;

    vp_face_track_append (t, &fr, open.p);
    fr.index = 1;
    fr.time = 1.0 / 30;
    fr.flags = 0;
    vp_face_track_append (t, &fr, open.p);
    g_assert_true (vp_face_track_write_blendshapes_csv (t, ref, out, NULL));
    fclose (out);
    lines = g_strsplit (buf, "\n", -1);
    free (buf);
    g_assert_cmpuint (g_strv_length (lines), ==, 4);   /* header, 2 rows, "" */
    head = g_strsplit (lines[0], ",", -1);
    g_assert_cmpuint (g_strv_length (head), ==, 3 + VP_N_BLENDSHAPES);
    g_assert_cmpstr (head[0], ==, "frame");
    g_assert_cmpstr (head[2], ==, "found");
    g_assert_cmpstr (head[3 + vp_blendshape_index ("jawOpen")], ==, "jawOpen");
    row = g_strsplit (lines[1], ",", -1);
    g_assert_cmpstr (row[2], ==, "1");
    g_assert_cmpfloat (fabs (g_ascii_strtod (row[3 + vp_blendshape_index ("jawOpen")], NULL)
            - 0.5), <, 0.01);
    g_strfreev (row);
    row = g_strsplit (lines[2], ",", -1);
    g_assert_cmpstr (row[2], ==, "0");
    for (guint k = 0; k < VP_N_BLENDSHAPES; k++)
      g_assert_cmpfloat (g_ascii_strtod (row[3 + k], NULL), ==, 0.0);
  }
  /* the reference from a track leaves its frames without a face out, whatever
   * their points hold; a frame cell of "12.0" is frame 12, of "-1" an error */
  {
    g_autoptr (VpFaceTrack) t = vp_face_track_new (30, 1, "ibug68", 68, ids);
    g_autoptr (VpBlendRef) r1 = NULL, r2 = NULL;
    VpFaceTrackFrame fr = { 0, 0.0, 1, 1.0f, { 0, 0, 1, 0 } };
    float junk[136], w2[VP_N_BLENDSHAPES];
    g_autoptr (VpFaceTrack) csv = NULL;
    GString *text = g_string_new ("frame,time");
    g_autoptr (GError) e2 = NULL;

    for (guint k = 0; k < 136; k++)
      junk[k] = (float) (k % 7) - 3.0f;   /* a shape, but not the face's */
    for (guint k = 0; k < 10; k++) {
      fr.index = k;
      fr.flags = k % 3 == 2 ? 0 : 1;
      vp_face_track_append (t, &fr, fr.flags ? (k < 2 ? n.p : open.p) : junk);
    }
    r1 = vp_blend_ref_new_from_track (t, &err);
    g_assert_no_error (err);
    {
      float set[7 * 136];
      guint m = 0;

      for (guint k = 0; k < 10; k++)
        if (k % 3 != 2)
          memcpy (set + 136 * m++, k < 2 ? n.p : open.p, sizeof n.p);
      r2 = vp_blend_ref_new (ids, 68, set, m, &err);
      g_assert_no_error (err);
    }
    g_assert_true (vp_blendshapes (r1, open.p, w));
    g_assert_true (vp_blendshapes (r2, open.p, w2));
    for (guint j = 0; j < VP_N_BLENDSHAPES; j++)
      g_assert_cmpfloat (fabs (w[j] - w2[j]), <, 1e-6);
    for (guint i = 0; i < 68; i++)
      g_string_append_printf (text, ",x%u,y%u", i, i);
    g_string_append (text, "\n12.0,0.4");
    for (guint i = 0; i < 136; i++)
      g_string_append_printf (text, ",%.6f", n.p[i]);
    g_string_append_c (text, '\n');
    csv = vp_face_track_read_csv (text->str, "f.csv", 0, 1, &e2);
    g_assert_no_error (e2);
    g_assert_cmpuint (vp_face_track_frame (csv, 0)->index, ==, 12);
    g_string_replace (text, "\n12.0,", "\n-1,", 1);
    g_assert_null (vp_face_track_read_csv (text->str, "f.csv", 0, 1, &e2));
    g_assert_nonnull (e2);
    g_assert_nonnull (strstr (e2->message, "f.csv:2: the frame '-1' is not a frame number"));
    g_string_free (text, TRUE);
  }
  /* a track in another layout: refused */
  {
    g_autoptr (VpFaceTrack) t = vp_face_track_new (30, 1, "custom", 5, NULL);
    g_autoptr (GError) e2 = NULL;
    FILE *out = fopen ("/dev/null", "w");

    g_assert_false (vp_face_track_write_blendshapes_csv (t, ref, out, &e2));
    g_assert_error (e2, VP_ERROR, VP_ERROR_INVALID_ARG);
    fclose (out);
  }
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/export/cues/classify", test_classify);
  g_test_add_func ("/export/cues/builtin", test_builtin_shapes);
  g_test_add_func ("/export/cues/map", test_cue_map);
  g_test_add_func ("/export/cues/runs", test_cues);
  g_test_add_func ("/export/cues/states", test_cues_from_states);
  g_test_add_func ("/export/cues/faces", test_cues_from_faces);
  g_test_add_func ("/export/states/roundtrip", test_state_tsv_roundtrip);
  g_test_add_func ("/export/states/guide", test_state_tsv_guide);
  g_test_add_func ("/export/states/edits", test_state_tsv_edits);
  g_test_add_func ("/export/trajectory/csv", test_csv_roundtrip);
  g_test_add_func ("/export/trajectory/image", test_image_coords);
  g_test_add_func ("/export/controls/expression", test_expression);
  g_test_add_func ("/export/controls/voice-fit", test_voice_fit);
  g_test_add_func ("/export/labels", test_labels);
  g_test_add_func ("/export/blendshapes/weights", test_blendshapes);
  g_test_add_func ("/export/blendshapes/reference", test_blendshapes_reference);
  return g_test_run ();
}
