/* voicepuppet — drawing synthetic data from a puppet (demo and tests). */
#pragma once

#include <glib.h>

#include "vp-puppet.h"

G_BEGIN_DECLS

/* One draw from N(mean, cov) (needs vp_gaussian_prepare()). */
void vp_gaussian_sample (const VpGaussian *g, GRand *rand, double *out);

/* Samples T frames of voice features (T × voice_dims, un-normalised, as a
 * front end would produce them) from part 0's HMM and voice Gaussians;
 * states (T, may be NULL) receives the sampled state path. Deterministic for
 * a given seed. */
void vp_puppet_sample_voice (const VpPuppet *puppet, guint32 seed, guint T, float *features,
                             guint *states);

G_END_DECLS
