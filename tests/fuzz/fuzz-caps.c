/* libFuzzer target: caps through the x-vp-* info parsers (elements/vp-caps.c).
 *
 * Two modes, chosen by the first byte:
 * - 'S' + text: the text through gst_caps_from_string(), as a caps filter
 *   on a gst-launch line would go. At most 4 KiB: GStreamer 1.22's parser
 *   leaks its copy of some malformed strings (outside our code), and long
 *   inputs made that leak exhaust memory in the first campaign; it also
 *   posts criticals for some (not fatal here).
 * - anything else: the bytes *build* a caps structure field by field (a
 *   media type, then fields with names our parsers read and values of any
 *   GValue type: ints, fractions, strings, booleans, doubles, ranges,
 *   lists), so the parsers see every type confusion without the GStreamer
 *   parser in the way.
 * Whatever parses must round-trip to fixed caps that parse to the same info. */
#include <string.h>
#include <gst/gst.h>

#include "vp-caps.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

#define MAX_STRING_INPUT 4096

typedef struct {
  const guint8 *p;
  gsize n;
} Reader;

static guint8
take8 (Reader *r)
{
  guint8 v = 0;

  if (r->n > 0) {
    v = *r->p++;
    r->n--;
  }
  return v;
}

static gint32
take32 (Reader *r)
{
  guint32 v = 0;

  for (guint i = 0; i < 4; i++)
    v = (v << 8) | take8 (r);
  return (gint32) v;
}

static gchar *
take_string (Reader *r)
{
  static const gchar *known[] = { "F32LE", "S16LE", "ibug68", "mouth", "builtin", "bands",
    "lpc,bands", "", "F32BE" };
  guint8 k = take8 (r);
  gsize len;
  gchar *s;

  if (k < 2 * G_N_ELEMENTS (known))
    return g_strdup (known[k % G_N_ELEMENTS (known)]);
  len = MIN ((gsize) (k % 32), r->n);
  s = g_malloc (len + 1);
  for (gsize i = 0; i < len; i++)
    s[i] = (gchar) (take8 (r) % 95 + 32);      /* printable: a valid GValue string */
  s[len] = '\0';
  return s;
}

static void
take_value (Reader *r, GValue *v)
{
  switch (take8 (r) % 10) {
    case 0:
      g_value_init (v, G_TYPE_INT);
      g_value_set_int (v, take32 (r));
      break;
    case 1:{
      gint n = take32 (r), d = take32 (r);

      g_value_init (v, GST_TYPE_FRACTION);
      gst_value_set_fraction (v, n, d == 0 ? 1 : d);
      break;
    }
    case 2:{
      gchar *s = take_string (r);

      g_value_init (v, G_TYPE_STRING);
      g_value_take_string (v, s);
      break;
    }
    case 3:
      g_value_init (v, G_TYPE_BOOLEAN);
      g_value_set_boolean (v, take8 (r) & 1);
      break;
    case 4:{
      gint32 bits = take32 (r);
      gfloat f;

      memcpy (&f, &bits, sizeof f);
      g_value_init (v, G_TYPE_DOUBLE);
      g_value_set_double (v, f);
      break;
    }
    case 5:{
      gint a = take32 (r), b = take32 (r);

      if (a == b)
        b = a == G_MAXINT ? a - 1 : a + 1;
      g_value_init (v, GST_TYPE_INT_RANGE);
      gst_value_set_int_range (v, MIN (a, b), MAX (a, b));
      break;
    }
    case 6:
      g_value_init (v, GST_TYPE_FRACTION_RANGE);
      gst_value_set_fraction_range_full (v, 1, 1, 1000, 1);
      break;
    case 7:{
      guint n = take8 (r) % 4;

      g_value_init (v, GST_TYPE_LIST);
      for (guint i = 0; i < n; i++) {
        GValue e = G_VALUE_INIT;

        g_value_init (&e, G_TYPE_INT);
        g_value_set_int (&e, take32 (r));
        gst_value_list_append_and_take_value (v, &e);
      }
      break;
    }
    case 8:
      g_value_init (v, G_TYPE_UINT);
      g_value_set_uint (v, (guint) take32 (r));
      break;
    default:
      g_value_init (v, G_TYPE_INT64);
      {
        guint64 hi = (guint32) take32 (r), lo = (guint32) take32 (r);

        g_value_set_int64 (v, (gint64) ((hi << 32) | lo));
      }
      break;
  }
}

static GstCaps *
build_caps (Reader *r)
{
  static const gchar *types[] = { VP_FEATURES_MEDIA_TYPE, VP_STATES_MEDIA_TYPE,
    VP_FACE_MEDIA_TYPE, "audio/x-raw" };
  static const gchar *fields[] = { "format", "n-dims", "framerate", "kinds", "n-states",
    "n-parts", "posteriors", "n-points", "layout", "rate" };
  GstStructure *s = gst_structure_new_empty (types[take8 (r) % G_N_ELEMENTS (types)]);
  guint n = take8 (r) % 12;
  GstCaps *caps;

  for (guint i = 0; i < n && r->n > 0; i++) {
    GValue v = G_VALUE_INIT;

    take_value (r, &v);
    gst_structure_take_value (s, fields[take8 (r) % G_N_ELEMENTS (fields)], &v);
  }
  caps = gst_caps_new_full (s, NULL);
  /* sometimes a second structure (not fixed caps) */
  if (r->n > 0 && take8 (r) % 8 == 0)
    gst_caps_append_structure (caps, gst_structure_new_empty (types[take8 (r) % 3]));
  return caps;
}

static void
parse_all (GstCaps *caps)
{
  VpFeaturesInfo fi, fi2;
  VpStatesInfo si, si2;
  VpFaceInfo fa, fa2;

  vp_features_info_init (&fi);
  vp_features_info_init (&fi2);
  vp_face_info_init (&fa);
  vp_face_info_init (&fa2);
  if (vp_features_info_from_caps (&fi, caps)) {
    GstCaps *back = vp_features_info_to_caps (&fi);

    g_assert (gst_caps_is_fixed (back));
    g_assert (vp_features_info_from_caps (&fi2, back));
    g_assert (fi.n_dims == fi2.n_dims && fi.fps_n == fi2.fps_n && fi.fps_d == fi2.fps_d);
    g_assert (g_strcmp0 (fi.kinds, fi2.kinds) == 0);
    g_assert (VP_FEATURES_INFO_FRAME_SIZE (&fi) >= 4);
    gst_caps_unref (back);
  }
  if (vp_states_info_from_caps (&si, caps)) {
    GstCaps *back = vp_states_info_to_caps (&si);

    g_assert (vp_states_info_frame_size (&si) >= 4);
    g_assert (vp_states_info_from_caps (&si2, back));
    g_assert (si.n_states == si2.n_states && si.n_parts == si2.n_parts
        && si.posteriors == si2.posteriors && si.fps_n == si2.fps_n && si.fps_d == si2.fps_d);
    gst_caps_unref (back);
  }
  if (vp_face_info_from_caps (&fa, caps)) {
    GstCaps *back = vp_face_info_to_caps (&fa);

    g_assert (vp_face_info_from_caps (&fa2, back));
    g_assert (fa.n_points == fa2.n_points && g_strcmp0 (fa.layout, fa2.layout) == 0);
    g_assert (VP_FACE_INFO_FRAME_SIZE (&fa) > sizeof (VpFaceHeader));
    gst_caps_unref (back);
  }
  vp_features_info_clear (&fi);
  vp_features_info_clear (&fi2);
  vp_face_info_clear (&fa);
  vp_face_info_clear (&fa2);
}

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  static gboolean inited = FALSE;
  GstCaps *caps;

  if (!inited) {
    gst_init (NULL, NULL);
    /* GStreamer 1.22's caps parser itself posts criticals for some malformed
     * strings (gst_structure_new_empty: assertion 'gst_structure_validate_name
     * (name)' failed); they are not ours, so G_DEBUG=fatal-criticals (the test
     * environment) must not turn them into a crash of the replay */
    g_log_set_always_fatal (G_LOG_LEVEL_ERROR);
    inited = TRUE;
  }
  if (size > 0 && data[0] == 'S') {
    gchar *str;

    if (size - 1 > MAX_STRING_INPUT)
      return 0;
    str = g_strndup ((const gchar *) data + 1, size - 1);
    caps = gst_caps_from_string (str);
    g_free (str);
  } else {
    Reader r = { data, size };

    caps = build_caps (&r);
  }
  if (caps != NULL) {
    parse_all (caps);
    gst_caps_unref (caps);
  }
  return 0;
}
