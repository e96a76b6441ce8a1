/* voicepuppet — the paper's evaluation (§5.1) on a generated corpus (issue 7).
 *
 *   vp-eval CORPUS_DIR [--states N] [--seed N] [--iterations N] [--save-puppet FILE] [--markdown]
 *           [--diagnose] [--kinds LIST] [--context OFFSETS [--lda-dims N] [--lda-reg R]]
 *           [--train-context OFFSETS] [--train-context-dims N]
 *           [--deltas N] [--shrink L] [--ridge-lambda L] [--train-landmarks DIR]
 *
 * Trains an entropic puppet and a conventional (maximum-likelihood) one on
 * the corpus' "train" utterances (ground-truth landmarks + vpfeatures'
 * default features of the audio), then reports on the held-out sentences
 * and the held-out voices, for the mean face, the oracle state sequence
 * (Viterbi of the facial HMM on the true face), a ridge regression from a
 * ±5-frame audio context, the conventional HMM and the entropic puppet
 * (Viterbi path and posterior-weighted):
 *   Err  eq. 7 as a sequence-level ratio of sums on motion relative to the
 *        mean face, Σ‖x−y‖² / Σ‖x+y‖² (ALGORITHMS §5.1)
 *   RMSE in face units (the normalised face frame)
 *   r    correlation of the inner-lip opening (points 62 ↔ 66)
 * and the perplexity, context length and entropy rate of the predicted
 * state paths, and bits per frame of the state track. Uses the library
 * directly (no GStreamer), so it is exactly what the elements compute.
 *
 * Diagnosis and experiments (docs/results.md): --diagnose prints, per
 * split, how often the voice finds the oracle state (frame-wise argmax of
 * the voice emissions and the voice Viterbi path) and ln p(voice, path) of
 * both paths. --context splices the z-scored voice frames at the given
 * offsets and reduces them by LDA on the oracle state paths of the
 * training data (vp_remap_fit_lda) before training; the puppets get the
 * front end in their voice config and the analyzer decodes the raw
 * features through it (vp-analyzer.h). --train-context sets the trainer's
 * own front end (VpTrainConfig.context_*: LDA on the facial occupancy,
 * default -4,-2,0,2,4 and 20 dims; --train-context= turns it off); the
 * --context experiment turns the trainer's off. --deltas appends regression deltas,
 * --shrink shrinks the voice covariances towards their diagonal, --kinds
 * picks the vpfeatures groups. The ridge baseline always uses the plain
 * features of --kinds.
 *
 * --train-landmarks DIR trains (puppets, ridge, occupancy) from DIR/<id>.csv
 * instead of the ground truth for the "train" utterances, in the corpus'
 * CSV format — e.g. facetrack's landmarks of vp-corpus --video mapped back
 * by vp-untrack — while every score is still against the ground truth; it
 * prints the tracker's own error (RMSE of those landmarks against the
 * truth, face units and % of the inter-ocular distance, all points and the
 * mouth 48–67) over the utterances DIR has. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include <unistd.h>
#include <glib.h>
#include <lapacke.h>

#include "audio/vp-features.h"
#include "face/vp-layout.h"
#include "model/vp-analyzer.h"
#include "model/vp-synthesizer.h"
#include "train/vp-train.h"
#include "train/vp-remap.h"
#include "model/vp-mlp.h"
#include "export/vp-cues.h"

#define FPS_N 30000
#define FPS_D 1001
#define NP 68
#define CTX 5

typedef struct {
  gchar *id, *split;
  guint T, V;
  float *points;   /* T × 2NP, normalised frame */
  float *voice;    /* T × V */
  float *raw;      /* T × Vraw: the front end's features (for the ridge baseline) */
  guint Vraw;
} Utt;

/* ---- loading -------------------------------------------------------------- */

static float *
read_wav (const char *path, guint *n, guint *rate)
{
  g_autofree gchar *data = NULL;
  gsize len;
  guint32 r;
  const guint8 *p, *end;
  float *out;

  if (!g_file_get_contents (path, &data, &len, NULL) || len < 44 || memcmp (data, "RIFF", 4) != 0)
    return NULL;
  memcpy (&r, data + 24, 4);
  *rate = GUINT32_FROM_LE (r);
  p = (const guint8 *) data + 12;
  end = (const guint8 *) data + len;
  while (p + 8 <= end && memcmp (p, "data", 4) != 0) {
    guint32 sz;

    memcpy (&sz, p + 4, 4);
    p += 8 + GUINT32_FROM_LE (sz);
  }
  if (p + 8 > end)
    return NULL;
  {
    guint32 sz;

    memcpy (&sz, p + 4, 4);
    sz = MIN (GUINT32_FROM_LE (sz), (guint32) (end - p - 8));
    *n = sz / 2;
    out = g_new (float, MAX (*n, 1));
    for (guint i = 0; i < *n; i++) {
      gint16 s;

      memcpy (&s, p + 8 + 2 * i, 2);
      out[i] = GINT16_FROM_LE (s) / 32768.0f;
    }
  }
  return out;
}

static float *
read_face_csv (const char *path, guint *T)
{
  g_autofree gchar *data = NULL;
  gchar **lines;
  GArray *pts = g_array_new (FALSE, FALSE, sizeof (float));

  if (!g_file_get_contents (path, &data, NULL, NULL))
    return NULL;
  lines = g_strsplit (data, "\n", -1);
  *T = 0;
  for (guint l = 1; lines[l] != NULL; l++) {
    gchar **f;

    if (*lines[l] == '\0')
      continue;
    f = g_strsplit (lines[l], ",", -1);
    if (g_strv_length (f) == 6 + 2 * NP) {
      for (guint i = 0; i < 2 * NP; i++) {
        float v = (float) g_ascii_strtod (f[6 + i], NULL);

        g_array_append_val (pts, v);
      }
      (*T)++;
    }
    g_strfreev (f);
  }
  g_strfreev (lines);
  return (float *) g_array_free (pts, FALSE);
}

static guint feature_kinds = VP_FEATURE_DEFAULT;

static float *
compute_features (const float *pcm, guint n, guint rate, guint *T, guint *V, gchar **kinds)
{
  VpFeaturesConfig cfg;
  g_autoptr (GError) error = NULL;
  VpFeatures *f;
  GArray *out;
  guint64 idx;

  vp_features_config_init (&cfg);
  cfg.sample_rate = rate;
  cfg.fps_n = FPS_N;
  cfg.fps_d = FPS_D;
  cfg.kinds = feature_kinds;
  f = vp_features_new (&cfg, &error);
  if (f == NULL) {
    fprintf (stderr, "vp-eval: %s\n", error->message);
    exit (1);
  }
  *V = vp_features_n_dims (f);
  if (kinds) {
    g_free (*kinds);
    *kinds = vp_feature_kinds_to_string (vp_features_get_config (f)->kinds);
  }
  out = g_array_new (FALSE, FALSE, sizeof (float));
  vp_features_push (f, pcm, n);
  vp_features_flush (f);
  {
    g_autofree float *frame = g_new (float, *V);

    while (vp_features_pull (f, frame, &idx))
      g_array_append_vals (out, frame, *V);
  }
  *T = out->len / *V;
  vp_features_free (f);
  return (float *) g_array_free (out, FALSE);
}

static GPtrArray *
load_corpus (const char *dir, gchar **kinds)
{
  g_autofree gchar *tsv_path = g_build_filename (dir, "corpus.tsv", NULL);
  g_autofree gchar *tsv = NULL;
  gchar **lines;
  GPtrArray *utts = g_ptr_array_new ();

  if (!g_file_get_contents (tsv_path, &tsv, NULL, NULL)) {
    fprintf (stderr, "vp-eval: no corpus at %s (run vp-corpus -o %s)\n", tsv_path, dir);
    exit (1);
  }
  lines = g_strsplit (tsv, "\n", -1);
  for (guint l = 1; lines[l] != NULL; l++) {
    gchar **f = g_strsplit (lines[l], "\t", -1);

    if (g_strv_length (f) >= 4) {
      Utt *u = g_new0 (Utt, 1);
      g_autofree gchar *base = g_build_filename (dir, f[0], NULL);
      g_autofree gchar *wav = g_strconcat (base, ".wav", NULL);
      g_autofree gchar *csv = g_strconcat (base, ".csv", NULL);
      g_autofree float *pcm = NULL;
      guint n = 0, rate = 0, Tf = 0, Ta = 0;

      u->id = g_strdup (f[0]);
      u->split = g_strdup (f[3]);
      pcm = read_wav (wav, &n, &rate);
      u->points = read_face_csv (csv, &Tf);
      if (pcm == NULL || u->points == NULL) {
        fprintf (stderr, "vp-eval: cannot read %s\n", base);
        exit (1);
      }
      u->voice = compute_features (pcm, n, rate, &Ta, &u->V, kinds);
      u->T = MIN (Tf, Ta);
      u->raw = g_memdup2 (u->voice, sizeof (float) * (gsize) Ta * u->V);
      u->Vraw = u->V;
      g_ptr_array_add (utts, u);
    }
    g_strfreev (f);
  }
  g_strfreev (lines);
  return utts;
}

static void oracle_states (const VpPuppet *pp, const Utt *u, guint32 *states);

/* ---- experiment knobs (diagnosis, docs/results.md) ------------------------- */

/* Appends regression deltas over ±w frames (HTK formula) to every frame. */
static void
add_deltas (Utt *u, guint w)
{
  guint V = u->V, T = u->T;
  float *out = g_new0 (float, (gsize) T * 2 * V);
  double norm = 0;

  for (guint k = 1; k <= w; k++)
    norm += 2.0 * k * k;
  for (guint t = 0; t < T; t++) {
    memcpy (out + (gsize) t * 2 * V, u->voice + (gsize) t * V, sizeof (float) * V);
    for (guint i = 0; i < V; i++) {
      double d = 0;

      for (guint k = 1; k <= w; k++) {
        guint a = MIN (t + k, T - 1), b = t >= k ? t - k : 0;

        d += k * (u->voice[(gsize) a * V + i] - u->voice[(gsize) b * V + i]);
      }
      out[(gsize) t * 2 * V + V + i] = (float) (d / norm);
    }
  }
  g_free (u->voice);
  u->voice = out;
  u->V = 2 * V;
}

/* Experiment: splice the z-scored frames at the given offsets and reduce
 * them by LDA on the puppet's oracle state paths of the training data to
 * out_dim dimensions; replaces every utterance's voice. */
static void
splice_row (const VpPuppet *pp, const Utt *u, guint t, const gint *off, guint m, double *row)
{
  guint V = u->V;

  for (guint k = 0; k < m; k++) {
    gint tt = CLAMP ((gint) t + off[k], 0, (gint) u->T - 1);

    for (guint d = 0; d < V; d++)
      row[k * V + d] = (u->voice[(gsize) tt * V + d] - pp->voice_mean[d]) / pp->voice_std[d];
  }
}

static double *
context_lda (const VpPuppet *pp, GPtrArray *utts, const gint *off, guint m, guint out_dim,
             double reg)
{
  guint V = ((Utt *) utts->pdata[0])->V, D = m * V, K = pp->parts[0].hmm->n_states;
  GArray *X = g_array_new (FALSE, FALSE, sizeof (double));
  GArray *G = g_array_new (FALSE, FALSE, sizeof (double));
  g_autofree double *row = g_new (double, D);
  g_autofree double *grow = g_new0 (double, K);
  double *proj = g_new (double, (gsize) out_dim * D);
  g_autoptr (GError) error = NULL;

  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];
    g_autofree guint32 *orc = NULL;

    if (strcmp (u->split, "train") != 0)
      continue;
    orc = g_new (guint32, (gsize) u->T * pp->n_parts);
    oracle_states (pp, u, orc);
    for (guint t = 0; t < u->T; t++) {
      splice_row (pp, u, t, off, m, row);
      g_array_append_vals (X, row, D);
      grow[orc[(gsize) t * pp->n_parts]] = 1.0;
      g_array_append_vals (G, grow, K);
      grow[orc[(gsize) t * pp->n_parts]] = 0.0;
    }
  }
  if (!vp_remap_fit_lda ((double *) G->data, G->len / K, K, (double *) X->data, D, out_dim, reg,
          proj, &error)) {
    fprintf (stderr, "vp-eval: %s\n", error->message);
    exit (1);
  }
  g_array_unref (X);
  g_array_unref (G);
  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];
    float *nv = g_new (float, (gsize) u->T * out_dim);

    for (guint t = 0; t < u->T; t++) {
      splice_row (pp, u, t, off, m, row);
      for (guint r = 0; r < out_dim; r++) {
        double acc = 0;

        for (guint d = 0; d < D; d++)
          acc += proj[(gsize) r * D + d] * row[d];
        nv[(gsize) t * out_dim + r] = (float) acc;
      }
    }
    g_free (u->voice);
    u->voice = nv;
    u->V = out_dim;
  }
  return proj;
}

/* Stores the context front end in the puppet's voice config, so that the
 * analyzer (and a saved puppet) reads raw features (vp-analyzer.h). */
static void
attach_context (VpPuppet *pp, const gint *off, guint m, const double *mean, const double *std,
                guint Vin, const double *proj)
{
  GVariantDict d;
  g_autofree gint32 *o = g_new (gint32, m);

  for (guint k = 0; k < m; k++)
    o[k] = off[k];
  g_variant_dict_init (&d, pp->voice_config);
  g_variant_dict_insert_value (&d, "context-offsets",
      g_variant_new_fixed_array (G_VARIANT_TYPE_INT32, o, m, sizeof (gint32)));
  g_variant_dict_insert_value (&d, "context-mean",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, mean, Vin, sizeof (double)));
  g_variant_dict_insert_value (&d, "context-std",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, std, Vin, sizeof (double)));
  g_variant_dict_insert_value (&d, "context-projection",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, proj, (gsize) pp->voice_dims * m * Vin,
          sizeof (double)));
  g_clear_pointer (&pp->voice_config, g_variant_unref);
  pp->voice_config = g_variant_ref_sink (g_variant_dict_end (&d));
}

/* Replaces the voice Gaussians' covariances: shrink towards their diagonal
 * by lambda (1 = diagonal). */
static void
shrink_voice (VpPuppet *pp, double lambda)
{
  for (guint p = 0; p < pp->n_parts; p++)
    for (guint j = 0; j < pp->parts[p].hmm->n_states; j++) {
      VpGaussian *g = &pp->parts[p].voice[j];

      for (guint a = 0; a < g->dim; a++)
        for (guint b = 0; b < g->dim; b++)
          if (a != b)
            g->cov[a * g->dim + b] *= 1.0 - lambda;
      g_assert (vp_gaussian_prepare (g, NULL));
    }
}

/* ---- metrics -------------------------------------------------------------- */

typedef struct {
  double num, den, sq;    /* Σ‖x−y‖², Σ‖x+y‖², Σ squared error */
  guint64 n;              /* frames */
  GArray *gap_true, *gap_pred;
} Score;

static void
score_init (Score *s)
{
  memset (s, 0, sizeof (*s));
  s->gap_true = g_array_new (FALSE, FALSE, sizeof (double));
  s->gap_pred = g_array_new (FALSE, FALSE, sizeof (double));
}

/* --motion with --train-landmarks: the truth's and the prediction's
 * deviations are taken from their own training mean faces (the true one and
 * the tracked one), i.e. the motion that retargeting transfers; the
 * tracker's constant placement offset then drops out. NULL: both from mean. */
static double *motion_truth_mean, *motion_pred_mean;

static void
score_add (Score *s, const float *truth, const float *pred, guint T, const double *mean)
{
  const double *mt = motion_truth_mean != NULL ? motion_truth_mean : mean;
  const double *mp = motion_pred_mean != NULL ? motion_pred_mean : mean;

  for (guint t = 0; t < T; t++) {
    const float *a = truth + (gsize) t * 2 * NP, *b = pred + (gsize) t * 2 * NP;
    double gt = a[2 * 66 + 1] - a[2 * 62 + 1], gp = b[2 * 66 + 1] - b[2 * 62 + 1];

    for (guint i = 0; i < 2 * NP; i++) {
      double x = a[i] - mt[i], y = b[i] - mp[i];

      s->num += (x - y) * (x - y);
      s->den += (x + y) * (x + y);
      s->sq += (x - y) * (x - y);
    }
    g_array_append_val (s->gap_true, gt);
    g_array_append_val (s->gap_pred, gp);
  }
  s->n += T;
}

static double
correlation (GArray *a, GArray *b)
{
  double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
  guint n = a->len;

  for (guint i = 0; i < n; i++) {
    ma += g_array_index (a, double, i);
    mb += g_array_index (b, double, i);
  }
  ma /= n;
  mb /= n;
  for (guint i = 0; i < n; i++) {
    double x = g_array_index (a, double, i) - ma, y = g_array_index (b, double, i) - mb;

    sab += x * y;
    saa += x * x;
    sbb += y * y;
  }
  return saa > 0 && sbb > 0 ? sab / sqrt (saa * sbb) : 0.0;
}

typedef struct {
  double err, rmse, r;
} Result;

static Result
score_result (Score *s)
{
  Result r;

  r.err = s->den > 0 ? s->num / s->den : 1.0;
  r.rmse = s->n > 0 ? sqrt (s->sq / ((double) s->n * NP)) : 0.0;   /* per point (x,y) */
  r.r = correlation (s->gap_true, s->gap_pred);
  g_array_unref (s->gap_true);
  g_array_unref (s->gap_pred);
  return r;
}

/* ---- predictors ------------------------------------------------------------ */

/* Progress on stderr: one line, rewritten in place on a terminal. */
static gboolean
show_progress (const VpTrainProgress *p, gpointer user_data)
{
  const char *label = user_data;
  gboolean tty = isatty (fileno (stderr));

  if (!tty && strcmp (p->stage, "done") != 0 && p->iteration % 10 != 0)
    return TRUE;
  fprintf (stderr, "%straining %s: %s, part %u/%u, iteration %u/%u, %u states, log posterior %.1f%s",
      tty ? "\r" : "", label, p->stage, p->part + 1, p->n_parts, p->iteration, p->max_iterations,
      p->n_states, p->log_posterior, tty ? "   " : "\n");
  if (tty && strcmp (p->stage, "done") == 0)
    fprintf (stderr, "\n");
  return TRUE;
}

/* The trainer's spliced-context front end (VpTrainConfig.context_*):
 * train_ctx_n < 0 leaves the trainer's default. */
static gint train_ctx_off[VP_TRAIN_MAX_CONTEXT];
static gint train_ctx_n = -1;
static gint train_ctx_dims = 0;
static double train_ctx_reg = -1;   /* < 0: the trainer's default */
static double train_z = 0;          /* 0: the trainer's default */
static double train_voice_loading = -1;
static gboolean train_split = FALSE;
static gboolean train_anneal = FALSE;
/* --context experiment: u->voice holds the features projected here */
static gboolean voice_projected = FALSE;
static gboolean no_guide = FALSE;
static gint pca_components = 0;
static double pca_variance = 0, pca_voice_share = -1;
static gint net_hidden = 0, net_epochs = 0, net_n_off = -1, net_off[VP_TRAIN_MAX_NETWORK_CONTEXT];
static double guide_weight = -1.0;   /* < 0: the puppet's */

static VpPuppet *
train (GPtrArray *utts, VpTrainPrior prior, guint states, guint32 seed, guint iters,
       const gchar *kinds, double *secs)
{
  VpTrainConfig cfg;
  g_autoptr (GError) error = NULL;
  g_autoptr (VpTrain) tr = NULL;
  VpPuppet *pp;
  gint64 t0 = g_get_monotonic_time ();

  vp_train_config_init (&cfg);
  cfg.fps_n = FPS_N;
  cfg.fps_d = FPS_D;
  cfg.layout = "ibug68";
  cfg.n_points = NP;
  cfg.voice_dims = ((Utt *) utts->pdata[0])->V;
  cfg.voice_kinds = kinds;
  if (states > 0)
    cfg.n_states = states;
  if (train_z > 0)
    cfg.z = train_z;
  cfg.split = cfg.split || train_split;
  if (train_voice_loading >= 0)
    cfg.voice_loading = train_voice_loading;
  cfg.anneal = cfg.anneal || train_anneal;
  cfg.prior = prior;
  cfg.seed = seed;
  if (pca_components > 0)
    cfg.pca_components = (guint) pca_components;
  if (pca_variance > 0)
    cfg.pca_variance = pca_variance;
  if (pca_voice_share >= 0)
    cfg.pca_voice_share = pca_voice_share;
  if (net_hidden > 0)
    cfg.network_hidden = (guint) net_hidden;
  if (net_epochs > 0)
    cfg.network_epochs = (guint) net_epochs;
  if (net_n_off > 0) {
    cfg.n_network = (guint) net_n_off;
    memcpy (cfg.network_offsets, net_off, sizeof (gint) * (gsize) net_n_off);
  }
  if (prior == VP_TRAIN_PRIOR_ML || no_guide)
    cfg.network_hidden = 0;   /* the conventional row is the paper's model */
  cfg.max_iterations = iters;
  if (train_ctx_n >= 0) {
    cfg.n_context = (guint) train_ctx_n;
    memcpy (cfg.context_offsets, train_ctx_off, sizeof (gint) * (gsize) train_ctx_n);
  }
  if (train_ctx_dims > 0)
    cfg.context_dims = (guint) train_ctx_dims;
  if (train_ctx_reg >= 0)
    cfg.context_reg = train_ctx_reg;
  tr = vp_train_new (&cfg, &error);
  for (guint i = 0; tr && i < utts->len; i++) {
    Utt *u = utts->pdata[i];

    if (strcmp (u->split, "train") == 0
        && !vp_train_add_sequence (tr, u->points, NULL, u->voice, u->T, &error))
      break;
  }
  pp = tr && error == NULL ? vp_train_run (tr, show_progress,
      (gpointer) (prior == VP_TRAIN_PRIOR_ML ? "conventional HMM" : "entropic puppet"), &error) : NULL;
  if (pp == NULL) {
    fprintf (stderr, "vp-eval: training failed: %s\n", error ? error->message : "?");
    exit (1);
  }
  *secs = (g_get_monotonic_time () - t0) / 1e6;
  return pp;
}

/* Coefficients of one part from landmarks: c = basis · (p_part − mean_part). */
static void
project (const VpPuppet *pp, guint part, const float *points, double *c)
{
  const VpPuppetPart *pt = &pp->parts[part];

  for (guint k = 0; k < pt->n_pc; k++) {
    double s = 0;

    for (guint i = 0; i < pt->n_points; i++) {
      guint id = pt->points[i];

      s += pt->basis[k * 2 * pt->n_points + 2 * i] * (points[2 * id] - pp->mean_face[2 * id]);
      s += pt->basis[k * 2 * pt->n_points + 2 * i + 1]
          * (points[2 * id + 1] - pp->mean_face[2 * id + 1]);
    }
    c[k] = s;
  }
  for (guint k = pt->n_pc; k < vp_puppet_part_dim (pt); k++)
    c[k] = 0;
}

/* Synthesises points for a given global state path (posteriors optional). */
static float *
synthesise (const VpPuppet *pp, const guint32 *states, const float *post, guint T)
{
  VpSynthesizerConfig cfg = { FPS_N, FPS_D, FPS_N, FPS_D, VP_DECODER_WHOLE, post != NULL, 1.0 };
  g_autoptr (GError) error = NULL;
  VpSynthesizer *sy = vp_synthesizer_new (pp, &cfg, &error);
  float *out = g_new (float, (gsize) T * 2 * NP);
  guint n = 0, K = vp_puppet_total_states (pp);
  VpSynthFrame fr;

  g_assert (sy != NULL);
  for (guint t = 0; t < T; t++)
    vp_synthesizer_push (sy, states + (gsize) t * pp->n_parts, post ? post + (gsize) t * K : NULL,
        NULL);
  vp_synthesizer_finish (sy, NULL);
  while (n < T && vp_synthesizer_pop (sy, &fr, out + (gsize) n * 2 * NP))
    n++;
  g_assert (n == T);
  vp_synthesizer_free (sy);
  return out;
}

/* Mouth shapes (Rhubarb's A–H, docs/exports.md) of T frames of points,
 * measured as vp_mouth_cues_from_faces does. */
static void
frame_shapes (const VpPuppet *pp, const float *pts, guint T, VpMouthShape *out)
{
  VpCueRules r;
  double rest = vp_puppet_mouth_rest_opening (pp);

  vp_cue_rules_init (&r);
  for (guint t = 0; t < T; t++) {
    VpMouthMeasure m;

    if (!vp_mouth_measure (pp->point_ids, pp->n_points, pts + (gsize) t * 2 * pp->n_points,
            pp->mean_face, &m)) {
      out[t] = '?';
      continue;
    }
    m.opening -= rest;
    out[t] = vp_mouth_shape_classify (&m, &r);
  }
}

/* --cues: how often the mouth shape of each frame agrees with the true
 * face's: [split][0 states' shapes along Viterbi, 1 guided posterior-weighted
 * face, 2 guided Viterbi face (export's default), 3 frames with a true shape] */
static gboolean opt_cues = FALSE;
static gboolean opt_motion = FALSE;
static guint64 cue_hits[2][4];

/* Posterior-weighted synthesis guided by the puppet's voice network
 * (guide: T × guide dims from the analyzer; weight < 0: the puppet's). */
static float *
synthesise_guided (const VpPuppet *pp, const guint32 *states, const float *post, guint T,
    const float *guide, double weight)
{
  VpSynthesizerConfig cfg = { FPS_N, FPS_D, FPS_N, FPS_D, VP_DECODER_WHOLE, post != NULL, 1.0 };
  g_autoptr (GError) error = NULL;
  VpSynthesizer *sy = vp_synthesizer_new (pp, &cfg, &error);
  float *out = g_new (float, (gsize) T * 2 * NP);
  guint n = 0, K = vp_puppet_total_states (pp), G;
  g_autofree double *prec = NULL;
  VpSynthFrame fr;

  g_assert (sy != NULL);
  G = vp_synthesizer_guide_dims (sy);
  prec = g_new (double, G);
  if (!vp_puppet_guide_precision (pp, weight, prec))
    g_error ("the puppet has no voice network");
  vp_synthesizer_set_guide (sy, prec);
  for (guint t = 0; t < T; t++)
    if (!vp_synthesizer_push_guided (sy, states + (gsize) t * pp->n_parts,
            post ? post + (gsize) t * K : NULL, guide + (gsize) t * G, &error))
      g_error ("%s", error->message);
  if (!vp_synthesizer_finish (sy, &error))
    g_error ("%s", error->message);
  while (n < T && vp_synthesizer_pop (sy, &fr, out + (gsize) n * 2 * NP))
    n++;
  g_assert (n == T);
  vp_synthesizer_free (sy);
  return out;
}

typedef struct {
  double path_entropy;
  double truth_nll;   /* −Σ ln P(true states | voice): the decoder's log-score */
  guint64 frames;
  double code_bits, zlib_bits;
} PathStats;

/* Voice → states with the puppet's analyzer (whole utterance). */
static double emission_scale = 0.0;   /* 0: the puppet's */

/* guide: T × guide dims of the voice network (may be NULL). truth (may be
 * NULL): the oracle states, whose log-score under the decoder's posterior
 * over paths is added to ps->truth_nll. */
static void
decode_voice (const VpPuppet *pp, const Utt *u, guint32 *states, float *post, float *guide,
    PathStats *ps, const guint32 *truth)
{
  VpAnalyzer *an = vp_analyzer_new (pp, VP_DECODER_WHOLE, TRUE, 0);
  VpFbStats st;
  guint n = 0, nf;
  /* with the --context experiment's front end the analyzer reads the raw
   * features; with the trainer's it reads what the trainer was given */
  gboolean raw = voice_projected
      && (vp_analyzer_context_lookahead (an) > 0 || vp_analyzer_input_dims (an) != u->V);

  g_assert (vp_analyzer_input_dims (an) == (raw ? u->Vraw : u->V));
  if (emission_scale > 0)
    vp_analyzer_set_emission_scale (an, emission_scale);
  if (truth != NULL)
    vp_analyzer_keep_emissions (an);
  for (guint t = 0; t < u->T; t++)
    vp_analyzer_push (an, raw ? u->raw + (gsize) t * u->Vraw : u->voice + (gsize) t * u->V);
  vp_analyzer_finish (an);
  while (vp_analyzer_pop_guided (an, states + (gsize) n * pp->n_parts,
          post + (gsize) n * vp_puppet_total_states (pp),
          guide != NULL ? guide + (gsize) n * vp_analyzer_guide_dims (an) : NULL))
    n++;
  g_assert (n == u->T);
  if (vp_analyzer_get_stats (an, &nf, &st)) {
    ps->path_entropy += st.path_entropy;
    ps->frames += nf;
    if (truth != NULL)
      ps->truth_nll -= vp_analyzer_path_logprob (an, truth, u->T);
  }
  /* coding cost of part 0's track: model code length and zlib */
  {
    const VpHmm *h = pp->parts[0].hmm;
    guint8 *bytes = g_new (guint8, u->T);
    uLongf zlen = compressBound (u->T);
    guint8 *z = g_new (guint8, zlen);

    for (guint t = 0; t < u->T; t++) {
      guint s = states[(gsize) t * pp->n_parts];
      double p = t == 0 ? h->pi[s] : vp_hmm_transition (h, states[(gsize) (t - 1) * pp->n_parts], s);

      ps->code_bits += p > 0 ? -log2 (p) : 64;
      bytes[t] = (guint8) s;
    }
    compress2 (z, &zlen, bytes, u->T, 9);
    ps->zlib_bits += 8.0 * zlen;
    g_free (bytes);
    g_free (z);
  }
  vp_analyzer_free (an);
}

/* Oracle: Viterbi of the facial HMM on the true face ([c, Δc]). */
static void
oracle_states (const VpPuppet *pp, const Utt *u, guint32 *states)
{
  guint off = 0;

  for (guint p = 0; p < pp->n_parts; p++) {
    const VpPuppetPart *pt = &pp->parts[p];
    guint d = vp_puppet_part_dim (pt), K = pt->hmm->n_states;
    g_autofree double *x = g_new (double, (gsize) u->T * 2 * d);
    g_autofree double *logb = g_new (double, (gsize) u->T * K);
    g_autofree guint *path = g_new (guint, u->T);

    for (guint t = 0; t < u->T; t++)
      project (pp, p, u->points + (gsize) t * 2 * NP, x + (gsize) t * 2 * d);
    for (guint t = 0; t < u->T; t++)
      for (guint k = 0; k < d; k++) {
        guint tp = t > 0 ? t - 1 : 0, tn = t > 0 ? t : MIN (1, u->T - 1);

        x[(gsize) t * 2 * d + d + k] = x[(gsize) tn * 2 * d + k] - x[(gsize) tp * 2 * d + k];
      }
    vp_gaussian_logpdf_frames (pt->face, K, x, u->T, logb);
    vp_hmm_viterbi (pt->hmm, logb, u->T, path);
    for (guint t = 0; t < u->T; t++)
      states[(gsize) t * pp->n_parts + p] = off + path[t];
    off += K;
  }
}

/* fopen or exit with the reason (an experiment tool: no partial recovery). */
static FILE *
open_or_die (const char *path, const char *mode)
{
  FILE *f = fopen (path, mode);

  if (f == NULL) {
    fprintf (stderr, "vp-eval: cannot write %s: %s\n", path, g_strerror (errno));
    exit (1);
  }
  return f;
}

/* --dump: per utterance <id>.raw (T × Vraw float32), <id>.states (oracle
 * and voice-decoded state of part 0, one line per frame), <id>.post (T × K
 * float32 voice posteriors); hmm.txt: K, π, dense A of part 0; index.tsv. */
static void
dump_utterances (const VpPuppet *pp, GPtrArray *utts, const char *dir)
{
  const VpHmm *h = pp->parts[0].hmm;
  guint K = vp_puppet_total_states (pp);
  g_autofree gchar *hp = g_build_filename (dir, "hmm.txt", NULL);
  g_autofree gchar *ip = g_build_filename (dir, "index.tsv", NULL);
  FILE *f, *idx;

  g_mkdir_with_parents (dir, 0755);
  f = open_or_die (hp, "w");
  fprintf (f, "%u\n", h->n_states);
  for (guint i = 0; i < h->n_states; i++)
    fprintf (f, "%.17g%c", h->pi[i], i + 1 < h->n_states ? ' ' : '\n');
  for (guint i = 0; i < h->n_states; i++)
    for (guint j = 0; j < h->n_states; j++)
      fprintf (f, "%.17g%c", vp_hmm_transition (h, i, j), j + 1 < h->n_states ? ' ' : '\n');
  fclose (f);
  idx = open_or_die (ip, "w");
  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];
    g_autofree guint32 *orc = g_new (guint32, (gsize) u->T * pp->n_parts);
    g_autofree guint32 *st = g_new (guint32, (gsize) u->T * pp->n_parts);
    g_autofree float *post = g_new (float, (gsize) u->T * K);
    g_autofree gchar *base = g_build_filename (dir, u->id, NULL);
    g_autofree gchar *rp = g_strconcat (base, ".raw", NULL);
    g_autofree gchar *sp = g_strconcat (base, ".states", NULL);
    g_autofree gchar *pp_ = g_strconcat (base, ".post", NULL);
    PathStats dummy = { 0, };

    oracle_states (pp, u, orc);
    decode_voice (pp, u, st, post, NULL, &dummy, NULL);
    f = open_or_die (rp, "wb");
    fwrite (u->raw, sizeof (float), (gsize) u->T * u->Vraw, f);
    fclose (f);
    f = open_or_die (pp_, "wb");
    fwrite (post, sizeof (float), (gsize) u->T * K, f);
    fclose (f);
    f = open_or_die (sp, "w");
    for (guint t = 0; t < u->T; t++)
      fprintf (f, "%u %u\n", orc[(gsize) t * pp->n_parts], st[(gsize) t * pp->n_parts]);
    fclose (f);
    fprintf (idx, "%s\t%s\t%u\t%u\t%u\n", u->id, u->split, u->T, u->Vraw, K);
  }
  fclose (idx);
}

/* Diagnosis (part 0): how well the voice finds the facial state the true
 * face is in. Frame-wise argmax of the voice emissions, and the voice
 * Viterbi path, against the oracle path; and the joint log-likelihood
 * ln p(voice, path) of both paths (if the oracle path scores lower than
 * the decoded one, the voice model, not the search, is what fails). */
static void
diagnose (const VpPuppet *pp, GPtrArray *utts, const char *split, const char *label)
{
  const VpPuppetPart *pt = &pp->parts[0];
  guint K = pt->hmm->n_states;
  guint64 n = 0, hit_frame = 0, hit_vit = 0;
  double ll_or = 0, ll_vit = 0;

  g_autoptr (GVariant) ctx_off = pp->voice_config != NULL
      ? g_variant_lookup_value (pp->voice_config, "context-offsets", NULL) : NULL;

  if (!voice_projected && ctx_off != NULL) {
    fprintf (stderr, "diagnose %s %s: skipped (the trainer's context front end; use "
        "--train-context=)\n", split, label);
    return;
  }

  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];
    g_autofree guint32 *orc = NULL;
    g_autofree double *z = NULL, *logb = NULL, *scratch = NULL;
    g_autofree guint *path = NULL;

    if (strcmp (u->split, split) != 0)
      continue;
    orc = g_new (guint32, (gsize) u->T * pp->n_parts);
    oracle_states (pp, u, orc);
    z = g_new (double, u->V);
    scratch = g_new (double, u->V);
    logb = g_new (double, (gsize) u->T * K);
    path = g_new (guint, u->T);
    for (guint t = 0; t < u->T; t++) {
      guint best = 0;

      for (guint k = 0; k < u->V; k++)
        z[k] = (u->voice[(gsize) t * u->V + k] - pp->voice_mean[k]) / pp->voice_std[k];
      for (guint j = 0; j < K; j++) {
        logb[(gsize) t * K + j] = (emission_scale > 0 ? emission_scale : 1.0)
            * vp_gaussian_logpdf (&pt->voice[j], z, scratch);
        if (logb[(gsize) t * K + j] > logb[(gsize) t * K + best])
          best = j;
      }
      hit_frame += best == orc[(gsize) t * pp->n_parts];
    }
    vp_hmm_viterbi (pt->hmm, logb, u->T, path);
    for (guint t = 0; t < u->T; t++) {
      guint o = orc[(gsize) t * pp->n_parts];

      hit_vit += path[t] == o;
      ll_or += logb[(gsize) t * K + o] + log (MAX (1e-300, t == 0 ? pt->hmm->pi[o]
              : vp_hmm_transition (pt->hmm, orc[(gsize) (t - 1) * pp->n_parts], o)));
      ll_vit += logb[(gsize) t * K + path[t]] + log (MAX (1e-300, t == 0 ? pt->hmm->pi[path[t]]
              : vp_hmm_transition (pt->hmm, path[t - 1], path[t])));
    }
    n += u->T;
  }
  fprintf (stderr, "diagnose %s %s: %u states, frame-wise voice argmax = oracle %.1f %%, "
      "voice Viterbi = oracle %.1f %%, ln p(voice, path)/frame oracle %.2f vs Viterbi %.2f\n",
      label, split, K, 100.0 * hit_frame / MAX (n, 1), 100.0 * hit_vit / MAX (n, 1),
      ll_or / MAX (n, 1), ll_vit / MAX (n, 1));
}

/* Ridge regression from a ±CTX audio window (z-scored with the puppet's
 * normalisation) to the displacement from the mean face. */
typedef struct {
  guint in;       /* (2 CTX + 1) V + 1 */
  double *W;      /* in × 2NP */
  double *mean, *std;   /* V: z-score of the training features */
} Ridge;

/* Raw frames t−ctx … t+ctx (clamped to the utterance), z-scored with the
 * ridge's statistics, into x; returns the count, (2 ctx + 1) V. */
static guint
splice_z (const Ridge *r, const Utt *u, guint t, gint ctx, double *x)
{
  guint V = u->Vraw, c = 0;

  for (gint o = -ctx; o <= ctx; o++) {
    gint tt = CLAMP ((gint) t + o, 0, (gint) u->T - 1);

    for (guint i = 0; i < V; i++)
      x[c++] = (u->raw[(gsize) tt * V + i] - r->mean[i]) / r->std[i];
  }
  return c;
}

static void
ridge_row (const Ridge *r, const Utt *u, guint t, double *row)
{
  row[splice_z (r, u, t, CTX, row)] = 1.0;
}

static Ridge
ridge_train (const VpPuppet *pp, GPtrArray *utts, double lambda)
{
  guint V = ((Utt *) utts->pdata[0])->Vraw;
  Ridge r = { (2 * CTX + 1) * V + 1, NULL, g_new0 (double, V), g_new0 (double, V) };
  g_autofree double *XtX = g_new0 (double, (gsize) r.in * r.in);
  g_autofree double *row = g_new (double, r.in);
  guint64 n = 0;

  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];

    if (strcmp (u->split, "train") != 0)
      continue;
    for (guint t = 0; t < u->T; t++, n++)
      for (guint k = 0; k < V; k++) {
        r.mean[k] += u->raw[(gsize) t * V + k];
        r.std[k] += (double) u->raw[(gsize) t * V + k] * u->raw[(gsize) t * V + k];
      }
  }
  for (guint k = 0; k < V; k++) {
    r.mean[k] /= MAX (n, 1);
    r.std[k] = sqrt (MAX (r.std[k] / MAX (n, 1) - r.mean[k] * r.mean[k], 0.0));
    if (!(r.std[k] > 1e-9))
      r.std[k] = 1.0;
  }
  r.W = g_new0 (double, (gsize) r.in * 2 * NP);
  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];

    if (strcmp (u->split, "train") != 0)
      continue;
    for (guint t = 0; t < u->T; t++) {
      ridge_row (&r, u, t, row);
      for (guint a = 0; a < r.in; a++) {
        for (guint b = 0; b < r.in; b++)
          XtX[(gsize) a * r.in + b] += row[a] * row[b];
        for (guint k = 0; k < 2 * NP; k++)
          r.W[(gsize) a * 2 * NP + k] += row[a] * (u->points[(gsize) t * 2 * NP + k] - pp->mean_face[k]);
      }
    }
  }
  for (guint a = 0; a + 1 < r.in; a++)   /* the bias is not penalised */
    XtX[(gsize) a * r.in + a] += lambda;
  XtX[(gsize) (r.in - 1) * r.in + r.in - 1] += 1e-9;
  LAPACKE_dposv (LAPACK_ROW_MAJOR, 'L', (lapack_int) r.in, 2 * NP, XtX, (lapack_int) r.in, r.W,
      2 * NP);
  return r;
}

static float *
ridge_predict (const Ridge *r, const VpPuppet *pp, const Utt *u)
{
  float *out = g_new (float, (gsize) u->T * 2 * NP);
  g_autofree double *row = g_new (double, r->in);

  for (guint t = 0; t < u->T; t++) {
    ridge_row (r, u, t, row);
    for (guint k = 0; k < 2 * NP; k++) {
      double s = pp->mean_face[k];

      for (guint a = 0; a < r->in; a++)
        s += row[a] * r->W[(gsize) a * 2 * NP + k];
      out[(gsize) t * 2 * NP + k] = (float) s;
    }
  }
  return out;
}

/* ---- --network: a nonlinear regression from voice frames t−8…t+8 --------- */

#define NET_CTX 8

typedef struct {
  const Ridge *z;        /* the ridge's z-score of the raw features */
  GPtrArray *utts;
  const guint *utt_of, *t_of;
} NetRows;

static void
net_rows (guint64 r, gpointer user_data, double *x)
{
  const NetRows *nr = user_data;

  splice_z (nr->z, nr->utts->pdata[nr->utt_of[r]], nr->t_of[r], NET_CTX, x);
}

typedef struct {
  VpMlp *mlp;
  double scale;   /* targets: (points − mean face) / scale */
} Net;

/* The network of docs/results.md log item 16 (128 ReLU units, dropout 0.3,
 * Adam, 30 epochs), trained on the training utterances' landmarks. */
static Net
net_train (const Ridge *z, const VpPuppet *pp, GPtrArray *utts, guint32 seed)
{
  GArray *uo = g_array_new (FALSE, FALSE, sizeof (guint)), *to = g_array_new (FALSE, FALSE, sizeof (guint));
  GArray *y = g_array_new (FALSE, FALSE, sizeof (double));
  VpMlpConfig mc;
  Net net = { NULL, 0 };
  NetRows nr;
  double ss = 0;
  g_autoptr (GError) error = NULL;

  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];

    if (strcmp (u->split, "train") != 0)
      continue;
    for (guint t = 0; t < u->T; t++) {
      g_array_append_val (uo, i);
      g_array_append_val (to, t);
      for (guint k = 0; k < 2 * NP; k++) {
        double v = u->points[(gsize) t * 2 * NP + k] - pp->mean_face[k];

        g_array_append_val (y, v);
        ss += v * v;
      }
    }
  }
  net.scale = sqrt (ss / MAX (y->len, 1));
  for (guint i = 0; i < y->len; i++)
    g_array_index (y, double, i) /= net.scale;
  nr = (NetRows) { z, utts, (const guint *) uo->data, (const guint *) to->data };
  vp_mlp_config_init (&mc);
  mc.seed = seed;
  net.mlp = vp_mlp_train (&mc, (2 * NET_CTX + 1) * ((Utt *) utts->pdata[0])->Vraw, 2 * NP, uo->len,
      net_rows, &nr, (const double *) y->data, &error);
  if (net.mlp == NULL) {
    fprintf (stderr, "vp-eval: the voice network: %s\n", error->message);
    exit (1);
  }
  g_array_unref (uo);
  g_array_unref (to);
  g_array_unref (y);
  return net;
}

static float *
net_predict (const Net *net, const Ridge *z, const VpPuppet *pp, const Utt *u)
{
  guint D = net->mlp->n_in;
  float *out = g_new (float, (gsize) u->T * 2 * NP);
  g_autofree double *x = g_new (double, (gsize) u->T * D);
  g_autofree double *y = g_new (double, (gsize) u->T * 2 * NP);
  g_autofree double *h = g_new (double, (gsize) u->T * net->mlp->n_hidden);

  for (guint t = 0; t < u->T; t++)
    splice_z (z, u, t, NET_CTX, x + (gsize) t * D);
  vp_mlp_forward (net->mlp, x, u->T, y, h);
  for (gsize i = 0; i < (gsize) u->T * 2 * NP; i++)
    out[i] = (float) (pp->mean_face[i % (2 * NP)] + net->scale * y[i]);
  return out;
}

/* ---- --train-landmarks ------------------------------------------------------ */

typedef struct {
  double sq, sq_mouth;
  guint64 frames;
  guint utts;
} TrackErr;

/* Reads DIR/<id>.csv for every utterance that has one, adds its error
 * against the truth to err[split: 0 train, 1 test-sentence, 2 test-voice],
 * and replaces the points of the training utterances by them. The training
 * frames' mean faces, true and tracked, go to mean_true and mean_tracked
 * (2·NP each). */
static void
use_tracked (GPtrArray *utts, const char *dir, TrackErr err[3], double *mean_true,
    double *mean_tracked)
{
  guint64 n_train = 0;

  memset (err, 0, sizeof (TrackErr) * 3);
  memset (mean_true, 0, sizeof (double) * 2 * NP);
  memset (mean_tracked, 0, sizeof (double) * 2 * NP);
  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];
    g_autofree gchar *name = g_strconcat (u->id, ".csv", NULL);
    g_autofree gchar *path = g_build_filename (dir, name, NULL);
    gint sp = strcmp (u->split, "train") == 0 ? 0 : strcmp (u->split, "test-sentence") == 0 ? 1 : 2;
    float *tr;
    guint T = 0;

    if (!g_file_test (path, G_FILE_TEST_EXISTS)) {
      if (sp == 0) {
        fprintf (stderr, "vp-eval: --train-landmarks: no %s for training utterance %s\n", path, u->id);
        exit (1);
      }
      continue;
    }
    tr = read_face_csv (path, &T);
    if (tr == NULL || T == 0) {
      fprintf (stderr, "vp-eval: cannot read landmarks from %s\n", path);
      exit (1);
    }
    T = MIN (T, u->T);
    for (guint t = 0; t < T; t++)
      for (guint k = 0; k < 2 * NP; k++) {
        double d = tr[(gsize) t * 2 * NP + k] - u->points[(gsize) t * 2 * NP + k];

        err[sp].sq += d * d;
        if (k >= 2 * 48)
          err[sp].sq_mouth += d * d;
      }
    err[sp].frames += T;
    err[sp].utts++;
    if (sp == 0) {
      for (guint t = 0; t < T; t++)
        for (guint k = 0; k < 2 * NP; k++) {
          mean_true[k] += u->points[(gsize) t * 2 * NP + k];
          mean_tracked[k] += tr[(gsize) t * 2 * NP + k];
        }
      n_train += T;
      g_free (u->points);
      u->points = tr;
      u->T = T;
    } else {
      g_free (tr);
    }
  }
  for (guint k = 0; k < 2 * NP; k++) {
    mean_true[k] /= MAX (n_train, 1);
    mean_tracked[k] /= MAX (n_train, 1);
  }
}

/* ---- main ----------------------------------------------------------------- */

enum { M_MEAN, M_ORACLE, M_RIDGE, M_ML, M_ENT, M_ENT_POST, M_GUIDED_VIT, M_GUIDED, M_NET, N_METHODS };
static const char *const method_names[N_METHODS] = {
  "mean face", "state sequence (oracle, from the true face)", "ridge regression, ±5 frames of audio",
  "conventional HMM (maximum likelihood), Viterbi", "entropic puppet, Viterbi",
  "entropic puppet, posterior-weighted",
  "entropic puppet, Viterbi, guided by its voice network",
  "entropic puppet, posterior-weighted, guided by its voice network (the product)",
  "voice network, ±8 frames of audio straight to the landmarks (reference, not the product)",
};

int
main (int argc, char **argv)
{
  gint states = 0, seed = 1, iters = 60;
  gchar *save = NULL;
  gboolean markdown = FALSE, diag = FALSE;
  gint deltas = 0, lda_dims = 0;
  gchar *context = NULL, *kinds_opt = NULL, *train_context = NULL, *train_landmarks = NULL;
  gchar *dump = NULL, *net_offsets = NULL;
  gboolean network = FALSE;
  Net net = { NULL, 0 };
  TrackErr terr[3];
  double lda_reg = 1e-3;
  double shrink = 0.0, ridge_lambda = 10.0;
  GOptionEntry entries[] = {
    { "states", 0, 0, G_OPTION_ARG_INT, &states, "Initial states (default: the trainer's)", "N" },
    { "z", 0, 0, G_OPTION_ARG_DOUBLE, &train_z, "Entropic exponent z (default: the trainer's, 1)", "Z" },
    { "anneal", 0, 0, G_OPTION_ARG_NONE, &train_anneal, "Anneal z from z − 2 (the trainer's anneal option)", NULL },
    { "seed", 0, 0, G_OPTION_ARG_INT, &seed, "Training seed (default 1)", "N" },
    { "iterations", 0, 0, G_OPTION_ARG_INT, &iters, "EM iterations (default 60)", "N" },
    { "save-puppet", 0, 0, G_OPTION_ARG_FILENAME, &save, "Write the entropic puppet here", "FILE" },
    { "markdown", 0, 0, G_OPTION_ARG_NONE, &markdown, "Print the tables as Markdown", NULL },
    { "diagnose", 0, 0, G_OPTION_ARG_NONE, &diag, "State-classification diagnosis on stderr", NULL },
    { "deltas", 0, 0, G_OPTION_ARG_INT, &deltas, "Experiment: append voice deltas over ±N frames", "N" },
    { "shrink", 0, 0, G_OPTION_ARG_DOUBLE, &shrink, "Experiment: shrink voice covariances to the diagonal (0..1)", "L" },
    { "kinds", 0, 0, G_OPTION_ARG_STRING, &kinds_opt, "Feature groups (vpfeatures kinds, default: its default)", "LIST" },
    { "context", 0, 0, G_OPTION_ARG_STRING, &context, "Experiment: splice voice frames at these offsets (e.g. -6,-3,0,3,6) and reduce by LDA", "LIST" },
    { "lda-dims", 0, 0, G_OPTION_ARG_INT, &lda_dims, "LDA dimensions (default: the feature dimensions)", "N" },
    { "train-context", 0, 0, G_OPTION_ARG_STRING, &train_context, "The trainer's context offsets (default: its default -4,-2,0,2,4; empty: off)", "LIST" },
    { "train-context-dims", 0, 0, G_OPTION_ARG_INT, &train_ctx_dims, "The trainer's context dimensions (default: its default, 20)", "N" },
    { "split", 0, 0, G_OPTION_ARG_NONE, &train_split, "Train separate upper- and lower-face parts (the trainer's split option)", NULL },
    { "voice-loading", 0, 0, G_OPTION_ARG_DOUBLE, &train_voice_loading, "The trainer's diagonal loading of the voice covariances (default: its default)", "L" },
    { "train-context-reg", 0, 0, G_OPTION_ARG_DOUBLE, &train_ctx_reg, "The trainer's LDA within-class loading (default: its default, 1e-3)", "R" },
    { "lda-reg", 0, 0, G_OPTION_ARG_DOUBLE, &lda_reg, "LDA within-class loading (default 1e-3)", "R" },
    { "emission-scale", 0, 0, G_OPTION_ARG_DOUBLE, &emission_scale, "Emission weight κ of the analyzer (default: the puppet's)", "K" },
    { "ridge-lambda", 0, 0, G_OPTION_ARG_DOUBLE, &ridge_lambda, "Ridge penalty (default 10)", "L" },
    { "cues", 0, 0, G_OPTION_ARG_NONE, &opt_cues, "Also measure how often the mouth shape (Rhubarb cue) agrees with the true face's: from the states and from the guided face", NULL },
    { "no-guide", 0, 0, G_OPTION_ARG_NONE, &no_guide, "Train the entropic puppet without its voice network (no guided row)", NULL },
    { "pca-components", 0, 0, G_OPTION_ARG_INT, &pca_components, "The trainer's face PCA components (default: chosen by variance)", "N" },
    { "pca-variance", 0, 0, G_OPTION_ARG_DOUBLE, &pca_variance, "The trainer's face PCA variance fraction (default: its default, 0.97)", "F" },
    { "pca-voice-share", 0, 0, G_OPTION_ARG_DOUBLE, &pca_voice_share, "The trainer's voice test of the face components (default: its default, 0.01; 0: off)", "F" },
    { "network-epochs", 0, 0, G_OPTION_ARG_INT, &net_epochs, "Epochs of the trainer's voice network (default: its default)", "N" },
    { "network-hidden", 0, 0, G_OPTION_ARG_INT, &net_hidden, "Hidden units of the trainer's voice network (default: its default)", "N" },
    { "network-offsets", 0, 0, G_OPTION_ARG_STRING, &net_offsets, "Frame offsets of the trainer's voice network (default: its default, -8..8)", "LIST" },
    { "guide-weight", 0, 0, G_OPTION_ARG_DOUBLE, &guide_weight, "Weight of the voice network's guide (default: the puppet's)", "W" },
    { "network", 0, 0, G_OPTION_ARG_NONE, &network, "Also score a nonlinear regression (voice network, ±8 frames, 128 units) from the voice straight to the landmarks", NULL },
    { "dump", 0, 0, G_OPTION_ARG_FILENAME, &dump, "Experiment: write raw features, oracle and voice-decoded states and posteriors of the entropic puppet per utterance to DIR", "DIR" },
    { "motion", 0, 0, G_OPTION_ARG_NONE, &opt_motion, "With --train-landmarks: score the motion, the truth and the prediction each from its own training mean face (the tracker's constant offset drops out, as in retargeting)", NULL },
    { "train-landmarks", 0, 0, G_OPTION_ARG_FILENAME, &train_landmarks, "Train from DIR/<id>.csv (e.g. tracked, vp-untrack) instead of the ground truth; scores stay against the truth", "DIR" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("CORPUS_DIR - the paper's evaluation");
  g_autoptr (GError) error = NULL;
  g_autofree gchar *kinds = NULL;
  const char *splits[2] = { "test-sentence", "test-voice" };
  Result res[2][N_METHODS];
  PathStats ps[2][2];   /* [split][ml, entropic] */
  GPtrArray *utts;
  VpPuppet *ent, *ml;
  double t_ent, t_ml;
  Ridge ridge;
  guint64 train_frames = 0;
  guint G = 0;   /* guide dims of the entropic puppet's voice network */

  g_option_context_add_main_entries (ctx, entries, NULL);
  if (!g_option_context_parse (ctx, &argc, &argv, &error) || argc < 2) {
    fprintf (stderr, "vp-eval: %s\n", error ? error->message : "give the corpus directory");
    return 2;
  }
  if (states <= 0) {
    VpTrainConfig tc;

    vp_train_config_init (&tc);
    states = (gint) tc.n_states;
  }
  if (kinds_opt && !vp_feature_kinds_from_string (kinds_opt, &feature_kinds, &error)) {
    fprintf (stderr, "vp-eval: %s\n", error->message);
    return 2;
  }
  if (train_context != NULL) {
    VpTrainConfig tc;

    vp_train_config_init (&tc);
    if (!vp_train_config_set_context (&tc, train_context, &error)) {
      fprintf (stderr, "vp-eval: %s\n", error->message);
      return 2;
    }
    train_ctx_n = (gint) tc.n_context;
    memcpy (train_ctx_off, tc.context_offsets, sizeof (gint) * tc.n_context);
  }
  if (net_offsets != NULL) {
    gchar **f = g_strsplit (net_offsets, ",", -1);

    net_n_off = 0;
    for (guint k = 0; f[k] != NULL && net_n_off < VP_TRAIN_MAX_NETWORK_CONTEXT; k++)
      net_off[net_n_off++] = atoi (f[k]);
    g_strfreev (f);
  }
  if (context != NULL) {
    train_ctx_n = 0;   /* the experiment replaces the trainer's front end */
    no_guide = TRUE;   /* and its voice network, which reads the raw features */
  }
  utts = load_corpus (argv[1], &kinds);
  if (opt_motion && train_landmarks == NULL) {
    fprintf (stderr, "vp-eval: --motion needs --train-landmarks (the truth and the training faces are the same without it)\n");
    return 2;
  }
  if (train_landmarks != NULL) {
    motion_truth_mean = g_new (double, 2 * NP);
    motion_pred_mean = g_new (double, 2 * NP);
    use_tracked (utts, train_landmarks, terr, motion_truth_mean, motion_pred_mean);
    if (!opt_motion) {
      g_clear_pointer (&motion_truth_mean, g_free);
      g_clear_pointer (&motion_pred_mean, g_free);
    }
  }
  if (deltas > 0)
    for (guint i = 0; i < utts->len; i++)
      add_deltas (utts->pdata[i], (guint) deltas);
  for (guint i = 0; i < utts->len; i++)
    if (strcmp (((Utt *) utts->pdata[i])->split, "train") == 0)
      train_frames += ((Utt *) utts->pdata[i])->T;
  ent = train (utts, VP_TRAIN_PRIOR_ENTROPIC, states, seed, iters, kinds, &t_ent);
  if (context != NULL) {
    gchar **f = g_strsplit (context, ",", -1);
    guint m = g_strv_length (f), Vin = ((Utt *) utts->pdata[0])->V;
    g_autofree gint *off = g_new (gint, m);
    g_autofree double *proj = NULL, *cmean = g_memdup2 (ent->voice_mean, sizeof (double) * Vin);
    g_autofree double *cstd = g_memdup2 (ent->voice_std, sizeof (double) * Vin);
    double t0;

    for (guint k = 0; k < m; k++)
      off[k] = atoi (f[k]);
    g_strfreev (f);
    proj = context_lda (ent, utts, off, m, lda_dims > 0 ? (guint) lda_dims : Vin, lda_reg);
    voice_projected = TRUE;
    vp_puppet_free (ent);
    ent = train (utts, VP_TRAIN_PRIOR_ENTROPIC, states, seed, iters, kinds, &t0);
    t_ent += t0;
    ml = train (utts, VP_TRAIN_PRIOR_ML, states, seed, iters, kinds, &t_ml);
    /* the analyzer's front end on raw features must decode what the
     * plain analyzer decodes on the features projected here */
    for (guint i = 0; diag && i < utts->len; i++) {
      Utt *u = utts->pdata[i];
      g_autofree guint32 *s0 = g_new (guint32, (gsize) u->T * ent->n_parts);
      g_autofree guint32 *s1 = g_new (guint32, (gsize) u->T * ent->n_parts);
      g_autofree float *p0 = g_new (float, (gsize) u->T * vp_puppet_total_states (ent));
      PathStats dummy = { 0, };
      guint differ = 0;

      if (strcmp (u->split, "test-sentence") != 0)
        continue;
      decode_voice (ent, u, s0, p0, NULL, &dummy, NULL);
      attach_context (ent, off, m, cmean, cstd, Vin, proj);
      decode_voice (ent, u, s1, p0, NULL, &dummy, NULL);
      for (guint t = 0; t < u->T; t++)
        differ += s0[t * ent->n_parts] != s1[t * ent->n_parts];
      fprintf (stderr, "diagnose: context front end in the analyzer vs projected here: %u of %u "
          "frames decode differently (%s)\n", differ, u->T, u->id);
      break;
    }
    attach_context (ent, off, m, cmean, cstd, Vin, proj);
    attach_context (ml, off, m, cmean, cstd, Vin, proj);
  } else {
    ml = train (utts, VP_TRAIN_PRIOR_ML, states, seed, iters, kinds, &t_ml);
  }
  if (save && !vp_puppet_save (ent, save, &error)) {
    fprintf (stderr, "vp-eval: %s\n", error->message);
    return 1;
  }
  if (dump)
    dump_utterances (ent, utts, dump);
  if (shrink > 0) {
    shrink_voice (ent, shrink);
    shrink_voice (ml, shrink);
  }
  if (diag)
    for (int sp = 0; sp < 3; sp++) {
      const char *sn = sp == 0 ? "train" : sp == 1 ? "test-sentence" : "test-voice";

      diagnose (ml, utts, sn, "ML");
      diagnose (ent, utts, sn, "entropic");
    }
  ridge = ridge_train (ent, utts, ridge_lambda);
  if (network)
    net = net_train (&ridge, ent, utts, (guint32) seed);
  memset (ps, 0, sizeof ps);
  {
    VpAnalyzer *an = vp_analyzer_new (ent, VP_DECODER_WHOLE, FALSE, 0);

    G = vp_analyzer_guide_dims (an);
    vp_analyzer_free (an);
  }

  for (int sp = 0; sp < 2; sp++) {
    Score sc[N_METHODS];

    for (int m = 0; m < N_METHODS; m++)
      score_init (&sc[m]);
    for (guint i = 0; i < utts->len; i++) {
      Utt *u = utts->pdata[i];
      guint K = vp_puppet_total_states (ent), Kml = vp_puppet_total_states (ml);
      g_autofree float *mean = g_new (float, (gsize) u->T * 2 * NP);
      g_autofree guint32 *st = g_new (guint32, (gsize) u->T * ent->n_parts);
      g_autofree float *post = g_new (float, (gsize) u->T * K);
      g_autofree guint32 *st_ml = g_new (guint32, (gsize) u->T * ml->n_parts);
      g_autofree float *post_ml = g_new (float, (gsize) u->T * Kml);
      g_autofree guint32 *orc = g_new (guint32, (gsize) u->T * ent->n_parts);
      g_autofree guint32 *orc_ml = g_new (guint32, (gsize) u->T * ml->n_parts);
      g_autofree float *y = NULL;
      g_autofree float *guide = G > 0 ? g_new (float, (gsize) u->T * G) : NULL;

      if (strcmp (u->split, splits[sp]) != 0)
        continue;
      for (guint t = 0; t < u->T; t++)
        for (guint k = 0; k < 2 * NP; k++)
          mean[(gsize) t * 2 * NP + k] = (float) ent->mean_face[k];
      score_add (&sc[M_MEAN], u->points, mean, u->T, ent->mean_face);

      oracle_states (ent, u, st);
      y = synthesise (ent, st, NULL, u->T);
      score_add (&sc[M_ORACLE], u->points, y, u->T, ent->mean_face);
      g_free (y);

      y = ridge_predict (&ridge, ent, u);
      score_add (&sc[M_RIDGE], u->points, y, u->T, ent->mean_face);
      g_free (y);
      if (net.mlp != NULL) {
        y = net_predict (&net, &ridge, ent, u);
        score_add (&sc[M_NET], u->points, y, u->T, ent->mean_face);
        g_free (y);
      }

      oracle_states (ml, u, orc_ml);
      decode_voice (ml, u, st_ml, post_ml, NULL, &ps[sp][0], orc_ml);
      y = synthesise (ml, st_ml, NULL, u->T);
      score_add (&sc[M_ML], u->points, y, u->T, ent->mean_face);
      g_free (y);

      memcpy (orc, st, sizeof (guint32) * u->T * ent->n_parts);
      decode_voice (ent, u, st, post, guide, &ps[sp][1], orc);
      y = synthesise (ent, st, NULL, u->T);
      score_add (&sc[M_ENT], u->points, y, u->T, ent->mean_face);
      g_free (y);
      y = synthesise (ent, st, post, u->T);
      score_add (&sc[M_ENT_POST], u->points, y, u->T, ent->mean_face);
      if (guide != NULL) {
        g_autofree VpMouthShape *cue_truth = opt_cues ? g_new (VpMouthShape, u->T) : NULL;
        g_autofree VpMouthShape *cue_face = opt_cues ? g_new (VpMouthShape, u->T) : NULL;

        g_free (y);
        y = synthesise_guided (ent, st, post, u->T, guide, guide_weight);
        score_add (&sc[M_GUIDED], u->points, y, u->T, ent->mean_face);
        if (opt_cues) {
          g_autofree VpMouthShape *ss = g_new0 (VpMouthShape, vp_puppet_total_states (ent));
          VpCueRules r;
          gint mp = vp_puppet_mouth_part (ent);

          vp_cue_rules_init (&r);
          vp_puppet_state_shapes (ent, &r, NULL, ss);
          frame_shapes (ent, u->points, u->T, cue_truth);
          frame_shapes (ent, y, u->T, cue_face);
          for (guint t = 0; t < u->T; t++) {
            if (cue_truth[t] == '?')
              continue;
            cue_hits[sp][0] += mp >= 0 && ss[st[(gsize) t * ent->n_parts + mp]] == cue_truth[t];
            cue_hits[sp][1] += cue_face[t] == cue_truth[t];
            cue_hits[sp][3]++;
          }
        }
        g_free (y);
        y = synthesise_guided (ent, st, NULL, u->T, guide, guide_weight);
        score_add (&sc[M_GUIDED_VIT], u->points, y, u->T, ent->mean_face);
        if (opt_cues) {
          frame_shapes (ent, y, u->T, cue_face);
          for (guint t = 0; t < u->T; t++)
            cue_hits[sp][2] += cue_truth[t] != '?' && cue_face[t] == cue_truth[t];
        }
      }
    }
    for (int m = 0; m < N_METHODS; m++)
      res[sp][m] = score_result (&sc[m]);
  }

  printf ("%s voicepuppet evaluation: %s, %" G_GUINT64_FORMAT " training frames, features \"%s\" (%u dims)",
      markdown ? "####" : "#", argv[1], train_frames, kinds, ((Utt *) utts->pdata[0])->Vraw);
  if (context != NULL)
    printf (", spliced at %s and reduced by LDA to %u dims", context, ((Utt *) utts->pdata[0])->V);
  else if (ent->voice_dims != ((Utt *) utts->pdata[0])->V)
    printf (", the trainer's context front end (%u dims)", ent->voice_dims);
  if (train_landmarks != NULL)
    printf (", trained from the landmarks in %s%s", train_landmarks,
        motion_truth_mean != NULL ? ", scored as motion (each face from its own training mean)" : "");
  printf ("\n");
  if (train_landmarks != NULL) {
    const double *m = vp_layout_ibug68_mean ();
    double iod = hypot (m[2 * 45] - m[2 * 36], m[2 * 45 + 1] - m[2 * 36 + 1]);

    printf ("\n| landmarks of %s against the truth | utterances | frames | RMSE (face units) | %% of inter-ocular distance | mouth RMSE | %% of inter-ocular distance |\n"
        "|---|---|---|---|---|---|---|\n", train_landmarks);
    for (int sp = 0; sp < 3; sp++) {
      double r = terr[sp].frames ? sqrt (terr[sp].sq / ((double) terr[sp].frames * NP)) : 0;
      double rm = terr[sp].frames ? sqrt (terr[sp].sq_mouth / ((double) terr[sp].frames * 20)) : 0;

      if (terr[sp].frames == 0)
        continue;
      printf ("| %s | %u | %" G_GUINT64_FORMAT " | %.4f | %.1f | %.4f | %.1f |\n",
          sp == 0 ? "train" : sp == 1 ? "test-sentence" : "test-voice", terr[sp].utts,
          terr[sp].frames, r, 100 * r / iod, rm, 100 * rm / iod);
    }
  }
  printf ("\n| model | held-out sentences: Err | RMSE | lip r | held-out voices: Err | RMSE | lip r |\n");
  printf ("|---|---|---|---|---|---|---|\n");
  for (int m = 0; m < (net.mlp != NULL ? N_METHODS : M_NET); m++)
    if ((m != M_GUIDED && m != M_GUIDED_VIT) || G > 0)
      printf ("| %s | %.3f | %.4f | %.2f | %.3f | %.4f | %.2f |\n", method_names[m],
        res[0][m].err, res[0][m].rmse, res[0][m].r, res[1][m].err, res[1][m].rmse, res[1][m].r);

  printf ("\n| model | states (initial → final) | transitions | perplexity (stationary / occupancy) | context (frames, occupancy) | entropy rate, held-out sentences / voices (nats/frame) | log-score of the true states, held-out sentences / voices (nats/frame) | bits/frame (model / zlib) | training time (s) |\n");
  printf ("|---|---|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < 2; k++) {
    const VpPuppet *pp = k == 0 ? ml : ent;
    const VpHmm *h = pp->parts[0].hmm;
    VpPerplexity pst, pocc;
    double rate[2], nll[2], bits = 0, zbits = 0, frames = 0;
    g_autofree double *occ = g_new0 (double, h->n_states);

    /* occupancy: the facial Viterbi paths of the training data */
    for (guint i = 0; i < utts->len; i++) {
      Utt *u = utts->pdata[i];
      g_autofree guint32 *st = NULL;

      if (strcmp (u->split, "train") != 0)
        continue;
      st = g_new (guint32, (gsize) u->T * pp->n_parts);
      oracle_states (pp, u, st);
      for (guint t = 0; t < u->T; t++)
        occ[st[(gsize) t * pp->n_parts]] += 1.0;
    }
    vp_hmm_perplexity (h, NULL, &pst);
    vp_hmm_perplexity (h, occ, &pocc);
    for (int sp = 0; sp < 2; sp++) {
      rate[sp] = ps[sp][k].frames ? ps[sp][k].path_entropy / ps[sp][k].frames : 0;
      nll[sp] = ps[sp][k].frames ? ps[sp][k].truth_nll / ps[sp][k].frames : 0;
      bits += ps[sp][k].code_bits;
      zbits += ps[sp][k].zlib_bits;
      frames += ps[sp][k].frames;
    }
    printf ("| %s | %d → %u | %u | %.2f / %.2f | %.2f | %.4f / %.4f | %.3f / %.3f | %.2f / %.2f | %.1f |\n",
        k == 0 ? "conventional (ML)" : "entropic", states, h->n_states, vp_hmm_nnz (h),
        pst.perplexity, pocc.perplexity, pocc.context, rate[0], rate[1], nll[0], nll[1],
        frames ? bits / frames : 0,
        frames ? zbits / frames : 0, k == 0 ? t_ml : t_ent);
  }
  /* machine-readable summary for tests: key=value */
  printf ("\nsummary err_ent=%.5f err_ent_voice=%.5f err_ml=%.5f err_ridge=%.5f err_mean=%.5f "
      "err_oracle=%.5f rate_ent=%.5f rate_ml=%.5f states_ent=%u states_ml=%u "
      "err_post=%.5f err_post_voice=%.5f err_ml_voice=%.5f err_ridge_voice=%.5f "
      "err_mean_voice=%.5f err_oracle_voice=%.5f rate_ent_voice=%.5f rate_ml_voice=%.5f\n",
      res[0][M_ENT].err, res[1][M_ENT].err, res[0][M_ML].err, res[0][M_RIDGE].err,
      res[0][M_MEAN].err, res[0][M_ORACLE].err,
      ps[0][1].frames ? ps[0][1].path_entropy / ps[0][1].frames : 0,
      ps[0][0].frames ? ps[0][0].path_entropy / ps[0][0].frames : 0,
      ent->parts[0].hmm->n_states, ml->parts[0].hmm->n_states,
      res[0][M_ENT_POST].err, res[1][M_ENT_POST].err, res[1][M_ML].err, res[1][M_RIDGE].err,
      res[1][M_MEAN].err, res[1][M_ORACLE].err,
      ps[1][1].frames ? ps[1][1].path_entropy / ps[1][1].frames : 0,
      ps[1][0].frames ? ps[1][0].path_entropy / ps[1][0].frames : 0);
  printf ("summary_paths nll_ent=%.5f nll_ent_voice=%.5f nll_ml=%.5f nll_ml_voice=%.5f\n",
      ps[0][1].frames ? ps[0][1].truth_nll / ps[0][1].frames : 0,
      ps[1][1].frames ? ps[1][1].truth_nll / ps[1][1].frames : 0,
      ps[0][0].frames ? ps[0][0].truth_nll / ps[0][0].frames : 0,
      ps[1][0].frames ? ps[1][0].truth_nll / ps[1][0].frames : 0);
  if (opt_cues && G > 0)
    printf ("summary_cues states=%.4f face=%.4f face_viterbi=%.4f states_voice=%.4f "
        "face_voice=%.4f face_viterbi_voice=%.4f\n",
        (double) cue_hits[0][0] / MAX (cue_hits[0][3], 1), (double) cue_hits[0][1] / MAX (cue_hits[0][3], 1),
        (double) cue_hits[0][2] / MAX (cue_hits[0][3], 1), (double) cue_hits[1][0] / MAX (cue_hits[1][3], 1),
        (double) cue_hits[1][1] / MAX (cue_hits[1][3], 1), (double) cue_hits[1][2] / MAX (cue_hits[1][3], 1));
  if (G > 0)
    printf ("summary_guided err=%.5f err_voice=%.5f err_viterbi=%.5f err_viterbi_voice=%.5f\n",
        res[0][M_GUIDED].err, res[1][M_GUIDED].err, res[0][M_GUIDED_VIT].err, res[1][M_GUIDED_VIT].err);
  if (net.mlp != NULL) {
    printf ("summary_network err=%.5f err_voice=%.5f\n", res[0][M_NET].err, res[1][M_NET].err);
    vp_mlp_free (net.mlp);
  }
  if (train_landmarks != NULL && terr[0].frames > 0)
    printf ("summary_tracker rmse=%.5f rmse_mouth=%.5f frames=%" G_GUINT64_FORMAT "\n",
        sqrt (terr[0].sq / ((double) terr[0].frames * NP)),
        sqrt (terr[0].sq_mouth / ((double) terr[0].frames * 20)), terr[0].frames);
  for (guint i = 0; i < utts->len; i++) {
    Utt *u = utts->pdata[i];

    g_free (u->id);
    g_free (u->split);
    g_free (u->points);
    g_free (u->voice);
    g_free (u->raw);
    g_free (u);
  }
  g_ptr_array_unref (utts);
  g_free (ridge.W);
  g_free (ridge.mean);
  g_free (ridge.std);
  vp_puppet_free (ent);
  vp_puppet_free (ml);
  g_free (save);
  g_free (context);
  g_free (train_context);
  g_free (train_landmarks);
  g_free (kinds_opt);
  g_free (motion_truth_mean);
  g_free (motion_pred_mean);
  return 0;
}
