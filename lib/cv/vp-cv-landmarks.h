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

typedef struct _VpCvLandmarker VpCvLandmarker;

/* Loads a dlib shape-predictor file. The model is immutable once loaded, so
 * handles opened on the same file share one copy (loading takes about a
 * second); each handle keeps its own scratch memory. */
VpCvLandmarker *vp_cv_landmarker_new (const char *model_path, GError **error);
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

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvLandmarker, vp_cv_landmarker_free)

G_END_DECLS
