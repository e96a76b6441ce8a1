/* voicepuppet — private C++ side of the face-tracking bridge (vp-cv-detect,
 * vp-cv-track, vp-cv-landmarks). Not a public header: never include it
 * from C. */
#pragma once

#include <exception>
#include <opencv2/core.hpp>

#include <glib.h>

#include "core/vp-error.h"

struct _VpCvGray {
  cv::Mat mat;   /* CV_8UC1, continuous or not */
};

/* Runs body; any C++ exception becomes a GError (the message names what)
 * and the function returns fail. */
#define VP_CV_TRY(error, fail, ctx, ...)                                      \
  try {                                                                        \
    __VA_ARGS__                                                                \
  } catch (const cv::Exception &e_) {                                          \
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "%s: OpenCV: %s", ctx,     \
        e_.what ());                                                           \
    return fail;                                                               \
  } catch (const std::exception &e_) {                                         \
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "%s: %s", ctx, e_.what ()); \
    return fail;                                                               \
  } catch (...) {                                                              \
    g_set_error (error, VP_ERROR, VP_ERROR_FAILED, "%s: unknown C++ exception", \
        ctx);                                                                 \
    return fail;                                                               \
  }

/* The region of a Mat covered by r, clipped (may be empty). */
static inline cv::Rect
vp_cv_clip_rect (const cv::Mat &m, int x, int y, int w, int h)
{
  return cv::Rect (x, y, w, h) & cv::Rect (0, 0, m.cols, m.rows);
}
