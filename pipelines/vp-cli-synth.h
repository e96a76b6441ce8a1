/* voicepuppet CLI — synthesis runs shared by export and inspect: audio →
 * vpfeatures → vpviterbi → vpgeodesic, or an (edited) state track →
 * vpgeodesic, collecting the face trajectory and the state track. */
#pragma once

#include "vp-cli.h"
#include "export/vp-track.h"

G_BEGIN_DECLS

typedef struct {
  /* in */
  const char  *cmd;
  const VpCliCommon *common;
  const VpPuppet *puppet;
  const char  *puppet_location;
  double       exaggeration;      /* vpgeodesic exaggeration */
  guint        latency_ms;        /* 0: whole utterances */
  gboolean     weighted;          /* posterior-weighted synthesis */
  double       guide_weight;      /* vpgeodesic guide-weight (< 0: the puppet's; 0: off) */
  gint         fps_n, fps_d;      /* output face rate (0: the puppet's) */
  guint        silence_ms;        /* vpviterbi silence split (G_MAXUINT: element default) */
  /* out */
  VpFaceTrack  *face;
  VpStateTrack *states;
} VpCliSynth;

void vp_cli_synth_init (VpCliSynth *s);
void vp_cli_synth_clear (VpCliSynth *s);

/* Audio file or URI → face + states. Returns a VP_EXIT_* code (errors printed). */
int vp_cli_synth_from_audio (VpCliSynth *s, const char *input);
/* A state track (at the puppet's rate) → face; s->states takes a copy. */
int vp_cli_synth_from_states (VpCliSynth *s, const VpStateTrack *track);

/* Collects an x-vp-face stream from an appsink into a VpFaceTrack (created
 * from the first caps; point ids from puppet when it matches, may be NULL). */
typedef struct {
  GMutex       lock;
  VpFaceTrack *track;
  const VpPuppet *puppet;
  volatile gint n;
} VpCliFaceSink;

void vp_cli_face_sink_attach (VpCliFaceSink *fs, GstElement *appsink, const VpPuppet *puppet);

G_END_DECLS
