/* voicepuppet — formants from LPC roots. */
#include "vp-formants.h"
#include "vp-lpc.h"

#include <math.h>

guint
vp_formants_from_lpc (const double *a, guint p, double sr,
                      double *freq, double *bw, guint max_formants)
{
  double re[VP_LPC_MAX_ORDER], im[VP_LPC_MAX_ORDER];

  if (p == 0 || p > VP_LPC_MAX_ORDER || !vp_poly_roots (a, p, re, im))
    return 0;
  return vp_formants_from_roots (re, im, p, sr, freq, bw, max_formants);
}

guint
vp_formants_from_roots (const double *re, const double *im, guint p, double sr,
                        double *freq, double *bw, guint max_formants)
{
  double f[VP_LPC_MAX_ORDER], b[VP_LPC_MAX_ORDER];
  guint n = 0;

  g_return_val_if_fail (p <= VP_LPC_MAX_ORDER, 0);
  for (guint i = 0; i < p; i++) {
    double mag, fi, bi;

    if (!(im[i] > 0.0))
      continue;
    mag = hypot (re[i], im[i]);
    fi = atan2 (im[i], re[i]) * sr / (2.0 * G_PI);
    bi = -log (mag) * sr / G_PI;
    if (!(fi > VP_FORMANT_MIN_FREQ) || !(bi < VP_FORMANT_MAX_BW))
      continue;
    /* insertion sort by frequency */
    {
      guint j = n;
      while (j > 0 && f[j - 1] > fi) {
        f[j] = f[j - 1];
        b[j] = b[j - 1];
        j--;
      }
      f[j] = fi;
      b[j] = bi;
      n++;
    }
  }
  for (guint i = 0; i < MIN (n, max_formants); i++) {
    freq[i] = f[i];
    bw[i] = b[i];
  }
  return MIN (n, max_formants);
}
