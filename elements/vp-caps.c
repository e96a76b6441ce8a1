/* voicepuppet — caps <-> info helpers for the custom media types. */
#include "vp-caps.h"

#include <string.h>

static gboolean
get_framerate (const GstStructure *s, gint *n, gint *d)
{
  if (!gst_structure_get_fraction (s, "framerate", n, d))
    return FALSE;
  return *n > 0 && *d > 0;
}

static gboolean
check_format (const GstStructure *s)
{
  const gchar *format = gst_structure_get_string (s, "format");

  return format != NULL && strcmp (format, "F32LE") == 0;
}

GstClockTime
vp_frame_to_time (guint64 n, gint fps_n, gint fps_d)
{
  return gst_util_uint64_scale (n, (guint64) fps_d * GST_SECOND, (guint64) fps_n);
}

GstClockTime
vp_frame_duration (guint64 n, gint fps_n, gint fps_d)
{
  return vp_frame_to_time (n + 1, fps_n, fps_d) - vp_frame_to_time (n, fps_n, fps_d);
}

/* ---- features ----------------------------------------------------------- */

void
vp_features_info_init (VpFeaturesInfo *info)
{
  memset (info, 0, sizeof (*info));
}

void
vp_features_info_clear (VpFeaturesInfo *info)
{
  g_clear_pointer (&info->kinds, g_free);
}

gboolean
vp_features_info_from_caps (VpFeaturesInfo *info, const GstCaps *caps)
{
  const GstStructure *s;
  gint n_dims;

  vp_features_info_clear (info);
  if (caps == NULL || !gst_caps_is_fixed (caps))
    return FALSE;
  s = gst_caps_get_structure (caps, 0);
  if (!gst_structure_has_name (s, VP_FEATURES_MEDIA_TYPE) || !check_format (s))
    return FALSE;
  if (!gst_structure_get_int (s, "n-dims", &n_dims) || n_dims <= 0)
    return FALSE;
  if (!get_framerate (s, &info->fps_n, &info->fps_d))
    return FALSE;
  info->n_dims = n_dims;
  info->kinds = g_strdup (gst_structure_get_string (s, "kinds"));
  return TRUE;
}

GstCaps *
vp_features_info_to_caps (const VpFeaturesInfo *info)
{
  GstCaps *caps = gst_caps_new_simple (VP_FEATURES_MEDIA_TYPE,
      "format", G_TYPE_STRING, "F32LE",
      "n-dims", G_TYPE_INT, info->n_dims,
      "framerate", GST_TYPE_FRACTION, info->fps_n, info->fps_d, NULL);

  if (info->kinds != NULL)
    gst_caps_set_simple (caps, "kinds", G_TYPE_STRING, info->kinds, NULL);
  return caps;
}

/* ---- states ------------------------------------------------------------- */

void
vp_states_info_init (VpStatesInfo *info)
{
  memset (info, 0, sizeof (*info));
  info->n_parts = 1;
}

gboolean
vp_states_info_from_caps (VpStatesInfo *info, const GstCaps *caps)
{
  const GstStructure *s;

  vp_states_info_init (info);
  if (caps == NULL || !gst_caps_is_fixed (caps))
    return FALSE;
  s = gst_caps_get_structure (caps, 0);
  if (!gst_structure_has_name (s, VP_STATES_MEDIA_TYPE))
    return FALSE;
  if (!gst_structure_get_int (s, "n-states", &info->n_states) || info->n_states <= 0)
    return FALSE;
  if (gst_structure_has_field (s, "n-parts")
      && (!gst_structure_get_int (s, "n-parts", &info->n_parts) || info->n_parts <= 0
          || info->n_parts > info->n_states))
    return FALSE;
  if (gst_structure_has_field (s, "posteriors")
      && !gst_structure_get_boolean (s, "posteriors", &info->posteriors))
    return FALSE;
  if (gst_structure_has_field (s, "guide")
      && (!gst_structure_get_int (s, "guide", &info->guide) || info->guide < 0
          || info->guide > 4096))
    return FALSE;
  return get_framerate (s, &info->fps_n, &info->fps_d);
}

GstCaps *
vp_states_info_to_caps (const VpStatesInfo *info)
{
  return gst_caps_new_simple (VP_STATES_MEDIA_TYPE,
      "n-states", G_TYPE_INT, info->n_states,
      "n-parts", G_TYPE_INT, info->n_parts,
      "posteriors", G_TYPE_BOOLEAN, info->posteriors,
      "guide", G_TYPE_INT, info->guide,
      "framerate", GST_TYPE_FRACTION, info->fps_n, info->fps_d, NULL);
}

gsize
vp_states_info_frame_size (const VpStatesInfo *info)
{
  return (gsize) info->n_parts * sizeof (guint32)
      + (info->posteriors ? (gsize) info->n_states * sizeof (gfloat) : 0)
      + (gsize) info->guide * sizeof (gfloat);
}

/* ---- face --------------------------------------------------------------- */

void
vp_face_info_init (VpFaceInfo *info)
{
  memset (info, 0, sizeof (*info));
}

void
vp_face_info_clear (VpFaceInfo *info)
{
  g_clear_pointer (&info->layout, g_free);
}

gboolean
vp_face_info_from_caps (VpFaceInfo *info, const GstCaps *caps)
{
  const GstStructure *s;
  const gchar *layout;

  vp_face_info_clear (info);
  if (caps == NULL || !gst_caps_is_fixed (caps))
    return FALSE;
  s = gst_caps_get_structure (caps, 0);
  if (!gst_structure_has_name (s, VP_FACE_MEDIA_TYPE) || !check_format (s))
    return FALSE;
  if (!gst_structure_get_int (s, "n-points", &info->n_points) || info->n_points <= 0)
    return FALSE;
  if (!get_framerate (s, &info->fps_n, &info->fps_d))
    return FALSE;
  layout = gst_structure_get_string (s, "layout");
  info->layout = g_strdup (layout != NULL ? layout : "ibug68");
  return TRUE;
}

GstCaps *
vp_face_info_to_caps (const VpFaceInfo *info)
{
  return gst_caps_new_simple (VP_FACE_MEDIA_TYPE,
      "format", G_TYPE_STRING, "F32LE",
      "n-points", G_TYPE_INT, info->n_points,
      "layout", G_TYPE_STRING, info->layout != NULL ? info->layout : "ibug68",
      "framerate", GST_TYPE_FRACTION, info->fps_n, info->fps_d, NULL);
}
