/* voicepuppet reliability tests — shared helpers (issue 9, docs/reliability.md).
 *
 * Temporary directories, a check that an error message is a human sentence,
 * puppets made for the tests (the built-in one, and one whose voice side
 * matches `vpfeatures kinds=bands` so audio can run through the whole chain),
 * deterministic speech-like test audio, pipelines run to EOS, and the
 * process's resident memory. */
#pragma once

#include <math.h>
#include <string.h>
#include <stdio.h>
#include <unistd.h>

#include <gst/gst.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <glib/gstdio.h>

#include "audio/vp-features.h"
#include "model/vp-puppet.h"
#include "model/vp-sample.h"
#include "vp-caps.h"
#include "vp-rel-data.h"
#include "../elements/vp-test-util.h"

#define VP_REL_AUDIO_CAPS "audio/x-raw,format=F32LE,layout=interleaved,channels=1,rate=16000"

/* Long variants (minutes of audio) only when asked for. */
static inline gboolean
vp_rel_full (void)
{
  const gchar *v = g_getenv ("VP_RELIABILITY_FULL");

  return v != NULL && *v != '\0' && strcmp (v, "0") != 0;
}

static inline gboolean
vp_rel_light (void)
{
  return g_getenv ("VP_TEST_LIGHT") != NULL;
}

/* ---- temporary files ------------------------------------------------------ */

static inline gchar *
vp_rel_tmpdir (void)
{
  GError *err = NULL;
  gchar *dir = g_dir_make_tmp ("vp-rel-XXXXXX", &err);

  fail_unless (dir != NULL, "g_dir_make_tmp: %s", err ? err->message : "?");
  return dir;
}

static inline void
vp_rel_rmtree (const gchar *dir)
{
  GDir *d = g_dir_open (dir, 0, NULL);
  const gchar *name;

  while (d != NULL && (name = g_dir_read_name (d)) != NULL) {
    gchar *path = g_build_filename (dir, name, NULL);

    if (g_file_test (path, G_FILE_TEST_IS_DIR) && !g_file_test (path, G_FILE_TEST_IS_SYMLINK)) {
      g_chmod (path, 0755);
      vp_rel_rmtree (path);
    } else {
      g_unlink (path);
    }
    g_free (path);
  }
  if (d != NULL)
    g_dir_close (d);
  g_rmdir (dir);
}

static inline guint
vp_rel_count_entries (const gchar *dir)
{
  GDir *d = g_dir_open (dir, 0, NULL);
  guint n = 0;

  fail_unless (d != NULL);
  while (g_dir_read_name (d) != NULL)
    n++;
  g_dir_close (d);
  return n;
}

static inline void
vp_rel_write (const gchar *path, const void *data, gsize len)
{
  GError *err = NULL;

  fail_unless (g_file_set_contents (path, data, (gssize) len, &err), "%s",
      err ? err->message : "?");
}

static inline void
vp_rel_write_bytes (const gchar *path, GBytes *bytes)
{
  gsize len;
  const void *data = g_bytes_get_data (bytes, &len);

  vp_rel_write (path, data, len);
}

/* ---- messages ---------------------------------------------------------------- */

/* An error message meant for people: valid UTF-8, starts with a capital
 * letter, at least four words, and no programmer residue (unexpanded format
 * directives, "(null)", C identifiers, GLib/GStreamer enum names). */
static inline void
vp_rel_assert_human (const gchar *msg)
{
  guint words = 0;
  gboolean in_word = FALSE;

  fail_unless (msg != NULL, "no message");
  fail_unless (g_utf8_validate (msg, -1, NULL), "message is not UTF-8");
  fail_unless (g_unichar_isupper (g_utf8_get_char (msg)), "message does not start with a capital: %s",
      msg);
  for (const gchar *p = msg; *p; p++) {
    gboolean space = *p == ' ';

    if (!space && !in_word)
      words++;
    in_word = !space;
  }
  fail_unless (words >= 4, "message is not a sentence: %s", msg);
  fail_if (strstr (msg, "(null)") != NULL, "message has (null): %s", msg);
  fail_if (strstr (msg, "%s") != NULL || strstr (msg, "%d") != NULL || strstr (msg, "%u") != NULL,
      "unexpanded format in: %s", msg);
  fail_if (strstr (msg, "GST_") != NULL || strstr (msg, "VP_ERROR") != NULL
      || strstr (msg, "G_FILE_ERROR") != NULL || strstr (msg, "vp_") != NULL
      || strstr (msg, "gst_") != NULL, "identifier in message: %s", msg);
  fail_if (strchr (msg, '\n') != NULL, "multi-line message: %s", msg);
}

/* Pops the first error on bus, checks domain/code, a human message and that
 * it contains `needle` (if not NULL). Returns the message (g_free). */
static inline gchar *
vp_rel_expect_error (GstBus *bus, GQuark domain, gint code, const gchar *needle)
{
  GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  GError *err = NULL;
  gchar *dbg = NULL, *text;

  fail_unless (msg != NULL, "no error on the bus (expected %s %d \"%s\")",
      g_quark_to_string (domain), code, needle ? needle : "");
  gst_message_parse_error (msg, &err, &dbg);
  fail_unless (err->domain == domain && err->code == code,
      "expected %s %d, got %s %d: %s", g_quark_to_string (domain), code,
      g_quark_to_string (err->domain), err->code, err->message);
  vp_rel_assert_human (err->message);
  if (needle != NULL)
    fail_unless (strstr (err->message, needle) != NULL, "\"%s\" not in \"%s\"", needle,
        err->message);
  GST_INFO ("error as expected: %s (%s)", err->message, dbg);
  text = g_strdup (err->message);
  g_error_free (err);
  g_free (dbg);
  gst_message_unref (msg);
  return text;
}

static inline guint
vp_rel_count_messages (GstBus *bus, GstMessageType type)
{
  GstMessage *m;
  guint n = 0;

  while ((m = gst_bus_pop_filtered (bus, type)) != NULL) {
    n++;
    gst_message_unref (m);
  }
  return n;
}

static inline void
vp_rel_write_wav (const gchar *path, double seconds, gboolean pauses)
{
  gsize n = (gsize) (seconds * VP_REL_RATE), bytes = n * 4;
  guint8 *buf = g_malloc (44 + bytes);
  guint32 u;
  guint16 h;

  memcpy (buf, "RIFF", 4);
  u = GUINT32_TO_LE ((guint32) (36 + bytes));
  memcpy (buf + 4, &u, 4);
  memcpy (buf + 8, "WAVEfmt ", 8);
  u = GUINT32_TO_LE (16);
  memcpy (buf + 16, &u, 4);
  h = GUINT16_TO_LE (3);                    /* IEEE float */
  memcpy (buf + 20, &h, 2);
  h = GUINT16_TO_LE (1);
  memcpy (buf + 22, &h, 2);
  u = GUINT32_TO_LE (VP_REL_RATE);
  memcpy (buf + 24, &u, 4);
  u = GUINT32_TO_LE (VP_REL_RATE * 4);
  memcpy (buf + 28, &u, 4);
  h = GUINT16_TO_LE (4);
  memcpy (buf + 32, &h, 2);
  h = GUINT16_TO_LE (32);
  memcpy (buf + 34, &h, 2);
  memcpy (buf + 36, "data", 4);
  u = GUINT32_TO_LE ((guint32) bytes);
  memcpy (buf + 40, &u, 4);
  vp_rel_audio (0, n, pauses, (float *) (buf + 44));
#if G_BYTE_ORDER == G_BIG_ENDIAN
  for (gsize k = 0; k < n; k++) {
    guint32 *w = (guint32 *) (buf + 44) + k;
    *w = GUINT32_SWAP_LE_BE (*w);
  }
#endif
  vp_rel_write (path, buf, 44 + bytes);
  g_free (buf);
}

/* ---- puppets ----------------------------------------------------------------- */

static inline VpPuppet *
vp_rel_builtin (guint parts)
{
  VpPuppet *pp = vp_puppet_new_builtin (parts);

  fail_unless (vp_puppet_validate (pp, NULL));
  return pp;
}

static inline void
vp_rel_save (const VpPuppet *pp, const gchar *path)
{
  GError *err = NULL;

  fail_unless (vp_puppet_save (pp, path, &err), "%s", err ? err->message : "?");
}

/* ---- pipelines --------------------------------------------------------------- */

/* Runs pipeline to EOS or ERROR (timeout in seconds); returns the message
 * (unref). The pipeline is left in PLAYING: set it to NULL afterwards. */
static inline GstMessage *
vp_rel_run (GstElement *pipeline, guint timeout_s)
{
  GstBus *bus = gst_element_get_bus (pipeline);
  GstMessage *msg;

  if (gst_element_set_state (pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
    gst_object_unref (bus);
    fail_unless (msg != NULL, "state change failed without an error message");
    return msg;
  }
  msg = gst_bus_timed_pop_filtered (bus, timeout_s * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  gst_object_unref (bus);
  fail_unless (msg != NULL, "no EOS or error after %u s (hang?)", timeout_s);
  return msg;
}

static inline void
vp_rel_assert_eos (GstMessage *msg)
{
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    GError *err = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &err, &dbg);
    fail ("error instead of EOS: %s (%s)", err->message, dbg);
  }
  fail_unless (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS);
}

/* Collects every buffer reaching a fakesink (signal-handoffs=true). */
typedef struct {
  GMutex lock;
  GPtrArray *bufs;
} VpRelCollect;

static inline void
vp_rel_collect_handoff (GstElement *sink, GstBuffer *buf, GstPad *pad, gpointer data)
{
  VpRelCollect *c = data;

  g_mutex_lock (&c->lock);
  g_ptr_array_add (c->bufs, gst_buffer_ref (buf));
  g_mutex_unlock (&c->lock);
}

static inline void
vp_rel_collect_init (VpRelCollect *c)
{
  g_mutex_init (&c->lock);
  c->bufs = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
}

static inline void
vp_rel_collect_clear (VpRelCollect *c)
{
  g_ptr_array_unref (c->bufs);
  g_mutex_clear (&c->lock);
}

/* Connects the collector to the fakesink named `name` in pipeline. */
static inline void
vp_rel_collect_attach (VpRelCollect *c, GstElement *pipeline, const gchar *name)
{
  GstElement *sink = gst_bin_get_by_name (GST_BIN (pipeline), name);

  fail_unless (sink != NULL, "no element %s", name);
  g_object_set (sink, "signal-handoffs", TRUE, NULL);
  g_signal_connect (sink, "handoff", G_CALLBACK (vp_rel_collect_handoff), c);
  gst_object_unref (sink);
}

/* Two buffer sequences with the same timestamps, offsets and bytes. */
static inline gboolean
vp_rel_same_buffers (GPtrArray *a, GPtrArray *b, guint *first_diff)
{
  guint n = MIN (a->len, b->len);

  for (guint i = 0; i < n; i++) {
    GstBuffer *x = g_ptr_array_index (a, i), *y = g_ptr_array_index (b, i);
    GstMapInfo mx, my;
    gboolean same;

    gst_buffer_map (x, &mx, GST_MAP_READ);
    gst_buffer_map (y, &my, GST_MAP_READ);
    same = GST_BUFFER_PTS (x) == GST_BUFFER_PTS (y) && GST_BUFFER_OFFSET (x) == GST_BUFFER_OFFSET (y)
        && mx.size == my.size && memcmp (mx.data, my.data, mx.size) == 0;
    gst_buffer_unmap (x, &mx);
    gst_buffer_unmap (y, &my);
    if (!same) {
      if (first_diff)
        *first_diff = i;
      return FALSE;
    }
  }
  if (first_diff)
    *first_diff = n;
  return a->len == b->len;
}

/* Every float of every x-vp-face buffer after the confidence (pose and
 * points) is finite. */
static inline gboolean
vp_rel_face_finite (GPtrArray *bufs)
{
  for (guint i = 0; i < bufs->len; i++) {
    GstMapInfo m;
    gboolean ok = TRUE;

    gst_buffer_map (g_ptr_array_index (bufs, i), &m, GST_MAP_READ);
    for (gsize k = 8; k + 4 <= m.size; k += 4) {
      float f;

      memcpy (&f, m.data + k, 4);
      ok &= isfinite (f);
    }
    gst_buffer_unmap (g_ptr_array_index (bufs, i), &m);
    if (!ok)
      return FALSE;
  }
  return TRUE;
}

/* Every face buffer's confidence is a number in [0, 1] (docs/caps.md). */
static inline gboolean
vp_rel_confidence_ok (GPtrArray *bufs, guint *bad)
{
  for (guint i = 0; i < bufs->len; i++) {
    float c = -1.0f;

    gst_buffer_extract (g_ptr_array_index (bufs, i), 4, &c, 4);
    if (!(c >= 0.0f && c <= 1.0f)) {
      if (bad)
        *bad = i;
      return FALSE;
    }
  }
  return TRUE;
}

