/* voicepuppet — vpfeatures: audio → one acoustic feature vector per video frame. */
#pragma once

#include <gst/gst.h>
#include <gst/audio/audio.h>

#include "audio/vp-features.h"
#include "vp-caps.h"

G_BEGIN_DECLS

#define GST_TYPE_VP_FEATURES (gst_vp_features_get_type ())
G_DECLARE_FINAL_TYPE (GstVpFeatures, gst_vp_features, GST, VP_FEATURES, GstElement)

#define GST_TYPE_VP_FEATURES_KINDS (gst_vp_features_kinds_get_type ())
GType gst_vp_features_kinds_get_type (void);

struct _GstVpFeatures {
  GstElement parent;

  GstPad *sinkpad, *srcpad;

  /* properties, under the object lock */
  guint        kinds;            /* VpFeatureKind bits */
  guint        lpc_order;        /* 0 = 2 + analysis kHz */
  GstClockTimeDiff av_offset;    /* ns */
  GstClockTime latency;          /* of the current analyser, NONE before caps */

  /* streaming state, under the stream lock */
  GstAudioInfo   in_info;
  VpFeaturesInfo out_info;
  VpFeatures    *analyser;       /* for in_info's rate; NULL until caps */
  gfloat        *frame;          /* n_dims scratch */
  GstSegment     segment;
  GstCaps       *refused_caps;  /* vp_caps_note: refused once, not reported again */
  gboolean       warned_reconfigure;  /* vp_check_reconfigure */
  gboolean       running;        /* the analyser has a start time */
  GstClockTime   run_start;      /* PTS of the first sample of the run */
  guint64        run_samples;    /* samples pushed in this run */
  gboolean       discont;        /* mark the next output buffer */
  gboolean       warned_nonfinite;
};

GST_ELEMENT_REGISTER_DECLARE (vpfeatures);

G_END_DECLS
