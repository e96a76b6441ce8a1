/* voicepuppet — energy in sonorant bands and a voicing measure
 * (ALGORITHMS §4.5) from one 40 ms Hann-windowed frame.
 *
 * out[0] E_low  = ln(P[100, 900 Hz) + floor)
 * out[1] E_mid  = ln(P[900, 3500 Hz) + floor)
 * out[2] E_tot  = ln(P[0, sr/2] + floor)
 * out[3] voicing = max over lags 2 ms..13.3 ms (F0 75–500 Hz) of the
 *        window-corrected normalised autocorrelation r_x(τ)/r_x(0) ÷
 *        r_w(τ)/r_w(0) (Boersma 1993), clamped to [0, 1]; 0 for silence.
 * P is the mean power of the (mean-removed) frame in the band: a full-scale
 * sine has P = 0.5, whatever the sample rate. floor = 1e-10 (−100 dB). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

#define VP_BANDS_N_OUT      4
#define VP_BANDS_FLOOR      1e-10
#define VP_BANDS_WINDOW_S   0.040
#define VP_BANDS_F0_MIN     75.0
#define VP_BANDS_F0_MAX     500.0

typedef struct VpBands VpBands;

VpBands *vp_bands_new (guint sample_rate);
void vp_bands_free (VpBands *b);
/* round(0.040 sr) samples, centred on the analysis time. */
guint vp_bands_frame_length (const VpBands *b);
void vp_bands_process (VpBands *b, const double *frame, double *out);

G_END_DECLS
