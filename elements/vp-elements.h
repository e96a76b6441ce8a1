/* voicepuppet — element registration declarations. */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

GST_ELEMENT_REGISTER_DECLARE (vpfeatures);
GST_ELEMENT_REGISTER_DECLARE (vpviterbi);
GST_ELEMENT_REGISTER_DECLARE (vpgeodesic);
GST_ELEMENT_REGISTER_DECLARE (vptrain);
GST_ELEMENT_REGISTER_DECLARE (facetrack);
GST_ELEMENT_REGISTER_DECLARE (facewarp);

G_END_DECLS
