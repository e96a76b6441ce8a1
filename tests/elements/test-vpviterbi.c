/* voicepuppet — GstHarness tests of vpviterbi. */
#include "vp-test-util.h"

#include <math.h>
#include <string.h>
#include <glib/gstdio.h>

#include "model/vp-analyzer.h"
#include "vp-common.h"

#define FPS_N 30000
#define FPS_D 1001
#define FEATURE_CAPS "application/x-vp-features,format=F32LE,n-dims=8,framerate=30000/1001"

/* Reference: Viterbi of the puppet's vocal HMM straight from the library,
 * the log-likelihoods weighted by kappa. */
static guint *
reference_path_scaled (const VpPuppet *pp, const float *feat, guint T, double kappa)
{
  guint v = pp->voice_dims, k = pp->parts[0].hmm->n_states;
  g_autofree double *z = g_new (double, (gsize) T * v);
  g_autofree double *logb = g_new (double, (gsize) T * k);
  guint *path = g_new (guint, T);

  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < v; i++)
      z[t * v + i] = (feat[t * v + i] - pp->voice_mean[i]) / pp->voice_std[i];
  vp_gaussian_logpdf_frames (pp->parts[0].voice, k, z, T, logb);
  for (gsize i = 0; i < (gsize) T * k; i++)
    logb[i] *= kappa;
  vp_hmm_viterbi (pp->parts[0].hmm, logb, T, path);
  return path;
}

static guint *
reference_path (const VpPuppet *pp, const float *feat, guint T)
{
  return reference_path_scaled (pp, feat, T, 1.0);
}

static VpPuppet *
builtin (guint parts)
{
  VpPuppet *pp = vp_puppet_new_builtin (parts);

  fail_unless (vp_puppet_validate (pp, NULL));
  return pp;
}

static GPtrArray *
run_viterbi (const gchar *props, const float *feat, guint T)
{
  g_autofree gchar *desc = g_strdup_printf ("vpviterbi puppet=builtin %s", props);
  GstHarness *h = gst_harness_new_parse (desc);
  GPtrArray *out;

  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless_equals_int (vp_test_push_frames (h, feat, T, 8, FPS_N, FPS_D), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = vp_test_pull_all (h);
  gst_harness_teardown (h);
  return out;
}

GST_START_TEST (test_segment_mode_matches_library)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 600;
  g_autofree float *feat = g_new (float, T * 8);
  g_autofree guint *truth = g_new (guint, T);
  g_autofree guint *ref = NULL;
  GPtrArray *out;
  guint agree = 0;

  vp_puppet_sample_voice (pp, 7, T, feat, truth);
  ref = reference_path (pp, feat, T);
  out = run_viterbi ("", feat, T);
  fail_unless_equals_int (out->len, T);
  for (guint t = 0; t < T; t++) {
    GstBuffer *b = g_ptr_array_index (out, t);

    fail_unless_equals_int (vp_test_buffer_state (b, 0), ref[t]);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), vp_frame_to_time (t, FPS_N, FPS_D));
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (b), t);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET_END (b), t + 1);
    fail_unless (GST_BUFFER_DURATION_IS_VALID (b));
    fail_unless_equals_int (gst_buffer_get_size (b), 4);
    agree += ref[t] == truth[t];
  }
  /* the built-in puppet's voice states are well separated */
  fail_unless (agree > 0.9 * T, "Viterbi recovered only %u of %u states", agree, T);
  g_ptr_array_unref (out);
}
GST_END_TEST;

/* emission-scale: the decoder weighs the voice by κ, exactly as Viterbi on
 * κ · ln b; 0 is the puppet's own weight (1 for the built-in puppet). With
 * noisy voice a small κ lets the state machine override the voice, so the
 * path must change. */
GST_START_TEST (test_emission_scale)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 400;
  g_autofree float *feat = g_new (float, T * 8);
  g_autofree guint *ref1 = NULL, *ref02 = NULL;
  g_autoptr (GRand) r = g_rand_new_with_seed (5);
  GPtrArray *out1, *out0, *out02;
  guint differ = 0;
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  gdouble k;

  g_object_get (e, "emission-scale", &k, NULL);
  fail_unless (k == 0.0);
  gst_object_unref (e);
  vp_puppet_sample_voice (pp, 11, T, feat, NULL);
  for (guint i = 0; i < T * 8; i++)
    feat[i] += (float) (1.5 * pp->voice_std[i % 8] * (g_rand_double (r) - 0.5));
  ref1 = reference_path_scaled (pp, feat, T, 1.0);
  ref02 = reference_path_scaled (pp, feat, T, 0.2);
  out1 = run_viterbi ("emission-scale=1", feat, T);
  out0 = run_viterbi ("emission-scale=0", feat, T);
  out02 = run_viterbi ("emission-scale=0.2", feat, T);
  fail_unless_equals_int (out1->len, T);
  fail_unless_equals_int (out0->len, T);
  fail_unless_equals_int (out02->len, T);
  for (guint t = 0; t < T; t++) {
    fail_unless_equals_int (vp_test_buffer_state (g_ptr_array_index (out1, t), 0), ref1[t]);
    fail_unless_equals_int (vp_test_buffer_state (g_ptr_array_index (out0, t), 0), ref1[t]);
    fail_unless_equals_int (vp_test_buffer_state (g_ptr_array_index (out02, t), 0), ref02[t]);
    differ += ref1[t] != ref02[t];
  }
  fail_unless (differ > 0, "κ = 0.2 decoded the same path as κ = 1");
  g_ptr_array_unref (out1);
  g_ptr_array_unref (out0);
  g_ptr_array_unref (out02);
}
GST_END_TEST;

GST_START_TEST (test_output_caps)
{
  GstHarness *h = gst_harness_new_parse ("vpviterbi puppet=builtin-split posteriors=true");
  g_autoptr (VpPuppet) pp = builtin (2);
  g_autofree float *feat = g_new (float, 10 * 8);
  GstCaps *caps;
  VpStatesInfo info;
  GPtrArray *out;

  vp_puppet_sample_voice (pp, 3, 10, feat, NULL);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless_equals_int (vp_test_push_frames (h, feat, 10, 8, FPS_N, FPS_D), GST_FLOW_OK);
  gst_harness_push_event (h, gst_event_new_eos ());
  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (caps != NULL);
  fail_unless (vp_states_info_from_caps (&info, caps));
  fail_unless_equals_int (info.n_states, vp_puppet_total_states (pp));
  fail_unless_equals_int (info.n_parts, 2);
  fail_unless (info.posteriors);
  fail_unless_equals_int (info.fps_n, FPS_N);
  fail_unless_equals_int (info.fps_d, FPS_D);
  gst_caps_unref (caps);

  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, 10);
  for (guint t = 0; t < out->len; t++) {
    GstBuffer *b = g_ptr_array_index (out, t);
    gsize size = gst_buffer_get_size (b);
    g_autofree float *post = g_new (float, info.n_states);
    guint off = 0;

    fail_unless_equals_int (size, vp_states_info_frame_size (&info));
    gst_buffer_extract (b, 2 * sizeof (guint32), post, sizeof (float) * info.n_states);
    for (guint p = 0; p < 2; p++) {
      guint k = pp->parts[p].hmm->n_states, s = vp_test_buffer_state (b, p);
      double sum = 0;

      fail_unless (s >= off && s < off + k, "state %u outside part %u", s, p);
      for (guint j = 0; j < k; j++) {
        fail_unless (post[off + j] >= 0.0f && post[off + j] <= 1.0f);
        sum += post[off + j];
      }
      fail_unless (fabs (sum - 1.0) < 1e-4, "part %u posteriors sum to %g", p, sum);
      off += k;
    }
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_fixed_lag_matches_segment)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 900;
  g_autofree float *feat = g_new (float, T * 8);
  GPtrArray *whole, *lag;
  guint agree = 0;

  vp_puppet_sample_voice (pp, 11, T, feat, NULL);
  whole = run_viterbi ("", feat, T);
  lag = run_viterbi ("latency=1000", feat, T);
  fail_unless_equals_int (whole->len, T);
  fail_unless_equals_int (lag->len, T);
  for (guint t = 0; t < T; t++) {
    GstBuffer *a = g_ptr_array_index (whole, t), *b = g_ptr_array_index (lag, t);

    agree += vp_test_buffer_state (a, 0) == vp_test_buffer_state (b, 0);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (a), GST_BUFFER_PTS (b));
  }
  fail_unless (agree >= 0.99 * T, "fixed lag agrees on %u of %u frames", agree, T);
  g_ptr_array_unref (whole);
  g_ptr_array_unref (lag);
}
GST_END_TEST;

GST_START_TEST (test_fixed_lag_streams_and_reports_latency)
{
  GstHarness *h = gst_harness_new_parse ("vpviterbi puppet=builtin latency=500");
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 100;
  g_autofree float *feat = g_new (float, T * 8);
  GstQuery *q;
  GstClockTime min, max;
  gboolean live;
  guint lag = (guint) ceil (0.5 * FPS_N / FPS_D);   /* 15 frames */

  vp_puppet_sample_voice (pp, 5, T, feat, NULL);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless_equals_int (vp_test_push_frames (h, feat, T, 8, FPS_N, FPS_D), GST_FLOW_OK);
  /* before EOS, everything except the look-ahead has come out */
  fail_unless_equals_int (gst_harness_buffers_received (h), T - lag);

  q = gst_query_new_latency ();
  fail_unless (gst_pad_peer_query (h->sinkpad, q));
  gst_query_parse_latency (q, &live, &min, &max);
  fail_unless_equals_uint64 (min, vp_frame_to_time (lag, FPS_N, FPS_D));
  gst_query_unref (q);

  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_received (h), T);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A puppet with a spliced-context voice front end (voice config
 * "context-*", vp-analyzer.h) built so that its model features are known:
 * 16 raw features per frame (the built-in puppet's 8, then 8 distractors),
 * offsets −2, 0, 3, identity z-score, and a projection that picks the first
 * 8 features of offset 0. The built-in normalisation is the identity, so it
 * must decode the first 8 features exactly as the built-in puppet does,
 * decided 3 frames later in fixed-lag mode. */
static gchar *
context_puppet_file (gchar **dir)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const gint32 off[3] = { -2, 0, 3 };
  double mean[16], sd[16], proj[8 * 3 * 16];
  GVariantDict d;
  gchar *path;

  for (guint i = 0; i < 8; i++)
    fail_unless (pp->voice_mean[i] == 0.0 && pp->voice_std[i] == 1.0);
  for (guint i = 0; i < 16; i++) {
    mean[i] = 0.0;
    sd[i] = 1.0;
  }
  memset (proj, 0, sizeof proj);
  for (guint r = 0; r < 8; r++)
    proj[r * 48 + 16 + r] = 1.0;
  g_variant_dict_init (&d, pp->voice_config);
  g_variant_dict_insert_value (&d, "context-offsets",
      g_variant_new_fixed_array (G_VARIANT_TYPE_INT32, off, 3, sizeof (gint32)));
  g_variant_dict_insert_value (&d, "context-mean",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, mean, 16, sizeof (double)));
  g_variant_dict_insert_value (&d, "context-std",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, sd, 16, sizeof (double)));
  g_variant_dict_insert_value (&d, "context-projection",
      g_variant_new_fixed_array (G_VARIANT_TYPE_DOUBLE, proj, 8 * 48, sizeof (double)));
  g_clear_pointer (&pp->voice_config, g_variant_unref);
  pp->voice_config = g_variant_ref_sink (g_variant_dict_end (&d));
  *dir = g_dir_make_tmp ("vp-vpviterbi-XXXXXX", NULL);
  fail_unless (*dir != NULL);
  path = g_build_filename (*dir, "context.puppet", NULL);
  fail_unless (vp_puppet_save (pp, path, NULL));
  return path;
}

#define CONTEXT_CAPS "application/x-vp-features,format=F32LE,n-dims=16,framerate=30000/1001"

GST_START_TEST (test_context_puppet)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  g_autofree gchar *dir = NULL, *path = context_puppet_file (&dir);
  const guint T = 300;
  g_autofree float *feat = g_new (float, T * 8), *wide = g_new (float, T * 16);
  guint lag = (guint) ceil (0.5 * FPS_N / FPS_D);   /* 15 frames */
  g_autoptr (GRand) r = g_rand_new_with_seed (9);

  vp_puppet_sample_voice (pp, 21, T, feat, NULL);
  for (guint t = 0; t < T; t++)
    for (guint i = 0; i < 16; i++)
      wide[t * 16 + i] = i < 8 ? feat[t * 8 + i] : (float) g_rand_double_range (r, -50, 50);
  for (guint mode = 0; mode < 2; mode++) {
    g_autofree gchar *desc = g_strdup_printf ("vpviterbi puppet=%s %s", path,
        mode ? "latency=500" : "");
    GstHarness *h = gst_harness_new_parse (desc);
    GPtrArray *out, *plain = run_viterbi (mode ? "latency=500" : "", feat, T);
    GstCaps *caps;
    GstStructure *st;
    gint dims = 0;

    /* it asks for the 16 raw features, not its 8 model features */
    caps = gst_pad_peer_query_caps (h->srcpad, NULL);
    st = gst_caps_get_structure (caps, 0);
    fail_unless (gst_structure_get_int (st, "n-dims", &dims));
    fail_unless_equals_int (dims, 16);
    gst_caps_unref (caps);
    gst_harness_set_src_caps_str (h, CONTEXT_CAPS);
    fail_unless_equals_int (vp_test_push_frames (h, wide, T, 16, FPS_N, FPS_D), GST_FLOW_OK);
    if (mode == 1) {
      GstQuery *q = gst_query_new_latency ();
      GstClockTime min, max;
      gboolean live;

      /* the look-ahead of offset +3 on top of the 15 frames of latency */
      fail_unless_equals_int (gst_harness_buffers_received (h), T - lag - 3);
      fail_unless (gst_pad_peer_query (h->sinkpad, q));
      gst_query_parse_latency (q, &live, &min, &max);
      fail_unless_equals_uint64 (min, vp_frame_to_time (lag + 3, FPS_N, FPS_D));
      gst_query_unref (q);
    } else {
      fail_unless_equals_int (gst_harness_buffers_received (h), 0);
    }
    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
    out = vp_test_pull_all (h);
    fail_unless_equals_int (out->len, T);
    fail_unless_equals_int (plain->len, T);
    for (guint t = 0; t < T; t++) {
      GstBuffer *a = g_ptr_array_index (out, t), *b = g_ptr_array_index (plain, t);

      fail_unless_equals_int (vp_test_buffer_state (a, 0), vp_test_buffer_state (b, 0));
      fail_unless_equals_uint64 (GST_BUFFER_PTS (a), GST_BUFFER_PTS (b));
    }
    g_ptr_array_unref (out);
    g_ptr_array_unref (plain);
    gst_harness_teardown (h);
  }
  /* the 8 model features are refused, with the count it wants */
  {
    GError *err = vp_test_caps_error ("vpviterbi", path, FEATURE_CAPS);

    fail_unless (err != NULL);
    fail_unless (strstr (err->message, "expects 16 voice features") != NULL, "%s", err->message);
    g_error_free (err);
  }
  g_remove (path);
  g_rmdir (dir);
}
GST_END_TEST;

/* The context puppet with a voice network added (offsets −1, 0, 5: a
 * look-ahead of 5 frames, more than the context's 3; 6 hidden units). */
static gchar *
network_puppet_file (const gchar *dir, guint *G)
{
  g_autofree gchar *src = NULL, *path = g_build_filename (dir, "network.puppet", NULL);
  g_autoptr (VpPuppet) pp = NULL;
  g_autoptr (GRand) r = g_rand_new_with_seed (4);
  const gint32 off[3] = { -1, 0, 5 };
  const guint V = 16, H = 6, Din = 3 * V;
  double mean[16] = { 0 }, sd[16], w1[6 * 48], b1[6], w2[6 * 16], b2[16], om[16], os[16], res[16];
  gchar *tdir = NULL;

  src = context_puppet_file (&tdir);
  pp = vp_puppet_load (src, NULL);
  fail_unless (pp != NULL);
  g_remove (src);
  g_rmdir (tdir);
  g_free (tdir);
  *G = vp_puppet_part_dim (&pp->parts[0]);
  fail_unless (*G <= 16);
  for (guint i = 0; i < V; i++)
    sd[i] = 1.0;
  for (guint i = 0; i < H * Din; i++)
    w1[i] = g_rand_double_range (r, -0.3, 0.3);
  for (guint i = 0; i < H; i++)
    b1[i] = g_rand_double_range (r, -0.1, 0.1);
  for (guint i = 0; i < *G * H; i++)
    w2[i] = g_rand_double_range (r, -0.5, 0.5);
  for (guint a = 0; a < *G; a++) {
    b2[a] = 0.0;
    om[a] = 0.0;
    os[a] = 0.1;
    res[a] = 0.01;
  }
  vp_puppet_set_network (pp, &(VpPuppetNetwork) {
      .n_offsets = 3, .offsets = off, .in_dims = V, .in_mean = mean, .in_std = sd, .hidden = H,
      .outputs = *G, .w1 = w1, .b1 = b1, .w2 = w2, .b2 = b2, .out_mean = om, .out_scale = os,
      .residual = res, .weight = 8.0 });
  fail_unless (vp_puppet_save (pp, path, NULL));
  return g_steal_pointer (&path);
}

static GstClockTime
harness_latency (GstHarness *h)
{
  GstQuery *q = gst_query_new_latency ();
  GstClockTime min, max;
  gboolean live;

  fail_unless (gst_pad_peer_query (h->sinkpad, q));
  gst_query_parse_latency (q, &live, &min, &max);
  gst_query_unref (q);
  return min;
}

/* vpviterbi with a networked puppet: the guide rides after the posteriors
 * (caps field guide), exactly the library analyzer's; its look-ahead is in
 * the latency (also when guide is switched in READY); guide=false sends
 * none and waits only for the context. */
GST_START_TEST (test_network_puppet)
{
  g_autofree gchar *dir = g_dir_make_tmp ("vp-vpviterbi-net-XXXXXX", NULL);
  guint G = 0;
  g_autofree gchar *path = network_puppet_file (dir, &G);
  g_autoptr (VpPuppet) pp = vp_puppet_load (path, NULL);
  const guint T = 200, K = vp_puppet_total_states (pp);
  guint lag = (guint) ceil (0.5 * FPS_N / FPS_D);   /* 15 frames */
  g_autofree float *wide = g_new (float, T * 16), *ref = g_new (float, (gsize) T * G);
  g_autoptr (GRand) r = g_rand_new_with_seed (10);

  fail_unless (pp != NULL);
  for (guint i = 0; i < T * 16; i++)
    wide[i] = (float) g_rand_double_range (r, -2, 2);
  {   /* the library's guide, fixed lag as the element runs it */
    VpAnalyzer *an = vp_analyzer_new (pp, lag, TRUE, 0);
    g_autofree guint32 *st = g_new (guint32, 1);
    g_autofree float *post = g_new (float, K);
    guint n = 0;

    fail_unless_equals_int (vp_analyzer_guide_dims (an), G);
    for (guint t = 0; t < T; t++) {
      vp_analyzer_push (an, wide + t * 16);
      while (vp_analyzer_pop_guided (an, st, post, ref + (gsize) n * G))
        n++;
    }
    vp_analyzer_finish (an);
    while (vp_analyzer_pop_guided (an, st, post, ref + (gsize) n * G))
      n++;
    fail_unless_equals_int (n, T);
    vp_analyzer_free (an);
  }
  for (guint mode = 0; mode < 3; mode++) {
    /* 0: guide on; 1: guide=false; 2: guide=false at READY, then on */
    GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
    GstHarness *h;
    GPtrArray *out;
    GstCaps *caps;
    VpStatesInfo info;
    guint want_guide = mode == 1 ? 0 : G;

    g_object_set (e, "puppet", path, "latency", 500, "posteriors", TRUE, "guide", mode == 0, NULL);
    if (mode == 2) {
      fail_unless (gst_element_set_state (e, GST_STATE_READY) == GST_STATE_CHANGE_SUCCESS);
      g_object_set (e, "guide", TRUE, NULL);
    }
    h = gst_harness_new_with_element (e, "sink", "src");
    if (mode == 2)   /* before caps too, the latency is the one the switch will give */
      fail_unless_equals_uint64 (harness_latency (h), 500 * GST_MSECOND
          + gst_util_uint64_scale (5, (guint64) FPS_D * GST_SECOND, FPS_N));
    gst_harness_set_src_caps_str (h, CONTEXT_CAPS);
    fail_unless_equals_int (vp_test_push_frames (h, wide, T, 16, FPS_N, FPS_D), GST_FLOW_OK);
    caps = gst_pad_get_current_caps (h->sinkpad);
    fail_unless (caps != NULL && vp_states_info_from_caps (&info, caps));
    gst_caps_unref (caps);
    fail_unless_equals_int (info.guide, want_guide);
    fail_unless (info.posteriors);
    /* the look-ahead: the network's 5 frames, or the context's 3 */
    fail_unless_equals_uint64 (harness_latency (h),
        vp_frame_to_time (lag + (want_guide ? 5 : 3), FPS_N, FPS_D));

    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
    out = vp_test_pull_all (h);
    fail_unless_equals_int (out->len, T);
    for (guint t = 0; t < T; t++) {
      GstBuffer *b = g_ptr_array_index (out, t);
      float g[16];

      fail_unless_equals_int (gst_buffer_get_size (b), 4 + 4 * K + 4 * want_guide);
      if (want_guide == 0)
        continue;
      gst_buffer_extract (b, 4 + 4 * K, g, 4 * G);
      fail_unless (memcmp (g, ref + (gsize) t * G, 4 * G) == 0, "frame %u: guide differs", t);
    }
    g_ptr_array_unref (out);
    gst_harness_teardown (h);
    gst_object_unref (e);
  }
  g_remove (path);
  g_rmdir (dir);
}
GST_END_TEST;

GST_START_TEST (test_wrong_dims_fails_negotiation)
{
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  GstHarness *h;
  GstBus *bus;
  GError *err;
  GstCaps *caps;
  float frame[5] = { 0 };

  g_object_set (e, "puppet", "builtin", NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_play (h);
  gst_harness_push_event (h, gst_event_new_stream_start ("test"));
  caps = gst_caps_from_string ("application/x-vp-features,format=F32LE,n-dims=5,framerate=30000/1001");
  /* a sticky event is stored even when refused, so check the error instead */
  gst_harness_push_event (h, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  err = vp_test_pop_error (bus);
  fail_unless (err != NULL);
  fail_unless (g_error_matches (err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION));
  fail_unless (strstr (err->message, "expects 8 voice features") != NULL, "%s", err->message);
  g_error_free (err);
  {
    GstSegment seg;

    gst_segment_init (&seg, GST_FORMAT_TIME);
    gst_harness_push_event (h, gst_event_new_segment (&seg));
  }
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (frame, sizeof frame)),
      GST_FLOW_NOT_NEGOTIATED);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_wrong_framerate_fails_negotiation)
{
  GError *err = vp_test_caps_error ("vpviterbi", "builtin",
      "application/x-vp-features,format=F32LE,n-dims=8,framerate=25/1");

  fail_unless (err != NULL);
  fail_unless (strstr (err->message, "trained at 30000/1001") != NULL, "%s", err->message);
  g_error_free (err);
}
GST_END_TEST;

GST_START_TEST (test_caps_query_offers_puppet_format)
{
  GstHarness *h = gst_harness_new_parse ("vpviterbi puppet=builtin");
  GstCaps *caps;
  const GstStructure *s;
  gint n, fn, fd;

  gst_harness_play (h);
  caps = gst_pad_peer_query_caps (h->srcpad, NULL);
  fail_unless (gst_caps_is_fixed (caps), "%" GST_PTR_FORMAT, caps);
  s = gst_caps_get_structure (caps, 0);
  fail_unless (gst_structure_get_int (s, "n-dims", &n));
  fail_unless_equals_int (n, 8);
  fail_unless (gst_structure_get_fraction (s, "framerate", &fn, &fd));
  fail_unless_equals_int (fn, FPS_N);
  fail_unless_equals_int (fd, FPS_D);
  gst_caps_unref (caps);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_eos_without_data)
{
  GstHarness *h = gst_harness_new_parse ("vpviterbi puppet=builtin");
  GstEvent *ev;
  gboolean saw_eos = FALSE;

  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_received (h), 0);
  while ((ev = gst_harness_try_pull_event (h)) != NULL) {
    saw_eos |= GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
    gst_event_unref (ev);
  }
  fail_unless (saw_eos);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_multi_frame_buffers_without_timestamps)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 120;
  g_autofree float *feat = g_new (float, T * 8);
  GstHarness *h = gst_harness_new_parse ("vpviterbi puppet=builtin");
  GPtrArray *out, *ref;

  vp_puppet_sample_voice (pp, 9, T, feat, NULL);
  ref = run_viterbi ("", feat, T);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  /* 40 frames per buffer, no timestamps: like filesrc blocksize=1280 */
  for (guint t = 0; t < T; t += 40)
    fail_unless_equals_int (gst_harness_push (h,
            gst_buffer_new_memdup (feat + t * 8, 40 * 8 * sizeof (float))), GST_FLOW_OK);
  gst_harness_push_event (h, gst_event_new_eos ());
  out = vp_test_pull_all (h);
  fail_unless_equals_int (out->len, T);
  for (guint t = 0; t < T; t++) {
    GstBuffer *a = g_ptr_array_index (out, t), *b = g_ptr_array_index (ref, t);

    fail_unless_equals_uint64 (GST_BUFFER_PTS (a), vp_frame_to_time (t, FPS_N, FPS_D));
    fail_unless_equals_int (vp_test_buffer_state (a, 0), vp_test_buffer_state (b, 0));
  }
  g_ptr_array_unref (out);
  g_ptr_array_unref (ref);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_partial_frame_is_an_error)
{
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  GstHarness *h;
  GstBus *bus;
  GError *err;
  float junk[5] = { 0 };

  g_object_set (e, "puppet", "builtin", NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (junk, sizeof junk)),
      GST_FLOW_ERROR);
  err = vp_test_pop_error (bus);
  fail_unless (err != NULL && g_error_matches (err, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT));
  g_error_free (err);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_nan_features_warn_and_continue)
{
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  GstHarness *h;
  GstBus *bus;
  GstMessage *msg;
  float frame[8];

  for (guint i = 0; i < 8; i++)
    frame[i] = NAN;
  g_object_set (e, "puppet", "builtin", NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_new_memdup (frame, sizeof frame)),
      GST_FLOW_OK);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_received (h), 1);
  msg = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING);
  fail_unless (msg != NULL);
  gst_message_unref (msg);
  fail_unless (vp_test_pop_error (bus) == NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_missing_puppet_is_resource_error)
{
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  GstBus *bus = vp_test_attach_bus (e);
  GError *err;

  g_object_set (e, "puppet", "/nonexistent/dir/actor.puppet", NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  err = vp_test_pop_error (bus);
  fail_unless (err != NULL);
  fail_unless (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NOT_FOUND),
      "%s", err->message);
  fail_unless (strstr (err->message, "actor.puppet") != NULL);
  g_error_free (err);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
}
GST_END_TEST;

GST_START_TEST (test_segment_stats_message)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 200;
  g_autofree float *feat = g_new (float, T * 8);
  GstElement *e = gst_element_factory_make ("vpviterbi", NULL);
  GstHarness *h;
  GstBus *bus;
  GstMessage *msg;
  const GstStructure *s;
  guint frames = 0;
  gdouble rate = -1, loglik = 0;

  vp_puppet_sample_voice (pp, 21, T, feat, NULL);
  g_object_set (e, "puppet", "builtin", NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  bus = vp_test_attach_bus (e);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  vp_test_push_frames (h, feat, T, 8, FPS_N, FPS_D);
  gst_harness_push_event (h, gst_event_new_eos ());
  msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT);
  fail_unless (msg != NULL);
  s = gst_message_get_structure (msg);
  fail_unless (gst_structure_has_name (s, "vpviterbi"));
  fail_unless (gst_structure_get_uint (s, "frames", &frames));
  fail_unless (gst_structure_get_double (s, "entropy-rate", &rate));
  fail_unless (gst_structure_get_double (s, "log-likelihood", &loglik));
  fail_unless_equals_int (frames, T);
  /* well separated states: the path is nearly certain, but not exactly */
  fail_unless (rate >= 0.0 && rate < 0.2, "entropy rate %g", rate);
  fail_unless (isfinite (loglik) && loglik < 0);
  gst_message_unref (msg);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
  gst_harness_teardown (h);

  /* post-messages=false: the same states, no message */
  {
    GPtrArray *out_on = run_viterbi ("", feat, T), *out_off;
    GstElement *e2 = gst_element_factory_make ("vpviterbi", NULL);
    GstHarness *h2;
    GstBus *bus2;

    g_object_set (e2, "puppet", "builtin", "post-messages", FALSE, NULL);
    h2 = gst_harness_new_with_element (e2, "sink", "src");
    bus2 = vp_test_attach_bus (e2);
    gst_harness_set_src_caps_str (h2, FEATURE_CAPS);
    vp_test_push_frames (h2, feat, T, 8, FPS_N, FPS_D);
    gst_harness_push_event (h2, gst_event_new_eos ());
    out_off = vp_test_pull_all (h2);
    fail_unless (gst_bus_pop_filtered (bus2, GST_MESSAGE_ELEMENT) == NULL);
    fail_unless_equals_int (out_off->len, T);
    fail_unless_equals_int (out_on->len, T);
    for (guint t = 0; t < T; t++)
      fail_unless_equals_int (vp_test_buffer_state (g_ptr_array_index (out_off, t), 0),
          vp_test_buffer_state (g_ptr_array_index (out_on, t), 0));
    g_ptr_array_unref (out_on);
    g_ptr_array_unref (out_off);
    gst_element_set_bus (e2, NULL);
    gst_object_unref (bus2);
    gst_object_unref (e2);
    gst_harness_teardown (h2);
  }
}
GST_END_TEST;

/* A puppet whose voice config names an energy feature is cut into
 * utterances at long silences, each decoded as soon as it ends. */
GST_START_TEST (test_silence_splits_utterances)
{
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 300, cut_start = 100, cut_len = 60;
  g_autofree float *feat = g_new (float, T * 8);
  g_autofree gchar *dir = g_dir_make_tmp ("vp-silence-XXXXXX", NULL);
  g_autofree gchar *path = g_build_filename (dir, "p.puppet", NULL);
  g_autofree gchar *desc = NULL;
  GVariantDict dict;
  GstHarness *h;
  GstEvent *ev;
  guint before_eos, ends = 0;

  g_variant_dict_init (&dict, pp->voice_config);
  g_variant_dict_insert (&dict, "energy-index", "i", 0);
  g_variant_dict_insert (&dict, "silence-threshold", "d", -1.5);
  g_clear_pointer (&pp->voice_config, g_variant_unref);
  pp->voice_config = g_variant_ref_sink (g_variant_dict_end (&dict));
  fail_unless (vp_puppet_validate (pp, NULL));
  fail_unless (vp_puppet_save (pp, path, NULL));

  vp_puppet_sample_voice (pp, 2, T, feat, NULL);
  for (guint t = 0; t < T; t++)   /* loud speech everywhere but the pause */
    feat[t * 8] = (t >= cut_start && t < cut_start + cut_len) ? -3.0f : 3.0f;

  desc = g_strdup_printf ("vpviterbi puppet=%s silence=1000", path);
  h = gst_harness_new_parse (desc);
  gst_harness_set_src_caps_str (h, FEATURE_CAPS);
  fail_unless_equals_int (vp_test_push_frames (h, feat, T, 8, FPS_N, FPS_D), GST_FLOW_OK);
  /* 1000 ms = 30 frames of silence end the first utterance */
  before_eos = gst_harness_buffers_received (h);
  fail_unless_equals_int (before_eos, cut_start + 30);
  while ((ev = gst_harness_try_pull_event (h)) != NULL) {
    ends += vp_event_is_utterance_end (ev);
    gst_event_unref (ev);
  }
  fail_unless_equals_int (ends, 1);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_received (h), T);
  gst_harness_teardown (h);
  g_unlink (path);
  g_rmdir (dir);
}
GST_END_TEST;

/* The end of a segment seek's segment (SEGMENT_DONE) brings out every held
 * frame before it, as EOS does: whole-utterance and fixed-lag decoding, and
 * vpgeodesic after it. */
GST_START_TEST (test_segment_done_drains)
{
  static const gchar *const descs[] = {
    "vpviterbi puppet=builtin", "vpviterbi puppet=builtin latency=500",
    "vpviterbi puppet=builtin latency=500 ! vpgeodesic puppet=builtin latency=500",
    "vpviterbi puppet=builtin ! vpgeodesic puppet=builtin",
  };
  g_autoptr (VpPuppet) pp = builtin (1);
  const guint T = 60;
  g_autofree float *feat = g_new (float, T * 8);

  vp_puppet_sample_voice (pp, 9, T, feat, NULL);
  for (guint k = 0; k < G_N_ELEMENTS (descs); k++) {
    GstHarness *h = gst_harness_new_parse (descs[k]);
    GstEvent *ev, *last = NULL;

    gst_harness_set_src_caps_str (h, FEATURE_CAPS);
    fail_unless_equals_int (vp_test_push_frames (h, feat, T, 8, FPS_N, FPS_D), GST_FLOW_OK);
    fail_unless (gst_harness_push_event (h, gst_event_new_segment_done (GST_FORMAT_TIME,
                vp_frame_to_time (T, FPS_N, FPS_D))));
    fail_unless (gst_harness_buffers_received (h) == T, "%s: %u frames of %u", descs[k],
        gst_harness_buffers_received (h), T);
    while ((ev = gst_harness_try_pull_event (h)) != NULL) {
      if (last != NULL)
        gst_event_unref (last);
      last = ev;
    }
    fail_unless (last != NULL && GST_EVENT_TYPE (last) == GST_EVENT_SEGMENT_DONE, "%s", descs[k]);
    gst_event_unref (last);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

static Suite *
vpviterbi_suite (void)
{
  Suite *s = suite_create ("vpviterbi");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_segment_mode_matches_library);
  tcase_add_test (tc, test_output_caps);
  tcase_add_test (tc, test_emission_scale);
  tcase_add_test (tc, test_fixed_lag_matches_segment);
  tcase_add_test (tc, test_fixed_lag_streams_and_reports_latency);
  tcase_add_test (tc, test_segment_done_drains);
  tcase_add_test (tc, test_network_puppet);
  tcase_add_test (tc, test_context_puppet);
  tcase_add_test (tc, test_wrong_dims_fails_negotiation);
  tcase_add_test (tc, test_wrong_framerate_fails_negotiation);
  tcase_add_test (tc, test_caps_query_offers_puppet_format);
  tcase_add_test (tc, test_eos_without_data);
  tcase_add_test (tc, test_multi_frame_buffers_without_timestamps);
  tcase_add_test (tc, test_partial_frame_is_an_error);
  tcase_add_test (tc, test_nan_features_warn_and_continue);
  tcase_add_test (tc, test_missing_puppet_is_resource_error);
  tcase_add_test (tc, test_segment_stats_message);
  tcase_add_test (tc, test_silence_splits_utterances);
  return s;
}

GST_CHECK_MAIN (vpviterbi);
