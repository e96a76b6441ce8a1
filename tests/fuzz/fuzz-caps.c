/* libFuzzer target: caps strings through the x-vp-* info parsers. */
#include <gst/gst.h>

#include "vp-caps.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  static gboolean inited = FALSE;
  gchar *str;
  GstCaps *caps;

  if (!inited) {
    gst_init (NULL, NULL);
    inited = TRUE;
  }
  str = g_strndup ((const gchar *) data, size);
  caps = gst_caps_from_string (str);
  if (caps != NULL) {
    VpFeaturesInfo fi;
    VpStatesInfo si;
    VpFaceInfo fa;

    vp_features_info_init (&fi);
    vp_face_info_init (&fa);
    if (vp_features_info_from_caps (&fi, caps)) {
      GstCaps *back = vp_features_info_to_caps (&fi);

      g_assert (gst_caps_is_fixed (back));
      gst_caps_unref (back);
    }
    if (vp_states_info_from_caps (&si, caps)) {
      g_assert (vp_states_info_frame_size (&si) >= 4);
      gst_caps_unref (vp_states_info_to_caps (&si));
    }
    if (vp_face_info_from_caps (&fa, caps))
      gst_caps_unref (vp_face_info_to_caps (&fa));
    vp_features_info_clear (&fi);
    vp_face_info_clear (&fa);
    gst_caps_unref (caps);
  }
  g_free (str);
  return 0;
}
