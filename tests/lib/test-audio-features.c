/* The streaming analyser: framing, timing, chunking, rates, robustness. */
#include "audio/vp-features.h"
#include "audio/vp-frame.h"
#include "core/vp-error.h"

#include <glib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- signals ------------------------------------------------------------------ */

static guint32
lcg (guint32 *s)
{
  *s = *s * 1664525u + 1013904223u;
  return *s;
}

static double
lcg_uniform (guint32 *s)
{
  return (lcg (s) >> 8) / 8388608.0 - 1.0;
}

/* Speech-like test material defined in continuous time (the same signal at
 * any sample rate, band-limited to 6.5 kHz): 0.2 s silence, then 0.4 s
 * segments alternating voiced vowels (harmonics of a gliding f0 shaped by
 * three moving formants) and unvoiced "fricatives" (a fixed set of
 * random-phase sinusoids 2.5–6.5 kHz), with amplitude ramps, ending with
 * silence. */
typedef struct {
  double f[3];
} Formants;

static const Formants vowel_targets[] = {
  { { 700, 1220, 2600 } }, { { 270, 2290, 3010 } }, { { 300, 870, 2240 } }, { { 530, 1840, 2480 } },
};

#define N_NOISE 120
typedef struct {
  double freq[N_NOISE], phase[N_NOISE];
} NoiseBank;

static void
noise_bank_init (NoiseBank *nb)
{
  guint32 s = 2024;

  for (guint i = 0; i < N_NOISE; i++) {
    nb->freq[i] = 2500.0 + 4000.0 * (0.5 + 0.5 * lcg_uniform (&s));
    nb->phase[i] = G_PI * lcg_uniform (&s);
  }
}

static double
envelope_gain (double f, const double *fm)
{
  const double bw[3] = { 80, 100, 140 };
  double g = (f / 100.0) / (1.0 + (f / 100.0) * (f / 100.0));

  for (guint q = 0; q < 3; q++) {
    double b2 = 0.25 * bw[q] * bw[q], d1 = f - fm[q], d2 = f + fm[q];
    g *= (fm[q] * fm[q] + b2) / sqrt ((d1 * d1 + b2) * (d2 * d2 + b2));
  }
  return g;
}

static double
speechlike (double t, const NoiseBank *nb)
{
  const double seg = 0.4, lead = 0.2;
  double u, ramp, s = 0.0;
  guint idx;

  if (t < lead)
    return 0.0;
  u = (t - lead) / seg;
  idx = (guint) u;
  if (idx >= 6)
    return 0.0;
  u -= idx;
  ramp = sin (G_PI * u);
  ramp *= ramp;
  if (idx % 2 == 0) {
    const Formants *a = &vowel_targets[(idx / 2) % 4], *b = &vowel_targets[(idx / 2 + 1) % 4];
    /* f0 = 100 + 30 τ/seg Hz over the segment, τ = time into it */
    double tau = u * seg, fm[3], f0 = 100.0 + 30.0 * u, ph = 2 * G_PI * (100.0 * tau + 15.0 * tau * u);

    for (guint q = 0; q < 3; q++)
      fm[q] = a->f[q] + (b->f[q] - a->f[q]) * u;
    for (guint h = 1; h * f0 < 6500.0; h++)
      s += envelope_gain (h * f0, fm) * cos (h * ph);
    return 0.05 * ramp * s;
  }
  for (guint i = 0; i < N_NOISE; i++)
    s += sin (2 * G_PI * nb->freq[i] * t + nb->phase[i]);
  return 0.01 * ramp * s;
}

static float *
make_speechlike (guint sr, gsize *n)
{
  NoiseBank nb;
  gsize len = (gsize) (2.8 * sr);
  float *x = g_new (float, len);

  noise_bank_init (&nb);
  for (gsize i = 0; i < len; i++)
    x[i] = (float) speechlike ((double) i / sr, &nb);
  *n = len;
  return x;
}

/* ---- helpers ------------------------------------------------------------------ */

static VpFeatures *
new_analyser (guint sr, gint fps_n, gint fps_d, guint kinds)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  GError *error = NULL;

  vp_features_config_init (&cfg);
  cfg.sample_rate = sr;
  cfg.fps_n = fps_n;
  cfg.fps_d = fps_d;
  cfg.kinds = kinds;
  f = vp_features_new (&cfg, &error);
  g_assert_no_error (error);
  return f;
}

/* All frames for x pushed in chunks from chunk(), then flushed. */
static float *
run_chunked (VpFeatures *f, const float *x, gsize n, guint32 seed, gsize fixed, guint *n_frames)
{
  GArray *out = g_array_new (FALSE, FALSE, sizeof (float));
  guint nd = vp_features_n_dims (f);
  float *v = g_new (float, nd);
  guint64 k, expect = 0;
  gsize pos = 0;
  guint32 s = seed;

  while (pos < n) {
    gsize m = fixed ? fixed : 1 + lcg (&s) % 3000;

    m = MIN (m, n - pos);
    vp_features_push (f, x + pos, m);
    pos += m;
    while (vp_features_pull (f, v, &k)) {
      g_assert_cmpuint (k, ==, expect);
      expect++;
      g_array_append_vals (out, v, nd);
    }
  }
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    g_assert_cmpuint (k, ==, expect);
    expect++;
    g_array_append_vals (out, v, nd);
  }
  *n_frames = (guint) expect;
  g_free (v);
  return (float *) g_array_free (out, FALSE);
}

static float *
run_whole (VpFeatures *f, const float *x, gsize n, guint *n_frames)
{
  return run_chunked (f, x, n, 0, MAX (n, 1), n_frames);
}

/* ---- tests --------------------------------------------------------------------- */

static void
test_kinds_and_names (void)
{
  guint kinds = 0;
  GError *error = NULL;
  gchar *s;
  VpFeaturesConfig cfg;
  VpFeatures *f;

  g_assert_true (vp_feature_kinds_from_string ("lpc, bands+formants", &kinds, &error));
  g_assert_cmpuint (kinds, ==, VP_FEATURE_LPC | VP_FEATURE_BANDS | VP_FEATURE_FORMANTS);
  s = vp_feature_kinds_to_string (kinds);
  g_assert_cmpstr (s, ==, "lpc,formants,bands");
  g_free (s);
  g_assert_true (vp_feature_kinds_from_string ("all", &kinds, NULL));
  g_assert_cmpuint (kinds, ==, VP_FEATURE_ALL);
  g_assert_true (vp_feature_kinds_from_string ("default", &kinds, NULL));
  g_assert_cmpuint (kinds, ==, VP_FEATURE_DEFAULT);
  g_assert_false (vp_feature_kinds_from_string ("lpc,mfcc", &kinds, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);
  g_assert_false (vp_feature_kinds_from_string (" , ", &kinds, &error));
  g_clear_error (&error);

  vp_features_config_init (&cfg);
  cfg.kinds = VP_FEATURE_ALL;
  /* 16 kHz: p = 18 → 19 + 18 + 13 + 13 + 7 + 4 */
  g_assert_cmpuint (vp_features_config_n_dims (&cfg), ==, 74);
  f = vp_features_new (&cfg, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_features_n_dims (f), ==, 74);
  g_assert_cmpuint (vp_features_get_config (f)->lpc_order, ==, 18);
  g_assert_cmpstr (vp_features_dim_name (f, 0), ==, "lpc.lnG");
  g_assert_cmpstr (vp_features_dim_name (f, 18), ==, "lpc.a18");
  g_assert_cmpstr (vp_features_dim_name (f, 19), ==, "lpc-cepstra.c1");
  g_assert_cmpstr (vp_features_dim_name (f, 37), ==, "rasta-plp.c0");
  g_assert_cmpstr (vp_features_dim_name (f, 50), ==, "plp.c0");
  g_assert_cmpstr (vp_features_dim_name (f, 63), ==, "formants.F1");
  g_assert_cmpstr (vp_features_dim_name (f, 70), ==, "bands.E_low");
  g_assert_cmpstr (vp_features_dim_name (f, 73), ==, "bands.voicing");
  g_assert_cmpint (vp_features_group_offset (f, VP_FEATURE_FORMANTS), ==, 63);
  vp_features_free (f);
  /* the offsets from the configuration alone agree with an instance's, for
   * every group of several selections and LPC orders */
  {
    static const guint sel[] = { VP_FEATURE_ALL, VP_FEATURE_DEFAULT, VP_FEATURE_BANDS,
        VP_FEATURE_LPC | VP_FEATURE_BANDS, VP_FEATURE_RASTA_PLP | VP_FEATURE_FORMANTS };
    static const guint orders[] = { 0, 7, 12 };

    for (guint a = 0; a < G_N_ELEMENTS (sel); a++)
      for (guint o = 0; o < G_N_ELEMENTS (orders); o++) {
        vp_features_config_init (&cfg);
        cfg.kinds = sel[a];
        cfg.lpc_order = orders[o];
        f = vp_features_new (&cfg, &error);
        g_assert_no_error (error);
        for (guint k = 0; k < VP_FEATURE_N_KINDS; k++)
          g_assert_cmpint (vp_features_config_group_offset (&cfg, 1u << k), ==,
              vp_features_group_offset (f, 1u << k));
        vp_features_free (f);
      }
    vp_features_config_init (&cfg);
    cfg.fps_n = 0;   /* invalid */
    g_assert_cmpint (vp_features_config_group_offset (&cfg, VP_FEATURE_BANDS), ==, -1);
  }

  /* the default: lpc-cepstra, rasta-plp, formants, bands */
  vp_features_config_init (&cfg);
  g_assert_cmpuint (vp_features_config_n_dims (&cfg), ==, 18 + 13 + 7 + 4);
  /* the analysis rate, not the input rate, sets the dimensions */
  cfg.sample_rate = 44100;
  g_assert_cmpuint (vp_features_config_n_dims (&cfg), ==, 42);

  /* invalid configurations are errors, not crashes */
  vp_features_config_init (&cfg);
  cfg.fps_n = 0;
  g_assert_null (vp_features_new (&cfg, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);
  vp_features_config_init (&cfg);
  cfg.lpc_order = 200;
  g_assert_null (vp_features_new (&cfg, &error));
  g_clear_error (&error);
  vp_features_config_init (&cfg);
  cfg.kinds = 0;
  g_assert_null (vp_features_new (&cfg, &error));
  g_clear_error (&error);
  vp_features_config_init (&cfg);
  cfg.sample_rate = 10;
  g_assert_null (vp_features_new (&cfg, &error));
  g_clear_error (&error);
  vp_features_config_init (&cfg);
  cfg.av_offset = NAN;
  g_assert_null (vp_features_new (&cfg, &error));
  g_clear_error (&error);
}

/* ⌈N·fps/sr⌉ frames numbered from 0, at every frame rate. */
static void
test_frame_count (void)
{
  const gint fps[][2] = { { 30000, 1001 }, { 25, 1 }, { 30, 1 }, { 50, 1 }, { 60, 1 }, { 100, 1 } };
  const gsize lengths[] = { 0, 1, 533, 16000, 16001, 48000 + 17 };
  float *x = g_new0 (float, 48100);

  for (guint r = 0; r < G_N_ELEMENTS (fps); r++) {
    for (guint l = 0; l < G_N_ELEMENTS (lengths); l++) {
      VpFeatures *f = new_analyser (16000, fps[r][0], fps[r][1], VP_FEATURE_ALL);
      guint n_frames;
      float *out = run_whole (f, x, lengths[l], &n_frames);
      guint64 expect = (lengths[l] * fps[r][0] + 16000ull * fps[r][1] - 1) / (16000ull * fps[r][1]);

      g_assert_cmpuint (n_frames, ==, expect);
      for (gsize i = 0; i < (gsize) n_frames * vp_features_n_dims (f); i++)
        g_assert_true (isfinite (out[i]));
      g_free (out);
      vp_features_free (f);
    }
  }
  g_free (x);
}

/* Bit-identical output whatever the push sizes, on the direct, the
 * polyphase (44.1 kHz) and the interpolated-kernel (22222 Hz) paths. */
static void
test_chunk_invariance (void)
{
  const guint rates[] = { 16000, 44100, 22222, 8000 };

  for (guint r = 0; r < G_N_ELEMENTS (rates); r++) {
    gsize n;
    float *x = make_speechlike (rates[r], &n), *ref, *out;
    VpFeatures *f = new_analyser (rates[r], 30000, 1001, VP_FEATURE_ALL);
    guint nd = vp_features_n_dims (f), n_ref, n_out;
    const gsize fixed[] = { 1, 7, 160, 1001, 4096, 0, 0 };

    ref = run_whole (f, x, n, &n_ref);
    g_assert_cmpuint (n_ref, ==, 84);
    for (guint c = 0; c < G_N_ELEMENTS (fixed); c++) {
      vp_features_reset (f);
      out = run_chunked (f, x, n, 17 + c, fixed[c], &n_out);
      g_assert_cmpuint (n_out, ==, n_ref);
      g_assert_cmpmem (out, (gsize) n_out * nd * sizeof (float), ref, (gsize) n_ref * nd * sizeof (float));
      g_free (out);
    }
    g_free (ref);
    g_free (x);
    vp_features_free (f);
  }
}

/* A short tone burst centred on frame k's time gives that frame the
 * highest energy, at every frame rate and with an offset. */
static void
test_timing (void)
{
  const gint fps[][2] = { { 30000, 1001 }, { 25, 1 }, { 30, 1 }, { 50, 1 }, { 60, 1 }, { 100, 1 } };
  const double offsets[] = { 0.0, 0.1, -0.05 };

  for (guint r = 0; r < G_N_ELEMENTS (fps); r++) {
    for (guint o = 0; o < G_N_ELEMENTS (offsets); o++) {
      VpFeaturesConfig cfg;
      VpFeatures *f;
      const guint target = 20, sr = 16000;
      double tb = target * (double) fps[r][1] / fps[r][0] + offsets[o];
      gsize n = sr * 2;
      float *x = g_new0 (float, n), *out;
      guint n_frames, best = 0, best_plp = 0, nd, e_off, plp_off;

      /* 5 ms Hann-shaped 1 kHz burst centred at tb */
      for (gsize i = 0; i < n; i++) {
        double t = (double) i / sr - tb;
        if (fabs (t) < 0.0025)
          x[i] = (float) (0.5 * cos (G_PI * t / 0.005) * cos (G_PI * t / 0.005) * sin (2 * G_PI * 1000 * t));
      }
      vp_features_config_init (&cfg);
      cfg.fps_n = fps[r][0];
      cfg.fps_d = fps[r][1];
      cfg.kinds = VP_FEATURE_PLP | VP_FEATURE_BANDS;
      cfg.av_offset = offsets[o];
      f = vp_features_new (&cfg, NULL);
      nd = vp_features_n_dims (f);
      e_off = (guint) vp_features_group_offset (f, VP_FEATURE_BANDS) + 2;
      plp_off = (guint) vp_features_group_offset (f, VP_FEATURE_PLP);
      out = run_whole (f, x, n, &n_frames);
      for (guint k = 1; k < n_frames; k++) {
        if (out[k * nd + e_off] > out[best * nd + e_off])
          best = k;
        if (out[k * nd + plp_off] > out[best_plp * nd + plp_off])
          best_plp = k;
      }
      g_assert_cmpuint (best, ==, target);
      /* PLP runs on rastamat's 100 Hz frames and is interpolated: within a frame at 100 fps */
      g_assert_cmpint (abs ((gint) best_plp - (gint) target), <=, fps[r][0] / fps[r][1] >= 100 ? 1 : 0);
      g_free (out);
      g_free (x);
      vp_features_free (f);
    }
  }
}

static void
check_all_finite (const float *v, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (!isfinite (v[i]))
      g_error ("non-finite output at %zu", i);
}

/* Digital zero, near-zero, clipping and non-finite input give finite output. */
static void
test_robustness (void)
{
  const gsize n = 32000;
  float *x = g_new (float, n), *out, *ref;
  VpFeatures *f = new_analyser (16000, 30000, 1001, VP_FEATURE_ALL);
  guint nd = vp_features_n_dims (f), nf, nf2;
  gsize bad;

  /* digital zero: features at their floors */
  memset (x, 0, n * sizeof (float));
  out = run_whole (f, x, n, &nf);
  check_all_finite (out, (gsize) nf * nd);
  for (guint k = 0; k < nf; k++) {
    /* ln G = ½ ln(σ² Σ w²), σ = 2^−15, 400-point Hamming window: Σ w² = 158.57 */
    g_assert_cmpfloat_with_epsilon (out[k * nd + 0], 0.5 * log (158.569 / (32768.0 * 32768.0)), 1e-4);
    g_assert_cmpfloat (out[k * nd + 69], ==, 0.0f);     /* formants.valid */
    g_assert_cmpfloat (out[k * nd + 73], ==, 0.0f);     /* voicing */
  }
  g_free (out);

  /* denormal-level noise, then full-scale square wave (clipping) */
  for (gsize i = 0; i < n; i++)
    x[i] = i < n / 2 ? (float) (1e-38 * ((i * 7) % 3 - 1.0)) : ((i / 40) % 2 ? 1.0f : -1.0f);
  vp_features_reset (f);
  out = run_whole (f, x, n, &nf);
  check_all_finite (out, (gsize) nf * nd);
  g_free (out);

  /* NaN / Inf samples are replaced by 0 and counted */
  for (gsize i = 0; i < n; i++)
    x[i] = (float) (0.3 * sin (0.05 * i));
  vp_features_reset (f);
  ref = NULL;
  {
    float *y = g_memdup2 (x, n * sizeof (float));
    y[100] = y[5000] = y[5001] = 0.0f;
    y[20000] = 0.0f;
    ref = run_whole (f, y, n, &nf);
    g_free (y);
  }
  x[100] = NAN;
  x[5000] = INFINITY;
  x[5001] = -INFINITY;
  x[20000] = NAN;
  vp_features_reset (f);
  bad = vp_features_push (f, x, n);
  g_assert_cmpuint (bad, ==, 4);
  vp_features_flush (f);
  out = g_new (float, (gsize) nf * nd);
  nf2 = 0;
  while (vp_features_pull (f, out + (gsize) nf2 * nd, NULL))
    nf2++;
  g_assert_cmpuint (nf2, ==, nf);
  check_all_finite (out, (gsize) nf * nd);
  g_assert_cmpmem (out, (gsize) nf * nd * sizeof (float), ref, (gsize) nf * nd * sizeof (float));
  g_free (out);
  g_free (ref);

  /* pushing after flush is ignored; reset starts over */
  g_assert_cmpuint (vp_features_push (f, x, 100), ==, 0);
  g_assert_cmpuint (vp_features_n_ready (f), ==, 0);
  vp_features_reset (f);
  g_assert_cmpuint (vp_features_samples_in (f), ==, 0);
  vp_features_flush (f);
  g_assert_cmpuint (vp_features_n_ready (f), ==, 0);      /* empty stream, no frames */

  vp_features_free (f);
  g_free (x);
}

/* Frames are released as soon as their samples are in: after N samples,
 * every frame with t_k ≤ N/sr − latency is ready. */
static void
test_latency (void)
{
  const guint rates[] = { 16000, 48000, 8000 };

  for (guint r = 0; r < G_N_ELEMENTS (rates); r++) {
    VpFeatures *f = new_analyser (rates[r], 30000, 1001, VP_FEATURE_ALL);
    gsize n = rates[r];
    float *x = g_new0 (float, n);
    double lat = vp_features_latency (f);
    guint ready;

    g_assert_cmpfloat (lat, >, 0.0);
    g_assert_cmpfloat (lat, <, 0.05);
    vp_features_push (f, x, n);
    ready = vp_features_n_ready (f);
    g_test_message ("%u Hz: latency %.1f ms, %u frames ready after 1 s", rates[r], 1000 * lat, ready);
    g_assert_cmpuint (ready, >=, (guint) floor ((1.0 - lat) * 30000 / 1001) + 1);
    g_assert_cmpuint (ready, <=, 30);
    g_free (x);
    vp_features_free (f);
  }
}

/* The same continuous-time signal sampled at 16, 22.05, 44.1 and 48 kHz
 * gives nearly the same features (the input is resampled to 16 kHz). */
static void
test_rate_agreement (void)
{
  const guint rates[] = { 48000, 44100, 22050 };
  gsize n16;
  float *x16 = make_speechlike (16000, &n16), *ref;
  VpFeatures *f16 = new_analyser (16000, 30000, 1001, VP_FEATURE_ALL);
  guint nd = vp_features_n_dims (f16), nf16;
  /* per group: worst |Δ| and the group's spread (RMS about its mean) for scale */
  const VpFeatureKind groups[] = { VP_FEATURE_LPC, VP_FEATURE_LPC_CEPSTRA, VP_FEATURE_RASTA_PLP,
                                   VP_FEATURE_PLP, VP_FEATURE_FORMANTS, VP_FEATURE_BANDS };
  const guint sizes[] = { 19, 18, 13, 13, 7, 4 };
  /* tolerances on max |Δ| relative to the group RMS spread (measured, with
   * the default −40 dB LPC noise floor: 48 kHz ≤ 1e−4, 44.1 kHz ≤ 1e−3,
   * 22.05 kHz ≤ 3e−3, where the 70 dB resampler's images fill the LPC's
   * spectral hole above 6.5 kHz) */
  const double tol[] = { 0.01, 0.01, 0.005, 0.005, 0.01, 0.005 };

  ref = run_whole (f16, x16, n16, &nf16);
  for (guint r = 0; r < G_N_ELEMENTS (rates); r++) {
    gsize n;
    float *x = make_speechlike (rates[r], &n), *out;
    VpFeatures *f = new_analyser (rates[r], 30000, 1001, VP_FEATURE_ALL);
    guint nf;

    out = run_whole (f, x, n, &nf);
    g_assert_cmpuint (nf, ==, nf16);
    for (guint g = 0; g < G_N_ELEMENTS (groups); g++) {
      guint off = (guint) vp_features_group_offset (f, groups[g]);
      double worst = 0.0, mean = 0.0, var = 0.0, cnt = 0.0, valid_mismatch = 0.0;

      for (guint k = 0; k < nf; k++)
        for (guint d = off; d < off + sizes[g]; d++) {
          mean += ref[k * nd + d];
          cnt++;
        }
      mean /= cnt;
      for (guint k = 0; k < nf; k++) {
        /* formants: compare only frames both call valid */
        if (groups[g] == VP_FEATURE_FORMANTS) {
          gboolean va = ref[k * nd + off + 6] == 1.0f, vb = out[k * nd + off + 6] == 1.0f;
          if (va != vb)
            valid_mismatch++;
          if (!va || !vb)
            continue;
        }
        for (guint d = off; d < off + sizes[g]; d++) {
          var += (ref[k * nd + d] - mean) * (ref[k * nd + d] - mean);
          worst = MAX (worst, fabs (out[k * nd + d] - ref[k * nd + d]));
        }
      }
      var /= cnt;
      g_test_message ("%u vs 16000 Hz, %s: max |diff| %.2e (group RMS spread %.2f, ratio %.1e)%s",
                      rates[r], vp_feature_kind_name (groups[g]), worst, sqrt (var), worst / sqrt (var),
                      groups[g] == VP_FEATURE_FORMANTS ? (valid_mismatch > 0 ? ", validity differs" : ", same validity") : "");
      g_assert_cmpfloat (worst / sqrt (var), <, tol[g]);
      if (groups[g] == VP_FEATURE_FORMANTS)
        g_assert_cmpfloat (valid_mismatch, <=, 0.05 * nf);
    }
    g_free (out);
    g_free (x);
    vp_features_free (f);
  }
  g_free (ref);
  g_free (x16);
  vp_features_free (f16);
}

/* The resampler is linear-phase with no delay: a band-limited sine comes
 * out as the same sine at the new rate. */
static void
test_resampler (void)
{
  const guint pairs[][2] = { { 48000, 16000 }, { 44100, 16000 }, { 8000, 16000 }, { 22222, 16000 },
                             { 16000, 16000 }, { 22050, 30000 } };

  for (guint p = 0; p < G_N_ELEMENTS (pairs); p++) {
    guint fi = pairs[p][0], fo = pairs[p][1];
    gsize n = fi, m;
    float *x = g_new (float, n), *y;
    double worst = 0.0, f = 1234.5;

    for (gsize i = 0; i < n; i++)
      x[i] = (float) (0.5 * sin (2 * G_PI * f * i / fi + 0.4));
    y = vp_resample (x, n, fi, fo, &m);
    g_assert_cmpuint (m, ==, ((guint64) n * fo + fi - 1) / fi);
    /* away from the ends (the stream is zero outside) */
    for (gsize j = fo / 50; j + fo / 50 < m; j++)
      worst = MAX (worst, fabs (y[j] - 0.5 * sin (2 * G_PI * f * j / fo + 0.4)));
    g_test_message ("%u -> %u Hz: max error %.2e", fi, fo, worst);
    g_assert_cmpfloat (worst, <, 1e-3);
    g_free (x);
    g_free (y);
  }
  /* stop band: a 9 kHz tone is removed when going to 16 kHz */
  {
    gsize n = 48000, m;
    float *x = g_new (float, n), *y;
    double rms = 0.0;

    for (gsize i = 0; i < n; i++)
      x[i] = (float) (0.5 * sin (2 * G_PI * 9000.0 * i / 48000.0));
    y = vp_resample (x, n, 48000, 16000, &m);
    for (gsize j = 320; j + 320 < m; j++)
      rms += y[j] * y[j];
    rms = sqrt (rms / (m - 640));
    g_test_message ("9 kHz tone 48 -> 16 kHz: %.1f dB", 20 * log10 (rms / (0.5 / G_SQRT2)));
    g_assert_cmpfloat (rms, <, 0.5 / G_SQRT2 * pow (10, -60 / 20.0));
    g_free (x);
    g_free (y);
  }
}

/* vp_features_restart(): a stream starting at t0 = 0.1 s, between frames
 * 2 and 3 of the NTSC grid, numbered from frame 3 with lead 3T − t0, gives
 * the frames of the whole stream (once the windows no longer reach before t0). */
static void
test_restart_on_grid (void)
{
  gsize n;
  float *x = make_speechlike (16000, &n), *a, *b;
  const guint kinds = VP_FEATURE_LPC | VP_FEATURE_PLP | VP_FEATURE_FORMANTS | VP_FEATURE_BANDS;
  VpFeatures *f = new_analyser (16000, 30000, 1001, kinds);
  guint nd = vp_features_n_dims (f), na, nb = 0;
  const gsize s0 = 1600;
  double worst = 0.0;
  guint64 k;

  a = run_whole (f, x, n, &na);
  vp_features_restart (f, 3, 3 * 1001.0 / 30000.0 - 0.1);
  vp_features_push (f, x + s0, n - s0);
  vp_features_flush (f);
  b = g_new (float, (gsize) na * nd);
  while (vp_features_pull (f, b + (gsize) nb * nd, &k)) {
    g_assert_cmpuint (k, ==, 3 + nb);
    nb++;
  }
  g_assert_cmpuint (nb, ==, na - 3);
  for (guint j = 3; j < nb; j++)          /* frames 6.. : windows after t0 */
    for (guint d = 0; d < nd; d++)
      worst = MAX (worst, fabs (b[(gsize) j * nd + d] - a[(gsize) (j + 3) * nd + d]));
  g_test_message ("restarted vs whole stream: max |diff| %.2e", worst);
  g_assert_cmpfloat (worst, <, 1e-4);
  g_free (a);
  g_free (b);
  g_free (x);
  vp_features_free (f);
}

/* Two analysers on two threads give the same as one alone (no shared state). */
static gpointer
thread_run (gpointer data)
{
  const float *x = data;
  VpFeatures *f = new_analyser (44100, 30000, 1001, VP_FEATURE_ALL);
  guint nf;
  float *out = run_chunked (f, x, 44100 * 2, 5, 0, &nf);

  vp_features_free (f);
  return out;
}

static void
test_threads (void)
{
  gsize n;
  float *x = make_speechlike (44100, &n), *ref, *a, *b;
  VpFeatures *f = new_analyser (44100, 30000, 1001, VP_FEATURE_ALL);
  guint nf, nd = vp_features_n_dims (f);
  GThread *t1, *t2;

  ref = run_whole (f, x, 44100 * 2, &nf);
  t1 = g_thread_new ("a", thread_run, x);
  t2 = g_thread_new ("b", thread_run, x);
  a = g_thread_join (t1);
  b = g_thread_join (t2);
  g_assert_cmpmem (a, (gsize) nf * nd * sizeof (float), ref, (gsize) nf * nd * sizeof (float));
  g_assert_cmpmem (b, (gsize) nf * nd * sizeof (float), ref, (gsize) nf * nd * sizeof (float));
  g_free (a);
  g_free (b);
  g_free (ref);
  g_free (x);
  vp_features_free (f);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/audio/features/kinds-and-names", test_kinds_and_names);
  g_test_add_func ("/audio/features/frame-count", test_frame_count);
  g_test_add_func ("/audio/features/chunk-invariance", test_chunk_invariance);
  g_test_add_func ("/audio/features/timing", test_timing);
  g_test_add_func ("/audio/features/robustness", test_robustness);
  g_test_add_func ("/audio/features/latency", test_latency);
  g_test_add_func ("/audio/features/rate-agreement", test_rate_agreement);
  g_test_add_func ("/audio/features/resampler", test_resampler);
  g_test_add_func ("/audio/features/restart-on-grid", test_restart_on_grid);
  g_test_add_func ("/audio/features/threads", test_threads);
  return g_test_run ();
}
