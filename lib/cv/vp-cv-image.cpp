/* voicepuppet — still images in and out: PNG through libpng, JPEG through
 * libjpeg(-turbo). (Not OpenCV's imgcodecs: on Debian it drags ~130 shared
 * libraries — GDAL, Poppler, HDF5, … — into every process that loads the
 * plugin, ~0.2 s of CPU at start-up each.) */
#include "vp-cv-image.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <png.h>
#include <jpeglib.h>
#include <jerror.h>

#include "core/vp-error.h"
#include "core/vp-file.h"

#define NOT_AN_IMAGE "the file is not a PNG or JPEG image that can be decoded"
#define DAMAGED      "the image cannot be decoded (it is damaged, or larger than the decoder accepts)"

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

/* PNG reading from memory. libpng reports errors by longjmp; no C++
 * objects live in these frames. */
typedef struct {
  const guint8 *data;
  gsize         size, pos;
} PngSource;

static void
png_read_mem (png_structp png, png_bytep out, png_size_t n)
{
  PngSource *src = (PngSource *) png_get_io_ptr (png);

  if (n > src->size - src->pos)
    png_error (png, "the file ends early");
  memcpy (out, src->data + src->pos, n);
  src->pos += n;
}

static void
png_quiet (png_structp, png_const_charp)
{
}

static void
png_fail (png_structp png, png_const_charp)
{
  png_longjmp (png, 1);
}

/* Grey, palette, colour, with or without alpha or tRNS, 1 to 16 bits: all
 * to 8-bit RGBA, without colour management (16 bits: the high byte, as
 * every viewer shows them). */
static VpRgbaImage *
decode_png (const guint8 *data, gsize size, GError **error)
{
  PngSource src = { data, size, 0 };
  png_structp png;
  png_infop info = NULL;
  VpRgbaImage *volatile image = NULL;
  const char *volatile why = NOT_AN_IMAGE;   /* until the header is read */
  png_uint_32 w, h;
  int depth, colour, passes;

  png = png_create_read_struct (PNG_LIBPNG_VER_STRING, NULL, png_fail, png_quiet);
  if (png == NULL || (info = png_create_info_struct (png)) == NULL) {
    png_destroy_read_struct (&png, NULL, NULL);
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "out of memory for the PNG decoder");
    return NULL;
  }
  if (setjmp (png_jmpbuf (png))) {
    png_destroy_read_struct (&png, &info, NULL);
    vp_rgba_image_free (image);
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s", why);
    return NULL;
  }
  /* the side limit holds for the decoder's own allocations too */
  png_set_user_limits (png, VP_CV_IMAGE_MAX_SIDE, VP_CV_IMAGE_MAX_SIDE);
  png_set_read_fn (png, &src, png_read_mem);
  png_read_info (png, info);
  why = DAMAGED;
  png_get_IHDR (png, info, &w, &h, &depth, &colour, NULL, NULL, NULL);
  png_set_expand (png);                 /* palette → RGB, low bit depths → 8, tRNS → alpha */
  png_set_strip_16 (png);
  if (colour == PNG_COLOR_TYPE_GRAY || colour == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb (png);
  png_set_add_alpha (png, 0xff, PNG_FILLER_AFTER);   /* no-op when there is alpha */
  passes = png_set_interlace_handling (png);
  png_read_update_info (png, info);
  if (png_get_rowbytes (png, info) != 4 * (png_size_t) w)
    png_error (png, "unexpected row layout");
  image = vp_rgba_image_new ((gint) w, (gint) h);
  if (image == NULL)
    png_error (png, "no pixels");
  for (int p = 0; p < passes; p++)
    for (png_uint_32 y = 0; y < h; y++)
      png_read_row (png, image->data + (gsize) y * image->stride, NULL);
  png_read_end (png, NULL);
  png_destroy_read_struct (&png, &info, NULL);
  return image;
}

/* libjpeg reports errors through a callback that must not return. */
typedef struct {
  struct jpeg_error_mgr mgr;
  jmp_buf               jump;
  gboolean              truncated;
} JpegErrors;

static void
jpeg_fail (j_common_ptr cinfo)
{
  longjmp (((JpegErrors *) cinfo->err)->jump, 1);
}

static void
jpeg_message (j_common_ptr cinfo, int level)
{
  /* warnings are quiet; a file that ends early is an error (libjpeg would
   * fill the rest of the picture with grey) */
  if (level < 0 && cinfo->err->msg_code == JWRN_JPEG_EOF)
    ((JpegErrors *) cinfo->err)->truncated = TRUE;
}

/* No C++ objects in here: longjmp skips destructors. */
static VpRgbaImage *
decode_jpeg (const guint8 *data, gsize size, GError **error)
{
  struct jpeg_decompress_struct cinfo;
  JpegErrors err;
  VpRgbaImage *volatile image = NULL;
  const char *volatile why = NOT_AN_IMAGE;   /* until the header is read */

  memset (&cinfo, 0, sizeof cinfo);
  cinfo.err = jpeg_std_error (&err.mgr);
  err.mgr.error_exit = jpeg_fail;
  err.mgr.emit_message = jpeg_message;
  err.truncated = FALSE;
  if (setjmp (err.jump)) {
    jpeg_destroy_decompress (&cinfo);
    vp_rgba_image_free (image);
    g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, "%s", why);
    return NULL;
  }
  jpeg_create_decompress (&cinfo);
  jpeg_mem_src (&cinfo, data, (unsigned long) size);
  jpeg_read_header (&cinfo, TRUE);
  why = DAMAGED;
  if (cinfo.jpeg_color_space == JCS_CMYK || cinfo.jpeg_color_space == JCS_YCCK) {
    why = "the JPEG is in CMYK, which is not supported (grey and colour are)";
    jpeg_fail ((j_common_ptr) &cinfo);
  }
  cinfo.out_color_space = JCS_EXT_RGBA;   /* grey and colour alike */
  jpeg_start_decompress (&cinfo);
  image = vp_rgba_image_new ((gint) cinfo.output_width, (gint) cinfo.output_height);
  if (image == NULL)
    jpeg_fail ((j_common_ptr) &cinfo);
  while (cinfo.output_scanline < cinfo.output_height && !err.truncated) {
    JSAMPROW row = image->data + (gsize) cinfo.output_scanline * image->stride;

    if (jpeg_read_scanlines (&cinfo, &row, 1) != 1)
      break;
  }
  if (err.truncated || cinfo.output_scanline < cinfo.output_height)
    jpeg_fail ((j_common_ptr) &cinfo);
  jpeg_finish_decompress (&cinfo);
  jpeg_destroy_decompress (&cinfo);
  return image;
}

extern "C" VpRgbaImage *
vp_cv_image_decode (const guint8 *data, gsize size, GError **error)
{
  static const guint8 png_sig[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };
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
  if (size >= 8 && memcmp (data, png_sig, 8) == 0)
    return decode_png (data, size, error);
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF)
    return decode_jpeg (data, size, error);
  g_set_error (error, VP_ERROR, VP_ERROR_INVALID_ARG, NOT_AN_IMAGE);
  return NULL;
}

extern "C" VpRgbaImage *
vp_cv_image_load (const char *path, GError **error)
{
  GBytes *bytes;
  gsize length = 0;
  const guint8 *contents;
  VpRgbaImage *image;

  g_return_val_if_fail (path != NULL, NULL);
  /* a FIFO or device named as the portrait is refused, not waited for */
  bytes = vp_file_read (path, (guint64) VP_CV_IMAGE_MAX_FILE_SIZE, "a portrait file", error);
  if (bytes == NULL)
    return NULL;
  contents = (const guint8 *) g_bytes_get_data (bytes, &length);
  image = vp_cv_image_decode (contents, length, error);
  g_bytes_unref (bytes);
  return image;
}

extern "C" gboolean
vp_cv_image_save_png (const VpRgbaImage *image, const char *path, GError **error)
{
  png_image png;
  png_alloc_size_t size = 0;
  gpointer buf;
  gboolean ok;

  g_return_val_if_fail (image != NULL && path != NULL, FALSE);
  memset (&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = (png_uint_32) image->width;
  png.height = (png_uint_32) image->height;
  png.format = PNG_FORMAT_RGBA;
  if (!png_image_write_get_memory_size (png, size, 0, image->data, image->stride, NULL)) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "PNG encoding failed: %s", png.message);
    png_image_free (&png);
    return FALSE;
  }
  buf = g_malloc (size);
  if (!png_image_write_to_memory (&png, buf, &size, 0, image->data, image->stride, NULL)) {
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "PNG encoding failed: %s", png.message);
    png_image_free (&png);
    g_free (buf);
    return FALSE;
  }
  png_image_free (&png);
  ok = g_file_set_contents (path, (const gchar *) buf, (gssize) size, error);
  g_free (buf);
  return ok;
}
