/* voicepuppet — vpviterbi: voice features → most likely facial states. */
#pragma once

#include <gst/gst.h>

#include "model/vp-analyzer.h"
#include "vp-caps.h"

G_BEGIN_DECLS

#define GST_TYPE_VP_VITERBI (gst_vp_viterbi_get_type ())
G_DECLARE_FINAL_TYPE (GstVpViterbi, gst_vp_viterbi, GST, VP_VITERBI, GstElement)

struct _GstVpViterbi {
  GstElement parent;

  GstPad *sinkpad, *srcpad;

  /* properties, under the object lock */
  gchar   *puppet_location;
  guint    latency_ms;
  gboolean posteriors;
  guint    silence_ms;
  gdouble  emission_scale;           /* 0: the puppet's */
  gboolean emission_scale_changed;   /* apply before the next frame */
  gdouble  puppet_emission_scale;    /* the puppet's own (voice config), for 0 */
  gboolean post_messages;
  gboolean guide;

  /* streaming state, under the stream lock */
  VpPuppet      *puppet;
  VpAnalyzer    *analyzer;
  guint          input_dims;     /* features per frame the puppet's analyzer reads */
  /* frames of look-ahead of its front end, with and without the voice
   * network (known from READY), and of the analyzer that runs (from caps);
   * written and read under the object lock (the latency query) */
  guint          lookahead_net, lookahead_plain, lookahead;
  VpFeaturesInfo in_info;
  VpStatesInfo   out_info;
  gboolean       negotiated;
  guint          lag;            /* frames; VP_DECODER_WHOLE in segment mode */
  GstSegment     segment;
  GstCaps       *refused_caps;  /* vp_caps_note: refused once, not reported again */
  gboolean       warned_reconfigure;  /* vp_check_reconfigure */
  gboolean       need_segment;
  GArray        *pending_pts;    /* GstClockTime of frames pushed but not decided */
  guint          pending_head;
  GstClockTime   base_pts;       /* PTS of the last timestamped input frame */
  guint64        base_frames;    /* frames since base_pts */
  guint64        out_offset;
  gboolean       discont;
  gboolean       warned_bad_input;
  guint32       *state_buf;
  gfloat        *post_buf;
  gfloat        *guide_buf;
};

GST_ELEMENT_REGISTER_DECLARE (vpviterbi);

G_END_DECLS
