/* libFuzzer target: facetrack's init-points reader (vp_shape_load_points,
 * lib/face/vp-shape.c). It reads a file, so each input is written to one
 * temporary file first. Any content gives either ≥ 3 finite points or a
 * VP_ERROR_INVALID_ARG error with a message (or a G_FILE_ERROR). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
#include <glib.h>

#include "core/vp-error.h"
#include "face/vp-shape.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

static gchar *path;

static void
remove_file (void)
{
  if (path != NULL)
    unlink (path);
}

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  GError *error = NULL;
  double *pts;
  guint n = 0;
  FILE *f;

  if (path == NULL) {
    path = g_strdup_printf ("%s/vp-fuzz-init-points-%d.txt", g_get_tmp_dir (), (int) getpid ());
    atexit (remove_file);
  }
  f = fopen (path, "wb");
  g_assert (f != NULL);
  g_assert (size == 0 || fwrite (data, 1, size, f) == size);
  fclose (f);
  pts = vp_shape_load_points (path, &n, &error);
  if (pts != NULL) {
    g_assert (error == NULL && n >= 3);
    for (guint i = 0; i < 2 * n; i++)
      g_assert (isfinite (pts[i]));
    g_free (pts);
  } else {
    g_assert (error != NULL && error->message != NULL && *error->message != '\0');
    g_assert (g_error_matches (error, VP_ERROR, VP_ERROR_INVALID_ARG) || error->domain == G_FILE_ERROR);
    g_assert (n == 0);
    g_error_free (error);
  }
  return 0;
}
