/* voicepuppet — vpfeatures
 *
 * SECTION:element-vpfeatures
 * @title: vpfeatures
 *
 * Computes the acoustic front end of voice puppetry (Brand 1999, §4.1):
 * one feature vector per output (video) frame from mono float audio at any
 * sample rate from 8 to 48 kHz. The groups, chosen with #GstVpFeatures:kinds
 * and listed in order in the output caps' `kinds` field, are autocorrelation
 * LPC (`lpc`), LPC cepstra (`lpc-cepstra`), rastamat-compatible RASTA-PLP
 * and PLP cepstra (`rasta-plp`, `plp`), formants F1–F3 with bandwidths and a
 * validity flag (`formants`), and sonorant band energies with a voicing
 * measure (`bands`); docs/features.md describes every dimension. The audio
 * is resampled to 16 kHz inside, so the features, and their number, do not
 * depend on the input rate.
 *
 * The output frame rate is negotiated with downstream (default 30000/1001,
 * the paper's NTSC rate). Frame k has PTS k/framerate, DURATION one frame
 * and OFFSET k, and describes the audio centred at its PTS plus
 * #GstVpFeatures:av-offset: frames stay on the global frame grid after a
 * seek or a discontinuity, where the analysis restarts. At EOS the last
 * frames are computed with the audio after the end taken as silence.
 *
 * Samples that are NaN or infinite are replaced by 0 (silence); the first
 * time this happens in a stream the element posts a STREAM/FORMAT warning.
 * Output values are always finite (digital silence gives each feature its
 * floor value).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=speech.wav ! wavparse ! audioconvert ! \
 *   audio/x-raw,format=F32LE,channels=1 ! vpfeatures kinds=rasta-plp+bands ! \
 *   application/x-vp-features,framerate=25/1 ! filesink location=features.f32
 * ]|
 */
#include "config.h"

#include "gstvpfeatures.h"

#include <math.h>
#include <string.h>

#include "vp-common.h"

GST_DEBUG_CATEGORY_STATIC (gst_vp_features_debug);
#define GST_CAT_DEFAULT gst_vp_features_debug

#define DEFAULT_KINDS      VP_FEATURE_DEFAULT
#define DEFAULT_LPC_ORDER  0
#define DEFAULT_AV_OFFSET  0
#define MAX_AV_OFFSET      (10 * GST_SECOND)
#define DEFAULT_FPS_N      30000
#define DEFAULT_FPS_D      1001
/* Timestamps further than this from the sample count start a new run. */
#define DISCONT_THRESHOLD  (40 * GST_MSECOND)

enum {
  PROP_0,
  PROP_KINDS,
  PROP_LPC_ORDER,
  PROP_AV_OFFSET,
};

#define SINK_CAPS "audio/x-raw, format=(string)F32LE, layout=(string)interleaved, " \
  "channels=(int)1, rate=(int)[8000,48000]"

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (SINK_CAPS));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_FEATURES_CAPS_ANY));

GType
gst_vp_features_kinds_get_type (void)
{
  static GType type = 0;
  static const GFlagsValue values[] = {
    { VP_FEATURE_LPC, "LPC: ln gain and the p predictor coefficients", "lpc" },
    { VP_FEATURE_LPC_CEPSTRA, "LPC cepstra c1..cp", "lpc-cepstra" },
    { VP_FEATURE_RASTA_PLP, "RASTA-PLP cepstra c0..c12 (rastamat)", "rasta-plp" },
    { VP_FEATURE_PLP, "PLP cepstra c0..c12 (rastamat, no RASTA)", "plp" },
    { VP_FEATURE_FORMANTS, "Formants F1-F3, bandwidths (kHz) and a validity flag", "formants" },
    { VP_FEATURE_BANDS, "Log energy 100-900 Hz, 900-3500 Hz, total; voicing", "bands" },
    { 0, NULL, NULL },
  };

  if (g_once_init_enter (&type)) {
    GType t = g_flags_register_static ("GstVpFeaturesKinds", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define gst_vp_features_parent_class parent_class
G_DEFINE_TYPE (GstVpFeatures, gst_vp_features, GST_TYPE_ELEMENT);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE (vpfeatures, "vpfeatures", GST_RANK_NONE,
    GST_TYPE_VP_FEATURES,
    GST_DEBUG_CATEGORY_INIT (gst_vp_features_debug, "vpfeatures", 0, "voice puppetry features"));

static void gst_vp_features_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec);
static void gst_vp_features_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec);
static void gst_vp_features_finalize (GObject *object);
static GstStateChangeReturn gst_vp_features_change_state (GstElement *element,
    GstStateChange transition);
static GstFlowReturn gst_vp_features_chain (GstPad *pad, GstObject *parent, GstBuffer *buf);
static gboolean gst_vp_features_sink_event (GstPad *pad, GstObject *parent, GstEvent *event);
static gboolean gst_vp_features_src_query (GstPad *pad, GstObject *parent, GstQuery *query);

static void
gst_vp_features_class_init (GstVpFeaturesClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_vp_features_set_property;
  gobject_class->get_property = gst_vp_features_get_property;
  gobject_class->finalize = gst_vp_features_finalize;

  g_object_class_install_property (gobject_class, PROP_KINDS,
      g_param_spec_flags ("kinds", "Kinds",
          "Feature groups to compute, in this order in each vector (none: the default groups)",
          GST_TYPE_VP_FEATURES_KINDS, DEFAULT_KINDS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LPC_ORDER,
      g_param_spec_uint ("lpc-order", "LPC order",
          "Order of the LPC analysis (lpc, lpc-cepstra, formants) at the 16 kHz analysis rate "
          "(0 = 2 + 16 = 18)", 0, 64, DEFAULT_LPC_ORDER,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_AV_OFFSET,
      g_param_spec_int64 ("av-offset", "A/V offset",
          "Frame k describes the audio centred at its timestamp plus this many nanoseconds "
          "(positive: later audio, for audio that lags the face)",
          -MAX_AV_OFFSET, MAX_AV_OFFSET, DEFAULT_AV_OFFSET,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "Voice puppetry acoustic features", "Filter/Analyzer/Audio",
      "One vector of LPC, RASTA-PLP, formant and band-energy features per video frame",
      "voicepuppet developers");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_vp_features_change_state);

  gst_type_mark_as_plugin_api (GST_TYPE_VP_FEATURES_KINDS, 0);
}

static void
gst_vp_features_init (GstVpFeatures *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_features_chain));
  gst_pad_set_event_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_features_sink_event));
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_query_function (self->srcpad, GST_DEBUG_FUNCPTR (gst_vp_features_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->kinds = DEFAULT_KINDS;
  self->lpc_order = DEFAULT_LPC_ORDER;
  self->av_offset = DEFAULT_AV_OFFSET;
  self->latency = GST_CLOCK_TIME_NONE;
  gst_audio_info_init (&self->in_info);
  vp_features_info_init (&self->out_info);
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
}

static void
gst_vp_features_finalize (GObject *object)
{
  GstVpFeatures *self = GST_VP_FEATURES (object);

  vp_caps_refused_clear (&self->refused_caps);
  g_clear_pointer (&self->analyser, vp_features_free);
  g_clear_pointer (&self->frame, g_free);
  vp_features_info_clear (&self->out_info);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_vp_features_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstVpFeatures *self = GST_VP_FEATURES (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_KINDS:
      /* at least one group */
      self->kinds = g_value_get_flags (value) ? g_value_get_flags (value) : DEFAULT_KINDS;
      break;
    case PROP_LPC_ORDER:
      self->lpc_order = g_value_get_uint (value);
      break;
    case PROP_AV_OFFSET:
      self->av_offset = g_value_get_int64 (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_vp_features_get_property (GObject *object, guint prop_id, GValue *value, GParamSpec *pspec)
{
  GstVpFeatures *self = GST_VP_FEATURES (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_KINDS:
      g_value_set_flags (value, self->kinds);
      break;
    case PROP_LPC_ORDER:
      g_value_set_uint (value, self->lpc_order);
      break;
    case PROP_AV_OFFSET:
      g_value_set_int64 (value, self->av_offset);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* The analyser configuration from the properties, for input rate `rate`. */
static void
gst_vp_features_config (GstVpFeatures *self, guint rate, gint fps_n, gint fps_d,
    VpFeaturesConfig *cfg)
{
  vp_features_config_init (cfg);
  cfg->sample_rate = rate;
  cfg->fps_n = fps_n;
  cfg->fps_d = fps_d;
  GST_OBJECT_LOCK (self);
  cfg->kinds = self->kinds;
  cfg->lpc_order = self->lpc_order;
  cfg->av_offset = (double) self->av_offset / GST_SECOND;
  GST_OBJECT_UNLOCK (self);
}

/* ---- output ---------------------------------------------------------------- */

/* Pushes every completed frame, one buffer per frame, as one list. */
static GstFlowReturn
gst_vp_features_push_ready (GstVpFeatures *self)
{
  GstBufferList *list = NULL;
  gsize size = VP_FEATURES_INFO_FRAME_SIZE (&self->out_info);
  gint fps_n = self->out_info.fps_n, fps_d = self->out_info.fps_d;
  guint64 k;

  if (self->analyser == NULL)
    return GST_FLOW_OK;
  while (vp_features_pull (self->analyser, self->frame, &k)) {
    GstBuffer *out = gst_buffer_new_memdup (self->frame, size);

    GST_BUFFER_PTS (out) = vp_frame_to_time (k, fps_n, fps_d);
    GST_BUFFER_DURATION (out) = vp_frame_duration (k, fps_n, fps_d);
    GST_BUFFER_OFFSET (out) = k;
    GST_BUFFER_OFFSET_END (out) = k + 1;
    if (self->discont) {
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
      self->discont = FALSE;
    }
    if (list == NULL)
      list = gst_buffer_list_new ();
    gst_buffer_list_add (list, out);
  }
  if (list == NULL)
    return GST_FLOW_OK;
  return gst_pad_push_list (self->srcpad, list);
}

/* End of a run (EOS, new segment, discontinuity, rate change): the last
 * frames, with silence after the end. */
static GstFlowReturn
gst_vp_features_finish_run (GstVpFeatures *self)
{
  if (self->analyser == NULL || !self->running)
    return GST_FLOW_OK;
  vp_features_flush (self->analyser);
  self->running = FALSE;
  return gst_vp_features_push_ready (self);
}

/* Start a run whose first sample has timestamp `start`: frames continue on
 * the global grid k·fps_d/fps_n from the first one at or after `start`. */
static void
gst_vp_features_start_run (GstVpFeatures *self, GstClockTime start)
{
  gint fps_n = self->out_info.fps_n, fps_d = self->out_info.fps_d;
  guint64 k0 = gst_util_uint64_scale_ceil (start, fps_n, (guint64) fps_d * GST_SECOND);
  double lead;

  /* grid timestamps are rounded down to ns: keep frame k0 − 1 if it rounds onto start */
  if (k0 > 0 && vp_frame_to_time (k0 - 1, fps_n, fps_d) >= start)
    k0--;
  lead = (double) k0 * fps_d / fps_n - (double) start / GST_SECOND;
  vp_features_restart (self->analyser, k0, MAX (lead, 0.0));
  self->running = TRUE;
  self->run_start = start;
  self->run_samples = 0;
  self->discont = TRUE;
  GST_DEBUG_OBJECT (self, "run from %" GST_TIME_FORMAT ", first frame %" G_GUINT64_FORMAT
      ", lead %.6f s", GST_TIME_ARGS (start), k0, lead);
}

/* ---- caps ---------------------------------------------------------------- */

/* What we can output with the current properties (any frame rate). */
static GstCaps *
gst_vp_features_src_caps (GstVpFeatures *self)
{
  VpFeaturesConfig cfg;
  gchar *kinds;
  GstCaps *caps;

  gst_vp_features_config (self, 16000, DEFAULT_FPS_N, DEFAULT_FPS_D, &cfg);
  kinds = vp_feature_kinds_to_string (cfg.kinds);
  caps = gst_caps_new_simple (VP_FEATURES_MEDIA_TYPE,
      "format", G_TYPE_STRING, "F32LE",
      "n-dims", G_TYPE_INT, (gint) vp_features_config_n_dims (&cfg),
      "framerate", GST_TYPE_FRACTION_RANGE, 1, 1, 1000, 1,
      "kinds", G_TYPE_STRING, kinds, NULL);
  g_free (kinds);
  return caps;
}

/* Fix the output caps with downstream: the frame rate nearest 30000/1001
 * that downstream accepts. */
static gboolean
gst_vp_features_negotiate_src (GstVpFeatures *self)
{
  GstCaps *ours = gst_vp_features_src_caps (self), *peer, *caps;
  GstStructure *s;
  gboolean ok;

  peer = gst_pad_peer_query_caps (self->srcpad, ours);
  gst_caps_unref (ours);
  if (gst_caps_is_empty (peer)) {
    gst_caps_unref (peer);
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("Downstream accepts none of the feature formats vpfeatures can produce."),
        ("check the downstream caps (n-dims, framerate, kinds)"));
    return FALSE;
  }
  caps = gst_caps_truncate (peer);
  caps = gst_caps_make_writable (caps);
  s = gst_caps_get_structure (caps, 0);
  gst_structure_fixate_field_nearest_fraction (s, "framerate", DEFAULT_FPS_N, DEFAULT_FPS_D);
  caps = gst_caps_fixate (caps);

  vp_features_info_clear (&self->out_info);
  if (!vp_features_info_from_caps (&self->out_info, caps)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("Could not agree on a feature format with downstream."), ("caps %" GST_PTR_FORMAT, caps));
    gst_caps_unref (caps);
    return FALSE;
  }
  GST_DEBUG_OBJECT (self, "output %" GST_PTR_FORMAT, caps);
  ok = gst_pad_push_event (self->srcpad, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  return ok;
}

static gboolean
gst_vp_features_set_caps (GstVpFeatures *self, GstCaps *caps)
{
  GstAudioInfo info;
  VpFeaturesConfig cfg;
  GError *error = NULL;

  if (!gst_audio_info_from_caps (&info, caps) || GST_AUDIO_INFO_CHANNELS (&info) != 1
      || GST_AUDIO_INFO_FORMAT (&info) != GST_AUDIO_FORMAT_F32LE) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("vpfeatures needs mono 32-bit float audio (use audioconvert)."), ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (self->analyser != NULL && GST_AUDIO_INFO_RATE (&info) == GST_AUDIO_INFO_RATE (&self->in_info))
    return TRUE;               /* nothing changed that matters */

  /* a new rate: finish what the old analyser holds, then start over */
  gst_vp_features_finish_run (self);
  g_clear_pointer (&self->analyser, vp_features_free);
  self->in_info = info;

  if (self->out_info.n_dims == 0 && !gst_vp_features_negotiate_src (self))
    return FALSE;
  gst_vp_features_config (self, GST_AUDIO_INFO_RATE (&info), self->out_info.fps_n,
      self->out_info.fps_d, &cfg);
  self->analyser = vp_features_new (&cfg, &error);
  if (self->analyser == NULL) {
    GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS,
        ("Invalid feature settings: %s", error->message), (NULL));
    g_error_free (error);
    return FALSE;
  }
  g_assert ((gint) vp_features_n_dims (self->analyser) == self->out_info.n_dims);
  g_free (self->frame);
  self->frame = g_new (gfloat, self->out_info.n_dims);
  self->running = FALSE;
  GST_OBJECT_LOCK (self);
  self->latency = (GstClockTime) ceil (vp_features_latency (self->analyser) * GST_SECOND);
  GST_OBJECT_UNLOCK (self);
  GST_DEBUG_OBJECT (self, "analysing %d Hz audio, latency %.1f ms", GST_AUDIO_INFO_RATE (&info),
      1000.0 * vp_features_latency (self->analyser));
  return TRUE;
}

/* ---- data flow ----------------------------------------------------------- */

/* Feeds n samples whose first has timestamp pts (may be NONE). */
static GstFlowReturn
gst_vp_features_process (GstVpFeatures *self, GstClockTime pts, gboolean discont,
    const gfloat *samples, gsize n)
{
  gint rate = GST_AUDIO_INFO_RATE (&self->in_info);
  GstFlowReturn ret = GST_FLOW_OK;
  gsize bad;

  if (self->running) {
    GstClockTime expected = self->run_start
        + gst_util_uint64_scale (self->run_samples, GST_SECOND, rate);

    if (discont || (GST_CLOCK_TIME_IS_VALID (pts)
            && (pts > expected + DISCONT_THRESHOLD || pts + DISCONT_THRESHOLD < expected))) {
      GST_DEBUG_OBJECT (self, "discontinuity: %" GST_TIME_FORMAT " instead of %" GST_TIME_FORMAT,
          GST_TIME_ARGS (pts), GST_TIME_ARGS (expected));
      ret = gst_vp_features_finish_run (self);
      if (!GST_CLOCK_TIME_IS_VALID (pts))
        pts = expected;
    }
  }
  if (ret != GST_FLOW_OK)
    return ret;
  if (!self->running) {
    GstClockTime start = pts;

    if (!GST_CLOCK_TIME_IS_VALID (start))
      start = GST_CLOCK_TIME_IS_VALID (self->segment.start) ? self->segment.start : 0;
    gst_vp_features_start_run (self, start);
  }

  bad = vp_features_push (self->analyser, samples, n);
  self->run_samples += n;
  if (bad > 0 && !self->warned_nonfinite) {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("The audio contains samples that are not finite numbers (NaN or Inf); they are "
            "treated as silence."), ("%" G_GSIZE_FORMAT " such samples in one buffer", bad));
    self->warned_nonfinite = TRUE;
  }
  return gst_vp_features_push_ready (self);
}

static GstFlowReturn
gst_vp_features_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstVpFeatures *self = GST_VP_FEATURES (parent);
  GstFlowReturn ret;
  GstMapInfo map;

  if (self->analyser == NULL) {
    if (self->refused_caps == NULL)   /* else the refusal was the error */
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("No audio format was negotiated before data arrived."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  vp_check_reconfigure (GST_ELEMENT (self), self->srcpad, &self->warned_reconfigure);
  if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read an input buffer."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  ret = gst_vp_features_process (self, GST_BUFFER_PTS (buf),
      GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DISCONT),
      (const gfloat *) map.data, map.size / sizeof (gfloat));
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  return ret;
}

/* A GAP is silence: analyse it as zeros, so frames keep coming. */
static void
gst_vp_features_gap (GstVpFeatures *self, GstEvent *event)
{
  GstClockTime ts, dur;
  gsize n, done = 0;
  gfloat zeros[1024] = { 0 };
  GstFlowReturn ret = GST_FLOW_OK;

  gst_event_parse_gap (event, &ts, &dur);
  if (!GST_CLOCK_TIME_IS_VALID (dur))
    return;
  n = gst_util_uint64_scale_round (dur, GST_AUDIO_INFO_RATE (&self->in_info), GST_SECOND);
  while (done < n && ret == GST_FLOW_OK) {
    gsize m = MIN (n - done, G_N_ELEMENTS (zeros));

    ret = gst_vp_features_process (self, done == 0 ? ts : GST_CLOCK_TIME_NONE, FALSE, zeros, m);
    done += m;
  }
}

static void
gst_vp_features_reset_stream (GstVpFeatures *self)
{
  if (self->analyser)
    vp_features_reset (self->analyser);
  self->running = FALSE;
}

static gboolean
gst_vp_features_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstVpFeatures *self = GST_VP_FEATURES (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      if (vp_caps_refused_again (&self->refused_caps, caps, self->srcpad)) {
        gst_event_unref (event);   /* said once already */
        return FALSE;
      }
      ok = gst_vp_features_set_caps (self, caps);
      vp_caps_note (&self->refused_caps, caps, ok, self->srcpad);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_SEGMENT:{
      const GstSegment *seg;

      gst_event_parse_segment (event, &seg);
      gst_vp_features_finish_run (self);
      if (seg->format == GST_FORMAT_TIME) {
        gst_segment_copy_into (seg, &self->segment);
      } else {
        /* timestamps then come from the sample count */
        gst_segment_init (&self->segment, GST_FORMAT_TIME);
        gst_event_unref (event);
        event = gst_event_new_segment (&self->segment);
      }
      return gst_pad_push_event (self->srcpad, event);
    }
    case GST_EVENT_GAP:
      if (self->analyser == NULL)
        return gst_pad_event_default (pad, parent, event);
      gst_vp_features_gap (self, event);
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_EOS:
    case GST_EVENT_SEGMENT_DONE:
      /* the end of the stream or of a segment seek's segment: the last frames first */
      gst_vp_features_finish_run (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_FLUSH_STOP:
      gst_vp_features_reset_stream (self);
      gst_segment_init (&self->segment, GST_FORMAT_TIME);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_STREAM_START:
      gst_vp_features_finish_run (self);
      gst_vp_features_reset_stream (self);
      self->warned_nonfinite = FALSE;
      return gst_pad_push_event (self->srcpad, event);
    default:
      return gst_pad_event_default (pad, parent, event);
  }
}

static gboolean
gst_vp_features_src_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstVpFeatures *self = GST_VP_FEATURES (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_CAPS:{
      GstCaps *filter, *caps, *result;

      gst_query_parse_caps (query, &filter);
      caps = gst_pad_has_current_caps (pad) ? gst_pad_get_current_caps (pad)
          : gst_vp_features_src_caps (self);
      if (filter) {
        result = gst_caps_intersect_full (filter, caps, GST_CAPS_INTERSECT_FIRST);
        gst_caps_unref (caps);
      } else {
        result = caps;
      }
      gst_query_set_caps_result (query, result);
      gst_caps_unref (result);
      return TRUE;
    }
    case GST_QUERY_LATENCY:{
      gboolean live;
      GstClockTime min, max, ours;

      if (!gst_pad_peer_query (self->sinkpad, query))
        return FALSE;
      gst_query_parse_latency (query, &live, &min, &max);
      /* a frame is complete once the audio up to its window's end has
       * arrived; known once the input rate is (else the 48 kHz bound) */
      GST_OBJECT_LOCK (self);
      ours = self->latency;
      GST_OBJECT_UNLOCK (self);
      if (!GST_CLOCK_TIME_IS_VALID (ours)) {
        VpFeaturesConfig cfg;
        VpFeatures *probe;

        gst_vp_features_config (self, 48000, DEFAULT_FPS_N, DEFAULT_FPS_D, &cfg);
        probe = vp_features_new (&cfg, NULL);
        ours = probe ? (GstClockTime) ceil (vp_features_latency (probe) * GST_SECOND) : 0;
        vp_features_free (probe);
      }
      min += ours;
      if (GST_CLOCK_TIME_IS_VALID (max))
        max += ours;
      gst_query_set_latency (query, live, min, max);
      return TRUE;
    }
    default:
      return gst_pad_query_default (pad, parent, query);
  }
}

static GstStateChangeReturn
gst_vp_features_change_state (GstElement *element, GstStateChange transition)
{
  GstVpFeatures *self = GST_VP_FEATURES (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      gst_segment_init (&self->segment, GST_FORMAT_TIME);
      self->running = FALSE;
      self->warned_nonfinite = FALSE;
      break;
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);

  switch (transition) {
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      vp_caps_refused_clear (&self->refused_caps);
      self->warned_reconfigure = FALSE;
      g_clear_pointer (&self->analyser, vp_features_free);
      g_clear_pointer (&self->frame, g_free);
      vp_features_info_clear (&self->out_info);
      vp_features_info_init (&self->out_info);
      gst_audio_info_init (&self->in_info);
      self->running = FALSE;
      GST_OBJECT_LOCK (self);
      self->latency = GST_CLOCK_TIME_NONE;
      GST_OBJECT_UNLOCK (self);
      break;
    default:
      break;
  }
  return ret;
}
