/* voicepuppet — the command-line tool (docs/cli.md).
 *
 *   voicepuppet train VIDEO… -o actor.puppet          learn a puppet from video
 *   voicepuppet animate PUPPET AUDIO --image P -o V   animate a portrait
 *   voicepuppet dub PUPPET FILM AUDIO -o V            re-animate a face in video
 *   voicepuppet export PUPPET AUDIO -o motion.csv     trajectories, mouth cues, states
 *   voicepuppet inspect PUPPET [AUDIO] [-d DIR]       model summary and pictures
 *   voicepuppet track VIDEO -o landmarks.csv          landmarks and head pose
 *   voicepuppet features AUDIO -o features.csv        acoustic features
 *   voicepuppet demo [-o trajectory.csv]              synthesise from generated voice features
 *   voicepuppet make-puppet -o file.puppet            write the built-in puppet
 *
 * Every subcommand builds a GStreamer pipeline from the plugin's elements;
 * --print-pipeline shows it. */
#include "config.h"

#include <stdio.h>
#include <string.h>
#include <gst/gst.h>

#include "vp-cmds.h"

static const struct {
  const char *name;
  int (*func) (int argc, char **argv);
  const char *summary;
} commands[] = {
  { "train", cmd_train, "learn a puppet from video of a person speaking" },
  { "animate", cmd_animate, "animate a portrait with a puppet driven by a voice" },
  { "dub", cmd_dub, "re-animate the face in a video to match new audio" },
  { "export", cmd_export, "face motion, mouth cues (Rhubarb) and the state track from a voice" },
  { "inspect", cmd_inspect, "what a puppet learned: summary and pictures" },
  { "track", cmd_track, "facial landmarks and head pose of a video" },
  { "features", cmd_features, "acoustic features of a sound" },
  { "demo", cmd_demo, "synthesise a face trajectory from generated voice features" },
  { "make-puppet", cmd_make_puppet, "write the built-in puppet to a file" },
};

static void
print_usage (FILE *out, const char *prog)
{
  fprintf (out, "Usage: %s COMMAND [OPTIONS]\n\nCommands:\n", prog);
  for (guint i = 0; i < G_N_ELEMENTS (commands); i++)
    fprintf (out, "  %-13s %s\n", commands[i].name, commands[i].summary);
  fprintf (out,
      "\nExamples:\n"
      "  %s train actor.mp4 -o actor.puppet\n"
      "  %s animate actor.puppet speech.wav --image portrait.jpg -o out.mp4\n"
      "  %s dub actor.puppet film.mp4 dubbed.wav -o dubbed.mp4\n"
      "  %s export actor.puppet speech.wav -o motion.csv\n"
      "  %s demo -o trajectory.csv\n"
      "  %s make-puppet -o builtin.puppet\n\n"
      "Run '%s COMMAND --help' for a command's options.\n",
      prog, prog, prog, prog, prog, prog, prog);
}

int
main (int argc, char **argv)
{
  const char *prog = "voicepuppet";
  int rc = -1;

  if (argc < 2) {
    print_usage (stderr, prog);
    return VP_EXIT_USAGE;
  }
  if (strcmp (argv[1], "--help") == 0 || strcmp (argv[1], "-h") == 0 || strcmp (argv[1], "help") == 0) {
    print_usage (stdout, prog);
    return VP_EXIT_OK;
  }
  if (strcmp (argv[1], "--version") == 0) {
    printf ("voicepuppet %s\n", VERSION);
    return VP_EXIT_OK;
  }
  gst_init (NULL, NULL);
  for (guint i = 0; i < G_N_ELEMENTS (commands); i++)
    if (strcmp (argv[1], commands[i].name) == 0) {
      g_autofree gchar *name = g_strdup_printf ("voicepuppet %s", commands[i].name);

      g_set_prgname (name);   /* "Usage: voicepuppet export [OPTION…]" */
      rc = commands[i].func (argc - 1, argv + 1);
      break;
    }
  if (rc < 0) {
    fprintf (stderr, "voicepuppet: unknown command '%s'\n\n", argv[1]);
    print_usage (stderr, prog);
    rc = VP_EXIT_USAGE;
  }
  gst_deinit ();
  return rc;
}
