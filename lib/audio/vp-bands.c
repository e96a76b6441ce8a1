/* voicepuppet — sonorant band energies and voicing. */
#include "vp-bands.h"
#include "vp-frame.h"

#include <math.h>
#include <string.h>

struct VpBands {
  guint      sr, len, nfft;
  guint      lag_min, lag_max;
  guint      k_low0, k_low1, k_mid1;   /* bins [k_low0, k_low1) and [k_low1, k_mid1) */
  double     norm;                     /* 1 / (nfft · Σ w²) */
  double    *window;
  double    *rw;                       /* window autocorrelation, rw[0] = 1 */
  VpRealFft *fft;
};

static guint
hz_to_bin_ceil (double hz, guint nfft, guint sr)
{
  return (guint) ceil (hz * nfft / sr - 1e-9);
}

VpBands *
vp_bands_new (guint sample_rate)
{
  VpBands *b;
  double sw2 = 0.0, *x, *spec;

  g_return_val_if_fail (sample_rate >= 2000, NULL);
  b = g_new0 (VpBands, 1);
  b->sr = sample_rate;
  b->len = (guint) lround (VP_BANDS_WINDOW_S * sample_rate);
  b->lag_min = (guint) floor (sample_rate / VP_BANDS_F0_MAX);
  b->lag_max = MIN ((guint) ceil (sample_rate / VP_BANDS_F0_MIN), b->len / 2);
  b->nfft = 1;
  while (b->nfft < b->len + b->lag_max)
    b->nfft <<= 1;
  b->k_low0 = hz_to_bin_ceil (100.0, b->nfft, sample_rate);
  b->k_low1 = hz_to_bin_ceil (900.0, b->nfft, sample_rate);
  b->k_mid1 = MIN (hz_to_bin_ceil (3500.0, b->nfft, sample_rate), b->nfft / 2 + 1);
  b->window = g_new (double, b->len);
  vp_window_fill (VP_WINDOW_HANN_MATLAB, b->window, b->len);
  for (guint i = 0; i < b->len; i++)
    sw2 += b->window[i] * b->window[i];
  b->norm = 1.0 / (b->nfft * sw2);
  b->fft = vp_real_fft_new (b->nfft);

  /* r_w(τ), via the same transform */
  x = vp_real_fft_data (b->fft);
  spec = vp_real_fft_spectrum (b->fft);
  memset (x, 0, b->nfft * sizeof (double));
  memcpy (x, b->window, b->len * sizeof (double));
  vp_real_fft_forward (b->fft);
  for (guint k = 0; k <= b->nfft / 2; k++) {
    spec[2 * k] = spec[2 * k] * spec[2 * k] + spec[2 * k + 1] * spec[2 * k + 1];
    spec[2 * k + 1] = 0.0;
  }
  vp_real_fft_inverse (b->fft);
  b->rw = g_new (double, b->lag_max + 1);
  for (guint t = 0; t <= b->lag_max; t++)
    b->rw[t] = x[t] / x[0];
  return b;
}

void
vp_bands_free (VpBands *b)
{
  if (!b)
    return;
  g_free (b->window);
  g_free (b->rw);
  vp_real_fft_free (b->fft);
  g_free (b);
}

guint
vp_bands_frame_length (const VpBands *b)
{
  return b->len;
}

void
vp_bands_process (VpBands *b, const double *frame, double *out)
{
  double *x = vp_real_fft_data (b->fft), *spec = vp_real_fft_spectrum (b->fft);
  double mean = 0.0, lo = 0.0, mid = 0.0, tot = 0.0, best = 0.0;
  guint half = b->nfft / 2;

  for (guint i = 0; i < b->len; i++)
    mean += frame[i];
  mean /= b->len;
  for (guint i = 0; i < b->len; i++)
    x[i] = (frame[i] - mean) * b->window[i];
  memset (x + b->len, 0, (b->nfft - b->len) * sizeof (double));
  vp_real_fft_forward (b->fft);

  for (guint k = 0; k <= half; k++) {
    double p = spec[2 * k] * spec[2 * k] + spec[2 * k + 1] * spec[2 * k + 1];
    double c = (k == 0 || k == half) ? 1.0 : 2.0;

    spec[2 * k] = p;            /* keep |X|² for the autocorrelation */
    spec[2 * k + 1] = 0.0;
    tot += c * p;
    if (k >= b->k_low0 && k < b->k_low1)
      lo += c * p;
    else if (k >= b->k_low1 && k < b->k_mid1)
      mid += c * p;
  }
  out[0] = log (lo * b->norm + VP_BANDS_FLOOR);
  out[1] = log (mid * b->norm + VP_BANDS_FLOOR);
  out[2] = log (tot * b->norm + VP_BANDS_FLOOR);

  /* voicing: IDFT of |X|² is the (unnormalised) autocorrelation */
  if (tot * b->norm > VP_BANDS_FLOOR) {
    vp_real_fft_inverse (b->fft);
    for (guint t = b->lag_min; t <= b->lag_max; t++) {
      double v = (x[t] / x[0]) / b->rw[t];
      if (v > best)
        best = v;
    }
  }
  out[3] = isfinite (best) ? CLAMP (best, 0.0, 1.0) : 0.0;
}
