/* voicepuppet — mouth measures and Rhubarb-compatible mouth cues
 * (docs/exports.md).
 *
 * Rhubarb Lip Sync's mouth shapes: A closed (M, B, P), B slightly open with
 * clenched teeth (most consonants, EE), C open (EH, AE), D wide open (AA),
 * E slightly rounded (AO, ER), F puckered (UW, OW, W), G upper teeth on the
 * lower lip (F, V), H tongue raised (long L), X idle (silence). Each puppet
 * state gets a shape from its mean face's mouth opening, width and
 * rounding; silent frames become X. The cue list is the run-length form of
 * the per-frame shapes, written as Rhubarb writes TSV and JSON. */
#pragma once

#include <stdio.h>
#include <glib.h>

#include "model/vp-puppet.h"
#include "vp-track.h"

G_BEGIN_DECLS

/* Mouth geometry in units of the reference face's mouth width (outer
 * corners 48–54), so puppets of any scale compare. */
typedef struct {
  double opening;    /* gap between the inner lips (or outer lip height change) */
  double width;      /* relative change of the corner-to-corner width (+ wider) */
  double rounding;   /* relative thickening of the lips against their width (+ puckered) */
  double jaw;        /* chin (point 8) drop, or the opening when there is no chin point */
} VpMouthMeasure;

/* Measures points (2·n_points, normalised frame; ids are iBUG numbers)
 * against ref (same layout, e.g. the puppet's mean face). FALSE when the
 * layout lacks the mouth corners 48 and 54 or the lips (51, 57). */
gboolean vp_mouth_measure (const guint *ids, guint n_points, const float *points,
                           const double *ref, VpMouthMeasure *out);

/* 'A'…'H', 'X'. */
typedef gchar VpMouthShape;

typedef struct {
  double closed;       /* opening below this: closed (A, or G) (default 0.03) */
  double open;         /* opening from this: C (default 0.14) */
  double wide_open;    /* opening from this: D (default 0.28) */
  double rounded;      /* rounding from this: E (default 0.10) */
  double puckered;     /* rounding from this: F (default 0.25) */
  double tucked_jaw;   /* closed lips with the jaw dropped this far: G (default 0.06) */
  const gchar *shapes; /* extended shapes allowed, as Rhubarb's --extendedShapes (default "GHX") */
} VpCueRules;

void vp_cue_rules_init (VpCueRules *rules);

/* The shape for a mouth (never X: silence is decided from the voice). */
VpMouthShape vp_mouth_shape_classify (const VpMouthMeasure *m, const VpCueRules *rules);
/* Maps a shape to the allowed set (Rhubarb's fallbacks: G→B, H→C, X→A). */
VpMouthShape vp_mouth_shape_allowed (VpMouthShape s, const VpCueRules *rules);

/* Per global state of the puppet: the mouth measure of the state's mean
 * face (every other part at its mean), with the opening counted from the
 * puppet's most closed state (vp_puppet_mouth_rest_opening), and its shape.
 * The part that moves the mouth decides; states of parts without mouth
 * points get '\0'. measures may be NULL. Returns FALSE when the layout has
 * no mouth. */
gboolean vp_puppet_state_shapes (const VpPuppet *puppet, const VpCueRules *rules,
                                 VpMouthMeasure *measures, VpMouthShape *shapes);
/* The smallest mouth opening over the states of the mouth part (0 without one). */
double vp_puppet_mouth_rest_opening (const VpPuppet *puppet);
/* Index of the part that moves the mouth corners (−1 if none). */
gint vp_puppet_mouth_part (const VpPuppet *puppet);

/* Parses "3=C,7=A,closed=X" (state numbers or labels) into an override
 * table over the global states (entries '\0' untouched). */
gboolean vp_cue_map_parse (const VpPuppet *puppet, const gchar *spec, VpMouthShape *shapes,
                           GError **error);

typedef struct {
  double start, end;   /* seconds */
  VpMouthShape shape;
} VpMouthCue;

/* Cues for a state track: per frame the mouth part's state's shape, X for
 * silent frames (when the track knows them), runs shorter than min_duration
 * seconds merged into the previous cue (the first into the next). */
GArray *vp_mouth_cues_from_states (const VpStateTrack *track, const VpPuppet *puppet,
                                   const VpMouthShape *state_shapes, double min_duration);
/* Cues from the face itself: per frame of the face track, the shape of its
 * mouth (measured against the puppet's mean face, the opening counted from
 * vp_puppet_mouth_rest_opening, as the states' shapes are), X where the
 * state track (may be NULL) marks the voice silent at that time (the state
 * frame covering the face frame's time, as vp_face_track_set_states maps
 * them; both tracks start at time 0, as the cue times do). A frame whose
 * points are not finite keeps the shape before it. So the cues follow what the trajectory does: the voice
 * network's guide, exaggeration, added expressions. NULL when the layout
 * has no mouth, the track's points are not the puppet's (ids and order),
 * or a frame rate is not positive. */
GArray *vp_mouth_cues_from_faces (const VpFaceTrack *faces, const VpStateTrack *states,
                                  const VpPuppet *puppet, const VpCueRules *rules,
                                  double min_duration);
/* Cues from per-frame shapes at fps. */
GArray *vp_mouth_cues_from_shapes (const VpMouthShape *shapes, guint n_frames, gint fps_n,
                                   gint fps_d, double min_duration);

/* Rhubarb TSV: "start<TAB>shape" per cue, then "end<TAB>X". */
gboolean vp_mouth_cues_write_tsv (const GArray *cues, FILE *out, GError **error);
/* Rhubarb JSON: {"metadata": {"soundFile", "duration"}, "mouthCues": [{start, end, value}]}. */
gboolean vp_mouth_cues_write_json (const GArray *cues, const gchar *sound_file, FILE *out,
                                   GError **error);

G_END_DECLS
