/* voicepuppet — vpgeodesic: facial states → smooth face trajectory. */
#pragma once

#include <gst/gst.h>

#include "model/vp-synthesizer.h"
#include "vp-caps.h"

G_BEGIN_DECLS

#define GST_TYPE_VP_GEODESIC (gst_vp_geodesic_get_type ())
G_DECLARE_FINAL_TYPE (GstVpGeodesic, gst_vp_geodesic, GST, VP_GEODESIC, GstElement)

struct _GstVpGeodesic {
  GstElement parent;

  GstPad *sinkpad, *srcpad;

  /* properties, under the object lock */
  gchar   *puppet_location;
  gdouble  exaggeration;
  guint    latency_ms;
  gboolean weighted;
  gdouble  guide_weight;
  gboolean guide_changed;

  /* streaming state, under the stream lock */
  VpPuppet      *puppet;
  VpSynthesizer *synth;
  VpStatesInfo   in_info;
  VpFaceInfo     out_info;
  gboolean       negotiated;
  guint          lag;               /* output frames, or VP_DECODER_WHOLE */
  GstSegment     segment;
  GstCaps       *refused_caps;  /* vp_caps_note: refused once, not reported again */
  gboolean       warned_reconfigure;  /* vp_check_reconfigure */
  gboolean       in_utterance;
  GstClockTime   utt_pts;           /* PTS of the current utterance's first frame */
  guint64        utt_index;         /* output index of the utterance's first frame */
  guint64        utt_grid;          /* its frame number on the output grid ... */
  gboolean       utt_on_grid;       /* ... when it starts on that grid */
  GstClockTime   next_in_pts;       /* expected PTS of the next input frame */
  guint64        n_out;             /* output frames produced since the last reset */
  gboolean       discont;
  gfloat        *points;
  gfloat        *guide_buf;         /* one frame's guide targets (aligned copy) */
};

GST_ELEMENT_REGISTER_DECLARE (vpgeodesic);

G_END_DECLS
