/* voicepuppet — C bridge to OpenCV: grey frames and face detection.
 *
 * The only C++ of the face tracker lives behind this header and its two
 * siblings (vp-cv-track.h, vp-cv-landmarks.h): opaque handles, plain C
 * types, every C++ exception caught at the boundary and turned into a
 * GError. Nothing here keeps per-instance state outside its handle. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* Pixel layouts a frame may arrive in (the first plane of planar YUV is
 * passed as GRAY8). 4-byte layouts name the byte order in memory; the
 * fourth byte (alpha or padding) is ignored. */
typedef enum {
  VP_CV_PIXELS_GRAY8,
  VP_CV_PIXELS_RGB,
  VP_CV_PIXELS_BGR,
  VP_CV_PIXELS_RGBX,
  VP_CV_PIXELS_BGRX,
  VP_CV_PIXELS_XRGB,
  VP_CV_PIXELS_XBGR,
  VP_CV_PIXELS_YUY2,
  VP_CV_PIXELS_UYVY,
} VpCvPixels;

/* A caller-owned frame: rows are `stride` bytes apart, which may be more
 * than width × bytes per pixel (GStreamer pads rows). */
typedef struct {
  const guint8 *data;
  gint          width, height;
  gint          stride;
  VpCvPixels    pixels;
} VpCvView;

typedef struct {
  gint x, y, width, height;
} VpCvRect;

/* ---- grey frames --------------------------------------------------------- */

/* An 8-bit grey copy of a frame, the input of detection and tracking. */
typedef struct _VpCvGray VpCvGray;

VpCvGray *vp_cv_gray_new (void);
void      vp_cv_gray_free (VpCvGray *gray);
/* Converts the view (respecting its stride) into gray, reusing its memory. */
gboolean  vp_cv_gray_set (VpCvGray *gray, const VpCvView *view, GError **error);
/* Converts only the region roi (clipped) of the view; the rest of gray keeps
 * what it held (zeros when it had to be resized to the view). For tracking,
 * where only the pixels round the face are looked at. */
gboolean  vp_cv_gray_set_region (VpCvGray *gray, const VpCvView *view, const VpCvRect *roi,
                                 GError **error);
/* Converts the view enlarged zoom times (bicubic; zoom ≥ 1; 1 is
 * vp_cv_gray_set / _set_region). The source pixel centre x lands on
 * zoom·x + (zoom − 1)/2. roi, in the enlarged frame's coordinates, or NULL
 * for all of it: only that region is converted; the rest of gray keeps what
 * it held. A region's pixels are those of the whole enlarged frame: exactly
 * at zoom 2, within one grey level at zoom 3 (cv::resize's single-precision
 * source positions round differently far from the region's origin). */
gboolean  vp_cv_gray_set_zoomed (VpCvGray *gray, const VpCvView *view, gint zoom,
                                 const VpCvRect *roi, GError **error);
gint      vp_cv_gray_width (const VpCvGray *gray);
gint      vp_cv_gray_height (const VpCvGray *gray);
/* Row-major pixels, *stride bytes per row (for tests and drawing). */
const guint8 *vp_cv_gray_data (const VpCvGray *gray, gint *stride);
/* Makes dst a copy of src. */
gboolean  vp_cv_gray_copy (VpCvGray *dst, const VpCvGray *src, GError **error);
/* Exchanges the contents of two grey frames (no copy). */
void      vp_cv_gray_swap (VpCvGray *a, VpCvGray *b);

/* ---- face detection ------------------------------------------------------ */

typedef struct _VpCvDetector VpCvDetector;

/* Loads an OpenCV cascade file (Haar or LBP, e.g. Debian opencv-data's
 * /usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml). */
VpCvDetector *vp_cv_detector_new (const char *cascade_path, GError **error);
void          vp_cv_detector_free (VpCvDetector *det);

/* Finds faces of at least min_size pixels inside roi (NULL: the whole
 * frame). Writes at most max_faces boxes (in frame coordinates), largest
 * first; returns how many were found in all (may exceed max_faces), or -1
 * with error set. A region with almost no contrast (grey level standard
 * deviation below 2) is not searched. */
gint vp_cv_detector_detect (VpCvDetector *det, const VpCvGray *gray, const VpCvRect *roi,
                            gint min_size, VpCvRect *faces, gint max_faces, GError **error);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvGray, vp_cv_gray_free)
G_DEFINE_AUTOPTR_CLEANUP_FUNC (VpCvDetector, vp_cv_detector_free)

G_END_DECLS
