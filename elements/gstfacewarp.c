/* voicepuppet — facewarp
 *
 * SECTION:element-facewarp
 * @title: facewarp
 *
 * Animates a face from synthesized motion (application/x-vp-face, from
 * vpgeodesic): the paper's texture-mapped low-polygon mesh (Brand 1999,
 * §4.6). The face's landmarks, points above the forehead, a halo round the
 * jaw and the frame's border are triangulated (Delaunay); the landmarks
 * move by the puppet's displacement from its own mean face, mapped onto
 * this face through the similarity between the two faces and scaled per
 * feature (mouth, eyes, brows), and the picture is warped piecewise
 * affinely with bilinear sampling. Where the lips part further than in the
 * picture a mouth interior is drawn (dark cavity with a soft edge,
 * optionally teeth); closing eyelids cover the eyes. No triangle ever
 * folds over: motion that would fold the mesh is held back locally.
 *
 * Still mode: #GstFaceWarp:image names a portrait (PNG or JPEG). Its
 * landmarks come from #GstFaceWarp:image-points (a text file of 68 "x y"
 * lines in iBUG order, see docs/facewarp.md) or are found automatically
 * with OpenCV's face detector and dlib's shape predictor. Each face frame
 * gives one video frame at its timestamp; the output size is the image's
 * unless downstream asks for another (the picture is then scaled).
 *
 * Video (dubbing) mode: request the `video` sink pad and feed it frames
 * carrying facetrack's landmark metadata (all 68 iBUG points). Every frame
 * keeps its own head pose and, outside #GstFaceWarp:regions, its own face;
 * the selected regions follow the puppet. The face stream is matched to
 * the video by running time: each video frame takes the last face frame
 * that started before its middle; GAP frames (face lost) hold the last
 * pose; before the first face frame and after the face stream ends the
 * regions rest at the actor's mean shape. Frames without a tracked face
 * pass through unchanged.
 *
 * #GstFaceWarp:exaggeration scales the motion; #GstFaceWarp:head-motion
 * applies the stream's head pose (relative to its first frame) in still
 * mode; #GstFaceWarp:show-mesh draws the mesh and landmarks (Cairo). Output
 * buffers carry a VpFaceMeta with the landmarks as drawn.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 ... ! vpgeodesic puppet=actor.puppet ! \
 *   facewarp image=portrait.jpg image-points=portrait.points ! videoconvert ! autovideosink
 * ]|
 * |[
 * gst-launch-1.0 facewarp name=w regions=lower ! videoconvert ! x264enc ! mp4mux ! filesink location=dub.mp4 \
 *   filesrc location=actor.mp4 ! decodebin ! videoconvert ! facetrack ! w.video \
 *   ... ! vpgeodesic puppet=actor.puppet ! w.face
 * ]|
 */
#include "config.h"

#include "gstfacewarp.h"

#include <math.h>
#include <string.h>

#include <cairo.h>

#include "face/vp-layout.h"
#include "face/vp-tracker.h"
#include "vp-common.h"
#include "vp-face-meta.h"

GST_DEBUG_CATEGORY_STATIC (gst_face_warp_debug);
#define GST_CAT_DEFAULT gst_face_warp_debug

#define DEFAULT_IMAGE          NULL
#define DEFAULT_IMAGE_POINTS   NULL
#define DEFAULT_PUPPET         NULL
#define DEFAULT_CASCADE        "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml"
#define DEFAULT_PREDICTOR      "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"
#define DEFAULT_REGIONS        GST_FACE_WARP_REGIONS_AUTO
#define DEFAULT_EXAGGERATION   1.0
#define DEFAULT_REGION_SCALE   TRUE
#define DEFAULT_HEAD_MOTION    FALSE
#define DEFAULT_MOUTH_INTERIOR TRUE
#define DEFAULT_TEETH          TRUE
#define DEFAULT_EYELIDS        TRUE
#define DEFAULT_SHOW_MESH      FALSE

enum {
  PROP_0,
  PROP_IMAGE,
  PROP_IMAGE_POINTS,
  PROP_PUPPET,
  PROP_CASCADE,
  PROP_PREDICTOR,
  PROP_REGIONS,
  PROP_EXAGGERATION,
  PROP_REGION_SCALE,
  PROP_HEAD_MOTION,
  PROP_MOUTH_INTERIOR,
  PROP_TEETH,
  PROP_EYELIDS,
  PROP_SHOW_MESH,
};

#define VIDEO_FORMATS "{ BGRx, BGRA, RGBA, I420 }"
#define VIDEO_CAPS GST_VIDEO_CAPS_MAKE (VIDEO_FORMATS)

static GstStaticPadTemplate face_template = GST_STATIC_PAD_TEMPLATE ("face",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (VP_FACE_CAPS_ANY));
static GstStaticPadTemplate video_template = GST_STATIC_PAD_TEMPLATE ("video",
    GST_PAD_SINK, GST_PAD_REQUEST, GST_STATIC_CAPS (VIDEO_CAPS));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (VIDEO_CAPS));

GType
gst_face_warp_regions_get_type (void)
{
  static gsize type = 0;
  static const GEnumValue values[] = {
    { GST_FACE_WARP_REGIONS_AUTO, "The whole face for a portrait, the lower face for video",
      "auto" },
    { GST_FACE_WARP_REGIONS_MOUTH, "The lips", "mouth" },
    { GST_FACE_WARP_REGIONS_LOWER, "Jaw line and lips", "lower" },
    { GST_FACE_WARP_REGIONS_FACE, "Every landmark: brows, eyes, nose, mouth, jaw", "face" },
    { 0, NULL, NULL },
  };

  if (g_once_init_enter (&type))
    g_once_init_leave (&type, g_enum_register_static ("GstFaceWarpRegions", values));
  return (GType) type;
}

#define gst_face_warp_parent_class parent_class
G_DEFINE_TYPE (GstFaceWarp, gst_face_warp, GST_TYPE_AGGREGATOR);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE (facewarp, "facewarp", GST_RANK_NONE, GST_TYPE_FACE_WARP,
    GST_DEBUG_CATEGORY_INIT (gst_face_warp_debug, "facewarp", 0, "voice puppetry face warp");
    vp_face_meta_register ());

static void gst_face_warp_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec);
static void gst_face_warp_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec);
static void gst_face_warp_finalize (GObject *object);
static GstStateChangeReturn gst_face_warp_change_state (GstElement *element,
    GstStateChange transition);
static void gst_face_warp_release_pad (GstElement *element, GstPad *pad);
static GstAggregatorPad *gst_face_warp_create_new_pad (GstAggregator *agg, GstPadTemplate *templ,
    const gchar *req_name, const GstCaps *caps);
static GstFlowReturn gst_face_warp_aggregate (GstAggregator *agg, gboolean timeout);
static gboolean gst_face_warp_sink_event (GstAggregator *agg, GstAggregatorPad *pad,
    GstEvent *event);
static gboolean gst_face_warp_sink_query (GstAggregator *agg, GstAggregatorPad *pad,
    GstQuery *query);
static gboolean gst_face_warp_src_query (GstAggregator *agg, GstQuery *query);
static GstFlowReturn gst_face_warp_update_src_caps (GstAggregator *agg, GstCaps *caps,
    GstCaps **ret);
static GstCaps *gst_face_warp_fixate_src_caps (GstAggregator *agg, GstCaps *caps);
static gboolean gst_face_warp_negotiated_src_caps (GstAggregator *agg, GstCaps *caps);
static gboolean gst_face_warp_decide_allocation (GstAggregator *agg, GstQuery *query);
static gboolean gst_face_warp_start (GstAggregator *agg);
static gboolean gst_face_warp_stop (GstAggregator *agg);
static GstFlowReturn gst_face_warp_flush (GstAggregator *agg);
static GstClockTime gst_face_warp_get_next_time (GstAggregator *agg);

static void
gst_face_warp_class_init (GstFaceWarpClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstAggregatorClass *agg_class = GST_AGGREGATOR_CLASS (klass);

  gobject_class->set_property = gst_face_warp_set_property;
  gobject_class->get_property = gst_face_warp_get_property;
  gobject_class->finalize = gst_face_warp_finalize;

  g_object_class_install_property (gobject_class, PROP_IMAGE,
      g_param_spec_string ("image", "Image",
          "Portrait to animate (PNG or JPEG); ignored when the video pad is linked",
          DEFAULT_IMAGE, G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_IMAGE_POINTS,
      g_param_spec_string ("image-points", "Image points",
          "Text file with the portrait's 68 iBUG landmarks, one \"x y\" per line "
          "(unset: found with the face detector and shape predictor)",
          DEFAULT_IMAGE_POINTS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PUPPET,
      g_param_spec_string ("puppet", "Puppet",
          "Puppet file whose mean face the motion is measured from (\"builtin\" for the demo "
          "puppet; unset: the layout's standard mean face)",
          DEFAULT_PUPPET, G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_CASCADE,
      g_param_spec_string ("cascade", "Cascade",
          "OpenCV face detector cascade for finding the portrait's face", DEFAULT_CASCADE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PREDICTOR,
      g_param_spec_string ("predictor", "Predictor",
          "dlib 68-point shape predictor for finding the portrait's landmarks", DEFAULT_PREDICTOR,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_REGIONS,
      g_param_spec_enum ("regions", "Regions", "Parts of the face that follow the puppet",
          GST_TYPE_FACE_WARP_REGIONS, DEFAULT_REGIONS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_EXAGGERATION,
      g_param_spec_double ("exaggeration", "Exaggeration",
          "Scales the puppet's motion (1 = as synthesised, 0 = the face at rest)",
          0.0, 10.0, DEFAULT_EXAGGERATION,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_CONTROLLABLE
          | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_REGION_SCALE,
      g_param_spec_boolean ("region-scale", "Region scale",
          "Scale the motion of mouth, eyes and brows by how much larger or smaller they are "
          "than the puppet's", DEFAULT_REGION_SCALE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_HEAD_MOTION,
      g_param_spec_boolean ("head-motion", "Head motion",
          "Move the portrait's head by the stream's head pose (still mode)", DEFAULT_HEAD_MOTION,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MOUTH_INTERIOR,
      g_param_spec_boolean ("mouth-interior", "Mouth interior",
          "Draw a dark mouth interior where the lips part", DEFAULT_MOUTH_INTERIOR,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_TEETH,
      g_param_spec_boolean ("teeth", "Teeth", "Draw teeth in the mouth interior", DEFAULT_TEETH,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_EYELIDS,
      g_param_spec_boolean ("eyelids", "Eyelids", "Cover closing eyes with their lids",
          DEFAULT_EYELIDS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_SHOW_MESH,
      g_param_spec_boolean ("show-mesh", "Show mesh", "Draw the mesh and the landmarks",
          DEFAULT_SHOW_MESH,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));

  gst_element_class_add_static_pad_template_with_gtype (element_class, &face_template,
      GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_add_static_pad_template_with_gtype (element_class, &video_template,
      GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_add_static_pad_template_with_gtype (element_class, &src_template,
      GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_set_static_metadata (element_class,
      "Voice puppetry face warp", "Filter/Editor/Video",
      "Animates a portrait, or re-animates a face in video, from synthesized face motion",
      "voicepuppet developers");
  gst_type_mark_as_plugin_api (GST_TYPE_FACE_WARP_REGIONS, 0);

  element_class->change_state = GST_DEBUG_FUNCPTR (gst_face_warp_change_state);
  element_class->release_pad = GST_DEBUG_FUNCPTR (gst_face_warp_release_pad);
  agg_class->create_new_pad = GST_DEBUG_FUNCPTR (gst_face_warp_create_new_pad);
  agg_class->aggregate = GST_DEBUG_FUNCPTR (gst_face_warp_aggregate);
  agg_class->sink_event = GST_DEBUG_FUNCPTR (gst_face_warp_sink_event);
  agg_class->sink_query = GST_DEBUG_FUNCPTR (gst_face_warp_sink_query);
  agg_class->src_query = GST_DEBUG_FUNCPTR (gst_face_warp_src_query);
  agg_class->update_src_caps = GST_DEBUG_FUNCPTR (gst_face_warp_update_src_caps);
  agg_class->fixate_src_caps = GST_DEBUG_FUNCPTR (gst_face_warp_fixate_src_caps);
  agg_class->negotiated_src_caps = GST_DEBUG_FUNCPTR (gst_face_warp_negotiated_src_caps);
  agg_class->decide_allocation = GST_DEBUG_FUNCPTR (gst_face_warp_decide_allocation);
  agg_class->start = GST_DEBUG_FUNCPTR (gst_face_warp_start);
  agg_class->stop = GST_DEBUG_FUNCPTR (gst_face_warp_stop);
  agg_class->flush = GST_DEBUG_FUNCPTR (gst_face_warp_flush);
  agg_class->get_next_time = GST_DEBUG_FUNCPTR (gst_face_warp_get_next_time);
}

static void
gst_face_warp_init (GstFaceWarp *self)
{
  GstPadTemplate *templ = gst_static_pad_template_get (&face_template);

  self->face_pad = g_object_new (GST_TYPE_AGGREGATOR_PAD, "name", "face", "direction",
      GST_PAD_SINK, "template", templ, NULL);
  gst_object_unref (templ);
  gst_element_add_pad (GST_ELEMENT (self), GST_PAD (self->face_pad));

  self->image_location = g_strdup (DEFAULT_IMAGE);
  self->points_location = g_strdup (DEFAULT_IMAGE_POINTS);
  self->puppet_location = g_strdup (DEFAULT_PUPPET);
  self->cascade = g_strdup (DEFAULT_CASCADE);
  self->predictor = g_strdup (DEFAULT_PREDICTOR);
  self->regions = DEFAULT_REGIONS;
  self->exaggeration = DEFAULT_EXAGGERATION;
  self->region_scale = DEFAULT_REGION_SCALE;
  self->head_motion = DEFAULT_HEAD_MOTION;
  self->mouth_interior = DEFAULT_MOUTH_INTERIOR;
  self->teeth = DEFAULT_TEETH;
  self->eyelids = DEFAULT_EYELIDS;
  self->show_mesh = DEFAULT_SHOW_MESH;
  vp_face_info_init (&self->face_info);
  gst_video_info_init (&self->out_info);
  self->next_pts = GST_CLOCK_TIME_NONE;
}

static void
gst_face_warp_finalize (GObject *object)
{
  GstFaceWarp *self = GST_FACE_WARP (object);

  vp_caps_refused_clear (&self->refused_caps[0]);
  vp_caps_refused_clear (&self->refused_caps[1]);
  g_free (self->image_location);
  g_free (self->points_location);
  g_free (self->puppet_location);
  g_free (self->cascade);
  g_free (self->predictor);
  vp_face_info_clear (&self->face_info);
  g_clear_pointer (&self->retarget, vp_retarget_free);
  g_clear_pointer (&self->pose_points, g_free);
  g_clear_pointer (&self->dst, g_free);
  gst_clear_buffer (&self->source);
  g_clear_pointer (&self->image_mesh, vp_mesh_free);
  g_clear_pointer (&self->image, vp_rgba_image_free);
  g_clear_pointer (&self->puppet, vp_puppet_free);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
replace_string (gchar **field, const GValue *value)
{
  g_free (*field);
  *field = g_value_dup_string (value);
}

static void
gst_face_warp_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstFaceWarp *self = GST_FACE_WARP (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_IMAGE:
      replace_string (&self->image_location, value);
      break;
    case PROP_IMAGE_POINTS:
      replace_string (&self->points_location, value);
      break;
    case PROP_PUPPET:
      replace_string (&self->puppet_location, value);
      break;
    case PROP_CASCADE:
      replace_string (&self->cascade, value);
      break;
    case PROP_PREDICTOR:
      replace_string (&self->predictor, value);
      break;
    case PROP_REGIONS:
      self->regions = g_value_get_enum (value);
      break;
    case PROP_EXAGGERATION:
      self->exaggeration = g_value_get_double (value);
      break;
    case PROP_REGION_SCALE:
      self->region_scale = g_value_get_boolean (value);
      break;
    case PROP_HEAD_MOTION:
      self->head_motion = g_value_get_boolean (value);
      break;
    case PROP_MOUTH_INTERIOR:
      self->mouth_interior = g_value_get_boolean (value);
      break;
    case PROP_TEETH:
      self->teeth = g_value_get_boolean (value);
      break;
    case PROP_EYELIDS:
      self->eyelids = g_value_get_boolean (value);
      break;
    case PROP_SHOW_MESH:
      self->show_mesh = g_value_get_boolean (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_face_warp_get_property (GObject *object, guint prop_id, GValue *value, GParamSpec *pspec)
{
  GstFaceWarp *self = GST_FACE_WARP (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_IMAGE:
      g_value_set_string (value, self->image_location);
      break;
    case PROP_IMAGE_POINTS:
      g_value_set_string (value, self->points_location);
      break;
    case PROP_PUPPET:
      g_value_set_string (value, self->puppet_location);
      break;
    case PROP_CASCADE:
      g_value_set_string (value, self->cascade);
      break;
    case PROP_PREDICTOR:
      g_value_set_string (value, self->predictor);
      break;
    case PROP_REGIONS:
      g_value_set_enum (value, self->regions);
      break;
    case PROP_EXAGGERATION:
      g_value_set_double (value, self->exaggeration);
      break;
    case PROP_REGION_SCALE:
      g_value_set_boolean (value, self->region_scale);
      break;
    case PROP_HEAD_MOTION:
      g_value_set_boolean (value, self->head_motion);
      break;
    case PROP_MOUTH_INTERIOR:
      g_value_set_boolean (value, self->mouth_interior);
      break;
    case PROP_TEETH:
      g_value_set_boolean (value, self->teeth);
      break;
    case PROP_EYELIDS:
      g_value_set_boolean (value, self->eyelids);
      break;
    case PROP_SHOW_MESH:
      g_value_set_boolean (value, self->show_mesh);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* ---- pads -------------------------------------------------------------------- */

static GstAggregatorPad *
gst_face_warp_create_new_pad (GstAggregator *agg, GstPadTemplate *templ, const gchar *req_name,
    const GstCaps *caps)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  GstAggregatorPad *pad;

  if (templ->direction != GST_PAD_SINK || templ->presence != GST_PAD_REQUEST
      || strcmp (templ->name_template, "video") != 0)
    return NULL;
  GST_OBJECT_LOCK (self);
  if (self->video_pad != NULL) {
    GST_OBJECT_UNLOCK (self);
    GST_WARNING_OBJECT (self, "the video pad was already requested");
    return NULL;
  }
  pad = g_object_new (GST_TYPE_AGGREGATOR_PAD, "name", "video", "direction", GST_PAD_SINK,
      "template", templ, NULL);
  self->video_pad = gst_object_ref (pad);
  GST_OBJECT_UNLOCK (self);
  gst_pad_mark_reconfigure (GST_AGGREGATOR_SRC_PAD (agg));
  return pad;
}

static void
gst_face_warp_release_pad (GstElement *element, GstPad *pad)
{
  GstFaceWarp *self = GST_FACE_WARP (element);

  GST_OBJECT_LOCK (self);
  if (pad == GST_PAD (self->video_pad))
    gst_clear_object (&self->video_pad);
  GST_OBJECT_UNLOCK (self);
  GST_ELEMENT_CLASS (parent_class)->release_pad (element, pad);
  gst_pad_mark_reconfigure (GST_AGGREGATOR_SRC_PAD (element));
}

/* The video pad (a new reference), or NULL in still mode. */
static GstAggregatorPad *
gst_face_warp_get_video_pad (GstFaceWarp *self)
{
  GstAggregatorPad *pad;

  GST_OBJECT_LOCK (self);
  pad = self->video_pad ? gst_object_ref (self->video_pad) : NULL;
  GST_OBJECT_UNLOCK (self);
  return pad;
}

/* ---- the portrait ------------------------------------------------------------ */

static gboolean
gst_face_warp_find_landmarks (GstFaceWarp *self, const gchar *image_location,
    const gchar *cascade, const gchar *predictor)
{
  g_autoptr (GError) error = NULL;
  g_autoptr (VpTracker) tracker = NULL;
  VpTrackerConfig cfg;
  VpTrackResult result;
  VpCvView view;

  vp_tracker_config_init (&cfg);
  cfg.cascade = cascade;
  cfg.predictor = predictor;
  tracker = vp_tracker_new (&cfg, &error);
  if (tracker == NULL) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
        ("Could not load the face detector to find the landmarks of the portrait \"%s\": %s "
            "(or give them with the image-points property).", image_location, error->message),
        ("%s", error->message));
    return FALSE;
  }
  view.data = self->image->data;
  view.width = self->image->width;
  view.height = self->image->height;
  view.stride = self->image->stride;
  view.pixels = VP_CV_PIXELS_RGBX;
  if (!vp_tracker_process (tracker, &view, &result, &error)) {
    GST_ELEMENT_ERROR (self, LIBRARY, FAILED,
        ("Could not look for a face in the portrait \"%s\": %s", image_location, error->message),
        ("%s", error->message));
    return FALSE;
  }
  if (!(result.flags & VP_TRACK_FOUND) || result.n_points != VP_MESH_N_LANDMARKS) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED,
        ("No face was found in the portrait \"%s\": give its 68 landmarks with the "
            "image-points property.", image_location), (NULL));
    return FALSE;
  }
  memcpy (self->image_points, result.image_points, sizeof (self->image_points));
  GST_INFO_OBJECT (self, "found the portrait's face (confidence %.2f)", result.confidence);
  return TRUE;
}

/* Loads image, landmarks and mesh; posts an error and returns FALSE when
 * any is unusable. Nothing to do without an image. */
static gboolean
gst_face_warp_load_image (GstFaceWarp *self)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *image = NULL, *points = NULL, *cascade = NULL, *predictor = NULL;

  GST_OBJECT_LOCK (self);
  image = g_strdup (self->image_location);
  points = g_strdup (self->points_location);
  cascade = g_strdup (self->cascade);
  predictor = g_strdup (self->predictor);
  GST_OBJECT_UNLOCK (self);
  if (image == NULL || *image == '\0')
    return TRUE;

  self->image = vp_cv_image_load (image, &error);
  if (self->image == NULL) {
    if (g_error_matches (error, G_FILE_ERROR, G_FILE_ERROR_NOENT))
      GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
          ("Could not find the portrait \"%s\".", image), ("%s", error->message));
    else
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
          ("Could not read the portrait \"%s\": %s", image, error->message),
          ("%s", error->message));
    return FALSE;
  }
  if (points != NULL && *points != '\0') {
    if (!vp_mesh_points_load (points, self->image_points, &error)) {
      if (g_error_matches (error, G_FILE_ERROR, G_FILE_ERROR_NOENT))
        GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
            ("Could not find the image points file \"%s\".", points), ("%s", error->message));
      else
        GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
            ("Could not read the image points file \"%s\": %s", points, error->message),
            ("%s", error->message));
      return FALSE;
    }
    if (!vp_mesh_points_check (self->image_points, self->image->width, self->image->height,
            &error)) {
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
          ("The image points \"%s\" do not fit the portrait \"%s\": %s", points, image,
              error->message), (NULL));
      return FALSE;
    }
  } else if (!gst_face_warp_find_landmarks (self, image, cascade, predictor)) {
    return FALSE;
  }
  self->image_mesh = vp_mesh_new (self->image_points, self->image->width, self->image->height,
      &error);
  if (self->image_mesh == NULL) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("The portrait's landmarks cannot be used: %s", error->message), (NULL));
    return FALSE;
  }
  GST_INFO_OBJECT (self, "portrait %dx%d, mesh of %u triangles", self->image->width,
      self->image->height, self->image_mesh->n_triangles);
  return TRUE;
}

static void
gst_face_warp_unload (GstFaceWarp *self)
{
  g_clear_pointer (&self->image_mesh, vp_mesh_free);
  g_clear_pointer (&self->image, vp_rgba_image_free);
  g_clear_pointer (&self->puppet, vp_puppet_free);
}

static GstStateChangeReturn
gst_face_warp_change_state (GstElement *element, GstStateChange transition)
{
  GstFaceWarp *self = GST_FACE_WARP (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_NULL_TO_READY:{
      g_autoptr (GError) error = NULL;
      g_autofree gchar *location = NULL;

      GST_OBJECT_LOCK (self);
      location = g_strdup (self->puppet_location);
      GST_OBJECT_UNLOCK (self);
      if (location != NULL && *location != '\0') {
        self->puppet = vp_element_load_puppet (location, &error);
        if (self->puppet == NULL) {
          vp_element_post_puppet_error (element, location, error);
          return GST_STATE_CHANGE_FAILURE;
        }
      }
      if (!gst_face_warp_load_image (self)) {
        gst_face_warp_unload (self);
        return GST_STATE_CHANGE_FAILURE;
      }
      break;
    }
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);

  switch (transition) {
    case GST_STATE_CHANGE_READY_TO_NULL:
      gst_face_warp_unload (self);
      break;
    default:
      break;
  }
  return ret;
}

/* ---- streaming state ------------------------------------------------------------ */

static void
gst_face_warp_reset_pose (GstFaceWarp *self)
{
  self->have_pose = FALSE;
  self->face_sub = 0;
  self->face_end = GST_CLOCK_TIME_NONE;
  if (self->retarget) {
    vp_retarget_reset_head (self->retarget);
    vp_retarget_reset_actor (self->retarget);
  }
}

static gboolean
gst_face_warp_start (GstAggregator *agg)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);

  gst_face_warp_reset_pose (self);
  self->n_out = 0;
  self->next_pts = GST_CLOCK_TIME_NONE;
  self->warned_points = FALSE;
  self->warned_image = FALSE;
  return TRUE;
}

static gboolean
gst_face_warp_stop (GstAggregator *agg)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);

  g_clear_pointer (&self->retarget, vp_retarget_free);
  g_clear_pointer (&self->pose_points, g_free);
  gst_clear_buffer (&self->source);
  vp_face_info_clear (&self->face_info);
  self->have_face_caps = FALSE;
  self->have_out_info = FALSE;
  self->have_pose = FALSE;
  self->video_fps_n = self->video_fps_d = 0;
  vp_caps_refused_clear (&self->refused_caps[0]);
  vp_caps_refused_clear (&self->refused_caps[1]);
  return TRUE;
}

static GstFlowReturn
gst_face_warp_flush (GstAggregator *agg)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);

  gst_face_warp_reset_pose (self);
  self->next_pts = GST_CLOCK_TIME_NONE;
  GST_AGGREGATOR_PAD (GST_AGGREGATOR_SRC_PAD (agg))->segment.position = GST_CLOCK_TIME_NONE;
  return GST_FLOW_OK;
}

static GstClockTime
gst_face_warp_get_next_time (GstAggregator *agg)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  g_autoptr (GstAggregatorPad) video = gst_face_warp_get_video_pad (self);

  /* only a video frame waiting for its face frame can time out */
  if (video == NULL || !gst_aggregator_pad_has_buffer (video))
    return GST_CLOCK_TIME_NONE;
  return gst_aggregator_simple_get_next_time (agg);
}

/* The face stream's layout and the puppet's (or the layout's) mean face. */
static gboolean
gst_face_warp_set_face_caps (GstFaceWarp *self, GstCaps *caps)
{
  g_autoptr (GError) error = NULL;
  VpFaceInfo info;
  guint ids[VP_MESH_N_LANDMARKS], n;
  const double *mean_ptr = NULL;       /* the layout's standard mean face */
  const guint *ids_ptr = ids;
  VpRetarget *rt;

  vp_face_info_init (&info);
  if (!vp_face_info_from_caps (&info, caps)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The face input is not a usable face stream."), ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (self->puppet != NULL) {
    if ((guint) info.n_points != self->puppet->n_points
        || g_strcmp0 (info.layout, self->puppet->layout) != 0) {
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The face stream has %d points in the \"%s\" layout, but the puppet has %u in the "
              "\"%s\" layout: is it the puppet that made the stream?", info.n_points,
              info.layout, self->puppet->n_points, self->puppet->layout),
          ("caps %" GST_PTR_FORMAT, caps));
      vp_face_info_clear (&info);
      return FALSE;
    }
    n = self->puppet->n_points;
    ids_ptr = self->puppet->point_ids;
    mean_ptr = self->puppet->mean_face;
  } else {
    n = vp_layout_subset (info.layout, ids);
    if (n == 0 || n != (guint) info.n_points) {
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The face stream's layout \"%s\" with %d points is not an iBUG-68 layout facewarp "
              "knows; set the puppet property to the puppet that made the stream.",
              info.layout, info.n_points), ("caps %" GST_PTR_FORMAT, caps));
      vp_face_info_clear (&info);
      return FALSE;
    }
  }
  rt = vp_retarget_new (n, ids_ptr, mean_ptr, &error);
  if (rt == NULL) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The face stream's mean face cannot be used: %s", error->message), (NULL));
    vp_face_info_clear (&info);
    return FALSE;
  }
  if (self->image != NULL && !vp_retarget_set_target (rt, self->image_points)) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("The portrait's landmarks are degenerate."), (NULL));
    vp_retarget_free (rt);
    vp_face_info_clear (&info);
    return FALSE;
  }
  if (self->pose_points == NULL || (gint) n != self->face_info.n_points) {
    g_free (self->pose_points);
    self->pose_points = g_new0 (gfloat, 2 * (gsize) n);
    self->have_pose = FALSE;
  }
  g_clear_pointer (&self->retarget, vp_retarget_free);
  self->retarget = rt;
  vp_face_info_clear (&self->face_info);
  self->face_info = info;
  self->have_face_caps = TRUE;
  GST_DEBUG_OBJECT (self, "face stream: %d points, layout %s, %d/%d fps", info.n_points,
      info.layout, info.fps_n, info.fps_d);
  return TRUE;
}

static gboolean
gst_face_warp_sink_event (GstAggregator *agg, GstAggregatorPad *pad, GstEvent *event)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  gboolean is_face = pad == self->face_pad;
  g_autoptr (GstAggregatorPad) video = gst_face_warp_get_video_pad (self);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;

      gst_event_parse_caps (event, &caps);
      if (vp_caps_refused_again (&self->refused_caps[is_face ? 0 : 1], caps,
              GST_AGGREGATOR_SRC_PAD (agg))) {
        gst_event_unref (event);   /* said once already */
        return FALSE;
      }
      if (is_face) {
        gboolean ok = gst_face_warp_set_face_caps (self, caps);

        vp_caps_note (&self->refused_caps[0], caps, ok, GST_AGGREGATOR_SRC_PAD (agg));
        if (!ok) {
          gst_event_unref (event);
          return FALSE;
        }
        if (video == NULL)
          gst_pad_mark_reconfigure (GST_AGGREGATOR_SRC_PAD (agg));
      } else {
        GstVideoInfo info;

        if (!gst_video_info_from_caps (&info, caps)) {
          GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
              ("The video input's format is not usable."), ("caps %" GST_PTR_FORMAT, caps));
          vp_caps_note (&self->refused_caps[1], caps, FALSE, GST_AGGREGATOR_SRC_PAD (agg));
          gst_event_unref (event);
          return FALSE;
        }
        vp_caps_note (&self->refused_caps[1], caps, TRUE, NULL);
        if (info.fps_n != self->video_fps_n || info.fps_d != self->video_fps_d) {
          GstClockTime frame = info.fps_n > 0 && info.fps_d > 0
              ? gst_util_uint64_scale_int (GST_SECOND, info.fps_d, info.fps_n) : 40 * GST_MSECOND;

          gst_aggregator_set_latency (agg, frame, frame);
        }
        self->video_fps_n = info.fps_n;
        self->video_fps_d = info.fps_d;
        gst_pad_mark_reconfigure (GST_AGGREGATOR_SRC_PAD (agg));
      }
      break;
    }
    case GST_EVENT_SEGMENT:{
      const GstSegment *segment;

      gst_event_parse_segment (event, &segment);
      if (segment->format != GST_FORMAT_TIME) {
        GstSegment time_segment;

        if (!is_face) {
          GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("The video input is not in time format."),
              ("segment %" GST_SEGMENT_FORMAT, segment));
          gst_event_unref (event);
          return FALSE;
        }
        /* e.g. face frames read by filesrc: stamped from the frame count */
        gst_segment_init (&time_segment, GST_FORMAT_TIME);
        gst_event_unref (event);
        event = gst_event_new_segment (&time_segment);
        gst_event_parse_segment (event, &segment);
      }
      /* the output follows the video, or in still mode the face stream */
      if ((video != NULL && pad == video) || (video == NULL && is_face))
        gst_aggregator_update_segment (agg, segment);
      if (is_face) {
        self->face_sub = 0;
        self->next_pts = GST_CLOCK_TIME_NONE;
      }
      break;
    }
    case GST_EVENT_STREAM_START:
      if (self->retarget != NULL) {
        if (is_face)
          vp_retarget_reset_head (self->retarget);
        else
          vp_retarget_reset_actor (self->retarget);
      }
      if (is_face) {
        self->have_pose = FALSE;
        self->face_sub = 0;
      }
      break;
    default:
      break;
  }
  return GST_AGGREGATOR_CLASS (parent_class)->sink_event (agg, pad, event);
}

static gboolean
gst_face_warp_sink_query (GstAggregator *agg, GstAggregatorPad *pad, GstQuery *query)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  GstPad *srcpad = GST_AGGREGATOR_SRC_PAD (agg);

  if (pad != self->face_pad) {
    /* the video pad: what downstream takes, within our formats */
    switch (GST_QUERY_TYPE (query)) {
      case GST_QUERY_CAPS:{
        GstCaps *filter, *templ, *peer, *result;

        gst_query_parse_caps (query, &filter);
        templ = gst_pad_get_pad_template_caps (GST_PAD (pad));
        if (filter) {
          GstCaps *f = gst_caps_intersect_full (filter, templ, GST_CAPS_INTERSECT_FIRST);

          gst_caps_unref (templ);
          templ = f;
        }
        peer = gst_pad_peer_query_caps (srcpad, templ);
        result = gst_caps_intersect_full (peer, templ, GST_CAPS_INTERSECT_FIRST);
        gst_query_set_caps_result (query, result);
        gst_caps_unref (result);
        gst_caps_unref (peer);
        gst_caps_unref (templ);
        return TRUE;
      }
      case GST_QUERY_ACCEPT_CAPS:{
        GstCaps *caps, *templ;
        gboolean ok;

        gst_query_parse_accept_caps (query, &caps);
        templ = gst_pad_get_pad_template_caps (GST_PAD (pad));
        ok = gst_caps_is_subset (caps, templ);
        gst_caps_unref (templ);
        if (ok && gst_pad_is_linked (srcpad))
          ok = gst_pad_peer_query_accept_caps (srcpad, caps);
        gst_query_set_accept_caps_result (query, ok);
        return TRUE;
      }
      case GST_QUERY_ALLOCATION:
        return gst_pad_peer_query (srcpad, query);
      default:
        break;
    }
  }
  return GST_AGGREGATOR_CLASS (parent_class)->sink_query (agg, pad, query);
}

static gboolean
gst_face_warp_src_query (GstAggregator *agg, GstQuery *query)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  g_autoptr (GstAggregatorPad) video = gst_face_warp_get_video_pad (self);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_POSITION:
    case GST_QUERY_DURATION:
    case GST_QUERY_URI:
      return gst_pad_peer_query (GST_PAD (video != NULL ? video : self->face_pad), query);
    default:
      return GST_AGGREGATOR_CLASS (parent_class)->src_query (agg, query);
  }
}

/* ---- negotiation ---------------------------------------------------------------- */

static gboolean
image_format_of (GstVideoFormat f, VpImageFormat *out)
{
  switch (f) {
    case GST_VIDEO_FORMAT_BGRx:
      *out = VP_IMAGE_BGRX;
      return TRUE;
    case GST_VIDEO_FORMAT_BGRA:
      *out = VP_IMAGE_BGRA;
      return TRUE;
    case GST_VIDEO_FORMAT_RGBA:
      *out = VP_IMAGE_RGBA;
      return TRUE;
    case GST_VIDEO_FORMAT_I420:
      *out = VP_IMAGE_I420;
      return TRUE;
    default:
      return FALSE;
  }
}

static GstFlowReturn
gst_face_warp_update_src_caps (GstAggregator *agg, GstCaps *downstream, GstCaps **ret)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  g_autoptr (GstAggregatorPad) video = gst_face_warp_get_video_pad (self);
  GstCaps *ours;

  if (video != NULL) {
    ours = gst_pad_get_current_caps (GST_PAD (video));
    if (ours == NULL)
      return GST_AGGREGATOR_FLOW_NEED_DATA;
  } else {
    if (self->image == NULL) {
      GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
          ("No portrait to animate: set the image property, or link a video stream to the "
              "video pad."), (NULL));
      return GST_FLOW_NOT_NEGOTIATED;
    }
    if (!self->have_face_caps)
      return GST_AGGREGATOR_FLOW_NEED_DATA;
    ours = gst_caps_from_string (VIDEO_CAPS);
    gst_caps_set_simple (ours,
        "width", GST_TYPE_INT_RANGE, 1, VP_WARP_MAX_SIDE,
        "height", GST_TYPE_INT_RANGE, 1, VP_WARP_MAX_SIDE,
        "framerate", GST_TYPE_FRACTION, self->face_info.fps_n, self->face_info.fps_d,
        "pixel-aspect-ratio", GST_TYPE_FRACTION, 1, 1, NULL);
  }
  *ret = gst_caps_intersect_full (downstream, ours, GST_CAPS_INTERSECT_FIRST);
  if (gst_caps_is_empty (*ret)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("Downstream does not accept the video facewarp makes (%s).",
            video != NULL ? "the format of its video input"
            : "BGRx, BGRA, RGBA or I420 at the face stream's frame rate"),
        ("ours %" GST_PTR_FORMAT ", downstream %" GST_PTR_FORMAT, ours, downstream));
    gst_caps_unref (ours);
    gst_clear_caps (ret);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  gst_caps_unref (ours);
  return GST_FLOW_OK;
}

static GstCaps *
gst_face_warp_fixate_src_caps (GstAggregator *agg, GstCaps *caps)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  GstStructure *s;

  caps = gst_caps_make_writable (caps);
  caps = gst_caps_truncate (caps);
  s = gst_caps_get_structure (caps, 0);
  if (self->image != NULL) {
    gst_structure_fixate_field_nearest_int (s, "width", self->image->width);
    gst_structure_fixate_field_nearest_int (s, "height", self->image->height);
  }
  if (self->have_face_caps)
    gst_structure_fixate_field_nearest_fraction (s, "framerate", self->face_info.fps_n,
        self->face_info.fps_d);
  return gst_caps_fixate (caps);
}

/* The portrait converted once to the output's format (at its own size). */
static gboolean
gst_face_warp_prepare_source (GstFaceWarp *self)
{
  GstVideoInfo in_info;
  GstVideoFrame in_frame, out_frame;
  GstVideoConverter *conv;
  GstBuffer *in;
  gsize size = (gsize) self->image->stride * self->image->height;

  gst_clear_buffer (&self->source);
  gst_video_info_set_format (&in_info, GST_VIDEO_FORMAT_RGBA, self->image->width,
      self->image->height);
  gst_video_info_set_format (&self->source_info, GST_VIDEO_INFO_FORMAT (&self->out_info),
      self->image->width, self->image->height);
  self->source_info.colorimetry = self->out_info.colorimetry;
  self->source_info.chroma_site = self->out_info.chroma_site;
  in = gst_buffer_new_wrapped_full (GST_MEMORY_FLAG_READONLY, self->image->data, size, 0, size,
      NULL, NULL);
  self->source = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (&self->source_info), NULL);
  if (!gst_video_frame_map (&in_frame, &in_info, in, GST_MAP_READ)) {
    gst_buffer_unref (in);
    return FALSE;
  }
  if (!gst_video_frame_map (&out_frame, &self->source_info, self->source, GST_MAP_WRITE)) {
    gst_video_frame_unmap (&in_frame);
    gst_buffer_unref (in);
    return FALSE;
  }
  conv = gst_video_converter_new (&in_info, &self->source_info, NULL);
  gst_video_converter_frame (conv, &in_frame, &out_frame);
  gst_video_converter_free (conv);
  gst_video_frame_unmap (&out_frame);
  gst_video_frame_unmap (&in_frame);
  gst_buffer_unref (in);
  return TRUE;
}

static gboolean
gst_face_warp_negotiated_src_caps (GstAggregator *agg, GstCaps *caps)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  g_autoptr (GstAggregatorPad) video = gst_face_warp_get_video_pad (self);
  VpImageFormat f;
  GstVideoInfo info;

  if (!gst_video_info_from_caps (&info, caps) || !image_format_of (GST_VIDEO_INFO_FORMAT (&info), &f)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, ("Could not use the output format."),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  self->out_info = info;
  self->have_out_info = TRUE;
  self->video_mode = video != NULL;
  if (self->video_mode) {
    gst_clear_buffer (&self->source);
    if (self->image != NULL && !self->warned_image) {
      GST_ELEMENT_WARNING (self, STREAM, FAILED,
          ("The image property is ignored: facewarp re-animates the face in its video input."),
          (NULL));
      self->warned_image = TRUE;
    }
  } else if (!gst_face_warp_prepare_source (self)) {
    GST_ELEMENT_ERROR (self, CORE, FAILED, ("Could not convert the portrait to %s.",
            gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (&info))), (NULL));
    return FALSE;
  }
  GST_DEBUG_OBJECT (self, "output %" GST_PTR_FORMAT, caps);
  return TRUE;
}

static gboolean
gst_face_warp_decide_allocation (GstAggregator *agg, GstQuery *query)
{
  GstCaps *caps;
  GstVideoInfo info;
  GstBufferPool *pool = NULL;
  GstStructure *config;
  guint size, min = 0, max = 0;

  gst_query_parse_allocation (query, &caps, NULL);
  if (caps == NULL || !gst_video_info_from_caps (&info, caps))
    return FALSE;
  size = (guint) GST_VIDEO_INFO_SIZE (&info);
  if (gst_query_get_n_allocation_pools (query) > 0) {
    gst_query_parse_nth_allocation_pool (query, 0, &pool, &size, &min, &max);
    size = MAX (size, (guint) GST_VIDEO_INFO_SIZE (&info));
  }
  if (pool == NULL)
    pool = gst_video_buffer_pool_new ();
  config = gst_buffer_pool_get_config (pool);
  gst_buffer_pool_config_set_params (config, caps, size, min, max);
  if (gst_query_find_allocation_meta (query, GST_VIDEO_META_API_TYPE, NULL))
    gst_buffer_pool_config_add_option (config, GST_BUFFER_POOL_OPTION_VIDEO_META);
  if (!gst_buffer_pool_set_config (pool, config)) {
    /* the pool wants other parameters: take them */
    config = gst_buffer_pool_get_config (pool);
    if (!gst_buffer_pool_config_validate_params (config, caps, size, min, max)) {
      gst_structure_free (config);
      gst_object_unref (pool);
      pool = gst_video_buffer_pool_new ();
      config = gst_buffer_pool_get_config (pool);
      gst_buffer_pool_config_set_params (config, caps, size, min, max);
    }
    gst_buffer_pool_set_config (pool, config);
  }
  if (gst_query_get_n_allocation_pools (query) > 0)
    gst_query_set_nth_allocation_pool (query, 0, pool, size, min, max);
  else
    gst_query_add_allocation_pool (query, pool, size, min, max);
  gst_object_unref (pool);
  return TRUE;
}

/* ---- drawing ------------------------------------------------------------------ */

static GstFlowReturn
gst_face_warp_alloc (GstFaceWarp *self, GstBuffer **out)
{
  GstBufferPool *pool = gst_aggregator_get_buffer_pool (GST_AGGREGATOR (self));
  GstFlowReturn ret = GST_FLOW_OK;

  if (pool != NULL) {
    if (!gst_buffer_pool_is_active (pool) && !gst_buffer_pool_set_active (pool, TRUE)) {
      gst_object_unref (pool);
      pool = NULL;
    } else {
      ret = gst_buffer_pool_acquire_buffer (pool, out, NULL);
      gst_object_unref (pool);
      return ret;
    }
  }
  *out = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (&self->out_info), NULL);
  return *out != NULL ? GST_FLOW_OK : GST_FLOW_ERROR;
}

static VpImage
image_of_frame (GstVideoFrame *frame)
{
  VpImage img;

  memset (&img, 0, sizeof (img));
  image_format_of (GST_VIDEO_FRAME_FORMAT (frame), &img.format);
  img.width = GST_VIDEO_FRAME_WIDTH (frame);
  img.height = GST_VIDEO_FRAME_HEIGHT (frame);
  for (guint p = 0; p < GST_VIDEO_FRAME_N_PLANES (frame) && p < 3; p++) {
    img.data[p] = GST_VIDEO_FRAME_PLANE_DATA (frame, p);
    img.stride[p] = GST_VIDEO_FRAME_PLANE_STRIDE (frame, p);
  }
  return img;
}

/* The mesh and landmarks over the output frame (debugging aid). */
static void
gst_face_warp_draw_mesh (GstFaceWarp *self, GstVideoFrame *frame, const VpMesh *mesh,
    const double *drawn)
{
  GstVideoFormat f = GST_VIDEO_FRAME_FORMAT (frame);
  gint w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);
  gint stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  cairo_format_t cf = f == GST_VIDEO_FORMAT_I420 ? CAIRO_FORMAT_A8
      : f == GST_VIDEO_FORMAT_BGRA ? CAIRO_FORMAT_ARGB32 : CAIRO_FORMAT_RGB24;
  cairo_surface_t *surface;
  cairo_t *cr;
  double lw = MAX (1.0, MIN (w, h) / 400.0);

  if (stride % 4 != 0 || stride < cairo_format_stride_for_width (cf, w)) {
    GST_DEBUG_OBJECT (self, "cannot draw the mesh on rows of %d bytes", stride);
    return;
  }
  surface = cairo_image_surface_create_for_data (GST_VIDEO_FRAME_PLANE_DATA (frame, 0), cf, w, h,
      stride);
  cr = cairo_create (surface);
  cairo_set_line_width (cr, lw);
  /* green: the same in RGB and BGR byte orders; I420 draws on luma */
  cairo_set_source_rgba (cr, 0.1, 0.9, 0.1, 0.8);
  for (guint t = 0; t < mesh->n_triangles; t++) {
    const guint *tri = mesh->triangles + 3 * t;

    cairo_move_to (cr, drawn[2 * tri[0]], drawn[2 * tri[0] + 1]);
    cairo_line_to (cr, drawn[2 * tri[1]], drawn[2 * tri[1] + 1]);
    cairo_line_to (cr, drawn[2 * tri[2]], drawn[2 * tri[2] + 1]);
    cairo_close_path (cr);
  }
  cairo_stroke (cr);
  cairo_set_source_rgba (cr, 1.0, 0.2, 1.0, 1.0);
  for (guint v = 0; v < VP_MESH_N_LANDMARKS; v++) {
    cairo_new_sub_path (cr);
    cairo_arc (cr, drawn[2 * v], drawn[2 * v + 1], 1.5 * lw, 0, 2 * G_PI);
  }
  cairo_fill (cr);
  cairo_destroy (cr);
  cairo_surface_flush (surface);
  cairo_surface_destroy (surface);
}

typedef struct {
  VpRetargetConfig retarget;
  VpMouthConfig    mouth;
  gboolean         show_mesh;
} DrawConfig;

static void
gst_face_warp_get_config (GstFaceWarp *self, gboolean video_mode, DrawConfig *cfg)
{
  GstFaceWarpRegions regions;

  vp_retarget_config_init (&cfg->retarget);
  vp_mouth_config_init (&cfg->mouth);
  GST_OBJECT_LOCK (self);
  regions = self->regions;
  cfg->retarget.exaggeration = self->exaggeration;
  cfg->retarget.region_scale = self->region_scale;
  cfg->retarget.head_motion = self->head_motion && !video_mode;
  cfg->mouth.cavity = self->mouth_interior;
  cfg->mouth.teeth = self->teeth;
  cfg->mouth.eyelids = self->eyelids;
  cfg->show_mesh = self->show_mesh;
  GST_OBJECT_UNLOCK (self);
  switch (regions) {
    case GST_FACE_WARP_REGIONS_MOUTH:
      cfg->retarget.regions = VP_REGIONS_MOUTH;
      break;
    case GST_FACE_WARP_REGIONS_LOWER:
      cfg->retarget.regions = VP_REGIONS_LOWER;
      break;
    case GST_FACE_WARP_REGIONS_FACE:
      cfg->retarget.regions = VP_REGIONS_FACE;
      break;
    case GST_FACE_WARP_REGIONS_AUTO:
    default:
      cfg->retarget.regions = video_mode ? VP_REGIONS_LOWER : VP_REGIONS_FACE;
      break;
  }
}

static double *
gst_face_warp_scratch (GstFaceWarp *self, guint n_vertices)
{
  if (self->dst_len < 2 * (gsize) n_vertices) {
    g_free (self->dst);
    self->dst_len = 2 * (gsize) n_vertices;
    self->dst = g_new (double, self->dst_len);
  }
  return self->dst;
}

/* The output's landmark metadata: where the landmarks were drawn. */
static void
gst_face_warp_attach_meta (GstFaceWarp *self, GstBuffer *out, const double *drawn, guint flags)
{
  VpFaceMetaInfo info;
  gfloat pose[4], points[2 * VP_MESH_N_LANDMARKS], image_points[2 * VP_MESH_N_LANDMARKS];
  gint box[4];

  vp_retarget_describe (self->retarget, drawn, pose, points, image_points, box);
  memset (&info, 0, sizeof (info));
  info.n_points = VP_MESH_N_LANDMARKS;
  info.layout = "ibug68";
  info.header.flags = flags;
  info.header.confidence = self->have_pose ? self->pose_confidence : 1.0f;
  info.header.tx = pose[0];
  info.header.ty = pose[1];
  info.header.scale = pose[2];
  info.header.rotation = pose[3];
  info.points = points;
  info.image_points = image_points;
  info.box_x = box[0];
  info.box_y = box[1];
  info.box_w = box[2];
  info.box_h = box[3];
  vp_face_meta_set (out, &info);
}

/* Still mode: one frame of the portrait in the current pose. */
static GstFlowReturn
gst_face_warp_render_still (GstFaceWarp *self, GstClockTime pts, GstClockTime duration)
{
  GstAggregator *agg = GST_AGGREGATOR (self);
  GstBuffer *out = NULL;
  GstVideoFrame src_frame, dst_frame;
  VpImage src, dst;
  DrawConfig cfg;
  double dst68[2 * VP_MESH_N_LANDMARKS], head[6], *drawn, kept;
  GstFlowReturn ret;

  gst_face_warp_get_config (self, FALSE, &cfg);
  vp_retarget_apply (self->retarget, &cfg.retarget, self->have_pose ? self->pose_points : NULL,
      self->have_pose ? self->pose_head : NULL, dst68, head);

  ret = gst_face_warp_alloc (self, &out);
  if (ret != GST_FLOW_OK)
    return ret;
  if (!gst_video_frame_map (&src_frame, &self->source_info, self->source, GST_MAP_READ)) {
    gst_buffer_unref (out);
    GST_ELEMENT_ERROR (self, CORE, FAILED, ("Could not read the portrait."), (NULL));
    return GST_FLOW_ERROR;
  }
  if (!gst_video_frame_map (&dst_frame, &self->out_info, out, GST_MAP_WRITE)) {
    gst_video_frame_unmap (&src_frame);
    gst_buffer_unref (out);
    GST_ELEMENT_ERROR (self, RESOURCE, WRITE, ("Could not write an output frame."), (NULL));
    return GST_FLOW_ERROR;
  }
  src = image_of_frame (&src_frame);
  dst = image_of_frame (&dst_frame);
  drawn = gst_face_warp_scratch (self, self->image_mesh->n_vertices);
  kept = vp_mesh_render (self->image_mesh, &src, &dst, dst68,
      cfg.retarget.head_motion ? head : NULL,
      cfg.mouth.cavity || cfg.mouth.eyelids ? &cfg.mouth : NULL, drawn);
  if (kept < 1.0)
    GST_LOG_OBJECT (self, "held back motion to %.2f to keep the mesh from folding", kept);
  if (cfg.show_mesh)
    gst_face_warp_draw_mesh (self, &dst_frame, self->image_mesh, drawn);
  gst_video_frame_unmap (&dst_frame);
  gst_video_frame_unmap (&src_frame);

  gst_face_warp_attach_meta (self, out, drawn, VP_FACE_FLAG_FOUND | VP_FACE_FLAG_PREDICTED);
  GST_BUFFER_PTS (out) = pts;
  GST_BUFFER_DTS (out) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (out) = duration;
  GST_BUFFER_OFFSET (out) = self->n_out;
  GST_BUFFER_OFFSET_END (out) = self->n_out + 1;
  if (self->n_out == 0)
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
  self->n_out++;
  if (GST_CLOCK_TIME_IS_VALID (pts))
    GST_AGGREGATOR_PAD (GST_AGGREGATOR_SRC_PAD (agg))->segment.position =
        pts + (GST_CLOCK_TIME_IS_VALID (duration) ? duration : 0);
  return gst_aggregator_finish_buffer (agg, out);
}

/* Video mode: one input frame re-animated (or passed through when it has
 * no usable face). */
static GstFlowReturn
gst_face_warp_render_video (GstFaceWarp *self, GstBuffer *in)
{
  GstAggregator *agg = GST_AGGREGATOR (self);
  g_autoptr (GError) error = NULL;
  VpFaceMetaInfo meta;
  GstBuffer *out = NULL;
  GstVideoFrame src_frame, dst_frame;
  VpImage src, dst;
  DrawConfig cfg;
  double src68[2 * VP_MESH_N_LANDMARKS], dst68[2 * VP_MESH_N_LANDMARKS], *drawn;
  VpMesh *mesh = NULL;
  GstFlowReturn ret;
  gint w = GST_VIDEO_INFO_WIDTH (&self->out_info), h = GST_VIDEO_INFO_HEIGHT (&self->out_info);

  if (GST_CLOCK_TIME_IS_VALID (GST_BUFFER_PTS (in)))
    GST_AGGREGATOR_PAD (GST_AGGREGATOR_SRC_PAD (agg))->segment.position = GST_BUFFER_PTS (in)
        + (GST_BUFFER_DURATION_IS_VALID (in) ? GST_BUFFER_DURATION (in) : 0);
  if (!vp_face_meta_get (in, &meta) || !(meta.header.flags & VP_FACE_FLAG_FOUND))
    goto passthrough;
  if (meta.n_points != VP_MESH_N_LANDMARKS) {
    if (!self->warned_points) {
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("The video's face has %d landmarks; facewarp needs all 68 iBUG points "
              "(facetrack with the ibug68 layout). Frames pass through unchanged.",
              meta.n_points), (NULL));
      self->warned_points = TRUE;
    }
    goto passthrough;
  }
  if (self->retarget == NULL) {
    /* no face caps yet: the standard face, no motion */
    guint ids[VP_MESH_N_LANDMARKS];

    vp_layout_subset ("ibug68", ids);
    self->retarget = vp_retarget_new (VP_MESH_N_LANDMARKS, ids, NULL, NULL);
  }
  gst_face_warp_get_config (self, TRUE, &cfg);
  if (!vp_retarget_apply_video (self->retarget, &cfg.retarget, meta.image_points,
          self->have_pose ? self->pose_points : NULL, src68, dst68))
    goto passthrough;
  mesh = vp_mesh_new (src68, w, h, &error);
  if (mesh == NULL) {
    GST_DEBUG_OBJECT (self, "frame %" GST_TIME_FORMAT " passes through: %s",
        GST_TIME_ARGS (GST_BUFFER_PTS (in)), error->message);
    goto passthrough;
  }

  ret = gst_face_warp_alloc (self, &out);
  if (ret != GST_FLOW_OK) {
    vp_mesh_free (mesh);
    gst_buffer_unref (in);
    return ret;
  }
  if (!gst_video_frame_map (&src_frame, &self->out_info, in, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read a video frame."), (NULL));
    vp_mesh_free (mesh);
    gst_buffer_unref (out);
    gst_buffer_unref (in);
    return GST_FLOW_ERROR;
  }
  if (!gst_video_frame_map (&dst_frame, &self->out_info, out, GST_MAP_WRITE)) {
    GST_ELEMENT_ERROR (self, RESOURCE, WRITE, ("Could not write an output frame."), (NULL));
    gst_video_frame_unmap (&src_frame);
    vp_mesh_free (mesh);
    gst_buffer_unref (out);
    gst_buffer_unref (in);
    return GST_FLOW_ERROR;
  }
  src = image_of_frame (&src_frame);
  dst = image_of_frame (&dst_frame);
  drawn = gst_face_warp_scratch (self, mesh->n_vertices);
  vp_mesh_render (mesh, &src, &dst, dst68, NULL,
      cfg.mouth.cavity || cfg.mouth.eyelids ? &cfg.mouth : NULL, drawn);
  if (cfg.show_mesh)
    gst_face_warp_draw_mesh (self, &dst_frame, mesh, drawn);
  gst_video_frame_unmap (&dst_frame);
  gst_video_frame_unmap (&src_frame);
  vp_mesh_free (mesh);

  gst_buffer_copy_into (out, in, GST_BUFFER_COPY_FLAGS | GST_BUFFER_COPY_TIMESTAMPS, 0, -1);
  gst_face_warp_attach_meta (self, out, drawn,
      meta.header.flags | (self->have_pose ? VP_FACE_FLAG_PREDICTED : 0));
  gst_buffer_unref (in);
  self->n_out++;
  return gst_aggregator_finish_buffer (agg, out);

passthrough:
  self->n_out++;
  return gst_aggregator_finish_buffer (agg, in);
}

/* ---- aggregation ---------------------------------------------------------------- */

/* Frames in a face buffer (0 for a GAP buffer without payload); posts an
 * error and returns −1 when the payload is not whole frames. */
static gint
gst_face_warp_n_frames (GstFaceWarp *self, GstBuffer *buf)
{
  gsize size = gst_buffer_get_size (buf), frame = VP_FACE_INFO_FRAME_SIZE (&self->face_info);

  if (size % frame != 0) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("A face buffer of %" G_GSIZE_FORMAT " bytes does not hold whole frames (%"
            G_GSIZE_FORMAT " bytes each).", size, frame), (NULL));
    return -1;
  }
  return (gint) (size / frame);
}

static GstClockTime
gst_face_warp_face_frame_duration (GstFaceWarp *self)
{
  return vp_frame_duration (0, self->face_info.fps_n, self->face_info.fps_d);
}

/* Takes frame k of a face buffer as the current pose: found frames set it,
 * lost frames (GAP, found flag cleared) keep the last one. */
static void
gst_face_warp_take_frame (GstFaceWarp *self, const guint8 *payload, gboolean gap)
{
  VpFaceHeader hdr;

  if (gap || payload == NULL)
    return;
  memcpy (&hdr, payload, sizeof (hdr));
  if (!(GUINT32_FROM_LE (hdr.flags) & VP_FACE_FLAG_FOUND))
    return;
  memcpy (self->pose_points, payload + sizeof (hdr),
      sizeof (gfloat) * 2 * (gsize) self->face_info.n_points);
  self->pose_head[0] = hdr.tx;
  self->pose_head[1] = hdr.ty;
  self->pose_head[2] = hdr.scale;
  self->pose_head[3] = hdr.rotation;
  self->pose_confidence = hdr.confidence;
  self->have_pose = TRUE;
}

static GstFlowReturn
gst_face_warp_aggregate_still (GstFaceWarp *self)
{
  GstAggregator *agg = GST_AGGREGATOR (self);
  GstBuffer *buf = gst_aggregator_pad_peek_buffer (self->face_pad);
  GstClockTime pts, dur;
  GstMapInfo map;
  GstFlowReturn ret = GST_FLOW_OK;
  gboolean gap;
  gint n;

  if (buf == NULL)
    return gst_aggregator_pad_is_eos (self->face_pad) ? GST_FLOW_EOS : GST_AGGREGATOR_FLOW_NEED_DATA;
  if (self->image_mesh == NULL || self->source == NULL || self->retarget == NULL) {
    gst_buffer_unref (buf);
    if (self->refused_caps[0] == NULL && self->refused_caps[1] == NULL)   /* else said */
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("No output format was negotiated before the face data arrived."), (NULL));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  gap = GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_GAP);
  n = gst_buffer_get_size (buf) == 0 && gap ? 0 : gst_face_warp_n_frames (self, buf);
  if (n < 0) {
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  dur = gst_face_warp_face_frame_duration (self);
  pts = GST_BUFFER_PTS (buf);
  if (!GST_CLOCK_TIME_IS_VALID (pts))
    pts = GST_CLOCK_TIME_IS_VALID (self->next_pts) ? self->next_pts
        : self->face_pad->segment.start;
  gst_aggregator_selected_samples (agg, pts, GST_BUFFER_DTS (buf), GST_BUFFER_DURATION (buf),
      NULL);

  if (n == 0) {
    /* a gap (e.g. from a GAP event): the last pose for its duration */
    GstClockTime gdur = GST_BUFFER_DURATION_IS_VALID (buf) ? GST_BUFFER_DURATION (buf) : dur;
    guint frames = dur > 0 ? (guint) MAX (1, (gdur + dur / 2) / dur) : 1;

    for (guint k = 0; k < frames && ret == GST_FLOW_OK; k++)
      ret = gst_face_warp_render_still (self, pts + k * dur, MIN (dur, gdur));
    self->next_pts = pts + gdur;
  } else if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read a face buffer."), (NULL));
    ret = GST_FLOW_ERROR;
  } else {
    gsize frame = VP_FACE_INFO_FRAME_SIZE (&self->face_info);

    for (gint k = 0; k < n && ret == GST_FLOW_OK; k++) {
      GstClockTime fdur = n == 1 && GST_BUFFER_DURATION_IS_VALID (buf) ? GST_BUFFER_DURATION (buf) : dur;

      gst_face_warp_take_frame (self, map.data + k * frame, gap);
      ret = gst_face_warp_render_still (self, pts + k * dur, fdur);
    }
    self->next_pts = pts + (GST_BUFFER_DURATION_IS_VALID (buf) && n == 1
        ? GST_BUFFER_DURATION (buf) : n * dur);
    gst_buffer_unmap (buf, &map);
  }
  gst_buffer_unref (buf);
  gst_aggregator_pad_drop_buffer (self->face_pad);
  return ret;
}

/* Video mode: consumes the face frames that start before the video frame's
 * middle (running time mid); the last of them is the pose. Returns
 * GST_FLOW_OK when the pose for mid is known, NEED_DATA to wait for more
 * face data, or an error. */
static GstFlowReturn
gst_face_warp_collect_faces (GstFaceWarp *self, GstClockTime mid, gboolean timeout)
{
  GstAggregatorPad *pad = self->face_pad;

  for (;;) {
    GstBuffer *buf = gst_aggregator_pad_peek_buffer (pad);
    GstClockTime pts, dur;
    gboolean gap;
    GstMapInfo map;
    gint n;

    if (buf == NULL) {
      if (gst_aggregator_pad_is_eos (pad)) {
        /* past the end of the dub the regions rest */
        if (!GST_CLOCK_TIME_IS_VALID (self->face_end) || mid >= self->face_end)
          self->have_pose = FALSE;
        return GST_FLOW_OK;
      }
      return timeout ? GST_FLOW_OK : GST_AGGREGATOR_FLOW_NEED_DATA;
    }
    if (!self->have_face_caps) {
      gst_buffer_unref (buf);
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("Face data arrived before its format."), (NULL));
      return GST_FLOW_NOT_NEGOTIATED;
    }
    pts = GST_BUFFER_PTS (buf);
    dur = gst_face_warp_face_frame_duration (self);
    gap = GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_GAP);
    n = gst_buffer_get_size (buf) == 0 && gap ? 0 : gst_face_warp_n_frames (self, buf);
    if (n < 0) {
      gst_buffer_unref (buf);
      return GST_FLOW_ERROR;
    }
    /* untimed face frames (e.g. from a file): stamped from the frame count */
    if (!GST_CLOCK_TIME_IS_VALID (pts))
      pts = GST_CLOCK_TIME_IS_VALID (self->next_pts) ? self->next_pts : pad->segment.start;
    if (n == 0) {
      GstClockTime rt = gst_segment_to_running_time (&pad->segment, GST_FORMAT_TIME, pts);

      if (GST_CLOCK_TIME_IS_VALID (rt) && rt > mid) {
        gst_buffer_unref (buf);
        return GST_FLOW_OK;
      }
      /* a gap: keeps the pose */
      if (GST_CLOCK_TIME_IS_VALID (rt))
        self->face_end = rt + (GST_BUFFER_DURATION_IS_VALID (buf) ? GST_BUFFER_DURATION (buf) : dur);
      self->next_pts = pts + (GST_BUFFER_DURATION_IS_VALID (buf) ? GST_BUFFER_DURATION (buf) : dur);
      gst_buffer_unref (buf);
      gst_aggregator_pad_drop_buffer (pad);
      continue;
    }
    if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
      gst_buffer_unref (buf);
      GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read a face buffer."), (NULL));
      return GST_FLOW_ERROR;
    }
    for (; self->face_sub < (guint) n; self->face_sub++) {
      GstClockTime rt = gst_segment_to_running_time (&pad->segment, GST_FORMAT_TIME,
          pts + self->face_sub * dur);

      if (!GST_CLOCK_TIME_IS_VALID (rt))
        continue;       /* outside the segment */
      if (rt > mid) {
        gst_buffer_unmap (buf, &map);
        gst_buffer_unref (buf);
        return GST_FLOW_OK;
      }
      gst_face_warp_take_frame (self, map.data + self->face_sub * VP_FACE_INFO_FRAME_SIZE (&self->face_info),
          gap);
      self->face_end = rt + dur;
    }
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    gst_aggregator_pad_drop_buffer (pad);
    self->face_sub = 0;
    self->next_pts = pts + (guint64) n * dur;
  }
}

static GstFlowReturn
gst_face_warp_aggregate_video (GstFaceWarp *self, GstAggregatorPad *video, gboolean timeout)
{
  GstAggregator *agg = GST_AGGREGATOR (self);
  GstBuffer *buf = gst_aggregator_pad_peek_buffer (video);
  GstClockTime start, end, mid, pts;
  GstFlowReturn ret;

  if (buf == NULL)
    return gst_aggregator_pad_is_eos (video) ? GST_FLOW_EOS
        : timeout ? GST_FLOW_OK : GST_AGGREGATOR_FLOW_NEED_DATA;
  if (!self->have_out_info || !self->video_mode) {
    gst_buffer_unref (buf);
    if (self->refused_caps[0] == NULL && self->refused_caps[1] == NULL)   /* else said */
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("No output format was negotiated before the video arrived."), (NULL));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  pts = GST_BUFFER_PTS (buf);
  if (!GST_CLOCK_TIME_IS_VALID (pts)) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("Video frames for dubbing need timestamps."),
        (NULL));
    return GST_FLOW_ERROR;
  }
  start = gst_segment_to_running_time (&video->segment, GST_FORMAT_TIME, pts);
  if (!GST_CLOCK_TIME_IS_VALID (start)) {
    /* outside the segment */
    gst_buffer_unref (buf);
    gst_aggregator_pad_drop_buffer (video);
    return GST_FLOW_OK;
  }
  if (GST_BUFFER_DURATION_IS_VALID (buf))
    end = gst_segment_to_running_time (&video->segment, GST_FORMAT_TIME,
        pts + GST_BUFFER_DURATION (buf));
  else if (self->video_fps_n > 0 && self->video_fps_d > 0)
    end = gst_segment_to_running_time (&video->segment, GST_FORMAT_TIME,
        pts + gst_util_uint64_scale_int (GST_SECOND, self->video_fps_d, self->video_fps_n));
  else
    end = start;
  if (!GST_CLOCK_TIME_IS_VALID (end) || end < start)
    end = start;
  mid = start + (end - start) / 2;

  ret = gst_face_warp_collect_faces (self, mid, timeout);
  if (ret != GST_FLOW_OK) {
    gst_buffer_unref (buf);
    return ret;
  }
  gst_aggregator_selected_samples (agg, pts, GST_BUFFER_DTS (buf), GST_BUFFER_DURATION (buf),
      NULL);
  gst_aggregator_pad_drop_buffer (video);
  return gst_face_warp_render_video (self, buf);
}

static GstFlowReturn
gst_face_warp_aggregate (GstAggregator *agg, gboolean timeout)
{
  GstFaceWarp *self = GST_FACE_WARP (agg);
  g_autoptr (GstAggregatorPad) video = gst_face_warp_get_video_pad (self);

  if (video != NULL)
    return gst_face_warp_aggregate_video (self, video, timeout);
  return gst_face_warp_aggregate_still (self);
}
