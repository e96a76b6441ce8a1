/* voicepuppet — autocorrelation LPC and polynomial roots. */
#include "vp-lpc.h"

#include <math.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>

void
vp_autocorr (const double *x, guint n, guint p, double *r)
{
  for (guint k = 0; k <= p; k++)
    r[k] = k < n ? cblas_ddot ((int) (n - k), x, 1, x + k, 1) : 0.0;
}

double
vp_levinson (const double *r, guint p, double *a, double *k)
{
  double e = r[0];

  g_return_val_if_fail (p <= VP_LPC_MAX_ORDER, 0.0);
  memset (a, 0, (p + 1) * sizeof (double));
  a[0] = 1.0;
  if (k)
    memset (k, 0, p * sizeof (double));
  if (!(e > 0.0) || !isfinite (e))
    return 0.0;

  for (guint i = 1; i <= p; i++) {
    double acc = r[i], ki, e_new;

    for (guint j = 1; j < i; j++)
      acc += a[j] * r[i - j];
    ki = -acc / e;
    e_new = (1.0 - ki * ki) * e;
    if (!(fabs (ki) < 1.0) || !(e_new > 0.0))
      break;                      /* singular from here on: keep order i − 1 */
    /* a_j += k_i a_{i−j}, in place by pairs (j, i − j) */
    for (guint j = 1, l = i - 1; j <= l; j++, l--) {
      double aj = a[j], al = a[l];

      a[j] = aj + ki * al;
      a[l] = al + ki * aj;
    }
    a[i] = ki;
    if (k)
      k[i - 1] = ki;
    e = e_new;
  }
  return e;
}

void
vp_lpc_to_cepstrum (const double *a, guint p, double ln_gain, double *c, guint n_c)
{
  if (n_c == 0)
    return;
  c[0] = ln_gain;
  for (guint n = 1; n < n_c; n++) {
    double s = 0.0;
    guint k0 = n > p ? n - p : 1;

    for (guint k = k0; k < n; k++)
      s += k * c[k] * a[n - k];
    c[n] = (n <= p ? -a[n] : 0.0) - s / n;
  }
}

/* v = p(z), d = p'(z) of the monic p(z) = z^m + q_1 z^{m−1} + … + q_m at n
 * points z = x + iy, by Horner. The points are independent, so the loop over
 * them is the inner one: the compiler vectorises it (each lane does the very
 * operations of the scalar recursion, in the same order), and the AVX clone
 * (no FMA: products still rounded before they are added) is taken at run
 * time where the CPU has it. */
__attribute__ ((target_clones ("avx", "default"))) static void
horner_batch (const double *q, guint m, guint n, const double *restrict x,
              const double *restrict y, double *restrict vr, double *restrict vi,
              double *restrict dr, double *restrict di)
{
  for (guint l = 0; l < n; l++) {
    vr[l] = 1.0;
    vi[l] = dr[l] = di[l] = 0.0;
  }
  for (guint i = 1; i <= m; i++) {
    const double qi = q[i];

    for (guint l = 0; l < n; l++) {
      double xr = x[l], xi = y[l], t;

      t = dr[l] * xr - di[l] * xi + vr[l];
      di[l] = dr[l] * xi + di[l] * xr + vi[l];
      dr[l] = t;
      t = vr[l] * xr - vi[l] * xi + qi;
      vi[l] = vr[l] * xi + vi[l] * xr;
      vr[l] = t;
    }
  }
}

/* Aberth–Ehrlich simultaneous iteration on the monic z^m + q_1 z^{m−1} + … + q_m,
 * Gauss–Seidel order (root k's correction sees the new z_j, j < k).
 * Plain real arithmetic (no libgcc complex division: this is the hot loop
 * of the formant tracker). Each sweep first evaluates p and p' at every
 * root still moving, in one batch: z_k does not change before its own turn
 * in the sweep, so this is exactly the root-by-root order. Returns FALSE if
 * it does not converge. */
static gboolean
roots_aberth (const double *q, guint m, double *zr, double *zi, gboolean warm)
{
  gboolean done[VP_LPC_MAX_ORDER] = { FALSE };
  guint n_done = 0, idx[VP_LPC_MAX_ORDER];
  double bx[VP_LPC_MAX_ORDER], by[VP_LPC_MAX_ORDER];
  double bvr[VP_LPC_MAX_ORDER], bvi[VP_LPC_MAX_ORDER], bdr[VP_LPC_MAX_ORDER], bdi[VP_LPC_MAX_ORDER];

  if (!warm) {
    /* on a circle of the roots' geometric mean radius, off the real axis */
    double radius = pow (fabs (q[m]), 1.0 / m);

    if (!(radius > 0.0) || !isfinite (radius))
      radius = 1.0;
    for (guint k = 0; k < m; k++) {
      double ph = 2.0 * G_PI * k / m + 0.5 * G_PI / m;
      zr[k] = radius * cos (ph);
      zi[k] = radius * sin (ph);
    }
  }

  for (guint it = 0; it < 500 && n_done < m; it++) {
    guint n = 0;

    for (guint k = 0; k < m; k++)
      if (!done[k]) {
        idx[n] = k;
        bx[n] = zr[k];
        by[n] = zi[k];
        n++;
      }
    horner_batch (q, m, n, bx, by, bvr, bvi, bdr, bdi);

    for (guint a = 0; a < n; a++) {
      guint k = idx[a];
      double xr = bx[a], xi = by[a];
      double vr = bvr[a], vi = bvi[a], dr = bdr[a], di = bdi[a], sr = 0.0, si = 0.0;
      double rr, ri, den, wr, wi, tr, ti;

      if (vr == 0.0 && vi == 0.0) {
        done[k] = TRUE;
        n_done++;
        continue;
      }
      /* s = Σ_{j≠k} 1/(z_k − z_j) */
      for (guint j = 0; j < m; j++) {
        double ar, ai, d2;

        if (j == k)
          continue;
        ar = xr - zr[j];
        ai = xi - zi[j];
        d2 = 1.0 / (ar * ar + ai * ai);
        sr += ar * d2;
        si -= ai * d2;
      }
      /* ratio = v / d */
      den = dr * dr + di * di;
      rr = (vr * dr + vi * di) / den;
      ri = (vi * dr - vr * di) / den;
      /* w = ratio / (1 − ratio·s) */
      tr = 1.0 - (rr * sr - ri * si);
      ti = -(rr * si + ri * sr);
      den = tr * tr + ti * ti;
      wr = (rr * tr + ri * ti) / den;
      wi = (ri * tr - rr * ti) / den;
      if (!isfinite (wr) || !isfinite (wi))
        return FALSE;
      zr[k] = xr - wr;
      zi[k] = xi - wi;
      if (wr * wr + wi * wi <= 1e-28 * MAX (zr[k] * zr[k] + zi[k] * zi[k], 1e-6)) {
        done[k] = TRUE;
        n_done++;
      }
    }
  }
  return n_done == m;
}

static gboolean
roots_companion (const double *q, guint m, double *re, double *im)
{
  double h[VP_LPC_MAX_ORDER * VP_LPC_MAX_ORDER] = { 0 };
  lapack_int info;

  for (guint j = 0; j < m; j++)
    h[j] = -q[j + 1];
  for (guint i = 1; i < m; i++)
    h[i * m + i - 1] = 1.0;
  info = LAPACKE_dhseqr (LAPACK_ROW_MAJOR, 'E', 'N', (lapack_int) m, 1, (lapack_int) m,
                         h, (lapack_int) m, re, im, NULL, (lapack_int) m);
  return info == 0;
}

static gboolean
poly_roots (const double *a, guint p, double *re, double *im, gboolean warm)
{
  double q[VP_LPC_MAX_ORDER + 1];
  guint m = p;

  g_return_val_if_fail (p <= VP_LPC_MAX_ORDER, FALSE);
  if (!(a[0] != 0.0) || !isfinite (a[0]))
    return FALSE;
  for (guint i = 0; i <= p; i++) {
    q[i] = a[i] / a[0];
    if (!isfinite (q[i]))
      return FALSE;
  }
  /* exact zero roots from trailing zero coefficients */
  while (m > 0 && q[m] == 0.0)
    m--;
  if (m < p)
    warm = FALSE;
  for (guint k = m; k < p; k++)
    re[k] = im[k] = 0.0;
  if (m == 0)
    return TRUE;
  if (warm && roots_aberth (q, m, re, im, TRUE))
    return TRUE;
  if (roots_aberth (q, m, re, im, FALSE))
    return TRUE;
  return roots_companion (q, m, re, im);
}

gboolean
vp_poly_roots (const double *a, guint p, double *re, double *im)
{
  return poly_roots (a, p, re, im, FALSE);
}

gboolean
vp_poly_roots_warm (const double *a, guint p, double *re, double *im)
{
  return poly_roots (a, p, re, im, TRUE);
}
