/* Small float helpers shared by the core modules (header only, no state). */
#ifndef WMR_MATH_H
#define WMR_MATH_H

#include <math.h>

#define WMR_PI_F 3.14159265358979323846f
#define WMR_TWO_PI_F 6.28318530717958647692f

/* Clamp x to [lo, hi]; a NaN x is treated as 0 (then clamped), so a NaN never escapes. */
static inline float wmr_clampf(float x, float lo, float hi)
{
    if (isnan(x)) {
        x = 0.0f;
    }
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

/* Wrap an angle to (-pi, pi], as docs/conventions.md asks: pi - mod(pi - a, 2 pi). */
static inline float wmr_wrap_angle(float a)
{
    float m = fmodf(WMR_PI_F - a, WMR_TWO_PI_F);
    if (m < 0.0f) {
        m += WMR_TWO_PI_F;
    }
    return WMR_PI_F - m;
}

#endif
