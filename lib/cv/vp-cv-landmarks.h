/* voicepuppet — C bridge to dlib: the 68-point shape predictor (Kazemi &
 * Sullivan's ensemble of regression trees; Debian libdlib-data's
 * /usr/share/dlib/shape_predictor_68_face_landmarks.dat). */
#pragma once

#include <glib.h>

#include "cv/vp-cv-detect.h"

G_BEGIN_DECLS

/* A face box that may be rotated: centre, side (the predictor's boxes are
 * square) and angle (radians, image y down, positive = clockwise on
 * screen). */
typedef struct {
  double cx, cy;
  double size;
  double angle;
} VpCvFaceBox;

/* A loaded dlib shape-predictor file (the 68-point model is ~95 MB in
 * memory and takes about a second to load). Immutable once loaded and
 * refcounted, so one copy can serve many landmarkers on many threads; the
 * library keeps no cache of its own: whoever loads a model owns it (the
 * facetrack element shares one per file between its instances). */
typedef struct _VpCvShapeModel VpCvShapeModel;

VpCvShapeModel *vp_cv_shape_model_load (const char *path, GError **error);
VpCvShapeModel *vp_cv_shape_model_ref (VpCvShapeModel *model);
void            vp_cv_shape_model_unref (VpCvShapeModel *model);
/* the file it was loaded from */
const char     *vp_cv_shape_model_path (const VpCvShapeModel *model);
guint           vp_cv_shape_model_n_points (const VpCvShapeModel *model);

/* A predictor on a model: holds a reference to it and its own scratch
 * memory (one landmarker per thread). NULL only when out of memory. */
typedef struct _VpCvLandmarker VpCvLandmarker;

VpCvLandmarker *vp_cv_landmarker_new (VpCvShapeModel *model);
void            vp_cv_landmarker_free (VpCvLandmarker *lm);

guint vp_cv_landmarker_n_points (const VpCvLandmarker *lm);

/* The model's mean shape in its box frame (2 × n_points values; the box is
 * the unit square, x right, y down): where points sit relative to the box
 * the predictor expects. */
const float *vp_cv_landmarker_mean_shape (const VpCvLandmarker *lm);

/* The box the predictor expects for a face whose points are pts (2 × n
 * image coordinates): the least-squares similarity fit of the mean shape to
 * the points, so a box follows the face whatever found it. ids (n model
 * point numbers) say which points pts holds; NULL means all n_points, in
 * order. */
void vp_cv_landmarker_box_of (const VpCvLandmarker *lm, const float *pts, const guint *ids,
                              guint n, VpCvFaceBox *box);

/* Predicts the points (2 × n_points, image coordinates) of the face in box.
 * A rotated box is first resampled upright, so the predictor sees the face
 * the way it was trained. */
gboolean vp_cv_landmarker_fit (VpCvLandmarker *lm, const VpCvGray *gray, const VpCvFaceBox *box,
                               float *pts, GError **error);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvShapeModel, vp_cv_shape_model_unref)
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvLandmarker, vp_cv_landmarker_free)

G_END_DECLS
