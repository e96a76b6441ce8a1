/* voicepuppet — synthesis: states → trajectory → face points. */
#include "vp-synthesizer.h"

#include <math.h>
#include <string.h>

#include "core/vp-error.h"
#include "vp-geodesic.h"

typedef struct {
  VpSynthFrame frame;
  float points[];           /* 2 × n_points */
} OutFrame;

struct _VpSynthesizer {
  const VpPuppet *puppet;
  VpSynthesizerConfig cfg;
  double alpha;
  guint n_parts, n_states, n_points;
  guint *dim, *k, *offset;  /* per part */
  VpSynth **synth;          /* per part */
  /* input state frames of the current utterance, from in_base on */
  GArray *in_states;        /* guint32, n_parts per frame */
  GArray *in_post;          /* float, n_states per frame (use_posteriors only) */
  GArray *in_guide;         /* double, guide_dims per frame (guide on only) */
  double *guide_prec;       /* guide_dims, or NULL: off */
  guint guide_dims;
  guint64 in_base, n_in;
  /* output */
  guint64 emitted;          /* output frames of this utterance already solved */
  guint64 index_base;       /* output frames of earlier utterances */
  double **y_prev;          /* per part: last output coefficients */
  gboolean have_prev;
  GQueue out;
  double **coeff;           /* per part scratch pointers for vp_puppet_points */
};

VpSynthesizer *
vp_synthesizer_new (const VpPuppet *puppet, const VpSynthesizerConfig *config, GError **error)
{
  VpSynthesizer *sy;

  g_return_val_if_fail (config->in_fps_n > 0 && config->in_fps_d > 0, NULL);
  g_return_val_if_fail (config->out_fps_n > 0 && config->out_fps_d > 0, NULL);

  sy = g_new0 (VpSynthesizer, 1);
  sy->puppet = puppet;
  sy->cfg = *config;
  /* α = f_out / f_train */
  sy->alpha = ((double) config->out_fps_n / config->out_fps_d)
      / ((double) puppet->fps_n / puppet->fps_d);
  sy->n_parts = puppet->n_parts;
  sy->n_states = vp_puppet_total_states (puppet);
  sy->n_points = puppet->n_points;
  sy->dim = g_new0 (guint, sy->n_parts);
  sy->k = g_new0 (guint, sy->n_parts);
  sy->offset = g_new0 (guint, sy->n_parts);
  sy->synth = g_new0 (VpSynth *, sy->n_parts);
  sy->y_prev = g_new0 (double *, sy->n_parts);
  sy->coeff = g_new0 (double *, sy->n_parts);
  g_queue_init (&sy->out);
  for (guint p = 0; p < sy->n_parts; p++) {
    const VpPuppetPart *part = &puppet->parts[p];
    guint d = vp_puppet_part_dim (part), kk = part->hmm->n_states;
    g_autofree double *means = g_new (double, (gsize) kk * 2 * d);
    g_autofree double *covs = g_new (double, (gsize) kk * 4 * d * d);

    for (guint j = 0; j < kk; j++) {
      memcpy (means + (gsize) j * 2 * d, part->face[j].mean, sizeof (double) * 2 * d);
      memcpy (covs + (gsize) j * 4 * d * d, part->face[j].cov, sizeof (double) * 4 * d * d);
    }
    sy->dim[p] = d;
    sy->k[p] = kk;
    sy->offset[p] = vp_puppet_part_state_offset (puppet, p);
    sy->synth[p] = vp_synth_new (kk, d, means, covs, error);
    if (sy->synth[p] == NULL) {
      g_prefix_error (error, "part '%s': ", part->name);
      vp_synthesizer_free (sy);
      return NULL;
    }
    sy->y_prev[p] = g_new0 (double, d);
    sy->guide_dims += d;
  }
  sy->in_guide = g_array_new (FALSE, FALSE, sizeof (double));
  sy->in_states = g_array_new (FALSE, FALSE, sizeof (guint32));
  sy->in_post = g_array_new (FALSE, FALSE, sizeof (float));
  return sy;
}

void
vp_synthesizer_free (VpSynthesizer *sy)
{
  if (sy == NULL)
    return;
  for (guint p = 0; p < sy->n_parts; p++) {
    if (sy->synth[p])
      vp_synth_free (sy->synth[p]);
    g_free (sy->y_prev[p]);
  }
  g_queue_clear_full (&sy->out, g_free);
  if (sy->in_states)
    g_array_unref (sy->in_states);
  if (sy->in_post)
    g_array_unref (sy->in_post);
  if (sy->in_guide)
    g_array_unref (sy->in_guide);
  g_free (sy->guide_prec);
  g_free (sy->synth);
  g_free (sy->y_prev);
  g_free (sy->coeff);
  g_free (sy->dim);
  g_free (sy->k);
  g_free (sy->offset);
  g_free (sy);
}

void
vp_synthesizer_set_exaggeration (VpSynthesizer *sy, double exaggeration)
{
  sy->cfg.exaggeration = exaggeration;
}

guint
vp_synthesizer_n_points (const VpSynthesizer *sy)
{
  return sy->n_points;
}

void
vp_synthesizer_set_guide (VpSynthesizer *sy, const double *prec)
{
  gboolean on = FALSE;

  for (guint i = 0; prec != NULL && i < sy->guide_dims; i++)
    on |= isfinite (prec[i]) && prec[i] > 0.0;
  g_clear_pointer (&sy->guide_prec, g_free);
  if (on) {
    sy->guide_prec = g_new (double, sy->guide_dims);
    for (guint i = 0; i < sy->guide_dims; i++)
      sy->guide_prec[i] = isfinite (prec[i]) && prec[i] > 0.0 ? prec[i] : 0.0;
  }
  /* switched on during an utterance, it takes effect from the next one: the
   * frames already pushed have no targets (see vp_synthesizer_push_guided) */
}

gboolean
vp_synthesizer_has_guide (const VpSynthesizer *sy)
{
  return sy->guide_prec != NULL;
}

guint
vp_synthesizer_guide_dims (const VpSynthesizer *sy)
{
  return sy->guide_dims;
}

/* Input frame for output frame k of the utterance: nearest in time,
 * round(k · f_in / f_out), clamped to what has arrived. */
static guint64
input_for_output (const VpSynthesizer *sy, guint64 k)
{
  guint64 num = (guint64) sy->cfg.in_fps_n * sy->cfg.out_fps_d;
  guint64 den = (guint64) sy->cfg.in_fps_d * sy->cfg.out_fps_n;
  guint64 j = (2 * k * num + den) / (2 * den);

  return sy->n_in > 0 ? MIN (j, sy->n_in - 1) : 0;
}

/* Output frames of this utterance that can be synthesised: all k with
 * k / f_out < n_in / f_in; while streaming, only those whose nearest input
 * frame has arrived. */
static guint64
outputs_available (const VpSynthesizer *sy, gboolean final)
{
  guint64 num = (guint64) sy->cfg.in_fps_n * sy->cfg.out_fps_d;
  guint64 den = (guint64) sy->cfg.in_fps_d * sy->cfg.out_fps_n;
  /* k · num < n_in · den  ⇔  k < ceil(n_in · den / num) */
  guint64 n_time = (sy->n_in * den + num - 1) / num;

  if (final)
    return n_time;
  /* round(k·num/den) ≤ n_in − 1  ⇔  2k·num + den < 2·n_in·den ... */
  if (sy->n_in == 0)
    return 0;
  {
    guint64 lim = (2 * sy->n_in * den - den);   /* 2k·num < lim  (strict: round < n_in) */
    guint64 n_stream = (lim + 2 * num - 1) / (2 * num);

    return MIN (n_stream, n_time);
  }
}


typedef struct {
  const VpSynthesizer *sy;
  guint part;
  guint64 k0;
} GammaCtx;

/* Solves output frames [emitted, end) of every part, conditioned on the
 * previous output frame when there is one, and emits [emitted, emit_upto). */
static gboolean
solve_range (VpSynthesizer *sy, guint64 end, guint64 emit_upto, GError **error)
{
  guint64 k0 = sy->emitted, n = end - k0, n_emit = emit_upto - k0;
  g_autofree guint *path = NULL;
  g_autofree double *gamma = NULL, *target = NULL, *prec = NULL;
  double **y;
  guint goff = 0;
  gboolean ok = TRUE;

  if (n == 0)
    return TRUE;
  y = g_new0 (double *, sy->n_parts);
  path = g_new (guint, n);
  if (sy->cfg.use_posteriors)
    gamma = g_new (double, n * sy->n_states);
  if (sy->guide_prec != NULL) {
    target = g_new (double, n * sy->guide_dims);
    prec = g_new (double, sy->guide_dims);
  }

  for (guint p = 0; p < sy->n_parts && ok; p++) {
    guint kk = sy->k[p];

    y[p] = g_new (double, n * sy->dim[p]);
    for (guint64 i = 0; i < n; i++) {
      guint64 j = input_for_output (sy, k0 + i) - sy->in_base;

      path[i] = g_array_index (sy->in_states, guint32, j * sy->n_parts + p) - sy->offset[p];
      if (gamma != NULL) {
        const float *post = &g_array_index (sy->in_post, float, j * sy->n_states + sy->offset[p]);
        double sum = 0.0;

        for (guint s = 0; s < kk; s++)   /* NaN, Inf and negatives count as 0 */
          sum += gamma[i * kk + s] = isfinite (post[s]) && post[s] > 0.0f ? post[s] : 0.0;
        for (guint s = 0; s < kk; s++)
          gamma[i * kk + s] = sum > 0.0 ? gamma[i * kk + s] / sum : (s == path[i] ? 1.0 : 0.0);
      }
    }
    if (target != NULL) {
      /* the guide column holds a target for every pending frame, or for
       * none (the guide was switched on during this utterance): then the
       * utterance is solved without it */
      guint d = sy->dim[p];
      guint64 have = sy->in_guide->len / sy->guide_dims;
      VpSynthGuide g = { target, prec };
      gboolean all = TRUE;

      for (guint64 i = 0; i < n; i++) {
        guint64 j = input_for_output (sy, k0 + i) - sy->in_base;

        if (j >= have) {
          all = FALSE;
          break;
        }
        memcpy (target + i * d, &g_array_index (sy->in_guide, double, j * sy->guide_dims + goff),
            sizeof (double) * d);
      }
      memcpy (prec, sy->guide_prec + goff, sizeof (double) * d);
      goff += d;
      ok = vp_synth_guided (sy->synth[p], path, gamma, all ? &g : NULL, n, sy->alpha,
          sy->have_prev ? sy->y_prev[p] : NULL, y[p], error);
    } else if (gamma != NULL) {
      ok = vp_synth_posterior (sy->synth[p], gamma, n, sy->alpha,
          sy->have_prev ? sy->y_prev[p] : NULL, y[p], error);
    } else {
      ok = vp_synth_path (sy->synth[p], path, n, sy->alpha,
          sy->have_prev ? sy->y_prev[p] : NULL, y[p], error);
    }
  }

  for (guint64 i = 0; ok && i < n_emit; i++) {
    OutFrame *of = g_malloc0 (sizeof (OutFrame) + sizeof (float) * 2 * sy->n_points);
    guint64 j = input_for_output (sy, k0 + i) - sy->in_base;
    double conf = 1.0;

    of->frame.index = sy->index_base + k0 + i;
    of->frame.pose[2] = 1.0f;
    for (guint p = 0; p < sy->n_parts; p++) {
      const VpPuppetPart *part = &sy->puppet->parts[p];
      const double *c = y[p] + i * sy->dim[p];

      sy->coeff[p] = (double *) c;
      if (sy->cfg.use_posteriors) {
        guint32 st = g_array_index (sy->in_states, guint32, j * sy->n_parts + p);
        float pst = g_array_index (sy->in_post, float, j * sy->n_states + st);

        conf *= isfinite (pst) ? CLAMP (pst, 0.0f, 1.0f) : 0.0f;
      }
      if (part->n_pose == 4) {
        of->frame.pose[0] = (float) c[part->n_pc];
        of->frame.pose[1] = (float) c[part->n_pc + 1];
        of->frame.pose[2] = (float) exp (c[part->n_pc + 2]);
        of->frame.pose[3] = (float) c[part->n_pc + 3];
      }
    }
    of->frame.confidence = (float) CLAMP (conf, 0.0, 1.0);
    vp_puppet_points (sy->puppet, (const double *const *) sy->coeff, sy->cfg.exaggeration,
        of->points);
    g_queue_push_tail (&sy->out, of);
  }
  if (ok && n_emit > 0) {
    for (guint p = 0; p < sy->n_parts; p++)
      memcpy (sy->y_prev[p], y[p] + (n_emit - 1) * sy->dim[p], sizeof (double) * sy->dim[p]);
    sy->have_prev = TRUE;
    sy->emitted = emit_upto;
    /* Drop input frames no later output frame can refer to. */
    {
      guint64 keep = input_for_output (sy, sy->emitted);
      guint64 drop = keep > sy->in_base ? keep - sy->in_base : 0;

      if (drop > 1024 || (sy->cfg.lag != VP_DECODER_WHOLE && drop > 0)) {
        g_array_remove_range (sy->in_states, 0, (guint) (drop * sy->n_parts));
        if (sy->cfg.use_posteriors)
          g_array_remove_range (sy->in_post, 0, (guint) (drop * sy->n_states));
        if (sy->in_guide->len >= drop * sy->guide_dims)
          g_array_remove_range (sy->in_guide, 0, (guint) (drop * sy->guide_dims));
        else
          g_array_set_size (sy->in_guide, 0);
        sy->in_base += drop;
      }
    }
  }
  for (guint p = 0; p < sy->n_parts; p++)
    g_free (y[p]);
  g_free (y);
  return ok;
}

gboolean
vp_synthesizer_push (VpSynthesizer *sy, const guint32 *states, const float *posteriors,
                     GError **error)
{
  return vp_synthesizer_push_guided (sy, states, posteriors, NULL, error);
}

gboolean
vp_synthesizer_push_guided (VpSynthesizer *sy, const guint32 *states, const float *posteriors,
                            const float *guide, GError **error)
{
  for (guint p = 0; p < sy->n_parts; p++)
    if (states[p] < sy->offset[p] || states[p] >= sy->offset[p] + sy->k[p]) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "state %u is not a state of part '%s' (states %u to %u)", states[p],
          sy->puppet->parts[p].name, sy->offset[p], sy->offset[p] + sy->k[p] - 1);
      return FALSE;
    }
  if (sy->cfg.use_posteriors && posteriors == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "posterior-weighted synthesis needs state posteriors");
    return FALSE;
  }
  if (sy->guide_prec != NULL && guide == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "guided synthesis needs the guide's target for every frame");
    return FALSE;
  }
  g_array_append_vals (sy->in_states, states, sy->n_parts);
  if (sy->cfg.use_posteriors)
    g_array_append_vals (sy->in_post, posteriors, sy->n_states);
  if (sy->guide_prec != NULL) {
    /* the guide column stays aligned with the state frames, or empty for
     * the rest of an utterance that started without it */
    guint64 want = (sy->n_in - sy->in_base) * sy->guide_dims;

    if (sy->in_guide->len < want)
      g_array_set_size (sy->in_guide, 0);
    if (sy->in_guide->len == want)
      for (guint i = 0; i < sy->guide_dims; i++) {
        double v = isinf (guide[i]) ? NAN : guide[i];   /* NaN: no target */

        g_array_append_val (sy->in_guide, v);
      }
  }
  sy->n_in++;

  if (sy->cfg.lag != VP_DECODER_WHOLE) {
    guint64 avail = outputs_available (sy, FALSE);
    /* Sliding window: each output frame sees `lag` frames of look-ahead and
     * is conditioned on the frame emitted before it. */
    while (avail > sy->emitted + sy->cfg.lag) {
      if (!solve_range (sy, avail, sy->emitted + 1, error))
        return FALSE;
    }
  }
  return TRUE;
}

gboolean
vp_synthesizer_pop (VpSynthesizer *sy, VpSynthFrame *frame, float *points)
{
  OutFrame *of = g_queue_pop_head (&sy->out);

  if (of == NULL)
    return FALSE;
  *frame = of->frame;
  memcpy (points, of->points, sizeof (float) * 2 * sy->n_points);
  g_free (of);
  return TRUE;
}

static void
start_utterance (VpSynthesizer *sy)
{
  sy->index_base += sy->emitted;
  sy->emitted = 0;
  sy->n_in = 0;
  sy->in_base = 0;
  g_array_set_size (sy->in_states, 0);
  g_array_set_size (sy->in_post, 0);
  g_array_set_size (sy->in_guide, 0);
}

gboolean
vp_synthesizer_finish (VpSynthesizer *sy, GError **error)
{
  guint64 end = outputs_available (sy, TRUE);
  gboolean ok = solve_range (sy, end, end, error);

  start_utterance (sy);
  return ok;
}

void
vp_synthesizer_reset (VpSynthesizer *sy)
{
  g_queue_clear_full (&sy->out, g_free);
  start_utterance (sy);
  sy->index_base = 0;
  sy->have_prev = FALSE;
}

guint
vp_synthesizer_pending (const VpSynthesizer *sy)
{
  return (guint) (sy->n_in - sy->in_base);
}
