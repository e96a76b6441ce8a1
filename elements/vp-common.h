/* voicepuppet — helpers shared by the elements: puppet loading and the
 * utterance-boundary event. */
#pragma once

#include <gst/gst.h>

#include "model/vp-puppet.h"

G_BEGIN_DECLS

/* The `puppet` property value that selects the built-in demo puppet
 * ("builtin" = whole face, "builtin-split" = upper/lower parts). */
#define VP_PUPPET_BUILTIN       "builtin"
#define VP_PUPPET_BUILTIN_SPLIT "builtin-split"

/* Loads and validates a puppet from a file path or a built-in name. */
VpPuppet *vp_element_load_puppet (const gchar *location, GError **error);

/* Posts a RESOURCE error for a puppet that could not be loaded. */
void vp_element_post_puppet_error (GstElement *element, const gchar *location,
                                   const GError *error);

/* Custom serialized downstream event: an utterance ended here (vpviterbi
 * split at a long silence); vpgeodesic solves what it holds. */
#define VP_EVENT_UTTERANCE_END "vp-utterance-end"
GstEvent *vp_event_new_utterance_end (void);
gboolean vp_event_is_utterance_end (GstEvent *event);

/* Called before each output buffer: when downstream asked to renegotiate
 * (a reconfigure event, e.g. a capsfilter's caps changed while playing) and
 * no longer accepts srcpad's current caps, warns once (*warned) that the
 * element keeps its output format for the whole stream. */
void vp_check_reconfigure (GstElement *element, GstPad *srcpad, gboolean *warned);

/* Caps a sink pad refused with an error message. GStreamer offers a refused
 * sticky caps event again with every later buffer: the same caps are then
 * refused without posting the error again (one failure, one message).
 * vp_caps_refused_again: TRUE when caps are the ones refused before, and
 * downstream has not asked to renegotiate since (srcpad, may be NULL: a
 * reconfigure there forgets the refusal, for refusals that depend on what
 * downstream accepts).
 * vp_caps_note: remembers caps when ok is FALSE, forgets them when TRUE.
 * vp_caps_refused_clear: at a state change to READY. */
gboolean vp_caps_refused_again (GstCaps **refused, GstCaps *caps, GstPad *srcpad);
void vp_caps_note (GstCaps **refused, GstCaps *caps, gboolean ok, GstPad *srcpad);
void vp_caps_refused_clear (GstCaps **refused);

G_END_DECLS
