/* voicepuppet — private C++ side of the face-tracking bridge (vp-cv-detect,
 * vp-cv-track, vp-cv-landmarks). Not a public header: never include it
 * from C. */
#pragma once

#include <exception>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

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

/* Runs f () without waking OpenCV's worker threads: inside a parallel_for_
 * over one item, where OpenCV runs nested parallel loops serially.
 * Tracking calls OpenCV on small regions (a few 10 000 pixels, 68 points)
 * many times a frame; split over threads, each call costs more CPU in
 * hand-offs and in the workers' spinning afterwards than it saves.
 * (OpenCV's nesting flag is process-wide: another thread's OpenCV loop
 * that starts meanwhile runs serially too.) */
template <typename F>
static inline void
vp_cv_serial (F &&f)
{
  cv::parallel_for_ (cv::Range (0, 1), [&f] (const cv::Range &) { f (); });
}
