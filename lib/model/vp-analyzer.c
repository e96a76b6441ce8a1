/* voicepuppet — analysis: features → states. */
#include "vp-analyzer.h"

#include <math.h>
#include <string.h>

struct _VpAnalyzer {
  const VpPuppet *puppet;
  guint n_parts, n_states, dims;
  gboolean posteriors;
  VpDecoder **dec;          /* one per part */
  double *z;                /* dims: z-scored frame */
  double *logb;             /* max K over parts */
  double *post;             /* max K over parts */
  double *scratch;          /* dims */
  gint energy_index;        /* −1: no silence splitting */
  double silence_threshold; /* in z units */
  guint silence_frames, silent_run;
  gboolean split_done;      /* this pause has already ended an utterance */
  gboolean in_utterance;
};

VpAnalyzer *
vp_analyzer_new (const VpPuppet *puppet, guint lag, gboolean posteriors, guint silence_frames)
{
  VpAnalyzer *an = g_new0 (VpAnalyzer, 1);
  guint kmax = 0;

  an->puppet = puppet;
  an->n_parts = puppet->n_parts;
  an->n_states = vp_puppet_total_states (puppet);
  an->dims = puppet->voice_dims;
  an->posteriors = posteriors;
  an->dec = g_new0 (VpDecoder *, an->n_parts);
  for (guint p = 0; p < an->n_parts; p++) {
    an->dec[p] = vp_decoder_new (puppet->parts[p].hmm, lag, posteriors);
    kmax = MAX (kmax, puppet->parts[p].hmm->n_states);
  }
  an->z = g_new0 (double, an->dims);
  an->scratch = g_new0 (double, an->dims);
  an->logb = g_new0 (double, kmax);
  an->post = g_new0 (double, kmax);
  an->energy_index = -1;
  an->silence_threshold = -1.0;
  if (puppet->voice_config != NULL) {
    gint32 idx;
    double thr;

    if (g_variant_lookup (puppet->voice_config, "energy-index", "i", &idx)
        && idx >= 0 && (guint) idx < an->dims)
      an->energy_index = idx;
    if (g_variant_lookup (puppet->voice_config, "silence-threshold", "d", &thr) && isfinite (thr))
      an->silence_threshold = thr;
  }
  an->silence_frames = an->energy_index >= 0 ? silence_frames : 0;
  return an;
}

void
vp_analyzer_free (VpAnalyzer *an)
{
  if (an == NULL)
    return;
  for (guint p = 0; p < an->n_parts; p++)
    vp_decoder_free (an->dec[p]);
  g_free (an->dec);
  g_free (an->z);
  g_free (an->scratch);
  g_free (an->logb);
  g_free (an->post);
  g_free (an);
}

guint
vp_analyzer_n_parts (const VpAnalyzer *an)
{
  return an->n_parts;
}

guint
vp_analyzer_n_states (const VpAnalyzer *an)
{
  return an->n_states;
}

gboolean
vp_analyzer_can_split (const VpAnalyzer *an)
{
  return an->energy_index >= 0;
}

guint
vp_analyzer_push (VpAnalyzer *an, const float *features)
{
  const VpPuppet *pp = an->puppet;
  guint flags = 0;

  for (guint i = 0; i < an->dims; i++) {
    double v = features[i];

    if (!isfinite (v)) {
      an->z[i] = 0.0;   /* the training mean */
      flags |= VP_ANALYZER_BAD_INPUT;
    } else {
      an->z[i] = (v - pp->voice_mean[i]) / pp->voice_std[i];
    }
  }
  for (guint p = 0; p < an->n_parts; p++) {
    const VpPuppetPart *part = &pp->parts[p];
    guint k = part->hmm->n_states;

    for (guint j = 0; j < k; j++)
      an->logb[j] = vp_gaussian_logpdf (&part->voice[j], an->z, an->scratch);
    vp_decoder_push (an->dec[p], an->logb);
  }
  an->in_utterance = TRUE;

  if (an->silence_frames > 0) {
    if (an->z[an->energy_index] < an->silence_threshold) {
      an->silent_run++;
    } else {
      an->silent_run = 0;
      an->split_done = FALSE;
    }
    /* one cut per pause: the rest of the pause opens the next utterance */
    if (an->silent_run >= an->silence_frames && !an->split_done) {
      vp_analyzer_finish (an);
      an->split_done = TRUE;
      flags |= VP_ANALYZER_UTTERANCE_END;
    }
  }
  return flags;
}

gboolean
vp_analyzer_pop (VpAnalyzer *an, guint32 *states, float *posteriors)
{
  guint offset = 0;

  /* All decoders share the lag, so they decide the same frames together. */
  for (guint p = 0; p < an->n_parts; p++) {
    guint k = an->puppet->parts[p].hmm->n_states, s;

    if (!vp_decoder_pop (an->dec[p], &s, an->posteriors ? an->post : NULL)) {
      g_assert (p == 0);
      return FALSE;
    }
    states[p] = offset + s;
    if (posteriors != NULL && an->posteriors)
      for (guint j = 0; j < k; j++)
        posteriors[offset + j] = (float) an->post[j];
    offset += k;
  }
  return TRUE;
}

void
vp_analyzer_finish (VpAnalyzer *an)
{
  if (!an->in_utterance)
    return;
  for (guint p = 0; p < an->n_parts; p++)
    vp_decoder_finish (an->dec[p]);
  an->in_utterance = FALSE;
}

void
vp_analyzer_reset (VpAnalyzer *an)
{
  for (guint p = 0; p < an->n_parts; p++)
    vp_decoder_reset (an->dec[p]);
  an->in_utterance = FALSE;
  an->silent_run = 0;
  an->split_done = FALSE;
}

guint
vp_analyzer_pending (const VpAnalyzer *an)
{
  return vp_decoder_pending (an->dec[0]);
}

gboolean
vp_analyzer_get_stats (const VpAnalyzer *an, guint *n_frames, VpFbStats *stats)
{
  VpFbStats sum = { 0, };
  guint n = 0;

  for (guint p = 0; p < an->n_parts; p++) {
    VpFbStats s;

    if (!vp_decoder_get_stats (an->dec[p], &n, &s))
      return FALSE;
    sum.loglik += s.loglik;
    sum.path_entropy += s.path_entropy;
    sum.entropy_rate += s.entropy_rate;
    sum.marginal_entropy += s.marginal_entropy;
  }
  if (n_frames)
    *n_frames = n;
  if (stats)
    *stats = sum;
  return TRUE;
}
