/* Formants from LPC roots (ALGORITHMS §4.3) on synthetic vowels with known
 * formants, through the streaming analyser; Praat as a loose second opinion
 * when it is installed. */
#include "audio/vp-features.h"
#include "audio/vp-formants.h"
#include "audio/vp-lpc.h"

#include <glib.h>
#include <glib/gstdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  const gchar *name;
  double f[4], bw[4];
} Vowel;

/* Peterson & Barney style male averages; F4 fixed at 3500 Hz. */
static const Vowel vowels[] = {
  { "a", { 700, 1220, 2600, 3500 }, { 60, 70, 110, 150 } },
  { "i", { 270, 2290, 3010, 3500 }, { 50, 90, 150, 200 } },
  { "u", { 300, 870, 2240, 3500 }, { 50, 70, 110, 150 } },
  { "ae", { 660, 1720, 2410, 3500 }, { 60, 80, 110, 150 } },
  { "er", { 490, 1350, 1690, 3500 }, { 60, 70, 90, 150 } },
};

/* A vowel defined in continuous time, so that it is the same signal at every
 * sample rate: harmonics of f0(t) (a glide from f0 to 1.3·f0 over the
 * second, so that the harmonics sweep past the formants) up to 7 kHz, with
 * amplitudes from a −12 dB/octave glottal source, +6 dB/octave lip
 * radiation and the magnitude responses of the formant resonances; 1 s,
 * peak about 0.5. */
static float *
synth_vowel (const Vowel *v, double sr, double f0, gsize *n)
{
  gsize len = (gsize) sr;
  float *x = g_new (float, len);
  double *y = g_new (double, len), peak = 0.0;
  double fmax = MIN (7000.0, 0.45 * sr);

  for (gsize i = 0; i < len; i++) {
    double t = i / sr, s = 0.0;
    /* f(t) = f0 (1 + 0.3 t), phase = 2π ∫ f = 2π f0 (t + 0.15 t²) */
    double ph = 2 * G_PI * f0 * (t + 0.15 * t * t), fi = f0 * (1 + 0.3 * t);

    for (guint h = 1; h * fi < fmax; h++) {
      double f = h * fi, g = (f / 100.0) / (1.0 + (f / 100.0) * (f / 100.0));

      for (guint q = 0; q < 4; q++) {
        double b2 = 0.25 * v->bw[q] * v->bw[q];
        double d1 = f - v->f[q], d2 = f + v->f[q];
        g *= (v->f[q] * v->f[q] + b2) / sqrt ((d1 * d1 + b2) * (d2 * d2 + b2));
      }
      s += g * cos (h * ph);
    }
    y[i] = s;
    peak = MAX (peak, fabs (s));
  }
  for (gsize i = 0; i < len; i++)
    x[i] = (float) (0.5 * y[i] / peak);
  g_free (y);
  *n = len;
  return x;
}

static int
cmp_double (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;
  return (x > y) - (x < y);
}

/* Median F1..F3 (Hz) over the frames between 0.1 and 0.9 s, and the share of valid frames. */
static void
analyse_vowel (const float *x, gsize n, guint sr, guint analysis_rate, guint order,
               double *med, double *valid_share)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  GError *error = NULL;
  float v[7];
  guint64 k;
  GArray *tracks[3];
  guint n_valid = 0, n_used = 0;

  vp_features_config_init (&cfg);
  cfg.sample_rate = sr;
  cfg.analysis_rate = analysis_rate;
  cfg.lpc_order = order;
  cfg.kinds = VP_FEATURE_FORMANTS;
  f = vp_features_new (&cfg, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_features_n_dims (f), ==, 7);
  g_assert_cmpstr (vp_features_dim_name (f, 0), ==, "formants.F1");
  g_assert_cmpstr (vp_features_dim_name (f, 6), ==, "formants.valid");
  for (guint i = 0; i < 3; i++)
    tracks[i] = g_array_new (FALSE, FALSE, sizeof (double));
  vp_features_push (f, x, n);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    double t = k * 1001.0 / 30000.0;

    if (t < 0.1 || t > 0.9)
      continue;
    n_used++;
    g_assert_true (v[6] == 0.0f || v[6] == 1.0f);
    if (v[6] == 1.0f)
      n_valid++;
    for (guint i = 0; i < 3; i++) {
      double hz = v[i] * 1000.0;
      g_array_append_val (tracks[i], hz);
      g_assert_cmpfloat (v[3 + i], >, 0.0f);
      g_assert_cmpfloat (v[3 + i], <, 0.4f);   /* bandwidth below 400 Hz */
    }
  }
  for (guint i = 0; i < 3; i++) {
    qsort (tracks[i]->data, tracks[i]->len, sizeof (double), cmp_double);
    med[i] = g_array_index (tracks[i], double, tracks[i]->len / 2);
    g_array_unref (tracks[i]);
  }
  *valid_share = (double) n_valid / n_used;
  vp_features_free (f);
}

/* Median formants within tol_f1 (F1) and 5 % (F2, F3) of the truth. */
static void
check_vowels (guint sr, guint analysis_rate, guint order, double f0, double tol_f1)
{
  double worst = 0.0;

  for (guint i = 0; i < G_N_ELEMENTS (vowels); i++) {
    gsize n;
    float *x = synth_vowel (&vowels[i], sr, f0, &n);
    double med[3], share;

    analyse_vowel (x, n, sr, analysis_rate, order, med, &share);
    g_test_message ("/%s/ at %u Hz (analysis %u, order %u, f0 %.0f): F = %.0f %.0f %.0f (true %.0f %.0f %.0f), valid %.0f%%",
                    vowels[i].name, sr, analysis_rate, order, f0, med[0], med[1], med[2],
                    vowels[i].f[0], vowels[i].f[1], vowels[i].f[2], 100 * share);
    g_assert_cmpfloat (share, >=, 0.9);
    for (guint q = 0; q < 3; q++) {
      double rel = fabs (med[q] - vowels[i].f[q]) / vowels[i].f[q];
      worst = MAX (worst, rel);
      g_assert_cmpfloat (rel, <, q == 0 ? tol_f1 : 0.05);
    }
    g_free (x);
  }
  g_test_message ("worst relative formant error %.1f%%", 100 * worst);
}

/* A male voice (f0 gliding 110 → 143 Hz): every formant within 5 %. */
static void
test_vowels_16k (void)
{
  check_vowels (16000, 16000, 0, 110.0, 0.05);
}

/* f0 140 → 182 Hz: the known LPC weakness, F1 pulled towards a harmonic
 * when it sits between the first two (/i/ F1 = 270 Hz reads about 305 Hz);
 * F2 and F3 stay within 5 %. */
static void
test_vowels_16k_high_f0 (void)
{
  check_vowels (16000, 16000, 0, 140.0, 0.15);
}

static void
test_vowels_48k (void)
{
  /* resampled internally to 16 kHz */
  check_vowels (48000, 16000, 0, 110.0, 0.05);
}

static void
test_vowels_10k_order12 (void)
{
  /* ALGORITHMS §4.3's alternative: 10 kHz, order 12 */
  check_vowels (10000, 10000, 12, 110.0, 0.05);
}

/* Exact roots: A(z) with pole pairs at known F / BW and one wide pair. */
static void
test_from_lpc_exact (void)
{
  const double sr = 16000, fr[4] = { 500, 1500, 2500, 5000 }, bw[4] = { 80, 120, 200, 900 };
  double a[9] = { 1 }, got_f[3], got_b[3];
  guint deg = 0, n;

  for (guint q = 0; q < 4; q++) {
    double r = exp (-G_PI * bw[q] / sr), th = 2 * G_PI * fr[q] / sr;
    double b1 = -2 * r * cos (th), b2 = r * r;

    for (gint i = (gint) deg + 2; i >= 1; i--)
      a[i] += b1 * a[i - 1] + (i >= 2 ? b2 * a[i - 2] : 0.0);
    deg += 2;
  }
  n = vp_formants_from_lpc (a, 8, sr, got_f, got_b, 3);
  g_assert_cmpuint (n, ==, 3);
  for (guint q = 0; q < 3; q++) {
    g_assert_cmpfloat_with_epsilon (got_f[q], fr[q], 1e-6);
    g_assert_cmpfloat_with_epsilon (got_b[q], bw[q], 1e-6);
  }
  /* the 900 Hz wide pair is rejected; asking for 4 gives 3 */
  {
    double f4[4], b4[4];
    g_assert_cmpuint (vp_formants_from_lpc (a, 8, sr, f4, b4, 4), ==, 3);
  }
}

/* Silence: formants flagged invalid, defaults carried, everything finite. */
static void
test_silence_invalid (void)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  float *z = g_new0 (float, 16000), v[7];
  guint64 k;

  vp_features_config_init (&cfg);
  cfg.kinds = VP_FEATURE_FORMANTS;
  f = vp_features_new (&cfg, NULL);
  vp_features_push (f, z, 16000);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    g_assert_cmpfloat (v[6], ==, 0.0f);
    g_assert_cmpfloat_with_epsilon (v[0], 0.5f, 1e-6);
    g_assert_cmpfloat_with_epsilon (v[1], 1.5f, 1e-6);
    g_assert_cmpfloat_with_epsilon (v[2], 2.5f, 1e-6);
  }
  vp_features_free (f);
  g_free (z);
}

/* Praat's Burg formants on the same /a/ (loose: about 5 %), if Praat is installed. */
static void
test_praat (void)
{
  gchar *praat = g_find_program_in_path ("praat");
  gchar *dir, *wav, *script, *out = NULL, *contents;
  gchar *argv[4];
  gsize n;
  float *x;
  double med[3], share;
  gint status;
  GString *w;

  if (!praat) {
    g_test_message ("praat not installed: Praat comparison not run");
    return;
  }
  x = synth_vowel (&vowels[0], 10000, 120, &n);
  analyse_vowel (x, n, 10000, 10000, 12, med, &share);
  dir = g_dir_make_tmp ("vp-praat-XXXXXX", NULL);
  wav = g_build_filename (dir, "a.wav", NULL);
  script = g_build_filename (dir, "f.praat", NULL);
  /* 16-bit PCM WAV */
  w = g_string_new (NULL);
  {
    guint32 data_len = (guint32) n * 2, v32;
    guint16 v16;
    g_string_append_len (w, "RIFF", 4);
    v32 = GUINT32_TO_LE (36 + data_len); g_string_append_len (w, (gchar *) &v32, 4);
    g_string_append_len (w, "WAVEfmt ", 8);
    v32 = GUINT32_TO_LE (16); g_string_append_len (w, (gchar *) &v32, 4);
    v16 = GUINT16_TO_LE (1); g_string_append_len (w, (gchar *) &v16, 2);
    v16 = GUINT16_TO_LE (1); g_string_append_len (w, (gchar *) &v16, 2);
    v32 = GUINT32_TO_LE (10000); g_string_append_len (w, (gchar *) &v32, 4);
    v32 = GUINT32_TO_LE (20000); g_string_append_len (w, (gchar *) &v32, 4);
    v16 = GUINT16_TO_LE (2); g_string_append_len (w, (gchar *) &v16, 2);
    v16 = GUINT16_TO_LE (16); g_string_append_len (w, (gchar *) &v16, 2);
    g_string_append_len (w, "data", 4);
    v32 = GUINT32_TO_LE (data_len); g_string_append_len (w, (gchar *) &v32, 4);
    for (gsize i = 0; i < n; i++) {
      gint16 s = (gint16) lrint (x[i] * 32767.0);
      v16 = GUINT16_TO_LE ((guint16) s);
      g_string_append_len (w, (gchar *) &v16, 2);
    }
  }
  g_assert_true (g_file_set_contents (wav, w->str, (gssize) w->len, NULL));
  g_string_free (w, TRUE);
  contents = g_strdup_printf ("s = Read from file: \"%s\"\n"
                              "f = To Formant (burg): 0, 4, 4500, 0.025, 50\n"
                              "for i from 1 to 3\n"
                              "  v = Get value at time: i, 0.5, \"hertz\", \"linear\"\n"
                              "  appendInfoLine: fixed$(v, 1)\n"
                              "endfor\n", wav);
  g_assert_true (g_file_set_contents (script, contents, -1, NULL));
  argv[0] = praat;
  argv[1] = (gchar *) "--run";
  argv[2] = script;
  argv[3] = NULL;
  g_assert_true (g_spawn_sync (NULL, argv, NULL, G_SPAWN_STDERR_TO_DEV_NULL, NULL, NULL, &out, NULL, &status, NULL));
  g_assert_true (g_spawn_check_wait_status (status, NULL));
  {
    gchar **lines = g_strsplit (out, "\n", -1);
    g_assert_cmpuint (g_strv_length (lines), >=, 3);
    for (guint q = 0; q < 3; q++) {
      double p = g_ascii_strtod (lines[q], NULL);
      g_test_message ("F%u: ours %.0f Hz, Praat %.0f Hz", q + 1, med[q], p);
      g_assert_cmpfloat (fabs (med[q] - p) / p, <, 0.06);
    }
    g_strfreev (lines);
  }
  g_unlink (wav);
  g_unlink (script);
  g_rmdir (dir);
  g_free (contents);
  g_free (out);
  g_free (wav);
  g_free (script);
  g_free (dir);
  g_free (praat);
  g_free (x);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/audio/formants/from-lpc-exact", test_from_lpc_exact);
  g_test_add_func ("/audio/formants/vowels-16k", test_vowels_16k);
  g_test_add_func ("/audio/formants/vowels-16k-high-f0", test_vowels_16k_high_f0);
  g_test_add_func ("/audio/formants/vowels-48k", test_vowels_48k);
  g_test_add_func ("/audio/formants/vowels-10k-order12", test_vowels_10k_order12);
  g_test_add_func ("/audio/formants/silence-invalid", test_silence_invalid);
  g_test_add_func ("/audio/formants/praat", test_praat);
  return g_test_run ();
}
