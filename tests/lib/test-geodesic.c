/* voicepuppet — tests of the geodesic trajectory solver and VpSynth.
 *
 * Independent truths used here:
 *  - the oracle listing of ../shared/oracles/verify_mlpg.out (numpy dense
 *    solve = block solver = SPTK, printed to 6 d.p.), hard-coded below;
 *  - SPTK 3.9 `mlpg` run as a subprocess on random diagonal problems;
 *  - a dense (T·D)×(T·D) Hessian and gradient built in this file straight
 *    from the objective's definition, solved with LAPACKE_dposv;
 *  - finite differences of the objective itself at the solution. */
#include <math.h>
#include <string.h>
#include <unistd.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <cblas.h>
#include <lapacke.h>

#include "core/vp-error.h"
#include "model/vp-geodesic.h"

/* ------------------------------------------------------------------ */
/* random helpers                                                      */

static double
randn (GRand *r)
{
  /* Box–Muller; GRand gives (0,1] via 1 − [0,1). */
  double u1 = 1.0 - g_rand_double (r), u2 = g_rand_double (r);
  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

/* Random SPD n×n (row-major, exactly symmetric): Q Qᵀ + ridge I, scaled. */
static void
rand_spd (GRand *r, guint n, double ridge, double scale, double *out)
{
  g_autofree double *q = g_new (double, n * n);

  for (guint i = 0; i < n * n; i++)
    q[i] = randn (r);
  cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) n, (int) n, (int) n, 1.0, q,
               (int) n, q, (int) n, 0.0, out, (int) n);
  for (guint i = 0; i < n; i++) {
    out[i * n + i] += ridge;
    for (guint j = 0; j < i; j++)
      out[i * n + j] = out[j * n + i] = 0.5 * (out[i * n + j] + out[j * n + i]);
  }
  for (guint i = 0; i < n * n; i++)
    out[i] *= scale;
}

/* Random dwell-time state path: runs of 2..10 frames of random states. */
static void
rand_path (GRand *r, guint T, guint K, guint *states)
{
  guint t = 0;

  while (t < T) {
    guint s = (guint) g_rand_int_range (r, 0, (gint32) K);
    guint len = (guint) g_rand_int_range (r, 2, 11);
    for (guint k = 0; k < len && t < T; k++)
      states[t++] = s;
  }
}

/* out = a⁻¹ for SPD row-major a (LAPACK, full symmetric result). */
static void
spd_inverse (const double *a, guint n, double *out)
{
  memcpy (out, a, sizeof (double) * n * n);
  g_assert_cmpint (LAPACKE_dpotrf (LAPACK_ROW_MAJOR, 'L', (lapack_int) n, out, (lapack_int) n), ==, 0);
  g_assert_cmpint (LAPACKE_dpotri (LAPACK_ROW_MAJOR, 'L', (lapack_int) n, out, (lapack_int) n), ==, 0);
  for (guint i = 0; i < n; i++)
    for (guint j = i + 1; j < n; j++)
      out[i * n + j] = out[j * n + i];
}

/* Marginal position precision of a 2D×2D precision P, the independent way:
 * invert P, take the position block of the covariance, invert that. */
static void
marginal_precision (const double *P, guint D, double *out)
{
  const guint n = 2 * D;
  g_autofree double *K = g_new (double, n * n), *kxx = g_new (double, D * D);

  spd_inverse (P, n, K);
  for (guint i = 0; i < D; i++)
    for (guint j = 0; j < D; j++)
      kxx[i * D + j] = K[i * n + j];
  spd_inverse (kxx, D, out);
}

static double
max_abs_diff (const double *a, const double *b, gsize n)
{
  double m = 0.0;
  for (gsize i = 0; i < n; i++)
    m = MAX (m, fabs (a[i] - b[i]));
  return m;
}

static double
max_abs (const double *a, gsize n)
{
  double m = 0.0;
  for (gsize i = 0; i < n; i++)
    m = MAX (m, fabs (a[i]));
  return m;
}

/* ------------------------------------------------------------------ */
/* dense reference, straight from the objective                        */

/* One quadratic term w·½ zᵀ Q z of the objective at frame t:
 *   vel = FALSE: z = y_t − c                       (Q, c: D)
 *   vel = TRUE:  z = [y_t − c_x; α(y_t − y_{t−1}) − c_v]  (Q, c: 2D),
 *                y_{−1} = y_prev. */
typedef struct {
  guint         t;
  gboolean      vel;
  double        w;
  const double *Q;
  const double *c;
} Term;

typedef struct {
  guint         T, D;
  double        alpha;
  const double *y_prev;
  GArray       *terms;  /* Term */
} Objective;

static void
objective_init (Objective *o, guint T, guint D, double alpha, const double *y_prev)
{
  o->T = T;
  o->D = D;
  o->alpha = alpha;
  o->y_prev = y_prev;
  o->terms = g_array_new (FALSE, FALSE, sizeof (Term));
}

static void
objective_add (Objective *o, guint t, gboolean vel, double w, const double *Q, const double *c)
{
  Term term = { t, vel, w, Q, c };
  g_assert_true (!(vel && t == 0 && o->y_prev == NULL));
  g_array_append_val (o->terms, term);
}

static void
objective_clear (Objective *o)
{
  g_array_unref (o->terms);
}

/* z of a term at Y (m = D or 2D values). */
static guint
term_residual (const Objective *o, const Term *tm, const double *Y, double *z)
{
  const guint D = o->D;
  const double *yt = Y + tm->t * D;
  const double *yp = tm->t > 0 ? Y + (tm->t - 1) * D : o->y_prev;

  for (guint i = 0; i < D; i++)
    z[i] = yt[i] - tm->c[i];
  if (!tm->vel)
    return D;
  for (guint i = 0; i < D; i++)
    z[D + i] = o->alpha * (yt[i] - yp[i]) - tm->c[D + i];
  return 2 * D;
}

static double
objective_value (const Objective *o, const double *Y)
{
  double z[64], J = 0.0;

  for (guint k = 0; k < o->terms->len; k++) {
    const Term *tm = &g_array_index (o->terms, Term, k);
    const guint m = term_residual (o, tm, Y, z);
    for (guint a = 0; a < m; a++)
      for (guint b = 0; b < m; b++)
        J += 0.5 * tm->w * z[a] * tm->Q[a * m + b] * z[b];
  }
  return J;
}

/* Dense H = Σ w EᵀQE, g = Σ w EᵀQ c̃ with z = E Y − c̃ (c̃ absorbs y_prev),
 * then H Y = g by LAPACKE_dposv. */
static void
objective_dense_solve (const Objective *o, double *Y)
{
  const guint D = o->D, N = o->T * D;
  g_autofree double *H = g_new0 (double, (gsize) N * N);
  g_autofree double *E = g_new (double, (gsize) 2 * D * N);
  g_autofree double *QE = g_new (double, (gsize) 2 * D * N);
  double cc[64], qc[64];

  memset (Y, 0, sizeof (double) * N);
  for (guint k = 0; k < o->terms->len; k++) {
    const Term *tm = &g_array_index (o->terms, Term, k);
    const guint m = tm->vel ? 2 * D : D;

    memset (E, 0, sizeof (double) * m * N);
    memcpy (cc, tm->c, sizeof (double) * m);
    for (guint i = 0; i < D; i++)
      E[i * N + tm->t * D + i] = 1.0;
    if (tm->vel)
      for (guint i = 0; i < D; i++) {
        E[(D + i) * N + tm->t * D + i] = o->alpha;
        if (tm->t > 0)
          E[(D + i) * N + (tm->t - 1) * D + i] = -o->alpha;
        else
          cc[D + i] += o->alpha * o->y_prev[i];
      }
    cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasNoTrans, (int) m, (int) N, (int) m, 1.0, tm->Q,
                 (int) m, E, (int) N, 0.0, QE, (int) N);
    cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) N, (int) N, (int) m, tm->w, E,
                 (int) N, QE, (int) N, 1.0, H, (int) N);
    cblas_dgemv (CblasRowMajor, CblasNoTrans, (int) m, (int) m, 1.0, tm->Q, (int) m, cc, 1, 0.0,
                 qc, 1);
    cblas_dgemv (CblasRowMajor, CblasTrans, (int) m, (int) N, tm->w, E, (int) N, qc, 1, 1.0, Y, 1);
  }
  g_assert_cmpint (LAPACKE_dposv (LAPACK_ROW_MAJOR, 'L', (lapack_int) N, 1, H, (lapack_int) N, Y, 1),
                   ==, 0);
}

/* ------------------------------------------------------------------ */
/* frame callbacks over per-frame arrays                               */

typedef struct {
  guint         D;
  const double *prec;        /* T × (2D)² */
  const double *mean;        /* T × 2D */
  gboolean      use_scratch; /* copy into the solver's scratch instead of pointing */
  guint         next_t;      /* checks order and "exactly once" */
} Frames;

static void
frames_cb (guint t, gpointer data, const double **prec, const double **mean,
           double *scratch_prec, double *scratch_mean)
{
  Frames *f = data;
  const guint n = 2 * f->D;

  g_assert_cmpuint (t, ==, f->next_t);
  f->next_t++;
  g_assert_true (*prec == scratch_prec && *mean == scratch_mean);
  if (f->use_scratch) {
    memcpy (scratch_prec, f->prec + (gsize) t * n * n, sizeof (double) * n * n);
    memcpy (scratch_mean, f->mean + (gsize) t * n, sizeof (double) * n);
  } else {
    *prec = f->prec + (gsize) t * n * n;
    *mean = f->mean + (gsize) t * n;
  }
}

static gboolean
solve_frames (guint D, double alpha, gboolean diagonal, guint T, const double *prec,
              const double *mean, gboolean use_scratch, const double *y_prev, double *y,
              GError **error)
{
  VpGeodesicParams p = { D, alpha, diagonal };
  Frames f = { D, prec, mean, use_scratch, 0 };
  gboolean ok = vp_geodesic_solve (&p, T, frames_cb, &f, y_prev, y, error);

  if (ok)
    g_assert_cmpuint (f.next_t, ==, T);
  return ok;
}

/* Objective of per-frame (P_t, mean_t), marginal first frame unless y_prev.
 * marg: D×D scratch owned by the caller (kept alive with the objective). */
static void
objective_from_frames (Objective *o, guint T, guint D, double alpha, const double *prec,
                       const double *mean, const double *y_prev, double *marg)
{
  const guint n = 2 * D;

  objective_init (o, T, D, alpha, y_prev);
  for (guint t = 0; t < T; t++) {
    if (t == 0 && y_prev == NULL) {
      marginal_precision (prec, D, marg);
      objective_add (o, 0, FALSE, 1.0, marg, mean);
    } else {
      objective_add (o, t, TRUE, 1.0, prec + (gsize) t * n * n, mean + (gsize) t * n);
    }
  }
}

/* ------------------------------------------------------------------ */
/* 1. oracle example (verify_mlpg.py main(), verify_mlpg.out)          */

static const guint oracle_states[12] = { 0, 0, 0, 1, 1, 2, 2, 2, 2, 1, 0, 0 };
static const double oracle_mu[3][2] = { { 0.0, 1.0 }, { 2.0, -1.0 }, { 4.0, 0.5 } };
static const double oracle_dmu[3][2] = { { 0.1, 0.0 }, { 0.8, -0.4 }, { -0.2, 0.3 } };
static const double oracle_s2[3][2] = { { 0.5, 0.2 }, { 1.0, 0.3 }, { 0.4, 0.6 } };
static const double oracle_ds2[3][2] = { { 0.05, 0.1 }, { 0.2, 0.05 }, { 0.1, 0.2 } };
/* numpy dense / block-tridiag / sptk, "all identical to 6 d.p." */
static const double oracle_y[12][2] = {
  { 0.269595, 0.842565 }, { 0.396554, 0.763848 }, { 0.563169, 0.567054 },
  { 1.854896, -0.039579 }, { 3.117602, -0.486142 }, { 3.260715, -0.029823 },
  { 3.219007, 0.249888 }, { 2.982051, 0.446229 }, { 2.490608, 0.624646 },
  { 1.953025, 0.204637 }, { 1.716280, 0.566166 }, { 1.651164, 0.710777 },
};

static void
check_oracle (const double *y, const char *what)
{
  double err = 0.0;

  for (guint t = 0; t < 12; t++)
    for (guint i = 0; i < 2; i++)
      err = MAX (err, fabs (y[t * 2 + i] - oracle_y[t][i]));
  g_test_message ("oracle %s: max |y − oracle| = %.3g (oracle printed to 6 d.p.)", what, err);
  /* Half a unit of the 6th decimal (rounding of the listing), plus slack for
   * the decimal → binary conversion of the printed figures. */
  g_assert_cmpfloat (err, <=, 5.0e-7 + 1e-12);
}

static void
test_oracle (void)
{
  const guint T = 12, D = 2, K = 3, n = 4;
  double means[3 * 4], covs[3 * 16], prec[12 * 16], mean[12 * 4], y[24];
  g_autoptr (GError) error = NULL;
  g_autoptr (VpSynth) synth = NULL;

  memset (covs, 0, sizeof covs);
  for (guint j = 0; j < K; j++)
    for (guint i = 0; i < D; i++) {
      means[j * n + i] = oracle_mu[j][i];
      means[j * n + D + i] = oracle_dmu[j][i];
      covs[j * 16 + i * n + i] = oracle_s2[j][i];
      covs[j * 16 + (D + i) * n + D + i] = oracle_ds2[j][i];
    }

  /* Diagonal path through VpSynth. */
  synth = vp_synth_new (K, D, means, covs, &error);
  g_assert_no_error (error);
  g_assert_true (vp_synth_is_diagonal (synth));
  g_assert_true (vp_synth_path (synth, oracle_states, T, 1.0, NULL, y, &error));
  g_assert_no_error (error);
  check_oracle (y, "VpSynth diagonal path");

  /* Same data through the full block solver. */
  memset (prec, 0, sizeof prec);
  for (guint t = 0; t < T; t++) {
    const guint s = oracle_states[t];
    for (guint i = 0; i < D; i++) {
      prec[t * 16 + i * n + i] = 1.0 / oracle_s2[s][i];
      prec[t * 16 + (D + i) * n + D + i] = 1.0 / oracle_ds2[s][i];
      mean[t * n + i] = oracle_mu[s][i];
      mean[t * n + D + i] = oracle_dmu[s][i];
    }
  }
  g_assert_true (solve_frames (D, 1.0, FALSE, T, prec, mean, FALSE, NULL, y, &error));
  g_assert_no_error (error);
  check_oracle (y, "full solver, diagonal=FALSE");
  g_assert_true (solve_frames (D, 1.0, TRUE, T, prec, mean, TRUE, NULL, y, &error));
  g_assert_no_error (error);
  check_oracle (y, "vp_geodesic_solve diagonal=TRUE");
}

/* ------------------------------------------------------------------ */
/* 2. SPTK mlpg on random diagonal problems                            */

static char *
sptk_mlpg_path (void)
{
  const char *dir = g_getenv ("VP_SPTK_DIR");
  return g_build_filename (dir != NULL ? dir : "/usr/libexec/sptk/bin", "mlpg", NULL);
}

/* Runs `mlpg -l D -d -α α -i 0 -s T` on per-frame float32 records
 * [μ | μ̇ | σ² | σ̇²]; out: T × D. FALSE (test failed) if it cannot run. */
static gboolean
run_sptk_mlpg (const float *records, guint T, guint D, double alpha, float *out)
{
  g_autofree char *mlpg = sptk_mlpg_path ();
  g_autofree char *in_path = NULL, *out_path = NULL, *cmd = NULL, *qin = NULL, *qout = NULL;
  g_autofree char *qmlpg = NULL, *std_err = NULL, *data = NULL;
  g_autoptr (GError) error = NULL;
  char a_neg[G_ASCII_DTOSTR_BUF_SIZE], a_pos[G_ASCII_DTOSTR_BUF_SIZE];
  gsize len = 0;
  gint status = 0, fd;
  const char *argv[4];

  if (!g_file_test (mlpg, G_FILE_TEST_IS_EXECUTABLE)) {
    g_test_fail_printf ("SPTK mlpg not found at %s (set VP_SPTK_DIR; the setup step installs "
                        "Debian's sptk)", mlpg);
    return FALSE;
  }
  fd = g_file_open_tmp ("vp-geodesic-XXXXXX.f32", &in_path, &error);
  g_assert_no_error (error);
  g_assert_true (write (fd, records, sizeof (float) * 4 * D * T) == (ssize_t) (sizeof (float) * 4 * D * T));
  close (fd);
  fd = g_file_open_tmp ("vp-geodesic-out-XXXXXX.f32", &out_path, &error);
  g_assert_no_error (error);
  close (fd);

  g_ascii_formatd (a_neg, sizeof a_neg, "%.17g", -alpha);
  g_ascii_formatd (a_pos, sizeof a_pos, "%.17g", alpha);
  qmlpg = g_shell_quote (mlpg);
  qin = g_shell_quote (in_path);
  qout = g_shell_quote (out_path);
  cmd = g_strdup_printf ("exec %s -l %u -d %s %s -i 0 -s %u %s > %s", qmlpg, D, a_neg, a_pos,
                         MAX (T, 1u), qin, qout);
  argv[0] = "/bin/sh";
  argv[1] = "-c";
  argv[2] = cmd;
  argv[3] = NULL;
  g_assert_true (g_spawn_sync (NULL, (char **) argv, NULL, G_SPAWN_DEFAULT, NULL, NULL, NULL,
                               &std_err, &status, &error));
  g_assert_no_error (error);
  if (!g_spawn_check_wait_status (status, &error)) {
    g_test_fail_printf ("%s failed: %s; stderr: %s", cmd, error->message, std_err);
    g_unlink (in_path);
    g_unlink (out_path);
    return FALSE;
  }
  g_assert_true (g_file_get_contents (out_path, &data, &len, &error));
  g_assert_no_error (error);
  g_unlink (in_path);
  g_unlink (out_path);
  g_assert_cmpuint (len, ==, sizeof (float) * D * T);
  memcpy (out, data, len);
  return TRUE;
}

static void
test_sptk (void)
{
  static const struct { guint T, D; double alpha; } cases[] = {
    { 1, 3, 1.0 }, { 2, 4, 1.0 }, { 17, 3, 1.0 }, { 60, 5, 29.97 / 60.0 }, { 120, 8, 2.0 },
    { 200, 6, 1.0 }, { 240, 3, 29.97 / 60.0 }, { 250, 8, 2.0 }, { 300, 7, 30.0 / 29.97 },
  };
  g_autoptr (GRand) rng = g_rand_new_with_seed (20240607);
  double worst = 0.0;

  for (guint c = 0; c < G_N_ELEMENTS (cases); c++) {
    const guint T = cases[c].T, D = cases[c].D, K = 6, n = 2 * D;
    const double alpha = cases[c].alpha;
    g_autofree double *means = g_new (double, K * n), *covs = g_new0 (double, K * n * n);
    g_autofree double *y = g_new (double, T * D);
    g_autofree float *rec = g_new (float, T * 4 * D), *ys = g_new (float, T * D);
    g_autofree guint *states = g_new (guint, T);
    g_autoptr (VpSynth) synth = NULL;
    g_autoptr (GError) error = NULL;
    double err = 0.0;

    /* Per-state parameters, made exactly representable in float32 so SPTK
     * and the solver see the same numbers. */
    for (guint j = 0; j < K; j++)
      for (guint i = 0; i < D; i++) {
        means[j * n + i] = (float) (2.0 * randn (rng));
        means[j * n + D + i] = (float) (0.3 * randn (rng));
        covs[j * n * n + i * n + i] = (float) g_rand_double_range (rng, 0.2, 1.0);
        covs[j * n * n + (D + i) * n + D + i] = (float) g_rand_double_range (rng, 0.01, 0.2);
      }
    rand_path (rng, T, K, states);
    for (guint t = 0; t < T; t++) {
      const guint s = states[t];
      for (guint i = 0; i < D; i++) {
        rec[t * 4 * D + i] = (float) means[s * n + i];
        rec[t * 4 * D + D + i] = (float) means[s * n + D + i];
        rec[t * 4 * D + 2 * D + i] = (float) covs[s * n * n + i * n + i];
        rec[t * 4 * D + 3 * D + i] = (float) covs[s * n * n + (D + i) * n + D + i];
      }
    }
    if (!run_sptk_mlpg (rec, T, D, alpha, ys))
      return;

    synth = vp_synth_new (K, D, means, covs, &error);
    g_assert_no_error (error);
    g_assert_true (vp_synth_is_diagonal (synth));
    g_assert_true (vp_synth_path (synth, states, T, alpha, NULL, y, &error));
    g_assert_no_error (error);
    for (guint k = 0; k < T * D; k++)
      err = MAX (err, fabs (y[k] - ys[k]) / MAX (1.0, fabs (y[k])));
    g_test_message ("SPTK mlpg T=%u D=%u α=%.6g: max relative |y − mlpg| = %.3g", T, D, alpha, err);
    g_assert_cmpfloat (err, <=, 2e-6);  /* the float32 I/O floor is ~6e-8 */
    worst = MAX (worst, err);
  }
  g_test_message ("SPTK mlpg: worst relative difference %.3g (float32 I/O)", worst);
}

/* ------------------------------------------------------------------ */
/* 3. full covariance against the dense solve                          */

typedef struct {
  guint   T, D;
  double *prec, *mean;
} RandFrames;

static void
rand_frames (GRand *r, guint T, guint D, RandFrames *f)
{
  const guint n = 2 * D;

  f->T = T;
  f->D = D;
  f->prec = g_new (double, (gsize) T * n * n);
  f->mean = g_new (double, (gsize) T * n);
  for (guint t = 0; t < T; t++) {
    rand_spd (r, n, 0.5, 1.0, f->prec + (gsize) t * n * n);
    for (guint i = 0; i < D; i++) {
      f->mean[t * n + i] = 2.0 * randn (r);
      f->mean[t * n + D + i] = 0.3 * randn (r);
    }
  }
}

static void
rand_frames_clear (RandFrames *f)
{
  g_free (f->prec);
  g_free (f->mean);
}

static void
test_full_dense (void)
{
  static const double alphas[] = { 1.0, 29.97 / 60.0, 2.0 };
  static const guint Ts[] = { 1, 2, 3, 25 };
  g_autoptr (GRand) rng = g_rand_new_with_seed (7);
  double worst = 0.0;

  for (guint D = 1; D <= 6; D++)
    for (guint ia = 0; ia < G_N_ELEMENTS (alphas); ia++)
      for (guint it = 0; it < G_N_ELEMENTS (Ts); it++)
        for (guint with_prev = 0; with_prev < 2; with_prev++) {
          const guint T = Ts[it];
          RandFrames f;
          Objective o;
          double yp[6], marg[36];
          g_autofree double *y = g_new (double, T * D), *yref = g_new (double, T * D);
          g_autoptr (GError) error = NULL;
          double err, scale;

          rand_frames (rng, T, D, &f);
          for (guint i = 0; i < D; i++)
            yp[i] = 2.0 * randn (rng);
          objective_from_frames (&o, T, D, alphas[ia], f.prec, f.mean, with_prev ? yp : NULL, marg);
          objective_dense_solve (&o, yref);
          g_assert_true (solve_frames (D, alphas[ia], FALSE, T, f.prec, f.mean, (it + D) % 2,
                                       with_prev ? yp : NULL, y, &error));
          g_assert_no_error (error);
          scale = MAX (1.0, max_abs (yref, T * D));
          err = max_abs_diff (y, yref, T * D) / scale;
          worst = MAX (worst, err);
          if (err > 1e-9)
            g_test_message ("D=%u α=%g T=%u y_prev=%u: err %.3g", D, alphas[ia], T, with_prev, err);
          g_assert_cmpfloat (err, <=, 1e-9);
          objective_clear (&o);
          rand_frames_clear (&f);
        }
  g_test_message ("full covariance vs dense: worst relative error %.3g", worst);
}

/* Central differences of the objective at the solution are 0; and the same
 * check does detect a solution that is off by 1e-4 in one coordinate. */
static void
test_gradient (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (11);

  for (guint c = 0; c < 4; c++) {
    const guint T = 20, D = 1 + 2 * c % 5;
    const double alpha = c % 2 ? 29.97 / 60.0 : 1.0, h = 1e-3;
    RandFrames f;
    Objective o;
    double yp[6], marg[36], gmax = 0.0, gpert;
    g_autofree double *y = g_new (double, T * D);
    g_autoptr (GError) error = NULL;

    rand_frames (rng, T, D, &f);
    for (guint i = 0; i < D; i++)
      yp[i] = randn (rng);
    objective_from_frames (&o, T, D, alpha, f.prec, f.mean, c >= 2 ? yp : NULL, marg);
    g_assert_true (solve_frames (D, alpha, FALSE, T, f.prec, f.mean, FALSE, c >= 2 ? yp : NULL,
                                 y, &error));
    g_assert_no_error (error);
    for (guint k = 0; k < T * D; k++) {
      const double y0 = y[k];
      double jp, jm;
      y[k] = y0 + h;
      jp = objective_value (&o, y);
      y[k] = y0 - h;
      jm = objective_value (&o, y);
      y[k] = y0;
      gmax = MAX (gmax, fabs ((jp - jm) / (2 * h)));
    }
    /* Sanity: displaced by 1e-4, the same measure is far above the bound. */
    y[T * D / 2] += 1e-4;
    {
      const guint k = T * D / 2;
      double jp, jm;
      y[k] += h;
      jp = objective_value (&o, y);
      y[k] -= 2 * h;
      jm = objective_value (&o, y);
      y[k] += h;
      gpert = fabs ((jp - jm) / (2 * h));
    }
    g_test_message ("gradient at solution (D=%u): max |∂J/∂y| = %.3g; displaced by 1e-4: %.3g",
                    D, gmax, gpert);
    g_assert_cmpfloat (gmax, <=, 1e-7);
    g_assert_cmpfloat (gpert, >, 1e-5);
    objective_clear (&o);
    rand_frames_clear (&f);
  }
}

/* ------------------------------------------------------------------ */
/* 4. diagonal fast path == full solver on diagonal input              */

static void
test_diagonal_vs_full (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (3);
  double worst = 0.0;

  for (guint c = 0; c < 12; c++) {
    const guint T = c == 0 ? 1 : 50 + 37 * c, D = 1 + c % 8, n = 2 * D;
    const double alpha = (c % 3 == 0) ? 1.0 : (c % 3 == 1 ? 29.97 / 60.0 : 2.0);
    const gboolean with_prev = c % 2;
    g_autofree double *prec = g_new0 (double, (gsize) T * n * n), *mean = g_new (double, T * n);
    g_autofree double *yd = g_new (double, T * D), *yf = g_new (double, T * D);
    double yp[8], err;
    g_autoptr (GError) error = NULL;

    for (guint t = 0; t < T; t++)
      for (guint i = 0; i < n; i++) {
        prec[(gsize) t * n * n + i * n + i] = 1.0 / g_rand_double_range (rng, 0.01, 1.0);
        mean[t * n + i] = randn (rng);
      }
    for (guint i = 0; i < D; i++)
      yp[i] = randn (rng);
    g_assert_true (solve_frames (D, alpha, TRUE, T, prec, mean, FALSE, with_prev ? yp : NULL, yd,
                                 &error));
    g_assert_no_error (error);
    g_assert_true (solve_frames (D, alpha, FALSE, T, prec, mean, TRUE, with_prev ? yp : NULL, yf,
                                 &error));
    g_assert_no_error (error);
    err = max_abs_diff (yd, yf, T * D) / MAX (1.0, max_abs (yf, T * D));
    worst = MAX (worst, err);
    g_assert_cmpfloat (err, <=, 1e-10);
  }
  g_test_message ("diagonal path vs full solver: worst relative difference %.3g", worst);
}

/* ------------------------------------------------------------------ */
/* VpSynth: state path and posterior weighting                          */

typedef struct {
  guint   K, D;
  double *means;  /* K × 2D */
  double *covs;   /* K × (2D)² */
  double *prec;   /* K × (2D)²: inverses, computed here */
  double *marg;   /* K × D²: marginal position precisions */
} RandStates;

static void
rand_states (GRand *r, guint K, guint D, gboolean diagonal, RandStates *s)
{
  const guint n = 2 * D;

  s->K = K;
  s->D = D;
  s->means = g_new (double, K * n);
  s->covs = g_new0 (double, K * n * n);
  s->prec = g_new (double, K * n * n);
  s->marg = g_new (double, K * D * D);
  for (guint j = 0; j < K; j++) {
    double *kj = s->covs + j * n * n;
    if (diagonal) {
      for (guint i = 0; i < D; i++) {
        kj[i * n + i] = g_rand_double_range (r, 0.2, 1.0);
        kj[(D + i) * n + D + i] = g_rand_double_range (r, 0.01, 0.2);
      }
    } else {
      rand_spd (r, n, 0.2, 0.1, kj);
    }
    for (guint i = 0; i < D; i++) {
      s->means[j * n + i] = 2.0 * randn (r);
      s->means[j * n + D + i] = 0.3 * randn (r);
    }
    spd_inverse (kj, n, s->prec + j * n * n);
    marginal_precision (s->prec + j * n * n, D, s->marg + j * D * D);
  }
}

static void
rand_states_clear (RandStates *s)
{
  g_free (s->means);
  g_free (s->covs);
  g_free (s->prec);
  g_free (s->marg);
}

/* The expected objective Σ_t Σ_j γ_t(j) J_t,j (weights normalised per row). */
static void
objective_expected (Objective *o, const RandStates *s, const double *gamma, guint T,
                    double alpha, const double *y_prev)
{
  const guint K = s->K, D = s->D, n = 2 * D;

  objective_init (o, T, D, alpha, y_prev);
  for (guint t = 0; t < T; t++) {
    double sum = 0.0;
    for (guint j = 0; j < K; j++)
      sum += gamma[t * K + j];
    for (guint j = 0; j < K; j++) {
      const double w = gamma[t * K + j] / sum;
      if (w == 0.0)
        continue;
      if (t == 0 && y_prev == NULL)
        objective_add (o, 0, FALSE, w, s->marg + j * D * D, s->means + j * n);
      else
        objective_add (o, t, TRUE, w, s->prec + j * n * n, s->means + j * n);
    }
  }
}

static void
test_synth_path_dense (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (5);

  for (guint c = 0; c < 8; c++) {
    const guint K = 5, D = 1 + c % 6, T = 40;
    const double alpha = c % 2 ? 1.0 : 29.97 / 60.0;
    const gboolean with_prev = (c / 2) % 2;
    RandStates s;
    Objective o;
    g_autofree guint *states = g_new (guint, T);
    g_autofree double *gamma = g_new0 (double, T * K);
    g_autofree double *y = g_new (double, T * D), *yref = g_new (double, T * D);
    g_autoptr (VpSynth) synth = NULL;
    g_autoptr (GError) error = NULL;
    double yp[6], err;

    rand_states (rng, K, D, FALSE, &s);
    rand_path (rng, T, K, states);
    for (guint i = 0; i < D; i++)
      yp[i] = randn (rng);
    for (guint t = 0; t < T; t++)
      gamma[t * K + states[t]] = 1.0;
    synth = vp_synth_new (K, D, s.means, s.covs, &error);
    g_assert_no_error (error);
    g_assert_false (vp_synth_is_diagonal (synth));
    g_assert_cmpuint (vp_synth_dim (synth), ==, D);
    g_assert_true (vp_synth_path (synth, states, T, alpha, with_prev ? yp : NULL, y, &error));
    g_assert_no_error (error);
    objective_expected (&o, &s, gamma, T, alpha, with_prev ? yp : NULL);
    objective_dense_solve (&o, yref);
    err = max_abs_diff (y, yref, T * D) / MAX (1.0, max_abs (yref, T * D));
    g_assert_cmpfloat (err, <=, 1e-9);
    objective_clear (&o);
    rand_states_clear (&s);
  }
}

/* 5a. one-hot γ gives exactly the path result. */
static void
test_posterior_onehot (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (9);

  for (guint diag = 0; diag < 2; diag++)
    for (guint with_prev = 0; with_prev < 2; with_prev++) {
      const guint K = 4, D = 3, T = 64;
      RandStates s;
      g_autofree guint *states = g_new (guint, T);
      g_autofree double *gamma = g_new0 (double, T * K);
      g_autofree double *yp_ = g_new (double, T * D), *yg = g_new (double, T * D);
      g_autoptr (VpSynth) synth = NULL;
      g_autoptr (GError) error = NULL;
      double yprev[3] = { 0.5, -1.0, 2.0 };

      rand_states (rng, K, D, diag, &s);
      rand_path (rng, T, K, states);
      for (guint t = 0; t < T; t++)
        gamma[t * K + states[t]] = 1.0;
      synth = vp_synth_new (K, D, s.means, s.covs, &error);
      g_assert_no_error (error);
      g_assert_cmpint (vp_synth_is_diagonal (synth), ==, diag);
      g_assert_true (vp_synth_path (synth, states, T, 0.5, with_prev ? yprev : NULL, yp_, &error));
      g_assert_no_error (error);
      g_assert_true (vp_synth_posterior (synth, gamma, T, 0.5, with_prev ? yprev : NULL, yg, &error));
      g_assert_no_error (error);
      g_assert_cmpfloat (max_abs_diff (yp_, yg, T * D), ==, 0.0);
      rand_states_clear (&s);
    }
}

/* 5b. mixed γ against the dense solve of the expected objective. */
static void
test_posterior_mixed (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (13);
  double worst = 0.0;

  for (guint c = 0; c < 12; c++) {
    const guint K = 5, D = 1 + c % 5, T = 30;
    const gboolean diag = c % 2, with_prev = (c / 2) % 2;
    const double alpha = c % 3 == 0 ? 1.0 : (c % 3 == 1 ? 29.97 / 60.0 : 2.0);
    RandStates s;
    Objective o;
    g_autofree double *gamma = g_new0 (double, T * K);
    g_autofree double *y = g_new (double, T * D), *yref = g_new (double, T * D);
    g_autoptr (VpSynth) synth = NULL;
    g_autoptr (GError) error = NULL;
    double yp[6], err;

    rand_states (rng, K, D, diag, &s);
    for (guint i = 0; i < D; i++)
      yp[i] = randn (rng);
    /* Rows: mostly 2–3 states with random weights (some zeros), a few one-hot,
     * and frame 0 always mixed, so the weighted first-frame marginal is used. */
    for (guint t = 0; t < T; t++) {
      double sum = 0.0;
      if (t > 0 && t % 7 == 3) {
        gamma[t * K + (guint) g_rand_int_range (rng, 0, (gint32) K)] = 1.0;
        continue;
      }
      for (guint j = 0; j < K; j++) {
        double w = g_rand_double (rng) < 0.5 ? 0.0 : g_rand_double (rng);
        gamma[t * K + j] = w;
        sum += w;
      }
      if (sum == 0.0 || (t == 0 && gamma[0] * gamma[1] == 0.0)) {
        gamma[t * K + 0] = 0.3;
        gamma[t * K + 1] = 0.2;
        sum += 0.5;
      }
      for (guint j = 0; j < K; j++)
        gamma[t * K + j] /= sum;
    }
    synth = vp_synth_new (K, D, s.means, s.covs, &error);
    g_assert_no_error (error);
    g_assert_true (vp_synth_posterior (synth, gamma, T, alpha, with_prev ? yp : NULL, y, &error));
    g_assert_no_error (error);
    objective_expected (&o, &s, gamma, T, alpha, with_prev ? yp : NULL);
    objective_dense_solve (&o, yref);
    err = max_abs_diff (y, yref, T * D) / MAX (1.0, max_abs (yref, T * D));
    worst = MAX (worst, err);
    g_assert_cmpfloat (err, <=, 1e-9);
    objective_clear (&o);
    rand_states_clear (&s);
  }
  g_test_message ("posterior-weighted vs dense expected objective: worst relative error %.3g",
                  worst);
}

/* 5c. the guide (vp_synth_guided): the expected objective plus
 * ½ Σ_a w_a (y_t,a − g_t,a)² per frame, against the dense solve; a zero
 * guide gives exactly the unguided trajectory; bad guides are errors. */
static void
test_guided (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (21);
  double worst = 0.0;

  for (guint c = 0; c < 16; c++) {
    const guint K = 4, D = 1 + c % 5, T = 25;
    const gboolean diag = c % 2, with_prev = (c / 2) % 2, weighted = (c / 4) % 2;
    const double alpha = c % 3 == 0 ? 1.0 : 29.97 / 60.0;
    RandStates s;
    Objective o;
    g_autofree guint *states = g_new (guint, T);
    g_autofree double *gamma = g_new0 (double, T * K), *target = g_new (double, T * D);
    g_autofree double *prec = g_new (double, D), *Q = g_new0 (double, D * D);
    g_autofree double *zero = g_new0 (double, D);
    g_autofree double *y = g_new (double, T * D), *yref = g_new (double, T * D);
    g_autofree double *y0 = g_new (double, T * D), *yu = g_new (double, T * D);
    g_autoptr (VpSynth) synth = NULL;
    g_autoptr (GError) error = NULL;
    VpSynthGuide g = { target, prec }, g0 = { target, zero };
    double yp[6], err;

    rand_states (rng, K, D, diag, &s);
    rand_path (rng, T, K, states);
    for (guint i = 0; i < D; i++) {
      yp[i] = randn (rng);
      /* one coefficient unguided when D > 1, the others of different strength */
      prec[i] = D > 1 && i == D - 1 ? 0.0 : g_rand_double_range (rng, 0.1, 20.0);
      Q[i * D + i] = prec[i];
    }
    for (guint t = 0; t < T * D; t++)
      target[t] = 2.0 * randn (rng);
    for (guint t = 0; t < T; t++) {
      if (!weighted || t % 5 == 2) {
        gamma[t * K + states[t]] = 1.0;
        continue;
      }
      for (guint j = 0; j < K; j++)
        gamma[t * K + j] = 0.1 + g_rand_double (rng);
    }
    synth = vp_synth_new (K, D, s.means, s.covs, &error);
    g_assert_no_error (error);
    g_assert_true (vp_synth_guided (synth, states, weighted ? gamma : NULL, &g, T, alpha,
        with_prev ? yp : NULL, y, &error));
    g_assert_no_error (error);
    objective_expected (&o, &s, gamma, T, alpha, with_prev ? yp : NULL);
    for (guint t = 0; t < T; t++)
      objective_add (&o, t, FALSE, 1.0, Q, target + t * D);
    objective_dense_solve (&o, yref);
    err = max_abs_diff (y, yref, T * D) / MAX (1.0, max_abs (yref, T * D));
    worst = MAX (worst, err);
    g_assert_cmpfloat (err, <=, 1e-9);
    /* the guide moves the trajectory towards the target */
    if (weighted)
      g_assert_true (vp_synth_posterior (synth, gamma, T, alpha, with_prev ? yp : NULL, yu, &error));
    else
      g_assert_true (vp_synth_path (synth, states, T, alpha, with_prev ? yp : NULL, yu, &error));
    g_assert_no_error (error);
    {
      double dg = 0, du = 0;

      for (guint t = 0; t < T; t++)
        for (guint i = 0; i < D; i++)
          if (prec[i] > 0) {
            dg += (y[t * D + i] - target[t * D + i]) * (y[t * D + i] - target[t * D + i]);
            du += (yu[t * D + i] - target[t * D + i]) * (yu[t * D + i] - target[t * D + i]);
          }
      g_assert_cmpfloat (dg, <, du);
    }
    /* a zero guide is no guide, to the bit */
    g_assert_true (vp_synth_guided (synth, states, weighted ? gamma : NULL, &g0, T, alpha,
        with_prev ? yp : NULL, y0, &error));
    g_assert_cmpfloat (max_abs_diff (y0, yu, T * D), ==, 0.0);
    /* and NULL is the unguided call */
    g_assert_true (vp_synth_guided (synth, states, weighted ? gamma : NULL, NULL, T, alpha,
        with_prev ? yp : NULL, y0, &error));
    g_assert_cmpfloat (max_abs_diff (y0, yu, T * D), ==, 0.0);
    /* bad guides */
    prec[0] = -1.0;
    g_assert_false (vp_synth_guided (synth, states, NULL, &g, T, alpha, NULL, y0, &error));
    g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
    g_clear_error (&error);
    prec[0] = 1.0;
    target[3] = INFINITY;
    g_assert_false (vp_synth_guided (synth, states, NULL, &g, T, alpha, NULL, y0, &error));
    g_assert_error (error, VP_ERROR, VP_ERROR_NUMERIC);
    g_clear_error (&error);
    /* NaN: no target for that coefficient at that frame (the dense objective
     * without that term) */
    {
      Objective o2;

      Q[0] = prec[0];   /* reset to 1 above */
      for (guint t = 0; t < T * D; t++)
        target[t] = (t / D) % 3 == 1 ? NAN : 2.0 * randn (rng);
      g_assert_true (vp_synth_guided (synth, states, weighted ? gamma : NULL, &g, T, alpha,
          with_prev ? yp : NULL, y, &error));
      g_assert_no_error (error);
      objective_expected (&o2, &s, gamma, T, alpha, with_prev ? yp : NULL);
      for (guint t = 0; t < T; t++)
        if (t % 3 != 1)
          objective_add (&o2, t, FALSE, 1.0, Q, target + t * D);
      objective_dense_solve (&o2, yref);
      err = max_abs_diff (y, yref, T * D) / MAX (1.0, max_abs (yref, T * D));
      g_assert_cmpfloat (err, <=, 1e-9);
      objective_clear (&o2);
    }
    objective_clear (&o);
    rand_states_clear (&s);
  }
  g_test_message ("guided vs dense objective: worst relative error %.3g", worst);
}

/* ------------------------------------------------------------------ */
/* long sequences (the solver's large-workspace path)                  */

typedef struct {
  guint         n;
  const guint  *states;
  const double *prec;   /* K × n×n */
  const double *mean;   /* K × n */
  guint         next_t;
} StateFrames;

static void
state_frames_cb (guint t, gpointer data, const double **prec, const double **mean,
                 double *scratch_prec, double *scratch_mean)
{
  StateFrames *f = data;

  g_assert_cmpuint (t, ==, f->next_t);
  f->next_t++;
  *prec = f->prec + (gsize) f->states[t] * f->n * f->n;
  *mean = f->mean + (gsize) f->states[t] * f->n;
}

/* ∂J/∂y from the definition, term by term (marginal first frame). */
static void
objective_gradient_states (const StateFrames *f, const double *marg0, guint T, guint D,
                           double alpha, const double *y, double *grad)
{
  const guint n = 2 * D;
  double z[16], q[16];

  memset (grad, 0, sizeof (double) * T * D);
  for (guint t = 0; t < T; t++) {
    const double *P = f->prec + (gsize) f->states[t] * n * n;
    const double *c = f->mean + (gsize) f->states[t] * n;
    if (t == 0) {
      for (guint i = 0; i < D; i++)
        for (guint k = 0; k < D; k++)
          grad[i] += marg0[i * D + k] * (y[k] - c[k]);
      continue;
    }
    for (guint i = 0; i < D; i++) {
      z[i] = y[t * D + i] - c[i];
      z[D + i] = alpha * (y[t * D + i] - y[(t - 1) * D + i]) - c[D + i];
    }
    for (guint a = 0; a < n; a++) {
      q[a] = 0.0;
      for (guint b = 0; b < n; b++)
        q[a] += P[a * n + b] * z[b];
    }
    for (guint i = 0; i < D; i++) {
      grad[t * D + i] += q[i] + alpha * q[D + i];
      grad[(t - 1) * D + i] -= alpha * q[D + i];
    }
  }
}

static void
test_long (void)
{
  g_autoptr (GRand) rng = g_rand_new_with_seed (23);
  g_autoptr (GError) error = NULL;

  /* Full covariance, T·D(D+1) doubles = 40 MB (> 32 MiB: the solver's mmap
   * path): gradient from the definition ≈ 0. */
  {
    const guint T = 120000, D = 6, K = 12, n = 2 * D;
    const double alpha = 29.97 / 60.0;
    g_autofree double *prec = g_new (double, K * n * n), *mean = g_new (double, K * n);
    g_autofree double *y = g_new (double, T * D), *grad = g_new (double, T * D);
    g_autofree guint *states = g_new (guint, T);
    double marg0[36], gmax, scale = 0.0;
    StateFrames f = { n, states, prec, mean, 0 };
    VpGeodesicParams p = { D, alpha, FALSE };

    for (guint j = 0; j < K; j++) {
      rand_spd (rng, n, 0.5, 1.0, prec + j * n * n);
      for (guint i = 0; i < n; i++)
        mean[j * n + i] = (i < D ? 2.0 : 0.3) * randn (rng);
    }
    rand_path (rng, T, K, states);
    g_assert_true (vp_geodesic_solve (&p, T, state_frames_cb, &f, NULL, y, &error));
    g_assert_no_error (error);
    g_assert_cmpuint (f.next_t, ==, T);
    marginal_precision (prec + states[0] * n * n, D, marg0);
    objective_gradient_states (&f, marg0, T, D, alpha, y, grad);
    gmax = max_abs (grad, T * D);
    /* Scale: the gradient the same terms give at y = 0. */
    {
      g_autofree double *zero = g_new0 (double, T * D);
      objective_gradient_states (&f, marg0, T, D, alpha, zero, grad);
      scale = max_abs (grad, T * D);
    }
    g_test_message ("long full T=%u D=%u: max |∂J/∂y| at solution %.3g (at y=0: %.3g)", T, D,
                    gmax, scale);
    g_assert_cmpfloat (gmax, <=, 1e-11 * scale);
  }

  /* Diagonal, 150,000 frames × 8 (both paths' large workspaces). */
  {
    const guint T = 150000, D = 8, K = 20, n = 2 * D;
    const double alpha = 2.0;
    g_autofree double *prec = g_new0 (double, K * n * n), *mean = g_new (double, K * n);
    g_autofree double *yd = g_new (double, T * D), *yf = g_new (double, T * D);
    g_autofree guint *states = g_new (guint, T);
    StateFrames f = { n, states, prec, mean, 0 };
    VpGeodesicParams p = { D, alpha, TRUE };
    double err;

    for (guint j = 0; j < K; j++)
      for (guint i = 0; i < n; i++) {
        prec[j * n * n + i * n + i] = 1.0 / g_rand_double_range (rng, i < D ? 0.2 : 0.01,
                                                                 i < D ? 1.0 : 0.2);
        mean[j * n + i] = (i < D ? 2.0 : 0.3) * randn (rng);
      }
    rand_path (rng, T, K, states);
    g_assert_true (vp_geodesic_solve (&p, T, state_frames_cb, &f, NULL, yd, &error));
    g_assert_no_error (error);
    f.next_t = 0;
    p.diagonal = FALSE;
    g_assert_true (vp_geodesic_solve (&p, T, state_frames_cb, &f, NULL, yf, &error));
    g_assert_no_error (error);
    err = max_abs_diff (yd, yf, T * D) / MAX (1.0, max_abs (yf, T * D));
    g_test_message ("long diagonal T=%u D=%u: diagonal vs full %.3g", T, D, err);
    g_assert_cmpfloat (err, <=, 1e-10);
  }
}

/* ------------------------------------------------------------------ */
/* edge cases and errors                                               */

static void
never_called (guint t, gpointer data, const double **prec, const double **mean,
              double *scratch_prec, double *scratch_mean)
{
  g_assert_not_reached ();
}

static void
test_edges (void)
{
  VpGeodesicParams p = { 2, 1.0, FALSE };
  g_autoptr (GError) error = NULL;
  double means[4] = { 1.0, -2.0, 0.5, 0.25 };
  double covs[16] = { 1.0, 0.1, 0.2, 0.0, 0.1, 2.0, 0.0, 0.1, 0.2, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 0.5 };
  guint states[1] = { 0 };
  double gamma[1] = { 1.0 }, y[2];
  g_autoptr (VpSynth) synth = NULL;

  /* T = 0: nothing to do, no callback. */
  g_assert_true (vp_geodesic_solve (&p, 0, never_called, NULL, NULL, NULL, &error));
  g_assert_no_error (error);
  p.diagonal = TRUE;
  g_assert_true (vp_geodesic_solve (&p, 0, never_called, NULL, NULL, NULL, &error));
  g_assert_no_error (error);

  /* T = 1 without y_prev: the maximiser of the marginal density is μ_0. */
  synth = vp_synth_new (1, 2, means, covs, &error);
  g_assert_no_error (error);
  g_assert_cmpuint (vp_synth_n_states (synth), ==, 1);
  g_assert_true (vp_synth_path (synth, states, 1, 1.0, NULL, y, &error));
  g_assert_no_error (error);
  g_assert_cmpfloat (fabs (y[0] - 1.0) + fabs (y[1] + 2.0), <=, 1e-14);
  g_assert_true (vp_synth_posterior (synth, gamma, 1, 1.0, NULL, y, &error));
  g_assert_no_error (error);
  g_assert_cmpfloat (fabs (y[0] - 1.0) + fabs (y[1] + 2.0), <=, 1e-14);
  g_assert_true (vp_synth_path (synth, states, 0, 1.0, NULL, NULL, &error));
  g_assert_no_error (error);
}

static void
assert_numeric_error (GError **error)
{
  g_assert_error (*error, VP_ERROR, VP_ERROR_NUMERIC);
  g_assert_true ((*error)->message != NULL && strlen ((*error)->message) > 10);
  g_test_message ("error as expected: %s", (*error)->message);
  g_clear_error (error);
}

static void
test_errors (void)
{
  const guint T = 10, D = 2, n = 4;
  g_autoptr (GRand) rng = g_rand_new_with_seed (17);
  RandFrames f;
  g_autofree double *y = g_new (double, T * D);
  g_autofree double *diagp = g_new0 (double, T * n * n);
  g_autoptr (GError) error = NULL;
  double yp[2] = { 0.0, NAN };
  double means[4] = { 0.0, 0.0, 0.0, 0.0 };
  double covs[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
  guint states[3] = { 0, 1, 0 };
  double gamma[4] = { 0.5, 0.5, -0.1, 1.1 };
  VpSynth *synth;
  VpGeodesicParams p = { D, 1.0, FALSE };

  rand_frames (rng, T, D, &f);

  /* NaN mean at frame 6, full and diagonal. */
  f.mean[6 * n + 1] = NAN;
  g_assert_false (solve_frames (D, 1.0, FALSE, T, f.prec, f.mean, FALSE, NULL, y, &error));
  assert_numeric_error (&error);
  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < n; i++)
      diagp[t * n * n + i * n + i] = 1.0;
  g_assert_false (solve_frames (D, 1.0, TRUE, T, diagp, f.mean, TRUE, NULL, y, &error));
  assert_numeric_error (&error);
  f.mean[6 * n + 1] = 0.0;

  /* Inf in a precision. */
  f.prec[3 * n * n + 1] = f.prec[3 * n * n + n] = INFINITY;
  g_assert_false (solve_frames (D, 1.0, FALSE, T, f.prec, f.mean, FALSE, NULL, y, &error));
  assert_numeric_error (&error);
  rand_spd (rng, n, 0.5, 1.0, f.prec + 3 * n * n);

  /* NaN y_prev. */
  g_assert_false (solve_frames (D, 1.0, FALSE, T, f.prec, f.mean, FALSE, yp, y, &error));
  assert_numeric_error (&error);

  /* Not positive definite: negative definite precisions everywhere ... */
  for (guint k = 0; k < T * n * n; k++)
    f.prec[k] = -f.prec[k];
  g_assert_false (solve_frames (D, 1.0, FALSE, T, f.prec, f.mean, FALSE, NULL, y, &error));
  assert_numeric_error (&error);
  /* ... an indefinite one with positive diagonal at frame 4 (the pivot fails) ... */
  for (guint k = 0; k < T * n * n; k++)
    f.prec[k] = -f.prec[k];
  for (guint a = 0; a < n; a++)
    for (guint b = 0; b < n; b++)
      f.prec[4 * n * n + a * n + b] = (a == b) ? 1.0 : 100.0;
  g_assert_false (solve_frames (D, 1.0, FALSE, T, f.prec, f.mean, TRUE, NULL, y, &error));
  assert_numeric_error (&error);
  /* ... a velocity block that is not PD at frame 0 (no marginal) ... */
  rand_spd (rng, n, 0.5, 1.0, f.prec + 4 * n * n);
  f.prec[2 * n + 3] = f.prec[3 * n + 2] = 10.0 * sqrt (f.prec[2 * n + 2] * f.prec[3 * n + 3]);
  g_assert_false (solve_frames (D, 1.0, FALSE, T, f.prec, f.mean, FALSE, NULL, y, &error));
  assert_numeric_error (&error);
  /* ... and a negative diagonal precision on the fast path. */
  diagp[5 * n * n + 0] = -2.0;
  g_assert_false (solve_frames (D, 1.0, TRUE, T, diagp, f.mean, FALSE, NULL, y, &error));
  assert_numeric_error (&error);
  diagp[5 * n * n + 0] = 0.0;  /* zero position and velocity precision: singular */
  diagp[5 * n * n + 2 * n + 2] = 0.0;
  diagp[6 * n * n + 2 * n + 2] = 0.0;
  g_assert_false (solve_frames (D, 1.0, TRUE, T, diagp, f.mean, FALSE, NULL, y, &error));
  assert_numeric_error (&error);

  /* Bad α. */
  p.alpha = 0.0;
  g_assert_false (vp_geodesic_solve (&p, 1, never_called, NULL, NULL, y, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);
  p.alpha = NAN;
  g_assert_false (vp_geodesic_solve (&p, 1, never_called, NULL, NULL, y, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);

  /* VpSynth: NaN mean, non-PD covariance, asymmetric covariance. */
  means[2] = NAN;
  g_assert_null (vp_synth_new (1, D, means, covs, &error));
  assert_numeric_error (&error);
  means[2] = 0.0;
  covs[1] = covs[4] = 2.0;  /* |correlation| > 1 */
  g_assert_null (vp_synth_new (1, D, means, covs, &error));
  assert_numeric_error (&error);
  covs[1] = covs[4] = 0.0;
  covs[15] = -1.0;
  g_assert_null (vp_synth_new (1, D, means, covs, &error));
  assert_numeric_error (&error);
  covs[15] = 1.0;
  covs[1] = 0.5;
  g_assert_null (vp_synth_new (1, D, means, covs, &error));
  assert_numeric_error (&error);
  covs[1] = 0.0;

  /* VpSynth: bad state index, bad γ. */
  synth = vp_synth_new (1, D, means, covs, &error);
  g_assert_no_error (error);
  g_assert_false (vp_synth_path (synth, states, 3, 1.0, NULL, y, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);
  g_assert_false (vp_synth_posterior (synth, gamma + 2, 1, 1.0, NULL, y, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
  g_clear_error (&error);
  gamma[0] = NAN;
  g_assert_false (vp_synth_posterior (synth, gamma, 1, 1.0, NULL, y, &error));
  assert_numeric_error (&error);
  vp_synth_free (synth);

  rand_frames_clear (&f);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/geodesic/oracle", test_oracle);
  g_test_add_func ("/geodesic/sptk", test_sptk);
  g_test_add_func ("/geodesic/full-dense", test_full_dense);
  g_test_add_func ("/geodesic/gradient", test_gradient);
  g_test_add_func ("/geodesic/diagonal-vs-full", test_diagonal_vs_full);
  g_test_add_func ("/geodesic/synth-path-dense", test_synth_path_dense);
  g_test_add_func ("/geodesic/posterior-onehot", test_posterior_onehot);
  g_test_add_func ("/geodesic/posterior-mixed", test_posterior_mixed);
  g_test_add_func ("/geodesic/guided", test_guided);
  g_test_add_func ("/geodesic/long", test_long);
  g_test_add_func ("/geodesic/edges", test_edges);
  g_test_add_func ("/geodesic/errors", test_errors);
  return g_test_run ();
}
