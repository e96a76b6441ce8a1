/* voicepuppet reliability — the bad-puppet matrix through the elements
 * (issue 9, docs/reliability.md "Puppet files").
 *
 * Every broken puppet file is made here from the built-in puppet (edited in
 * memory and written with vp_puppet_serialize(), or with its bytes cut or
 * altered), given to vpviterbi and vpgeodesic, and must make NULL→READY fail
 * with one GStreamer error of the documented domain and code whose message
 * is a human sentence naming the problem. Nothing may crash, hang or leak
 * (valgrind and ASan runs of this suite check the last two). */
#include "vp-rel-util.h"

#include <errno.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "core/vp-error.h"

static gchar *tmpdir;

/* ---- making broken files ------------------------------------------------------ */

static gchar *
path_for (const gchar *name)
{
  return g_build_filename (tmpdir, name, NULL);
}

static GBytes *
builtin_bytes (void)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);

  return vp_puppet_serialize (pp);
}

/* The bytes with the header's version/flags/length replaced and, if
 * rehash, the checksum recomputed over the (possibly new) payload. */
static GBytes *
with_payload (const guint8 *payload, gsize len)
{
  guint8 *buf = g_malloc (VP_PUPPET_HEADER_SIZE + len);
  GChecksum *sum = g_checksum_new (G_CHECKSUM_SHA256);
  guint32 version = GUINT32_TO_LE (1), flags = 0;
  guint64 length = GUINT64_TO_LE ((guint64) len);
  gsize dlen = 32;

  memcpy (buf, "VPUPPET\0", 8);
  memcpy (buf + 8, &version, 4);
  memcpy (buf + 12, &flags, 4);
  memcpy (buf + 16, &length, 8);
  memcpy (buf + VP_PUPPET_HEADER_SIZE, payload, len);
  g_checksum_update (sum, payload, len);
  g_checksum_get_digest (sum, buf + 24, &dlen);
  g_checksum_free (sum);
  return g_bytes_new_take (buf, VP_PUPPET_HEADER_SIZE + len);
}

/* Offset inside the payload where top-level section `index` starts
 * (0 framerate, 1 layout, 2 parts, 3 voice, 4 metadata). */
static gsize
section_offset (GBytes *file, guint index)
{
  gsize size;
  const guint8 *data = g_bytes_get_data (file, &size);
  GBytes *payload = g_bytes_new_from_bytes (file, VP_PUPPET_HEADER_SIZE,
      size - VP_PUPPET_HEADER_SIZE);
  GVariant *v = g_variant_ref_sink (g_variant_new_from_bytes (
          G_VARIANT_TYPE (VP_PUPPET_PAYLOAD_TYPE), payload, TRUE));
  GVariant *child = g_variant_get_child_value (v, index);
  gsize off = (gsize) ((const guint8 *) g_variant_get_data (child)
      - (data + VP_PUPPET_HEADER_SIZE));

  g_variant_unref (child);
  g_variant_unref (v);
  g_bytes_unref (payload);
  return off;
}

typedef void (*Mutate) (VpPuppet *pp);

static GBytes *
mutated (guint parts, Mutate fn)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (parts);

  fn (pp);
  return vp_puppet_serialize (pp);
}

static void
m_nan_voice_mean (VpPuppet *pp)
{
  pp->voice_mean[3] = NAN;
}

static void
m_inf_voice_std (VpPuppet *pp)
{
  pp->voice_std[1] = INFINITY;
}

static void
m_zero_voice_std (VpPuppet *pp)
{
  pp->voice_std[5] = 0.0;
}

static void
m_nan_face_mean (VpPuppet *pp)
{
  pp->parts[0].face[3].mean[2] = NAN;
}

static void
m_nan_voice_gauss_mean (VpPuppet *pp)
{
  pp->parts[0].voice[6].mean[0] = NAN;
}

static void
m_nan_mean_face (VpPuppet *pp)
{
  pp->mean_face[17] = NAN;
}

static void
m_non_pd_face (VpPuppet *pp)
{
  VpGaussian *g = &pp->parts[0].face[3];

  /* symmetric, with a negative eigenvalue */
  for (guint i = 0; i < g->dim; i++)
    g->cov[i * g->dim + i] = i == 1 ? -0.5 : 0.01;
}

static void
m_singular_voice (VpPuppet *pp)
{
  VpGaussian *g = &pp->parts[0].voice[2];

  memset (g->cov, 0, sizeof (double) * g->dim * g->dim);
}

static void
m_asymmetric_face (VpPuppet *pp)
{
  VpGaussian *g = &pp->parts[0].face[0];

  g->cov[0 * g->dim + 1] += 0.01;
}

static void
m_row_not_one (VpPuppet *pp)
{
  VpHmm *hmm = pp->parts[0].hmm;

  /* row 0: 0.7 / 0.2 / 0.1 → 0.7 / 0.2 / 0.2 */
  hmm->val[hmm->row_ptr[0] + 2] = 0.2;
}

static void
m_pi_not_one (VpPuppet *pp)
{
  pp->parts[0].hmm->pi[0] += 0.25;
}

static void
m_negative_prob (VpPuppet *pp)
{
  VpHmm *hmm = pp->parts[0].hmm;

  hmm->val[hmm->row_ptr[3]] = 1.2;
  hmm->val[hmm->row_ptr[3] + 1] = -0.3;
}

static void
m_face_dim (VpPuppet *pp)
{
  VpGaussian *g = &pp->parts[0].face[4];
  guint d = g->dim - 2;

  vp_gaussian_clear (g);
  vp_gaussian_init (g, d);
  for (guint i = 0; i < d; i++)
    g->cov[i * d + i] = 1.0;
}

static void
m_voice_dim (VpPuppet *pp)
{
  VpGaussian *g = &pp->parts[0].voice[1];

  vp_gaussian_clear (g);
  vp_gaussian_init (g, 7);
  for (guint i = 0; i < 7; i++)
    g->cov[i * 7 + i] = 1.0;
}

static void
m_point_outside (VpPuppet *pp)
{
  pp->parts[0].points[67] = 68;
}

static void
m_overlap (VpPuppet *pp)
{
  /* builtin-split: lower part also moves point 17 (upper's first) */
  pp->parts[1].points[16] = 17;
}

static void
m_n_pc_too_big (VpPuppet *pp)
{
  VpPuppetPart *part = &pp->parts[0];

  /* a consistent basis size, but more components than 2 × points allow */
  g_free (part->points);
  part->n_points = 2;
  part->points = g_new (guint, 2);
  part->points[0] = 0;
  part->points[1] = 1;
  g_free (part->basis);
  part->basis = g_new0 (double, (gsize) part->n_pc * 4);
}

static void
m_bad_framerate (VpPuppet *pp)
{
  pp->fps_n = 0;
}

static void
m_no_parts (VpPuppet *pp)
{
  for (guint p = 0; p < pp->n_parts; p++)
    vp_puppet_part_clear (&pp->parts[p]);
  pp->n_parts = 0;
}

static void
m_basis_not_orthonormal (VpPuppet *pp)
{
  pp->parts[0].basis[0] += 0.5;
}

/* ---- the cases ---------------------------------------------------------------- */

typedef enum {
  MAKE_NONE,        /* a path that does not exist */
  MAKE_BYTES,       /* bytes from make() */
  MAKE_DIR,         /* a directory */
  MAKE_FIFO,        /* a named pipe nobody writes to (reading it would block) */
  MAKE_DEV_ZERO,    /* a symbolic link to /dev/zero (reading it never ends) */
  MAKE_SPARSE,      /* a sparse regular file of 2 GiB (larger than a puppet can be) */
} Kind;

typedef struct {
  const gchar *name;
  Kind kind;
  GBytes *(*make) (void);
  gint code;                 /* GST_RESOURCE_ERROR_* */
  const gchar *needle;       /* in the GStreamer message */
} Case;

static GBytes *
c_empty (void)
{
  return g_bytes_new (NULL, 0);
}

static GBytes *
cut (gsize n)
{
  GBytes *full = builtin_bytes ();
  GBytes *b = g_bytes_new_from_bytes (full, 0, n);

  g_bytes_unref (full);
  return b;
}

static GBytes *c_cut_4 (void) { return cut (4); }
static GBytes *c_cut_magic (void) { return cut (8); }
static GBytes *c_cut_version (void) { return cut (12); }
static GBytes *c_cut_flags (void) { return cut (16); }
static GBytes *c_cut_length (void) { return cut (24); }
static GBytes *c_cut_checksum (void) { return cut (40); }
static GBytes *c_cut_header (void) { return cut (VP_PUPPET_HEADER_SIZE); }

/* Cut at the start of payload section i (raw: the header's length then
 * disagrees; rewrapped: a valid header and checksum over a cut GVariant). */
static GBytes *
cut_section (guint section, gboolean rewrap)
{
  GBytes *full = builtin_bytes (), *b;
  gsize off = section < 5 ? section_offset (full, section) : g_bytes_get_size (full)
      - VP_PUPPET_HEADER_SIZE - 1;

  if (section == 2)
    off += 100;   /* inside the first part, a few fields in */
  if (rewrap) {
    b = with_payload ((const guint8 *) g_bytes_get_data (full, NULL) + VP_PUPPET_HEADER_SIZE, off);
  } else {
    b = g_bytes_new_from_bytes (full, 0, VP_PUPPET_HEADER_SIZE + off);
  }
  g_bytes_unref (full);
  return b;
}

static GBytes *c_cut_layout (void) { return cut_section (1, FALSE); }
static GBytes *c_cut_parts (void) { return cut_section (2, FALSE); }
static GBytes *c_cut_voice (void) { return cut_section (3, FALSE); }
static GBytes *c_cut_metadata (void) { return cut_section (4, FALSE); }
static GBytes *c_cut_last_byte (void) { return cut_section (5, FALSE); }
static GBytes *c_rewrap_layout (void) { return cut_section (1, TRUE); }
static GBytes *c_rewrap_parts (void) { return cut_section (2, TRUE); }
static GBytes *c_rewrap_voice (void) { return cut_section (3, TRUE); }
static GBytes *c_rewrap_metadata (void) { return cut_section (4, TRUE); }
static GBytes *c_rewrap_last_byte (void) { return cut_section (5, TRUE); }

static GBytes *
patched (gsize offset, const void *bytes, gsize n)
{
  GBytes *full = builtin_bytes ();
  gsize size;
  guint8 *d = g_bytes_unref_to_data (full, &size);

  memcpy (d + offset, bytes, n);
  return g_bytes_new_take (d, size);
}

static GBytes *c_wrong_magic (void) { return patched (0, "VPUPPEX", 7); }
static const gchar text_file[] = "not a puppet at all\n";
static const gchar png_file[] = "\x89PNG\r\n\x1a\n\0\0\0\rIHDR";
static GBytes *c_text (void) { return g_bytes_new_static (text_file, sizeof text_file - 1); }
static GBytes *c_png (void) { return g_bytes_new_static (png_file, sizeof png_file - 1); }

static GBytes *
c_future_version (void)
{
  guint32 v = GUINT32_TO_LE (2);

  return patched (8, &v, 4);
}

static GBytes *
c_version_zero (void)
{
  guint32 v = 0;

  return patched (8, &v, 4);
}

static GBytes *
c_flags (void)
{
  guint32 v = GUINT32_TO_LE (1);

  return patched (12, &v, 4);
}

static GBytes *
c_huge_length (void)
{
  guint64 v = GUINT64_TO_LE (G_MAXUINT64);

  return patched (16, &v, 8);
}

static GBytes *
c_trailing (void)
{
  GBytes *full = builtin_bytes ();
  gsize size;
  guint8 *d = g_bytes_unref_to_data (full, &size);

  d = g_realloc (d, size + 3);
  memcpy (d + size, "xyz", 3);
  return g_bytes_new_take (d, size + 3);
}

static GBytes *
c_bit_flip (void)
{
  GBytes *full = builtin_bytes ();
  gsize size;
  guint8 *d = g_bytes_unref_to_data (full, &size);

  d[size / 2] ^= 0x10;
  return g_bytes_new_take (d, size);
}

static GBytes *
c_wrong_type (void)
{
  /* a valid header and checksum over a GVariant of another type */
  GVariant *v = g_variant_ref_sink (g_variant_new ("(ii)", 30000, 1001));
  GBytes *b = with_payload (g_variant_get_data (v), g_variant_get_size (v));

  g_variant_unref (v);
  return b;
}

static GBytes *c_nan_voice_mean (void) { return mutated (1, m_nan_voice_mean); }
static GBytes *c_inf_voice_std (void) { return mutated (1, m_inf_voice_std); }
static GBytes *c_zero_voice_std (void) { return mutated (1, m_zero_voice_std); }
static GBytes *c_nan_face_mean (void) { return mutated (1, m_nan_face_mean); }
static GBytes *c_nan_voice_gauss_mean (void) { return mutated (1, m_nan_voice_gauss_mean); }
static GBytes *c_nan_mean_face (void) { return mutated (1, m_nan_mean_face); }
static GBytes *c_non_pd_face (void) { return mutated (1, m_non_pd_face); }
static GBytes *c_singular_voice (void) { return mutated (1, m_singular_voice); }
static GBytes *c_asymmetric_face (void) { return mutated (1, m_asymmetric_face); }
static GBytes *c_row_not_one (void) { return mutated (1, m_row_not_one); }
static GBytes *c_pi_not_one (void) { return mutated (1, m_pi_not_one); }
static GBytes *c_negative_prob (void) { return mutated (1, m_negative_prob); }
static GBytes *c_face_dim (void) { return mutated (1, m_face_dim); }
static GBytes *c_voice_dim (void) { return mutated (1, m_voice_dim); }
static GBytes *c_point_outside (void) { return mutated (1, m_point_outside); }
static GBytes *c_overlap (void) { return mutated (2, m_overlap); }
static GBytes *c_n_pc_too_big (void) { return mutated (1, m_n_pc_too_big); }
static GBytes *c_bad_framerate (void) { return mutated (1, m_bad_framerate); }
static GBytes *c_no_parts (void) { return mutated (1, m_no_parts); }
static GBytes *c_basis_not_orthonormal (void) { return mutated (1, m_basis_not_orthonormal); }

#define OPEN GST_RESOURCE_ERROR_OPEN_READ
#define TRUNC_HDR "truncated: the file has"
#define TRUNC_PAY "truncated: header says"
#define NOT_GV "corrupt: the payload is not a well-formed GVariant"

static const Case cases[] = {
  { "missing", MAKE_NONE, NULL, GST_RESOURCE_ERROR_NOT_FOUND, "Could not find the puppet file" },
  { "directory", MAKE_DIR, NULL, OPEN, "Is a directory" },
  { "fifo", MAKE_FIFO, NULL, OPEN, "is not a regular file (a FIFO, a device or a socket)" },
  { "dev-zero", MAKE_DEV_ZERO, NULL, OPEN,
    "is not a regular file (a FIFO, a device or a socket)" },
  { "sparse-2GiB", MAKE_SPARSE, NULL, OPEN,
    "the file has 2147483648 bytes, more than the 1073741824 a puppet file can have" },
  { "empty", MAKE_BYTES, c_empty, OPEN, "truncated: the file is empty" },
  { "cut-in-magic", MAKE_BYTES, c_cut_4, OPEN, TRUNC_HDR " 4 bytes, the header alone needs 56" },
  { "cut-after-magic", MAKE_BYTES, c_cut_magic, OPEN, TRUNC_HDR " 8 bytes" },
  { "cut-after-version", MAKE_BYTES, c_cut_version, OPEN, TRUNC_HDR " 12 bytes" },
  { "cut-after-flags", MAKE_BYTES, c_cut_flags, OPEN, TRUNC_HDR " 16 bytes" },
  { "cut-after-length", MAKE_BYTES, c_cut_length, OPEN, TRUNC_HDR " 24 bytes" },
  { "cut-in-checksum", MAKE_BYTES, c_cut_checksum, OPEN, TRUNC_HDR " 40 bytes" },
  { "header-only", MAKE_BYTES, c_cut_header, OPEN, TRUNC_PAY },
  { "cut-before-layout", MAKE_BYTES, c_cut_layout, OPEN, TRUNC_PAY },
  { "cut-in-parts", MAKE_BYTES, c_cut_parts, OPEN, TRUNC_PAY },
  { "cut-before-voice", MAKE_BYTES, c_cut_voice, OPEN, TRUNC_PAY },
  { "cut-before-metadata", MAKE_BYTES, c_cut_metadata, OPEN, TRUNC_PAY },
  { "cut-last-byte", MAKE_BYTES, c_cut_last_byte, OPEN, TRUNC_PAY },
  { "rewrapped-cut-before-layout", MAKE_BYTES, c_rewrap_layout, OPEN, NOT_GV },
  { "rewrapped-cut-in-parts", MAKE_BYTES, c_rewrap_parts, OPEN, NOT_GV },
  { "rewrapped-cut-before-voice", MAKE_BYTES, c_rewrap_voice, OPEN, NOT_GV },
  { "rewrapped-cut-before-metadata", MAKE_BYTES, c_rewrap_metadata, OPEN, NOT_GV },
  { "rewrapped-cut-last-byte", MAKE_BYTES, c_rewrap_last_byte, OPEN, NOT_GV },
  { "wrong-magic", MAKE_BYTES, c_wrong_magic, OPEN, "not a voicepuppet file (bad magic)" },
  { "text-file", MAKE_BYTES, c_text, OPEN, "not a voicepuppet file (bad magic)" },
  { "png-file", MAKE_BYTES, c_png, OPEN, "not a voicepuppet file (bad magic)" },
  { "future-version", MAKE_BYTES, c_future_version, OPEN,
    "written by a newer voicepuppet (format version 2, this build reads 1)" },
  { "version-zero", MAKE_BYTES, c_version_zero, OPEN, "unsupported format version 0" },
  { "reserved-flags", MAKE_BYTES, c_flags, OPEN, "unsupported format flags 0x00000001" },
  { "huge-length", MAKE_BYTES, c_huge_length, OPEN,
    TRUNC_PAY " 18446744073709551615 payload bytes" },
  { "trailing-data", MAKE_BYTES, c_trailing, OPEN, "(trailing data)" },
  { "bit-flip", MAKE_BYTES, c_bit_flip, OPEN, "corrupt: checksum mismatch" },
  { "wrong-payload-type", MAKE_BYTES, c_wrong_type, OPEN, NOT_GV },
  { "nan-voice-mean", MAKE_BYTES, c_nan_voice_mean, OPEN, "voice: mean entry 3 is not finite" },
  { "inf-voice-std", MAKE_BYTES, c_inf_voice_std, OPEN,
    "voice: std entry 1 is inf (must be finite and > 0)" },
  { "zero-voice-std", MAKE_BYTES, c_zero_voice_std, OPEN,
    "voice: std entry 5 is 0 (must be finite and > 0)" },
  { "nan-face-mean", MAKE_BYTES, c_nan_face_mean, OPEN,
    "part 'face', state 3: face mean entry 2 is not finite" },
  { "nan-voice-gaussian-mean", MAKE_BYTES, c_nan_voice_gauss_mean, OPEN,
    "part 'face', state 6: voice mean entry 0 is not finite" },
  { "nan-mean-face", MAKE_BYTES, c_nan_mean_face, OPEN, "layout: mean face entry 17 is not finite" },
  { "non-pd-face-covariance", MAKE_BYTES, c_non_pd_face, OPEN,
    "part 'face', state 3: face covariance is not positive definite" },
  { "singular-voice-covariance", MAKE_BYTES, c_singular_voice, OPEN,
    "part 'face', state 2: voice covariance is not positive definite" },
  { "asymmetric-face-covariance", MAKE_BYTES, c_asymmetric_face, OPEN,
    "part 'face', state 0: face covariance is not symmetric" },
  { "transition-row-sum", MAKE_BYTES, c_row_not_one, OPEN,
    "part 'face': transition row 0 sums to 1.1" },
  { "initial-distribution-sum", MAKE_BYTES, c_pi_not_one, OPEN,
    "part 'face': the initial distribution" },
  { "negative-probability", MAKE_BYTES, c_negative_prob, OPEN, "invalid probability" },
  { "face-gaussian-dimension", MAKE_BYTES, c_face_dim, OPEN,
    "part 'face', state 4: face Gaussian has dimension 8, expected 10" },
  { "voice-gaussian-dimension", MAKE_BYTES, c_voice_dim, OPEN,
    "part 'face', state 1: voice Gaussian has dimension 7, expected 8" },
  { "point-outside-layout", MAKE_BYTES, c_point_outside, OPEN,
    "part 'face': point 68 (entry 67) is outside the layout (68 points)" },
  { "overlapping-parts", MAKE_BYTES, c_overlap, OPEN, "overlap: both move layout point 17" },
  { "n-pc-exceeds-points", MAKE_BYTES, c_n_pc_too_big, OPEN,
    "part 'face': n_pc 5 exceeds 2*n_points = 4" },
  { "zero-framerate", MAKE_BYTES, c_bad_framerate, OPEN, "framerate 0/1001 is not positive" },
  { "no-parts", MAKE_BYTES, c_no_parts, OPEN, "the puppet has no parts" },
  { "basis-not-orthonormal", MAKE_BYTES, c_basis_not_orthonormal, OPEN,
    "basis rows are not orthonormal" },
};

/* Sets up the case's file; returns its path. */
static gchar *
make_case (const Case *c)
{
  gchar *path = path_for (c->name);

  switch (c->kind) {
    case MAKE_NONE:
      break;
    case MAKE_DIR:
      fail_unless (g_mkdir (path, 0755) == 0);
      break;
    case MAKE_FIFO:
      fail_unless (mkfifo (path, 0644) == 0, "mkfifo %s: %s", path, g_strerror (errno));
      break;
    case MAKE_DEV_ZERO:
      fail_unless (symlink ("/dev/zero", path) == 0, "symlink: %s", g_strerror (errno));
      break;
    case MAKE_SPARSE:{
      FILE *f = g_fopen (path, "wb");

      fail_unless (f != NULL);
      fclose (f);
      fail_unless (truncate (path, (off_t) 2 << 30) == 0, "truncate: %s", g_strerror (errno));
      break;
    }
    case MAKE_BYTES:{
      GBytes *b = c->make ();

      vp_rel_write_bytes (path, b);
      g_bytes_unref (b);
      break;
    }
  }
  return path;
}

static void
remove_case (const Case *c, const gchar *path)
{
  if (c->kind == MAKE_DIR)
    g_rmdir (path);
  else
    g_unlink (path);
}

/* The element refuses NULL→READY with the case's error; returns the message. */
static gchar *
refuse (const gchar *factory, const gchar *location, gint code, const gchar *needle)
{
  GstElement *e = gst_element_factory_make (factory, NULL);
  GstBus *bus = gst_bus_new ();
  gchar *msg;

  fail_unless (e != NULL);
  gst_element_set_bus (e, bus);
  g_object_set (e, "puppet", location, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  msg = vp_rel_expect_error (bus, GST_RESOURCE_ERROR, code, needle);
  /* exactly one error */
  fail_unless_equals_int (vp_rel_count_messages (bus, GST_MESSAGE_ERROR), 0);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  return msg;
}

GST_START_TEST (test_bad_puppet_matrix)
{
  for (guint i = 0; i < G_N_ELEMENTS (cases); i++) {
    const Case *c = &cases[i];
    g_autofree gchar *path = make_case (c);
    g_autofree gchar *mv = refuse ("vpviterbi", path, c->code, c->needle);
    g_autofree gchar *mg = refuse ("vpgeodesic", path, c->code, c->needle);

    /* the same words from both elements, naming the file */
    fail_unless_equals_string (mv, mg);
    fail_unless (strstr (mv, c->name) != NULL, "%s: the message does not name the file: %s",
        c->name, mv);
    g_print ("  %-30s %s\n", c->name, mv);
    remove_case (c, path);
  }
}
GST_END_TEST;

/* The same matrix directly through the library: the GError domain and code
 * behind each element message (docs/model-format.md). */
GST_START_TEST (test_bad_puppet_library_codes)
{
  static const struct { const gchar *name; GQuark (*domain) (void); gint code; } expect[] = {
    { "missing", g_file_error_quark, G_FILE_ERROR_NOENT },
    { "directory", g_file_error_quark, G_FILE_ERROR_ISDIR },
    { "fifo", g_file_error_quark, G_FILE_ERROR_INVAL },
    { "dev-zero", g_file_error_quark, G_FILE_ERROR_INVAL },
    { "sparse-2GiB", vp_error_quark, VP_ERROR_CORRUPT },
    { "empty", vp_error_quark, VP_ERROR_TRUNCATED },
    { "cut-in-checksum", vp_error_quark, VP_ERROR_TRUNCATED },
    { "cut-in-parts", vp_error_quark, VP_ERROR_TRUNCATED },
    { "rewrapped-cut-in-parts", vp_error_quark, VP_ERROR_CORRUPT },
    { "wrong-magic", vp_error_quark, VP_ERROR_BAD_MAGIC },
    { "future-version", vp_error_quark, VP_ERROR_VERSION },
    { "reserved-flags", vp_error_quark, VP_ERROR_VERSION },
    { "trailing-data", vp_error_quark, VP_ERROR_CORRUPT },
    { "bit-flip", vp_error_quark, VP_ERROR_CORRUPT },
    { "nan-voice-mean", vp_error_quark, VP_ERROR_INVALID_MODEL },
    { "non-pd-face-covariance", vp_error_quark, VP_ERROR_INVALID_MODEL },
    { "transition-row-sum", vp_error_quark, VP_ERROR_INVALID_MODEL },
    { "voice-gaussian-dimension", vp_error_quark, VP_ERROR_INVALID_MODEL },
  };

  for (guint i = 0; i < G_N_ELEMENTS (expect); i++) {
    const Case *c = NULL;
    g_autofree gchar *path = NULL;
    GError *err = NULL;
    VpPuppet *pp;

    for (guint k = 0; k < G_N_ELEMENTS (cases); k++)
      if (strcmp (cases[k].name, expect[i].name) == 0)
        c = &cases[k];
    fail_unless (c != NULL, "%s", expect[i].name);
    path = make_case (c);
    pp = vp_puppet_load (path, &err);
    fail_unless (pp == NULL, "%s loaded", c->name);
    fail_unless (g_error_matches (err, expect[i].domain (), expect[i].code),
        "%s: %s %d %s", c->name, g_quark_to_string (err->domain), err->code, err->message);
    g_error_free (err);
    remove_case (c, path);
  }
}
GST_END_TEST;

/* No puppet set at all. */
GST_START_TEST (test_no_puppet_property)
{
  const gchar *factories[] = { "vpviterbi", "vpgeodesic" };

  for (guint i = 0; i < G_N_ELEMENTS (factories); i++) {
    GstElement *e = gst_element_factory_make (factories[i], NULL);
    GstBus *bus = gst_bus_new ();
    g_autofree gchar *msg = NULL;

    gst_element_set_bus (e, bus);
    fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
    msg = vp_rel_expect_error (bus, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND, "puppet");
    g_print ("  %-30s %s\n", "no puppet property", msg);
    gst_element_set_state (e, GST_STATE_NULL);
    gst_element_set_bus (e, NULL);
    gst_object_unref (bus);
    gst_object_unref (e);
  }
}
GST_END_TEST;

/* Unreadable file (only meaningful when not root: root reads anything). */
GST_START_TEST (test_unreadable_puppet)
{
  g_autofree gchar *path = path_for ("unreadable.puppet");
  g_autoptr (GBytes) b = builtin_bytes ();
  g_autofree gchar *msg = NULL;

  vp_rel_write_bytes (path, b);
  g_chmod (path, 0);
  if (geteuid () == 0) {
    /* root: the permission bits do not stop the read, the puppet loads */
    GError *err = NULL;
    VpPuppet *pp = vp_puppet_load (path, &err);

    fail_unless (pp != NULL);
    vp_puppet_free (pp);
  } else {
    msg = refuse ("vpviterbi", path, GST_RESOURCE_ERROR_OPEN_READ, "Permission denied");
  }
  g_unlink (path);
}
GST_END_TEST;

/* A bad puppet inside a whole pipeline: PLAYING fails at once with the
 * error on the pipeline's bus, and the pipeline goes back to NULL cleanly. */
GST_START_TEST (test_bad_puppet_in_pipeline)
{
  g_autofree gchar *path = path_for ("in-pipeline.puppet");
  g_autofree gchar *desc = NULL;
  g_autoptr (GBytes) b = c_bit_flip ();
  GstElement *pipe;
  GstBus *bus;
  g_autofree gchar *msg = NULL;

  vp_rel_write_bytes (path, b);
  desc = g_strdup_printf ("audiotestsrc num-buffers=10 ! audio/x-raw,format=F32LE,rate=16000,"
      "channels=1 ! vpfeatures kinds=bands ! vpviterbi puppet=%s ! vpgeodesic puppet=builtin ! "
      "fakesink", path);
  pipe = gst_parse_launch (desc, NULL);
  fail_unless (pipe != NULL);
  bus = gst_element_get_bus (pipe);
  fail_unless_equals_int (gst_element_set_state (pipe, GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
  msg = vp_rel_expect_error (bus, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_READ,
      "checksum mismatch");
  fail_unless_equals_int (gst_element_set_state (pipe, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  gst_object_unref (bus);
  gst_object_unref (pipe);
  g_unlink (path);
}
GST_END_TEST;

/* ---- a valid puppet that does not fit the stream ------------------------------ */

static GstBus *
harness_bus (GstHarness *h)
{
  GstBus *bus = gst_bus_new ();

  gst_element_set_bus (h->element, bus);
  return bus;
}

static void
harness_done (GstHarness *h, GstBus *bus)
{
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}

/* Pushes caps (as a sticky event, after stream-start); the element must post
 * the NEGOTIATION error, then refuse data with NOT_NEGOTIATED, and not post
 * the error again as the refused caps are offered with each buffer. */
static gchar *
refuse_caps (const gchar *launch, const gchar *caps_str, gsize frame_bytes, const gchar *needle)
{
  GstHarness *h = gst_harness_new_parse (launch);
  GstBus *bus = harness_bus (h);
  GstCaps *caps = gst_caps_from_string (caps_str);
  GstSegment seg;
  gchar *msg;
  g_autofree guint8 *zeros = g_malloc0 (frame_bytes);

  gst_harness_play (h);
  gst_harness_push_event (h, gst_event_new_stream_start ("rel"));
  gst_harness_push_event (h, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  msg = vp_rel_expect_error (bus, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION, needle);
  gst_segment_init (&seg, GST_FORMAT_TIME);
  gst_harness_push_event (h, gst_event_new_segment (&seg));
  for (guint k = 0; k < 3; k++)
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (zeros, frame_bytes)),
        GST_FLOW_NOT_NEGOTIATED);
  {
    GstMessage *again = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);

    fail_unless (again == NULL, "%s: the error was posted again", launch);
  }
  harness_done (h, bus);
  return msg;
}

GST_START_TEST (test_puppet_stream_mismatch)
{
  g_autofree gchar *bands = path_for ("bands.puppet");
  g_autoptr (VpPuppet) bp = vp_rel_bands_puppet (1);
  struct {
    const gchar *what, *launch;   /* launch: with " puppet=<bands puppet>" appended if bands */
    gboolean bands;
    const gchar *caps;
    gsize frame;
    const gchar *needle;
  } m[] = {
    { "voice dimension", "vpviterbi", TRUE,
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001", 32,
      "The puppet expects 4 voice features per frame, but the stream has 8." },
    { "voice kinds", "vpviterbi", TRUE,
      "application/x-vp-features,format=F32LE,n-dims=4,framerate=30000/1001,kinds=lpc", 16,
      "The puppet was trained on the voice features \"bands\", but the stream carries \"lpc\"." },
    { "feature rate", "vpviterbi", TRUE,
      "application/x-vp-features,format=F32LE,n-dims=4,framerate=25/1", 16,
      "The puppet was trained at 30000/1001 frames per second, but the voice features arrive at 25/1" },
    { "state count", "vpgeodesic puppet=builtin-split", FALSE,
      "application/x-vp-states,n-states=8,n-parts=1,posteriors=false,framerate=30000/1001", 4,
      "are vpviterbi and vpgeodesic using the same puppet?" },
    { "state rate", "vpgeodesic puppet=builtin", FALSE,
      "application/x-vp-states,n-states=8,n-parts=1,posteriors=false,framerate=60/1", 4,
      "The states arrive at 60/1 frames per second, but the puppet was trained at 30000/1001." },
    { "posteriors missing", "vpgeodesic puppet=builtin weighted=true", FALSE,
      "application/x-vp-states,n-states=8,n-parts=1,posteriors=false,framerate=30000/1001", 4,
      "Posterior-weighted synthesis needs state posteriors" },
  };

  vp_rel_save (bp, bands);
  for (guint i = 0; i < G_N_ELEMENTS (m); i++) {
    g_autofree gchar *launch = m[i].bands ? g_strdup_printf ("%s puppet=%s", m[i].launch, bands)
        : g_strdup (m[i].launch);
    g_autofree gchar *msg = refuse_caps (launch, m[i].caps, m[i].frame, m[i].needle);

    g_print ("  %-30s %s\n", m[i].what, msg);
  }
  g_unlink (bands);
}
GST_END_TEST;

/* Downstream wants another face layout (or point count) than the puppet's. */
GST_START_TEST (test_face_layout_mismatch)
{
  const gchar *sinks[] = {
    "application/x-vp-face,layout=mouth",
    "application/x-vp-face,n-points=20",
  };

  for (guint i = 0; i < G_N_ELEMENTS (sinks); i++) {
    GstHarness *h = gst_harness_new_parse ("vpgeodesic puppet=builtin");
    GstBus *bus = harness_bus (h);
    g_autofree gchar *msg = NULL;
    GstCaps *caps;

    gst_harness_set_sink_caps_str (h, sinks[i]);
    gst_harness_play (h);
    gst_harness_push_event (h, gst_event_new_stream_start ("rel"));
    caps = gst_caps_from_string (
        "application/x-vp-states,n-states=8,n-parts=1,posteriors=false,framerate=30000/1001");
    gst_harness_push_event (h, gst_event_new_caps (caps));
    gst_caps_unref (caps);
    msg = vp_rel_expect_error (bus, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION,
        "Downstream does not accept 68-point faces in the \"ibug68\" layout at any frame rate");
    g_print ("  %-30s %s\n", sinks[i], msg);
    /* the refusal depended on downstream: once downstream takes the faces
     * (a reconfigure), the same state stream goes through, without a new error */
    {
      GstSegment seg;
      guint32 st = 3;
      GstBuffer *b = gst_buffer_new_memdup (&st, sizeof st);

      gst_segment_init (&seg, GST_FORMAT_TIME);
      gst_harness_push_event (h, gst_event_new_segment (&seg));
      gst_harness_set_sink_caps_str (h, "application/x-vp-face");
      GST_BUFFER_PTS (b) = 0;
      fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
      fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
      fail_unless_equals_int (gst_harness_buffers_received (h), 1);
      fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR) == NULL);
    }
    harness_done (h, bus);
  }
}
GST_END_TEST;

/* Through vpfeatures, a puppet that wants other features makes the front end
 * fail negotiation (it cannot produce what vpviterbi accepts). */
GST_START_TEST (test_features_cannot_match_puppet)
{
  g_autofree gchar *bands = path_for ("bands2.puppet");
  g_autoptr (VpPuppet) bp = vp_rel_bands_puppet (1);
  g_autofree gchar *desc = NULL, *msg = NULL;
  GstElement *pipe;
  GstMessage *m;
  GstBus *bus;

  vp_rel_save (bp, bands);
  /* kinds=lpc gives 19 dimensions; the puppet wants 4 */
  desc = g_strdup_printf ("audiotestsrc num-buffers=20 ! audio/x-raw,format=F32LE,rate=16000,"
      "channels=1 ! vpfeatures kinds=lpc ! vpviterbi puppet=%s ! fakesink", bands);
  pipe = gst_parse_launch (desc, NULL);
  m = vp_rel_run (pipe, 60);
  fail_unless (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR);
  gst_message_unref (m);
  gst_element_set_state (pipe, GST_STATE_NULL);
  /* the pipeline's bus had the error: check it again on a fresh run */
  gst_object_unref (pipe);
  pipe = gst_parse_launch (desc, NULL);
  bus = gst_element_get_bus (pipe);
  gst_element_set_state (pipe, GST_STATE_PLAYING);
  m = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND, GST_MESSAGE_ERROR | GST_MESSAGE_EOS);
  fail_unless (m != NULL && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR);
  {
    GError *err = NULL;

    gst_message_parse_error (m, &err, NULL);
    fail_unless (g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION), "%s",
        err->message);
    vp_rel_assert_human (err->message);
    g_print ("  %-30s %s\n", "front end vs puppet", err->message);
    g_error_free (err);
  }
  gst_message_unref (m);
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (pipe);
  g_unlink (bands);
}
GST_END_TEST;

/* ---- known bugs (docs/reliability.md; meson registers them should_fail) ------ */

/* The element prefixes the library's message, which already names the file:
 * 'Could not load the puppet "/x/a.puppet": /x/a.puppet: corrupt: ...'. */
GST_START_TEST (test_bug_path_twice)
{
  g_autofree gchar *path = path_for ("twice.puppet");
  g_autoptr (GBytes) b = c_bit_flip ();
  g_autofree gchar *msg = NULL;
  const gchar *first;

  vp_rel_write_bytes (path, b);
  msg = refuse ("vpviterbi", path, GST_RESOURCE_ERROR_OPEN_READ, "checksum mismatch");
  first = strstr (msg, path);
  fail_unless (first != NULL);
  fail_unless (strstr (first + strlen (path), path) == NULL, "the path appears twice: %s", msg);
  g_unlink (path);
}
GST_END_TEST;

/* No puppet set: the message shows an empty file name; the hint to set the
 * property is only in the debug details. */
GST_START_TEST (test_bug_unset_puppet_message)
{
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  GstBus *bus = gst_bus_new ();
  g_autofree gchar *msg = NULL;

  gst_element_set_bus (e, bus);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  msg = vp_rel_expect_error (bus, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND, NULL);
  fail_unless (strstr (msg, "\"\"") == NULL && strstr (msg, "'puppet'") != NULL,
      "the message does not say to set the puppet property: %s", msg);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
}
GST_END_TEST;

static void
setup (void)
{
  tmpdir = vp_rel_tmpdir ();
}

static void
teardown (void)
{
  vp_rel_rmtree (tmpdir);
  g_clear_pointer (&tmpdir, g_free);
}

static Suite *
bad_puppets_suite (void)
{
  Suite *s = suite_create ("bad-puppets");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_bad_puppet_matrix);
  tcase_add_test (tc, test_bad_puppet_library_codes);
  tcase_add_test (tc, test_no_puppet_property);
  tcase_add_test (tc, test_unreadable_puppet);
  tcase_add_test (tc, test_bad_puppet_in_pipeline);
  tcase_add_test (tc, test_puppet_stream_mismatch);
  tcase_add_test (tc, test_face_layout_mismatch);
  tcase_add_test (tc, test_features_cannot_match_puppet);

  tc = tcase_create ("bug-path-twice");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_bug_path_twice);
  suite_add_tcase (s, tc);
  tc = tcase_create ("bug-unset-puppet-message");
  tcase_add_test (tc, test_bug_unset_puppet_message);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (bad_puppets);
