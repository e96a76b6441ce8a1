/* voicepuppet — every registered element survives every state change
 * (after gst-plugins-base tests/check/generic/states.c). */
#include <gst/check/gstcheck.h>

static GList *
our_factories (void)
{
  GstPlugin *plugin = gst_registry_find_plugin (gst_registry_get (), "voicepuppet");
  GList *features, *names = NULL;

  fail_unless (plugin != NULL, "the voicepuppet plugin is not in the registry");
  features = gst_registry_get_feature_list_by_plugin (gst_registry_get (), "voicepuppet");
  for (GList *l = features; l; l = l->next)
    if (GST_IS_ELEMENT_FACTORY (l->data))
      names = g_list_prepend (names, g_strdup (GST_OBJECT_NAME (l->data)));
  gst_plugin_feature_list_free (features);
  gst_object_unref (plugin);
  return names;
}

static GstElement *
make (const gchar *name)
{
  GstElement *e = gst_element_factory_make (name, NULL);

  fail_unless (e != NULL, "cannot create %s", name);
  if (g_object_class_find_property (G_OBJECT_GET_CLASS (e), "puppet"))
    g_object_set (e, "puppet", "builtin", NULL);
  return e;
}

GST_START_TEST (test_state_changes_up_and_down)
{
  GList *names = our_factories ();

  fail_unless (names != NULL);
  for (GList *l = names; l; l = l->next) {
    GstElement *e = make (l->data);

    GST_DEBUG ("testing %s", (gchar *) l->data);
    fail_unless (gst_element_set_state (e, GST_STATE_READY) != GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_set_state (e, GST_STATE_PAUSED) != GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_set_state (e, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_set_state (e, GST_STATE_PAUSED) != GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_set_state (e, GST_STATE_READY) != GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_set_state (e, GST_STATE_NULL) != GST_STATE_CHANGE_FAILURE);
    /* and straight through */
    fail_unless (gst_element_set_state (e, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_set_state (e, GST_STATE_NULL) != GST_STATE_CHANGE_FAILURE);
    gst_object_unref (e);
  }
  g_list_free_full (names, g_free);
}
GST_END_TEST;

GST_START_TEST (test_expected_elements_registered)
{
  GList *names = our_factories ();

  fail_unless (g_list_find_custom (names, "vpviterbi", (GCompareFunc) g_strcmp0) != NULL);
  fail_unless (g_list_find_custom (names, "vpgeodesic", (GCompareFunc) g_strcmp0) != NULL);
  g_list_free_full (names, g_free);
}
GST_END_TEST;

static Suite *
states_suite (void)
{
  Suite *s = suite_create ("states");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_expected_elements_registered);
  tcase_add_test (tc, test_state_changes_up_and_down);
  return s;
}

GST_CHECK_MAIN (states);
