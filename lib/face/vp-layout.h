/* voicepuppet — landmark layouts (iBUG 68-point numbering) and named subsets. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

#define VP_IBUG68_N_POINTS 68

/* A canonical frontal mean face for the 68 iBUG points in the normalised face
 * frame (centroid at the origin, RMS distance from it 1, y downwards), x/y
 * interleaved: 136 values. Drawn from simple geometry, not from a data set. */
const double *vp_layout_ibug68_mean (void);

/* Named subsets of iBUG 68, as ascending iBUG point numbers: "ibug68" (all),
 * "jaw" (0-16), "brows" (17-26), "nose" (27-35), "eyes" (36-47), "mouth"
 * (48-67), "upper" (17-47), "lower" (0-16, 48-67), "paper26" (26 points round
 * mouth, eyes and brows, like the paper's). Returns the number of points
 * written to ids (at most 68; ids may be NULL to ask for the count), 0 for an
 * unknown name. */
guint vp_layout_subset (const char *name, guint *ids);

/* Names known to vp_layout_subset(), NULL-terminated. */
const char *const *vp_layout_subset_names (void);

G_END_DECLS
