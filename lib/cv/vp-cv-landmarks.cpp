/* voicepuppet — C bridge to dlib's shape predictor. */
#include "vp-cv-landmarks.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include <dlib/image_processing/shape_predictor.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "vp-cv-track-internal.hpp"

/* One loaded model file. dlib::shape_predictor keeps its members private,
 * rounds its output to whole pixels and samples the image at whole pixels;
 * we read the same members from the file (in shape_predictor.h's
 * serialisation order) into flat arrays and run the same cascade with
 * sub-pixel output, bilinear sampling and rotated boxes (predict below).
 * Flat storage matters: the leaves are ~65 MB as floats, and summing 7500
 * of them per face is bound by memory latency unless they are fetched
 * ahead — and they are stored as 16-bit integers with one scale per
 * level (half the memory traffic; the rounding moves a point by ~1e-5 of
 * the box, a thousandth of a pixel).
 * Immutable after loading, so handles on many threads may share it. */
struct VpCvLevel {
  std::vector<guint32> anchor;        /* per feature pixel: anchoring point */
  std::vector<float> delta;           /* per feature pixel: (dx, dy) from it */
  std::vector<guint32> split_idx;     /* per split: feature pixel pair */
  std::vector<float> split_thresh;
  std::vector<guint32> tree_split;    /* per tree + 1: first split */
  std::vector<guint64> tree_leaf;     /* per tree: first leaf value */
  std::vector<float> leaves;          /* leaf vectors, dim floats each (while loading) */
  std::vector<gint16> q;              /* the leaves, quantised: value = scale × q (until packed) */
  const gint16 *leaf_q = NULL;        /* the same, in the model's leaf store */
  float scale;
};

/* Replaces a level's float leaves by 16-bit integers and a scale. */
static void
quantise_level (VpCvLevel &lv)
{
  float top = 0;

  for (float v : lv.leaves) {
    if (!std::isfinite (v))
      throw std::runtime_error ("a leaf value is not a finite number");
    top = std::max (top, std::fabs (v));
  }
  lv.scale = top > 0 ? top / 32767.f : 1.f;
  lv.q.resize (lv.leaves.size ());
  for (size_t i = 0; i < lv.leaves.size (); i++)
    lv.q[i] = (gint16) std::lround (lv.leaves[i] / lv.scale);
  std::vector<float> ().swap (lv.leaves);
}

/* All levels' quantised leaves in one block (~22 MB for the 68-point
 * model). Every prediction reads ~5000 leaves of 272 bytes scattered over
 * it: with 4 KB pages nearly every one is a TLB miss and a page walk (the
 * fetch-ahead then stalls on them), so on Linux the block is 2 MB-aligned
 * and asks for transparent huge pages (11 pages instead of 5500). */
struct VpCvLeafStore {
  gint16 *data = NULL;
  void *map = NULL;                   /* the mapping, when mapped */
  size_t map_bytes = 0;

  VpCvLeafStore () = default;
  VpCvLeafStore (const VpCvLeafStore &) = delete;
  VpCvLeafStore &operator= (const VpCvLeafStore &) = delete;
  void alloc (size_t n) {
    const size_t huge = (size_t) 2 << 20, bytes = std::max (n, (size_t) 1) * sizeof (gint16);

#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= huge) {
      size_t len = (bytes + huge - 1) / huge * huge + huge;
      void *m = mmap (NULL, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);

      if (m != MAP_FAILED) {
        guintptr at = ((guintptr) m + huge - 1) / huge * huge;

        (void) madvise ((void *) at, len - (at - (guintptr) m), MADV_HUGEPAGE);
        map = m;
        map_bytes = len;
        data = (gint16 *) at;
        return;
      }
    }
#endif
    data = (gint16 *) g_malloc (bytes);
  }
  ~VpCvLeafStore () {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (map) {
      munmap (map, map_bytes);
      return;
    }
#endif
    g_free (data);
  }
};

struct VpCvModel {
  dlib::matrix<float, 0, 1> initial;
  std::vector<VpCvLevel> levels;
  VpCvLeafStore leaf_store;
};

/* Moves every level's quantised leaves into the model's leaf store. */
static void
pack_leaves (VpCvModel &md)
{
  size_t total = 0, at = 0;

  for (const VpCvLevel &lv : md.levels)
    total += lv.q.size ();
  md.leaf_store.alloc (total);
  for (VpCvLevel &lv : md.levels) {
    std::copy (lv.q.begin (), lv.q.end (), md.leaf_store.data + at);
    lv.leaf_q = md.leaf_store.data + at;
    at += lv.q.size ();
    std::vector<gint16> ().swap (lv.q);
  }
}

/* A loaded model as the C side sees it: refcounted, immutable, owned by
 * whoever loaded it (a tracker, or a cache in the GStreamer element). */
struct _VpCvShapeModel {
  gatomicrefcount ref;
  std::string path;
  std::shared_ptr<const VpCvModel> model;
};

struct _VpCvLandmarker {
  VpCvShapeModel *sm;                 /* a reference */
  const VpCvModel *model;             /* sm->model */
  std::vector<float> mean;            /* model->initial as floats */
  std::vector<float> shape;           /* scratch */
  std::vector<float> features;
  std::vector<guint64> leaf;
  std::vector<gint32> acc;
};

/* The slow, general way: dlib's own deserialisation from a stream, then
 * flattening. Used when the fast reader below meets something it does not
 * know (e.g. dlib's old text encoding of floats). */
static std::shared_ptr<VpCvModel>
load_model_dlib (const std::string &path)
{
  std::ifstream in (path, std::ios::binary);
  auto model = std::make_shared<VpCvModel> ();
  std::vector<std::vector<dlib::impl::regression_tree>> forests;
  std::vector<std::vector<unsigned long>> anchor_idx;
  std::vector<std::vector<dlib::vector<float, 2>>> deltas;
  int version = 0;
  long dim;

  if (!in)
    throw std::runtime_error ("cannot open the file");
  dlib::deserialize (version, in);
  if (version != 1)
    throw std::runtime_error ("not a shape predictor of a known version");
  dlib::deserialize (model->initial, in);
  dlib::deserialize (forests, in);
  dlib::deserialize (anchor_idx, in);
  dlib::deserialize (deltas, in);
  dim = model->initial.size ();
  if (dim < 2 || dim % 2 != 0 || forests.size () != anchor_idx.size ()
      || forests.size () != deltas.size ())
    throw std::runtime_error ("inconsistent model");
  model->levels.resize (forests.size ());
  for (size_t it = 0; it < forests.size (); it++) {
    VpCvLevel &lv = model->levels[it];
    const size_t n_feat = deltas[it].size ();
    size_t n_splits = 0, n_leaves = 0;

    if (anchor_idx[it].size () != n_feat)
      throw std::runtime_error ("inconsistent model");
    for (size_t f = 0; f < n_feat; f++) {
      if (anchor_idx[it][f] >= (unsigned long) dim / 2)
        throw std::runtime_error ("inconsistent model");
      lv.anchor.push_back ((guint32) anchor_idx[it][f]);
      lv.delta.push_back (deltas[it][f].x ());
      lv.delta.push_back (deltas[it][f].y ());
    }
    for (const auto &tree : forests[it]) {
      n_splits += tree.splits.size ();
      n_leaves += tree.leaf_values.size ();
    }
    lv.split_idx.reserve (2 * n_splits);
    lv.split_thresh.reserve (n_splits);
    lv.leaves.reserve (n_leaves * dim);
    for (auto &tree : forests[it]) {
      if (tree.leaf_values.size () != tree.splits.size () + 1)
        throw std::runtime_error ("inconsistent model");
      lv.tree_split.push_back ((guint32) lv.split_thresh.size ());
      lv.tree_leaf.push_back ((guint64) lv.leaves.size ());
      for (const auto &sp : tree.splits) {
        if (sp.idx1 >= n_feat || sp.idx2 >= n_feat)
          throw std::runtime_error ("inconsistent model");
        lv.split_idx.push_back ((guint32) sp.idx1);
        lv.split_idx.push_back ((guint32) sp.idx2);
        lv.split_thresh.push_back (sp.thresh);
      }
      for (const auto &leaf : tree.leaf_values) {
        if (leaf.size () != dim)
          throw std::runtime_error ("inconsistent model");
        lv.leaves.insert (lv.leaves.end (), leaf.begin (), leaf.end ());
      }
      /* free dlib's copy as we go: peak memory stays near one model */
      std::vector<dlib::impl::split_feature> ().swap (tree.splits);
      std::vector<dlib::matrix<float, 0, 1>> ().swap (tree.leaf_values);
    }
    lv.tree_split.push_back ((guint32) lv.split_thresh.size ());
    quantise_level (lv);
  }
  pack_leaves (*model);
  return model;
}

/* The fast way: the file mapped into memory and decoded straight into the
 * flat arrays (dlib/serialize.h's encoding: integers as a control byte —
 * byte count, 0x80 = negative — then little-endian bytes; floats as an
 * int64 mantissa and int16 exponent, 32000…32002 for ±inf and NaN;
 * matrices as −rows, −columns, then elements; vectors as a length, then
 * elements). Ten times quicker than going through std::istream and 120 000
 * small matrices, which matters under valgrind. */
struct VpCvFormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct VpCvReader {
  const guint8 *p, *end;

  guint64 raw (int max_bytes, bool *negative) {
    if (p >= end)
      throw VpCvFormatError ("truncated");
    guint8 ctl = *p++;
    int size = ctl & 0x0F;
    guint64 v = 0;

    if ((ctl & 0x70) != 0 || size == 0 || size > max_bytes || end - p < size)
      throw VpCvFormatError ("unexpected encoding");
    for (int i = size - 1; i >= 0; i--)
      v = (v << 8) | p[i];
    p += size;
    *negative = (ctl & 0x80) != 0;
    return v;
  }
  guint64 u (int max_bytes = 8) {
    bool neg;
    guint64 v = raw (max_bytes, &neg);

    if (neg)
      throw VpCvFormatError ("unexpected encoding");
    return v;
  }
  gint64 i (int max_bytes = 8) {
    bool neg;
    guint64 v = raw (max_bytes, &neg);

    if (v > (guint64) G_MAXINT64)
      throw VpCvFormatError ("unexpected encoding");
    return neg ? -(gint64) v : (gint64) v;
  }
  float f () {
    gint64 mantissa = i (8);
    gint64 exponent = i (2);

    if (exponent < 32000)
      return std::ldexp ((float) mantissa, (int) exponent);
    if (exponent == 32000)
      return std::numeric_limits<float>::infinity ();
    if (exponent == 32001)
      return -std::numeric_limits<float>::infinity ();
    return std::numeric_limits<float>::quiet_NaN ();
  }
  size_t count (size_t limit) {
    guint64 n = u ();

    if (n > limit)
      throw VpCvFormatError ("implausible size");
    return (size_t) n;
  }
};

static std::shared_ptr<VpCvModel>
load_model_fast (const std::string &path)
{
  GError *error = NULL;
  GMappedFile *file = g_mapped_file_new (path.c_str (), FALSE, &error);
  auto model = std::make_shared<VpCvModel> ();

  if (file == NULL) {
    std::string msg (error->message);

    g_error_free (error);
    throw std::runtime_error (msg);
  }
  try {
    const guint8 *data = (const guint8 *) g_mapped_file_get_contents (file);
    VpCvReader r = { data, data + g_mapped_file_get_length (file) };
    const size_t big = g_mapped_file_get_length (file);
    size_t n_levels;
    long dim;

    if (r.i (4) != 1)
      throw std::runtime_error ("not a shape predictor of a known version");
    {
      gint64 nr = r.i (), nc = r.i ();

      nr = nr < 0 ? -nr : nr;
      nc = nc < 0 ? -nc : nc;
      if (nc != 1 || nr < 2 || nr % 2 != 0 || (size_t) nr > big)
        throw std::runtime_error ("no usable mean shape");
      dim = (long) nr;
      model->initial.set_size (dim);
      for (long k = 0; k < dim; k++)
        model->initial (k) = r.f ();
    }
    n_levels = r.count (big);
    model->levels.resize (n_levels);
    for (VpCvLevel &lv : model->levels) {
      size_t n_trees = r.count (big);

      for (size_t t = 0; t < n_trees; t++) {
        size_t n_splits = r.count (big), n_leaves;

        lv.tree_split.push_back ((guint32) lv.split_thresh.size ());
        for (size_t k = 0; k < n_splits; k++) {
          lv.split_idx.push_back ((guint32) r.u ());
          lv.split_idx.push_back ((guint32) r.u ());
          lv.split_thresh.push_back (r.f ());
        }
        n_leaves = r.count (big);
        if (n_leaves != n_splits + 1)
          throw std::runtime_error ("inconsistent model");
        if (t == 0) {
          /* trees of a level have the same depth: size the arrays once */
          lv.split_idx.reserve (2 * n_trees * n_splits);
          lv.split_thresh.reserve (n_trees * n_splits);
          lv.leaves.reserve (n_trees * n_leaves * (size_t) dim);
        }
        lv.tree_leaf.push_back ((guint64) lv.leaves.size ());
        for (size_t k = 0; k < n_leaves; k++) {
          gint64 nr = r.i (), nc = r.i ();
          size_t at = lv.leaves.size ();

          if ((nr != dim && nr != -dim) || (nc != 1 && nc != -1))
            throw std::runtime_error ("inconsistent model");
          lv.leaves.resize (at + (size_t) dim);
          for (long j = 0; j < dim; j++)
            lv.leaves[at + j] = r.f ();
        }
      }
      lv.tree_split.push_back ((guint32) lv.split_thresh.size ());
      quantise_level (lv);
    }
    if (r.count (big) != n_levels)
      throw std::runtime_error ("inconsistent model");
    for (VpCvLevel &lv : model->levels) {
      size_t n_feat = r.count (big);

      for (size_t k = 0; k < n_feat; k++) {
        guint64 a = r.u ();

        if (a >= (guint64) dim / 2)
          throw std::runtime_error ("inconsistent model");
        lv.anchor.push_back ((guint32) a);
      }
    }
    if (r.count (big) != n_levels)
      throw std::runtime_error ("inconsistent model");
    for (VpCvLevel &lv : model->levels) {
      size_t n_feat = r.count (big);

      if (n_feat != lv.anchor.size ())
        throw std::runtime_error ("inconsistent model");
      for (size_t k = 0; k < 2 * n_feat; k++)
        lv.delta.push_back (r.f ());
      for (guint32 ix : lv.split_idx)
        if (ix >= n_feat)
          throw std::runtime_error ("inconsistent model");
    }
  } catch (...) {
    g_mapped_file_unref (file);
    throw;
  }
  g_mapped_file_unref (file);
  pack_leaves (*model);
  return model;
}

static std::shared_ptr<VpCvModel>
load_model (const std::string &path)
{
  try {
    return load_model_fast (path);
  } catch (const VpCvFormatError &) {
    return load_model_dlib (path);
  }
}

extern "C" VpCvShapeModel *
vp_cv_shape_model_load (const char *path, GError **error)
{
  VpCvShapeModel *sm = NULL;

  g_return_val_if_fail (path != NULL, NULL);
  try {
    std::shared_ptr<VpCvModel> model = load_model (path);

    sm = new _VpCvShapeModel ();
    g_atomic_ref_count_init (&sm->ref);
    sm->path = path;
    sm->model = model;
  } catch (const std::exception &e) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "“%s” could not be read as a dlib shape predictor: %s", path, e.what ());
    delete sm;
    return NULL;
  } catch (...) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "“%s” could not be read as a dlib shape predictor", path);
    delete sm;
    return NULL;
  }
  return sm;
}

extern "C" VpCvShapeModel *
vp_cv_shape_model_ref (VpCvShapeModel *sm)
{
  g_return_val_if_fail (sm != NULL, NULL);
  g_atomic_ref_count_inc (&sm->ref);
  return sm;
}

extern "C" void
vp_cv_shape_model_unref (VpCvShapeModel *sm)
{
  if (sm != NULL && g_atomic_ref_count_dec (&sm->ref))
    delete sm;
}

extern "C" const char *
vp_cv_shape_model_path (const VpCvShapeModel *sm)
{
  return sm->path.c_str ();
}

extern "C" guint
vp_cv_shape_model_n_points (const VpCvShapeModel *sm)
{
  return (guint) sm->model->initial.size () / 2;
}

extern "C" VpCvLandmarker *
vp_cv_landmarker_new (VpCvShapeModel *sm)
{
  VpCvLandmarker *lm = NULL;

  g_return_val_if_fail (sm != NULL, NULL);
  try {
    lm = new _VpCvLandmarker ();
    lm->mean.assign (sm->model->initial.begin (), sm->model->initial.end ());
  } catch (...) {
    delete lm;
    return NULL;   /* out of memory */
  }
  lm->sm = vp_cv_shape_model_ref (sm);
  lm->model = sm->model.get ();
  return lm;
}

extern "C" void
vp_cv_landmarker_free (VpCvLandmarker *lm)
{
  if (lm == NULL)
    return;
  vp_cv_shape_model_unref (lm->sm);
  delete lm;
}

extern "C" guint
vp_cv_landmarker_n_points (const VpCvLandmarker *lm)
{
  return (guint) lm->model->initial.size () / 2;
}

extern "C" const float *
vp_cv_landmarker_mean_shape (const VpCvLandmarker *lm)
{
  return lm->mean.data ();
}

extern "C" void
vp_cv_landmarker_box_of (const VpCvLandmarker *lm, const float *pts, const guint *ids, guint n,
    VpCvFaceBox *box)
{
  const std::vector<float> &mean = lm->mean;
  const guint n_model = (guint) mean.size () / 2;
  double mux = 0, muy = 0, mpx = 0, mpy = 0, suu = 0, a = 0, b = 0, s, theta;
  guint used = 0;

  /* least-squares similarity p ≈ s R(θ) u + t */
  for (guint i = 0; i < n; i++) {
    guint k = ids ? ids[i] : i;

    if (k >= n_model)
      continue;
    mux += mean[2 * k];
    muy += mean[2 * k + 1];
    mpx += pts[2 * i];
    mpy += pts[2 * i + 1];
    used++;
  }
  if (used < 2) {
    box->cx = box->cy = box->size = box->angle = 0;
    return;
  }
  mux /= used;
  muy /= used;
  mpx /= used;
  mpy /= used;
  for (guint i = 0; i < n; i++) {
    guint k = ids ? ids[i] : i;

    if (k >= n_model)
      continue;
    double ux = mean[2 * k] - mux, uy = mean[2 * k + 1] - muy;
    double px = pts[2 * i] - mpx, py = pts[2 * i + 1] - mpy;

    suu += ux * ux + uy * uy;
    a += ux * px + uy * py;
    b += ux * py - uy * px;
  }
  s = suu > 0 ? std::sqrt (a * a + b * b) / suu : 0;
  theta = std::atan2 (b, a);
  /* the box centre is the image of (0.5, 0.5) */
  {
    double dx = 0.5 - mux, dy = 0.5 - muy, c = std::cos (theta), sn = std::sin (theta);

    box->cx = mpx + s * (c * dx - sn * dy);
    box->cy = mpy + s * (sn * dx + c * dy);
  }
  box->size = s;
  box->angle = theta;
}

/* Bilinear grey value at (x, y); 0 outside the image, as dlib does. */
static inline float
sample (const cv::Mat &m, float x, float y)
{
  int x0 = (int) std::floor (x), y0 = (int) std::floor (y);
  float fx = x - x0, fy = y - y0;

  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) {
    int xi = (int) std::lround (x), yi = (int) std::lround (y);

    return (xi >= 0 && yi >= 0 && xi < m.cols && yi < m.rows) ? m.at<uchar> (yi, xi) : 0.f;
  }
  const uchar *r0 = m.ptr<uchar> (y0) + x0, *r1 = m.ptr<uchar> (y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

/* The similarity (2×2 part) mapping shape `from` onto shape `to`, both
 * n points: dlib's find_tform_between_shapes() without the translation. */
static void
similarity_2x2 (const float *from, const float *to, long n, float m[4])
{
  double fx = 0, fy = 0, tx = 0, ty = 0, sff = 0, a = 0, b = 0;

  for (long i = 0; i < n; i++) {
    fx += from[2 * i];
    fy += from[2 * i + 1];
    tx += to[2 * i];
    ty += to[2 * i + 1];
  }
  fx /= n;
  fy /= n;
  tx /= n;
  ty /= n;
  for (long i = 0; i < n; i++) {
    double ux = from[2 * i] - fx, uy = from[2 * i + 1] - fy;
    double vx = to[2 * i] - tx, vy = to[2 * i + 1] - ty;

    sff += ux * ux + uy * uy;
    a += ux * vx + uy * vy;
    b += ux * vy - uy * vx;
  }
  a /= sff;
  b /= sff;
  m[0] = (float) a;
  m[1] = (float) -b;
  m[2] = (float) b;
  m[3] = (float) a;
}

extern "C" gboolean
vp_cv_landmarker_fit (VpCvLandmarker *lm, const VpCvGray *gray, const VpCvFaceBox *box,
    float *pts, GError **error)
{
  g_return_val_if_fail (lm != NULL && gray != NULL && box != NULL && pts != NULL, FALSE);
  if (!(box->size >= 8.0) || !std::isfinite (box->cx) || !std::isfinite (box->cy)
      || !std::isfinite (box->angle)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the face box is too small or not finite");
    return FALSE;
  }
  if (gray->mat.empty ()) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "no frame to predict landmarks in");
    return FALSE;
  }
  VP_CV_TRY (error, FALSE, "predicting landmarks",
    const VpCvModel &md = *lm->model;
    const long dim = md.initial.size (), n = dim / 2;
    const float *initial = &md.initial (0);
    /* the unit box to the image: x = centre + size R(θ) (u − ½) */
    const float c = (float) (box->size * std::cos (box->angle));
    const float s = (float) (box->size * std::sin (box->angle));
    const float bx = (float) box->cx - 0.5f * (c - s), by = (float) box->cy - 0.5f * (s + c);
    float *shape;

    lm->shape.assign (initial, initial + dim);
    lm->acc.resize (dim);
    shape = lm->shape.data ();
    for (const VpCvLevel &lv : md.levels) {
      const size_t n_feat = lv.anchor.size (), n_trees = lv.tree_leaf.size ();
      float t[4];

      /* feature pixels relative to the current shape (dlib's
       * extract_feature_pixel_values(), in the rotated box) */
      similarity_2x2 (initial, shape, n, t);
      lm->features.resize (n_feat);
      for (size_t i = 0; i < n_feat; i++) {
        const float dx = lv.delta[2 * i], dy = lv.delta[2 * i + 1];
        const float u = t[0] * dx + t[1] * dy + shape[2 * lv.anchor[i]];
        const float v = t[2] * dx + t[3] * dy + shape[2 * lv.anchor[i] + 1];

        lm->features[i] = sample (gray->mat, bx + c * u - s * v, by + s * u + c * v);
      }
      /* every tree of the level sees the same features: find all leaves
       * first, then sum them fetching ahead */
      lm->leaf.resize (n_trees);
      for (size_t k = 0; k < n_trees; k++) {
        const guint32 s0 = lv.tree_split[k], ns = lv.tree_split[k + 1] - s0;
        guint32 i = 0;

        while (i < ns) {
          const guint32 *ix = &lv.split_idx[2 * (s0 + i)];

          i = lm->features[ix[0]] - lm->features[ix[1]] > lv.split_thresh[s0 + i]
              ? 2 * i + 1 : 2 * i + 2;
        }
        lm->leaf[k] = lv.tree_leaf[k] + (guint64) (i - ns) * dim;
      }
      std::fill (lm->acc.begin (), lm->acc.end (), 0);
      for (size_t k = 0; k < n_trees; k++) {
        const gint16 *leaf = lv.leaf_q + lm->leaf[k];
        gint32 *acc = lm->acc.data ();

        if (k + 16 < n_trees) {
          const char *ahead = (const char *) (lv.leaf_q + lm->leaf[k + 16]);

          for (long off = 0; off < dim * (long) sizeof (gint16); off += 64)
            __builtin_prefetch (ahead + off);
        }
        for (long j = 0; j < dim; j++)
          acc[j] += leaf[j];
      }
      for (long j = 0; j < dim; j++)
        shape[j] += lv.scale * (float) lm->acc[j];
    }
    for (long i = 0; i < n; i++) {
      const float u = shape[2 * i], v = shape[2 * i + 1];

      pts[2 * i] = bx + c * u - s * v;
      pts[2 * i + 1] = by + s * u + c * v;
    }
  )
  return TRUE;
}
