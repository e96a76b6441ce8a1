/* voicepuppet — vpviterbi
 *
 * SECTION:element-vpviterbi
 * @title: vpviterbi
 *
 * Decodes voice feature frames (application/x-vp-features) into the most
 * likely sequence of facial states of a puppet (application/x-vp-states),
 * with Viterbi in the puppet's vocal HMM (Brand 1999, §4.4).
 *
 * By default each segment is decoded whole at its end (EOS, a new segment,
 * or, when the puppet knows its energy feature, a long silence): the best
 * path with full forward and backward context. With #GstVpViterbi:latency
 * > 0 it runs a fixed-lag decoder for live use: a frame is decided once
 * `latency` ms of later audio have arrived, and the delay is reported in
 * LATENCY queries.
 *
 * A puppet trained with a spliced-context voice front end (#GstVpTrain:context,
 * voice config `context-*`) reads the voice features vptrain was given, not
 * its voice_dims, and sees a few frames ahead: in fixed-lag mode a frame is
 * then decided `latency` ms plus that look-ahead later, and LATENCY queries
 * include it. Such a puppet does not split utterances at silences.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=voice.f32 blocksize=32 ! \
 *   application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001 ! \
 *   vpviterbi puppet=builtin ! vpgeodesic puppet=builtin ! filesink location=face.f32
 * ]|
 */
#include "config.h"

#include "gstvpviterbi.h"

#include <string.h>

#include "vp-common.h"

GST_DEBUG_CATEGORY_STATIC (gst_vp_viterbi_debug);
#define GST_CAT_DEFAULT gst_vp_viterbi_debug

#define DEFAULT_PUPPET      NULL
#define DEFAULT_LATENCY     0
#define DEFAULT_POSTERIORS  FALSE
#define DEFAULT_SILENCE     1000
#define DEFAULT_EMISSION_SCALE 0.0
#define DEFAULT_POST_MESSAGES  TRUE
#define DEFAULT_GUIDE          TRUE

/* Flag bit on queued timestamps (2^63 ns is ~292 years, never a real PTS). */
#define VP_PENDING_DISCONT (G_GUINT64_CONSTANT (1) << 63)

enum {
  PROP_0,
  PROP_PUPPET,
  PROP_LATENCY,
  PROP_POSTERIORS,
  PROP_SILENCE,
  PROP_EMISSION_SCALE,
  PROP_POST_MESSAGES,
  PROP_GUIDE,
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_FEATURES_CAPS_ANY));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_STATES_CAPS_ANY));

#define gst_vp_viterbi_parent_class parent_class
G_DEFINE_TYPE (GstVpViterbi, gst_vp_viterbi, GST_TYPE_ELEMENT);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE (vpviterbi, "vpviterbi", GST_RANK_NONE,
    GST_TYPE_VP_VITERBI,
    GST_DEBUG_CATEGORY_INIT (gst_vp_viterbi_debug, "vpviterbi", 0, "voice puppetry Viterbi"));

static void gst_vp_viterbi_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec);
static void gst_vp_viterbi_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec);
static void gst_vp_viterbi_finalize (GObject *object);
static GstStateChangeReturn gst_vp_viterbi_change_state (GstElement *element,
    GstStateChange transition);
static GstFlowReturn gst_vp_viterbi_chain (GstPad *pad, GstObject *parent, GstBuffer *buf);
static gboolean gst_vp_viterbi_sink_event (GstPad *pad, GstObject *parent, GstEvent *event);
static gboolean gst_vp_viterbi_sink_query (GstPad *pad, GstObject *parent, GstQuery *query);
static gboolean gst_vp_viterbi_src_query (GstPad *pad, GstObject *parent, GstQuery *query);

static void
gst_vp_viterbi_class_init (GstVpViterbiClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_vp_viterbi_set_property;
  gobject_class->get_property = gst_vp_viterbi_get_property;
  gobject_class->finalize = gst_vp_viterbi_finalize;

  g_object_class_install_property (gobject_class, PROP_PUPPET,
      g_param_spec_string ("puppet", "Puppet",
          "Puppet file to decode with (\"builtin\" or \"builtin-split\" for the built-in demo puppet)",
          DEFAULT_PUPPET,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LATENCY,
      g_param_spec_uint ("latency", "Latency",
          "Fixed-lag decoding: decide each frame after this many ms of look-ahead "
          "(0 = decode whole segments, best quality, for files)",
          0, 60000, DEFAULT_LATENCY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_POSTERIORS,
      g_param_spec_boolean ("posteriors", "Posteriors",
          "Attach every state's posterior probability to each frame",
          DEFAULT_POSTERIORS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_SILENCE,
      g_param_spec_uint ("silence", "Silence split",
          "In segment mode, end an utterance after this many ms of silence so long input is "
          "decoded in pieces (0 = never; needs a puppet whose voice features include energy)",
          0, G_MAXUINT, DEFAULT_SILENCE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_EMISSION_SCALE,
      g_param_spec_double ("emission-scale", "Emission scale",
          "Weight of the voice against the state machine: the decoder sees this times the log "
          "likelihood of the features (below 1: smoother, more averaged motion and a lower "
          "error with posteriors; 0 = the puppet's own, normally 1). Takes effect from the "
          "next frame",
          0.0, 1.0, DEFAULT_EMISSION_SCALE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_POST_MESSAGES,
      g_param_spec_boolean ("post-messages", "Post messages",
          "Post a \"vpviterbi\" element message with each decoded utterance's log-likelihood and "
          "entropy rate (costs a forward-backward pass per utterance, about a tenth of the "
          "synthesis time, unless posteriors are on anyway)",
          DEFAULT_POST_MESSAGES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_GUIDE,
      g_param_spec_boolean ("guide", "Guide",
          "Run the puppet's voice network and send its prediction of the face with each frame "
          "(caps field guide), which vpgeodesic follows together with the states; the latency "
          "then includes the network's look-ahead (8 frames for vptrain's, against the context "
          "front end's 4). No effect for puppets without one",
          DEFAULT_GUIDE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "Voice puppetry state decoder", "Filter/Analyzer/Audio",
      "Finds the most likely facial state sequence for voice features (Viterbi in a puppet's vocal HMM)",
      "voicepuppet developers");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_vp_viterbi_change_state);
}

static void
gst_vp_viterbi_init (GstVpViterbi *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_viterbi_chain));
  gst_pad_set_event_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_viterbi_sink_event));
  gst_pad_set_query_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_viterbi_sink_query));
  /* Accept anything of the right media type, so a mismatch with the
   * puppet reaches set_caps and gets a clear error message. */
  GST_PAD_SET_ACCEPT_TEMPLATE (self->sinkpad);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_query_function (self->srcpad, GST_DEBUG_FUNCPTR (gst_vp_viterbi_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->puppet_location = g_strdup (DEFAULT_PUPPET);
  self->latency_ms = DEFAULT_LATENCY;
  self->posteriors = DEFAULT_POSTERIORS;
  self->silence_ms = DEFAULT_SILENCE;
  self->emission_scale = DEFAULT_EMISSION_SCALE;
  self->post_messages = DEFAULT_POST_MESSAGES;
  self->guide = DEFAULT_GUIDE;
  self->pending_pts = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
  vp_features_info_init (&self->in_info);
  vp_states_info_init (&self->out_info);
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
}

static void
gst_vp_viterbi_finalize (GObject *object)
{
  GstVpViterbi *self = GST_VP_VITERBI (object);

  vp_caps_refused_clear (&self->refused_caps);
  g_free (self->puppet_location);
  g_array_unref (self->pending_pts);
  vp_features_info_clear (&self->in_info);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_vp_viterbi_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstVpViterbi *self = GST_VP_VITERBI (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_PUPPET:
      g_free (self->puppet_location);
      self->puppet_location = g_value_dup_string (value);
      break;
    case PROP_LATENCY:
      self->latency_ms = g_value_get_uint (value);
      break;
    case PROP_POSTERIORS:
      self->posteriors = g_value_get_boolean (value);
      break;
    case PROP_SILENCE:
      self->silence_ms = g_value_get_uint (value);
      break;
    case PROP_EMISSION_SCALE:
      self->emission_scale = g_value_get_double (value);
      self->emission_scale_changed = TRUE;
      break;
    case PROP_POST_MESSAGES:
      self->post_messages = g_value_get_boolean (value);
      break;
    case PROP_GUIDE:
      self->guide = g_value_get_boolean (value);
      if (!self->negotiated)   /* READY: what the next caps will give (0 before a puppet) */
        self->lookahead = self->guide ? self->lookahead_net : self->lookahead_plain;
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_vp_viterbi_get_property (GObject *object, guint prop_id, GValue *value, GParamSpec *pspec)
{
  GstVpViterbi *self = GST_VP_VITERBI (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_PUPPET:
      g_value_set_string (value, self->puppet_location);
      break;
    case PROP_LATENCY:
      g_value_set_uint (value, self->latency_ms);
      break;
    case PROP_POSTERIORS:
      g_value_set_boolean (value, self->posteriors);
      break;
    case PROP_SILENCE:
      g_value_set_uint (value, self->silence_ms);
      break;
    case PROP_EMISSION_SCALE:
      g_value_set_double (value, self->emission_scale);
      break;
    case PROP_POST_MESSAGES:
      g_value_set_boolean (value, self->post_messages);
      break;
    case PROP_GUIDE:
      g_value_set_boolean (value, self->guide);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* ---- state ---------------------------------------------------------------- */

static gboolean
gst_vp_viterbi_open (GstVpViterbi *self)
{
  g_autoptr (GError) error = NULL;
  gchar *location;

  GST_OBJECT_LOCK (self);
  location = g_strdup (self->puppet_location);
  GST_OBJECT_UNLOCK (self);

  self->puppet = vp_element_load_puppet (location, &error);
  if (self->puppet == NULL) {
    vp_element_post_puppet_error (GST_ELEMENT (self), location, error);
  } else {
    /* what its analyzer reads (the context front end changes it) and waits
     * for (the voice network too, when guide is on: known for both values,
     * since guide may still change in READY) */
    VpAnalyzer *an = vp_analyzer_new_full (self->puppet, VP_DECODER_WHOLE, FALSE, 0, TRUE);
    VpAnalyzer *plain = vp_analyzer_new_full (self->puppet, VP_DECODER_WHOLE, FALSE, 0, FALSE);

    self->input_dims = vp_analyzer_input_dims (an);
    GST_OBJECT_LOCK (self);
    self->lookahead_net = vp_analyzer_context_lookahead (an);
    self->lookahead_plain = vp_analyzer_context_lookahead (plain);
    self->lookahead = self->guide ? self->lookahead_net : self->lookahead_plain;
    GST_OBJECT_UNLOCK (self);
    vp_analyzer_free (an);
    vp_analyzer_free (plain);
  }
  g_free (location);
  return self->puppet != NULL;
}

static void
gst_vp_viterbi_reset_stream (GstVpViterbi *self)
{
  if (self->analyzer)
    vp_analyzer_reset (self->analyzer);
  g_array_set_size (self->pending_pts, 0);
  self->pending_head = 0;
  self->base_pts = GST_CLOCK_TIME_NONE;
  self->discont = TRUE;
}

static void
gst_vp_viterbi_close (GstVpViterbi *self)
{
  g_clear_pointer (&self->analyzer, vp_analyzer_free);
  g_clear_pointer (&self->puppet, vp_puppet_free);
  g_clear_pointer (&self->state_buf, g_free);
  g_clear_pointer (&self->post_buf, g_free);
  g_clear_pointer (&self->guide_buf, g_free);
  self->negotiated = FALSE;
}

static GstStateChangeReturn
gst_vp_viterbi_change_state (GstElement *element, GstStateChange transition)
{
  GstVpViterbi *self = GST_VP_VITERBI (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_NULL_TO_READY:
      if (!gst_vp_viterbi_open (self))
        return GST_STATE_CHANGE_FAILURE;
      break;
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      gst_segment_init (&self->segment, GST_FORMAT_TIME);
      self->need_segment = TRUE;
      self->out_offset = 0;
      self->warned_bad_input = FALSE;
      gst_vp_viterbi_reset_stream (self);
      break;
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);

  switch (transition) {
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      vp_caps_refused_clear (&self->refused_caps);
      self->warned_reconfigure = FALSE;
      g_clear_pointer (&self->analyzer, vp_analyzer_free);
      self->negotiated = FALSE;
      break;
    case GST_STATE_CHANGE_READY_TO_NULL:
      gst_vp_viterbi_close (self);
      break;
    default:
      break;
  }
  return ret;
}

/* ---- caps ------------------------------------------------------------------ */

/* What the loaded puppet accepts: its analyzer's input dimension (voice_dims,
 * or the raw features of a context front end) at its training rate. */
static GstCaps *
gst_vp_viterbi_puppet_sink_caps (GstVpViterbi *self)
{
  VpFeaturesInfo info;

  if (self->puppet == NULL)
    return gst_pad_get_pad_template_caps (self->sinkpad);
  vp_features_info_init (&info);
  info.n_dims = (gint) self->input_dims;
  info.fps_n = self->puppet->fps_n;
  info.fps_d = self->puppet->fps_d;
  return vp_features_info_to_caps (&info);
}

static gboolean
gst_vp_viterbi_set_caps (GstVpViterbi *self, GstCaps *caps)
{
  VpPuppet *pp = self->puppet;
  guint latency_ms, silence_ms;
  gboolean posteriors, guide;
  g_autoptr (GstCaps) out_caps = NULL;

  if (pp == NULL)
    return FALSE;
  if (!vp_features_info_from_caps (&self->in_info, caps)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The input is not usable voice feature frames."), ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if ((guint) self->in_info.n_dims != self->input_dims) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The puppet expects %u voice features per frame, but the stream has %d.",
            self->input_dims, self->in_info.n_dims),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (gst_util_fraction_compare (self->in_info.fps_n, self->in_info.fps_d, pp->fps_n,
          pp->fps_d) != 0) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The puppet was trained at %d/%d frames per second, but the voice features arrive "
            "at %d/%d; produce the features at the puppet's rate (vpgeodesic can output any rate).",
            pp->fps_n, pp->fps_d, self->in_info.fps_n, self->in_info.fps_d),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (pp->voice_kinds != NULL && *pp->voice_kinds != '\0' && self->in_info.kinds != NULL
      && strcmp (pp->voice_kinds, self->in_info.kinds) != 0) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The puppet was trained on the voice features \"%s\", but the stream carries \"%s\".",
            pp->voice_kinds, self->in_info.kinds),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }

  GST_OBJECT_LOCK (self);
  latency_ms = self->latency_ms;
  posteriors = self->posteriors;
  silence_ms = self->silence_ms;
  guide = self->guide;
  GST_OBJECT_UNLOCK (self);

  {
    guint lag = latency_ms == 0 ? VP_DECODER_WHOLE
        : (guint) gst_util_uint64_scale_ceil (latency_ms, self->in_info.fps_n,
            (guint64) self->in_info.fps_d * 1000);

    GST_OBJECT_LOCK (self);
    self->lag = lag;
    GST_OBJECT_UNLOCK (self);
  }
  g_clear_pointer (&self->analyzer, vp_analyzer_free);
  self->analyzer = vp_analyzer_new_full (pp, self->lag, posteriors,
      latency_ms == 0 ? (guint) gst_util_uint64_scale_ceil (silence_ms, self->in_info.fps_n,
          (guint64) self->in_info.fps_d * 1000) : 0, guide);
  self->puppet_emission_scale = vp_analyzer_get_emission_scale (self->analyzer);
  {
    /* the look-ahead of the analyzer that runs (guide may have changed in READY) */
    guint la = vp_analyzer_context_lookahead (self->analyzer);
    gboolean changed;

    GST_OBJECT_LOCK (self);
    changed = la != self->lookahead;
    self->lookahead = la;
    GST_OBJECT_UNLOCK (self);
    if (changed)
      gst_element_post_message (GST_ELEMENT (self),
          gst_message_new_latency (GST_OBJECT (self)));
  }
  GST_OBJECT_LOCK (self);
  self->emission_scale_changed = self->emission_scale > 0;   /* applied before the first frame */
  GST_OBJECT_UNLOCK (self);

  vp_states_info_init (&self->out_info);
  self->out_info.n_states = (gint) vp_analyzer_n_states (self->analyzer);
  self->out_info.n_parts = (gint) vp_analyzer_n_parts (self->analyzer);
  self->out_info.posteriors = posteriors;
  self->out_info.guide = (gint) vp_analyzer_guide_dims (self->analyzer);
  self->out_info.fps_n = self->in_info.fps_n;
  self->out_info.fps_d = self->in_info.fps_d;
  g_free (self->state_buf);
  g_free (self->post_buf);
  self->state_buf = g_new0 (guint32, self->out_info.n_parts);
  self->post_buf = g_new0 (gfloat, self->out_info.n_states);
  g_free (self->guide_buf);
  self->guide_buf = g_new0 (gfloat, MAX (self->out_info.guide, 1));
  g_array_set_size (self->pending_pts, 0);
  self->pending_head = 0;

  out_caps = vp_states_info_to_caps (&self->out_info);
  self->negotiated = TRUE;
  GST_DEBUG_OBJECT (self, "lag %u frames, output %" GST_PTR_FORMAT, self->lag, out_caps);
  return gst_pad_push_event (self->srcpad, gst_event_new_caps (out_caps));
}

/* ---- data flow ----------------------------------------------------------- */

static void
gst_vp_viterbi_post_stats (GstVpViterbi *self)
{
  VpFbStats stats;
  guint n_frames;
  GstStructure *s;
  gboolean post;

  GST_OBJECT_LOCK (self);
  post = self->post_messages;
  GST_OBJECT_UNLOCK (self);
  /* not asked: the analyzer never runs the forward-backward for them */
  if (!post || self->analyzer == NULL
      || !vp_analyzer_get_stats (self->analyzer, &n_frames, &stats))
    return;
  s = gst_structure_new ("vpviterbi",
      "frames", G_TYPE_UINT, n_frames,
      "log-likelihood", G_TYPE_DOUBLE, stats.loglik,
      "entropy-rate", G_TYPE_DOUBLE, stats.entropy_rate,
      "marginal-entropy", G_TYPE_DOUBLE, stats.marginal_entropy, NULL);
  gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self), s));
}

/* Pushes every frame the analyzer has decided, one buffer per frame. */
static GstFlowReturn
gst_vp_viterbi_drain (GstVpViterbi *self)
{
  GstBufferList *list = NULL;
  gsize state_bytes = (gsize) self->out_info.n_parts * sizeof (guint32);
  gsize frame_size = vp_states_info_frame_size (&self->out_info);
  gboolean with_post = self->out_info.posteriors;

  gsize guide_at = state_bytes + (with_post ? (gsize) self->out_info.n_states * sizeof (gfloat) : 0);

  while (vp_analyzer_pop_guided (self->analyzer, self->state_buf,
          with_post ? self->post_buf : NULL, self->out_info.guide > 0 ? self->guide_buf : NULL)) {
    GstBuffer *out = gst_buffer_new_allocate (NULL, frame_size, NULL);
    GstClockTime pts;

    g_assert (self->pending_head < self->pending_pts->len);
    pts = g_array_index (self->pending_pts, GstClockTime, self->pending_head++);
    if (pts & VP_PENDING_DISCONT) {
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
      pts &= ~VP_PENDING_DISCONT;
    }
    gst_buffer_fill (out, 0, self->state_buf, state_bytes);
    if (with_post)
      gst_buffer_fill (out, state_bytes, self->post_buf,
          (gsize) self->out_info.n_states * sizeof (gfloat));
    if (self->out_info.guide > 0)
      gst_buffer_fill (out, guide_at, self->guide_buf,
          (gsize) self->out_info.guide * sizeof (gfloat));
    GST_BUFFER_PTS (out) = pts;
    GST_BUFFER_DURATION (out) = vp_frame_duration (self->out_offset, self->out_info.fps_n,
        self->out_info.fps_d);
    GST_BUFFER_OFFSET (out) = self->out_offset;
    GST_BUFFER_OFFSET_END (out) = ++self->out_offset;
    if (list == NULL)
      list = gst_buffer_list_new ();
    gst_buffer_list_add (list, out);
  }
  /* Compact the timestamp queue once it is mostly consumed. */
  if (self->pending_head > 4096 && self->pending_head * 2 > self->pending_pts->len) {
    g_array_remove_range (self->pending_pts, 0, self->pending_head);
    self->pending_head = 0;
  }
  if (list == NULL)
    return GST_FLOW_OK;
  return gst_pad_push_list (self->srcpad, list);
}

static GstFlowReturn
gst_vp_viterbi_finish_utterance (GstVpViterbi *self)
{
  GstFlowReturn ret;

  if (self->analyzer == NULL || vp_analyzer_pending (self->analyzer) == 0)
    return GST_FLOW_OK;
  vp_analyzer_finish (self->analyzer);
  gst_vp_viterbi_post_stats (self);
  ret = gst_vp_viterbi_drain (self);
  if (ret == GST_FLOW_OK)
    gst_pad_push_event (self->srcpad, vp_event_new_utterance_end ());
  return ret;
}

static GstFlowReturn
gst_vp_viterbi_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstVpViterbi *self = GST_VP_VITERBI (parent);
  GstFlowReturn ret = GST_FLOW_OK;
  GstMapInfo map;
  gsize frame_size, n_frames;

  if (!self->negotiated || self->analyzer == NULL) {
    if (self->refused_caps == NULL)   /* else the refusal was the error */
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("No voice feature format was negotiated before data arrived."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  vp_check_reconfigure (GST_ELEMENT (self), self->srcpad, &self->warned_reconfigure);
  if (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DISCONT))
    self->discont = TRUE;

  frame_size = VP_FEATURES_INFO_FRAME_SIZE (&self->in_info);
  if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read an input buffer."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  if (map.size % frame_size != 0) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("A feature buffer of %" G_GSIZE_FORMAT " bytes does not hold whole frames of %d "
            "features (%" G_GSIZE_FORMAT " bytes each).", map.size, self->in_info.n_dims,
            frame_size), (NULL));
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  n_frames = map.size / frame_size;
  /* Frame i of the buffer is at base + i frames; without timestamps the
   * base continues from the previous buffer (counted, not summed, so no
   * rounding drift). A jump away from the expected time is a discontinuity
   * too, and the frame after it carries DISCONT downstream. */
  if (GST_BUFFER_PTS_IS_VALID (buf) && GST_CLOCK_TIME_IS_VALID (self->base_pts)) {
    GstClockTime expect = self->base_pts
        + vp_frame_to_time (self->base_frames, self->in_info.fps_n, self->in_info.fps_d);
    GstClockTime half = vp_frame_duration (0, self->in_info.fps_n, self->in_info.fps_d) / 2;

    if (GST_BUFFER_PTS (buf) > expect + half || GST_BUFFER_PTS (buf) + half < expect)
      self->discont = TRUE;
  }
  if (GST_BUFFER_PTS_IS_VALID (buf)) {
    self->base_pts = GST_BUFFER_PTS (buf);
    self->base_frames = 0;
  } else if (!GST_CLOCK_TIME_IS_VALID (self->base_pts)) {
    self->base_pts = self->segment.start;
    self->base_frames = 0;
  }

  GST_OBJECT_LOCK (self);
  if (self->emission_scale_changed) {
    /* 0: back to the puppet's own weight */
    vp_analyzer_set_emission_scale (self->analyzer, self->emission_scale > 0
        ? self->emission_scale : self->puppet_emission_scale);
    self->emission_scale_changed = FALSE;
  }
  GST_OBJECT_UNLOCK (self);
  for (gsize i = 0; i < n_frames && ret == GST_FLOW_OK; i++) {
    const gfloat *feat = (const gfloat *) (map.data + i * frame_size);
    guint flags;

    GstClockTime pts = self->base_pts
        + vp_frame_to_time (self->base_frames++, self->in_info.fps_n, self->in_info.fps_d);

    /* the top bit of a pending timestamp marks "DISCONT before this frame" */
    if (self->discont) {
      pts |= VP_PENDING_DISCONT;
      self->discont = FALSE;
    }
    g_array_append_val (self->pending_pts, pts);
    flags = vp_analyzer_push (self->analyzer, feat);
    if ((flags & VP_ANALYZER_BAD_INPUT) && !self->warned_bad_input) {
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("Some voice features are not finite numbers (NaN or Inf); they were replaced by the "
              "training mean."), (NULL));
      self->warned_bad_input = TRUE;
    }
    ret = gst_vp_viterbi_drain (self);
    if (ret == GST_FLOW_OK && (flags & VP_ANALYZER_UTTERANCE_END)) {
      gst_vp_viterbi_post_stats (self);
      gst_pad_push_event (self->srcpad, vp_event_new_utterance_end ());
    }
  }
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  return ret;
}

static gboolean
gst_vp_viterbi_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstVpViterbi *self = GST_VP_VITERBI (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      if (vp_caps_refused_again (&self->refused_caps, caps, self->srcpad)) {
        gst_event_unref (event);   /* said once already */
        return FALSE;
      }
      ok = gst_vp_viterbi_set_caps (self, caps);
      vp_caps_note (&self->refused_caps, caps, ok, self->srcpad);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_SEGMENT:{
      const GstSegment *seg;

      gst_event_parse_segment (event, &seg);
      /* A new segment is a new utterance. */
      gst_vp_viterbi_finish_utterance (self);
      if (seg->format == GST_FORMAT_TIME) {
        gst_segment_copy_into (seg, &self->segment);
      } else {
        /* e.g. raw frames from filesrc: timestamps come from the frame count. */
        gst_segment_init (&self->segment, GST_FORMAT_TIME);
        gst_event_unref (event);
        event = gst_event_new_segment (&self->segment);
      }
      self->base_pts = GST_CLOCK_TIME_NONE;
      return gst_pad_push_event (self->srcpad, event);
    }
    case GST_EVENT_EOS:
    case GST_EVENT_SEGMENT_DONE:
      /* the end of the stream or of a segment seek's segment: every held frame out first */
      gst_vp_viterbi_finish_utterance (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_FLUSH_STOP:
      gst_vp_viterbi_reset_stream (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_STREAM_START:
      gst_vp_viterbi_finish_utterance (self);
      gst_vp_viterbi_reset_stream (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_GAP:
      /* Every input frame gives an output frame; a gap forwarded out of order with
       * the delayed frames would confuse downstream. */
      gst_event_unref (event);
      return TRUE;
    default:
      return gst_pad_event_default (pad, parent, event);
  }
}

static gboolean
gst_vp_viterbi_sink_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstVpViterbi *self = GST_VP_VITERBI (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_CAPS:{
      GstCaps *filter, *caps, *result;

      gst_query_parse_caps (query, &filter);
      caps = gst_vp_viterbi_puppet_sink_caps (self);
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
    default:
      return gst_pad_query_default (pad, parent, query);
  }
}

static gboolean
gst_vp_viterbi_src_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstVpViterbi *self = GST_VP_VITERBI (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_LATENCY:{
      gboolean live;
      GstClockTime min, max, ours = 0;
      guint latency_ms, lag, lookahead;

      if (!gst_pad_peer_query (self->sinkpad, query))
        return FALSE;
      gst_query_parse_latency (query, &live, &min, &max);
      GST_OBJECT_LOCK (self);
      latency_ms = self->latency_ms;
      lag = self->lag;
      lookahead = self->lookahead;
      GST_OBJECT_UNLOCK (self);
      if (latency_ms > 0) {
        /* the decoder decides in whole frames, after the context front
         * end's look-ahead (frames at the puppet's rate) */
        if (self->negotiated && lag != VP_DECODER_WHOLE)
          ours = gst_util_uint64_scale (lag + lookahead,
              (guint64) self->in_info.fps_d * GST_SECOND, self->in_info.fps_n);
        else if (self->puppet != NULL)
          ours = (GstClockTime) latency_ms * GST_MSECOND + gst_util_uint64_scale (lookahead,
              (guint64) self->puppet->fps_d * GST_SECOND, self->puppet->fps_n);
        else
          ours = (GstClockTime) latency_ms * GST_MSECOND;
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
