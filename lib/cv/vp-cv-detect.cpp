/* voicepuppet — C bridge to OpenCV: grey frames and cascade face detection. */
#include "vp-cv-detect.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "vp-cv-track-internal.hpp"

/* Overlapping hits needed for a detection: 5 keeps collars and suits from
 * being taken for faces (OpenCV's default, 3, does not). */
#define MIN_NEIGHBOURS 5

/* ---- grey frames --------------------------------------------------------- */

extern "C" VpCvGray *
vp_cv_gray_new (void)
{
  try {
    return new _VpCvGray ();
  } catch (...) {
    return NULL;
  }
}

extern "C" void
vp_cv_gray_free (VpCvGray *gray)
{
  delete gray;
}

static int
bytes_per_pixel (VpCvPixels p)
{
  switch (p) {
    case VP_CV_PIXELS_GRAY8:
      return 1;
    case VP_CV_PIXELS_RGB:
    case VP_CV_PIXELS_BGR:
      return 3;
    case VP_CV_PIXELS_YUY2:
    case VP_CV_PIXELS_UYVY:
      return 2;
    default:
      return 4;
  }
}

/* Converts the view's region r into dst (a Mat of r's size). */
static bool
convert_region (const VpCvView *view, const cv::Rect &r, cv::Mat &dst, GError **error)
{
  const int bpp = bytes_per_pixel (view->pixels);
  /* Mats over the caller's pixels, with the caller's row stride; for the
   * 2-byte YUV layouts channel 0 (YUY2) or 1 (UYVY) is Y at every column */
  void *data = const_cast<guint8 *> (view->data + (size_t) r.y * view->stride + (size_t) r.x * bpp);
  size_t step = (size_t) view->stride;
  int w = r.width, h = r.height;

  switch (view->pixels) {
    case VP_CV_PIXELS_GRAY8:
      cv::Mat (h, w, CV_8UC1, data, step).copyTo (dst);
      break;
    case VP_CV_PIXELS_RGB:
      cv::cvtColor (cv::Mat (h, w, CV_8UC3, data, step), dst, cv::COLOR_RGB2GRAY);
      break;
    case VP_CV_PIXELS_BGR:
      cv::cvtColor (cv::Mat (h, w, CV_8UC3, data, step), dst, cv::COLOR_BGR2GRAY);
      break;
    case VP_CV_PIXELS_RGBX:
      cv::cvtColor (cv::Mat (h, w, CV_8UC4, data, step), dst, cv::COLOR_RGBA2GRAY);
      break;
    case VP_CV_PIXELS_BGRX:
      cv::cvtColor (cv::Mat (h, w, CV_8UC4, data, step), dst, cv::COLOR_BGRA2GRAY);
      break;
    case VP_CV_PIXELS_XRGB:
    case VP_CV_PIXELS_XBGR:{
      /* the same weights as cvtColor's, on channels 1..3 */
      cv::Matx14f w4 = view->pixels == VP_CV_PIXELS_XRGB
          ? cv::Matx14f (0.f, 0.299f, 0.587f, 0.114f)
          : cv::Matx14f (0.f, 0.114f, 0.587f, 0.299f);
      cv::transform (cv::Mat (h, w, CV_8UC4, data, step), dst, w4);
      break;
    }
    case VP_CV_PIXELS_YUY2:
      cv::extractChannel (cv::Mat (h, w, CV_8UC2, data, step), dst, 0);
      break;
    case VP_CV_PIXELS_UYVY:
      cv::extractChannel (cv::Mat (h, w, CV_8UC2, data, step), dst, 1);
      break;
    default:
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "unknown pixel layout %d",
          (int) view->pixels);
      return false;
  }
  return true;
}

static gboolean
check_view (const VpCvView *view, GError **error)
{
  if (view->data == NULL || view->width <= 0 || view->height <= 0
      || view->stride < view->width * bytes_per_pixel (view->pixels)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "a %d×%d frame with rows of %d bytes is not a valid image", view->width, view->height,
        view->stride);
    return FALSE;
  }
  return TRUE;
}

extern "C" gboolean
vp_cv_gray_set (VpCvGray *gray, const VpCvView *view, GError **error)
{
  g_return_val_if_fail (gray != NULL && view != NULL, FALSE);
  if (!check_view (view, error))
    return FALSE;
  VP_CV_TRY (error, FALSE, "converting a frame to grey",
    bool ok = false;

    vp_cv_serial ([&] {
      ok = convert_region (view, cv::Rect (0, 0, view->width, view->height), gray->mat, error);
    });
    if (!ok)
      return FALSE;
  )
  return TRUE;
}

extern "C" gboolean
vp_cv_gray_set_region (VpCvGray *gray, const VpCvView *view, const VpCvRect *roi,
    GError **error)
{
  g_return_val_if_fail (gray != NULL && view != NULL && roi != NULL, FALSE);
  if (!check_view (view, error))
    return FALSE;
  VP_CV_TRY (error, FALSE, "converting a frame to grey",
    cv::Rect r = cv::Rect (roi->x, roi->y, roi->width, roi->height)
        & cv::Rect (0, 0, view->width, view->height);
    cv::Mat part;
    bool ok = false;

    if (gray->mat.rows != view->height || gray->mat.cols != view->width
        || gray->mat.type () != CV_8UC1)
      gray->mat = cv::Mat::zeros (view->height, view->width, CV_8UC1);
    if (r.width <= 0 || r.height <= 0)
      return TRUE;
    part = gray->mat (r);
    vp_cv_serial ([&] { ok = convert_region (view, r, part, error); });
    if (!ok)
      return FALSE;
    /* (convert_region writes into part's own memory: same size and type) */
    if (part.data != gray->mat (r).data)
      part.copyTo (gray->mat (r));
  )
  return TRUE;
}

/* floor (a / b) for b > 0 */
static int
floor_div (int a, int b)
{
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

extern "C" gboolean
vp_cv_gray_set_zoomed (VpCvGray *gray, const VpCvView *view, gint zoom, const VpCvRect *roi,
    GError **error)
{
  g_return_val_if_fail (gray != NULL && view != NULL && zoom >= 1, FALSE);
  if (zoom == 1)
    return roi ? vp_cv_gray_set_region (gray, view, roi, error) : vp_cv_gray_set (gray, view, error);
  if (!check_view (view, error))
    return FALSE;
  VP_CV_TRY (error, FALSE, "enlarging a frame",
    const int W = view->width * zoom, H = view->height * zoom;
    /* the bicubic kernel reads up to 2 source pixels beyond the region:
     * with 3 more the region's pixels are the whole frame's */
    const int margin = 3;
    cv::Rect src (0, 0, view->width, view->height), dst, want;
    cv::Mat part, big;
    bool ok = false;

    if (roi) {
      int x0 = floor_div (roi->x, zoom) - margin, y0 = floor_div (roi->y, zoom) - margin;
      int x1 = floor_div (roi->x + roi->width - 1, zoom) + 1 + margin;
      int y1 = floor_div (roi->y + roi->height - 1, zoom) + 1 + margin;

      src &= cv::Rect (x0, y0, x1 - x0, y1 - y0);
    }
    if (gray->mat.rows != H || gray->mat.cols != W || gray->mat.type () != CV_8UC1)
      gray->mat = roi ? cv::Mat::zeros (H, W, CV_8UC1) : cv::Mat (H, W, CV_8UC1);
    if (src.width <= 0 || src.height <= 0)
      return TRUE;
    dst = cv::Rect (src.x * zoom, src.y * zoom, src.width * zoom, src.height * zoom);
    want = roi ? dst & cv::Rect (roi->x, roi->y, roi->width, roi->height) : dst;
    if (want.width <= 0 || want.height <= 0)
      return TRUE;
    vp_cv_serial ([&] {
      ok = convert_region (view, src, part, error);
      if (ok)
        cv::resize (part, big, dst.size (), 0, 0, cv::INTER_CUBIC);
    });
    if (!ok)
      return FALSE;
    big (want - dst.tl ()).copyTo (gray->mat (want));
  )
  return TRUE;
}

extern "C" gint
vp_cv_gray_width (const VpCvGray *gray)
{
  return gray->mat.cols;
}

extern "C" gint
vp_cv_gray_height (const VpCvGray *gray)
{
  return gray->mat.rows;
}

extern "C" const guint8 *
vp_cv_gray_data (const VpCvGray *gray, gint *stride)
{
  if (stride)
    *stride = (gint) gray->mat.step[0];
  return gray->mat.data;
}

extern "C" gboolean
vp_cv_gray_copy (VpCvGray *dst, const VpCvGray *src, GError **error)
{
  VP_CV_TRY (error, FALSE, "copying a frame",
    src->mat.copyTo (dst->mat);
  )
  return TRUE;
}

extern "C" void
vp_cv_gray_swap (VpCvGray *a, VpCvGray *b)
{
  std::swap (a->mat, b->mat);
}

/* ---- face detection ------------------------------------------------------ */

struct _VpCvDetector {
  cv::CascadeClassifier cascade;
  cv::Mat work;
  std::vector<cv::Rect> found;
};

extern "C" VpCvDetector *
vp_cv_detector_new (const char *cascade_path, GError **error)
{
  VpCvDetector *det = NULL;

  g_return_val_if_fail (cascade_path != NULL, NULL);
  /* (checked first: OpenCV would also log its own complaint to stderr) */
  if (!g_file_test (cascade_path, G_FILE_TEST_IS_REGULAR)) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "“%s” does not exist or is not a file",
        cascade_path);
    return NULL;
  }
  try {
    det = new _VpCvDetector ();
    if (!det->cascade.load (cascade_path) || det->cascade.empty ()) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "“%s” could not be read as an OpenCV cascade file", cascade_path);
      delete det;
      return NULL;
    }
  } catch (const cv::Exception &e) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "“%s” could not be read as an OpenCV cascade file: %s", cascade_path, e.what ());
    delete det;
    return NULL;
  } catch (const std::exception &e) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "loading “%s”: %s", cascade_path, e.what ());
    delete det;
    return NULL;
  } catch (...) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "loading “%s”: unknown C++ exception",
        cascade_path);
    delete det;
    return NULL;
  }
  return det;
}

extern "C" void
vp_cv_detector_free (VpCvDetector *det)
{
  delete det;
}

extern "C" gint
vp_cv_detector_detect (VpCvDetector *det, const VpCvGray *gray, const VpCvRect *roi,
    gint min_size, VpCvRect *faces, gint max_faces, GError **error)
{
  g_return_val_if_fail (det != NULL && gray != NULL, -1);
  if (gray->mat.empty ())
    return 0;
  VP_CV_TRY (error, -1, "detecting faces",
    cv::Rect r = roi ? vp_cv_clip_rect (gray->mat, roi->x, roi->y, roi->width, roi->height)
        : cv::Rect (0, 0, gray->mat.cols, gray->mat.rows);
    int n;

    det->found.clear ();
    if (r.width < min_size || r.height < min_size || r.width < 8 || r.height < 8)
      return 0;
    /* a flat region (a blank or faded-out frame) holds no face: skip the
     * cascade, the dearest step of all */
    {
      cv::Scalar mean, sd;

      cv::meanStdDev (gray->mat (r), mean, sd);
      if (sd[0] < 2.0)
        return 0;
    }
    /* (no histogram equalisation: the cascades normalise each window's
     * contrast themselves, and a global one would let far-away pixels
     * move the detections) */
    gray->mat (r).copyTo (det->work);
    /* pad to whole multiples of 32 pixels: the cascade's scale pyramid
     * depends on the image size, so this keeps detections (and all that
     * follows from them) the same for frames a few pixels wider or higher */
    if (r.width % 32 != 0 || r.height % 32 != 0)
      cv::copyMakeBorder (det->work, det->work, 0, (32 - r.height % 32) % 32, 0,
          (32 - r.width % 32) % 32, cv::BORDER_REPLICATE);
    det->cascade.detectMultiScale (det->work, det->found, 1.1, MIN_NEIGHBOURS, 0,
        cv::Size (MAX (min_size, 1), MAX (min_size, 1)));
    std::stable_sort (det->found.begin (), det->found.end (),
        [] (const cv::Rect &a, const cv::Rect &b) { return a.area () > b.area (); });
    n = (int) det->found.size ();
    /* (boxes reaching into the padding are clipped to the region) */
    for (int i = 0; i < n; i++)
      det->found[i] &= cv::Rect (0, 0, r.width, r.height);
    for (int i = 0; i < n && i < max_faces; i++) {
      faces[i].x = det->found[i].x + r.x;
      faces[i].y = det->found[i].y + r.y;
      faces[i].width = det->found[i].width;
      faces[i].height = det->found[i].height;
    }
    return n;
  )
}
