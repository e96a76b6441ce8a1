/* voicepuppet CLI — synthesis runs shared by export and inspect. */
#include "config.h"

#include "vp-cli-synth.h"

#include <string.h>
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>

#include "export/vp-controls.h"
#include "face/vp-layout.h"
#include "model/vp-analyzer.h"
#include "vp-caps.h"

void
vp_cli_synth_init (VpCliSynth *s)
{
  memset (s, 0, sizeof *s);
  s->exaggeration = 1.0;
  s->silence_ms = G_MAXUINT;
  s->guide_weight = -1;
}

void
vp_cli_synth_clear (VpCliSynth *s)
{
  g_clear_pointer (&s->face, vp_face_track_free);
  g_clear_pointer (&s->states, vp_state_track_free);
}

/* ---- the face sink ------------------------------------------------------- */

static GstFlowReturn
face_new_sample (GstAppSink *sink, gpointer user_data)
{
  VpCliFaceSink *fs = user_data;
  GstSample *sample = gst_app_sink_pull_sample (sink);
  GstBuffer *buf;
  GstCaps *caps;
  VpFaceInfo info;
  GstMapInfo map;
  gsize fsize;

  if (sample == NULL)
    return GST_FLOW_EOS;
  buf = gst_sample_get_buffer (sample);
  caps = gst_sample_get_caps (sample);
  vp_face_info_init (&info);
  if (caps == NULL || !vp_face_info_from_caps (&info, caps)) {
    vp_face_info_clear (&info);
    gst_sample_unref (sample);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  g_mutex_lock (&fs->lock);
  if (fs->track == NULL) {
    guint ids[VP_IBUG68_N_POINTS];
    const guint *pids = NULL;

    if (fs->puppet != NULL && fs->puppet->n_points == (guint) info.n_points)
      pids = fs->puppet->point_ids;
    else if (info.layout && vp_layout_subset (info.layout, NULL) == (guint) info.n_points) {
      vp_layout_subset (info.layout, ids);
      pids = ids;
    }
    fs->track = vp_face_track_new (info.fps_n, info.fps_d, info.layout, info.n_points, pids);
  }
  fsize = VP_FACE_INFO_FRAME_SIZE (&info);
  if ((guint) info.n_points == fs->track->n_points && gst_buffer_map (buf, &map, GST_MAP_READ)) {
    guint n = map.size / fsize;

    for (guint j = 0; j < n; j++) {
      const guint8 *frame = map.data + j * fsize;
      VpFaceHeader hdr;
      VpFaceTrackFrame tf;
      guint64 base = GST_BUFFER_OFFSET_IS_VALID (buf) ? GST_BUFFER_OFFSET (buf)
          : vp_face_track_n_frames (fs->track);
      g_autofree float *pts = g_new (float, 2 * (gsize) info.n_points);

      memcpy (&hdr, frame, sizeof hdr);
      memcpy (pts, frame + sizeof hdr, sizeof (float) * 2 * info.n_points);
      tf.index = base + j;
      tf.time = GST_BUFFER_PTS_IS_VALID (buf)
          ? (double) GST_BUFFER_PTS (buf) / GST_SECOND + (double) j * info.fps_d / info.fps_n
          : (double) tf.index * info.fps_d / info.fps_n;
      tf.flags = GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_GAP) ? (hdr.flags & ~1u) : hdr.flags;
      tf.confidence = hdr.confidence;
      tf.pose[0] = hdr.tx;
      tf.pose[1] = hdr.ty;
      tf.pose[2] = hdr.scale;
      tf.pose[3] = hdr.rotation;
      vp_face_track_append (fs->track, &tf, pts);
      g_atomic_int_inc (&fs->n);
    }
    gst_buffer_unmap (buf, &map);
  }
  g_mutex_unlock (&fs->lock);
  vp_face_info_clear (&info);
  gst_sample_unref (sample);
  return GST_FLOW_OK;
}

void
vp_cli_face_sink_attach (VpCliFaceSink *fs, GstElement *appsink, const VpPuppet *puppet)
{
  GstAppSinkCallbacks cb = { 0 };

  g_mutex_init (&fs->lock);
  fs->track = NULL;
  fs->puppet = puppet;
  fs->n = 0;
  cb.new_sample = face_new_sample;
  gst_app_sink_set_callbacks (GST_APP_SINK (appsink), &cb, fs, NULL);
}

/* ---- probes -------------------------------------------------------------- */

typedef struct {
  const VpPuppet *puppet;
  guint input_dims;        /* features per frame vpfeatures sends (vp_puppet_input_dims) */
  VpStateTrack *track;
  GArray *silent;          /* guint8 per feature frame */
} Collect;

static void
states_from_buffer (GstPad *pad, GstBuffer *buf, Collect *c)
{
  GstCaps *caps = gst_pad_get_current_caps (pad);
  VpStatesInfo info;
  GstMapInfo map;

  vp_states_info_init (&info);
  if (caps == NULL || !vp_states_info_from_caps (&info, caps)) {
    if (caps)
      gst_caps_unref (caps);
    return;
  }
  gst_caps_unref (caps);
  if (c->track == NULL) {
    c->track = vp_state_track_new (info.fps_n, info.fps_d, info.n_parts, info.n_states,
        info.posteriors);
    vp_state_track_set_guide_dims (c->track, (guint) info.guide);   /* kept in the track */
  }
  if (gst_buffer_map (buf, &map, GST_MAP_READ)) {
    gsize fsize = vp_states_info_frame_size (&info);

    for (gsize off = 0; off + fsize <= map.size; off += fsize) {
      guint32 st[16];
      g_autofree float *post = NULL;

      g_autofree float *guide = NULL;

      memcpy (st, map.data + off, sizeof (guint32) * MIN (info.n_parts, 16));
      if (info.posteriors) {
        post = g_new (float, info.n_states);
        memcpy (post, map.data + off + sizeof (guint32) * info.n_parts,
            sizeof (float) * info.n_states);
      }
      if (info.guide > 0 && (guint) info.guide == c->track->n_guide) {
        guide = g_new (float, info.guide);
        memcpy (guide, map.data + off + sizeof (guint32) * info.n_parts
            + (info.posteriors ? sizeof (float) * info.n_states : 0),
            sizeof (float) * info.guide);
      }
      vp_state_track_append_guided (c->track, st, post, guide, NULL, 2);
    }
    gst_buffer_unmap (buf, &map);
  }
}

static GstPadProbeReturn
states_probe (GstPad *pad, GstPadProbeInfo *info, gpointer user_data)
{
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER_LIST) {
    GstBufferList *list = GST_PAD_PROBE_INFO_BUFFER_LIST (info);

    for (guint i = 0; i < gst_buffer_list_length (list); i++)
      states_from_buffer (pad, gst_buffer_list_get (list, i), user_data);
  } else {
    states_from_buffer (pad, GST_PAD_PROBE_INFO_BUFFER (info), user_data);
  }
  return GST_PAD_PROBE_OK;
}

static void
features_from_buffer (GstPad *pad, GstBuffer *buf, Collect *c)
{
  GstMapInfo map;
  gsize fsize = sizeof (float) * c->input_dims;

  if (gst_buffer_map (buf, &map, GST_MAP_READ)) {
    for (gsize off = 0; off + fsize <= map.size; off += fsize) {
      g_autofree float *f = g_memdup2 (map.data + off, fsize);
      guint8 s = vp_puppet_frame_silent (c->puppet, f);

      g_array_append_val (c->silent, s);
    }
    gst_buffer_unmap (buf, &map);
  }
}

static GstPadProbeReturn
features_probe (GstPad *pad, GstPadProbeInfo *info, gpointer user_data)
{
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER_LIST) {
    GstBufferList *list = GST_PAD_PROBE_INFO_BUFFER_LIST (info);

    for (guint i = 0; i < gst_buffer_list_length (list); i++)
      features_from_buffer (pad, gst_buffer_list_get (list, i), user_data);
  } else {
    features_from_buffer (pad, GST_PAD_PROBE_INFO_BUFFER (info), user_data);
  }
  return GST_PAD_PROBE_OK;
}

static void
add_probe (GstElement *pipeline, const char *name, GstPadProbeCallback cb, gpointer data)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipeline), name);
  GstPad *pad = gst_element_get_static_pad (e, "src");

  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST, cb, data,
      NULL);
  gst_object_unref (pad);
  gst_object_unref (e);
}

static gchar *
geodesic_desc (const VpCliSynth *s, const char *puppet_q)
{
  g_autofree gchar *rate = s->fps_n > 0
      ? g_strdup_printf (",framerate=%d/%d", s->fps_n, s->fps_d) : g_strdup ("");

  g_autofree gchar *gw = s->guide_weight >= 0
      ? g_strdup_printf (" guide-weight=%g", s->guide_weight) : g_strdup ("");

  return g_strdup_printf ("vpgeodesic name=geodesic puppet=%s exaggeration=%g latency=%u%s%s "
      "! %s%s ! appsink name=face sync=false", puppet_q, s->exaggeration, s->latency_ms,
      s->weighted ? " weighted=true" : "", gw, VP_FACE_MEDIA_TYPE, rate);
}

int
vp_cli_synth_from_audio (VpCliSynth *s, const char *input)
{
  static const char *const needed[] = { "vpfeatures", "vpviterbi", "vpgeodesic", NULL };
  g_autoptr (GError) error = NULL;
  g_autofree gchar *uri = NULL, *props = NULL, *src = NULL, *desc = NULL, *geo = NULL;
  g_autofree gchar *puppet_q = NULL, *silence = NULL;
  GstElement *pipeline, *sink, *features;
  VpCliFaceSink fs;
  Collect c = { 0 };
  VpCliRun run = { 0 };
  int rc;

  if (!vp_cli_require (s->cmd, needed))
    return VP_EXIT_FAILURE;
  if (!vp_cli_features_props (s->puppet, &props, &error))
    return vp_cli_fail (s->cmd, "%s", error->message);
  uri = vp_cli_input_uri (input, VP_CLI_WANT_AUDIO, NULL, &error);
  if (uri == NULL)
    return vp_cli_fail (s->cmd, "%s", error->message);
  src = vp_cli_audio_source (uri);
  puppet_q = vp_cli_quote (s->puppet_location);
  geo = geodesic_desc (s, puppet_q);
  silence = s->silence_ms != G_MAXUINT ? g_strdup_printf (" silence=%u", s->silence_ms)
      : g_strdup ("");
  desc = g_strdup_printf ("%s ! vpfeatures name=features %s ! vpviterbi name=viterbi puppet=%s "
      "latency=%u posteriors=true%s%s ! %s", src, props, puppet_q, s->latency_ms, silence,
      s->guide_weight == 0 ? " guide=false" : "", geo);
  pipeline = vp_cli_launch (s->cmd, s->common, desc);
  if (pipeline == NULL)
    return VP_EXIT_FAILURE;

  c.puppet = s->puppet;
  c.input_dims = vp_puppet_input_dims (s->puppet);
  c.silent = g_array_new (FALSE, FALSE, sizeof (guint8));
  add_probe (pipeline, "viterbi", states_probe, &c);
  add_probe (pipeline, "features", features_probe, &c);
  sink = gst_bin_get_by_name (GST_BIN (pipeline), "face");
  vp_cli_face_sink_attach (&fs, sink, s->puppet);
  features = gst_bin_get_by_name (GST_BIN (pipeline), "features");

  run.cmd = s->cmd;
  run.label = s->cmd;
  run.common = s->common;
  run.position_element = features;
  rc = vp_cli_run (&run, pipeline);

  gst_object_unref (features);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  if (rc == VP_EXIT_OK && (fs.track == NULL || c.track == NULL)) {
    rc = vp_cli_fail (s->cmd, "%s gave no audio (is it a sound file?)", input);
  }
  if (rc == VP_EXIT_OK) {
    for (guint i = 0; i < MIN (c.silent->len, vp_state_track_n_frames (c.track)); i++)
      g_array_index (c.track->silent, guint8, i) = g_array_index (c.silent, guint8, i);
    s->face = g_steal_pointer (&fs.track);
    s->states = g_steal_pointer (&c.track);
  }
  g_clear_pointer (&fs.track, vp_face_track_free);
  g_clear_pointer (&c.track, vp_state_track_free);
  g_mutex_clear (&fs.lock);
  g_array_unref (c.silent);
  return rc;
}

int
vp_cli_synth_from_states (VpCliSynth *s, const VpStateTrack *track)
{
  static const char *const needed[] = { "vpgeodesic", NULL };
  g_autofree gchar *puppet_q = NULL, *desc = NULL, *geo = NULL;
  GstElement *pipeline, *sink, *src;
  VpCliFaceSink fs;
  VpCliRun run = { 0 };
  VpStatesInfo si;
  GstCaps *caps;
  guint n = vp_state_track_n_frames (track);
  int rc;

  if (!vp_cli_require (s->cmd, needed))
    return VP_EXIT_FAILURE;
  puppet_q = vp_cli_quote (s->puppet_location);
  geo = geodesic_desc (s, puppet_q);
  desc = g_strdup_printf ("appsrc name=src format=time ! %s", geo);
  pipeline = vp_cli_launch (s->cmd, s->common, desc);
  if (pipeline == NULL)
    return VP_EXIT_FAILURE;

  src = gst_bin_get_by_name (GST_BIN (pipeline), "src");
  sink = gst_bin_get_by_name (GST_BIN (pipeline), "face");
  vp_cli_face_sink_attach (&fs, sink, s->puppet);
  vp_states_info_init (&si);
  si.n_states = (gint) track->n_states;
  si.n_parts = (gint) track->n_parts;
  si.posteriors = FALSE;
  si.guide = (gint) track->n_guide;   /* the voice network's targets; keys on edited frames */
  si.fps_n = track->fps_n;
  si.fps_d = track->fps_d;
  caps = vp_states_info_to_caps (&si);
  gst_app_src_set_caps (GST_APP_SRC (src), caps);
  gst_caps_unref (caps);

  gst_element_set_state (pipeline, GST_STATE_PAUSED);
  for (guint t = 0; t < n; t++) {
    gsize sb = sizeof (guint32) * track->n_parts, gb = sizeof (float) * track->n_guide;
    GstBuffer *buf = gst_buffer_new_allocate (NULL, sb + gb, NULL);

    gst_buffer_fill (buf, 0, vp_state_track_states (track, t), sb);
    if (track->n_guide > 0) {
      g_autofree float *g = g_new (float, track->n_guide);

      vp_state_track_guide (track, s->puppet, t, g);
      gst_buffer_fill (buf, sb, g, gb);
    }

    GST_BUFFER_PTS (buf) = vp_frame_to_time (t, track->fps_n, track->fps_d);
    GST_BUFFER_DURATION (buf) = vp_frame_duration (t, track->fps_n, track->fps_d);
    GST_BUFFER_OFFSET (buf) = t;
    GST_BUFFER_OFFSET_END (buf) = t + 1;
    gst_app_src_push_buffer (GST_APP_SRC (src), buf);
  }
  gst_app_src_end_of_stream (GST_APP_SRC (src));

  run.cmd = s->cmd;
  run.label = s->cmd;
  run.common = s->common;
  run.done_frames = &fs.n;
  {
    gint fn = s->fps_n > 0 ? s->fps_n : track->fps_n, fd = s->fps_n > 0 ? s->fps_d : track->fps_d;

    run.total_frames = gst_util_uint64_scale (n, (guint64) fn * track->fps_d,
        (guint64) fd * track->fps_n);
  }
  rc = vp_cli_run (&run, pipeline);
  gst_object_unref (src);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  if (rc == VP_EXIT_OK && fs.track == NULL)
    rc = vp_cli_fail (s->cmd, "the state track gave no frames");
  if (rc == VP_EXIT_OK) {
    VpStateTrack *copy = vp_state_track_new (track->fps_n, track->fps_d, track->n_parts,
        track->n_states, FALSE);

    vp_state_track_set_guide_dims (copy, track->n_guide);
    for (guint t = 0; t < n; t++)
      vp_state_track_append_guided (copy, vp_state_track_states (track, t), NULL,
          track->n_guide ? &g_array_index (track->guide, float, (gsize) t * track->n_guide) : NULL,
          track->n_guide ? &g_array_index (track->decoded, guint32, (gsize) t * track->n_parts) : NULL,
          g_array_index (track->silent, guint8, t));
    s->face = g_steal_pointer (&fs.track);
    s->states = copy;
  }
  g_clear_pointer (&fs.track, vp_face_track_free);
  g_mutex_clear (&fs.lock);
  return rc;
}
