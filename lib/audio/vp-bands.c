/* voicepuppet — sonorant band energies and voicing. */
#include "vp-bands.h"
#include "vp-frame.h"

#include <math.h>
#include <string.h>
#include <cblas.h>

struct VpBands {
  guint      sr, len, nfft;
  guint      lag_min, lag_max;
  guint      k_low0, k_low1, k_mid1;   /* bins [k_low0, k_low1) and [k_low1, k_mid1) */
  double     norm;                     /* 1 / (nfft · Σ w²) */
  double    *window;
  double    *rw;                       /* window autocorrelation, rw[0] = 1 */
  double    *ones;                     /* len × 1.0: the frame sum as a dot product */
  double    *cw;                       /* nfft/2 + 1: 1 at DC and Nyquist, 2 between */
  double    *v;                        /* lag_max + 1: normalised autocorrelation */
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
  b->v = g_new (double, b->lag_max + 1);
  b->ones = g_new (double, b->len);
  for (guint i = 0; i < b->len; i++)
    b->ones[i] = 1.0;
  b->cw = g_new (double, b->nfft / 2 + 1);
  for (guint k = 0; k <= b->nfft / 2; k++)
    b->cw[k] = (k == 0 || k == b->nfft / 2) ? 1.0 : 2.0;
  return b;
}

void
vp_bands_free (VpBands *b)
{
  if (!b)
    return;
  g_free (b->window);
  g_free (b->rw);
  g_free (b->v);
  g_free (b->ones);
  g_free (b->cw);
  vp_real_fft_free (b->fft);
  g_free (b);
}

guint
vp_bands_frame_length (const VpBands *b)
{
  return b->len;
}

/* Σ_{k ∈ [k0, k1)} c_k |X_k|², |X_k|² at spec[2k]. */
static double
band_sum (const VpBands *b, const double *spec, guint k0, guint k1)
{
  return k1 > k0 ? cblas_ddot ((int) (k1 - k0), spec + 2 * k0, 2, b->cw + k0, 1) : 0.0;
}

void
vp_bands_process (VpBands *b, const double *frame, double *out)
{
  /* restrict locals: the loops vectorise only if the stores cannot move b's fields */
  double *restrict x = vp_real_fft_data (b->fft), *restrict spec = vp_real_fft_spectrum (b->fft);
  const double *restrict w = b->window, *restrict rw = b->rw;
  double *restrict v = b->v;
  double mean, lo, mid, tot, best[4] = { 0.0, 0.0, 0.0, 0.0 };
  const guint len = b->len, half = b->nfft / 2;

  /* The sums are BLAS dot products (several partial sums, not one serial
   * chain): they may differ from a left-to-right sum in the last bit. */
  mean = cblas_ddot ((int) len, frame, 1, b->ones, 1) / len;
  for (guint i = 0; i < len; i++)
    x[i] = (frame[i] - mean) * w[i];
  memset (x + len, 0, (b->nfft - len) * sizeof (double));
  vp_real_fft_forward (b->fft);

  for (guint k = 0; k <= half; k++) {
    spec[2 * k] = spec[2 * k] * spec[2 * k] + spec[2 * k + 1] * spec[2 * k + 1];
    spec[2 * k + 1] = 0.0;      /* keep |X|² for the autocorrelation */
  }
  tot = band_sum (b, spec, 0, half + 1);
  lo = band_sum (b, spec, b->k_low0, b->k_low1);
  mid = band_sum (b, spec, b->k_low1, b->k_mid1);
  out[0] = log (lo * b->norm + VP_BANDS_FLOOR);
  out[1] = log (mid * b->norm + VP_BANDS_FLOOR);
  out[2] = log (tot * b->norm + VP_BANDS_FLOOR);

  /* voicing: IDFT of |X|² is the (unnormalised) autocorrelation; the
   * divisions vectorise, and the maximum is exact in any order (4 chains) */
  if (tot * b->norm > VP_BANDS_FLOOR) {
    const guint t0 = b->lag_min, n = b->lag_max + 1 - t0;
    double x0;
    guint t;

    vp_real_fft_inverse (b->fft);
    x0 = x[0];
    for (t = 0; t < n; t++)
      v[t] = (x[t0 + t] / x0) / rw[t0 + t];
    for (t = 0; t + 4 <= n; t += 4)
      for (guint l = 0; l < 4; l++)
        if (v[t + l] > best[l])
          best[l] = v[t + l];
    for (; t < n; t++)
      if (v[t] > best[0])
        best[0] = v[t];
    for (guint l = 1; l < 4; l++)
      if (best[l] > best[0])
        best[0] = best[l];
  }
  out[3] = isfinite (best[0]) ? CLAMP (best[0], 0.0, 1.0) : 0.0;
}
