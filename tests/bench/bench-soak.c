/* voicepuppet — soak benchmark (issue 9, docs/reliability.md "Memory"): an hour
 * of test audio through appsrc ! vpfeatures ! vpviterbi ! vpgeodesic !
 * fakesink, with the resident memory sampled every minute of audio.
 *
 *   build-bench/tests/bench/bench-soak [MINUTES=60] [CSV]
 *
 * Prints a table of RSS (MiB) against minutes of audio for each
 * configuration and, with CSV, writes every sample (configuration, audio s,
 * wall s, RSS KiB, frames). Configurations: whole utterances cut at pauses;
 * fixed lag 300 ms on continuous speech; the front end with every analyser;
 * and, for at most 10 minutes, whole utterances on speech that never pauses
 * (one ever-growing utterance: the documented unbounded case). */
#include <stdlib.h>
#include <glib/gstdio.h>

#include "../reliability/vp-rel-soak.h"

typedef struct {
  const gchar *name;
  gchar *chain;
  gboolean pauses;
  double max_minutes;
  GArray *samples;
} Config;

int
main (int argc, char **argv)
{
  double minutes = argc > 1 ? g_ascii_strtod (argv[1], NULL) : 60.0;
  const gchar *csv = argc > 2 ? argv[2] : NULL;
  gchar *dir, *puppet;
  VpPuppet *pp;
  GError *err = NULL;
  Config cfg[4];
  FILE *out = NULL;
  guint rows = 0;

#ifdef VP_PLUGIN_DIR
  if (g_getenv ("GST_PLUGIN_PATH_1_0") == NULL)
    g_setenv ("GST_PLUGIN_PATH_1_0", VP_PLUGIN_DIR, TRUE);
#endif
  gst_init (&argc, &argv);
  if (minutes <= 0) {
    fprintf (stderr, "usage: %s [MINUTES] [CSV]\n", argv[0]);
    return 2;
  }
  dir = g_dir_make_tmp ("vp-soak-XXXXXX", NULL);
  puppet = g_build_filename (dir, "bands.puppet", NULL);
  pp = vp_rel_bands_puppet (1);
  if (!vp_puppet_save (pp, puppet, &err))
    g_error ("%s", err->message);
  vp_puppet_free (pp);

  cfg[0] = (Config) { "segment, pauses", vp_rel_soak_chain (puppet, "", ""), TRUE, 1e9, NULL };
  cfg[1] = (Config) { "fixed lag 300 ms", vp_rel_soak_chain (puppet, "latency=300", "latency=300"),
    FALSE, 1e9, NULL };
  cfg[2] = (Config) { "features, all kinds",
    g_strdup ("vpfeatures kinds=lpc+lpc-cepstra+rasta-plp+plp+formants+bands"), TRUE, 1e9, NULL };
  cfg[3] = (Config) { "segment, no pauses", vp_rel_soak_chain (puppet, "", ""), FALSE, 10, NULL };

  if (csv != NULL && (out = fopen (csv, "w")) == NULL)
    g_error ("cannot write %s", csv);
  if (out)
    fprintf (out, "config,audio_s,wall_s,rss_kib,frames\n");
  for (guint c = 0; c < G_N_ELEMENTS (cfg); c++) {
    gchar *error = NULL;
    double m = MIN (minutes, cfg[c].max_minutes);
    const VpSoakSample *last;

    cfg[c].samples = vp_rel_soak (cfg[c].chain, cfg[c].pauses, 60.0 * m, 60.0, &error);
    if (cfg[c].samples == NULL)
      g_error ("%s: %s", cfg[c].name, error);
    last = &g_array_index (cfg[c].samples, VpSoakSample, cfg[c].samples->len - 1);
    fprintf (stderr, "%s: %.0f min of audio in %.1f s (%.0fx real time), %" G_GUINT64_FORMAT
        " frames, RSS %.1f MiB at the end\n", cfg[c].name, last->audio_s / 60, last->wall_s,
        last->audio_s / last->wall_s, last->frames, last->rss_kib / 1024.0);
    if (out)
      for (guint i = 0; i < cfg[c].samples->len; i++) {
        const VpSoakSample *s = &g_array_index (cfg[c].samples, VpSoakSample, i);

        fprintf (out, "\"%s\",%.1f,%.2f,%zu,%" G_GUINT64_FORMAT "\n", cfg[c].name, s->audio_s,
            s->wall_s, s->rss_kib, s->frames);
      }
    rows = MAX (rows, cfg[c].samples->len);
  }
  if (out)
    fclose (out);

  /* RSS table: one row per minute of audio (the last row: after EOS) */
  printf ("| audio (min) |");
  for (guint c = 0; c < G_N_ELEMENTS (cfg); c++)
    printf (" %s |", cfg[c].name);
  printf ("\n|---:|");
  for (guint c = 0; c < G_N_ELEMENTS (cfg); c++)
    printf ("---:|");
  printf ("\n");
  for (guint i = 0; i < rows; i++) {
    double t = -1;

    for (guint c = 0; c < G_N_ELEMENTS (cfg); c++)
      if (i < cfg[c].samples->len)
        t = MAX (t, g_array_index (cfg[c].samples, VpSoakSample, i).audio_s);
    /* every minute for the first ten, then every ten */
    if (i > 10 && i % 10 != 0 && i + 1 < rows)
      continue;
    printf ("| %.0f |", t / 60);
    for (guint c = 0; c < G_N_ELEMENTS (cfg); c++) {
      if (i < cfg[c].samples->len)
        printf (" %.1f MiB |", g_array_index (cfg[c].samples, VpSoakSample, i).rss_kib / 1024.0);
      else
        printf (" |");
    }
    printf ("\n");
  }

  for (guint c = 0; c < G_N_ELEMENTS (cfg); c++) {
    g_array_unref (cfg[c].samples);
    g_free (cfg[c].chain);
  }
  g_unlink (puppet);
  g_rmdir (dir);
  g_free (puppet);
  g_free (dir);
  return 0;
}
