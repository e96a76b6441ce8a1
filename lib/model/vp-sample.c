/* voicepuppet — drawing synthetic data from a puppet. */
#include "vp-sample.h"

#include <math.h>

static double
standard_normal (GRand *rand)
{
  /* Box–Muller; u1 in (0, 1] so the log is finite. */
  double u1 = 1.0 - g_rand_double (rand), u2 = g_rand_double (rand);

  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

void
vp_gaussian_sample (const VpGaussian *g, GRand *rand, double *out)
{
  guint d = g->dim;
  g_autofree double *z = g_new (double, d);

  for (guint i = 0; i < d; i++)
    z[i] = standard_normal (rand);
  for (guint i = 0; i < d; i++) {
    double s = g->mean[i];

    for (guint j = 0; j <= i; j++)
      s += g->chol[i * d + j] * z[j];
    out[i] = s;
  }
}

void
vp_puppet_sample_voice (const VpPuppet *puppet, guint32 seed, guint T, float *features,
                        guint *states)
{
  const VpPuppetPart *part = &puppet->parts[0];
  guint v = puppet->voice_dims;
  g_autoptr (GRand) rand = g_rand_new_with_seed (seed);
  g_autofree guint *path = g_new (guint, MAX (T, 1));
  g_autofree double *x = g_new (double, v);

  vp_hmm_sample_path (part->hmm, rand, T, path);
  for (guint t = 0; t < T; t++) {
    vp_gaussian_sample (&part->voice[path[t]], rand, x);
    for (guint i = 0; i < v; i++)
      features[(gsize) t * v + i] = (float) (puppet->voice_mean[i] + puppet->voice_std[i] * x[i]);
    if (states)
      states[t] = path[t];
  }
}
