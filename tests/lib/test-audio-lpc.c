/* LPC (ALGORITHMS §4.2) against SPTK 3.9, plus Levinson / cepstrum / root
 * invariants.
 *
 * Framing is matched exactly by analysing at 30 kHz, where one NTSC frame
 * (30000/1001 fps) is 1001 samples: the analyser's frame k is centred on
 * sample 1001·k with a 750-sample (25 ms) Hamming window, which is what
 *   frame -l 750 -p 1001 | window -l 750 -w 1 -n 0 | lpc -l 750 -m p
 * computes (SPTK's frame centres frame 0 on sample 0, zero-padded). With
 * pre-emphasis, SPTK's `dfs -b 1 -0.97` runs first. SPTK and espeak-ng are
 * required: the tests fail when they are missing. */
#include "audio/vp-features.h"
#include "audio/vp-frame.h"
#include "audio/vp-lpc.h"

#include <glib.h>
#include <glib/gstdio.h>
#include <math.h>
#include <string.h>

#define SR 30000
#define WIN 750
#define HOP 1001

/* ---- helpers -------------------------------------------------------------- */

static guint32
lcg (guint32 *s)
{
  *s = *s * 1664525u + 1013904223u;
  return *s;
}

/* Uniform in [−1, 1). */
static double
lcg_uniform (guint32 *s)
{
  return (lcg (s) >> 8) / 8388608.0 - 1.0;
}

static gchar *
sptk_tool (const gchar *name)
{
  const gchar *dir = g_getenv ("VP_SPTK_DIR");
  gchar *path = g_build_filename (dir ? dir : "/usr/libexec/sptk/bin", name, NULL);

  if (!g_file_test (path, G_FILE_TEST_IS_EXECUTABLE))
    g_error ("SPTK tool %s not found (install Debian package sptk or set VP_SPTK_DIR)", path);
  return path;
}

/* Run a shell command; fail the test on a non-zero exit. */
static void
run_sh (const gchar *cmd)
{
  gchar *argv[] = { (gchar *) "/bin/sh", (gchar *) "-c", (gchar *) cmd, NULL };
  gchar *err = NULL;
  gint status = 0;
  GError *error = NULL;

  if (!g_spawn_sync (NULL, argv, NULL, G_SPAWN_DEFAULT, NULL, NULL, NULL, &err, &status, &error))
    g_error ("cannot run %s: %s", cmd, error->message);
  if (!g_spawn_check_wait_status (status, NULL))
    g_error ("'%s' failed: %s", cmd, err);
  g_free (err);
}

static void
write_f32 (const gchar *path, const float *x, gsize n)
{
  GError *error = NULL;

  g_assert_true (g_file_set_contents (path, (const gchar *) x, (gssize) (n * sizeof (float)), &error));
}

static float *
read_f32 (const gchar *path, gsize *n)
{
  gchar *data = NULL;
  gsize len = 0;
  GError *error = NULL;

  g_assert_true (g_file_get_contents (path, &data, &len, &error));
  *n = len / sizeof (float);
  return (float *) data;
}

/* SPTK LPC (and lpc2c cepstra) of x at 30 kHz: n_frames × (p + 1) floats each. */
static void
sptk_lpc (const float *x, gsize n, guint p, double alpha, float **lpc, float **cep, gsize *n_frames)
{
  gchar *dir = g_dir_make_tmp ("vp-lpc-XXXXXX", NULL);
  gchar *in = g_build_filename (dir, "x.f32", NULL);
  gchar *out = g_build_filename (dir, "lpc.f32", NULL);
  gchar *outc = g_build_filename (dir, "cep.f32", NULL);
  gchar *dfs = sptk_tool ("dfs"), *frame = sptk_tool ("frame"), *window = sptk_tool ("window");
  gchar *lpct = sptk_tool ("lpc"), *lpc2c = sptk_tool ("lpc2c");
  gchar *pre, *cmd;
  gsize m;

  write_f32 (in, x, n);
  pre = alpha > 0.0 ? g_strdup_printf ("%s -b 1 %.17g < '%s' | ", dfs, -alpha, in)
                    : g_strdup_printf ("cat '%s' | ", in);
  cmd = g_strdup_printf ("%s%s -l %d -p %d | %s -l %d -w 1 -n 0 | %s -l %d -m %u > '%s' && "
                         "%s -m %u -M %u < '%s' > '%s'",
                         pre, frame, WIN, HOP, window, WIN, lpct, WIN, p, out,
                         lpc2c, p, p, out, outc);
  run_sh (cmd);
  *lpc = read_f32 (out, &m);
  *n_frames = m / (p + 1);
  *cep = read_f32 (outc, &m);
  g_assert_cmpuint (m, ==, *n_frames * (p + 1));

  g_unlink (in);
  g_unlink (out);
  g_unlink (outc);
  g_rmdir (dir);
  g_free (pre);
  g_free (cmd);
  g_free (in);
  g_free (out);
  g_free (outc);
  g_free (dir);
  g_free (dfs);
  g_free (frame);
  g_free (window);
  g_free (lpct);
  g_free (lpc2c);
}

/* Our analyser at 30 kHz native, lpc + lpc-cepstra. */
static float *
vp_lpc_frames (const float *x, gsize n, guint p, double alpha, gsize *n_frames)
{
  VpFeaturesConfig cfg;
  VpFeatures *f;
  GArray *out = g_array_new (FALSE, FALSE, sizeof (float));
  GError *error = NULL;
  guint64 k, expect = 0;
  float *v;

  vp_features_config_init (&cfg);
  cfg.sample_rate = SR;
  cfg.analysis_rate = 0;
  cfg.kinds = VP_FEATURE_LPC | VP_FEATURE_LPC_CEPSTRA;
  cfg.lpc_order = p;
  cfg.preemphasis = alpha;
  cfg.lpc_noise_floor = 0.0;    /* SPTK has no white-noise correction */
  cfg.lpc_noise_level = 0.0;
  f = vp_features_new (&cfg, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_features_n_dims (f), ==, 2 * p + 1);
  v = g_new (float, 2 * p + 1);
  vp_features_push (f, x, n);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    g_assert_cmpuint (k, ==, expect);
    expect++;
    g_array_append_vals (out, v, 2 * p + 1);
  }
  *n_frames = expect;
  g_free (v);
  vp_features_free (f);
  return (float *) g_array_free (out, FALSE);
}

typedef struct {
  double gain_rel;     /* max |G − G_sptk| / G_sptk */
  double a_abs;        /* max |a_i − a_i,sptk| */
  double cep_abs;      /* max |c_i − c_i,sptk|, i ≥ 1 */
  double a_scale;      /* max |a_i| seen, for scale */
} LpcDiff;

static LpcDiff
compare_with_sptk (const float *x, gsize n, guint p, double alpha)
{
  float *ours, *lpc, *cep;
  gsize nf_ours, nf_sptk;
  LpcDiff d = { 0 };

  ours = vp_lpc_frames (x, n, p, alpha, &nf_ours);
  sptk_lpc (x, n, p, alpha, &lpc, &cep, &nf_sptk);
  /* we give the ⌈N / 1001⌉ frames whose centre is inside the stream; SPTK's
   * frame goes on while a frame still reads new samples, which is up to
   * two frames more (centres past the end) */
  g_assert_cmpuint (nf_ours, ==, (n + HOP - 1) / HOP);
  g_assert_cmpuint (nf_sptk, ==, (n - WIN / 2 + HOP - 1) / HOP + 1);
  g_assert_cmpuint (nf_sptk, >=, nf_ours);
  for (gsize k = 0; k < nf_ours; k++) {
    const float *o = ours + k * (2 * p + 1), *s = lpc + k * (p + 1), *c = cep + k * (p + 1);

    d.gain_rel = MAX (d.gain_rel, fabs (exp (o[0]) - s[0]) / s[0]);
    for (guint i = 1; i <= p; i++) {
      d.a_abs = MAX (d.a_abs, fabs (o[i] - s[i]));
      d.a_scale = MAX (d.a_scale, fabs (s[i]));
      d.cep_abs = MAX (d.cep_abs, fabs (o[p + i] - c[i]));
    }
  }
  g_free (ours);
  g_free (lpc);
  g_free (cep);
  g_test_message ("p=%u alpha=%.2f frames=%zu: |dG|/G %.2e, |da| %.2e (max |a| %.1f), |dc| %.2e",
                  p, alpha, nf_ours, d.gain_rel, d.a_abs, d.a_scale, d.cep_abs);
  return d;
}

/* 2 s at 30 kHz: an AR(4) process with poles at 700 and 1200 Hz, then a
 * glottal-pulse vowel (F 700/1220/2600 Hz) with slowly moving f0. */
static float *
synthetic_signal (gsize *n)
{
  const double poles[2][2] = { { 700, 80 }, { 1200, 100 } };
  const double fmt[3][2] = { { 700, 60 }, { 1220, 70 }, { 2600, 110 } };
  gsize half = SR, total = 2 * SR;
  float *x = g_new0 (float, total);
  double a[5] = { 1, 0, 0, 0, 0 }, y[5] = { 0 };
  guint32 s = 12345;
  double st[3][2] = { { 0 } }, phase = 0.0;

  /* A(z) = Π (1 − 2r cos θ z⁻¹ + r² z⁻²) */
  {
    double b1[3], b2[3];
    for (int q = 0; q < 2; q++) {
      double r = exp (-G_PI * poles[q][1] / SR), th = 2 * G_PI * poles[q][0] / SR;
      (q == 0 ? b1 : b2)[0] = 1;
      (q == 0 ? b1 : b2)[1] = -2 * r * cos (th);
      (q == 0 ? b1 : b2)[2] = r * r;
    }
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        a[i + j] += (i + j == 0) ? 0 : b1[i] * b2[j];
  }
  for (gsize i = 0; i < half; i++) {
    double v = 0.05 * lcg_uniform (&s);
    for (int k = 1; k <= 4; k++)
      v -= a[k] * y[k];
    memmove (y + 2, y + 1, 3 * sizeof (double));
    y[1] = v;
    x[i] = (float) v;
  }
  for (gsize i = half; i < total; i++) {
    double t = (double) i / SR, f0 = 110 + 20 * sin (2 * G_PI * 1.5 * t), v;

    phase += f0 / SR;
    v = phase >= 1.0 ? 1.0 : 0.0;
    if (phase >= 1.0)
      phase -= 1.0;
    for (int q = 0; q < 3; q++) {
      double r = exp (-G_PI * fmt[q][1] / SR), th = 2 * G_PI * fmt[q][0] / SR;
      double o = v + 2 * r * cos (th) * st[q][0] - r * r * st[q][1];
      st[q][1] = st[q][0];
      st[q][0] = o;
      v = o;
    }
    x[i] = (float) (0.002 * v + 1e-4 * lcg_uniform (&s));
  }
  *n = total;
  return x;
}

/* espeak-ng speech (22050 Hz, 16-bit) → float at 30 kHz, plus a −65 dB
 * noise floor: SPTK's lpc stops at the first frame whose normal matrix has a
 * determinant under 1e−6 (-f), which espeak's digital silence has. */
static float *
speech_signal (const gchar *text, gsize *n)
{
  gchar *dir = g_dir_make_tmp ("vp-espeak-XXXXXX", NULL);
  gchar *wav = g_build_filename (dir, "s.wav", NULL);
  gchar *cmd, *data = NULL, *espeak = g_find_program_in_path ("espeak-ng");
  gsize len = 0, pos = 12, n16 = 0;
  guint rate = 0;
  const guint8 *d16 = NULL;
  float *pcm, *out;
  guint32 s = 99;
  GError *error = NULL;

  if (!espeak)
    g_error ("espeak-ng not found (install Debian package espeak-ng)");
  cmd = g_strdup_printf ("'%s' -w '%s' '%s'", espeak, wav, text);
  run_sh (cmd);
  g_assert_true (g_file_get_contents (wav, &data, &len, &error));
  g_assert_true (len > 44 && !memcmp (data, "RIFF", 4) && !memcmp (data + 8, "WAVE", 4));
  while (pos + 8 <= len) {
    guint32 sz = GUINT32_FROM_LE (*(guint32 *) (data + pos + 4));
    if (!memcmp (data + pos, "fmt ", 4)) {
      g_assert_cmpuint (GUINT16_FROM_LE (*(guint16 *) (data + pos + 8)), ==, 1);   /* PCM */
      g_assert_cmpuint (GUINT16_FROM_LE (*(guint16 *) (data + pos + 10)), ==, 1);  /* mono */
      rate = GUINT32_FROM_LE (*(guint32 *) (data + pos + 12));
      g_assert_cmpuint (GUINT16_FROM_LE (*(guint16 *) (data + pos + 22)), ==, 16);
    } else if (!memcmp (data + pos, "data", 4)) {
      d16 = (const guint8 *) data + pos + 8;
      n16 = MIN (sz, len - pos - 8) / 2;
      break;
    }
    pos += 8 + sz + (sz & 1);
  }
  g_assert_nonnull (d16);
  g_assert_cmpuint (rate, >, 0);
  pcm = g_new (float, n16);
  for (gsize i = 0; i < n16; i++)
    pcm[i] = (gint16) GUINT16_FROM_LE (d16[2 * i] | (d16[2 * i + 1] << 8)) / 32768.0f;
  out = vp_resample (pcm, n16, rate, SR, n);
  for (gsize i = 0; i < *n; i++)
    out[i] += (float) (1e-3 * lcg_uniform (&s));

  g_unlink (wav);
  g_rmdir (dir);
  g_free (wav);
  g_free (dir);
  g_free (cmd);
  g_free (espeak);
  g_free (data);
  g_free (pcm);
  return out;
}

/* ---- tests ---------------------------------------------------------------- */

/* Levinson on r = [1, ρ, ρ², …] (an AR(1) autocorrelation) gives
 * a = [1, −ρ, 0, …] and e = 1 − ρ². */
static void
test_levinson_geometric (void)
{
  const double rhos[] = { 0.9, -0.5, 0.3, 0.99 };

  for (guint t = 0; t < G_N_ELEMENTS (rhos); t++) {
    double r[13], a[13], k[12], e, rho = rhos[t];

    for (guint i = 0; i <= 12; i++)
      r[i] = pow (rho, i);
    e = vp_levinson (r, 12, a, k);
    g_assert_cmpfloat_with_epsilon (a[0], 1.0, 1e-15);
    g_assert_cmpfloat_with_epsilon (a[1], -rho, 1e-12);
    for (guint i = 2; i <= 12; i++)
      g_assert_cmpfloat_with_epsilon (a[i], 0.0, 1e-12);
    g_assert_cmpfloat_with_epsilon (e, 1.0 - rho * rho, 1e-12);
    g_assert_cmpfloat_with_epsilon (k[0], -rho, 1e-12);
  }
}

/* Levinson solves the Toeplitz normal equations Σ_j a_j r_|i−j| = −r_i. */
static void
test_levinson_normal_equations (void)
{
  guint32 s = 7;
  double x[400], r[21], a[21];

  for (guint i = 0; i < 400; i++)
    x[i] = lcg_uniform (&s) + (i ? 0.8 * x[i - 1] : 0.0);
  vp_autocorr (x, 400, 20, r);
  vp_levinson (r, 20, a, NULL);
  for (guint i = 1; i <= 20; i++) {
    double lhs = r[i];
    for (guint j = 1; j <= 20; j++)
      lhs += a[j] * r[abs ((int) i - (int) j)];
    g_assert_cmpfloat (fabs (lhs), <, 1e-10 * r[0]);
  }
}

/* Singular and empty input never produce NaN. */
static void
test_levinson_degenerate (void)
{
  double zero[13] = { 0 }, a[13], e;
  double sine[401], r[13];

  e = vp_levinson (zero, 12, a, NULL);
  g_assert_cmpfloat (e, ==, 0.0);
  g_assert_cmpfloat (a[0], ==, 1.0);
  for (guint i = 1; i <= 12; i++)
    g_assert_cmpfloat (a[i], ==, 0.0);
  /* a pure sinusoid has a rank-2 autocorrelation */
  for (guint i = 0; i < 401; i++)
    sine[i] = sin (0.3 * i);
  vp_autocorr (sine, 401, 12, r);
  e = vp_levinson (r, 12, a, NULL);
  g_assert_true (isfinite (e) && e >= 0.0);
  for (guint i = 0; i <= 12; i++)
    g_assert_true (isfinite (a[i]));
}

/* Roots of a polynomial built from known roots. */
static void
test_poly_roots (void)
{
  /* (z − 0.5)(z + 0.25)(z² − 2·0.9 cos 0.7 z + 0.81)(z² − 2·0.95 cos 2 z + 0.9025) */
  const double want_re[] = { 0.5, -0.25, 0.9 * cos (0.7), 0.9 * cos (0.7), 0.95 * cos (2), 0.95 * cos (2) };
  const double want_im[] = { 0, 0, 0.9 * sin (0.7), -0.9 * sin (0.7), 0.95 * sin (2), -0.95 * sin (2) };
  double poly[7] = { 1 }, re[6], im[6];

  for (guint r = 0; r < 6; r += 1) {
    /* multiply by (z − root) in complex → only real roots or pairs */
    if (want_im[r] == 0.0) {
      for (guint i = r + 1; i >= 1; i--)
        poly[i] -= want_re[r] * poly[i - 1];
    } else if (want_im[r] > 0) {
      double b = -2 * want_re[r], c = want_re[r] * want_re[r] + want_im[r] * want_im[r];
      for (guint i = r + 2; i >= 1; i--)
        poly[i] += b * poly[i - 1] + (i >= 2 ? c * poly[i - 2] : 0);
    }
  }
  g_assert_true (vp_poly_roots (poly, 6, re, im));
  for (guint w = 0; w < 6; w++) {
    double best = 1e9;
    for (guint i = 0; i < 6; i++)
      best = MIN (best, hypot (re[i] - want_re[w], im[i] - want_im[w]));
    g_assert_cmpfloat (best, <, 1e-10);
  }
  /* trailing zero coefficient → a root at 0 */
  {
    double p2[4] = { 1, -0.5, 0, 0 }, r2[3], i2[3];
    g_assert_true (vp_poly_roots (p2, 3, r2, i2));
    g_assert_cmpfloat (fabs (r2[0] - 0.5) + fabs (r2[1]) + fabs (r2[2]), <, 1e-12);
  }
}

/* Our LPC cepstrum recursion against SPTK lpc2c on one coefficient vector. */
static void
test_lpc2c_vs_sptk (void)
{
  const float gk[9] = { 0.7f, -1.2f, 0.9f, -0.4f, 0.15f, 0.05f, -0.02f, 0.01f, 0.004f };
  gchar *dir = g_dir_make_tmp ("vp-lpc2c-XXXXXX", NULL);
  gchar *in = g_build_filename (dir, "a.f32", NULL), *out = g_build_filename (dir, "c.f32", NULL);
  gchar *tool = sptk_tool ("lpc2c");
  gchar *cmd = g_strdup_printf ("%s -m 8 -M 20 < '%s' > '%s'", tool, in, out);
  double a[9] = { 1 }, c[21];
  float *sc;
  gsize n;

  write_f32 (in, gk, 9);
  run_sh (cmd);
  sc = read_f32 (out, &n);
  g_assert_cmpuint (n, ==, 21);
  for (guint i = 1; i <= 8; i++)
    a[i] = gk[i];
  vp_lpc_to_cepstrum (a, 8, log (gk[0]), c, 21);
  for (guint i = 0; i < 21; i++)
    g_assert_cmpfloat_with_epsilon (c[i], sc[i], 2e-6 * MAX (1.0, fabs (sc[i])));
  g_free (sc);
  g_unlink (in);
  g_unlink (out);
  g_rmdir (dir);
  g_free (in);
  g_free (out);
  g_free (dir);
  g_free (tool);
  g_free (cmd);
}

static void
test_sptk_synthetic (void)
{
  gsize n;
  float *x = synthetic_signal (&n);
  const guint orders[] = { 12, 32 };

  for (guint i = 0; i < G_N_ELEMENTS (orders); i++) {
    for (guint pe = 0; pe < 2; pe++) {
      LpcDiff d = compare_with_sptk (x, n, orders[i], pe ? 0.97 : 0.0);

      g_assert_cmpfloat (d.gain_rel, <, 5e-6);
      g_assert_cmpfloat (d.a_abs, <, 1e-4);
      g_assert_cmpfloat (d.cep_abs, <, 5e-5);
    }
  }
  g_free (x);
}

static void
test_sptk_speech (void)
{
  gsize n;
  float *x = speech_signal ("The quick brown fox jumps over the lazy dog. "
                            "Voice puppetry drives a face from speech.", &n);
  const guint orders[] = { 12, 32 };

  g_assert_cmpuint (n, >, SR);
  for (guint i = 0; i < G_N_ELEMENTS (orders); i++) {
    for (guint pe = 0; pe < 2; pe++) {
      LpcDiff d = compare_with_sptk (x, n, orders[i], pe ? 0.97 : 0.0);

      g_assert_cmpfloat (d.gain_rel, <, 5e-6);
      g_assert_cmpfloat (d.a_abs, <, 1e-4);
      g_assert_cmpfloat (d.cep_abs, <, 5e-5);
    }
  }
  g_free (x);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/audio/lpc/levinson-geometric", test_levinson_geometric);
  g_test_add_func ("/audio/lpc/levinson-normal-equations", test_levinson_normal_equations);
  g_test_add_func ("/audio/lpc/levinson-degenerate", test_levinson_degenerate);
  g_test_add_func ("/audio/lpc/poly-roots", test_poly_roots);
  g_test_add_func ("/audio/lpc/lpc2c-sptk", test_lpc2c_vs_sptk);
  g_test_add_func ("/audio/lpc/sptk-synthetic", test_sptk_synthetic);
  g_test_add_func ("/audio/lpc/sptk-speech", test_sptk_speech);
  return g_test_run ();
}
