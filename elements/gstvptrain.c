/* voicepuppet — vptrain
 *
 * SECTION:element-vptrain
 * @title: vptrain
 *
 * Learns a puppet from synchronised face and voice streams and writes it to
 * #GstVpTrain:location (Brand 1999 §3–§4.3): an entropically estimated HMM
 * of the facial dynamics (PCA coefficients of the face and their velocities,
 * optionally the head pose), started large and sized by parameter
 * extinction, then remapped to the voice features through the facial state
 * occupancy.
 *
 * The `face` pad takes application/x-vp-face (e.g. from facetrack), the
 * `voice` pad application/x-vp-features (from vpfeatures) at the same frame
 * rate; frames are paired by running time. Every segment (e.g. each file
 * of a concat) is a separate training sequence, and frames where the face
 * was lost (GAP buffers, or no face found) split a sequence. Training runs at
 * EOS, in the streaming thread, and posts `vptrain` element messages with its
 * progress; the puppet is written atomically, so an existing file at
 * #GstVpTrain:location is only replaced by a complete new puppet. A training
 * that cannot succeed (too few frames, no voice, …) is an error that says
 * why and leaves the file alone; so does an input that failed (a torn frame,
 * unusable caps): the EOS after such a flow error does not train. A stream
 * that ends while the other pad is not linked is an error too, not a wait
 * for ever. (A linked branch that never carries data, as from a file without
 * sound, is waited for, as a muxer waits: pipelines/train.sh and
 * `voicepuppet train` look into their inputs first.) The
 * puppet's voice config records where the voice features' energy is when
 * they follow vpfeatures' layout, for vpviterbi's silence cuts. By default
 * the voice model reads a spliced context of voice frames
 * (#GstVpTrain:context, reduced by LDA to #GstVpTrain:context-dims), which
 * vpviterbi applies to the same raw features at run time. It also trains a
 * voice network (#GstVpTrain:network hidden units; 0 = none), a regression
 * from 13 voice frames between t−8 and t+8 to the face, whose prediction vpgeodesic follows
 * together with the states (the "guide"; docs/design-notes.md). See
 * docs/training.md.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=talk.mp4 ! decodebin name=d \
 *   d. ! videoconvert ! facetrack ! t.face \
 *   d. ! audioconvert ! vpfeatures ! t.voice \
 *   vptrain name=t location=actor.puppet split=true
 * ]|
 */
#include "config.h"

#include "gstvptrain.h"

#include <string.h>

#include "train/vp-train.h"
#include "vp-common.h"

GST_DEBUG_CATEGORY_STATIC (gst_vp_train_debug);
#define GST_CAT_DEFAULT gst_vp_train_debug

#define DEFAULT_LOCATION        NULL
#define DEFAULT_STATES          60
#define DEFAULT_PRIOR           GST_VP_TRAIN_PRIOR_ENTROPIC
#define DEFAULT_SEED            0
#define DEFAULT_MAX_ITERATIONS  100
#define DEFAULT_PCA_COMPONENTS  0
#define DEFAULT_PCA_VARIANCE    0.97
#define DEFAULT_PCA_VOICE_SHARE 0.01
#define DEFAULT_SPLIT           FALSE
#define DEFAULT_POSE            FALSE
#define DEFAULT_ANNEAL          FALSE
#define DEFAULT_CONTEXT         "-4,-2,0,2,4"
#define DEFAULT_CONTEXT_DIMS    20
#define DEFAULT_NETWORK         128

enum {
  PROP_0,
  PROP_LOCATION,
  PROP_STATES,
  PROP_PRIOR,
  PROP_SEED,
  PROP_MAX_ITERATIONS,
  PROP_PCA_COMPONENTS,
  PROP_PCA_VARIANCE,
  PROP_PCA_VOICE_SHARE,
  PROP_SPLIT,
  PROP_POSE,
  PROP_ANNEAL,
  PROP_CONTEXT,
  PROP_CONTEXT_DIMS,
  PROP_NETWORK,
};

static GstStaticPadTemplate face_template = GST_STATIC_PAD_TEMPLATE ("face",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_FACE_CAPS_ANY));
static GstStaticPadTemplate voice_template = GST_STATIC_PAD_TEMPLATE ("voice",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_FEATURES_CAPS_ANY));

GType
gst_vp_train_prior_get_type (void)
{
  static gsize type = 0;
  static const GEnumValue values[] = {
    { GST_VP_TRAIN_PRIOR_ENTROPIC, "Entropic MAP estimation with parameter extinction (Brand)",
      "entropic" },
    { GST_VP_TRAIN_PRIOR_ML, "Conventional maximum-likelihood Baum-Welch (for comparison)", "ml" },
    { 0, NULL, NULL },
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstVpTrainPrior", values);

    g_once_init_leave (&type, t);
  }
  return (GType) type;
}

#define gst_vp_train_parent_class parent_class
G_DEFINE_TYPE (GstVpTrain, gst_vp_train, GST_TYPE_ELEMENT);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE (vptrain, "vptrain", GST_RANK_NONE, GST_TYPE_VP_TRAIN,
    GST_DEBUG_CATEGORY_INIT (gst_vp_train_debug, "vptrain", 0, "voice puppetry training"));

static void gst_vp_train_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec);
static void gst_vp_train_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec);
static void gst_vp_train_finalize (GObject *object);
static GstStateChangeReturn gst_vp_train_change_state (GstElement *element,
    GstStateChange transition);
static GstFlowReturn gst_vp_train_chain (GstPad *pad, GstObject *parent, GstBuffer *buf);
static gboolean gst_vp_train_sink_event (GstPad *pad, GstObject *parent, GstEvent *event);
static gboolean gst_vp_train_sink_query (GstPad *pad, GstObject *parent, GstQuery *query);

static void
gst_vp_train_class_init (GstVpTrainClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_vp_train_set_property;
  gobject_class->get_property = gst_vp_train_get_property;
  gobject_class->finalize = gst_vp_train_finalize;

  g_object_class_install_property (gobject_class, PROP_LOCATION,
      g_param_spec_string ("location", "Location",
          "Puppet file to write at EOS (replaced atomically, only by a successful training)",
          DEFAULT_LOCATION,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_STATES,
      g_param_spec_uint ("states", "States",
          "Initial number of HMM states per face part (entropic training removes the ones the "
          "data do not support)", 1, 256, DEFAULT_STATES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PRIOR,
      g_param_spec_enum ("prior", "Prior",
          "Estimator: entropic MAP (the paper) or conventional maximum likelihood",
          GST_TYPE_VP_TRAIN_PRIOR, DEFAULT_PRIOR,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_SEED,
      g_param_spec_uint ("seed", "Seed",
          "Seed of the k-means++ initialisation (the same data and seed give a bit-identical "
          "puppet)", 0, G_MAXUINT32, DEFAULT_SEED,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MAX_ITERATIONS,
      g_param_spec_uint ("max-iterations", "Maximum iterations",
          "Maximum EM iterations per face part", 1, 100000, DEFAULT_MAX_ITERATIONS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PCA_COMPONENTS,
      g_param_spec_uint ("pca-components", "PCA components",
          "Face shape components per part (0 = as many as pca-variance needs)", 0, 272,
          DEFAULT_PCA_COMPONENTS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PCA_VARIANCE,
      g_param_spec_double ("pca-variance", "PCA variance",
          "Fraction of the face shape variance the components keep (when pca-components is 0)",
          0.01, 1.0, DEFAULT_PCA_VARIANCE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PCA_VOICE_SHARE,
      g_param_spec_double ("pca-voice-share", "PCA voice share",
          "Of the components pca-variance chose, keep those carrying at least this share of the "
          "face variance the voice predicts (held out); 0 = keep them all",
          0.0, 0.99, DEFAULT_PCA_VOICE_SHARE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_SPLIT,
      g_param_spec_boolean ("split", "Split",
          "Separate models for the upper face (brows, eyes, nose) and the lower face (jaw, mouth)",
          DEFAULT_SPLIT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_POSE,
      g_param_spec_boolean ("pose", "Pose",
          "Model the head pose too, so the puppet also predicts head motion from the voice",
          DEFAULT_POSE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_ANNEAL,
      g_param_spec_boolean ("anneal", "Anneal",
          "Anneal the entropic prior from a maximum-entropy start (slower; may find better models)",
          DEFAULT_ANNEAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_CONTEXT,
      g_param_spec_string ("context", "Context",
          "Voice frame offsets spliced around each frame (comma-separated, e.g. \"-4,-2,0,2,4\"; "
          "empty: off) and reduced by LDA on the facial states to context-dims features; "
          "vpviterbi then decides each frame the largest offset later", DEFAULT_CONTEXT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_CONTEXT_DIMS,
      g_param_spec_uint ("context-dims", "Context dimensions",
          "Features the spliced voice context is reduced to (at most the offsets times the voice "
          "features)", 1, 1024, DEFAULT_CONTEXT_DIMS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_NETWORK,
      g_param_spec_uint ("network", "Voice network",
          "Hidden units of the voice network trained with the puppet: a regression from 13 voice "
          "frames between t-8 and t+8 to the face that guides the synthesis (vpviterbi guide, vpgeodesic "
          "guide-weight; 0 = no network, the puppet of the paper)", 0, 4096, DEFAULT_NETWORK,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));

  gst_element_class_add_static_pad_template (element_class, &face_template);
  gst_element_class_add_static_pad_template (element_class, &voice_template);
  gst_element_class_set_static_metadata (element_class,
      "Voice puppetry trainer", "Sink/Analyzer",
      "Learns a puppet (entropic HMM of the facial dynamics remapped to the voice) from "
      "synchronised face and voice streams",
      "voicepuppet developers");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_vp_train_change_state);
  gst_type_mark_as_plugin_api (GST_TYPE_VP_TRAIN_PRIOR, 0);
}

static void
stream_init (GstVpTrainStream *s, gboolean face)
{
  s->rt = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
  s->seg = g_array_new (FALSE, FALSE, sizeof (guint32));
  s->valid = g_array_new (FALSE, FALSE, sizeof (guint8));
  s->data = g_array_new (FALSE, FALSE, sizeof (gfloat));
  s->pose = face ? g_array_new (FALSE, FALSE, sizeof (gfloat)) : NULL;
  gst_segment_init (&s->segment, GST_FORMAT_TIME);
}

static void
stream_reset (GstVpTrainStream *s)
{
  g_array_set_size (s->rt, 0);
  g_array_set_size (s->seg, 0);
  g_array_set_size (s->valid, 0);
  s->n_found = 0;
  g_array_set_size (s->data, 0);
  if (s->pose)
    g_array_set_size (s->pose, 0);
  gst_segment_init (&s->segment, GST_FORMAT_TIME);
  s->seg_id = 0;
  s->base_pts = GST_CLOCK_TIME_NONE;
  s->base_frames = 0;
  s->eos = FALSE;
  vp_caps_refused_clear (&s->refused_caps);
}

static void
stream_clear (GstVpTrainStream *s)
{
  g_array_unref (s->rt);
  g_array_unref (s->seg);
  g_array_unref (s->valid);
  g_array_unref (s->data);
  if (s->pose)
    g_array_unref (s->pose);
  vp_caps_refused_clear (&s->refused_caps);
}

static void
gst_vp_train_init (GstVpTrain *self)
{
  self->face_pad = gst_pad_new_from_static_template (&face_template, "face");
  self->voice_pad = gst_pad_new_from_static_template (&voice_template, "voice");
  for (guint i = 0; i < 2; i++) {
    GstPad *pad = i == 0 ? self->face_pad : self->voice_pad;

    gst_pad_set_chain_function (pad, GST_DEBUG_FUNCPTR (gst_vp_train_chain));
    gst_pad_set_event_function (pad, GST_DEBUG_FUNCPTR (gst_vp_train_sink_event));
    gst_pad_set_query_function (pad, GST_DEBUG_FUNCPTR (gst_vp_train_sink_query));
    /* anything of the right media type reaches the caps handler, which explains mismatches */
    GST_PAD_SET_ACCEPT_TEMPLATE (pad);
    gst_element_add_pad (GST_ELEMENT (self), pad);
  }
  GST_OBJECT_FLAG_SET (self, GST_ELEMENT_FLAG_SINK);

  self->location = g_strdup (DEFAULT_LOCATION);
  self->states = DEFAULT_STATES;
  self->prior = DEFAULT_PRIOR;
  self->seed = DEFAULT_SEED;
  self->max_iterations = DEFAULT_MAX_ITERATIONS;
  self->pca_components = DEFAULT_PCA_COMPONENTS;
  self->pca_variance = DEFAULT_PCA_VARIANCE;
  self->pca_voice_share = DEFAULT_PCA_VOICE_SHARE;
  self->split = DEFAULT_SPLIT;
  self->pose = DEFAULT_POSE;
  self->anneal = DEFAULT_ANNEAL;
  self->context = g_strdup (DEFAULT_CONTEXT);
  self->context_dims = DEFAULT_CONTEXT_DIMS;
  self->network = DEFAULT_NETWORK;
  vp_face_info_init (&self->face_info);
  vp_features_info_init (&self->voice_info);
  stream_init (&self->face, TRUE);
  stream_init (&self->voice, FALSE);
  stream_reset (&self->face);
  stream_reset (&self->voice);
}

static void
gst_vp_train_finalize (GObject *object)
{
  GstVpTrain *self = GST_VP_TRAIN (object);

  g_free (self->location);
  g_free (self->context);
  vp_face_info_clear (&self->face_info);
  vp_features_info_clear (&self->voice_info);
  stream_clear (&self->face);
  stream_clear (&self->voice);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_vp_train_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstVpTrain *self = GST_VP_TRAIN (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LOCATION:
      g_free (self->location);
      self->location = g_value_dup_string (value);
      break;
    case PROP_STATES:
      self->states = g_value_get_uint (value);
      break;
    case PROP_PRIOR:
      self->prior = g_value_get_enum (value);
      break;
    case PROP_SEED:
      self->seed = g_value_get_uint (value);
      break;
    case PROP_MAX_ITERATIONS:
      self->max_iterations = g_value_get_uint (value);
      break;
    case PROP_PCA_COMPONENTS:
      self->pca_components = g_value_get_uint (value);
      break;
    case PROP_PCA_VARIANCE:
      self->pca_variance = g_value_get_double (value);
      break;
    case PROP_PCA_VOICE_SHARE:
      self->pca_voice_share = g_value_get_double (value);
      break;
    case PROP_SPLIT:
      self->split = g_value_get_boolean (value);
      break;
    case PROP_POSE:
      self->pose = g_value_get_boolean (value);
      break;
    case PROP_ANNEAL:
      self->anneal = g_value_get_boolean (value);
      break;
    case PROP_CONTEXT:
      g_free (self->context);
      self->context = g_value_dup_string (value);
      break;
    case PROP_CONTEXT_DIMS:
      self->context_dims = g_value_get_uint (value);
      break;
    case PROP_NETWORK:
      self->network = g_value_get_uint (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_vp_train_get_property (GObject *object, guint prop_id, GValue *value, GParamSpec *pspec)
{
  GstVpTrain *self = GST_VP_TRAIN (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LOCATION:
      g_value_set_string (value, self->location);
      break;
    case PROP_STATES:
      g_value_set_uint (value, self->states);
      break;
    case PROP_PRIOR:
      g_value_set_enum (value, self->prior);
      break;
    case PROP_SEED:
      g_value_set_uint (value, self->seed);
      break;
    case PROP_MAX_ITERATIONS:
      g_value_set_uint (value, self->max_iterations);
      break;
    case PROP_PCA_COMPONENTS:
      g_value_set_uint (value, self->pca_components);
      break;
    case PROP_PCA_VARIANCE:
      g_value_set_double (value, self->pca_variance);
      break;
    case PROP_PCA_VOICE_SHARE:
      g_value_set_double (value, self->pca_voice_share);
      break;
    case PROP_SPLIT:
      g_value_set_boolean (value, self->split);
      break;
    case PROP_POSE:
      g_value_set_boolean (value, self->pose);
      break;
    case PROP_ANNEAL:
      g_value_set_boolean (value, self->anneal);
      break;
    case PROP_CONTEXT:
      g_value_set_string (value, self->context);
      break;
    case PROP_CONTEXT_DIMS:
      g_value_set_uint (value, self->context_dims);
      break;
    case PROP_NETWORK:
      g_value_set_uint (value, self->network);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static GstStateChangeReturn
gst_vp_train_change_state (GstElement *element, GstStateChange transition)
{
  GstVpTrain *self = GST_VP_TRAIN (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      g_atomic_int_set (&self->cancel, 0);
      g_atomic_int_set (&self->input_failed, 0);
      GST_OBJECT_LOCK (self);
      self->have_face_caps = self->have_voice_caps = FALSE;
      GST_OBJECT_UNLOCK (self);
      stream_reset (&self->face);
      stream_reset (&self->voice);
      break;
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      /* a training in the streaming thread stops at its next iteration,
       * before the pads are deactivated (which waits for it) */
      g_atomic_int_set (&self->cancel, 1);
      break;
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);

  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    stream_reset (&self->face);
    stream_reset (&self->voice);
  }
  return ret;
}

/* ---- caps ------------------------------------------------------------------ */

static gboolean
gst_vp_train_check_rates (GstVpTrain *self)
{
  gint fn, fd, vn, vd;

  GST_OBJECT_LOCK (self);
  if (!self->have_face_caps || !self->have_voice_caps) {
    GST_OBJECT_UNLOCK (self);
    return TRUE;
  }
  fn = self->face_info.fps_n;
  fd = self->face_info.fps_d;
  vn = self->voice_info.fps_n;
  vd = self->voice_info.fps_d;
  GST_OBJECT_UNLOCK (self);
  if (gst_util_fraction_compare (fn, fd, vn, vd) != 0) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The face arrives at %d/%d frames per second but the voice features at %d/%d; "
            "training pairs them frame by frame, so produce the voice features at the video "
            "frame rate.", fn, fd, vn, vd), (NULL));
    return FALSE;
  }
  return TRUE;
}

static gboolean
gst_vp_train_set_caps (GstVpTrain *self, GstPad *pad, GstCaps *caps)
{
  if (pad == self->face_pad) {
    VpFaceInfo info;

    vp_face_info_init (&info);
    if (!vp_face_info_from_caps (&info, caps)) {
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The face input is not usable face frames."), ("caps %" GST_PTR_FORMAT, caps));
      vp_face_info_clear (&info);
      return FALSE;
    }
    GST_OBJECT_LOCK (self);
    if (self->have_face_caps && self->face.data->len > 0
        && (info.n_points != self->face_info.n_points
            || g_strcmp0 (info.layout, self->face_info.layout) != 0)) {
      GST_OBJECT_UNLOCK (self);
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The face layout changed during training (%d points, now %d).",
              self->face_info.n_points, info.n_points), ("caps %" GST_PTR_FORMAT, caps));
      vp_face_info_clear (&info);
      return FALSE;
    }
    vp_face_info_clear (&self->face_info);
    self->face_info = info;
    self->have_face_caps = TRUE;
    GST_OBJECT_UNLOCK (self);
  } else {
    VpFeaturesInfo info;

    vp_features_info_init (&info);
    if (!vp_features_info_from_caps (&info, caps)) {
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The voice input is not usable feature frames."), ("caps %" GST_PTR_FORMAT, caps));
      vp_features_info_clear (&info);
      return FALSE;
    }
    GST_OBJECT_LOCK (self);
    if (self->have_voice_caps && self->voice.data->len > 0
        && info.n_dims != self->voice_info.n_dims) {
      GST_OBJECT_UNLOCK (self);
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The number of voice features changed during training (%d, now %d).",
              self->voice_info.n_dims, info.n_dims), ("caps %" GST_PTR_FORMAT, caps));
      vp_features_info_clear (&info);
      return FALSE;
    }
    vp_features_info_clear (&self->voice_info);
    self->voice_info = info;
    self->have_voice_caps = TRUE;
    GST_OBJECT_UNLOCK (self);
  }
  return gst_vp_train_check_rates (self);
}

/* ---- data ------------------------------------------------------------------- */

static GstFlowReturn gst_vp_train_collect (GstVpTrain *self, GstPad *pad, GstBuffer *buf);

static GstFlowReturn
gst_vp_train_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstVpTrain *self = GST_VP_TRAIN (parent);
  GstFlowReturn ret = gst_vp_train_collect (self, pad, buf);

  /* the error is posted: what arrived so far is not the whole input, so the
   * EOS a source sends after the flow error must not train on it */
  if (ret != GST_FLOW_OK)
    g_atomic_int_set (&self->input_failed, 1);
  return ret;
}

static GstFlowReturn
gst_vp_train_collect (GstVpTrain *self, GstPad *pad, GstBuffer *buf)
{
  gboolean is_face = pad == self->face_pad;
  GstVpTrainStream *s = is_face ? &self->face : &self->voice;
  gboolean gap = GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_GAP);
  gint fps_n, fps_d, n_vals;
  gsize frame_size, n_frames;
  GstMapInfo map;

  GST_OBJECT_LOCK (self);
  if (!(is_face ? self->have_face_caps : self->have_voice_caps)) {
    GST_OBJECT_UNLOCK (self);
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("No %s format was negotiated before data arrived.", is_face ? "face" : "voice"), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  if (is_face) {
    fps_n = self->face_info.fps_n;
    fps_d = self->face_info.fps_d;
    frame_size = VP_FACE_INFO_FRAME_SIZE (&self->face_info);
    n_vals = 2 * self->face_info.n_points;
  } else {
    fps_n = self->voice_info.fps_n;
    fps_d = self->voice_info.fps_d;
    frame_size = VP_FEATURES_INFO_FRAME_SIZE (&self->voice_info);
    n_vals = self->voice_info.n_dims;
  }
  GST_OBJECT_UNLOCK (self);

  if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read an input buffer."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  /* a GAP buffer of the face stream may be empty: it stands for one lost frame */
  n_frames = map.size / frame_size;
  if (map.size % frame_size != 0) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("A %s buffer of %" G_GSIZE_FORMAT " bytes does not hold whole frames of %"
            G_GSIZE_FORMAT " bytes.", is_face ? "face" : "voice", map.size, frame_size), (NULL));
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  if (n_frames == 0 && gap)
    n_frames = 1;

  if (GST_BUFFER_PTS_IS_VALID (buf)) {
    s->base_pts = GST_BUFFER_PTS (buf);
    s->base_frames = 0;
  } else if (!GST_CLOCK_TIME_IS_VALID (s->base_pts)) {
    s->base_pts = s->segment.start;
    s->base_frames = 0;
  }
  for (gsize i = 0; i < n_frames; i++) {
    GstClockTime pts = s->base_pts + vp_frame_to_time (s->base_frames++, fps_n, fps_d);
    GstClockTime rt = gst_segment_to_running_time (&s->segment, GST_FORMAT_TIME, pts);
    const guint8 *frame = map.data + i * frame_size;
    guint8 valid = !gap && GST_CLOCK_TIME_IS_VALID (rt);
    gsize off = s->data->len;

    g_array_set_size (s->data, off + n_vals);
    if (is_face) {
      VpFaceHeader hdr = { 0 };
      gfloat pose[4] = { 0, 0, 1, 0 };

      if (!gap && (i + 1) * frame_size <= map.size) {
        memcpy (&hdr, frame, sizeof hdr);
        s->n_found += (hdr.flags & VP_FACE_FLAG_FOUND) != 0;
        valid = valid && (hdr.flags & VP_FACE_FLAG_FOUND) != 0;
        memcpy (&g_array_index (s->data, gfloat, off), frame + sizeof hdr,
            sizeof (gfloat) * n_vals);
        pose[0] = hdr.tx;
        pose[1] = hdr.ty;
        pose[2] = hdr.scale;
        pose[3] = hdr.rotation;
      } else {
        valid = FALSE;
        memset (&g_array_index (s->data, gfloat, off), 0, sizeof (gfloat) * n_vals);
      }
      g_array_append_vals (s->pose, pose, 4);
    } else if (valid) {
      memcpy (&g_array_index (s->data, gfloat, off), frame, sizeof (gfloat) * n_vals);
    } else {
      memset (&g_array_index (s->data, gfloat, off), 0, sizeof (gfloat) * n_vals);
    }
    g_array_append_val (s->rt, rt);
    g_array_append_val (s->seg, s->seg_id);
    g_array_append_val (s->valid, valid);
  }
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  return GST_FLOW_OK;
}

/* ---- training ------------------------------------------------------------------ */

typedef struct {
  GstVpTrain *self;
  guint       last_part;
} ProgressCtx;

static gboolean
gst_vp_train_progress (const VpTrainProgress *p, gpointer user_data)
{
  ProgressCtx *ctx = user_data;
  GstVpTrain *self = ctx->self;
  GstStructure *s;

  if (g_atomic_int_get (&self->cancel))
    return FALSE;
  GST_INFO_OBJECT (self, "%s: part %s (%u/%u), iteration %u, %u states, log posterior %.6g",
      p->stage, p->part_name ? p->part_name : "", p->part + 1, p->n_parts, p->iteration,
      p->n_states, p->log_posterior);
  s = gst_structure_new ("vptrain",
      "stage", G_TYPE_STRING, p->stage,
      "part", G_TYPE_STRING, p->part_name ? p->part_name : "",
      "part-index", G_TYPE_UINT, p->part,
      "parts", G_TYPE_UINT, p->n_parts,
      "iteration", G_TYPE_UINT, p->iteration,
      "max-iterations", G_TYPE_UINT, p->max_iterations,
      "states", G_TYPE_UINT, p->n_states,
      "log-posterior", G_TYPE_DOUBLE, p->log_posterior,
      "log-likelihood", G_TYPE_DOUBLE, p->log_likelihood, NULL);
  gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self), s));
  return TRUE;
}

/* Pairs the two streams by running time into sequences of consecutive
 * frames and adds them to tr. Returns the number of frames paired. */
static guint64
gst_vp_train_pair (GstVpTrain *self, VpTrain *tr, gint fps_n, gint fps_d, guint P, guint V,
    guint *n_sequences, GError **error)
{
  GstVpTrainStream *f = &self->face, *v = &self->voice;
  GstClockTime dur = vp_frame_duration (0, fps_n, fps_d), tol = dur / 2;
  GArray *pts = g_array_new (FALSE, FALSE, sizeof (gfloat));
  GArray *pose = g_array_new (FALSE, FALSE, sizeof (gfloat));
  GArray *voice = g_array_new (FALSE, FALSE, sizeof (gfloat));
  guint nf = f->rt->len, nv = v->rt->len, j = 0, len = 0;
  guint prev_i = G_MAXUINT, prev_j = G_MAXUINT;
  GstClockTime prev_rt = GST_CLOCK_TIME_NONE, last_face_rt = 0;
  guint64 paired = 0;
  gboolean ok = TRUE;

  *n_sequences = 0;
  for (guint i = 0; i <= nf && ok; i++) {
    gboolean have = FALSE, cont;
    GstClockTime rt = 0;

    if (i < nf) {
      rt = g_array_index (f->rt, GstClockTime, i);
      if (GST_CLOCK_TIME_IS_VALID (rt)) {
        if (rt < last_face_rt)
          j = 0;                       /* running time went back (a flush): search again */
        last_face_rt = rt;
        while (j < nv && GST_CLOCK_TIME_IS_VALID (g_array_index (v->rt, GstClockTime, j))
            && g_array_index (v->rt, GstClockTime, j) + tol < rt)
          j++;
        while (j < nv && !GST_CLOCK_TIME_IS_VALID (g_array_index (v->rt, GstClockTime, j)))
          j++;
        have = g_array_index (f->valid, guint8, i) && j < nv
            && g_array_index (v->valid, guint8, j)
            && g_array_index (v->rt, GstClockTime, j) <= rt + tol;
      }
    }
    /* does this pair continue the current sequence? */
    cont = have && len > 0 && i == prev_i + 1 && j == prev_j + 1
        && g_array_index (f->seg, guint32, i) == g_array_index (f->seg, guint32, prev_i)
        && g_array_index (v->seg, guint32, j) == g_array_index (v->seg, guint32, prev_j)
        && rt >= prev_rt + dur - tol && rt <= prev_rt + dur + tol;
    if (!cont && len > 0) {
      ok = vp_train_add_sequence (tr, (const float *) pts->data, (const float *) pose->data,
          (const float *) voice->data, len, error);
      paired += len;
      if (len >= 2)
        (*n_sequences)++;
      g_array_set_size (pts, 0);
      g_array_set_size (pose, 0);
      g_array_set_size (voice, 0);
      len = 0;
    }
    if (have) {
      g_array_append_vals (pts, &g_array_index (f->data, gfloat, (gsize) i * 2 * P), 2 * P);
      g_array_append_vals (pose, &g_array_index (f->pose, gfloat, (gsize) i * 4), 4);
      g_array_append_vals (voice, &g_array_index (v->data, gfloat, (gsize) j * V), V);
      len++;
      prev_i = i;
      prev_j = j;
      prev_rt = rt;
    }
  }
  g_array_unref (pts);
  g_array_unref (pose);
  g_array_unref (voice);
  return ok ? paired : 0;
}

static gboolean
gst_vp_train_train (GstVpTrain *self)
{
  VpTrainConfig cfg;
  g_autoptr (VpTrain) tr = NULL;
  g_autoptr (VpPuppet) pp = NULL;
  g_autoptr (GError) error = NULL;
  g_autofree gchar *location = NULL, *layout = NULL, *kinds = NULL, *context = NULL;
  ProgressCtx pctx = { self, 0 };
  guint P, V, n_seq = 0;
  gint fps_n, fps_d;
  guint64 paired;

  vp_train_config_init (&cfg);
  GST_OBJECT_LOCK (self);
  location = g_strdup (self->location);
  cfg.n_states = self->states;
  cfg.prior = self->prior == GST_VP_TRAIN_PRIOR_ML ? VP_TRAIN_PRIOR_ML : VP_TRAIN_PRIOR_ENTROPIC;
  cfg.seed = self->seed;
  cfg.max_iterations = self->max_iterations;
  cfg.pca_components = self->pca_components;
  cfg.pca_variance = self->pca_variance;
  cfg.pca_voice_share = self->pca_voice_share;
  cfg.split = self->split;
  cfg.pose = self->pose;
  cfg.anneal = self->anneal;
  context = g_strdup (self->context);
  cfg.context_dims = self->context_dims;
  cfg.network_hidden = self->network;
  P = (guint) self->face_info.n_points;
  V = (guint) self->voice_info.n_dims;
  fps_n = self->face_info.fps_n;
  fps_d = self->face_info.fps_d;
  layout = g_strdup (self->face_info.layout != NULL ? self->face_info.layout
      : P == 68 ? "ibug68" : "custom");
  kinds = g_strdup (self->voice_info.kinds);
  GST_OBJECT_UNLOCK (self);

  if (location == NULL || *location == '\0') {
    GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
        ("No puppet file name given: set the 'location' property."), (NULL));
    return FALSE;
  }
  if (self->face.rt->len == 0 || self->voice.rt->len == 0) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED,
        ("Cannot train: no %s frames arrived (%u face and %u voice frames).",
            self->face.rt->len == 0 ? "face" : "voice", self->face.rt->len,
            self->voice.rt->len), (NULL));
    return FALSE;
  }

  cfg.fps_n = fps_n;
  cfg.fps_d = fps_d;
  cfg.layout = layout;
  cfg.n_points = P;
  cfg.voice_dims = V;
  cfg.voice_kinds = kinds;
  if (!vp_train_config_set_context (&cfg, context, &error)) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("The 'context' property is not a list of frame offsets: %s.", error->message), (NULL));
    return FALSE;
  }
  tr = vp_train_new (&cfg, &error);
  if (tr == NULL)
    goto failed;
  paired = gst_vp_train_pair (self, tr, fps_n, fps_d, P, V, &n_seq, &error);
  if (error != NULL)
    goto failed;
  GST_INFO_OBJECT (self, "%u face and %u voice frames: %" G_GUINT64_FORMAT " paired, "
      "%u sequences, %" G_GUINT64_FORMAT " usable frames", self->face.rt->len,
      self->voice.rt->len, paired, n_seq, vp_train_n_frames (tr));
  if (paired == 0) {
    const guint n_found = self->face.n_found;

    if (n_found == 0)
      GST_ELEMENT_ERROR (self, STREAM, FAILED,
          ("Cannot train: no face was found in any of the %u face frames (is there a face in "
              "the video, large enough and facing the camera?).", self->face.rt->len), (NULL));
    else
      GST_ELEMENT_ERROR (self, STREAM, FAILED,
          ("Cannot train: none of the %u face frames with a face found (of %u) has a voice "
              "frame at the same running time.", n_found, self->face.rt->len), (NULL));
    return FALSE;
  }

  pp = vp_train_run (tr, gst_vp_train_progress, &pctx, &error);
  if (pp == NULL)
    goto failed;
  if (!vp_puppet_save (pp, location, &error)) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
        ("Could not write the puppet to \"%s\".", location), ("%s", error->message));
    return FALSE;
  }

  {
    guint s0 = 0, s1 = 0;
    gdouble perplexity = 0.0;
    GstStructure *s;

    g_variant_lookup (pp->metadata, "states-initial", "u", &s0);
    g_variant_lookup (pp->metadata, "states-final", "u", &s1);
    g_variant_lookup (pp->metadata, "perplexity", "d", &perplexity);
    GST_INFO_OBJECT (self, "wrote %s: %u states (of %u), perplexity %.3f", location, s1, s0,
        perplexity);
    s = gst_structure_new ("vptrain",
        "stage", G_TYPE_STRING, "written",
        "location", G_TYPE_STRING, location,
        "frames", G_TYPE_UINT64, vp_train_n_frames (tr),
        "sequences", G_TYPE_UINT, n_seq,
        "states-initial", G_TYPE_UINT, s0,
        "states", G_TYPE_UINT, s1,
        "perplexity", G_TYPE_DOUBLE, perplexity, NULL);
    gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self), s));
  }
  return TRUE;

failed:
  if (g_atomic_int_get (&self->cancel)) {
    GST_DEBUG_OBJECT (self, "training cancelled");
    return FALSE;
  }
  GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Cannot train the puppet: %s", error->message),
      ("%s", error->message));
  return FALSE;
}

static gboolean
gst_vp_train_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstVpTrain *self = GST_VP_TRAIN (parent);
  GstVpTrainStream *s = pad == self->face_pad ? &self->face : &self->voice;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      if (vp_caps_refused_again (&s->refused_caps, caps, NULL)) {
        gst_event_unref (event);   /* said once already */
        return FALSE;
      }
      ok = gst_vp_train_set_caps (self, pad, caps);
      vp_caps_note (&s->refused_caps, caps, ok, NULL);
      if (ok)   /* the other pad's caps may have been refused against these */
        vp_caps_refused_clear (s == &self->face ? &self->voice.refused_caps
            : &self->face.refused_caps);
      if (!ok)
        g_atomic_int_set (&self->input_failed, 1);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_SEGMENT:{
      const GstSegment *seg;

      gst_event_parse_segment (event, &seg);
      if (seg->format == GST_FORMAT_TIME)
        gst_segment_copy_into (seg, &s->segment);
      else
        gst_segment_init (&s->segment, GST_FORMAT_TIME);
      s->seg_id++;                    /* a new segment is a new training sequence */
      s->base_pts = GST_CLOCK_TIME_NONE;
      gst_event_unref (event);
      return TRUE;
    }
    case GST_EVENT_STREAM_START:
    case GST_EVENT_FLUSH_STOP:
      s->seg_id++;
      s->base_pts = GST_CLOCK_TIME_NONE;
      if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP)
        s->eos = FALSE;
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_EOS:{
      gboolean both, ok = TRUE;
      GstPad *other = pad == self->face_pad ? self->voice_pad : self->face_pad;
      guint32 seqnum = gst_event_get_seqnum (event);

      gst_event_unref (event);
      GST_OBJECT_LOCK (self);
      s->eos = TRUE;
      both = self->face.eos && self->voice.eos;
      GST_OBJECT_UNLOCK (self);
      if (!both && !gst_pad_is_linked (other)) {
        /* the other stream's EOS can never come */
        g_atomic_int_set (&self->input_failed, 1);
        GST_ELEMENT_ERROR (self, CORE, PAD,
            ("Cannot train: the %s stream ended, but the %s pad is not linked.",
                pad == self->face_pad ? "face" : "voice",
                pad == self->face_pad ? "voice" : "face"), (NULL));
        return FALSE;
      }
      if (!both)
        return TRUE;
      if (g_atomic_int_get (&self->input_failed)) {
        /* an error about this input is already on the bus; keep the file at location */
        GST_WARNING_OBJECT (self, "not training: an input failed before EOS");
        return FALSE;
      }
      /* Both streams are complete (the other pad's thread is done with its data). */
      ok = gst_vp_train_train (self);
      if (ok) {
        GstMessage *msg = gst_message_new_eos (GST_OBJECT (self));

        gst_message_set_seqnum (msg, seqnum);
        gst_element_post_message (GST_ELEMENT (self), msg);
      }
      return ok;
    }
    case GST_EVENT_GAP:
      /* a gap in either stream leaves frames unpaired, which splits the sequence */
      gst_event_unref (event);
      return TRUE;
    default:
      return gst_pad_event_default (pad, parent, event);
  }
}

static gboolean
gst_vp_train_sink_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstVpTrain *self = GST_VP_TRAIN (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_CAPS:{
      GstCaps *filter, *caps, *result;
      gboolean other;
      gint n = 0, d = 1;

      gst_query_parse_caps (query, &filter);
      caps = gst_pad_get_pad_template_caps (pad);
      /* the other stream's frame rate, once known: both must match */
      GST_OBJECT_LOCK (self);
      other = pad == self->face_pad ? self->have_voice_caps : self->have_face_caps;
      if (other) {
        n = pad == self->face_pad ? self->voice_info.fps_n : self->face_info.fps_n;
        d = pad == self->face_pad ? self->voice_info.fps_d : self->face_info.fps_d;
      }
      GST_OBJECT_UNLOCK (self);
      if (other) {
        caps = gst_caps_make_writable (caps);
        gst_caps_set_simple (caps, "framerate", GST_TYPE_FRACTION, n, d, NULL);
      }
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
