/* voicepuppet CLI — `demo` (synthesise a face from voice features generated
 * from the puppet's own voice model) and `make-puppet` (write the built-in
 * puppet, optionally with a voice fitted to a sound file). */
#include "config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <gst/gst.h>
#include <gst/app/gstappsrc.h>
#include <gst/app/gstappsink.h>

#include "export/vp-voice-fit.h"
#include "model/vp-analyzer.h"
#include "model/vp-puppet.h"
#include "model/vp-sample.h"
#include "vp-caps.h"
#include "vp-cmds.h"
#include "vp-common.h"

/* Pops bus messages; returns FALSE (after printing it) on an error. */
static gboolean
check_bus (GstElement *pipeline, gboolean *eos)
{
  GstBus *bus = gst_element_get_bus (pipeline);
  GstMessage *msg;
  gboolean ok = TRUE;

  while ((msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR | GST_MESSAGE_EOS | GST_MESSAGE_WARNING))) {
    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS) {
      *eos = TRUE;
    } else {
      GError *err = NULL;
      gchar *dbg = NULL;
      gboolean is_error = GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR;

      if (is_error)
        gst_message_parse_error (msg, &err, &dbg);
      else
        gst_message_parse_warning (msg, &err, &dbg);
      fprintf (stderr, "%s: %s\n", is_error ? "error" : "warning", err->message);
      if (dbg && g_getenv ("VP_DEBUG"))
        fprintf (stderr, "  (%s)\n", dbg);
      g_clear_error (&err);
      g_free (dbg);
      if (is_error)
        ok = FALSE;
    }
    gst_message_unref (msg);
  }
  gst_object_unref (bus);
  return ok;
}

static GstPadProbeReturn
collect_states (GstPad *pad, GstPadProbeInfo *info, gpointer user_data)
{
  GArray *states = user_data;
  GstBuffer *buf;
  guint32 s;

  if (info->type & GST_PAD_PROBE_TYPE_BUFFER_LIST) {
    GstBufferList *list = GST_PAD_PROBE_INFO_BUFFER_LIST (info);

    for (guint i = 0; i < gst_buffer_list_length (list); i++) {
      gst_buffer_extract (gst_buffer_list_get (list, i), 0, &s, sizeof (s));
      g_array_append_val (states, s);
    }
  } else {
    buf = GST_PAD_PROBE_INFO_BUFFER (info);
    gst_buffer_extract (buf, 0, &s, sizeof (s));
    g_array_append_val (states, s);
  }
  return GST_PAD_PROBE_OK;
}

int
cmd_demo (int argc, char **argv)
{
  gchar *output = NULL, *puppet_loc = NULL, *fps = NULL;
  gdouble seconds = 10.0, exaggeration = 1.0;
  gint seed = 1, latency = 0;
  gboolean print_pipeline = FALSE;
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "Trajectory CSV to write (default trajectory.csv)", "FILE" },
    { "puppet", 'p', 0, G_OPTION_ARG_STRING, &puppet_loc, "Puppet file, or builtin / builtin-split (default builtin)", "PUPPET" },
    { "seconds", 's', 0, G_OPTION_ARG_DOUBLE, &seconds, "Length of the generated voice (default 10)", "S" },
    { "seed", 0, 0, G_OPTION_ARG_INT, &seed, "Random seed of the generated voice (default 1)", "N" },
    { "framerate", 'r', 0, G_OPTION_ARG_STRING, &fps, "Output frame rate, e.g. 60/1 (default: the puppet's)", "N/D" },
    { "latency", 0, 0, G_OPTION_ARG_INT, &latency, "Fixed-lag decoding and synthesis, in ms (default 0: whole utterance)", "MS" },
    { "exaggeration", 'x', 0, G_OPTION_ARG_DOUBLE, &exaggeration, "Scale the motion (default 1)", "X" },
    { "print-pipeline", 0, 0, G_OPTION_ARG_NONE, &print_pipeline, "Print the pipeline that runs", NULL },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("- synthesise a face from generated voice");
  g_autoptr (GError) error = NULL;
  g_autoptr (VpPuppet) puppet = NULL;
  g_autofree gchar *desc = NULL;
  g_autofree float *features = NULL;
  g_autofree guint *truth = NULL;
  GstElement *pipeline = NULL, *src, *sink, *viterbi;
  GArray *states = g_array_new (FALSE, FALSE, sizeof (guint32));
  FILE *out = NULL;
  guint T, n_faces = 0, n_points, agree = 0;
  gint rc = 1;
  gboolean eos = FALSE;
  GstCaps *caps;
  GstPad *vpad;

  g_option_context_add_main_entries (ctx, entries, NULL);
  g_option_context_set_description (ctx,
      "Example:\n  voicepuppet demo -o trajectory.csv --seconds 5 --framerate 60/1\n\n"
      "Generates voice features from the puppet's own voice model, runs\n"
      "vpviterbi ! vpgeodesic on them and writes one CSV row per output frame:\n"
      "frame, time (s), confidence, then x,y of every landmark (normalised face frame).\n");
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    fprintf (stderr, "voicepuppet demo: %s\n", error->message);
    return 2;
  }
  if (output == NULL)
    output = g_strdup ("trajectory.csv");
  if (puppet_loc == NULL)
    puppet_loc = g_strdup (VP_PUPPET_BUILTIN);
  if (!(seconds > 0 && seconds <= 24 * 3600)) {
    fprintf (stderr, "voicepuppet demo: --seconds must be between 0 and 86400\n");
    return 2;
  }
  if (latency < 0 || latency > 60000) {
    fprintf (stderr, "voicepuppet demo: --latency must be between 0 and 60000 ms\n");
    return 2;
  }
  if (!(exaggeration >= 0 && exaggeration <= 10)) {
    fprintf (stderr, "voicepuppet demo: --exaggeration must be between 0 and 10\n");
    return 2;
  }
  {
    gint n, d;

    if (fps != NULL && !vp_cli_parse_fraction (fps, &n, &d)) {
      fprintf (stderr, "voicepuppet demo: --framerate must be N/D frames per second, from 1 to "
          "1000 (e.g. 60/1 or 30000/1001)\n");
      return 2;
    }
  }

  puppet = vp_element_load_puppet (puppet_loc, &error);
  if (puppet == NULL) {
    fprintf (stderr, "voicepuppet demo: cannot load puppet %s: %s\n", puppet_loc, error->message);
    return 1;
  }
  if (vp_puppet_input_dims (puppet) != puppet->voice_dims) {
    fprintf (stderr, "voicepuppet demo: the puppet %s reads its voice through a spliced-context "
        "front end, so the demo cannot feed it voice sampled from its model; drive it from audio "
        "with 'voicepuppet export' or 'voicepuppet animate' instead\n", puppet_loc);
    return 1;
  }
  T = (guint) (seconds * puppet->fps_n / puppet->fps_d + 0.5);
  n_points = puppet->n_points;
  features = g_new (float, (gsize) T * puppet->voice_dims);
  truth = g_new (guint, T);
  vp_puppet_sample_voice (puppet, (guint32) seed, T, features, truth);

  {
    g_autofree gchar *loc_q = vp_cli_quote (puppet_loc);

    desc = g_strdup_printf ("appsrc name=src format=time ! vpviterbi name=viterbi puppet=%s "
        "latency=%d ! vpgeodesic puppet=%s latency=%d exaggeration=%g ! %s%s%s ! appsink name=sink "
        "sync=false", loc_q, latency, loc_q, latency, exaggeration, VP_FACE_MEDIA_TYPE,
        fps ? ",framerate=" : "", fps ? fps : "");
  }
  if (print_pipeline)
    printf ("gst-launch-1.0 %s\n", desc);
  pipeline = gst_parse_launch (desc, &error);
  if (pipeline == NULL || error != NULL) {
    /* (a link error still returns a pipeline, which would never start) */
    fprintf (stderr, "voicepuppet demo: cannot build the pipeline: %s\n",
        error ? error->message : "unknown error");
    goto done;
  }
  src = gst_bin_get_by_name (GST_BIN (pipeline), "src");
  sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  viterbi = gst_bin_get_by_name (GST_BIN (pipeline), "viterbi");
  vpad = gst_element_get_static_pad (viterbi, "src");
  gst_pad_add_probe (vpad, GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST,
      collect_states, states, NULL);
  gst_object_unref (vpad);
  gst_object_unref (viterbi);

  {
    VpFeaturesInfo fi;

    vp_features_info_init (&fi);
    fi.n_dims = (gint) puppet->voice_dims;
    fi.fps_n = puppet->fps_n;
    fi.fps_d = puppet->fps_d;
    caps = vp_features_info_to_caps (&fi);
    gst_app_src_set_caps (GST_APP_SRC (src), caps);
    gst_caps_unref (caps);
  }

  out = fopen (output, "w");
  if (out == NULL) {
    fprintf (stderr, "voicepuppet demo: cannot write %s: %s\n", output, g_strerror (errno));
    gst_object_unref (src);
    gst_object_unref (sink);
    goto done;
  }
  fprintf (out, "frame,time,confidence");
  for (guint i = 0; i < n_points; i++)
    fprintf (out, ",x%u,y%u", puppet->point_ids[i], puppet->point_ids[i]);
  fprintf (out, "\n");

  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  for (guint t = 0; t < T; t++) {
    gsize bytes = sizeof (float) * puppet->voice_dims;
    GstBuffer *buf = gst_buffer_new_memdup (features + (gsize) t * puppet->voice_dims, bytes);

    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, puppet->fps_n, puppet->fps_d);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (t, puppet->fps_n, puppet->fps_d);
    GST_BUFFER_OFFSET (buf) = t;
    gst_app_src_push_buffer (GST_APP_SRC (src), buf);
  }
  gst_app_src_end_of_stream (GST_APP_SRC (src));

  rc = 0;
  while (!eos) {
    GstSample *sample = gst_app_sink_try_pull_sample (GST_APP_SINK (sink), 100 * GST_MSECOND);

    if (sample != NULL) {
      GstBuffer *buf = gst_sample_get_buffer (sample);
      GstMapInfo map;

      if (gst_buffer_map (buf, &map, GST_MAP_READ)) {
        const VpFaceHeader *hdr = (const VpFaceHeader *) map.data;
        const float *pts = (const float *) (map.data + sizeof (VpFaceHeader));

        fprintf (out, "%" G_GUINT64_FORMAT ",%.6f,%.4f", GST_BUFFER_OFFSET (buf),
            (double) GST_BUFFER_PTS (buf) / GST_SECOND, hdr->confidence);
        for (guint i = 0; i < 2 * n_points; i++)
          fprintf (out, ",%.6f", pts[i]);
        fprintf (out, "\n");
        gst_buffer_unmap (buf, &map);
        n_faces++;
      }
      gst_sample_unref (sample);
      continue;
    }
    if (gst_app_sink_is_eos (GST_APP_SINK (sink)))
      eos = TRUE;
    if (!check_bus (pipeline, &eos)) {
      rc = 1;
      break;
    }
  }
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (sink);

  if (fclose (out) != 0 && rc == 0) {
    fprintf (stderr, "voicepuppet demo: writing %s failed\n", output);
    rc = 1;
  }
  out = NULL;
  if (rc == 0) {
    for (guint t = 0; t < MIN (T, states->len); t++)
      agree += g_array_index (states, guint32, t) == truth[t];
    printf ("voicepuppet demo: %u voice frames -> %u face frames written to %s\n", T, n_faces,
        output);
    printf ("  Viterbi recovered %.1f%% of the generating states\n",
        T > 0 ? 100.0 * agree / T : 0.0);
  }

done:
  if (out)
    fclose (out);
  if (pipeline)
    gst_object_unref (pipeline);
  g_array_unref (states);
  g_free (output);
  g_free (puppet_loc);
  g_free (fps);
  return rc;
}

int
cmd_make_puppet (int argc, char **argv)
{
  const char *cmd = "make-puppet";
  gchar *output = NULL;
  g_autofree gchar *voice_from = NULL, *kinds = NULL;
  gboolean split = FALSE;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "Puppet file to write", "FILE" },
    { "split", 0, 0, G_OPTION_ARG_NONE, &split, "Separate upper- and lower-face models", NULL },
    { "voice-from", 0, 0, G_OPTION_ARG_FILENAME, &voice_from, "Give the puppet a rough voice model fitted to this sound file (mouth opens with loudness), so it can be driven by audio", "AUDIO" },
    { "kinds", 'k', 0, G_OPTION_ARG_STRING, &kinds, "With --voice-from: feature groups (default: vpfeatures' default; must include bands)", "LIST" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("- write the built-in puppet");
  g_autoptr (GError) error = NULL;
  g_autoptr (VpPuppet) puppet = NULL;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx, "Example:\n  voicepuppet make-puppet -o builtin.puppet\n"
      "  voicepuppet make-puppet --voice-from speech.wav -o talking.puppet\n\n"
      "The built-in puppet's voice model is synthetic (8 dimensions, kinds 'builtin'); with\n"
      "--voice-from its states get voice Gaussians of vpfeatures' real features, ranked by\n"
      "loudness, so 'voicepuppet export' and 'animate' can drive it from a sound file.\n");
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    fprintf (stderr, "voicepuppet make-puppet: %s\n", error->message);
    return 2;
  }
  if (output == NULL) {
    fprintf (stderr, "voicepuppet make-puppet: give the file to write with -o FILE\n");
    return 2;
  }
  if (argc > 1) {
    g_free (output);
    return vp_cli_usage_error (cmd, "unexpected argument '%s'", argv[1]);
  }
  if (kinds != NULL && voice_from == NULL) {
    g_free (output);
    return vp_cli_usage_error (cmd, "--kinds only goes with --voice-from");
  }
  puppet = vp_puppet_new_builtin (split ? 2 : 1);
  if (voice_from != NULL) {
    g_autoptr (GArray) data = NULL;
    g_autofree gchar *props = NULL, *kinds_str = NULL;
    VpFeaturesConfig cfg;
    VpFeatures *f;
    guint n_dims = 0;
    gint fn, fd, energy;
    int rc;

    if (!vp_cli_features_config (kinds, 0, &cfg, &props, &error)) {
      g_free (output);
      return vp_cli_usage_error (cmd, "--kinds: %s", error->message);
    }
    if (!(cfg.kinds & VP_FEATURE_BANDS)) {
      g_free (output);
      return vp_cli_usage_error (cmd, "--kinds must include bands (the loudness the voice is fitted by)");
    }
    cfg.sample_rate = 16000;
    f = vp_features_new (&cfg, NULL);
    energy = vp_features_group_offset (f, VP_FEATURE_BANDS) + 2;   /* E_tot */
    vp_features_free (f);
    kinds_str = vp_feature_kinds_to_string (cfg.kinds);
    rc = vp_cli_collect_features (cmd, &common, voice_from, props, "30000/1001", &data, &n_dims,
        &fn, &fd);
    if (rc != VP_EXIT_OK) {
      g_free (output);
      return rc;
    }
    if (!vp_puppet_fit_voice_by_energy (puppet, (const float *) data->data, data->len / n_dims,
            n_dims, kinds_str, (guint) energy, &error)) {
      g_free (output);
      return vp_cli_fail (cmd, "%s: %s", voice_from, error->message);
    }
  }
  if (!vp_puppet_validate (puppet, &error) || !vp_puppet_save (puppet, output, &error)) {
    fprintf (stderr, "voicepuppet make-puppet: %s\n", error->message);
    g_free (output);
    return 1;
  }
  printf ("wrote %s\n", output);
  g_free (output);
  return 0;
}
