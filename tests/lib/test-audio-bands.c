/* Sonorant band energies and voicing (ALGORITHMS §4.5). */
#include "audio/vp-bands.h"
#include "audio/vp-features.h"

#include <glib.h>
#include <math.h>

static void
tone (double *x, guint n, double sr, double f, double amp, double offset)
{
  for (guint i = 0; i < n; i++)
    x[i] = offset + amp * sin (2 * G_PI * f * i / sr + 0.3);
}

/* A sine of amplitude A has power A²/2 in whichever band holds it. */
static void
test_tone_energies (void)
{
  const guint rates[] = { 8000, 16000, 44100, 48000 };

  for (guint r = 0; r < G_N_ELEMENTS (rates); r++) {
    VpBands *b = vp_bands_new (rates[r]);
    guint n = vp_bands_frame_length (b);
    double *x = g_new (double, n), out[VP_BANDS_N_OUT], p = log (0.5 * 0.5 / 2);

    g_assert_cmpuint (n, ==, (guint) lround (0.04 * rates[r]));
    /* 500 Hz: E_low = E_tot = ln(A²/2); E_mid far below */
    tone (x, n, rates[r], 500, 0.5, 0.0);
    vp_bands_process (b, x, out);
    g_test_message ("%u Hz, 500 Hz tone: E_low %.4f E_mid %.4f E_tot %.4f (expect %.4f)",
                    rates[r], out[0], out[1], out[2], p);
    g_assert_cmpfloat_with_epsilon (out[0], p, 0.01);
    g_assert_cmpfloat_with_epsilon (out[2], p, 0.01);
    g_assert_cmpfloat (out[1], <, p - 9.0);      /* < −40 dB */
    /* 2 kHz: in the mid band */
    tone (x, n, rates[r], 2000, 0.5, 0.0);
    vp_bands_process (b, x, out);
    g_assert_cmpfloat_with_epsilon (out[1], p, 0.01);
    g_assert_cmpfloat_with_epsilon (out[2], p, 0.01);
    g_assert_cmpfloat (out[0], <, p - 9.0);
    /* 60 Hz: below both bands, still in the total */
    tone (x, n, rates[r], 60, 0.5, 0.0);
    vp_bands_process (b, x, out);
    g_assert_cmpfloat_with_epsilon (out[2], p, 0.05);
    g_assert_cmpfloat (out[0], <, p - 2.0);
    /* a DC offset is removed */
    tone (x, n, rates[r], 500, 0.0, 0.25);
    vp_bands_process (b, x, out);
    g_assert_cmpfloat_with_epsilon (out[2], log (VP_BANDS_FLOOR), 1e-6);
    g_free (x);
    vp_bands_free (b);
  }
}

static void
test_silence (void)
{
  VpBands *b = vp_bands_new (16000);
  guint n = vp_bands_frame_length (b);
  double *x = g_new0 (double, n), out[VP_BANDS_N_OUT];

  vp_bands_process (b, x, out);
  for (guint i = 0; i < 3; i++)
    g_assert_cmpfloat_with_epsilon (out[i], log (VP_BANDS_FLOOR), 1e-9);
  g_assert_cmpfloat (out[3], ==, 0.0);
  /* denormal-sized samples stay finite */
  for (guint i = 0; i < n; i++)
    x[i] = (i & 1) ? 1e-310 : -1e-310;
  vp_bands_process (b, x, out);
  for (guint i = 0; i < VP_BANDS_N_OUT; i++)
    g_assert_true (isfinite (out[i]));
  g_free (x);
  vp_bands_free (b);
}

static guint32
lcg (guint32 *s)
{
  *s = *s * 1664525u + 1013904223u;
  return *s;
}

/* Periodic sounds (f0 75..500 Hz) are voiced, noise is not. */
static void
test_voicing (void)
{
  const double f0s[] = { 80, 120, 200, 300, 450 };
  VpBands *b = vp_bands_new (16000);
  guint n = vp_bands_frame_length (b);
  double *x = g_new (double, n), out[VP_BANDS_N_OUT], worst_noise = 0.0;
  guint32 s = 3;

  for (guint k = 0; k < G_N_ELEMENTS (f0s); k++) {
    for (guint i = 0; i < n; i++) {
      x[i] = 0.0;
      for (guint h = 1; h * f0s[k] < 4000; h++)
        x[i] += sin (2 * G_PI * h * f0s[k] * i / 16000.0 + h) / h;
      x[i] *= 0.1;
    }
    vp_bands_process (b, x, out);
    g_test_message ("f0 %.0f Hz: voicing %.3f", f0s[k], out[3]);
    g_assert_cmpfloat (out[3], >, 0.9);
    g_assert_cmpfloat (out[3], <=, 1.0);
  }
  for (guint trial = 0; trial < 50; trial++) {
    for (guint i = 0; i < n; i++)
      x[i] = 0.1 * ((lcg (&s) >> 8) / 8388608.0 - 1.0);
    vp_bands_process (b, x, out);
    g_assert_cmpfloat (out[3], >=, 0.0);
    worst_noise = MAX (worst_noise, out[3]);
  }
  g_test_message ("white noise: voicing at most %.3f over 50 frames", worst_noise);
  g_assert_cmpfloat (worst_noise, <, 0.45);
  g_free (x);
  vp_bands_free (b);
}

/* Through the analyser: names, and a tone burst marks the frames it covers. */
static void
test_analyser_bands (void)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  float *x = g_new0 (float, 16000), v[4];
  guint64 k;
  guint n_frames = 0;

  vp_features_config_init (&cfg);
  cfg.kinds = VP_FEATURE_BANDS;
  cfg.fps_n = 25;
  cfg.fps_d = 1;
  f = vp_features_new (&cfg, NULL);
  g_assert_cmpuint (vp_features_n_dims (f), ==, 4);
  g_assert_cmpstr (vp_features_dim_name (f, 0), ==, "bands.E_low");
  g_assert_cmpstr (vp_features_dim_name (f, 1), ==, "bands.E_mid");
  g_assert_cmpstr (vp_features_dim_name (f, 2), ==, "bands.E_tot");
  g_assert_cmpstr (vp_features_dim_name (f, 3), ==, "bands.voicing");
  /* 500 Hz tone, amplitude 0.5, from 0.4 s to 0.6 s */
  for (guint i = 6400; i < 9600; i++)
    x[i] = (float) (0.5 * sin (2 * G_PI * 500 * i / 16000.0));
  vp_features_push (f, x, 16000);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    double t = k / 25.0;

    if (t >= 0.44 && t <= 0.56) {
      g_assert_cmpfloat_with_epsilon (v[0], log (0.125), 0.01);
      g_assert_cmpfloat (v[3], >, 0.9);
    } else if (t <= 0.36 || t >= 0.64) {
      g_assert_cmpfloat_with_epsilon (v[2], log (VP_BANDS_FLOOR), 1e-5);
      g_assert_cmpfloat (v[3], ==, 0.0f);
    }
    n_frames++;
  }
  g_assert_cmpuint (n_frames, ==, 25);
  vp_features_free (f);
  g_free (x);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/audio/bands/tone-energies", test_tone_energies);
  g_test_add_func ("/audio/bands/silence", test_silence);
  g_test_add_func ("/audio/bands/voicing", test_voicing);
  g_test_add_func ("/audio/bands/analyser", test_analyser_bands);
  return g_test_run ();
}
