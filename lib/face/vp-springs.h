/* voicepuppet — the spring mesh joining the point trackers (Brand 1999
 * §4.1): "spring tensions" between neighbouring points, rest lengths and
 * stiffnesses estimated from the sequence itself and re-estimated, and the
 * relaxation that lets a slipping tracker be pulled back by its
 * neighbours.
 *
 * A spring joins points i and j. Its rest state is the mean edge vector
 * r_e = x_j − x_i in the normalised face frame (vp-shape.h), so it holds a
 * length and a direction relative to the head; its stiffness is the
 * inverse of the edge's variance about that mean (plus a floor), so edges
 * that never change (nose, eye corners) are stiff and lips are soft.
 * Relaxation minimises, in pixels,
 *
 *   Σ_i w_i |x_i − z_i|²  +  Σ_e |x_j − x_i − s R t_e|² / (s² σ_e²)
 *
 * over the points x, given tracker measurements z with inverse variances
 * w (px⁻²) and the head pose (s, R) — a sparse linear least-squares
 * problem, solved exactly. The target t_e is r_e, or with
 * vp_springs_set_follow the blend (1 − β) r_e + β v_e with the edge as last
 * observed. */
#pragma once

#include <glib.h>

#include "face/vp-shape.h"

G_BEGIN_DECLS

typedef struct _VpSprings VpSprings;

/* A mesh over n points whose initial rest state is shape (normalised
 * frame, 2n values): each point joined to its k nearest neighbours (and
 * they to it). prior_sigma is the edge standard deviation (normalised
 * units) assumed before any frame is observed (soft, so that motion the
 * mesh has not seen yet is not resisted); floor_sigma is added to every
 * later estimate (so no spring becomes rigid). */
VpSprings *vp_springs_new (const double *shape, guint n, guint k, double prior_sigma,
                           double floor_sigma);
void       vp_springs_free (VpSprings *springs);

guint vp_springs_n_points (const VpSprings *springs);
guint vp_springs_n_edges (const VpSprings *springs);
/* Edge e joins points (*i, *j). */
void  vp_springs_edge (const VpSprings *springs, guint e, guint *i, guint *j);
/* Current rest length (normalised units) and standard deviation σ_e. */
double vp_springs_rest_length (const VpSprings *springs, guint e);
double vp_springs_sigma (const VpSprings *springs, guint e);

/* Adds one frame's normalised shape to the running edge statistics
 * (exponentially forgetting, with a memory of `horizon` frames). The
 * variance of an edge is that of its vector about the mean, per
 * coordinate — so it measures changes of length and of direction. */
void vp_springs_observe (VpSprings *springs, const double *shape, guint horizon);
/* Frames observed since creation (or since vp_springs_restart()). */
guint vp_springs_n_observed (const VpSprings *springs);
/* Re-estimates rest vectors and stiffnesses from the statistics: the
 * posterior with the prior weighted as prior_frames observations;
 * σ_e² = posterior variance + floor_sigma². */
void vp_springs_reestimate (VpSprings *springs, double prior_frames);
/* Full covariances: each edge's statistics keep the 2 × 2 covariance of
 * its vector (in the face's frame, turned with the head), so an edge that
 * changes mostly in one direction — a brow's edge to the eye stretching up
 * and down — is soft in that direction and stiff across it. Takes effect at
 * the next vp_springs_reestimate. Off (the default): one variance per edge,
 * the mean of the two coordinates'. */
void vp_springs_set_full_covariance (VpSprings *springs, gboolean full);
/* Lets the springs follow the face: each relaxation then pulls edge e
 * towards (1 − β) r_e + β v_e, v_e the edge as last observed
 * (vp_springs_observe), instead of towards r_e. So a deformation that builds
 * up over frames (a mouth opening) is resisted by the share 1 − β of the
 * spring only, not shrunk towards the rest shape by all of it. The price: a
 * slip that builds up slowly, or is held, is resisted by that share only
 * too (its steady state is the plain mesh's with σ_e / √(1 − β)); a
 * measurement that jumps away from the last frame still departs from both
 * targets. Edges touching an anchored point (n flags, NULL: none) keep
 * β = 0: points whose measurements can slide along an edge of the image
 * (the jaw line) need the rest shape to hold them. follow is clamped to
 * [0, 0.99]; 0 (the default) is the plain mesh. Kept over restarts. */
void vp_springs_set_follow (VpSprings *springs, double follow, const gboolean *anchored);
/* Forgets the last observed edges (a face found again after a loss, which
 * may look different): until the next vp_springs_observe the springs pull
 * to the rest vectors only. vp_springs_restart does this too. */
void vp_springs_forget_last (VpSprings *springs);
/* Forgets the statistics and restarts from shape (a new face). */
void vp_springs_restart (VpSprings *springs, const double *shape);

/* Relaxes the mesh: x (2n, pixels) minimises the energy above for
 * measurements z (2n, pixels) with inverse variances w (n, px⁻², ≥ 0) and
 * pose. FALSE (x untouched) if no point is measured or the pose is
 * degenerate. x may alias z. Uses scratch memory of the mesh, so one mesh
 * is relaxed by one thread at a time. */
gboolean vp_springs_relax (VpSprings *springs, const VpPose *pose, const double *z,
                           const double *w, double *x);
/* The same with a 2 × 2 inverse covariance per point instead of w: h (3n)
 * holds h_xx, h_xy, h_yy (px⁻², positive definite; a point whose matrix is
 * not is unmeasured). A track along an edge is precise across it only:
 * its matrix says so, and the springs place it along the edge. */
gboolean vp_springs_relax_info (VpSprings *springs, const VpPose *pose, const double *z,
                                const double *h, double *x);

/* The spring energy of image points x under pose against the rest vectors
 * (t_e = r_e whatever the follow share), Σ_e |…|² / (s² σ_e²), divided by
 * the number of edges (≈ 2 for a shape the statistics expect). */
double vp_springs_energy (const VpSprings *springs, const VpPose *pose, const double *x);

G_END_DECLS
