/* voicepuppet — reading (and, for tests and tools, writing) still images
 * as plain 8-bit RGBA buffers: PNG (libpng) and JPEG (libjpeg-turbo).
 *
 * Errors become GErrors at this boundary; nothing is thrown. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* Largest side accepted (pixels). */
#define VP_CV_IMAGE_MAX_SIDE 16384
/* Largest file read (bytes). */
#define VP_CV_IMAGE_MAX_FILE_SIZE (256 * 1024 * 1024)

/* An 8-bit RGBA image: pixel (x, y) starts at data + y · stride + 4 · x,
 * bytes R, G, B, A (A = 255 when the file has no alpha). */
typedef struct {
  gint    width, height;
  gint    stride;
  guint8 *data;
} VpRgbaImage;

/* Reads a PNG (grey, palette, colour, with or without alpha, 8 or 16 bits
 * per channel) or a JPEG (grey or colour; CMYK is refused, and so is a
 * JPEG that ends before its last row). Errors: G_FILE_ERROR from
 * reading the file (G_FILE_ERROR_NOENT when it does not exist),
 * VP_ERROR_INVALID_ARG when the file is not a decodable image or is larger
 * than VP_CV_IMAGE_MAX_SIDE (checked in PNG and JPEG headers before
 * decoding). Messages are one lower-case clause without the path, for the
 * caller to put in a sentence. */
VpRgbaImage *vp_cv_image_load (const char *path, GError **error);
/* The same from a file's contents already in memory. */
VpRgbaImage *vp_cv_image_decode (const guint8 *data, gsize size, GError **error);

/* A new image (zeroed), or NULL when a side is not in 1 … VP_CV_IMAGE_MAX_SIDE. */
VpRgbaImage *vp_rgba_image_new (gint width, gint height);
void         vp_rgba_image_free (VpRgbaImage *image);

/* Writes a PNG (for tests, tools and debugging). */
gboolean vp_cv_image_save_png (const VpRgbaImage *image, const char *path, GError **error);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpRgbaImage, vp_rgba_image_free)

G_END_DECLS
