/* voicepuppet — landmark layouts (iBUG 68-point numbering) and named subsets.
 *
 * iBUG conventions: "left"/"right" are the image's, so point 0 (start of the
 * jaw contour) and the first brow/eye/lip corner (17, 36, 48) are on the
 * image left, which is the subject's right. Pairs mirror about x = 0:
 * jaw i ↔ 16−i, brows 17..21 ↔ 26..22, nostrils 31 ↔ 35, eyes 36 ↔ 45,
 * 39 ↔ 42, outer lips 48 ↔ 54, inner lips 60 ↔ 64, ... */
#include "vp-layout.h"

#include <string.h>

/* The mean face is drawn in a raw frame (face half-width 1 at the ears, y
 * down, x = 0 on the midline) and normalised at compile time: y is shifted
 * by the raw centroid and both axes scaled by 1 / raw RMS radius (the
 * centroid's x is 0 by symmetry). The two constants were computed from the
 * raw table below; tests/lib/test-layout.c checks centroid 0 and RMS 1. */
#define RAW_CY 0.18985294117647061
#define RAW_S  1.3513668018688982
#define P(x, y) (x) * RAW_S, ((y) - RAW_CY) * RAW_S

static const double ibug68_mean[2 * VP_IBUG68_N_POINTS] = {
  /* 0-16 jaw contour: image left ear line, down round the chin (8), up to the right */
  P (-1.00, -0.25), P (-0.99, 0.03), P (-0.96, 0.30), P (-0.90, 0.56), P (-0.80, 0.79),
  P (-0.64, 0.97), P (-0.45, 1.09), P (-0.23, 1.15), P (0.00, 1.17),
  P (0.23, 1.15), P (0.45, 1.09), P (0.64, 0.97), P (0.80, 0.79),
  P (0.90, 0.56), P (0.96, 0.30), P (0.99, 0.03), P (1.00, -0.25),
  /* 17-21 brow on the image left (outer to inner), 22-26 on the right (inner to outer) */
  P (-0.80, -0.52), P (-0.66, -0.62), P (-0.50, -0.66), P (-0.34, -0.64), P (-0.18, -0.58),
  P (0.18, -0.58), P (0.34, -0.64), P (0.50, -0.66), P (0.66, -0.62), P (0.80, -0.52),
  /* 27-30 nose bridge, top to tip */
  P (0.00, -0.38), P (0.00, -0.22), P (0.00, -0.06), P (0.00, 0.10),
  /* 31-35 nostrils, left to right */
  P (-0.16, 0.22), P (-0.08, 0.25), P (0.00, 0.27), P (0.08, 0.25), P (0.16, 0.22),
  /* 36-41 eye on the image left: outer corner, upper lid ×2, inner corner, lower lid ×2 */
  P (-0.58, -0.35), P (-0.48, -0.41), P (-0.36, -0.41), P (-0.26, -0.34), P (-0.36, -0.31),
  P (-0.48, -0.31),
  /* 42-47 eye on the right: inner corner, upper lid ×2, outer corner, lower lid ×2 */
  P (0.26, -0.34), P (0.36, -0.41), P (0.48, -0.41), P (0.58, -0.35), P (0.48, -0.31),
  P (0.36, -0.31),
  /* 48-59 outer lips: left corner, upper lip to the right corner (54), lower lip back */
  P (-0.36, 0.60), P (-0.24, 0.53), P (-0.10, 0.49), P (0.00, 0.51), P (0.10, 0.49),
  P (0.24, 0.53), P (0.36, 0.60), P (0.25, 0.69), P (0.12, 0.73), P (0.00, 0.74),
  P (-0.12, 0.73), P (-0.25, 0.69),
  /* 60-67 inner lips: left corner, upper (62 centre), right corner (64), lower (66 centre) */
  P (-0.30, 0.60), P (-0.12, 0.57), P (0.00, 0.575), P (0.12, 0.57), P (0.30, 0.60),
  P (0.12, 0.62), P (0.00, 0.625), P (-0.12, 0.62),
};

#undef P

const double *
vp_layout_ibug68_mean (void)
{
  return ibug68_mean;
}

/* A subset is a list of inclusive ranges [first, last], ascending, ended by {0, 0} after at
 * least one range (a lone point is [i, i]). */
typedef struct {
  const char *name;
  guint8 ranges[32][2];
} Subset;

static const Subset subsets[] = {
  { "ibug68", { { 0, 67 } } },
  { "jaw", { { 0, 16 } } },
  { "brows", { { 17, 26 } } },
  { "nose", { { 27, 35 } } },
  { "eyes", { { 36, 47 } } },
  { "mouth", { { 48, 67 } } },
  { "upper", { { 17, 47 } } },
  { "lower", { { 0, 16 }, { 48, 67 } } },
  /* ~ the paper's 26 points round mouth, eyes and brows: chin, brow ends and
   * middles, nose base, eye corners with one upper and one lower lid point,
   * outer lip corners and 3 + 3 lip points, inner lip centres. */
  { "paper26", { { 8, 8 }, { 17, 17 }, { 19, 19 }, { 21, 22 }, { 24, 24 }, { 26, 26 },
                 { 33, 33 }, { 36, 37 }, { 39, 39 }, { 41, 42 }, { 44, 46 }, { 48, 48 },
                 { 50, 52 }, { 54, 54 }, { 56, 58 }, { 62, 62 }, { 66, 66 } } },
};

static const char *const subset_names[] = {
  "ibug68", "jaw", "brows", "nose", "eyes", "mouth", "upper", "lower", "paper26", NULL,
};

G_STATIC_ASSERT (G_N_ELEMENTS (subset_names) == G_N_ELEMENTS (subsets) + 1);

guint
vp_layout_subset (const char *name, guint *ids)
{
  if (name == NULL)
    return 0;
  for (gsize s = 0; s < G_N_ELEMENTS (subsets); s++) {
    const Subset *sub = &subsets[s];
    guint n = 0;

    if (strcmp (sub->name, name) != 0)
      continue;
    for (guint r = 0; r < G_N_ELEMENTS (sub->ranges); r++) {
      if (r > 0 && sub->ranges[r][0] == 0 && sub->ranges[r][1] == 0)
        break;
      for (guint i = sub->ranges[r][0]; i <= sub->ranges[r][1]; i++) {
        if (ids != NULL)
          ids[n] = i;
        n++;
      }
    }
    return n;
  }
  return 0;
}

const char *const *
vp_layout_subset_names (void)
{
  return subset_names;
}
