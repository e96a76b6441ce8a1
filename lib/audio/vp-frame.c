/* voicepuppet — windows, sample queue, sample-rate conversion. */
#include "vp-frame.h"

#include <math.h>
#include <string.h>
#include <fftw3.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

void
vp_window_fill (VpWindowType type, double *w, guint n)
{
  for (guint i = 0; i < n; i++) {
    switch (type) {
      case VP_WINDOW_HAMMING:
        w[i] = n > 1 ? 0.54 - 0.46 * cos (2.0 * G_PI * i / (n - 1)) : 1.0;
        break;
      case VP_WINDOW_HANN_MATLAB:
        w[i] = 0.5 * (1.0 - cos (2.0 * G_PI * (i + 1) / (n + 1)));
        break;
    }
  }
}

/* ---- real FFT ------------------------------------------------------------ */

struct VpRealFft {
  guint         n;
  double       *data;
  fftw_complex *spec;
  fftw_plan     fwd, inv;
};

/* FFTW keeps planner state globally; this lock is the library's only
 * shared state and guards nothing but FFTW planner calls. */
G_LOCK_DEFINE_STATIC (vp_fftw_planner);

VpRealFft *
vp_real_fft_new (guint n)
{
  VpRealFft *f;

  g_return_val_if_fail (n >= 2, NULL);
  f = g_new0 (VpRealFft, 1);
  f->n = n;
  f->data = fftw_alloc_real (n);
  f->spec = fftw_alloc_complex (n / 2 + 1);
  memset (f->data, 0, n * sizeof (double));
  memset (f->spec, 0, (n / 2 + 1) * sizeof (fftw_complex));
  G_LOCK (vp_fftw_planner);
  f->fwd = fftw_plan_dft_r2c_1d ((int) n, f->data, f->spec, FFTW_ESTIMATE);
  f->inv = fftw_plan_dft_c2r_1d ((int) n, f->spec, f->data, FFTW_ESTIMATE);
  G_UNLOCK (vp_fftw_planner);
  return f;
}

void
vp_real_fft_free (VpRealFft *f)
{
  if (!f)
    return;
  G_LOCK (vp_fftw_planner);
  fftw_destroy_plan (f->fwd);
  fftw_destroy_plan (f->inv);
  G_UNLOCK (vp_fftw_planner);
  fftw_free (f->data);
  fftw_free (f->spec);
  g_free (f);
}

guint
vp_real_fft_size (const VpRealFft *f)
{
  return f->n;
}

double *
vp_real_fft_data (VpRealFft *f)
{
  return f->data;
}

double *
vp_real_fft_spectrum (VpRealFft *f)
{
  return (double *) f->spec;
}

void
vp_real_fft_forward (VpRealFft *f)
{
  fftw_execute (f->fwd);
}

void
vp_real_fft_inverse (VpRealFft *f)
{
  fftw_execute (f->inv);
}

/* ---- sample queue ------------------------------------------------------ */

void
vp_sample_queue_init (VpSampleQueue *q)
{
  memset (q, 0, sizeof *q);
}

void
vp_sample_queue_clear (VpSampleQueue *q)
{
  g_free (q->data);
  memset (q, 0, sizeof *q);
}

void
vp_sample_queue_reset (VpSampleQueue *q)
{
  q->len = 0;
  q->offset = 0;
  q->first = 0;
}

float *
vp_sample_queue_append_space (VpSampleQueue *q, gsize n)
{
  float *p;

  if (q->offset + q->len + n > q->alloc) {
    /* compact first; grow only if still short */
    if (q->offset > 0) {
      memmove (q->data, q->data + q->offset, q->len * sizeof (float));
      q->offset = 0;
    }
    if (q->len + n > q->alloc) {
      q->alloc = MAX (q->len + n, MAX (2 * q->alloc, 4096));
      q->data = g_renew (float, q->data, q->alloc);
    }
  }
  p = q->data + q->offset + q->len;
  q->len += n;
  return p;
}

void
vp_sample_queue_append (VpSampleQueue *q, const float *x, gsize n)
{
  if (n > 0)
    memcpy (vp_sample_queue_append_space (q, n), x, n * sizeof (float));
}

void
vp_sample_queue_discard_before (VpSampleQueue *q, guint64 index)
{
  gsize drop;

  if (index <= q->first)
    return;
  drop = (gsize) MIN (index - q->first, (guint64) q->len);
  q->offset += drop;
  q->len -= drop;
  q->first += drop;
  if (q->len == 0)
    q->offset = 0;
}

void
vp_sample_queue_copy (const VpSampleQueue *q, gint64 start, gsize n, double *out)
{
  gint64 end = (gint64) vp_sample_queue_end (q), stop = start + (gint64) n, lo, hi;

  /* zeros before 0 and from the end on, stored samples in between */
  lo = MIN (MAX (0, start), stop);
  hi = MAX (MIN (end, stop), lo);
  memset (out, 0, (gsize) (lo - start) * sizeof (double));
  if (hi > lo) {
    const float *src;
    double *dst = out + (lo - start);
    gsize cnt = (gsize) (hi - lo), i = 0;

    g_assert (lo >= (gint64) q->first);
    src = q->data + q->offset + (lo - (gint64) q->first);
#ifdef __SSE2__
    /* four at a time (exact conversions; GCC's -O2 vectoriser leaves the
     * plain loop scalar) */
    for (; i + 4 <= cnt; i += 4) {
      __m128 f = _mm_loadu_ps (src + i);

      _mm_storeu_pd (dst + i, _mm_cvtps_pd (f));
      _mm_storeu_pd (dst + i + 2, _mm_cvtps_pd (_mm_movehl_ps (f, f)));
    }
#endif
    for (; i < cnt; i++)
      dst[i] = src[i];
  }
  memset (out + (hi - start), 0, (gsize) (stop - hi) * sizeof (double));
}

/* ---- sample-rate conversion --------------------------------------------- */

#define RS_ATTEN_DB    70.0   /* stop-band attenuation */
#define RS_CUTOFF      0.925  /* −6 dB point, fraction of the lower Nyquist */
#define RS_TRANSITION  0.15   /* transition width, fraction of the lower Nyquist */
#define RS_MAX_PHASES  1024   /* beyond this, interpolate a dense kernel table */
#define RS_DENSE_OVERSAMPLE 1024

/* out[u] = rs_dot (x[u], c[u], n), u = 0..3, bit for bit. */
typedef void (*VpRsDot4) (const float *const *x, const float *const *c, gsize n, float *out);
static void rs_dot4_sse (const float *const *x, const float *const *c, gsize n, float *out);
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define VP_RS_HAVE_AVX 1
static void rs_dot4_avx (const float *const *x, const float *const *c, gsize n, float *out);
#endif

struct VpResampler {
  guint   in_rate, out_rate;
  guint64 up, down;       /* out/in = up/down, reduced */
  guint   hw;             /* half width in input samples; taps j = −hw+1 .. hw */
  guint   ntaps;          /* 2·hw rounded up to a multiple of 8 (zero padded) */
  float  *table;          /* up × ntaps polyphase coefficients, or NULL */
  double *dense;          /* kernel at u = i/Q − hw, i = 0..2·hw·Q, when table == NULL */
  float  *coef;           /* ntaps scratch for the dense path */
  float  *edge;           /* ntaps scratch: input run with zero padding */
  VpRsDot4 dot4;          /* rs_dot4_sse, or rs_dot4_avx where the CPU has AVX */
  VpSampleQueue in;
  guint64 m_next;         /* next output index */
  guint64 n0, phase;      /* its input position: n0 + phase/up */
  guint64 n_in;           /* input samples received */
};

static guint64
gcd64 (guint64 a, guint64 b)
{
  while (b) {
    guint64 t = a % b;
    a = b;
    b = t;
  }
  return a;
}

/* Modified Bessel function I0 (power series; converges fast for x < 20). */
static double
bessel_i0 (double x)
{
  double sum = 1.0, term = 1.0, q = x * x / 4.0;

  for (int k = 1; k < 200; k++) {
    term *= q / ((double) k * k);
    sum += term;
    if (term < sum * 1e-17)
      break;
  }
  return sum;
}

/* The continuous kernel at u input samples from the output time;
 * i0_beta = bessel_i0 (beta), computed once by the caller. */
static double
rs_kernel (double u, double fc, double hw, double beta, double i0_beta)
{
  double x, s, r;

  if (fabs (u) >= hw)
    return 0.0;
  x = 2.0 * fc * u;
  s = fabs (x) < 1e-12 ? 1.0 : sin (G_PI * x) / (G_PI * x);
  r = u / hw;
  return 2.0 * fc * s * bessel_i0 (beta * sqrt (1.0 - r * r)) / i0_beta;
}

/* bessel_i0 (x[l]) for l = 0..n−1, bit for bit: each lane runs the same
 * series and stops adding terms where bessel_i0 would stop; the lanes are
 * independent, so the loop vectorises (with an AVX2 clone, no FMA, at run
 * time). */
__attribute__ ((target_clones ("avx2", "default"))) static void
bessel_i0_batch (const double *restrict x, guint n, double *restrict sum,
                 double *restrict term, double *restrict q, gint64 *restrict live)
{
  gint64 n_live = n;

  for (guint l = 0; l < n; l++) {
    sum[l] = 1.0;
    term[l] = 1.0;
    q[l] = x[l] * x[l] / 4.0;
    live[l] = 1;
  }
  for (int k = 1; k < 200 && n_live > 0; k++) {
    const double kk = (double) k * k;

    n_live = 0;
    for (guint l = 0; l < n; l++) {
      double t = term[l] * (q[l] / kk), s = sum[l] + t;
      gint64 go = live[l];

      term[l] = go ? t : term[l];
      sum[l] = go ? s : sum[l];
      live[l] = go & (t < s * 1e-17 ? 0 : 1);
      n_live += live[l];
    }
  }
}

/* Coefficients for taps j = −hw+1..hw at fractional position frac, unit
 * sum; k: 6 × 2·hw doubles and live 2·hw flags of scratch. The kernel values are
 * rs_kernel()'s, with the Bessel factors of all taps in one batch. */
static void
rs_fill_exact (const VpResampler *r, double frac, double fc, double beta, double i0_beta,
               double *k, gint64 *live, float *c)
{
  const guint n = 2 * r->hw;
  double *arg = k + n, *i0 = k + 2 * n, *term = k + 3 * n, *q = k + 4 * n, *u = k + 5 * n;
  double sum = 0.0;

  for (guint t = 0; t < n; t++) {
    double rr;

    u[t] = (gint) t - (gint) r->hw + 1 - frac;
    rr = u[t] / r->hw;
    arg[t] = fabs (u[t]) < r->hw ? beta * sqrt (1.0 - rr * rr) : 0.0;
  }
  bessel_i0_batch (arg, n, i0, term, q, live);
  for (guint t = 0; t < n; t++) {
    double x = 2.0 * fc * u[t], s;

    if (fabs (u[t]) >= r->hw) {
      k[t] = 0.0;
    } else {
      s = fabs (x) < 1e-12 ? 1.0 : sin (G_PI * x) / (G_PI * x);
      k[t] = 2.0 * fc * s * i0[t] / i0_beta;
    }
    sum += k[t];
  }
  for (guint t = 0; t < r->ntaps; t++)
    c[t] = t < n ? (float) (k[t] / sum) : 0.0f;
}

static void
rs_fill_dense (const VpResampler *r, double frac, float *c)
{
  double sum = 0.0;
  const guint last = 2 * r->hw * RS_DENSE_OVERSAMPLE;

  for (guint t = 0; t < r->ntaps; t++) {
    gint j = (gint) t - (gint) r->hw + 1;
    double pos = (j - frac + r->hw) * RS_DENSE_OVERSAMPLE;
    guint i = (guint) pos;
    double f = pos - i, v = 0.0;

    if (t < 2 * r->hw && i < last)
      v = (1.0 - f) * r->dense[i] + f * r->dense[i + 1];
    c[t] = (float) v;
    sum += v;
  }
  for (guint t = 0; t < r->ntaps; t++)
    c[t] = (float) (c[t] / sum);
}

VpResampler *
vp_resampler_new (guint in_rate, guint out_rate)
{
  VpResampler *r;
  double nyq_low, fc, beta, len_s, i0_beta;
  guint64 g;

  g_return_val_if_fail (in_rate > 0 && out_rate > 0, NULL);
  r = g_new0 (VpResampler, 1);
  r->in_rate = in_rate;
  r->out_rate = out_rate;
  g = gcd64 (in_rate, out_rate);
  r->up = out_rate / g;
  r->down = in_rate / g;
  vp_sample_queue_init (&r->in);

  /* Kaiser design: length (A − 7.95) / (2.285 · 2π · Δf) seconds. */
  nyq_low = 0.5 * MIN (in_rate, out_rate);
  fc = RS_CUTOFF * nyq_low / in_rate;           /* cycles per input sample */
  beta = 0.1102 * (RS_ATTEN_DB - 8.7);
  len_s = (RS_ATTEN_DB - 7.95) / (2.285 * 2.0 * G_PI * RS_TRANSITION * nyq_low);
  r->hw = MAX (2u, (guint) ceil (0.5 * len_s * in_rate));
  r->ntaps = (2 * r->hw + 7) & ~7u;
  r->edge = g_new0 (float, r->ntaps);
  r->dot4 = rs_dot4_sse;
#ifdef VP_RS_HAVE_AVX
  if (__builtin_cpu_supports ("avx"))
    r->dot4 = rs_dot4_avx;
#endif
  i0_beta = bessel_i0 (beta);
  if (r->up <= RS_MAX_PHASES) {
    double *k = g_new (double, 6 * 2 * r->hw);
    gint64 *live = g_new (gint64, 2 * r->hw);

    r->table = g_new (float, r->up * r->ntaps);
    for (guint64 p = 0; p < r->up; p++)
      rs_fill_exact (r, (double) p / r->up, fc, beta, i0_beta, k, live, r->table + p * r->ntaps);
    g_free (k);
    g_free (live);
  } else {
    guint n = 2 * r->hw * RS_DENSE_OVERSAMPLE + 1;

    r->dense = g_new (double, n);
    for (guint i = 0; i < n; i++)
      r->dense[i] = rs_kernel ((double) i / RS_DENSE_OVERSAMPLE - r->hw, fc, r->hw, beta, i0_beta);
    r->coef = g_new0 (float, r->ntaps);
  }
  return r;
}

void
vp_resampler_free (VpResampler *r)
{
  if (!r)
    return;
  vp_sample_queue_clear (&r->in);
  g_free (r->table);
  g_free (r->dense);
  g_free (r->coef);
  g_free (r->edge);
  g_free (r);
}

void
vp_resampler_reset (VpResampler *r)
{
  vp_sample_queue_reset (&r->in);
  r->m_next = 0;
  r->n0 = 0;
  r->phase = 0;
  r->n_in = 0;
}

guint
vp_resampler_lookahead (const VpResampler *r)
{
  return r->ntaps > r->hw ? r->ntaps - r->hw : 0;
}

/* n a multiple of 8; eight independent sums so the compiler can use SIMD. */
static inline float
rs_dot (const float *restrict x, const float *restrict c, gsize n)
{
  float acc[8] = { 0 };

  for (gsize i = 0; i < n; i += 8, x += 8, c += 8)
    for (gsize l = 0; l < 8; l++)
      acc[l] += x[l] * c[l];
  return ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
}

/* Four rs_dot()s at once: the same sums in the same order, bit for bit
 * (lanes l of lo and hi are rs_dot's acc[l] and acc[4 + l]), but four
 * independent dependency chains instead of one. GCC vector extensions of
 * SSE width, so that the accumulators stay in registers. */
typedef float VpRsVec __attribute__ ((vector_size (16)));

static inline float
rs_vec_sum (VpRsVec lo, VpRsVec hi)
{
  return ((lo[0] + hi[0]) + (lo[1] + hi[1])) + ((lo[2] + hi[2]) + (lo[3] + hi[3]));
}

static inline VpRsVec
rs_load (const float *p)
{
  VpRsVec v;

  memcpy (&v, p, sizeof v);
  return v;
}

static void
rs_dot4_sse (const float *const *x, const float *const *c, gsize n, float *out)
{
  const float *x0 = x[0], *x1 = x[1], *x2 = x[2], *x3 = x[3];
  const float *c0 = c[0], *c1 = c[1], *c2 = c[2], *c3 = c[3];
  VpRsVec l0 = { 0 }, h0 = { 0 }, l1 = { 0 }, h1 = { 0 };
  VpRsVec l2 = { 0 }, h2 = { 0 }, l3 = { 0 }, h3 = { 0 };

  for (gsize i = 0; i < n; i += 8) {
    l0 += rs_load (x0 + i) * rs_load (c0 + i);
    h0 += rs_load (x0 + i + 4) * rs_load (c0 + i + 4);
    l1 += rs_load (x1 + i) * rs_load (c1 + i);
    h1 += rs_load (x1 + i + 4) * rs_load (c1 + i + 4);
    l2 += rs_load (x2 + i) * rs_load (c2 + i);
    h2 += rs_load (x2 + i + 4) * rs_load (c2 + i + 4);
    l3 += rs_load (x3 + i) * rs_load (c3 + i);
    h3 += rs_load (x3 + i + 4) * rs_load (c3 + i + 4);
  }
  out[0] = rs_vec_sum (l0, h0);
  out[1] = rs_vec_sum (l1, h1);
  out[2] = rs_vec_sum (l2, h2);
  out[3] = rs_vec_sum (l3, h3);
}

#ifdef VP_RS_HAVE_AVX
/* The same four sums with one 8-lane accumulator per output (lane l is
 * rs_dot's acc[l]): half the loads. AVX without FMA, so every product is
 * rounded before it is added, exactly as in rs_dot; chosen at run time
 * (vp_resampler_new), the build itself targets plain x86-64. (Eight
 * outputs at a time ran out of registers and were no faster.) */
typedef float VpRsVec8 __attribute__ ((vector_size (32)));

__attribute__ ((target ("avx"))) static inline VpRsVec8
rs_load8 (const float *p)
{
  VpRsVec8 v;

  memcpy (&v, p, sizeof v);
  return v;
}

__attribute__ ((target ("avx"))) static inline float
rs_vec8_sum (VpRsVec8 a)
{
  return ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]));
}

__attribute__ ((target ("avx"))) static void
rs_dot4_avx (const float *const *x, const float *const *c, gsize n, float *out)
{
  const float *x0 = x[0], *x1 = x[1], *x2 = x[2], *x3 = x[3];
  const float *c0 = c[0], *c1 = c[1], *c2 = c[2], *c3 = c[3];
  VpRsVec8 a0 = { 0 }, a1 = { 0 }, a2 = { 0 }, a3 = { 0 };

  for (gsize i = 0; i < n; i += 8) {
    a0 += rs_load8 (x0 + i) * rs_load8 (c0 + i);
    a1 += rs_load8 (x1 + i) * rs_load8 (c1 + i);
    a2 += rs_load8 (x2 + i) * rs_load8 (c2 + i);
    a3 += rs_load8 (x3 + i) * rs_load8 (c3 + i);
  }
  out[0] = rs_vec8_sum (a0);
  out[1] = rs_vec8_sum (a1);
  out[2] = rs_vec8_sum (a2);
  out[3] = rs_vec8_sum (a3);
}
#endif

/* Produce outputs m_next .. while their support is inside [0, avail_end),
 * or up to m_end when flushing (zeros past the input end). */
static void
rs_produce (VpResampler *r, VpSampleQueue *out, gboolean flushing)
{
  guint64 m_end = (r->n_in * r->up + r->down - 1) / r->down;   /* ceil */
  guint64 in_end = vp_sample_queue_end (&r->in);
  const guint64 step_q = r->down / r->up, step_r = r->down % r->up;
  float buf[256];
  guint nbuf = 0;

  while (r->m_next < m_end) {
    /* output m_next sits at input position n0 + phase/up */
    gint64 lo = (gint64) r->n0 - (gint64) r->hw + 1;
    const float *x, *c;

    /* four outputs at once while all of them are inside the stored input */
    if (r->table && r->m_next + 4 <= m_end && nbuf + 4 <= G_N_ELEMENTS (buf)
        && lo >= (gint64) r->in.first) {
      const float *x4[4], *c4[4];
      guint64 n0 = r->n0, ph = r->phase;
      gboolean inside = TRUE;

      for (guint u = 0; u < 4; u++) {
        gint64 l = (gint64) n0 - (gint64) r->hw + 1;

        if ((guint64) l + r->ntaps > in_end) {
          inside = FALSE;
          break;
        }
        x4[u] = vp_sample_queue_peek (&r->in, (guint64) l);
        c4[u] = r->table + ph * r->ntaps;
        n0 += step_q;
        ph += step_r;
        if (ph >= r->up) {
          ph -= r->up;
          n0++;
        }
      }
      if (inside) {
        r->dot4 (x4, c4, r->ntaps, buf + nbuf);
        nbuf += 4;
        if (nbuf == G_N_ELEMENTS (buf)) {
          vp_sample_queue_append (out, buf, nbuf);
          nbuf = 0;
        }
        r->m_next += 4;
        r->n0 = n0;
        r->phase = ph;
        continue;
      }
    }

    if (!flushing && lo + (gint64) r->ntaps > (gint64) in_end)
      break;
    if (lo >= (gint64) r->in.first && (guint64) lo + r->ntaps <= in_end) {
      x = vp_sample_queue_peek (&r->in, (guint64) lo);
    } else {
      for (guint t = 0; t < r->ntaps; t++) {
        gint64 s = lo + t;
        r->edge[t] = (s >= 0 && (guint64) s < in_end) ? *vp_sample_queue_peek (&r->in, (guint64) s) : 0.0f;
      }
      x = r->edge;
    }
    if (r->table) {
      c = r->table + r->phase * r->ntaps;
    } else {
      rs_fill_dense (r, (double) r->phase / r->up, r->coef);
      c = r->coef;
    }
    buf[nbuf++] = rs_dot (x, c, r->ntaps);
    if (nbuf == G_N_ELEMENTS (buf)) {
      vp_sample_queue_append (out, buf, nbuf);
      nbuf = 0;
    }
    r->m_next++;
    r->n0 += step_q;
    r->phase += step_r;
    if (r->phase >= r->up) {
      r->phase -= r->up;
      r->n0++;
    }
  }
  vp_sample_queue_append (out, buf, nbuf);
  /* keep from the first input sample the next output needs */
  if (r->n0 + 1 > r->hw)
    vp_sample_queue_discard_before (&r->in, r->n0 + 1 - r->hw);
}

void
vp_resampler_push (VpResampler *r, const float *x, gsize n, VpSampleQueue *out)
{
  vp_sample_queue_append (&r->in, x, n);
  r->n_in += n;
  rs_produce (r, out, FALSE);
}

void
vp_resampler_flush (VpResampler *r, VpSampleQueue *out)
{
  rs_produce (r, out, TRUE);
}

float *
vp_resample (const float *x, gsize n, guint in_rate, guint out_rate, gsize *n_out)
{
  VpResampler *r = vp_resampler_new (in_rate, out_rate);
  VpSampleQueue q;
  float *res;

  vp_sample_queue_init (&q);
  vp_resampler_push (r, x, n, &q);
  vp_resampler_flush (r, &q);
  *n_out = q.len;
  res = g_new (float, MAX (q.len, 1));
  memcpy (res, q.data + q.offset, q.len * sizeof (float));
  vp_sample_queue_clear (&q);
  vp_resampler_free (r);
  return res;
}
