/* voicepuppet — benchmark of facewarp's mesh warp (not a test).
 *
 * Frames per second of everything facewarp does per output frame, on one
 * core (single-threaded; the library rows count this thread's CPU time, so
 * other load on the machine does not count), at 640×480, 1280×720 and 1920×1080, in BGRx and I420:
 *
 *  - still:      the astronaut portrait scaled to the frame size, driven by
 *                the built-in puppet (random frames within ±2 sd, like
 *                speech): retargeting, unfolding, copying the frame and
 *                resampling the moving triangles, mouth interior and lids
 *                (vp_retarget_apply + vp_mesh_render);
 *  - still+head: the same with head motion (a small turn and nod), so that
 *                nearly every triangle is resampled: the worst case;
 *  - video:      dubbing: a new frame each time with its own tracked
 *                landmarks (jittered), the running rest shape, a new
 *                Delaunay mesh per frame, then the same drawing
 *                (vp_retarget_apply_video + vp_mesh_new + vp_mesh_render);
 *  - element:    the facewarp element in a pipeline (still mode, BGRx):
 *                filesrc of face frames → facewarp → fakesink, wall time
 *                to EOS (wall clock: several threads), which adds buffer
 *                pool, mapping, metadata and the file source.
 *
 * Usage: bench-facewarp [--frames N] [--only still|head|video|element]
 * The element row needs the build's plugin (VP_PLUGIN_DIR). */
#define _GNU_SOURCE
#include <math.h>
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <gst/gst.h>

#include "cv/vp-cv-image.h"
#include "face/vp-layout.h"
#include "face/vp-mesh.h"
#include "face/vp-mouth.h"
#include "face/vp-retarget.h"
#include "face/vp-warp.h"
#include "model/vp-puppet.h"

#define ASTRONAUT "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"
#define N68 68

static gint opt_frames = 300;
static gchar *opt_only = NULL;

static GOptionEntry entries[] = {
  { "frames", 0, 0, G_OPTION_ARG_INT, &opt_frames, "frames per measurement", "N" },
  { "only", 0, 0, G_OPTION_ARG_STRING, &opt_only, "run one part: still, head, video, element",
    "PART" },
  G_OPTION_ENTRY_NULL
};

static const gint sizes[3][2] = { { 640, 480 }, { 1280, 720 }, { 1920, 1080 } };

typedef struct {
  VpImage img;
  guint8 *mem[3];
} Frame;

static void
frame_alloc (Frame *f, VpImageFormat format, gint w, gint h)
{
  memset (f, 0, sizeof (*f));
  f->img.format = format;
  f->img.width = w;
  f->img.height = h;
  for (guint p = 0; p < vp_image_n_planes (&f->img); p++) {
    gint pw, ph, bpp;

    vp_image_plane_size (&f->img, p, &pw, &ph, &bpp);
    f->img.stride[p] = (pw * bpp + 15) & ~15;
    f->mem[p] = g_malloc0 ((gsize) f->img.stride[p] * ph);
    f->img.data[p] = f->mem[p];
  }
}

static void
frame_free (Frame *f)
{
  for (guint p = 0; p < 3; p++)
    g_free (f->mem[p]);
}

/* The portrait scaled to w × h (by the warp itself: two triangles), in the
 * format, with its landmarks scaled alike. */
static void
make_portrait (const VpRgbaImage *src, const double *pts, VpImageFormat format, gint w, gint h,
    Frame *out, double *out_pts)
{
  static const guint tris[6] = { 0, 1, 2, 0, 2, 3 };
  double sxy[8] = { 0, 0, src->width, 0, src->width, src->height, 0, src->height };
  double dxy[8] = { 0, 0, w, 0, w, h, 0, h };
  VpImage s = { VP_IMAGE_RGBA, src->width, src->height, { src->data, NULL, NULL },
    { src->stride, 0, 0 } };
  Frame rgba;

  frame_alloc (&rgba, VP_IMAGE_RGBA, w, h);
  vp_warp_triangles (&s, &rgba.img, sxy, dxy, tris, 2, NULL);
  frame_alloc (out, format, w, h);
  for (gint y = 0; y < h; y++)
    for (gint x = 0; x < w; x++) {
      const guint8 *p = rgba.img.data[0] + (gsize) y * rgba.img.stride[0] + 4 * x;

      if (format == VP_IMAGE_BGRX) {
        guint8 *q = out->img.data[0] + (gsize) y * out->img.stride[0] + 4 * x;

        q[0] = p[2];
        q[1] = p[1];
        q[2] = p[0];
        q[3] = 255;
      } else {
        out->img.data[0][(gsize) y * out->img.stride[0] + x] =
            (guint8) (16 + (65.481 * p[0] + 128.553 * p[1] + 24.966 * p[2]) / 255);
        if (x % 2 == 0 && y % 2 == 0) {
          out->img.data[1][(gsize) (y / 2) * out->img.stride[1] + x / 2] =
              (guint8) (128 + (-37.797 * p[0] - 74.203 * p[1] + 112 * p[2]) / 255);
          out->img.data[2][(gsize) (y / 2) * out->img.stride[2] + x / 2] =
              (guint8) (128 + (112 * p[0] - 93.786 * p[1] - 18.214 * p[2]) / 255);
        }
      }
    }
  frame_free (&rgba);
  for (guint i = 0; i < N68; i++) {
    out_pts[2 * i] = pts[2 * i] * w / src->width;
    out_pts[2 * i + 1] = pts[2 * i + 1] * h / src->height;
  }
}

/* A speech-like puppet frame: random coefficients within ±2 sd. */
static void
puppet_frame (const VpPuppet *pp, GRand *rand, float *pts)
{
  const VpPuppetPart *part = &pp->parts[0];
  double c[16] = { 0 };
  const double *coeffs[1] = { c };

  for (guint j = 0; j < part->n_pc; j++)
    c[j] = part->basis_sd[j] * g_rand_double_range (rand, -2, 2);
  vp_puppet_points (pp, coeffs, 1.0, pts);
}

/* Seconds of CPU time of this thread: the machine may be shared, and the
 * work is single-threaded, so this is "one core" whatever else runs. */
static double
cpu_seconds (void)
{
  struct timespec ts;

  clock_gettime (CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int
cmp_double (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;

  return x < y ? -1 : x > y;
}

typedef enum { MODE_STILL, MODE_HEAD, MODE_VIDEO } Mode;

/* Median of 5 runs of opt_frames frames, in frames per second. */
static double
run (Mode mode, const VpPuppet *pp, const Frame *portrait, const double *pts, Frame *dst,
    guint *moved_out)
{
  g_autoptr (GError) error = NULL;
  g_autoptr (VpRetarget) rt = vp_retarget_new (pp->n_points, pp->point_ids, pp->mean_face, &error);
  g_autoptr (VpMesh) mesh = vp_mesh_new (pts, portrait->img.width, portrait->img.height, &error);
  g_autoptr (GRand) rand = g_rand_new_with_seed (11);
  VpRetargetConfig cfg;
  VpMouthConfig mouth;
  double fps[5];
  float *frames = g_new (float, (gsize) opt_frames * 2 * N68);
  float *actors = g_new (float, (gsize) opt_frames * 2 * N68);
  float pose[4];
  double dst68[2 * N68], src68[2 * N68], head[6];

  g_assert (rt != NULL && mesh != NULL);
  vp_retarget_set_target (rt, pts);
  vp_retarget_config_init (&cfg);
  vp_mouth_config_init (&mouth);
  cfg.head_motion = mode == MODE_HEAD;
  cfg.regions = mode == MODE_VIDEO ? VP_REGIONS_LOWER : VP_REGIONS_FACE;
  for (gint k = 0; k < opt_frames; k++) {
    puppet_frame (pp, rand, frames + (gsize) k * 2 * N68);
    for (guint i = 0; i < 2 * N68; i++)
      actors[(gsize) k * 2 * N68 + i] = (float) (pts[i] + g_rand_double_range (rand, -0.7, 0.7)
          + 3.0 * sin (k * 0.05));
  }
  *moved_out = 0;
  for (gint r = 0; r < 5; r++) {
    double t0 = cpu_seconds ();

    for (gint k = 0; k < opt_frames; k++) {
      const float *f = frames + (gsize) k * 2 * N68;

      if (mode == MODE_VIDEO) {
        VpMesh *m;

        vp_retarget_apply_video (rt, &cfg, actors + (gsize) k * 2 * N68, f, src68, dst68);
        m = vp_mesh_new (src68, portrait->img.width, portrait->img.height, NULL);
        if (m != NULL) {
          vp_mesh_render (m, &portrait->img, &dst->img, dst68, NULL, &mouth, NULL);
          vp_mesh_free (m);
        }
      } else {
        pose[0] = (float) (4 * sin (k * 0.1));
        pose[1] = (float) (3 * cos (k * 0.07));
        pose[2] = (float) (1 + 0.02 * sin (k * 0.05));
        pose[3] = (float) (0.05 * sin (k * 0.08));
        vp_retarget_apply (rt, &cfg, f, pose, dst68, head);
        vp_mesh_render (mesh, &portrait->img, &dst->img, dst68, cfg.head_motion ? head : NULL,
            &mouth, NULL);
      }
    }
    fps[r] = opt_frames / (cpu_seconds () - t0);
  }
  /* how many triangles a typical frame resamples */
  if (mode != MODE_VIDEO) {
    double *pos = g_new (double, 2 * mesh->n_vertices);
    guint8 *mv = g_new (guint8, mesh->n_triangles);
    Frame scratch;

    frame_alloc (&scratch, portrait->img.format, portrait->img.width, portrait->img.height);
    vp_retarget_apply (rt, &cfg, frames, pose, dst68, head);
    memcpy (pos, dst68, sizeof (dst68));
    vp_mesh_place_extra (mesh, cfg.head_motion ? head : NULL, pos);
    *moved_out = vp_warp_mesh (&portrait->img, &scratch.img, mesh->rest, pos, mesh->triangles,
        mesh->n_triangles, mv);
    frame_free (&scratch);
    g_free (mv);
    g_free (pos);
  }
  g_free (frames);
  g_free (actors);
  qsort (fps, 5, sizeof (double), cmp_double);
  return fps[2];
}

/* The element in a pipeline: still mode, BGRx, portrait at the frame size. */
static double
run_element (const VpRgbaImage *src, const double *pts, gint w, gint h, const VpPuppet *pp)
{
  g_autoptr (GError) error = NULL;
  g_autofree gchar *dir = g_dir_make_tmp ("bench-facewarp-XXXXXX", &error);
  g_autofree gchar *png = g_build_filename (dir, "portrait.png", NULL);
  g_autofree gchar *ptsfile = g_build_filename (dir, "portrait.points", NULL);
  g_autofree gchar *faces = g_build_filename (dir, "face.f32", NULL);
  g_autofree gchar *desc = NULL;
  g_autoptr (GRand) rand = g_rand_new_with_seed (3);
  g_autoptr (VpRgbaImage) big = vp_rgba_image_new (w, h);
  GString *text = g_string_new (NULL);
  GByteArray *data = g_byte_array_new ();
  double spts[2 * N68], best = 0;
  Frame f;

  make_portrait (src, pts, VP_IMAGE_BGRX, w, h, &f, spts);
  for (gint y = 0; y < h; y++)
    for (gint x = 0; x < w; x++) {
      const guint8 *p = f.img.data[0] + (gsize) y * f.img.stride[0] + 4 * x;
      guint8 *q = big->data + (gsize) y * big->stride + 4 * x;

      q[0] = p[2];
      q[1] = p[1];
      q[2] = p[0];
      q[3] = 255;
    }
  frame_free (&f);
  if (!vp_cv_image_save_png (big, png, &error))
    g_error ("%s", error->message);
  for (guint i = 0; i < N68; i++)
    g_string_append_printf (text, "%.3f %.3f\n", spts[2 * i], spts[2 * i + 1]);
  g_file_set_contents (ptsfile, text->str, -1, NULL);
  g_string_free (text, TRUE);
  for (gint k = 0; k < opt_frames; k++) {
    guint32 hdr[6] = { 5, 0, 0, 0, 0, 0 };
    float conf = 1, one = 1, p[2 * N68];

    memcpy (&hdr[1], &conf, 4);
    memcpy (&hdr[4], &one, 4);
    puppet_frame (pp, rand, p);
    g_byte_array_append (data, (const guint8 *) hdr, sizeof (hdr));
    g_byte_array_append (data, (const guint8 *) p, sizeof (p));
  }
  g_file_set_contents (faces, (const gchar *) data->data, data->len, NULL);
  g_byte_array_unref (data);
  desc = g_strdup_printf ("filesrc location=%s blocksize=%zu ! "
      "application/x-vp-face,format=F32LE,n-points=68,layout=ibug68,framerate=30/1 ! "
      "facewarp image=%s image-points=%s ! video/x-raw,format=BGRx ! fakesink sync=false",
      faces, sizeof (guint32) * 6 + sizeof (float) * 2 * N68, png, ptsfile);
  for (gint r = 0; r < 3; r++) {
    GstElement *pipe = gst_parse_launch (desc, &error);
    GstBus *bus;
    GstMessage *msg;
    gint64 t0;
    double fps;

    if (pipe == NULL)
      g_error ("%s", error->message);
    gst_element_set_state (pipe, GST_STATE_PAUSED);
    gst_element_get_state (pipe, NULL, NULL, GST_CLOCK_TIME_NONE);
    t0 = g_get_monotonic_time ();
    gst_element_set_state (pipe, GST_STATE_PLAYING);
    bus = gst_element_get_bus (pipe);
    msg = gst_bus_timed_pop_filtered (bus, GST_CLOCK_TIME_NONE, GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
      GError *e = NULL;

      gst_message_parse_error (msg, &e, NULL);
      g_error ("pipeline: %s", e->message);
    }
    /* the first frame was made while prerolling: count the others */
    fps = (opt_frames - 1) / ((g_get_monotonic_time () - t0) * 1e-6);
    best = MAX (best, fps);
    gst_message_unref (msg);
    gst_object_unref (bus);
    gst_element_set_state (pipe, GST_STATE_NULL);
    gst_object_unref (pipe);
  }
  g_unlink (png);
  g_unlink (ptsfile);
  g_unlink (faces);
  g_rmdir (dir);
  return best;
}

int
main (int argc, char **argv)
{
  g_autoptr (GOptionContext) ctx = g_option_context_new ("- facewarp frames per second");
  g_autoptr (GError) error = NULL;
  g_autoptr (VpRgbaImage) src = NULL;
  g_autoptr (VpPuppet) pp = vp_puppet_new_builtin (1);
  double pts[2 * N68];
  const char *root = g_getenv ("VP_SOURCE_ROOT");
  g_autofree gchar *ptsfile = g_build_filename (root ? root : ".", "tests", "data",
      "astronaut.points", NULL);
  static const VpImageFormat formats[2] = { VP_IMAGE_BGRX, VP_IMAGE_I420 };
  static const char *format_names[2] = { "BGRx", "I420" };

  g_option_context_add_main_entries (ctx, entries, NULL);
  g_option_context_add_group (ctx, gst_init_get_option_group ());
  if (!g_option_context_parse (ctx, &argc, &argv, &error)) {
    g_printerr ("%s\n", error->message);
    return 2;
  }
  src = vp_cv_image_load (ASTRONAUT, &error);
  if (src == NULL || !vp_mesh_points_load (ptsfile, pts, &error)) {
    g_printerr ("%s (run from the source root or set VP_SOURCE_ROOT)\n", error->message);
    return 1;
  }
  if (!vp_puppet_validate (pp, &error)) {
    g_printerr ("%s\n", error->message);
    return 1;
  }
  g_print ("facewarp, one core, %d frames per run (median of 5)\n\n", opt_frames);
  g_print ("%-10s %-6s %-11s %10s %12s\n", "mode", "format", "size", "fps", "resampled");
  for (gint m = 0; m < 3; m++) {
    static const char *names[3] = { "still", "head", "video" };

    if (opt_only && strcmp (opt_only, names[m]) != 0)
      continue;
    for (guint f = 0; f < 2; f++)
      for (guint s = 0; s < 3; s++) {
        Frame portrait, dst;
        double spts[2 * N68], fps;
        guint moved;

        make_portrait (src, pts, formats[f], sizes[s][0], sizes[s][1], &portrait, spts);
        frame_alloc (&dst, formats[f], sizes[s][0], sizes[s][1]);
        fps = run ((Mode) m, pp, &portrait, spts, &dst, &moved);
        if (m == MODE_VIDEO)
          g_print ("%-10s %-6s %4dx%-6d %10.0f %12s\n", m == MODE_HEAD ? "still+head" : names[m],
              format_names[f], sizes[s][0], sizes[s][1], fps, "-");
        else
          g_print ("%-10s %-6s %4dx%-6d %10.0f %8u tri\n", m == MODE_HEAD ? "still+head"
              : names[m], format_names[f], sizes[s][0], sizes[s][1], fps, moved);
        frame_free (&portrait);
        frame_free (&dst);
      }
  }
  if (!opt_only || strcmp (opt_only, "element") == 0) {
#ifdef VP_PLUGIN_DIR
    g_setenv ("GST_PLUGIN_PATH_1_0", VP_PLUGIN_DIR, FALSE);
#endif
    gst_init (NULL, NULL);
    if (gst_element_factory_find ("facewarp") == NULL) {
      g_print ("\nelement: facewarp not found (set GST_PLUGIN_PATH_1_0 to the build's plugins)\n");
      return 0;
    }
    for (guint s = 0; s < 3; s++)
      g_print ("%-10s %-6s %4dx%-6d %10.0f %12s\n", "element", "BGRx", sizes[s][0], sizes[s][1],
          run_element (src, pts, sizes[s][0], sizes[s][1], pp), "-");
  }
  return 0;
}
