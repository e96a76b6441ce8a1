/* voicepuppet CLI — `inspect`: what a puppet learned, in words and pictures. */
#include "config.h"

#include <math.h>
#include <string.h>
#include <glib/gstdio.h>

#include "export/vp-cues.h"
#include "export/vp-track.h"
#include "model/vp-analyzer.h"
#include "model/vp-hmm.h"
#include "vp-cli-draw.h"
#include "vp-cli-synth.h"
#include "vp-cmds.h"

/* The trainer's voice test of part p's face components (vptrain
 * pca-voice-share), from the puppet's metadata. */
typedef struct {
  GVariant *r2_v, *share_v, *kept_v;
  const double *r2, *share;       /* n: held-out R² and share of the predicted variance */
  const guint32 *kept;            /* n_kept, ascending: the candidates kept */
  gsize n, n_kept;
  double share_min, predicted;
  guint voice_dims;               /* 0 in puppets from before it was recorded */
} VoiceTest;

static void
voice_test_clear (VoiceTest *vt)
{
  g_clear_pointer (&vt->r2_v, g_variant_unref);
  g_clear_pointer (&vt->share_v, g_variant_unref);
  g_clear_pointer (&vt->kept_v, g_variant_unref);
}

G_DEFINE_AUTO_CLEANUP_CLEAR_FUNC (VoiceTest, voice_test_clear)

/* FALSE when the test did not run for part p (too few frames, switched
 * off, or a puppet from before it). */
static gboolean
voice_test_lookup (const VpPuppet *puppet, guint p, VoiceTest *vt)
{
  g_autoptr (GVariant) parts = puppet->metadata ? g_variant_lookup_value (puppet->metadata,
      "parts", G_VARIANT_TYPE ("aa{sv}")) : NULL;
  g_autoptr (GVariant) part = NULL;
  gsize m;

  memset (vt, 0, sizeof *vt);
  if (parts == NULL || p >= g_variant_n_children (parts))
    return FALSE;
  part = g_variant_get_child_value (parts, p);
  vt->r2_v = g_variant_lookup_value (part, "pca-voice-r2", G_VARIANT_TYPE ("ad"));
  vt->share_v = g_variant_lookup_value (part, "pca-voice-shares", G_VARIANT_TYPE ("ad"));
  vt->kept_v = g_variant_lookup_value (part, "pca-voice-kept", G_VARIANT_TYPE ("au"));
  if (vt->r2_v == NULL || vt->share_v == NULL || vt->kept_v == NULL
      || !g_variant_lookup (part, "pca-voice-share-min", "d", &vt->share_min)
      || !g_variant_lookup (part, "pca-voice-predicted", "d", &vt->predicted)) {
    voice_test_clear (vt);
    return FALSE;
  }
  g_variant_lookup (part, "pca-voice-dims", "u", &vt->voice_dims);
  vt->r2 = g_variant_get_fixed_array (vt->r2_v, &vt->n, sizeof (double));
  vt->share = g_variant_get_fixed_array (vt->share_v, &m, sizeof (double));
  vt->kept = g_variant_get_fixed_array (vt->kept_v, &vt->n_kept, sizeof (guint32));
  vt->n = MIN (vt->n, m);
  return TRUE;
}

/* Whether candidate i is among the kept (kept is ascending; *j walks it). */
static gboolean
voice_test_kept (const VoiceTest *vt, gsize i, gsize *j)
{
  gboolean is_kept = *j < vt->n_kept && vt->kept[*j] == i;

  *j += is_kept;
  return is_kept;
}

static void
append_voice_test (GString *s, const VpPuppet *puppet, guint p)
{
  g_auto (VoiceTest) vt = { 0 };

  if (!voice_test_lookup (puppet, p, &vt))
    return;
  g_string_append_printf (s, "  voice test: kept %" G_GSIZE_FORMAT " of the %" G_GSIZE_FORMAT
      " components the variance chose; the voice predicts %.2f of their motion", vt.n_kept, vt.n,
      vt.predicted);
  if (vt.voice_dims)
    g_string_append_printf (s, " (from its first %u principal components)", vt.voice_dims);
  g_string_append_printf (s, "; a component needs %g of that (held-out R² / share, * kept):",
      vt.share_min);
  for (gsize i = 0, j = 0; i < vt.n; i++) {
    gboolean is_kept = voice_test_kept (&vt, i, &j);

    g_string_append_printf (s, " %.2f/%.3f%s", vt.r2[i], vt.share[i], is_kept ? "*" : "");
  }
  g_string_append (s, "\n");
}

static void
print_number (GString *s, double v)
{
  if (isfinite (v))
    g_string_append_printf (s, "%.6g", v);
  else
    g_string_append (s, "null");
}

/* The voice test as a JSON value: null when it did not run. */
static void
append_voice_test_json (GString *s, const VpPuppet *puppet, guint p)
{
  g_auto (VoiceTest) vt = { 0 };

  if (!voice_test_lookup (puppet, p, &vt)) {
    g_string_append (s, "null");
    return;
  }
  g_string_append (s, "{\"predicted\": ");
  print_number (s, vt.predicted);
  g_string_append (s, ", \"share-min\": ");
  print_number (s, vt.share_min);
  if (vt.voice_dims)
    g_string_append_printf (s, ", \"voice-dims\": %u", vt.voice_dims);
  g_string_append (s, ", \"candidates\": [");
  for (gsize i = 0, j = 0; i < vt.n; i++) {
    gboolean is_kept = voice_test_kept (&vt, i, &j);

    g_string_append_printf (s, "%s{\"r2\": ", i ? ", " : "");
    print_number (s, vt.r2[i]);
    g_string_append (s, ", \"share\": ");
    print_number (s, vt.share[i]);
    g_string_append_printf (s, ", \"kept\": %s}", is_kept ? "true" : "false");
  }
  g_string_append (s, "]}");
}

/* The summary, as text (json FALSE) or one JSON object. */
static gchar *
summary (const VpPuppet *puppet, const char *location, const VpMouthShape *shapes,
         const VpMouthMeasure *measures, gboolean json)
{
  GString *s = g_string_new (NULL);
  guint K = vp_puppet_total_states (puppet);
  const char *source = NULL;
  guint64 frames = 0;
  guint32 st_init = 0, st_final = 0;
  double md_perp = NAN;
  gint32 energy = -1;
  double thr = NAN;
  g_autoptr (GVariant) logpost = NULL;
  g_autofree gchar *loc_q = vp_json_quote (location), *kinds_q = vp_json_quote (puppet->voice_kinds);
  g_autofree gchar *layout_q = vp_json_quote (puppet->layout);

  if (puppet->metadata) {
    g_variant_lookup (puppet->metadata, "source", "&s", &source);
    g_variant_lookup (puppet->metadata, "frames", "t", &frames);
    g_variant_lookup (puppet->metadata, "states-initial", "u", &st_init);
    g_variant_lookup (puppet->metadata, "states-final", "u", &st_final);
    g_variant_lookup (puppet->metadata, "perplexity", "d", &md_perp);
    logpost = g_variant_lookup_value (puppet->metadata, "log-posterior", G_VARIANT_TYPE ("ad"));
  }
  if (puppet->voice_config) {
    g_variant_lookup (puppet->voice_config, "energy-index", "i", &energy);
    g_variant_lookup (puppet->voice_config, "silence-threshold", "d", &thr);
  }

  if (json) {
    g_autofree gchar *src_q = vp_json_quote (source ? source : "");

    g_string_append_printf (s, "{\n  \"puppet\": %s,\n  \"format-version\": %u,\n", loc_q,
        puppet->version);
    g_string_append_printf (s, "  \"layout\": %s,\n  \"points\": %u,\n  \"framerate\": [%d, %d],\n",
        layout_q, puppet->n_points, puppet->fps_n, puppet->fps_d);
    g_string_append_printf (s, "  \"states\": %u,\n  \"training\": {\"source\": %s, \"frames\": %"
        G_GUINT64_FORMAT ", \"states-initial\": %u, \"states-final\": %u, \"perplexity\": ", K,
        src_q, frames, st_init, st_final);
    print_number (s, md_perp);
    g_string_append_printf (s, ", \"iterations\": %u},\n",
        logpost ? (guint) g_variant_n_children (logpost) : 0);
    g_string_append_printf (s, "  \"voice\": {\"dims\": %u, \"model-dims\": %u, \"kinds\": %s, "
        "\"energy-index\": %d, \"silence-threshold\": ", vp_puppet_input_dims (puppet),
        puppet->voice_dims, kinds_q, energy);
    print_number (s, thr);
    g_string_append (s, "},\n  \"parts\": [");
  } else {
    g_string_append_printf (s, "puppet %s (format version %u)\n", location, puppet->version);
    g_string_append_printf (s, "  face: layout %s, %u points; trained at %.3f fps (%d/%d)\n",
        puppet->layout, puppet->n_points, (double) puppet->fps_n / puppet->fps_d, puppet->fps_n,
        puppet->fps_d);
    g_string_append_printf (s, "  training: source %s, %" G_GUINT64_FORMAT " frames",
        source ? source : "unknown", frames);
    if (st_init || st_final)
      g_string_append_printf (s, ", %u states initially, %u after extinction", st_init, st_final);
    if (logpost && g_variant_n_children (logpost) > 0) {
      gsize n;
      const double *lp = g_variant_get_fixed_array (logpost, &n, sizeof (double));

      g_string_append_printf (s, ", %" G_GSIZE_FORMAT " EM iterations (log posterior %.6g -> %.6g)",
          n, lp[0], lp[n - 1]);
    }
    if (isfinite (md_perp))
      g_string_append_printf (s, ", perplexity %.3f", md_perp);
    g_string_append (s, "\n");
    g_string_append_printf (s, "  voice: %u features, kinds %s", vp_puppet_input_dims (puppet),
        puppet->voice_kinds && *puppet->voice_kinds ? puppet->voice_kinds : "(unnamed)");
    if (vp_puppet_input_dims (puppet) != puppet->voice_dims)
      g_string_append_printf (s, "; spliced context reduced to %u model features",
          puppet->voice_dims);
    if (energy >= 0)
      g_string_append_printf (s, "; energy in dimension %d, silence below %.3g z", energy,
          isfinite (thr) ? thr : -1.0);
    g_string_append (s, "\n");
    {
      VpAnalyzer *an = vp_analyzer_new (puppet, VP_DECODER_WHOLE, FALSE, 0);
      guint G = vp_analyzer_guide_dims (an);
      g_autoptr (GVariant) b1 = G > 0 ? g_variant_lookup_value (puppet->voice_config,
          "network-b1", G_VARIANT_TYPE ("ad")) : NULL;

      if (G > 0)
        g_string_append_printf (s, "  voice network: %" G_GSIZE_FORMAT " hidden units, %u face "
            "coefficients, %u frames of look-ahead (with the context front end), guide weight %g\n",
            b1 ? g_variant_n_children (b1) : 0, G, vp_analyzer_context_lookahead (an),
            vp_puppet_guide_weight (puppet));
      else
        g_string_append (s, "  voice network: none (the states alone drive the face)\n");
      vp_analyzer_free (an);
    }
  }

  for (guint p = 0; p < puppet->n_parts; p++) {
    const VpPuppetPart *part = &puppet->parts[p];
    guint off = vp_puppet_part_state_offset (puppet, p);
    g_autofree double *stat = g_new (double, part->n_states);
    g_autofree gchar *name_q = vp_json_quote (part->name);
    VpPerplexity perp;

    vp_hmm_perplexity (part->hmm, NULL, &perp);
    vp_hmm_stationary (part->hmm, stat);
    if (json) {
      g_string_append_printf (s, "%s\n    {\"name\": %s, \"points\": %u, \"components\": %u, "
          "\"pose\": %s, \"states\": %u, \"transitions\": %u, \"entropy-bits\": ", p ? "," : "",
          name_q, part->n_points, part->n_pc, part->n_pose ? "true" : "false", part->n_states,
          vp_hmm_nnz (part->hmm));
      print_number (s, perp.entropy_bits);
      g_string_append (s, ", \"perplexity\": ");
      print_number (s, perp.perplexity);
      g_string_append (s, ", \"context\": ");
      print_number (s, perp.context);
      g_string_append (s, ",\n     \"voice-test\": ");
      append_voice_test_json (s, puppet, p);
      g_string_append (s, ",\n     \"state-list\": [");
    } else {
      g_string_append_printf (s, "part '%s': %u points, %u face components%s, %u states, %u "
          "transitions\n", part->name, part->n_points, part->n_pc,
          part->n_pose ? " + head pose" : "", part->n_states, vp_hmm_nnz (part->hmm));
      g_string_append_printf (s, "  perplexity %.3f (entropy %.3f bits/frame), context %.2f "
          "frames\n", perp.perplexity, perp.entropy_bits, perp.context);
      append_voice_test (s, puppet, p);
      g_string_append_printf (s, "  %5s  %-12s %7s %6s %8s %7s %8s  %s\n", "state", "label",
          "p(stat)", "stay", "opening", "width", "rounding", "cue");
    }
    for (guint j = 0; j < part->n_states; j++) {
      guint g = off + j;
      const gchar *label = vp_puppet_state_label (puppet, g);
      double stay = vp_hmm_transition (part->hmm, j, j);

      if (json) {
        g_autofree gchar *label_q = vp_json_quote (label ? label : "");

        g_string_append_printf (s, "%s\n       {\"state\": %u, \"label\": %s, \"stationary\": %.6g, "
            "\"stay\": %.6g", j ? "," : "", g, label_q, stat[j], stay);
        if (shapes[g])
          g_string_append_printf (s, ", \"opening\": %.4f, \"width\": %.4f, \"rounding\": %.4f, "
              "\"cue\": \"%c\"", measures[g].opening, measures[g].width, measures[g].rounding,
              shapes[g]);
        g_string_append (s, "}");
      } else if (shapes[g]) {
        g_string_append_printf (s, "  %5u  %-12s %7.3f %6.2f %8.3f %+7.3f %+8.3f  %c\n", g,
            label ? label : "-", stat[j], stay, measures[g].opening, measures[g].width,
            measures[g].rounding, shapes[g]);
      } else {
        g_string_append_printf (s, "  %5u  %-12s %7.3f %6.2f %8s %7s %8s  -\n", g,
            label ? label : "-", stat[j], stay, "-", "-", "-");
      }
    }
    if (json)
      g_string_append (s, "]}");
  }
  if (json) {
    g_string_append (s, "\n  ]\n}\n");
  } else if (puppet->metadata) {
    GVariantIter it;
    const gchar *key;
    GVariant *val;
    gboolean header = FALSE;

    g_variant_iter_init (&it, puppet->metadata);
    while (g_variant_iter_next (&it, "{&sv}", &key, &val)) {
      if (!g_strv_contains ((const gchar *const[]) { "source", "frames", "states-initial",
              "states-final", "perplexity", "log-posterior", "state-labels", NULL }, key)) {
        g_autofree gchar *v = g_variant_print (val, FALSE);

        if (!header)
          g_string_append (s, "metadata:\n");
        header = TRUE;
        if (strlen (v) > 100)
          strcpy (v + 97, "...");
        g_string_append_printf (s, "  %s: %s\n", key, v);
      }
      g_variant_unref (val);
    }
  }
  return g_string_free (s, FALSE);
}

int
cmd_inspect (int argc, char **argv)
{
  const char *cmd = "inspect";
  g_autofree gchar *dir = NULL, *graph = NULL, *faces = NULL, *plot = NULL, *from_states = NULL;
  g_autofree gchar *graph_size = NULL, *plot_size = NULL;
  gint cell = 160;
  gdouble min_prob = 0.02;
  gboolean json = FALSE;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output-dir", 'd', 0, G_OPTION_ARG_FILENAME, &dir, "Write states.png, faces.png and (with AUDIO or --from-states) mouth.png here", "DIR" },
    { "graph", 0, 0, G_OPTION_ARG_FILENAME, &graph, "The state machine (Graphviz): .png, .svg, .pdf or .dot", "FILE" },
    { "faces", 0, 0, G_OPTION_ARG_FILENAME, &faces, "The mean face of every state on a grid (PNG)", "FILE" },
    { "plot", 0, 0, G_OPTION_ARG_FILENAME, &plot, "Mouth opening over time with the state track beneath (PNG; needs AUDIO or --from-states)", "FILE" },
    { "from-states", 0, 0, G_OPTION_ARG_FILENAME, &from_states, "Plot a state track instead of decoding AUDIO", "FILE" },
    { "graph-size", 0, 0, G_OPTION_ARG_STRING, &graph_size, "Size of the state machine picture (default 900x600)", "WxH" },
    { "plot-size", 0, 0, G_OPTION_ARG_STRING, &plot_size, "Size of the plot (default 1000x360)", "WxH" },
    { "cell", 0, 0, G_OPTION_ARG_INT, &cell, "Size of one face on the grid in pixels (default 160)", "N" },
    { "min-prob", 0, 0, G_OPTION_ARG_DOUBLE, &min_prob, "Leave out transitions less likely than this (default 0.02)", "P" },
    { "json", 0, 0, G_OPTION_ARG_NONE, &json, "Print the summary as JSON", NULL },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("PUPPET [AUDIO] - what a puppet learned");
  g_autoptr (GError) error = NULL;
  g_autoptr (VpPuppet) puppet = NULL;
  g_autofree VpMouthShape *shapes = NULL;
  g_autofree VpMouthMeasure *measures = NULL;
  g_autofree gchar *text = NULL;
  gint gw = 900, gh = 600, pw = 1000, ph = 360;
  const char *audio;
  int rc = VP_EXIT_OK;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Examples:\n"
      "  voicepuppet inspect actor.puppet\n"
      "  voicepuppet inspect actor.puppet speech.wav -d pictures/\n"
      "  voicepuppet inspect actor.puppet --graph machine.svg --faces faces.png\n\n"
      "Prints the states, perplexity and context of every part, the training metadata and\n"
      "the voice features; the pictures are the state machine (edge width by transition\n"
      "probability, needs Graphviz), the mean face of every state (the paper's fig. 5) and the\n"
      "mouth opening over an utterance with its states and mouth cues.\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (argc < 2 || argc > 3)
    return vp_cli_usage_error (cmd, argc < 2 ? "give the puppet to inspect" : "too many arguments");
  audio = argc == 3 ? argv[2] : NULL;
  if (audio && from_states)
    return vp_cli_usage_error (cmd, "give AUDIO or --from-states, not both");
  if (plot && !audio && !from_states)
    return vp_cli_usage_error (cmd, "--plot needs an utterance: AUDIO or --from-states FILE");
  if (graph_size && !vp_cli_parse_size (graph_size, &gw, &gh))
    return vp_cli_usage_error (cmd, "--graph-size '%s' is not a size like 900x600", graph_size);
  if (plot_size && !vp_cli_parse_size (plot_size, &pw, &ph))
    return vp_cli_usage_error (cmd, "--plot-size '%s' is not a size like 1000x360", plot_size);
  if (ph < 160)
    return vp_cli_usage_error (cmd, "--plot-size: the plot needs at least 160 pixels of height");
  if (cell < 32 || cell > 2048)
    return vp_cli_usage_error (cmd, "--cell must be between 32 and 2048");
  if (!(min_prob >= 0 && min_prob <= 1))
    return vp_cli_usage_error (cmd, "--min-prob must be between 0 and 1");

  puppet = vp_cli_load_puppet (cmd, argv[1]);
  if (puppet == NULL)
    return VP_EXIT_FAILURE;
  shapes = g_new0 (VpMouthShape, vp_puppet_total_states (puppet));
  measures = g_new0 (VpMouthMeasure, vp_puppet_total_states (puppet));
  vp_puppet_state_shapes (puppet, NULL, measures, shapes);
  text = summary (puppet, argv[1], shapes, measures, json);
  if (!common.quiet) {   /* -q: the pictures only */
    fputs (text, stdout);
    fflush (stdout);
  }

  if (dir != NULL) {
    if (g_mkdir_with_parents (dir, 0777) != 0)
      return vp_cli_fail (cmd, "cannot create %s: %s", dir, g_strerror (errno));
    if (graph == NULL)
      graph = g_build_filename (dir, "states.png", NULL);
    if (faces == NULL)
      faces = g_build_filename (dir, "faces.png", NULL);
    if (plot == NULL && (audio || from_states))
      plot = g_build_filename (dir, "mouth.png", NULL);
  }
  if (graph != NULL) {
    if (!vp_draw_state_machine (puppet, shapes, min_prob, (guint) gw, (guint) gh, graph, &error))
      return vp_cli_fail (cmd, "%s", error->message);
    if (!common.quiet && !json)
      fprintf (stderr, "wrote %s\n", graph);
  }
  if (faces != NULL) {
    if (!vp_draw_state_faces (puppet, shapes, (guint) cell, faces, &error))
      return vp_cli_fail (cmd, "%s", error->message);
    if (!common.quiet && !json)
      fprintf (stderr, "wrote %s\n", faces);
  }
  if (plot != NULL) {
    VpCliSynth syn;
    g_autoptr (GArray) cues = NULL;
    g_autofree gchar *title = NULL;

    vp_cli_synth_init (&syn);
    syn.cmd = cmd;
    syn.common = &common;
    syn.puppet = puppet;
    syn.puppet_location = argv[1];
    if (from_states) {
      g_autofree gchar *tsv = NULL;
      g_autoptr (VpStateTrack) track = NULL;

      if ((tsv = vp_cli_read_text (from_states, "a state track", &error)) == NULL)
        return vp_cli_fail (cmd, "%s", error->message);
      track = vp_state_track_read_tsv (tsv, puppet, from_states, &error);
      if (track == NULL)
        return vp_cli_fail (cmd, "%s", error->message);
      rc = vp_cli_synth_from_states (&syn, track);
    } else {
      rc = vp_cli_synth_from_audio (&syn, audio);
    }
    if (rc != VP_EXIT_OK) {
      vp_cli_synth_clear (&syn);
      return rc;
    }
    cues = vp_mouth_cues_from_states (syn.states, puppet, shapes, 0.05);
    title = g_strdup_printf ("mouth opening: %s", audio ? audio : from_states);
    if (!vp_draw_mouth_plot (puppet, syn.face, syn.states, cues, (guint) pw, (guint) ph, title,
            plot, &error))
      rc = vp_cli_fail (cmd, "%s", error->message);
    else if (!common.quiet && !json)
      fprintf (stderr, "wrote %s\n", plot);
    vp_cli_synth_clear (&syn);
  }
  return rc;
}
