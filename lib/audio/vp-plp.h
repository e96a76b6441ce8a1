/* voicepuppet — PLP and RASTA-PLP cepstra, compatible with Dan Ellis'
 * rastamat `rastaplp.m`, 2012 revision (ALGORITHMS §4.4): Hann window
 * (MATLAB hanning), postaud fmax = sr/2, RASTA pole 0.94, dither floor on.
 *
 * Framing is rastamat's (specgram): frame j covers samples
 * [j·hop, j·hop + frame_length) with frame_length = round(0.025 sr) and
 * hop = round(0.010 sr); the caller cuts the frames, VpPlp transforms
 * them one by one and keeps the RASTA filter history between them. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

#define VP_PLP_DEFAULT_ORDER 12
#define VP_RASTA_POLE        0.94
#define VP_PLP_COMPRESSION   0.33
#define VP_PLP_LIFTER        0.6

double vp_hz_to_bark (double hz);   /* 6 asinh(f/600) */
double vp_bark_to_hz (double bark); /* 600 sinh(z/6) */

/* Equal-loudness weight E(f) = (f²/(f²+1.6e5))² (f²+1.44e6)/(f²+9.61e6). */
double vp_plp_equal_loudness (double hz);

/* ⌈hz2bark(sr/2)⌉ + 1. */
guint vp_plp_n_bands (double sample_rate);

/* rastamat fft2barkmx, width 1 Bark, 0..sr/2: wts is n_bands × (nfft/2 + 1), row-major. */
void vp_plp_bark_weights (guint nfft, double sample_rate, guint n_bands, double *wts);

/* RASTA band-pass along time, per band: y[t] = 0 for t < 4, then
 * y[t] = Σ_{k=0}^{4} b_k x[t−k] + 0.94 y[t−1] with y[3] = 0,
 * b = (0.2, 0.1, 0, −0.1, −0.2). */
typedef struct VpRasta VpRasta;
VpRasta *vp_rasta_new (guint n_bands);
void vp_rasta_free (VpRasta *r);
void vp_rasta_reset (VpRasta *r);
void vp_rasta_process (VpRasta *r, const double *x, double *y);

typedef struct VpPlp VpPlp;

/* order: all-pole model order (rastamat default 8; 12 here), 1..VP_LPC_MAX_ORDER−1. */
VpPlp *vp_plp_new (guint sample_rate, guint order);
void vp_plp_free (VpPlp *p);
/* Back to the first frame (RASTA history cleared). */
void vp_plp_reset (VpPlp *p);
guint vp_plp_frame_length (const VpPlp *p);
guint vp_plp_hop (const VpPlp *p);
guint vp_plp_order (const VpPlp *p);
/* Analyse the next frame (frame_length samples, full scale ±1; rastamat
 * scales by 32768). rasta and plp each get order + 1 liftered cepstra
 * c_0..c_order; either may be NULL. The RASTA history advances only when
 * rasta is non-NULL, so pass it for every frame or for none. */
void vp_plp_process (VpPlp *p, const double *frame, double *rasta, double *plp);

/* nfft/2 + 1 power-spectrum bins of the analysis. */
guint vp_plp_n_bins (const VpPlp *p);
/* The auditory band powers of one power spectrum (n_bins values): the product
 * with vp_plp_bark_weights(), computed in O(n_bins + n_bands) (the weights are
 * separable on either side of each band) to within a few ulps of it;
 * bands gets vp_plp_n_bands(sample_rate) values. */
void vp_plp_bark_bands (const VpPlp *p, const double *power, double *bands);

G_END_DECLS
