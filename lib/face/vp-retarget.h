/* voicepuppet — retargeting: the puppet's motion onto another face.
 *
 * The puppet's motion is its displacement from its own mean face, in the
 * normalised face frame. It is mapped onto the target through the
 * similarity between the two faces (least squares over the landmarks), and
 * per region (mouth, each eye, each brow) by how much larger or smaller
 * that feature is on the target, along the face's width and height
 * separately, so that a wide mouth opens proportionally and small eyes
 * still close fully on a blink. `exaggeration` scales the displacement.
 * Layouts with fewer points than iBUG 68 move the missing points with
 * their nearest neighbours in the same feature.
 *
 * Still mode: the target is a portrait's landmarks at rest. Video
 * (dubbing) mode: the target is a tracked face; its rest shape is the
 * running mean of its own aligned shapes, placed in every frame by that
 * frame's similarity, and only the selected regions follow the puppet. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

typedef enum {
  VP_REGIONS_MOUTH,   /* the lips (iBUG 48–67) */
  VP_REGIONS_LOWER,   /* jaw line and lips (0–16, 48–67) */
  VP_REGIONS_FACE,    /* every landmark */
} VpRegions;

typedef struct {
  double    exaggeration;   /* 1 = as the puppet moves, 0 = rest */
  VpRegions regions;
  gboolean  region_scale;   /* per-feature scale (TRUE) or the similarity alone */
  gboolean  head_motion;    /* still mode: apply the stream's head pose */
} VpRetargetConfig;

void vp_retarget_config_init (VpRetargetConfig *config);

/* x' = a·x − b·y + tx, y' = b·x + a·y + ty (scale √(a²+b²)). */
typedef struct {
  double a, b, tx, ty;
} VpRetargetSim;

/* Least-squares similarity taking n points src to dst (x/y interleaved;
 * ids selects the points, NULL = the first n). FALSE when src is
 * degenerate (all points coincide). */
gboolean vp_retarget_sim_fit (const double *src, const double *dst, const guint *ids, guint n,
                            VpRetargetSim *sim);
void vp_retarget_sim_apply (const VpRetargetSim *sim, double x, double y, double *ox, double *oy);
gboolean vp_retarget_sim_invert (const VpRetargetSim *sim, VpRetargetSim *inv);

typedef struct _VpRetarget VpRetarget;

/* The puppet's side: n_points points with iBUG numbers ids (distinct, < 68)
 * and its mean face (2 × n_points, normalised face frame; NULL: those
 * points of the standard mean face, vp_layout_ibug68_mean). Errors
 * (VP_ERROR_INVALID_ARG): fewer than 3 points, an id out of range or
 * repeated, a mean face that is not finite or degenerate. */
VpRetarget *vp_retarget_new (guint n_points, const guint *ids, const double *mean,
                             GError **error);
void vp_retarget_free (VpRetarget *rt);
guint vp_retarget_n_points (const VpRetarget *rt);
/* The puppet's mean face completed to all 68 points (2 × 68). */
const double *vp_retarget_mean68 (const VpRetarget *rt);

/* Still mode: the target's 68 rest landmarks (pixels). FALSE when they are
 * degenerate. Resets the head-motion reference. */
gboolean vp_retarget_set_target (VpRetarget *rt, const double *rest68);

/* Still mode, one frame: points (2 × n_points, normalised face frame) and
 * pose (tx, ty, scale, rotation as in x-vp-face; NULL = none) → dst68, the
 * target's landmarks (pixels). head (6 values, see vp_mesh_place_extra)
 * receives the head motion, the identity unless config->head_motion; the
 * first pose seen is the reference. points NULL = the rest pose. */
void vp_retarget_apply (VpRetarget *rt, const VpRetargetConfig *config, const float *points,
                        const float *pose, double *dst68, double *head);
/* Forgets the head-motion reference (a new stream). */
void vp_retarget_reset_head (VpRetarget *rt);

/* Video mode, one frame: the face observed in it (68 landmarks, pixels,
 * as floats like VpFaceMeta's image points) updates the running rest
 * shape; src68 receives the observed landmarks (the texture's positions)
 * and dst68 the observed landmarks with the selected regions replaced by
 * rest shape + puppet displacement. points NULL = rest shape of the
 * selected regions. FALSE (dst68 = src68 = actor68) when the observed face
 * is not finite or degenerate. */
gboolean vp_retarget_apply_video (VpRetarget *rt, const VpRetargetConfig *config,
                                  const float *actor68, const float *points, double *src68,
                                  double *dst68);
/* Forgets the running rest shape (a new shot or stream). */
void vp_retarget_reset_actor (VpRetarget *rt);

/* The similarity from the puppet's normalised frame to the target used by
 * the last apply call (still: the portrait's; video: that frame's). */
void vp_retarget_similarity (const VpRetarget *rt, VpRetargetSim *sim);

/* Describes 68 image points the way x-vp-face and VpFaceMeta do: pose
 * (tx, ty, scale, rotation) of the similarity from the puppet's completed
 * mean face, the points in the normalised frame (2 × 68) with that pose
 * removed, the image points as floats (2 × 68) and their bounding box
 * (x, y, width, height; whole pixels enclosing the points). */
void vp_retarget_describe (const VpRetarget *rt, const double *xy68, float *pose, float *points,
                           float *image_points, gint *box);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpRetarget, vp_retarget_free)

G_END_DECLS
