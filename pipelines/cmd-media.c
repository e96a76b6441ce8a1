/* voicepuppet CLI — the commands on video: `train`, `animate`, `dub`, `track`.
 *
 * They build pipelines from vptrain, facewarp and facetrack; a build without
 * one of them says so ("this build has no facetrack element yet"). Options
 * map to element properties; an option whose property the element does not
 * have is a usage error naming it. */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <gst/app/gstappsrc.h>

#include "export/vp-blendshapes.h"
#include "export/vp-track.h"
#include "face/vp-layout.h"
#include "vp-caps.h"
#include "vp-cli-synth.h"
#include "vp-cmds.h"

/* ---- helpers ------------------------------------------------------------- */

/* A queue that never blocks: the branch waits for another that decodes whole utterances. */
#define UNBOUNDED_QUEUE "queue max-size-buffers=0 max-size-bytes=0 max-size-time=0"

/* The values a property takes, for a message: "1 to 256", "mouth, lower, face". */
static gchar *
describe_values (GParamSpec *ps)
{
  if (G_IS_PARAM_SPEC_UINT (ps))
    return g_strdup_printf ("%u to %u", G_PARAM_SPEC_UINT (ps)->minimum,
        G_PARAM_SPEC_UINT (ps)->maximum);
  if (G_IS_PARAM_SPEC_INT (ps))
    return g_strdup_printf ("%d to %d", G_PARAM_SPEC_INT (ps)->minimum,
        G_PARAM_SPEC_INT (ps)->maximum);
  if (G_IS_PARAM_SPEC_DOUBLE (ps))
    return g_strdup_printf ("%g to %g", G_PARAM_SPEC_DOUBLE (ps)->minimum,
        G_PARAM_SPEC_DOUBLE (ps)->maximum);
  if (G_IS_PARAM_SPEC_ENUM (ps)) {
    GEnumClass *ec = G_PARAM_SPEC_ENUM (ps)->enum_class;
    GString *str = g_string_new (NULL);

    for (guint i = 0; i < ec->n_values; i++)
      g_string_append_printf (str, "%s%s", i ? ", " : "", ec->values[i].value_nick);
    return g_string_free (str, FALSE);
  }
  return g_strdup (g_type_name (ps->value_type));
}

/* Whether the factory's element has the property and takes value for it
 * (its type and range, from the element's own GParamSpec, so the CLI keeps
 * no copy of the ranges); FALSE after a usage message naming option.
 * Loads the plugin. */
static gboolean
prop_check (const char *cmd, const char *factory, const char *prop, const char *value,
            const char *option)
{
  GstElementFactory *f = gst_element_factory_find (factory);
  GstPluginFeature *loaded = f ? gst_plugin_feature_load (GST_PLUGIN_FEATURE (f)) : NULL;
  GObjectClass *klass;
  GParamSpec *ps;
  GValue v = G_VALUE_INIT;
  gboolean ok = TRUE;

  if (f)
    gst_object_unref (f);
  if (loaded == NULL) {
    vp_cli_usage_error (cmd, "%s: this build has no %s", option, factory);
    return FALSE;
  }
  klass = g_type_class_ref (gst_element_factory_get_element_type (GST_ELEMENT_FACTORY (loaded)));
  ps = g_object_class_find_property (klass, prop);
  if (ps == NULL) {
    vp_cli_usage_error (cmd, "%s: this build's %s has no '%s' property", option, factory, prop);
    ok = FALSE;
  } else {
    g_value_init (&v, ps->value_type);
    if (!gst_value_deserialize (&v, value) || g_param_value_validate (ps, &v)) {
      g_autofree gchar *range = describe_values (ps);

      vp_cli_usage_error (cmd, "%s takes %s, not '%s'", option, range, value);
      ok = FALSE;
    }
    g_value_unset (&v);
  }
  g_type_class_unref (klass);
  gst_object_unref (loaded);
  return ok;
}

/* Appends " prop=value" (quoted) when the element has the property and
 * takes the value; FALSE (after a usage message) when not. */
static gboolean
add_prop (GString *s, const char *cmd, const char *factory, const char *prop, const char *value,
          const char *option)
{
  g_autofree gchar *q = NULL;

  if (!prop_check (cmd, factory, prop, value, option))
    return FALSE;
  q = vp_cli_quote (value);
  g_string_append_printf (s, " %s=%s", prop, q);
  return TRUE;
}

/* An integer or double option not given (train's, whose -1 is out of range). */
#define UNSET   G_MININT
#define UNSET_D (-G_MAXDOUBLE)

/* --max-zoom of train, dub and track: facetrack's max-zoom (0: not given). */
#define MAX_ZOOM_HELP "Track faces smaller than ~40 px between the outer eye corners on the frame enlarged up to Z times (default 3; 1: never)"

static gboolean
max_zoom_valid (const char *cmd, gint max_zoom)
{
  if (max_zoom != 0 && (max_zoom < 1 || max_zoom > 3)) {
    vp_cli_usage_error (cmd, "--max-zoom takes 1, 2 or 3");
    return FALSE;
  }
  return TRUE;
}

/* Appends facetrack's max-zoom when one was given. */
static gboolean
add_max_zoom (GString *s, const char *cmd, gint max_zoom)
{
  const char value[2] = { (char) ('0' + max_zoom), '\0' };

  return max_zoom == 0 || add_prop (s, cmd, "facetrack", "max-zoom", value, "--max-zoom");
}

typedef struct {
  const char *exts;          /* ",mp4,m4v," */
  const char *video[4];      /* encoder candidates (first word is the factory) */
  const char *audio[4];      /* NULL entries: no audio; "audioconvert" = raw audio */
  const char *mux;
  const char *parse;         /* optional parser between encoder and muxer */
} Container;

static const Container containers[] = {
  { ",mp4,m4v,", { "x264enc speed-preset=veryfast", "openh264enc", "avenc_mpeg4", NULL },
    { "avenc_aac", "voaacenc", "fdkaacenc", "lamemp3enc" }, "mp4mux", NULL },
  { ",mov,", { "x264enc speed-preset=veryfast", "jpegenc", NULL },
    { "avenc_aac", "voaacenc", "lamemp3enc", NULL }, "qtmux", NULL },
  { ",mkv,", { "x264enc speed-preset=veryfast", "vp8enc deadline=1", NULL },
    { "opusenc", "vorbisenc", "flacenc", NULL }, "matroskamux", NULL },
  { ",webm,", { "vp8enc deadline=1", "vp9enc deadline=1", NULL },
    { "opusenc", "vorbisenc", NULL }, "webmmux", NULL },
  { ",ogv,ogg,", { "theoraenc", NULL }, { "vorbisenc", "opusenc", NULL }, "oggmux", NULL },
  { ",avi,", { "jpegenc", NULL }, { "audioconvert ! audio/x-raw,format=S16LE", NULL }, "avimux", NULL },
};

static gboolean
first_available (const char *const *cands, const char **out)
{
  for (guint i = 0; i < 4 && cands[i] != NULL; i++) {
    g_autofree gchar *factory = g_strndup (cands[i], strcspn (cands[i], " "));

    if (vp_cli_have_element (factory)) {
      *out = cands[i];
      return TRUE;
    }
  }
  return FALSE;
}

/* Whether an image-sequence name holds exactly one frame-number conversion
 * (%d, %05d, %i, %u; %% is a percent sign): multifilesink hands it to printf
 * with the frame number alone, so %s or a second conversion would crash it. */
static gboolean
frame_pattern_ok (const char *s)
{
  guint n = 0;

  for (const char *p = s; *p; p++) {
    if (*p != '%')
      continue;
    if (p[1] == '%') {
      p++;
      continue;
    }
    p++;
    while (*p && strchr ("-+ 0#", *p))
      p++;
    while (g_ascii_isdigit (*p))
      p++;
    if (*p == '\0' || !strchr ("diu", *p))
      return FALSE;
    n++;
  }
  return n == 1;
}

/* The encoding tail of a video pipeline for the output file: sets *video
 * ("videoconvert ! ENC ! queue ! mux.") and *audio ("audioconvert ! ENC ! queue ! mux." or
 * NULL without audio) and *mux ("MUX name=mux ! filesink location=OUT"); the format is
 * output's, the file written location (vp_cli_output_begin) or output. */
static int
encoding_for (const char *cmd, const char *output, const char *location, gboolean with_audio,
              gchar **video, gchar **audio, gchar **mux)
{
  const char *ext = vp_cli_extension (output);
  g_autofree gchar *key = g_strdup_printf (",%s,", ext);
  g_autofree gchar *loc = vp_cli_quote (location ? location : output);
  const char *venc = NULL, *aenc = NULL;

  *video = *audio = *mux = NULL;
  if (strchr (output, '%') != NULL && g_str_equal (ext, "png")) {
    /* an image sequence: frames/%05d.png */
    if (!frame_pattern_ok (output))
      return vp_cli_usage_error (cmd, "'%s': an image sequence's name needs exactly one frame "
          "number, such as frames/%%05d.png (%%%% for a percent sign)", output);
    if (!vp_cli_require (cmd, (const char *const[]) { "pngenc", "multifilesink", NULL }))
      return VP_EXIT_FAILURE;
    *video = g_strdup_printf ("videoconvert ! pngenc ! multifilesink location=%s", loc);
    return VP_EXIT_OK;
  }
  if (g_str_equal (ext, "y4m")) {
    *video = g_strdup_printf ("videoconvert ! y4menc ! filesink location=%s", loc);
    return VP_EXIT_OK;
  }
  for (guint i = 0; i < G_N_ELEMENTS (containers); i++) {
    const Container *c = &containers[i];
    g_autofree gchar *mux_factory = NULL;

    if (strstr (c->exts, key) == NULL)
      continue;
    if (!first_available (c->video, &venc)) {
      g_autofree gchar *f = g_strndup (c->video[0], strcspn (c->video[0], " "));

      vp_cli_require (cmd, (const char *const[]) { f, NULL });
      return VP_EXIT_FAILURE;
    }
    if (with_audio && !first_available (c->audio, &aenc)) {
      g_autofree gchar *f = g_strndup (c->audio[0], strcspn (c->audio[0], " "));

      vp_cli_require (cmd, (const char *const[]) { f, NULL });
      return VP_EXIT_FAILURE;
    }
    mux_factory = g_strdup (c->mux);
    if (!vp_cli_require (cmd, (const char *const[]) { mux_factory, NULL }))
      return VP_EXIT_FAILURE;
    *video = g_strdup_printf ("videoconvert ! %s ! queue ! mux.", venc);
    if (with_audio)
      *audio = g_strdup_printf ("audioconvert ! %s ! queue ! mux.", aenc);
    *mux = g_strdup_printf ("%s name=mux ! filesink location=%s", c->mux, loc);
    return VP_EXIT_OK;
  }
  vp_cli_usage_error (cmd, "cannot tell the video format of '%s' from its extension "
      "(.mp4, .mkv, .webm, .ogv, .avi, .mov, .y4m, or frames/%%05d.png)", output);
  return VP_EXIT_USAGE;
}

/* FALSE (after a usage message) when encoding_for cannot know the format. */
static gboolean
video_output_known (const char *cmd, const char *output)
{
  const char *ext = vp_cli_extension (output);
  g_autofree gchar *key = g_strdup_printf (",%s,", ext);

  if (g_str_equal (ext, "y4m") || (g_str_equal (ext, "png") && strchr (output, '%')))
    return TRUE;
  for (guint i = 0; i < G_N_ELEMENTS (containers); i++)
    if (strstr (containers[i].exts, key) != NULL)
      return TRUE;
  vp_cli_usage_error (cmd, "cannot tell the video format of '%s' from its extension "
      "(.mp4, .mkv, .webm, .ogv, .avi, .mov, .y4m, or frames/%%05d.png)", output);
  return FALSE;
}

static gchar *
quoted_uri (const char *cmd, const char *input, VpCliWants wants, GstClockTime *duration)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *uri = vp_cli_input_uri (input, wants, duration, &error);

  if (uri == NULL) {
    vp_cli_fail (cmd, "%s", error->message);
    return NULL;
  }
  return vp_cli_quote (uri);
}

/* The synthesis chain of a voice for animate and dub: "vpfeatures … ! vpgeodesic … ! face caps". */
static gchar *
synthesis_chain (const char *cmd, const VpPuppet *puppet, const char *puppet_loc,
                 double exaggeration, guint latency, gboolean weighted, double guide_weight,
                 const char *rate)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *props = NULL, *pq = vp_cli_quote (puppet_loc);
  /* guide weight 0: vpviterbi does not run the network at all */
  g_autofree gchar *gw = guide_weight == 0 ? g_strdup (" guide-weight=0")
      : guide_weight > 0 ? g_strdup_printf (" guide-weight=%g", guide_weight) : g_strdup ("");

  if (!vp_cli_features_props (puppet, &props, &error)) {
    vp_cli_fail (cmd, "%s", error->message);
    return NULL;
  }
  return g_strdup_printf ("vpfeatures name=features %s ! vpviterbi puppet=%s latency=%u%s%s ! "
      "vpgeodesic puppet=%s exaggeration=%g latency=%u%s%s ! %s%s%s", props, pq, latency,
      weighted ? " posteriors=true" : "", guide_weight == 0 ? " guide=false" : "", pq,
      exaggeration, latency, weighted ? " weighted=true" : "", gw, VP_FACE_MEDIA_TYPE,
      rate ? ",framerate=" : "", rate ? rate : "");
}

static int
run_pipeline (const char *cmd, const VpCliCommon *common, const char *desc, const char *label,
              const char *position_name)
{
  GstElement *pipeline = vp_cli_launch (cmd, common, desc), *pos = NULL;
  VpCliRun run = { 0 };
  int rc;

  if (pipeline == NULL)
    return VP_EXIT_FAILURE;
  if (position_name)
    pos = gst_bin_get_by_name (GST_BIN (pipeline), position_name);
  run.cmd = cmd;
  run.label = label;
  run.common = common;
  run.position_element = pos;
  rc = vp_cli_run (&run, pipeline);
  if (pos)
    gst_object_unref (pos);
  gst_object_unref (pipeline);
  return rc;
}

/* ---- train --------------------------------------------------------------- */

/* Pushes a landmark track into an appsrc as x-vp-face frames. */
static void
push_face_track (GstElement *src, const VpFaceTrack *t)
{
  VpFaceInfo fi;
  GstCaps *caps;
  gsize fsize;

  vp_face_info_init (&fi);
  fi.n_points = (gint) t->n_points;
  fi.fps_n = t->fps_n;
  fi.fps_d = t->fps_d;
  fi.layout = g_strdup (t->layout);
  caps = vp_face_info_to_caps (&fi);
  gst_app_src_set_caps (GST_APP_SRC (src), caps);
  gst_caps_unref (caps);
  fsize = VP_FACE_INFO_FRAME_SIZE (&fi);
  vp_face_info_clear (&fi);
  for (guint i = 0; i < vp_face_track_n_frames (t); i++) {
    const VpFaceTrackFrame *f = vp_face_track_frame (t, i);
    GstBuffer *buf = gst_buffer_new_allocate (NULL, fsize, NULL);
    VpFaceHeader hdr;
    GstMapInfo map;

    hdr.flags = f->flags;
    hdr.confidence = f->confidence;
    hdr.tx = f->pose[0];
    hdr.ty = f->pose[1];
    hdr.scale = f->pose[2];
    hdr.rotation = f->pose[3];
    gst_buffer_map (buf, &map, GST_MAP_WRITE);
    memcpy (map.data, &hdr, sizeof hdr);
    memcpy (map.data + sizeof hdr, vp_face_track_points (t, i), sizeof (float) * 2 * t->n_points);
    gst_buffer_unmap (buf, &map);
    GST_BUFFER_PTS (buf) = vp_frame_to_time (i, t->fps_n, t->fps_d);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (i, t->fps_n, t->fps_d);
    GST_BUFFER_OFFSET (buf) = i;
    GST_BUFFER_OFFSET_END (buf) = i + 1;
    if (!(f->flags & VP_FACE_FLAG_FOUND))
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_GAP);
    gst_app_src_push_buffer (GST_APP_SRC (src), buf);
  }
  gst_app_src_end_of_stream (GST_APP_SRC (src));
}

int
cmd_train (int argc, char **argv)
{
  const char *cmd = "train";
  g_autofree gchar *output = NULL, *prior = NULL, *kinds = NULL, *rate = NULL;
  g_autofree gchar *landmarks = NULL, *layout = NULL, *context = NULL;
  /* UNSET / UNSET_D: not given (so that -1 is a value out of range, not "unset") */
  gint states = UNSET, seed = UNSET, max_it = UNSET, pca = UNSET, lpc_order = 0;
  gint context_dims = UNSET, network = UNSET, max_zoom = 0;
  gdouble pca_var = UNSET_D, voice_share = UNSET_D;
  gboolean split = FALSE, pose = FALSE, anneal = FALSE, no_context = FALSE, no_network = FALSE;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "Puppet file to write", "FILE" },
    { "states", 0, 0, G_OPTION_ARG_INT, &states, "Initial number of states per part (vptrain default 60; extinction prunes them)", "N" },
    { "prior", 0, 0, G_OPTION_ARG_STRING, &prior, "entropic (the paper, default) or ml (conventional Baum-Welch)", "P" },
    { "seed", 0, 0, G_OPTION_ARG_INT, &seed, "Random seed of the initialisation", "N" },
    { "max-iterations", 0, 0, G_OPTION_ARG_INT, &max_it, "EM iterations per part", "N" },
    { "pca-components", 0, 0, G_OPTION_ARG_INT, &pca, "Face components (default: by --pca-variance)", "N" },
    { "pca-variance", 0, 0, G_OPTION_ARG_DOUBLE, &pca_var, "Fraction of the face shape variance to keep (default 0.97)", "F" },
    { "pca-voice-share", 0, 0, G_OPTION_ARG_DOUBLE, &voice_share, "Of those, keep the components carrying at least this share of the face variance the voice predicts (default 0.01; 0 keeps them all)", "F" },
    { "split", 0, 0, G_OPTION_ARG_NONE, &split, "Separate upper- and lower-face models (the paper's better results)", NULL },
    { "pose", 0, 0, G_OPTION_ARG_NONE, &pose, "Also learn head motion from the voice", NULL },
    { "anneal", 0, 0, G_OPTION_ARG_NONE, &anneal, "Anneal the entropic prior", NULL },
    { "context", 0, 0, G_OPTION_ARG_STRING, &context, "Voice frames the voice model reads around each frame, as offsets (vptrain default -4,-2,0,2,4)", "LIST" },
    { "context-dims", 0, 0, G_OPTION_ARG_INT, &context_dims, "Features the voice context is reduced to by LDA (vptrain default 20)", "N" },
    { "no-context", 0, 0, G_OPTION_ARG_NONE, &no_context, "Plain per-frame voice features (better with very little training speech)", NULL },
    { "network", 0, 0, G_OPTION_ARG_INT, &network, "Hidden units of the voice network that guides the synthesis (vptrain default 128)", "N" },
    { "no-network", 0, 0, G_OPTION_ARG_NONE, &no_network, "No voice network: the states alone drive the face, as in the paper (smaller puppet, faster synthesis, higher error)", NULL },
    { "framerate", 'r', 0, G_OPTION_ARG_STRING, &rate, "Training frame rate (default 30000/1001; videos are resampled to it)", "N/D" },
    { "kinds", 'k', 0, G_OPTION_ARG_STRING, &kinds, "Voice feature groups (default: vpfeatures' default)", "LIST" },
    { "lpc-order", 0, 0, G_OPTION_ARG_INT, &lpc_order, "LPC order of the voice features (default 18)", "N" },
    { "layout", 0, 0, G_OPTION_ARG_STRING, &layout, "facetrack's point layout (default ibug68)", "NAME" },
    { "max-zoom", 0, 0, G_OPTION_ARG_INT, &max_zoom, MAX_ZOOM_HELP, "Z" },
    { "landmarks", 0, 0, G_OPTION_ARG_FILENAME, &landmarks, "Train from a landmark CSV (voicepuppet track, or any tracker in that format) and one sound file instead of video", "CSV" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("VIDEO… - learn a puppet from video of a person speaking");
  g_autoptr (GError) error = NULL;
  g_autofree gchar *props = NULL, *loc = NULL;
  VpFeaturesConfig cfg;
  GString *train;
  GString *desc;
  gint fn = 30000, fd = 1001;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Examples:\n"
      "  voicepuppet train actor.mp4 -o actor.puppet\n"
      "  voicepuppet train take1.mkv take2.mkv take3.mkv --split -o actor.puppet\n"
      "  voicepuppet train --landmarks talk.csv talk.wav -o actor.puppet\n\n"
      "Decodes every video (any container GStreamer reads), tracks the face with facetrack and\n"
      "computes the voice features with vpfeatures, both at the training frame rate, and trains\n"
      "the puppet with vptrain (entropic HMM, remapped to the voice). Several files are joined\n"
      "with concat; each is a separate training sequence. About 3 minutes of varied speech with\n"
      "a steady face make a good puppet (docs/guide.md).\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (output == NULL)
    return vp_cli_usage_error (cmd, "give the puppet file to write with -o FILE");
  if (landmarks == NULL && argc < 2)
    return vp_cli_usage_error (cmd, "give the video(s) to learn from");
  if (landmarks != NULL && argc != 2)
    return vp_cli_usage_error (cmd, "--landmarks takes exactly one sound file");
  if (rate != NULL && !vp_cli_parse_fraction (rate, &fn, &fd))
    return vp_cli_usage_error (cmd, "--framerate '%s' is not a frame rate like 30000/1001", rate);
  if (prior != NULL && !g_str_equal (prior, "entropic") && !g_str_equal (prior, "ml"))
    return vp_cli_usage_error (cmd, "--prior must be entropic or ml");
  /* (the values given go to vptrain through add_prop, which checks them
   * against its properties' ranges; these are ints the CLI takes signed) */
  if ((seed != UNSET && seed < 0) || (states != UNSET && states < 0) || (max_it != UNSET && max_it < 0)
      || (pca != UNSET && pca < 0) || (context_dims != UNSET && context_dims < 0))
    return vp_cli_usage_error (cmd, "--seed, --states, --max-iterations, --pca-components and "
        "--context-dims cannot be negative");
  if (lpc_order < 0 || lpc_order > 64)
    return vp_cli_usage_error (cmd, "--lpc-order must be between 0 and 64");
  if (!max_zoom_valid (cmd, max_zoom))
    return VP_EXIT_USAGE;
  if (landmarks != NULL && (layout != NULL || max_zoom != 0))
    return vp_cli_usage_error (cmd, "--layout and --max-zoom are facetrack's: they do not apply to --landmarks");
  if (no_context && (context != NULL || context_dims != UNSET))
    return vp_cli_usage_error (cmd, "--no-context cannot be combined with --context or --context-dims");
  if (no_network && network != UNSET)
    return vp_cli_usage_error (cmd, "--no-network cannot be combined with --network");
  if (network != UNSET && (network < 1 || network > 4096))
    return vp_cli_usage_error (cmd, "--network must be 1 to 4096 hidden units (--no-network for none)");
  if (context != NULL) {
    g_auto (GStrv) offs = g_strsplit (context, ",", -1);

    for (guint i = 0; offs[i] != NULL; i++) {
      gchar *end = NULL;
      gint64 v = g_ascii_strtoll (g_strstrip (offs[i]), &end, 10);

      if (end == offs[i] || *end != '\0' || v < -100 || v > 100)
        return vp_cli_usage_error (cmd, "--context '%s' is not a list of frame offsets like -4,-2,0,2,4",
            context);
    }
  }
  if (!vp_cli_features_config (kinds, (guint) lpc_order, &cfg, &props, &error))
    return vp_cli_usage_error (cmd, "--kinds: %s", error->message);
  if (!vp_cli_require (cmd, (const char *const[]) { "vptrain", "vpfeatures", NULL }))
    return VP_EXIT_FAILURE;
  if (landmarks == NULL && !vp_cli_require (cmd, (const char *const[]) { "facetrack", NULL }))
    return VP_EXIT_FAILURE;

  /* vptrain and its properties */
  loc = vp_cli_quote (output);
  train = g_string_new (NULL);
  g_string_append_printf (train, "vptrain name=train location=%s", loc);
#define TRAIN_PROP(cond, prop, fmt, val, opt) \
  if (cond) { \
    g_autofree gchar *v_ = g_strdup_printf (fmt, val); \
    if (!add_prop (train, cmd, "vptrain", prop, v_, opt)) { \
      g_string_free (train, TRUE); \
      return VP_EXIT_USAGE; \
    } \
  }
  TRAIN_PROP (states != UNSET, "states", "%d", states, "--states");
  TRAIN_PROP (prior != NULL, "prior", "%s", prior, "--prior");
  TRAIN_PROP (seed != UNSET, "seed", "%d", seed, "--seed");
  TRAIN_PROP (max_it != UNSET, "max-iterations", "%d", max_it, "--max-iterations");
  TRAIN_PROP (pca != UNSET, "pca-components", "%d", pca, "--pca-components");
  TRAIN_PROP (pca_var != UNSET_D, "pca-variance", "%g", pca_var, "--pca-variance");
  TRAIN_PROP (voice_share != UNSET_D, "pca-voice-share", "%g", voice_share, "--pca-voice-share");
  TRAIN_PROP (split, "split", "%s", "true", "--split");
  TRAIN_PROP (pose, "pose", "%s", "true", "--pose");
  TRAIN_PROP (anneal, "anneal", "%s", "true", "--anneal");
  TRAIN_PROP (context != NULL, "context", "%s", context, "--context");
  TRAIN_PROP (no_context, "context", "%s", "", "--no-context");
  TRAIN_PROP (context_dims != UNSET, "context-dims", "%d", context_dims, "--context-dims");
  TRAIN_PROP (network > 0, "network", "%d", network, "--network");
  TRAIN_PROP (no_network, "network", "%d", 0, "--no-network");
#undef TRAIN_PROP

  desc = g_string_new (NULL);
  if (landmarks != NULL) {
    g_autofree gchar *text = NULL, *uri = NULL, *src = NULL;
    g_autoptr (VpFaceTrack) track = NULL;
    GstElement *pipeline, *asrc, *pos;
    VpCliRun run = { 0 };

    if ((text = vp_cli_read_text (landmarks, "a landmark file", &error)) == NULL) {
      g_string_free (train, TRUE);
      g_string_free (desc, TRUE);
      return vp_cli_fail (cmd, "%s", error->message);
    }
    track = vp_face_track_read_csv (text, landmarks, rate ? fn : 0, fd, &error);
    if (track == NULL) {
      g_string_free (train, TRUE);
      g_string_free (desc, TRUE);
      return vp_cli_fail (cmd, "%s", error->message);
    }
    uri = vp_cli_input_uri (argv[1], VP_CLI_WANT_AUDIO, NULL, &error);
    if (uri == NULL) {
      g_string_free (train, TRUE);
      g_string_free (desc, TRUE);
      return vp_cli_fail (cmd, "%s", error->message);
    }
    src = vp_cli_audio_source (uri);
    g_string_append_printf (desc, "appsrc name=faces format=time ! queue ! train.face  "
        "%s ! vpfeatures name=features %s ! %s,framerate=%d/%d ! queue ! train.voice  %s",
        src, props, VP_FEATURES_MEDIA_TYPE, track->fps_n, track->fps_d, train->str);
    pipeline = vp_cli_launch (cmd, &common, desc->str);
    g_string_free (train, TRUE);
    g_string_free (desc, TRUE);
    if (pipeline == NULL)
      return VP_EXIT_FAILURE;
    asrc = gst_bin_get_by_name (GST_BIN (pipeline), "faces");
    pos = gst_bin_get_by_name (GST_BIN (pipeline), "features");
    gst_element_set_state (pipeline, GST_STATE_PAUSED);
    push_face_track (asrc, track);
    run.cmd = cmd;
    run.label = "train";
    run.common = &common;
    run.position_element = pos;
    rc = vp_cli_run (&run, pipeline);
    gst_object_unref (asrc);
    gst_object_unref (pos);
    gst_object_unref (pipeline);
  } else {
    g_autofree gchar *layout_prop = NULL;
    GString *lp = g_string_new (NULL);

    if ((layout != NULL && !add_prop (lp, cmd, "facetrack", "layout", layout, "--layout"))
        || !add_max_zoom (lp, cmd, max_zoom)) {
      g_string_free (lp, TRUE);
      g_string_free (train, TRUE);
      g_string_free (desc, TRUE);
      return VP_EXIT_USAGE;
    }
    layout_prop = g_string_free (lp, FALSE);
    g_string_append_printf (desc,
        "concat name=video ! queue ! videoconvert ! videorate ! video/x-raw,framerate=%d/%d ! "
        "facetrack name=track%s ! fakesink sync=false  track.face ! queue ! train.face  "
        "concat name=audio ! queue ! audioconvert ! audioresample ! "
        "audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! vpfeatures name=features %s ! "
        "%s,framerate=%d/%d ! queue ! train.voice  %s", fn, fd, layout_prop,
        props, VP_FEATURES_MEDIA_TYPE, fn, fd, train->str);
    g_string_free (train, TRUE);
    for (int i = 1; i < argc; i++) {
      g_autofree gchar *uq = quoted_uri (cmd, argv[i], VP_CLI_WANT_AUDIO | VP_CLI_WANT_VIDEO,
          NULL);

      if (uq == NULL) {
        g_string_free (desc, TRUE);
        return VP_EXIT_FAILURE;
      }
      g_string_append_printf (desc, "  uridecodebin uri=%s name=in%d in%d. ! queue ! video/x-raw "
          "! video.  in%d. ! queue ! audio/x-raw ! audio.", uq, i, i, i);
    }
    rc = run_pipeline (cmd, &common, desc->str, "train", "features");
    g_string_free (desc, TRUE);
  }
  if (rc == VP_EXIT_OK && !common.quiet)
    fprintf (stderr, "voicepuppet train: wrote %s (see 'voicepuppet inspect %s')\n", output, output);
  return rc;
}

/* ---- animate ------------------------------------------------------------- */

int
cmd_animate (int argc, char **argv)
{
  const char *cmd = "animate";
  g_autofree gchar *partial = NULL;   /* the video while it is written */
  g_autofree gchar *output = NULL, *image = NULL, *points = NULL, *rate = NULL, *regions = NULL;
  gdouble exaggeration = 1.0, guide_weight = -1;
  gint latency = 0;
  gboolean mesh = FALSE, no_teeth = FALSE, weighted = FALSE;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "Video to write (.mp4, .mkv, .webm, .ogv, .avi, .mov, .y4m or frames/%05d.png)", "FILE" },
    { "image", 'i', 0, G_OPTION_ARG_FILENAME, &image, "The portrait to animate (PNG or JPEG)", "FILE" },
    { "image-points", 0, 0, G_OPTION_ARG_FILENAME, &points, "The portrait's 68 landmarks (default: found automatically)", "FILE" },
    { "framerate", 'r', 0, G_OPTION_ARG_STRING, &rate, "Video frame rate (default: the puppet's)", "N/D" },
    { "exaggeration", 'x', 0, G_OPTION_ARG_DOUBLE, &exaggeration, "Scale the motion (default 1)", "X" },
    { "regions", 0, 0, G_OPTION_ARG_STRING, &regions, "What follows the puppet: mouth, lower, face (default face)", "R" },
    { "latency", 0, 0, G_OPTION_ARG_INT, &latency, "Fixed-lag decoding in ms (default 0: whole utterances)", "MS" },
    { "weighted", 0, 0, G_OPTION_ARG_NONE, &weighted, "Posterior-weighted synthesis: blend the states by their probability instead of following the single best path (smoother, closer to the truth in docs/results.md)", NULL },
    { "guide-weight", 0, 0, G_OPTION_ARG_DOUBLE, &guide_weight, "How closely the face follows the puppet's voice network next to its states (default: the puppet's, 8; 0: the states alone)", "W" },
    { "show-mesh", 0, 0, G_OPTION_ARG_NONE, &mesh, "Draw the warp mesh", NULL },
    { "no-teeth", 0, 0, G_OPTION_ARG_NONE, &no_teeth, "No teeth in the mouth interior", NULL },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("PUPPET AUDIO - animate a portrait with a voice");
  g_autoptr (VpPuppet) puppet = NULL;
  g_autofree gchar *chain = NULL, *venc = NULL, *aenc = NULL, *mux = NULL;
  g_autofree gchar *src = NULL, *uri = NULL;
  g_autoptr (GError) error = NULL;
  GString *warp, *desc;
  gint n, d;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Example:\n  voicepuppet animate actor.puppet speech.wav --image portrait.jpg -o out.mp4\n\n"
      "Runs the voice through vpfeatures ! vpviterbi ! vpgeodesic and warps the portrait with\n"
      "facewarp, one video frame per face frame, with the voice as the sound track.\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (argc != 3)
    return vp_cli_usage_error (cmd, argc < 3 ? "give the puppet and the sound file" : "too many arguments");
  if (output == NULL)
    return vp_cli_usage_error (cmd, "give the video to write with -o FILE");
  if (regions != NULL && !prop_check (cmd, "facewarp", "regions", regions, "--regions"))
    return VP_EXIT_USAGE;
  if (image == NULL)
    return vp_cli_usage_error (cmd, "give the portrait with --image FILE");
  if (rate != NULL && !vp_cli_parse_fraction (rate, &n, &d))
    return vp_cli_usage_error (cmd, "--framerate '%s' is not a frame rate like 25/1", rate);
  if (!(exaggeration >= 0 && exaggeration <= 10))
    return vp_cli_usage_error (cmd, "--exaggeration must be between 0 and 10");
  if (guide_weight != -1 && !(guide_weight >= 0 && guide_weight <= 1e6))
    return vp_cli_usage_error (cmd, "--guide-weight must be between 0 and 1000000");
  if (latency < 0 || latency > 60000)
    return vp_cli_usage_error (cmd, "--latency must be between 0 and 60000 ms");
  if (!video_output_known (cmd, output))
    return VP_EXIT_USAGE;
  if (!vp_cli_require (cmd, (const char *const[]) { "vpfeatures", "vpviterbi", "vpgeodesic",
          "facewarp", NULL }))
    return VP_EXIT_FAILURE;
  if (!vp_cli_output_begin (cmd, output, &partial))
    return VP_EXIT_FAILURE;
  if ((rc = encoding_for (cmd, output, partial, TRUE, &venc, &aenc, &mux)) != VP_EXIT_OK)
    return rc;
  if (!g_file_test (image, G_FILE_TEST_IS_REGULAR))
    return vp_cli_fail (cmd, "cannot read the portrait %s", image);
  puppet = vp_cli_load_puppet (cmd, argv[1]);
  if (puppet == NULL)
    return VP_EXIT_FAILURE;
  chain = synthesis_chain (cmd, puppet, argv[1], exaggeration, (guint) latency, weighted,
      guide_weight, rate);
  if (chain == NULL)
    return VP_EXIT_FAILURE;
  uri = vp_cli_input_uri (argv[2], VP_CLI_WANT_AUDIO, NULL, &error);
  if (uri == NULL)
    return vp_cli_fail (cmd, "%s", error->message);
  src = vp_cli_audio_source (uri);

  warp = g_string_new ("facewarp name=warp");
  {
    gboolean ok = add_prop (warp, cmd, "facewarp", "image", image, "--image")
        && add_prop (warp, cmd, "facewarp", "puppet", argv[1], "--image")
        && (points == NULL || add_prop (warp, cmd, "facewarp", "image-points", points, "--image-points"))
        && (regions == NULL || add_prop (warp, cmd, "facewarp", "regions", regions, "--regions"))
        && (!mesh || add_prop (warp, cmd, "facewarp", "show-mesh", "true", "--show-mesh"))
        && (!no_teeth || add_prop (warp, cmd, "facewarp", "teeth", "false", "--no-teeth"));

    if (!ok) {
      g_string_free (warp, TRUE);
      return VP_EXIT_USAGE;
    }
  }
  desc = g_string_new (NULL);
  /* whole-utterance decoding holds the faces back until the voice ends: the
   * sound track's queue must hold all of it meanwhile */
  if (aenc != NULL)
    g_string_append_printf (desc, "%s ! tee name=voice  voice. ! queue ! %s ! queue ! warp.face  "
        "%s ! %s  voice. ! %s ! %s  %s", src, chain, warp->str, venc, UNBOUNDED_QUEUE, aenc, mux);
  else   /* no sound track (frames, y4m) */
    g_string_append_printf (desc, "%s ! %s ! queue ! warp.face  %s ! %s", src, chain, warp->str,
        venc);
  g_string_free (warp, TRUE);
  rc = run_pipeline (cmd, &common, desc->str, "animate", "features");
  rc = vp_cli_output_end (cmd, partial, output, rc);
  g_string_free (desc, TRUE);
  if (rc == VP_EXIT_OK && !common.quiet)
    fprintf (stderr, "voicepuppet animate: wrote %s\n", output);
  return rc;
}

/* ---- dub ----------------------------------------------------------------- */

int
cmd_dub (int argc, char **argv)
{
  const char *cmd = "dub";
  GstClockTime film_dur, voice_dur;   /* from the inputs' probe */
  g_autofree gchar *partial = NULL;   /* the video while it is written */
  g_autofree gchar *output = NULL, *regions = NULL;
  gdouble exaggeration = 1.0, guide_weight = -1;
  gint latency = 0, max_zoom = 0;
  gboolean head = FALSE, weighted = FALSE;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "Video to write (.mp4, .mkv, .webm, .ogv, .avi, .mov)", "FILE" },
    { "regions", 0, 0, G_OPTION_ARG_STRING, &regions, "What follows the new voice: mouth, lower (default), face", "R" },
    { "exaggeration", 'x', 0, G_OPTION_ARG_DOUBLE, &exaggeration, "Scale the motion (default 1)", "X" },
    { "latency", 0, 0, G_OPTION_ARG_INT, &latency, "Fixed-lag decoding in ms (default 0: whole utterances)", "MS" },
    { "weighted", 0, 0, G_OPTION_ARG_NONE, &weighted, "Posterior-weighted synthesis: blend the states by their probability instead of following the single best path (smoother, closer to the truth in docs/results.md)", NULL },
    { "guide-weight", 0, 0, G_OPTION_ARG_DOUBLE, &guide_weight, "How closely the face follows the puppet's voice network next to its states (default: the puppet's, 8; 0: the states alone)", "W" },
    { "head-motion", 0, 0, G_OPTION_ARG_NONE, &head, "Also move the head with the puppet's predicted pose", NULL },
    { "max-zoom", 0, 0, G_OPTION_ARG_INT, &max_zoom, MAX_ZOOM_HELP, "Z" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("PUPPET FILM AUDIO - re-animate the face in a video to match new audio");
  g_autoptr (VpPuppet) puppet = NULL;
  g_autofree gchar *chain = NULL, *venc = NULL, *aenc = NULL, *mux = NULL, *film = NULL;
  g_autofree gchar *src = NULL, *uri = NULL;
  g_autoptr (GError) error = NULL;
  GString *warp, *track, *desc;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Example:\n  voicepuppet dub actor.puppet film.mp4 dubbed.wav -o dubbed.mp4\n\n"
      "Tracks the face in the film with facetrack, synthesises the new voice's face motion with\n"
      "vpfeatures ! vpviterbi ! vpgeodesic, and facewarp moves the chosen regions of the actor's\n"
      "face to it; the new audio replaces the film's sound track.\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (argc != 4)
    return vp_cli_usage_error (cmd, argc < 4 ? "give the puppet, the video and the new audio" : "too many arguments");
  if (output == NULL)
    return vp_cli_usage_error (cmd, "give the video to write with -o FILE");
  if (regions != NULL && !prop_check (cmd, "facewarp", "regions", regions, "--regions"))
    return VP_EXIT_USAGE;
  if (!(exaggeration >= 0 && exaggeration <= 10))
    return vp_cli_usage_error (cmd, "--exaggeration must be between 0 and 10");
  if (guide_weight != -1 && !(guide_weight >= 0 && guide_weight <= 1e6))
    return vp_cli_usage_error (cmd, "--guide-weight must be between 0 and 1000000");
  if (latency < 0 || latency > 60000)
    return vp_cli_usage_error (cmd, "--latency must be between 0 and 60000 ms");
  if (!max_zoom_valid (cmd, max_zoom))
    return VP_EXIT_USAGE;
  if (!video_output_known (cmd, output))
    return VP_EXIT_USAGE;
  if (!vp_cli_require (cmd, (const char *const[]) { "vpfeatures", "vpviterbi", "vpgeodesic",
          "facetrack", "facewarp", NULL }))
    return VP_EXIT_FAILURE;
  if (!vp_cli_output_begin (cmd, output, &partial))
    return VP_EXIT_FAILURE;
  if ((rc = encoding_for (cmd, output, partial, TRUE, &venc, &aenc, &mux)) != VP_EXIT_OK)
    return rc;
  puppet = vp_cli_load_puppet (cmd, argv[1]);
  if (puppet == NULL)
    return VP_EXIT_FAILURE;
  chain = synthesis_chain (cmd, puppet, argv[1], exaggeration, (guint) latency, weighted,
      guide_weight, NULL);
  if (chain == NULL)
    return VP_EXIT_FAILURE;
  film = quoted_uri (cmd, argv[2], VP_CLI_WANT_VIDEO, &film_dur);
  if (film == NULL)
    return VP_EXIT_FAILURE;
  uri = vp_cli_input_uri (argv[3], VP_CLI_WANT_AUDIO, &voice_dur, &error);
  if (uri == NULL)
    return vp_cli_fail (cmd, "%s", error->message);
  {
    /* the picture ends with the film; say so when the voice goes on long after
     * (the MP4 hint from a quarter, a margin on qtdemux's fifth) */
    GstClockTime fd = film_dur, ad = voice_dur;

    if (GST_CLOCK_TIME_IS_VALID (fd) && GST_CLOCK_TIME_IS_VALID (ad) && ad > fd + GST_SECOND / 2)
      fprintf (stderr, "voicepuppet dub: warning: the new audio (%.1f s) is longer than the film "
          "(%.1f s): the picture ends with the film and the sound plays on%s\n",
          (double) ad / GST_SECOND, (double) fd / GST_SECOND,
          4 * fd < ad && g_str_equal (vp_cli_extension (output), "mp4")
          ? " (some players, GStreamer's among them, take an MP4 picture track shorter than "
          "about a fifth of the file for a preview image and skip it: cut the audio, or write "
          ".mkv)" : "");
  }
  src = vp_cli_audio_source (uri);

  warp = g_string_new ("facewarp name=warp");
  if (!add_prop (warp, cmd, "facewarp", "puppet", argv[1], "PUPPET")
      || !add_prop (warp, cmd, "facewarp", "regions", regions ? regions : "lower", "--regions")
      || (head && !add_prop (warp, cmd, "facewarp", "head-motion", "true", "--head-motion"))) {
    g_string_free (warp, TRUE);
    return VP_EXIT_USAGE;
  }
  track = g_string_new ("facetrack name=track");
  if (!add_max_zoom (track, cmd, max_zoom)) {
    g_string_free (track, TRUE);
    g_string_free (warp, TRUE);
    return VP_EXIT_USAGE;
  }
  desc = g_string_new (NULL);
  g_string_append_printf (desc, "uridecodebin uri=%s ! %s ! videoconvert ! "
      "%s ! queue ! warp.video  ", film, UNBOUNDED_QUEUE, track->str);
  g_string_free (track, TRUE);
  if (aenc != NULL)
    g_string_append_printf (desc, "%s ! tee name=voice  voice. ! queue ! %s ! queue ! warp.face  "
        "%s ! %s  voice. ! %s ! %s  %s", src, chain, warp->str, venc, UNBOUNDED_QUEUE, aenc, mux);
  else
    g_string_append_printf (desc, "%s ! %s ! queue ! warp.face  %s ! %s", src, chain, warp->str,
        venc);
  g_string_free (warp, TRUE);
  rc = run_pipeline (cmd, &common, desc->str, "dub", "track");
  rc = vp_cli_output_end (cmd, partial, output, rc);
  g_string_free (desc, TRUE);
  if (rc == VP_EXIT_OK && !common.quiet)
    fprintf (stderr, "voicepuppet dub: wrote %s\n", output);
  return rc;
}

/* ---- track --------------------------------------------------------------- */

int
cmd_track (int argc, char **argv)
{
  const char *cmd = "track";
  g_autofree gchar *partial = NULL;   /* the video while it is written */
  g_auto (GStrv) outputs = NULL;
  g_autofree gchar *coords = NULL, *layout = NULL, *init_points = NULL, *draw = NULL;
  g_autofree gchar *landmarks = NULL, *neutral = NULL;
  gint max_zoom = 0;
  VpCliCommon common = { 0 };
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME_ARRAY, &outputs, "Landmarks to write, repeatable: .csv or .json; .arkit.csv for ARKit blendshape weights", "FILE" },
    { "coords", 0, 0, G_OPTION_ARG_STRING, &coords, "normalised (default: head pose removed) or image (pixels)", "C" },
    { "layout", 0, 0, G_OPTION_ARG_STRING, &layout, "Point layout (default ibug68)", "NAME" },
    { "init-points", 0, 0, G_OPTION_ARG_FILENAME, &init_points, "Landmarks of the first frame (for faces the detector does not know)", "FILE" },
    { "draw", 0, 0, G_OPTION_ARG_FILENAME, &draw, "Also write the video with the landmarks drawn on it", "VIDEO" },
    { "max-zoom", 0, 0, G_OPTION_ARG_INT, &max_zoom, MAX_ZOOM_HELP, "Z" },
    { "landmarks", 0, 0, G_OPTION_ARG_FILENAME, &landmarks, "Read the landmarks from a CSV (this command's, or another tracker's in that format) instead of tracking a video, e.g. to write them as blendshapes", "CSV" },
    { "neutral", 0, 0, G_OPTION_ARG_FILENAME, &neutral, "The face at rest the blendshapes count from: frame FRAME (default 0) of a landmark CSV (default: from the video's own frames)", "FILE.csv[:FRAME]" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("VIDEO - facial landmarks and head pose of a video");
  g_autoptr (GError) error = NULL;
  g_autofree gchar *uq = NULL, *venc = NULL, *aenc = NULL, *mux = NULL;
  VpTrackWriteOptions wopts;
  VpCliFaceSink fs = { 0 };
  VpCliRun run = { 0 };
  g_autoptr (VpBlendRef) bref = NULL;   /* the blendshapes' neutral face */
  GstElement *pipeline, *sink, *trk;
  GString *desc, *track;
  guint n_out;
  gboolean blendshapes = FALSE;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  vp_cli_add_common (ctx, &common);
  g_option_context_set_description (ctx,
      "Example:\n  voicepuppet track film.mp4 -o landmarks.csv\n"
      "  voicepuppet track --landmarks landmarks.csv -o face.arkit.csv\n\n"
      "Decodes the video, tracks the face with facetrack and writes one row per frame: frame,\n"
      "time, found, confidence, head pose (tx, ty, scale, rotation) and x,y of every landmark\n"
      "(docs/exports.md). Frames without a face have found = 0. A .arkit.csv output holds the\n"
      "52 ARKit blendshape weights of every frame instead, against the video's own neutral face.\n");
  if (!vp_cli_parse (ctx, cmd, &argc, &argv))
    return VP_EXIT_USAGE;
  if (landmarks == NULL && argc != 2)
    return vp_cli_usage_error (cmd, argc < 2 ? "give the video to track (or --landmarks CSV)"
        : "too many arguments");
  if (landmarks != NULL && argc != 1)
    return vp_cli_usage_error (cmd, "--landmarks replaces the video: give no video");
  if (landmarks != NULL && (draw || layout || init_points || max_zoom))
    return vp_cli_usage_error (cmd, "--draw, --layout, --init-points and --max-zoom track a video: "
        "they do not apply to --landmarks");
  n_out = outputs ? g_strv_length (outputs) : 0;
  if (n_out == 0 && draw == NULL)
    return vp_cli_usage_error (cmd, "give the file to write with -o FILE");
  for (guint i = 0; i < n_out; i++) {
    const char *ext = vp_cli_extension (outputs[i]);

    if (!g_str_equal (ext, "csv") && !g_str_equal (ext, "json") && !g_str_equal (ext, "blendshapes.csv"))
      return vp_cli_usage_error (cmd, "cannot tell the format of '%s': use .csv, .json or .arkit.csv",
          outputs[i]);
    blendshapes |= g_str_equal (ext, "blendshapes.csv");
  }
  if (neutral != NULL && !blendshapes)
    return vp_cli_usage_error (cmd, "--neutral sets the blendshapes' face at rest: give a .arkit.csv output");
  vp_track_write_options_init (&wopts);
  if (coords != NULL) {
    if (g_str_equal (coords, "image"))
      wopts.coords = VP_COORDS_IMAGE;
    else if (!g_str_equal (coords, "normalised") && !g_str_equal (coords, "normalized"))
      return vp_cli_usage_error (cmd, "--coords must be normalised or image");
  }
  if (draw != NULL && !video_output_known (cmd, draw))
    return VP_EXIT_USAGE;
  if (!max_zoom_valid (cmd, max_zoom))
    return VP_EXIT_USAGE;
  if (blendshapes && landmarks == NULL) {
    /* the layout and a --neutral face are checked before the video is tracked */
    guint ids[VP_IBUG68_N_POINTS], n = vp_layout_subset (layout ? layout : "ibug68", ids);

    if (n == 0 && !g_str_equal (layout, "custom"))
      return vp_cli_usage_error (cmd, "there is no landmark layout called '%s'", layout);
    if (n == 0 || !vp_blendshapes_layout_ok (ids, n, &error))
      return vp_cli_usage_error (cmd, "blendshapes (.arkit.csv) need an iBUG-68 layout: %s",
          n == 0 ? "custom points are not one" : error->message);
    if (neutral != NULL && (bref = vp_cli_neutral_face (neutral, ids, n, &error)) == NULL)
      return vp_cli_fail (cmd, "--neutral %s: %s", neutral, error->message);
  }
  if (landmarks != NULL) {
    g_autofree gchar *text = vp_cli_read_text (landmarks, "a landmark file", &error);

    if (text == NULL || (fs.track = vp_face_track_read_csv (text, landmarks, 0, 1, &error)) == NULL)
      return vp_cli_fail (cmd, "%s", error->message);
    if (blendshapes && neutral != NULL
        && (bref = vp_cli_neutral_face (neutral, fs.track->point_ids, fs.track->n_points,
                &error)) == NULL) {
      g_clear_pointer (&fs.track, vp_face_track_free);
      return vp_cli_fail (cmd, "--neutral %s: %s", neutral, error->message);
    }
    g_mutex_init (&fs.lock);   /* cleared at the end, as the sink's */
    rc = VP_EXIT_OK;
    goto write;
  }
  if (!vp_cli_require (cmd, (const char *const[]) { "facetrack", NULL }))
    return VP_EXIT_FAILURE;
  if (draw != NULL && !vp_cli_output_begin (cmd, draw, &partial))
    return VP_EXIT_FAILURE;
  if (draw != NULL
      && (rc = encoding_for (cmd, draw, partial, FALSE, &venc, &aenc, &mux)) != VP_EXIT_OK)
    return rc;
  uq = quoted_uri (cmd, argv[1], VP_CLI_WANT_VIDEO, NULL);
  if (uq == NULL)
    return VP_EXIT_FAILURE;
  track = g_string_new ("facetrack name=track");
  if ((layout && !add_prop (track, cmd, "facetrack", "layout", layout, "--layout"))
      || (init_points && !add_prop (track, cmd, "facetrack", "init-points", init_points, "--init-points"))
      || (draw && !add_prop (track, cmd, "facetrack", "draw", "true", "--draw"))
      || !add_max_zoom (track, cmd, max_zoom)) {
    g_string_free (track, TRUE);
    return VP_EXIT_USAGE;
  }
  desc = g_string_new (NULL);
  g_string_append_printf (desc, "uridecodebin uri=%s ! queue ! videoconvert ! %s ! ",
      uq, track->str);
  if (draw != NULL)
    g_string_append_printf (desc, "%s%s%s", venc, mux ? "  " : "", mux ? mux : "");
  else
    g_string_append (desc, "fakesink sync=false");
  g_string_append_printf (desc, "  track.face ! queue ! appsink name=face sync=false");
  g_string_free (track, TRUE);
  pipeline = vp_cli_launch (cmd, &common, desc->str);
  g_string_free (desc, TRUE);
  if (pipeline == NULL)
    return VP_EXIT_FAILURE;
  sink = gst_bin_get_by_name (GST_BIN (pipeline), "face");
  trk = gst_bin_get_by_name (GST_BIN (pipeline), "track");
  vp_cli_face_sink_attach (&fs, sink, NULL);
  run.cmd = cmd;
  run.label = "track";
  run.common = &common;
  run.position_element = trk;
  rc = vp_cli_run (&run, pipeline);
  gst_object_unref (sink);
  gst_object_unref (trk);
  gst_object_unref (pipeline);
  if (rc == VP_EXIT_OK && fs.track == NULL)
    rc = vp_cli_fail (cmd, "%s gave no video frames", argv[1]);
  if (draw != NULL)
    rc = vp_cli_output_end (cmd, partial, draw, rc);
write:
  /* without --neutral, the blendshapes' neutral face is this video's own */
  if (rc == VP_EXIT_OK && blendshapes && bref == NULL
      && (bref = vp_blend_ref_new_from_track (fs.track, &error)) == NULL) {
    vp_cli_fail (cmd, "no blendshapes from %s: %s", landmarks ? landmarks : argv[1],
        error->message);
    g_clear_error (&error);
  }
  /* after a good run, every output is written even when another fails */
  for (guint i = 0, run_ok = rc == VP_EXIT_OK; i < n_out && run_ok; i++) {
    g_autofree gchar *part = NULL;
    gboolean bs = g_str_equal (vp_cli_extension (outputs[i]), "blendshapes.csv");
    FILE *out;
    gboolean ok;

    if (bs && bref == NULL) {   /* said above */
      rc = VP_EXIT_FAILURE;
      continue;
    }
    if ((out = vp_cli_open_output (cmd, outputs[i], &part)) == NULL) {
      rc = VP_EXIT_FAILURE;
      continue;
    }
    if (bs) {
      ok = vp_face_track_write_blendshapes_csv (fs.track, bref, out, &error);
    } else if (g_str_equal (vp_cli_extension (outputs[i]), "json")) {
      ok = vp_face_track_write_json (fs.track, out, &wopts, &error);
    } else {
      ok = vp_face_track_write_csv (fs.track, out, &wopts, &error);
    }
    if (!ok && error != NULL && !ferror (out))   /* not a write error: close_output tells those */
      vp_cli_fail (cmd, "cannot write %s: %s", outputs[i], error->message);
    g_clear_error (&error);
    if (!vp_cli_close_output (cmd, outputs[i], out, part, ok))
      rc = VP_EXIT_FAILURE;
  }
  if (rc == VP_EXIT_OK && !common.quiet) {
    guint found = 0;

    for (guint i = 0; i < vp_face_track_n_frames (fs.track); i++)
      found += (vp_face_track_frame (fs.track, i)->flags & VP_FACE_FLAG_FOUND) != 0;
    fprintf (stderr, "voicepuppet track: %u frames, a face in %u\n",
        vp_face_track_n_frames (fs.track), found);
  }
  g_clear_pointer (&fs.track, vp_face_track_free);
  g_mutex_clear (&fs.lock);
  return rc;
}
