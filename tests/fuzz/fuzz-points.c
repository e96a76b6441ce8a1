/* libFuzzer target: the image-points reader of facewarp (docs/facewarp.md,
 * vp_mesh_points_parse). Any byte string gives either 68 finite points or a
 * VP_ERROR_INVALID_ARG error with a message; the parser never reads past
 * `size` (the input is not NUL-terminated here, so ASan would see it). */
#include <math.h>
#include <string.h>
#include <glib.h>

#include "core/vp-error.h"
#include "face/vp-mesh.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  /* an exact-size copy: no terminator after the last byte */
  gchar *text = size > 0 ? g_memdup2 (data, size) : NULL;
  double xy[2 * 68];
  GError *error = NULL;

  if (vp_mesh_points_parse (text, size, xy, &error)) {
    g_assert (error == NULL);
    for (guint i = 0; i < 2 * 68; i++)
      g_assert (isfinite (xy[i]));
    if (!vp_mesh_points_check (xy, 512, 512, &error)) {
      g_assert (error != NULL && error->message != NULL);
      g_clear_error (&error);
    }
  } else {
    g_assert (error != NULL && error->message != NULL && *error->message != '\0');
    g_assert (g_error_matches (error, VP_ERROR, VP_ERROR_INVALID_ARG));
    g_assert (g_utf8_validate (error->message, -1, NULL));
    g_error_free (error);
  }
  g_free (text);
  return 0;
}
