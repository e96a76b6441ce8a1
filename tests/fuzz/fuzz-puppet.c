/* libFuzzer target: the puppet loader must reject any byte string cleanly. */
#include <glib.h>

#include "model/vp-puppet.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  g_autoptr (GBytes) bytes = g_bytes_new (data, size);
  GError *error = NULL;
  VpPuppet *p = vp_puppet_load_bytes (bytes, &error);

  if (p != NULL) {
    /* whatever loads must serialise again */
    GBytes *again = vp_puppet_serialize (p);

    g_bytes_unref (again);
    vp_puppet_free (p);
  } else {
    g_assert (error != NULL && error->message != NULL);
    g_error_free (error);
  }
  return 0;
}
