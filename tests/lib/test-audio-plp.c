/* RASTA-PLP and PLP (ALGORITHMS §4.4) against golden values and invariants.
 *
 * The golden cepstra were computed with the project's reference oracle
 * (shared/oracles/rastaplp_ref.py, rastaplp(x, sr, dorasta, order), which
 * follows rastamat's rastaplp.m, 2012 revision) on the signal made by
 * test_signal() below, and are kept here as plain figures. */
#include "audio/vp-features.h"
#include "audio/vp-plp.h"

#include <glib.h>
#include <math.h>
#include <string.h>

/* 0.5 s: a chirp 200 Hz + 300 Hz/s·t, a 1200 Hz tone and LCG noise (seed 1). */
static double *
test_signal (guint sr, gsize *n)
{
  gsize len = sr / 2;
  double *x = g_new (double, len);
  guint32 s = 1;

  for (gsize i = 0; i < len; i++) {
    double t = (double) i / sr, u;

    s = s * 1664525u + 1013904223u;
    u = (s >> 8) / 8388608.0 - 1.0;
    x[i] = 0.3 * sin (2 * G_PI * (200 * t + 300 * t * t)) + 0.2 * sin (2 * G_PI * 1200 * t) + 0.01 * u;
  }
  *n = len;
  return x;
}

typedef struct {
  guint frame;
  double rasta[13];
  double plp[13];
} Golden;

/* sr 16000, order 12 (48 frames) */
static const Golden golden16[] = {
  { 0, {-0.6558703397, -0.3993365345, -0.262803945, -0.2498522979, -0.2147370185, -0.1783942476, -0.1392972308, -0.108149094, -0.07805579547, -0.0523286553, -0.0294245434, -0.008003566691, 0.0153701269},
       {6.799736046, 0.2306184287, -0.3428222617, -0.2012947114, 0.5389559631, -0.09604518432, -0.8770583846, -0.6420274974, -0.1370545951, 0.0004824150387, -0.01472821785, -0.1028778598, -0.2247661277} },
  { 3, {-0.6558703397, -0.3993365345, -0.262803945, -0.2498522979, -0.2147370185, -0.1783942476, -0.1392972308, -0.108149094, -0.07805579547, -0.0523286553, -0.0294245434, -0.008003566691, 0.0153701269},
       {6.816403569, 0.2207119054, -0.3643329261, -0.2482721092, 0.4234060539, -0.1238739566, -0.9747756523, -0.6302729138, -0.1460087921, -0.02813166501, -0.004430447147, -0.1216884552, -0.2225477243} },
  { 4, {-0.6574575923, -0.399593874, -0.2724966125, -0.2751441494, -0.2385624638, -0.2087660467, -0.1619307167, -0.1099604412, -0.09308177776, -0.05398606703, -0.03371808049, -0.02015978321, 0.02830944798},
       {6.798623389, 0.232527875, -0.3658266897, -0.3040555669, 0.470480286, -0.2209459742, -0.943130867, -0.6317691649, -0.1755906205, 0.0004900337026, -0.01511823361, -0.1240850786, -0.2113785164} },
  { 5, {-0.6635130066, -0.39610481, -0.2848274326, -0.2991276698, -0.2554878726, -0.2462946987, -0.1680891817, -0.1275656148, -0.09019567014, -0.06500114811, -0.03401353896, -0.02426989871, 0.03113635142},
       {6.808230586, 0.2295707904, -0.3889977501, -0.2898122026, 0.4141415193, -0.251205028, -0.9029970276, -0.7284422867, -0.08724693324, -0.04247677769, -0.01073315915, -0.1090422932, -0.2250526815} },
  { 10, {-0.6513634999, -0.4193053279, -0.3204315104, -0.3802393054, -0.3786908923, -0.3329337011, -0.2149263166, -0.1645036581, -0.06663832125, -0.06031722132, -0.06377040855, 0.02449493251, 0.01435276989},
       {6.846787742, 0.1882747194, -0.4128802637, -0.3829078872, 0.2607706202, -0.3256237277, -0.9766160163, -0.7156435628, -0.07834080035, 0.04539520953, -0.06174641157, -0.01185973811, -0.258781808} },
  { 11, {-0.654828734, -0.4225951882, -0.3247571406, -0.4076767944, -0.3850372205, -0.3517610377, -0.2280942995, -0.1495317246, -0.07433824617, -0.05128448577, -0.05798820472, 0.02606074457, 0.01857146667},
       {6.806598594, 0.2147065942, -0.4344570415, -0.4233781511, 0.2698701273, -0.3653283812, -0.9975041459, -0.6697978184, -0.08782214026, 0.0306107051, 0.005898036337, -0.06373642281, -0.2099064175} },
  { 30, {-0.7100926552, -0.4874909973, -0.4706213613, -0.6004352337, -0.5754722353, -0.424059641, -0.2021940281, -0.02798558298, 0.03151009639, 0.03473110011, 0.03358092993, 0.07853692696, 0.09252738749},
       {6.756393504, 0.07363198315, -0.7032559362, -0.8504893436, -0.209522961, -0.6135229277, -1.024610465, -0.453177295, 0.1767797623, 0.3075599675, 0.18753125, 0.1324843114, -0.1027980026} },
  { 31, {-0.7047536747, -0.4914224009, -0.4644427591, -0.6022903343, -0.5725662229, -0.4005315518, -0.2018697464, 9.127010111e-06, 0.03476642204, 0.03507981427, 0.03715441375, 0.07197482941, 0.08587319222},
       {6.710669884, 0.08265760735, -0.7425018672, -0.8895066863, -0.2227676223, -0.6326091015, -1.02842991, -0.412673485, 0.1877416292, 0.3208677054, 0.2033813967, 0.1284150941, -0.09453592882} },
  { 47, {-0.7172343436, -0.5040570977, -0.4745476098, -0.5524795724, -0.4558205762, -0.2150767147, 0.09607814212, 0.1716585898, 0.1927567164, 0.06928818641, -0.003449388782, 0.05048834131, 0.002340117918},
       {6.655140596, -0.07580098882, -0.9739572427, -1.167177333, -0.4660449609, -0.5608819845, -0.7418632435, -0.08876180352, 0.4873486209, 0.456104608, 0.2347694775, 0.03063435951, -0.1621543873} },
};

/* sr 8000, order 8 (rastamat's default order; 48 frames) */
static const Golden golden8[] = {
  { 4, {-0.8030849555, -0.4165909629, -0.2714127984, -0.2896931616, -0.2019973448, -0.1582489581, -0.08489253096, -0.0555749736, 0.001660333885},
       {6.575882852, 0.04139104803, -0.4380596214, 0.3454190718, -0.1358924969, -0.9975040184, -0.4146977256, 0.0332479675, -0.00116618166} },
  { 20, {-0.8394801628, -0.4962978039, -0.4857876596, -0.5927818742, -0.4190188805, -0.1799037169, -0.01428746974, 0.03809338613, 0.04730573234},
       {6.555194943, -0.04484410319, -0.7283330781, -0.08547192988, -0.4054792854, -0.9833530163, -0.273378828, 0.2862272995, 0.1376968924} },
  { 47, {-0.8565772378, -0.5303689361, -0.5082258548, -0.536950495, -0.1589806962, 0.1134004921, 0.2028086807, 0.05195991153, -0.02463565569},
       {6.368026384, -0.270887774, -1.236423553, -0.5779743744, -0.4292426794, -0.5546307536, 0.3321661566, 0.5959149499, 0.1235671027} },
};

/* rastamat framing over the whole signal; compare the listed frames. */
static void
check_golden (guint sr, guint order, const Golden *g, guint n_golden, guint expect_frames)
{
  gsize n;
  double *x = test_signal (sr, &n);
  VpPlp *p = vp_plp_new (sr, order);
  guint len = vp_plp_frame_length (p), hop = vp_plp_hop (p), nfr = 0, next = 0;
  double worst = 0.0;

  for (gsize start = 0; start + len <= n; start += hop, nfr++) {
    double r[13], q[13];

    vp_plp_process (p, x + start, r, q);
    if (next < n_golden && g[next].frame == nfr) {
      for (guint i = 0; i <= order; i++) {
        worst = MAX (worst, fabs (r[i] - g[next].rasta[i]));
        worst = MAX (worst, fabs (q[i] - g[next].plp[i]));
      }
      next++;
    }
  }
  g_test_message ("sr %u order %u: %u frames, max |c - golden| = %.2e", sr, order, nfr, worst);
  g_assert_cmpuint (nfr, ==, expect_frames);   /* ⌊(N − win)/hop⌋ + 1 */
  g_assert_cmpuint (next, ==, n_golden);
  g_assert_cmpfloat (worst, <, 1e-8);
  vp_plp_free (p);
  g_free (x);
}

static void
test_golden_16k (void)
{
  VpPlp *p = vp_plp_new (16000, 12);

  g_assert_cmpuint (vp_plp_frame_length (p), ==, 400);
  g_assert_cmpuint (vp_plp_hop (p), ==, 160);
  vp_plp_free (p);
  check_golden (16000, 12, golden16, G_N_ELEMENTS (golden16), 48);
}

static void
test_golden_8k (void)
{
  check_golden (8000, 8, golden8, G_N_ELEMENTS (golden8), 48);
}

/* The streaming analyser at 100 fps with a 12.5 ms offset puts frame k's
 * centre at sample 160k + 200, 1/320 of a hop after rastamat frame k's
 * centre (160k + 199.5): a known interpolation between golden frames. */
static void
test_analyser_interpolation (void)
{
  const guint pairs[][2] = { { 3, 4 }, { 4, 5 }, { 10, 11 }, { 30, 31 } };
  VpFeaturesConfig cfg;
  VpFeatures *f;
  gsize n;
  double *x = test_signal (16000, &n), worst = 0.0;
  float *xf = g_new (float, n), v[26];
  guint64 k;
  GError *error = NULL;

  for (gsize i = 0; i < n; i++)
    xf[i] = (float) x[i];
  vp_features_config_init (&cfg);
  cfg.fps_n = 100;
  cfg.fps_d = 1;
  cfg.kinds = VP_FEATURE_RASTA_PLP | VP_FEATURE_PLP;
  cfg.av_offset = 0.0125;
  cfg.analysis_rate = 0;      /* the input as it is: no band-limiting filter */
  f = vp_features_new (&cfg, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_features_n_dims (f), ==, 26);
  g_assert_cmpstr (vp_features_dim_name (f, 0), ==, "rasta-plp.c0");
  g_assert_cmpstr (vp_features_dim_name (f, 25), ==, "plp.c12");
  vp_features_push (f, xf, n);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    for (guint p = 0; p < G_N_ELEMENTS (pairs); p++) {
      const Golden *a = NULL, *b = NULL;

      if (k != pairs[p][0])
        continue;
      for (guint i = 0; i < G_N_ELEMENTS (golden16); i++) {
        if (golden16[i].frame == pairs[p][0])
          a = &golden16[i];
        if (golden16[i].frame == pairs[p][1])
          b = &golden16[i];
      }
      for (guint i = 0; i < 13; i++) {
        double er = (319.0 * a->rasta[i] + b->rasta[i]) / 320.0;
        double ep = (319.0 * a->plp[i] + b->plp[i]) / 320.0;
        worst = MAX (worst, fabs (v[i] - er));
        worst = MAX (worst, fabs (v[13 + i] - ep));
      }
    }
  }
  g_test_message ("analyser (float input) vs interpolated golden: %.2e", worst);
  g_assert_cmpfloat (worst, <, 1e-4);
  vp_features_free (f);
  g_free (x);
  g_free (xf);
}

/* rastamat's comment table: E(f) at the 8 kHz band centres 2..16. */
static void
test_equal_loudness (void)
{
  const double table[15] = { 0.000479, 0.005949, 0.021117, 0.044806, 0.073345, 0.104417, 0.137717,
                             0.174255, 0.215590, 0.263260, 0.318302, 0.380844, 0.449798, 0.522813,
                             0.596597 };
  guint nb = vp_plp_n_bands (8000);

  g_assert_cmpuint (nb, ==, 17);
  g_assert_cmpuint (vp_plp_n_bands (16000), ==, 21);
  for (guint i = 1; i <= 15; i++) {
    double cf = vp_bark_to_hz (i * vp_hz_to_bark (4000.0) / (nb - 1));
    g_assert_cmpfloat_with_epsilon (vp_plp_equal_loudness (cf), table[i - 1], 5e-7);
  }
  g_assert_cmpfloat (vp_plp_equal_loudness (0.0), ==, 0.0);
  g_assert_cmpfloat_with_epsilon (vp_bark_to_hz (vp_hz_to_bark (1234.5)), 1234.5, 1e-9);
}

/* Flat top within ±0.5 Bark of the centre, 10 dB/Bark below, 25 dB/Bark above. */
static void
test_bark_weights (void)
{
  const guint nfft = 512, nbins = nfft / 2 + 1, nb = 21;
  const double sr = 16000;
  double *w = g_new (double, nb * nbins), step = vp_hz_to_bark (sr / 2) / (nb - 1);

  vp_plp_bark_weights (nfft, sr, nb, w);
  for (guint i = 0; i < nb; i++) {
    for (guint b = 0; b < nbins; b++) {
      double d = vp_hz_to_bark (b * sr / nfft) - i * step, db = 10.0 * log10 (w[i * nbins + b]), expect;

      if (fabs (d) <= 0.5)
        expect = 0.0;
      else if (d < 0)
        expect = -10.0 * (-d - 0.5);
      else
        expect = -25.0 * (d - 0.5);
      g_assert_cmpfloat_with_epsilon (db, expect, 1e-9 * MAX (1.0, fabs (expect)));
    }
  }
  g_free (w);
}

/* The analyser's O(n) Bark integration equals the product with the explicit
 * weights (summed in long double as the truth) to 1e-13 relative, on spectra
 * of 14 decades of dynamic range: random, one loud low bin over the dither
 * floor, and one loud top bin. */
static void
test_bark_bands (void)
{
  const guint rates[] = { 8000, 16000, 22050, 44100 };
  GRand *rng = g_rand_new_with_seed (11);

  for (guint ri = 0; ri < G_N_ELEMENTS (rates); ri++) {
    VpPlp *p = vp_plp_new (rates[ri], 8);
    guint nbins = vp_plp_n_bins (p), nb = vp_plp_n_bands (rates[ri]), nfft = 2 * (nbins - 1);
    double *w = g_new (double, nb * nbins), *pw = g_new (double, nbins), got[64], worst = 0.0;

    vp_plp_bark_weights (nfft, rates[ri], nb, w);
    for (guint trial = 0; trial < 30; trial++) {
      for (guint b = 0; b < nbins; b++) {
        double floor_ = 400.0;   /* rastamat's dither: the frame length */

        if (trial == 0)
          pw[b] = floor_ + (b == 3 ? 1e14 : 0.0);
        else if (trial == 1)
          pw[b] = floor_ + (b == nbins - 1 ? 1e14 : 0.0);
        else
          pw[b] = floor_ + pow (10.0, g_rand_double_range (rng, 0.0, 14.0));
      }
      vp_plp_bark_bands (p, pw, got);
      for (guint i = 0; i < nb; i++) {
        long double want = 0.0L;

        for (guint b = 0; b < nbins; b++)
          want += (long double) w[i * nbins + b] * pw[b];
        worst = MAX (worst, fabs ((double) ((got[i] - want) / want)));
      }
    }
    g_test_message ("%u Hz: %u bands × %u bins, worst relative error %.2e", rates[ri], nb, nbins, worst);
    g_assert_cmpfloat (worst, <, 1e-13);
    g_free (w);
    g_free (pw);
    vp_plp_free (p);
  }
  g_rand_free (rng);
}

/* Σb = 0: a constant log spectrum gives 0; frames 0..3 give 0 whatever the input. */
static void
test_rasta_dc (void)
{
  VpRasta *r = vp_rasta_new (3);
  double x[3] = { 5.0, -2.0, 17.0 }, y[3];

  for (guint t = 0; t < 200; t++) {
    vp_rasta_process (r, x, y);
    for (guint i = 0; i < 3; i++)
      g_assert_cmpfloat (fabs (y[i]), <, 1e-12 * fabs (x[i]));
  }
  /* impulse at t = 4 (after four zero frames): y = b_k for k ≤ 4, then 0.94 decay */
  vp_rasta_reset (r);
  {
    const double b[5] = { 0.2, 0.1, 0.0, -0.1, -0.2 };
    double prev = 0.0;

    for (guint t = 0; t < 30; t++) {
      double in[3] = { t == 4 ? 1.0 : 0.0, 0, 0 }, expect;

      vp_rasta_process (r, in, y);
      expect = t < 4 ? 0.0 : (t - 4 <= 4 ? b[t - 4] : 0.0) + 0.94 * prev;
      g_assert_cmpfloat_with_epsilon (y[0], expect, 1e-15);
      prev = expect;
    }
  }
  vp_rasta_free (r);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/audio/plp/golden-16k", test_golden_16k);
  g_test_add_func ("/audio/plp/golden-8k-order8", test_golden_8k);
  g_test_add_func ("/audio/plp/analyser-interpolation", test_analyser_interpolation);
  g_test_add_func ("/audio/plp/equal-loudness", test_equal_loudness);
  g_test_add_func ("/audio/plp/bark-weights", test_bark_weights);
  g_test_add_func ("/audio/plp/bark-bands", test_bark_bands);
  g_test_add_func ("/audio/plp/rasta-dc-gain", test_rasta_dc);
  return g_test_run ();
}
