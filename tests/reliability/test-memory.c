/* voicepuppet reliability — flat memory over long input (issue 9,
 * docs/reliability.md "Memory"): minutes of audio through appsrc !
 * vpfeatures ! vpviterbi ! vpgeodesic ! fakesink, RSS sampled from
 * /proc/self/statm as the audio goes in; after the warm-up the growth must
 * stay under a bound that a per-frame leak of even a few bytes would break.
 *
 * Default: 10 minutes per configuration (VP_TEST_LIGHT, as under valgrind:
 * 1 minute); VP_RELIABILITY_FULL=1: 60 minutes. The hour with the RSS curve
 * written out is tests/bench/bench-soak. */
#include "vp-rel-util.h"
#include "vp-rel-soak.h"

#if defined(__SANITIZE_ADDRESS__)
#define VP_REL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VP_REL_ASAN 1
#endif
#endif

/* Under valgrind (meson test --setup valgrind) RSS is valgrind's own
 * allocator and translation cache: like ASan's quarantine, it says nothing
 * about our memory (measured: +12 MB in a minute of segment mode). Leaks are
 * what valgrind itself checks there. */
#if defined(__has_include)
#if __has_include(<valgrind/valgrind.h>)
#include <valgrind/valgrind.h>
#define VP_REL_UNDER_VALGRIND() RUNNING_ON_VALGRIND
#endif
#endif
#ifndef VP_REL_UNDER_VALGRIND
#define VP_REL_UNDER_VALGRIND() 0
#endif

static gchar *tmpdir, *puppet_path, *net_puppet_path;

static double
minutes (void)
{
  return vp_rel_full () ? 60.0 : vp_rel_light () ? 1.0 : 10.0;
}

static void
soak_case (const gchar *what, const gchar *chain, gboolean pauses, gboolean faces)
{
  double secs = 60.0 * minutes ();
  gchar *error = NULL;
  GArray *s = vp_rel_soak (chain, pauses, secs, 10.0, &error);
  const VpSoakSample *last;
  gsize peak;
  gssize growth;
  guint64 expect = gst_util_uint64_scale_ceil ((guint64) (secs * VP_REL_RATE), VP_REL_FPS_N,
      (guint64) VP_REL_FPS_D * VP_REL_RATE);

  fail_unless (s != NULL, "%s: %s", what, error);
  last = &g_array_index (s, VpSoakSample, s->len - 1);
  growth = vp_soak_growth_kib (s, 0.25, &peak);
  g_print ("  %s: %.0f s of audio in %.1f s, %" G_GUINT64_FORMAT " frames; RSS %zu KiB at 25 %%, "
      "%zu KiB at the end (%+zd KiB), peak %zu KiB\n", what, last->audio_s, last->wall_s,
      last->frames, g_array_index (s, VpSoakSample, (guint) (0.25 * (s->len - 1))).rss_kib,
      last->rss_kib, growth, peak);
  if (faces)
    fail_unless_equals_uint64 (last->frames, expect);
  /* 8 bytes leaked per frame would be 140 KiB per 10 minutes; allocator
   * noise is a few hundred KiB at most, independent of the length */
#ifdef VP_REL_ASAN
  /* ASan keeps freed blocks in quarantine (256 MB): RSS says nothing here */
  g_print ("  (AddressSanitizer build: the RSS bound is not checked)\n");
#else
  if (VP_REL_UNDER_VALGRIND ())
    g_print ("  (under valgrind: the RSS bound is not checked)\n");
  else
    fail_unless (growth < 1024, "%s: RSS grew %zd KiB after the warm-up", what, growth);
#endif
  g_array_unref (s);
}

GST_START_TEST (test_memory_segment_mode)
{
  g_autofree gchar *chain = vp_rel_soak_chain (puppet_path, "", "");

  /* whole utterances, cut at the pauses (every 6 s) */
  soak_case ("segment mode, pauses", chain, TRUE, TRUE);
}
GST_END_TEST;

GST_START_TEST (test_memory_fixed_lag)
{
  g_autofree gchar *chain = vp_rel_soak_chain (puppet_path, "latency=300", "latency=300");

  /* live configuration, continuous speech without a pause */
  soak_case ("fixed lag 300 ms, no pauses", chain, FALSE, TRUE);
}
GST_END_TEST;

GST_START_TEST (test_memory_network)
{
  g_autofree gchar *seg = vp_rel_soak_chain (net_puppet_path, "", "");
  g_autofree gchar *lag = vp_rel_soak_chain (net_puppet_path, "latency=300", "latency=300");

  /* the voice network's guide queued with the states, in both modes */
  soak_case ("voice network, segment mode, pauses", seg, TRUE, TRUE);
  soak_case ("voice network, fixed lag 300 ms, no pauses", lag, FALSE, TRUE);
}
GST_END_TEST;

GST_START_TEST (test_memory_all_features)
{
  /* every analyser of the front end (LPC, cepstra, RASTA-PLP, PLP, formants, bands) */
  soak_case ("vpfeatures kinds=all", "vpfeatures kinds=lpc+lpc-cepstra+rasta-plp+plp+formants+bands",
      TRUE, FALSE);
}
GST_END_TEST;

static void
setup (void)
{
  g_autoptr (VpPuppet) pp = vp_rel_bands_puppet (1);

  tmpdir = vp_rel_tmpdir ();
  puppet_path = g_build_filename (tmpdir, "bands.puppet", NULL);
  vp_rel_save (pp, puppet_path);
  {
    g_autoptr (VpPuppet) net = vp_rel_networked_puppet (1);

    net_puppet_path = g_build_filename (tmpdir, "network.puppet", NULL);
    vp_rel_save (net, net_puppet_path);
  }
}

static void
teardown (void)
{
  vp_rel_rmtree (tmpdir);
  g_clear_pointer (&tmpdir, g_free);
  g_clear_pointer (&puppet_path, g_free);
  g_clear_pointer (&net_puppet_path, g_free);
}

static Suite *
memory_suite (void)
{
  Suite *s = suite_create ("memory");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_set_timeout (tc, 600);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_memory_segment_mode);
  tcase_add_test (tc, test_memory_fixed_lag);
  tcase_add_test (tc, test_memory_network);
  tcase_add_test (tc, test_memory_all_features);
  return s;
}

GST_CHECK_MAIN (memory);
