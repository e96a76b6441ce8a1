/* voicepuppet — Lambert W in log form (ALGORITHMS §1.1).
 *
 * W₋₁ branch: f(s) = s − ln s − y is convex and increasing for s > 1, so
 * Newton from any start s > 1 lands to the right of the root after at most
 * one step and then decreases monotonically onto it. Starts: the
 * branch-point series s = 1 + p + p²/3 + p³/36 − p⁴/270, p = √(2(y−1)) near
 * y = 1, and s = y + ln y for y > 2.
 *
 * W₀ branch: Newton on w = ln q, h(w) = e^w + w − v, which is convex with
 * h' ≥ 1, so it converges from any start; q = e^w never overflows for
 * finite v because w ≤ v. */
#include "vp-lambertw.h"

#include <math.h>

#define MAX_NEWTON 100

double
vp_log_wm1 (double y)
{
  double s;

  if (isnan (y))
    return NAN;
  if (y <= 1.0)
    return 1.0;
  if (isinf (y))
    return INFINITY;
  if (y > 2.0) {
    s = y + log (y);
  } else {
    double p = sqrt (2.0 * (y - 1.0));

    s = 1.0 + p * (1.0 + p * (1.0 / 3.0 + p * (1.0 / 36.0 - p / 270.0)));
  }
  for (guint it = 0; it < MAX_NEWTON; it++) {
    double f = s - log (s) - y, fp = 1.0 - 1.0 / s, s_new;

    if (f == 0.0 || !(fp > 0.0))
      break;
    s_new = s - f / fp;
    if (!(s_new > 1.0))
      s_new = 0.5 * (s + 1.0);
    if (fabs (s_new - s) <= 2e-16 * s) {
      s = s_new;
      break;
    }
    /* After the first step the iterates decrease monotonically; a step that
     * goes up again is rounding noise at the root. */
    if (it > 0 && s_new > s)
      break;
    s = s_new;
  }
  return s;
}

double
vp_log_w0 (double v)
{
  double w;

  if (isnan (v))
    return NAN;
  if (isinf (v))
    return v > 0 ? INFINITY : 0.0;
  if (v < -20.0)
    w = v;                          /* W₀(x) ≈ x for tiny x */
  else if (v > 3.0)
    w = log (v - log (v));
  else
    w = log (0.5);
  for (guint it = 0; it < MAX_NEWTON; it++) {
    double q = exp (w), h = q + w - v, w_new = w - h / (q + 1.0);

    if (fabs (w_new - w) <= 1e-16 * MAX (1.0, fabs (w))) {
      w = w_new;
      break;
    }
    w = w_new;
  }
  return exp (w);
}
