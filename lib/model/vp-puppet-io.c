/* voicepuppet — the puppet file: header + SHA-256 + GVariant payload
 * (docs/model-format.md). Loading never trusts the input: header, length,
 * checksum, GVariant type and normal form, array sizes, then full
 * validation. */
#define _DEFAULT_SOURCE 1  /* realpath */
#include "vp-puppet.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <glib/gstdio.h>

#include "core/vp-error.h"
#include "core/vp-file.h"

#define OFF_VERSION 8
#define OFF_FLAGS 12
#define OFF_LENGTH 16
#define OFF_SHA256 24
#define SHA256_LEN 32

G_STATIC_ASSERT (OFF_SHA256 + SHA256_LEN == VP_PUPPET_HEADER_SIZE);
G_STATIC_ASSERT (sizeof (VP_PUPPET_MAGIC) == 8);

/* Indices of the payload's top-level and part tuples. */
enum { TOP_FRAMERATE, TOP_LAYOUT, TOP_PARTS, TOP_VOICE, TOP_METADATA, TOP_N };
enum {
  PART_NAME, PART_POINTS, PART_N_PC, PART_N_POSE, PART_BASIS, PART_BASIS_SD, PART_PI,
  PART_ROW_PTR, PART_COL, PART_VAL, PART_FACE, PART_VOICE, PART_N
};

/* ---- serialise --------------------------------------------------------- */

static GVariant *
new_ad (const double *x, gsize n)
{
  static const double none = 0.0;

  return g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, n > 0 && x != NULL ? x : &none,
      x != NULL ? n : 0, sizeof (double));
}

static GVariant *
new_au (const guint *x, gsize n)
{
  static const guint32 none = 0;

  G_STATIC_ASSERT (sizeof (guint) == sizeof (guint32));
  return g_variant_new_fixed_array (G_VARIANT_TYPE_UINT32, n > 0 && x != NULL ? x : &none,
      x != NULL ? n : 0, sizeof (guint32));
}

/* GVariant strings must be UTF-8: invalid bytes become U+FFFD. */
static GVariant *
new_string (const char *s)
{
  g_autofree gchar *valid = NULL;

  if (s == NULL)
    s = "";
  if (!g_utf8_validate (s, -1, NULL))
    s = valid = g_utf8_make_valid (s, -1);
  return g_variant_new_string (s);
}

/* Returned for a container constructor, which sinks a floating value and
 * adds a reference to a non-floating one. */
static GVariant *
new_vardict (GVariant *v)
{
  if (v != NULL && g_variant_is_of_type (v, G_VARIANT_TYPE_VARDICT))
    return v;
  return g_variant_new_array (G_VARIANT_TYPE ("{sv}"), NULL, 0);
}

static GVariant *
new_gaussians (const VpGaussian *g, guint n)
{
  GVariantBuilder b;

  g_variant_builder_init (&b, G_VARIANT_TYPE ("a(adad)"));
  for (guint j = 0; g != NULL && j < n; j++)
    g_variant_builder_add_value (&b, g_variant_new ("(@ad@ad)", new_ad (g[j].mean, g[j].dim),
        new_ad (g[j].cov, (gsize) g[j].dim * g[j].dim)));
  return g_variant_builder_end (&b);
}

static GVariant *
new_part (const VpPuppetPart *part)
{
  const VpHmm *hmm = part->hmm;
  guint k = hmm != NULL ? hmm->n_states : 0;
  guint nnz = hmm != NULL ? vp_hmm_nnz (hmm) : 0;
  static const guint zero = 0;
  GVariant *fields[PART_N];

  fields[PART_NAME] = new_string (part->name);
  fields[PART_POINTS] = new_au (part->points, part->n_points);
  fields[PART_N_PC] = g_variant_new_uint32 (part->n_pc);
  fields[PART_N_POSE] = g_variant_new_uint32 (part->n_pose);
  fields[PART_BASIS] = new_ad (part->basis, (gsize) part->n_pc * 2 * part->n_points);
  fields[PART_BASIS_SD] = new_ad (part->basis_sd, part->n_pc);
  fields[PART_PI] = new_ad (hmm != NULL ? hmm->pi : NULL, k);
  fields[PART_ROW_PTR] = new_au (hmm != NULL ? hmm->row_ptr : &zero, k + 1);
  fields[PART_COL] = new_au (hmm != NULL ? hmm->col : NULL, nnz);
  fields[PART_VAL] = new_ad (hmm != NULL ? hmm->val : NULL, nnz);
  fields[PART_FACE] = new_gaussians (part->face, part->n_states);
  fields[PART_VOICE] = new_gaussians (part->voice, part->n_states);
  return g_variant_new_tuple (fields, PART_N);
}

static GVariant *
puppet_to_variant (const VpPuppet *pp)
{
  GVariantBuilder parts;
  GVariant *top[TOP_N], *v;

  g_variant_builder_init (&parts, G_VARIANT_TYPE ("a(sauuuadadadauauada(adad)a(adad))"));
  for (guint p = 0; pp->parts != NULL && p < pp->n_parts; p++)
    g_variant_builder_add_value (&parts, new_part (&pp->parts[p]));

  top[TOP_FRAMERATE] = g_variant_new ("(ii)", pp->fps_n, pp->fps_d);
  top[TOP_LAYOUT] = g_variant_new ("(@s@au@ad)", new_string (pp->layout),
      new_au (pp->point_ids, pp->n_points),
      new_ad (pp->mean_face, pp->point_ids != NULL ? 2 * (gsize) pp->n_points : 0));
  top[TOP_PARTS] = g_variant_builder_end (&parts);
  top[TOP_VOICE] = g_variant_new ("(@s@ad@ad@a{sv})", new_string (pp->voice_kinds),
      new_ad (pp->voice_mean, pp->voice_dims), new_ad (pp->voice_std, pp->voice_dims),
      new_vardict (pp->voice_config));
  top[TOP_METADATA] = new_vardict (pp->metadata);
  v = g_variant_ref_sink (g_variant_new_tuple (top, TOP_N));
  g_assert (g_variant_is_of_type (v, G_VARIANT_TYPE (VP_PUPPET_PAYLOAD_TYPE)));
  return v;
}

static void
sha256 (const guint8 *data, gsize len, guint8 digest[SHA256_LEN])
{
  g_autoptr (GChecksum) sum = g_checksum_new (G_CHECKSUM_SHA256);
  gsize n = SHA256_LEN;

  g_checksum_update (sum, data, len);
  g_checksum_get_digest (sum, digest, &n);
  g_assert (n == SHA256_LEN);
}

GBytes *
vp_puppet_serialize (const VpPuppet *puppet)
{
  g_autoptr (GVariant) v = NULL, normal = NULL;
  guint8 *buf;
  gsize len;
  guint32 u32;
  guint64 u64;

  g_return_val_if_fail (puppet != NULL, NULL);

  v = puppet_to_variant (puppet);
  normal = g_variant_get_normal_form (v);
  if (G_BYTE_ORDER == G_BIG_ENDIAN) {
    GVariant *swapped = g_variant_byteswap (normal);

    g_variant_unref (normal);
    normal = swapped;
  }
  len = g_variant_get_size (normal);
  buf = g_malloc (VP_PUPPET_HEADER_SIZE + len);
  memcpy (buf, VP_PUPPET_MAGIC, 8);
  u32 = GUINT32_TO_LE (VP_PUPPET_VERSION);
  memcpy (buf + OFF_VERSION, &u32, 4);
  u32 = 0;
  memcpy (buf + OFF_FLAGS, &u32, 4);
  u64 = GUINT64_TO_LE ((guint64) len);
  memcpy (buf + OFF_LENGTH, &u64, 8);
  g_variant_store (normal, buf + VP_PUPPET_HEADER_SIZE);
  sha256 (buf + VP_PUPPET_HEADER_SIZE, len, buf + OFF_SHA256);
  return g_bytes_new_take (buf, VP_PUPPET_HEADER_SIZE + len);
}

/* Writes data to path. A regular file (or a new one) is replaced atomically
 * (CONSISTENT: a temporary file beside it, fsync, rename; the temporary is
 * removed on failure), through a symbolic link to the file it names (or
 * will name); a
 * character device or FIFO (/dev/null, a pipe) is written to, not replaced;
 * anything else is refused. A rename over a device as root would put a
 * regular file in its place. */
static gboolean
save_bytes (const char *path, const char *data, gsize len, guint depth, GError **error)
{
  GStatBuf st, lst;
  g_autofree gchar *target = NULL;

  if (g_stat (path, &st) == 0) {
    if (S_ISCHR (st.st_mode) || S_ISFIFO (st.st_mode)) {
      /* non-blocking open: a FIFO nobody reads is an error, not a wait */
      int fd = g_open (path, O_WRONLY | O_NONBLOCK | O_CLOEXEC, 0);
      gsize done = 0;

      if (fd < 0) {
        int e = errno;

        if (e == ENXIO)
          g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_NXIO, "cannot write %s: nothing is "
              "reading that FIFO", path);
        else
          g_set_error (error, G_FILE_ERROR, g_file_error_from_errno (e), "cannot write %s: %s",
              path, g_strerror (e));
        return FALSE;
      }
      fcntl (fd, F_SETFL, fcntl (fd, F_GETFL) & ~O_NONBLOCK);
      while (done < len) {
        gssize n = write (fd, data + done, len - done);

        if (n < 0 && errno == EINTR)
          continue;
        if (n <= 0) {
          int e = errno;

          close (fd);
          g_set_error (error, G_FILE_ERROR, g_file_error_from_errno (e), "writing %s failed: %s",
              path, g_strerror (e));
          return FALSE;
        }
        done += (gsize) n;
      }
      if (close (fd) != 0) {
        g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_IO, "writing %s failed", path);
        return FALSE;
      }
      return TRUE;
    }
    if (!S_ISREG (st.st_mode)) {
      g_set_error (error, G_FILE_ERROR, S_ISDIR (st.st_mode) ? G_FILE_ERROR_ISDIR : G_FILE_ERROR_INVAL,
          "%s is %s, not a puppet file: give the path of a file to write", path,
          S_ISDIR (st.st_mode) ? "a directory" : "not a regular file");
      return FALSE;
    }
    if (g_lstat (path, &lst) == 0 && S_ISLNK (lst.st_mode)) {
      /* replace the file the link names, not the link */
      char *r = realpath (path, NULL);

      if (r == NULL) {
        g_set_error (error, G_FILE_ERROR, g_file_error_from_errno (errno),
            "cannot resolve the link %s: %s", path, g_strerror (errno));
        return FALSE;
      }
      target = g_strdup (r);
      free (r);
    }
  } else if (g_lstat (path, &lst) == 0 && S_ISLNK (lst.st_mode)) {
    /* a link to a file not written yet: create the file it names */
    g_autofree gchar *link = g_file_read_link (path, error);
    g_autofree gchar *dir = g_path_get_dirname (path);

    if (link == NULL)
      return FALSE;
    if (depth >= 8) {
      g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_LOOP, "%s: too many symbolic links", path);
      return FALSE;
    }
    target = g_path_is_absolute (link) ? g_strdup (link) : g_build_filename (dir, link, NULL);
    return save_bytes (target, data, len, depth + 1, error);
  }
  return g_file_set_contents_full (target ? target : path, data, (gssize) len,
      G_FILE_SET_CONTENTS_CONSISTENT, 0666, error);
}

gboolean
vp_puppet_save (const VpPuppet *puppet, const char *path, GError **error)
{
  g_autoptr (GBytes) bytes = NULL;
  gsize len;
  const char *data;

  g_return_val_if_fail (puppet != NULL && path != NULL, FALSE);

  bytes = vp_puppet_serialize (puppet);
  data = g_bytes_get_data (bytes, &len);
  return save_bytes (path, data, len, 0, error);
}

/* ---- parse ------------------------------------------------------------- */

static gboolean G_GNUC_PRINTF (2, 3)
invalid (GError **error, const char *format, ...)
{
  va_list args;

  va_start (args, format);
  g_propagate_error (error, g_error_new_valist (VP_ERROR, VP_ERROR_INVALID_MODEL, format, args));
  va_end (args);
  return FALSE;
}

/* Fixed arrays of a child; the pointer stays valid while parent lives. */
static const double *
child_ad (GVariant *parent, gsize index, gsize *n)
{
  g_autoptr (GVariant) c = g_variant_get_child_value (parent, index);

  return g_variant_get_fixed_array (c, n, sizeof (double));
}

static const guint *
child_au (GVariant *parent, gsize index, gsize *n)
{
  g_autoptr (GVariant) c = g_variant_get_child_value (parent, index);

  return g_variant_get_fixed_array (c, n, sizeof (guint32));
}

static gpointer
dup_array (gconstpointer x, gsize n, gsize size)
{
  return n > 0 ? g_memdup2 (x, n * size) : NULL;
}

/* A copy of a (trusted, normal) child that does not keep the whole file alive. */
static GVariant *
child_detached (GVariant *parent, gsize index)
{
  g_autoptr (GVariant) c = g_variant_get_child_value (parent, index);
  g_autoptr (GBytes) copy = g_bytes_new (g_variant_get_data (c), g_variant_get_size (c));

  return g_variant_ref_sink (g_variant_new_from_bytes (g_variant_get_type (c), copy, TRUE));
}

/* Sizes are stored as guint: refuse anything that does not fit. */
static gboolean
fits (gsize n, const char *what, GError **error)
{
  if (n > G_MAXUINT / 4)
    return invalid (error, "%s has too many entries (%" G_GSIZE_FORMAT ")", what, n);
  return TRUE;
}

static gboolean
parse_gaussians (GVariant *arr, VpGaussian *out, guint k, const char *part, const char *what,
                 GError **error)
{
  gsize n = g_variant_n_children (arr);

  if (n != k)
    return invalid (error, "part '%s': %" G_GSIZE_FORMAT " %s Gaussians for %u states",
        part, n, what, k);
  /* Check every size before allocating anything. */
  for (guint j = 0; j < k; j++) {
    g_autoptr (GVariant) g = g_variant_get_child_value (arr, j);
    gsize d, n_cov;

    child_ad (g, 0, &d);
    child_ad (g, 1, &n_cov);
    if (d == 0 || d > 65535 || n_cov != d * d)
      return invalid (error, "part '%s', state %u: %s Gaussian has a %" G_GSIZE_FORMAT
          "-entry mean and a %" G_GSIZE_FORMAT "-entry covariance", part, j, what, d, n_cov);
  }
  for (guint j = 0; j < k; j++) {
    g_autoptr (GVariant) g = g_variant_get_child_value (arr, j);
    gsize d, n_cov;
    const double *mean = child_ad (g, 0, &d), *cov = child_ad (g, 1, &n_cov);

    vp_gaussian_init (&out[j], (guint) d);
    memcpy (out[j].mean, mean, sizeof (double) * d);
    memcpy (out[j].cov, cov, sizeof (double) * n_cov);
  }
  return TRUE;
}

static gboolean
parse_part (GVariant *pv, guint index, VpPuppetPart *part, GError **error)
{
  g_autoptr (GVariant) face = NULL, voice = NULL;
  const double *basis, *sd, *pi, *val;
  const guint *points, *row_ptr, *col;
  gsize n_points, n_basis, n_sd, k, n_row_ptr, n_col, n_val;
  guint64 expected;
  const char *name;

  g_variant_get_child (pv, PART_NAME, "&s", &name);
  if (*name == '\0')
    return invalid (error, "part %u has no name", index);
  part->name = g_strdup (name);

  points = child_au (pv, PART_POINTS, &n_points);
  if (!fits (n_points, "a part's point list", error))
    return FALSE;
  part->n_points = (guint) n_points;
  part->points = dup_array (points, n_points, sizeof (guint));
  g_variant_get_child (pv, PART_N_PC, "u", &part->n_pc);
  g_variant_get_child (pv, PART_N_POSE, "u", &part->n_pose);
  if (part->n_pose != 0 && part->n_pose != 4)
    return invalid (error, "part '%s': n_pose must be 0 or 4, not %u", name, part->n_pose);

  basis = child_ad (pv, PART_BASIS, &n_basis);
  expected = (guint64) part->n_pc * 2 * n_points;
  if (n_basis != expected)
    return invalid (error, "part '%s': basis has %" G_GSIZE_FORMAT " values, expected "
        "n_pc x 2*n_points = %u x %" G_GSIZE_FORMAT " = %" G_GUINT64_FORMAT,
        name, n_basis, part->n_pc, 2 * n_points, expected);
  part->basis = dup_array (basis, n_basis, sizeof (double));
  sd = child_ad (pv, PART_BASIS_SD, &n_sd);
  if (n_sd != part->n_pc)
    return invalid (error, "part '%s': basis_sd has %" G_GSIZE_FORMAT " values, expected n_pc = %u",
        name, n_sd, part->n_pc);
  part->basis_sd = dup_array (sd, n_sd, sizeof (double));

  /* HMM: K = length of π; A in CSR with K + 1 row pointers. */
  pi = child_ad (pv, PART_PI, &k);
  if (k == 0)
    return invalid (error, "part '%s': the HMM has no states", name);
  if (!fits (k, "pi", error))
    return FALSE;
  row_ptr = child_au (pv, PART_ROW_PTR, &n_row_ptr);
  col = child_au (pv, PART_COL, &n_col);
  val = child_ad (pv, PART_VAL, &n_val);
  if (n_row_ptr != k + 1)
    return invalid (error, "part '%s': A has %" G_GSIZE_FORMAT " row pointers, expected K + 1 = %"
        G_GSIZE_FORMAT, name, n_row_ptr, k + 1);
  if (n_col != n_val || n_val != row_ptr[k])
    return invalid (error, "part '%s': A has %" G_GSIZE_FORMAT " column indices and %"
        G_GSIZE_FORMAT " values, its row pointers say %u", name, n_col, n_val, row_ptr[k]);
  part->hmm = vp_hmm_new_sparse ((guint) k, pi, row_ptr, col, val);

  part->n_states = (guint) k;
  part->face = g_new0 (VpGaussian, k);
  part->voice = g_new0 (VpGaussian, k);
  face = g_variant_get_child_value (pv, PART_FACE);
  voice = g_variant_get_child_value (pv, PART_VOICE);
  return parse_gaussians (face, part->face, part->n_states, name, "face", error)
      && parse_gaussians (voice, part->voice, part->n_states, name, "voice", error);
}

/* v: normal form, native byte order. Sizes are checked here (the struct
 * cannot hold inconsistent ones); everything else by vp_puppet_validate(). */
static VpPuppet *
puppet_from_variant (GVariant *v, GError **error)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new ();
  g_autoptr (GVariant) layout = NULL, parts = NULL, voice = NULL;
  const guint *ids;
  const double *mean, *std;
  gsize n, n_mean, n_std, n_parts;

  g_variant_get_child (v, TOP_FRAMERATE, "(ii)", &pp->fps_n, &pp->fps_d);

  layout = g_variant_get_child_value (v, TOP_LAYOUT);
  g_variant_get_child (layout, 0, "s", &pp->layout);
  ids = child_au (layout, 1, &n);
  mean = child_ad (layout, 2, &n_mean);
  if (!fits (n, "the layout", error))
    return NULL;
  if (n_mean != 2 * n) {
    invalid (error, "layout: mean face has %" G_GSIZE_FORMAT " values, expected 2 x %"
        G_GSIZE_FORMAT " points", n_mean, n);
    return NULL;
  }
  pp->n_points = (guint) n;
  pp->point_ids = dup_array (ids, n, sizeof (guint));
  pp->mean_face = dup_array (mean, n_mean, sizeof (double));

  voice = g_variant_get_child_value (v, TOP_VOICE);
  g_variant_get_child (voice, 0, "s", &pp->voice_kinds);
  mean = child_ad (voice, 1, &n_mean);
  std = child_ad (voice, 2, &n_std);
  if (!fits (n_mean, "the voice mean", error))
    return NULL;
  if (n_std != n_mean) {
    invalid (error, "voice: std has %" G_GSIZE_FORMAT " values, mean has %" G_GSIZE_FORMAT,
        n_std, n_mean);
    return NULL;
  }
  pp->voice_dims = (guint) n_mean;
  pp->voice_mean = dup_array (mean, n_mean, sizeof (double));
  pp->voice_std = dup_array (std, n_std, sizeof (double));
  pp->voice_config = child_detached (voice, 3);
  pp->metadata = child_detached (v, TOP_METADATA);

  parts = g_variant_get_child_value (v, TOP_PARTS);
  n_parts = g_variant_n_children (parts);
  if (!fits (n_parts, "the part list", error))
    return NULL;
  vp_puppet_alloc_parts (pp, (guint) n_parts);
  for (guint p = 0; p < pp->n_parts; p++) {
    g_autoptr (GVariant) pv = g_variant_get_child_value (parts, p);

    if (!parse_part (pv, p, &pp->parts[p], error))
      return NULL;
  }
  return g_steal_pointer (&pp);
}

static guint32
read_u32 (const guint8 *p)
{
  guint32 v;

  memcpy (&v, p, 4);
  return GUINT32_FROM_LE (v);
}

static guint64
read_u64 (const guint8 *p)
{
  guint64 v;

  memcpy (&v, p, 8);
  return GUINT64_FROM_LE (v);
}

VpPuppet *
vp_puppet_load_bytes (GBytes *bytes, GError **error)
{
  g_autoptr (GBytes) payload = NULL;
  g_autoptr (GVariant) v = NULL;
  g_autoptr (VpPuppet) pp = NULL;
  const guint8 *data;
  gsize size, have;
  guint32 version, flags;
  guint64 length;
  guint8 digest[SHA256_LEN];

  g_return_val_if_fail (bytes != NULL, NULL);
  data = g_bytes_get_data (bytes, &size);

  /* Header, checked field by field so a short file says what it lacks. */
  if (size == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_TRUNCATED, "truncated: the file is empty");
    return NULL;
  }
  if (memcmp (data, VP_PUPPET_MAGIC, MIN (size, 8)) != 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_BAD_MAGIC, "not a voicepuppet file (bad magic)");
    return NULL;
  }
  if (size >= OFF_FLAGS) {
    version = read_u32 (data + OFF_VERSION);
    if (version > VP_PUPPET_VERSION) {
      g_set_error (error, VP_ERROR, VP_ERROR_VERSION,
          "written by a newer voicepuppet (format version %u, this build reads %u)",
          version, VP_PUPPET_VERSION);
      return NULL;
    }
    if (version < 1) {
      g_set_error (error, VP_ERROR, VP_ERROR_VERSION,
          "unsupported format version %u (this build reads %u)", version, VP_PUPPET_VERSION);
      return NULL;
    }
  }
  if (size < VP_PUPPET_HEADER_SIZE) {
    g_set_error (error, VP_ERROR, VP_ERROR_TRUNCATED,
        "truncated: the file has %" G_GSIZE_FORMAT " bytes, the header alone needs %d",
        size, VP_PUPPET_HEADER_SIZE);
    return NULL;
  }
  version = read_u32 (data + OFF_VERSION);
  flags = read_u32 (data + OFF_FLAGS);
  if (flags != 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_VERSION,
        "unsupported format flags 0x%08x (this build reads format version %u with flags 0)",
        flags, VP_PUPPET_VERSION);
    return NULL;
  }
  length = read_u64 (data + OFF_LENGTH);
  have = size - VP_PUPPET_HEADER_SIZE;
  if (length > have) {
    g_set_error (error, VP_ERROR, VP_ERROR_TRUNCATED,
        "truncated: header says %" G_GUINT64_FORMAT " payload bytes, file has %" G_GSIZE_FORMAT,
        length, have);
    return NULL;
  }
  if (length < have) {
    g_set_error (error, VP_ERROR, VP_ERROR_CORRUPT,
        "corrupt: header says %" G_GUINT64_FORMAT " payload bytes, file has %" G_GSIZE_FORMAT
        " (trailing data)", length, have);
    return NULL;
  }
  sha256 (data + VP_PUPPET_HEADER_SIZE, have, digest);
  if (memcmp (digest, data + OFF_SHA256, SHA256_LEN) != 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_CORRUPT, "corrupt: checksum mismatch");
    return NULL;
  }

  /* Payload: untrusted until it is known to be in normal form. */
  payload = g_bytes_new_from_bytes (bytes, VP_PUPPET_HEADER_SIZE, have);
  v = g_variant_ref_sink (g_variant_new_from_bytes (G_VARIANT_TYPE (VP_PUPPET_PAYLOAD_TYPE),
      payload, FALSE));
  if (!g_variant_is_normal_form (v)) {
    g_set_error (error, VP_ERROR, VP_ERROR_CORRUPT,
        "corrupt: the payload is not a well-formed GVariant of type %s", VP_PUPPET_PAYLOAD_TYPE);
    return NULL;
  }
  if (G_BYTE_ORDER == G_BIG_ENDIAN) {
    GVariant *swapped = g_variant_byteswap (v);

    g_variant_unref (v);
    v = swapped;
  }

  pp = puppet_from_variant (v, error);
  if (pp == NULL)
    return NULL;
  pp->version = version;
  if (!vp_puppet_validate (pp, error))
    return NULL;
  return g_steal_pointer (&pp);
}


VpPuppet *
vp_puppet_load (const char *path, GError **error)
{
  g_autoptr (GBytes) bytes = NULL;
  GError *local = NULL;
  VpPuppet *pp;

  g_return_val_if_fail (path != NULL, NULL);

  /* the file's own errors name it */
  /* only a regular file of at most VP_PUPPET_MAX_FILE_SIZE bytes: `puppet=`
   * naming a FIFO cannot block, /dev/zero cannot be read until memory runs out */
  bytes = vp_file_read (path, VP_PUPPET_MAX_FILE_SIZE, "a puppet file", error);
  if (bytes == NULL)
    return NULL;
  pp = vp_puppet_load_bytes (bytes, &local);
  if (pp == NULL) {
    g_autofree gchar *display = g_filename_display_name (path);

    g_propagate_prefixed_error (error, local, "%s: ", display);
  }
  return pp;
}
