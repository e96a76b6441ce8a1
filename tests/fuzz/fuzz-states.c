/* libFuzzer target: the state-track reader of `voicepuppet export
 * --from-states` (docs/exports.md, vp_state_track_read_tsv) and the guide it
 * hands the synthesis (vp_state_track_guide: the network's targets, keys on
 * edited frames). Any text gives either a track or a VP_ERROR with a
 * message. A track's states are in range for their parts; each frame's guide
 * values are NaN, finite values from the file, or the keyed state's mean
 * coefficients; and the track written back reads back to the same states. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <glib.h>

#include "core/vp-error.h"
#include "export/vp-track.h"
#include "model/vp-puppet.h"

int LLVMFuzzerTestOneInput (const guint8 *data, size_t size);

static void
check_track (const VpStateTrack *t, const VpPuppet *pp)
{
  guint n = vp_state_track_n_frames (t);
  float *g = t->n_guide > 0 ? g_new (float, t->n_guide) : NULL;

  g_assert (n > 0);
  for (guint i = 0; i < n; i++) {
    const guint32 *s = vp_state_track_states (t, i);

    for (guint p = 0, off = 0; p < pp->n_parts; p++) {
      g_assert (s[p] >= off && s[p] < off + pp->parts[p].n_states);
      off += pp->parts[p].n_states;
    }
    if (g != NULL) {
      g_assert (vp_state_track_guide (t, pp, i, g));
      for (guint a = 0; a < t->n_guide; a++)
        g_assert (isnan (g[a]) || isfinite (g[a]));
      g_assert (vp_state_track_guide (t, NULL, i, g));
    } else {
      float dummy;

      g_assert (!vp_state_track_guide (t, pp, i, &dummy));
    }
  }
  g_free (g);
}

int
LLVMFuzzerTestOneInput (const guint8 *data, size_t size)
{
  static VpPuppet *pp = NULL;   /* the fuzzer's fixture, built once */
  gchar *text;
  GError *error = NULL;
  VpStateTrack *t;

  if (pp == NULL)
    pp = vp_puppet_new_builtin (2);
  if (size > (1 << 16))   /* a track is text of a few lines per frame: keep runs fast */
    return 0;
  text = g_strndup ((const gchar *) data, size);
  t = vp_state_track_read_tsv (text, pp, "fuzz.tsv", &error);
  if (t == NULL) {
    g_assert (error != NULL && error->message != NULL && *error->message != '\0');
    g_assert (error->domain == VP_ERROR);
    g_error_free (error);
  } else {
    g_assert (error == NULL);
    /* frame counts are bounded by the text (a row per frame or a run
     * table's times): skip the write-back of huge run tables */
    check_track (t, pp);
    if (vp_state_track_n_frames (t) <= 20000) {
      char *buf = NULL;
      size_t len = 0;
      FILE *f = open_memstream (&buf, &len);
      VpStateTrack *back;

      g_assert (f != NULL);
      g_assert (vp_state_track_write_tsv (t, pp, f, NULL));
      fclose (f);
      back = vp_state_track_read_tsv (buf, pp, "back.tsv", &error);
      g_assert (back != NULL && error == NULL);
      g_assert (vp_state_track_n_frames (back) == vp_state_track_n_frames (t));
      for (guint i = 0; i < vp_state_track_n_frames (t); i++)
        g_assert (memcmp (vp_state_track_states (back, i), vp_state_track_states (t, i),
                sizeof (guint32) * pp->n_parts) == 0);
      vp_state_track_free (back);
      free (buf);
    }
    vp_state_track_free (t);
  }
  g_free (text);
  return 0;
}
