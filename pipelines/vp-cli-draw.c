/* voicepuppet CLI — the pictures of `inspect`. */
#include "config.h"

#include "vp-cli-draw.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <unistd.h>
#include <cairo.h>
#include <glib/gstdio.h>

#include "core/vp-error.h"
#include "model/vp-hmm.h"

/* iBUG-68 contours: first and last point, closed or not. */
static const struct {
  guint first, last;
  gboolean closed;
} contours[] = {
  { 0, 16, FALSE }, { 17, 21, FALSE }, { 22, 26, FALSE }, { 27, 30, FALSE }, { 31, 35, FALSE },
  { 36, 41, TRUE }, { 42, 47, TRUE }, { 48, 59, TRUE }, { 60, 67, TRUE },
};

static gint
find_id (const VpPuppet *p, guint id)
{
  for (guint i = 0; i < p->n_points; i++)
    if (p->point_ids[i] == id)
      return (gint) i;
  return -1;
}

/* Draws the face (normalised frame) centred at (cx, cy) with scale s px/unit. */
static void
draw_face (cairo_t *cr, const VpPuppet *p, const float *pts, double cx, double cy, double s)
{
  /* lines along the contours, between consecutive points both present */
  for (guint c = 0; c < G_N_ELEMENTS (contours); c++) {
    guint n = contours[c].last - contours[c].first + 1;

    for (guint k = 0; k < (contours[c].closed ? n : n - 1); k++) {
      gint a = find_id (p, contours[c].first + k);
      gint b = find_id (p, contours[c].first + (k + 1) % n);

      if (a < 0 || b < 0)
        continue;
      cairo_move_to (cr, cx + s * pts[2 * a], cy + s * pts[2 * a + 1]);
      cairo_line_to (cr, cx + s * pts[2 * b], cy + s * pts[2 * b + 1]);
    }
  }
  cairo_stroke (cr);
  for (guint i = 0; i < p->n_points; i++) {
    cairo_arc (cr, cx + s * pts[2 * i], cy + s * pts[2 * i + 1], MAX (1.0, s * 0.02), 0, 2 * G_PI);
    cairo_fill (cr);
  }
}

static gboolean
write_png (cairo_surface_t *surface, const char *path, GError **error)
{
  cairo_status_t st = cairo_surface_write_to_png (surface, path);

  if (st != CAIRO_STATUS_SUCCESS) {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_FAILED, "cannot write %s: %s", path,
        cairo_status_to_string (st));
    return FALSE;
  }
  return TRUE;
}

void
vp_draw_state_faces_size (const VpPuppet *puppet, guint cell, guint *w, guint *h)
{
  guint K = vp_puppet_total_states (puppet);
  guint cols = (guint) ceil (sqrt ((double) K));
  guint rows = (K + cols - 1) / cols;

  *w = cols * cell;
  *h = rows * cell;
}

gboolean
vp_draw_state_faces (const VpPuppet *puppet, const VpMouthShape *shapes, guint cell,
                     const char *path, GError **error)
{
  guint K = vp_puppet_total_states (puppet), w, h;
  guint cols = (guint) ceil (sqrt ((double) K));
  g_autofree float *pts = g_new (float, 2 * (gsize) puppet->n_points);
  g_autofree float *mean = g_new (float, 2 * (gsize) puppet->n_points);
  g_autofree const double **coeffs = g_new0 (const double *, puppet->n_parts);
  double minx = G_MAXDOUBLE, maxx = -G_MAXDOUBLE, miny = G_MAXDOUBLE, maxy = -G_MAXDOUBLE;
  double s, ocx, ocy;
  cairo_surface_t *surface;
  cairo_t *cr;
  gboolean ok;

  vp_draw_state_faces_size (puppet, cell, &w, &h);
  surface = cairo_image_surface_create (CAIRO_FORMAT_RGB24, (int) w, (int) h);
  cr = cairo_create (surface);
  cairo_set_source_rgb (cr, 1, 1, 1);
  cairo_paint (cr);

  for (guint i = 0; i < 2 * puppet->n_points; i++)
    mean[i] = (float) puppet->mean_face[i];
  for (guint i = 0; i < puppet->n_points; i++) {
    minx = MIN (minx, mean[2 * i]);
    maxx = MAX (maxx, mean[2 * i]);
    miny = MIN (miny, mean[2 * i + 1]);
    maxy = MAX (maxy, mean[2 * i + 1]);
  }
  /* the mean face fills 70 % of the cell (above the label line) */
  s = 0.70 * MIN (cell / MAX (maxx - minx, 1e-6), (cell - 16.0) / MAX (maxy - miny, 1e-6));
  ocx = -(minx + maxx) / 2;
  ocy = -(miny + maxy) / 2;
  cairo_select_font_face (cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size (cr, MAX (8.0, cell / 14.0));

  for (guint g = 0; g < K; g++) {
    gint p = vp_puppet_state_part (puppet, g);
    guint local = g - vp_puppet_part_state_offset (puppet, (guint) p);
    double x0 = (g % cols) * (double) cell, y0 = (g / cols) * (double) cell;
    double cx = x0 + cell / 2.0 + s * ocx, cy = y0 + (cell - 16.0) / 2.0 + s * ocy;
    const gchar *label = vp_puppet_state_label (puppet, g);
    g_autofree gchar *text = NULL;
    cairo_text_extents_t ext;

    memset (coeffs, 0, sizeof (double *) * puppet->n_parts);
    coeffs[p] = puppet->parts[p].face[local].mean;
    vp_puppet_points (puppet, coeffs, 1.0, pts);

    cairo_set_line_width (cr, 1.0);
    cairo_set_source_rgb (cr, 0.80, 0.80, 0.85);
    draw_face (cr, puppet, mean, cx, cy, s);
    cairo_set_line_width (cr, 1.5);
    cairo_set_source_rgb (cr, 0.05, 0.05, 0.25);
    draw_face (cr, puppet, pts, cx, cy, s);

    {
      GString *t = g_string_new (NULL);

      g_string_append_printf (t, "%u", g);
      if (puppet->n_parts > 1)
        g_string_append_printf (t, " %s", puppet->parts[p].name);
      if (label != NULL)
        g_string_append_printf (t, " %s", label);
      if (shapes != NULL && shapes[g])
        g_string_append_printf (t, " (%c)", shapes[g]);
      text = g_string_free (t, FALSE);
    }
    cairo_text_extents (cr, text, &ext);
    cairo_set_source_rgb (cr, 0, 0, 0);
    cairo_move_to (cr, x0 + (cell - ext.width) / 2 - ext.x_bearing, y0 + cell - 6);
    cairo_show_text (cr, text);
    /* cell border */
    cairo_set_source_rgb (cr, 0.9, 0.9, 0.9);
    cairo_set_line_width (cr, 1.0);
    cairo_rectangle (cr, x0 + 0.5, y0 + 0.5, cell - 1, cell - 1);
    cairo_stroke (cr);
  }
  cairo_destroy (cr);
  ok = write_png (surface, path, error);
  cairo_surface_destroy (surface);
  return ok;
}

/* ---- state machine ------------------------------------------------------- */

static void
state_colour (guint g, guint K, double *r, double *gr, double *b)
{
  /* evenly spaced hues, soft */
  double h = fmod (g * 0.618033988749895, 1.0) * 6.0, x = 1 - fabs (fmod (h, 2.0) - 1);
  double rr = 0, gg = 0, bb = 0;

  (void) K;
  switch ((int) h) {
    case 0: rr = 1; gg = x; break;
    case 1: rr = x; gg = 1; break;
    case 2: gg = 1; bb = x; break;
    case 3: gg = x; bb = 1; break;
    case 4: rr = x; bb = 1; break;
    default: rr = 1; bb = x; break;
  }
  *r = 0.45 + 0.5 * rr;
  *gr = 0.45 + 0.5 * gg;
  *b = 0.45 + 0.5 * bb;
}

gchar *
vp_state_machine_dot (const VpPuppet *puppet, const VpMouthShape *shapes, double min_prob)
{
  GString *s = g_string_new ("digraph puppet {\n  graph [rankdir=LR, overlap=false, splines=true, "
      "fontname=\"sans-serif\", bgcolor=white];\n  node [shape=circle, style=filled, "
      "fontname=\"sans-serif\", fontsize=11];\n  edge [fontname=\"sans-serif\", fontsize=8, "
      "arrowsize=0.6];\n");

  for (guint p = 0; p < puppet->n_parts; p++) {
    const VpPuppetPart *part = &puppet->parts[p];
    const VpHmm *hmm = part->hmm;
    guint off = vp_puppet_part_state_offset (puppet, p), K = part->n_states;
    g_autofree double *stat = g_new (double, K);
    double pmax = 0;

    vp_hmm_stationary (hmm, stat);
    for (guint j = 0; j < K; j++)
      pmax = MAX (pmax, stat[j]);
    g_string_append_printf (s, "  subgraph cluster_%u {\n    label=\"%s\"; color=grey;\n", p,
        part->name);
    for (guint j = 0; j < K; j++) {
      const gchar *label = vp_puppet_state_label (puppet, off + j);
      /* fill: darker blue for more frequent states */
      double t = pmax > 0 ? stat[j] / pmax : 0;
      gint lvl = (gint) (255 - 120 * t);

      g_string_append_printf (s, "    s%u [label=\"%u", off + j, off + j);
      if (label != NULL) {
        g_string_append (s, "\\n");
        for (const char *c = label; *c; c++)
          if (*c != '"' && *c != '\\')
            g_string_append_c (s, *c);
      }
      if (shapes != NULL && shapes[off + j])
        g_string_append_printf (s, "\\n(%c)", shapes[off + j]);
      g_string_append_printf (s, "\", fillcolor=\"#%02x%02xff\"];\n", lvl, lvl);
    }
    g_string_append (s, "  }\n");
    for (guint i = 0; i < K; i++)
      for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++) {
        double a = hmm->val[k];

        if (a < min_prob)
          continue;
        g_string_append_printf (s, "  s%u -> s%u [penwidth=%.2f, label=\"%.2f\"];\n", off + i,
            off + hmm->col[k], 0.4 + 6.0 * a, a);
      }
  }
  g_string_append (s, "}\n");
  return g_string_free (s, FALSE);
}

static gboolean
run_dot (const char *format, const char *dot_path, const char *out_path, GError **error)
{
  g_autofree gchar *dot = g_find_program_in_path ("dot");
  g_autofree gchar *fmt = g_strdup_printf ("-T%s", format);
  g_autofree gchar *err_out = NULL;
  const gchar *argv[] = { NULL, fmt, "-o", out_path, dot_path, NULL };
  gint status = 0;

  if (dot == NULL) {
    g_set_error (error, G_SPAWN_ERROR, G_SPAWN_ERROR_NOENT,
        "Graphviz 'dot' is not installed (Debian: apt-get install graphviz)");
    return FALSE;
  }
  argv[0] = dot;
  if (!g_spawn_sync (NULL, (gchar **) argv, NULL, G_SPAWN_STDOUT_TO_DEV_NULL, NULL, NULL, NULL,
          &err_out, &status, error))
    return FALSE;
  if (!g_spawn_check_wait_status (status, NULL)) {
    g_set_error (error, G_SPAWN_ERROR, G_SPAWN_ERROR_FAILED, "dot failed: %s",
        err_out && *err_out ? g_strstrip (err_out) : "no message");
    return FALSE;
  }
  return TRUE;
}

gboolean
vp_draw_state_machine (const VpPuppet *puppet, const VpMouthShape *shapes, double min_prob,
                       guint width, guint height, const char *path, GError **error)
{
  g_autofree gchar *src = vp_state_machine_dot (puppet, shapes, min_prob);
  g_autofree gchar *dir = NULL, *dot_path = NULL, *png_path = NULL;
  cairo_surface_t *laid = NULL, *surface;
  cairo_t *cr;
  gboolean ok = FALSE;
  double sc;
  gint lw, lh;

  if (g_str_has_suffix (path, ".dot") || g_str_has_suffix (path, ".gv"))
    return g_file_set_contents (path, src, -1, error);
  dir = g_dir_make_tmp ("voicepuppet-XXXXXX", error);
  if (dir == NULL)
    return FALSE;
  dot_path = g_build_filename (dir, "states.dot", NULL);
  png_path = g_build_filename (dir, "states.png", NULL);
  if (!g_file_set_contents (dot_path, src, -1, error))
    goto out;
  if (g_str_has_suffix (path, ".svg") || g_str_has_suffix (path, ".pdf")) {
    ok = run_dot (g_str_has_suffix (path, ".svg") ? "svg" : "pdf", dot_path, path, error);
    goto out;
  }
  if (!run_dot ("png", dot_path, png_path, error))
    goto out;
  laid = cairo_image_surface_create_from_png (png_path);
  if (cairo_surface_status (laid) != CAIRO_STATUS_SUCCESS) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "cannot read dot's picture: %s",
        cairo_status_to_string (cairo_surface_status (laid)));
    goto out;
  }
  lw = cairo_image_surface_get_width (laid);
  lh = cairo_image_surface_get_height (laid);
  surface = cairo_image_surface_create (CAIRO_FORMAT_RGB24, (int) width, (int) height);
  cr = cairo_create (surface);
  cairo_set_source_rgb (cr, 1, 1, 1);
  cairo_paint (cr);
  sc = MIN ((double) width / lw, (double) height / lh);
  if (sc > 2.0)
    sc = 2.0;   /* small machines stay readable, not blown up */
  cairo_translate (cr, (width - sc * lw) / 2, (height - sc * lh) / 2);
  cairo_scale (cr, sc, sc);
  cairo_set_source_surface (cr, laid, 0, 0);
  cairo_pattern_set_filter (cairo_get_source (cr), CAIRO_FILTER_GOOD);
  cairo_paint (cr);
  cairo_destroy (cr);
  ok = write_png (surface, path, error);
  cairo_surface_destroy (surface);

out:
  if (laid)
    cairo_surface_destroy (laid);
  g_unlink (dot_path);
  g_unlink (png_path);
  g_rmdir (dir);
  return ok;
}

/* ---- mouth plot ---------------------------------------------------------- */

gboolean
vp_draw_mouth_plot (const VpPuppet *puppet, const VpFaceTrack *face, const VpStateTrack *states,
                    const GArray *cues, guint width, guint height, const char *title,
                    const char *path, GError **error)
{
  guint n = vp_face_track_n_frames (face), ns = vp_state_track_n_frames (states);
  gint mp = vp_puppet_mouth_part (puppet);
  g_autofree double *open = g_new0 (double, MAX (n, 1));
  double duration = 0, ymax = 0.05;
  double left = 60, right = width - 20.0, top = 30, band_h = 26, cue_h = 18;
  double bottom = height - (20.0 + band_h + 4 + cue_h + 18), band_y = bottom + 20;
  double cue_y = band_y + band_h + 4, rest = vp_puppet_mouth_rest_opening (puppet);
  cairo_surface_t *surface;
  cairo_t *cr;
  gboolean ok;

  for (guint i = 0; i < n; i++) {
    VpMouthMeasure m = { 0 };

    vp_mouth_measure (face->point_ids, face->n_points, vp_face_track_points (face, i),
        puppet->mean_face, &m);
    open[i] = MAX (m.opening - rest, 0.0);
    ymax = MAX (ymax, open[i]);
    duration = MAX (duration, vp_face_track_frame (face, i)->time + (double) face->fps_d / face->fps_n);
  }
  duration = MAX (duration, (double) ns * states->fps_d / states->fps_n);
  if (duration <= 0)
    duration = 1;
  ymax *= 1.1;

  surface = cairo_image_surface_create (CAIRO_FORMAT_RGB24, (int) width, (int) height);
  cr = cairo_create (surface);
  cairo_set_source_rgb (cr, 1, 1, 1);
  cairo_paint (cr);
  cairo_select_font_face (cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size (cr, 12);

  /* title, axes */
  cairo_set_source_rgb (cr, 0, 0, 0);
  cairo_move_to (cr, left, 18);
  cairo_show_text (cr, title ? title : "mouth opening");
  cairo_set_font_size (cr, 10);
  cairo_move_to (cr, left + 4, top + 10);
  cairo_show_text (cr, "inner-lip gap / mouth width, above the most closed state");
  cairo_set_font_size (cr, 12);
  cairo_set_line_width (cr, 1);
  cairo_move_to (cr, left, top);
  cairo_line_to (cr, left, bottom);
  cairo_line_to (cr, right, bottom);
  cairo_stroke (cr);
  cairo_set_font_size (cr, 10);
  {
    double step = duration > 20 ? 5 : duration > 8 ? 2 : duration > 3 ? 1 : duration > 1 ? 0.5 : 0.1;

    for (double t = 0; t <= duration + 1e-9; t += step) {
      double x = left + (right - left) * t / duration;
      char buf[32];

      g_snprintf (buf, sizeof buf, step < 1 ? "%.1f" : "%.0f", t);
      cairo_set_source_rgb (cr, 0.9, 0.9, 0.9);
      cairo_move_to (cr, x, top);
      cairo_line_to (cr, x, bottom);
      cairo_stroke (cr);
      cairo_set_source_rgb (cr, 0, 0, 0);
      cairo_move_to (cr, x - 6, bottom + 13);
      cairo_show_text (cr, buf);
    }
    cairo_move_to (cr, right - 40, height - 4.0);
    cairo_show_text (cr, "time (s)");
    for (guint k = 0; k <= 4; k++) {
      double v = ymax * k / 4, y = bottom - (bottom - top) * k / 4;
      char buf[32];

      g_snprintf (buf, sizeof buf, "%.2f", v);
      cairo_move_to (cr, 8, y + 4);
      cairo_show_text (cr, buf);
    }
  }
  /* the curve */
  cairo_set_source_rgb (cr, 0.1, 0.2, 0.7);
  cairo_set_line_width (cr, 1.8);
  for (guint i = 0; i < n; i++) {
    double x = left + (right - left) * vp_face_track_frame (face, i)->time / duration;
    double y = bottom - (bottom - top) * open[i] / ymax;

    if (i == 0)
      cairo_move_to (cr, x, y);
    else
      cairo_line_to (cr, x, y);
  }
  cairo_stroke (cr);

  /* the state track: one coloured box per run of the mouth part's state */
  cairo_set_font_size (cr, 9);
  for (guint i = 0; i < ns;) {
    guint part = mp >= 0 ? (guint) mp : 0, j = i;
    guint32 s = vp_state_track_states (states, i)[MIN (part, states->n_parts - 1)];
    double x0, x1, r, g, b;
    char buf[16];
    cairo_text_extents_t ext;

    while (j < ns && vp_state_track_states (states, j)[MIN (part, states->n_parts - 1)] == s)
      j++;
    x0 = left + (right - left) * ((double) i * states->fps_d / states->fps_n) / duration;
    x1 = left + (right - left) * ((double) j * states->fps_d / states->fps_n) / duration;
    state_colour (s, states->n_states, &r, &g, &b);
    cairo_set_source_rgb (cr, r, g, b);
    cairo_rectangle (cr, x0, band_y, MAX (x1 - x0, 0.5), band_h);
    cairo_fill (cr);
    g_snprintf (buf, sizeof buf, "%u", s);
    cairo_text_extents (cr, buf, &ext);
    if (ext.width + 2 < x1 - x0) {
      cairo_set_source_rgb (cr, 0, 0, 0);
      cairo_move_to (cr, (x0 + x1 - ext.width) / 2, band_y + band_h / 2 + 3);
      cairo_show_text (cr, buf);
    }
    i = j;
  }
  cairo_set_source_rgb (cr, 0, 0, 0);
  cairo_set_font_size (cr, 10);
  cairo_move_to (cr, 8, band_y + band_h / 2 + 4);
  cairo_show_text (cr, "state");
  /* the mouth cues */
  if (cues != NULL) {
    cairo_move_to (cr, 8, cue_y + cue_h / 2 + 4);
    cairo_show_text (cr, "cue");
    for (guint i = 0; i < cues->len; i++) {
      const VpMouthCue *c = &g_array_index (cues, VpMouthCue, i);
      double x0 = left + (right - left) * c->start / duration;
      double x1 = left + (right - left) * c->end / duration;
      char buf[2] = { c->shape, 0 };

      cairo_set_source_rgb (cr, c->shape == 'X' ? 0.92 : 0.85, c->shape == 'X' ? 0.92 : 0.9, 0.95);
      cairo_rectangle (cr, x0, cue_y, MAX (x1 - x0 - 1, 0.5), cue_h);
      cairo_fill (cr);
      if (x1 - x0 > 8) {
        cairo_set_source_rgb (cr, 0, 0, 0);
        cairo_move_to (cr, (x0 + x1) / 2 - 3, cue_y + cue_h / 2 + 4);
        cairo_show_text (cr, buf);
      }
    }
  }
  cairo_destroy (cr);
  ok = write_png (surface, path, error);
  cairo_surface_destroy (surface);
  return ok;
}
