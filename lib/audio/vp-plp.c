/* voicepuppet — rastamat-compatible PLP / RASTA-PLP. */
#include "vp-plp.h"
#include "vp-frame.h"
#include "vp-lpc.h"

#include <math.h>
#include <string.h>
#include <cblas.h>

double
vp_hz_to_bark (double hz)
{
  return 6.0 * asinh (hz / 600.0);
}

double
vp_bark_to_hz (double bark)
{
  return 600.0 * sinh (bark / 6.0);
}

double
vp_plp_equal_loudness (double hz)
{
  double f2 = hz * hz, r = f2 / (f2 + 1.6e5);

  return r * r * (f2 + 1.44e6) / (f2 + 9.61e6);
}

guint
vp_plp_n_bands (double sample_rate)
{
  return (guint) ceil (vp_hz_to_bark (sample_rate / 2.0)) + 1;
}

void
vp_plp_bark_weights (guint nfft, double sample_rate, guint n_bands, double *wts)
{
  guint nbins = nfft / 2 + 1;
  double nyq_bark = vp_hz_to_bark (sample_rate / 2.0);
  double step = nyq_bark / (n_bands - 1);

  for (guint i = 0; i < n_bands; i++) {
    double mid = i * step;

    for (guint b = 0; b < nbins; b++) {
      double z = vp_hz_to_bark (b * sample_rate / nfft);
      double lof = z - mid - 0.5, hif = z - mid + 0.5;

      wts[i * nbins + b] = pow (10.0, MIN (0.0, MIN (hif, -2.5 * lof)));
    }
  }
}

/* ---- RASTA ---------------------------------------------------------------- */

struct VpRasta {
  guint   n_bands;
  guint64 t;          /* frames seen */
  double *hist;       /* 4 × n_bands: x[t−1] .. x[t−4] */
  double *y;          /* n_bands: previous output */
};

static const double rasta_b[5] = { 0.2, 0.1, 0.0, -0.1, -0.2 };

VpRasta *
vp_rasta_new (guint n_bands)
{
  VpRasta *r = g_new0 (VpRasta, 1);

  r->n_bands = n_bands;
  r->hist = g_new0 (double, 4 * n_bands);
  r->y = g_new0 (double, n_bands);
  return r;
}

void
vp_rasta_free (VpRasta *r)
{
  if (!r)
    return;
  g_free (r->hist);
  g_free (r->y);
  g_free (r);
}

void
vp_rasta_reset (VpRasta *r)
{
  r->t = 0;
  memset (r->hist, 0, 4 * r->n_bands * sizeof (double));
  memset (r->y, 0, r->n_bands * sizeof (double));
}

void
vp_rasta_process (VpRasta *r, const double *x, double *y)
{
  guint nb = r->n_bands;

  for (guint i = 0; i < nb; i++) {
    double v = 0.0;

    if (r->t >= 4) {
      v = rasta_b[0] * x[i] + VP_RASTA_POLE * r->y[i];
      for (guint k = 1; k <= 4; k++)
        v += rasta_b[k] * r->hist[(k - 1) * nb + i];
    }
    r->y[i] = v;
    y[i] = v;
  }
  /* shift the input history */
  memmove (r->hist + nb, r->hist, 3 * nb * sizeof (double));
  memcpy (r->hist, x, nb * sizeof (double));
  r->t++;
}

/* ---- PLP ------------------------------------------------------------------ */

struct VpPlp {
  guint      sr, order;
  guint      winpts, hop, nfft, nbins, nb;
  double    *window;   /* winpts, includes the ×32768 scale */
  /* The Bark weights (vp_plp_bark_weights) of band i are 10^(z_b − mid_i + 0.5)
   * on the bins below it, 1 on the bins inside, 10^(−2.5 (z_b − mid_i − 0.5))
   * above: separable on each side, so every band is a prefix sum, a few bins
   * and a suffix sum of the spectrum (O(nbins + nb) instead of nb × nbins). */
  guint     *lo_end;   /* nb: bins [0, lo_end) are below band i */
  guint     *hi_start; /* nb: bins [hi_start, nbins) are above */
  double    *lo_scale; /* nb: 10^(0.5 − mid_i) */
  double    *hi_scale; /* nb: 10^(2.5 (mid_i + 0.5)) */
  double    *e_lo;     /* nbins: 10^z_b */
  double    *e_hi;     /* nbins: 10^(−2.5 z_b) */
  double    *log_eql;  /* nb: ln of the equal-loudness weights */
  double    *lifter;   /* order + 1: n^0.6 */
  double    *cosm;     /* (order+1) × 2(nb−1): IDFT of the symmetric band spectrum */
  double    *power;    /* nbins */
  double    *bands;    /* nb */
  double    *tmp;      /* nb */
  VpRealFft *fft;
  VpRasta   *rasta;
};

VpPlp *
vp_plp_new (guint sample_rate, guint order)
{
  VpPlp *p;
  guint m;

  g_return_val_if_fail (sample_rate >= 1000 && vp_plp_n_bands (sample_rate) <= 64, NULL);
  g_return_val_if_fail (order >= 1 && order < MIN (VP_LPC_MAX_ORDER, vp_plp_n_bands (sample_rate)), NULL);
  p = g_new0 (VpPlp, 1);
  p->sr = sample_rate;
  p->order = order;
  p->winpts = (guint) lround (0.025 * sample_rate);
  p->hop = (guint) lround (0.010 * sample_rate);
  p->nfft = 1;
  while (p->nfft < p->winpts)
    p->nfft <<= 1;
  p->nbins = p->nfft / 2 + 1;
  p->nb = vp_plp_n_bands (sample_rate);

  p->window = g_new (double, p->winpts);
  vp_window_fill (VP_WINDOW_HANN_MATLAB, p->window, p->winpts);
  for (guint i = 0; i < p->winpts; i++)
    p->window[i] *= 32768.0;
  /* the three regions of each band, decided by the comparisons of
   * vp_plp_bark_weights (z increases with b, so they are contiguous) */
  p->lo_end = g_new (guint, p->nb);
  p->hi_start = g_new (guint, p->nb);
  p->lo_scale = g_new (double, p->nb);
  p->hi_scale = g_new (double, p->nb);
  p->e_lo = g_new (double, p->nbins);
  p->e_hi = g_new (double, p->nbins);
  {
    double step = vp_hz_to_bark (sample_rate / 2.0) / (p->nb - 1);
    double *zb = g_new (double, p->nbins);

    for (guint b = 0; b < p->nbins; b++) {
      zb[b] = vp_hz_to_bark (b * (double) sample_rate / p->nfft);
      p->e_lo[b] = pow (10.0, zb[b]);
      p->e_hi[b] = pow (10.0, -2.5 * zb[b]);
    }
    for (guint i = 0; i < p->nb; i++) {
      double mid = i * step;
      guint lo = 0, hi = 0;

      for (guint b = 0; b < p->nbins; b++) {
        double z = zb[b];

        if (z - mid + 0.5 < 0.0)         /* hif < 0: weight 10^hif */
          lo = b + 1;
        if (!(z - mid - 0.5 > 0.0))      /* lof ≤ 0: not above */
          hi = b + 1;
      }
      p->lo_end[i] = lo;
      p->hi_start[i] = MAX (hi, lo);
      p->lo_scale[i] = pow (10.0, 0.5 - mid);
      p->hi_scale[i] = pow (10.0, 2.5 * (mid + 0.5));
    }
    g_free (zb);
  }

  /* postaud: band centres equally spaced in Bark up to fmax = sr/2 */
  p->log_eql = g_new (double, p->nb);
  for (guint i = 0; i < p->nb; i++)
    p->log_eql[i] = log (vp_plp_equal_loudness (
        vp_bark_to_hz (i * vp_hz_to_bark (sample_rate / 2.0) / (p->nb - 1))));
  p->lifter = g_new (double, order + 1);
  p->lifter[0] = 1.0;
  for (guint n = 1; n <= order; n++)
    p->lifter[n] = pow ((double) n, VP_PLP_LIFTER);

  m = 2 * (p->nb - 1);
  p->cosm = g_new (double, (order + 1) * m);
  for (guint k = 0; k <= order; k++)
    for (guint n = 0; n < m; n++)
      p->cosm[k * m + n] = cos (2.0 * G_PI * (double) ((k * n) % m) / m) / m;

  p->power = g_new (double, p->nbins);
  p->bands = g_new (double, p->nb);
  p->tmp = g_new (double, p->nb);
  p->fft = vp_real_fft_new (p->nfft);
  p->rasta = vp_rasta_new (p->nb);
  return p;
}

void
vp_plp_free (VpPlp *p)
{
  if (!p)
    return;
  g_free (p->window);
  g_free (p->lo_end);
  g_free (p->hi_start);
  g_free (p->lo_scale);
  g_free (p->hi_scale);
  g_free (p->e_lo);
  g_free (p->e_hi);
  g_free (p->log_eql);
  g_free (p->lifter);
  g_free (p->cosm);
  g_free (p->power);
  g_free (p->bands);
  g_free (p->tmp);
  vp_real_fft_free (p->fft);
  vp_rasta_free (p->rasta);
  g_free (p);
}

void
vp_plp_reset (VpPlp *p)
{
  vp_rasta_reset (p->rasta);
}

guint
vp_plp_frame_length (const VpPlp *p)
{
  return p->winpts;
}

guint
vp_plp_hop (const VpPlp *p)
{
  return p->hop;
}

guint
vp_plp_order (const VpPlp *p)
{
  return p->order;
}

/* postaud, dolpc, lpc2cep, lifter: ln auditory band powers → cepstra.
 * (E·x)^0.33 is computed as exp(0.33 (ln E + ln x)). */
static void
plp_cepstra (VpPlp *p, const double *log_bands, double *out)
{
  guint nb = p->nb, m = 2 * (nb - 1);
  double *z = p->tmp, full[2 * 64], r[VP_LPC_MAX_ORDER + 1], a[VP_LPC_MAX_ORDER + 1], e;

  /* the edge bands are replaced by their neighbours (E(0) = 0 anyway) */
  for (guint i = 1; i + 1 < nb; i++)
    z[i] = exp (VP_PLP_COMPRESSION * (p->log_eql[i] + log_bands[i]));
  z[0] = z[1];
  z[nb - 1] = z[nb - 2];

  /* symmetric extension [z_0..z_{nb−1}, z_{nb−2}..z_1]; real IDFT → autocorrelation */
  g_assert (m <= G_N_ELEMENTS (full));
  for (guint i = 0; i < nb; i++)
    full[i] = z[i];
  for (guint i = nb; i < m; i++)
    full[i] = z[m - i];
  cblas_dgemv (CblasRowMajor, CblasNoTrans, (int) (p->order + 1), (int) m, 1.0,
               p->cosm, (int) m, full, 1, 0.0, r, 1);

  /* all-pole fit; rastamat divides a by e, so a_0 = 1/e and c_0 = ln e */
  e = vp_levinson (r, p->order, a, NULL);
  vp_lpc_to_cepstrum (a, p->order, log (MAX (e, 1e-300)), out, p->order + 1);
  for (guint n = 1; n <= p->order; n++)
    out[n] *= p->lifter[n];
}

guint
vp_plp_n_bins (const VpPlp *p)
{
  return p->nbins;
}

/* Prefix and suffix sums of the weighted power, each cut into one segment
 * per band (the boundaries only move up from band to band), so that the
 * segments are independent chains; all terms are positive, so every sum is
 * accurate to a few ulps whatever the spectrum's dynamic range. */
void
vp_plp_bark_bands (const VpPlp *p, const double *power, double *bands)
{
  const guint nb = p->nb, nbins = p->nbins;
  const double *restrict el = p->e_lo, *restrict eh = p->e_hi, *restrict pw = power;
  double hi_part[64], acc = 0.0;

  for (guint i = nb, b = nbins; i-- > 0;) {
    double seg = 0.0;

    for (; b > p->hi_start[i]; b--)
      seg += eh[b - 1] * pw[b - 1];
    acc += seg;
    hi_part[i] = acc;
  }
  acc = 0.0;
  for (guint i = 0, b = 0; i < nb; i++) {
    double seg = 0.0, in = 0.0;

    for (; b < p->lo_end[i]; b++)
      seg += el[b] * pw[b];
    acc += seg;
    for (guint c = p->lo_end[i]; c < p->hi_start[i]; c++)
      in += pw[c];
    bands[i] = p->lo_scale[i] * acc + in + p->hi_scale[i] * hi_part[i];
  }
}

void
vp_plp_process (VpPlp *p, const double *frame, double *rasta, double *plp)
{
  double *restrict x = vp_real_fft_data (p->fft);
  const double *restrict spec = vp_real_fft_spectrum (p->fft);
  const double *restrict w = p->window;
  double *restrict pw = p->power;
  const gsize winpts = p->winpts, nbins = p->nbins;   /* locals, so the loops vectorise */
  const double dither = winpts;

  for (gsize i = 0; i < winpts; i++)
    x[i] = frame[i] * w[i];
  memset (x + winpts, 0, (p->nfft - winpts) * sizeof (double));
  vp_real_fft_forward (p->fft);
  for (gsize b = 0; b < nbins; b++)
    pw[b] = spec[2 * b] * spec[2 * b] + spec[2 * b + 1] * spec[2 * b + 1] + dither;
  vp_plp_bark_bands (p, p->power, p->bands);
  for (guint i = 0; i < p->nb; i++)
    p->bands[i] = log (p->bands[i]);
  if (plp)
    plp_cepstra (p, p->bands, plp);
  if (rasta) {
    double y[64];

    /* RASTA filters ln band power; rastamat's exp() back is folded into plp_cepstra */
    vp_rasta_process (p->rasta, p->bands, y);
    plp_cepstra (p, y, rasta);
  }
}
