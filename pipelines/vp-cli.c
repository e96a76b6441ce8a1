/* voicepuppet CLI — shared helpers (see vp-cli.h). */
#include "config.h"

#include "vp-cli.h"

#include <gst/pbutils/pbutils.h>

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <glib/gstdio.h>

#include "audio/vp-features.h"
#include "core/vp-file.h"
#include "export/vp-controls.h"
#include "model/vp-analyzer.h"
#include "vp-common.h"

void
vp_cli_add_common (GOptionContext *ctx, VpCliCommon *common)
{
  GOptionEntry entries[] = {
    { "print-pipeline", 0, 0, G_OPTION_ARG_NONE, &common->print_pipeline,
      "Print the pipeline that runs (as a gst-launch-1.0 line)", NULL },
    { "quiet", 'q', 0, G_OPTION_ARG_NONE, &common->quiet, "No progress bar, no summary", NULL },
    { "verbose", 'v', 0, G_OPTION_ARG_NONE, &common->verbose,
      "Print the elements' progress messages", NULL },
    { NULL }
  };
  g_option_context_add_main_entries (ctx, entries, NULL);
}

gboolean
vp_cli_parse (GOptionContext *ctx, const char *cmd, int *argc, char ***argv)
{
  g_autoptr (GError) error = NULL;

  if (!g_option_context_parse (ctx, argc, argv, &error)) {
    vp_cli_usage_error (cmd, "%s", error->message);
    return FALSE;
  }
  return TRUE;
}

int
vp_cli_usage_error (const char *cmd, const char *fmt, ...)
{
  va_list ap;

  fprintf (stderr, "voicepuppet %s: ", cmd);
  va_start (ap, fmt);
  vfprintf (stderr, fmt, ap);
  va_end (ap);
  fprintf (stderr, "\nRun 'voicepuppet %s --help' for its options and an example.\n", cmd);
  return VP_EXIT_USAGE;
}

int
vp_cli_fail (const char *cmd, const char *fmt, ...)
{
  va_list ap;

  fprintf (stderr, "voicepuppet %s: error: ", cmd);
  va_start (ap, fmt);
  vfprintf (stderr, fmt, ap);
  va_end (ap);
  fputc ('\n', stderr);
  return VP_EXIT_FAILURE;
}

gboolean
vp_cli_have_element (const char *factory)
{
  GstElementFactory *f = gst_element_factory_find (factory);

  if (f == NULL)
    return FALSE;
  gst_object_unref (f);
  return TRUE;
}

static const struct {
  const char *factory;
  const char *package;
} element_packages[] = {
  { "x264enc", "gstreamer1.0-plugins-ugly" },
  { "avenc_aac", "gstreamer1.0-libav" },
  { "avenc_mpeg4", "gstreamer1.0-libav" },
  { "vp8enc", "gstreamer1.0-plugins-good" },
  { "mp4mux", "gstreamer1.0-plugins-good" },
  { "matroskamux", "gstreamer1.0-plugins-good" },
  { "webmmux", "gstreamer1.0-plugins-good" },
  { "jpegenc", "gstreamer1.0-plugins-good" },
  { "avimux", "gstreamer1.0-plugins-good" },
  { "pngenc", "gstreamer1.0-plugins-good" },
  { "autoaudiosrc", "gstreamer1.0-plugins-good" },
  { "autovideosink", "gstreamer1.0-plugins-good" },
  { "imagefreeze", "gstreamer1.0-plugins-good" },
};

gboolean
vp_cli_require (const char *cmd, const char *const *factories)
{
  static const char *const ours[] = { "vpfeatures", "vpviterbi", "vpgeodesic", "vptrain",
                                      "facetrack", "facewarp", NULL };
  gboolean ok = TRUE;

  for (guint i = 0; factories[i] != NULL; i++) {
    const char *f = factories[i];

    if (vp_cli_have_element (f))
      continue;
    ok = FALSE;
    if (g_strv_contains (ours, f)) {
      vp_cli_fail (cmd, "this build has no %s element yet (voicepuppet %s needs it)", f, cmd);
      continue;
    }
    for (guint k = 0; k < G_N_ELEMENTS (element_packages); k++)
      if (g_str_equal (element_packages[k].factory, f)) {
        vp_cli_fail (cmd, "GStreamer element '%s' is missing: install %s", f,
            element_packages[k].package);
        f = NULL;
        break;
      }
    if (f != NULL)
      vp_cli_fail (cmd, "GStreamer element '%s' is missing (gst-inspect-1.0 %s)", f, f);
  }
  return ok;
}

/* FALSE with error when the discoverer read uri and it lacks what wants
 * asks for; *duration its duration when it could tell. */
static gboolean
check_streams (const char *input, const char *uri, VpCliWants wants, GstClockTime *duration,
               GError **error)
{
  g_autoptr (GstDiscoverer) disc = gst_discoverer_new (20 * GST_SECOND, NULL);
  g_autoptr (GstDiscovererInfo) info = NULL;
  GList *audio, *video;
  gboolean has_audio, has_video;

  if (disc == NULL)
    return TRUE;
  info = gst_discoverer_discover_uri (disc, uri, NULL);
  if (info == NULL || gst_discoverer_info_get_result (info) != GST_DISCOVERER_OK)
    return TRUE;
  *duration = gst_discoverer_info_get_duration (info);
  audio = gst_discoverer_info_get_audio_streams (info);
  video = gst_discoverer_info_get_video_streams (info);
  has_audio = audio != NULL;
  has_video = video != NULL;
  gst_discoverer_stream_info_list_free (audio);
  gst_discoverer_stream_info_list_free (video);
  if ((wants & VP_CLI_WANT_AUDIO) && (wants & VP_CLI_WANT_VIDEO) && !has_audio && !has_video) {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_INVAL, "%s has neither pictures nor sound",
        input);
    return FALSE;
  }
  if ((wants & VP_CLI_WANT_AUDIO) && !has_audio) {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_INVAL, "%s has no sound track%s", input,
        has_video ? " (it is a silent video)" : "");
    return FALSE;
  }
  if ((wants & VP_CLI_WANT_VIDEO) && !has_video) {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_INVAL, "%s has no pictures%s", input,
        has_audio ? " (it is a sound file)" : "");
    return FALSE;
  }
  return TRUE;
}

gchar *
vp_cli_input_uri (const char *input, VpCliWants wants, GstClockTime *duration, GError **error)
{
  GstClockTime dur = GST_CLOCK_TIME_NONE;
  gchar *uri;

  if (duration)
    *duration = GST_CLOCK_TIME_NONE;
  if (gst_uri_is_valid (input) && strstr (input, "://") != NULL)
    return g_strdup (input);
  if (g_access (input, R_OK) != 0) {
    int e = errno;

    g_set_error (error, G_FILE_ERROR, g_file_error_from_errno (e), "cannot read %s: %s", input,
        g_strerror (e));
    return NULL;
  }
  if (g_file_test (input, G_FILE_TEST_IS_DIR)) {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_ISDIR, "%s is a directory", input);
    return NULL;
  }
  uri = gst_filename_to_uri (input, error);
  if (uri != NULL && wants != VP_CLI_WANT_ANY && g_file_test (input, G_FILE_TEST_IS_REGULAR)
      && !check_streams (input, uri, wants, &dur, error))
    g_clear_pointer (&uri, g_free);
  if (duration)
    *duration = dur;
  return uri;
}

gchar *
vp_cli_read_text (const char *path, const char *what, GError **error)
{
  g_autoptr (GBytes) bytes = vp_file_read (path, (guint64) 2 << 30, what, error);
  gsize n;
  const char *data;

  if (bytes == NULL)
    return NULL;
  data = g_bytes_get_data (bytes, &n);
  return g_strndup (data ? data : "", n);
}

gchar *
vp_cli_quote (const char *value)
{
  GString *s;
  gboolean safe = *value != '\0';

  for (const char *p = value; *p; p++)
    if (!(g_ascii_isalnum (*p) || strchr ("/._:+-,%=@~", *p)))
      safe = FALSE;
  if (safe)
    return g_strdup (value);
  s = g_string_new ("\"");
  for (const char *p = value; *p; p++) {
    if (*p == '"' || *p == '\\')
      g_string_append_c (s, '\\');
    g_string_append_c (s, *p);
  }
  g_string_append_c (s, '"');
  return g_string_free (s, FALSE);
}

VpPuppet *
vp_cli_load_puppet (const char *cmd, const char *location)
{
  g_autoptr (GError) error = NULL;
  VpPuppet *p = vp_element_load_puppet (location, &error);

  if (p == NULL && strstr (error->message, location) != NULL)
    /* the library's message already names the file */
    vp_cli_fail (cmd, "cannot load the puppet: %s", error->message);
  else if (p == NULL)
    vp_cli_fail (cmd, "cannot load the puppet %s: %s", location, error->message);
  return p;
}

gboolean
vp_cli_features_props (const VpPuppet *puppet, gchar **props, GError **error)
{
  guint kinds = 0;
  g_autoptr (GError) err = NULL;
  GString *s;
  VpFeaturesConfig cfg;
  guint32 order = 0;
  gint32 iorder = 0;

  if (puppet->voice_kinds == NULL || *puppet->voice_kinds == '\0'
      || !vp_feature_kinds_from_string (puppet->voice_kinds, &kinds, &err)) {
    g_set_error (error, G_OPTION_ERROR, G_OPTION_ERROR_FAILED,
        "the puppet's voice model does not come from vpfeatures (its feature kinds are '%s', "
        "%u dimensions), so it cannot be driven by audio; train a puppet from video with "
        "'voicepuppet train', or give this one a voice with 'voicepuppet make-puppet "
        "--voice-from speech.wav'", puppet->voice_kinds ? puppet->voice_kinds : "",
        puppet->voice_dims);
    return FALSE;
  }
  vp_features_config_init (&cfg);
  cfg.kinds = kinds;
  if (puppet->voice_config != NULL) {
    if (g_variant_lookup (puppet->voice_config, "lpc-order", "u", &order))
      cfg.lpc_order = order;
    else if (g_variant_lookup (puppet->voice_config, "lpc-order", "i", &iorder) && iorder > 0)
      cfg.lpc_order = (guint) iorder;
  }
  /* a spliced-context front end reads the raw features, not voice_dims */
  if (vp_features_config_n_dims (&cfg) != vp_puppet_input_dims (puppet)) {
    g_set_error (error, G_OPTION_ERROR, G_OPTION_ERROR_FAILED,
        "the puppet expects %u voice features of kinds '%s', but vpfeatures makes %u with "
        "those settings", vp_puppet_input_dims (puppet), puppet->voice_kinds,
        vp_features_config_n_dims (&cfg));
    return FALSE;
  }
  s = g_string_new ("kinds=");
  for (guint b = 0; b < VP_FEATURE_N_KINDS; b++)
    if (kinds & (1u << b))
      g_string_append_printf (s, "%s%s", s->len > 6 ? "+" : "", vp_feature_kind_name (1u << b));
  if (cfg.lpc_order != 0)
    g_string_append_printf (s, " lpc-order=%u", cfg.lpc_order);
  *props = g_string_free (s, FALSE);
  return TRUE;
}

gchar *
vp_cli_audio_source (const char *uri)
{
  g_autofree gchar *q = vp_cli_quote (uri);

  return g_strdup_printf ("uridecodebin uri=%s caps=audio/x-raw ! audioconvert ! audioresample "
      "! audio/x-raw,format=F32LE,layout=interleaved,channels=1", q);
}

const char *
vp_cli_extension (const char *path)
{
  const char *base = strrchr (path, '/'), *dot;

  base = base ? base + 1 : path;
  if (g_str_has_suffix (base, ".cues.json") || g_str_has_suffix (base, ".rhubarb.json"))
    return "cues.json";
  if (g_str_has_suffix (base, ".arkit.csv") || g_str_has_suffix (base, ".blendshapes.csv"))
    return "blendshapes.csv";
  dot = strrchr (base, '.');
  return dot ? dot + 1 : "";
}

gboolean
vp_cli_read_frame (const char *spec, const char *what, const guint *ids, guint n_points,
                   float *points, GError **error)
{
  g_autofree gchar *path = g_strdup (spec), *text = NULL;
  char *colon = strrchr (path, ':');
  guint64 frame = 0;

  /* FILE:FRAME when what follows the last colon is a frame number */
  if (colon != NULL && colon[1] != '\0' && strspn (colon + 1, "0123456789") == strlen (colon + 1)) {
    frame = g_ascii_strtoull (colon + 1, NULL, 10);
    *colon = '\0';
  }
  return (text = vp_cli_read_text (path, what, error)) != NULL
      && vp_trajectory_csv_read_frame (text, path, frame, ids, n_points, points, error);
}

VpBlendRef *
vp_cli_neutral_face (const char *spec, const guint *ids, guint n_points, GError **error)
{
  g_autofree float *pts = g_new (float, 2 * (gsize) n_points);
  g_autofree guint *need = g_new (guint, n_points);
  g_autofree float *got = g_new (float, 2 * (gsize) n_points);
  guint n_need = 0;

  /* the points the measures use (8 and 17–67); the jaw line may be missing */
  for (guint k = 0; k < n_points; k++)
    if (ids[k] == 8 || (ids[k] >= 17 && ids[k] < 68))
      need[n_need++] = ids[k];
  if (!vp_cli_read_frame (spec, "a landmark file", need, n_need, got, error))
    return NULL;
  for (guint k = 0, m = 0; k < n_points; k++) {
    gboolean used = m < n_need && need[m] == ids[k];

    pts[2 * k] = used ? got[2 * m] : NAN;
    pts[2 * k + 1] = used ? got[2 * m + 1] : NAN;
    m += used;
  }
  return vp_blend_ref_new (ids, n_points, pts, 1, error);
}

/* ---- running ------------------------------------------------------------- */

/* The signal that stopped the run (SIGINT, SIGTERM or SIGHUP), or 0: the run
 * then stops the pipeline and returns, so the command can clean up (a
 * partial video, a half-trained puppet) and exit 128 + the signal. */
static volatile sig_atomic_t interrupted = 0;
static const int stop_signals[] = { SIGINT, SIGTERM, SIGHUP };

static void
on_stop_signal (int sig)
{
  interrupted = sig;
}

static void
format_clock (char *buf, gsize len, double s)
{
  guint t = (guint) (s + 0.5);

  if (t >= 3600)
    g_snprintf (buf, len, "%u:%02u:%02u", t / 3600, (t / 60) % 60, t % 60);
  else
    g_snprintf (buf, len, "%u:%02u", t / 60, t % 60);
}

typedef struct {
  GMutex       lock;
  GstClockTime position;  /* end of the last buffer seen on position_element's src */
} PosProbe;

static GstPadProbeReturn
position_probe (GstPad *pad, GstPadProbeInfo *info, gpointer user_data)
{
  PosProbe *pp = user_data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);

  if (GST_BUFFER_PTS_IS_VALID (buf)) {
    GstClockTime end = GST_BUFFER_PTS (buf)
        + (GST_BUFFER_DURATION_IS_VALID (buf) ? GST_BUFFER_DURATION (buf) : 0);

    GstEvent *ev = gst_pad_get_sticky_event (pad, GST_EVENT_SEGMENT, 0);

    /* running time: it keeps growing across the files of a concat */
    if (ev != NULL) {
      const GstSegment *seg;
      guint64 rt;

      gst_event_parse_segment (ev, &seg);
      rt = gst_segment_to_running_time (seg, GST_FORMAT_TIME, end);
      if (GST_CLOCK_TIME_IS_VALID (rt))
        end = rt;
      gst_event_unref (ev);
    }
    g_mutex_lock (&pp->lock);
    pp->position = end;
    g_mutex_unlock (&pp->lock);
  }
  return GST_PAD_PROBE_OK;
}

/* A short description of an element progress message ("vptrain: iteration 3/100, 40 states"). */
static gchar *
describe_element_message (const GstStructure *s)
{
  GString *str = g_string_new (gst_structure_get_name (s));
  const char *stage = gst_structure_get_string (s, "stage");
  const char *part = gst_structure_get_string (s, "part-name");
  guint it = 0, max_it = 0, states = 0;
  gint iv;

  if (stage)
    g_string_append_printf (str, " %s", stage);
  if (part)
    g_string_append_printf (str, " (%s)", part);
  if (gst_structure_get_uint (s, "iteration", &it) || (gst_structure_get_int (s, "iteration", &iv)
          && (it = (guint) MAX (iv, 0), TRUE))) {
    if (gst_structure_get_uint (s, "max-iterations", &max_it)
        || (gst_structure_get_int (s, "max-iterations", &iv) && (max_it = (guint) MAX (iv, 0), TRUE)))
      g_string_append_printf (str, " iteration %u/%u", it, max_it);
    else
      g_string_append_printf (str, " iteration %u", it);
  }
  if (gst_structure_get_uint (s, "states", &states) || (gst_structure_get_int (s, "states", &iv)
          && (states = (guint) MAX (iv, 0), TRUE)))
    g_string_append_printf (str, ", %u states", states);
  return g_string_free (str, FALSE);
}

int
vp_cli_run (const VpCliRun *run, GstElement *pipeline)
{
  gboolean tty = isatty (STDERR_FILENO) && !run->common->quiet;
  GstBus *bus = gst_element_get_bus (pipeline);
  gint64 start = g_get_monotonic_time (), last_draw = 0;
  int rc = VP_EXIT_OK;
  gboolean done = FALSE, drawn = FALSE;
  PosProbe pp;
  GstPad *ppad = NULL;
  gulong probe_id = 0;
  g_autofree gchar *status = NULL;
  struct sigaction sa = { 0 }, old_sa[G_N_ELEMENTS (stop_signals)];

  g_mutex_init (&pp.lock);
  pp.position = 0;
  if (run->position_element != NULL) {
    ppad = gst_element_get_static_pad (run->position_element, "src");
    if (ppad != NULL)
      probe_id = gst_pad_add_probe (ppad, GST_PAD_PROBE_TYPE_BUFFER, position_probe, &pp, NULL);
  }
  interrupted = 0;
  sa.sa_handler = on_stop_signal;
  sigemptyset (&sa.sa_mask);
  for (guint i = 0; i < G_N_ELEMENTS (stop_signals); i++)
    sigaction (stop_signals[i], &sa, &old_sa[i]);

  if (gst_element_set_state (pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    /* the reason is on the bus */
    rc = VP_EXIT_FAILURE;
  }
  while (!done) {
    GstMessage *msg = gst_bus_timed_pop (bus, 100 * GST_MSECOND);
    gint64 now = g_get_monotonic_time ();

    if (interrupted) {
      if (drawn)
        fputs ("\r\033[K", stderr);
      vp_cli_fail (run->cmd, interrupted == SIGINT ? "interrupted" : "terminated");
      rc = 128 + interrupted;
      break;
    }
    if (msg != NULL) {
      switch (GST_MESSAGE_TYPE (msg)) {
        case GST_MESSAGE_EOS:
          done = TRUE;
          break;
        case GST_MESSAGE_ERROR:
        case GST_MESSAGE_WARNING: {
          g_autoptr (GError) err = NULL;
          g_autofree gchar *dbg = NULL;
          gboolean is_error = GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR;

          if (is_error)
            gst_message_parse_error (msg, &err, &dbg);
          else
            gst_message_parse_warning (msg, &err, &dbg);
          if (drawn) {
            fputs ("\r\033[K", stderr);
            drawn = FALSE;
          }
          fprintf (stderr, "voicepuppet %s: %s: %s (%s)\n", run->cmd,
              is_error ? "error" : "warning", err->message, GST_OBJECT_NAME (msg->src));
          if (dbg != NULL && (run->common->verbose || g_getenv ("VP_DEBUG")))
            fprintf (stderr, "  %s\n", dbg);
          if (is_error) {
            rc = VP_EXIT_FAILURE;
            done = TRUE;
          }
          break;
        }
        case GST_MESSAGE_ELEMENT: {
          const GstStructure *s = gst_message_get_structure (msg);

          if (s != NULL && (g_str_has_prefix (gst_structure_get_name (s), "vp")
                  || g_str_has_prefix (gst_structure_get_name (s), "face"))) {
            g_free (status);
            status = describe_element_message (s);
            if (run->common->verbose) {
              g_autofree gchar *str = gst_structure_to_string (s);

              if (drawn) {
                fputs ("\r\033[K", stderr);
                drawn = FALSE;
              }
              fprintf (stderr, "%s\n", str);
            }
          }
          break;
        }
        default:
          break;
      }
      gst_message_unref (msg);
    }
    if (tty && !done && now - last_draw > 250000) {
      double frac = -1.0, elapsed = (now - start) / 1e6;
      gint64 dur = -1, pos = -1;
      char bar[41], el[32], eta[32];

      if (run->done_frames != NULL && run->total_frames > 0) {
        frac = (double) g_atomic_int_get (run->done_frames) / run->total_frames;
      } else if ((gst_element_query_duration (pipeline, GST_FORMAT_TIME, &dur) && dur > 0)
          || (run->position_element != NULL
              && gst_element_query_duration (run->position_element, GST_FORMAT_TIME, &dur)
              && dur > 0)) {
        g_mutex_lock (&pp.lock);
        pos = (gint64) pp.position;
        g_mutex_unlock (&pp.lock);
        if (pos <= 0 && !gst_element_query_position (pipeline, GST_FORMAT_TIME, &pos))
          pos = -1;
        if (pos >= 0)
          frac = (double) pos / dur;
      }
      format_clock (el, sizeof el, elapsed);
      if (frac >= 0) {
        guint n = (guint) (CLAMP (frac, 0.0, 1.0) * 40 + 0.5);

        for (guint i = 0; i < 40; i++)
          bar[i] = i < n ? '#' : '-';
        bar[40] = '\0';
        if (frac > 0.01)
          format_clock (eta, sizeof eta, elapsed * (1.0 - MIN (frac, 1.0)) / frac);
        else
          g_strlcpy (eta, "?", sizeof eta);
        fprintf (stderr, "\r\033[K%s %3.0f%% [%s] %s, ETA %s%s%s", run->label,
            100.0 * CLAMP (frac, 0.0, 1.0), bar, el, eta, status ? "  " : "",
            status ? status : "");
      } else {
        fprintf (stderr, "\r\033[K%s %s%s%s", run->label, el, status ? "  " : "",
            status ? status : "");
      }
      fflush (stderr);
      drawn = TRUE;
      last_draw = now;
    }
  }
  if (drawn)
    fputs ("\r\033[K", stderr);
  /* (the handlers stay while the pipeline shuts down: a second signal then
   * only repeats the request) */
  gst_element_set_state (pipeline, GST_STATE_NULL);
  for (guint i = 0; i < G_N_ELEMENTS (stop_signals); i++)
    sigaction (stop_signals[i], &old_sa[i], NULL);
  if (ppad != NULL) {
    gst_pad_remove_probe (ppad, probe_id);
    gst_object_unref (ppad);
  }
  g_mutex_clear (&pp.lock);
  gst_object_unref (bus);
  return rc;
}

GstElement *
vp_cli_launch (const char *cmd, const VpCliCommon *common, const char *description)
{
  g_autoptr (GError) error = NULL;
  GstElement *p;

  if (common->print_pipeline)
    printf ("gst-launch-1.0 %s\n", description);
  fflush (stdout);
  p = gst_parse_launch_full (description, NULL, GST_PARSE_FLAG_FATAL_ERRORS, &error);
  if (p == NULL) {
    vp_cli_fail (cmd, "cannot build the pipeline: %s", error ? error->message : "unknown error");
    return NULL;
  }
  return p;
}

gboolean
vp_cli_output_begin (const char *cmd, const char *output, gchar **partial)
{
  g_autofree gchar *dir = g_path_get_dirname (output), *base = NULL, *name = NULL;
  GStatBuf st;

  *partial = NULL;
  if (!g_file_test (dir, G_FILE_TEST_IS_DIR)) {
    vp_cli_fail (cmd, "cannot write %s: there is no directory %s", output, dir);
    return FALSE;
  }
  if ((strchr (output, '%') != NULL && g_str_equal (vp_cli_extension (output), "png"))
      || (g_lstat (output, &st) == 0 && !S_ISREG (st.st_mode)))
    return TRUE;
  base = g_path_get_basename (output);
  name = g_strdup_printf (".%s.%d.partial", base, (int) getpid ());
  if (strlen (name) <= 255 && g_access (dir, W_OK) == 0)
    *partial = g_build_filename (dir, name, NULL);
  return TRUE;
}

int
vp_cli_output_end (const char *cmd, const char *partial, const char *output, int rc)
{
  GStatBuf st;

  if (partial == NULL)
    return rc;
  if (rc != VP_EXIT_OK) {
    g_unlink (partial);
    return rc;
  }
  if (g_lstat (output, &st) == 0 && S_ISREG (st.st_mode))
    g_chmod (partial, st.st_mode & 07777);
  if (g_rename (partial, output) != 0) {
    int e = errno;

    g_unlink (partial);
    return vp_cli_fail (cmd, "cannot write %s: %s", output, g_strerror (e));
  }
  return rc;
}

FILE *
vp_cli_open_output (const char *cmd, const char *path, gchar **partial)
{
  FILE *f;

  *partial = NULL;
  if (g_str_equal (path, "-"))
    return stdout;
  if (!vp_cli_output_begin (cmd, path, partial))
    return NULL;
  f = fopen (*partial ? *partial : path, "w");
  if (f == NULL)
    vp_cli_fail (cmd, "cannot write %s: %s", path, g_strerror (errno));
  return f;
}

gboolean
vp_cli_close_output (const char *cmd, const char *path, FILE *f, const char *partial,
                     gboolean ok)
{
  gboolean written = !ferror (f);

  if (f == stdout)
    written = fflush (f) == 0 && written;
  else
    written = fclose (f) == 0 && written;
  if (!written)
    vp_cli_fail (cmd, "writing %s failed: %s", path, g_strerror (errno));
  return vp_cli_output_end (cmd, partial, path, ok && written ? VP_EXIT_OK : VP_EXIT_FAILURE)
      == VP_EXIT_OK;
}

gboolean
vp_cli_parse_fraction (const char *s, gint *n, gint *d)
{
  gchar *end = NULL;
  gint64 a, b = 1;

  if (s == NULL)
    return FALSE;
  a = g_ascii_strtoll (s, &end, 10);
  if (end == s)
    return FALSE;
  if (*end == '/') {
    const char *q = end + 1;

    b = g_ascii_strtoll (q, &end, 10);
    if (end == q)
      return FALSE;
  }
  /* the project's streams take 1 … 1000 frames per second */
  if (*end != '\0' || a <= 0 || b <= 0 || a > 1000000 || b > 1000000 || a < b || a > 1000 * b)
    return FALSE;
  *n = (gint) a;
  *d = (gint) b;
  return TRUE;
}

gboolean
vp_cli_parse_size (const char *s, gint *w, gint *h)
{
  gchar *end = NULL;
  gint64 a, b;

  if (s == NULL)
    return FALSE;
  a = g_ascii_strtoll (s, &end, 10);
  if (end == s || (*end != 'x' && *end != 'X'))
    return FALSE;
  s = end + 1;
  b = g_ascii_strtoll (s, &end, 10);
  if (end == s || *end != '\0' || a < 16 || b < 16 || a > 16384 || b > 16384)
    return FALSE;
  *w = (gint) a;
  *h = (gint) b;
  return TRUE;
}
