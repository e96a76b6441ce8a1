/* voicepuppet reliability — unreadable portraits and image points through
 * facewarp (issue 9, docs/reliability.md "Portraits"). Each broken file
 * makes NULL→READY fail with one GStreamer error of the documented domain
 * and code and a human message naming the file; nothing crashes, hangs, or
 * allocates the gigabytes a forged image header asks for. */
#include "vp-rel-util.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>

#include "cv/vp-cv-image.h"

#define ASTRONAUT "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"

static gchar *tmpdir, *points_file;

static guint32
crc32_png (const guint8 *p, gsize n)
{
  guint32 c = 0xffffffffu;

  for (gsize i = 0; i < n; i++) {
    c ^= p[i];
    for (guint k = 0; k < 8; k++)
      c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1)));
  }
  return c ^ 0xffffffffu;
}

static void
put32 (guint8 *p, guint32 v)
{
  p[0] = v >> 24;
  p[1] = v >> 16;
  p[2] = v >> 8;
  p[3] = v;
}

/* A PNG signature and a valid IHDR chunk for w × h RGB, then `tail` bytes
 * of an IDAT chunk that never completes. */
static GBytes *
png_header (guint32 w, guint32 h, gsize tail)
{
  GByteArray *a = g_byte_array_new ();
  guint8 ihdr[4 + 4 + 13 + 4];
  static const guint8 sig[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };

  g_byte_array_append (a, sig, 8);
  put32 (ihdr, 13);
  memcpy (ihdr + 4, "IHDR", 4);
  put32 (ihdr + 8, w);
  put32 (ihdr + 12, h);
  ihdr[16] = 8;      /* bit depth */
  ihdr[17] = 2;      /* RGB */
  ihdr[18] = ihdr[19] = ihdr[20] = 0;
  put32 (ihdr + 21, crc32_png (ihdr + 4, 17));
  g_byte_array_append (a, ihdr, sizeof ihdr);
  if (tail > 0) {
    guint8 idat[8] = { 0 };
    g_autofree guint8 *junk = g_malloc0 (tail);

    put32 (idat, (guint32) (tail + 1000));
    memcpy (idat + 4, "IDAT", 4);
    g_byte_array_append (a, idat, 8);
    g_byte_array_append (a, junk, (guint) tail);
  }
  return g_byte_array_free_to_bytes (a);
}

typedef struct {
  const gchar *name;
  GBytes *(*make) (void);        /* NULL: see `special` */
  gint code;
  const gchar *needle;
  gboolean known_bug;            /* message not (yet) a human sentence: checked raw */
} Portrait;

static GBytes *p_empty (void) { return g_bytes_new (NULL, 0); }
static const gchar text_junk[] = "hello, I am not a picture\n";
static GBytes *p_text (void) { return g_bytes_new_static (text_junk, sizeof text_junk - 1); }
static GBytes *p_header_only (void) { return png_header (512, 512, 0); }
static GBytes *p_no_data (void) { return png_header (512, 512, 200); }
static GBytes *p_giant (void) { return png_header (100000, 100000, 200); }
static GBytes *p_zero_size (void) { return png_header (0, 0, 200); }
static const gchar jpeg_junk[] = "\xff\xd8\xff\xe0\0\x10JFIF\0\x01\x01";
static GBytes *p_jpeg_junk (void) { return g_bytes_new_static (jpeg_junk, sizeof jpeg_junk - 1); }

static GBytes *
p_truncated (void)
{
  gchar *data = NULL;
  gsize len = 0;

  fail_unless (g_file_get_contents (ASTRONAUT, &data, &len, NULL));
  return g_bytes_new_take (data, len / 3);
}

static GBytes *
p_tiny (void)
{
  /* a valid 8 × 8 PNG: the astronaut's points do not fit in it */
  VpRgbaImage *img = vp_rgba_image_new (8, 8);
  g_autofree gchar *path = g_build_filename (tmpdir, "tiny-src.png", NULL);
  gchar *data = NULL;
  gsize len = 0;

  fail_unless (img != NULL);
  memset (img->data, 128, (gsize) img->stride * 8);
  fail_unless (vp_cv_image_save_png (img, path, NULL));
  vp_rgba_image_free (img);
  fail_unless (g_file_get_contents (path, &data, &len, NULL));
  g_unlink (path);
  return g_bytes_new_take (data, len);
}

#define OPEN GST_RESOURCE_ERROR_OPEN_READ
static const Portrait portraits[] = {
  { "missing.png", NULL, GST_RESOURCE_ERROR_NOT_FOUND, "Could not find the portrait", FALSE },
  { "directory.png", NULL, OPEN, "Is a directory", FALSE },
  { "empty.png", p_empty, OPEN, "the file is empty", FALSE },
  { "text.png", p_text, OPEN, "not a PNG or JPEG", FALSE },
  { "header-only.png", p_header_only, OPEN, "Could not read the portrait", FALSE },
  { "no-pixel-data.png", p_no_data, OPEN, "Could not read the portrait", FALSE },
  { "giant-header.png", p_giant, OPEN, "more than the 16384 pixels per side supported", FALSE },
  { "zero-size.png", p_zero_size, OPEN, "Could not read the portrait", FALSE },
  { "jpeg-junk.jpg", p_jpeg_junk, OPEN, "Could not read the portrait", FALSE },
  { "truncated.png", p_truncated, OPEN, "Could not read the portrait", FALSE },
  { "tiny.png", p_tiny, GST_RESOURCE_ERROR_SETTINGS, "do not fit the portrait", FALSE },
};

/* The first error on bus (domain, code, needle) without the human check. */
static gchar *
expect_error_raw (GstBus *bus, gint code, const gchar *needle)
{
  GstMessage *m = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  GError *err = NULL;
  gchar *text;

  fail_unless (m != NULL);
  gst_message_parse_error (m, &err, NULL);
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, code), "%s", err->message);
  fail_unless (strstr (err->message, needle) != NULL, "%s", err->message);
  text = g_strdup (err->message);
  g_error_free (err);
  gst_message_unref (m);
  return text;
}

static gboolean raw_messages = FALSE;

static gchar *
refuse (const gchar *props, gint code, const gchar *needle, gint64 *usec)
{
  g_autofree gchar *desc = g_strdup_printf ("facewarp %s", props);
  GstElement *e = gst_parse_launch (desc, NULL);
  GstBus *bus = gst_bus_new ();
  gint64 t0 = g_get_monotonic_time ();
  gchar *msg;

  fail_unless (e != NULL);
  gst_element_set_bus (e, bus);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  *usec = g_get_monotonic_time () - t0;
  msg = raw_messages ? expect_error_raw (bus, code, needle)
      : vp_rel_expect_error (bus, GST_RESOURCE_ERROR, code, needle);
  fail_unless_equals_int (vp_rel_count_messages (bus, GST_MESSAGE_ERROR), 0);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  return msg;
}

GST_START_TEST (test_unreadable_portraits)
{
  if (!g_file_test (ASTRONAUT, G_FILE_TEST_EXISTS)) {
    g_print ("  %s missing (Debian python3-skimage): skipped\n", ASTRONAUT);
    return;
  }
  for (guint i = 0; i < G_N_ELEMENTS (portraits); i++) {
    const Portrait *c = &portraits[i];
    g_autofree gchar *path = g_build_filename (tmpdir, c->name, NULL);
    g_autofree gchar *props = NULL, *msg = NULL;
    gsize rss0 = vp_rel_rss_kib ();
    gint64 us;

    if (c->make != NULL) {
      GBytes *b = c->make ();

      vp_rel_write_bytes (path, b);
      g_bytes_unref (b);
    } else if (strstr (c->name, "directory") != NULL) {
      g_mkdir (path, 0755);
    }
    props = g_strdup_printf ("image=%s image-points=%s", path, points_file);
    raw_messages = c->known_bug;
    msg = refuse (props, c->code, c->needle, &us);
    raw_messages = FALSE;
    fail_unless (strstr (msg, c->name) != NULL, "the message does not name the file: %s", msg);
    /* no forged header makes it allocate the image it announces */
    fail_unless (vp_rel_rss_kib () < rss0 + 200 * 1024, "%s: RSS grew from %zu to %zu KiB",
        c->name, rss0, vp_rel_rss_kib ());
    g_print ("  %-20s %5.0f ms  %s%s\n", c->name, us / 1e3, msg,
        c->known_bug ? "  [known bug: not a human sentence]" : "");
    if (strstr (c->name, "directory") != NULL)
      g_rmdir (path);
    else
      g_unlink (path);
  }
}
GST_END_TEST;

/* The image-points file: missing, empty, malformed lines, too few or too
 * many points, NUL bytes, non-numbers, and points of another image. */
GST_START_TEST (test_bad_image_points)
{
  static const struct { const gchar *name, *text; gint code; const gchar *needle; } c[] = {
    { "empty.points", "", OPEN, "lists 0 points" },
    { "words.points", "ten twenty\n", OPEN, "line 1" },
    { "one-number.points", "10\n", OPEN, "line 1" },
    { "three-numbers.points", "10 20 30\n", OPEN, "line 1" },
    { "nan.points", "nan nan\n", OPEN, "line 1" },
    { "inf.points", "inf 1\n", OPEN, "line 1" },
    { "huge.points", "1e400 1\n", OPEN, "line 1" },
    { "few.points", "1 2\n3 4\n", OPEN, "lists 2 points" },
    { "nul.points", "1 2\n\0\n", OPEN, "NUL" },
    { "cr-inside.points", "1\r2\n", OPEN, "carriage return" },
  };

  if (!g_file_test (ASTRONAUT, G_FILE_TEST_EXISTS))
    return;
  for (guint i = 0; i < G_N_ELEMENTS (c); i++) {
    g_autofree gchar *path = g_build_filename (tmpdir, c[i].name, NULL);
    g_autofree gchar *props = g_strdup_printf ("image=%s image-points=%s", ASTRONAUT, path);
    g_autofree gchar *msg = NULL;
    gsize len = strlen (c[i].text);
    gint64 us;

    if (strcmp (c[i].name, "nul.points") == 0)
      len = 6;
    vp_rel_write (path, c[i].text, len);
    msg = refuse (props, c[i].code, c[i].needle, &us);
    fail_unless (strstr (msg, c[i].name) != NULL, "%s", msg);
    g_print ("  %-22s %s\n", c[i].name, msg);
    g_unlink (path);
  }
  /* 69 points */
  {
    g_autofree gchar *path = g_build_filename (tmpdir, "many.points", NULL);
    g_autofree gchar *props = g_strdup_printf ("image=%s image-points=%s", ASTRONAUT, path);
    g_autofree gchar *msg = NULL;
    GString *s = g_string_new (NULL);
    gint64 us;

    for (guint i = 0; i < 69; i++)
      g_string_append_printf (s, "%u %u\n", 100 + i, 100 + i);
    vp_rel_write (path, s->str, s->len);
    g_string_free (s, TRUE);
    msg = refuse (props, OPEN, "more than 68 points", &us);
    g_print ("  %-22s %s\n", "many.points", msg);
    g_unlink (path);
  }
}
GST_END_TEST;

/* A forged header asking for 10^10 pixels: a human sentence, not OpenCV's
 * multi-line assertion dump (fixed; was a known bug). */
GST_START_TEST (test_bug_opencv_message)
{
  g_autofree gchar *path = g_build_filename (tmpdir, "giant.png", NULL);
  g_autofree gchar *props = g_strdup_printf ("image=%s image-points=%s", path, points_file);
  g_autofree gchar *msg = NULL;
  GBytes *b = p_giant ();
  gint64 us;

  vp_rel_write_bytes (path, b);
  g_bytes_unref (b);
  msg = refuse (props, OPEN, "Could not read the portrait", &us);
}
GST_END_TEST;

/* Known bug (lib/cv/vp-cv-image.cpp vp_cv_image_load(), lib/face/vp-mesh.c
 * vp_mesh_points_load(): both read with g_file_get_contents() before looking
 * at the file): a FIFO nobody writes to, given as the portrait or as the
 * image points, blocks NULL→READY forever. It must be refused as not a
 * regular file, like the puppet loader does (RESOURCE / OPEN_READ, naming
 * the file). So that the bug cannot hang the test, a helper opens and closes
 * the FIFO's write end after 2 s: the blocked reader then sees an empty file
 * and the message is the wrong one. (/dev/zero is not tried: it is read
 * until memory runs out.) */
typedef struct {
  const gchar *path;
  gint stop;
} Unblocker;

static gpointer
unblock_fifo (gpointer data)
{
  Unblocker *u = data;

  g_usleep (2 * G_USEC_PER_SEC);
  /* O_NONBLOCK: fails (ENXIO) while nobody reads, so this never blocks */
  while (!g_atomic_int_get (&u->stop)) {
    int fd = open (u->path, O_WRONLY | O_NONBLOCK);

    if (fd >= 0) {
      close (fd);
      g_usleep (50 * 1000);
    } else {
      g_usleep (20 * 1000);
    }
  }
  return NULL;
}

static gchar *
refuse_fifo (const gchar *fifo, const gchar *props)
{
  Unblocker u = { fifo, 0 };
  GThread *t = g_thread_new ("unblock", unblock_fifo, &u);
  gchar *msg;
  gint64 us;

  raw_messages = TRUE;
  msg = refuse (props, OPEN, "portrait.fifo", &us);
  raw_messages = FALSE;
  g_atomic_int_set (&u.stop, 1);
  g_thread_join (t);
  return msg;
}

GST_START_TEST (test_bug_not_regular_file)
{
  g_autofree gchar *fifo = g_build_filename (tmpdir, "portrait.fifo", NULL);
  g_autofree gchar *props = NULL, *m1 = NULL, *m2 = NULL;

  fail_unless (mkfifo (fifo, 0644) == 0, "mkfifo: %s", g_strerror (errno));
  props = g_strdup_printf ("image=%s image-points=%s", fifo, points_file);
  m1 = refuse_fifo (fifo, props);
  g_print ("  %-22s %s\n", "portrait FIFO", m1);
  g_free (props);
  props = g_strdup_printf ("image=%s image-points=%s", ASTRONAUT, fifo);
  m2 = refuse_fifo (fifo, props);
  g_print ("  %-22s %s\n", "image-points FIFO", m2);
  g_unlink (fifo);
  /* a failing check skips the teardown: leave nothing in /tmp */
  vp_rel_rmtree (tmpdir);
  fail_unless (strstr (m1, "is not a regular file") != NULL, "portrait FIFO: %s", m1);
  fail_unless (strstr (m2, "is not a regular file") != NULL, "image-points FIFO: %s", m2);
}
GST_END_TEST;

static void
setup (void)
{
  tmpdir = vp_rel_tmpdir ();
  points_file = g_build_filename (g_getenv ("VP_SOURCE_ROOT") ? g_getenv ("VP_SOURCE_ROOT") : ".",
      "tests", "data", "astronaut.points", NULL);
}

static void
teardown (void)
{
  vp_rel_rmtree (tmpdir);
  g_clear_pointer (&tmpdir, g_free);
  g_clear_pointer (&points_file, g_free);
}

static Suite *
portraits_suite (void)
{
  Suite *s = suite_create ("portraits");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_unreadable_portraits);
  tcase_add_test (tc, test_bad_image_points);

  tc = tcase_create ("bug-opencv-message");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_bug_opencv_message);
  suite_add_tcase (s, tc);

  tc = tcase_create ("bug-not-regular-file");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_bug_not_regular_file);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (portraits);
