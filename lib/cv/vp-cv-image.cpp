/* voicepuppet — C bridge to OpenCV: still images in and out. */
#include "vp-cv-image.h"

#include <cstring>
#include <exception>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/vp-error.h"

extern "C" VpRgbaImage *
vp_rgba_image_new (gint width, gint height)
{
  VpRgbaImage *image;

  if (width < 1 || height < 1 || width > VP_CV_IMAGE_MAX_SIDE || height > VP_CV_IMAGE_MAX_SIDE)
    return NULL;
  image = g_new0 (VpRgbaImage, 1);
  image->width = width;
  image->height = height;
  image->stride = 4 * width;
  image->data = (guint8 *) g_malloc0 ((gsize) image->stride * (gsize) height);
  return image;
}

extern "C" void
vp_rgba_image_free (VpRgbaImage *image)
{
  if (image == NULL)
    return;
  g_free (image->data);
  g_free (image);
}

/* Any decoded Mat (1, 3 or 4 channels, 8 or 16 bits) → RGBA. */
static VpRgbaImage *
rgba_from_mat (const cv::Mat &decoded, GError **error)
{
  cv::Mat m8, rgba;

  if (decoded.cols > VP_CV_IMAGE_MAX_SIDE || decoded.rows > VP_CV_IMAGE_MAX_SIDE) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the image is %d × %d pixels, larger than the %d pixels per side supported",
        decoded.cols, decoded.rows, VP_CV_IMAGE_MAX_SIDE);
    return NULL;
  }
  if (decoded.depth () == CV_8U)
    m8 = decoded;
  else if (decoded.depth () == CV_16U)
    decoded.convertTo (m8, CV_8U, 1.0 / 257.0);
  else
    decoded.convertTo (m8, CV_8U, 255.0);
  switch (m8.channels ()) {
    case 1:
      cv::cvtColor (m8, rgba, cv::COLOR_GRAY2RGBA);
      break;
    case 3:
      cv::cvtColor (m8, rgba, cv::COLOR_BGR2RGBA);
      break;
    case 4:
      cv::cvtColor (m8, rgba, cv::COLOR_BGRA2RGBA);
      break;
    default:
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the image has %d channels; only grey, colour and colour with alpha are supported",
          m8.channels ());
      return NULL;
  }
  VpRgbaImage *image = vp_rgba_image_new (rgba.cols, rgba.rows);
  if (image == NULL) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the image is empty");
    return NULL;
  }
  for (int y = 0; y < rgba.rows; y++)
    memcpy (image->data + (gsize) y * image->stride, rgba.ptr (y), (gsize) rgba.cols * 4);
  return image;
}

/* The size a PNG or JPEG header announces, without decoding (so that a
 * forged header cannot make the decoder allocate gigabytes). FALSE when the
 * header is not recognised; the decoder then decides. */
static gboolean
header_size (const guint8 *d, gsize n, guint64 *w, guint64 *h)
{
  static const guint8 png_sig[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };

  if (n >= 24 && memcmp (d, png_sig, 8) == 0 && memcmp (d + 12, "IHDR", 4) == 0) {
    *w = ((guint64) d[16] << 24) | ((guint64) d[17] << 16) | ((guint64) d[18] << 8) | d[19];
    *h = ((guint64) d[20] << 24) | ((guint64) d[21] << 16) | ((guint64) d[22] << 8) | d[23];
    return TRUE;
  }
  if (n >= 4 && d[0] == 0xFF && d[1] == 0xD8) {
    gsize i = 2;

    /* walk the markers up to the first start-of-frame */
    while (i + 4 <= n) {
      guint8 m;
      gsize len;

      if (d[i] != 0xFF)
        return FALSE;
      m = d[i + 1];
      if (m == 0xFF) {
        i++;
        continue;
      }
      if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {
        i += 2;
        continue;
      }
      len = ((gsize) d[i + 2] << 8) | d[i + 3];
      if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
        if (i + 9 > n || len < 7)
          return FALSE;
        *h = ((guint64) d[i + 5] << 8) | d[i + 6];
        *w = ((guint64) d[i + 7] << 8) | d[i + 8];
        return TRUE;
      }
      if (len < 2)
        return FALSE;
      i += 2 + len;
    }
  }
  return FALSE;
}

extern "C" VpRgbaImage *
vp_cv_image_decode (const guint8 *data, gsize size, GError **error)
{
  guint64 hw, hh;

  g_return_val_if_fail (data != NULL || size == 0, NULL);
  if (size == 0) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the file is empty");
    return NULL;
  }
  if (size > (gsize) VP_CV_IMAGE_MAX_FILE_SIZE) {
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "the file is larger than %d MB",
        VP_CV_IMAGE_MAX_FILE_SIZE / (1024 * 1024));
    return NULL;
  }
  if (header_size (data, size, &hw, &hh)) {
    if (hw == 0 || hh == 0) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "its header gives it no pixels");
      return NULL;
    }
    if (hw > VP_CV_IMAGE_MAX_SIDE || hh > VP_CV_IMAGE_MAX_SIDE) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "its header says %" G_GUINT64_FORMAT " × %" G_GUINT64_FORMAT
          " pixels, more than the %d pixels per side supported", hw, hh, VP_CV_IMAGE_MAX_SIDE);
      return NULL;
    }
  }
  try {
    const cv::Mat raw (1, (int) size, CV_8UC1, (void *) data);
    cv::Mat decoded = cv::imdecode (raw, cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);

    if (decoded.empty ()) {
      g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
          "the file is not a PNG or JPEG image that can be decoded");
      return NULL;
    }
    return rgba_from_mat (decoded, error);
  } catch (...) {
    /* OpenCV's own messages are multi-line assertion dumps: say it plainly */
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG,
        "the image cannot be decoded (it is damaged, or larger than the decoder accepts)");
  }
  return NULL;
}

extern "C" VpRgbaImage *
vp_cv_image_load (const char *path, GError **error)
{
  gchar *contents = NULL;
  gsize length = 0;
  VpRgbaImage *image;

  g_return_val_if_fail (path != NULL, NULL);
  if (!g_file_get_contents (path, &contents, &length, error))
    return NULL;
  image = vp_cv_image_decode ((const guint8 *) contents, length, error);
  g_free (contents);
  return image;
}

extern "C" gboolean
vp_cv_image_save_png (const VpRgbaImage *image, const char *path, GError **error)
{
  g_return_val_if_fail (image != NULL && path != NULL, FALSE);
  try {
    const cv::Mat rgba (image->height, image->width, CV_8UC4, image->data, (size_t) image->stride);
    cv::Mat bgra;
    std::vector<uchar> png;

    cv::cvtColor (rgba, bgra, cv::COLOR_RGBA2BGRA);
    if (!cv::imencode (".png", bgra, png)) {
      g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "PNG encoding failed");
      return FALSE;
    }
    return g_file_set_contents (path, (const gchar *) png.data (), (gssize) png.size (), error);
  } catch (const std::exception &e) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "PNG encoding failed: %s", e.what ());
  } catch (...) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "PNG encoding failed");
  }
  return FALSE;
}
