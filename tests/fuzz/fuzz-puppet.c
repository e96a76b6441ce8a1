/* libFuzzer target: the puppet loader must reject any byte string cleanly.
 *
 * Inputs starting with 'P' are taken as a *payload*: the target wraps them
 * in a valid header (magic, version, length, SHA-256) so the fuzzer gets
 * past the checksum and exercises the GVariant decoding and validation.
 * Any other input is loaded as a whole file. */
#include <string.h>
#include <glib.h>

#include "model/vp-puppet.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

static GBytes *
wrap_payload (const guint8 *payload, gsize len)
{
  guint8 *buf = g_malloc0 (VP_PUPPET_HEADER_SIZE + len);
  g_autoptr (GChecksum) sum = g_checksum_new (G_CHECKSUM_SHA256);
  gsize dlen = 32;
  guint32 version = GUINT32_TO_LE (VP_PUPPET_VERSION);
  guint64 length = GUINT64_TO_LE ((guint64) len);

  memcpy (buf, VP_PUPPET_MAGIC, 8);
  memcpy (buf + 8, &version, 4);
  memcpy (buf + 16, &length, 8);
  if (len > 0)
    memcpy (buf + VP_PUPPET_HEADER_SIZE, payload, len);
  g_checksum_update (sum, payload, len);
  g_checksum_get_digest (sum, buf + 24, &dlen);
  return g_bytes_new_take (buf, VP_PUPPET_HEADER_SIZE + len);
}

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  g_autoptr (GBytes) bytes = NULL;
  GError *error = NULL;
  VpPuppet *p;

  if (size > 0 && data[0] == 'P')
    bytes = wrap_payload (data + 1, size - 1);
  else
    bytes = g_bytes_new (data, size);
  p = vp_puppet_load_bytes (bytes, &error);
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
