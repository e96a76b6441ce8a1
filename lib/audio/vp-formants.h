/* voicepuppet — formant frequencies and bandwidths from LPC roots
 * (ALGORITHMS §4.3). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

#define VP_FORMANT_MIN_FREQ 90.0    /* Hz: roots below are spectral tilt, not formants */
#define VP_FORMANT_MAX_BW   400.0   /* Hz: wider roots are not formants */

/* Candidates from the roots of A(z) (a[0..p], a[0] = 1) at sample rate sr:
 * roots with Im z > 0, F = arg z · sr/2π, BW = −ln|z| · sr/π, kept if
 * F > 90 Hz and BW < 400 Hz, sorted by frequency. Up to max_formants are
 * written to freq/bw (Hz); returns how many were found (0 also when the
 * roots cannot be computed). */
guint vp_formants_from_lpc (const double *a, guint p, double sr,
                            double *freq, double *bw, guint max_formants);
/* The same from the p roots of A(z) (re, im). */
guint vp_formants_from_roots (const double *re, const double *im, guint p, double sr,
                              double *freq, double *bw, guint max_formants);

G_END_DECLS
