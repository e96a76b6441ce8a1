/* voicepuppet — the voice network (see vp-mlp.h). */
#include "vp-mlp.h"

#include <math.h>
#include <string.h>
#include <cblas.h>

#include "core/vp-error.h"

void
vp_mlp_config_init (VpMlpConfig *cfg)
{
  *cfg = (VpMlpConfig) {
    .hidden = 128,
    .epochs = 30,
    .batch = 128,
    .learning_rate = 1e-3,
    .weight_decay = 1e-4,
    .dropout = 0.3,
    .seed = 1,
  };
}

void
vp_mlp_free (VpMlp *m)
{
  if (m == NULL)
    return;
  g_free (m->w1);
  g_free (m->b1);
  g_free (m->w2);
  g_free (m->b2);
  g_free (m);
}

static double
randn (GRand *r)
{
  double u = g_rand_double (r), v = g_rand_double (r);

  return sqrt (-2.0 * log (1.0 - u)) * cos (2.0 * G_PI * v);
}

void
vp_mlp_forward (const VpMlp *m, const double *x, guint n, double *y, double *h)
{
  guint H = m->n_hidden, O = m->n_out;

  for (guint r = 0; r < n; r++) {
    memcpy (h + (gsize) r * H, m->b1, sizeof (double) * H);
    memcpy (y + (gsize) r * O, m->b2, sizeof (double) * O);
  }
  cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) n, (int) H, (int) m->n_in, 1.0, x,
      (int) m->n_in, m->w1, (int) m->n_in, 1.0, h, (int) H);
  for (gsize i = 0; i < (gsize) n * H; i++)
    h[i] = h[i] > 0 ? h[i] : 0;
  cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) n, (int) O, (int) H, 1.0, h,
      (int) H, m->w2, (int) H, 1.0, y, (int) O);
}

/* One Adam moment pair per parameter array. */
typedef struct {
  double *p, *m, *v;
  gsize   n;
  gboolean decay;
} Param;

static void
adam_step (Param *ps, guint n_ps, const double *const *grads, double lr, double wd, guint64 it)
{
  double c1 = 1.0 - pow (0.9, (double) it), c2 = 1.0 - pow (0.999, (double) it);

  for (guint k = 0; k < n_ps; k++) {
    Param *q = &ps[k];

    for (gsize i = 0; i < q->n; i++) {
      double g = grads[k][i] + (q->decay ? wd * q->p[i] : 0.0);

      q->m[i] = 0.9 * q->m[i] + 0.1 * g;
      q->v[i] = 0.999 * q->v[i] + 0.001 * g * g;
      q->p[i] -= lr * (q->m[i] / c1) / (sqrt (q->v[i] / c2) + 1e-8);
    }
  }
}

VpMlp *
vp_mlp_train (const VpMlpConfig *cfg, guint n_in, guint n_out, guint64 n_rows,
              VpMlpRowFunc rows, gpointer user_data, const double *targets, GError **error)
{
  guint H = cfg->hidden, B = cfg->batch;
  g_autoptr (VpMlp) m = NULL;
  g_autoptr (GRand) rng = NULL;
  g_autofree guint64 *perm = NULL;
  g_autofree double *x = NULL, *h = NULL, *z = NULL, *gh = NULL, *mask = NULL;
  g_autofree double *gw1 = NULL, *gb1 = NULL, *gw2 = NULL, *gb2 = NULL, *mom = NULL;
  Param ps[4];
  guint64 it = 0;
  double keep;

  if (n_in == 0 || n_out == 0 || n_rows == 0 || H == 0 || B == 0 || cfg->epochs == 0
      || !(cfg->dropout >= 0.0 && cfg->dropout < 1.0) || !(cfg->learning_rate > 0)
      || !(cfg->weight_decay >= 0)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "voice network: nothing to train or a bad setting (%u inputs, %u outputs, %"
        G_GUINT64_FORMAT " rows, %u hidden units, dropout %g)", n_in, n_out, n_rows, H,
        cfg->dropout);
    return NULL;
  }
  keep = 1.0 - cfg->dropout;
  rng = g_rand_new_with_seed (cfg->seed);
  m = g_new0 (VpMlp, 1);
  m->n_in = n_in;
  m->n_hidden = H;
  m->n_out = n_out;
  m->w1 = g_new (double, (gsize) H * n_in);
  m->b1 = g_new0 (double, H);
  m->w2 = g_new (double, (gsize) n_out * H);
  m->b2 = g_new0 (double, n_out);
  for (gsize i = 0; i < (gsize) H * n_in; i++)
    m->w1[i] = randn (rng) * sqrt (2.0 / n_in);
  for (gsize i = 0; i < (gsize) n_out * H; i++)
    m->w2[i] = randn (rng) * sqrt (1.0 / H);

  {
    gsize sizes[4] = { (gsize) H * n_in, H, (gsize) n_out * H, n_out }, total = 0;
    double *params[4] = { m->w1, m->b1, m->w2, m->b2 };

    for (guint k = 0; k < 4; k++)
      total += sizes[k];
    mom = g_new0 (double, 2 * total);
    for (guint k = 0, off = 0; k < 4; off += (guint) sizes[k], k++)
      ps[k] = (Param) { params[k], mom + off, mom + total + off, sizes[k], k % 2 == 0 };
  }
  perm = g_new (guint64, n_rows);
  for (guint64 i = 0; i < n_rows; i++)
    perm[i] = i;
  x = g_new (double, (gsize) B * n_in);
  h = g_new (double, (gsize) B * H);
  mask = g_new (double, (gsize) B * H);
  z = g_new (double, (gsize) B * n_out);
  gh = g_new (double, (gsize) B * H);
  gw1 = g_new (double, (gsize) H * n_in);
  gb1 = g_new (double, H);
  gw2 = g_new (double, (gsize) n_out * H);
  gb2 = g_new (double, n_out);

  for (guint ep = 0; ep < cfg->epochs; ep++) {
    for (guint64 i = n_rows - 1; i > 0; i--) {   /* Fisher–Yates */
      guint64 j = (guint64) g_rand_double_range (rng, 0, (double) (i + 1));
      guint64 t = perm[i];

      j = MIN (j, i);
      perm[i] = perm[j];
      perm[j] = t;
    }
    for (guint64 s = 0; s < n_rows; s += B) {
      guint nb = (guint) MIN ((guint64) B, n_rows - s);
      const double *grads[4] = { gw1, gb1, gw2, gb2 };

      for (guint r = 0; r < nb; r++)
        rows (perm[s + r], user_data, x + (gsize) r * n_in);
      for (guint r = 0; r < nb; r++)
        memcpy (h + (gsize) r * H, m->b1, sizeof (double) * H);
      cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) nb, (int) H, (int) n_in, 1.0,
          x, (int) n_in, m->w1, (int) n_in, 1.0, h, (int) H);
      for (gsize i = 0; i < (gsize) nb * H; i++) {
        mask[i] = g_rand_double (rng) < keep ? 1.0 / keep : 0.0;
        h[i] = h[i] > 0 ? h[i] * mask[i] : 0.0;
      }
      for (guint r = 0; r < nb; r++)
        memcpy (z + (gsize) r * n_out, m->b2, sizeof (double) * n_out);
      cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) nb, (int) n_out, (int) H, 1.0,
          h, (int) H, m->w2, (int) H, 1.0, z, (int) n_out);
      /* G = (Z − Y) / nb, in place in z */
      for (guint r = 0; r < nb; r++) {
        const double *y = targets + (gsize) perm[s + r] * n_out;

        for (guint o = 0; o < n_out; o++)
          z[(gsize) r * n_out + o] = (z[(gsize) r * n_out + o] - y[o]) / nb;
      }
      cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) n_out, (int) H, (int) nb, 1.0,
          z, (int) n_out, h, (int) H, 0.0, gw2, (int) H);
      memset (gb2, 0, sizeof (double) * n_out);
      for (guint r = 0; r < nb; r++)
        for (guint o = 0; o < n_out; o++)
          gb2[o] += z[(gsize) r * n_out + o];
      cblas_dgemm (CblasRowMajor, CblasNoTrans, CblasNoTrans, (int) nb, (int) H, (int) n_out, 1.0,
          z, (int) n_out, m->w2, (int) H, 0.0, gh, (int) H);
      for (gsize i = 0; i < (gsize) nb * H; i++)
        gh[i] = h[i] > 0 ? gh[i] * mask[i] : 0.0;
      cblas_dgemm (CblasRowMajor, CblasTrans, CblasNoTrans, (int) H, (int) n_in, (int) nb, 1.0,
          gh, (int) H, x, (int) n_in, 0.0, gw1, (int) n_in);
      memset (gb1, 0, sizeof (double) * H);
      for (guint r = 0; r < nb; r++)
        for (guint k = 0; k < H; k++)
          gb1[k] += gh[(gsize) r * H + k];
      adam_step (ps, 4, grads, cfg->learning_rate, cfg->weight_decay, ++it);
    }
    for (gsize i = 0; i < (gsize) n_out * H; i++)
      if (!isfinite (m->w2[i])) {
        g_set_error (error, VP_ERROR, VP_ERROR_NUMERIC,
            "voice network: the weights diverged in epoch %u", ep + 1);
        return NULL;
      }
    if (cfg->progress != NULL && !cfg->progress (ep + 1, cfg->progress_data)) {
      g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "cancelled");
      return NULL;
    }
  }
  return g_steal_pointer (&m);
}

static float *
to_f32 (const double *x, gsize n)
{
  float *y = g_new (float, n);

  for (gsize i = 0; i < n; i++)
    y[i] = (float) x[i];
  return y;
}

VpMlpF32 *
vp_mlp_f32_new (guint n_in, guint n_hidden, guint n_out, const double *w1, const double *b1,
                const double *w2, const double *b2)
{
  VpMlpF32 *m = g_new0 (VpMlpF32, 1);

  m->n_in = n_in;
  m->n_hidden = n_hidden;
  m->n_out = n_out;
  m->w1 = to_f32 (w1, (gsize) n_hidden * n_in);
  m->b1 = to_f32 (b1, n_hidden);
  m->w2 = to_f32 (w2, (gsize) n_out * n_hidden);
  m->b2 = to_f32 (b2, n_out);
  return m;
}

void
vp_mlp_f32_free (VpMlpF32 *m)
{
  if (m == NULL)
    return;
  g_free (m->w1);
  g_free (m->b1);
  g_free (m->w2);
  g_free (m->b2);
  g_free (m);
}

void
vp_mlp_f32_forward (const VpMlpF32 *m, const float *x, guint n, float *y, float *h)
{
  guint H = m->n_hidden, O = m->n_out;

  for (guint r = 0; r < n; r++) {
    memcpy (h + (gsize) r * H, m->b1, sizeof (float) * H);
    memcpy (y + (gsize) r * O, m->b2, sizeof (float) * O);
  }
  cblas_sgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) n, (int) H, (int) m->n_in, 1.0f, x,
      (int) m->n_in, m->w1, (int) m->n_in, 1.0f, h, (int) H);
  for (gsize i = 0; i < (gsize) n * H; i++)
    h[i] = h[i] > 0 ? h[i] : 0;
  cblas_sgemm (CblasRowMajor, CblasNoTrans, CblasTrans, (int) n, (int) O, (int) H, 1.0f, h,
      (int) H, m->w2, (int) H, 1.0f, y, (int) O);
}
