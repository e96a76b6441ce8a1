/* Tests of lib/face/vp-retarget: the puppet's motion mapped onto another
 * face (similarity, per-feature scale, exaggeration, regions, missing
 * points, head motion, dubbing mode), and with the mesh: no triangle folds
 * even at exaggeration 2. */
#include <math.h>
#include <string.h>
#include <glib.h>

#include "face/vp-layout.h"
#include "face/vp-mesh.h"
#include "face/vp-retarget.h"
#include "face/vp-warp.h"
#include "model/vp-puppet.h"

#define N68 68

static gchar *
data_path (const char *name)
{
  const char *root = g_getenv ("VP_SOURCE_ROOT");

  return g_build_filename (root ? root : ".", "tests", "data", name, NULL);
}

static gboolean
light (void)
{
  return g_getenv ("VP_TEST_LIGHT") != NULL;
}

static VpRetarget *
canonical_retarget (void)
{
  g_autoptr (GError) error = NULL;
  guint ids[N68];
  VpRetarget *rt;

  for (guint i = 0; i < N68; i++)
    ids[i] = i;
  rt = vp_retarget_new (N68, ids, vp_layout_ibug68_mean (), &error);
  g_assert_no_error (error);
  return rt;
}

static const VpRetargetSim target_sim = { 40.0 * 0.98, 40.0 * 0.2, 250.0, 230.0 };

static void
place (const VpRetargetSim *s, const double *in, double *out)
{
  for (guint i = 0; i < N68; i++)
    vp_retarget_sim_apply (s, in[2 * i], in[2 * i + 1], &out[2 * i], &out[2 * i + 1]);
}

static void
test_similarity (void)
{
  const double *m = vp_layout_ibug68_mean ();
  double t[2 * N68];
  VpRetargetSim fit, inv;

  place (&target_sim, m, t);
  g_assert_true (vp_retarget_sim_fit (m, t, NULL, N68, &fit));
  g_assert_cmpfloat (fabs (fit.a - target_sim.a), <, 1e-9);
  g_assert_cmpfloat (fabs (fit.b - target_sim.b), <, 1e-9);
  g_assert_cmpfloat (fabs (fit.tx - target_sim.tx), <, 1e-9);
  g_assert_cmpfloat (fabs (fit.ty - target_sim.ty), <, 1e-9);
  g_assert_true (vp_retarget_sim_invert (&fit, &inv));
  for (guint i = 0; i < N68; i++) {
    double x, y;

    vp_retarget_sim_apply (&inv, t[2 * i], t[2 * i + 1], &x, &y);
    g_assert_cmpfloat (fabs (x - m[2 * i]), <, 1e-9);
    g_assert_cmpfloat (fabs (y - m[2 * i + 1]), <, 1e-9);
  }
  /* degenerate */
  {
    double same[2 * N68];

    for (guint i = 0; i < 2 * N68; i++)
      same[i] = 3;
    g_assert_false (vp_retarget_sim_fit (same, t, NULL, N68, &fit));
  }
}

static void
test_errors (void)
{
  g_autoptr (GError) error = NULL;
  guint ids[3] = { 1, 2, 2 };
  double mean[6] = { 0, 0, 1, 0, 0, 1 };

  g_assert_null (vp_retarget_new (3, ids, mean, &error));
  g_assert_nonnull (strstr (error->message, "repeated"));
  g_clear_error (&error);
  ids[2] = 68;
  g_assert_null (vp_retarget_new (3, ids, mean, &error));
  g_assert_nonnull (error);
  g_clear_error (&error);
  g_assert_null (vp_retarget_new (2, ids, mean, &error));
  g_assert_nonnull (error);
  g_clear_error (&error);
  ids[2] = 3;
  mean[3] = NAN;
  g_assert_null (vp_retarget_new (3, ids, mean, &error));
  g_assert_nonnull (error);
  g_clear_error (&error);
  mean[3] = 0;
  mean[2] = 0;
  mean[5] = 0;
  g_assert_null (vp_retarget_new (3, ids, mean, &error));
  g_assert_nonnull (strstr (error->message, "degenerate"));
}

/* A target that is the puppet's mean face under a similarity: the puppet's
 * frame maps straight through (feature scales are 1). */
static void
test_similar_target (void)
{
  g_autoptr (VpRetarget) rt = canonical_retarget ();
  const double *m = vp_layout_ibug68_mean ();
  double target[2 * N68], moved[2 * N68], want[2 * N68], dst[2 * N68], head[6];
  float pts[2 * N68];
  VpRetargetConfig cfg;
  GRand *rand = g_rand_new_with_seed (1);

  place (&target_sim, m, target);
  g_assert_true (vp_retarget_set_target (rt, target));
  vp_retarget_config_init (&cfg);
  for (guint i = 0; i < 2 * N68; i++) {
    pts[i] = (float) (m[i] + g_rand_double_range (rand, -0.05, 0.05));
    moved[i] = pts[i];
  }
  place (&target_sim, moved, want);
  vp_retarget_apply (rt, &cfg, pts, NULL, dst, head);
  for (guint i = 0; i < 2 * N68; i++) {
    /* lips and lids may be kept from crossing; the others map exactly */
    guint id = i / 2;

    if ((id >= 61 && id <= 67 && id != 64) || (id >= 37 && id <= 47 && id != 39 && id != 42
            && id != 45))
      continue;
    g_assert_cmpfloat (fabs (dst[i] - want[i]), <, 1e-3);
  }
  g_assert_cmpfloat (head[0], ==, 1.0);
  g_assert_cmpfloat (head[2], ==, 0.0);

  /* rest pose: the target itself */
  for (guint i = 0; i < 2 * N68; i++)
    pts[i] = (float) m[i];
  vp_retarget_apply (rt, &cfg, pts, NULL, dst, NULL);
  for (guint i = 0; i < 2 * N68; i++)
    g_assert_cmpfloat (fabs (dst[i] - target[i]), <, 1e-3);
  vp_retarget_apply (rt, &cfg, NULL, NULL, dst, NULL);
  g_assert_cmpmem (dst, sizeof (dst), target, sizeof (target));
  g_rand_free (rand);
}

/* Exaggeration scales the displacement; regions select the points that move. */
static void
test_exaggeration_regions (void)
{
  g_autoptr (VpRetarget) rt = canonical_retarget ();
  const double *m = vp_layout_ibug68_mean ();
  double target[2 * N68], d1[2 * N68], d2[2 * N68];
  float pts[2 * N68];
  VpRetargetConfig cfg;

  place (&target_sim, m, target);
  vp_retarget_set_target (rt, target);
  vp_retarget_config_init (&cfg);
  for (guint i = 0; i < N68; i++) {
    pts[2 * i] = (float) (m[2 * i] + 0.01);
    pts[2 * i + 1] = (float) (m[2 * i + 1] + 0.02);
  }
  vp_retarget_apply (rt, &cfg, pts, NULL, d1, NULL);
  cfg.exaggeration = 2.0;
  vp_retarget_apply (rt, &cfg, pts, NULL, d2, NULL);
  for (guint i = 0; i < 2 * N68; i++)
    g_assert_cmpfloat (fabs ((d2[i] - target[i]) - 2 * (d1[i] - target[i])), <, 1e-3);

  cfg.exaggeration = 1.0;
  cfg.regions = VP_REGIONS_MOUTH;
  vp_retarget_apply (rt, &cfg, pts, NULL, d1, NULL);
  for (guint i = 0; i < N68; i++) {
    gboolean moved = d1[2 * i] != target[2 * i] || d1[2 * i + 1] != target[2 * i + 1];

    g_assert_true (moved == (i >= 48));
  }
  cfg.regions = VP_REGIONS_LOWER;
  vp_retarget_apply (rt, &cfg, pts, NULL, d1, NULL);
  for (guint i = 0; i < N68; i++) {
    gboolean moved = d1[2 * i] != target[2 * i] || d1[2 * i + 1] != target[2 * i + 1];

    g_assert_true (moved == (i >= 48 || i <= 16));
  }
}

/* A mouth 1.5 times as wide on the target moves 1.5 times as far sideways;
 * eyes half as open close with half the motion. */
static void
test_feature_scale (void)
{
  g_autoptr (VpRetarget) rt = canonical_retarget ();
  const double *m = vp_layout_ibug68_mean ();
  double shape[2 * N68], target[2 * N68], dst[2 * N68];
  float pts[2 * N68];
  VpRetargetConfig cfg;
  VpRetargetSim sim;
  double mcx = 0, ecy = 0, s;

  memcpy (shape, m, sizeof (shape));
  for (guint i = 48; i < 68; i++)
    mcx += m[2 * i] / 20;
  for (guint i = 48; i < 68; i++)
    shape[2 * i] = mcx + 1.5 * (m[2 * i] - mcx);
  for (guint i = 36; i < 42; i++)
    ecy += m[2 * i + 1] / 6;
  for (guint i = 36; i < 42; i++)
    shape[2 * i + 1] = ecy + 0.5 * (m[2 * i + 1] - ecy);
  place (&target_sim, shape, target);
  g_assert_true (vp_retarget_set_target (rt, target));
  vp_retarget_similarity (rt, &sim);
  s = hypot (sim.a, sim.b);
  vp_retarget_config_init (&cfg);
  for (guint i = 0; i < 2 * N68; i++)
    pts[i] = (float) m[i];
  pts[2 * 54] += 0.05f;          /* mouth corner outwards */
  pts[2 * 37 + 1] += 0.04f;      /* upper lid down */
  vp_retarget_apply (rt, &cfg, pts, NULL, dst, NULL);
  {
    double dx = dst[2 * 54] - target[2 * 54], dy = dst[2 * 54 + 1] - target[2 * 54 + 1];
    double lx = dst[2 * 37] - target[2 * 37], ly = dst[2 * 37 + 1] - target[2 * 37 + 1];
    double along = hypot (dx, dy) / s, lid = hypot (lx, ly) / s;

    g_test_message ("mouth corner moved %.4f (puppet 0.05), lid %.4f (puppet 0.04)", along, lid);
    g_assert_cmpfloat (fabs (along - 1.5 * 0.05), <, 0.01);
    g_assert_cmpfloat (lid, <, 0.04 * 0.7);
    g_assert_cmpfloat (lid, >, 0.04 * 0.3);
  }
  cfg.region_scale = FALSE;
  vp_retarget_apply (rt, &cfg, pts, NULL, dst, NULL);
  g_assert_cmpfloat (fabs (hypot (dst[2 * 54] - target[2 * 54], dst[2 * 54 + 1] - target[2 * 54 + 1]) / s
          - 0.05), <, 1e-3);
}

/* A puppet with the paper's 26 points moves the 42 others with their
 * neighbours. */
static void
test_missing_points (void)
{
  g_autoptr (GError) error = NULL;
  const double *m = vp_layout_ibug68_mean ();
  guint ids[N68], n = vp_layout_subset ("paper26", ids);
  double mean[2 * N68], target[2 * N68], dst[2 * N68];
  float pts[2 * N68];
  g_autoptr (VpRetarget) rt = NULL;
  VpRetargetConfig cfg;
  gboolean has49 = FALSE;

  g_assert_cmpuint (n, ==, 26);
  for (guint k = 0; k < n; k++) {
    mean[2 * k] = m[2 * ids[k]];
    mean[2 * k + 1] = m[2 * ids[k] + 1];
    pts[2 * k] = (float) mean[2 * k];
    pts[2 * k + 1] = (float) mean[2 * k + 1];
    /* the lower lip down */
    if (ids[k] >= 56 && ids[k] <= 58)
      pts[2 * k + 1] += 0.1f;
    has49 |= ids[k] == 55;
  }
  g_assert_false (has49);
  rt = vp_retarget_new (n, ids, mean, &error);
  g_assert_no_error (error);
  for (guint i = 0; i < 2 * N68; i++)
    g_assert_cmpfloat (fabs (vp_retarget_mean68 (rt)[i] - m[i]), <, 1e-9);
  place (&target_sim, m, target);
  vp_retarget_set_target (rt, target);
  vp_retarget_config_init (&cfg);
  vp_retarget_apply (rt, &cfg, pts, NULL, dst, NULL);
  /* 55 and 59 (missing, next to 56 and 58) move down too, less than 57 */
  {
    double d57 = hypot (dst[2 * 57] - target[2 * 57], dst[2 * 57 + 1] - target[2 * 57 + 1]);
    double d55 = hypot (dst[2 * 55] - target[2 * 55], dst[2 * 55 + 1] - target[2 * 55 + 1]);
    double d20 = hypot (dst[2 * 20] - target[2 * 20], dst[2 * 20 + 1] - target[2 * 20 + 1]);

    g_assert_cmpfloat (d55, >, 0.3 * d57);
    g_assert_cmpfloat (d20, <, 1e-4);
  }
}

/* Head motion: the pose relative to the first frame turns, scales and
 * shifts the face about its centre. */
static void
test_head_motion (void)
{
  g_autoptr (VpRetarget) rt = canonical_retarget ();
  const double *m = vp_layout_ibug68_mean ();
  double target[2 * N68], dst[2 * N68], head[6];
  float pose0[4] = { 100, 50, 2.0f, 0.1f }, pose1[4] = { 100, 52, 2.0f, 0.3f };
  VpRetargetConfig cfg;
  double cx = 0, cy = 0, angle;

  place (&target_sim, m, target);
  vp_retarget_set_target (rt, target);
  vp_retarget_config_init (&cfg);
  cfg.head_motion = TRUE;
  vp_retarget_apply (rt, &cfg, NULL, pose0, dst, head);
  g_assert_cmpfloat (head[0], ==, 1.0);
  g_assert_cmpmem (dst, sizeof (dst), target, sizeof (target));
  vp_retarget_apply (rt, &cfg, NULL, pose1, dst, head);
  /* rotation by 0.2 rad */
  angle = atan2 (head[3], head[0]);
  g_assert_cmpfloat (fabs (angle - 0.2), <, 1e-6);
  /* translation: 2 px at scale 2 = 1 face unit down, in the target's scale */
  for (guint i = 0; i < N68; i++) {
    cx += (dst[2 * i] - target[2 * i]) / N68;
    cy += (dst[2 * i + 1] - target[2 * i + 1]) / N68;
  }
  g_test_message ("head moved the face centre by (%.2f, %.2f)", cx, cy);
  g_assert_cmpfloat (fabs (cy - hypot (target_sim.a, target_sim.b)), <, 0.5);
  g_assert_cmpfloat (fabs (cx), <, 0.5);
  /* without head motion nothing turns */
  cfg.head_motion = FALSE;
  vp_retarget_apply (rt, &cfg, NULL, pose1, dst, head);
  g_assert_cmpfloat (head[0], ==, 1.0);
  /* a new stream takes a new reference */
  cfg.head_motion = TRUE;
  vp_retarget_reset_head (rt);
  vp_retarget_apply (rt, &cfg, NULL, pose1, dst, head);
  g_assert_cmpfloat (head[0], ==, 1.0);
}

/* Dubbing: the tracked face keeps its pose and its own upper face; the
 * selected regions take the running rest shape plus the puppet's motion. */
static void
test_video_mode (void)
{
  g_autoptr (VpRetarget) rt = canonical_retarget ();
  const double *m = vp_layout_ibug68_mean ();
  double actor[2 * N68], shape[2 * N68], dst[2 * N68], src[2 * N68];
  float pts[2 * N68], actorf[2 * N68];
  VpRetargetConfig cfg;
  GRand *rand = g_rand_new_with_seed (5);
  guint frames = light () ? 60 : 400;
  double max_dev = 0;

  vp_retarget_config_init (&cfg);
  cfg.regions = VP_REGIONS_LOWER;
  for (guint t = 0; t < frames; t++) {
    /* the actor talks (jaw and lips move) and moves the head */
    VpRetargetSim s = { 50 * cos (0.01 * t), 50 * sin (0.01 * t), 300 + t * 0.2, 200 };
    double open = 0.08 * sin (t * 0.7);

    memcpy (shape, m, sizeof (shape));
    for (guint i = 0; i < N68; i++)
      if ((i >= 5 && i <= 11) || (i >= 55 && i <= 59) || (i >= 65 && i <= 67))
        shape[2 * i + 1] += open + g_rand_double_range (rand, -0.005, 0.005);
    place (&s, shape, actor);
    for (guint i = 0; i < 2 * N68; i++)
      actorf[i] = (float) actor[i];
    g_assert_true (vp_retarget_apply_video (rt, &cfg, actorf, NULL, src, dst));
    for (guint i = 0; i < 2 * N68; i++)
      g_assert_cmpfloat (src[i], ==, actorf[i]);
    for (guint i = 17; i < 48; i++) {
      g_assert_cmpfloat (dst[2 * i], ==, actorf[2 * i]);
      g_assert_cmpfloat (dst[2 * i + 1], ==, actorf[2 * i + 1]);
    }
    if (t > frames / 2) {
      /* the lower face holds still at the mean shape (placed by this frame) */
      double want_x, want_y;

      vp_retarget_sim_apply (&s, m[2 * 57], m[2 * 57 + 1], &want_x, &want_y);
      max_dev = MAX (max_dev, hypot (dst[2 * 57] - want_x, dst[2 * 57 + 1] - want_y));
    }
  }
  g_test_message ("rest lower lip within %.2f px of the actor's mean shape", max_dev);
  g_assert_cmpfloat (max_dev, <, 1.0);
  /* with the puppet's motion */
  for (guint i = 0; i < 2 * N68; i++)
    pts[i] = (float) m[i];
  pts[2 * 57 + 1] += 0.1f;
  g_assert_true (vp_retarget_apply_video (rt, &cfg, actorf, pts, src, dst));
  {
    VpRetargetSim s;
    double want_x, want_y;

    vp_retarget_similarity (rt, &s);
    vp_retarget_sim_apply (&s, m[2 * 57], m[2 * 57 + 1] + 0.1, &want_x, &want_y);
    g_assert_cmpfloat (hypot (dst[2 * 57] - want_x, dst[2 * 57 + 1] - want_y), <, 1.5);
  }
  /* degenerate observation */
  for (guint i = 0; i < 2 * N68; i++) {
    actor[i] = 7;
    actorf[i] = 7;
  }
  g_assert_false (vp_retarget_apply_video (rt, &cfg, actorf, pts, src, dst));
  g_assert_cmpmem (dst, sizeof (dst), actor, sizeof (actor));
  actorf[3] = NAN;
  g_assert_false (vp_retarget_apply_video (rt, &cfg, actorf, pts, src, dst));
  vp_retarget_reset_actor (rt);
  g_rand_free (rand);
}

/* The built-in puppet driven far (±3 sd on every mode, exaggeration 2) onto
 * the astronaut: retargeting keeps lips and lids apart, the mesh's unfold
 * leaves no folded triangle, and the warped mesh covers the frame exactly
 * once. */
static void
test_no_folds_exaggeration_2 (void)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *path = data_path ("astronaut.points");
  g_autoptr (VpPuppet) puppet = vp_puppet_new_builtin (1);
  g_autoptr (VpRetarget) rt = NULL;
  g_autoptr (VpMesh) mesh = NULL;
  double rest[2 * N68], *dst, head[6], min_kept = 1.0;
  float *pts;
  guint8 *count = g_new (guint8, 512 * 512);
  VpRetargetConfig cfg;
  GRand *rand = g_rand_new_with_seed (2);
  guint trials = light () ? 8 : 60, folds_before = 0, frames_limited = 0;

  g_assert_true (vp_mesh_points_load (path, rest, &error));
  g_assert_true (vp_puppet_validate (puppet, &error));
  rt = vp_retarget_new (puppet->n_points, puppet->point_ids, puppet->mean_face, &error);
  g_assert_no_error (error);
  g_assert_true (vp_retarget_set_target (rt, rest));
  mesh = vp_mesh_new (rest, 512, 512, &error);
  g_assert_no_error (error);
  dst = g_new (double, 2 * mesh->n_vertices);
  pts = g_new (float, 2 * puppet->n_points);
  vp_retarget_config_init (&cfg);
  cfg.exaggeration = 2.0;
  for (guint k = 0; k < trials; k++) {
    const VpPuppetPart *part = &puppet->parts[0];
    double c[16] = { 0 };
    const double *coeffs[1] = { c };
    guint f;
    double kept;

    for (guint j = 0; j < part->n_pc; j++)
      c[j] = part->basis_sd[j] * (k % 4 == 0 ? (j % 2 ? 3 : -3) : g_rand_double_range (rand, -3, 3));
    vp_puppet_points (puppet, coeffs, 1.0, pts);
    vp_retarget_apply (rt, &cfg, pts, NULL, dst, head);
    vp_mesh_place_extra (mesh, head, dst);
    f = vp_mesh_count_folds (mesh, dst, VP_MESH_MIN_AREA_RATIO);
    folds_before += f;
    kept = vp_mesh_unfold (mesh, mesh->rest, dst, VP_MESH_MIN_AREA_RATIO);
    frames_limited += kept < 1.0;
    min_kept = MIN (min_kept, kept);
    g_assert_cmpuint (vp_mesh_count_folds (mesh, dst, VP_MESH_MIN_AREA_RATIO), ==, 0);
    /* orientation preserved: every non-collapsible triangle keeps a positive area */
    for (guint t = 0; t < mesh->n_triangles; t++) {
      const guint *tri = mesh->triangles + 3 * t;
      double a = (dst[2 * tri[1]] - dst[2 * tri[0]]) * (dst[2 * tri[2] + 1] - dst[2 * tri[0] + 1])
          - (dst[2 * tri[1] + 1] - dst[2 * tri[0] + 1]) * (dst[2 * tri[2]] - dst[2 * tri[0]]);

      if (!mesh->collapsible[t])
        g_assert_cmpfloat (a, >, 0);
    }
    if (k < 10 || !light ()) {
      memset (count, 0, 512 * 512);
      vp_warp_coverage (dst, mesh->triangles, mesh->n_triangles, 512, 512, count);
      for (guint i = 0; i < 512 * 512; i++)
        if (count[i] != 1)
          g_error ("trial %u: pixel (%u, %u) covered %u times", k, i % 512, i / 512, count[i]);
    }
  }
  g_test_message ("%u frames at exaggeration 2: %u folded triangles before unfolding, "
      "%u frames limited, smallest motion kept %.2f", trials, folds_before, frames_limited,
      min_kept);
  g_free (pts);
  g_free (dst);
  g_free (count);
  g_rand_free (rand);
}

/* The standard mean face by default; describe() gives back pose and shape. */
static void
test_default_mean_and_describe (void)
{
  g_autoptr (GError) error = NULL;
  guint ids[N68], n = vp_layout_subset ("mouth", ids);
  g_autoptr (VpRetarget) rt = vp_retarget_new (n, ids, NULL, &error);
  g_autoptr (VpRetarget) full = canonical_retarget ();
  const double *m = vp_layout_ibug68_mean ();
  double target[2 * N68];
  float pose[4], pts[2 * N68], img[2 * N68];
  gint box[4];

  g_assert_no_error (error);
  for (guint i = 0; i < 2 * N68; i++)
    g_assert_cmpfloat (fabs (vp_retarget_mean68 (rt)[i] - m[i]), <, 1e-9);
  place (&target_sim, m, target);
  vp_retarget_describe (full, target, pose, pts, img, box);
  g_assert_cmpfloat (fabs (pose[0] - target_sim.tx), <, 1e-3);
  g_assert_cmpfloat (fabs (pose[1] - target_sim.ty), <, 1e-3);
  g_assert_cmpfloat (fabs (pose[2] - hypot (target_sim.a, target_sim.b)), <, 1e-3);
  g_assert_cmpfloat (fabs (pose[3] - atan2 (target_sim.b, target_sim.a)), <, 1e-5);
  for (guint i = 0; i < 2 * N68; i++) {
    g_assert_cmpfloat (fabs (pts[i] - m[i]), <, 1e-5);
    g_assert_cmpfloat (img[i], ==, (float) target[i]);
  }
  for (guint i = 0; i < N68; i++) {
    g_assert_cmpfloat (target[2 * i], >=, box[0]);
    g_assert_cmpfloat (target[2 * i], <=, box[0] + box[2]);
    g_assert_cmpfloat (target[2 * i + 1], >=, box[1]);
    g_assert_cmpfloat (target[2 * i + 1], <=, box[1] + box[3]);
  }
}

int
main (int argc, char **argv)
{
  g_test_init (&argc, &argv, NULL);
  g_test_add_func ("/face-retarget/similarity", test_similarity);
  g_test_add_func ("/face-retarget/errors", test_errors);
  g_test_add_func ("/face-retarget/similar-target", test_similar_target);
  g_test_add_func ("/face-retarget/exaggeration-regions", test_exaggeration_regions);
  g_test_add_func ("/face-retarget/feature-scale", test_feature_scale);
  g_test_add_func ("/face-retarget/missing-points", test_missing_points);
  g_test_add_func ("/face-retarget/head-motion", test_head_motion);
  g_test_add_func ("/face-retarget/video-mode", test_video_mode);
  g_test_add_func ("/face-retarget/no-folds-exaggeration-2", test_no_folds_exaggeration_2);
  g_test_add_func ("/face-retarget/default-mean-and-describe", test_default_mean_and_describe);
  return g_test_run ();
}
