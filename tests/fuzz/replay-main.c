/* A main() for the libFuzzer targets without libFuzzer: runs
 * LLVMFuzzerTestOneInput() once on every file under the directories (or
 * files) given as arguments, so the normal test run replays the stored
 * crashers and corpora (tests/reliability/meson.build). A directory that
 * does not exist counts as empty. Exit 0 when every input was handled
 * (a crash or a failed assertion in the target aborts the run). */
#include <stdio.h>
#include <glib.h>

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

static guint
replay (const gchar *path)
{
  guint n = 0;

  if (g_file_test (path, G_FILE_TEST_IS_DIR)) {
    GDir *d = g_dir_open (path, 0, NULL);
    const gchar *name;
    GPtrArray *names = g_ptr_array_new_with_free_func (g_free);

    while (d != NULL && (name = g_dir_read_name (d)) != NULL)
      g_ptr_array_add (names, g_strdup (name));
    if (d != NULL)
      g_dir_close (d);
    /* a fixed order, for reproducible logs */
    g_ptr_array_sort (names, (GCompareFunc) g_strcmp0);
    for (guint i = 0; i < names->len; i++) {
      gchar *child = g_build_filename (path, (const gchar *) g_ptr_array_index (names, i), NULL);

      n += replay (child);
      g_free (child);
    }
    g_ptr_array_unref (names);
  } else if (g_file_test (path, G_FILE_TEST_IS_REGULAR)) {
    gchar *data = NULL;
    gsize len = 0;
    GError *err = NULL;

    if (!g_file_get_contents (path, &data, &len, &err)) {
      fprintf (stderr, "%s: %s\n", path, err->message);
      g_error_free (err);
      return 0;
    }
    fprintf (stderr, "replay %s (%" G_GSIZE_FORMAT " bytes)\n", path, len);
    LLVMFuzzerTestOneInput ((const guint8 *) data, len);
    g_free (data);
    n = 1;
  }
  return n;
}

int
main (int argc, char **argv)
{
  guint n = 0;

  for (int i = 1; i < argc; i++)
    n += replay (argv[i]);
  printf ("%u inputs replayed without a crash\n", n);
  return 0;
}
