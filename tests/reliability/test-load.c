/* voicepuppet reliability — load: state changes while data flows, flushing
 * seeks, pipelines in parallel threads, many elements on one puppet file,
 * the puppet file replaced under a running pipeline (issue 9,
 * docs/reliability.md "Faults and load"). */
#include "vp-rel-util.h"
#include "vp-face-meta.h"

static gchar *tmpdir, *puppet_path, *wav_path;

#define WAV_SECONDS 6.0

static gchar *
file_chain (const gchar *sink_name)
{
  return g_strdup_printf ("filesrc location=%s ! wavparse ! audioconvert ! "
      "audio/x-raw,format=F32LE,channels=1,rate=16000 ! vpfeatures kinds=bands ! "
      "vpviterbi puppet=%s ! vpgeodesic puppet=%s ! fakesink name=%s sync=false",
      wav_path, puppet_path, puppet_path, sink_name);
}

/* The whole file through the chain, collected. */
static GPtrArray *
reference (void)
{
  g_autofree gchar *desc = file_chain ("out");
  GstElement *pipe = gst_parse_launch (desc, NULL);
  VpRelCollect c;
  GstMessage *m;
  GPtrArray *out;

  vp_rel_collect_init (&c);
  vp_rel_collect_attach (&c, pipe, "out");
  m = vp_rel_run (pipe, 120);
  vp_rel_assert_eos (m);
  gst_message_unref (m);
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (pipe);
  out = g_ptr_array_ref (c.bufs);
  vp_rel_collect_clear (&c);
  return out;
}

static guint
collected (VpRelCollect *c)
{
  guint n;

  g_mutex_lock (&c->lock);
  n = c->bufs->len;
  g_mutex_unlock (&c->lock);
  return n;
}

static void
expect_no_error (GstElement *pipe)
{
  GstBus *bus = gst_element_get_bus (pipe);
  GstMessage *m = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);

  if (m != NULL) {
    GError *err = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (m, &err, &dbg);
    fail ("error: %s (%s)", err->message, dbg);
  }
  gst_object_unref (bus);
}

/* ---- state changes ------------------------------------------------------------- */

/* Random walks over PLAYING/PAUSED/READY/NULL with short waits, while a live
 * source streams; every change succeeds, no error is posted, and data flows
 * again at the end. */
static void
state_walk (const gchar *desc, guint steps, guint32 seed)
{
  static const GstState states[] = { GST_STATE_NULL, GST_STATE_READY, GST_STATE_PAUSED,
    GST_STATE_PLAYING };
  GstElement *pipe = gst_parse_launch (desc, NULL);
  GRand *rand = g_rand_new_with_seed (seed);
  VpRelCollect c;
  guint before;
  gint64 deadline;

  fail_unless (pipe != NULL);
  vp_rel_collect_init (&c);
  vp_rel_collect_attach (&c, pipe, "out");
  fail_if (gst_element_set_state (pipe, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE);
  for (guint i = 0; i < steps; i++) {
    GstState target = states[g_rand_int_range (rand, 0, 4)];
    GstStateChangeReturn r = gst_element_set_state (pipe, target);

    fail_if (r == GST_STATE_CHANGE_FAILURE, "step %u: to %s failed", i,
        gst_element_state_get_name (target));
    /* live: PAUSED does not preroll; the rest completes at once */
    r = gst_element_get_state (pipe, NULL, NULL, 5 * GST_SECOND);
    fail_if (r == GST_STATE_CHANGE_FAILURE, "step %u: %s failed", i,
        gst_element_state_get_name (target));
    fail_if (r == GST_STATE_CHANGE_ASYNC && target != GST_STATE_PAUSED,
        "step %u: stuck on the way to %s", i, gst_element_state_get_name (target));
    g_usleep (g_rand_int_range (rand, 0, 40) * 1000);
    expect_no_error (pipe);
  }
  /* and it still works */
  before = collected (&c);
  fail_if (gst_element_set_state (pipe, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE);
  deadline = g_get_monotonic_time () + 20 * G_USEC_PER_SEC;
  while (collected (&c) < before + 15 && g_get_monotonic_time () < deadline)
    g_usleep (10000);
  fail_unless (collected (&c) >= before + 15, "no data after the state walk (%u, %u)", before,
      collected (&c));
  expect_no_error (pipe);
  fail_unless_equals_int (gst_element_set_state (pipe, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  g_print ("  %u state changes, %u frames out: %s\n", steps, collected (&c), desc);
  gst_object_unref (pipe);
  vp_rel_collect_clear (&c);
  g_rand_free (rand);
}

GST_START_TEST (test_state_changes_live)
{
  g_autofree gchar *fixed = g_strdup_printf ("audiotestsrc is-live=true samplesperbuffer=320 "
      "wave=pink-noise ! audio/x-raw,format=F32LE,channels=1,rate=16000 ! vpfeatures kinds=bands ! "
      "vpviterbi puppet=%s latency=300 ! vpgeodesic puppet=%s latency=300 ! "
      "fakesink name=out sync=true", puppet_path, puppet_path);
  g_autofree gchar *segment = g_strdup_printf ("audiotestsrc is-live=true samplesperbuffer=320 "
      "wave=ticks ! audio/x-raw,format=F32LE,channels=1,rate=16000 ! vpfeatures kinds=bands ! "
      "vpviterbi puppet=%s silence=200 ! vpgeodesic puppet=%s ! fakesink name=out sync=true",
      puppet_path, puppet_path);

  state_walk (fixed, vp_rel_light () ? 10 : 40, 1);
  state_walk (segment, vp_rel_light () ? 10 : 40, 2);
}
GST_END_TEST;

/* Non-live, as fast as the machine goes: a file through the chain with
 * state changes at random moments; no error, the last run reaches EOS. */
GST_START_TEST (test_state_changes_file)
{
  g_autofree gchar *desc = file_chain ("out");
  GstElement *pipe = gst_parse_launch (desc, NULL);
  GRand *rand = g_rand_new_with_seed (7);
  static const GstState states[] = { GST_STATE_NULL, GST_STATE_READY, GST_STATE_PAUSED,
    GST_STATE_PLAYING };
  GstMessage *m;
  VpRelCollect c;
  guint steps = vp_rel_light () ? 10 : 40;

  vp_rel_collect_init (&c);
  vp_rel_collect_attach (&c, pipe, "out");
  for (guint i = 0; i < steps; i++) {
    GstState target = states[g_rand_int_range (rand, 0, 4)];

    fail_if (gst_element_set_state (pipe, target) == GST_STATE_CHANGE_FAILURE);
    /* PAUSED prerolls on the first face frame, after the first utterance */
    fail_if (gst_element_get_state (pipe, NULL, NULL, 20 * GST_SECOND) != GST_STATE_CHANGE_SUCCESS,
        "step %u: %s did not complete", i, gst_element_state_get_name (target));
    g_usleep (g_rand_int_range (rand, 0, 20) * 1000);
    expect_no_error (pipe);
  }
  fail_if (gst_element_set_state (pipe, GST_STATE_NULL) == GST_STATE_CHANGE_FAILURE);
  g_ptr_array_set_size (c.bufs, 0);
  m = vp_rel_run (pipe, 120);
  vp_rel_assert_eos (m);
  gst_message_unref (m);
  {
    GPtrArray *ref = reference ();
    guint diff;

    /* after all that, a run from NULL gives exactly the reference */
    fail_unless (vp_rel_same_buffers (ref, c.bufs, &diff), "differs at %u (%u vs %u frames)", diff,
        ref->len, c.bufs->len);
    g_ptr_array_unref (ref);
  }
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (pipe);
  vp_rel_collect_clear (&c);
  g_rand_free (rand);
}
GST_END_TEST;

/* ---- flushing seeks ------------------------------------------------------------ */

typedef struct {
  VpRelCollect c;
  gint flush_at;      /* collected count at the (last) FLUSH_STOP */
} SeekRun;

static GstPadProbeReturn
flush_probe (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  SeekRun *r = data;

  if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) == GST_EVENT_FLUSH_STOP) {
    g_mutex_lock (&r->c.lock);
    r->flush_at = (gint) r->c.bufs->len;
    g_mutex_unlock (&r->c.lock);
  }
  return GST_PAD_PROBE_OK;
}

/* Plays the file, seeks (flushing, accurate) to `to` once `after` frames have
 * arrived; returns the frames after the flush. */
static GPtrArray *
seek_run (GstClockTime to, guint after, const gchar *viterbi_props)
{
  g_autofree gchar *desc = g_strdup_printf ("filesrc location=%s ! wavparse ! audioconvert ! "
      "audio/x-raw,format=F32LE,channels=1,rate=16000 ! vpfeatures kinds=bands ! "
      "vpviterbi puppet=%s %s ! vpgeodesic puppet=%s ! identity sleep-time=2000 ! "
      "fakesink name=out sync=false", wav_path, puppet_path, viterbi_props, puppet_path);
  GstElement *pipe = gst_parse_launch (desc, NULL), *sink;
  GstPad *pad;
  SeekRun r;
  GstBus *bus;
  GstMessage *m;
  GPtrArray *out;
  gint64 deadline;

  vp_rel_collect_init (&r.c);
  r.flush_at = -1;
  vp_rel_collect_attach (&r.c, pipe, "out");
  sink = gst_bin_get_by_name (GST_BIN (pipe), "out");
  pad = gst_element_get_static_pad (sink, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_EVENT_FLUSH, flush_probe, &r, NULL);
  /* start paused so the seek lands before EOS on a fast machine */
  fail_if (gst_element_set_state (pipe, GST_STATE_PAUSED) == GST_STATE_CHANGE_FAILURE);
  fail_unless (gst_element_get_state (pipe, NULL, NULL, 30 * GST_SECOND) == GST_STATE_CHANGE_SUCCESS);
  fail_if (gst_element_set_state (pipe, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE);
  deadline = g_get_monotonic_time () + 30 * G_USEC_PER_SEC;
  while (collected (&r.c) < after && g_get_monotonic_time () < deadline)
    g_usleep (1000);
  bus = gst_element_get_bus (pipe);
  /* the seek must land while data flows (identity slows the sink down) */
  fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_EOS) == NULL, "EOS before the seek");
  fail_unless (gst_element_seek_simple (pipe, GST_FORMAT_TIME,
          GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_ACCURATE, to));
  m = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND, GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (m != NULL);
  vp_rel_assert_eos (m);
  gst_message_unref (m);
  gst_object_unref (bus);
  gst_element_set_state (pipe, GST_STATE_NULL);
  fail_unless (r.flush_at >= 0, "no flush reached the sink");
  out = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
  for (guint i = (guint) r.flush_at; i < r.c.bufs->len; i++)
    g_ptr_array_add (out, gst_buffer_ref (g_ptr_array_index (r.c.bufs, i)));
  g_print ("  seek to %" GST_TIME_FORMAT " after %d frames: %u frames after the flush\n",
      GST_TIME_ARGS (to), r.flush_at, out->len);
  gst_object_unref (pad);
  gst_object_unref (sink);
  gst_object_unref (pipe);
  vp_rel_collect_clear (&r.c);
  return out;
}

/* Back to the start: exactly the reference again. */
GST_START_TEST (test_flushing_seek_to_start)
{
  GPtrArray *ref = reference (), *out = seek_run (0, 20, "");
  guint diff;

  fail_unless (vp_rel_same_buffers (ref, out, &diff), "after the seek, frame %u differs "
      "(%u vs %u frames)", diff, out->len, ref->len);
  g_ptr_array_unref (out);
  out = seek_run (0, 20, "latency=300");
  fail_unless_equals_int (out->len, ref->len);
  g_ptr_array_unref (out);
  g_ptr_array_unref (ref);
}
GST_END_TEST;

/* Into the middle: the frames from there to the end, on the grid. */
GST_START_TEST (test_flushing_seek_to_middle)
{
  GPtrArray *out = seek_run (3 * GST_SECOND, 20, "");
  guint64 k0 = gst_util_uint64_scale_ceil (3 * GST_SECOND, VP_REL_FPS_N,
      (guint64) VP_REL_FPS_D * GST_SECOND);
  guint64 total = gst_util_uint64_scale_ceil ((guint64) (WAV_SECONDS * VP_REL_RATE), VP_REL_FPS_N,
      (guint64) VP_REL_FPS_D * VP_REL_RATE);

  fail_unless_equals_int (out->len, total - k0);
  for (guint i = 0; i < out->len; i++) {
    GstClockTime want = vp_frame_to_time (k0 + i, VP_REL_FPS_N, VP_REL_FPS_D);
    GstClockTime pts = GST_BUFFER_PTS (g_ptr_array_index (out, i));

    /* 1 ns: see bug-geodesic-grid */
    fail_unless (pts + 1 >= want && pts <= want + 1, "frame %u at %" G_GUINT64_FORMAT, i, pts);
  }
  fail_unless (vp_rel_face_finite (out));
  g_ptr_array_unref (out);
}
GST_END_TEST;

/* ---- parallel pipelines ---------------------------------------------------------- */

GST_START_TEST (test_four_pipelines_identical)
{
  const guint N = 4;
  GPtrArray *ref = reference ();
  GstElement *pipes[4];
  VpRelCollect c[4];

  for (guint i = 0; i < N; i++) {
    g_autofree gchar *desc = file_chain ("out");

    pipes[i] = gst_parse_launch (desc, NULL);
    vp_rel_collect_init (&c[i]);
    vp_rel_collect_attach (&c[i], pipes[i], "out");
  }
  /* all four stream at once, each in its own threads */
  for (guint i = 0; i < N; i++)
    fail_if (gst_element_set_state (pipes[i], GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE);
  for (guint i = 0; i < N; i++) {
    GstBus *bus = gst_element_get_bus (pipes[i]);
    GstMessage *m = gst_bus_timed_pop_filtered (bus, 120 * GST_SECOND,
        GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
    guint diff;

    fail_unless (m != NULL);
    vp_rel_assert_eos (m);
    gst_message_unref (m);
    gst_object_unref (bus);
    gst_element_set_state (pipes[i], GST_STATE_NULL);
    fail_unless (vp_rel_same_buffers (ref, c[i].bufs, &diff), "pipeline %u differs at frame %u",
        i, diff);
    gst_object_unref (pipes[i]);
    vp_rel_collect_clear (&c[i]);
  }
  g_ptr_array_unref (ref);
}
GST_END_TEST;

/* One source, a tee, six decoder/synthesiser pairs on the same puppet file. */
GST_START_TEST (test_many_elements_one_puppet)
{
  const guint N = 6;
  GString *desc = g_string_new (NULL);
  GPtrArray *ref = reference ();
  GstElement *pipe;
  VpRelCollect c[6];
  GstMessage *m;

  g_string_append_printf (desc, "filesrc location=%s ! wavparse ! audioconvert ! "
      "audio/x-raw,format=F32LE,channels=1,rate=16000 ! vpfeatures kinds=bands ! tee name=t", wav_path);
  for (guint i = 0; i < N; i++)
    g_string_append_printf (desc, " t. ! queue ! vpviterbi puppet=%s ! vpgeodesic puppet=%s ! "
        "fakesink name=out%u sync=false", puppet_path, puppet_path, i);
  pipe = gst_parse_launch (desc->str, NULL);
  fail_unless (pipe != NULL);
  for (guint i = 0; i < N; i++) {
    g_autofree gchar *name = g_strdup_printf ("out%u", i);

    vp_rel_collect_init (&c[i]);
    vp_rel_collect_attach (&c[i], pipe, name);
  }
  m = vp_rel_run (pipe, 120);
  vp_rel_assert_eos (m);
  gst_message_unref (m);
  gst_element_set_state (pipe, GST_STATE_NULL);
  for (guint i = 0; i < N; i++) {
    guint diff;

    fail_unless (vp_rel_same_buffers (ref, c[i].bufs, &diff), "branch %u differs at frame %u", i,
        diff);
    vp_rel_collect_clear (&c[i]);
  }
  gst_object_unref (pipe);
  g_ptr_array_unref (ref);
  g_string_free (desc, TRUE);
}
GST_END_TEST;

/* Elements in many threads loading the same file at once, again and again. */
static gpointer
load_loop (gpointer data)
{
  for (guint i = 0; i < 10; i++) {
    GstElement *e = gst_element_factory_make (i % 2 ? "vpviterbi" : "vpgeodesic", NULL);

    g_object_set (e, "puppet", puppet_path, NULL);
    if (gst_element_set_state (e, GST_STATE_READY) != GST_STATE_CHANGE_SUCCESS)
      return GINT_TO_POINTER (1);
    gst_element_set_state (e, GST_STATE_NULL);
    gst_object_unref (e);
  }
  return NULL;
}

GST_START_TEST (test_parallel_loads)
{
  GThread *t[8];

  for (guint i = 0; i < G_N_ELEMENTS (t); i++)
    t[i] = g_thread_new ("load", load_loop, NULL);
  for (guint i = 0; i < G_N_ELEMENTS (t); i++)
    fail_unless (g_thread_join (t[i]) == NULL, "a load failed in thread %u", i);
}
GST_END_TEST;

/* The puppet file is overwritten in place (not atomically) while a pipeline
 * runs: the running elements hold their own copy and finish normally; the
 * next pipeline gets a clean error. */
GST_START_TEST (test_puppet_overwritten_while_running)
{
  GPtrArray *ref = reference ();
  g_autofree gchar *desc = file_chain ("out");
  GstElement *pipe = gst_parse_launch (desc, NULL);
  VpRelCollect c;
  GstMessage *m;
  FILE *f;
  guint diff;

  vp_rel_collect_init (&c);
  vp_rel_collect_attach (&c, pipe, "out");
  fail_if (gst_element_set_state (pipe, GST_STATE_PAUSED) == GST_STATE_CHANGE_FAILURE);
  fail_unless (gst_element_get_state (pipe, NULL, NULL, 30 * GST_SECOND) == GST_STATE_CHANGE_SUCCESS);
  f = fopen (puppet_path, "r+b");
  fail_unless (f != NULL);
  fwrite ("garbage garbage garbage", 1, 23, f);
  fclose (f);
  fail_unless (truncate (puppet_path, 1000) == 0);
  m = vp_rel_run (pipe, 120);
  vp_rel_assert_eos (m);
  gst_message_unref (m);
  gst_element_set_state (pipe, GST_STATE_NULL);
  fail_unless (vp_rel_same_buffers (ref, c.bufs, &diff), "differs at %u", diff);
  /* the next start refuses the damaged file */
  m = vp_rel_run (pipe, 30);
  fail_unless (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR);
  gst_message_unref (m);
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (pipe);
  vp_rel_collect_clear (&c);
  g_ptr_array_unref (ref);
}
GST_END_TEST;

static void
setup (void)
{
  g_autoptr (VpPuppet) pp = vp_rel_bands_puppet (1);

  tmpdir = vp_rel_tmpdir ();
  puppet_path = g_build_filename (tmpdir, "bands.puppet", NULL);
  wav_path = g_build_filename (tmpdir, "speech.wav", NULL);
  vp_rel_save (pp, puppet_path);
  vp_rel_write_wav (wav_path, WAV_SECONDS, TRUE);
}

static void
teardown (void)
{
  vp_rel_rmtree (tmpdir);
  g_clear_pointer (&tmpdir, g_free);
  g_clear_pointer (&puppet_path, g_free);
  g_clear_pointer (&wav_path, g_free);
}

/* A program that links the static elements library (as these tests do) next
 * to the loaded plugin has two copies of vp_face_meta_register(): the second
 * must reuse the registered VpFaceMeta, not register it again (that was a
 * GLib critical, "cannot register existing type", fatal under the tests'
 * G_DEBUG=fatal-criticals), and metas set by either copy read back. */
GST_START_TEST (test_face_meta_two_copies)
{
  GstElement *warp = gst_element_factory_make ("facewarp", NULL);
  GstBuffer *b = gst_buffer_new ();
  VpFaceMetaInfo in = { 0 }, out;
  gfloat pts[6] = { 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f }, img[6] = { 1, 2, 3, 4, 5, 6 };

  /* the plugin's copy registered the meta when facewarp was registered */
  fail_unless (warp != NULL);
  fail_unless (gst_meta_get_info (VP_FACE_META_NAME) != NULL);
  /* this program's copy: must not register it a second time */
  vp_face_meta_register ();
  in.n_points = 3;
  in.layout = "test3";
  in.header.flags = VP_FACE_FLAG_FOUND;
  in.header.confidence = 0.75f;
  in.points = pts;
  in.image_points = img;
  in.box_w = 10;
  vp_face_meta_set (b, &in);
  fail_unless (vp_face_meta_get (b, &out));
  fail_unless_equals_int (out.n_points, 3);
  fail_unless_equals_string (out.layout, "test3");
  fail_unless_equals_float (out.header.confidence, 0.75f);
  fail_unless (memcmp (out.points, pts, sizeof pts) == 0);
  fail_unless (memcmp (out.image_points, img, sizeof img) == 0);
  fail_unless_equals_int (out.box_w, 10);
  gst_buffer_unref (b);
  gst_object_unref (warp);
}
GST_END_TEST;

static Suite *
load_suite (void)
{
  Suite *s = suite_create ("load");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 180);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_state_changes_live);
  tcase_add_test (tc, test_state_changes_file);
  tcase_add_test (tc, test_flushing_seek_to_start);
  tcase_add_test (tc, test_flushing_seek_to_middle);
  tcase_add_test (tc, test_four_pipelines_identical);
  tcase_add_test (tc, test_many_elements_one_puppet);
  tcase_add_test (tc, test_parallel_loads);
  tcase_add_test (tc, test_puppet_overwritten_while_running);
  tcase_add_test (tc, test_face_meta_two_copies);
  return s;
}

GST_CHECK_MAIN (load);
