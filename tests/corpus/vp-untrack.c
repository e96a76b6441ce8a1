/* voicepuppet — tracked landmarks of a vp-corpus --video back into the
 * corpus' face frame (issue 7: the evaluation through facetrack).
 *
 *   vp-untrack CORPUS_DIR TRACKED_DIR OUT_DIR [REST_TRACKED_CSV]
 *
 * TRACKED_DIR/<id>.csv: `voicepuppet track <id>.y4m --coords image` output
 * (docs/exports.md: frame,time,found,confidence,tx,ty,scale,rotation,x0,y0,…
 * in pixels). OUT_DIR/<id>.csv: the corpus' landmark CSV (what vp-eval reads:
 * frame,time,tx,ty,scale,rotation, then x,y of the 68 points in the
 * normalised face frame).
 *
 * vp-corpus renders the true points p as x = H_t (r + S (p − m)): r the
 * portrait's landmarks at the video's size (CORPUS_DIR/video.points), m the
 * layout's mean face, S the least-squares similarity m → r, H_t the head
 * motion (a similarity). The inverse uses only the tracked points: H_t is
 * fitted (least squares) from the rest positions of the points the corpus'
 * face never moves apart from the head — jaw 0–2 and 14–16, nose 27–35,
 * eye corners 36, 39, 42, 45 — to their tracked positions, and
 * p = m + S⁻¹ (H_t⁻¹ x − r). A perfect tracker gives back the ground truth
 * (up to the renderer keeping lips and lids apart).
 *
 * A tracker places landmarks by its own convention, not exactly where
 * tests/data/astronaut.points has them: a constant offset per point that
 * is not motion. REST_TRACKED_CSV (the tracker's output on the corpus'
 * rest.y4m, the portrait at rest) calibrates it without the ground truth:
 * the mean of its tracked frames replaces r in the inverse (the "neutral
 * face" calibration of a real actor; S stays the renderer's). The pose columns hold
 * H_t (tx, ty in pixels, scale, rotation). Frames where the tracker lost
 * the face repeat the last tracked frame (the mean face before the first)
 * and are counted. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>

#include "face/vp-layout.h"
#include "face/vp-mesh.h"
#include "face/vp-retarget.h"

#define NP 68

static const guint rigid[] = { 0, 1, 2, 14, 15, 16, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45 };

/* Returns FALSE when the file cannot be read or has no landmark columns. */
static gboolean
untrack_file (const char *in, const char *out, const double *rest, const VpRetargetSim *S,
    guint *n_frames, guint *n_lost)
{
  const double *m = vp_layout_ibug68_mean ();
  g_autofree gchar *data = NULL;
  g_auto (GStrv) lines = NULL;
  g_auto (GStrv) head = NULL;
  gint c_found = -1, c_time = -1, c_x0 = -1;
  double last[2 * NP], s2 = S->a * S->a + S->b * S->b;
  FILE *f;

  if (!g_file_get_contents (in, &data, NULL, NULL))
    return FALSE;
  lines = g_strsplit (data, "\n", -1);
  if (lines[0] == NULL)
    return FALSE;
  head = g_strsplit (g_strstrip (lines[0]), ",", -1);
  for (gint i = 0; head[i] != NULL; i++) {
    if (strcmp (head[i], "found") == 0)
      c_found = i;
    else if (strcmp (head[i], "time") == 0)
      c_time = i;
    else if (strcmp (head[i], "x0") == 0)
      c_x0 = i;
  }
  if (c_x0 < 0 || c_time < 0)
    return FALSE;
  memcpy (last, m, sizeof last);
  f = g_fopen (out, "w");
  if (f == NULL)
    return FALSE;
  fprintf (f, "frame,time,tx,ty,scale,rotation");
  for (int i = 0; i < NP; i++)
    fprintf (f, ",x%d,y%d", i, i);
  fprintf (f, "\n");
  for (guint l = 1; lines[l] != NULL; l++) {
    g_auto (GStrv) c = NULL;
    double x[2 * NP], rr[2 * G_N_ELEMENTS (rigid)], xr[2 * G_N_ELEMENTS (rigid)];
    VpRetargetSim H = { 1, 0, 0, 0 }, Hi;
    gboolean found;

    if (*g_strstrip (lines[l]) == '\0')
      continue;
    c = g_strsplit (lines[l], ",", -1);
    if (g_strv_length (c) < (guint) c_x0 + 2 * NP)
      continue;
    found = c_found < 0 || atoi (c[c_found]) != 0;
    for (guint i = 0; i < 2 * NP; i++) {
      x[i] = g_ascii_strtod (c[c_x0 + i], NULL);
      found = found && isfinite (x[i]);
    }
    for (guint k = 0; found && k < G_N_ELEMENTS (rigid); k++) {
      rr[2 * k] = rest[2 * rigid[k]];
      rr[2 * k + 1] = rest[2 * rigid[k] + 1];
      xr[2 * k] = x[2 * rigid[k]];
      xr[2 * k + 1] = x[2 * rigid[k] + 1];
    }
    found = found && vp_retarget_sim_fit (rr, xr, NULL, G_N_ELEMENTS (rigid), &H)
        && vp_retarget_sim_invert (&H, &Hi);
    if (found)
      for (guint i = 0; i < NP; i++) {
        double qx, qy, dx, dy;

        vp_retarget_sim_apply (&Hi, x[2 * i], x[2 * i + 1], &qx, &qy);
        dx = qx - rest[2 * i];
        dy = qy - rest[2 * i + 1];
        /* S⁻¹ on a displacement: the inverse of [a −b; b a] */
        last[2 * i] = m[2 * i] + (S->a * dx + S->b * dy) / s2;
        last[2 * i + 1] = m[2 * i + 1] + (-S->b * dx + S->a * dy) / s2;
      }
    else
      (*n_lost)++;
    (*n_frames)++;
    fprintf (f, "%s,%s,%.4f,%.4f,%.6f,%.6f", c[0], c[c_time], H.tx, H.ty, hypot (H.a, H.b),
        atan2 (H.b, H.a));
    for (guint i = 0; i < 2 * NP; i++)
      fprintf (f, ",%.6f", last[i]);
    fprintf (f, "\n");
  }
  return fclose (f) == 0;
}

/* The mean tracked landmarks (pixels) of a tracker CSV's found frames. */
static gboolean
rest_from_track (const char *path, double *rest)
{
  g_autofree gchar *data = NULL;
  g_auto (GStrv) lines = NULL;
  g_auto (GStrv) head = NULL;
  gint c_found = -1, c_x0 = -1;
  double acc[2 * NP] = { 0 };
  guint n = 0;

  if (!g_file_get_contents (path, &data, NULL, NULL))
    return FALSE;
  lines = g_strsplit (data, "\n", -1);
  if (lines[0] == NULL)
    return FALSE;
  head = g_strsplit (g_strstrip (lines[0]), ",", -1);
  for (gint i = 0; head[i] != NULL; i++) {
    if (strcmp (head[i], "found") == 0)
      c_found = i;
    else if (strcmp (head[i], "x0") == 0)
      c_x0 = i;
  }
  if (c_x0 < 0)
    return FALSE;
  for (guint l = 1; lines[l] != NULL; l++) {
    g_auto (GStrv) c = g_strsplit (lines[l], ",", -1);

    if (g_strv_length (c) < (guint) c_x0 + 2 * NP || (c_found >= 0 && atoi (c[c_found]) == 0))
      continue;
    for (guint i = 0; i < 2 * NP; i++)
      acc[i] += g_ascii_strtod (c[c_x0 + i], NULL);
    n++;
  }
  if (n == 0)
    return FALSE;
  for (guint i = 0; i < 2 * NP; i++)
    rest[i] = acc[i] / n;
  return TRUE;
}

int
main (int argc, char **argv)
{
  g_autofree gchar *vpts = NULL, *tsv_path = NULL, *tsv = NULL;
  g_auto (GStrv) lines = NULL;
  g_autoptr (GError) error = NULL;
  double rest[2 * NP];
  VpRetargetSim S;
  guint n_utt = 0, n_frames = 0, n_lost = 0;

  if (argc != 4 && argc != 5) {
    fprintf (stderr, "usage: vp-untrack CORPUS_DIR TRACKED_DIR OUT_DIR [REST_TRACKED_CSV]\n");
    return 2;
  }
  vpts = g_build_filename (argv[1], "video.points", NULL);
  if (!vp_mesh_points_load (vpts, rest, &error)) {
    fprintf (stderr, "vp-untrack: %s: %s (a corpus made with vp-corpus --video?)\n", vpts,
        error->message);
    return 1;
  }
  if (!vp_retarget_sim_fit (vp_layout_ibug68_mean (), rest, NULL, NP, &S)) {
    fprintf (stderr, "vp-untrack: %s: degenerate landmarks\n", vpts);
    return 1;
  }
  if (argc == 5 && !rest_from_track (argv[4], rest)) {
    fprintf (stderr, "vp-untrack: no tracked face in %s\n", argv[4]);
    return 1;
  }
  tsv_path = g_build_filename (argv[1], "corpus.tsv", NULL);
  if (!g_file_get_contents (tsv_path, &tsv, NULL, NULL)) {
    fprintf (stderr, "vp-untrack: cannot read %s\n", tsv_path);
    return 1;
  }
  if (g_mkdir_with_parents (argv[3], 0755) != 0) {
    fprintf (stderr, "vp-untrack: cannot create %s\n", argv[3]);
    return 1;
  }
  lines = g_strsplit (tsv, "\n", -1);
  for (guint l = 1; lines[l] != NULL; l++) {
    g_auto (GStrv) f = g_strsplit (lines[l], "\t", -1);
    g_autofree gchar *name = NULL, *in = NULL, *out = NULL;

    if (g_strv_length (f) < 4)
      continue;
    name = g_strconcat (f[0], ".csv", NULL);
    in = g_build_filename (argv[2], name, NULL);
    out = g_build_filename (argv[3], name, NULL);
    if (!g_file_test (in, G_FILE_TEST_EXISTS))
      continue;
    if (!untrack_file (in, out, rest, &S, &n_frames, &n_lost)) {
      fprintf (stderr, "vp-untrack: cannot convert %s to %s\n", in, out);
      return 1;
    }
    n_utt++;
  }
  printf ("vp-untrack: %u utterances, %u frames, face lost in %u (%.2f %%), written to %s\n",
      n_utt, n_frames, n_lost, n_frames ? 100.0 * n_lost / n_frames : 0.0, argv[3]);
  return n_utt > 0 ? 0 : 1;
}
