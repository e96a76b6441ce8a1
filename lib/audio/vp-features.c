/* voicepuppet — the streaming feature analyser. */
#include "vp-features.h"
#include "vp-bands.h"
#include "vp-formants.h"
#include "vp-frame.h"
#include "vp-lpc.h"
#include "vp-plp.h"
#include "core/vp-error.h"

#include <math.h>
#include <string.h>

#define N_FORMANTS 3
#define FORMANTS_N_OUT (2 * N_FORMANTS + 1)
/* Used until a frame with three formants is seen (neutral vowel). */
static const double formant_default_f[N_FORMANTS] = { 500.0, 1500.0, 2500.0 };
static const double formant_default_b[N_FORMANTS] = { 100.0, 100.0, 100.0 };
/* Mean-square level of the pre-emphasised, windowed frame (re full scale)
 * below which the formants are flagged invalid: −80 dB. */
#define FORMANT_MIN_POWER 1e-8
/* Added to r_0 in any case, so that Levinson never sees r_0 = 0. */
#define LPC_R0_FLOOR 1e-20

/* Bit positions of the groups (VP_FEATURE_X == 1 << G_X). */
enum { G_LPC, G_LPC_CEPSTRA, G_RASTA_PLP, G_PLP, G_FORMANTS, G_BANDS };
G_STATIC_ASSERT (VP_FEATURE_BANDS == 1 << G_BANDS && VP_FEATURE_LPC == 1 << G_LPC);

static const gchar *kind_names[VP_FEATURE_N_KINDS] = {
  "lpc", "lpc-cepstra", "rasta-plp", "plp", "formants", "bands",
};

struct VpFeatures {
  VpFeaturesConfig cfg;        /* resolved */
  guint    ra;                 /* analysis rate */
  guint    p;                  /* LPC order */
  guint    n_dims;
  gint     group_off[VP_FEATURE_N_KINDS];
  gchar  **names;              /* n_dims + 1, NULL-terminated */
  gint64   off_samples;        /* av_offset at the analysis rate */

  VpResampler  *rs;           /* NULL when analysing at the input rate as it is */
  VpSampleQueue sig;           /* analysis-rate signal */
  guint64  n_in;               /* input samples */
  gboolean flushed;
  guint64  n_sig_total;        /* analysis samples in the stream, once flushed */
  guint64  n_frames_total;     /* output frames in the stream, once flushed */
  guint64  k_next;             /* next output frame to compute (counted from the restart) */
  guint64  first_index;        /* frame number of k = 0 */
  double   lead;               /* seconds from the first sample to frame k = 0 */

  /* LPC / formants */
  guint    lpc_len;
  double  *lpc_win;
  double   lpc_sw2;            /* Σ w² of the LPC window */
  double   lpc_r0_add;         /* LPC_R0_FLOOR + σ² Σ w² */
  double  *lpc_buf;            /* lpc_len + 1: the samples from one before the window */
  double  *lpc_pre;            /* lpc_len: pre-emphasised and windowed */
  double   last_f[N_FORMANTS], last_b[N_FORMANTS];
  double   roots_re[VP_LPC_MAX_ORDER], roots_im[VP_LPC_MAX_ORDER];
  gboolean have_roots;         /* previous frame's roots seed the next search */

  /* bands */
  VpBands *bands;
  double  *bands_buf;

  /* (RASTA-)PLP at a 100 Hz hop */
  VpPlp   *plp;
  guint    plp_len, plp_hop, n_ceps;
  double  *plp_buf;
  guint64  j_next;             /* next PLP frame to compute */
  guint64  plp_first;          /* index of the first stored PLP frame */
  GArray  *plp_frames;         /* double, 2 × n_ceps per frame: rasta then plp */

  /* completed output */
  GArray  *out;                /* float, n_dims per frame */
  GArray  *out_index;          /* guint64 */
  guint    out_head;           /* frames already pulled from the front */
};

void
vp_features_config_init (VpFeaturesConfig *cfg)
{
  memset (cfg, 0, sizeof *cfg);
  cfg->sample_rate = 16000;
  cfg->analysis_rate = VP_FEATURES_DEFAULT_ANALYSIS_RATE;
  cfg->fps_n = 30000;
  cfg->fps_d = 1001;
  cfg->kinds = VP_FEATURE_DEFAULT;
  cfg->lpc_order = 0;
  cfg->plp_order = VP_PLP_DEFAULT_ORDER;
  cfg->av_offset = 0.0;
  cfg->preemphasis = VP_FEATURES_DEFAULT_PREEMPHASIS;
  cfg->lpc_noise_floor = VP_FEATURES_DEFAULT_LPC_NOISE_FLOOR;
  cfg->lpc_noise_level = VP_FEATURES_DEFAULT_LPC_NOISE_LEVEL;
}

const gchar *
vp_feature_kind_name (VpFeatureKind kind)
{
  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++)
    if (kind == (1u << i))
      return kind_names[i];
  return NULL;
}

gchar *
vp_feature_kinds_to_string (guint kinds)
{
  GString *s = g_string_new (NULL);

  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++)
    if (kinds & (1u << i))
      g_string_append_printf (s, "%s%s", s->len ? "," : "", kind_names[i]);
  return g_string_free (s, FALSE);
}

gboolean
vp_feature_kinds_from_string (const gchar *str, guint *kinds, GError **error)
{
  gchar **parts;
  guint k = 0;

  g_return_val_if_fail (str != NULL, FALSE);
  parts = g_strsplit_set (str, ",+|", -1);
  for (guint i = 0; parts[i]; i++) {
    gchar *name = g_strstrip (parts[i]);
    gboolean found = FALSE;

    if (!*name)
      continue;
    if (!g_ascii_strcasecmp (name, "all")) {
      k |= VP_FEATURE_ALL;
      continue;
    }
    if (!g_ascii_strcasecmp (name, "default")) {
      k |= VP_FEATURE_DEFAULT;
      continue;
    }
    for (guint j = 0; j < VP_FEATURE_N_KINDS; j++)
      if (!g_ascii_strcasecmp (name, kind_names[j])) {
        k |= 1u << j;
        found = TRUE;
      }
    if (!found) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                   "Unknown feature group '%s' (known: lpc, lpc-cepstra, rasta-plp, plp, formants, bands)",
                   name);
      g_strfreev (parts);
      return FALSE;
    }
  }
  g_strfreev (parts);
  if (k == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "No feature group in '%s'", str);
    return FALSE;
  }
  *kinds = k;
  return TRUE;
}

/* Fill defaults and check; FALSE with an error message if invalid. */
static gboolean
config_resolve (const VpFeaturesConfig *in, VpFeaturesConfig *out, GError **error)
{
  *out = *in;
  if (out->sample_rate < 1000 || out->sample_rate > 384000) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                 "Sample rate %u Hz outside 1000..384000", out->sample_rate);
    return FALSE;
  }
  if (out->analysis_rate == 0)
    out->analysis_rate = out->sample_rate;
  if (out->analysis_rate < 4000 || out->analysis_rate > 192000) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                 "Analysis rate %u Hz outside 4000..192000", out->analysis_rate);
    return FALSE;
  }
  if (out->fps_n <= 0 || out->fps_d <= 0 ||
      (double) out->fps_n / out->fps_d > 0.5 * out->analysis_rate) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "Invalid frame rate %d/%d",
                 out->fps_n, out->fps_d);
    return FALSE;
  }
  if (out->kinds == 0 || (out->kinds & ~VP_FEATURE_ALL)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "Invalid feature kinds 0x%x", out->kinds);
    return FALSE;
  }
  if (out->lpc_order == 0)
    out->lpc_order = MIN (2 + out->analysis_rate / 1000, VP_LPC_MAX_ORDER);
  if (out->lpc_order > VP_LPC_MAX_ORDER ||
      out->lpc_order >= (guint) lround (VP_FEATURES_LPC_WINDOW_S * out->analysis_rate)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "LPC order %u outside 1..%u",
                 out->lpc_order, VP_LPC_MAX_ORDER);
    return FALSE;
  }
  if (out->plp_order == 0)
    out->plp_order = VP_PLP_DEFAULT_ORDER;
  if (out->plp_order >= vp_plp_n_bands (out->analysis_rate) || out->plp_order >= VP_LPC_MAX_ORDER) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                 "PLP order %u must be below the %u Bark bands at %u Hz", out->plp_order,
                 vp_plp_n_bands (out->analysis_rate), out->analysis_rate);
    return FALSE;
  }
  if (!isfinite (out->av_offset) || fabs (out->av_offset) > 10.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "A/V offset must be within ±10 s");
    return FALSE;
  }
  if (!isfinite (out->preemphasis) || out->preemphasis < 0.0 || out->preemphasis >= 1.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "Pre-emphasis must be in [0, 1)");
    return FALSE;
  }
  if (!isfinite (out->lpc_noise_floor) || out->lpc_noise_floor < 0.0 || out->lpc_noise_floor > 1.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "LPC noise floor must be in [0, 1]");
    return FALSE;
  }
  if (!isfinite (out->lpc_noise_level) || out->lpc_noise_level < 0.0 || out->lpc_noise_level > 1.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "LPC noise level must be in [0, 1]");
    return FALSE;
  }
  return TRUE;
}

static guint
group_dims (guint kind_bit, const VpFeaturesConfig *c)
{
  switch (1u << kind_bit) {
    case VP_FEATURE_LPC:         return c->lpc_order + 1;
    case VP_FEATURE_LPC_CEPSTRA: return c->lpc_order;
    case VP_FEATURE_RASTA_PLP:   return c->plp_order + 1;
    case VP_FEATURE_PLP:         return c->plp_order + 1;
    case VP_FEATURE_FORMANTS:    return FORMANTS_N_OUT;
    case VP_FEATURE_BANDS:       return VP_BANDS_N_OUT;
  }
  return 0;
}

guint
vp_features_config_n_dims (const VpFeaturesConfig *cfg)
{
  VpFeaturesConfig c;
  guint n = 0;

  if (!config_resolve (cfg, &c, NULL))
    return 0;
  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++)
    if (c.kinds & (1u << i))
      n += group_dims (i, &c);
  return n;
}

gint
vp_features_config_group_offset (const VpFeaturesConfig *cfg, VpFeatureKind kind)
{
  VpFeaturesConfig c;
  guint off = 0;

  if (!config_resolve (cfg, &c, NULL))
    return -1;
  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++) {
    if (!(c.kinds & (1u << i)))
      continue;
    if (kind == (1u << i))
      return (gint) off;
    off += group_dims (i, &c);
  }
  return -1;
}

static void
make_names (VpFeatures *f)
{
  GPtrArray *a = g_ptr_array_new ();
  static const gchar *fmt_names[FORMANTS_N_OUT] = { "F1", "F2", "F3", "B1", "B2", "B3", "valid" };
  static const gchar *band_names[VP_BANDS_N_OUT] = { "E_low", "E_mid", "E_tot", "voicing" };

  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++) {
    guint kind = 1u << i, n = group_dims (i, &f->cfg);

    if (!(f->cfg.kinds & kind))
      continue;
    for (guint d = 0; d < n; d++) {
      gchar *s = NULL;

      switch (kind) {
        case VP_FEATURE_LPC:
          s = d == 0 ? g_strdup ("lpc.lnG") : g_strdup_printf ("lpc.a%u", d);
          break;
        case VP_FEATURE_LPC_CEPSTRA:
          s = g_strdup_printf ("lpc-cepstra.c%u", d + 1);
          break;
        case VP_FEATURE_RASTA_PLP:
        case VP_FEATURE_PLP:
          s = g_strdup_printf ("%s.c%u", kind_names[i], d);
          break;
        case VP_FEATURE_FORMANTS:
          s = g_strdup_printf ("formants.%s", fmt_names[d]);
          break;
        case VP_FEATURE_BANDS:
          s = g_strdup_printf ("bands.%s", band_names[d]);
          break;
      }
      g_ptr_array_add (a, s);
    }
  }
  g_ptr_array_add (a, NULL);
  f->names = (gchar **) g_ptr_array_free (a, FALSE);
}

VpFeatures *
vp_features_new (const VpFeaturesConfig *cfg, GError **error)
{
  VpFeatures *f;
  VpFeaturesConfig c;
  guint off = 0;

  g_return_val_if_fail (cfg != NULL, NULL);
  if (!config_resolve (cfg, &c, error))
    return NULL;

  f = g_new0 (VpFeatures, 1);
  f->cfg = c;
  f->ra = c.analysis_rate;
  f->p = c.lpc_order;
  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++) {
    f->group_off[i] = -1;
    if (c.kinds & (1u << i)) {
      f->group_off[i] = (gint) off;
      off += group_dims (i, &c);
    }
  }
  f->n_dims = off;
  make_names (f);
  f->off_samples = (gint64) llround (c.av_offset * f->ra);

  /* a fixed analysis rate band-limits every input the same way, even one
   * already at that rate; analysis_rate = 0 takes the input as it is */
  if (cfg->analysis_rate != 0)
    f->rs = vp_resampler_new (c.sample_rate, f->ra);
  vp_sample_queue_init (&f->sig);

  f->lpc_len = (guint) lround (VP_FEATURES_LPC_WINDOW_S * f->ra);
  f->lpc_win = g_new (double, f->lpc_len);
  vp_window_fill (VP_WINDOW_HAMMING, f->lpc_win, f->lpc_len);
  f->lpc_sw2 = 0.0;
  for (guint i = 0; i < f->lpc_len; i++)
    f->lpc_sw2 += f->lpc_win[i] * f->lpc_win[i];
  f->lpc_r0_add = LPC_R0_FLOOR + c.lpc_noise_level * c.lpc_noise_level * f->lpc_sw2;
  f->lpc_buf = g_new (double, f->lpc_len + 1);
  f->lpc_pre = g_new (double, f->lpc_len);

  f->bands = vp_bands_new (f->ra);
  f->bands_buf = g_new (double, vp_bands_frame_length (f->bands));

  if (c.kinds & (VP_FEATURE_RASTA_PLP | VP_FEATURE_PLP)) {
    f->plp = vp_plp_new (f->ra, c.plp_order);
    f->plp_len = vp_plp_frame_length (f->plp);
    f->plp_hop = vp_plp_hop (f->plp);
    f->n_ceps = c.plp_order + 1;
    f->plp_buf = g_new (double, f->plp_len);
    f->plp_frames = g_array_new (FALSE, FALSE, sizeof (double));
  }
  f->out = g_array_new (FALSE, FALSE, sizeof (float));
  f->out_index = g_array_new (FALSE, FALSE, sizeof (guint64));
  vp_features_reset (f);
  return f;
}

void
vp_features_free (VpFeatures *f)
{
  if (!f)
    return;
  g_strfreev (f->names);
  vp_resampler_free (f->rs);
  vp_sample_queue_clear (&f->sig);
  g_free (f->lpc_win);
  g_free (f->lpc_buf);
  g_free (f->lpc_pre);
  vp_bands_free (f->bands);
  g_free (f->bands_buf);
  vp_plp_free (f->plp);
  g_free (f->plp_buf);
  if (f->plp_frames)
    g_array_unref (f->plp_frames);
  g_array_unref (f->out);
  g_array_unref (f->out_index);
  g_free (f);
}

void
vp_features_reset (VpFeatures *f)
{
  vp_features_restart (f, 0, 0.0);
}

void
vp_features_restart (VpFeatures *f, guint64 first_index, double lead)
{
  g_return_if_fail (isfinite (lead) && lead >= 0.0);
  f->first_index = first_index;
  f->lead = lead;
  if (f->rs)
    vp_resampler_reset (f->rs);
  vp_sample_queue_reset (&f->sig);
  f->n_in = 0;
  f->flushed = FALSE;
  f->n_sig_total = 0;
  f->n_frames_total = 0;
  f->k_next = 0;
  memcpy (f->last_f, formant_default_f, sizeof f->last_f);
  memcpy (f->last_b, formant_default_b, sizeof f->last_b);
  f->have_roots = FALSE;
  if (f->plp) {
    vp_plp_reset (f->plp);
    g_array_set_size (f->plp_frames, 0);
  }
  f->j_next = 0;
  f->plp_first = 0;
  g_array_set_size (f->out, 0);
  g_array_set_size (f->out_index, 0);
  f->out_head = 0;
}

const VpFeaturesConfig *
vp_features_get_config (const VpFeatures *f)
{
  return &f->cfg;
}

guint
vp_features_n_dims (const VpFeatures *f)
{
  return f->n_dims;
}

const gchar *
vp_features_dim_name (const VpFeatures *f, guint i)
{
  g_return_val_if_fail (i < f->n_dims, NULL);
  return f->names[i];
}

gint
vp_features_group_offset (const VpFeatures *f, VpFeatureKind kind)
{
  for (guint i = 0; i < VP_FEATURE_N_KINDS; i++)
    if (kind == (1u << i))
      return f->group_off[i];
  return -1;
}

guint64
vp_features_samples_in (const VpFeatures *f)
{
  return f->n_in;
}

double
vp_features_latency (const VpFeatures *f)
{
  double la = MAX (f->lpc_len - f->lpc_len / 2, vp_bands_frame_length (f->bands) -
                   vp_bands_frame_length (f->bands) / 2);

  if (f->plp)
    la = MAX (la, f->plp_hop + (f->plp_len + 1) / 2 + 1);
  la = MAX (0.0, la + f->off_samples) / f->ra;
  return la + (f->rs ? (double) vp_resampler_lookahead (f->rs) / f->cfg.sample_rate : 0.0);
}

/* ---- analysis ------------------------------------------------------------ */

/* Analysis sample index of frame k's centre: round((lead + k·fps_d/fps_n)·ra)
 * + offset. k·fps_d·ra is an exact integer in a double up to ~10⁸ frames. */
static gint64
frame_centre (const VpFeatures *f, guint64 k)
{
  double t = (double) (k * (guint64) f->cfg.fps_d * f->ra) / f->cfg.fps_n + f->lead * f->ra;

  return (gint64) floor (t + 0.5) + f->off_samples;
}

/* Is frame k's nominal time inside a stream of n input samples? */
static gboolean
frame_inside (const VpFeatures *f, guint64 k, guint64 n)
{
  guint sr = f->cfg.sample_rate;

  return (double) (k * (guint64) f->cfg.fps_d * sr) / f->cfg.fps_n + f->lead * sr < (double) n;
}

/* Samples [start, start+n) of the analysis signal, zero outside the stream. */
static void
get_samples (const VpFeatures *f, gint64 start, guint n, double *out)
{
  vp_sample_queue_copy (&f->sig, start, n, out);
}

static gboolean
samples_ready (const VpFeatures *f, gint64 end)
{
  return f->flushed || end <= (gint64) vp_sample_queue_end (&f->sig);
}

/* Compute every 100 Hz PLP frame whose samples are there. */
static void
plp_advance (VpFeatures *f)
{
  guint stride = 2 * f->n_ceps;

  for (;;) {
    gint64 start = (gint64) (f->j_next * f->plp_hop);
    guint64 avail = vp_sample_queue_end (&f->sig);
    double *dst;

    if ((guint64) start + f->plp_len > avail) {
      /* rastamat drops the partial last frame; only an empty stream gets a
       * zero-padded frame 0 so that there is always something to report */
      if (!(f->flushed && f->j_next == 0))
        break;
    }
    get_samples (f, start, f->plp_len, f->plp_buf);
    g_array_set_size (f->plp_frames, f->plp_frames->len + stride);
    dst = &g_array_index (f->plp_frames, double, f->plp_frames->len - stride);
    vp_plp_process (f->plp, f->plp_buf,
                    (f->cfg.kinds & VP_FEATURE_RASTA_PLP) ? dst : NULL,
                    (f->cfg.kinds & VP_FEATURE_PLP) ? dst + f->n_ceps : NULL);
    f->j_next++;
  }
}

/* PLP frame position of analysis sample c (frame j centred at j·hop + (len−1)/2). */
static double
plp_position (const VpFeatures *f, gint64 c)
{
  return ((double) c - 0.5 * (f->plp_len - 1)) / f->plp_hop;
}

/* Interpolated (RASTA-)PLP at centre c. FALSE if frames are still missing. */
static gboolean
plp_at (VpFeatures *f, gint64 c, double *out)
{
  double u = plp_position (f, c), w;
  guint64 j0;
  const double *a, *b;
  guint stride = 2 * f->n_ceps;

  if (u < 0.0)
    u = 0.0;
  j0 = (guint64) floor (u);
  w = u - j0;
  if (j0 + 1 >= f->j_next) {
    if (!f->flushed)
      return FALSE;
    /* past the last frame: hold it */
    j0 = f->j_next - 1;
    w = 0.0;
  }
  g_assert (j0 >= f->plp_first);
  a = &g_array_index (f->plp_frames, double, (j0 - f->plp_first) * stride);
  b = w > 0.0 ? a + stride : a;
  for (guint i = 0; i < stride; i++)
    out[i] = (1.0 - w) * a[i] + w * b[i];
  return TRUE;
}

static void
compute_lpc (VpFeatures *f, gint64 c, float *v)
{
  gint64 start = c - f->lpc_len / 2;
  double *x = f->lpc_buf, r[VP_LPC_MAX_ORDER + 1], a[VP_LPC_MAX_ORDER + 1];
  double e, ln_g, level, alpha = f->cfg.preemphasis;
  guint p = f->p;
  gint off;

  /* pre-emphasis of the stream (x[−1] = 0; nothing past the stream end):
   * y[i] = (x[i+1] − α x[i]) w[i] for the samples inside, 0 outside */
  get_samples (f, start - 1, f->lpc_len + 1, x);
  {
    const gint64 len = f->lpc_len;
    const gint64 i0 = CLAMP (-start, 0, len);
    const gint64 i1 = f->flushed ? CLAMP ((gint64) f->n_sig_total - start, i0, len) : len;
    const double *restrict xs = x, *restrict w = f->lpc_win;
    double *restrict y = f->lpc_pre;

    for (gint64 i = 0; i < i0; i++)
      y[i] = 0.0;
    for (gint64 i = i0; i < i1; i++)
      y[i] = (xs[i + 1] - alpha * xs[i]) * w[i];
    for (gint64 i = i1; i < len; i++)
      y[i] = 0.0;
  }
  vp_autocorr (f->lpc_pre, f->lpc_len, p, r);
  level = r[0] / f->lpc_sw2;
  r[0] += f->lpc_r0_add + f->cfg.lpc_noise_floor * r[0];
  e = vp_levinson (r, p, a, NULL);
  ln_g = 0.5 * log (MAX (e, LPC_R0_FLOOR));

  if ((off = f->group_off[G_LPC]) >= 0) {
    v[off] = (float) ln_g;
    for (guint i = 1; i <= p; i++)
      v[off + i] = (float) a[i];
  }
  if ((off = f->group_off[G_LPC_CEPSTRA]) >= 0) {
    double cep[VP_LPC_MAX_ORDER + 1];

    vp_lpc_to_cepstrum (a, p, ln_g, cep, p + 1);
    for (guint i = 1; i <= p; i++)
      v[off + i - 1] = (float) cep[i];
  }
  if ((off = f->group_off[G_FORMANTS]) >= 0) {
    double fr[N_FORMANTS], bw[N_FORMANTS];
    gboolean valid = FALSE;

    f->have_roots = f->have_roots ? vp_poly_roots_warm (a, p, f->roots_re, f->roots_im)
                                  : vp_poly_roots (a, p, f->roots_re, f->roots_im);
    if (f->have_roots && level > FORMANT_MIN_POWER)
      valid = vp_formants_from_roots (f->roots_re, f->roots_im, p, f->ra, fr, bw,
                                      N_FORMANTS) == N_FORMANTS;
    if (valid) {
      memcpy (f->last_f, fr, sizeof fr);
      memcpy (f->last_b, bw, sizeof bw);
    }
    for (guint i = 0; i < N_FORMANTS; i++) {
      v[off + i] = (float) (f->last_f[i] / 1000.0);
      v[off + N_FORMANTS + i] = (float) (f->last_b[i] / 1000.0);
    }
    v[off + 2 * N_FORMANTS] = valid ? 1.0f : 0.0f;
  }
}

/* Compute output frames while their inputs are complete. */
static void
frames_advance (VpFeatures *f)
{
  guint lb = vp_bands_frame_length (f->bands);
  gboolean need_lpc = f->cfg.kinds & (VP_FEATURE_LPC | VP_FEATURE_LPC_CEPSTRA | VP_FEATURE_FORMANTS);
  gboolean need_bands = f->cfg.kinds & VP_FEATURE_BANDS;
  double cep[2 * (VP_LPC_MAX_ORDER + 1)];

  if (f->plp)
    plp_advance (f);

  for (;;) {
    guint64 k = f->k_next;
    gint64 c = frame_centre (f, k);
    float *v;
    gint off;

    /* only frames whose time is inside the stream */
    if (f->flushed) {
      if (k >= f->n_frames_total)
        break;
    } else if (!frame_inside (f, k, f->n_in)) {
      break;
    }
    if (need_lpc && !samples_ready (f, c - f->lpc_len / 2 + f->lpc_len))
      break;
    if (need_bands && !samples_ready (f, c - lb / 2 + lb))
      break;
    if (f->plp && !plp_at (f, c, cep))
      break;

    g_array_set_size (f->out, f->out->len + f->n_dims);
    v = &g_array_index (f->out, float, f->out->len - f->n_dims);
    {
      guint64 index = f->first_index + k;
      g_array_append_val (f->out_index, index);
    }

    if (need_lpc)
      compute_lpc (f, c, v);
    if ((off = f->group_off[G_RASTA_PLP]) >= 0)
      for (guint i = 0; i < f->n_ceps; i++)
        v[off + i] = (float) cep[i];
    if ((off = f->group_off[G_PLP]) >= 0)
      for (guint i = 0; i < f->n_ceps; i++)
        v[off + i] = (float) cep[f->n_ceps + i];
    if ((off = f->group_off[G_BANDS]) >= 0) {
      double b[VP_BANDS_N_OUT];

      get_samples (f, c - lb / 2, lb, f->bands_buf);
      vp_bands_process (f->bands, f->bands_buf, b);
      for (guint i = 0; i < VP_BANDS_N_OUT; i++)
        v[off + i] = (float) b[i];
    }
    for (guint i = 0; i < f->n_dims; i++)
      if (!isfinite (v[i]))
        v[i] = 0.0f;                /* defensive: never emit NaN/Inf */
    f->k_next++;
  }

  /* forget what the next frame will not read */
  {
    gint64 c = frame_centre (f, f->k_next);
    gint64 keep = MIN (c - (gint64) f->lpc_len / 2 - 1, c - (gint64) lb / 2);

    if (f->plp) {
      double u = MAX (0.0, plp_position (f, c));
      guint64 j0 = MIN ((guint64) floor (u), f->j_next > 0 ? f->j_next - 1 : 0);

      keep = MIN (keep, (gint64) (f->j_next * f->plp_hop));
      if (j0 > f->plp_first) {
        g_array_remove_range (f->plp_frames, 0, (guint) ((j0 - f->plp_first) * 2 * f->n_ceps));
        f->plp_first = j0;
      }
    }
    if (keep > 0)
      vp_sample_queue_discard_before (&f->sig, (guint64) keep);
  }
}

gsize
vp_features_push (VpFeatures *f, const float *x, gsize n)
{
  gsize bad = 0, done = 0;
  float tmp[1024];

  if (f->flushed || n == 0)
    return 0;
  /* copy through a small buffer so non-finite samples can be zeroed */
  while (done < n) {
    gsize m = MIN (n - done, G_N_ELEMENTS (tmp));

    for (gsize i = 0; i < m; i++) {
      float s = x[done + i];
      if (!isfinite (s)) {
        s = 0.0f;
        bad++;
      }
      tmp[i] = s;
    }
    if (f->rs)
      vp_resampler_push (f->rs, tmp, m, &f->sig);
    else
      vp_sample_queue_append (&f->sig, tmp, m);
    f->n_in += m;
    done += m;
    frames_advance (f);         /* per block, so memory stays bounded */
  }
  return bad;
}

void
vp_features_flush (VpFeatures *f)
{
  double est;
  guint64 k;

  if (f->flushed)
    return;
  if (f->rs)
    vp_resampler_flush (f->rs, &f->sig);
  f->flushed = TRUE;
  f->n_sig_total = vp_sample_queue_end (&f->sig);
  /* frames whose nominal time is inside the stream (first estimate, then exact) */
  est = ((double) f->n_in / f->cfg.sample_rate - f->lead) * f->cfg.fps_n / f->cfg.fps_d;
  k = est > 1.0 ? (guint64) est - 1 : 0;
  while (frame_inside (f, k, f->n_in))
    k++;
  while (k > 0 && !frame_inside (f, k - 1, f->n_in))
    k--;
  f->n_frames_total = k;
  frames_advance (f);
}

guint
vp_features_n_ready (const VpFeatures *f)
{
  return f->out_index->len - f->out_head;
}

gboolean
vp_features_pull (VpFeatures *f, float *out, guint64 *index)
{
  if (f->out_head >= f->out_index->len)
    return FALSE;
  memcpy (out, &g_array_index (f->out, float, (gsize) f->out_head * f->n_dims),
          f->n_dims * sizeof (float));
  if (index)
    *index = g_array_index (f->out_index, guint64, f->out_head);
  f->out_head++;
  if (f->out_head == f->out_index->len) {
    g_array_set_size (f->out, 0);
    g_array_set_size (f->out_index, 0);
    f->out_head = 0;
  } else if (f->out_head >= 256) {
    g_array_remove_range (f->out, 0, f->out_head * f->n_dims);
    g_array_remove_range (f->out_index, 0, f->out_head);
    f->out_head = 0;
  }
  return TRUE;
}
