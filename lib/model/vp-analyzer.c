/* voicepuppet — analysis: features → states. */
#include "vp-analyzer.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>

#include "vp-mlp.h"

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
  double emission_scale;    /* κ: decoders see κ · ln b */
  /* emissions of all states of a part at once: y = W z − c, with W the
   * stacked inverse Cholesky factors L_j⁻¹ (K·V × V) and c_j = L_j⁻¹ μ_j;
   * ln b_j = log_norm_j − ½‖y_j‖² (NULL W: per-state vp_gaussian_logpdf) */
  double **W, **c;
  /* frames z-scored into zb, their emissions computed with one dgemm per
   * part: VP_ANALYZER_BATCH frames at a time in whole-utterance mode (the
   * decoders decide nothing before finish() anyway), one with a lag */
  gboolean batch;
  guint nb;
  double *zb, *yb;
  /* spliced-context front end (voice config "context-*"), else n_off = 0 */
  guint in_dims;            /* features per pushed frame */
  guint n_off;
  gint *off;                /* n_off offsets, min_off ≤ 0 ≤ max_off */
  gint min_off, max_off;
  double *in_mean, *in_std; /* in_dims */
  double *proj;             /* dims × n_off·in_dims */
  guint span;               /* ring of the last span z-scored input frames */
  double *ring;             /* span × in_dims */
  guint64 n_in, n_out;      /* frames pushed / emitted in this utterance */
  double *spliced;          /* batch × n_off · in_dims: spliced frames, projected at flush */
  /* the voice network (voice config "network-*"), else net = NULL. Its input
   * is the ring (z-scored like the context front end's) spliced at noff;
   * a batch of frames is run at once and the guide targets queue in order
   * until their states are popped. */
  VpMlpF32 *net;                  /* single precision: synthesis speed */
  guint n_noff, G;
  gint *noff;
  double *out_mean, *out_scale;   /* G */
  float *nx, *nh, *ny;            /* batch × n_noff·in_dims, × hidden, × G */
  GArray *guide;                  /* float, G per frame */
  guint guide_head;               /* frames of guide already popped */
  gboolean ring_on;               /* ring in use: context front end or network */
  /* vp_analyzer_keep_emissions: each part's ln b of the current (or, after
   * finish, the last) utterance, for vp_analyzer_path_logprob */
  GArray **kept;                  /* per part: double, K per frame; NULL: not kept */
  gboolean kept_done;             /* kept holds a finished utterance */
};

#define VP_ANALYZER_BATCH 64

static const double *
lookup_ad (GVariant *vc, const char *key, gsize *n, GVariant **hold)
{
  *hold = g_variant_lookup_value (vc, key, G_VARIANT_TYPE ("ad"));
  if (*hold == NULL) {
    *n = 0;
    return NULL;
  }
  return g_variant_get_fixed_array (*hold, n, sizeof (double));
}

static gboolean
all_finite (const double *x, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (!isfinite (x[i]))
      return FALSE;
  return TRUE;
}

/* The context front end from the puppet's voice config: offsets "ai",
 * input z-score "ad" × 2, projection "ad" of voice_dims × n_off·in_dims.
 * Anything inconsistent leaves the plain front end. */
static void
context_init (VpAnalyzer *an, GVariant *vc)
{
  g_autoptr (GVariant) vo = g_variant_lookup_value (vc, "context-offsets", G_VARIANT_TYPE ("ai"));
  g_autoptr (GVariant) hm = NULL, hs = NULL, hp = NULL;
  const gint32 *o;
  const double *m, *sd, *pr;
  gsize no, nm, ns, np;

  m = lookup_ad (vc, "context-mean", &nm, &hm);
  sd = lookup_ad (vc, "context-std", &ns, &hs);
  pr = lookup_ad (vc, "context-projection", &np, &hp);
  if (vo == NULL || m == NULL || sd == NULL || pr == NULL)
    return;
  o = g_variant_get_fixed_array (vo, &no, sizeof (gint32));
  if (no == 0 || no > 64 || nm == 0 || ns != nm || np != (gsize) an->dims * no * nm)
    return;
  for (gsize i = 0; i < no; i++)
    if (o[i] < -1000 || o[i] > 1000)
      return;
  for (gsize i = 0; i < nm; i++)
    if (!(sd[i] > 0))
      return;
  if (!all_finite (m, nm) || !all_finite (sd, ns) || !all_finite (pr, np))
    return;
  an->n_off = (guint) no;
  an->in_dims = (guint) nm;
  an->off = g_new (gint, no);
  for (gsize i = 0; i < no; i++)
    an->off[i] = o[i];
  an->in_mean = g_memdup2 (m, sizeof (double) * nm);
  an->in_std = g_memdup2 (sd, sizeof (double) * nm);
  an->proj = g_memdup2 (pr, sizeof (double) * np);
}

/* The voice network from the voice config (after context_init): offsets
 * "ai", input z-score "ad" × 2 (must equal the ring's: context-mean/std, or
 * the plain voice_mean/std), weights, output mean/scale. Anything
 * inconsistent leaves the analyzer without it. */
static void
network_init (VpAnalyzer *an, GVariant *vc)
{
  g_autoptr (GVariant) vo = g_variant_lookup_value (vc, "network-offsets", G_VARIANT_TYPE ("ai"));
  g_autoptr (GVariant) hm = NULL, hs = NULL, hw1 = NULL, hb1 = NULL, hw2 = NULL, hb2 = NULL;
  g_autoptr (GVariant) hom = NULL, hos = NULL;
  gsize no, nm, ns, nw1, nb1, nw2, nb2, nom, nos;
  const double *m, *sd, *w1, *b1, *w2, *b2, *om, *os;
  double weight;
  const double *ring_mean = an->n_off > 0 ? an->in_mean : an->puppet->voice_mean;
  const double *ring_std = an->n_off > 0 ? an->in_std : an->puppet->voice_std;
  const gint32 *o;
  guint V = an->in_dims, H, G, Din;

  if (vo == NULL)
    return;
  o = g_variant_get_fixed_array (vo, &no, sizeof (gint32));
  m = lookup_ad (vc, "network-mean", &nm, &hm);
  sd = lookup_ad (vc, "network-std", &ns, &hs);
  w1 = lookup_ad (vc, "network-w1", &nw1, &hw1);
  b1 = lookup_ad (vc, "network-b1", &nb1, &hb1);
  w2 = lookup_ad (vc, "network-w2", &nw2, &hw2);
  b2 = lookup_ad (vc, "network-b2", &nb2, &hb2);
  om = lookup_ad (vc, "network-out-mean", &nom, &hom);
  os = lookup_ad (vc, "network-out-scale", &nos, &hos);
  /* sizes in gsize first: a file cannot make them wrap (H and G are bounded
   * by the arrays' lengths, Din by 64 offsets of the V input features) */
  if (no == 0 || no > 64 || nm != V || ns != V || nb1 == 0 || nb1 > 65536 || nb2 == 0
      || nb2 > 4096 || nw1 != nb1 * no * V || nw2 != nb2 * nb1 || nom != nb2 || nos != nb2)
    return;
  H = (guint) nb1;
  G = (guint) nb2;
  Din = (guint) (no * V);
  /* the guide's precision (weight / residual) must be usable too, or the
   * network would run for a guide nobody can follow */
  if (!g_variant_lookup (vc, "network-weight", "d", &weight) || !(weight >= 0))
    return;
  {
    g_autofree double *prec = g_new (double, G);

    if (!vp_puppet_guide_precision (an->puppet, -1, prec))
      return;
  }
  {   /* G = Σ part dims */
    guint sum = 0;

    for (guint p = 0; p < an->n_parts; p++)
      sum += vp_puppet_part_dim (&an->puppet->parts[p]);
    if (sum != G)
      return;
  }
  for (gsize i = 0; i < no; i++)
    if (o[i] < -1000 || o[i] > 1000)
      return;
  for (guint i = 0; i < V; i++)   /* the ring's z-score, exactly */
    if (m[i] != ring_mean[i] || sd[i] != ring_std[i])
      return;
  if (!all_finite (w1, nw1) || !all_finite (b1, nb1) || !all_finite (w2, nw2)
      || !all_finite (b2, nb2) || !all_finite (om, nom) || !all_finite (os, nos))
    return;
  an->net = vp_mlp_f32_new (Din, H, G, w1, b1, w2, b2);
  an->out_mean = g_memdup2 (om, sizeof (double) * G);
  an->out_scale = g_memdup2 (os, sizeof (double) * G);
  an->G = G;
  an->n_noff = (guint) no;
  an->noff = g_new (gint, no);
  for (gsize i = 0; i < no; i++)
    an->noff[i] = o[i];
  an->guide = g_array_new (FALSE, FALSE, sizeof (float));
  if (an->n_off == 0) {   /* the ring z-scores with the plain voice_mean/std */
    an->in_mean = g_memdup2 (ring_mean, sizeof (double) * V);
    an->in_std = g_memdup2 (ring_std, sizeof (double) * V);
  }
}

/* The ring of z-scored input frames both front ends splice from. */
static void
ring_init (VpAnalyzer *an)
{
  guint nb = an->batch ? VP_ANALYZER_BATCH : 1;

  an->ring_on = an->n_off > 0 || an->net != NULL;
  if (!an->ring_on)
    return;
  an->min_off = an->max_off = 0;
  for (guint k = 0; k < an->n_off; k++) {
    an->min_off = MIN (an->min_off, an->off[k]);
    an->max_off = MAX (an->max_off, an->off[k]);
  }
  for (guint k = 0; an->net != NULL && k < an->n_noff; k++) {
    an->min_off = MIN (an->min_off, an->noff[k]);
    an->max_off = MAX (an->max_off, an->noff[k]);
  }
  an->span = (guint) (an->max_off - an->min_off + 1);
  an->ring = g_new0 (double, (gsize) an->span * an->in_dims);
  if (an->n_off > 0)
    an->spliced = g_new0 (double, (gsize) nb * an->n_off * an->in_dims);
  if (an->net != NULL) {
    an->nx = g_new (float, (gsize) nb * an->net->n_in);
    an->nh = g_new (float, (gsize) nb * an->net->n_hidden);
    an->ny = g_new (float, (gsize) nb * an->G);
  }
}

/* W and c of part p (see the struct); left NULL if an inverse fails. */
static void
stack_part (VpAnalyzer *an, guint p)
{
  const VpPuppetPart *part = &an->puppet->parts[p];
  guint K = part->hmm->n_states, V = an->dims;
  double *W = g_new0 (double, (gsize) K * V * V), *c = g_new0 (double, (gsize) K * V);

  for (guint j = 0; j < K; j++) {
    const VpGaussian *g = &part->voice[j];
    double *Wj = W + (gsize) j * V * V;

    for (guint a = 0; a < V; a++)
      for (guint b = 0; b <= a; b++)
        Wj[a * V + b] = g->chol[a * V + b];
    if (LAPACKE_dtrtri (LAPACK_ROW_MAJOR, 'L', 'N', (lapack_int) V, Wj, (lapack_int) V) != 0) {
      g_free (W);
      g_free (c);
      return;
    }
    cblas_dgemv (CblasRowMajor, CblasNoTrans, (int) V, (int) V, 1.0, Wj, (int) V, g->mean, 1,
        0.0, c + (gsize) j * V, 1);
  }
  an->W[p] = W;
  an->c[p] = c;
}

VpAnalyzer *
vp_analyzer_new (const VpPuppet *puppet, guint lag, gboolean posteriors, guint silence_frames)
{
  return vp_analyzer_new_full (puppet, lag, posteriors, silence_frames, TRUE);
}

VpAnalyzer *
vp_analyzer_new_full (const VpPuppet *puppet, guint lag, gboolean posteriors,
                      guint silence_frames, gboolean network)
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
  an->emission_scale = 1.0;
  if (puppet->voice_config != NULL) {
    double thr, scale;

    if (g_variant_lookup (puppet->voice_config, "emission-scale", "d", &scale))
      vp_analyzer_set_emission_scale (an, scale);

    if (g_variant_lookup (puppet->voice_config, "silence-threshold", "d", &thr) && isfinite (thr))
      an->silence_threshold = thr;
  }
  an->W = g_new0 (double *, an->n_parts);
  an->c = g_new0 (double *, an->n_parts);
  an->batch = lag == VP_DECODER_WHOLE;
  {
    guint nb = an->batch ? VP_ANALYZER_BATCH : 1;

    an->zb = g_new (double, (gsize) nb * an->dims);
    an->yb = g_new (double, (gsize) nb * kmax * an->dims);
  }
  for (guint p = 0; p < an->n_parts; p++)
    stack_part (an, p);
  an->in_dims = an->dims;
  if (puppet->voice_config != NULL)
    context_init (an, puppet->voice_config);
  if (puppet->voice_config != NULL && network)
    network_init (an, puppet->voice_config);
  ring_init (an);
  /* the voice config's "energy-index", else (puppets trained before it was
   * recorded) the total energy of vpfeatures' bands group as the kinds place
   * it; with the context front end it refers to the raw input features,
   * z-scored with context-mean/std */
  an->energy_index = vp_puppet_energy_index (puppet);
  if (an->energy_index >= 0 && (guint) an->energy_index >= an->in_dims)
    an->energy_index = -1;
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
  for (guint p = 0; p < an->n_parts; p++) {
    g_free (an->W[p]);
    g_free (an->c[p]);
  }
  g_free (an->W);
  g_free (an->c);
  g_free (an->zb);
  g_free (an->yb);
  g_free (an->off);
  g_free (an->in_mean);
  g_free (an->in_std);
  g_free (an->proj);
  g_free (an->ring);
  g_free (an->spliced);
  vp_mlp_f32_free (an->net);
  g_free (an->noff);
  g_free (an->out_mean);
  g_free (an->out_scale);
  g_free (an->nx);
  g_free (an->nh);
  g_free (an->ny);
  if (an->guide != NULL)
    g_array_unref (an->guide);
  for (guint p = 0; an->kept != NULL && p < an->n_parts; p++)
    g_array_unref (an->kept[p]);
  g_free (an->kept);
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

void
vp_analyzer_set_emission_scale (VpAnalyzer *an, double scale)
{
  if (isfinite (scale) && scale > 0.0)
    an->emission_scale = MIN (scale, 1.0);
}

double
vp_analyzer_get_emission_scale (const VpAnalyzer *an)
{
  return an->emission_scale;
}

void
vp_analyzer_keep_emissions (VpAnalyzer *an)
{
  if (an->kept != NULL)
    return;
  an->kept = g_new0 (GArray *, an->n_parts);
  for (guint p = 0; p < an->n_parts; p++)
    an->kept[p] = g_array_new (FALSE, FALSE, sizeof (double));
}

double
vp_analyzer_path_logprob (const VpAnalyzer *an, const guint32 *states, guint T)
{
  VpFbStats st;
  guint n, off = 0;
  double lp = 0;

  if (an->kept == NULL || !an->kept_done || !vp_analyzer_get_stats (an, &n, &st) || n != T
      || !isfinite (st.loglik))
    return NAN;
  for (guint p = 0; p < an->n_parts; p++) {
    guint K = an->puppet->parts[p].hmm->n_states;
    g_autofree guint *path = g_new (guint, MAX (T, 1));

    if (an->kept[p]->len != (gsize) T * K)
      return NAN;
    for (guint t = 0; t < T; t++) {
      guint32 s = states[(gsize) t * an->n_parts + p];

      if (s < off || s >= off + K)
        return NAN;
      path[t] = s - off;
    }
    lp += vp_hmm_path_logprob (an->puppet->parts[p].hmm, (const double *) an->kept[p]->data, T,
        path);
    off += K;
  }
  return lp - st.loglik;
}

gboolean
vp_analyzer_can_split (const VpAnalyzer *an)
{
  return an->energy_index >= 0;
}

/* Emissions of the frames in zb into the decoders, in order. */
static void
flush_batch (VpAnalyzer *an)
{
  const VpPuppet *pp = an->puppet;
  guint V = an->dims, nb = an->nb;

  if (nb == 0)
    return;
  an->nb = 0;
  if (an->n_off > 0) {   /* context front end: Z = S · projᵀ, z-scored */
    guint D = an->n_off * an->in_dims;

    cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) nb, (int) V, (int) D, 1.0,
        an->spliced, (int) D, an->proj, (int) D, 0.0, an->zb, (int) V);
    for (guint f = 0; f < nb; f++)
      for (guint r = 0; r < V; r++)
        an->zb[(gsize) f * V + r] = (an->zb[(gsize) f * V + r] - pp->voice_mean[r]) / pp->voice_std[r];
  }
  if (an->net != NULL) {
    guint G = an->G;

    vp_mlp_f32_forward (an->net, an->nx, nb, an->ny, an->nh);
    for (guint f = 0; f < nb; f++)
      for (guint a = 0; a < G; a++) {
        float v = (float) (an->out_mean[a] + an->out_scale[a] * an->ny[(gsize) f * G + a]);

        g_array_append_val (an->guide, v);
      }
  }
  if (an->kept != NULL && an->kept_done) {   /* a new utterance */
    for (guint p = 0; p < an->n_parts; p++)
      g_array_set_size (an->kept[p], 0);
    an->kept_done = FALSE;
  }
  for (guint p = 0; p < an->n_parts; p++) {
    const VpPuppetPart *part = &pp->parts[p];
    guint k = part->hmm->n_states;

    if (an->W[p] != NULL)   /* Y (nb × kV) = Z (nb × V) · Wᵀ */
      cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) nb, (int) (k * V), (int) V,
          1.0, an->zb, (int) V, an->W[p], (int) V, 0.0, an->yb, (int) (k * V));
    for (guint f = 0; f < nb; f++) {
      const double *zf = an->zb + (gsize) f * V;

      if (an->W[p] != NULL) {
        const double *yf = an->yb + (gsize) f * k * V, *cp = an->c[p];

        for (guint j = 0; j < k; j++) {
          double q = 0;

          for (guint i = 0; i < V; i++) {
            double d = yf[(gsize) j * V + i] - cp[(gsize) j * V + i];

            q += d * d;
          }
          an->logb[j] = an->emission_scale * (part->voice[j].log_norm - 0.5 * q);
        }
      } else {
        for (guint j = 0; j < k; j++)
          an->logb[j] = an->emission_scale
              * vp_gaussian_logpdf (&part->voice[j], zf, an->scratch);
      }
      if (an->kept != NULL)
        g_array_append_vals (an->kept[p], an->logb, k);
      vp_decoder_push (an->dec[p], an->logb);
    }
  }
}

/* Emissions of one frame of the model's features into the decoders: at once
 * when decoding with a lag, else batched. The frame is an->z (z-scored), or
 * with the context front end its splice, already in an->spliced's row nb. */
static void
emit (VpAnalyzer *an)
{
  if (an->net != NULL) {   /* the network's splice of frame n_out (ring mode only) */
    guint V = an->in_dims;
    float *row = an->nx + (gsize) an->nb * an->net->n_in;
    guint64 last = an->n_in - 1;

    for (guint k = 0; k < an->n_noff; k++) {
      gint64 t = (gint64) an->n_out + an->noff[k];
      guint64 tt = t < 0 ? 0 : (guint64) t > last ? last : (guint64) t;
      const double *src = an->ring + (gsize) (tt % an->span) * V;

      for (guint i = 0; i < V; i++)
        row[(gsize) k * V + i] = (float) src[i];
    }
  }
  if (an->n_off == 0)
    memcpy (an->zb + (gsize) an->nb * an->dims, an->z, sizeof (double) * an->dims);
  an->nb++;
  if (!an->batch || an->nb == VP_ANALYZER_BATCH)
    flush_batch (an);
}

/* Ring mode: frame n_out from the ring, neighbours clamped to the
 * utterance's frames [0, last], spliced (projected and z-scored at the
 * batch's flush), emitted. */
static void
emit_context (VpAnalyzer *an, guint64 last)
{
  guint V = an->in_dims, D = an->n_off * V;
  double *row;

  if (an->n_off == 0) {   /* plain features, ring kept for the network */
    memcpy (an->z, an->ring + (gsize) (an->n_out % an->span) * V, sizeof (double) * V);
    emit (an);
    an->n_out++;
    return;
  }
  row = an->spliced + (gsize) an->nb * D;
  for (guint k = 0; k < an->n_off; k++) {
    gint64 t = (gint64) an->n_out + an->off[k];
    guint64 tt = t < 0 ? 0 : (guint64) t > last ? last : (guint64) t;

    memcpy (row + (gsize) k * V, an->ring + (gsize) (tt % an->span) * V, sizeof (double) * V);
  }
  emit (an);
  an->n_out++;
}

guint
vp_analyzer_push (VpAnalyzer *an, const float *features)
{
  const VpPuppet *pp = an->puppet;
  guint flags = 0;
  double energy;

  if (an->ring_on) {
    double *slot = an->ring + (gsize) (an->n_in % an->span) * an->in_dims;

    for (guint i = 0; i < an->in_dims; i++) {
      double v = features[i];

      if (!isfinite (v)) {
        slot[i] = 0.0;
        flags |= VP_ANALYZER_BAD_INPUT;
      } else {
        slot[i] = (v - an->in_mean[i]) / an->in_std[i];
      }
    }
    an->n_in++;
    an->in_utterance = TRUE;
    /* frame t needs t + max_off; the ring still holds t + min_off */
    while (an->n_out + an->max_off < an->n_in)
      emit_context (an, an->n_in - 1);
    energy = an->silence_frames > 0 ? slot[an->energy_index] : 0.0;
  } else {
    for (guint i = 0; i < an->dims; i++) {
      double v = features[i];

      if (!isfinite (v)) {
        an->z[i] = 0.0;   /* the training mean */
        flags |= VP_ANALYZER_BAD_INPUT;
      } else {
        an->z[i] = (v - pp->voice_mean[i]) / pp->voice_std[i];
      }
    }
    emit (an);
    an->in_utterance = TRUE;
    energy = an->silence_frames > 0 ? an->z[an->energy_index] : 0.0;
  }

  if (an->silence_frames > 0) {
    if (energy < an->silence_threshold) {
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
  return vp_analyzer_pop_guided (an, states, posteriors, NULL);
}

gboolean
vp_analyzer_pop_guided (VpAnalyzer *an, guint32 *states, float *posteriors, float *guide)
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
  if (an->net != NULL) {
    /* every frame the decoders saw went through the network first */
    g_assert ((gsize) (an->guide_head + 1) * an->G <= an->guide->len);
    if (guide != NULL)
      memcpy (guide, &g_array_index (an->guide, float, (gsize) an->guide_head * an->G),
          sizeof (float) * an->G);
    an->guide_head++;
    if (an->guide_head >= 1024 && (gsize) an->guide_head * an->G * 2 >= an->guide->len) {
      g_array_remove_range (an->guide, 0, an->guide_head * an->G);
      an->guide_head = 0;
    }
  }
  return TRUE;
}

guint
vp_analyzer_guide_dims (const VpAnalyzer *an)
{
  return an->net != NULL ? an->G : 0;
}

void
vp_analyzer_finish (VpAnalyzer *an)
{
  if (!an->in_utterance)
    return;
  while (an->ring_on && an->n_out < an->n_in)
    emit_context (an, an->n_in - 1);
  flush_batch (an);
  an->n_in = an->n_out = 0;
  for (guint p = 0; p < an->n_parts; p++)
    vp_decoder_finish (an->dec[p]);
  an->kept_done = an->kept != NULL;
  an->in_utterance = FALSE;
}

void
vp_analyzer_reset (VpAnalyzer *an)
{
  for (guint p = 0; p < an->n_parts; p++)
    vp_decoder_reset (an->dec[p]);
  an->nb = 0;
  an->in_utterance = FALSE;
  an->n_in = an->n_out = 0;
  if (an->guide != NULL)
    g_array_set_size (an->guide, 0);
  an->guide_head = 0;
  for (guint p = 0; an->kept != NULL && p < an->n_parts; p++)
    g_array_set_size (an->kept[p], 0);
  an->kept_done = FALSE;
  an->silent_run = 0;
  an->split_done = FALSE;
}

guint
vp_analyzer_pending (const VpAnalyzer *an)
{
  return vp_decoder_pending (an->dec[0]) + an->nb + (guint) (an->n_in - an->n_out);
}

guint
vp_analyzer_input_dims (const VpAnalyzer *an)
{
  return an->in_dims;
}

guint
vp_puppet_input_dims (const VpPuppet *puppet)
{
  VpAnalyzer *an = vp_analyzer_new (puppet, VP_DECODER_WHOLE, FALSE, 0);
  guint d = an->in_dims;

  vp_analyzer_free (an);
  return d;
}

guint
vp_analyzer_context_lookahead (const VpAnalyzer *an)
{
  return an->ring_on ? (guint) an->max_off : 0;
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
