/* Tests of lib/model/vp-puppet*: the built-in puppet, validation, the model
 * file (header, checksum, GVariant payload), atomic save, face points. */
#define _DEFAULT_SOURCE 1  /* mknod, makedev */
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>
#include <glib.h>
#include <glib/gstdio.h>

#include "core/vp-error.h"
#include "face/vp-layout.h"
#include "model/vp-analyzer.h"
#include "model/vp-puppet.h"
#include "model/vp-synthesizer.h"

/* ---- helpers ----------------------------------------------------------- */

static GVariant *
payload_of (GBytes *file)
{
  g_autoptr (GBytes) sub = g_bytes_new_from_bytes (file, VP_PUPPET_HEADER_SIZE,
      g_bytes_get_size (file) - VP_PUPPET_HEADER_SIZE);

  return g_variant_ref_sink (g_variant_new_from_bytes (G_VARIANT_TYPE (VP_PUPPET_PAYLOAD_TYPE),
      sub, FALSE));
}

/* A file built from the documented layout, independently of the library. */
static GBytes *
wrap_raw (const void *payload, gsize len, guint32 version, guint32 flags)
{
  g_autoptr (GChecksum) sum = g_checksum_new (G_CHECKSUM_SHA256);
  guint8 *buf = g_malloc (VP_PUPPET_HEADER_SIZE + len);
  guint32 u32;
  guint64 u64 = GUINT64_TO_LE ((guint64) len);
  gsize dlen = 32;

  memcpy (buf, "VPUPPET\0", 8);
  u32 = GUINT32_TO_LE (version);
  memcpy (buf + 8, &u32, 4);
  u32 = GUINT32_TO_LE (flags);
  memcpy (buf + 12, &u32, 4);
  memcpy (buf + 16, &u64, 8);
  if (len > 0)
    memcpy (buf + VP_PUPPET_HEADER_SIZE, payload, len);
  g_checksum_update (sum, buf + VP_PUPPET_HEADER_SIZE, len);
  g_checksum_get_digest (sum, buf + 24, &dlen);
  return g_bytes_new_take (buf, VP_PUPPET_HEADER_SIZE + len);
}

static GBytes *
wrap (GVariant *payload)
{
  g_autoptr (GVariant) normal = g_variant_get_normal_form (payload);
  g_autoptr (GVariant) le = G_BYTE_ORDER == G_BIG_ENDIAN ? g_variant_byteswap (normal)
                                                        : g_variant_ref (normal);

  return wrap_raw (g_variant_get_data (le), g_variant_get_size (le), 1, 0);
}

/* v with the child at path[0..depth) replaced by value (sunk). Tuples may change type. */
static GVariant *
replace_at (GVariant *v, const gsize *path, guint depth, GVariant *value)
{
  gsize n;
  g_autofree GVariant **children = NULL;
  GVariant *result;

  if (depth == 0)
    return g_variant_ref_sink (value);
  n = g_variant_n_children (v);
  children = g_new (GVariant *, n);
  for (gsize i = 0; i < n; i++) {
    g_autoptr (GVariant) c = g_variant_get_child_value (v, i);

    children[i] = i == path[0] ? replace_at (c, path + 1, depth - 1, value) : g_variant_ref (c);
  }
  if (g_variant_is_of_type (v, G_VARIANT_TYPE_TUPLE))
    result = g_variant_new_tuple (children, n);
  else
    result = g_variant_new_array (NULL, children, n);
  for (gsize i = 0; i < n; i++)
    g_variant_unref (children[i]);
  return g_variant_ref_sink (result);
}

/* Serialises puppet (no validation), loads the bytes; the load must fail with code/message. */
static void
expect_load_error (const VpPuppet *pp, GBytes *file, gint code, const char *message)
{
  g_autoptr (GBytes) bytes = file != NULL ? g_bytes_ref (file) : vp_puppet_serialize (pp);
  g_autoptr (GError) error = NULL;
  g_autoptr (VpPuppet) loaded = vp_puppet_load_bytes (bytes, &error);

  g_assert_null (loaded);
  g_assert_error (error, VP_ERROR, code);
  if (message != NULL && strstr (error->message, message) == NULL)
    g_error ("expected \"%s\" in \"%s\"", message, error->message);
  g_test_message ("%s", error->message);
}

static VpPuppet *
roundtrip (const VpPuppet *pp)
{
  g_autoptr (GBytes) bytes = vp_puppet_serialize (pp);
  g_autoptr (GError) error = NULL;
  VpPuppet *loaded = vp_puppet_load_bytes (bytes, &error);

  g_assert_no_error (error);
  g_assert_nonnull (loaded);
  return loaded;
}

static void
assert_same_doubles (const double *a, const double *b, gsize n)
{
  if (n > 0)
    g_assert_cmpmem (a, n * sizeof (double), b, n * sizeof (double));
}

static void
assert_same_gaussian (const VpGaussian *a, const VpGaussian *b)
{
  g_assert_cmpuint (a->dim, ==, b->dim);
  assert_same_doubles (a->mean, b->mean, a->dim);
  assert_same_doubles (a->cov, b->cov, (gsize) a->dim * a->dim);
  assert_same_doubles (a->chol, b->chol, (gsize) a->dim * a->dim);
  g_assert_cmpfloat (a->log_norm, ==, b->log_norm);
}

static void
assert_same_puppet (const VpPuppet *a, const VpPuppet *b)
{
  g_assert_cmpuint (a->version, ==, b->version);
  g_assert_cmpint (a->fps_n, ==, b->fps_n);
  g_assert_cmpint (a->fps_d, ==, b->fps_d);
  g_assert_cmpstr (a->layout, ==, b->layout);
  g_assert_cmpuint (a->n_points, ==, b->n_points);
  g_assert_cmpmem (a->point_ids, a->n_points * sizeof (guint), b->point_ids, b->n_points * sizeof (guint));
  assert_same_doubles (a->mean_face, b->mean_face, 2 * a->n_points);
  g_assert_cmpuint (a->voice_dims, ==, b->voice_dims);
  g_assert_cmpstr (a->voice_kinds, ==, b->voice_kinds);
  assert_same_doubles (a->voice_mean, b->voice_mean, a->voice_dims);
  assert_same_doubles (a->voice_std, b->voice_std, a->voice_dims);
  g_assert_true (g_variant_equal (a->voice_config, b->voice_config));
  g_assert_true (g_variant_equal (a->metadata, b->metadata));
  g_assert_cmpuint (a->n_parts, ==, b->n_parts);
  for (guint p = 0; p < a->n_parts; p++) {
    const VpPuppetPart *pa = &a->parts[p], *pb = &b->parts[p];
    guint nnz = vp_hmm_nnz (pa->hmm);

    g_assert_cmpstr (pa->name, ==, pb->name);
    g_assert_cmpuint (pa->n_points, ==, pb->n_points);
    g_assert_cmpmem (pa->points, pa->n_points * sizeof (guint), pb->points, pb->n_points * sizeof (guint));
    g_assert_cmpuint (pa->n_pc, ==, pb->n_pc);
    g_assert_cmpuint (pa->n_pose, ==, pb->n_pose);
    assert_same_doubles (pa->basis, pb->basis, (gsize) pa->n_pc * 2 * pa->n_points);
    assert_same_doubles (pa->basis_sd, pb->basis_sd, pa->n_pc);
    g_assert_cmpuint (pa->n_states, ==, pb->n_states);
    g_assert_cmpuint (pa->hmm->n_states, ==, pb->hmm->n_states);
    g_assert_cmpuint (nnz, ==, vp_hmm_nnz (pb->hmm));
    assert_same_doubles (pa->hmm->pi, pb->hmm->pi, pa->n_states);
    assert_same_doubles (pa->hmm->log_pi, pb->hmm->log_pi, pa->n_states);
    g_assert_cmpmem (pa->hmm->row_ptr, (pa->n_states + 1) * sizeof (guint),
        pb->hmm->row_ptr, (pb->n_states + 1) * sizeof (guint));
    g_assert_cmpmem (pa->hmm->col, nnz * sizeof (guint), pb->hmm->col, nnz * sizeof (guint));
    assert_same_doubles (pa->hmm->val, pb->hmm->val, nnz);
    assert_same_doubles (pa->hmm->log_val, pb->hmm->log_val, nnz);
    for (guint j = 0; j < pa->n_states; j++) {
      assert_same_gaussian (&pa->face[j], &pb->face[j]);
      assert_same_gaussian (&pa->voice[j], &pb->voice[j]);
    }
  }
}

static gchar *
make_tmpdir (void)
{
  g_autoptr (GError) error = NULL;
  gchar *dir = g_dir_make_tmp ("vp-puppet-XXXXXX", &error);

  g_assert_no_error (error);
  return dir;
}

static guint
count_dir_entries (const char *dir)
{
  g_autoptr (GDir) d = g_dir_open (dir, 0, NULL);
  guint n = 0;

  g_assert_nonnull (d);
  while (g_dir_read_name (d) != NULL)
    n++;
  return n;
}

static void
remove_tmpdir (const char *dir)
{
  g_autoptr (GDir) d = g_dir_open (dir, 0, NULL);
  const char *name;

  while (d != NULL && (name = g_dir_read_name (d)) != NULL) {
    g_autofree gchar *path = g_build_filename (dir, name, NULL);

    g_unlink (path);
  }
  g_rmdir (dir);
}

/* ---- built-in puppet --------------------------------------------------- */

static void
test_builtin_one_part (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autoptr (GError) error = NULL;
  const VpPuppetPart *part;
  const char *source = NULL;
  guint64 frames = 1;

  g_assert_nonnull (pp);
  g_assert_true (vp_puppet_validate (pp, &error));
  g_assert_no_error (error);
  g_assert_cmpuint (pp->version, ==, VP_PUPPET_VERSION);
  g_assert_cmpint (pp->fps_n, ==, 30000);
  g_assert_cmpint (pp->fps_d, ==, 1001);
  g_assert_cmpstr (pp->layout, ==, "ibug68");
  g_assert_cmpuint (pp->n_points, ==, 68);
  g_assert_cmpmem (pp->mean_face, 136 * sizeof (double), vp_layout_ibug68_mean (), 136 * sizeof (double));
  g_assert_cmpuint (pp->voice_dims, ==, 8);
  g_assert_cmpstr (pp->voice_kinds, ==, "builtin");
  for (guint i = 0; i < 8; i++) {
    g_assert_cmpfloat (pp->voice_mean[i], ==, 0.0);
    g_assert_cmpfloat (pp->voice_std[i], ==, 1.0);
  }
  g_assert_true (g_variant_lookup (pp->metadata, "source", "&s", &source));
  g_assert_cmpstr (source, ==, "builtin");
  g_assert_true (g_variant_lookup (pp->metadata, "frames", "t", &frames));
  g_assert_cmpuint (frames, ==, 0);

  g_assert_cmpuint (pp->n_parts, ==, 1);
  part = &pp->parts[0];
  g_assert_cmpstr (part->name, ==, "face");
  g_assert_cmpuint (part->n_points, ==, 68);
  g_assert_cmpuint (part->n_pc, ==, 5);
  g_assert_cmpuint (part->n_pose, ==, 0);
  g_assert_cmpuint (vp_puppet_part_dim (part), ==, 5);
  g_assert_cmpuint (part->n_states, ==, 8);
  g_assert_cmpuint (part->hmm->n_states, ==, 8);
  g_assert_cmpuint (vp_puppet_total_states (pp), ==, 8);
  g_assert_cmpuint (vp_puppet_part_state_offset (pp, 0), ==, 0);
  /* sparse, sticky: 3 successors per row, self-loop 0.7 */
  g_assert_cmpuint (vp_hmm_nnz (part->hmm), ==, 24);
  for (guint i = 0; i < 8; i++) {
    g_assert_cmpfloat (vp_hmm_transition (part->hmm, i, i), ==, 0.7);
    g_assert_cmpfloat (vp_hmm_transition (part->hmm, i, (i + 1) % 8), ==, 0.2);
    g_assert_cmpfloat (vp_hmm_transition (part->hmm, i, (i + 2) % 8), ==, 0.0);
  }
  for (guint j = 0; j < 8; j++) {
    g_assert_cmpuint (part->face[j].dim, ==, 10);
    g_assert_false (part->face[j].diagonal);       /* full covariances */
    g_assert_cmpuint (part->voice[j].dim, ==, 8);
  }
  /* orthonormal basis rows (also checked by validate) */
  for (guint a = 0; a < 5; a++)
    for (guint b = 0; b < 5; b++) {
      double dot = 0;

      for (guint i = 0; i < 136; i++)
        dot += part->basis[a * 136 + i] * part->basis[b * 136 + i];
      g_assert_cmpfloat_with_epsilon (dot, a == b ? 1.0 : 0.0, 1e-12);
    }
}

static void
test_builtin_two_parts (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);
  g_autoptr (GError) error = NULL;
  const VpPuppetPart *up, *lo;

  g_assert_nonnull (pp);
  g_assert_true (vp_puppet_validate (pp, &error));
  g_assert_no_error (error);
  g_assert_cmpuint (pp->n_parts, ==, 2);
  up = &pp->parts[0];
  lo = &pp->parts[1];
  g_assert_cmpstr (up->name, ==, "upper");
  g_assert_cmpstr (lo->name, ==, "lower");
  g_assert_cmpuint (up->n_points, ==, 31);
  g_assert_cmpuint (up->points[0], ==, 17);
  g_assert_cmpuint (up->points[30], ==, 47);
  g_assert_cmpuint (lo->n_points, ==, 37);
  g_assert_cmpuint (lo->points[16], ==, 16);
  g_assert_cmpuint (lo->points[17], ==, 48);
  g_assert_cmpuint (up->n_pc, ==, 2);       /* brow raise, blink */
  g_assert_cmpuint (lo->n_pc, ==, 3);       /* jaw, width, rounding */
  g_assert_cmpuint (up->face[0].dim, ==, 4);
  g_assert_cmpuint (lo->face[0].dim, ==, 6);
  g_assert_cmpuint (vp_puppet_total_states (pp), ==, 16);
  g_assert_cmpuint (vp_puppet_part_state_offset (pp, 1), ==, 8);
  g_assert_cmpuint (vp_puppet_part_state_offset (pp, 2), ==, 16);
  for (guint j = 0; j < 8; j++) {
    g_assert_false (up->face[j].diagonal);
    g_assert_false (lo->face[j].diagonal);
  }
}

static void
test_builtin_deterministic (void)
{
  for (guint n = 1; n <= 2; n++) {
    g_autoptr (VpPuppet) a = vp_puppet_new_builtin (n);
    g_autoptr (VpPuppet) b = vp_puppet_new_builtin (n);
    g_autoptr (GBytes) sa = vp_puppet_serialize (a);
    g_autoptr (GBytes) sb = vp_puppet_serialize (b);

    g_assert_true (g_bytes_equal (sa, sb));
  }
}

static void
test_builtin_bad_parts (void)
{
  /* in process (a subprocess trap starts a GLib thread valgrind reports) */
  g_test_expect_message (G_LOG_DOMAIN, G_LOG_LEVEL_CRITICAL, "*n_parts*");
  g_assert_null (vp_puppet_new_builtin (3));
  g_test_assert_expected_messages ();
  g_test_expect_message (G_LOG_DOMAIN, G_LOG_LEVEL_CRITICAL, "*n_parts*");
  g_assert_null (vp_puppet_new_builtin (0));
  g_test_assert_expected_messages ();
}

/* The modes move what their names say. */
static void
test_builtin_modes (void)
{
  g_autoptr (VpPuppet) one = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) two = vp_puppet_new_builtin (2);
  const double *mean = vp_layout_ibug68_mean ();
  float pts[136];
  double c[5] = { 0 };
  const double *coeffs[1] = { c };

  /* state means, decoded to points */
  /* state 2 "open": chin and lower lip down, upper face barely moves */
  vp_puppet_points (one, (const double *const *) (const double *[]) { one->parts[0].face[2].mean },
      1.0, pts);
  g_assert_cmpfloat (pts[2 * 8 + 1], >, mean[2 * 8 + 1] + 0.1);
  g_assert_cmpfloat (pts[2 * 57 + 1], >, mean[2 * 57 + 1] + 0.1);
  g_assert_cmpfloat (fabs (pts[2 * 51 + 1] - mean[2 * 51 + 1]), <, 0.02);
  /* state 3 "wide": mouth wider than at rest */
  vp_puppet_points (one, (const double *const *) (const double *[]) { one->parts[0].face[3].mean },
      1.0, pts);
  g_assert_cmpfloat (pts[2 * 54] - pts[2 * 48], >, mean[2 * 54] - mean[2 * 48] + 0.05);
  /* state 4 "round": mouth narrower */
  vp_puppet_points (one, (const double *const *) (const double *[]) { one->parts[0].face[4].mean },
      1.0, pts);
  g_assert_cmpfloat (pts[2 * 54] - pts[2 * 48], <, mean[2 * 54] - mean[2 * 48] - 0.05);

  /* brow raise (row 3) moves 17-26 up, blink (row 4) moves upper lids down */
  c[3] = 0.2;
  vp_puppet_points (one, coeffs, 1.0, pts);
  for (guint i = 17; i <= 26; i++)
    g_assert_cmpfloat (pts[2 * i + 1], <, mean[2 * i + 1] - 0.01);
  g_assert_cmpfloat (pts[2 * 8 + 1], ==, (float) mean[2 * 8 + 1]);
  c[3] = 0.0;
  c[4] = 0.2;
  vp_puppet_points (one, coeffs, 1.0, pts);
  for (guint i = 0; i < 4; i++) {
    guint lid = (guint[]) { 37, 38, 43, 44 }[i];

    g_assert_cmpfloat (pts[2 * lid + 1], >, mean[2 * lid + 1] + 0.05);
  }
  g_assert_cmpfloat (pts[2 * 36 + 1], ==, (float) mean[2 * 36 + 1]);

  /* two parts: lower part's jaw mode leaves the upper face alone */
  {
    double cu[2] = { 0, 0 }, cl[3] = { 0.5, 0, 0 };
    const double *cc[2] = { cu, cl };

    vp_puppet_points (two, cc, 1.0, pts);
    g_assert_cmpfloat (pts[2 * 8 + 1], >, mean[2 * 8 + 1] + 0.1);
    for (guint i = 17; i <= 47; i++) {
      g_assert_cmpfloat (pts[2 * i], ==, (float) mean[2 * i]);
      g_assert_cmpfloat (pts[2 * i + 1], ==, (float) mean[2 * i + 1]);
    }
  }
}

static void
test_points (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);
  const double *mean = vp_layout_ibug68_mean ();
  double cu[2] = { 0.1, -0.05 }, cl[3] = { 0.3, 0.1, -0.2 };
  const double *cc[2] = { cu, cl }, *none[2] = { NULL, NULL };
  float p0[136], p1[136], p2[136];

  /* zero (or NULL) coefficients give the mean face */
  vp_puppet_points (pp, none, 1.0, p0);
  for (guint i = 0; i < 136; i++)
    g_assert_cmpfloat (p0[i], ==, (float) mean[i]);
  vp_puppet_points (pp, cc, 0.0, p0);
  for (guint i = 0; i < 136; i++)
    g_assert_cmpfloat (p0[i], ==, (float) mean[i]);

  /* against the formula, and exaggeration scales the displacement */
  vp_puppet_points (pp, cc, 1.0, p1);
  vp_puppet_points (pp, cc, 2.0, p2);
  for (guint p = 0; p < 2; p++) {
    const VpPuppetPart *part = &pp->parts[p];

    for (guint i = 0; i < part->n_points; i++)
      for (guint xy = 0; xy < 2; xy++) {
        guint out = 2 * part->points[i] + xy;
        double d = 0;

        for (guint k = 0; k < part->n_pc; k++)
          d += part->basis[k * 2 * part->n_points + 2 * i + xy] * cc[p][k];
        g_assert_cmpfloat_with_epsilon (p1[out], mean[out] + d, 1e-6);
        g_assert_cmpfloat_with_epsilon (p2[out], mean[out] + 2 * d, 1e-6);
      }
  }

  /* pose entries are ignored */
  {
    g_autoptr (VpPuppet) one = vp_puppet_new_builtin (1);
    VpPuppetPart *part = &one->parts[0];
    double c5[5] = { 0.1, 0.2, 0.3, 0.05, 0.04 }, c9[9] = { 0.1, 0.2, 0.3, 0.05, 0.04, 9, 9, 9, 9 };
    float a[136], b[136];

    vp_puppet_points (one, (const double *[]) { c5 }, 1.5, a);
    part->n_pose = 4;
    vp_puppet_points (one, (const double *[]) { c9 }, 1.5, b);
    part->n_pose = 0;
    g_assert_cmpmem (a, sizeof (a), b, sizeof (b));
  }
}

/* Viterbi on voice features sampled from the built-in HMM recovers the states. */
static double
gauss01 (GRand *r)
{
  double u = g_rand_double (r), v = g_rand_double (r);

  return sqrt (-2.0 * log (1.0 - u)) * cos (2.0 * G_PI * v);
}

static guint
draw (GRand *r, const double *p, const guint *idx, guint n)
{
  double u = g_rand_double (r), acc = 0;

  for (guint k = 0; k < n; k++) {
    acc += p[k];
    if (u < acc)
      return idx != NULL ? idx[k] : k;
  }
  return idx != NULL ? idx[n - 1] : n - 1;
}

static void
viterbi (const VpHmm *hmm, const double *logb, guint T, guint *path)
{
  guint K = hmm->n_states;
  g_autofree double *delta = g_new (double, (gsize) T * K);
  g_autofree guint *back = g_new0 (guint, (gsize) T * K);

  for (guint j = 0; j < K; j++)
    delta[j] = hmm->log_pi[j] + logb[j];
  for (guint t = 1; t < T; t++) {
    for (guint j = 0; j < K; j++)
      delta[t * K + j] = -INFINITY;
    for (guint i = 0; i < K; i++)
      for (guint k = hmm->row_ptr[i]; k < hmm->row_ptr[i + 1]; k++) {
        guint j = hmm->col[k];
        double s = delta[(t - 1) * K + i] + hmm->log_val[k];

        if (s > delta[t * K + j]) {
          delta[t * K + j] = s;
          back[t * K + j] = i;
        }
      }
    for (guint j = 0; j < K; j++)
      delta[t * K + j] += logb[t * K + j];
  }
  path[T - 1] = 0;
  for (guint j = 1; j < K; j++)
    if (delta[(T - 1) * K + j] > delta[(T - 1) * K + path[T - 1]])
      path[T - 1] = j;
  for (guint t = T - 1; t > 0; t--)
    path[t - 1] = back[t * K + path[t]];
}

static void
test_builtin_voice_separable (void)
{
  const guint T = 600;

  for (guint n_parts = 1; n_parts <= 2; n_parts++) {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (n_parts);

    for (guint p = 0; p < n_parts; p++) {
      const VpPuppetPart *part = &pp->parts[p];
      const VpHmm *hmm = part->hmm;
      guint K = hmm->n_states, D = pp->voice_dims, correct = 0, changes = 0;
      g_autoptr (GRand) r = g_rand_new_with_seed (42 + p);
      g_autofree guint *truth = g_new (guint, T), *path = g_new (guint, T);
      g_autofree double *x = g_new (double, D), *z = g_new (double, D), *scratch = g_new (double, D);
      g_autofree double *logb = g_new (double, (gsize) T * K);

      for (guint t = 0; t < T; t++) {
        const VpGaussian *g;

        if (t == 0)
          truth[t] = draw (r, hmm->pi, NULL, K);
        else {
          guint i = truth[t - 1], s = hmm->row_ptr[i];

          truth[t] = draw (r, hmm->val + s, hmm->col + s, hmm->row_ptr[i + 1] - s);
          changes += truth[t] != i;
        }
        g = &part->voice[truth[t]];
        for (guint d = 0; d < D; d++)
          z[d] = gauss01 (r);
        for (guint d = 0; d < D; d++) {         /* x = μ + L z */
          x[d] = g->mean[d];
          for (guint e = 0; e <= d; e++)
            x[d] += g->chol[d * D + e] * z[e];
        }
        for (guint j = 0; j < K; j++)
          logb[t * K + j] = vp_gaussian_logpdf (&part->voice[j], x, scratch);
      }
      viterbi (hmm, logb, T, path);
      for (guint t = 0; t < T; t++)
        correct += path[t] == truth[t];
      g_test_message ("%u part(s), part %u: %u/%u frames, %u state changes", n_parts, p, correct,
          T, changes);
      g_assert_cmpuint (changes, >, 100);
      g_assert_cmpfloat ((double) correct / T, >=, 0.98);
    }
  }
}

/* ---- file format ------------------------------------------------------- */

static void
test_header_layout (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autoptr (GBytes) file = vp_puppet_serialize (pp);
  g_autoptr (GVariant) payload = payload_of (file);
  g_autoptr (GBytes) rewrapped = NULL;
  gsize size;
  const guint8 *d = g_bytes_get_data (file, &size);
  guint32 u32;
  guint64 u64;
  gint fn, fd;

  g_assert_cmpuint (size, >, VP_PUPPET_HEADER_SIZE);
  g_assert_cmpmem (d, 8, "VPUPPET\0", 8);
  memcpy (&u32, d + 8, 4);
  g_assert_cmpuint (GUINT32_FROM_LE (u32), ==, 1);
  memcpy (&u32, d + 12, 4);
  g_assert_cmpuint (u32, ==, 0);
  memcpy (&u64, d + 16, 8);
  g_assert_cmpuint (GUINT64_FROM_LE (u64), ==, size - VP_PUPPET_HEADER_SIZE);
  /* the header is exactly what the documented recipe gives */
  rewrapped = wrap_raw (d + VP_PUPPET_HEADER_SIZE, size - VP_PUPPET_HEADER_SIZE, 1, 0);
  g_assert_true (g_bytes_equal (file, rewrapped));
  /* the payload is the documented type, in normal form */
  g_assert_true (g_variant_is_normal_form (payload));
  g_variant_get_child (payload, 0, "(ii)", &fn, &fd);
  g_assert_cmpint (fn, ==, 30000);
  g_assert_cmpint (fd, ==, 1001);
  g_assert_true (g_variant_type_string_is_valid (VP_PUPPET_PAYLOAD_TYPE));
}

static void
test_roundtrip (void)
{
  for (guint n = 1; n <= 2; n++) {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (n);
    g_autoptr (GBytes) s1 = vp_puppet_serialize (pp);
    g_autoptr (GError) error = NULL;
    g_autoptr (VpPuppet) loaded = vp_puppet_load_bytes (s1, &error);
    g_autoptr (GBytes) s2 = NULL;

    g_assert_no_error (error);
    g_assert_nonnull (loaded);
    s2 = vp_puppet_serialize (loaded);
    g_assert_true (g_bytes_equal (s1, s2));
    assert_same_puppet (pp, loaded);
  }

  /* odd but valid content survives too: pose entries, non-ASCII names, metadata */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
    g_autoptr (VpPuppet) loaded = NULL;
    g_autoptr (GBytes) s1 = NULL, s2 = NULL;
    VpPuppetPart *part = &pp->parts[0];
    GVariantDict meta;
    const double hist[] = { -1e300, -12.5, 4.9e-324, G_MAXDOUBLE };

    g_free (part->name);
    part->name = g_strdup ("visage \xc3\xa9t\xc3\xa9");
    g_variant_dict_init (&meta, pp->metadata);
    g_variant_dict_insert_value (&meta, "log-posterior",
        g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, hist, G_N_ELEMENTS (hist), sizeof (double)));
    g_variant_unref (pp->metadata);
    pp->metadata = g_variant_ref_sink (g_variant_dict_end (&meta));
    part->basis_sd[0] = 0.0;
    pp->mean_face[0] = -0.0;
    s1 = vp_puppet_serialize (pp);
    loaded = roundtrip (pp);
    s2 = vp_puppet_serialize (loaded);
    g_assert_true (g_bytes_equal (s1, s2));
    assert_same_puppet (pp, loaded);
    g_assert_cmpstr (loaded->parts[0].name, ==, "visage \xc3\xa9t\xc3\xa9");
    g_assert_true (signbit (loaded->mean_face[0]));
  }
}

static void
test_save_load (void)
{
  g_autofree gchar *dir = make_tmpdir ();
  g_autofree gchar *path = g_build_filename (dir, "face.puppet", NULL);
  g_autofree gchar *contents = NULL;
  g_autoptr (VpPuppet) one = vp_puppet_new_builtin (1);
  g_autoptr (VpPuppet) two = vp_puppet_new_builtin (2);
  g_autoptr (VpPuppet) loaded = NULL;
  g_autoptr (GBytes) expected = vp_puppet_serialize (two);
  g_autoptr (GError) error = NULL;
  gsize len;

  /* save, load */
  g_assert_true (vp_puppet_save (one, path, &error));
  g_assert_no_error (error);
  loaded = vp_puppet_load (path, &error);
  g_assert_no_error (error);
  assert_same_puppet (one, loaded);
  g_clear_pointer (&loaded, vp_puppet_free);

  /* save over the existing file: replaced, nothing else left in the directory */
  g_assert_true (vp_puppet_save (two, path, &error));
  g_assert_no_error (error);
  g_assert_true (g_file_get_contents (path, &contents, &len, NULL));
  g_assert_cmpmem (contents, len, g_bytes_get_data (expected, NULL), g_bytes_get_size (expected));
  g_assert_cmpuint (count_dir_entries (dir), ==, 1);
  loaded = vp_puppet_load (path, &error);
  g_assert_no_error (error);
  assert_same_puppet (two, loaded);

  /* into a directory that does not exist: clean failure, old file untouched */
  {
    g_autofree gchar *bad = g_build_filename (dir, "missing", "face.puppet", NULL);
    g_autofree gchar *after = NULL;
    gsize after_len;

    g_assert_false (vp_puppet_save (one, bad, &error));
    g_assert_error (error, G_FILE_ERROR, G_FILE_ERROR_NOENT);
    g_clear_error (&error);
    g_assert_false (g_file_test (bad, G_FILE_TEST_EXISTS));
    g_assert_cmpuint (count_dir_entries (dir), ==, 1);
    g_assert_true (g_file_get_contents (path, &after, &after_len, NULL));
    g_assert_cmpmem (after, after_len, contents, len);
  }

  /* a directory in the way: fails, leaves no temporary */
  {
    g_autofree gchar *sub = g_build_filename (dir, "sub.puppet", NULL);

    g_assert_cmpint (g_mkdir (sub, 0755), ==, 0);
    g_assert_false (vp_puppet_save (one, sub, &error));
    g_assert_nonnull (error);
    g_clear_error (&error);
    g_assert_true (g_file_test (sub, G_FILE_TEST_IS_DIR));
    g_assert_cmpuint (count_dir_entries (dir), ==, 2);
    g_rmdir (sub);
  }

  /* through a symbolic link: the file it names is replaced, the link stays;
   * a link to a file not there yet creates it */
  {
    g_autofree gchar *link = g_build_filename (dir, "latest.puppet", NULL);
    g_autofree gchar *target = g_build_filename (dir, "v2.puppet", NULL);
    g_autofree gchar *got = NULL;
    gsize got_len;

    g_assert_cmpint (symlink ("v2.puppet", link), ==, 0);
    g_assert_true (vp_puppet_save (one, link, &error));
    g_assert_no_error (error);
    g_assert_true (vp_puppet_save (two, link, &error));
    g_assert_no_error (error);
    g_assert_true (g_file_test (link, G_FILE_TEST_IS_SYMLINK));
    g_assert_true (g_file_get_contents (target, &got, &got_len, NULL));
    g_assert_cmpmem (got, got_len, g_bytes_get_data (expected, NULL), g_bytes_get_size (expected));
    g_assert_cmpuint (count_dir_entries (dir), ==, 3);
    g_unlink (link);
    g_unlink (target);
  }

  /* a device is written to, never replaced by a regular file (as root a
   * rename over /dev/null would destroy it); a node of our own where we may
   * make one */
  {
    g_autofree gchar *node = g_build_filename (dir, "null", NULL);
    GStatBuf st;

    if (mknod (node, S_IFCHR | 0666, makedev (1, 3)) == 0) {
      g_assert_true (vp_puppet_save (one, node, &error));
      g_assert_no_error (error);
      g_assert_cmpint (g_lstat (node, &st), ==, 0);
      g_assert_true (S_ISCHR (st.st_mode));
      g_assert_cmpuint (count_dir_entries (dir), ==, 2);
      g_unlink (node);
    } else {
      g_test_message ("no device node check: mknod needs root here");
    }
  }
  /* a FIFO nobody reads: an error at once, not a wait; it stays a FIFO */
  {
    g_autofree gchar *fifo = g_build_filename (dir, "pipe", NULL);
    GStatBuf st;

    g_assert_cmpint (mkfifo (fifo, 0644), ==, 0);
    g_assert_false (vp_puppet_save (one, fifo, &error));
    g_assert_error (error, G_FILE_ERROR, G_FILE_ERROR_NXIO);
    g_clear_error (&error);
    g_assert_cmpint (g_lstat (fifo, &st), ==, 0);
    g_assert_true (S_ISFIFO (st.st_mode));
    g_unlink (fifo);
  }
  remove_tmpdir (dir);
}

static void
test_missing_and_empty (void)
{
  g_autofree gchar *dir = make_tmpdir ();
  g_autofree gchar *missing = g_build_filename (dir, "nope.puppet", NULL);
  g_autofree gchar *empty = g_build_filename (dir, "empty.puppet", NULL);
  g_autoptr (GError) error = NULL;
  VpPuppet *pp;

  pp = vp_puppet_load (missing, &error);
  g_assert_null (pp);
  g_assert_error (error, G_FILE_ERROR, G_FILE_ERROR_NOENT);
  g_assert_nonnull (strstr (error->message, "nope.puppet"));
  g_clear_error (&error);

  g_assert_true (g_file_set_contents (empty, "", 0, NULL));
  pp = vp_puppet_load (empty, &error);
  g_assert_null (pp);
  g_assert_error (error, VP_ERROR, VP_ERROR_TRUNCATED);
  g_assert_nonnull (strstr (error->message, "empty.puppet"));     /* path in the message */
  g_assert_nonnull (strstr (error->message, "empty"));
  g_clear_error (&error);
  remove_tmpdir (dir);
}

static void
test_truncated (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);
  g_autoptr (GBytes) file = vp_puppet_serialize (pp);
  gsize size = g_bytes_get_size (file);
  guint n_checked = 0;

  for (gsize cut = 0; cut < size; cut += cut < VP_PUPPET_HEADER_SIZE ? 1 : 1 + size / 300) {
    g_autoptr (GBytes) part = g_bytes_new_from_bytes (file, 0, cut);
    g_autoptr (GError) error = NULL;
    g_autoptr (VpPuppet) loaded = vp_puppet_load_bytes (part, &error);

    g_assert_null (loaded);
    g_assert_error (error, VP_ERROR, VP_ERROR_TRUNCATED);
    g_assert_true (g_str_has_prefix (error->message, "truncated"));
    n_checked++;
  }
  {
    g_autoptr (GBytes) part = g_bytes_new_from_bytes (file, 0, size - 1);
    g_autoptr (GError) error = NULL;
    g_autofree gchar *msg = g_strdup_printf ("truncated: header says %" G_GSIZE_FORMAT
        " payload bytes, file has %" G_GSIZE_FORMAT, size - VP_PUPPET_HEADER_SIZE,
        size - VP_PUPPET_HEADER_SIZE - 1);

    g_assert_null (vp_puppet_load_bytes (part, &error));
    g_assert_error (error, VP_ERROR, VP_ERROR_TRUNCATED);
    g_assert_cmpstr (error->message, ==, msg);
  }
  g_assert_cmpuint (n_checked, >, 300);
}

static GBytes *
patched (GBytes *file, gsize offset, guint8 xor_mask)
{
  gsize size;
  guint8 *d = g_bytes_unref_to_data (g_bytes_ref (file), &size);

  d[offset] ^= xor_mask;
  return g_bytes_new_take (d, size);
}

static void
test_corrupt (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autoptr (GBytes) file = vp_puppet_serialize (pp);
  gsize size = g_bytes_get_size (file);

  /* any flipped payload bit, or a flipped checksum byte */
  for (gsize off = VP_PUPPET_HEADER_SIZE; off < size; off += 1 + size / 97) {
    g_autoptr (GBytes) bad = patched (file, off, 1u << (off % 8));

    expect_load_error (NULL, bad, VP_ERROR_CORRUPT, "corrupt: checksum mismatch");
  }
  {
    g_autoptr (GBytes) bad = patched (file, size - 1, 0x80);
    g_autoptr (GBytes) bad_sum = patched (file, 24 + 31, 0x01);

    expect_load_error (NULL, bad, VP_ERROR_CORRUPT, "corrupt: checksum mismatch");
    expect_load_error (NULL, bad_sum, VP_ERROR_CORRUPT, "corrupt: checksum mismatch");
  }
  /* trailing bytes after the payload */
  {
    g_autoptr (GByteArray) longer = g_byte_array_new ();
    g_autoptr (GBytes) bad = NULL;

    g_byte_array_append (longer, g_bytes_get_data (file, NULL), size);
    g_byte_array_append (longer, (const guint8 *) "xx", 2);
    bad = g_byte_array_free_to_bytes (g_steal_pointer (&longer));
    expect_load_error (NULL, bad, VP_ERROR_CORRUPT, "trailing");
  }
}

static void
test_bad_magic_and_version (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autoptr (GBytes) file = vp_puppet_serialize (pp);
  gsize size = g_bytes_get_size (file);
  const guint8 *d = g_bytes_get_data (file, NULL);

  for (gsize off = 0; off < 8; off++) {
    g_autoptr (GBytes) bad = patched (file, off, 0x20);

    expect_load_error (NULL, bad, VP_ERROR_BAD_MAGIC, "not a voicepuppet file (bad magic)");
  }
  {
    g_autoptr (GBytes) text = g_bytes_new_static ("hello world\n", 12);
    g_autoptr (GBytes) short_text = g_bytes_new_static ("PK", 2);

    expect_load_error (NULL, text, VP_ERROR_BAD_MAGIC, "bad magic");
    expect_load_error (NULL, short_text, VP_ERROR_BAD_MAGIC, "bad magic");
  }
  /* version 2 (checksum is over the payload only, so the rest stays valid) */
  {
    g_autoptr (GBytes) v2 = wrap_raw (d + VP_PUPPET_HEADER_SIZE, size - VP_PUPPET_HEADER_SIZE, 2, 0);
    g_autoptr (GBytes) v0 = wrap_raw (d + VP_PUPPET_HEADER_SIZE, size - VP_PUPPET_HEADER_SIZE, 0, 0);
    g_autoptr (GBytes) flags = wrap_raw (d + VP_PUPPET_HEADER_SIZE, size - VP_PUPPET_HEADER_SIZE, 1, 4);
    g_autoptr (GBytes) v2_short = g_bytes_new_from_bytes (v2, 0, 12);

    expect_load_error (NULL, v2, VP_ERROR_VERSION,
        "written by a newer voicepuppet (format version 2, this build reads 1)");
    expect_load_error (NULL, v2_short, VP_ERROR_VERSION, "format version 2");
    expect_load_error (NULL, v0, VP_ERROR_VERSION, "format version 0");
    expect_load_error (NULL, flags, VP_ERROR_VERSION, "flags");
  }
}

static void
test_wrong_payload_type (void)
{
  /* well-formed files (right header and checksum) whose payload is something else */
  GVariant *others[] = {
    g_variant_new ("(ss)", "hello", "world"),
    g_variant_new_string ("just a string"),
    g_variant_new ("(iiii)", 30000, 1001, 3, 4),
    g_variant_new_array (G_VARIANT_TYPE ("{sv}"), NULL, 0),
  };

  for (gsize i = 0; i < G_N_ELEMENTS (others); i++) {
    g_autoptr (GVariant) v = g_variant_ref_sink (others[i]);
    g_autoptr (GBytes) file = wrap (v);
    g_autoptr (GError) error = NULL;
    g_autoptr (VpPuppet) pp = vp_puppet_load_bytes (file, &error);

    g_assert_null (pp);
    g_assert_nonnull (error);
    g_assert_true (g_error_matches (error, VP_ERROR, VP_ERROR_CORRUPT)
        || g_error_matches (error, VP_ERROR, VP_ERROR_INVALID_MODEL));
    g_assert_cmpuint (strlen (error->message), >, 10);
    g_test_message ("%s", error->message);
  }
  /* an empty payload, and random bytes */
  {
    g_autoptr (GBytes) empty = wrap_raw (NULL, 0, 1, 0);
    g_autoptr (GRand) r = g_rand_new_with_seed (7);
    guint8 junk[4096];
    g_autoptr (GBytes) file = NULL;
    g_autoptr (GError) error = NULL;

    expect_load_error (NULL, empty, VP_ERROR_CORRUPT, "payload");
    for (gsize k = 0; k < sizeof (junk); k++)
      junk[k] = (guint8) g_rand_int (r);
    file = wrap_raw (junk, sizeof (junk), 1, 0);
    g_assert_null (vp_puppet_load_bytes (file, &error));
    g_assert_true (g_error_matches (error, VP_ERROR, VP_ERROR_CORRUPT)
        || g_error_matches (error, VP_ERROR, VP_ERROR_INVALID_MODEL));
  }
}

/* ---- validation failures (edited in memory, serialised unvalidated, loaded) */

static void
test_invalid_hmm (void)
{
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].hmm->val[0] = 0.5;           /* row 0: 0.5 + 0.2 + 0.1 */
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face': transition row 0 sums to 0.8");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    pp->parts[1].hmm->pi[2] = 0.5;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'lower': the initial distribution");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
    VpHmm *hmm = pp->parts[0].hmm;

    hmm->col[hmm->row_ptr[3]] = 9;             /* successor outside the model */
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'face': transition row 3");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].hmm->val[4] = NAN;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'face': transition row 1");
  }
}

static void
test_invalid_gaussians (void)
{
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].face[3].mean[1] = NAN;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face', state 3: face mean entry 1 is not finite");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    pp->parts[1].face[3].cov[0] = -1.0;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'lower', state 3: face covariance is not positive definite");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);
    VpGaussian *g = &pp->parts[0].voice[5];

    g->cov[1] = g->cov[g->dim] = 5.0;          /* symmetric, but indefinite */
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'upper', state 5: voice covariance is not positive definite");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].face[0].cov[1] += 0.01;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face', state 0: face covariance is not symmetric");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].voice[7].cov[10] = INFINITY;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face', state 7: voice covariance entry (1, 2) is not finite");
  }
}

static void
test_invalid_dimensions (void)
{
  /* voice dims disagree with the Gaussians */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->voice_dims = 7;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face', state 0: voice Gaussian has dimension 8, expected 7");
  }
  /* std 0 */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->voice_std[2] = 0.0;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "voice: std entry 2 is 0");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->voice_mean[5] = NAN;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "voice: mean entry 5 is not finite");
  }
  /* overlapping parts */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    g_assert_cmpuint (pp->parts[1].points[16], ==, 16);
    pp->parts[1].points[16] = 17;              /* still ascending, but 17 is upper's */
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "parts 'upper' and 'lower' overlap: both move layout point 17");
  }
  /* points outside the layout, not ascending */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    pp->parts[1].points[36] = 68;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'lower': point 68 (entry 36) is outside the layout (68 points)");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    pp->parts[0].points[3] = 19;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'upper': points are not strictly ascending");
  }
  /* face Gaussian dimension vs n_pc + n_pose */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].n_pose = 4;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face', state 0: face Gaussian has dimension 10, expected 18");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].n_pose = 3;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'face': n_pose must be 0 or 4, not 3");
  }
  /* basis: not finite, not orthonormal, sd negative */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].basis[100] = NAN;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'face': basis entry 100 is not finite");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    for (guint i = 0; i < 136; i++)
      pp->parts[0].basis[136 + i] *= 1.01;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL,
        "part 'face': basis rows are not orthonormal (row 1 . row 1 = 1.0201");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->parts[0].basis_sd[1] = -0.1;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 'face': basis_sd entry 1");
  }
  /* framerate, layout */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->fps_n = 0;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "framerate 0/1001 is not positive");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->fps_d = -1;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "framerate 30000/-1 is not positive");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->point_ids[10] = 3;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "layout: point id 3 appears twice");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    pp->mean_face[77] = INFINITY;
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "layout: mean face entry 77 is not finite");
  }
  /* a part that lost its name, duplicate names */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    g_free (pp->parts[1].name);
    pp->parts[1].name = g_strdup ("");
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "part 1 has no name");
  }
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);

    g_free (pp->parts[1].name);
    pp->parts[1].name = g_strdup ("upper");
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "two parts are named 'upper'");
  }
  /* no parts at all */
  {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

    vp_puppet_alloc_parts (pp, 0);
    expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, "no parts");
  }
}

/* Sizes the in-memory struct cannot get wrong: edit the payload itself. */
static void
test_invalid_sizes (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autoptr (GBytes) file = vp_puppet_serialize (pp);
  g_autoptr (GVariant) payload = payload_of (file);
  const double *basis = pp->parts[0].basis;
  struct {
    gsize path[4];
    guint depth;
    GVariant *value;
    const char *message;
  } cases[] = {
    { { 2, 0, 4 }, 3, g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 679, sizeof (double)),
      "part 'face': basis has 679 values, expected n_pc x 2*n_points = 5 x 136 = 680" },
    { { 2, 0, 2 }, 3, g_variant_new_uint32 (6),
      "part 'face': basis has 680 values, expected n_pc x 2*n_points = 6 x 136 = 816" },
    { { 2, 0, 5 }, 3, g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 4, sizeof (double)),
      "part 'face': basis_sd has 4 values, expected n_pc = 5" },
    { { 2, 0, 6 }, 3, g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 0, sizeof (double)),
      "part 'face': the HMM has no states" },
    { { 2, 0, 6 }, 3, g_variant_new ("ad", NULL),
      "part 'face': the HMM has no states" },
    { { 2, 0, 7 }, 3, g_variant_new_fixed_array (G_VARIANT_TYPE_UINT32, pp->parts[0].hmm->row_ptr, 8,
          sizeof (guint32)),
      "part 'face': A has 8 row pointers, expected K + 1 = 9" },
    { { 2, 0, 8 }, 3, g_variant_new_fixed_array (G_VARIANT_TYPE_UINT32, pp->parts[0].hmm->col, 23,
          sizeof (guint32)),
      "part 'face': A has 23 column indices and 24 values, its row pointers say 24" },
    { { 2, 0, 10, 7 }, 3, NULL, "part 'face': 7 face Gaussians for 8 states" },
    { { 2, 0, 11, 2 }, 4, g_variant_new ("(@ad@ad)",
          g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 8, sizeof (double)),
          g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 63, sizeof (double))),
      "part 'face', state 2: voice Gaussian has a 8-entry mean and a 63-entry covariance" },
    { { 2, 0, 11, 2 }, 4, g_variant_new ("(@ad@ad)",
          g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 7, sizeof (double)),
          g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 49, sizeof (double))),
      "part 'face', state 2: voice Gaussian has dimension 7, expected 8" },
    { { 1, 2 }, 2, g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, basis, 135, sizeof (double)),
      "layout: mean face has 135 values, expected 2 x 68 points" },
    { { 3, 2 }, 2, g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, pp->voice_std, 7, sizeof (double)),
      "voice: std has 7 values, mean has 8" },
    { { 3, 1 }, 2, g_variant_new ("ad", NULL), "voice: std has 8 values, mean has 0" },
    { { 2, 0, 1 }, 3, g_variant_new ("au", NULL),
      "part 'face': basis has 680 values, expected n_pc x 2*n_points = 5 x 0 = 0" },
  };

  for (gsize c = 0; c < G_N_ELEMENTS (cases); c++) {
    g_autoptr (GVariant) edited = NULL;
    g_autoptr (GBytes) bad = NULL;

    if (cases[c].value == NULL) {
      /* drop the last face Gaussian: rebuild the array without it */
      g_autoptr (GVariant) part = NULL, face = NULL;
      GVariant *kept[8];
      gsize n;

      g_autoptr (GVariant) parts = g_variant_get_child_value (payload, 2);

      part = g_variant_get_child_value (parts, 0);
      face = g_variant_get_child_value (part, 10);
      n = g_variant_n_children (face);
      g_assert_cmpuint (n, ==, 8);
      for (gsize j = 0; j < 7; j++)
        kept[j] = g_variant_get_child_value (face, j);
      cases[c].value = g_variant_new_array (NULL, kept, 7);
      for (gsize j = 0; j < 7; j++)
        g_variant_unref (kept[j]);
    }
    edited = replace_at (payload, cases[c].path, cases[c].depth, cases[c].value);
    g_assert_true (g_variant_is_of_type (edited, G_VARIANT_TYPE (VP_PUPPET_PAYLOAD_TYPE)));
    bad = wrap (edited);
    expect_load_error (NULL, bad, VP_ERROR_INVALID_MODEL, cases[c].message);
  }

  /* and the unedited payload, re-wrapped, is the original file */
  {
    g_autoptr (GBytes) same = wrap (payload);

    g_assert_true (g_bytes_equal (same, file));
  }
}

/* Deterministic mutations with a recomputed checksum: never a crash, an
 * error exactly when NULL. (Real fuzzing lives in tests/fuzz.) */
static void
test_mutations (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (2);
  g_autoptr (GBytes) file = vp_puppet_serialize (pp);
  gsize size = g_bytes_get_size (file), plen = size - VP_PUPPET_HEADER_SIZE;
  const guint8 *orig = (const guint8 *) g_bytes_get_data (file, NULL) + VP_PUPPET_HEADER_SIZE;
  g_autoptr (GRand) r = g_rand_new_with_seed (1999);
  g_autofree guint8 *buf = g_malloc (plen);
  guint n_loaded = 0, n = g_test_thorough () ? 20000 : 1500;

  for (guint it = 0; it < n; it++) {
    g_autoptr (GBytes) bad = NULL;
    g_autoptr (GError) error = NULL;
    g_autoptr (VpPuppet) loaded = NULL;
    gsize len = plen;
    guint kind = g_rand_int_range (r, 0, 4);

    memcpy (buf, orig, plen);
    if (kind == 0) {                            /* flip a bit */
      gsize off = g_rand_int_range (r, 0, (gint32) plen);

      buf[off] ^= 1u << g_rand_int_range (r, 0, 8);
    } else if (kind == 1) {                     /* random byte near the end (framing offsets) */
      gsize off = plen - 1 - g_rand_int_range (r, 0, (gint32) MIN (plen, 256));

      buf[off] = (guint8) g_rand_int (r);
    } else if (kind == 2) {                     /* cut the payload (with a consistent header) */
      len = g_rand_int_range (r, 0, (gint32) plen);
    } else {                                    /* a few random bytes */
      for (guint k = 0; k < 4; k++)
        buf[g_rand_int_range (r, 0, (gint32) plen)] = (guint8) g_rand_int (r);
    }
    bad = wrap_raw (buf, len, 1, 0);
    loaded = vp_puppet_load_bytes (bad, &error);
    g_assert_true ((loaded == NULL) == (error != NULL));
    if (loaded != NULL) {
      g_autoptr (GBytes) again = vp_puppet_serialize (loaded);

      g_assert_true (g_bytes_equal (again, bad));    /* a valid mutant round-trips too */
      n_loaded++;
    } else {
      g_assert_true (error->domain == VP_ERROR);
      g_assert_true (error->code == VP_ERROR_CORRUPT || error->code == VP_ERROR_INVALID_MODEL);
    }
  }
  g_test_message ("%u of %u mutants loaded", n_loaded, n);
}

/* The struct helpers on their own. */
static void
test_struct (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new ();
  g_autoptr (GError) error = NULL;

  g_assert_cmpuint (pp->version, ==, VP_PUPPET_VERSION);
  g_assert_cmpuint (vp_puppet_total_states (pp), ==, 0);
  g_assert_false (vp_puppet_validate (pp, &error));
  g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_MODEL);
  g_clear_error (&error);
  /* an empty puppet serialises (and is rejected on load) */
  expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, NULL);

  vp_puppet_alloc_parts (pp, 3);
  vp_puppet_part_init (&pp->parts[0], "a", 4, 2, 4, 3, 5);
  vp_puppet_part_init (&pp->parts[1], "b", 2, 1, 0, 7, 5);
  g_assert_cmpuint (vp_puppet_part_dim (&pp->parts[0]), ==, 6);
  g_assert_cmpuint (pp->parts[0].face[2].dim, ==, 12);
  g_assert_cmpuint (pp->parts[0].voice[2].dim, ==, 5);
  g_assert_null (pp->parts[0].hmm);
  g_assert_cmpuint (vp_puppet_total_states (pp), ==, 10);
  g_assert_cmpuint (vp_puppet_part_state_offset (pp, 1), ==, 3);
  g_assert_cmpuint (vp_puppet_part_state_offset (pp, 2), ==, 10);
  /* serialising a half-built puppet does not crash; loading it fails */
  expect_load_error (pp, NULL, VP_ERROR_INVALID_MODEL, NULL);
  vp_puppet_part_clear (&pp->parts[1]);
  g_assert_null (pp->parts[1].name);
  vp_puppet_free (NULL);
}

/* ---- the voice network (voice config "network-*") ---- */

static double
net_randn (GRand *r)
{
  double u = g_rand_double (r), v = g_rand_double (r);

  return sqrt (-2.0 * log (1.0 - u)) * cos (2.0 * G_PI * v);
}

typedef struct {
  guint  V, H, G, n_off;
  gint32 off[8];
  double *w1, *b1, *w2, *b2, *om, *os, *res;
} Net;

static void
net_free (Net *n)
{
  g_free (n->w1);
  g_free (n->b1);
  g_free (n->w2);
  g_free (n->b2);
  g_free (n->om);
  g_free (n->os);
  g_free (n->res);
}

/* A random network of H units over offsets off[] into pp's voice config
 * (its input z-score: the puppet's plain voice_mean/std). */
static void
net_attach (VpPuppet *pp, Net *n, GRand *r, guint H, const gint32 *off, guint n_off)
{
  guint Din;

  n->V = pp->voice_dims;
  n->H = H;
  n->G = 0;
  for (guint p = 0; p < pp->n_parts; p++)
    n->G += vp_puppet_part_dim (&pp->parts[p]);
  n->n_off = n_off;
  memcpy (n->off, off, sizeof (gint32) * n_off);
  Din = n_off * n->V;
  n->w1 = g_new (double, (gsize) H * Din);
  n->b1 = g_new (double, H);
  n->w2 = g_new (double, (gsize) n->G * H);
  n->b2 = g_new (double, n->G);
  n->om = g_new (double, n->G);
  n->os = g_new (double, n->G);
  n->res = g_new (double, n->G);
  for (gsize i = 0; i < (gsize) H * Din; i++)
    n->w1[i] = net_randn (r) / sqrt (Din);
  for (guint i = 0; i < H; i++)
    n->b1[i] = 0.1 * net_randn (r);
  for (gsize i = 0; i < (gsize) n->G * H; i++)
    n->w2[i] = net_randn (r) / sqrt (H);
  for (guint a = 0; a < n->G; a++) {
    n->b2[a] = 0.1 * net_randn (r);
    n->om[a] = 0.01 * net_randn (r);
    n->os[a] = 0.05 + g_rand_double (r) * 0.1;
    n->res[a] = 0.001 + 0.01 * g_rand_double (r);
  }
  vp_puppet_set_network (pp, &(VpPuppetNetwork) {
      .n_offsets = n_off, .offsets = n->off, .in_dims = n->V, .in_mean = pp->voice_mean,
      .in_std = pp->voice_std, .hidden = H, .outputs = n->G, .w1 = n->w1, .b1 = n->b1,
      .w2 = n->w2, .b2 = n->b2, .out_mean = n->om, .out_scale = n->os, .residual = n->res,
      .weight = 8.0 });
}

/* The network's output for frame t of an utterance f (T × V), in double. */
static void
net_reference (const VpPuppet *pp, const Net *n, const float *f, guint T, guint t, double *out)
{
  guint V = n->V, Din = n->n_off * V;
  g_autofree double *x = g_new (double, Din), *h = g_new (double, n->H);

  for (guint k = 0; k < n->n_off; k++) {
    gint64 tt = CLAMP ((gint64) t + n->off[k], 0, (gint64) T - 1);

    for (guint i = 0; i < V; i++)
      x[k * V + i] = (f[tt * V + i] - pp->voice_mean[i]) / pp->voice_std[i];
  }
  for (guint j = 0; j < n->H; j++) {
    double a = n->b1[j];

    for (guint i = 0; i < Din; i++)
      a += n->w1[(gsize) j * Din + i] * x[i];
    h[j] = a > 0 ? a : 0;
  }
  for (guint a = 0; a < n->G; a++) {
    double y = n->b2[a];

    for (guint j = 0; j < n->H; j++)
      y += n->w2[(gsize) a * n->H + j] * h[j];
    out[a] = n->om[a] + n->os[a] * y;
  }
}

/* Runs an analyzer over utterances (lengths lens[], frames back to back in
 * f), returns the states (T × n_parts) and guides (T × G). */
static void
net_run (const VpPuppet *pp, guint lag, gboolean network, const float *f, const guint *lens,
         guint n_utt, guint32 *states, float *guide)
{
  VpAnalyzer *an = vp_analyzer_new_full (pp, lag, FALSE, 0, network);
  guint V = vp_analyzer_input_dims (an), G = vp_analyzer_guide_dims (an), n = 0, off = 0;

  for (guint u = 0; u < n_utt; u++) {
    for (guint t = 0; t < lens[u]; t++) {
      vp_analyzer_push (an, f + (gsize) (off + t) * V);
      while (vp_analyzer_pop_guided (an, states + (gsize) n * pp->n_parts,
              NULL, guide != NULL ? guide + (gsize) n * G : NULL))
        n++;
    }
    vp_analyzer_finish (an);
    while (vp_analyzer_pop_guided (an, states + (gsize) n * pp->n_parts, NULL,
            guide != NULL ? guide + (gsize) n * G : NULL))
      n++;
    off += lens[u];
  }
  g_assert_cmpuint (n, ==, off);
  vp_analyzer_free (an);
}

static void
test_network_analyzer (void)
{
  static const gint32 offs[5] = { -3, -1, 0, 2, 4 };
  g_autoptr (GRand) r = g_rand_new_with_seed (77);

  for (guint parts = 1; parts <= 2; parts++) {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (parts);
    const guint lens[3] = { 37, 3, 90 }, T = 130;
    guint V = pp->voice_dims, G;
    Net n;
    g_autofree float *f = g_new (float, (gsize) T * V);
    g_autofree guint32 *s0 = g_new (guint32, (gsize) T * parts), *s1 = g_new (guint32, (gsize) T * parts);
    g_autofree guint32 *s2 = g_new (guint32, (gsize) T * parts);
    g_autofree float *g1 = NULL, *g2 = NULL;
    g_autofree double *ref = NULL, *prec = NULL;
    double worst = 0;

    for (gsize i = 0; i < (gsize) T * V; i++)
      f[i] = (float) (pp->voice_mean[i % V] + pp->voice_std[i % V] * net_randn (r));
    net_run (pp, VP_DECODER_WHOLE, TRUE, f, lens, 3, s0, NULL);   /* no network yet */
    net_attach (pp, &n, r, 7, offs, 5);
    g_assert_true (vp_puppet_validate (pp, NULL));
    {
      VpAnalyzer *an = vp_analyzer_new (pp, VP_DECODER_WHOLE, FALSE, 0);

      G = vp_analyzer_guide_dims (an);
      g_assert_cmpuint (G, ==, n.G);
      g_assert_cmpuint (vp_analyzer_context_lookahead (an), ==, 4);
      vp_analyzer_free (an);
    }
    g1 = g_new (float, (gsize) T * G);
    g2 = g_new (float, (gsize) T * G);
    ref = g_new (double, G);
    net_run (pp, VP_DECODER_WHOLE, TRUE, f, lens, 3, s1, g1);
    net_run (pp, 5, TRUE, f, lens, 3, s2, g2);
    /* the network delays the decisions, it does not change them */
    g_assert_cmpmem (s0, T * parts * sizeof (guint32), s1, T * parts * sizeof (guint32));
    for (guint u = 0, base = 0; u < 3; base += lens[u], u++)
      for (guint t = 0; t < lens[u]; t++) {
        net_reference (pp, &n, f + (gsize) base * V, lens[u], t, ref);
        for (guint a = 0; a < G; a++) {
          double e1 = fabs (g1[(gsize) (base + t) * G + a] - ref[a]) / (1 + fabs (ref[a]));
          double e2 = fabs (g2[(gsize) (base + t) * G + a] - ref[a]) / (1 + fabs (ref[a]));

          worst = MAX (worst, MAX (e1, e2));
        }
      }
    g_test_message ("%u part(s): analyzer guide vs the network in double: worst %.3g", parts, worst);
    g_assert_cmpfloat (worst, <, 1e-5);
    /* the guide's precision: weight / residual */
    prec = g_new (double, G);
    g_assert_cmpfloat (vp_puppet_guide_weight (pp), ==, 8.0);
    g_assert_true (vp_puppet_guide_precision (pp, -1, prec));
    for (guint a = 0; a < G; a++)
      g_assert_cmpfloat_with_epsilon (prec[a], 8.0 / n.res[a], 1e-9 * prec[a]);
    g_assert_true (vp_puppet_guide_precision (pp, 2.0, prec));
    g_assert_cmpfloat_with_epsilon (prec[0], 2.0 / n.res[0], 1e-9 * prec[0]);
    /* network = FALSE: no guide, no extra look-ahead */
    {
      VpAnalyzer *an = vp_analyzer_new_full (pp, VP_DECODER_WHOLE, FALSE, 0, FALSE);

      g_assert_cmpuint (vp_analyzer_guide_dims (an), ==, 0);
      g_assert_cmpuint (vp_analyzer_context_lookahead (an), ==, 0);
      vp_analyzer_free (an);
    }
    /* it survives the file */
    {
      g_autoptr (GBytes) b = vp_puppet_serialize (pp);
      g_autoptr (VpPuppet) back = vp_puppet_load_bytes (b, NULL);
      g_autofree float *g3 = g_new (float, (gsize) T * G);

      g_assert_nonnull (back);
      net_run (back, VP_DECODER_WHOLE, TRUE, f, lens, 3, s2, g3);
      g_assert_cmpmem (g1, T * G * sizeof (float), g3, T * G * sizeof (float));
    }
    net_free (&n);
    /* inconsistent keys leave the puppet without a network (never a crash) */
    for (guint bad = 0; bad < 6; bad++) {
      g_autoptr (VpPuppet) q = vp_puppet_new_builtin (parts);
      GVariantDict d;
      VpAnalyzer *an;
      double wrong[3] = { 1, 2, 3 };

      net_attach (q, &n, r, 7, offs, 5);
      g_variant_dict_init (&d, q->voice_config);
      if (bad == 0)   /* w1 of the wrong size */
        g_variant_dict_insert_value (&d, "network-w1",
            g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, wrong, 3, sizeof (double)));
      else if (bad == 1)   /* an input z-score that is not the voice's */
        g_variant_dict_insert_value (&d, "network-mean",
            g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, wrong, 1, sizeof (double)));
      else if (bad == 2)   /* outputs that are not the face's coefficients */
        g_variant_dict_insert_value (&d, "network-b2",
            g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, wrong, 3, sizeof (double)));
      else if (bad == 3)   /* no residual: no precision for the guide */
        g_variant_dict_remove (&d, "network-residual");
      else if (bad == 4) {   /* a residual so small that weight / residual overflows */
        g_autofree double *tiny = g_new (double, n.G);

        for (guint a = 0; a < n.G; a++)
          tiny[a] = 1e-320;
        g_variant_dict_insert_value (&d, "network-residual",
            g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, tiny, n.G, sizeof (double)));
      } else   /* a negative weight */
        g_variant_dict_insert (&d, "network-weight", "d", -1.0);
      g_variant_unref (q->voice_config);
      q->voice_config = g_variant_ref_sink (g_variant_dict_end (&d));
      an = vp_analyzer_new (q, VP_DECODER_WHOLE, FALSE, 0);
      g_assert_cmpuint (vp_analyzer_guide_dims (an), ==, 0);
      if (bad == 3 || bad == 4) {   /* and no guide precision either */
        g_autofree double *pr = g_new (double, n.G);

        g_assert_false (vp_puppet_guide_precision (q, -1, pr));
      } else if (bad == 5) {   /* a negative weight reads as 0: a guide that is off */
        g_autofree double *pr = g_new (double, n.G);

        g_assert_cmpfloat (vp_puppet_guide_weight (q), ==, 0.0);
        g_assert_true (vp_puppet_guide_precision (q, -1, pr));
        for (guint a = 0; a < n.G; a++)
          g_assert_cmpfloat (pr[a], ==, 0.0);
      }
      vp_analyzer_free (an);
      net_free (&n);
    }
  }
}

/* Visits every state path of T frames of pp's parts (global states, as
 * vp_analyzer_pop gives them) and sums P(path | X) and −P ln P. */
static void
paths_enumerate (VpAnalyzer *an, const VpPuppet *pp, guint T, double *mass, double *entropy,
    double *best)
{
  guint P = pp->n_parts, M = 1;
  g_autofree guint *digit = g_new0 (guint, T);
  g_autofree guint32 *path = g_new (guint32, (gsize) T * P);
  guint64 n = 1;

  for (guint p = 0; p < P; p++)
    M *= pp->parts[p].hmm->n_states;
  for (guint t = 0; t < T; t++)
    n *= M;
  *mass = *entropy = 0;
  *best = -INFINITY;
  for (guint64 i = 0; i < n; i++) {
    double lp;

    for (guint t = 0; t < T; t++) {   /* digit t → one state per part */
      guint rest = digit[t], off = 0;

      for (guint p = 0; p < P; p++) {
        guint K = pp->parts[p].hmm->n_states;

        path[(gsize) t * P + p] = off + rest % K;
        rest /= K;
        off += K;
      }
    }
    lp = vp_analyzer_path_logprob (an, path, T);
    g_assert_false (isnan (lp));
    if (lp > -INFINITY) {
      *mass += exp (lp);
      *entropy -= exp (lp) * lp;
    }
    *best = MAX (*best, lp);
    for (guint t = 0; t < T && ++digit[t] == M; t++)
      digit[t] = 0;
  }
}

/* vp_analyzer_path_logprob is a distribution over paths: it sums to 1 over
 * all of them, its entropy is the decoder's path entropy, the Viterbi path
 * is its mode, and a fixed-lag analyzer scores paths the same. */
static void
test_path_logprob (void)
{
  g_autoptr (GRand) r = g_rand_new_with_seed (5);

  for (guint parts = 1; parts <= 2; parts++) {
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (parts);
    const guint lens[2] = { parts == 1 ? 5 : 3, parts == 1 ? 4 : 2 };
    guint V = pp->voice_dims;
    VpAnalyzer *an = vp_analyzer_new (pp, VP_DECODER_WHOLE, TRUE, 0);
    VpAnalyzer *lag = vp_analyzer_new (pp, 2, FALSE, 0);

    /* soft emissions, so that many paths carry mass */
    vp_analyzer_set_emission_scale (an, 0.05);
    vp_analyzer_set_emission_scale (lag, 0.05);
    {
      guint32 one[2] = { 0, 8 };

      g_assert_true (isnan (vp_analyzer_path_logprob (an, one, 1)));   /* nothing kept */
    }
    vp_analyzer_keep_emissions (an);
    vp_analyzer_keep_emissions (lag);
    for (guint u = 0; u < 2; u++) {
      guint T = lens[u], n = 0, nl = 0;
      g_autofree float *f = g_new (float, (gsize) T * V);
      g_autofree guint32 *vit = g_new (guint32, (gsize) T * parts);
      g_autofree guint32 *vl = g_new (guint32, (gsize) T * parts);
      double mass, entropy, best, lp;
      VpFbStats st;
      guint nf;

      for (gsize i = 0; i < (gsize) T * V; i++)
        f[i] = (float) (pp->voice_mean[i % V] + pp->voice_std[i % V] * net_randn (r));
      for (guint t = 0; t < T; t++) {
        vp_analyzer_push (an, f + (gsize) t * V);
        vp_analyzer_push (lag, f + (gsize) t * V);
        while (vp_analyzer_pop (lag, vl + (gsize) nl * parts, NULL))
          nl++;
      }
      g_assert_true (isnan (vp_analyzer_path_logprob (lag, vl, T)));   /* not finished yet */
      vp_analyzer_finish (an);
      vp_analyzer_finish (lag);
      while (vp_analyzer_pop (an, vit + (gsize) n * parts, NULL))
        n++;
      while (vp_analyzer_pop (lag, vl + (gsize) nl * parts, NULL))
        nl++;
      g_assert_cmpuint (n, ==, T);
      g_assert_cmpuint (nl, ==, T);
      g_assert_true (vp_analyzer_get_stats (an, &nf, &st));
      paths_enumerate (an, pp, T, &mass, &entropy, &best);
      g_assert_cmpfloat_with_epsilon (mass, 1.0, 1e-9);
      g_assert_cmpfloat_with_epsilon (entropy, st.path_entropy, 1e-8);
      g_assert_cmpfloat (st.path_entropy, >, 0.5);   /* the test is not about one path */
      lp = vp_analyzer_path_logprob (an, vit, T);
      g_assert_cmpfloat_with_epsilon (lp, best, 1e-9);
      /* the filtered ln P(X) of a fixed lag is ln P(X) */
      g_assert_cmpfloat_with_epsilon (vp_analyzer_path_logprob (lag, vit, T), lp, 1e-9);
      g_assert_true (isnan (vp_analyzer_path_logprob (an, vit, T - 1)));
      vit[0] = vp_puppet_total_states (pp);   /* out of range */
      g_assert_true (isnan (vp_analyzer_path_logprob (an, vit, T)));
    }
    vp_analyzer_free (an);
    vp_analyzer_free (lag);
  }
  /* a long utterance through the voice network's ring and several 64-frame
   * batches: whole and fixed-lag analyzers score paths alike, and no
   * one-frame change of the Viterbi path scores higher */
  {
    static const gint32 offs[3] = { -2, 0, 3 };
    g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
    const guint T = 150;
    guint V = pp->voice_dims, K, n = 0, nl = 0, better = 0, tried = 0;
    g_autofree float *f = g_new (float, (gsize) T * V);
    g_autofree guint32 *vit = g_new (guint32, T), *vl = g_new (guint32, T);
    VpAnalyzer *an, *lag;
    Net net;
    double lp;

    net_attach (pp, &net, r, 5, offs, 3);
    g_assert_true (vp_puppet_validate (pp, NULL));
    K = vp_puppet_total_states (pp);
    an = vp_analyzer_new (pp, VP_DECODER_WHOLE, FALSE, 0);
    lag = vp_analyzer_new (pp, 4, FALSE, 0);
    g_assert_cmpuint (vp_analyzer_guide_dims (an), >, 0);
    vp_analyzer_set_emission_scale (an, 0.2);
    vp_analyzer_set_emission_scale (lag, 0.2);
    vp_analyzer_keep_emissions (an);
    vp_analyzer_keep_emissions (lag);
    for (gsize i = 0; i < (gsize) T * V; i++)
      f[i] = (float) (pp->voice_mean[i % V] + pp->voice_std[i % V] * net_randn (r));
    for (guint t = 0; t < T; t++) {
      vp_analyzer_push (an, f + (gsize) t * V);
      vp_analyzer_push (lag, f + (gsize) t * V);
      while (vp_analyzer_pop (lag, vl + nl, NULL))
        nl++;
    }
    vp_analyzer_finish (an);
    vp_analyzer_finish (lag);
    while (vp_analyzer_pop (an, vit + n, NULL))
      n++;
    while (vp_analyzer_pop (lag, vl + nl, NULL))
      nl++;
    g_assert_cmpuint (n, ==, T);
    g_assert_cmpuint (nl, ==, T);
    lp = vp_analyzer_path_logprob (an, vit, T);
    g_assert_true (isfinite (lp) && lp <= 0);
    g_assert_cmpfloat (fabs (vp_analyzer_path_logprob (lag, vit, T) - lp), <, 1e-8 * MAX (1, fabs (lp)));
    for (guint t = 0; t < T; t += 3)
      for (guint s = 0; s < K; s++) {
        guint32 keep = vit[t];
        double l2;

        vit[t] = s;
        l2 = vp_analyzer_path_logprob (an, vit, T);
        vit[t] = keep;
        if (s == keep || !isfinite (l2))
          continue;
        tried++;
        better += l2 > lp + 1e-9;
      }
    g_assert_cmpuint (tried, >=, 20);
    g_assert_cmpuint (better, ==, 0);
    vp_analyzer_free (an);
    vp_analyzer_free (lag);
    net_free (&net);
  }
}

/* The synthesizer follows the guide: with weight → ∞ its output is the
 * guide's face, with no guide it is the states' own; frames pushed without a
 * target while the guide is on are an error. */
static void
test_network_synthesizer (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  VpSynthesizerConfig cfg = { 30000, 1001, 30000, 1001, VP_DECODER_WHOLE, FALSE, 1.0 };
  const guint T = 40;
  guint G, K = vp_puppet_total_states (pp);
  g_autoptr (GError) error = NULL;
  g_autofree float *out_s = NULL, *out_g = NULL, *tg = NULL, *pts_t = NULL;
  g_autofree double *prec = NULL;
  VpSynthFrame fr;
  VpSynthesizer *sy;
  double d_states = 0, d_guided = 0;

  out_s = g_new (float, (gsize) T * 2 * pp->n_points);
  out_g = g_new (float, (gsize) T * 2 * pp->n_points);
  pts_t = g_new (float, (gsize) T * 2 * pp->n_points);
  for (guint pass = 0; pass < 2; pass++) {
    guint n = 0;

    sy = vp_synthesizer_new (pp, &cfg, &error);
    g_assert_no_error (error);
    G = vp_synthesizer_guide_dims (sy);
    g_assert_cmpuint (G, ==, vp_puppet_part_dim (&pp->parts[0]));
    if (tg == NULL) {
      tg = g_new (float, (gsize) T * G);
      for (guint t = 0; t < T; t++)
        for (guint a = 0; a < G; a++)
          tg[t * G + a] = (float) (pp->parts[0].basis_sd[MIN (a, pp->parts[0].n_pc - 1)]
              * sin (0.3 * t + a));
    }
    prec = g_renew (double, prec, G);
    for (guint a = 0; a < G; a++)
      prec[a] = pass == 1 ? 1e12 : 0.0;
    vp_synthesizer_set_guide (sy, prec);
    g_assert_cmpint (vp_synthesizer_has_guide (sy), ==, pass == 1);
    for (guint t = 0; t < T; t++) {
      guint32 st = t * K / T;

      g_assert_true (vp_synthesizer_push_guided (sy, &st, NULL, tg + t * G, &error));
    }
    if (pass == 1) {   /* a frame without its target */
      guint32 st = 0;

      g_assert_false (vp_synthesizer_push_guided (sy, &st, NULL, NULL, &error));
      g_assert_error (error, VP_ERROR, VP_ERROR_INVALID_ARG);
      g_clear_error (&error);
    }
    g_assert_true (vp_synthesizer_finish (sy, &error));
    while (vp_synthesizer_pop (sy, &fr, (pass ? out_g : out_s) + (gsize) n * 2 * pp->n_points))
      n++;
    g_assert_cmpuint (n, ==, T);
    vp_synthesizer_free (sy);
  }
  for (guint t = 0; t < T; t++) {
    double c[64];
    const double *cc[1] = { c };

    for (guint a = 0; a < G; a++)
      c[a] = tg[t * G + a];
    vp_puppet_points (pp, cc, 1.0, pts_t + (gsize) t * 2 * pp->n_points);
  }
  for (gsize i = 0; i < (gsize) T * 2 * pp->n_points; i++) {
    d_states = MAX (d_states, fabs (out_s[i] - pts_t[i]));
    d_guided = MAX (d_guided, fabs (out_g[i] - pts_t[i]));
  }
  g_test_message ("guide at 1e12: %.3g from the target (states alone: %.3g)", d_guided, d_states);
  g_assert_cmpfloat (d_guided, <, 1e-5);
  g_assert_cmpfloat (d_states, >, 100 * d_guided);
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/puppet/struct", test_struct);
  g_test_add_func ("/puppet/builtin/one-part", test_builtin_one_part);
  g_test_add_func ("/puppet/builtin/two-parts", test_builtin_two_parts);
  g_test_add_func ("/puppet/builtin/deterministic", test_builtin_deterministic);
  g_test_add_func ("/puppet/builtin/bad-n-parts", test_builtin_bad_parts);
  g_test_add_func ("/puppet/builtin/modes", test_builtin_modes);
  g_test_add_func ("/puppet/builtin/voice-separable", test_builtin_voice_separable);
  g_test_add_func ("/puppet/points", test_points);
  g_test_add_func ("/puppet/file/header", test_header_layout);
  g_test_add_func ("/puppet/file/roundtrip", test_roundtrip);
  g_test_add_func ("/puppet/file/save-load", test_save_load);
  g_test_add_func ("/puppet/file/missing-empty", test_missing_and_empty);
  g_test_add_func ("/puppet/file/truncated", test_truncated);
  g_test_add_func ("/puppet/file/corrupt", test_corrupt);
  g_test_add_func ("/puppet/file/magic-version", test_bad_magic_and_version);
  g_test_add_func ("/puppet/file/wrong-type", test_wrong_payload_type);
  g_test_add_func ("/puppet/file/mutations", test_mutations);
  g_test_add_func ("/puppet/invalid/hmm", test_invalid_hmm);
  g_test_add_func ("/puppet/invalid/gaussians", test_invalid_gaussians);
  g_test_add_func ("/puppet/invalid/dimensions", test_invalid_dimensions);
  g_test_add_func ("/puppet/invalid/sizes", test_invalid_sizes);
  g_test_add_func ("/puppet/network/analyzer", test_network_analyzer);
  g_test_add_func ("/puppet/network/synthesizer", test_network_synthesizer);
  g_test_add_func ("/puppet/analyzer/path-logprob", test_path_logprob);
  return g_test_run ();
}
