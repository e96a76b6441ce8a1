/* voicepuppet — the animator controls of the paper's §6 that act on the
 * synthesised face (exaggeration itself is vpgeodesic's property):
 * whole-face expression vectors taken from a state or from a frame, added
 * to every output frame, and the silence rule shared by the exports. */
#pragma once

#include <glib.h>

#include "model/vp-puppet.h"
#include "vp-track.h"

G_BEGIN_DECLS

/* delta (2·n_points) = the state's mean face minus the puppet's mean face
 * (every other part at its mean). FALSE for a state out of range. */
gboolean vp_expression_from_state (const VpPuppet *puppet, guint global_state, float *delta);

/* delta = points − mean face; with project, only the part of it the
 * puppet's face bases can express (each part's basisᵀ·basis applied to its
 * points; points of no part get 0), which drops tracking noise and keeps the
 * expression within what the puppet can show. */
void vp_expression_from_points (const VpPuppet *puppet, const float *points, gboolean project,
                                float *delta);

/* points += weight · delta on every frame of the track (n_points must match). */
void vp_face_track_add_expression (VpFaceTrack *track, const float *delta, double weight);

/* Reads the row of a landmark CSV whose `frame` column is `frame` (the row
 * number without one), read by vp_face_track_read_csv (as `voicepuppet export`,
 * `track` or `demo` write it, or another tracker's x<id>,y<id> columns), into
 * points laid out as ids[0..n_points) (2·n_points, matched by iBUG number).
 * Every one of those points must be there, and the frame must have a face.
 * Errors name the file. */
gboolean vp_trajectory_csv_read_frame (const gchar *text, const gchar *name, guint64 frame,
                                       const guint *ids, guint n_points, float *points,
                                       GError **error);

/* Silence per frame from raw voice features, the rule vpviterbi uses:
 * z-scored energy below the voice config's silence-threshold (default −1):
 * 1 silent, 0 voiced, 2 when the energy dimension is unknown. */
guint8 vp_puppet_frame_silent (const VpPuppet *puppet, const float *features);

G_END_DECLS
