/* voicepuppet — framing for the acoustic front end: analysis windows, a
 * real FFT wrapper, a sample queue addressed by absolute sample index, and a
 * streaming sample-rate converter (Kaiser-windowed sinc, polyphase).
 *
 * Every object keeps its own state and may live on its own thread; the one
 * shared thing is the lock around FFTW's planner (see VpRealFft). */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef enum {
  VP_WINDOW_HAMMING,      /* 0.54 − 0.46 cos(2πn/(N−1)), n = 0..N−1 (SPTK window -w 1) */
  VP_WINDOW_HANN_MATLAB,  /* 0.5 (1 − cos(2πk/(N+1))), k = 1..N (MATLAB hanning(N), rastamat) */
} VpWindowType;

void vp_window_fill (VpWindowType type, double *w, guint n);

/* ---- real FFT (FFTW3) ----------------------------------------------------- */

/* A size-n real transform with its own aligned buffers and plans.
 * Threading rule: FFTW's planner is not thread-safe, so plans are made and
 * destroyed only by vp_real_fft_new()/_free(), under one process-wide lock;
 * executing them (vp_real_fft_forward/inverse) needs no lock. Plans use
 * FFTW_ESTIMATE, so they are chosen without timing: the same machine gives
 * bit-identical results on every run. An application that also calls
 * FFTW's planner from other threads must call fftw_make_planner_thread_safe(). */
typedef struct VpRealFft VpRealFft;

VpRealFft *vp_real_fft_new (guint n);
void vp_real_fft_free (VpRealFft *f);
guint vp_real_fft_size (const VpRealFft *f);
/* n real samples. */
double *vp_real_fft_data (VpRealFft *f);
/* n/2 + 1 complex bins, interleaved (re, im). */
double *vp_real_fft_spectrum (VpRealFft *f);
/* data → spectrum (data kept). */
void vp_real_fft_forward (VpRealFft *f);
/* spectrum → data, unnormalised (n × the inverse DFT); spectrum is destroyed. */
void vp_real_fft_inverse (VpRealFft *f);

/* ---- sample queue ------------------------------------------------------ */

/* A run of float samples [first, first + len) of an unbounded stream.
 * Samples before 0 and after the stored end read as zero. */
typedef struct {
  float  *data;
  gsize   len;
  gsize   alloc;
  gsize   offset;   /* data[offset] is sample 'first' (lazy compaction) */
  guint64 first;
} VpSampleQueue;

void vp_sample_queue_init (VpSampleQueue *q);
void vp_sample_queue_clear (VpSampleQueue *q);
/* Drop everything, next appended sample is index 0 again. */
void vp_sample_queue_reset (VpSampleQueue *q);
void vp_sample_queue_append (VpSampleQueue *q, const float *x, gsize n);
/* Reserve n samples at the end and return where to write them. */
float *vp_sample_queue_append_space (VpSampleQueue *q, gsize n);
/* One past the last stored sample index. */
static inline guint64
vp_sample_queue_end (const VpSampleQueue *q)
{
  return q->first + q->len;
}
/* Forget samples with index < index (no-op if already gone). */
void vp_sample_queue_discard_before (VpSampleQueue *q, guint64 index);
/* out[0..n) = samples start..start+n−1; zero where not stored (before 0,
 * after the end). Reading a discarded sample is a programming error. */
void vp_sample_queue_copy (const VpSampleQueue *q, gint64 start, gsize n, double *out);
/* Pointer to stored sample index (must be stored). */
static inline const float *
vp_sample_queue_peek (const VpSampleQueue *q, guint64 index)
{
  return q->data + q->offset + (index - q->first);
}

/* ---- sample-rate conversion --------------------------------------------- */

/* Output sample m is the band-limited input evaluated at time m / out_rate,
 * input sample n being at n / in_rate, with samples before the start and
 * after the end taken as zero: a linear-phase (non-causal) conversion, so
 * no delay has to be compensated. Cut-off (−6 dB) 0.925 × the lower Nyquist,
 * pass band to 0.85, stop band (≥ 70 dB) from the lower Nyquist up.
 * in == out applies the same low-pass filter at one rate, so that every
 * input rate ends up with the same band limit. */
typedef struct VpResampler VpResampler;

VpResampler *vp_resampler_new (guint in_rate, guint out_rate);
void vp_resampler_free (VpResampler *r);
void vp_resampler_reset (VpResampler *r);
/* Feed input; append every output sample that can now be computed to out. */
void vp_resampler_push (VpResampler *r, const float *x, gsize n, VpSampleQueue *out);
/* End of input: append the remaining outputs, up to ceil(n_in · out / in). */
void vp_resampler_flush (VpResampler *r, VpSampleQueue *out);
/* Input samples past a time the converter needs before producing it. */
guint vp_resampler_lookahead (const VpResampler *r);
/* Convenience: whole-signal conversion, returns *n_out samples (g_free). */
float *vp_resample (const float *x, gsize n, guint in_rate, guint out_rate, gsize *n_out);

G_END_DECLS
