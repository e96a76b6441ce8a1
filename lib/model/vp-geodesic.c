/* voicepuppet — Brand's geodesic: block-tridiagonal maximum-likelihood
 * trajectory (ALGORITHMS §3.2–3.3).
 *
 * Notation. P_t = [A B; Bᵀ D] (D×D blocks), B' = αB, D' = α²D, and the
 * information vector η_t = P_t [μ_t; μ̇_t] = [η_x; η_v]. Frame t's term
 * J_t(y_t, y_{t−1}) contributes
 *   H_tt      += A + B' + B'ᵀ + D'           g_t     += η_x + α η_v
 *   H_{t−1,t−1} += D'                        g_{t−1} −= α η_v
 *   H_{t,t−1}  = −(B' + D'),  H_{t−1,t} = −(B'ᵀ + D')
 * (this is §3.2's g with m = μ̇/α folded into η, so α never divides).
 * Frame 0 without y_prev uses Ã_0 = A − B D⁻¹ Bᵀ and g_0 = η_x − B D⁻¹ η_v
 * (= Ã_0 μ_0); with y_prev it is a full term with y_{−1} = y_prev fixed,
 * which moves −H_{0,−1} y_prev = α(B + αD) y_prev to the right-hand side.
 *
 * Solver: block Thomas in the form
 *   S_0 = H_00, r_0 = g_0
 *   S_{t−1} = L Lᵀ,  W = L⁻¹ H_{t−1,t},  v = L⁻¹ r_{t−1}
 *   S_t = H_tt − WᵀW,  r_t = g_t − Wᵀ v
 *   G_{t−1} = L⁻ᵀ W = S_{t−1}⁻¹ H_{t−1,t},  u_{t−1} = L⁻ᵀ v = S_{t−1}⁻¹ r_{t−1}
 *   back pass: y_{T−1} = S_{T−1}⁻¹ r_{T−1},  y_t = u_t − G_t y_{t+1}.
 * Step t needs only frame t: it first adds frame t's contribution to block
 * t−1 (which completes S_{t−1}, r_{t−1}), then eliminates. Only [G_t | u_t]
 * is kept per frame (D(D+1) doubles), so memory is about T·D², half of
 * keeping both L_t and W_t, for one extra triangular solve per frame (which
 * also makes the back pass a single matrix–vector product per frame).
 *
 * Internal D×D blocks are column-major. P_t is symmetric, so its row-major
 * storage is also its column-major storage and BLAS can read its blocks in
 * place with leading dimension 2D. */
#define _DEFAULT_SOURCE 1  /* madvise, MAP_ANONYMOUS */
#include "vp-geodesic.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "core/vp-error.h"
#include "core/vp-linalg.h"

static gboolean
vp_geodesic_check_params (const VpGeodesicParams *params, GError **error)
{
  if (params->dim == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "geodesic: dimension must be at least 1");
    return FALSE;
  }
  if (!isfinite (params->alpha) || params->alpha <= 0.0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                 "geodesic: velocity scale α = f_out/f_train must be finite and > 0 (got %g)",
                 params->alpha);
    return FALSE;
  }
  return TRUE;
}

/* TRUE if every x[i] is finite: x·0 is 0 for finite x and NaN otherwise
 * (relies on IEEE semantics: never build lib/ with -ffast-math).
 * Branch-free with four accumulators, several times faster than isfinite()
 * per element on the 4D² entries checked per frame. */
static gboolean
vp_geodesic_all_finite (const double *x, gsize n)
{
  double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
  gsize i = 0;

  for (; i + 4 <= n; i += 4) {
    a0 += x[i] * 0.0;
    a1 += x[i + 1] * 0.0;
    a2 += x[i + 2] * 0.0;
    a3 += x[i + 3] * 0.0;
  }
  for (; i < n; i++)
    a0 += x[i] * 0.0;
  return (a0 + a1) + (a2 + a3) == 0.0;
}

/* Validates what the solver reads of frame t: finite values and a
 * non-negative diagonal (a necessary condition for a valid precision). */
static gboolean
vp_geodesic_check_frame (guint t, guint dim, gboolean diagonal, const double *prec,
                         const double *info, GError **error)
{
  const guint n = 2 * dim;
  gboolean finite;

  if (prec == NULL || info == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
                 "geodesic: frame callback returned no data for frame %u", t);
    return FALSE;
  }
  finite = vp_geodesic_all_finite (info, n);
  if (diagonal) {
    for (guint i = 0; i < n && finite; i++)
      finite = isfinite (prec[(gsize) i * n + i]);
  } else {
    finite = finite && vp_geodesic_all_finite (prec, (gsize) n * n);
  }
  if (!finite) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                 "geodesic: frame %u has a NaN or infinite value in its precision or mean", t);
    return FALSE;
  }
  for (guint i = 0; i < n; i++)
    if (prec[(gsize) i * n + i] < 0.0) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                   "geodesic: frame %u has a negative precision on its diagonal (entry %u): "
                   "not a valid precision matrix", t, i);
      return FALSE;
    }
  return TRUE;
}

static void
vp_geodesic_set_not_pd (GError **error, guint t)
{
  g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
               "geodesic: the system is not positive definite at frame %u "
               "(the precisions of the frames up to %u are not valid precision matrices)",
               t, t + 1);
}

/* Workspace, allocated once per call (never per frame). The per-frame store
 * (T·D(D+1) doubles: 235 MB for an hour at D = 16) is written once in the
 * forward pass and read once in the back pass, so first-touch page faults
 * were a visible share of the run time (~50 % at D = 16 on the benchmark
 * VM); on Linux large stores ask for transparent huge pages (512× fewer
 * faults, no other effect). */
typedef struct {
  double  *big;        /* per-frame store */
  gsize    big_bytes;
  gboolean big_mapped;
  double  *small;      /* fixed-size scratch, zeroed */
} VpGeodesicWork;

static gboolean
vp_geodesic_work_alloc (VpGeodesicWork *w, guint n_frames, gsize per_frame, gsize fixed,
                        GError **error)
{
  memset (w, 0, sizeof *w);
  if (per_frame > 0 && (gsize) n_frames > G_MAXSIZE / sizeof (double) / per_frame) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED,
                 "geodesic: %u frames need more memory than can be addressed", n_frames);
    return FALSE;
  }
  w->big_bytes = sizeof (double) * (gsize) n_frames * per_frame;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  /* Above glibc's largest mmap threshold (32 MiB) malloc maps fresh pages
   * anyway; below it, leave reuse of freed memory to malloc. */
  if (w->big_bytes > ((gsize) 32 << 20)) {
    void *m = mmap (NULL, w->big_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m != MAP_FAILED) {
      (void) madvise (m, w->big_bytes, MADV_HUGEPAGE);
      w->big = m;
      w->big_mapped = TRUE;
    }
  }
#endif
  if (w->big == NULL && w->big_bytes > 0)
    w->big = g_try_malloc (w->big_bytes);
  w->small = g_try_malloc0 (sizeof (double) * fixed);
  if ((w->big == NULL && w->big_bytes > 0) || w->small == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED,
                 "geodesic: cannot allocate the workspace for %u frames (%.0f MB)", n_frames,
                 w->big_bytes / 1e6);
    return FALSE;
  }
  return TRUE;
}

static void
vp_geodesic_work_free (VpGeodesicWork *w)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (w->big_mapped) {
    munmap (w->big, w->big_bytes);
    w->big = NULL;
  }
#endif
  g_free (w->big);
  g_free (w->small);
}

/* Diagonal P_t: D independent scalar tridiagonal systems, solved together so
 * that each frame is fetched once. O(T·D) time, T·D extra memory. */
static gboolean
vp_geodesic_solve_diagonal (const VpGeodesicParams *params, guint T,
                            VpGeodesicInfoFunc frame_func, gpointer user_data,
                            const double *y_prev, double *y, GError **error)
{
  const guint D = params->dim, n = 2 * D;
  const double al = params->alpha, al2 = al * al;
  VpGeodesicWork w;
  double *g, *s, *r, *sp, *si;
  const double *P, *eta;
  gboolean ok = FALSE;

  if (!vp_geodesic_work_alloc (&w, T - 1, D, 2 * D + (gsize) n * n + n, error))
    goto out;
  s = w.small;          /* S_{t−1} per dimension (pending, then complete) */
  r = s + D;            /* r_{t−1} */
  sp = r + D;           /* callback scratch: precision, information */
  si = sp + (gsize) n * n;
  g = w.big;            /* G_t, (T−1) × D */

  P = sp; eta = si;
  frame_func (0, user_data, &P, &eta, sp, si);
  if (!vp_geodesic_check_frame (0, D, TRUE, P, eta, error))
    goto out;
  for (guint i = 0; i < D; i++) {
    const double a = P[(gsize) i * n + i], dd = al2 * P[(gsize) (D + i) * n + D + i];
    if (y_prev != NULL) {
      s[i] = a + dd;
      r[i] = eta[i] + al * eta[D + i] + dd * y_prev[i];
    } else {
      s[i] = a;
      r[i] = eta[i];
    }
  }

  for (guint t = 1; t < T; t++) {
    double *gt = g + (gsize) (t - 1) * D, *u = y + (gsize) (t - 1) * D;

    P = sp; eta = si;
    frame_func (t, user_data, &P, &eta, sp, si);
    if (!vp_geodesic_check_frame (t, D, TRUE, P, eta, error))
      goto out;
    for (guint i = 0; i < D; i++) {
      const double a = P[(gsize) i * n + i], dd = al2 * P[(gsize) (D + i) * n + D + i];
      const double st = s[i] + dd;          /* S_{t−1} complete */
      double inv;

      if (!(st > 0.0)) {
        vp_geodesic_set_not_pd (error, t - 1);
        goto out;
      }
      inv = 1.0 / st;
      u[i] = (r[i] - al * eta[D + i]) * inv; /* u_{t−1} */
      gt[i] = -dd * inv;                     /* G_{t−1} = S⁻¹ H_{t−1,t}, H_{t−1,t} = −D' */
      /* S_t = a + D' − D'²/S_{t−1}, written without cancellation */
      s[i] = a + dd * (s[i] * inv);
      r[i] = eta[i] + al * eta[D + i] + dd * u[i];
    }
  }

  for (guint i = 0; i < D; i++) {
    if (!(s[i] > 0.0)) {
      vp_geodesic_set_not_pd (error, T - 1);
      goto out;
    }
    y[(gsize) (T - 1) * D + i] = r[i] / s[i];
  }
  for (guint t = T - 1; t-- > 0;) {
    const double *gt = g + (gsize) t * D, *yn = y + (gsize) (t + 1) * D;
    double *yt = y + (gsize) t * D;
    for (guint i = 0; i < D; i++)
      yt[i] -= gt[i] * yn[i];
  }
  ok = TRUE;
out:
  vp_geodesic_work_free (&w);
  return ok;
}

/* Full 2D×2D precisions: block Thomas with Cholesky, O(T·D³).
 *
 * Each D×(D+1) column-major "augmented" block carries a matrix and its
 * right-hand side in the last column, so one BLAS call treats both:
 *   SA = [S_{t−1} | r_{t−1}]                 (only the lower triangle of S used)
 *   C_{t−1} = L⁻¹ [H_{t−1,t} | r_{t−1}] = [W | v]          (dtrsm)
 *   [S_t | r_t] = [H_tt | g_t] − Wᵀ [W | v]                (dgemm)
 *   C_{t−1} := L⁻ᵀ C_{t−1} = [G_{t−1} | u_{t−1}]          (dtrsm), kept.
 * Four BLAS/LAPACK calls per frame (dpotrf, dtrsm, dgemm, dtrsm). */
static gboolean
vp_geodesic_solve_full (const VpGeodesicParams *params, guint T,
                        VpGeodesicInfoFunc frame_func, gpointer user_data,
                        const double *y_prev, double *y, GError **error)
{
  const guint D = params->dim, n = 2 * D, m = D + 1;
  const gsize DD = (gsize) D * D, Dm = (gsize) D * m;
  const double al = params->alpha, al2 = al * al;
  VpGeodesicWork w;
  double *C, *SA, *SN, *X, *v, *sp, *si;
  const double *P, *eta;
  gboolean ok = FALSE;

  if (!vp_geodesic_work_alloc (&w, T - 1, Dm, 2 * Dm + DD + D + (gsize) n * n + n, error))
    goto out;
  SA = w.small;         /* [S_{t−1} | r_{t−1}], then L in its lower triangle */
  SN = SA + Dm;         /* [S_t | r_t] being built */
  X = SN + Dm;          /* frame 0 Schur complement scratch */
  v = X + DD;
  sp = v + D;           /* callback scratch */
  si = sp + (gsize) n * n;
  C = w.big;            /* [G_t | u_t], (T−1) × D×(D+1) */

  /* Frame 0. */
  P = sp; eta = si;
  frame_func (0, user_data, &P, &eta, sp, si);
  if (!vp_geodesic_check_frame (0, D, FALSE, P, eta, error))
    goto out;
  if (y_prev != NULL) {
    /* S_0 = A + α(B + Bᵀ) + α²D;  r_0 = η_x + α η_v + α B y_prev + α² D y_prev */
    double *r = SA + DD;
    for (guint j = 0; j < D; j++)
      for (guint i = 0; i < D; i++)
        SA[j * D + i] = P[(gsize) j * n + i]
                        + al * (P[(gsize) (D + j) * n + i] + P[(gsize) j * n + D + i])
                        + al2 * P[(gsize) (D + j) * n + D + i];
    for (guint i = 0; i < D; i++)
      r[i] = eta[i] + al * eta[D + i];
    cblas_dgemv (CblasColMajor, CblasNoTrans, (int) D, (int) D, al, P + (gsize) D * n, (int) n,
                 y_prev, 1, 1.0, r, 1);
    cblas_dgemv (CblasColMajor, CblasNoTrans, (int) D, (int) D, al2, P + (gsize) D * n + D,
                 (int) n, y_prev, 1, 1.0, r, 1);
  } else {
    /* Marginal: D_0 = L_D L_Dᵀ, X = L_D⁻¹ Bᵀ, Ã = A − XᵀX, r_0 = η_x − Xᵀ L_D⁻¹ η_v. */
    double *LD = SN, *r = SA + DD;
    for (guint j = 0; j < D; j++)
      for (guint i = 0; i < D; i++) {
        LD[j * D + i] = P[(gsize) (D + j) * n + D + i];
        X[j * D + i] = P[(gsize) j * n + D + i];
        SA[j * D + i] = P[(gsize) j * n + i];
      }
    if (LAPACKE_dpotrf_work (LAPACK_COL_MAJOR, 'L', (lapack_int) D, LD, (lapack_int) D) != 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                   "geodesic: the velocity block of frame 0's precision is not positive "
                   "definite, so its marginal position precision is undefined");
      goto out;
    }
    cblas_dtrsm (CblasColMajor, CblasLeft, CblasLower, CblasNoTrans, CblasNonUnit, (int) D,
                 (int) D, 1.0, LD, (int) D, X, (int) D);
    cblas_dsyrk (CblasColMajor, CblasLower, CblasTrans, (int) D, (int) D, -1.0, X, (int) D,
                 1.0, SA, (int) D);
    memcpy (v, eta + D, sizeof (double) * D);
    cblas_dtrsv (CblasColMajor, CblasLower, CblasNoTrans, CblasNonUnit, (int) D, LD, (int) D,
                 v, 1);
    memcpy (r, eta, sizeof (double) * D);
    cblas_dgemv (CblasColMajor, CblasTrans, (int) D, (int) D, -1.0, X, (int) D, v, 1, 1.0, r, 1);
  }

  for (guint t = 1; t < T; t++) {
    double *Ct = C + (gsize) (t - 1) * Dm, *tmp;
    const double *Pb, *Pbt, *Pd;

    P = sp; eta = si;
    frame_func (t, user_data, &P, &eta, sp, si);
    if (!vp_geodesic_check_frame (t, D, FALSE, P, eta, error))
      goto out;
    Pb = P + (gsize) D * n;      /* B  (column-major view, ld n) */
    Pbt = P + D;                 /* Bᵀ */
    Pd = P + (gsize) D * n + D;  /* D  */

    /* Complete block t−1: S_{t−1} += D'_t (lower triangle), r_{t−1} −= α η_v. */
    for (guint j = 0; j < D; j++)
      for (guint i = j; i < D; i++)
        SA[j * D + i] += al2 * Pd[(gsize) j * n + i];
    for (guint i = 0; i < D; i++)
      SA[DD + i] -= al * eta[D + i];
    if (LAPACKE_dpotrf_work (LAPACK_COL_MAJOR, 'L', (lapack_int) D, SA, (lapack_int) D) != 0) {
      vp_geodesic_set_not_pd (error, t - 1);
      goto out;
    }

    /* [W | v] = L⁻¹ [H_{t−1,t} | r_{t−1}],  H_{t−1,t} = −α(Bᵀ + αD). */
    for (guint j = 0; j < D; j++)
      for (guint i = 0; i < D; i++)
        Ct[j * D + i] = -al * (Pbt[(gsize) j * n + i] + al * Pd[(gsize) j * n + i]);
    memcpy (Ct + DD, SA + DD, sizeof (double) * D);
    cblas_dtrsm (CblasColMajor, CblasLeft, CblasLower, CblasNoTrans, CblasNonUnit, (int) D,
                 (int) m, 1.0, SA, (int) D, Ct, (int) D);

    /* [S_t | r_t] = [A + α(B + Bᵀ) + α²D | η_x + α η_v] − Wᵀ [W | v]. */
    for (guint j = 0; j < D; j++)
      for (guint i = 0; i < D; i++)
        SN[j * D + i] = P[(gsize) j * n + i] + al * (Pb[(gsize) j * n + i] + Pbt[(gsize) j * n + i])
                        + al2 * Pd[(gsize) j * n + i];
    for (guint i = 0; i < D; i++)
      SN[DD + i] = eta[i] + al * eta[D + i];
    cblas_dgemm (CblasColMajor, CblasTrans, CblasNoTrans, (int) D, (int) m, (int) D, -1.0, Ct,
                 (int) D, Ct, (int) D, 1.0, SN, (int) D);

    /* Keep [G_{t−1} | u_{t−1}] = L⁻ᵀ [W | v]. */
    cblas_dtrsm (CblasColMajor, CblasLeft, CblasLower, CblasTrans, CblasNonUnit, (int) D,
                 (int) m, 1.0, SA, (int) D, Ct, (int) D);

    tmp = SA; SA = SN; SN = tmp;
  }

  if (LAPACKE_dpotrf_work (LAPACK_COL_MAJOR, 'L', (lapack_int) D, SA, (lapack_int) D) != 0) {
    vp_geodesic_set_not_pd (error, T - 1);
    goto out;
  }
  {
    double *yl = y + (gsize) (T - 1) * D;
    memcpy (yl, SA + DD, sizeof (double) * D);
    cblas_dtrsv (CblasColMajor, CblasLower, CblasNoTrans, CblasNonUnit, (int) D, SA, (int) D, yl, 1);
    cblas_dtrsv (CblasColMajor, CblasLower, CblasTrans, CblasNonUnit, (int) D, SA, (int) D, yl, 1);
  }
  /* y_t = u_t − G_t y_{t+1} */
  for (guint t = T - 1; t-- > 0;) {
    const double *Ct = C + (gsize) t * Dm;
    memcpy (y + (gsize) t * D, Ct + DD, sizeof (double) * D);
    cblas_dgemv (CblasColMajor, CblasNoTrans, (int) D, (int) D, -1.0, Ct, (int) D,
                 y + (gsize) (t + 1) * D, 1, 1.0, y + (gsize) t * D, 1);
  }
  ok = TRUE;
out:
  vp_geodesic_work_free (&w);
  return ok;
}

gboolean
vp_geodesic_solve_info (const VpGeodesicParams *params, guint T,
                        VpGeodesicInfoFunc frame_func, gpointer user_data,
                        const double *y_prev, double *y, GError **error)
{
  gboolean ok;

  g_return_val_if_fail (params != NULL, FALSE);
  g_return_val_if_fail (error == NULL || *error == NULL, FALSE);

  if (!vp_geodesic_check_params (params, error))
    return FALSE;
  if (T == 0)
    return TRUE;
  g_return_val_if_fail (frame_func != NULL, FALSE);
  g_return_val_if_fail (y != NULL, FALSE);
  if (y_prev != NULL && !vp_all_finite (y_prev, params->dim)) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                 "geodesic: the previous frame y_prev holds a NaN or infinite value");
    return FALSE;
  }

  if (params->diagonal)
    ok = vp_geodesic_solve_diagonal (params, T, frame_func, user_data, y_prev, y, error);
  else
    ok = vp_geodesic_solve_full (params, T, frame_func, user_data, y_prev, y, error);

  /* Finite inputs can still overflow (absurdly large or ill-conditioned
   * precisions): never hand back a non-finite trajectory as success. */
  if (ok && !vp_all_finite (y, (gsize) T * params->dim)) {
    g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
                 "geodesic: the trajectory overflowed (precisions too large or too "
                 "ill-conditioned)");
    ok = FALSE;
  }
  return ok;
}

/* Mean-form callback → information form: η = P [μ; μ̇]. */
typedef struct {
  VpGeodesicFrameFunc func;
  gpointer            user_data;
  guint               n;
  gboolean            diagonal;
  double             *mean;     /* 2D scratch handed to the user's callback */
} VpGeodesicMeanAdapter;

static void
vp_geodesic_mean_to_info (guint t, gpointer data, const double **prec, const double **info,
                          double *scratch_prec, double *scratch_info)
{
  VpGeodesicMeanAdapter *ad = data;
  const guint n = ad->n;
  const double *mean = ad->mean, *P;

  *prec = scratch_prec;
  ad->func (t, ad->user_data, prec, &mean, scratch_prec, ad->mean);
  P = *prec;
  *info = scratch_info;
  if (P == NULL || mean == NULL) {
    *prec = NULL;  /* reported by the frame check */
    return;
  }
  if (ad->diagonal) {
    for (guint i = 0; i < n; i++)
      scratch_info[i] = P[(gsize) i * n + i] * mean[i];
  } else {
    /* P symmetric: dsymv reads one triangle; the frame check still reads both. */
    cblas_dsymv (CblasRowMajor, CblasUpper, (int) n, 1.0, P, (int) n, mean, 1, 0.0,
                 scratch_info, 1);
  }
}

gboolean
vp_geodesic_solve (const VpGeodesicParams *params, guint T,
                   VpGeodesicFrameFunc frame_func, gpointer user_data,
                   const double *y_prev, double *y, GError **error)
{
  VpGeodesicMeanAdapter ad;
  gboolean ok;

  g_return_val_if_fail (params != NULL, FALSE);
  g_return_val_if_fail (error == NULL || *error == NULL, FALSE);

  if (!vp_geodesic_check_params (params, error))
    return FALSE;
  if (T == 0)
    return TRUE;
  g_return_val_if_fail (frame_func != NULL, FALSE);

  ad.func = frame_func;
  ad.user_data = user_data;
  ad.n = 2 * params->dim;
  ad.diagonal = params->diagonal;
  ad.mean = g_new0 (double, ad.n);
  ok = vp_geodesic_solve_info (params, T, vp_geodesic_mean_to_info, &ad, y_prev, y, error);
  g_free (ad.mean);
  return ok;
}
