/* Tests of the entropic estimators (lib/train/vp-lambertw.c, vp-entropic.c)
 * and the initialisation helpers (vp-kmeans.c, vp-pca.c) against the golden
 * values of shared/oracles/entropic_map.out (ALGORITHMS §1.1), closed forms
 * and optimality checks. */
#include <float.h>
#include <math.h>
#include <string.h>

#include <glib.h>

#include "core/vp-linalg.h"
#include "train/vp-entropic.h"
#include "train/vp-kmeans.h"
#include "train/vp-lambertw.h"
#include "train/vp-pca.h"

static double
randn (GRand *r)
{
  double u1 = 1.0 - g_rand_double (r), u2 = g_rand_double (r);

  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

/* ---- Lambert W ------------------------------------------------------------ */

static void
test_lambert_wm1 (void)
{
  /* y, −W₋₁(−e^{−y}) from entropic_map.out (scipy agrees below y = 700) */
  static const double golden[][2] = {
    { 1.0, 1.0 },
    { 1.0000001, 1.00044728026478 },
    { 1.01, 1.14816512237939 },
    { 1.5, 2.3576766739459 },
    { 3.0, 4.50524149579288 },
    { 20.0, 23.141633302801 },
    { 100.0, 104.650627444522 },
    { 700.0, 706.560408702649 },
    { 1e4, 10009.2112610741 },
    { 1e8, 100000018.420681 },
  };

  for (guint i = 0; i < G_N_ELEMENTS (golden); i++) {
    double y = golden[i][0], s = vp_log_wm1 (y);

    g_assert_cmpfloat_with_epsilon (s, golden[i][1], 2e-13 * golden[i][1]);
    g_assert_cmpfloat (s, >=, 1.0);
    /* the defining equation, to rounding */
    g_assert_cmpfloat (fabs (s - log (s) - y), <=, 4 * DBL_EPSILON * y);
  }
  /* dense sweep: residual and monotonicity from the branch point to 1e12 */
  {
    double prev = 1.0;

    for (double y = 1.0 + 1e-14; y < 1e12; y *= 1.07) {
      double s = vp_log_wm1 (y);

      g_assert_cmpfloat (fabs (s - log (s) - y), <=, 8 * DBL_EPSILON * MAX (y, 1.0));
      g_assert_cmpfloat (s, >=, prev);
      prev = s;
    }
  }
  g_assert_cmpfloat (vp_log_wm1 (0.5), ==, 1.0);
  g_assert_true (isnan (vp_log_wm1 (NAN)));
  g_assert_true (isinf (vp_log_wm1 (INFINITY)));
}

static void
test_lambert_w0 (void)
{
  static const double golden[][2] = {
    { -700, 9.85967654375977e-305 },
    { -30, 9.35762296883931e-14 },
    { -1, 0.278464542761074 },
    { 0, 0.567143290409784 },
    { 1, 1.0 },
    { 5, 3.69344135896065 },
    { 50, 46.1677191654921 },
    { 700, 693.458308879025 },
  };

  for (guint i = 0; i < G_N_ELEMENTS (golden); i++) {
    double q = vp_log_w0 (golden[i][0]);

    g_assert_cmpfloat_with_epsilon (q, golden[i][1], 2e-13 * golden[i][1]);
  }
  for (double v = -700; v < 1e6; v = v < 0 ? v + 3.7 : v * 1.3 + 0.1) {
    double q = vp_log_w0 (v);

    g_assert_cmpfloat (q, >, 0.0);
    g_assert_cmpfloat (fabs (q + log (q) - v), <=, 8 * DBL_EPSILON * MAX (fabs (v), 1.0));
  }
}

/* ---- entropic MAP multinomial --------------------------------------------- */

typedef struct {
  double omega[4];
  guint  n;
  double z;
  double theta[4];
  double f;        /* objective at the MAP (entropic_map.out) */
} MapCase;

static const MapCase map_golden[] = {
  { { 1, 2 }, 2, 1.0, { 0.2675475156, 0.7324524844 }, -2.521975972393 },
  { { 3, 2, 1, 0.5 }, 4, 1.0, { 0.496037171, 0.3062737731, 0.1362361659, 0.0614528899 },
    -9.011143178849 },
  { { 10, 5, 1, 0.1 }, 4, 1.0, { 0.6362526678, 0.303838202, 0.0550529633, 0.0048561669 },
    -14.745238183174 },
  { { 100, 30, 2, 1 }, 4, 1.0, { 0.7539397221, 0.2241320341, 0.0146436572, 0.0072845866 },
    -87.125219926808 },
  /* weak evidence (every ω < Z): the largest entry on the W₀ branch */
  { { 0.3, 0.2 }, 2, 1.0, { 0.9319473595, 0.0680526405 }, -0.807210787301 },
  { { 0.6, 0.3, 0.05 }, 3, 1.0, { 0.8825500222, 0.1078329886, 0.0096169892 }, -1.370418241813 },
  { { 3, 2, 1 }, 3, 0.5, { 0.5142357685, 0.3302917508, 0.1554724807 }, -6.570701464142 },
  /* Z < 0: W₀ branch */
  { { 3, 2, 1 }, 3, -1.0, { 0.47677343, 0.3364846232, 0.1867419469 }, -5.045564062653 },
  { { 3, 2, 1 }, 3, -5.0, { 0.4241599666, 0.3373717959, 0.2384682375 }, -0.818566058802 },
  { { 5000, 200, 3, 0.2 }, 4, 1.0,
    { 0.96097081198, 0.038415062467, 5.7576140431e-4, 3.8364150784e-5 }, -875.498622139917 },
};

static void
test_map_golden (void)
{
  for (guint c = 0; c < G_N_ELEMENTS (map_golden); c++) {
    const MapCase *mc = &map_golden[c];
    double th[4], sum = 0.0;
    guint nz = vp_entropic_map (mc->omega, mc->n, mc->z, th);

    g_assert_cmpuint (nz, ==, mc->n);
    for (guint i = 0; i < mc->n; i++) {
      /* the table is rounded to 10 decimals (11 significant digits for the last row) */
      g_assert_cmpfloat_with_epsilon (th[i], mc->theta[i],
          mc->theta[i] >= 1e-3 ? 6e-11 : 2e-10 * mc->theta[i]);
      sum += th[i];
    }
    g_assert_cmpfloat_with_epsilon (sum, 1.0, 1e-14);
    g_assert_cmpfloat_with_epsilon (vp_entropic_objective (mc->omega, th, mc->n, mc->z), mc->f,
        1e-10 * MAX (1.0, fabs (mc->f)));
  }
}

/* The MAP beats every nearby point of the simplex (an independent optimality check). */
static void
test_map_optimal_random (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (11);
  const double zs[] = { 1.0, 0.5, 2.0, -1.0, -3.0, 0.0 };

  for (guint trial = 0; trial < 300; trial++) {
    guint n = 2 + (guint) g_rand_int_range (r, 0, 8);
    double omega[10], th[10], f, z = zs[trial % G_N_ELEMENTS (zs)];
    double scale = pow (10.0, g_rand_double_range (r, -2.0, 4.0));

    for (guint i = 0; i < n; i++)
      omega[i] = scale * g_rand_double (r) * (g_rand_double (r) < 0.2 ? 0.01 : 1.0);
    vp_entropic_map (omega, n, z, th);
    f = vp_entropic_objective (omega, th, n, z);
    g_assert_true (isfinite (f));
    for (guint p = 0; p < 40; p++) {
      double q[10], sum = 0.0;
      guint i = (guint) g_rand_int_range (r, 0, (gint32) n), j = (guint) g_rand_int_range (r, 0, (gint32) n);
      double eps = 1e-6 * th[i];

      if (i == j || !(eps > 0.0))
        continue;
      memcpy (q, th, sizeof (double) * n);
      q[i] -= eps;
      q[j] += eps;
      for (guint k = 0; k < n; k++)
        sum += q[k];
      g_assert_cmpfloat (vp_entropic_objective (omega, q, n, z), <=, f + 1e-9 * fabs (f) + 1e-12);
      (void) sum;
    }
  }
}

static void
test_map_edge_cases (void)
{
  double th[4];
  const double zero[4] = { 0, 0, 0, 0 }, one[4] = { 0, 4.0, 0, 0 };
  const double with_zero[3] = { 2.0, 0.0, 1.0 }, tiny[3] = { 1e-200, 3e-201, 1e-205 };
  const double ml[3] = { 3, 2, 1 };

  /* no evidence: uniform; one entry: spike */
  g_assert_cmpuint (vp_entropic_map (zero, 4, 1.0, th), ==, 4);
  for (guint i = 0; i < 4; i++)
    g_assert_cmpfloat (th[i], ==, 0.25);
  g_assert_cmpuint (vp_entropic_map (one, 4, 1.0, th), ==, 1);
  g_assert_cmpfloat (th[1], ==, 1.0);
  g_assert_cmpfloat (th[0] + th[2] + th[3], ==, 0.0);
  /* zeros stay zero, whatever Z */
  for (double z = -2.0; z <= 2.0; z += 1.0) {
    vp_entropic_map (with_zero, 3, z, th);
    g_assert_cmpfloat (th[1], ==, 0.0);
    g_assert_cmpfloat_with_epsilon (th[0] + th[2], 1.0, 1e-14);
  }
  /* Z = 0 is maximum likelihood */
  vp_entropic_map (ml, 3, 0.0, th);
  g_assert_cmpfloat_with_epsilon (th[0], 0.5, 1e-15);
  g_assert_cmpfloat_with_epsilon (th[2], 1.0 / 6, 1e-15);
  /* astronomically small evidence (weak branch in log form): finite, sums to 1,
   * the largest entry dominates */
  vp_entropic_map (tiny, 3, 1.0, th);
  g_assert_cmpfloat_with_epsilon (th[0] + th[1] + th[2], 1.0, 1e-13);
  g_assert_cmpfloat (th[0], >, 0.99);
  /* aliasing */
  {
    double w[2] = { 1, 2 };

    vp_entropic_map (w, 2, 1.0, w);
    g_assert_cmpfloat_with_epsilon (w[0], 0.2675475156, 1e-9);
  }
  /* huge counts: close to ML, no overflow */
  {
    const double big[2] = { 3e9, 1e9 };

    vp_entropic_map (big, 2, 1.0, th);
    g_assert_cmpfloat_with_epsilon (th[0], 0.75, 1e-8);
  }
}

static void
test_trim_example (void)
{
  /* entropic_map.out: θ_old = [0.7 0.2 0.05 0.05], G = [50 50 3 0.5], ω = θ_old·G */
  const double theta_old[4] = { 0.70, 0.20, 0.05, 0.05 }, G[4] = { 50, 50, 3, 0.5 };
  const double expect[4] = { 7.7990258925e-01, 2.1664573704e-01, 2.9734262800e-03,
    4.7824743692e-04 };
  const gboolean trim[4] = { FALSE, FALSE, TRUE, TRUE };
  double omega[4], th[4];

  for (guint i = 0; i < 4; i++)
    omega[i] = theta_old[i] * G[i];
  vp_entropic_map (omega, 4, 1.0, th);
  for (guint i = 0; i < 4; i++) {
    g_assert_cmpfloat_with_epsilon (th[i], expect[i], 1e-9 * MAX (expect[i], 1e-3));
    g_assert_cmpint (vp_entropic_trim_test (th[i], G[i], 1.0), ==, trim[i]);
  }
  /* never with Z ≤ 0 */
  g_assert_false (vp_entropic_trim_test (1e-30, 0.0, 0.0));
  g_assert_false (vp_entropic_trim_test (1e-30, 0.0, -1.0));
  g_assert_false (vp_entropic_trim_test (0.0, 0.0, 1.0));
}

static void
test_neg_entropy (void)
{
  const double p[4] = { 0.5, 0.25, 0.25, 0.0 };

  g_assert_cmpfloat_with_epsilon (vp_neg_entropy (p, 4), -1.5 * log (2.0), 1e-15);
  g_assert_cmpfloat_with_epsilon (vp_gaussian_entropy (2, 0.0), 1.0 + log (2 * G_PI), 1e-15);
}

/* ---- Gaussian MAP (ALGORITHMS §1.5; gaussian_map_check.py) ---------------- */

/* Σ_t γ_t ln N(x_t; μ, K) − Z·H(N(μ, K)) for a 2-D K. */
static double
gauss_post (const double *x, const double *g, guint T, const double *mu, const double *K, double z)
{
  double det = K[0] * K[3] - K[1] * K[2], inv[4] = { K[3] / det, -K[1] / det, -K[2] / det, K[0] / det };
  double ll = 0.0;

  for (guint t = 0; t < T; t++) {
    double e0 = x[2 * t] - mu[0], e1 = x[2 * t + 1] - mu[1];
    double q = e0 * (inv[0] * e0 + inv[1] * e1) + e1 * (inv[2] * e0 + inv[3] * e1);

    ll += g[t] * (-0.5 * q - 0.5 * log (det) - log (2 * G_PI));
  }
  return ll - z * vp_gaussian_entropy (2, log (det));
}

static void
test_gaussian_map (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (0);
  const guint T = 9;
  double x[18], g[9], N = 0.0, mu[2] = { 0, 0 }, S[4] = { 0, 0, 0, 0 }, K[4];

  for (guint t = 0; t < T; t++) {
    double a = randn (r), b = randn (r);

    x[2 * t] = a + 0.3 * b;
    x[2 * t + 1] = 0.5 * b;
    g[t] = g_rand_double_range (r, 0.1, 1.0);
    N += g[t];
  }
  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < 2; i++)
      mu[i] += g[t] * x[2 * t + i] / N;
  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < 2; i++)
      for (guint j = 0; j < 2; j++)
        S[i * 2 + j] += g[t] * (x[2 * t + i] - mu[i]) * (x[2 * t + j] - mu[j]);

  for (double z = -0.5; z <= 2.0; z += 0.5) {
    double f;

    g_assert_true (vp_entropic_gaussian_cov (S, N, z, 2, 0.0, NULL, K));
    for (guint i = 0; i < 4; i++)
      g_assert_cmpfloat_with_epsilon (K[i], S[i] / (N + z), 1e-15);
    g_assert_cmpfloat (K[1], ==, K[2]);
    /* the closed form is the maximiser: every perturbation of μ or K loses */
    f = gauss_post (x, g, T, mu, K, z);
    for (guint p = 0; p < 200; p++) {
      double K2[4], mu2[2], e = 1e-4;
      double d0 = e * randn (r), d1 = e * randn (r), d2 = e * randn (r);

      K2[0] = K[0] + d0;
      K2[3] = K[3] + d1;
      K2[1] = K2[2] = K[1] + d2;
      mu2[0] = mu[0] + e * randn (r);
      mu2[1] = mu[1] + e * randn (r);
      g_assert_cmpfloat (gauss_post (x, g, T, mu2, K2, z), <, f);
    }
  }
  /* the prior floor: K = (S + ε·diag(v)) / (N + Z) */
  {
    const double v[2] = { 2.0, 3.0 };

    vp_entropic_gaussian_cov (S, N, 1.0, 2, 0.01, v, K);
    g_assert_cmpfloat_with_epsilon (K[0], (S[0] + 0.02) / (N + 1), 1e-15);
    g_assert_cmpfloat_with_epsilon (K[3], (S[3] + 0.03) / (N + 1), 1e-15);
    g_assert_cmpfloat_with_epsilon (K[1], S[1] / (N + 1), 1e-15);
    g_assert_false (vp_entropic_gaussian_cov (S, 0.5, -0.5, 2, 0.0, NULL, K));
  }
}

static void
test_condition (void)
{
  /* diag(1, 1e-9, 4) rotated: rcond 2.5e-10 → floor 4e-6, volume kept */
  double c = cos (0.3), s = sin (0.3);
  double R[9] = { c, -s, 0, s, c, 0, 0, 0, 1 }, lam[3] = { 1.0, 1e-9, 4.0 }, K[9], L[9];
  double vol = log (1.0) + log (1e-9) + log (4.0);
  g_autofree double *copy = NULL;

  for (guint i = 0; i < 3; i++)
    for (guint j = 0; j < 3; j++) {
      K[i * 3 + j] = 0.0;
      for (guint k = 0; k < 3; k++)
        K[i * 3 + j] += R[i * 3 + k] * lam[k] * R[j * 3 + k];
    }
  for (guint i = 0; i < 3; i++)
    for (guint j = 0; j < i; j++)
      K[j * 3 + i] = K[i * 3 + j];
  g_assert_true (vp_condition_covariance (K, 3, 1e-6));
  g_assert_cmpfloat (vp_asymmetry (K, 3), ==, 0.0);
  memcpy (L, K, sizeof L);
  g_assert_true (vp_cholesky (L, 3));
  g_assert_cmpfloat_with_epsilon (vp_cholesky_logdet (L, 3), vol, 1e-6);  /* λ = 1e-9 to ~1e-7 */
  /* the eigenvalue ratios after: 1 : 4e-6 : 4 (floor at 1e-6 × λ_max), times one factor */
  {
    /* trace/volume consistent with λ' = c·[1, 4e-6, 4], c³·16e-6 = 4e-9 */
    double cf = cbrt (4e-9 / 16e-6);

    g_assert_cmpfloat_with_epsilon (K[8], cf * 4.0, 1e-6 * cf * 4.0);
  }
  /* well-conditioned matrices are left alone, bit for bit */
  {
    double W[9] = { 2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5 };

    copy = g_memdup2 (W, sizeof W);
    g_assert_false (vp_condition_covariance (W, 3, 1e-6));
    g_assert_cmpmem (W, sizeof W, copy, sizeof W);
  }
}

/* ---- k-means++ and PCA -------------------------------------------------------- */

static void
test_kmeans (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (3);
  const guint n = 300, d = 2, k = 3;
  const double centre[3][2] = { { 0, 0 }, { 10, 0 }, { 0, 10 } };
  g_autofree double *x = g_new (double, n * d);
  double c1[6], c2[6], c3[6];
  guint a1[300], a2[300];
  VpKmeansConfig cfg = { .k = k, .restarts = 3, .max_iter = 100, .seed = 99 };

  for (guint t = 0; t < n; t++)
    for (guint i = 0; i < d; i++)
      x[t * d + i] = centre[t % 3][i] + 0.5 * randn (r);
  g_assert_cmpfloat (vp_kmeans (x, n, d, &cfg, c1, a1), >, 0.0);
  vp_kmeans (x, n, d, &cfg, c2, a2);
  /* deterministic for a seed */
  g_assert_cmpmem (c1, sizeof c1, c2, sizeof c2);
  g_assert_cmpmem (a1, sizeof a1, a2, sizeof a2);
  /* recovers the three blobs */
  for (guint t = 3; t < n; t++)
    g_assert_cmpuint (a1[t], ==, a1[t % 3]);
  for (guint c = 0; c < 3; c++) {
    double best = INFINITY;

    for (guint j = 0; j < k; j++)
      best = MIN (best, hypot (c1[j * 2] - centre[c][0], c1[j * 2 + 1] - centre[c][1]));
    g_assert_cmpfloat (best, <, 0.3);
  }
  cfg.seed = 100;
  vp_kmeans (x, n, d, &cfg, c3, NULL);
  /* k > n is refused */
  cfg.k = 400;
  g_assert_cmpfloat (vp_kmeans (x, n, d, &cfg, c3, NULL), <, 0.0);
}

static void
test_pca (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (5);
  const guint n = 500, p = 6;
  g_autofree double *x = g_new (double, n * p), *coef = NULL;
  /* two orthonormal directions with sd 3 and 1, plus isotropic noise 0.01 */
  const double u[6] = { 0.5, 0.5, 0.5, 0.5, 0, 0 }, v[6] = { 0.5, -0.5, 0.5, -0.5, 0, 0 };
  g_autoptr (VpPca) pca = NULL, pca2 = NULL, pca3 = NULL;

  for (guint t = 0; t < n; t++) {
    double a = 3 * randn (r), b = randn (r);

    for (guint i = 0; i < p; i++)
      x[t * p + i] = 1.0 + a * u[i] + b * v[i] + 0.01 * randn (r);
  }
  pca = vp_pca_fit (x, n, p, 0, 0.99, 0);
  g_assert_nonnull (pca);
  g_assert_cmpuint (pca->n_comp, ==, 2);
  g_assert_cmpfloat (pca->kept_fraction, >=, 0.99);
  g_assert_cmpfloat_with_epsilon (pca->mean[0], 1.0, 0.3);
  /* orthonormal rows, first along u (sign made positive), variance ≈ 9 */
  for (guint a = 0; a < 2; a++)
    for (guint b = 0; b < 2; b++) {
      double dot = 0;

      for (guint i = 0; i < p; i++)
        dot += pca->basis[a * p + i] * pca->basis[b * p + i];
      g_assert_cmpfloat_with_epsilon (dot, a == b ? 1.0 : 0.0, 1e-12);
    }
  {
    double dot = 0;

    for (guint i = 0; i < p; i++)
      dot += pca->basis[i] * u[i];
    g_assert_cmpfloat (fabs (dot), >, 0.999);
  }
  g_assert_cmpfloat_with_epsilon (pca->variance[0], 9.0, 1.5);
  g_assert_cmpfloat_with_epsilon (pca->variance[1], 1.0, 0.2);
  /* fixed count and cap */
  pca2 = vp_pca_fit (x, n, p, 4, 0.5, 3);
  g_assert_cmpuint (pca2->n_comp, ==, 3);
  /* projection: coefficients have the eigenvalues as variances */
  coef = g_new (double, n * 2);
  vp_pca_project (pca, x, n, coef);
  {
    double m = 0, v2 = 0;

    for (guint t = 0; t < n; t++)
      m += coef[t * 2] / n;
    for (guint t = 0; t < n; t++)
      v2 += (coef[t * 2] - m) * (coef[t * 2] - m) / n;
    g_assert_cmpfloat (fabs (m), <, 1e-9);
    g_assert_cmpfloat_with_epsilon (v2, pca->variance[0], 1e-9 * v2);
  }
  /* constant data: no PCA */
  for (guint i = 0; i < n * p; i++)
    x[i] = 2.0;
  pca3 = vp_pca_fit (x, n, p, 0, 0.9, 0);
  g_assert_null (pca3);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/entropic/lambert/wm1", test_lambert_wm1);
  g_test_add_func ("/entropic/lambert/w0", test_lambert_w0);
  g_test_add_func ("/entropic/map/golden", test_map_golden);
  g_test_add_func ("/entropic/map/optimal-random", test_map_optimal_random);
  g_test_add_func ("/entropic/map/edge-cases", test_map_edge_cases);
  g_test_add_func ("/entropic/map/trim-example", test_trim_example);
  g_test_add_func ("/entropic/neg-entropy", test_neg_entropy);
  g_test_add_func ("/entropic/gaussian/map", test_gaussian_map);
  g_test_add_func ("/entropic/gaussian/condition", test_condition);
  g_test_add_func ("/entropic/kmeans", test_kmeans);
  g_test_add_func ("/entropic/pca", test_pca);
  return g_test_run ();
}
