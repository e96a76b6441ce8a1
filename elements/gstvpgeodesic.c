/* voicepuppet — vpgeodesic
 *
 * SECTION:element-vpgeodesic
 * @title: vpgeodesic
 *
 * Turns a facial state sequence (application/x-vp-states, from vpviterbi)
 * into the most likely smooth face trajectory (application/x-vp-face): the
 * path through the states' Gaussians over position *and velocity* that
 * maximises the likelihood (Brand 1999, §4.5), solved exactly as a block
 * tridiagonal system. No ad-hoc smoothing.
 *
 * The output frame rate is negotiated downstream (default: the input rate);
 * the velocity terms are rescaled so motion keeps its speed at any rate.
 * With #GstVpGeodesic:weighted the trajectory uses every state in proportion
 * to its posterior (vpviterbi posteriors=true) instead of the single best
 * path. When the state stream carries the puppet's voice-network prediction
 * (vpviterbi guide=true, the default; caps field guide), the trajectory is
 * also pulled towards it with #GstVpGeodesic:guide-weight: the states give
 * the dynamics, the network the shape (docs/design-notes.md). Both together
 * score best (docs/results.md).
 * #GstVpGeodesic:exaggeration scales the motion away from the mean face.
 * Points are in the normalised face frame of the puppet's layout.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 ... ! vpviterbi puppet=actor.puppet ! vpgeodesic puppet=actor.puppet \
 *   exaggeration=1.3 ! application/x-vp-face,framerate=60/1 ! ...
 * ]|
 */
#include "config.h"

#include "gstvpgeodesic.h"

#include <string.h>

#include "vp-common.h"

GST_DEBUG_CATEGORY_STATIC (gst_vp_geodesic_debug);
#define GST_CAT_DEFAULT gst_vp_geodesic_debug

#define DEFAULT_PUPPET       NULL
#define DEFAULT_EXAGGERATION 1.0
#define DEFAULT_LATENCY      0
#define DEFAULT_WEIGHTED     FALSE
#define DEFAULT_GUIDE_WEIGHT -1.0

enum {
  PROP_0,
  PROP_PUPPET,
  PROP_EXAGGERATION,
  PROP_LATENCY,
  PROP_WEIGHTED,
  PROP_GUIDE_WEIGHT,
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_STATES_CAPS_ANY));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_FACE_CAPS_ANY));

#define gst_vp_geodesic_parent_class parent_class
G_DEFINE_TYPE (GstVpGeodesic, gst_vp_geodesic, GST_TYPE_ELEMENT);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE (vpgeodesic, "vpgeodesic", GST_RANK_NONE,
    GST_TYPE_VP_GEODESIC,
    GST_DEBUG_CATEGORY_INIT (gst_vp_geodesic_debug, "vpgeodesic", 0, "voice puppetry geodesic"));

static void gst_vp_geodesic_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec);
static void gst_vp_geodesic_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec);
static void gst_vp_geodesic_finalize (GObject *object);
static GstStateChangeReturn gst_vp_geodesic_change_state (GstElement *element,
    GstStateChange transition);
static GstFlowReturn gst_vp_geodesic_chain (GstPad *pad, GstObject *parent, GstBuffer *buf);
static gboolean gst_vp_geodesic_sink_event (GstPad *pad, GstObject *parent, GstEvent *event);
static gboolean gst_vp_geodesic_sink_query (GstPad *pad, GstObject *parent, GstQuery *query);
static gboolean gst_vp_geodesic_src_query (GstPad *pad, GstObject *parent, GstQuery *query);

static void
gst_vp_geodesic_class_init (GstVpGeodesicClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_vp_geodesic_set_property;
  gobject_class->get_property = gst_vp_geodesic_get_property;
  gobject_class->finalize = gst_vp_geodesic_finalize;

  g_object_class_install_property (gobject_class, PROP_PUPPET,
      g_param_spec_string ("puppet", "Puppet",
          "Puppet file to synthesise with (\"builtin\" or \"builtin-split\" for the built-in demo puppet)",
          DEFAULT_PUPPET,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_EXAGGERATION,
      g_param_spec_double ("exaggeration", "Exaggeration",
          "Scales the motion away from the puppet's mean face (1 = as learned, 0 = still mean face)",
          0.0, 10.0, DEFAULT_EXAGGERATION,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_CONTROLLABLE
          | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_LATENCY,
      g_param_spec_uint ("latency", "Latency",
          "Sliding-window synthesis with this many ms of look-ahead "
          "(0 = solve whole utterances, exact, for files)",
          0, 60000, DEFAULT_LATENCY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_WEIGHTED,
      g_param_spec_boolean ("weighted", "Posterior weighted",
          "Weight every state by its posterior instead of following the single best path "
          "(needs vpviterbi posteriors=true)",
          DEFAULT_WEIGHTED,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_GUIDE_WEIGHT,
      g_param_spec_double ("guide-weight", "Guide weight",
          "How strongly the trajectory follows the voice network's prediction when the states "
          "carry one (vpviterbi guide=true): its precision is this times the inverse of the "
          "network's residual variance in training (-1 = the puppet's, normally 8; 0 = states "
          "only). Takes effect from the next utterance",
          -1.0, 1e6, DEFAULT_GUIDE_WEIGHT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "Voice puppetry trajectory synthesis", "Filter/Converter",
      "Synthesises the most likely smooth face trajectory through a facial state sequence",
      "voicepuppet developers");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_vp_geodesic_change_state);
}

static void
gst_vp_geodesic_init (GstVpGeodesic *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_geodesic_chain));
  gst_pad_set_event_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_geodesic_sink_event));
  gst_pad_set_query_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_vp_geodesic_sink_query));
  /* Accept anything of the right media type, so a mismatch with the
   * puppet reaches set_caps and gets a clear error message. */
  GST_PAD_SET_ACCEPT_TEMPLATE (self->sinkpad);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_query_function (self->srcpad, GST_DEBUG_FUNCPTR (gst_vp_geodesic_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->puppet_location = g_strdup (DEFAULT_PUPPET);
  self->exaggeration = DEFAULT_EXAGGERATION;
  self->latency_ms = DEFAULT_LATENCY;
  self->weighted = DEFAULT_WEIGHTED;
  self->guide_weight = DEFAULT_GUIDE_WEIGHT;
  vp_states_info_init (&self->in_info);
  vp_face_info_init (&self->out_info);
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
}

static void
gst_vp_geodesic_finalize (GObject *object)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (object);

  vp_caps_refused_clear (&self->refused_caps);
  g_free (self->puppet_location);
  vp_face_info_clear (&self->out_info);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_vp_geodesic_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_PUPPET:
      g_free (self->puppet_location);
      self->puppet_location = g_value_dup_string (value);
      break;
    case PROP_EXAGGERATION:
      self->exaggeration = g_value_get_double (value);
      break;
    case PROP_LATENCY:
      self->latency_ms = g_value_get_uint (value);
      break;
    case PROP_WEIGHTED:
      self->weighted = g_value_get_boolean (value);
      break;
    case PROP_GUIDE_WEIGHT:
      self->guide_weight = g_value_get_double (value);
      self->guide_changed = TRUE;
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_vp_geodesic_get_property (GObject *object, guint prop_id, GValue *value, GParamSpec *pspec)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_PUPPET:
      g_value_set_string (value, self->puppet_location);
      break;
    case PROP_EXAGGERATION:
      g_value_set_double (value, self->exaggeration);
      break;
    case PROP_LATENCY:
      g_value_set_uint (value, self->latency_ms);
      break;
    case PROP_WEIGHTED:
      g_value_set_boolean (value, self->weighted);
      break;
    case PROP_GUIDE_WEIGHT:
      g_value_set_double (value, self->guide_weight);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* ---- state ---------------------------------------------------------------- */

static void
gst_vp_geodesic_reset_stream (GstVpGeodesic *self)
{
  if (self->synth)
    vp_synthesizer_reset (self->synth);
  self->in_utterance = FALSE;
  self->n_out = 0;
  self->next_in_pts = GST_CLOCK_TIME_NONE;
  self->discont = TRUE;
}

static GstStateChangeReturn
gst_vp_geodesic_change_state (GstElement *element, GstStateChange transition)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_NULL_TO_READY:{
      g_autoptr (GError) error = NULL;
      gchar *location;

      GST_OBJECT_LOCK (self);
      location = g_strdup (self->puppet_location);
      GST_OBJECT_UNLOCK (self);
      self->puppet = vp_element_load_puppet (location, &error);
      if (self->puppet == NULL)
        vp_element_post_puppet_error (element, location, error);
      g_free (location);
      if (self->puppet == NULL)
        return GST_STATE_CHANGE_FAILURE;
      break;
    }
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      gst_segment_init (&self->segment, GST_FORMAT_TIME);
      gst_vp_geodesic_reset_stream (self);
      break;
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);

  switch (transition) {
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      vp_caps_refused_clear (&self->refused_caps);
      self->warned_reconfigure = FALSE;
      g_clear_pointer (&self->synth, vp_synthesizer_free);
      self->negotiated = FALSE;
      break;
    case GST_STATE_CHANGE_READY_TO_NULL:
      g_clear_pointer (&self->synth, vp_synthesizer_free);
      g_clear_pointer (&self->puppet, vp_puppet_free);
      g_clear_pointer (&self->points, g_free);
      g_clear_pointer (&self->guide_buf, g_free);
      self->negotiated = FALSE;
      break;
    default:
      break;
  }
  return ret;
}

/* ---- caps ------------------------------------------------------------------ */

static GstCaps *
gst_vp_geodesic_puppet_sink_caps (GstVpGeodesic *self)
{
  VpStatesInfo info;
  GstCaps *caps;

  if (self->puppet == NULL)
    return gst_pad_get_pad_template_caps (self->sinkpad);
  vp_states_info_init (&info);
  info.n_states = (gint) vp_puppet_total_states (self->puppet);
  info.n_parts = (gint) self->puppet->n_parts;
  info.fps_n = self->puppet->fps_n;
  info.fps_d = self->puppet->fps_d;
  caps = vp_states_info_to_caps (&info);
  /* with or without posteriors and the guide */
  gst_structure_remove_field (gst_caps_get_structure (caps, 0), "posteriors");
  gst_structure_remove_field (gst_caps_get_structure (caps, 0), "guide");
  return caps;
}

/* Output caps: the puppet's points at the rate downstream prefers, nearest
 * to the input rate. */
static GstCaps *
gst_vp_geodesic_fixate_src_caps (GstVpGeodesic *self)
{
  VpFaceInfo info;
  GstCaps *ours, *peer, *caps;
  GstStructure *s;

  vp_face_info_init (&info);
  info.n_points = (gint) self->puppet->n_points;
  info.layout = self->puppet->layout;
  info.fps_n = 1;
  info.fps_d = 1;
  ours = vp_face_info_to_caps (&info);
  gst_caps_set_simple (ours, "framerate", GST_TYPE_FRACTION_RANGE, 1, 1, 1000, 1, NULL);
  peer = gst_pad_peer_query_caps (self->srcpad, ours);
  gst_caps_unref (ours);
  if (gst_caps_is_empty (peer)) {
    gst_caps_unref (peer);
    return NULL;
  }
  caps = gst_caps_truncate (peer);
  caps = gst_caps_make_writable (caps);
  s = gst_caps_get_structure (caps, 0);
  gst_structure_fixate_field_nearest_fraction (s, "framerate", self->in_info.fps_n,
      self->in_info.fps_d);
  return gst_caps_fixate (caps);
}

static gboolean
gst_vp_geodesic_set_caps (GstVpGeodesic *self, GstCaps *caps)
{
  VpPuppet *pp = self->puppet;
  VpSynthesizerConfig cfg = { 0, };
  g_autoptr (GError) error = NULL;
  g_autoptr (GstCaps) out_caps = NULL;
  guint latency_ms;

  if (pp == NULL)
    return FALSE;
  if (!vp_states_info_from_caps (&self->in_info, caps)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The input is not a usable facial state stream."), ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if ((guint) self->in_info.n_states != vp_puppet_total_states (pp)
      || (guint) self->in_info.n_parts != pp->n_parts) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The state stream has %d states in %d parts, but the puppet has %u states in %u parts: "
            "are vpviterbi and vpgeodesic using the same puppet?",
            self->in_info.n_states, self->in_info.n_parts, vp_puppet_total_states (pp),
            pp->n_parts), ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (gst_util_fraction_compare (self->in_info.fps_n, self->in_info.fps_d, pp->fps_n,
          pp->fps_d) != 0) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The states arrive at %d/%d frames per second, but the puppet was trained at %d/%d.",
            self->in_info.fps_n, self->in_info.fps_d, pp->fps_n, pp->fps_d),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }

  GST_OBJECT_LOCK (self);
  cfg.exaggeration = self->exaggeration;
  cfg.use_posteriors = self->weighted;
  latency_ms = self->latency_ms;
  GST_OBJECT_UNLOCK (self);

  if (cfg.use_posteriors && !self->in_info.posteriors) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("Posterior-weighted synthesis needs state posteriors: set posteriors=true on vpviterbi."),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }

  out_caps = gst_vp_geodesic_fixate_src_caps (self);
  if (out_caps == NULL || !vp_face_info_from_caps (&self->out_info, out_caps)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("Downstream does not accept %u-point faces in the \"%s\" layout at any frame rate "
            "(check the caps after vpgeodesic: layout, n-points, framerate).", pp->n_points,
            pp->layout), (NULL));
    return FALSE;
  }

  cfg.in_fps_n = self->in_info.fps_n;
  cfg.in_fps_d = self->in_info.fps_d;
  cfg.out_fps_n = self->out_info.fps_n;
  cfg.out_fps_d = self->out_info.fps_d;
  self->lag = latency_ms == 0 ? VP_DECODER_WHOLE
      : (guint) gst_util_uint64_scale_ceil (latency_ms, cfg.out_fps_n,
          (guint64) cfg.out_fps_d * 1000);
  cfg.lag = self->lag;
  g_clear_pointer (&self->synth, vp_synthesizer_free);
  self->synth = vp_synthesizer_new (pp, &cfg, &error);
  if (self->synth == NULL) {
    GST_ELEMENT_ERROR (self, LIBRARY, INIT,
        ("The puppet's face model cannot be used for synthesis: %s", error->message), (NULL));
    return FALSE;
  }
  if (self->in_info.guide > 0
      && (guint) self->in_info.guide != vp_synthesizer_guide_dims (self->synth)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The state stream carries %d guide values per frame, but the puppet's face has %u "
            "coefficients: are vpviterbi and vpgeodesic using the same puppet?",
            self->in_info.guide, vp_synthesizer_guide_dims (self->synth)),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  GST_OBJECT_LOCK (self);
  self->guide_changed = TRUE;   /* applied before the first frame */
  GST_OBJECT_UNLOCK (self);
  g_free (self->guide_buf);
  self->guide_buf = g_new0 (gfloat, MAX (self->in_info.guide, 1));
  g_free (self->points);
  self->points = g_new0 (gfloat, 2 * (gsize) pp->n_points);
  self->in_utterance = FALSE;
  self->n_out = 0;
  self->negotiated = TRUE;
  GST_DEBUG_OBJECT (self, "output %" GST_PTR_FORMAT ", lag %u", out_caps, self->lag);
  return gst_pad_push_event (self->srcpad, gst_event_new_caps (out_caps));
}

/* ---- data flow ----------------------------------------------------------- */

/* The guide weight, at an utterance's start: the synthesizer follows the
 * stream's guide targets with precision weight / residual (the puppet's
 * voice network), or not at all (weight 0, no guide in the stream, or a
 * puppet without a usable network). */
static void
gst_vp_geodesic_apply_guide (GstVpGeodesic *self)
{
  gdouble w;
  gboolean changed;
  g_autofree double *prec = NULL;

  GST_OBJECT_LOCK (self);
  w = self->guide_weight;
  changed = self->guide_changed;
  self->guide_changed = FALSE;
  GST_OBJECT_UNLOCK (self);
  if (!changed)
    return;
  if (self->in_info.guide > 0 && w != 0.0) {
    prec = g_new (double, vp_synthesizer_guide_dims (self->synth));
    if (!vp_puppet_guide_precision (self->puppet, w, prec))
      g_clear_pointer (&prec, g_free);
  }
  vp_synthesizer_set_guide (self->synth, prec);
  GST_DEBUG_OBJECT (self, "guide %s (weight %g)", prec != NULL ? "on" : "off", w);
}

static GstFlowReturn
gst_vp_geodesic_drain (GstVpGeodesic *self)
{
  GstBufferList *list = NULL;
  VpSynthFrame frame;
  gsize frame_size = VP_FACE_INFO_FRAME_SIZE (&self->out_info);
  gdouble exaggeration;

  GST_OBJECT_LOCK (self);
  exaggeration = self->exaggeration;
  GST_OBJECT_UNLOCK (self);
  vp_synthesizer_set_exaggeration (self->synth, exaggeration);

  while (vp_synthesizer_pop (self->synth, &frame, self->points)) {
    GstBuffer *out = gst_buffer_new_allocate (NULL, frame_size, NULL);
    VpFaceHeader hdr;
    guint64 k = frame.index - self->utt_index;

    hdr.flags = GUINT32_TO_LE (VP_FACE_FLAG_FOUND | VP_FACE_FLAG_PREDICTED);
    hdr.confidence = frame.confidence;
    hdr.tx = frame.pose[0];
    hdr.ty = frame.pose[1];
    hdr.scale = frame.pose[2];
    hdr.rotation = frame.pose[3];
    gst_buffer_fill (out, 0, &hdr, sizeof (hdr));
    gst_buffer_fill (out, sizeof (hdr), self->points, frame_size - sizeof (hdr));
    if (self->utt_on_grid) {
      /* counted on the output grid, so no rounding error accumulates */
      GST_BUFFER_PTS (out) = vp_frame_to_time (self->utt_grid + k, self->out_info.fps_n,
          self->out_info.fps_d);
      GST_BUFFER_DURATION (out) = vp_frame_duration (self->utt_grid + k, self->out_info.fps_n,
          self->out_info.fps_d);
    } else {
      GST_BUFFER_PTS (out) = self->utt_pts
          + vp_frame_to_time (k, self->out_info.fps_n, self->out_info.fps_d);
      GST_BUFFER_DURATION (out) = vp_frame_duration (k, self->out_info.fps_n,
          self->out_info.fps_d);
    }
    GST_BUFFER_OFFSET (out) = frame.index;
    GST_BUFFER_OFFSET_END (out) = frame.index + 1;
    if (self->discont) {
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
      self->discont = FALSE;
    }
    self->n_out = frame.index + 1;
    if (list == NULL)
      list = gst_buffer_list_new ();
    gst_buffer_list_add (list, out);
  }
  if (list == NULL)
    return GST_FLOW_OK;
  return gst_pad_push_list (self->srcpad, list);
}

static GstFlowReturn
gst_vp_geodesic_finish_utterance (GstVpGeodesic *self)
{
  g_autoptr (GError) error = NULL;

  if (self->synth == NULL || !self->in_utterance)
    return GST_FLOW_OK;
  self->in_utterance = FALSE;
  if (!vp_synthesizer_finish (self->synth, &error)) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED,
        ("Could not synthesise the face trajectory: %s", error->message), (NULL));
    return GST_FLOW_ERROR;
  }
  return gst_vp_geodesic_drain (self);
}

static GstFlowReturn
gst_vp_geodesic_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (parent);
  GstFlowReturn ret = GST_FLOW_OK;
  GstMapInfo map;
  gsize frame_size, n_frames, state_bytes;
  GstClockTime frame_dur, pts;
  g_autoptr (GError) error = NULL;

  if (!self->negotiated || self->synth == NULL) {
    if (self->refused_caps == NULL)   /* else the refusal was the error */
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("No facial state format was negotiated before data arrived."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  vp_check_reconfigure (GST_ELEMENT (self), self->srcpad, &self->warned_reconfigure);
  frame_size = vp_states_info_frame_size (&self->in_info);
  state_bytes = (gsize) self->in_info.n_parts * sizeof (guint32);
  frame_dur = gst_util_uint64_scale (GST_SECOND, self->in_info.fps_d, self->in_info.fps_n);

  /* A discontinuity or a jump in time starts a new utterance (the face
   * stays continuous across it). */
  pts = GST_BUFFER_PTS (buf);
  {
    gboolean jump = GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DISCONT)
        || (GST_CLOCK_TIME_IS_VALID (pts) && GST_CLOCK_TIME_IS_VALID (self->next_in_pts)
            && (pts > self->next_in_pts + frame_dur / 2
                || pts + frame_dur / 2 < self->next_in_pts));

    if (jump && self->in_utterance) {
      ret = gst_vp_geodesic_finish_utterance (self);
      if (ret != GST_FLOW_OK) {
        gst_buffer_unref (buf);
        return ret;
      }
    }
    if (jump)
      self->discont = TRUE;   /* the next output frame follows the discontinuity */
  }
  if (!GST_CLOCK_TIME_IS_VALID (pts))
    pts = GST_CLOCK_TIME_IS_VALID (self->next_in_pts) ? self->next_in_pts : self->segment.start;

  if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read an input buffer."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  if (map.size % frame_size != 0) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("A state buffer of %" G_GSIZE_FORMAT " bytes does not hold whole frames "
            "(%" G_GSIZE_FORMAT " bytes each).", map.size, frame_size), (NULL));
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  n_frames = map.size / frame_size;

  for (gsize i = 0; i < n_frames && ret == GST_FLOW_OK; i++) {
    const guint8 *frame = map.data + i * frame_size;
    guint32 states[16];
    const gfloat *post = self->in_info.posteriors ? (const gfloat *) (frame + state_bytes) : NULL;
    guint32 *st = self->in_info.n_parts <= 16 ? states : g_new (guint32, self->in_info.n_parts);

    memcpy (st, frame, state_bytes);
    if (self->in_info.guide > 0)
      memcpy (self->guide_buf, frame + state_bytes
          + (self->in_info.posteriors ? (gsize) self->in_info.n_states * sizeof (gfloat) : 0),
          (gsize) self->in_info.guide * sizeof (gfloat));
    if (!self->in_utterance) {
      gst_vp_geodesic_apply_guide (self);
      self->in_utterance = TRUE;
      self->utt_pts = pts + vp_frame_to_time (i, self->in_info.fps_n, self->in_info.fps_d);
      self->utt_index = self->n_out;
      /* Does the utterance start on the output frame grid (within rounding)? */
      self->utt_grid = gst_util_uint64_scale_round (self->utt_pts, self->out_info.fps_n,
          (guint64) self->out_info.fps_d * GST_SECOND);
      {
        GstClockTime g = vp_frame_to_time (self->utt_grid, self->out_info.fps_n,
            self->out_info.fps_d);

        self->utt_on_grid = (g > self->utt_pts ? g - self->utt_pts : self->utt_pts - g) <= 2;
      }
    }
    if (!vp_synthesizer_push_guided (self->synth, st, post,
            self->in_info.guide > 0 ? self->guide_buf : NULL, &error)) {
      GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("Invalid facial state: %s", error->message),
          (NULL));
      ret = GST_FLOW_ERROR;
    } else {
      ret = gst_vp_geodesic_drain (self);
    }
    if (st != states)
      g_free (st);
  }
  self->next_in_pts = pts + vp_frame_to_time (n_frames, self->in_info.fps_n, self->in_info.fps_d);
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  return ret;
}

static gboolean
gst_vp_geodesic_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (parent);

  if (vp_event_is_utterance_end (event)) {
    gst_vp_geodesic_finish_utterance (self);
    return gst_pad_push_event (self->srcpad, event);
  }
  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      if (vp_caps_refused_again (&self->refused_caps, caps, self->srcpad)) {
        gst_event_unref (event);   /* said once already */
        return FALSE;
      }
      ok = gst_vp_geodesic_set_caps (self, caps);
      vp_caps_note (&self->refused_caps, caps, ok, self->srcpad);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_SEGMENT:{
      const GstSegment *seg;

      gst_vp_geodesic_finish_utterance (self);
      gst_event_parse_segment (event, &seg);
      if (seg->format == GST_FORMAT_TIME) {
        gst_segment_copy_into (seg, &self->segment);
      } else {
        gst_segment_init (&self->segment, GST_FORMAT_TIME);
        gst_event_unref (event);
        event = gst_event_new_segment (&self->segment);
      }
      self->next_in_pts = GST_CLOCK_TIME_NONE;
      return gst_pad_push_event (self->srcpad, event);
    }
    case GST_EVENT_EOS:
    case GST_EVENT_SEGMENT_DONE:
      /* the end of the stream or of a segment seek's segment: every held frame out first */
      gst_vp_geodesic_finish_utterance (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_FLUSH_STOP:
      gst_vp_geodesic_reset_stream (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_STREAM_START:
      gst_vp_geodesic_finish_utterance (self);
      gst_vp_geodesic_reset_stream (self);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_GAP:
      gst_event_unref (event);
      return TRUE;
    default:
      return gst_pad_event_default (pad, parent, event);
  }
}

static gboolean
gst_vp_geodesic_sink_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_CAPS:{
      GstCaps *filter, *caps, *result;

      gst_query_parse_caps (query, &filter);
      caps = gst_vp_geodesic_puppet_sink_caps (self);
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
gst_vp_geodesic_src_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstVpGeodesic *self = GST_VP_GEODESIC (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_LATENCY:{
      gboolean live;
      GstClockTime min, max, ours = 0;

      if (!gst_pad_peer_query (self->sinkpad, query))
        return FALSE;
      gst_query_parse_latency (query, &live, &min, &max);
      if (self->negotiated && self->lag != VP_DECODER_WHOLE)
        ours = vp_frame_to_time (self->lag, self->out_info.fps_n, self->out_info.fps_d);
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
