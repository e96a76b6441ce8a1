/* voicepuppet — synthetic talking-face corpus generator (issue 7).
 *
 *   vp-corpus -o DIR [--seed N] [--sentences N] [--voices N]
 *
 * For each (voice, sentence) it writes, deterministically from the seed:
 *   <id>.wav   speech from espeak-ng (mono 16-bit, espeak's native 22050 Hz)
 *   <id>.phn   phonemes as libespeak-ng reports them: start_s end_s name
 *   <id>.csv   exact ground-truth face at 30000/1001 fps: frame, time, head
 *              pose (tx, ty, scale, rotation), then x,y of the 68 iBUG points
 *              in the normalised face frame (pose removed)
 *   <id>.art.csv the articulation weights that made that face, per frame:
 *              frame, time, jaw, open, width, round, brow, blink (the
 *              displacement modes' weights; blink 1 = lids shut)
 * rest.csv, the face with every weight 0 (the layout's mean face), in the
 * same format; and corpus.tsv: id, voice, sentence, split (train | test-sentence |
 * test-voice), text.
 *
 * With --video, also <id>.y4m: the portrait (scikit-image's astronaut,
 * tests/data/astronaut.points) scaled to --video-size pixels square and
 * deformed by the ground-truth face with the project's mesh warp
 * (vp_retarget_apply in still mode with head motion, region scaling off, then
 * vp_mesh_render with mouth cavity and eyelids), lossless 4:2:0 YUV4MPEG at
 * 30000/1001 fps (GStreamer decodes it with avdemux_yuv4mpegpipe); and
 * video.points: the portrait's landmarks at that size, the rest shape the
 * ground truth was rendered onto. With region scaling off the rendered
 * landmarks are exactly x = H_t (rest + S (p - mean)): S the similarity from
 * the layout's mean face to the rest landmarks, H_t the head motion (a
 * similarity), p the ground-truth points (keep-apart of lips and lids and
 * fold removal aside); vp-untrack inverts that map for tracked points.
 * rest.y4m: one second of the portrait at rest (the texture itself), to
 * calibrate a tracker's own landmark placement on it.
 *
 * The face: per-phoneme articulatory targets (jaw, lip opening, width,
 * rounding) blended with Cohen–Massaro dominance functions whose reach is
 * 100–300 ms either side, so the motion depends on neighbouring sounds and is
 * not a function of the current frame's sound alone; brow raises on stressed
 * syllables and loud frames, random blinks, slow head motion and nods. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <glib.h>
#include <glib/gstdio.h>
#include <espeak-ng/speak_lib.h>

#include <cairo.h>

#include "face/vp-layout.h"
#include "face/vp-mesh.h"
#include "face/vp-mouth.h"
#include "face/vp-retarget.h"
#include "face/vp-warp.h"

#ifndef VP_ASTRONAUT_POINTS
#define VP_ASTRONAUT_POINTS "tests/data/astronaut.points"
#endif
#define VP_ASTRONAUT_PNG "/usr/lib/python3/dist-packages/skimage/data/astronaut.png"

#define FPS_N 30000
#define FPS_D 1001
#define NP VP_IBUG68_N_POINTS

/* Harvard sentences (IEEE 1969 recommended practice; public domain). */
static const char *const sentences[] = {
  "The birch canoe slid on the smooth planks.",
  "Glue the sheet to the dark blue background.",
  "It's easy to tell the depth of a well.",
  "These days a chicken leg is a rare dish.",
  "Rice is often served in round bowls.",
  "The juice of lemons makes fine punch.",
  "The box was thrown beside the parked truck.",
  "The hogs were fed chopped corn and garbage.",
  "Four hours of steady work faced us.",
  "A large size in stockings is hard to sell.",
  "The boy was there when the sun rose.",
  "A rod is used to catch pink salmon.",
  "The source of the huge river is the clear spring.",
  "Kick the ball straight and follow through.",
  "Help the woman get back to her feet.",
  "A pot of tea helps to pass the evening.",
  "Smoky fires lack flame and heat.",
  "The soft cushion broke the man's fall.",
  "The salt breeze came across from the sea.",
  "The girl at the booth sold fifty bonds.",
  "The small pup gnawed a hole in the sock.",
  "The fish twisted and turned on the bent hook.",
  "Press the pants and sew a button on the vest.",
  "The swan dive was far short of perfect.",
  "The beauty of the view stunned the young boy.",
  "Two blue fish swam in the tank.",
  "Her purse was full of useless trash.",
  "The colt reared and threw the tall rider.",
  "It snowed, rained, and hailed the same morning.",
  "Read verse out loud for pleasure.",
  "Hoist the load to your left shoulder.",
  "Take the winding path to reach the lake.",
  "Note closely the size of the gas tank.",
  "Wipe the grease off his dirty face.",
  "Mend the coat before you go out.",
  "The wrist was badly strained and hung limp.",
  "The stray cat gave birth to kittens.",
  "The young girl gave no clear response.",
  "The meal was cooked before the bell rang.",
  "What joy there is in living.",
  "A king ruled the state in the early days.",
  "The ship was torn apart on the sharp reef.",
  "Sickness kept him home the third week.",
  "The wide road shimmered in the hot sun.",
  "The lazy cow lay in the cool grass.",
  "Lift the square stone over the fence.",
  "The rope will bind the seven books at once.",
  "Hop over the fence and plunge in.",
  "The friendly gang left the drug store.",
  "Mesh wire keeps chicks inside.",
};

typedef struct {
  const char *name;   /* espeak-ng voice + variant */
  int rate, pitch, range;
} Voice;

/* Both sexes, different pitch and rate. */
static const Voice voices[] = {
  { "en-us+m1", 165, 45, 50 },
  { "en-us+f2", 175, 60, 60 },
  { "en-us+m3", 150, 35, 40 },
  { "en-us+f4", 185, 70, 70 },
  { "en-us+m7", 170, 50, 55 },
  { "en-us+f1", 160, 55, 45 },
};

/* ---- articulation ---------------------------------------------------- */

typedef struct {
  double jaw, open, width, round;
} Target;

typedef struct {
  double start, end;     /* seconds */
  char name[9];
  Target target;
  double strength;       /* dominance magnitude α */
  double reach;          /* seconds until dominance falls to 5 % */
  gboolean stressed, vowel, pause;
} Phone;

typedef struct {
  const char *prefix;    /* espeak mnemonic prefix (longest match first) */
  Target t;
  double strength, reach;
  gboolean vowel;
} VisemeRule;

/* Targets are 0..1 (width −1..1). Bilabials close the lips with strong,
 * short dominance; alveolars and velars barely constrain the lips and take
 * their shape from the neighbours (low dominance, long reach); vowels have
 * long reach. */
static const VisemeRule rules[] = {
  { "aI", { 0.75, 0.75, 0.30, 0.00 }, 0.8, 0.25, TRUE },
  { "aU", { 0.75, 0.70, 0.00, 0.40 }, 0.8, 0.25, TRUE },
  { "eI", { 0.45, 0.45, 0.50, 0.00 }, 0.8, 0.22, TRUE },
  { "oU", { 0.50, 0.50, -0.30, 0.80 }, 0.8, 0.25, TRUE },
  { "OI", { 0.55, 0.55, -0.10, 0.60 }, 0.8, 0.25, TRUE },
  { "A@", { 0.70, 0.70, 0.10, 0.10 }, 0.8, 0.25, TRUE },
  { "e@", { 0.50, 0.50, 0.30, 0.00 }, 0.8, 0.22, TRUE },
  { "i@", { 0.30, 0.30, 0.50, 0.00 }, 0.8, 0.22, TRUE },
  { "U@", { 0.35, 0.30, -0.30, 0.80 }, 0.8, 0.22, TRUE },
  { "A:", { 0.85, 0.85, 0.10, 0.00 }, 0.8, 0.28, TRUE },
  { "O:", { 0.60, 0.60, -0.30, 0.75 }, 0.8, 0.28, TRUE },
  { "3:", { 0.40, 0.40, 0.00, 0.30 }, 0.7, 0.22, TRUE },
  { "i:", { 0.20, 0.25, 0.80, 0.00 }, 0.8, 0.22, TRUE },
  { "u:", { 0.30, 0.20, -0.50, 1.00 }, 0.9, 0.25, TRUE },
  { "tS", { 0.20, 0.20, -0.20, 0.60 }, 0.7, 0.15, FALSE },
  { "dZ", { 0.20, 0.20, -0.20, 0.60 }, 0.7, 0.15, FALSE },
  { "a", { 0.80, 0.80, 0.20, 0.00 }, 0.8, 0.25, TRUE },
  { "A", { 0.80, 0.80, 0.10, 0.00 }, 0.8, 0.25, TRUE },
  { "E", { 0.50, 0.50, 0.40, 0.00 }, 0.8, 0.22, TRUE },
  { "I", { 0.30, 0.30, 0.60, 0.00 }, 0.7, 0.20, TRUE },
  { "i", { 0.25, 0.25, 0.70, 0.00 }, 0.7, 0.20, TRUE },
  { "0", { 0.60, 0.60, -0.20, 0.60 }, 0.8, 0.25, TRUE },
  { "O", { 0.60, 0.60, -0.20, 0.60 }, 0.8, 0.25, TRUE },
  { "V", { 0.55, 0.55, 0.10, 0.00 }, 0.7, 0.22, TRUE },
  { "U", { 0.35, 0.30, -0.30, 0.80 }, 0.8, 0.22, TRUE },
  { "@", { 0.35, 0.35, 0.00, 0.00 }, 0.4, 0.18, TRUE },
  { "3", { 0.35, 0.35, 0.00, 0.20 }, 0.5, 0.18, TRUE },
  { "p", { 0.15, 0.00, 0.00, 0.00 }, 2.0, 0.12, FALSE },
  { "b", { 0.15, 0.00, 0.00, 0.00 }, 2.0, 0.12, FALSE },
  { "m", { 0.15, 0.00, 0.00, 0.00 }, 2.0, 0.12, FALSE },
  { "f", { 0.15, 0.10, 0.20, 0.00 }, 1.5, 0.12, FALSE },
  { "v", { 0.15, 0.10, 0.20, 0.00 }, 1.5, 0.12, FALSE },
  { "T", { 0.25, 0.25, 0.20, 0.00 }, 0.8, 0.12, FALSE },
  { "D", { 0.25, 0.25, 0.20, 0.00 }, 0.6, 0.12, FALSE },
  { "S", { 0.20, 0.20, -0.20, 0.60 }, 0.8, 0.15, FALSE },
  { "Z", { 0.20, 0.20, -0.20, 0.60 }, 0.8, 0.15, FALSE },
  { "w", { 0.20, 0.15, -0.60, 0.90 }, 1.2, 0.18, FALSE },
  { "r", { 0.25, 0.25, -0.20, 0.40 }, 0.6, 0.18, FALSE },
  { "j", { 0.20, 0.20, 0.40, 0.00 }, 0.5, 0.15, FALSE },
  { "s", { 0.15, 0.15, 0.30, 0.00 }, 0.5, 0.12, FALSE },
  { "z", { 0.15, 0.15, 0.30, 0.00 }, 0.5, 0.12, FALSE },
  { "t", { 0.20, 0.20, 0.10, 0.00 }, 0.3, 0.10, FALSE },
  { "d", { 0.20, 0.20, 0.10, 0.00 }, 0.3, 0.10, FALSE },
  { "n", { 0.20, 0.20, 0.10, 0.00 }, 0.3, 0.10, FALSE },
  { "l", { 0.25, 0.25, 0.10, 0.00 }, 0.3, 0.12, FALSE },
  { "k", { 0.30, 0.30, 0.00, 0.00 }, 0.2, 0.10, FALSE },
  { "g", { 0.30, 0.30, 0.00, 0.00 }, 0.2, 0.10, FALSE },
  { "N", { 0.30, 0.30, 0.00, 0.00 }, 0.2, 0.10, FALSE },
  { "h", { 0.30, 0.30, 0.00, 0.00 }, 0.1, 0.10, FALSE },
};

static void
classify (Phone *ph)
{
  const char *n = ph->name;

  while (*n == '\'' || *n == ',')   /* stress marks */
    n++;
  ph->pause = (*n == '_' || *n == '\0' || *n == ' ');
  if (ph->pause) {
    ph->target = (Target) { 0, 0, 0, 0 };
    ph->strength = 0.6;
    ph->reach = 0.20;
    return;
  }
  for (guint i = 0; i < G_N_ELEMENTS (rules); i++)
    if (g_str_has_prefix (n, rules[i].prefix)) {
      ph->target = rules[i].t;
      ph->strength = rules[i].strength;
      ph->reach = rules[i].reach;
      ph->vowel = rules[i].vowel;
      return;
    }
  /* anything else: a weak neutral consonant */
  ph->target = (Target) { 0.25, 0.25, 0.0, 0.0 };
  ph->strength = 0.2;
  ph->reach = 0.10;
}

/* Cohen–Massaro blend at time t: Σ D_i T_i / Σ D_i with
 * D_i(t) = α_i exp(−θ_i |t − c_i|), θ_i = ln 20 / reach_i, plus a weak
 * constant pull to rest. */
static Target
blend (const Phone *ph, guint n, double t)
{
  Target acc = { 0, 0, 0, 0 };
  double wsum = 0.02;   /* rest */

  for (guint i = 0; i < n; i++) {
    double c = 0.5 * (ph[i].start + ph[i].end);
    double half = 0.5 * (ph[i].end - ph[i].start);
    double dist = MAX (0.0, fabs (t - c) - half);
    double d = ph[i].strength * exp (-log (20.0) / ph[i].reach * dist);

    if (d < 1e-6)
      continue;
    acc.jaw += d * ph[i].target.jaw;
    acc.open += d * ph[i].target.open;
    acc.width += d * ph[i].target.width;
    acc.round += d * ph[i].target.round;
    wsum += d;
  }
  acc.jaw /= wsum;
  acc.open /= wsum;
  acc.width /= wsum;
  acc.round /= wsum;
  return acc;
}

/* espeak-ng's phoneme events carry no stress marks, but its phoneme
 * transcription does ("b'3:tS"): mark the n-th vowel event stressed when the
 * n-th vowel of the transcription follows a stress mark. */
static void
mark_stress (GArray *phones, const char *text)
{
  const void *ptr = text;
  GString *tr = g_string_new (NULL);
  GArray *stress = g_array_new (FALSE, FALSE, sizeof (gboolean));
  guint v = 0;

  while (ptr != NULL) {
    const char *chunk = espeak_TextToPhonemes (&ptr, espeakCHARS_UTF8, 0);

    if (chunk == NULL)
      break;
    g_string_append (tr, chunk);
    g_string_append_c (tr, ' ');
  }
  for (const char *c = tr->str; *c;) {
    gboolean stressed = FALSE, matched = FALSE;

    if (*c == '\'' || *c == ',') {
      stressed = *c == '\'';
      c++;
      /* the stressed vowel is the first vowel after the mark */
      while (*c && *c != ' ') {
        for (guint i = 0; i < G_N_ELEMENTS (rules); i++)
          if (g_str_has_prefix (c, rules[i].prefix)) {
            if (rules[i].vowel) {
              g_array_append_val (stress, stressed);
              stressed = FALSE;
              matched = TRUE;
            }
            c += strlen (rules[i].prefix);
            break;
          }
        if (matched)
          break;
        if (*c && *c != ' ')
          c++;
      }
      continue;
    }
    for (guint i = 0; i < G_N_ELEMENTS (rules); i++)
      if (g_str_has_prefix (c, rules[i].prefix)) {
        if (rules[i].vowel)
          g_array_append_val (stress, stressed);
        c += strlen (rules[i].prefix);
        matched = TRUE;
        break;
      }
    if (!matched)
      c++;
  }
  for (guint i = 0; i < phones->len; i++) {
    Phone *ph = &g_array_index (phones, Phone, i);

    if (ph->vowel) {
      ph->stressed = v < stress->len && g_array_index (stress, gboolean, v);
      v++;
    }
  }
  g_array_unref (stress);
  g_string_free (tr, TRUE);
}

/* ---- the face -------------------------------------------------------- */

/* Displacement fields (in units of the inter-ocular distance) of each
 * articulation parameter over the 68 points. */
typedef enum { M_JAW, M_OPEN, M_WIDTH, M_ROUND, M_BROW, M_BLINK, N_MODES } Mode;

static void
build_modes (double modes[N_MODES][2 * NP], double *iod_out)
{
  const double *m = vp_layout_ibug68_mean ();
  double iod = hypot (m[2 * 45] - m[2 * 36], m[2 * 45 + 1] - m[2 * 36 + 1]);

  memset (modes, 0, sizeof (double) * N_MODES * 2 * NP);
  /* jaw: the chin and lower jaw drop, most at the chin; lower lip follows */
  for (int i = 3; i <= 13; i++)
    modes[M_JAW][2 * i + 1] = 0.30 * exp (-pow ((i - 8) / 3.0, 2));
  for (int i = 55; i <= 59; i++)
    modes[M_JAW][2 * i + 1] = 0.22;
  for (int i = 65; i <= 67; i++)
    modes[M_JAW][2 * i + 1] = 0.22;
  modes[M_JAW][2 * 48 + 1] = modes[M_JAW][2 * 54 + 1] = 0.08;
  /* lip opening on top of the jaw: inner lips part */
  for (int i = 61; i <= 63; i++)
    modes[M_OPEN][2 * i + 1] = -0.05;
  for (int i = 65; i <= 67; i++)
    modes[M_OPEN][2 * i + 1] += 0.16;
  for (int i = 56; i <= 58; i++)
    modes[M_OPEN][2 * i + 1] = 0.09;
  for (int i = 50; i <= 52; i++)
    modes[M_OPEN][2 * i + 1] = -0.03;
  /* width: corners out (image left corner 48/60 to −x, right 54/64 to +x) */
  modes[M_WIDTH][2 * 48] = -0.12;
  modes[M_WIDTH][2 * 54] = 0.12;
  modes[M_WIDTH][2 * 60] = -0.10;
  modes[M_WIDTH][2 * 64] = 0.10;
  modes[M_WIDTH][2 * 49] = modes[M_WIDTH][2 * 59] = -0.06;
  modes[M_WIDTH][2 * 53] = modes[M_WIDTH][2 * 55] = 0.06;
  /* rounding/protrusion: corners in, lips pout vertically */
  modes[M_ROUND][2 * 48] = 0.14;
  modes[M_ROUND][2 * 54] = -0.14;
  modes[M_ROUND][2 * 60] = 0.10;
  modes[M_ROUND][2 * 64] = -0.10;
  modes[M_ROUND][2 * 49] = modes[M_ROUND][2 * 59] = 0.07;
  modes[M_ROUND][2 * 53] = modes[M_ROUND][2 * 55] = -0.07;
  for (int i = 50; i <= 52; i++)
    modes[M_ROUND][2 * i + 1] = -0.03;
  for (int i = 56; i <= 58; i++)
    modes[M_ROUND][2 * i + 1] = 0.03;
  /* brows up, inner ends a little more */
  for (int i = 17; i <= 26; i++)
    modes[M_BROW][2 * i + 1] = -0.12 - ((i == 20 || i == 21 || i == 22 || i == 23) ? 0.03 : 0.0);
  /* blink: upper lids down to the lower lids, lower lids up a little */
  for (int i = 0; i < 2; i++) {
    int up[2] = { 37 + 6 * i, 38 + 6 * i }, lo[2] = { 41 + 6 * i, 40 + 6 * i };

    for (int k = 0; k < 2; k++) {
      double gap = (m[2 * lo[k] + 1] - m[2 * up[k] + 1]) / iod;

      modes[M_BLINK][2 * up[k] + 1] = 0.85 * gap;
      modes[M_BLINK][2 * lo[k] + 1] = -0.15 * gap;
    }
  }
  for (int k = 0; k < N_MODES; k++)
    for (int i = 0; i < 2 * NP; i++)
      modes[k][i] *= iod;
  *iod_out = iod;
}

/* ---- speech ------------------------------------------------------------ */

typedef struct {
  GArray *samples;   /* gint16 */
  GArray *phones;    /* Phone */
  gboolean stress_next;
} Synth;

static int
synth_cb (short *wav, int n, espeak_EVENT *events)
{
  Synth *s = events->user_data;

  if (wav != NULL && n > 0)
    g_array_append_vals (s->samples, wav, n);
  for (espeak_EVENT *e = events; e->type != espeakEVENT_LIST_TERMINATED; e++) {
    if (e->type == espeakEVENT_PHONEME) {
      Phone ph = { 0, };

      g_strlcpy (ph.name, e->id.string, sizeof ph.name);
      if (strcmp (ph.name, "'") == 0 || strcmp (ph.name, ",") == 0) {
        s->stress_next = ph.name[0] == '\'';
        continue;
      }
      ph.start = e->audio_position / 1000.0;
      ph.stressed = s->stress_next || ph.name[0] == '\'';
      classify (&ph);
      if (ph.vowel)
        s->stress_next = FALSE;
      if (s->phones->len > 0)
        g_array_index (s->phones, Phone, s->phones->len - 1).end = ph.start;
      g_array_append_val (s->phones, ph);
    }
  }
  return 0;
}

static gboolean
write_wav (const char *path, const gint16 *pcm, guint n, int rate)
{
  FILE *f = g_fopen (path, "wb");
  guint32 u32;
  guint16 u16;
  gboolean ok;

  if (f == NULL)
    return FALSE;
#define W32(v) (u32 = GUINT32_TO_LE (v), fwrite (&u32, 4, 1, f))
#define W16(v) (u16 = GUINT16_TO_LE (v), fwrite (&u16, 2, 1, f))
  fwrite ("RIFF", 1, 4, f);
  W32 (36 + 2 * n);
  fwrite ("WAVEfmt ", 1, 8, f);
  W32 (16);
  W16 (1);
  W16 (1);
  W32 ((guint32) rate);
  W32 ((guint32) rate * 2);
  W16 (2);
  W16 (16);
  fwrite ("data", 1, 4, f);
  W32 (2 * n);
#undef W32
#undef W16
  ok = fwrite (pcm, 2, n, f) == n;   /* little-endian host assumed (Debian amd64/arm64) */
  return fclose (f) == 0 && ok;
}

/* ---- video ------------------------------------------------------------- */

typedef struct {
  gint size;
  double rest[2 * NP];   /* portrait landmarks at video size, pixels */
  VpMesh *mesh;
  VpRetarget *rt;
  VpRetargetConfig cfg;
  VpMouthConfig mouth;
  VpImage src, dst;
  guint8 *src_buf, *dst_buf;
} Video;

static void
i420_alloc (VpImage *img, gint size, guint8 **buf)
{
  gint c = (size + 1) / 2;

  *buf = g_new0 (guint8, (gsize) size * size + 2 * (gsize) c * c);
  img->format = VP_IMAGE_I420;
  img->width = img->height = size;
  img->data[0] = *buf;
  img->data[1] = *buf + (gsize) size * size;
  img->data[2] = img->data[1] + (gsize) c * c;
  img->stride[0] = size;
  img->stride[1] = img->stride[2] = c;
}

/* The portrait scaled to size × size, as full-range BT.601 I420 (y4m C420jpeg). */
static gboolean
video_init (Video *vd, gint size, const char *png, const char *points, GError **error)
{
  cairo_surface_t *img = cairo_image_surface_create_from_png (png), *sc;
  cairo_t *cr;
  double pts[2 * NP];
  gint w, h, c = (size + 1) / 2;
  const guint8 *px;
  gint stride;

  memset (vd, 0, sizeof *vd);
  vd->size = size;
  if (cairo_surface_status (img) != CAIRO_STATUS_SUCCESS) {
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_FAILED, "cannot read the portrait %s", png);
    cairo_surface_destroy (img);
    return FALSE;
  }
  if (!vp_mesh_points_load (points, pts, error)) {
    cairo_surface_destroy (img);
    return FALSE;
  }
  w = cairo_image_surface_get_width (img);
  h = cairo_image_surface_get_height (img);
  sc = cairo_image_surface_create (CAIRO_FORMAT_RGB24, size, size);
  cr = cairo_create (sc);
  cairo_scale (cr, (double) size / w, (double) size / h);
  cairo_set_source_surface (cr, img, 0, 0);
  cairo_pattern_set_filter (cairo_get_source (cr), CAIRO_FILTER_BEST);
  cairo_paint (cr);
  cairo_destroy (cr);
  cairo_surface_flush (sc);
  for (gint i = 0; i < NP; i++) {
    vd->rest[2 * i] = pts[2 * i] * size / w;
    vd->rest[2 * i + 1] = pts[2 * i + 1] * size / h;
  }
  i420_alloc (&vd->src, size, &vd->src_buf);
  i420_alloc (&vd->dst, size, &vd->dst_buf);
  px = cairo_image_surface_get_data (sc);
  stride = cairo_image_surface_get_stride (sc);
  for (gint y = 0; y < size; y++)
    for (gint x = 0; x < size; x++) {
      guint32 v;
      double r, g, b;

      memcpy (&v, px + (gsize) y * stride + 4 * x, 4);   /* native-endian xRGB */
      r = (v >> 16) & 0xff;
      g = (v >> 8) & 0xff;
      b = v & 0xff;
      vd->src.data[0][(gsize) y * size + x] = (guint8) CLAMP (lround (0.299 * r + 0.587 * g + 0.114 * b), 0, 255);
    }
  for (gint y = 0; y < c; y++)
    for (gint x = 0; x < c; x++) {
      double r = 0, g = 0, b = 0;
      guint n = 0;

      for (gint dy = 0; dy < 2; dy++)
        for (gint dx = 0; dx < 2; dx++) {
          gint xx = MIN (2 * x + dx, size - 1), yy = MIN (2 * y + dy, size - 1);
          guint32 v;

          memcpy (&v, px + (gsize) yy * stride + 4 * xx, 4);
          r += (v >> 16) & 0xff;
          g += (v >> 8) & 0xff;
          b += v & 0xff;
          n++;
        }
      r /= n;
      g /= n;
      b /= n;
      vd->src.data[1][(gsize) y * c + x] = (guint8) CLAMP (lround (128 - 0.168736 * r - 0.331264 * g + 0.5 * b), 0, 255);
      vd->src.data[2][(gsize) y * c + x] = (guint8) CLAMP (lround (128 + 0.5 * r - 0.418688 * g - 0.081312 * b), 0, 255);
    }
  cairo_surface_destroy (sc);
  cairo_surface_destroy (img);
  vd->mesh = vp_mesh_new (vd->rest, size, size, error);
  if (vd->mesh == NULL)
    return FALSE;
  {
    guint ids[NP];

    for (guint i = 0; i < NP; i++)
      ids[i] = i;
    vd->rt = vp_retarget_new (NP, ids, NULL, error);
  }
  if (vd->rt == NULL || !vp_retarget_set_target (vd->rt, vd->rest)) {
    if (error && *error == NULL)
      g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_FAILED, "degenerate portrait landmarks in %s", points);
    return FALSE;
  }
  vp_retarget_config_init (&vd->cfg);
  vd->cfg.exaggeration = 1.0;
  vd->cfg.regions = VP_REGIONS_FACE;
  vd->cfg.region_scale = FALSE;   /* keeps the render map a similarity: invertible */
  vd->cfg.head_motion = TRUE;
  vp_mouth_config_init (&vd->mouth);
  return TRUE;
}

static void
video_clear (Video *vd)
{
  g_clear_pointer (&vd->mesh, vp_mesh_free);
  g_clear_pointer (&vd->rt, vp_retarget_free);
  g_clear_pointer (&vd->src_buf, g_free);
  g_clear_pointer (&vd->dst_buf, g_free);
}

static void
video_frame (Video *vd, FILE *f, const float *points, const float *pose)
{
  double dst68[2 * NP], head[6];
  gint c = (vd->size + 1) / 2;

  vp_retarget_apply (vd->rt, &vd->cfg, points, pose, dst68, head);
  vp_mesh_render (vd->mesh, &vd->src, &vd->dst, dst68, head, &vd->mouth, NULL);
  fputs ("FRAME\n", f);
  fwrite (vd->dst.data[0], 1, (gsize) vd->size * vd->size, f);
  fwrite (vd->dst.data[1], 1, (gsize) c * c, f);
  fwrite (vd->dst.data[2], 1, (gsize) c * c, f);
}

int
main (int argc, char **argv)
{
  gchar *out = NULL;
  gint seed = 1, n_sent = 12, n_voice = 4, test_sent = 3, test_voice = 1, video_size = 256;
  gboolean video = FALSE;
  gchar *portrait = NULL, *portrait_points = NULL;
  Video vd;
  GOptionEntry entries[] = {
    { "output", 'o', 0, G_OPTION_ARG_FILENAME, &out, "Directory to write the corpus to", "DIR" },
    { "seed", 's', 0, G_OPTION_ARG_INT, &seed, "Random seed (default 1)", "N" },
    { "sentences", 0, 0, G_OPTION_ARG_INT, &n_sent, "Sentences per voice (default 12, max 50)", "N" },
    { "voices", 0, 0, G_OPTION_ARG_INT, &n_voice, "Voices (default 4, max 6)", "N" },
    { "test-sentences", 0, 0, G_OPTION_ARG_INT, &test_sent, "Held-out sentences (default 3)", "N" },
    { "test-voices", 0, 0, G_OPTION_ARG_INT, &test_voice, "Held-out voices (default 1)", "N" },
    { "video", 0, 0, G_OPTION_ARG_NONE, &video, "Also render each utterance as <id>.y4m (the portrait deformed by the true face)", NULL },
    { "video-size", 0, 0, G_OPTION_ARG_INT, &video_size, "Video width and height (default 256)", "PX" },
    { "portrait", 0, 0, G_OPTION_ARG_FILENAME, &portrait, "Portrait PNG (default scikit-image's astronaut)", "PNG" },
    { "portrait-points", 0, 0, G_OPTION_ARG_FILENAME, &portrait_points, "Its 68 landmarks (default tests/data/astronaut.points)", "FILE" },
    { NULL }
  };
  g_autoptr (GOptionContext) ctx = g_option_context_new ("- generate a synthetic talking-face corpus");
  g_autoptr (GError) error = NULL;
  double modes[N_MODES][2 * NP], iod;
  const double *mean = vp_layout_ibug68_mean ();
  g_autofree gchar *manifest = NULL;
  GString *tsv = g_string_new ("id\tvoice\tsentence\tsplit\ttext\n");
  int rate;

  g_option_context_add_main_entries (ctx, entries, NULL);
  g_option_context_set_description (ctx, "Example:\n  vp-corpus -o corpus --seed 7 --sentences 12 --voices 4\n");
  if (!g_option_context_parse (ctx, &argc, &argv, &error) || out == NULL) {
    fprintf (stderr, "vp-corpus: %s\n", error ? error->message : "give the output directory with -o DIR");
    return 2;
  }
  n_sent = CLAMP (n_sent, 1, (gint) G_N_ELEMENTS (sentences));
  n_voice = CLAMP (n_voice, 1, (gint) G_N_ELEMENTS (voices));
  test_sent = CLAMP (test_sent, 0, n_sent - 1);
  test_voice = CLAMP (test_voice, 0, n_voice - 1);
  if (g_mkdir_with_parents (out, 0755) != 0) {
    fprintf (stderr, "vp-corpus: cannot create %s\n", out);
    return 1;
  }
  rate = espeak_Initialize (AUDIO_OUTPUT_SYNCHRONOUS, 200, NULL, espeakINITIALIZE_PHONEME_EVENTS);
  if (rate <= 0) {
    fprintf (stderr, "vp-corpus: espeak-ng failed to initialise (is espeak-ng-data installed?)\n");
    return 1;
  }
  espeak_SetSynthCallback (synth_cb);
  build_modes (modes, &iod);
  if (video) {
    g_autofree gchar *vp_path = g_build_filename (out, "video.points", NULL);
    GString *vps = g_string_new ("# vp-corpus --video: the portrait's landmarks at the video's size (pixels)\n");

    video_size = CLAMP (video_size, 64, 2048);
    if (!video_init (&vd, video_size, portrait ? portrait : VP_ASTRONAUT_PNG,
            portrait_points ? portrait_points : VP_ASTRONAUT_POINTS, &error)) {
      fprintf (stderr, "vp-corpus: %s\n", error->message);
      return 1;
    }
    g_string_append_printf (vps, "# size %d %d\n", video_size, video_size);
    for (int i = 0; i < NP; i++)
      g_string_append_printf (vps, "%.6f %.6f\n", vd.rest[2 * i], vd.rest[2 * i + 1]);
    if (!g_file_set_contents (vp_path, vps->str, -1, &error)) {
      fprintf (stderr, "vp-corpus: %s\n", error->message);
      return 1;
    }
    g_string_free (vps, TRUE);
    /* the portrait at rest (one second), for calibrating a tracker's own
     * landmark placement on it (vp-untrack) */
    {
      g_autofree gchar *rp = g_build_filename (out, "rest.y4m", NULL);
      FILE *fr = g_fopen (rp, "wb");
      gint c = (video_size + 1) / 2;

      if (fr == NULL) {
        fprintf (stderr, "vp-corpus: cannot write %s\n", rp);
        return 1;
      }
      fprintf (fr, "YUV4MPEG2 W%d H%d F%d:%d Ip A1:1 C420jpeg\n", video_size, video_size, FPS_N, FPS_D);
      for (int k = 0; k < 30; k++) {
        fputs ("FRAME\n", fr);
        fwrite (vd.src.data[0], 1, (gsize) video_size * video_size, fr);
        fwrite (vd.src.data[1], 1, (gsize) c * c, fr);
        fwrite (vd.src.data[2], 1, (gsize) c * c, fr);
      }
      if (fclose (fr) != 0) {
        fprintf (stderr, "vp-corpus: cannot write %s\n", rp);
        return 1;
      }
    }
  }

  for (gint v = 0; v < n_voice; v++) {
    for (gint s = 0; s < n_sent; s++) {
      /* held out: the last voices entirely, and the last sentences of every voice */
      const char *split = v >= n_voice - test_voice ? "test-voice"
          : s >= n_sent - test_sent ? "test-sentence" : "train";
      g_autofree gchar *id = g_strdup_printf ("v%d_s%02d", v, s);
      g_autofree gchar *base = g_build_filename (out, id, NULL);
      g_autofree gchar *wav = g_strconcat (base, ".wav", NULL);
      g_autofree gchar *phn = g_strconcat (base, ".phn", NULL);
      g_autofree gchar *csv = g_strconcat (base, ".csv", NULL);
      g_autofree gchar *art = g_strconcat (base, ".art.csv", NULL);
      g_autofree gchar *y4m = g_strconcat (base, ".y4m", NULL);
      FILE *fv = NULL;
      g_autoptr (GRand) rnd = g_rand_new_with_seed ((guint32) (seed * 1000003 + v * 101 + s));
      Synth sy = { g_array_new (FALSE, FALSE, sizeof (gint16)), g_array_new (FALSE, FALSE, sizeof (Phone)), FALSE };
      double dur, blink_at, ph[4], fr[4], amp[4];
      guint n_frames;
      FILE *f, *fa;
      const Phone *phones;
      guint n_ph;
      g_autofree double *brow_at = NULL;
      guint n_brow = 0;

      espeak_SetVoiceByName (voices[v].name);
      espeak_SetParameter (espeakRATE, voices[v].rate, 0);
      espeak_SetParameter (espeakPITCH, voices[v].pitch, 0);
      espeak_SetParameter (espeakRANGE, voices[v].range, 0);
      espeak_Synth (sentences[s], strlen (sentences[s]) + 1, 0, POS_CHARACTER, 0,
          espeakCHARS_UTF8, NULL, &sy);
      espeak_Synchronize ();
      dur = (double) sy.samples->len / rate;
      if (sy.phones->len > 0)
        g_array_index (sy.phones, Phone, sy.phones->len - 1).end = dur;
      mark_stress (sy.phones, sentences[s]);
      phones = (const Phone *) sy.phones->data;
      n_ph = sy.phones->len;

      if (!write_wav (wav, (const gint16 *) sy.samples->data, sy.samples->len, rate)) {
        fprintf (stderr, "vp-corpus: cannot write %s\n", wav);
        return 1;
      }
      f = g_fopen (phn, "w");
      for (guint i = 0; i < n_ph; i++)
        fprintf (f, "%.4f\t%.4f\t%s%s\n", phones[i].start, phones[i].end,
            phones[i].stressed ? "'" : "", phones[i].name);
      fclose (f);

      /* prosody: brow raises on some stressed vowels */
      brow_at = g_new (double, n_ph + 1);
      for (guint i = 0; i < n_ph; i++)
        if (phones[i].vowel && phones[i].stressed && g_rand_double (rnd) < 0.5)
          brow_at[n_brow++] = 0.5 * (phones[i].start + phones[i].end);
      blink_at = 0.5 + g_rand_double_range (rnd, 0.0, 2.5);
      for (int k = 0; k < 4; k++) {
        ph[k] = g_rand_double_range (rnd, 0, 2 * G_PI);
        fr[k] = g_rand_double_range (rnd, 0.15, 0.6);
        amp[k] = g_rand_double_range (rnd, 0.5, 1.0);
      }

      n_frames = (guint) ceil (dur * FPS_N / FPS_D);
      f = g_fopen (csv, "w");
      fprintf (f, "frame,time,tx,ty,scale,rotation");
      for (int i = 0; i < NP; i++)
        fprintf (f, ",x%d,y%d", i, i);
      fprintf (f, "\n");
      fa = g_fopen (art, "w");
      if (fa == NULL) {
        fprintf (stderr, "vp-corpus: cannot write %s\n", art);
        return 1;
      }
      fprintf (fa, "frame,time,jaw,open,width,round,brow,blink\n");
      if (video) {
        fv = g_fopen (y4m, "wb");
        if (fv == NULL) {
          fprintf (stderr, "vp-corpus: cannot write %s\n", y4m);
          return 1;
        }
        fprintf (fv, "YUV4MPEG2 W%d H%d F%d:%d Ip A1:1 C420jpeg\n", video_size, video_size, FPS_N, FPS_D);
        vp_retarget_reset_head (vd.rt);
      }
      for (guint k = 0; k < n_frames; k++) {
        double t = (double) k * FPS_D / FPS_N;
        float fpts[2 * NP], fpose[4];
        double pose[4];
        Target a = blend (phones, n_ph, t);
        double brow = 0, blink = 0, w[N_MODES];
        /* audio energy around t drives the brows a little */
        double e = 0;
        guint s0 = (guint) (t * rate), s1 = MIN (sy.samples->len, s0 + (guint) (0.033 * rate));

        for (guint i = s0; i < s1; i++) {
          double x = g_array_index (sy.samples, gint16, i) / 32768.0;
          e += x * x;
        }
        e = s1 > s0 ? sqrt (e / (s1 - s0)) : 0;
        for (guint b = 0; b < n_brow; b++)
          brow += exp (-pow ((t - brow_at[b]) / 0.12, 2));
        brow = MIN (1.0, 0.8 * brow + 1.5 * e);
        while (blink_at + 0.2 < t)
          blink_at += g_rand_double_range (rnd, 1.5, 5.0);
        if (fabs (t - blink_at) < 0.075)
          blink = 1.0 - fabs (t - blink_at) / 0.075;
        w[M_JAW] = a.jaw;
        w[M_OPEN] = a.open;
        w[M_WIDTH] = a.width;
        w[M_ROUND] = a.round;
        w[M_BROW] = brow;
        w[M_BLINK] = blink;
        fprintf (fa, "%u,%.6f", k, t);
        for (int mo = 0; mo < N_MODES; mo++)
          fprintf (fa, ",%.6f", w[mo]);
        fprintf (fa, "\n");
        /* slow head motion, plus a nod with the brows */
        pose[0] = 0.02 * amp[0] * sin (2 * G_PI * fr[0] * t + ph[0]);
        pose[1] = 0.02 * amp[1] * sin (2 * G_PI * fr[1] * t + ph[1]) + 0.01 * brow;
        pose[2] = 1.0 + 0.01 * amp[2] * sin (2 * G_PI * fr[2] * t + ph[2]);
        pose[3] = 0.03 * amp[3] * sin (2 * G_PI * fr[3] * t + ph[3]);
        fprintf (f, "%u,%.6f,%.6f,%.6f,%.6f,%.6f", k, t, pose[0], pose[1], pose[2], pose[3]);
        for (int i = 0; i < 4; i++)
          fpose[i] = (float) pose[i];
        for (int i = 0; i < 2 * NP; i++) {
          double p = mean[i];

          for (int mo = 0; mo < N_MODES; mo++)
            p += w[mo] * modes[mo][i];
          fprintf (f, ",%.6f", p);
          fpts[i] = (float) p;
        }
        fprintf (f, "\n");
        if (fv != NULL)
          video_frame (&vd, fv, fpts, fpose);
      }
      fclose (f);
      if (fclose (fa) != 0) {
        fprintf (stderr, "vp-corpus: cannot write %s\n", art);
        return 1;
      }
      if (fv != NULL && fclose (fv) != 0) {
        fprintf (stderr, "vp-corpus: cannot write %s\n", y4m);
        return 1;
      }
      g_string_append_printf (tsv, "%s\t%s\t%d\t%s\t%s\n", id, voices[v].name, s, split, sentences[s]);
      g_array_unref (sy.samples);
      g_array_unref (sy.phones);
    }
  }
  espeak_Terminate ();
  if (video)
    video_clear (&vd);
  manifest = g_build_filename (out, "corpus.tsv", NULL);
  if (!g_file_set_contents (manifest, tsv->str, -1, &error)) {
    fprintf (stderr, "vp-corpus: %s\n", error->message);
    return 1;
  }
  g_string_free (tsv, TRUE);
  /* the face at rest (every articulation weight 0), in the <id>.csv format */
  {
    g_autofree gchar *rest_csv = g_build_filename (out, "rest.csv", NULL);
    GString *r = g_string_new ("frame,time,tx,ty,scale,rotation");

    for (int i = 0; i < NP; i++)
      g_string_append_printf (r, ",x%d,y%d", i, i);
    g_string_append (r, "\n0,0.000000,0.000000,0.000000,1.000000,0.000000");
    for (int i = 0; i < 2 * NP; i++)
      g_string_append_printf (r, ",%.6f", mean[i]);
    g_string_append_c (r, '\n');
    if (!g_file_set_contents (rest_csv, r->str, -1, &error)) {
      fprintf (stderr, "vp-corpus: %s\n", error->message);
      return 1;
    }
    g_string_free (r, TRUE);
  }
  printf ("vp-corpus: %d voices × %d sentences written to %s (iod %.3f face units)\n", n_voice,
      n_sent, out, iod);
  g_free (out);
  g_free (portrait);
  g_free (portrait_points);
  return 0;
}
