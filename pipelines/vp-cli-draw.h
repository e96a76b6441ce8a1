/* voicepuppet CLI — the pictures of `inspect` (Cairo; Graphviz for the
 * state machine). */
#pragma once

#include <glib.h>

#include "export/vp-cues.h"
#include "export/vp-track.h"
#include "model/vp-puppet.h"

G_BEGIN_DECLS

/* The mean face of every state on a grid (the paper's fig. 5): cols =
 * ⌈√K⌉, rows = ⌈K/cols⌉, each cell cell × cell pixels, so the image is
 * cols·cell × rows·cell. shapes: the states' mouth cues (may be NULL). */
gboolean vp_draw_state_faces (const VpPuppet *puppet, const VpMouthShape *shapes, guint cell,
                              const char *path, GError **error);
void vp_draw_state_faces_size (const VpPuppet *puppet, guint cell, guint *w, guint *h);

/* The state machine in Graphviz's language: one node per state (fill by
 * stationary probability), an edge per transition ≥ min_prob with pen width
 * by probability; a cluster per part. */
gchar *vp_state_machine_dot (const VpPuppet *puppet, const VpMouthShape *shapes, double min_prob);
/* Lays it out with `dot` and writes a width × height PNG (the layout scaled
 * to fit, centred on white); a .dot path gets the source, .svg/.pdf dot's
 * own output. */
gboolean vp_draw_state_machine (const VpPuppet *puppet, const VpMouthShape *shapes,
                                double min_prob, guint width, guint height, const char *path,
                                GError **error);

/* Mouth opening over time of a synthesised utterance with the state track
 * (a coloured band, labelled) and the mouth cues beneath; width × height. */
gboolean vp_draw_mouth_plot (const VpPuppet *puppet, const VpFaceTrack *face,
                             const VpStateTrack *states, const GArray *cues, guint width,
                             guint height, const char *title, const char *path, GError **error);

G_END_DECLS
