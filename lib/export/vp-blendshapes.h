/* voicepuppet — blendshape weights from 2-D landmarks (docs/exports.md).
 *
 * The 52 coefficients of Apple ARKit's face anchor (ARFaceAnchor
 * BlendShapeLocation), the names most 3-D rigs and importers use (Blender
 * add-ons, Unreal's Live Link curves, Unity, iClone), each 0…1, measured
 * on iBUG-68 points in the normalised face frame against a neutral
 * reference face. "Left" is the subject's left, as in ARKit: iBUG points
 * 42–47 (eye), 22–26 (brow), 54 (mouth corner), image right for a face
 * seen from the front. What 2-D points can show is measured (jaw, lips,
 * corners, brows, lids); the rest (gaze, cheeks, nose, tongue, lip rolls)
 * stays 0. */
#pragma once

#include <stdio.h>
#include <glib.h>

#include "model/vp-puppet.h"
#include "vp-track.h"

G_BEGIN_DECLS

#define VP_N_BLENDSHAPES 52

/* ARKit's name of coefficient k (0 ≤ k < VP_N_BLENDSHAPES), e.g. "jawOpen". */
const gchar *vp_blendshape_name (guint k);
/* The index of a name, or −1. */
gint vp_blendshape_index (const gchar *name);

/* TRUE when a layout (its iBUG numbers) has the points blendshapes need:
 * 8 and 17–67; else FALSE with an error naming the first one missing. */
gboolean vp_blendshapes_layout_ok (const guint *ids, guint n_points, GError **error);

/* The neutral face and the rest measures the weights count from. */
typedef struct _VpBlendRef VpBlendRef;

/* From a set of faces of one person (n_faces × 2·n_points floats, in any
 * frame: the normalised face frame or pixels; only points 8 and 17–67 are
 * read; a face with one of them not finite, or whose eyes coincide or whose
 * rigid points are far from the others', is skipped): each is made upright and unit-sized (the eye line
 * level, the eyes one apart); the neutral face is their per-coordinate
 * median, the jaw at rest their 5th percentile of the chin's drop, the lips
 * and corners at rest the median of the tenth of them with the smallest lip
 * gap, taken back to the jaw at rest. NULL with an error
 * when the points are not iBUG-68 (they need the eyes, brows, nose tip,
 * chin and lips) or no face is usable. */
VpBlendRef *vp_blend_ref_new (const guint *ids, guint n_points, const float *faces,
                              guint n_faces, GError **error);
/* From a puppet: the mean face of every state (each part's states, the
 * other parts at their mean). */
VpBlendRef *vp_blend_ref_new_from_puppet (const VpPuppet *puppet, GError **error);
/* From a track of one person's face (a video): its frames with a face. */
VpBlendRef *vp_blend_ref_new_from_track (const VpFaceTrack *track, GError **error);
void vp_blend_ref_free (VpBlendRef *ref);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpBlendRef, vp_blend_ref_free)

/* The weights of one face (the points in the reference's layout, in any
 * frame: roll, size and place do not change them). FALSE, with every weight
 * 0, when a point it needs is not finite or the face is collapsed. */
gboolean vp_blendshapes (const VpBlendRef *ref, const float *points,
                         float out[VP_N_BLENDSHAPES]);

/* CSV: `frame,time,found,` then the 52 names; one row per frame, weights
 * with 4 decimals (0 on frames without a face). FALSE with an error when the
 * track's layout is not the reference's, or on a write error. */
gboolean vp_face_track_write_blendshapes_csv (const VpFaceTrack *track, const VpBlendRef *ref,
                                              FILE *out, GError **error);

G_END_DECLS
