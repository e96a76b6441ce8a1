/* voicepuppet — vptrain: synchronised face and voice streams → a puppet file. */
#pragma once

#include <gst/gst.h>

#include "vp-caps.h"

G_BEGIN_DECLS

typedef enum {
  GST_VP_TRAIN_PRIOR_ENTROPIC,
  GST_VP_TRAIN_PRIOR_ML,
} GstVpTrainPrior;

#define GST_TYPE_VP_TRAIN_PRIOR (gst_vp_train_prior_get_type ())
GType gst_vp_train_prior_get_type (void);

#define GST_TYPE_VP_TRAIN (gst_vp_train_get_type ())
G_DECLARE_FINAL_TYPE (GstVpTrain, gst_vp_train, GST, VP_TRAIN, GstElement)

/* What one sink pad has received: frames in arrival order with their
 * running times and segment numbers (streaming thread of that pad only;
 * read by the thread that trains once both pads are at EOS). */
typedef struct {
  GArray      *rt;        /* GstClockTime running time of each frame */
  GArray      *seg;       /* guint32 segment number of each frame */
  GArray      *valid;     /* guint8: 1 = usable (a face was found, a running time) */
  guint        n_found;   /* face frames that carry a face, whatever their timing */
  GArray      *data;      /* float: per frame 2P points (face) or V features (voice) */
  GArray      *pose;      /* float: 4 per frame (face only) */
  GstSegment   segment;
  guint32      seg_id;
  GstClockTime base_pts;  /* PTS of the last timestamped buffer */
  guint64      base_frames;
  gboolean     eos;
  GstCaps     *refused_caps;  /* vp_caps_note: refused once, not reported again */
} GstVpTrainStream;

struct _GstVpTrain {
  GstElement parent;

  GstPad *face_pad, *voice_pad;

  /* properties, under the object lock */
  gchar          *location;
  guint           states;
  GstVpTrainPrior prior;
  guint           seed;
  guint           max_iterations;
  guint           pca_components;
  gdouble         pca_variance;
  gdouble         pca_voice_share;
  gboolean        split;
  gboolean        pose;
  gboolean        anneal;
  gchar          *context;
  guint           context_dims;
  guint           network;

  /* negotiated formats and the EOS bookkeeping, under the object lock */
  VpFaceInfo      face_info;
  VpFeaturesInfo  voice_info;
  gboolean        have_face_caps, have_voice_caps;
  guint32         eos_seqnum;

  GstVpTrainStream face, voice;
  gint            cancel;        /* atomic: stop a running training */
  gint            input_failed;  /* atomic: an input of this run failed (error posted):
                                    the EOS that follows must not train */
};

GST_ELEMENT_REGISTER_DECLARE (vptrain);

G_END_DECLS
