/* voicepuppet — helpers shared by the elements. */
#include "vp-common.h"

#include <string.h>

VpPuppet *
vp_element_load_puppet (const gchar *location, GError **error)
{
  if (location == NULL || *location == '\0') {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_NOENT,
        "no puppet set: set the 'puppet' property to a puppet file (or \"builtin\")");
    return NULL;
  }
  if (strcmp (location, VP_PUPPET_BUILTIN) == 0 || strcmp (location, VP_PUPPET_BUILTIN_SPLIT) == 0) {
    VpPuppet *p = vp_puppet_new_builtin (strcmp (location, VP_PUPPET_BUILTIN) == 0 ? 1 : 2);

    if (!vp_puppet_validate (p, error)) {
      vp_puppet_free (p);
      return NULL;
    }
    return p;
  }
  return vp_puppet_load (location, error);
}

void
vp_element_post_puppet_error (GstElement *element, const gchar *location, const GError *error)
{
  gboolean missing = error->domain == G_FILE_ERROR && error->code == G_FILE_ERROR_NOENT;

  if (location == NULL || *location == '\0')
    GST_ELEMENT_ERROR (element, RESOURCE, NOT_FOUND,
        ("No puppet set: set the 'puppet' property to a puppet file (or \"builtin\")."),
        ("%s", error->message));
  else if (missing)
    GST_ELEMENT_ERROR (element, RESOURCE, NOT_FOUND,
        ("Could not find the puppet file \"%s\".", location), ("%s", error->message));
  else if (strstr (error->message, location) != NULL)
    /* the library's message already names the file */
    GST_ELEMENT_ERROR (element, RESOURCE, OPEN_READ,
        ("Could not load the puppet: %s", error->message), ("%s", error->message));
  else
    GST_ELEMENT_ERROR (element, RESOURCE, OPEN_READ,
        ("Could not load the puppet \"%s\": %s", location, error->message),
        ("%s", error->message));
}

GstEvent *
vp_event_new_utterance_end (void)
{
  return gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM,
      gst_structure_new_empty (VP_EVENT_UTTERANCE_END));
}

gboolean
vp_event_is_utterance_end (GstEvent *event)
{
  return GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_DOWNSTREAM
      && gst_event_has_name (event, VP_EVENT_UTTERANCE_END);
}

gboolean
vp_caps_refused_again (GstCaps **refused, GstCaps *caps, GstPad *srcpad)
{
  if (*refused != NULL && srcpad != NULL && gst_pad_needs_reconfigure (srcpad))
    gst_caps_replace (refused, NULL);   /* downstream changed: try again */
  return *refused != NULL && gst_caps_is_equal (*refused, caps);
}

void
vp_caps_note (GstCaps **refused, GstCaps *caps, gboolean ok, GstPad *srcpad)
{
  gst_caps_replace (refused, ok ? NULL : caps);
  /* a reconfigure from before the refusal is spent: only a later one retries */
  if (!ok && srcpad != NULL)
    gst_pad_check_reconfigure (srcpad);
}

void
vp_caps_refused_clear (GstCaps **refused)
{
  gst_caps_replace (refused, NULL);
}

void
vp_check_reconfigure (GstElement *element, GstPad *srcpad, gboolean *warned)
{
  g_autoptr (GstCaps) current = NULL;

  if (!gst_pad_check_reconfigure (srcpad) || *warned)
    return;
  current = gst_pad_get_current_caps (srcpad);
  if (current != NULL && !gst_pad_peer_query_accept_caps (srcpad, current)) {
    GST_ELEMENT_WARNING (element, CORE, NEGOTIATION,
        ("Downstream asked for another format while the stream runs; %s keeps its output "
            "format for the whole stream (set the caps before it starts).",
            GST_ELEMENT_NAME (element)), ("current caps %" GST_PTR_FORMAT, current));
    *warned = TRUE;
  }
}
