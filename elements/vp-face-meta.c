/* voicepuppet — VpFaceMeta: landmarks attached to video frames. */
#include "vp-face-meta.h"

#include <string.h>

void
vp_face_meta_register (void)
{
  static gsize once = 0;

  if (g_once_init_enter (&once)) {
    static const gchar *tags[] = { NULL };

    /* A test that links the static elements library next to the loaded
     * plugin has two copies of this function (and of 'once'): the second must
     * find the meta registered by the first instead of registering it again
     * (GLib: "cannot register existing type"). */
    if (gst_meta_get_info (VP_FACE_META_NAME) == NULL)
      gst_meta_register_custom (VP_FACE_META_NAME, tags, NULL, NULL, NULL);
    g_once_init_leave (&once, 1);
  }
}

static GBytes *
bytes_of (const gfloat *p, gint n_points)
{
  return g_bytes_new (p, sizeof (gfloat) * 2 * (gsize) n_points);
}

void
vp_face_meta_set (GstBuffer *buffer, const VpFaceMetaInfo *info)
{
  GstCustomMeta *meta;
  GstStructure *s;
  g_autoptr (GBytes) pts = NULL;
  g_autoptr (GBytes) img = NULL;

  vp_face_meta_register ();
  meta = gst_buffer_get_custom_meta (buffer, VP_FACE_META_NAME);
  if (meta == NULL)
    meta = gst_buffer_add_custom_meta (buffer, VP_FACE_META_NAME);
  s = gst_custom_meta_get_structure (meta);
  pts = bytes_of (info->points, info->n_points);
  img = bytes_of (info->image_points, info->n_points);
  gst_structure_set (s,
      "n-points", G_TYPE_INT, info->n_points,
      "layout", G_TYPE_STRING, info->layout ? info->layout : "ibug68",
      "flags", G_TYPE_UINT, info->header.flags,
      "confidence", G_TYPE_FLOAT, info->header.confidence,
      "tx", G_TYPE_FLOAT, info->header.tx,
      "ty", G_TYPE_FLOAT, info->header.ty,
      "scale", G_TYPE_FLOAT, info->header.scale,
      "rotation", G_TYPE_FLOAT, info->header.rotation,
      "points", G_TYPE_BYTES, pts,
      "image-points", G_TYPE_BYTES, img,
      "box-x", G_TYPE_INT, info->box_x, "box-y", G_TYPE_INT, info->box_y,
      "box-w", G_TYPE_INT, info->box_w, "box-h", G_TYPE_INT, info->box_h, NULL);
}

gboolean
vp_face_meta_get (GstBuffer *buffer, VpFaceMetaInfo *info)
{
  GstCustomMeta *meta = gst_buffer_get_custom_meta (buffer, VP_FACE_META_NAME);
  GstStructure *s;
  GBytes *pts = NULL, *img = NULL;
  guint flags = 0;
  gsize len;

  memset (info, 0, sizeof (*info));
  if (meta == NULL)
    return FALSE;
  s = gst_custom_meta_get_structure (meta);
  if (!gst_structure_get_int (s, "n-points", &info->n_points) || info->n_points <= 0)
    return FALSE;
  info->layout = gst_structure_get_string (s, "layout");
  gst_structure_get_uint (s, "flags", &flags);
  info->header.flags = flags;
  gst_structure_get (s, "confidence", G_TYPE_FLOAT, &info->header.confidence,
      "tx", G_TYPE_FLOAT, &info->header.tx, "ty", G_TYPE_FLOAT, &info->header.ty,
      "scale", G_TYPE_FLOAT, &info->header.scale, "rotation", G_TYPE_FLOAT,
      &info->header.rotation, NULL);
  gst_structure_get_int (s, "box-x", &info->box_x);
  gst_structure_get_int (s, "box-y", &info->box_y);
  gst_structure_get_int (s, "box-w", &info->box_w);
  gst_structure_get_int (s, "box-h", &info->box_h);
  if (!gst_structure_get (s, "points", G_TYPE_BYTES, &pts, "image-points", G_TYPE_BYTES, &img,
          NULL))
    return FALSE;
  /* the structure keeps its own references, so the data outlives these */
  g_bytes_unref (pts);
  g_bytes_unref (img);
  info->points = g_bytes_get_data (pts, &len);
  if (len != sizeof (gfloat) * 2 * (gsize) info->n_points)
    return FALSE;
  info->image_points = g_bytes_get_data (img, &len);
  if (len != sizeof (gfloat) * 2 * (gsize) info->n_points)
    return FALSE;
  return TRUE;
}
