/* voicepuppet — launch lines run to EOS, in-process and through the real
 * gst-launch-1.0 (after gst-plugins-base tests/check/pipelines/simple-launch-lines.c). */
#include <gst/check/gstcheck.h>
#include <glib/gstdio.h>

#include "model/vp-puppet.h"
#include "model/vp-sample.h"
#include "vp-caps.h"

typedef struct {
  gchar *dir, *features, *puppet, *face;
  guint T;
} Files;

static void
files_setup (Files *f, guint T)
{
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  g_autofree float *feat = g_new (float, (gsize) T * 8);
  GError *err = NULL;

  fail_unless (vp_puppet_validate (pp, NULL));
  f->T = T;
  f->dir = g_dir_make_tmp ("vp-launch-XXXXXX", &err);
  fail_unless (f->dir != NULL);
  f->features = g_build_filename (f->dir, "voice.f32", NULL);
  f->puppet = g_build_filename (f->dir, "builtin.puppet", NULL);
  f->face = g_build_filename (f->dir, "face.f32", NULL);
  vp_puppet_sample_voice (pp, 1, T, feat, NULL);
  fail_unless (g_file_set_contents (f->features, (const gchar *) feat,
          (gssize) (sizeof (float) * T * 8), NULL));
  fail_unless (vp_puppet_save (pp, f->puppet, &err), "%s", err ? err->message : "");
}

static void
files_teardown (Files *f)
{
  g_unlink (f->features);
  g_unlink (f->puppet);
  g_unlink (f->face);
  g_rmdir (f->dir);
  g_free (f->features);
  g_free (f->puppet);
  g_free (f->face);
  g_free (f->dir);
}

static gchar *
launch_line (const Files *f)
{
  return g_strdup_printf ("filesrc location=%s blocksize=%u ! "
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001 ! "
      "vpviterbi puppet=%s ! vpgeodesic puppet=%s ! filesink location=%s",
      f->features, 8 * 4 * 10, f->puppet, f->puppet, f->face);
}

static void
check_face_file (const Files *f)
{
  g_autofree gchar *data = NULL;
  gsize len = 0;
  gsize frame = sizeof (VpFaceHeader) + 68 * 8;

  fail_unless (g_file_get_contents (f->face, &data, &len, NULL));
  fail_unless_equals_uint64 (len, f->T * frame);
  for (guint t = 0; t < f->T; t++) {
    const VpFaceHeader *hdr = (const VpFaceHeader *) (data + t * frame);

    fail_unless (hdr->flags & VP_FACE_FLAG_FOUND);
  }
}

GST_START_TEST (test_launch_in_process)
{
  Files f;
  g_autofree gchar *line = NULL;
  GstElement *pipeline;
  GstMessage *msg;
  GstBus *bus;

  files_setup (&f, 150);
  line = launch_line (&f);
  pipeline = gst_parse_launch (line, NULL);
  fail_unless (pipeline != NULL);
  bus = gst_element_get_bus (pipeline);
  fail_unless (gst_element_set_state (pipeline, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND, GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (msg != NULL && GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS);
  gst_message_unref (msg);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (pipeline);
  check_face_file (&f);
  files_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_gst_launch_binary)
{
  Files f;
  g_autofree gchar *line = NULL, *cmd = NULL, *out = NULL, *err = NULL;
  gint status = -1;

  files_setup (&f, 90);
  line = launch_line (&f);
  cmd = g_strdup_printf ("gst-launch-1.0 -q %s", line);
  fail_unless (g_spawn_command_line_sync (cmd, &out, &err, &status, NULL));
  fail_unless (g_spawn_check_wait_status (status, NULL), "gst-launch-1.0 failed: %s", err);
  check_face_file (&f);
  files_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_gst_launch_reports_bad_puppet)
{
  Files f;
  g_autofree gchar *line = NULL, *cmd = NULL, *out = NULL, *err = NULL, *bad = NULL;
  gint status = 0;

  files_setup (&f, 10);
  bad = g_build_filename (f.dir, "face.f32", NULL);
  fail_unless (g_file_set_contents (bad, "not a puppet", -1, NULL));
  cmd = g_strdup_printf ("gst-launch-1.0 -q filesrc location=%s ! "
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001 ! "
      "vpviterbi puppet=%s ! fakesink", f.features, bad);
  fail_unless (g_spawn_command_line_sync (cmd, &out, &err, &status, NULL));
  fail_if (g_spawn_check_wait_status (status, NULL), "gst-launch-1.0 accepted a bad puppet");
  fail_unless (strstr (out, "Could not load the puppet") != NULL
      || strstr (err, "Could not load the puppet") != NULL, "stdout: %s\nstderr: %s", out, err);
  files_teardown (&f);
}
GST_END_TEST;

static Suite *
launch_suite (void)
{
  Suite *s = suite_create ("launch");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_launch_in_process);
  tcase_add_test (tc, test_gst_launch_binary);
  tcase_add_test (tc, test_gst_launch_reports_bad_puppet);
  return s;
}

GST_CHECK_MAIN (launch);
