/* voicepuppet — what a mesh warp cannot show: the inside of a mouth that
 * opens further than it is open in the picture, and eyelids closing on a
 * blink.
 *
 * Drawn after warping, in the destination image: where the inner lips part
 * beyond their gap in the source, a dark cavity (deeper = darker) with a
 * soft edge fades in, optionally with upper and lower teeth; where the lids
 * close beyond half their opening in the source, the eye is covered with
 * the colour of the lid above it and a lash line. Every format of
 * vp-warp.h, any stride. */
#pragma once

#include <glib.h>

#include "face/vp-warp.h"

G_BEGIN_DECLS

typedef struct _VpMouthConfig {
  gboolean cavity;     /* draw the mouth interior */
  gboolean teeth;      /* with teeth */
  gboolean eyelids;    /* cover closing eyes with their lids */
} VpMouthConfig;

void vp_mouth_config_init (VpMouthConfig *config);

/* How far the mouth of dst68 has opened beyond that of src68 (both 68 iBUG
 * landmarks in the same image's pixels): 0 = not beyond, 1 = clearly open
 * (the cavity's opacity). */
double vp_mouth_opening (const double *src68, const double *dst68);

/* How far eye e (0 = image left, 1 = image right) of dst68 has closed
 * relative to src68: 0 = as open, 1 = shut. */
double vp_mouth_eye_closure (const double *src68, const double *dst68, guint e);

/* Draws cavity, teeth and lids onto dst. src68: where the landmarks were in
 * the source texture, dst68: where they are in dst (both in dst's pixels). */
void vp_mouth_render (VpImage *dst, const double *src68, const double *dst68,
                      const VpMouthConfig *config);

G_END_DECLS
