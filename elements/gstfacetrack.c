/* voicepuppet — facetrack
 *
 * SECTION:element-facetrack
 * @title: facetrack
 *
 * Finds a face in video and tracks its landmarks (68 iBUG points, or a
 * subset: #GstFaceTrack:layout), separating the head pose from the
 * non-rigid shape (Brand 1999, §4.1). The face is found with an OpenCV
 * cascade (#GstFaceTrack:cascade; the largest face, or
 * #GstFaceTrack:face-index) and its points initialised by dlib's shape
 * predictor (#GstFaceTrack:predictor), or taken from a points file for the
 * first frame (#GstFaceTrack:init-points, for faces or creatures the
 * predictor does not know). From then on a mesh of SSD / Lucas–Kanade
 * point trackers joined by springs follows the points; spring rest lengths
 * and stiffnesses are estimated from the sequence itself and re-estimated,
 * a tracker that slips is pulled back by its neighbours, and the shape
 * predictor seeded from the tracked box keeps the points from drifting
 * (#GstFaceTrack:refine). When confidence falls, the face is searched
 * again.
 *
 * The video passes through unchanged, each frame carrying the landmarks as
 * a #GstCustomMeta "VpFaceMeta" (points in the normalised face frame and in
 * pixels, pose, confidence, box) and the face box as a
 * #GstVideoRegionOfInterestMeta of type "face", as `facedetect` does. A
 * request pad `face` emits application/x-vp-face buffers with the same
 * timestamps: flags, confidence, pose (tx, ty in pixels, scale in pixels
 * per normalised unit, rotation in radians), then the normalised points. A
 * frame without a face gives a GAP buffer with the found flag cleared,
 * never a missing one. #GstFaceTrack:draw overlays points and mesh;
 * #GstFaceTrack:message posts a "facetrack" element message per frame.
 *
 * Any frame size and the common raw formats are accepted (rows may be
 * padded); a new size mid-stream starts the search again.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 filesrc location=talk.mp4 ! decodebin ! videoconvert ! \
 *   facetrack name=t draw=true ! videoconvert ! autovideosink \
 *   t.face ! filesink location=face.f32
 * ]|
 * |[
 * gst-launch-1.0 v4l2src ! videoconvert ! facetrack layout=paper26 message=true ! fakesink
 * ]|
 */
#include "config.h"

#include "gstfacetrack.h"

#include <math.h>
#include <string.h>

#include <cairo.h>

#include "face/vp-layout.h"
#include "face/vp-shape.h"
#include "vp-common.h"
#include "vp-face-meta.h"

GST_DEBUG_CATEGORY_STATIC (gst_face_track_debug);
#define GST_CAT_DEFAULT gst_face_track_debug

#define DEFAULT_CASCADE        "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml"
#define DEFAULT_PREDICTOR      "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"
#define DEFAULT_INIT_POINTS    NULL
#define DEFAULT_LAYOUT         "ibug68"
#define DEFAULT_FACE_INDEX     -1
#define DEFAULT_MIN_FACE_SIZE  0
#define DEFAULT_MIN_CONFIDENCE 0.4
#define DEFAULT_MAX_ZOOM       VP_TRACKER_MAX_ZOOM
#define DEFAULT_REFINE         TRUE
#define DEFAULT_DRAW           FALSE
#define DEFAULT_MESSAGE        FALSE

#define LAYOUT_CUSTOM "custom"

enum {
  PROP_0,
  PROP_CASCADE,
  PROP_PREDICTOR,
  PROP_INIT_POINTS,
  PROP_LAYOUT,
  PROP_FACE_INDEX,
  PROP_MIN_FACE_SIZE,
  PROP_MIN_CONFIDENCE,
  PROP_MAX_ZOOM,
  PROP_REFINE,
  PROP_DRAW,
  PROP_MESSAGE,
};

#define VIDEO_FORMATS "{ GRAY8, RGB, BGR, RGBx, BGRx, xRGB, xBGR, RGBA, BGRA, ARGB, ABGR, " \
  "I420, YV12, NV12, NV21, Y42B, Y444, YUY2, UYVY }"

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (GST_VIDEO_CAPS_MAKE (VIDEO_FORMATS)));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (GST_VIDEO_CAPS_MAKE (VIDEO_FORMATS)));
static GstStaticPadTemplate face_template = GST_STATIC_PAD_TEMPLATE ("face",
    GST_PAD_SRC, GST_PAD_REQUEST, GST_STATIC_CAPS (VP_FACE_CAPS_ANY));

#define gst_face_track_parent_class parent_class
G_DEFINE_TYPE (GstFaceTrack, gst_face_track, GST_TYPE_ELEMENT);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE (facetrack, "facetrack", GST_RANK_NONE,
    GST_TYPE_FACE_TRACK,
    GST_DEBUG_CATEGORY_INIT (gst_face_track_debug, "facetrack", 0, "facial landmark tracking");
    vp_face_meta_register ());

/* ---- shape predictor models shared by every facetrack of the process ------ */

/* Loading dlib's 68-point model takes about a second and ~95 MB, and a
 * loaded model is immutable: the elements of a process share one per file.
 * An entry lives while some element (between READY and NULL) uses it. */
typedef struct {
  VpCvShapeModel *model;
  guint           users;
} SharedModel;

static GMutex shared_models_lock;
static GHashTable *shared_models;   /* path → SharedModel, under shared_models_lock */

static void
shared_model_free (gpointer p)
{
  SharedModel *e = p;

  vp_cv_shape_model_unref (e->model);
  g_free (e);
}

/* The model of path, loaded unless an element already has it; a reference,
 * to give back with shared_model_release(). */
static VpCvShapeModel *
shared_model_acquire (const gchar *path, GError **error)
{
  SharedModel *e;
  VpCvShapeModel *model = NULL;

  g_mutex_lock (&shared_models_lock);
  if (shared_models == NULL)
    shared_models = g_hash_table_new_full (g_str_hash, g_str_equal, g_free, shared_model_free);
  e = g_hash_table_lookup (shared_models, path);
  if (e == NULL && (model = vp_cv_shape_model_load (path, error)) != NULL) {
    e = g_new0 (SharedModel, 1);
    e->model = model;
    g_hash_table_insert (shared_models, g_strdup (path), e);
  }
  if (e != NULL) {
    e->users++;
    model = vp_cv_shape_model_ref (e->model);
  }
  if (g_hash_table_size (shared_models) == 0)
    g_clear_pointer (&shared_models, g_hash_table_unref);
  g_mutex_unlock (&shared_models_lock);
  return model;
}

static void
shared_model_release (VpCvShapeModel *model)
{
  SharedModel *e;

  if (model == NULL)
    return;
  g_mutex_lock (&shared_models_lock);
  e = shared_models ? g_hash_table_lookup (shared_models, vp_cv_shape_model_path (model)) : NULL;
  if (e != NULL && e->model == model && --e->users == 0)
    g_hash_table_remove (shared_models, vp_cv_shape_model_path (model));
  if (shared_models != NULL && g_hash_table_size (shared_models) == 0)
    g_clear_pointer (&shared_models, g_hash_table_unref);
  g_mutex_unlock (&shared_models_lock);
  vp_cv_shape_model_unref (model);
}

static void gst_face_track_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec);
static void gst_face_track_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec);
static void gst_face_track_finalize (GObject *object);
static GstStateChangeReturn gst_face_track_change_state (GstElement *element,
    GstStateChange transition);
static GstPad *gst_face_track_request_new_pad (GstElement *element, GstPadTemplate *templ,
    const gchar *name, const GstCaps *caps);
static void gst_face_track_release_pad (GstElement *element, GstPad *pad);
static GstFlowReturn gst_face_track_chain (GstPad *pad, GstObject *parent, GstBuffer *buf);
static gboolean gst_face_track_sink_event (GstPad *pad, GstObject *parent, GstEvent *event);
static gboolean gst_face_track_face_query (GstPad *pad, GstObject *parent, GstQuery *query);
static GstIterator *gst_face_track_iterate_internal_links (GstPad *pad, GstObject *parent);

static void
gst_face_track_class_init (GstFaceTrackClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_face_track_set_property;
  gobject_class->get_property = gst_face_track_get_property;
  gobject_class->finalize = gst_face_track_finalize;

  g_object_class_install_property (gobject_class, PROP_CASCADE,
      g_param_spec_string ("cascade", "Cascade",
          "OpenCV face detection cascade (Haar or LBP; Debian package opencv-data); "
          "empty: no detection (then init-points are needed)",
          DEFAULT_CASCADE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PREDICTOR,
      g_param_spec_string ("predictor", "Shape predictor",
          "dlib 68-point shape predictor (Debian package libdlib-data; loaded once per process "
          "for all facetrack elements naming the same file); "
          "empty: none (then init-points are needed)",
          DEFAULT_PREDICTOR,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_INIT_POINTS,
      g_param_spec_string ("init-points", "Initial points",
          "Text file with the first frame's points, one \"x y\" pair (pixels) per line: all 68 "
          "iBUG points, the layout's points, or any points with layout=custom",
          DEFAULT_INIT_POINTS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LAYOUT,
      g_param_spec_string ("layout", "Layout",
          "Points to output: ibug68, jaw, brows, nose, eyes, mouth, upper, lower, paper26, or "
          "custom (the init-points file's own points)",
          DEFAULT_LAYOUT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_FACE_INDEX,
      g_param_spec_int ("face-index", "Face index",
          "Which face to track: -1 the largest, k >= 0 the k-th from the left",
          -1, G_MAXINT, DEFAULT_FACE_INDEX,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MIN_FACE_SIZE,
      g_param_spec_int ("min-face-size", "Minimum face size",
          "Smallest face to detect, in pixels (0: 1/12 of the shorter frame side)",
          0, G_MAXINT, DEFAULT_MIN_FACE_SIZE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MIN_CONFIDENCE,
      g_param_spec_double ("min-confidence", "Minimum confidence",
          "Search for the face again when the tracking confidence falls below this",
          0.0, 1.0, DEFAULT_MIN_CONFIDENCE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MAX_ZOOM,
      g_param_spec_uint ("max-zoom", "Maximum zoom",
          "Track a face with fewer than about 40 pixels between the outer eye corners on the frame enlarged "
          "up to this many times (the lips follow much better; 1: never enlarge)",
          1, VP_TRACKER_MAX_ZOOM, DEFAULT_MAX_ZOOM,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_REFINE,
      g_param_spec_boolean ("refine", "Refine",
          "Combine the shape predictor with the point trackers (every fourth frame; "
          "keeps the points from drifting; off: trackers and springs only)",
          DEFAULT_REFINE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_DRAW,
      g_param_spec_boolean ("draw", "Draw",
          "Draw the points, the spring mesh and the face box on the video "
          "(RGBx, BGRx, RGBA, BGRA, GRAY8 and planar YUV)",
          DEFAULT_DRAW,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MESSAGE,
      g_param_spec_boolean ("message", "Message",
          "Post a \"facetrack\" element message for every frame",
          DEFAULT_MESSAGE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_add_static_pad_template (element_class, &face_template);
  gst_element_class_set_static_metadata (element_class,
      "Facial landmark tracker", "Filter/Analyzer/Video",
      "Tracks facial landmarks (detection, shape prediction, spring-mesh point trackers) and "
      "separates the head pose; landmarks as metadata and on a face pad",
      "voicepuppet developers");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_face_track_change_state);
  element_class->request_new_pad = GST_DEBUG_FUNCPTR (gst_face_track_request_new_pad);
  element_class->release_pad = GST_DEBUG_FUNCPTR (gst_face_track_release_pad);
}

static void
gst_face_track_init (GstFaceTrack *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_face_track_chain));
  gst_pad_set_event_function (self->sinkpad, GST_DEBUG_FUNCPTR (gst_face_track_sink_event));
  gst_pad_set_iterate_internal_links_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_face_track_iterate_internal_links));
  GST_PAD_SET_PROXY_CAPS (self->sinkpad);
  GST_PAD_SET_PROXY_ALLOCATION (self->sinkpad);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_iterate_internal_links_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_face_track_iterate_internal_links));
  GST_PAD_SET_PROXY_CAPS (self->srcpad);
  GST_PAD_SET_PROXY_ALLOCATION (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->cascade = g_strdup (DEFAULT_CASCADE);
  self->predictor = g_strdup (DEFAULT_PREDICTOR);
  self->init_points = g_strdup (DEFAULT_INIT_POINTS);
  self->layout = g_strdup (DEFAULT_LAYOUT);
  self->face_index = DEFAULT_FACE_INDEX;
  self->min_face_size = DEFAULT_MIN_FACE_SIZE;
  self->max_zoom = DEFAULT_MAX_ZOOM;
  self->min_confidence = DEFAULT_MIN_CONFIDENCE;
  self->refine = DEFAULT_REFINE;
  self->draw = DEFAULT_DRAW;
  self->post_messages = DEFAULT_MESSAGE;
  gst_video_info_init (&self->vinfo);
  vp_face_info_init (&self->face_info);
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
  self->combiner = gst_flow_combiner_new ();
  gst_flow_combiner_add_pad (self->combiner, self->srcpad);
}

static void
gst_face_track_finalize (GObject *object)
{
  GstFaceTrack *self = GST_FACE_TRACK (object);

  g_free (self->cascade);
  g_free (self->predictor);
  g_free (self->init_points);
  g_free (self->layout);
  g_free (self->layout_name);
  g_free (self->init_xy);
  vp_caps_refused_clear (&self->refused_caps);
  g_free (self->stream_id);
  g_free (self->points_f);
  g_free (self->image_f);
  g_free (self->face_payload);
  vp_face_info_clear (&self->face_info);
  vp_tracker_free (self->tracker);
  shared_model_release (self->shape_model);
  gst_flow_combiner_free (self->combiner);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_face_track_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstFaceTrack *self = GST_FACE_TRACK (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_CASCADE:
      g_free (self->cascade);
      self->cascade = g_value_dup_string (value);
      break;
    case PROP_PREDICTOR:
      g_free (self->predictor);
      self->predictor = g_value_dup_string (value);
      break;
    case PROP_INIT_POINTS:
      g_free (self->init_points);
      self->init_points = g_value_dup_string (value);
      break;
    case PROP_LAYOUT:
      g_free (self->layout);
      self->layout = g_value_dup_string (value);
      break;
    case PROP_FACE_INDEX:
      self->face_index = g_value_get_int (value);
      break;
    case PROP_MIN_FACE_SIZE:
      self->min_face_size = g_value_get_int (value);
      break;
    case PROP_MIN_CONFIDENCE:
      self->min_confidence = g_value_get_double (value);
      break;
    case PROP_MAX_ZOOM:
      self->max_zoom = g_value_get_uint (value);
      break;
    case PROP_REFINE:
      self->refine = g_value_get_boolean (value);
      break;
    case PROP_DRAW:
      self->draw = g_value_get_boolean (value);
      break;
    case PROP_MESSAGE:
      self->post_messages = g_value_get_boolean (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_face_track_get_property (GObject *object, guint prop_id, GValue *value, GParamSpec *pspec)
{
  GstFaceTrack *self = GST_FACE_TRACK (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_CASCADE:
      g_value_set_string (value, self->cascade);
      break;
    case PROP_PREDICTOR:
      g_value_set_string (value, self->predictor);
      break;
    case PROP_INIT_POINTS:
      g_value_set_string (value, self->init_points);
      break;
    case PROP_LAYOUT:
      g_value_set_string (value, self->layout);
      break;
    case PROP_FACE_INDEX:
      g_value_set_int (value, self->face_index);
      break;
    case PROP_MIN_FACE_SIZE:
      g_value_set_int (value, self->min_face_size);
      break;
    case PROP_MIN_CONFIDENCE:
      g_value_set_double (value, self->min_confidence);
      break;
    case PROP_MAX_ZOOM:
      g_value_set_uint (value, self->max_zoom);
      break;
    case PROP_REFINE:
      g_value_set_boolean (value, self->refine);
      break;
    case PROP_DRAW:
      g_value_set_boolean (value, self->draw);
      break;
    case PROP_MESSAGE:
      g_value_set_boolean (value, self->post_messages);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* ---- state ---------------------------------------------------------------- */

static gboolean
file_missing (const gchar *path)
{
  return path != NULL && *path != '\0' && !g_file_test (path, G_FILE_TEST_IS_REGULAR);
}

/* Loads the models and builds the tracker from the properties. */
static gboolean
gst_face_track_open (GstFaceTrack *self)
{
  g_autofree gchar *cascade = NULL, *predictor = NULL, *init_path = NULL, *layout = NULL;
  g_autofree double *init = NULL;
  g_autoptr (GError) error = NULL;
  VpTrackerConfig cfg;
  guint ids[VP_IBUG68_N_POINTS], n_ids = 0, n_init = 0;
  gboolean custom;

  GST_OBJECT_LOCK (self);
  cascade = g_strdup (self->cascade);
  predictor = g_strdup (self->predictor);
  init_path = g_strdup (self->init_points);
  layout = g_strdup (self->layout ? self->layout : DEFAULT_LAYOUT);
  vp_tracker_config_init (&cfg);
  cfg.face_index = self->face_index;
  cfg.min_face_size = self->min_face_size;
  cfg.min_confidence = self->min_confidence;
  cfg.max_zoom = self->max_zoom;
  cfg.use_predictor = self->refine;
  GST_OBJECT_UNLOCK (self);

  custom = strcmp (layout, LAYOUT_CUSTOM) == 0;
  if (!custom && (n_ids = vp_layout_subset (layout, ids)) == 0) {
    g_autofree gchar *known = g_strjoinv (", ", (gchar **) vp_layout_subset_names ());

    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("There is no landmark layout called “%s”; known layouts are %s, and custom.", layout,
            known), (NULL));
    return FALSE;
  }
  if (init_path != NULL && *init_path != '\0') {
    init = vp_shape_load_points (init_path, &n_init, &error);
    if (init == NULL) {
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
          ("Could not read the initial points file “%s”: %s", init_path, error->message),
          ("%s", error->message));
      return FALSE;
    }
  }
  if (custom && init == NULL) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("The custom layout tracks the points of an init-points file, but none was given."),
        (NULL));
    return FALSE;
  }
  if (file_missing (cascade)) {
    GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
        ("The face detection cascade “%s” does not exist; install opencv-data or set the "
            "cascade property.", cascade), (NULL));
    return FALSE;
  }
  if (!custom && file_missing (predictor)) {
    GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
        ("The shape predictor “%s” does not exist; install libdlib-data, or set predictor=\"\" "
            "and give init-points.", predictor), (NULL));
    return FALSE;
  }
  cfg.cascade = cascade && *cascade ? cascade : NULL;
  cfg.predictor = predictor && *predictor ? predictor : NULL;
  g_clear_pointer (&self->shape_model, shared_model_release);
  if (!custom && cfg.predictor != NULL) {
    self->shape_model = shared_model_acquire (cfg.predictor, &error);
    if (self->shape_model == NULL) {
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
          ("Could not set up face tracking: %s.", error->message), (NULL));
      return FALSE;
    }
    cfg.shape_model = self->shape_model;
  }
  cfg.init_points = init;
  cfg.n_init_points = n_init;
  cfg.custom_points = custom;
  cfg.ids = custom ? NULL : ids;
  cfg.n_ids = n_ids;
  self->tracker = vp_tracker_new (&cfg, &error);
  if (self->tracker == NULL) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
        ("Could not set up face tracking: %s.", error->message), (NULL));
    g_clear_pointer (&self->shape_model, shared_model_release);
    return FALSE;
  }
  g_free (self->layout_name);
  self->layout_name = g_strdup (layout);
  g_free (self->init_xy);
  self->init_xy = g_steal_pointer (&init);
  self->n_init = n_init;
  g_free (self->points_f);
  g_free (self->image_f);
  g_free (self->face_payload);
  self->points_f = g_new0 (gfloat, 2 * vp_tracker_n_points (self->tracker));
  self->image_f = g_new0 (gfloat, 2 * vp_tracker_n_points (self->tracker));
  self->face_payload = NULL;
  GST_DEBUG_OBJECT (self, "tracking %u points, layout %s", vp_tracker_n_points (self->tracker),
      layout);
  return TRUE;
}

static void
gst_face_track_reset_stream (GstFaceTrack *self)
{
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
  self->negotiated = FALSE;
  self->frame_index = 0;
  self->warned_draw = FALSE;
  self->warned_track = FALSE;
  self->warned_rate = FALSE;
  self->init_checked = FALSE;
  vp_caps_refused_clear (&self->refused_caps);
  self->face_need_start = self->face_need_caps = self->face_need_segment = TRUE;
  gst_flow_combiner_reset (self->combiner);
  if (self->tracker)
    vp_tracker_reset (self->tracker);
}

static GstStateChangeReturn
gst_face_track_change_state (GstElement *element, GstStateChange transition)
{
  GstFaceTrack *self = GST_FACE_TRACK (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_NULL_TO_READY:
      if (!gst_face_track_open (self))
        return GST_STATE_CHANGE_FAILURE;
      break;
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      gst_face_track_reset_stream (self);
      break;
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);

  switch (transition) {
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      gst_face_track_reset_stream (self);
      break;
    case GST_STATE_CHANGE_READY_TO_NULL:
      g_clear_pointer (&self->tracker, vp_tracker_free);
      g_clear_pointer (&self->shape_model, shared_model_release);
      break;
    default:
      break;
  }
  return ret;
}

/* ---- pads ----------------------------------------------------------------- */

static GstIterator *
gst_face_track_iterate_internal_links (GstPad *pad, GstObject *parent)
{
  GstFaceTrack *self = GST_FACE_TRACK (parent);
  GstPad *other = NULL;
  GstIterator *it;
  GValue v = G_VALUE_INIT;

  /* video passes sink ↔ src; the face pad looks upstream through sink */
  if (pad == self->sinkpad)
    other = self->srcpad;
  else
    other = self->sinkpad;
  g_value_init (&v, GST_TYPE_PAD);
  g_value_set_object (&v, other);
  it = gst_iterator_new_single (GST_TYPE_PAD, &v);
  g_value_unset (&v);
  return it;
}

static GstPad *
gst_face_track_request_new_pad (GstElement *element, GstPadTemplate *templ, const gchar *name,
    const GstCaps *caps)
{
  GstFaceTrack *self = GST_FACE_TRACK (element);
  GstPad *pad;

  if (name != NULL && strcmp (name, "face") != 0) {
    GST_WARNING_OBJECT (self, "the request pad is called \"face\", not \"%s\"", name);
    return NULL;
  }
  /* the stream lock keeps the streaming thread out while the pad appears */
  GST_PAD_STREAM_LOCK (self->sinkpad);
  GST_OBJECT_LOCK (self);
  if (self->facepad != NULL) {
    GST_OBJECT_UNLOCK (self);
    GST_PAD_STREAM_UNLOCK (self->sinkpad);
    GST_WARNING_OBJECT (self, "there is only one face pad");
    return NULL;
  }
  pad = gst_pad_new_from_template (templ, "face");
  gst_pad_set_query_function (pad, GST_DEBUG_FUNCPTR (gst_face_track_face_query));
  gst_pad_set_iterate_internal_links_function (pad,
      GST_DEBUG_FUNCPTR (gst_face_track_iterate_internal_links));
  gst_pad_use_fixed_caps (pad);
  self->facepad = pad;
  GST_OBJECT_UNLOCK (self);
  self->face_need_start = self->face_need_caps = self->face_need_segment = TRUE;
  gst_flow_combiner_add_pad (self->combiner, pad);
  GST_PAD_STREAM_UNLOCK (self->sinkpad);

  if (GST_STATE (element) >= GST_STATE_PAUSED || GST_STATE_PENDING (element) >= GST_STATE_PAUSED)
    gst_pad_set_active (pad, TRUE);
  gst_element_add_pad (element, pad);
  return pad;
}

static void
gst_face_track_release_pad (GstElement *element, GstPad *pad)
{
  GstFaceTrack *self = GST_FACE_TRACK (element);

  GST_PAD_STREAM_LOCK (self->sinkpad);
  GST_OBJECT_LOCK (self);
  if (pad != self->facepad) {
    GST_OBJECT_UNLOCK (self);
    GST_PAD_STREAM_UNLOCK (self->sinkpad);
    return;
  }
  self->facepad = NULL;
  GST_OBJECT_UNLOCK (self);
  gst_flow_combiner_remove_pad (self->combiner, pad);
  GST_PAD_STREAM_UNLOCK (self->sinkpad);
  gst_pad_set_active (pad, FALSE);
  gst_element_remove_pad (element, pad);
}

/* The face pad, with a reference, or NULL. */
static GstPad *
gst_face_track_get_face_pad (GstFaceTrack *self)
{
  GstPad *pad;

  GST_OBJECT_LOCK (self);
  pad = self->facepad ? gst_object_ref (self->facepad) : NULL;
  GST_OBJECT_UNLOCK (self);
  return pad;
}

static GstCaps *
gst_face_track_face_caps (GstFaceTrack *self)
{
  return vp_face_info_to_caps (&self->face_info);
}

/* The face pad's stream-start, caps and segment, each once, before data. */
static void
gst_face_track_face_prepare (GstFaceTrack *self, GstPad *pad)
{
  if (self->face_need_start) {
    g_autofree gchar *id = gst_pad_create_stream_id (pad, GST_ELEMENT (self), "face");

    gst_pad_push_event (pad, gst_event_new_stream_start (id));
    self->face_need_start = FALSE;
  }
  if (self->face_need_caps && self->negotiated) {
    GstCaps *caps = gst_face_track_face_caps (self);

    gst_pad_push_event (pad, gst_event_new_caps (caps));
    gst_caps_unref (caps);
    self->face_need_caps = FALSE;
  }
  if (self->face_need_segment && self->negotiated) {
    gst_pad_push_event (pad, gst_event_new_segment (&self->segment));
    self->face_need_segment = FALSE;
  }
}

static gboolean
gst_face_track_face_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_CAPS:{
      GstCaps *filter, *caps, *result;

      gst_query_parse_caps (query, &filter);
      caps = gst_pad_get_current_caps (pad);
      if (caps == NULL)
        caps = gst_pad_get_pad_template_caps (pad);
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

/* ---- caps ----------------------------------------------------------------- */

static gboolean
gst_face_track_set_caps (GstFaceTrack *self, GstCaps *caps)
{
  GstVideoInfo info;

  if (!gst_video_info_from_caps (&info, caps)) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, ("The input is not usable raw video."),
        ("caps %" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (self->tracker == NULL)
    return FALSE;
  if (self->init_xy != NULL && !self->init_checked) {
    /* the first frame's points, against the first frame's size (a later size
     * change does not matter: they are used once) */
    g_autoptr (GError) error = NULL;

    if (!vp_shape_points_fit_frame (self->init_xy, self->n_init, GST_VIDEO_INFO_WIDTH (&info),
            GST_VIDEO_INFO_HEIGHT (&info), &error)) {
      g_autofree gchar *path = NULL;

      g_object_get (self, "init-points", &path, NULL);
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
          ("The init-points of “%s” do not fit this video: %s",
              path, error->message), (NULL));
      return FALSE;
    }
    self->init_checked = TRUE;
  }
  if ((GST_VIDEO_INFO_FPS_N (&info) != 0 && (gst_util_fraction_compare (GST_VIDEO_INFO_FPS_N
                  (&info), GST_VIDEO_INFO_FPS_D (&info), 1000, 1) > 0
              || gst_util_fraction_compare (GST_VIDEO_INFO_FPS_N (&info),
                  GST_VIDEO_INFO_FPS_D (&info), 1, 1) < 0)) && !self->warned_rate) {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("The video's frame rate %d/%d is outside the face stream's 1 to 1000 frames per second: "
            "the face stream says 30/1, and its buffers keep the video's timestamps.",
            GST_VIDEO_INFO_FPS_N (&info), GST_VIDEO_INFO_FPS_D (&info)), (NULL));
    self->warned_rate = TRUE;
  }
  self->vinfo = info;
  vp_face_info_clear (&self->face_info);
  self->face_info.n_points = (gint) vp_tracker_n_points (self->tracker);
  self->face_info.layout = g_strdup (self->layout_name);
  if (GST_VIDEO_INFO_FPS_N (&info) > 0 && GST_VIDEO_INFO_FPS_D (&info) > 0
      && gst_util_fraction_compare (GST_VIDEO_INFO_FPS_N (&info), GST_VIDEO_INFO_FPS_D (&info),
          1000, 1) <= 0
      && gst_util_fraction_compare (GST_VIDEO_INFO_FPS_N (&info), GST_VIDEO_INFO_FPS_D (&info),
          1, 1) >= 0) {
    self->face_info.fps_n = GST_VIDEO_INFO_FPS_N (&info);
    self->face_info.fps_d = GST_VIDEO_INFO_FPS_D (&info);
  } else {
    /* variable-rate video: the face stream still needs a nominal rate */
    GST_INFO_OBJECT (self, "video frame rate %d/%d: face stream says 30/1",
        GST_VIDEO_INFO_FPS_N (&info), GST_VIDEO_INFO_FPS_D (&info));
    self->face_info.fps_n = 30;
    self->face_info.fps_d = 1;
  }
  self->negotiated = TRUE;
  self->face_need_caps = TRUE;
  GST_DEBUG_OBJECT (self, "video %" GST_PTR_FORMAT, caps);
  return gst_pad_push_event (self->srcpad, gst_event_new_caps (caps));
}

/* ---- drawing --------------------------------------------------------------- */

/* A Cairo surface over the frame's pixels where Cairo can draw: 4-byte
 * formats with the padding or alpha last (colours swapped for RGB order),
 * and the luma plane of grey and YUV formats (white). NULL otherwise. */
static cairo_surface_t *
gst_face_track_surface (GstFaceTrack *self, GstVideoFrame *frame, gboolean *swap, gboolean *luma)
{
  GstVideoFormat fmt = GST_VIDEO_FRAME_FORMAT (frame);
  gint w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);
  gint stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  guint8 *data = GST_VIDEO_FRAME_PLANE_DATA (frame, 0);
  cairo_format_t cf;

  *swap = *luma = FALSE;
  switch (fmt) {
    case GST_VIDEO_FORMAT_BGRx:
    case GST_VIDEO_FORMAT_BGRA:
      cf = fmt == GST_VIDEO_FORMAT_BGRA ? CAIRO_FORMAT_ARGB32 : CAIRO_FORMAT_RGB24;
      break;
    case GST_VIDEO_FORMAT_RGBx:
    case GST_VIDEO_FORMAT_RGBA:
      cf = fmt == GST_VIDEO_FORMAT_RGBA ? CAIRO_FORMAT_ARGB32 : CAIRO_FORMAT_RGB24;
      *swap = TRUE;
      break;
    case GST_VIDEO_FORMAT_GRAY8:
    case GST_VIDEO_FORMAT_I420:
    case GST_VIDEO_FORMAT_YV12:
    case GST_VIDEO_FORMAT_NV12:
    case GST_VIDEO_FORMAT_NV21:
    case GST_VIDEO_FORMAT_Y42B:
    case GST_VIDEO_FORMAT_Y444:
      cf = CAIRO_FORMAT_A8;
      *luma = TRUE;
      break;
    default:
      cf = CAIRO_FORMAT_INVALID;
      break;
  }
  if (G_BYTE_ORDER != G_LITTLE_ENDIAN && !*luma)
    cf = CAIRO_FORMAT_INVALID;
  if (cf == CAIRO_FORMAT_INVALID || stride % 4 != 0
      || stride < cairo_format_stride_for_width (cf, w)) {
    if (!self->warned_draw) {
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("Cannot draw on %s video; convert it to BGRx, RGBx, GRAY8 or I420 to see the "
              "landmarks.", gst_video_format_to_string (fmt)), (NULL));
      self->warned_draw = TRUE;
    }
    return NULL;
  }
  return cairo_image_surface_create_for_data (data, cf, w, h, stride);
}

static void
gst_face_track_draw (GstFaceTrack *self, GstVideoFrame *frame, const VpTrackResult *res)
{
  gboolean swap, luma;
  cairo_surface_t *surface = gst_face_track_surface (self, frame, &swap, &luma);
  const double *all = vp_tracker_all_points (self->tracker);
  guint n_all = vp_tracker_n_all_points (self->tracker), n_mesh;
  const guint *mesh;
  double r, lw;
  cairo_t *cr;

  if (surface == NULL)
    return;
  cr = cairo_create (surface);
  r = CLAMP (res->pose.scale / 40.0, 1.2, 4.0);
  lw = MAX (r / 3.0, 0.6);
  cairo_set_line_width (cr, lw);
  /* the spring mesh (grey / dim), the points (green / white), the box */
  if (luma)
    cairo_set_source_rgba (cr, 0, 0, 0, 0.6);
  else
    cairo_set_source_rgb (cr, 0.55, 0.55, 0.55);
  n_mesh = vp_tracker_mesh (self->tracker, &mesh);
  for (guint e = 0; e < n_mesh; e++) {
    cairo_move_to (cr, all[2 * mesh[2 * e]], all[2 * mesh[2 * e] + 1]);
    cairo_line_to (cr, all[2 * mesh[2 * e + 1]], all[2 * mesh[2 * e + 1] + 1]);
  }
  cairo_stroke (cr);
  if (luma)
    cairo_set_source_rgba (cr, 0, 0, 0, 1);
  else if (swap)
    cairo_set_source_rgb (cr, 0.2, 1.0, 0.1);   /* (b, g, r) as Cairo sees them */
  else
    cairo_set_source_rgb (cr, 0.1, 1.0, 0.2);
  for (guint i = 0; i < n_all; i++) {
    cairo_new_sub_path (cr);
    cairo_arc (cr, all[2 * i], all[2 * i + 1], r, 0, 2 * G_PI);
  }
  cairo_fill (cr);
  if (!luma)
    cairo_set_source_rgb (cr, swap ? 0.1 : 1.0, 0.8, swap ? 1.0 : 0.1);
  cairo_rectangle (cr, res->box.x + 0.5 * lw, res->box.y + 0.5 * lw, res->box.width,
      res->box.height);
  cairo_stroke (cr);
  cairo_destroy (cr);
  cairo_surface_flush (surface);
  cairo_surface_destroy (surface);
}

/* ---- data flow ----------------------------------------------------------- */

static gboolean
gst_face_track_view (const GstVideoFrame *frame, VpCvView *view)
{
  view->data = GST_VIDEO_FRAME_PLANE_DATA (frame, 0);
  view->stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  view->width = GST_VIDEO_FRAME_WIDTH (frame);
  view->height = GST_VIDEO_FRAME_HEIGHT (frame);
  switch (GST_VIDEO_FRAME_FORMAT (frame)) {
    case GST_VIDEO_FORMAT_RGB:
      view->pixels = VP_CV_PIXELS_RGB;
      break;
    case GST_VIDEO_FORMAT_BGR:
      view->pixels = VP_CV_PIXELS_BGR;
      break;
    case GST_VIDEO_FORMAT_RGBx:
    case GST_VIDEO_FORMAT_RGBA:
      view->pixels = VP_CV_PIXELS_RGBX;
      break;
    case GST_VIDEO_FORMAT_BGRx:
    case GST_VIDEO_FORMAT_BGRA:
      view->pixels = VP_CV_PIXELS_BGRX;
      break;
    case GST_VIDEO_FORMAT_xRGB:
    case GST_VIDEO_FORMAT_ARGB:
      view->pixels = VP_CV_PIXELS_XRGB;
      break;
    case GST_VIDEO_FORMAT_xBGR:
    case GST_VIDEO_FORMAT_ABGR:
      view->pixels = VP_CV_PIXELS_XBGR;
      break;
    case GST_VIDEO_FORMAT_YUY2:
      view->pixels = VP_CV_PIXELS_YUY2;
      break;
    case GST_VIDEO_FORMAT_UYVY:
      view->pixels = VP_CV_PIXELS_UYVY;
      break;
    case GST_VIDEO_FORMAT_GRAY8:
    case GST_VIDEO_FORMAT_I420:
    case GST_VIDEO_FORMAT_YV12:
    case GST_VIDEO_FORMAT_NV12:
    case GST_VIDEO_FORMAT_NV21:
    case GST_VIDEO_FORMAT_Y42B:
    case GST_VIDEO_FORMAT_Y444:
      /* the luma plane is the grey image */
      view->pixels = VP_CV_PIXELS_GRAY8;
      break;
    default:
      return FALSE;
  }
  return TRUE;
}

/* The header of a face frame (flags, confidence, pose). */
static void
gst_face_track_header (const VpTrackResult *res, VpFaceHeader *h)
{
  gboolean found = (res->flags & VP_TRACK_FOUND) != 0;

  h->flags = found ? (VP_FACE_FLAG_FOUND | VP_FACE_FLAG_TRACKED) : 0;
  h->confidence = (gfloat) res->confidence;
  h->tx = (gfloat) res->pose.tx;
  h->ty = (gfloat) res->pose.ty;
  h->scale = (gfloat) res->pose.scale;
  h->rotation = (gfloat) res->pose.rotation;
}

static GstBuffer *
gst_face_track_face_buffer (GstFaceTrack *self, const VpTrackResult *res, GstBuffer *video)
{
  gsize size = VP_FACE_INFO_FRAME_SIZE (&self->face_info);
  GstBuffer *out = gst_buffer_new_allocate (NULL, size, NULL);
  GstMapInfo map;
  VpFaceHeader h;

  gst_face_track_header (res, &h);
  if (gst_buffer_map (out, &map, GST_MAP_WRITE)) {
    guint8 *p = map.data;

    GST_WRITE_UINT32_LE (p, h.flags);
    GST_WRITE_FLOAT_LE (p + 4, h.confidence);
    GST_WRITE_FLOAT_LE (p + 8, h.tx);
    GST_WRITE_FLOAT_LE (p + 12, h.ty);
    GST_WRITE_FLOAT_LE (p + 16, h.scale);
    GST_WRITE_FLOAT_LE (p + 20, h.rotation);
    for (guint i = 0; i < 2 * res->n_points; i++)
      GST_WRITE_FLOAT_LE (p + sizeof (VpFaceHeader) + 4 * i, self->points_f[i]);
    gst_buffer_unmap (out, &map);
  }
  GST_BUFFER_PTS (out) = GST_BUFFER_PTS (video);
  GST_BUFFER_DTS (out) = GST_BUFFER_DTS (video);
  GST_BUFFER_DURATION (out) = GST_BUFFER_DURATION (video);
  GST_BUFFER_OFFSET (out) = self->frame_index;
  GST_BUFFER_OFFSET_END (out) = self->frame_index + 1;
  if (!(res->flags & VP_TRACK_FOUND))
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_GAP);
  if (GST_BUFFER_FLAG_IS_SET (video, GST_BUFFER_FLAG_DISCONT))
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
  return out;
}

static void
gst_face_track_attach_meta (GstFaceTrack *self, GstBuffer *buf, const VpTrackResult *res)
{
  VpFaceMetaInfo info;

  memset (&info, 0, sizeof (info));
  info.n_points = (gint) res->n_points;
  info.layout = self->layout_name;
  gst_face_track_header (res, &info.header);
  info.points = self->points_f;
  info.image_points = self->image_f;
  if (res->flags & VP_TRACK_FOUND) {
    info.box_x = res->box.x;
    info.box_y = res->box.y;
    info.box_w = res->box.width;
    info.box_h = res->box.height;
    gst_buffer_add_video_region_of_interest_meta (buf, "face", (guint) MAX (res->box.x, 0),
        (guint) MAX (res->box.y, 0), (guint) MAX (res->box.width, 0),
        (guint) MAX (res->box.height, 0));
  }
  vp_face_meta_set (buf, &info);
}

static void
gst_face_track_post (GstFaceTrack *self, GstBuffer *buf, const VpTrackResult *res)
{
  GstClockTime ts = GST_BUFFER_PTS (buf), dur = GST_BUFFER_DURATION (buf);
  GstStructure *s;

  s = gst_structure_new ("facetrack",
      "timestamp", G_TYPE_UINT64, ts,
      "stream-time", G_TYPE_UINT64,
      gst_segment_to_stream_time (&self->segment, GST_FORMAT_TIME, ts),
      "running-time", G_TYPE_UINT64,
      gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME, ts),
      "duration", G_TYPE_UINT64, dur,
      "found", G_TYPE_BOOLEAN, (res->flags & VP_TRACK_FOUND) != 0,
      "detected", G_TYPE_BOOLEAN, (res->flags & VP_TRACK_DETECTED) != 0,
      "confidence", G_TYPE_DOUBLE, res->confidence,
      "tx", G_TYPE_DOUBLE, res->pose.tx,
      "ty", G_TYPE_DOUBLE, res->pose.ty,
      "scale", G_TYPE_DOUBLE, res->pose.scale,
      "rotation", G_TYPE_DOUBLE, res->pose.rotation,
      "x", G_TYPE_INT, res->box.x, "y", G_TYPE_INT, res->box.y,
      "width", G_TYPE_INT, res->box.width, "height", G_TYPE_INT, res->box.height, NULL);
  if (res->n_faces >= 0)
    gst_structure_set (s, "faces", G_TYPE_INT, res->n_faces, NULL);
  if (res->flags & VP_TRACK_FOUND)
    gst_structure_set (s, "zoom", G_TYPE_INT, vp_tracker_zoom (self->tracker), NULL);
  gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self), s));
}

static GstFlowReturn
gst_face_track_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstFaceTrack *self = GST_FACE_TRACK (parent);
  g_autoptr (GError) error = NULL;
  GstVideoFrame frame;
  VpTrackResult res;
  VpCvView view;
  GstPad *facepad;
  GstFlowReturn ret, face_ret = GST_FLOW_OK;
  gboolean draw, post;

  if (!self->negotiated || self->tracker == NULL) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("No video format was negotiated before data arrived."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  GST_OBJECT_LOCK (self);
  draw = self->draw;
  post = self->post_messages;
  GST_OBJECT_UNLOCK (self);

  /* writable: metadata always, pixels when drawing */
  buf = gst_buffer_make_writable (buf);
  if (!gst_video_frame_map (&frame, &self->vinfo, buf, draw ? GST_MAP_READWRITE : GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not read a video frame."), (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  if (!gst_face_track_view (&frame, &view)
      || !vp_tracker_process (self->tracker, &view, &res, &error)) {
    /* a frame the tracker could not use counts as one without a face */
    if (!self->warned_track)
      GST_ELEMENT_WARNING (self, STREAM, DECODE, ("Face tracking failed on a frame."),
          ("%s", error ? error->message : "unsupported format"));
    self->warned_track = TRUE;
    vp_tracker_reset (self->tracker);
    memset (&res, 0, sizeof (res));
    vp_pose_init (&res.pose);
    res.n_points = vp_tracker_n_points (self->tracker);
    res.points = vp_tracker_mean_shape (self->tracker);
    res.n_faces = -1;
    res.image_points = NULL;
  }
  if (draw && (res.flags & VP_TRACK_FOUND))
    gst_face_track_draw (self, &frame, &res);
  gst_video_frame_unmap (&frame);

  for (guint i = 0; i < 2 * res.n_points; i++) {
    self->points_f[i] = (gfloat) res.points[i];
    self->image_f[i] = res.image_points ? (gfloat) res.image_points[i] : 0.0f;
  }
  gst_face_track_attach_meta (self, buf, &res);

  facepad = gst_face_track_get_face_pad (self);
  if (facepad) {
    gst_face_track_face_prepare (self, facepad);
    face_ret = gst_pad_push (facepad, gst_face_track_face_buffer (self, &res, buf));
    face_ret = gst_flow_combiner_update_pad_flow (self->combiner, facepad, face_ret);
    gst_object_unref (facepad);
  }
  if (post)
    gst_face_track_post (self, buf, &res);
  self->frame_index++;

  ret = gst_pad_push (self->srcpad, buf);
  ret = gst_flow_combiner_update_pad_flow (self->combiner, self->srcpad, ret);
  (void) face_ret;
  return ret;
}

/* Sends an event down the face pad too (after its sticky events). */
static void
gst_face_track_face_event (GstFaceTrack *self, GstEvent *event)
{
  GstPad *facepad = gst_face_track_get_face_pad (self);

  if (facepad == NULL) {
    gst_event_unref (event);
    return;
  }
  if (GST_EVENT_IS_SERIALIZED (event) && GST_EVENT_TYPE (event) != GST_EVENT_FLUSH_STOP)
    gst_face_track_face_prepare (self, facepad);
  gst_pad_push_event (facepad, event);
  gst_object_unref (facepad);
}

static gboolean
gst_face_track_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstFaceTrack *self = GST_FACE_TRACK (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      if (vp_caps_refused_again (&self->refused_caps, caps, self->srcpad)) {
        gst_event_unref (event);   /* said once already */
        return FALSE;
      }
      ok = gst_face_track_set_caps (self, caps);
      vp_caps_note (&self->refused_caps, caps, ok, self->srcpad);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_STREAM_START:
      self->face_need_start = TRUE;
      gst_flow_combiner_reset (self->combiner);
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_SEGMENT:{
      const GstSegment *seg;

      gst_event_parse_segment (event, &seg);
      if (seg->format != GST_FORMAT_TIME) {
        GST_ELEMENT_ERROR (self, STREAM, FORMAT,
            ("The video does not come with a time segment."), ("format %s",
                gst_format_get_name (seg->format)));
        gst_event_unref (event);
        return FALSE;
      }
      gst_segment_copy_into (seg, &self->segment);
      self->face_need_segment = TRUE;
      return gst_pad_push_event (self->srcpad, event);
    }
    case GST_EVENT_EOS:
    case GST_EVENT_GAP:
      gst_face_track_face_event (self, gst_event_ref (event));
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_FLUSH_START:
      gst_face_track_face_event (self, gst_event_ref (event));
      return gst_pad_push_event (self->srcpad, event);
    case GST_EVENT_FLUSH_STOP:
      gst_flow_combiner_reset (self->combiner);
      if (self->tracker)
        vp_tracker_reset (self->tracker);
      gst_face_track_face_event (self, gst_event_ref (event));
      return gst_pad_push_event (self->srcpad, event);
    default:
      return gst_pad_event_default (pad, parent, event);
  }
}
