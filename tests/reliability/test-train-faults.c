/* voicepuppet reliability — faults during training (issue 9,
 * docs/reliability.md "Training faults"): the stream stopped by an error
 * upstream, the element stopped in the middle of a training, SIGINT and
 * SIGKILL to gst-launch-1.0, a full disk (a small tmpfs), a read-only file
 * system, a file size limit, an unwritable location. Every time the
 * previous puppet at `location` must be byte-identical afterwards and no
 * temporary file may be left beside it. */
#include "vp-rel-util.h"

#include <errno.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include "gstvptrain.h"

#define FACE_CAPS "application/x-vp-face,format=F32LE,n-points=68,layout=ibug68,framerate=30000/1001"
#define VOICE_CAPS "application/x-vp-features,format=F32LE,n-dims=8,kinds=builtin,framerate=30000/1001"
#define FACE_FRAME (sizeof (VpFaceHeader) + 136 * sizeof (float))

static gchar *tmpdir;

/* ---- training data: faces and voices drawn from the built-in puppet ------------ */

typedef struct {
  guint  T;
  float *points;   /* T × 136 */
  float *voice;    /* T × 8 */
} Data;

static double
randn (GRand *r)
{
  double u1 = 1.0 - g_rand_double (r), u2 = g_rand_double (r);

  return sqrt (-2.0 * log (u1)) * cos (2.0 * G_PI * u2);
}

static void
data_make (guint32 seed, guint T, Data *d)
{
  g_autoptr (VpPuppet) pp = vp_rel_builtin (1);
  const VpPuppetPart *part = &pp->parts[0];
  g_autoptr (GRand) r = g_rand_new_with_seed (seed);
  g_autofree guint *path = g_new (guint, T);
  double c[5], v[8];

  d->T = T;
  d->points = g_new (float, (gsize) T * 136);
  d->voice = g_new (float, (gsize) T * 8);
  vp_hmm_sample_path (part->hmm, r, T, path);
  for (guint t = 0; t < T; t++) {
    const double *cc[1] = { c };

    for (guint k = 0; k < 5; k++)
      c[k] = part->face[path[t]].mean[k] + 0.05 * randn (r);
    vp_puppet_points (pp, cc, 1.0, d->points + (gsize) t * 136);
    for (guint i = 0; i < 136; i++)
      d->points[(gsize) t * 136 + i] += (float) (0.002 * randn (r));
    vp_gaussian_sample (&part->voice[path[t]], r, v);
    for (guint i = 0; i < 8; i++)
      d->voice[(gsize) t * 8 + i] = (float) v[i];
  }
}

static void
data_clear (Data *d)
{
  g_free (d->points);
  g_free (d->voice);
}

static GstBuffer *
face_buffer (const Data *d, guint t)
{
  VpFaceHeader hdr = { VP_FACE_FLAG_FOUND | VP_FACE_FLAG_TRACKED, 1.0f, 0, 0, 1.0f, 0 };
  GstBuffer *b = gst_buffer_new_allocate (NULL, FACE_FRAME, NULL);

  gst_buffer_fill (b, 0, &hdr, sizeof hdr);
  gst_buffer_fill (b, sizeof hdr, d->points + (gsize) t * 136, 136 * sizeof (float));
  GST_BUFFER_PTS (b) = vp_frame_to_time (t, VP_REL_FPS_N, VP_REL_FPS_D);
  GST_BUFFER_DURATION (b) = vp_frame_duration (t, VP_REL_FPS_N, VP_REL_FPS_D);
  return b;
}

static GstBuffer *
voice_buffer (const Data *d, guint t)
{
  GstBuffer *b = gst_buffer_new_memdup (d->voice + (gsize) t * 8, 8 * sizeof (float));

  GST_BUFFER_PTS (b) = vp_frame_to_time (t, VP_REL_FPS_N, VP_REL_FPS_D);
  GST_BUFFER_DURATION (b) = vp_frame_duration (t, VP_REL_FPS_N, VP_REL_FPS_D);
  return b;
}

/* ---- the previous puppet ------------------------------------------------------- */

typedef struct {
  gchar *dir, *location;
  GBytes *previous;
} Target;

/* A directory holding a valid puppet at `location` (the built-in split one,
 * so it differs from anything trained here). */
static void
target_init (Target *tg, const gchar *dir)
{
  g_autoptr (VpPuppet) pp = vp_rel_builtin (2);

  tg->dir = g_strdup (dir);
  tg->location = g_build_filename (dir, "actor.puppet", NULL);
  tg->previous = vp_puppet_serialize (pp);
  vp_rel_write_bytes (tg->location, tg->previous);
}

/* The previous puppet is intact and nothing but the listed names is in the
 * directory (no temporary file). */
static void
target_check (Target *tg, const gchar *const *others)
{
  gchar *data = NULL;
  gsize len = 0;
  GDir *d;
  const gchar *name;

  fail_unless (g_file_get_contents (tg->location, &data, &len, NULL), "the puppet is gone");
  fail_unless (len == g_bytes_get_size (tg->previous)
      && memcmp (data, g_bytes_get_data (tg->previous, NULL), len) == 0,
      "the previous puppet was changed (%" G_GSIZE_FORMAT " bytes)", len);
  g_free (data);
  d = g_dir_open (tg->dir, 0, NULL);
  while ((name = g_dir_read_name (d)) != NULL) {
    gboolean known = strcmp (name, "actor.puppet") == 0;

    for (guint i = 0; others && others[i]; i++)
      known |= strcmp (name, others[i]) == 0;
    fail_unless (known, "left behind in %s: %s", tg->dir, name);
  }
  g_dir_close (d);
}

static void
target_clear (Target *tg)
{
  g_free (tg->dir);
  g_free (tg->location);
  g_bytes_unref (tg->previous);
}

/* ---- two harnesses on one vptrain ----------------------------------------------- */

typedef struct {
  GstHarness *face, *voice;
  GstBus *bus;
} Rig;

static void
rig_init (Rig *rig, const gchar *location, const gchar *props)
{
  rig->face = gst_harness_new_with_padnames ("vptrain", "face", NULL);
  rig->voice = gst_harness_new_with_element (rig->face->element, "voice", NULL);
  rig->bus = gst_bus_new ();
  gst_element_set_bus (rig->face->element, rig->bus);
  g_object_set (rig->face->element, "location", location, NULL);
  if (props != NULL) {
    gchar **kv = g_strsplit_set (props, " =", -1);

    for (guint i = 0; kv[i] && kv[i + 1]; i += 2)
      gst_util_set_object_arg (G_OBJECT (rig->face->element), kv[i], kv[i + 1]);
    g_strfreev (kv);
  }
  gst_harness_set_src_caps_str (rig->face, FACE_CAPS);
  gst_harness_set_src_caps_str (rig->voice, VOICE_CAPS);
}

static void
rig_push (Rig *rig, const Data *d, guint from, guint to)
{
  for (guint t = from; t < to; t++) {
    fail_unless_equals_int (gst_harness_push (rig->face, face_buffer (d, t)), GST_FLOW_OK);
    fail_unless_equals_int (gst_harness_push (rig->voice, voice_buffer (d, t)), GST_FLOW_OK);
  }
}

static void
rig_clear (Rig *rig)
{
  gst_element_set_bus (rig->face->element, NULL);
  gst_object_unref (rig->bus);
  gst_harness_teardown (rig->voice);
  gst_harness_teardown (rig->face);
}

/* Counts "written" progress messages and errors on the bus. */
static void
rig_messages (Rig *rig, guint *written, guint *errors)
{
  GstMessage *m;

  *written = *errors = 0;
  while ((m = gst_bus_pop (rig->bus)) != NULL) {
    const GstStructure *s = gst_message_get_structure (m);

    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
      (*errors)++;
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ELEMENT && gst_structure_has_name (s, "vptrain")
        && g_strcmp0 (gst_structure_get_string (s, "stage"), "written") == 0)
      (*written)++;
    gst_message_unref (m);
  }
}

#define SMALL_TRAINING "states=6 max-iterations=5 seed=1"

/* Sanity: with nothing in the way, the same training replaces the file. */
GST_START_TEST (test_training_replaces_file)
{
  Target tg;
  Rig rig;
  Data d;
  guint written, errors;
  GError *err = NULL;
  VpPuppet *pp;

  target_init (&tg, tmpdir);
  data_make (1, 240, &d);
  rig_init (&rig, tg.location, SMALL_TRAINING);
  rig_push (&rig, &d, 0, d.T);
  fail_unless (gst_harness_push_event (rig.face, gst_event_new_eos ()));
  fail_unless (gst_harness_push_event (rig.voice, gst_event_new_eos ()));
  rig_messages (&rig, &written, &errors);
  fail_unless_equals_int (written, 1);
  fail_unless_equals_int (errors, 0);
  pp = vp_puppet_load (tg.location, &err);
  fail_unless (pp != NULL, "%s", err ? err->message : "");
  fail_unless_equals_int (pp->n_parts, 1);      /* the new one */
  vp_puppet_free (pp);
  fail_unless_equals_int (vp_rel_count_entries (tg.dir), 1);
  rig_clear (&rig);
  data_clear (&d);
  target_clear (&tg);
}
GST_END_TEST;

/* An error upstream stops the pipeline before EOS: nothing is written. */
GST_START_TEST (test_stopped_before_eos)
{
  Target tg;
  Data d;

  target_init (&tg, tmpdir);
  data_make (2, 240, &d);
  for (guint variant = 0; variant < 2; variant++) {
    Rig rig;
    guint written, errors;

    rig_init (&rig, tg.location, SMALL_TRAINING);
    rig_push (&rig, &d, 0, d.T);
    /* variant 1: one branch ended, the other was stopped by its error */
    if (variant == 1)
      fail_unless (gst_harness_push_event (rig.voice, gst_event_new_eos ()));
    gst_element_set_state (rig.face->element, GST_STATE_NULL);
    rig_messages (&rig, &written, &errors);
    fail_unless_equals_int (written, 0);
    fail_unless_equals_int (errors, 0);
    rig_clear (&rig);
    target_check (&tg, NULL);
  }
  data_clear (&d);
  target_clear (&tg);
}
GST_END_TEST;

/* vptrain's own input fails (a torn voice frame): a STREAM error; the EOS
 * that a source sends after a flow error must not train on what is left
 * (it once did, and replaced the file). */
GST_START_TEST (test_error_then_eos)
{
  Target tg;
  Rig rig;
  Data d;
  guint written, errors;
  float junk[5] = { 0 };
  GstBuffer *bad;

  target_init (&tg, tmpdir);
  data_make (3, 240, &d);
  rig_init (&rig, tg.location, SMALL_TRAINING);
  rig_push (&rig, &d, 0, 200);
  bad = gst_buffer_new_memdup (junk, sizeof junk);
  GST_BUFFER_PTS (bad) = vp_frame_to_time (200, VP_REL_FPS_N, VP_REL_FPS_D);
  fail_unless_equals_int (gst_harness_push (rig.voice, bad), GST_FLOW_ERROR);
  {
    g_autofree gchar *msg = vp_rel_expect_error (rig.bus, GST_STREAM_ERROR,
        GST_STREAM_ERROR_FORMAT, NULL);

    g_print ("  torn voice frame: %s\n", msg);
  }
  gst_harness_push_event (rig.face, gst_event_new_eos ());
  gst_harness_push_event (rig.voice, gst_event_new_eos ());
  rig_messages (&rig, &written, &errors);
  g_print ("  after the error and EOS: %u puppet(s) written\n", written);
  fail_unless_equals_int (written, 0);
  rig_clear (&rig);
  target_check (&tg, NULL);
  data_clear (&d);
  target_clear (&tg);
}
GST_END_TEST;

/* The element is stopped (PLAYING → NULL from the application: Ctrl-C, a
 * watchdog, an upstream error) in the middle of a training: the training
 * stops at its next iteration, nothing is written. Deterministic: the bus
 * sync handler holds the training thread at its first EM iteration until
 * the state change has asked it to stop. */
typedef struct {
  GstElement *train;
  GMutex lock;
  GCond cond;
  gboolean in_em;
} Interrupt;

static GstBusSyncReply
interrupt_sync (GstBus *bus, GstMessage *m, gpointer data)
{
  Interrupt *in = data;
  const GstStructure *s = gst_message_get_structure (m);

  if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ELEMENT && gst_structure_has_name (s, "vptrain")
      && g_strcmp0 (gst_structure_get_string (s, "stage"), "em") == 0) {
    gint64 until = g_get_monotonic_time () + 20 * G_USEC_PER_SEC;
    gboolean first;

    g_mutex_lock (&in->lock);
    first = !in->in_em;
    in->in_em = TRUE;
    g_cond_signal (&in->cond);
    g_mutex_unlock (&in->lock);
    /* the training thread waits until the state change has set its flag */
    /* (a plain cast: the type macro would register GstVpTrain a second
     * time from the statically linked element library) */
    while (first && !g_atomic_int_get (&((GstVpTrain *) in->train)->cancel)
        && g_get_monotonic_time () < until)
      g_usleep (1000);
  }
  return GST_BUS_PASS;
}

static gpointer
push_eos (gpointer data)
{
  Rig *rig = data;

  gst_harness_push_event (rig->face, gst_event_new_eos ());
  return GINT_TO_POINTER (gst_harness_push_event (rig->voice, gst_event_new_eos ()));
}

GST_START_TEST (test_interrupted_training)
{
  Target tg;
  Rig rig;
  Data d;
  Interrupt in = { NULL };
  GThread *t;
  guint written, errors;
  gint64 t0;

  target_init (&tg, tmpdir);
  data_make (4, vp_rel_light () ? 300 : 600, &d);
  rig_init (&rig, tg.location, "states=30 max-iterations=200 seed=2");
  in.train = rig.face->element;
  g_mutex_init (&in.lock);
  g_cond_init (&in.cond);
  gst_bus_set_sync_handler (rig.bus, interrupt_sync, &in, NULL);
  rig_push (&rig, &d, 0, d.T);
  t = g_thread_new ("eos", push_eos, &rig);
  g_mutex_lock (&in.lock);
  while (!in.in_em)
    g_cond_wait (&in.cond, &in.lock);
  g_mutex_unlock (&in.lock);
  /* the application stops the pipeline while the training runs */
  t0 = g_get_monotonic_time ();
  fail_unless_equals_int (gst_element_set_state (rig.face->element, GST_STATE_NULL),
      GST_STATE_CHANGE_SUCCESS);
  g_print ("  stopped in the middle of EM after %.0f ms\n", (g_get_monotonic_time () - t0) / 1e3);
  fail_unless (g_get_monotonic_time () - t0 < 10 * G_USEC_PER_SEC, "stopping took too long");
  fail_if (GPOINTER_TO_INT (g_thread_join (t)), "EOS handled as if trained");
  gst_bus_set_sync_handler (rig.bus, NULL, NULL, NULL);
  rig_messages (&rig, &written, &errors);
  fail_unless_equals_int (written, 0);
  fail_unless_equals_int (errors, 0);      /* a cancel is not an error */
  rig_clear (&rig);
  target_check (&tg, NULL);
  g_mutex_clear (&in.lock);
  g_cond_clear (&in.cond);
  data_clear (&d);
  target_clear (&tg);
}
GST_END_TEST;

/* Trains on d to tg: the write must fail with RESOURCE/OPEN_WRITE whose
 * details contain `why`; the previous puppet stays. */
static void
train_and_fail (Target *tg, const gchar *why, const gchar *const *others)
{
  Rig rig;
  Data d;
  GstMessage *m;
  GError *err = NULL;
  gchar *dbg = NULL;

  data_make (5, 240, &d);
  rig_init (&rig, tg->location, SMALL_TRAINING);
  rig_push (&rig, &d, 0, d.T);
  fail_unless (gst_harness_push_event (rig.face, gst_event_new_eos ()));
  fail_if (gst_harness_push_event (rig.voice, gst_event_new_eos ()));
  m = gst_bus_pop_filtered (rig.bus, GST_MESSAGE_ERROR);
  fail_unless (m != NULL, "no error");
  gst_message_parse_error (m, &err, &dbg);
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_WRITE), "%s",
      err->message);
  vp_rel_assert_human (err->message);
  fail_unless (strstr (err->message, "Could not write the puppet to") != NULL, "%s", err->message);
  fail_unless (dbg != NULL && strstr (dbg, why) != NULL, "\"%s\" not in \"%s\"", why, dbg);
  g_print ("  %s (%s)\n", err->message, dbg);
  g_error_free (err);
  g_free (dbg);
  gst_message_unref (m);
  fail_unless (gst_bus_pop_filtered (rig.bus, GST_MESSAGE_EOS) == NULL);
  rig_clear (&rig);
  target_check (tg, others);
  data_clear (&d);
}

/* A small tmpfs at `dir`; FALSE (test skipped) where mounting is not allowed. */
static gboolean
mount_tmpfs (const gchar *dir, const gchar *size)
{
  g_autofree gchar *opts = g_strdup_printf ("size=%s,mode=0755", size);

  if (mount ("tmpfs", dir, "tmpfs", 0, opts) != 0) {
    g_print ("  cannot mount a tmpfs here (%s): skipped\n", g_strerror (errno));
    return FALSE;
  }
  return TRUE;
}

GST_START_TEST (test_disk_full)
{
  g_autofree gchar *mnt = g_build_filename (tmpdir, "small", NULL);
  g_autofree gchar *filler = g_build_filename (mnt, "filler", NULL);
  const gchar *others[] = { "filler", NULL };
  Target tg;

  g_mkdir (mnt, 0755);
  if (!mount_tmpfs (mnt, "128k"))
    return;
  target_init (&tg, mnt);
  /* fill it up to the last few KiB */
  {
    g_autofree gchar *zeros = g_malloc0 (128 * 1024);
    FILE *f = fopen (filler, "wb");
    gsize n = 0;

    fail_unless (f != NULL);
    while (fwrite (zeros, 1, 1024, f) == 1024 && fflush (f) == 0)
      n++;
    fclose (f);
    g_print ("  tmpfs: previous puppet %" G_GSIZE_FORMAT " bytes, filler %" G_GSIZE_FORMAT
        " KiB\n", g_bytes_get_size (tg.previous), n);
  }
  train_and_fail (&tg, "No space left on device", others);
  target_clear (&tg);
  fail_unless (umount (mnt) == 0);
}
GST_END_TEST;

GST_START_TEST (test_read_only_filesystem)
{
  g_autofree gchar *mnt = g_build_filename (tmpdir, "ro", NULL);
  Target tg;

  g_mkdir (mnt, 0755);
  if (!mount_tmpfs (mnt, "1m"))
    return;
  target_init (&tg, mnt);
  fail_unless (mount ("tmpfs", mnt, "tmpfs", MS_REMOUNT | MS_RDONLY, NULL) == 0, "%s",
      g_strerror (errno));
  train_and_fail (&tg, "Read-only file system", NULL);
  target_clear (&tg);
  fail_unless (umount (mnt) == 0);
}
GST_END_TEST;

/* A process file size limit (what a full quota looks like to a writer):
 * the write fails with EFBIG, the temporary is removed. In a child process,
 * because the limit would also stop the test framework's own message file. */
GST_START_TEST (test_file_size_limit)
{
  Target tg;
  Data d;
  pid_t pid;
  int status = -1;

  target_init (&tg, tmpdir);
  data_make (5, 240, &d);
  pid = fork ();
  fail_unless (pid >= 0);
  if (pid == 0) {
    struct rlimit lim;
    Rig rig;
    GstMessage *m;
    GError *err = NULL;
    gchar *dbg = NULL;

    signal (SIGXFSZ, SIG_IGN);
    getrlimit (RLIMIT_FSIZE, &lim);
    lim.rlim_cur = 8192;
    if (setrlimit (RLIMIT_FSIZE, &lim) != 0)
      _exit (9);
    rig_init (&rig, tg.location, SMALL_TRAINING);
    for (guint t = 0; t < d.T; t++)
      if (gst_harness_push (rig.face, face_buffer (&d, t)) != GST_FLOW_OK
          || gst_harness_push (rig.voice, voice_buffer (&d, t)) != GST_FLOW_OK)
        _exit (10);
    gst_harness_push_event (rig.face, gst_event_new_eos ());
    if (gst_harness_push_event (rig.voice, gst_event_new_eos ()))
      _exit (11);
    m = gst_bus_pop_filtered (rig.bus, GST_MESSAGE_ERROR);
    if (m == NULL)
      _exit (12);
    gst_message_parse_error (m, &err, &dbg);
    if (!g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_WRITE))
      _exit (13);
    if (dbg == NULL || strstr (dbg, "File too large") == NULL)
      _exit (14);
    printf ("  %s (%s)\n", err->message, dbg);
    fflush (stdout);
    _exit (0);
  }
  fail_unless (waitpid (pid, &status, 0) == pid);
  fail_unless (WIFEXITED (status) && WEXITSTATUS (status) == 0, "the child failed: status %d",
      status);
  target_check (&tg, NULL);
  data_clear (&d);
  target_clear (&tg);
}
GST_END_TEST;

/* Without root (or as root on a directory with the immutable flag) a
 * read-only directory; as root, the permission bits do not stop a write,
 * so this checks the error path only when they do. */
GST_START_TEST (test_read_only_directory)
{
  g_autofree gchar *dir = g_build_filename (tmpdir, "locked", NULL);
  Target tg;

  g_mkdir (dir, 0755);
  target_init (&tg, dir);
  g_chmod (dir, 0555);
  if (geteuid () == 0) {
    g_print ("  root ignores directory permissions: covered by test_read_only_filesystem\n");
  } else {
    train_and_fail (&tg, "Permission denied", NULL);
  }
  g_chmod (dir, 0755);
  target_clear (&tg);
}
GST_END_TEST;

GST_START_TEST (test_unwritable_location)
{
  Target tg;

  /* a directory in the way of the file */
  {
    g_autofree gchar *dir = g_build_filename (tmpdir, "d", NULL);

    g_mkdir (dir, 0755);
    target_init (&tg, dir);
    g_unlink (tg.location);
    fail_unless (g_mkdir (tg.location, 0755) == 0);
    {
      Rig rig;
      Data d;
      guint written, errors;

      data_make (6, 240, &d);
      rig_init (&rig, tg.location, SMALL_TRAINING);
      rig_push (&rig, &d, 0, d.T);
      gst_harness_push_event (rig.face, gst_event_new_eos ());
      fail_if (gst_harness_push_event (rig.voice, gst_event_new_eos ()));
      g_free (vp_rel_expect_error (rig.bus, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_WRITE,
              "Could not write the puppet to"));
      rig_messages (&rig, &written, &errors);
      fail_unless_equals_int (written, 0);
      rig_clear (&rig);
      data_clear (&d);
    }
    fail_unless (g_file_test (tg.location, G_FILE_TEST_IS_DIR));
    fail_unless_equals_int (vp_rel_count_entries (dir), 1);
    fail_unless_equals_int (vp_rel_count_entries (tg.location), 0);
    target_clear (&tg);
  }
  /* a directory that does not exist */
  {
    g_autofree gchar *missing = g_build_filename (tmpdir, "nope", NULL);
    Rig rig;
    Data d;
    g_autofree gchar *loc = g_build_filename (missing, "actor.puppet", NULL);

    data_make (7, 240, &d);
    rig_init (&rig, loc, SMALL_TRAINING);
    rig_push (&rig, &d, 0, d.T);
    gst_harness_push_event (rig.face, gst_event_new_eos ());
    fail_if (gst_harness_push_event (rig.voice, gst_event_new_eos ()));
    g_free (vp_rel_expect_error (rig.bus, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_WRITE,
            "Could not write the puppet to"));
    rig_clear (&rig);
    data_clear (&d);
    fail_if (g_file_test (missing, G_FILE_TEST_EXISTS));
  }
}
GST_END_TEST;

/* ---- signals to gst-launch-1.0 ------------------------------------------------- */

static gchar *
write_raw_streams (const Data *d, gchar **voice_path)
{
  gchar *face_path = g_build_filename (tmpdir, "face.raw", NULL);
  guint8 *f = g_malloc (FACE_FRAME * d->T);

  for (guint t = 0; t < d->T; t++) {
    VpFaceHeader hdr = { VP_FACE_FLAG_FOUND | VP_FACE_FLAG_TRACKED, 1.0f, 0, 0, 1.0f, 0 };

    memcpy (f + FACE_FRAME * t, &hdr, sizeof hdr);
    memcpy (f + FACE_FRAME * t + sizeof hdr, d->points + (gsize) t * 136, 136 * sizeof (float));
  }
  vp_rel_write (face_path, f, FACE_FRAME * d->T);
  g_free (f);
  *voice_path = g_build_filename (tmpdir, "voice.raw", NULL);
  vp_rel_write (*voice_path, d->voice, 8 * sizeof (float) * d->T);
  return face_path;
}

/* gst-launch-1.0 -m trains; at the first EM progress message it gets `sig`. */
static void
signal_case (int sig)
{
  g_autofree gchar *pdir = g_build_filename (tmpdir, sig == SIGINT ? "int" : "kill", NULL);
  Target tg;
  Data d;
  g_autofree gchar *voice = NULL, *face = NULL, *line = NULL;
  gchar **argv;
  GPid pid;
  gint out_fd, status = 0;
  GError *err = NULL;
  GIOChannel *ch;
  gchar *text = NULL;
  gboolean signalled = FALSE;
  gint64 t0;

  g_mkdir (pdir, 0755);
  target_init (&tg, pdir);
  data_make (8, 1500, &d);
  face = write_raw_streams (&d, &voice);
  line = g_strdup_printf ("gst-launch-1.0 -m "
      "filesrc location=%s blocksize=%" G_GSIZE_FORMAT " ! " FACE_CAPS " ! t.face "
      "filesrc location=%s blocksize=32 ! " VOICE_CAPS " ! t.voice "
      "vptrain name=t location=%s states=60 max-iterations=500 seed=4",
      face, FACE_FRAME, voice, tg.location);
  fail_unless (g_shell_parse_argv (line, NULL, &argv, NULL));
  fail_unless (g_spawn_async_with_pipes (NULL, argv, NULL,
          G_SPAWN_SEARCH_PATH | G_SPAWN_DO_NOT_REAP_CHILD | G_SPAWN_STDERR_TO_DEV_NULL, NULL, NULL,
          &pid, NULL, &out_fd, NULL, &err), "%s", err ? err->message : "");
  g_strfreev (argv);
  ch = g_io_channel_unix_new (out_fd);
  t0 = g_get_monotonic_time ();
  while (g_io_channel_read_line (ch, &text, NULL, NULL, NULL) == G_IO_STATUS_NORMAL) {
    gboolean em = strstr (text, "vptrain") != NULL && strstr (text, "stage=(string)em") != NULL;

    fail_if (strstr (text, "stage=(string)written") != NULL, "the training finished first");
    g_free (text);
    if (em && !signalled) {
      kill (pid, sig);
      signalled = TRUE;
      g_print ("  %s after %.1f s, at the first EM iteration\n", sig == SIGINT ? "SIGINT" : "SIGKILL",
          (g_get_monotonic_time () - t0) / 1e6);
    }
    fail_unless (g_get_monotonic_time () - t0 < 120 * G_USEC_PER_SEC, "gst-launch-1.0 hangs");
  }
  g_io_channel_unref (ch);
  close (out_fd);
  waitpid (pid, &status, 0);
  g_spawn_close_pid (pid);
  fail_unless (signalled, "no EM progress seen");
  if (sig == SIGKILL)
    fail_unless (WIFSIGNALED (status) && WTERMSIG (status) == SIGKILL);
  else
    g_print ("  gst-launch-1.0 exited %s %d after SIGINT\n",
        WIFEXITED (status) ? "with" : "by signal", WIFEXITED (status) ? WEXITSTATUS (status)
        : WTERMSIG (status));
  target_check (&tg, NULL);
  target_clear (&tg);
  data_clear (&d);
  g_unlink (face);
  g_unlink (voice);
}

GST_START_TEST (test_sigint_during_training)
{
  signal_case (SIGINT);
}
GST_END_TEST;

GST_START_TEST (test_sigkill_during_training)
{
  signal_case (SIGKILL);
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
  /* a failed test may leave a mount behind */
  const gchar *mounts[] = { "small", "ro" };

  for (guint i = 0; i < G_N_ELEMENTS (mounts); i++) {
    g_autofree gchar *m = g_build_filename (tmpdir, mounts[i], NULL);

    umount2 (m, MNT_DETACH);
  }
  vp_rel_rmtree (tmpdir);
  g_clear_pointer (&tmpdir, g_free);
}

static Suite *
train_faults_suite (void)
{
  Suite *s = suite_create ("train-faults");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 180);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_training_replaces_file);
  tcase_add_test (tc, test_stopped_before_eos);
  tcase_add_test (tc, test_interrupted_training);
  tcase_add_test (tc, test_disk_full);
  tcase_add_test (tc, test_read_only_filesystem);
  tcase_add_test (tc, test_file_size_limit);
  tcase_add_test (tc, test_read_only_directory);
  tcase_add_test (tc, test_unwritable_location);
  tcase_add_test (tc, test_sigint_during_training);
  tcase_add_test (tc, test_sigkill_during_training);
  tcase_add_test (tc, test_error_then_eos);
  return s;
}

GST_CHECK_MAIN (train_faults);
