/* voicepuppet — exports: face trajectories and state tracks in memory, and
 * the files animators use (docs/exports.md).
 *
 * A VpFaceTrack holds one x-vp-face stream (flags, confidence, head pose and
 * the points in the normalised face frame, per frame) and writes it as CSV
 * or JSON, in normalised or image coordinates. A VpStateTrack holds one
 * x-vp-states stream (per frame: one state per part, optional posteriors, a
 * silence flag) and writes and reads the editable state-track TSV from which
 * `voicepuppet export --from-states` re-synthesises. No GStreamer here. */
#pragma once

#include <stdio.h>
#include <glib.h>

#include "model/vp-puppet.h"

G_BEGIN_DECLS

/* ---- face trajectories --------------------------------------------------- */

typedef struct {
  guint64 index;        /* frame index (x-vp-face OFFSET) */
  double  time;         /* seconds (PTS) */
  guint32 flags;        /* VpFaceFlags of docs/caps.md: 1 found, 2 tracked, 4 predicted */
  float   confidence;
  float   pose[4];      /* tx, ty, scale, rotation (radians) */
} VpFaceTrackFrame;

typedef struct {
  gint    fps_n, fps_d;
  gchar  *layout;       /* "ibug68", … */
  guint   n_points;
  guint  *point_ids;    /* n_points iBUG numbers (0-based) */
  GArray *frames;       /* VpFaceTrackFrame */
  GArray *points;       /* float, 2·n_points per frame, normalised face frame */
  GArray *states;       /* guint32, n_state_parts per frame, or empty */
  guint   n_state_parts;
} VpFaceTrack;

/* point_ids NULL: 0 … n_points−1. */
VpFaceTrack *vp_face_track_new (gint fps_n, gint fps_d, const gchar *layout, guint n_points,
                                const guint *point_ids);
void vp_face_track_free (VpFaceTrack *track);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpFaceTrack, vp_face_track_free)
guint vp_face_track_n_frames (const VpFaceTrack *track);
void vp_face_track_append (VpFaceTrack *track, const VpFaceTrackFrame *frame, const float *points);
const float *vp_face_track_points (const VpFaceTrack *track, guint i);
const VpFaceTrackFrame *vp_face_track_frame (const VpFaceTrack *track, guint i);
/* Attach a state track's states to the frames (CSV/JSON then carry them):
 * frame i of the face track gets the states of the state frame at the same
 * time (nearest earlier state frame at the state track's rate). */
void vp_face_track_set_states (VpFaceTrack *track, const guint32 *states, guint n_parts,
                               guint n_frames, gint fps_n, gint fps_d);

typedef enum {
  VP_COORDS_NORMALISED,   /* the normalised face frame (pose removed) */
  VP_COORDS_IMAGE,        /* pixels: the pose applied (tx, ty) + scale · R(rotation) · p */
} VpCoords;

typedef struct {
  VpCoords coords;
  /* Image coordinates for frames whose pose is the identity (synthesised
   * without head pose): the face is placed at (place_x, place_y) with
   * place_scale pixels per normalised unit. 0 scale: leave such frames as
   * they are (pose applied literally). */
  double   place_x, place_y, place_scale;
  guint    precision;     /* decimals of the coordinates (default 6 when 0) */
} VpTrackWriteOptions;

void vp_track_write_options_init (VpTrackWriteOptions *opts);

/* The points of frame i in the chosen coordinates (2·n_points floats). */
void vp_face_track_get_coords (const VpFaceTrack *track, guint i, const VpTrackWriteOptions *opts,
                               float *out);

/* CSV: header `frame,time,found,confidence,tx,ty,scale,rotation[,state…],x<id>,y<id>,…`;
 * one row per frame. */
gboolean vp_face_track_write_csv (const VpFaceTrack *track, FILE *out,
                                  const VpTrackWriteOptions *opts, GError **error);
/* JSON object (schema in docs/exports.md): format "voicepuppet-trajectory", version 1. */
gboolean vp_face_track_write_json (const VpFaceTrack *track, FILE *out,
                                   const VpTrackWriteOptions *opts, GError **error);

/* Reads a landmark CSV: a header with `x<id>,y<id>` column pairs (iBUG
 * numbers; their order gives the layout) and optionally `frame`, `time`,
 * `found`, `confidence`, `tx`, `ty`, `scale`, `rotation` (the columns
 * vp_face_track_write_csv writes, and those of tests/corpus). fps_n = 0:
 * the frame rate from the `time` column (snapped to a common rate), else
 * 30000/1001. Rows with found = 0 or non-numeric points become lost
 * frames (flags 0). The layout is named after the vp_layout_subset() set
 * that has exactly these points, else "custom". */
VpFaceTrack *vp_face_track_read_csv (const gchar *text, const gchar *name, gint fps_n,
                                     gint fps_d, GError **error);

/* ---- state tracks -------------------------------------------------------- */

typedef struct {
  gint     fps_n, fps_d;
  guint    n_parts;       /* state indices per frame */
  guint    n_states;      /* total states (global numbering) */
  gboolean has_posteriors;
  GArray  *states;        /* guint32, n_parts per frame (global indices) */
  GArray  *posteriors;    /* float, n_states per frame, when has_posteriors */
  GArray  *silent;        /* guint8 per frame: 1 silence, 0 voice, 2 unknown */
  /* the voice network's guide targets (x-vp-states field "guide"), n_guide
   * per frame, NaN = none; and the states as decoded, so that an edited
   * frame (state ≠ decoded) is recognised and keyed (vp_state_track_guide).
   * Empty when n_guide = 0. */
  guint    n_guide;
  GArray  *guide;         /* float */
  GArray  *decoded;       /* guint32, n_parts per frame */
} VpStateTrack;

VpStateTrack *vp_state_track_new (gint fps_n, gint fps_d, guint n_parts, guint n_states,
                                  gboolean has_posteriors);
void vp_state_track_free (VpStateTrack *track);
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpStateTrack, vp_state_track_free)
guint vp_state_track_n_frames (const VpStateTrack *track);
/* posteriors may be NULL (then zeros if the track has posteriors); silent: 0, 1, or 2 (unknown). */
void vp_state_track_append (VpStateTrack *track, const guint32 *states, const float *posteriors,
                            guint8 silent);
/* Makes the track carry n_guide guide values per frame (before the first
 * append). */
void vp_state_track_set_guide_dims (VpStateTrack *track, guint n_guide);
/* vp_state_track_append with the frame's guide (n_guide floats, may be NULL:
 * NaN) and the states as decoded (NULL: states). */
void vp_state_track_append_guided (VpStateTrack *track, const guint32 *states,
                                   const float *posteriors, const float *guide,
                                   const guint32 *decoded, guint8 silent);
/* The frame's guide targets (FALSE without a guide). Where a part's state
 * differs from the decoded one (an edit), its values are the new state's
 * mean coefficients: the edit is a key, and re-synthesis pulls the face to
 * that state's own shape there as the guide pulls it to the network's
 * prediction elsewhere (a one-frame edit is visible; the states alone would
 * smooth it away, docs/exports.md). Without a puppet whose parts make
 * n_guide coefficients, an edited frame has no target (NaN). out: n_guide
 * floats. */
gboolean vp_state_track_guide (const VpStateTrack *track, const VpPuppet *puppet, guint i,
                               float *out);
const guint32 *vp_state_track_states (const VpStateTrack *track, guint i);
const float *vp_state_track_posteriors (const VpStateTrack *track, guint i);

/* Global state index of a part-local one, and back; labels from the puppet's
 * metadata "state-labels" (NULL when absent). */
const gchar *vp_puppet_state_label (const VpPuppet *puppet, guint global_state);
/* Which part a global state belongs to (−1 if out of range). */
gint vp_puppet_state_part (const VpPuppet *puppet, guint global_state);

/* The editable state-track TSV (docs/exports.md): comment lines starting
 * with '#', a header line, one row per frame:
 *   frame  time  state[.part]…  label[.part]…  silent  [p<k>…]
 *   [decoded[.part]…  g<k>…]   (with a guide: the decoded states, the targets)
 * puppet (may be NULL) supplies the labels. */
gboolean vp_state_track_write_tsv (const VpStateTrack *track, const VpPuppet *puppet, FILE *out,
                                   GError **error);

/* Reads a state track for puppet from TSV text. Accepts the per-frame form
 * written above (only `state…` columns are required; rows in any order of
 * frame numbers are sorted; missing frames repeat the previous state) and a
 * run form with columns `start end state…` (times in seconds, at the
 * puppet's frame rate). A state is a global index, a part-local index
 * written `part:index`, or a state label. The per-frame form may carry the
 * guide (`decoded…` and `g0 … g<G−1>` columns, all of them, G the puppet's
 * coefficients; "-" = none); frames missing from the file have none. Errors
 * name the line. */
VpStateTrack *vp_state_track_read_tsv (const gchar *text, const VpPuppet *puppet,
                                       const gchar *name, GError **error);

/* ---- small helpers ------------------------------------------------------- */

/* JSON string literal (with quotes) for s; g_free. */
gchar *vp_json_quote (const gchar *s);
/* Formats a finite double for JSON/CSV ("%.*f" without a trailing -0); NaN/Inf → "null"/"nan". */
void vp_write_number (FILE *out, double v, guint decimals, gboolean json);
/* FALSE, with a G_FILE_ERROR from errno, when out has a write error: the end of every
 * writer here. */
gboolean vp_write_check (FILE *out, GError **error);

G_END_DECLS
