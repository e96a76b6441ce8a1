/* voicepuppet — Lambert W in log form for the entropic MAP estimator
 * (ALGORITHMS §1.1).
 *
 * The entropic MAP needs W(−e^{−y}) and W(e^{v}) for arguments that under-
 * or overflow a double (y up to 1e8 and beyond), so both are solved in the
 * log domain by Newton's method and never form the argument itself. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* s = −W₋₁(−e^{−y}): the root s ≥ 1 of s − ln s = y, for y ≥ 1 (y < 1 is
 * clamped to 1, giving 1; NaN gives NaN; +∞ gives +∞). Relative accuracy
 * about 1e-15 over the whole range. */
double vp_log_wm1 (double y);

/* q = W₀(e^{v}): the root q > 0 of q + ln q = v, for any finite v
 * (e.g. v = −700 gives about 1e-304, v = 700 about 693.46). */
double vp_log_w0 (double v);

G_END_DECLS
