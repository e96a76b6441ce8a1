/* voicepuppet — training a puppet (see vp-train.h for the pipeline).
 *
 * Observation layout per part, matching the puppet's face Gaussians:
 * [c (C), pose (Q), Δc (C), Δpose (Q)], Q = 4 (tx, ty, ln scale, rotation)
 * when the part models the pose, else 0. Scaling (ALGORITHMS §0): every
 * group (coefficients, translation, log scale, rotation; positions and
 * velocities separately) is divided by one factor, the RMS standard
 * deviation of its dimensions, and the pose positions are centred; the
 * scaling is undone when the Gaussians are stored, so the puppet is in
 * coefficient units per training frame. */
#include "vp-train.h"

#include <math.h>
#include <string.h>
#include <cblas.h>

#include "audio/vp-features.h"
#include "audio/vp-lpc.h"
#include "core/vp-error.h"
#include "face/vp-layout.h"
#include "vp-baumwelch.h"
#include "vp-pca.h"
#include "vp-remap.h"
#include "vp-ridge.h"
#include "model/vp-mlp.h"

#define N_POSE 4

typedef struct {
  guint  T;
  float *points;   /* T × 2P */
  float *pose;     /* T × 4 or NULL */
  float *voice;    /* T × V */
} Seq;

struct _VpTrain {
  VpTrainConfig cfg;
  gchar        *layout, *voice_kinds;
  GVariant     *voice_config;
  GPtrArray    *seqs;
};

static void
seq_free (gpointer p)
{
  Seq *s = p;

  g_free (s->points);
  g_free (s->pose);
  g_free (s->voice);
  g_free (s);
}

void
vp_train_config_init (VpTrainConfig *cfg)
{
  *cfg = (VpTrainConfig) {
    .fps_n = 30000, .fps_d = 1001,
    .layout = "ibug68",
    .n_points = VP_IBUG68_N_POINTS,
    .voice_dims = 0,
    .n_states = 60,
    .prior = VP_TRAIN_PRIOR_ENTROPIC,
    .z = 1.0,
    .seed = 0,
    .max_iterations = 100,
    .pca_components = 0,
    .pca_variance = 0.97,
    .pca_max = 20,
    .pca_voice_share = 0.01,
    .cov_prior = 1e-3,
    .voice_loading = 1e-3,
    .context_offsets = { -4, -2, 0, 2, 4 },
    .n_context = 5,
    .context_dims = 20,
    .context_reg = 1e-3,
    /* dense near the frame, every other frame further out: as good as all
     * of −8…8 on the corpora measured, for 13/17 of the cost (docs/results.md,
     * log item 19) */
    .network_offsets = { -8, -6, -4, -3, -2, -1, 0, 1, 2, 3, 4, 6, 8 },
    .n_network = 13,
    .network_hidden = 128,
    .network_epochs = 30,
    .network_weight = 8.0,
  };
}

gboolean
vp_train_config_set_context (VpTrainConfig *cfg, const gchar *offsets, GError **error)
{
  gint off[VP_TRAIN_MAX_CONTEXT];
  guint n = 0;
  g_auto (GStrv) f = g_strsplit (offsets != NULL ? offsets : "", ",", -1);

  for (guint k = 0; f[k] != NULL; k++) {
    gchar *s = g_strstrip (f[k]), *end = NULL;
    gint64 v;

    if (*s == '\0' && f[1] == NULL)
      break;   /* "" */
    v = g_ascii_strtoll (s, &end, 10);
    if (*s == '\0' || end == NULL || *end != '\0' || v < -100 || v > 100) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "context offsets must be comma-separated frame offsets in [-100, 100] "
          "(e.g. \"-4,-2,0,2,4\"), not \"%s\"", offsets);
      return FALSE;
    }
    if (n == VP_TRAIN_MAX_CONTEXT) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "at most %d context offsets, not \"%s\"",
          VP_TRAIN_MAX_CONTEXT, offsets);
      return FALSE;
    }
    for (guint l = 0; l < n; l++)
      if (off[l] == (gint) v) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "context offset %d is given twice in \"%s\"", (gint) v, offsets);
        return FALSE;
      }
    off[n++] = (gint) v;
  }
  memcpy (cfg->context_offsets, off, sizeof (gint) * n);
  cfg->n_context = n;
  return TRUE;
}

VpTrain *
vp_train_new (const VpTrainConfig *cfg, GError **error)
{
  VpTrain *tr;

  if (cfg->n_points == 0 || cfg->n_points > 4096) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "a face frame needs 1 to 4096 points, not %u",
        cfg->n_points);
    return NULL;
  }
  if (cfg->voice_dims == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no voice features (voice_dims is 0)");
    return NULL;
  }
  if (cfg->fps_n <= 0 || cfg->fps_d <= 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "frame rate %d/%d is not positive",
        cfg->fps_n, cfg->fps_d);
    return NULL;
  }
  if (cfg->n_states == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "at least one state is needed");
    return NULL;
  }
  if (cfg->pca_components == 0 && !(cfg->pca_variance > 0.0 && cfg->pca_variance <= 1.0)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the PCA variance fraction must be in (0, 1], not %g", cfg->pca_variance);
    return NULL;
  }
  if (!(cfg->pca_voice_share >= 0.0 && cfg->pca_voice_share < 1.0)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the share of the voice-predicted face variance a component must carry must be in "
        "[0, 1), not %g", cfg->pca_voice_share);
    return NULL;
  }
  if (cfg->n_context > VP_TRAIN_MAX_CONTEXT) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "at most %d context offsets, not %u",
        VP_TRAIN_MAX_CONTEXT, cfg->n_context);
    return NULL;
  }
  for (guint k = 0; k < cfg->n_context; k++) {
    if (cfg->context_offsets[k] < -100 || cfg->context_offsets[k] > 100) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "context offset %d is outside [-100, 100] frames", cfg->context_offsets[k]);
      return NULL;
    }
    for (guint l = 0; l < k; l++)
      if (cfg->context_offsets[l] == cfg->context_offsets[k]) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "context offset %d is given twice",
            cfg->context_offsets[k]);
        return NULL;
      }
  }
  if (cfg->n_context > 0 && (cfg->context_dims == 0 || !(cfg->context_reg >= 0.0))) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the context front end needs at least one dimension and a non-negative LDA loading");
    return NULL;
  }
  if (cfg->network_hidden > 0) {
    if (cfg->n_network == 0 || cfg->n_network > VP_TRAIN_MAX_NETWORK_CONTEXT
        || cfg->network_epochs == 0 || !(cfg->network_weight >= 0.0)
        || !isfinite (cfg->network_weight) || cfg->network_hidden > 4096) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the voice network needs 1 to %d frame offsets, 1 to 4096 hidden units, at least one "
          "epoch and a finite guide weight ≥ 0", VP_TRAIN_MAX_NETWORK_CONTEXT);
      return NULL;
    }
    for (guint k = 0; k < cfg->n_network; k++)
      if (cfg->network_offsets[k] < -100 || cfg->network_offsets[k] > 100) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "voice network offset %d is outside [-100, 100] frames", cfg->network_offsets[k]);
        return NULL;
      }
  }
  tr = g_new0 (VpTrain, 1);
  tr->cfg = *cfg;
  tr->layout = g_strdup (cfg->layout != NULL ? cfg->layout : "");
  tr->voice_kinds = g_strdup (cfg->voice_kinds != NULL ? cfg->voice_kinds : "");
  tr->voice_config = cfg->voice_config != NULL ? g_variant_ref_sink (cfg->voice_config)
      : g_variant_ref_sink (g_variant_new_array (G_VARIANT_TYPE ("{sv}"), NULL, 0));
  tr->cfg.layout = tr->layout;
  tr->cfg.voice_kinds = tr->voice_kinds;
  tr->cfg.voice_config = tr->voice_config;
  tr->seqs = g_ptr_array_new_with_free_func (seq_free);
  return tr;
}

void
vp_train_free (VpTrain *tr)
{
  if (tr == NULL)
    return;
  g_ptr_array_unref (tr->seqs);
  g_free (tr->layout);
  g_free (tr->voice_kinds);
  g_variant_unref (tr->voice_config);
  g_free (tr);
}

static gssize
first_bad_float (const float *x, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (!isfinite (x[i]))
      return (gssize) i;
  return -1;
}

gboolean
vp_train_add_sequence (VpTrain *tr, const float *points, const float *pose, const float *voice,
                       guint T, GError **error)
{
  gsize np = (gsize) T * 2 * tr->cfg.n_points, nv = (gsize) T * tr->cfg.voice_dims;
  gssize bad;
  Seq *s;

  if (T == 0)
    return TRUE;
  if (tr->cfg.pose && pose == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "pose modelling needs the head pose");
    return FALSE;
  }
  if ((bad = first_bad_float (points, np)) >= 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "face frame %" G_GSSIZE_FORMAT " of the sequence has a non-finite point", bad / (gssize) (2 * tr->cfg.n_points));
    return FALSE;
  }
  if ((bad = first_bad_float (voice, nv)) >= 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "voice frame %" G_GSSIZE_FORMAT " of the sequence has a non-finite feature", bad / (gssize) tr->cfg.voice_dims);
    return FALSE;
  }
  if (pose != NULL && tr->cfg.pose) {
    if ((bad = first_bad_float (pose, (gsize) T * N_POSE)) >= 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "face frame %" G_GSSIZE_FORMAT " of the sequence has a non-finite head pose", bad / N_POSE);
      return FALSE;
    }
    for (guint t = 0; t < T; t++)
      if (!(pose[t * N_POSE + 2] > 0.0f)) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "face frame %u of the sequence has head scale %g (must be > 0)", t, pose[t * N_POSE + 2]);
        return FALSE;
      }
  }
  s = g_new0 (Seq, 1);
  s->T = T;
  s->points = g_memdup2 (points, sizeof (float) * np);
  s->voice = g_memdup2 (voice, sizeof (float) * nv);
  if (pose != NULL && tr->cfg.pose)
    s->pose = g_memdup2 (pose, sizeof (float) * T * N_POSE);
  g_ptr_array_add (tr->seqs, s);
  return TRUE;
}

guint
vp_train_n_sequences (const VpTrain *tr)
{
  return tr->seqs->len;
}

guint64
vp_train_n_frames (const VpTrain *tr)
{
  guint64 n = 0;

  for (guint i = 0; i < tr->seqs->len; i++) {
    const Seq *s = g_ptr_array_index (tr->seqs, i);

    if (s->T >= 2)
      n += s->T - 1;
  }
  return n;
}

/* ---- the voice config ------------------------------------------------------- */

static int
cmp_double (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;

  return (x > y) - (x < y);
}

/* The vpfeatures layout the voice features follow, from their kinds and
 * count: the LPC order (the only vpfeatures setting that changes the
 * layout, and one the caps do not carry) is the one that gives V
 * dimensions. *lpc_order is 0 when the kinds do not depend on it. FALSE
 * when the kinds are not vpfeatures groups (e.g. "builtin") or no setting
 * gives V dimensions. */
static gboolean
voice_layout (const gchar *kinds_str, guint V, GVariant *given, VpFeaturesConfig *fc,
              guint *lpc_order)
{
  guint kinds = 0;
  guint32 order = 0;

  vp_features_config_init (fc);
  *lpc_order = 0;
  if (kinds_str == NULL || *kinds_str == '\0'
      || !vp_feature_kinds_from_string (kinds_str, &kinds, NULL) || kinds == 0)
    return FALSE;
  fc->kinds = kinds;
  if (!(kinds & (VP_FEATURE_LPC | VP_FEATURE_LPC_CEPSTRA)))
    return vp_features_config_n_dims (fc) == V;
  if (g_variant_lookup (given, "lpc-order", "u", &order)) {
    fc->lpc_order = order;
    *lpc_order = order;
    return vp_features_config_n_dims (fc) == V;
  }
  for (guint p = 1; p <= VP_LPC_MAX_ORDER; p++) {
    fc->lpc_order = p;
    if (vp_features_config_n_dims (fc) == V) {
      *lpc_order = p;
      return TRUE;
    }
  }
  return FALSE;
}

/* The voice config the analyzer (vpviterbi's silence cuts) and the exports
 * need (docs/model-format.md), completed from the feature layout and the
 * training voice: `lpc-order` (when the kinds depend on it), `energy-index`
 * (vpfeatures' bands.E_tot) and `silence-threshold` (z units: the 2 %
 * quantile of the training energy plus a quarter of its 2–98 % range).
 * Keys the caller gave are kept. voice: U × V raw features. */
static GVariant *
voice_config_complete (const VpTrain *tr, const double *voice, guint U, const double *vmean,
                       const double *vstd)
{
  guint V = tr->cfg.voice_dims;
  GVariantDict d;
  VpFeaturesConfig fc;
  guint lpc_order = 0;
  gint32 idx = -1;
  double thr;

  g_variant_dict_init (&d, tr->voice_config);
  if (voice_layout (tr->voice_kinds, V, tr->voice_config, &fc, &lpc_order)) {
    VpFeatures *f = vp_features_new (&fc, NULL);

    if (lpc_order > 0 && !g_variant_dict_contains (&d, "lpc-order"))
      g_variant_dict_insert (&d, "lpc-order", "u", (guint32) lpc_order);
    if (f != NULL && !g_variant_dict_contains (&d, "energy-index")) {
      for (guint i = 0; i < V && vp_features_n_dims (f) == V; i++)
        if (g_strcmp0 (vp_features_dim_name (f, i), "bands.E_tot") == 0)
          g_variant_dict_insert (&d, "energy-index", "i", (gint32) i);
    }
    vp_features_free (f);
  }
  if (g_variant_dict_lookup (&d, "energy-index", "i", &idx) && idx >= 0 && (guint) idx < V
      && !g_variant_dict_contains (&d, "silence-threshold") && U > 0) {
    g_autofree double *e = g_new (double, U);
    double lo, hi;

    for (guint t = 0; t < U; t++)
      e[t] = voice[(gsize) t * V + idx];
    qsort (e, U, sizeof (double), cmp_double);
    lo = e[(gsize) floor (0.02 * (U - 1))];
    hi = e[(gsize) ceil (0.98 * (U - 1))];
    thr = lo + 0.25 * (hi - lo);
    g_variant_dict_insert (&d, "silence-threshold", "d", (thr - vmean[idx]) / vstd[idx]);
  }
  return g_variant_ref_sink (g_variant_dict_end (&d));
}

/* ---- one part -------------------------------------------------------------- */

typedef struct {
  const gchar *name;
  guint        n_points;
  guint       *points;     /* layout-local indices */
  guint        Q;          /* 0 or 4 */
  VpPca       *pca;
  guint        C, D;       /* D = 2 (C + Q) */
  guint        pca_candidates;   /* components chosen by variance, before the voice test */
  double      *pca_r2;     /* their held-out R² from the voice (pca_candidates), or NULL */
  double      *pca_share;  /* their share of the variance the voice predicts, or NULL */
  double       pca_share_min;    /* the threshold it was tested with */
  GArray      *pca_kept;   /* guint32: the candidates kept, or NULL */
  double       pca_predicted;    /* the fraction of their variance the voice predicts */
  guint        pca_voice_dims;   /* the voice's principal components it regressed on */
  double      *scale, *offset;   /* D */
  VpBwModel   *model;
  VpBwResult   res;
  double      *pos;        /* U × (C + Q): the unscaled positions of the used frames */
  guint        states_requested;
  /* diagnostics */
  VpPerplexity pp_stat, pp_occ;
  double       entropy_rate, marginal_entropy;
} Part;

static void
part_clear (Part *p)
{
  g_free (p->points);
  g_free (p->pos);
  vp_pca_free (p->pca);
  g_free (p->pca_r2);
  g_free (p->pca_share);
  if (p->pca_kept)
    g_array_unref (p->pca_kept);
  g_free (p->scale);
  g_free (p->offset);
  vp_bw_model_free (p->model);
  vp_bw_result_clear (&p->res);
}

typedef struct {
  VpTrainProgressFunc func;
  gpointer            user_data;
  VpTrainProgress     prog;
} ProgressFwd;

static gboolean
report (ProgressFwd *f, const gchar *stage)
{
  if (f->func == NULL)
    return TRUE;
  f->prog.stage = stage;
  return f->func (&f->prog, f->user_data);
}

static gboolean
bw_progress (const VpBwProgress *bp, gpointer user_data)
{
  ProgressFwd *f = user_data;

  f->prog.iteration = bp->iteration;
  f->prog.n_states = bp->n_states;
  f->prog.z = bp->z;
  f->prog.log_posterior = bp->log_posterior;
  f->prog.log_likelihood = bp->log_likelihood;
  /* epochs of an extinction trial (a smaller candidate model re-converging)
   * are not the model's own: their states and posterior may never be kept */
  return report (f, bp->trial ? "extinction" : "em");
}

static const char *const pose_group_names[] = { "translation", "translation", "scale", "rotation" };

/* Group id of dimension i of the position block (C coefficients then Q pose). */
static guint
group_of (guint i, guint C)
{
  if (i < C)
    return 0;
  i -= C;
  return i < 2 ? 1 : i == 2 ? 2 : 3;
}

static gboolean
cancelled (GError **error)
{
  g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "cancelled");
  return FALSE;
}

/* The voice test (voice_test below): the voice frames it regresses on,
 * relative to the face frame (the voice network's span, ±8 frames, more
 * sparsely), each reduced to its first principal components (whitened):
 * VOICE_TEST_DIMS of them, so 7 · 20 + 1 regressors, or as many as leave
 * each fold VOICE_TEST_MIN_RATIO frames per regressor, but at least
 * VOICE_TEST_MIN_DIMS; two folds of alternating blocks of VOICE_TEST_BLOCK
 * frames (½ s). So all 20 from about 2 840 used frames (95 s at 30 fps),
 * and the test runs from about 1 140 (38 s, 8 dimensions); with fewer
 * every component is kept. */
static const gint voice_test_offsets[] = { -8, -4, -2, 0, 2, 4, 8 };
#define VOICE_TEST_DIMS      20
#define VOICE_TEST_MIN_DIMS  8
#define VOICE_TEST_RIDGE     0.01   /* penalty per frame (unit-variance regressors) */
#define VOICE_TEST_BLOCK     16
#define VOICE_TEST_MIN_RATIO 10.0
/* and it drops nothing unless the voice predicts at least this fraction of
 * the candidates' variance within the sequences (a part the voice hardly
 * drives, where one chance R² above 0 would otherwise take all the share) */
#define VOICE_TEST_MIN_PREDICTED 0.05

/* Subtracts the column means of x (n × d). */
static void
center_rows (double *x, guint n, guint d)
{
  for (guint j = 0; j < d; j++) {
    double m = 0;

    for (guint t = 0; t < n; t++)
      m += x[(gsize) t * d + j];
    m /= MAX (n, 1u);
    for (guint t = 0; t < n; t++)
      x[(gsize) t * d + j] -= m;
  }
}

/* Choosing the components by variance keeps whatever moves most — and a
 * tracker's errors (placement that differs from clip to clip, points
 * sliding along an edge) move a lot. Every component is a dimension of the
 * facial HMM's Gaussians, where a small one counts as much as a large one,
 * so components the voice cannot predict split the states by something the
 * voice cannot decode. The test is of the motion within each sequence: the
 * voice (zvoice, U × V) and the coefficients are taken about their
 * sequence's means, so a clip's placement offset counts as nothing the voice
 * predicts, however the clip's sound differs from the others. The variance
 * the voice predicts in component c is R²_c v_c (R²_c held out,
 * vp_ridge_cv_r2; v_c its variance within the sequences); keeps the
 * components with at least pca_voice_share of its sum, and at least the
 * best one. docs/training.md, "Shapes". */
static gboolean
voice_test (const VpTrain *tr, Part *p, const double *coef, const double *zvoice, guint U,
            guint V)
{
  const VpTrainConfig *cfg = &tr->cfg;
  const guint C = p->pca->n_comp;
  g_autofree double *y = g_new (double, (gsize) U * C), *v = NULL;
  g_autofree guint *len = g_new (guint, tr->seqs->len);
  g_autofree gboolean *keep = g_new0 (gboolean, C);
  g_autofree double *zc = g_new (double, (gsize) U * V), *var = g_new0 (double, C);
  g_autoptr (VpPca) vpca = NULL;
  guint n_seq = 0, row = 0, base = 0, best = 0, kept = 0, Vr;
  double total = 0, var_all = 0;

  /* the used frames' coefficients and voice, each about its sequence's mean */
  for (guint s = 0; s < tr->seqs->len; s++) {
    const Seq *sq = g_ptr_array_index (tr->seqs, s);
    guint first = row;

    if (sq->T < 2)
      continue;
    len[n_seq++] = sq->T - 1;
    for (guint t = 1; t < sq->T; t++, row++) {
      memcpy (y + (gsize) row * C, coef + (gsize) (base + t) * C, sizeof (double) * C);
      memcpy (zc + (gsize) row * V, zvoice + (gsize) row * V, sizeof (double) * V);
    }
    center_rows (y + (gsize) first * C, row - first, C);
    center_rows (zc + (gsize) first * V, row - first, V);
    base += sq->T;
  }
  for (guint t = 0; t < U; t++)
    for (guint c = 0; c < C; c++)
      var[c] += y[(gsize) t * C + c] * y[(gsize) t * C + c] / U;
  /* the voice's principal components, whitened: as many as the frames
   * support (each fold holds about U / 2 of them) */
  {
    const guint n_off = G_N_ELEMENTS (voice_test_offsets);
    double fit = (U / 2.0 / VOICE_TEST_MIN_RATIO - 1.0) / n_off;
    guint dims = MIN (MIN (VOICE_TEST_DIMS, V), fit > 0 ? (guint) fit : 0u);

    if (dims < MIN (VOICE_TEST_MIN_DIMS, V))
      return FALSE;
    vpca = vp_pca_fit (zc, U, V, dims, 1.0, 0);
  }
  if (vpca == NULL)
    return FALSE;
  Vr = p->pca_voice_dims = vpca->n_comp;
  v = g_new (double, (gsize) U * Vr);
  vp_pca_project (vpca, zc, U, v);
  for (guint t = 0; t < U; t++)
    for (guint i = 0; i < Vr; i++)
      v[(gsize) t * Vr + i] /= sqrt (vpca->variance[i]);

  p->pca_candidates = C;
  p->pca_r2 = g_new (double, C);
  if (!vp_ridge_cv_r2 (v, U, Vr, len, n_seq, voice_test_offsets,
          G_N_ELEMENTS (voice_test_offsets), y, C, VOICE_TEST_RIDGE, VOICE_TEST_BLOCK,
          VOICE_TEST_MIN_RATIO, p->pca_r2)) {
    /* too few frames to tell: keep them all */
    g_clear_pointer (&p->pca_r2, g_free);
    return FALSE;
  }
  p->pca_share = g_new (double, C);
  p->pca_share_min = cfg->pca_voice_share;
  for (guint c = 0; c < C; c++) {
    p->pca_share[c] = MAX (p->pca_r2[c], 0.0) * var[c];
    total += p->pca_share[c];
    var_all += var[c];
  }
  p->pca_predicted = var_all > 0 ? total / var_all : 0.0;
  for (guint c = 0; c < C; c++) {
    p->pca_share[c] = total > 0 ? p->pca_share[c] / total : 0.0;
    keep[c] = p->pca_share[c] >= cfg->pca_voice_share;
    kept += keep[c];
    if (p->pca_share[c] > p->pca_share[best])
      best = c;
  }
  /* (the voice predicts next to nothing: no basis to drop anything) */
  if (kept == C || !(p->pca_predicted >= VOICE_TEST_MIN_PREDICTED))
    for (guint c = 0; c < C; c++)
      keep[c] = TRUE;
  keep[best] = TRUE;
  p->pca_kept = g_array_new (FALSE, FALSE, sizeof (guint32));
  kept = 0;
  for (guint32 c = 0; c < C; c++)
    if (keep[c]) {
      g_array_append_val (p->pca_kept, c);
      kept++;
    }
  if (kept == C)
    return FALSE;
  vp_pca_keep (p->pca, keep);
  return TRUE;
}

/* The part as a message names it: "face", "upper face", "lower face". */
static const char *
part_what (const char *name)
{
  return g_str_equal (name, "upper") ? "upper face" : g_str_equal (name, "lower") ? "lower face"
      : name;
}

/* Builds the scaled observations of part p and trains its HMM. zvoice: the
 * z-scored voice of the used frames (U × V), for the voice test (and the
 * remapping done by the caller). */

static gboolean
train_part (VpTrain *tr, Part *p, guint index, const double *zvoice, guint V, ProgressFwd *fwd,
            GError **error)
{
  const VpTrainConfig *cfg = &tr->cfg;
  guint P = cfg->n_points, len = 2 * p->n_points, Cq, n_all = 0, U = 0, pos;
  g_autofree double *shapes = NULL, *coef = NULL, *obs = NULL, *var = NULL;
  g_autoptr (VpBwData) data = NULL;
  VpBwConfig bc;
  double z = cfg->prior == VP_TRAIN_PRIOR_ML ? 0.0 : cfg->z;
  guint K;

  for (guint s = 0; s < tr->seqs->len; s++) {
    const Seq *sq = g_ptr_array_index (tr->seqs, s);

    if (sq->T >= 2) {
      n_all += sq->T;
      U += sq->T - 1;
    }
  }

  /* PCA of the part's shapes over every frame of the usable sequences */
  fwd->prog.n_states = 0;
  if (!report (fwd, "pca"))
    return cancelled (error);
  shapes = g_new (double, (gsize) n_all * len);
  pos = 0;
  for (guint s = 0; s < tr->seqs->len; s++) {
    const Seq *sq = g_ptr_array_index (tr->seqs, s);

    if (sq->T < 2)
      continue;
    for (guint t = 0; t < sq->T; t++, pos++)
      for (guint k = 0; k < p->n_points; k++) {
        shapes[(gsize) pos * len + 2 * k] = sq->points[(gsize) t * 2 * P + 2 * p->points[k]];
        shapes[(gsize) pos * len + 2 * k + 1] = sq->points[(gsize) t * 2 * P + 2 * p->points[k] + 1];
      }
  }
  p->pca = vp_pca_fit (shapes, n_all, len, cfg->pca_components, cfg->pca_variance,
      MIN (cfg->pca_components == 0 && cfg->pca_max > 0 ? cfg->pca_max : len,
          MAX (n_all - 1, 1)));
  if (p->pca == NULL || p->pca->n_comp == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the %s never moves in the training data (no shape variation to model)",
        part_what (p->name));
    return FALSE;
  }
  p->C = p->pca->n_comp;
  Cq = p->C + p->Q;
  p->D = 2 * Cq;
  if (U < 2 * (p->D + 1)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "too few frames to train: %u usable frames (the first frame of each sequence has no "
        "velocity), but the %s model (%u PCA components%s) needs at least %u",
        U, p->name, p->C, p->Q ? " plus head pose" : "", 2 * (p->D + 1));
    return FALSE;
  }
  coef = g_new (double, (gsize) n_all * p->C);
  vp_pca_project (p->pca, shapes, n_all, coef);
  if (cfg->pca_components == 0 && cfg->pca_voice_share > 0 && p->C > 1
      && voice_test (tr, p, coef, zvoice, U, V)) {
    p->C = p->pca->n_comp;
    Cq = p->C + p->Q;
    p->D = 2 * Cq;
    vp_pca_project (p->pca, shapes, n_all, coef);
  }

  /* observations [x_t, x_t − x_{t−1}] for t ≥ 1 of each sequence */
  obs = g_new (double, (gsize) U * p->D);
  {
    guint row = 0, base = 0;
    g_autofree double *xprev = g_new (double, Cq), *xcur = g_new (double, Cq);

    for (guint s = 0; s < tr->seqs->len; s++) {
      const Seq *sq = g_ptr_array_index (tr->seqs, s);

      if (sq->T < 2)
        continue;
      for (guint t = 0; t < sq->T; t++) {
        memcpy (xcur, coef + (gsize) (base + t) * p->C, sizeof (double) * p->C);
        if (p->Q) {
          const float *ps = sq->pose + (gsize) t * N_POSE;

          xcur[p->C] = ps[0];
          xcur[p->C + 1] = ps[1];
          xcur[p->C + 2] = log (ps[2]);
          xcur[p->C + 3] = ps[3];
        }
        if (t > 0) {
          double *o = obs + (gsize) row++ * p->D;

          for (guint i = 0; i < Cq; i++) {
            o[i] = xcur[i];
            o[Cq + i] = xcur[i] - xprev[i];
          }
        }
        memcpy (xprev, xcur, sizeof (double) * Cq);
      }
      base += sq->T;
    }
  }

  if (cfg->network_hidden > 0) {   /* the voice network's targets (network_stage) */
    p->pos = g_new (double, (gsize) U * Cq);
    for (guint t = 0; t < U; t++)
      memcpy (p->pos + (gsize) t * Cq, obs + (gsize) t * p->D, sizeof (double) * Cq);
  }

  /* block scaling: one factor per group, pose positions centred */
  var = g_new0 (double, p->D);
  p->scale = g_new (double, p->D);
  p->offset = g_new0 (double, p->D);
  for (guint t = 0; t < U; t++)
    for (guint i = p->C; i < Cq; i++)
      p->offset[i] += obs[(gsize) t * p->D + i];
  for (guint i = p->C; i < Cq; i++)
    p->offset[i] /= U;
  for (guint t = 0; t < U; t++)
    for (guint i = 0; i < p->D; i++) {
      double e = obs[(gsize) t * p->D + i] - (i < Cq ? p->offset[i] : 0.0);

      var[i] += e * e / U;
    }
  for (guint blk = 0; blk < 2; blk++)
    for (guint g = 0; g < 4; g++) {
      double sum = 0.0, sc;
      guint cnt = 0;

      for (guint i = 0; i < Cq; i++)
        if (group_of (i, p->C) == g) {
          sum += var[blk * Cq + i];
          cnt++;
        }
      if (cnt == 0)
        continue;
      sc = sqrt (sum / cnt);
      if (!(sc > 1e-12)) {
        if (g == 0)
          g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
              "the %s never moves within a sequence (no velocity to model)",
              part_what (p->name));
        else
          g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
              "pose modelling is on, but the head %s never changes%s in the training data; "
              "train without pose", pose_group_names[g - 1], blk ? " within a sequence" : "");
        return FALSE;
      }
      for (guint i = 0; i < Cq; i++)
        if (group_of (i, p->C) == g)
          p->scale[blk * Cq + i] = sc;
    }
  data = vp_bw_data_new (p->D);
  {
    guint row = 0;

    for (guint t = 0; t < U; t++)
      for (guint i = 0; i < p->D; i++)
        obs[(gsize) t * p->D + i] = (obs[(gsize) t * p->D + i] - p->offset[i]) / p->scale[i];
    for (guint s = 0; s < tr->seqs->len; s++) {
      const Seq *sq = g_ptr_array_index (tr->seqs, s);

      if (sq->T < 2)
        continue;
      vp_bw_data_add (data, obs + (gsize) row * p->D, sq->T - 1);
      row += sq->T - 1;
    }
  }

  /* initial model and training */
  K = MIN (cfg->n_states, U / (p->D + 1));
  p->states_requested = cfg->n_states;
  if (!report (fwd, "init"))
    return cancelled (error);
  p->model = vp_bw_model_init (data, MAX (K, 1), cfg->seed + 0x632be5abu * index, error);
  if (p->model == NULL)
    return FALSE;
  vp_bw_config_init (&bc, z);
  bc.max_iterations = cfg->max_iterations;
  bc.anneal = cfg->anneal && z > 0.0;
  bc.cov_prior = cfg->cov_prior;
  fwd->prog.max_iterations = cfg->max_iterations;
  if (!vp_bw_train (&p->model, data, &bc, bw_progress, fwd, &p->res, error))
    return FALSE;

  /* diagnostics of the training path (ALGORITHMS §2.6) */
  {
    VpHmm *hmm = vp_bw_model_to_hmm (p->model, error);
    VpBwStats fs = { 0 };
    guint n = vp_bw_data_n_frames (data);

    if (hmm == NULL)
      return FALSE;
    if (!vp_bw_estep (p->model, data, &fs, error)) {
      vp_hmm_free (hmm);
      return FALSE;
    }
    p->entropy_rate = fs.path_entropy / n;
    p->marginal_entropy = fs.marginal_entropy / n;
    vp_bw_stats_clear (&fs);
    vp_hmm_perplexity (hmm, NULL, &p->pp_stat);
    vp_hmm_perplexity (hmm, p->res.stats.occ, &p->pp_occ);
    vp_hmm_free (hmm);
  }
  return TRUE;
}

/* Stores part p (trained) into the puppet part pp. */
static gboolean
store_part (const VpTrain *tr, Part *p, VpPuppetPart *pp, const double *zvoice, guint U,
            guint V, GError **error)
{
  const VpBwModel *m = p->model;
  guint K = m->n_states, D = p->D, len = 2 * p->n_points;
  g_autofree double *pi = g_new (double, K);
  VpRemapConfig rc;
  double occ_sum = 0.0;

  vp_puppet_part_init (pp, p->name, p->n_points, p->C, p->Q, K, V);
  memcpy (pp->points, p->points, sizeof (guint) * p->n_points);
  memcpy (pp->basis, p->pca->basis, sizeof (double) * p->C * len);
  for (guint k = 0; k < p->C; k++)
    pp->basis_sd[k] = sqrt (MAX (p->pca->variance[k], 0.0));

  /* a novel utterance may begin in any state: π = training occupancy */
  for (guint j = 0; j < K; j++)
    occ_sum += p->res.stats.occ[j];
  for (guint j = 0; j < K; j++)
    pi[j] = occ_sum > 0.0 ? p->res.stats.occ[j] / occ_sum : 1.0 / K;
  {
    /* A state that training never saw left (typically the silence every
     * training sentence ends in: each sentence is its own sequence) is
     * absorbing in the estimate, and would trap a new utterance. Such a
     * row leaves with the rate at which training sequences ended there,
     * e_i / N_i, to the start distribution π; other rows keep their
     * (sparse) estimate. */
    g_autofree double *a = g_memdup2 (m->a, sizeof (double) * K * K);
    g_autofree double *ends = g_new0 (double, K);
    guint row = 0;

    for (guint s = 0; s < tr->seqs->len; s++) {
      const Seq *sq = g_ptr_array_index (tr->seqs, s);

      if (sq->T < 2)
        continue;
      row += sq->T - 1;
      for (guint j = 0; j < K; j++)
        ends[j] += p->res.stats.gamma[(gsize) (row - 1) * K + j];
    }
    for (guint i = 0; i < K; i++) {
      double occ = p->res.stats.occ[i], leave;

      if (a[i * K + i] < 1.0 - 1e-9 || occ <= 0.0)
        continue;
      leave = CLAMP (ends[i] / occ, 1e-3, 1.0);
      for (guint j = 0; j < K; j++)
        a[i * K + j] = leave * pi[j] + (j == i ? 1.0 - leave : 0.0);
    }
    pp->hmm = vp_hmm_new_dense (K, pi, a);
  }

  for (guint j = 0; j < K; j++) {
    const VpGaussian *g = &m->gauss[j];
    VpGaussian *o = &pp->face[j];

    for (guint i = 0; i < D; i++)
      o->mean[i] = p->offset[i] + p->scale[i] * g->mean[i];
    for (guint i = 0; i < D; i++)
      for (guint k = 0; k <= i; k++)
        o->cov[i * D + k] = o->cov[k * D + i] = (p->scale[i] * p->scale[k]) * g->cov[i * D + k];
  }

  vp_remap_config_init (&rc);
  rc.z = tr->cfg.prior == VP_TRAIN_PRIOR_ML ? 0.0 : tr->cfg.z;
  rc.loading = tr->cfg.voice_loading;
  return vp_remap_gaussians (p->res.stats.gamma, U, K, zvoice, V, &rc, pp->voice, error);
}

static GVariant *
double_array (const GArray *a)
{
  return g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, a->data, a->len, sizeof (double));
}

static GVariant *
part_metadata (const Part *p)
{
  GVariantDict d;
  VpHmm *hmm = vp_bw_model_to_hmm (p->model, NULL);
  guint nnz = hmm != NULL ? vp_hmm_nnz (hmm) : 0;

  vp_hmm_free (hmm);
  g_variant_dict_init (&d, NULL);
  g_variant_dict_insert (&d, "name", "s", p->name);
  g_variant_dict_insert (&d, "states-requested", "u", p->states_requested);
  g_variant_dict_insert (&d, "states-initial", "u", p->res.states_initial);
  g_variant_dict_insert (&d, "states-final", "u", p->res.states_final);
  g_variant_dict_insert (&d, "states-deleted", "u", p->res.states_deleted);
  g_variant_dict_insert (&d, "transitions", "u", nnz);
  g_variant_dict_insert (&d, "transitions-trimmed", "u", p->res.transitions_trimmed);
  g_variant_dict_insert (&d, "iterations", "u", p->res.iterations);
  g_variant_dict_insert (&d, "converged", "b", p->res.converged);
  g_variant_dict_insert_value (&d, "log-posterior", double_array (p->res.log_posterior));
  g_variant_dict_insert_value (&d, "log-likelihood", double_array (p->res.log_likelihood));
  g_variant_dict_insert (&d, "perplexity", "d", p->pp_stat.perplexity);
  g_variant_dict_insert (&d, "perplexity-occupancy", "d", p->pp_occ.perplexity);
  g_variant_dict_insert (&d, "transition-entropy", "d", p->pp_stat.entropy_bits);
  g_variant_dict_insert (&d, "context", "d", p->pp_stat.context);
  g_variant_dict_insert (&d, "context-occupancy", "d", p->pp_occ.context);
  g_variant_dict_insert (&d, "entropy-rate", "d", p->entropy_rate);
  g_variant_dict_insert (&d, "marginal-entropy", "d", p->marginal_entropy);
  g_variant_dict_insert (&d, "pca-components", "u", p->C);
  g_variant_dict_insert (&d, "pca-variance", "d", p->pca->kept_fraction);
  if (p->pca_r2 != NULL) {
    g_variant_dict_insert (&d, "pca-candidates", "u", p->pca_candidates);
    g_variant_dict_insert_value (&d, "pca-voice-r2", g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE,
        p->pca_r2, p->pca_candidates, sizeof (double)));
    g_variant_dict_insert_value (&d, "pca-voice-shares", g_variant_new_fixed_array (
        G_VARIANT_TYPE_DOUBLE, p->pca_share, p->pca_candidates, sizeof (double)));
    g_variant_dict_insert (&d, "pca-voice-share-min", "d", p->pca_share_min);
    g_variant_dict_insert (&d, "pca-voice-predicted", "d", p->pca_predicted);
    g_variant_dict_insert (&d, "pca-voice-dims", "u", p->pca_voice_dims);
    g_variant_dict_insert_value (&d, "pca-voice-kept", g_variant_new_fixed_array (
        G_VARIANT_TYPE_UINT32, p->pca_kept->data, p->pca_kept->len, sizeof (guint32)));
  }
  return g_variant_dict_end (&d);
}

/* Rows of the spliced context, made on demand (vp_remap_fit_lda_rows). */
typedef struct {
  const VpTrain *tr;
  const double *vmean, *vstd;
  guint s, t;        /* the next row's sequence and frame (rows are asked for in order) */
  guint next;        /* index of that row */
} SpliceCursor;

static void
splice_rows (guint first, guint n, gpointer user_data, double *x)
{
  SpliceCursor *c = user_data;
  const VpTrainConfig *cfg = &c->tr->cfg;
  guint V = cfg->voice_dims, m = cfg->n_context, D = m * V;

  g_assert (first == c->next);
  for (guint r = 0; r < n; r++) {
    const Seq *sq = g_ptr_array_index (c->tr->seqs, c->s);

    while (c->t >= sq->T) {   /* next sequence with a used frame (frames t ≥ 1) */
      c->s++;
      c->t = 1;
      sq = g_ptr_array_index (c->tr->seqs, c->s);
    }
    for (guint k = 0; k < m; k++) {
      gint64 tt = CLAMP ((gint64) c->t + cfg->context_offsets[k], 0, (gint64) sq->T - 1);

      for (guint i = 0; i < V; i++)
        x[(gsize) r * D + k * V + i] = (sq->voice[(gsize) tt * V + i] - c->vmean[i]) / c->vstd[i];
    }
    c->t++;
  }
  c->next += n;
}

/* The spliced-context front end (VpTrainConfig.context_*): row t of the
 * used frames gets [z_{t+o_1}; …; z_{t+o_m}], z the voice z-scored with
 * vmean/vstd and neighbours clamped to the sequence's frames 0..T−1 —
 * exactly what vp_analyzer computes at run time on an utterance. LDA on the
 * facial occupancy of all parts (their γ side by side), the projected
 * features z-scored into the puppet's voice_mean/std and *zvoice (replaced,
 * U × context dims), the voice config given the "context-*" keys. The
 * energy index and silence threshold keep referring to the raw features
 * (z-scored with context-mean/std = vmean/vstd), as the analyzer reads them. */
static gboolean
context_front_end (const VpTrain *tr, const Part *parts, guint n_parts, guint U,
                   const double *vmean, const double *vstd, VpPuppet *pp, double **zvoice,
                   GError **error)
{
  const VpTrainConfig *cfg = &tr->cfg;
  guint V = cfg->voice_dims, m = cfg->n_context, D = m * V, Kt = 0, od, row = 0;
  g_autofree double *x = NULL, *g = NULL, *proj = NULL, *y = NULL, *pmean = NULL, *pstd = NULL;
  g_autofree gint32 *o = g_new (gint32, m);
  GVariantDict d;

  od = MIN (cfg->context_dims, D);
  for (guint q = 0; q < n_parts; q++)
    Kt += parts[q].model->n_states;
  g = g_new (double, (gsize) U * Kt);
  for (guint t = 0, off = 0; t < U; t++, off = 0)
    for (guint q = 0; q < n_parts; q++) {
      guint K = parts[q].model->n_states;

      memcpy (g + (gsize) t * Kt + off, parts[q].res.stats.gamma + (gsize) t * K,
          sizeof (double) * K);
      off += K;
    }
  proj = g_new (double, (gsize) od * D);
  {
    SpliceCursor cur = { tr, vmean, vstd, 0, 1, 0 };

    if (!vp_remap_fit_lda_rows (g, U, Kt, splice_rows, &cur, D, od, cfg->context_reg, proj, error))
      return FALSE;
    g_assert (cur.next == U);
  }
  /* the projected features, spliced again chunk by chunk */
  y = g_new (double, (gsize) U * od);
  {
    const guint C = 256;
    SpliceCursor cur = { tr, vmean, vstd, 0, 1, 0 };

    x = g_new (double, (gsize) C * D);
    for (row = 0; row < U; row += C) {
      guint nb = MIN (C, U - row);

      splice_rows (row, nb, &cur, x);
      cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) nb, (int) od, (int) D, 1.0, x,
          (int) D, proj, (int) D, 0.0, y + (gsize) row * od, (int) od);
    }
  }
  pmean = g_new (double, od);
  pstd = g_new (double, od);
  vp_zscore_fit (y, U, od, pmean, pstd);
  for (guint t = 0; t < U; t++)
    for (guint i = 0; i < od; i++)
      y[(gsize) t * od + i] = (y[(gsize) t * od + i] - pmean[i]) / pstd[i];

  for (guint k = 0; k < m; k++)
    o[k] = cfg->context_offsets[k];
  g_variant_dict_init (&d, pp->voice_config);
  g_variant_dict_insert_value (&d, "context-offsets",
      g_variant_new_fixed_array (G_VARIANT_TYPE_INT32, o, m, sizeof (gint32)));
  g_variant_dict_insert_value (&d, "context-mean",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, vmean, V, sizeof (double)));
  g_variant_dict_insert_value (&d, "context-std",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, vstd, V, sizeof (double)));
  g_variant_dict_insert_value (&d, "context-projection",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, proj, (gsize) od * D, sizeof (double)));
  g_clear_pointer (&pp->voice_config, g_variant_unref);
  pp->voice_config = g_variant_ref_sink (g_variant_dict_end (&d));
  pp->voice_dims = od;
  pp->voice_mean = g_steal_pointer (&pmean);
  pp->voice_std = g_steal_pointer (&pstd);
  g_free (*zvoice);
  *zvoice = g_steal_pointer (&y);
  return TRUE;
}

/* ---- the voice network ---- */

typedef struct {
  const VpTrain *tr;
  const double *vmean, *vstd;
  const guint *seq_of, *t_of;   /* used frame → sequence, frame */
} NetRows;

static void
net_row (guint64 r, gpointer user_data, double *x)
{
  const NetRows *nr = user_data;
  const VpTrainConfig *cfg = &nr->tr->cfg;
  const Seq *sq = g_ptr_array_index (nr->tr->seqs, nr->seq_of[r]);
  guint V = cfg->voice_dims;

  for (guint k = 0; k < cfg->n_network; k++) {
    gint64 tt = CLAMP ((gint64) nr->t_of[r] + cfg->network_offsets[k], 0, (gint64) sq->T - 1);

    for (guint i = 0; i < V; i++)
      x[(gsize) k * V + i] = (sq->voice[(gsize) tt * V + i] - nr->vmean[i]) / nr->vstd[i];
  }
}

static gboolean
net_progress (guint epoch, gpointer user_data)
{
  ProgressFwd *f = user_data;

  f->prog.iteration = epoch;
  return report (f, "network");
}

/* Trains the voice network on the used frames (inputs: the voice z-scored
 * with vmean/vstd and spliced at the network offsets, clamped to each
 * sequence, as vp_analyzer splices an utterance; targets: the positions of
 * every part side by side, standardised) and stores it in the voice config. */
static gboolean
network_stage (const VpTrain *tr, const Part *parts, guint n_parts, guint U,
               const double *vmean, const double *vstd, VpPuppet *pp, ProgressFwd *fwd,
               GError **error)
{
  const VpTrainConfig *cfg = &tr->cfg;
  guint V = cfg->voice_dims, G = 0, Din = cfg->n_network * V;
  g_autofree guint *seq_of = g_new (guint, U), *t_of = g_new (guint, U);
  g_autofree double *y = NULL, *ymean = NULL, *ysd = NULL, *resid = NULL;
  g_autofree gint32 *o = g_new (gint32, cfg->n_network);
  g_autoptr (VpMlp) mlp = NULL;
  VpMlpConfig mc;
  NetRows nr = { tr, vmean, vstd, seq_of, t_of };
  guint row = 0;

  for (guint q = 0; q < n_parts; q++)
    G += parts[q].C + parts[q].Q;
  for (guint s = 0; s < tr->seqs->len; s++) {
    const Seq *sq = g_ptr_array_index (tr->seqs, s);

    for (guint t = 1; sq->T >= 2 && t < sq->T; t++, row++) {
      seq_of[row] = s;
      t_of[row] = t;
    }
  }
  g_assert (row == U);
  y = g_new (double, (gsize) U * G);
  for (guint q = 0, off = 0; q < n_parts; off += parts[q].C + parts[q].Q, q++) {
    guint Cq = parts[q].C + parts[q].Q;

    for (guint t = 0; t < U; t++)
      memcpy (y + (gsize) t * G + off, parts[q].pos + (gsize) t * Cq, sizeof (double) * Cq);
  }
  ymean = g_new (double, G);
  ysd = g_new (double, G);
  vp_zscore_fit (y, U, G, ymean, ysd);
  for (guint t = 0; t < U; t++)
    for (guint a = 0; a < G; a++)
      y[(gsize) t * G + a] = (y[(gsize) t * G + a] - ymean[a]) / ysd[a];

  vp_mlp_config_init (&mc);
  mc.hidden = cfg->network_hidden;
  mc.epochs = cfg->network_epochs;
  mc.seed = cfg->seed ^ 0x6e6574u;
  mc.progress = net_progress;
  mc.progress_data = fwd;
  fwd->prog.max_iterations = cfg->network_epochs;
  mlp = vp_mlp_train (&mc, Din, G, U, net_row, &nr, y, error);
  if (mlp == NULL)
    return FALSE;

  /* residual variance on the training frames, in position units */
  resid = g_new0 (double, G);
  {
    const guint C = 256;
    g_autofree double *x = g_new (double, (gsize) C * Din), *h = g_new (double, (gsize) C * mlp->n_hidden);
    g_autofree double *yp = g_new (double, (gsize) C * G);

    for (guint r0 = 0; r0 < U; r0 += C) {
      guint nb = MIN (C, U - r0);

      for (guint r = 0; r < nb; r++)
        net_row (r0 + r, &nr, x + (gsize) r * Din);
      vp_mlp_forward (mlp, x, nb, yp, h);
      for (guint r = 0; r < nb; r++)
        for (guint a = 0; a < G; a++) {
          double e = (yp[(gsize) r * G + a] - y[(gsize) (r0 + r) * G + a]) * ysd[a];

          resid[a] += e * e / U;
        }
    }
  }
  for (guint a = 0; a < G; a++)
    resid[a] = MAX (resid[a], 1e-12 * ysd[a] * ysd[a]);
  {
    gboolean finite = TRUE;
    gsize nw1 = (gsize) mlp->n_hidden * Din, nw2 = (gsize) G * mlp->n_hidden;

    for (gsize i = 0; finite && i < nw1; i++)
      finite = isfinite (mlp->w1[i]);
    for (gsize i = 0; finite && i < nw2; i++)
      finite = isfinite (mlp->w2[i]);
    for (guint i = 0; finite && i < mlp->n_hidden; i++)
      finite = isfinite (mlp->b1[i]);
    for (guint a = 0; finite && a < G; a++)
      finite = isfinite (mlp->b2[a]) && isfinite (resid[a]) && isfinite (ymean[a])
          && isfinite (ysd[a]) && ysd[a] > 0 && isfinite (cfg->network_weight / resid[a]);
    if (!finite) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
          "the voice network did not converge (weights or residual not finite); "
          "train without it (network=0)");
      return FALSE;
    }
  }

  for (guint k = 0; k < cfg->n_network; k++)
    o[k] = cfg->network_offsets[k];
  vp_puppet_set_network (pp, &(VpPuppetNetwork) {
      .n_offsets = cfg->n_network, .offsets = o, .in_dims = V, .in_mean = vmean,
      .in_std = vstd, .hidden = mlp->n_hidden, .outputs = G, .w1 = mlp->w1, .b1 = mlp->b1,
      .w2 = mlp->w2, .b2 = mlp->b2, .out_mean = ymean, .out_scale = ysd, .residual = resid,
      .weight = cfg->network_weight });
  return TRUE;
}

VpPuppet *
vp_train_run (VpTrain *tr, VpTrainProgressFunc func, gpointer user_data, GError **error)
{
  const VpTrainConfig *cfg = &tr->cfg;
  guint P = cfg->n_points, V = cfg->voice_dims, n_parts = cfg->split ? 2 : 1, U = 0, n_seq = 0;
  g_autoptr (VpPuppet) pp = NULL;
  g_autofree guint *ids = g_new (guint, MAX (P, VP_IBUG68_N_POINTS));
  g_autofree double *voice = NULL, *zvoice = NULL, *vmean = NULL, *vstd = NULL;
  Part parts[2];
  ProgressFwd fwd = { func, user_data, { 0 } };
  gboolean known_layout;
  gboolean ok = FALSE;

  memset (parts, 0, sizeof (parts));
  fwd.prog.n_parts = n_parts;
  for (guint s = 0; s < tr->seqs->len; s++) {
    const Seq *sq = g_ptr_array_index (tr->seqs, s);

    if (sq->T >= 2) {
      U += sq->T - 1;
      n_seq++;
    }
  }
  if (U == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "no training data: no sequence of at least 2 synchronised face and voice frames");
    return NULL;
  }

  /* layout and parts */
  known_layout = vp_layout_subset (tr->layout, NULL) == P;
  if (known_layout)
    vp_layout_subset (tr->layout, ids);
  else
    for (guint i = 0; i < P; i++)
      ids[i] = i;
  if (!cfg->split) {
    parts[0].name = "face";
    parts[0].n_points = P;
    parts[0].points = g_new (guint, P);
    for (guint i = 0; i < P; i++)
      parts[0].points[i] = i;
  } else {
    static const char *const names[2] = { "upper", "lower" };

    if (!known_layout) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "cannot split a face of layout '%s' with %u points into upper and lower parts "
          "(an iBUG-68 layout or subset is needed)", tr->layout, P);
      return NULL;
    }
    for (guint q = 0; q < 2; q++) {
      guint sub[VP_IBUG68_N_POINTS], n_sub = vp_layout_subset (names[q], sub);

      parts[q].name = names[q];
      parts[q].points = g_new (guint, P);
      for (guint i = 0; i < P; i++)
        for (guint k = 0; k < n_sub; k++)
          if (ids[i] == sub[k])
            parts[q].points[parts[q].n_points++] = i;
      if (parts[q].n_points == 0) {
        g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
            "cannot split the face: layout '%s' has no %s-face points", tr->layout, names[q]);
        goto out;
      }
    }
  }
  parts[0].Q = cfg->pose ? N_POSE : 0;

  /* z-scored voice of the used frames (t ≥ 1 of each sequence) */
  voice = g_new (double, (gsize) U * V);
  zvoice = g_new (double, (gsize) U * V);
  vmean = g_new (double, V);
  vstd = g_new (double, V);
  {
    guint row = 0;

    for (guint s = 0; s < tr->seqs->len; s++) {
      const Seq *sq = g_ptr_array_index (tr->seqs, s);

      for (guint t = 1; t < sq->T; t++, row++)
        for (guint i = 0; i < V; i++)
          voice[(gsize) row * V + i] = sq->voice[(gsize) t * V + i];
    }
  }
  vp_zscore_fit (voice, U, V, vmean, vstd);
  for (guint t = 0; t < U; t++)
    for (guint i = 0; i < V; i++)
      zvoice[(gsize) t * V + i] = (voice[(gsize) t * V + i] - vmean[i]) / vstd[i];

  for (guint q = 0; q < n_parts; q++) {
    fwd.prog.part = q;
    fwd.prog.part_name = parts[q].name;
    fwd.prog.iteration = 0;
    if (!train_part (tr, &parts[q], q, zvoice, V, &fwd, error))
      goto out;
  }

  /* the puppet */
  fwd.prog.iteration = 0;
  if (!report (&fwd, "remap")) {
    cancelled (error);
    goto out;
  }
  pp = vp_puppet_new ();
  pp->fps_n = cfg->fps_n;
  pp->fps_d = cfg->fps_d;
  pp->layout = g_strdup (tr->layout);
  pp->n_points = P;
  pp->point_ids = g_memdup2 (ids, sizeof (guint) * P);
  pp->mean_face = g_new0 (double, 2 * P);
  for (guint q = 0; q < n_parts; q++)
    for (guint k = 0; k < parts[q].n_points; k++) {
      pp->mean_face[2 * parts[q].points[k]] = parts[q].pca->mean[2 * k];
      pp->mean_face[2 * parts[q].points[k] + 1] = parts[q].pca->mean[2 * k + 1];
    }
  pp->voice_dims = V;
  pp->voice_kinds = g_strdup (tr->voice_kinds);
  pp->voice_config = voice_config_complete (tr, voice, U, vmean, vstd);
  if (cfg->n_context > 0) {
    if (!context_front_end (tr, parts, n_parts, U, vmean, vstd, pp, &zvoice, error))
      goto out;
  } else {
    pp->voice_mean = g_steal_pointer (&vmean);
    pp->voice_std = g_steal_pointer (&vstd);
  }
  vp_puppet_alloc_parts (pp, n_parts);
  for (guint q = 0; q < n_parts; q++)
    if (!store_part (tr, &parts[q], &pp->parts[q], zvoice, U, pp->voice_dims, error))
      goto out;
  if (cfg->network_hidden > 0) {
    /* the raw features' z-score: context-mean/std, or the plain voice_mean/std */
    const double *nm = vmean != NULL ? vmean : pp->voice_mean;
    const double *ns = vstd != NULL ? vstd : pp->voice_std;

    if (!network_stage (tr, parts, n_parts, U, nm, ns, pp, &fwd, error))
      goto out;
  }

  {
    GVariantDict meta;
    GVariantBuilder pb;
    guint s0 = 0, s1 = 0;

    g_variant_builder_init (&pb, G_VARIANT_TYPE ("aa{sv}"));
    for (guint q = 0; q < n_parts; q++) {
      s0 += parts[q].res.states_initial;
      s1 += parts[q].res.states_final;
      g_variant_builder_add_value (&pb, part_metadata (&parts[q]));
    }
    g_variant_dict_init (&meta, NULL);
    g_variant_dict_insert (&meta, "source", "s", "vptrain");
    g_variant_dict_insert (&meta, "frames", "t", (guint64) U);
    g_variant_dict_insert (&meta, "sequences", "u", n_seq);
    g_variant_dict_insert (&meta, "prior", "s", cfg->prior == VP_TRAIN_PRIOR_ML ? "ml" : "entropic");
    g_variant_dict_insert (&meta, "z", "d", cfg->prior == VP_TRAIN_PRIOR_ML ? 0.0 : cfg->z);
    g_variant_dict_insert (&meta, "annealed", "b", cfg->anneal && cfg->prior != VP_TRAIN_PRIOR_ML);
    g_variant_dict_insert (&meta, "seed", "u", cfg->seed);
    g_variant_dict_insert (&meta, "states-initial", "u", s0);
    g_variant_dict_insert (&meta, "states-final", "u", s1);
    g_variant_dict_insert_value (&meta, "log-posterior", double_array (parts[0].res.log_posterior));
    g_variant_dict_insert (&meta, "perplexity", "d", parts[0].pp_stat.perplexity);
    g_variant_dict_insert (&meta, "perplexity-occupancy", "d", parts[0].pp_occ.perplexity);
    g_variant_dict_insert (&meta, "context", "d", parts[0].pp_stat.context);
    g_variant_dict_insert (&meta, "entropy-rate", "d", parts[0].entropy_rate);
    g_variant_dict_insert_value (&meta, "parts", g_variant_builder_end (&pb));
    pp->metadata = g_variant_ref_sink (g_variant_dict_end (&meta));
  }

  if (!vp_puppet_validate (pp, error))
    goto out;
  fwd.prog.n_states = vp_puppet_total_states (pp);
  ok = TRUE;

out:
  for (guint q = 0; q < 2; q++)
    part_clear (&parts[q]);
  if (!ok)
    return NULL;
  report (&fwd, "done");
  return g_steal_pointer (&pp);
}
