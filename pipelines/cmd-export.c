/* voicepuppet CLI — `features` and `export`. */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <gst/app/gstappsink.h>

#include "audio/vp-features.h"
#include "export/vp-controls.h"
#include "export/vp-blendshapes.h"
#include "export/vp-cues.h"
#include "export/vp-track.h"
#include "vp-caps.h"
#include "vp-cli.h"
#include "vp-cli-synth.h"
#include "vp-cmds.h"

/* ---- features ------------------------------------------------------------ */

typedef struct {
  GArray *data;         /* float */
  guint   n_dims;
  gint    fps_n, fps_d;
  volatile gint n;
} FeatSink;

static GstFlowReturn
feat_new_sample (GstAppSink *sink, gpointer user_data)
{
  FeatSink *fs = user_data;
  GstSample *sample = gst_app_sink_pull_sample (sink);
  VpFeaturesInfo info;
  GstMapInfo map;
  GstBuffer *buf;

  if (sample == NULL)
    return GST_FLOW_EOS;
  vp_features_info_init (&info);
  if (gst_sample_get_caps (sample) && vp_features_info_from_caps (&info, gst_sample_get_caps (sample))) {
    fs->n_dims = (guint) info.n_dims;
    fs->fps_n = info.fps_n;
    fs->fps_d = info.fps_d;
  }
  vp_features_info_clear (&info);
  buf = gst_sample_get_buffer (sample);
  if (fs->n_dims > 0 && gst_buffer_map (buf, &map, GST_MAP_READ)) {
    guint n = map.size / (sizeof (float) * fs->n_dims);

    g_array_append_vals (fs->data, map.data, n * fs->n_dims);
    gst_buffer_unmap (buf, &map);
    g_atomic_int_add (&fs->n, (gint) n);
  }
  gst_sample_unref (sample);
  return GST_FLOW_OK;
}

/* Runs AUDIO → vpfeatures (with props) → memory. Shared with make-puppet --voice-from. */
int
vp_cli_collect_features (const char *cmd, const VpCliCommon *common, const char *input,
                         const char *props, const char *rate, GArray **data, guint *n_dims,
                         gint *fps_n, gint *fps_d)
{
  static const char *const needed[] = { "vpfeatures", NULL };
  g_autoptr (GError) error = NULL;
  g_autofree gchar *uri = NULL, *src = NULL, *desc = NULL;
  GstElement *pipeline, *sink, *features;
  GstAppSinkCallbacks cb = { 0 };
  FeatSink fs = { 0 };
  VpCliRun run = { 0 };
  int rc;

  if (!vp_cli_require (cmd, needed))
    return VP_EXIT_FAILURE;
  uri = vp_cli_input_uri (input, VP_CLI_WANT_AUDIO, NULL, &error);
  if (uri == NULL)
    return vp_cli_fail (cmd, "%s", error->message);
  src = vp_cli_audio_source (uri);
  desc = g_strdup_printf ("%s ! vpfeatures name=features %s ! %s%s%s ! appsink name=sink "
      "sync=false", src, props, VP_FEATURES_MEDIA_TYPE, rate ? ",framerate=" : "",
      rate ? rate : "");
  pipeline = vp_cli_launch (cmd, common, desc);
  if (pipeline == NULL)
    return VP_EXIT_FAILURE;
  fs.data = g_array_new (FALSE, FALSE, sizeof (float));
  sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  features = gst_bin_get_by_name (GST_BIN (pipeline), "features");
  cb.new_sample = feat_new_sample;
  gst_app_sink_set_callbacks (GST_APP_SINK (sink), &cb, &fs, NULL);
  run.cmd = cmd;
  run.label = cmd;
  run.common = common;
  run.position_element = features;
  rc = vp_cli_run (&run, pipeline);
  gst_object_unref (features);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  if (rc == VP_EXIT_OK && fs.n_dims == 0)
    rc = vp_cli_fail (cmd, "%s gave no audio (is it a sound file?)", input);
  if (rc != VP_EXIT_OK) {
    g_array_unref (fs.data);
    return rc;
  }
  *data = fs.data;
  *n_dims = fs.n_dims;
  *fps_n = fs.fps_n;
  *fps_d = fs.fps_d;
  return VP_EXIT_OK;
}

/* "kinds=a+b lpc-order=N" for vpfeatures, and a configuration for the names. */
gboolean
vp_cli_features_config (const char *kinds_str, guint lpc_order, VpFeaturesConfig *cfg,
                        gchar **props, GError **error)
{
  guint kinds = VP_FEATURE_DEFAULT;
  GString *s;

  if (kinds_str != NULL && !vp_feature_kinds_from_string (kinds_str, &kinds, error))
    return FALSE;
  if (kinds == 0) {
    g_set_error (error, G_OPTION_ERROR, G_OPTION_ERROR_BAD_VALUE, "no feature kinds selected");
    return FALSE;
  }
  vp_features_config_init (cfg);
  cfg->kinds = kinds;
  cfg->lpc_order = lpc_order;
  s = g_string_new ("kinds=");
  for (guint b = 0; b < VP_FEATURE_N_KINDS; b++)
    if (kinds & (1u << b))
      g_string_append_printf (s, "%s%s", s->len > 6 ? "+" : "", vp_feature_kind_name (1u << b));
  if (lpc_order)
    g_string_append_printf (s, " lpc-order=%u", lpc_order);
  *props = g_string_free (s, FALSE);
  return TRUE;
}

int
cmd_features (int argc, char **argv)
{
  const char *cmd = "features";
  g_autofree gchar *output = NULL, *kinds = NULL, *rate = NULL, *format = NULL;
  gint lpc_order = 0;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "File to write: .csv (default) or .f32 (raw x-vp-features frames)", "FILE" },
    { "kinds", 'k', 0, G_OPTION_ARG_STRING, &kinds, "Feature groups, e.g. lpc-cepstra,rasta-plp,formants,bands (default), all, or any of lpc, plp", "LIST" },
    { "lpc-order", 0, 0, G_OPTION_ARG_INT, &lpc_order, "LPC order at 16 kHz (default 18)", "N" },
    { "framerate", 'r', 0, G_OPTION_ARG_STRING, &rate, "Feature frames per second (default 30000/1001)", "N/D" },
    { "format", 'f', 0, G_OPTION_ARG_STRING, &format, "csv or f32 (default: from the extension)", "FMT" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("AUDIO - acoustic features of a sound file");
  g_autoptr (GError) error = NULL;
  g_autoptr (GArray) data = NULL;
  g_autofree gchar *props = NULL;
  VpFeaturesConfig cfg;
  VpFeatures *names = NULL;
  guint n_dims = 0;
  gint fn = 0, fd = 1;
  FILE *out;
  g_autofree gchar *part = NULL;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Example:\n  voicepuppet features speech.wav -o features.csv\n\n"
      "Runs uridecodebin ! audioconvert ! audioresample ! vpfeatures on any sound (or the sound\n"
      "of any video) GStreamer can decode, and writes one row per video frame: frame, time (s)\n"
      "and one column per feature dimension (docs/exports.md).\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (argc != 2)
    return vp_cli_usage_error (cmd, argc < 2 ? "give the sound file to analyse"
        : "too many arguments: give one sound file");
  if (output == NULL)
    return vp_cli_usage_error (cmd, "give the file to write with -o FILE");
  if (lpc_order < 0 || lpc_order > 64)
    return vp_cli_usage_error (cmd, "--lpc-order must be between 0 and 64");
  if (rate != NULL && !vp_cli_parse_fraction (rate, &fn, &fd))
    return vp_cli_usage_error (cmd, "--framerate '%s' is not a frame rate like 30000/1001", rate);
  if (format == NULL)
    format = g_strdup (g_str_equal (vp_cli_extension (output), "f32") ? "f32" : "csv");
  if (!g_str_equal (format, "csv") && !g_str_equal (format, "f32"))
    return vp_cli_usage_error (cmd, "--format must be csv or f32, not '%s'", format);
  if (!vp_cli_features_config (kinds, (guint) lpc_order, &cfg, &props, &error))
    return vp_cli_usage_error (cmd, "--kinds: %s", error->message);

  rc = vp_cli_collect_features (cmd, &common, argv[1], props, rate, &data, &n_dims, &fn, &fd);
  if (rc != VP_EXIT_OK)
    return rc;
  out = vp_cli_open_output (cmd, output, &part);
  if (out == NULL)
    return VP_EXIT_FAILURE;
  if (g_str_equal (format, "f32")) {
    fwrite (data->data, sizeof (float), data->len, out);
  } else {
    cfg.sample_rate = 16000;
    names = vp_features_new (&cfg, NULL);
    fprintf (out, "frame,time");
    for (guint d = 0; d < n_dims; d++) {
      const gchar *nm = names && d < vp_features_n_dims (names) ? vp_features_dim_name (names, d) : NULL;

      if (nm)
        fprintf (out, ",%s", nm);
      else
        fprintf (out, ",f%u", d);
    }
    fputc ('\n', out);
    for (guint t = 0; t < data->len / n_dims; t++) {
      fprintf (out, "%u,", t);
      vp_write_number (out, (double) t * fd / fn, 6, FALSE);
      for (guint d = 0; d < n_dims; d++) {
        fputc (',', out);
        fprintf (out, "%.7g", g_array_index (data, float, (gsize) t * n_dims + d));
      }
      fputc ('\n', out);
    }
    g_clear_pointer (&names, vp_features_free);
  }
  if (!vp_cli_close_output (cmd, output, out, part, TRUE))
    return VP_EXIT_FAILURE;
  if (!common.quiet)
    fprintf (stderr, "voicepuppet features: %u frames of %u features (%d/%d fps) written to %s\n",
        data->len / MAX (n_dims, 1), n_dims, fn, fd, output);
  return VP_EXIT_OK;
}

/* ---- export -------------------------------------------------------------- */

/* Output formats of export. */
typedef enum { FMT_CSV, FMT_JSON, FMT_CUES_TSV, FMT_CUES_JSON, FMT_STATES, FMT_BLENDSHAPES } ExportFormat;

static gboolean
format_from_name (const char *name, ExportFormat *fmt)
{
  static const struct { const char *name; ExportFormat fmt; } names[] = {
    { "csv", FMT_CSV }, { "json", FMT_JSON }, { "tsv", FMT_CUES_TSV }, { "cues", FMT_CUES_TSV },
    { "rhubarb", FMT_CUES_TSV }, { "cues.json", FMT_CUES_JSON }, { "cues-json", FMT_CUES_JSON },
    { "rhubarb-json", FMT_CUES_JSON }, { "states", FMT_STATES },
    { "blendshapes", FMT_BLENDSHAPES }, { "blendshapes.csv", FMT_BLENDSHAPES },
    { "arkit", FMT_BLENDSHAPES },
  };

  for (guint i = 0; i < G_N_ELEMENTS (names); i++)
    if (g_ascii_strcasecmp (name, names[i].name) == 0) {
      *fmt = names[i].fmt;
      return TRUE;
    }
  return FALSE;
}

/* Parses --expression: state:N, state:LABEL, FILE.csv[:FRAME]. */
gboolean
vp_cli_expression (const VpPuppet *puppet, const char *spec, gboolean project, float *delta,
                   GError **error)
{
  if (g_str_has_prefix (spec, "state:")) {
    const char *s = spec + 6;
    gint64 state = -1;
    guint K = vp_puppet_total_states (puppet);

    if (g_ascii_isdigit (*s)) {
      gchar *end = NULL;

      state = g_ascii_strtoll (s, &end, 10);
      if (*end != '\0' || state >= K)
        state = -1;
    } else {
      for (guint j = 0; j < K && state < 0; j++)
        if (g_strcmp0 (vp_puppet_state_label (puppet, j), s) == 0)
          state = j;
    }
    if (state < 0) {
      g_set_error (error, G_OPTION_ERROR, G_OPTION_ERROR_BAD_VALUE,
          "--expression %s: the puppet has no such state (0 … %u or a state label)", spec, K - 1);
      return FALSE;
    }
    return vp_expression_from_state (puppet, (guint) state, delta);
  } else {
    g_autofree float *pts = g_new (float, 2 * (gsize) puppet->n_points);

    if (!vp_cli_read_frame (spec, "an expression file", puppet->point_ids, puppet->n_points, pts,
            error))
      return FALSE;
    vp_expression_from_points (puppet, pts, project, delta);
    return TRUE;
  }
}

int
cmd_export (int argc, char **argv)
{
  const char *cmd = "export";
  g_auto (GStrv) outputs = NULL;
  g_autofree gchar *format = NULL, *states_out = NULL, *from_states = NULL, *rate = NULL;
  g_autofree gchar *neutral = NULL;
  g_autoptr (VpBlendRef) bref = NULL;   /* the blendshapes' neutral face */
  g_autofree gchar *expression = NULL, *coords = NULL, *image_size = NULL, *cue_map = NULL;
  g_autofree gchar *shapes = NULL, *cues_from = NULL;
  gdouble exaggeration = 1.0, expr_weight = 1.0, min_cue = 0.05, guide_weight = -1;
  gint latency = 0;
  gboolean weighted = FALSE, no_project = FALSE, blendshapes = FALSE;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME_ARRAY, &outputs, "File to write, repeatable; the format comes from the extension: .csv trajectory, .json trajectory, .tsv Rhubarb mouth cues, .cues.json Rhubarb JSON, .arkit.csv ARKit blendshape weights", "FILE" },
    { "format", 'f', 0, G_OPTION_ARG_STRING, &format, "Force the format of every -o: csv, json, tsv, cues-json, blendshapes, states", "FMT" },
    { "states", 0, 0, G_OPTION_ARG_FILENAME, &states_out, "Also write the state track (TSV with posteriors; edit it and re-synthesise with --from-states)", "FILE" },
    { "from-states", 0, 0, G_OPTION_ARG_FILENAME, &from_states, "Re-synthesise from a state track instead of audio", "FILE" },
    { "neutral", 0, 0, G_OPTION_ARG_FILENAME, &neutral, "The face at rest the blendshapes count from: frame FRAME (default 0) of a landmark CSV (default: from the puppet's states)", "FILE.csv[:FRAME]" },
    { "framerate", 'r', 0, G_OPTION_ARG_STRING, &rate, "Output frame rate (default: the puppet's)", "N/D" },
    { "exaggeration", 'x', 0, G_OPTION_ARG_DOUBLE, &exaggeration, "Scale the motion away from the mean face (default 1)", "X" },
    { "expression", 'e', 0, G_OPTION_ARG_STRING, &expression, "Add a whole-face expression: state:N, state:LABEL, or FILE.csv:FRAME (a frame of a trajectory)", "SPEC" },
    { "expression-weight", 0, 0, G_OPTION_ARG_DOUBLE, &expr_weight, "Weight of the expression (default 1)", "W" },
    { "no-project", 0, 0, G_OPTION_ARG_NONE, &no_project, "Add a frame's expression as it is, not projected onto the puppet's face space", NULL },
    { "latency", 0, 0, G_OPTION_ARG_INT, &latency, "Fixed-lag decoding and synthesis in ms (default 0: whole utterances)", "MS" },
    { "weighted", 0, 0, G_OPTION_ARG_NONE, &weighted, "Posterior-weighted synthesis instead of the single best state path", NULL },
    { "guide-weight", 0, 0, G_OPTION_ARG_DOUBLE, &guide_weight, "How closely the face follows the puppet's voice network next to its states (default: the puppet's, 8; 0: the states alone; with --from-states it also sets how strongly an edited frame is keyed to its new state)", "W" },
    { "coords", 0, 0, G_OPTION_ARG_STRING, &coords, "normalised (default) or image (pixels, head pose applied)", "C" },
    { "image-size", 0, 0, G_OPTION_ARG_STRING, &image_size, "With --coords image: frame size for faces without a head pose (default 640x480)", "WxH" },
    { "min-cue", 0, 0, G_OPTION_ARG_DOUBLE, &min_cue, "Shortest mouth cue in seconds; shorter ones merge (default 0.05)", "S" },
    { "extended-shapes", 0, 0, G_OPTION_ARG_STRING, &shapes, "Extended mouth shapes to use, as Rhubarb's option (default GHX)", "SHAPES" },
    { "cue-map", 0, 0, G_OPTION_ARG_STRING, &cue_map, "Override state shapes, e.g. 3=C,closed=A (implies --cues-from states)", "MAP" },
    { "cues-from", 0, 0, G_OPTION_ARG_STRING, &cues_from, "Mouth cues from the exported face (face, the default: they follow the guide, exaggeration and expressions) or from the decoded states' shapes (states)", "SRC" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("PUPPET [AUDIO] - synthesise face motion and mouth cues from a voice");
  g_autoptr (GError) error = NULL;
  g_autoptr (VpPuppet) puppet = NULL;
  g_autoptr (VpStateTrack) edited = NULL;
  g_autofree VpMouthShape *state_shapes = NULL;
  g_autoptr (GArray) cues = NULL;
  VpTrackWriteOptions wopts;
  VpCueRules rules;
  VpCliSynth syn;
  ExportFormat *fmts = NULL;
  guint n_out;
  gint fps_n = 0, fps_d = 1, iw = 640, ih = 480;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Examples:\n"
      "  voicepuppet export actor.puppet speech.wav -o motion.csv\n"
      "  voicepuppet export actor.puppet speech.wav -o cues.tsv -o motion.json --states states.tsv\n"
      "  voicepuppet export actor.puppet --from-states edited.tsv -o motion.csv -x 1.3 -e state:wide\n\n"
      "Runs uridecodebin ! … ! vpfeatures ! vpviterbi ! vpgeodesic and writes the face trajectory\n"
      "(CSV or JSON), Rhubarb-compatible mouth cues (TSV or JSON, shapes A-H and X) and the state\n"
      "track (docs/exports.md).\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (argc < 2)
    return vp_cli_usage_error (cmd, "give the puppet and the sound file");
  if (from_states == NULL && argc != 3)
    return vp_cli_usage_error (cmd, argc < 3 ? "give the sound file to synthesise from (or --from-states FILE)"
        : "too many arguments");
  if (from_states != NULL && argc != 2)
    return vp_cli_usage_error (cmd, "--from-states replaces the sound file: give only the puppet");
  n_out = outputs ? g_strv_length (outputs) : 0;
  if (n_out == 0 && states_out == NULL)
    return vp_cli_usage_error (cmd, "give the file to write with -o FILE");
  if (format != NULL && n_out > 1)
    return vp_cli_usage_error (cmd, "--format applies to a single -o; use extensions for several");
  fmts = g_newa (ExportFormat, MAX (n_out, 1));
  for (guint i = 0; i < n_out; i++) {
    const char *f = format ? format : vp_cli_extension (outputs[i]);

    if (!format_from_name (f, &fmts[i]))
      return vp_cli_usage_error (cmd, format ? "unknown --format '%s' (csv, json, tsv, cues-json, blendshapes, states)"
          : "cannot tell the format of '%s' from its extension (.csv, .json, .tsv, .cues.json, .arkit.csv), use --format",
          format ? format : outputs[i]);
  }
  for (guint i = 0; i < n_out; i++)
    blendshapes |= fmts[i] == FMT_BLENDSHAPES;
  if (neutral != NULL && !blendshapes)
    return vp_cli_usage_error (cmd, "--neutral sets the blendshapes' face at rest: give a .arkit.csv output");
  if (rate != NULL && !vp_cli_parse_fraction (rate, &fps_n, &fps_d))
    return vp_cli_usage_error (cmd, "--framerate '%s' is not a frame rate like 60/1", rate);
  if (!(exaggeration >= 0 && exaggeration <= 10))
    return vp_cli_usage_error (cmd, "--exaggeration must be between 0 and 10");
  if (guide_weight != -1 && !(guide_weight >= 0 && guide_weight <= 1e6))
    return vp_cli_usage_error (cmd, "--guide-weight must be between 0 and 1000000");
  if (!(expr_weight >= -10 && expr_weight <= 10))
    return vp_cli_usage_error (cmd, "--expression-weight must be between -10 and 10");
  if (latency < 0 || latency > 60000)
    return vp_cli_usage_error (cmd, "--latency must be between 0 and 60000 ms");
  if (!(min_cue >= 0 && min_cue < 10))
    return vp_cli_usage_error (cmd, "--min-cue must be between 0 and 10 s");
  vp_track_write_options_init (&wopts);
  if (coords != NULL) {
    if (g_str_equal (coords, "image"))
      wopts.coords = VP_COORDS_IMAGE;
    else if (!g_str_equal (coords, "normalised") && !g_str_equal (coords, "normalized"))
      return vp_cli_usage_error (cmd, "--coords must be normalised or image");
  }
  if (image_size != NULL && !vp_cli_parse_size (image_size, &iw, &ih))
    return vp_cli_usage_error (cmd, "--image-size '%s' is not a size like 640x480", image_size);
  wopts.place_x = iw / 2.0;
  wopts.place_y = ih / 2.0;
  wopts.place_scale = MIN (iw, ih) / 5.0;
  if (cues_from != NULL && !g_str_equal (cues_from, "face") && !g_str_equal (cues_from, "states"))
    return vp_cli_usage_error (cmd, "--cues-from must be face or states");
  if (cue_map != NULL && cues_from != NULL && g_str_equal (cues_from, "face"))
    return vp_cli_usage_error (cmd, "--cue-map sets the states' shapes: use it with --cues-from states");
  vp_cue_rules_init (&rules);
  if (shapes != NULL) {
    if (strspn (shapes, "GHX") != strlen (shapes))
      return vp_cli_usage_error (cmd, "--extended-shapes takes letters among G, H and X");
    rules.shapes = shapes;
  }

  puppet = vp_cli_load_puppet (cmd, argv[1]);
  if (puppet == NULL)
    return VP_EXIT_FAILURE;
  /* the blendshapes' neutral face before the synthesis: a bad --neutral stops at once */
  if (blendshapes) {
    bref = neutral ? vp_cli_neutral_face (neutral, puppet->point_ids, puppet->n_points, &error)
        : vp_blend_ref_new_from_puppet (puppet, &error);
    if (bref == NULL)
      return vp_cli_fail (cmd, neutral ? "--neutral %s: %s" : "no blendshapes from %s: %s",
          neutral ? neutral : argv[1], error->message);
  }
  state_shapes = g_new0 (VpMouthShape, vp_puppet_total_states (puppet));
  vp_puppet_state_shapes (puppet, &rules, NULL, state_shapes);
  if (cue_map != NULL && !vp_cue_map_parse (puppet, cue_map, state_shapes, &error))
    return vp_cli_usage_error (cmd, "--cue-map: %s", error->message);

  {
    g_autofree float *delta = NULL;

    if (expression != NULL) {
      delta = g_new (float, 2 * (gsize) puppet->n_points);
      if (!vp_cli_expression (puppet, expression, !no_project, delta, &error))
        return vp_cli_fail (cmd, "%s", error->message);
    }

    vp_cli_synth_init (&syn);
    syn.cmd = cmd;
    syn.common = &common;
    syn.puppet = puppet;
    syn.puppet_location = argv[1];
    syn.exaggeration = exaggeration;
    syn.latency_ms = (guint) latency;
    syn.weighted = weighted;
    syn.guide_weight = guide_weight;
    syn.fps_n = fps_n;
    syn.fps_d = fps_d;
    if (from_states != NULL) {
      g_autofree gchar *text = NULL;

      if ((text = vp_cli_read_text (from_states, "a state track", &error)) == NULL)
        return vp_cli_fail (cmd, "%s", error->message);
      edited = vp_state_track_read_tsv (text, puppet, from_states, &error);
      if (edited == NULL)
        return vp_cli_fail (cmd, "%s", error->message);
      if (weighted)
        return vp_cli_usage_error (cmd, "--weighted needs posteriors, which an edited state track has not");
      rc = vp_cli_synth_from_states (&syn, edited);
    } else {
      rc = vp_cli_synth_from_audio (&syn, argv[2]);
    }
    if (rc != VP_EXIT_OK) {
      vp_cli_synth_clear (&syn);
      return rc;
    }
    if (delta != NULL)
      vp_face_track_add_expression (syn.face, delta, expr_weight);
  }
  vp_face_track_set_states (syn.face, (const guint32 *) syn.states->states->data,
      syn.states->n_parts, vp_state_track_n_frames (syn.states), syn.states->fps_n,
      syn.states->fps_d);
  /* from the face unless the states' shapes are asked for (or overridden) */
  if (cue_map == NULL && (cues_from == NULL || g_str_equal (cues_from, "face")))
    cues = vp_mouth_cues_from_faces (syn.face, syn.states, puppet, &rules, min_cue);
  if (cues == NULL && cue_map == NULL && (cues_from == NULL || g_str_equal (cues_from, "face"))
      && !common.quiet)
    fprintf (stderr, "voicepuppet export: the face has no measurable mouth; mouth cues from "
        "the states\n");
  if (cues == NULL)   /* states asked for, or a face the cues cannot measure */
    cues = vp_mouth_cues_from_states (syn.states, puppet, state_shapes, min_cue);

  rc = VP_EXIT_OK;
  /* every output is written even when another fails */
  for (guint i = 0; i < n_out + (states_out ? 1 : 0); i++) {
    const char *path = i < n_out ? outputs[i] : states_out;
    ExportFormat fmt = i < n_out ? fmts[i] : FMT_STATES;
    g_autofree gchar *part = NULL;
    FILE *out = vp_cli_open_output (cmd, path, &part);
    gboolean ok = FALSE;

    if (out == NULL) {
      rc = VP_EXIT_FAILURE;
      continue;
    }
    switch (fmt) {
      case FMT_CSV: ok = vp_face_track_write_csv (syn.face, out, &wopts, &error); break;
      case FMT_JSON: ok = vp_face_track_write_json (syn.face, out, &wopts, &error); break;
      case FMT_CUES_TSV: ok = vp_mouth_cues_write_tsv (cues, out, &error); break;
      case FMT_CUES_JSON:
        ok = vp_mouth_cues_write_json (cues, from_states ? from_states : argv[2], out, &error);
        break;
      case FMT_STATES: ok = vp_state_track_write_tsv (syn.states, puppet, out, &error); break;
      case FMT_BLENDSHAPES:
        ok = vp_face_track_write_blendshapes_csv (syn.face, bref, out, &error);
        break;
    }
    if (!ok && error != NULL && !ferror (out))   /* not a write error: close_output tells those */
      vp_cli_fail (cmd, "cannot write %s: %s", path, error->message);
    g_clear_error (&error);
    if (!vp_cli_close_output (cmd, path, out, part, ok))
      rc = VP_EXIT_FAILURE;
  }
  if (rc == VP_EXIT_OK && !common.quiet) {
    fprintf (stderr, "voicepuppet export: %u state frames -> %u face frames, %u mouth cues",
        vp_state_track_n_frames (syn.states), vp_face_track_n_frames (syn.face), cues->len);
    for (guint i = 0; i < n_out; i++)
      fprintf (stderr, "%s%s", i ? ", " : "; wrote ", outputs[i]);
    if (states_out)
      fprintf (stderr, "%s%s", n_out ? ", " : "; wrote ", states_out);
    fputc ('\n', stderr);
  }
  vp_cli_synth_clear (&syn);
  return rc;
}
