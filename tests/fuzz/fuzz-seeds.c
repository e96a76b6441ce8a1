/* Writes the seed corpora the fuzzers start from (tools/fuzz.sh), with the
 * project's own writers, so the fuzz build needs no command-line tool:
 *   fuzz-seeds DIR  →  DIR/puppet/{builtin,split,tiny,tiny-network}.{puppet,payload}
 * (the .payload files are 'P' + payload, the target's payload mode). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>

#include "model/vp-puppet.h"

/* The smallest useful puppet (3 points, one part, one component, two states,
 * two voice dimensions): a few hundred bytes, so mutations are cheap and reach
 * every check of the loader quickly. */
static VpPuppet *
tiny_puppet (void)
{
  VpPuppet *pp = vp_puppet_new ();
  VpPuppetPart *part;
  static const double mean_face[6] = { -1.0, 0.0, 1.0, 0.0, 0.0, 1.0 };
  static const double pi[2] = { 0.5, 0.5 }, val[4] = { 0.9, 0.1, 0.2, 0.8 };
  static const guint row_ptr[3] = { 0, 2, 4 }, col[4] = { 0, 1, 0, 1 };
  GError *err = NULL;

  pp->fps_n = 25;
  pp->fps_d = 1;
  pp->layout = g_strdup ("mouth");
  pp->n_points = 3;
  pp->point_ids = g_new (guint, 3);
  for (guint i = 0; i < 3; i++)
    pp->point_ids[i] = 48 + i;
  pp->mean_face = g_memdup2 (mean_face, sizeof mean_face);
  pp->voice_dims = 2;
  pp->voice_kinds = g_strdup ("bands");
  pp->voice_mean = g_new0 (double, 2);
  pp->voice_std = g_new (double, 2);
  pp->voice_std[0] = pp->voice_std[1] = 1.0;
  pp->voice_config = g_variant_ref_sink (g_variant_new_parsed ("{'energy-index': <0>}"));
  pp->metadata = g_variant_ref_sink (g_variant_new_parsed ("{'source': <'fuzz-seeds'>}"));
  vp_puppet_alloc_parts (pp, 1);
  part = &pp->parts[0];
  vp_puppet_part_init (part, "face", 3, 1, 0, 2, 2);
  for (guint i = 0; i < 3; i++)
    part->points[i] = i;
  part->basis[1] = 1.0;      /* y of point 0: a unit row */
  part->basis_sd[0] = 0.1;
  part->hmm = vp_hmm_new_sparse (2, pi, row_ptr, col, val);
  for (guint j = 0; j < 2; j++) {
    VpGaussian *f = &part->face[j], *v = &part->voice[j];

    f->mean[0] = j ? 0.1 : -0.1;
    for (guint d = 0; d < f->dim; d++)
      f->cov[d * f->dim + d] = 0.01;
    v->mean[j] = 1.0;
    for (guint d = 0; d < v->dim; d++)
      v->cov[d * v->dim + d] = 1.0;
  }
  if (!vp_puppet_validate (pp, &err)) {
    fprintf (stderr, "tiny puppet: %s\n", err->message);
    exit (1);
  }
  return pp;
}

/* The tiny puppet with a voice network (offsets −1, 0, 1; 2 hidden units;
 * its one coefficient as the guide), so mutations reach the analyzer's and
 * the guide's checks of the "network-*" keys. */
static VpPuppet *
tiny_network_puppet (void)
{
  VpPuppet *pp = tiny_puppet ();
  static const gint32 off[3] = { -1, 0, 1 };
  static const double w1[2 * 6] = { 0.1, -0.2, 0.3, 0.0, 0.1, 0.2, -0.1, 0.2, 0.0, 0.1, -0.3, 0.1 };
  static const double b1[2] = { 0.1, -0.1 }, w2[2] = { 0.5, -0.5 }, b2[1] = { 0.0 };
  static const double om[1] = { 0.0 }, os[1] = { 0.1 }, res[1] = { 0.001 };
  vp_puppet_set_network (pp, &(VpPuppetNetwork) {
      .n_offsets = 3, .offsets = off, .in_dims = 2, .in_mean = pp->voice_mean,
      .in_std = pp->voice_std, .hidden = 2, .outputs = 1, .w1 = w1, .b1 = b1, .w2 = w2, .b2 = b2,
      .out_mean = om, .out_scale = os, .residual = res, .weight = 8.0 });
  return pp;
}

static void
write_seed (const gchar *dir, const gchar *name, const VpPuppet *pp)
{
  GBytes *b = vp_puppet_serialize (pp);
  gsize len;
  const guint8 *data = g_bytes_get_data (b, &len);
  gchar *file = g_strdup_printf ("%s/%s.puppet", dir, name);
  gchar *payload = g_strdup_printf ("%s/%s.payload", dir, name);
  guint8 *p = g_malloc (len - VP_PUPPET_HEADER_SIZE + 1);
  GError *err = NULL;

  p[0] = 'P';
  memcpy (p + 1, data + VP_PUPPET_HEADER_SIZE, len - VP_PUPPET_HEADER_SIZE);
  if (!g_file_set_contents (file, (const gchar *) data, (gssize) len, &err)
      || !g_file_set_contents (payload, (const gchar *) p,
          (gssize) (len - VP_PUPPET_HEADER_SIZE + 1), &err)) {
    fprintf (stderr, "%s\n", err->message);
    exit (1);
  }
  g_free (p);
  g_free (file);
  g_free (payload);
  g_bytes_unref (b);
}

int
main (int argc, char **argv)
{
  gchar *dir;

  if (argc != 2) {
    fprintf (stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  dir = g_build_filename (argv[1], "puppet", NULL);
  g_mkdir_with_parents (dir, 0755);
  for (guint parts = 1; parts <= 2; parts++) {
    VpPuppet *pp = vp_puppet_new_builtin (parts);

    write_seed (dir, parts == 1 ? "builtin" : "split", pp);
    vp_puppet_free (pp);
  }
  {
    VpPuppet *pp = tiny_puppet ();

    write_seed (dir, "tiny", pp);
    vp_puppet_free (pp);
  }
  {
    VpPuppet *pp = tiny_network_puppet ();

    write_seed (dir, "tiny-network", pp);
    vp_puppet_free (pp);
  }
  g_free (dir);
  return 0;
}
