/* voicepuppet reliability tests — test data without the check framework
 * (shared with tests/bench/bench-soak.c): deterministic speech-like audio,
 * a puppet whose voice side matches `vpfeatures kinds=bands`, and the
 * process's resident memory. */
#pragma once

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <glib.h>

#include "audio/vp-features.h"
#include "model/vp-analyzer.h"
#include "model/vp-puppet.h"

#define VP_REL_FPS_N 30000
#define VP_REL_FPS_D 1001
#define VP_REL_RATE  16000

/* ---- test audio -------------------------------------------------------------- */

/* Deterministic speech-like audio at VP_REL_RATE, computed in O(1) per
 * sample so an hour of it is cheap: 0.4 s voiced stretches (a gliding f0
 * with five harmonics under a moving envelope) alternating with 0.2 s of
 * noise, and, if pauses, 1.5 s of digital silence every 6 s. Sample index i
 * is absolute, so chunks can be generated independently. */
static inline float
vp_rel_sample (guint64 i, gboolean pauses)
{
  double t = (double) i / VP_REL_RATE, cyc = fmod (t, 0.6), env, v = 0.0;
  guint32 s;

  if (pauses && fmod (t, 6.0) >= 4.5)
    return 0.0f;
  if (cyc < 0.4) {
    double ph = 2 * G_PI * (120 * t - 25 / (2 * G_PI * 0.7) * cos (2 * G_PI * 0.7 * t));
    double shape = 0.5 + 0.5 * sin (2 * G_PI * 1.3 * t);

    env = sin (G_PI * cyc / 0.4);
    for (guint h = 1; h <= 5; h++)
      v += (h == 2 ? shape : 1.0 - 0.5 * shape) * cos (h * ph) / h;
    v *= 0.15 * env;
  } else {
    env = sin (G_PI * (cyc - 0.4) / 0.2);
    s = (guint32) (i * 2654435761u) ^ 0x5bd1e995u;
    s ^= s >> 15;
    s *= 2246822519u;
    s ^= s >> 13;
    v = 0.03 * env * ((double) (s >> 8) / 8388608.0 - 1.0);
  }
  return (float) v;
}

static inline void
vp_rel_audio (guint64 first, gsize n, gboolean pauses, float *out)
{
  for (gsize k = 0; k < n; k++)
    out[k] = vp_rel_sample (first + k, pauses);
}

/* A 16 kHz mono float WAV file of `seconds` of the test audio. */
#define VP_REL_BANDS_DIMS 4

/* The built-in face with a voice side for `vpfeatures kinds=bands` (E_low,
 * E_mid, E_tot, voicing): z-scoring from the test audio's own statistics,
 * one voice Gaussian per state spread over that space, and the energy
 * dimension named so that vpviterbi splits utterances at pauses. */
static inline VpPuppet *
vp_rel_bands_puppet (guint parts)
{
  VpPuppet *pp = vp_puppet_new_builtin (parts);
  VpFeaturesConfig cfg;
  VpFeatures *f;
  gsize n = 6 * VP_REL_RATE;
  float *x = g_new (float, n), v[VP_REL_BANDS_DIMS];
  double sum[VP_REL_BANDS_DIMS] = { 0 }, sq[VP_REL_BANDS_DIMS] = { 0 }, cnt = 0;
  double sil[VP_REL_BANDS_DIMS] = { 0 }, n_sil = 0;
  guint64 k;
  GVariantDict dict;
  GError *err = NULL;

  vp_features_config_init (&cfg);
  cfg.kinds = VP_FEATURE_BANDS;
  f = vp_features_new (&cfg, NULL);
  if (f == NULL)
    g_error ("vp_rel_bands_puppet: no analyser");
  vp_rel_audio (0, n, TRUE, x);
  vp_features_push (f, x, n);
  vp_features_flush (f);
  while (vp_features_pull (f, v, &k)) {
    for (guint d = 0; d < VP_REL_BANDS_DIMS; d++) {
      sum[d] += v[d];
      sq[d] += (double) v[d] * v[d];
      if (v[2] < -20.0f)          /* E_tot at the floor: a pause */
        sil[d] += v[d];
    }
    cnt++;
    n_sil += v[2] < -20.0f;
  }
  vp_features_free (f);
  g_free (x);

  pp->voice_dims = VP_REL_BANDS_DIMS;
  g_free (pp->voice_kinds);
  pp->voice_kinds = g_strdup ("bands");
  for (guint d = 0; d < VP_REL_BANDS_DIMS; d++) {
    double m = sum[d] / cnt;

    pp->voice_mean[d] = m;
    pp->voice_std[d] = MAX (sqrt (MAX (sq[d] / cnt - m * m, 0.0)), 1e-3);
  }
  if (n_sil == 0)
    g_error ("vp_rel_bands_puppet: no pause in the test audio");
  for (guint p = 0; p < pp->n_parts; p++) {
    VpPuppetPart *part = &pp->parts[p];

    for (guint j = 0; j < part->n_states; j++) {
      VpGaussian *g = &part->voice[j];
      double a = 2 * G_PI * j / part->n_states;

      vp_gaussian_clear (g);
      vp_gaussian_init (g, VP_REL_BANDS_DIMS);
      g->mean[0] = 1.2 * cos (a);
      g->mean[1] = 1.2 * sin (a);
      g->mean[2] = 0.3 * cos (2 * a);
      g->mean[3] = j % 2 ? 0.8 : -0.8;
      if (j == 0)   /* state 0 ("closed", no motion) is silence, where pauses are */
        for (guint d = 0; d < VP_REL_BANDS_DIMS; d++)
          g->mean[d] = (sil[d] / n_sil - pp->voice_mean[d]) / pp->voice_std[d];
      for (guint d = 0; d < VP_REL_BANDS_DIMS; d++)
        g->cov[d * VP_REL_BANDS_DIMS + d] = 0.6;
      g->cov[0 * VP_REL_BANDS_DIMS + 1] = g->cov[1 * VP_REL_BANDS_DIMS + 0] = 0.1;
    }
  }
  g_variant_dict_init (&dict, pp->voice_config);
  g_variant_dict_insert (&dict, "energy-index", "i", 2);
  g_variant_dict_insert (&dict, "silence-threshold", "d", -1.0);
  g_clear_pointer (&pp->voice_config, g_variant_unref);
  pp->voice_config = g_variant_ref_sink (g_variant_dict_end (&dict));
  if (!vp_puppet_validate (pp, &err))
    g_error ("vp_rel_bands_puppet: %s", err->message);
  return pp;
}

/* The same puppet with a voice network (random weights; what matters here is
 * that vpviterbi runs it and vpgeodesic follows it): offsets -8, -4, 0, 4, 8,
 * 16 hidden units, as the "network-*" keys of docs/model-format.md. */
static inline VpPuppet *
vp_rel_networked_puppet (guint parts)
{
  VpPuppet *pp = vp_rel_bands_puppet (parts);
  GRand *r = g_rand_new_with_seed (11);
  const gint32 off[5] = { -8, -4, 0, 4, 8 };
  guint V = pp->voice_dims, H = 16, G = 0, Din = 5 * V;
  double *w1, *b1, *w2, *b2, *om, *os, *res;
  GError *err = NULL;

  for (guint p = 0; p < pp->n_parts; p++)
    G += vp_puppet_part_dim (&pp->parts[p]);
  w1 = g_new (double, (gsize) H * Din);
  b1 = g_new (double, H);
  w2 = g_new (double, (gsize) G * H);
  b2 = g_new0 (double, G);
  om = g_new0 (double, G);
  os = g_new (double, G);
  res = g_new (double, G);
  for (gsize i = 0; i < (gsize) H * Din; i++)
    w1[i] = g_rand_double_range (r, -1, 1) / sqrt (Din);
  for (guint i = 0; i < H; i++)
    b1[i] = g_rand_double_range (r, -0.1, 0.1);
  for (gsize i = 0; i < (gsize) G * H; i++)
    w2[i] = g_rand_double_range (r, -1, 1) / sqrt (H);
  for (guint a = 0; a < G; a++) {
    os[a] = 0.05;
    res[a] = 0.01;
  }
  vp_puppet_set_network (pp, &(VpPuppetNetwork) {
      .n_offsets = 5, .offsets = off, .in_dims = V, .in_mean = pp->voice_mean,
      .in_std = pp->voice_std, .hidden = H, .outputs = G, .w1 = w1, .b1 = b1, .w2 = w2, .b2 = b2,
      .out_mean = om, .out_scale = os, .residual = res, .weight = 8.0 });
  g_free (w1);
  g_free (b1);
  g_free (w2);
  g_free (b2);
  g_free (om);
  g_free (os);
  g_free (res);
  g_rand_free (r);
  if (!vp_puppet_validate (pp, &err))
    g_error ("vp_rel_networked_puppet: %s", err->message);
  {   /* the analyzer must take it, or the soak would test nothing new */
    VpAnalyzer *an = vp_analyzer_new (pp, 0, FALSE, 0);
    guint gd = vp_analyzer_guide_dims (an);

    vp_analyzer_free (an);
    if (gd != G)
      g_error ("vp_rel_networked_puppet: the analyzer does not run its network");
  }
  return pp;
}

/* ---- memory ------------------------------------------------------------------ */

/* Resident set size of this process, in KiB (/proc/self/statm). */
static inline gsize
vp_rel_rss_kib (void)
{
  FILE *f = fopen ("/proc/self/statm", "r");
  unsigned long size = 0, resident = 0;

  if (f == NULL)
    return 0;
  if (fscanf (f, "%lu %lu", &size, &resident) != 2)
    resident = 0;
  fclose (f);
  return (gsize) resident * (gsize) (sysconf (_SC_PAGESIZE) / 1024);
}
