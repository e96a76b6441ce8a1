/* voicepuppet CLI — what every subcommand shares: option parsing and usage
 * errors, element checks, input URIs, the pipeline runner with its
 * progress bar, puppet loading and the voice front end's settings. */
#pragma once

#include <stdio.h>
#include <gst/gst.h>

#include "export/vp-blendshapes.h"
#include "model/vp-puppet.h"

G_BEGIN_DECLS

enum {
  VP_EXIT_OK = 0,
  VP_EXIT_FAILURE = 1,   /* the job failed (bad input file, pipeline error, missing element) */
  VP_EXIT_USAGE = 2,     /* bad command line */
};

/* Options every pipeline subcommand has. */
typedef struct {
  gboolean print_pipeline;
  gboolean quiet;
  gboolean verbose;
} VpCliCommon;

/* Adds --print-pipeline, --quiet, --verbose to ctx. */
void vp_cli_add_common (GOptionContext *ctx, VpCliCommon *common);

/* g_option_context_parse with the CLI's conventions: an unknown option or
 * a bad value prints "voicepuppet CMD: …" and a hint and returns FALSE
 * (the caller returns VP_EXIT_USAGE). */
gboolean vp_cli_parse (GOptionContext *ctx, const char *cmd, int *argc, char ***argv);

/* Prints "voicepuppet CMD: <message>" and "Run 'voicepuppet CMD --help' …"; returns VP_EXIT_USAGE. */
int vp_cli_usage_error (const char *cmd, const char *fmt, ...) G_GNUC_PRINTF (2, 3);
/* Prints "voicepuppet CMD: error: <message>"; returns VP_EXIT_FAILURE. */
int vp_cli_fail (const char *cmd, const char *fmt, ...) G_GNUC_PRINTF (2, 3);

gboolean vp_cli_have_element (const char *factory);
/* Checks that every named factory exists. For our own elements the message
 * is "this build has no X element yet"; for others it names the Debian
 * package that has it. Returns FALSE after printing. */
gboolean vp_cli_require (const char *cmd, const char *const *factories);

/* What an input must hold (vp_cli_input_uri). */
typedef enum {
  VP_CLI_WANT_ANY = 0,
  VP_CLI_WANT_AUDIO = 1 << 0,
  VP_CLI_WANT_VIDEO = 1 << 1,
} VpCliWants;

/* A URI for a file name or a URI (file names must exist and be readable).
 * A local file is also looked into (GstDiscoverer): one without the sound
 * track or the pictures wants asks for is an error that says so — a
 * decodebin branch that never links would otherwise wait for ever, or fail
 * as "missing a plug-in". Files the discoverer cannot read pass, for the
 * pipeline to report. duration (may be NULL): the file's duration when the
 * discoverer told it, else GST_CLOCK_TIME_NONE. */
gchar *vp_cli_input_uri (const char *input, VpCliWants wants, GstClockTime *duration,
                         GError **error);
/* The text of a regular file (a state track, a landmark CSV), read with
 * vp_file_read: a FIFO or device is refused, not waited for, and a file over
 * 2 GiB refused. what names it in messages ("a state track"). */
gchar *vp_cli_read_text (const char *path, const char *what, GError **error);

/* FILE.csv[:FRAME] (--expression, --neutral): that frame (default 0) of a landmark CSV, read
 * with vp_trajectory_csv_read_frame into points laid out as ids[0..n_points). what names the
 * file in messages ("an expression file"). */
gboolean vp_cli_read_frame (const char *spec, const char *what, const guint *ids,
                            guint n_points, float *points, GError **error);
/* The blendshapes' reference from --neutral FILE.csv[:FRAME] (vp_cli_read_frame): only the
 * points the measures use (8 and 17–67) must be there. */
VpBlendRef *vp_cli_neutral_face (const char *spec, const guint *ids, guint n_points,
                                 GError **error);
/* A value for a gst-launch property: bare when safe, else double-quoted. */
gchar *vp_cli_quote (const char *value);

/* Loads (and validates) a puppet file or a built-in name, printing the error. */
VpPuppet *vp_cli_load_puppet (const char *cmd, const char *location);

/* vpfeatures properties that reproduce the puppet's voice front end
 * ("kinds=lpc-cepstra+rasta-plp+… [lpc-order=N]"). FALSE with a message
 * that says why when the puppet's voice side did not come from vpfeatures
 * (e.g. the built-in puppet's kinds "builtin"). */
gboolean vp_cli_features_props (const VpPuppet *puppet, gchar **props, GError **error);

/* The decoding chain of an audio input up to mono F32LE:
 * "uridecodebin uri=U caps=audio/x-raw ! audioconvert ! audioresample ! audio/x-raw,…". */
gchar *vp_cli_audio_source (const char *uri);

/* Output format from an explicit --format or the file extension. */
const char *vp_cli_extension (const char *path);

/* Runs a pipeline to EOS: prints the pipeline first with --print-pipeline,
 * draws a progress bar on a terminal (percentage and ETA from duration
 * queries, or from *total_frames / *done_frames when given), prints errors
 * and warnings. progress_label names the job on the bar. Returns
 * VP_EXIT_OK or VP_EXIT_FAILURE. */
typedef struct {
  const char   *cmd;
  const char   *label;           /* "export", "training", … */
  const VpCliCommon *common;
  volatile gint *done_frames;    /* optional: frames handled so far (atomic) */
  guint64       total_frames;    /* with done_frames: frames in the whole job */
  GstElement   *position_element;/* optional: report position from this element's src pad */
} VpCliRun;

int vp_cli_run (const VpCliRun *run, GstElement *pipeline);

/* gst_parse_launch with the CLI's error message; prints the description
 * first with --print-pipeline. NULL on failure (message printed). */
GstElement *vp_cli_launch (const char *cmd, const VpCliCommon *common, const char *description);

/* Every output file (a video, a CSV, cues…) is written to a hidden
 * ".NAME.PID.partial" beside it and renamed over NAME only when the job
 * succeeded, so a failed or stopped job leaves an existing file whole; the
 * new file keeps the old one's permission bits. Written in place instead:
 * image sequences, outputs that are not regular files (a FIFO, a link),
 * names too long for the suffix, and directories where no new file may be
 * made. vp_cli_output_begin checks that output's directory exists (FALSE
 * after a message in output's name) and sets *partial (the path to write,
 * or NULL: write output itself); vp_cli_output_end renames or removes it
 * after a job that returned rc, and returns rc or, when the rename fails,
 * VP_EXIT_FAILURE. */
gboolean vp_cli_output_begin (const char *cmd, const char *output, gchar **partial);
int vp_cli_output_end (const char *cmd, const char *partial, const char *output, int rc);

/* Opens an output file ("-" = stdout) through vp_cli_output_begin (*partial
 * to hand to the close); prints the error. */
FILE *vp_cli_open_output (const char *cmd, const char *path, gchar **partial);
/* Closes it, reporting write errors, and keeps it (renamed over path) only
 * when ok and the writes succeeded; returns FALSE on failure. partial is
 * not freed. */
gboolean vp_cli_close_output (const char *cmd, const char *path, FILE *f, const char *partial,
                              gboolean ok);

/* Parses "N/D" or "N" into a positive fraction. */
gboolean vp_cli_parse_fraction (const char *s, gint *n, gint *d);
/* Parses "WxH". */
gboolean vp_cli_parse_size (const char *s, gint *w, gint *h);

G_END_DECLS
