/* libFuzzer target: the puppet loader must reject any byte string cleanly.
 *
 * Inputs starting with 'P' are taken as a *payload*: the target wraps them
 * in a valid header (magic, version, length, SHA-256) so the fuzzer gets
 * past the checksum and exercises the GVariant decoding and validation.
 * Any other input is loaded as a whole file. A puppet that loads is then
 * run: its analyzer (which reads the voice config's context front end and
 * voice network) on a few frames, and the synthesizer with the guide. */
#include <string.h>
#include <glib.h>

#include "model/vp-analyzer.h"
#include "model/vp-puppet.h"
#include "model/vp-synthesizer.h"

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
    VpAnalyzer *an = vp_analyzer_new (p, VP_DECODER_WHOLE, TRUE, 0);
    guint V = vp_analyzer_input_dims (an), G = vp_analyzer_guide_dims (an);
    guint K = vp_analyzer_n_states (an), P = vp_analyzer_n_parts (an);
    VpSynthesizerConfig sc = { p->fps_n, p->fps_d, p->fps_n, p->fps_d, VP_DECODER_WHOLE, TRUE, 1.0 };
    VpSynthesizer *sy = vp_synthesizer_new (p, &sc, NULL);
    float *x = g_new0 (float, MAX (V, 1)), *post = g_new (float, MAX (K, 1));
    float *guide = g_new0 (float, MAX (G, 1)), *pts = g_new (float, 2 * (gsize) p->n_points);
    guint32 *st = g_new (guint32, MAX (P, 1));
    double *prec = g_new (double, MAX (G, 1));
    VpSynthFrame fr;

    if (sy != NULL && G > 0 && G == vp_synthesizer_guide_dims (sy)
        && vp_puppet_guide_precision (p, -1, prec))
      vp_synthesizer_set_guide (sy, prec);
    for (guint t = 0; t < 12; t++) {
      x[t % MAX (V, 1)] = (float) t;
      vp_analyzer_push (an, x);
    }
    vp_analyzer_finish (an);
    while (vp_analyzer_pop_guided (an, st, post, G > 0 ? guide : NULL))
      if (sy != NULL)
        vp_synthesizer_push_guided (sy, st, post, guide, NULL);
    if (sy != NULL) {
      vp_synthesizer_finish (sy, NULL);
      while (vp_synthesizer_pop (sy, &fr, pts))
        ;
      vp_synthesizer_free (sy);
    }
    vp_analyzer_free (an);
    g_free (x);
    g_free (post);
    g_free (guide);
    g_free (pts);
    g_free (st);
    g_free (prec);
    g_bytes_unref (again);
    vp_puppet_free (p);
  } else {
    g_assert (error != NULL && error->message != NULL);
    g_error_free (error);
  }
  return 0;
}
