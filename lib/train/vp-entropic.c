/* voicepuppet — entropic MAP estimators (ALGORITHMS §1.1, §1.3, §1.5).
 *
 * Multinomial. Stationarity of Σ ω ln θ + Z Σ θ ln θ + λ(Σθ − 1) gives
 * θ_i = −(ω_i/Z) / W(−(ω_i/Z) e^{1+λ/Z}). Everything is evaluated in log
 * form (vp-lambertw.h), and λ (as u = λ/Z) is found by 1-D root finding on
 * g(u) = Σ θ_i(u) − 1 with Newton's method safeguarded by bisection:
 *
 * - Z > 0: a_i = ω_i/Z, y_i = −(1 + u + ln a_i) ≥ 1, s_i = −W₋₁(−e^{−y_i}),
 *   θ_i = a_i/s_i; g is increasing with g' = Σ θ_i/(s_i − 1), u ≤ u_max =
 *   −2 − max ln a_i. If g(u_max) < 0 (weak evidence: every ω_i < Z) the
 *   largest entry m moves to the W₀ branch: parametrised by t = ln s_m ∈
 *   [ln a_m, 0], with y_m = s_m − ln s_m, u = −(1 + y_m + ln a_m), θ_m =
 *   a_m/s_m, the others on W₋₁; g(ln a_m) > 0 > g(0) brackets the root.
 * - Z < 0: b_i = ω_i/|Z|, q_i = W₀(b_i e^{1+u}) from q + ln q = ln b_i + 1 + u,
 *   θ_i = b_i/q_i; g is decreasing with g' = −Σ θ_i/(1 + q_i).
 *
 * The first guess uses the ML answer θ ≈ ω/Σω for the largest entry, which
 * puts Newton within a few steps of the root for rows with many counts. */
#include "vp-entropic.h"

#include <float.h>
#include <math.h>
#include <string.h>
#include <lapacke.h>

#include "vp-lambertw.h"

#define ROOT_TOL 1e-14
#define MAX_ITER 300
#define MAX_BRACKET 200

typedef enum { BRANCH_WM1, BRANCH_WEAK, BRANCH_W0 } Branch;

typedef struct {
  Branch branch;
  guint n, m;            /* kept entries; m = index of the largest (weak branch) */
  const double *a, *la;  /* a_i = ω_i/|Z|, ln a_i */
  double *theta;         /* n, output of eval */
} Row;

/* g(x) = Σ θ_i(x) − 1 and its derivative, where x is u (WM1, W0) or t = ln s_m (WEAK). */
static double
row_eval (const Row *r, double x, double *deriv)
{
  double sum = 0.0, d = 0.0;

  switch (r->branch) {
    case BRANCH_WM1:
      for (guint i = 0; i < r->n; i++) {
        double s = vp_log_wm1 (-(1.0 + x + r->la[i]));

        r->theta[i] = r->a[i] / s;
        sum += r->theta[i];
        d += s > 1.0 ? r->theta[i] / (s - 1.0) : INFINITY;
      }
      break;
    case BRANCH_WEAK:{
      guint m = r->m;
      double sm = exp (x), ym = sm - x, acc = 0.0;

      r->theta[m] = r->a[m] / sm;
      sum = r->theta[m];
      for (guint i = 0; i < r->n; i++) {
        double s;

        if (i == m)
          continue;
        /* y_i = −(1 + u + ln a_i) with u = −(1 + y_m + ln a_m) */
        s = vp_log_wm1 (ym + r->la[m] - r->la[i]);
        r->theta[i] = r->a[i] / s;
        sum += r->theta[i];
        acc += s > 1.0 ? r->theta[i] / (s - 1.0) : INFINITY;
      }
      d = -r->theta[m] + (1.0 - sm) * acc;
      break;
    }
    case BRANCH_W0:
      for (guint i = 0; i < r->n; i++) {
        double q = vp_log_w0 (r->la[i] + 1.0 + x);

        r->theta[i] = r->a[i] / q;
        sum += r->theta[i];
        d -= r->theta[i] / (1.0 + q);
      }
      break;
  }
  *deriv = d;
  return sum - 1.0;
}

/* Root of g on [lo, hi] where g(lo) and g(hi) have opposite signs (glo_pos:
 * g(lo) > 0), starting from x0 inside. Newton, falling back to bisection
 * whenever a step leaves the bracket. Leaves θ at the final point. */
static void
row_solve (const Row *r, double lo, double hi, gboolean glo_pos, double x0)
{
  double x = x0;

  for (guint it = 0; it < MAX_ITER; it++) {
    double d, g = row_eval (r, x, &d), xn;

    if (fabs (g) < ROOT_TOL)
      return;
    if ((g > 0) == glo_pos)
      lo = x;
    else
      hi = x;
    xn = (isfinite (d) && d != 0.0) ? x - g / d : NAN;
    if (!(xn > lo && xn < hi))
      xn = 0.5 * (lo + hi);
    if (xn == x || hi - lo <= 4 * DBL_EPSILON * MAX (1.0, fabs (x)))
      return;
    x = xn;
  }
}

guint
vp_entropic_map (const double *omega, guint n, double z, double *theta)
{
  g_autofree double *buf = NULL;
  g_autofree guint *idx = NULL;
  double *a, *la, *th, total = 0.0, amax = -INFINITY, lz;
  guint k = 0, m = 0;
  Row r;

  g_return_val_if_fail (n > 0, 0);
  idx = g_new (guint, n);
  buf = g_new (double, 3 * (gsize) n);
  a = buf;
  la = buf + n;
  th = buf + 2 * n;

  for (guint i = 0; i < n; i++)
    if (omega[i] > 0.0 && isfinite (omega[i])) {
      idx[k] = i;
      a[k] = omega[i];
      total += omega[i];
      k++;
    }
  if (k == 0) {
    for (guint i = 0; i < n; i++)
      theta[i] = 1.0 / n;
    return n;
  }
  if (k == 1 || z == 0.0 || !isfinite (z)) {
    /* spike, or maximum likelihood */
    for (guint i = 0; i < n; i++)
      theta[i] = 0.0;
    for (guint j = 0; j < k; j++)
      theta[idx[j]] = a[j] / total;
    return k;
  }

  lz = log (fabs (z));
  for (guint j = 0; j < k; j++) {
    la[j] = log (a[j]) - lz;
    a[j] /= fabs (z);
    if (la[j] > amax) {
      amax = la[j];
      m = j;
    }
  }
  r = (Row) { BRANCH_WM1, k, m, a, la, th };

  if (z > 0.0) {
    double u_max = -2.0 - amax, d, g_max, s0, u0, g0, step = 1.0, lo, hi;

    g_max = row_eval (&r, u_max, &d);
    if (g_max < 0.0) {
      /* weak evidence: t = ln s_m in [ln a_m, 0], g(ln a_m) > 0 > g(0) */
      r.branch = BRANCH_WEAK;
      row_solve (&r, la[m], 0.0, TRUE, 0.5 * la[m]);
    } else if (g_max > 0.0) {
      /* ML guess for the largest entry: s_m = a_m / θ_m ≈ Σω / Z */
      s0 = MAX (total / z, 1.0 + 1e-6);
      u0 = MIN (-(1.0 + (s0 - log (s0)) + amax), u_max);
      g0 = row_eval (&r, u0, &d);
      if (g0 < 0.0) {
        lo = u0;
        hi = u_max;
      } else {
        hi = u0;
        lo = u0 - step;
        for (guint b = 0; b < MAX_BRACKET && row_eval (&r, lo, &d) >= 0.0; b++) {
          hi = lo;
          step *= 2.0;
          lo -= step;
        }
      }
      row_solve (&r, lo, hi, FALSE, u0 > lo && u0 < hi ? u0 : 0.5 * (lo + hi));
    }
    /* g_max == 0: θ at u_max is exact */
  } else {
    double s0 = MAX (total / fabs (z), 1e-300), u0, d, g0, step = 1.0, lo, hi;

    r.branch = BRANCH_W0;
    u0 = s0 + log (s0) - amax - 1.0;
    g0 = row_eval (&r, u0, &d);
    if (g0 > 0.0) {
      lo = u0;
      hi = u0 + step;
      for (guint b = 0; b < MAX_BRACKET && row_eval (&r, hi, &d) > 0.0; b++) {
        lo = hi;
        step *= 2.0;
        hi += step;
      }
    } else {
      hi = u0;
      lo = u0 - step;
      for (guint b = 0; b < MAX_BRACKET && row_eval (&r, lo, &d) <= 0.0; b++) {
        hi = lo;
        step *= 2.0;
        lo -= step;
      }
    }
    row_solve (&r, lo, hi, TRUE, 0.5 * (lo + hi));
  }

  {
    double s = 0.0;
    guint nz = 0;

    for (guint j = 0; j < k; j++)
      s += th[j];
    for (guint i = 0; i < n; i++)
      theta[i] = 0.0;
    for (guint j = 0; j < k; j++) {
      theta[idx[j]] = th[j] / s;
      nz += theta[idx[j]] > 0.0;
    }
    return nz;
  }
}

double
vp_neg_entropy (const double *theta, guint n)
{
  double s = 0.0;

  for (guint i = 0; i < n; i++)
    if (theta[i] > 0.0)
      s += theta[i] * log (theta[i]);
  return s;
}

double
vp_entropic_objective (const double *omega, const double *theta, guint n, double z)
{
  double f = 0.0;

  for (guint i = 0; i < n; i++) {
    if (omega[i] > 0.0) {
      if (!(theta[i] > 0.0))
        return -INFINITY;
      f += omega[i] * log (theta[i]);
    }
  }
  return f + z * vp_neg_entropy (theta, n);
}

gboolean
vp_entropic_trim_test (double theta, double gradient, double z)
{
  if (!(z > 0.0) || !(theta > 0.0))
    return FALSE;
  return log (theta) <= -gradient / z;
}

gboolean
vp_entropic_gaussian_cov (const double *scatter, double n, double z, guint d,
                          double prior_scale, const double *prior_diag, double *cov)
{
  double den = n + z;

  if (!(den > 0.0))
    return FALSE;
  for (guint i = 0; i < d; i++) {
    for (guint j = 0; j < i; j++)
      cov[i * d + j] = cov[j * d + i] =
          0.5 * (scatter[i * d + j] + scatter[j * d + i]) / den;
    cov[i * d + i] = (scatter[i * d + i]
        + (prior_scale != 0.0 ? prior_scale * prior_diag[i] : 0.0)) / den;
  }
  return TRUE;
}

gboolean
vp_condition_covariance (double *cov, guint d, double rcond_min)
{
  g_autofree double *w = NULL, *v = NULL, *tmp = NULL;
  double lmax, lmin, logvol = 0.0, newvol = 0.0, c;
  lapack_int info;

  if (d == 0)
    return FALSE;
  for (gsize i = 0; i < (gsize) d * d; i++)
    if (!isfinite (cov[i]))
      return FALSE;
  /* cheap test first: Cholesky and LAPACK's 1-norm estimate of the
   * reciprocal condition number (what MATLAB's rcond reports) */
  {
    double anorm = 0.0, rc = 0.0;

    v = g_memdup2 (cov, sizeof (double) * d * d);
    for (guint j = 0; j < d; j++) {
      double col = 0.0;

      for (guint i = 0; i < d; i++)
        col += fabs (cov[i * d + j]);
      anorm = MAX (anorm, col);
    }
    if (LAPACKE_dpotrf (LAPACK_ROW_MAJOR, 'L', (lapack_int) d, v, (lapack_int) d) == 0
        && LAPACKE_dpocon (LAPACK_ROW_MAJOR, 'L', (lapack_int) d, v, (lapack_int) d, anorm,
            &rc) == 0 && rc > rcond_min)
      return FALSE;
    memcpy (v, cov, sizeof (double) * d * d);
  }
  w = g_new (double, d);
  info = LAPACKE_dsyev (LAPACK_ROW_MAJOR, 'V', 'L', (lapack_int) d, v, (lapack_int) d, w);
  if (info != 0)
    return FALSE;
  lmin = w[0];
  lmax = w[d - 1];
  if (!(lmax > 0.0) || lmin >= rcond_min * lmax)
    return FALSE;
  for (guint i = 0; i < d; i++) {
    logvol += log (MAX (w[i], DBL_MIN));
    w[i] = MAX (w[i], rcond_min * lmax);
    newvol += log (w[i]);
  }
  logvol = MAX (logvol, log (4.0 * DBL_MIN));
  c = exp ((logvol - newvol) / d);
  /* cov = V diag(c·w) Vᵀ; columns of v are the eigenvectors */
  tmp = g_new (double, (gsize) d * d);
  for (guint i = 0; i < d; i++)
    for (guint k = 0; k < d; k++)
      tmp[i * d + k] = v[i * d + k] * c * w[k];
  for (guint i = 0; i < d; i++)
    for (guint j = 0; j <= i; j++) {
      double sum = 0.0;

      for (guint k = 0; k < d; k++)
        sum += tmp[i * d + k] * v[j * d + k];
      cov[i * d + j] = cov[j * d + i] = sum;
    }
  return TRUE;
}

double
vp_gaussian_entropy (guint d, double logdet)
{
  return 0.5 * (d * (1.0 + log (2.0 * G_PI)) + logdet);
}
