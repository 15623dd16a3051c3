/* Small float helpers shared by the core modules (header only, no state). */
#ifndef WMR_MATH_H
#define WMR_MATH_H

#include <math.h>
#include <stdint.h>
#include <string.h>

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

/* fmodf(x, 2 pi) with the float 2 pi, exact as fmodf is (core/wmr_trig.c): libm's fmodf and
 * the errno state it pulls in take 560 B of flash. */
float wmr_fmod_two_pi(float x);

/* Wrap an angle to (-pi, pi], as docs/conventions.md asks: pi - mod(pi - a, 2 pi). The remainder
 * is exact, so for pi - a in [-2 pi, 2 pi) (every heading a tick sees) the same result comes
 * without the call: the remainder of y is y itself there. */
static inline float wmr_wrap_angle(float a)
{
    const float y = WMR_PI_F - a;
    float m = (y >= -WMR_TWO_PI_F && y < WMR_TWO_PI_F) ? y : wmr_fmod_two_pi(y);
    if (m < 0.0f) {
        m += WMR_TWO_PI_F;
    }
    return WMR_PI_F - m;
}

/* exp(x) without libm: x log2(e) = n + f with n integral and |f| <= 0.5; 2^f by its degree-6
 * Taylor polynomial (relative error below 1.2e-7, float32 rounding's order); 2^n written into the
 * exponent bits. x is clamped to [-87, 87], where exp stays a normal float; a NaN gives exp(-87). */
static inline float wmr_expf(float x)
{
    const float x_clamped = (x > -87.0f) ? ((x < 87.0f) ? x : 87.0f) : -87.0f;
    const float y = 1.44269504f * x_clamped;
    const int32_t n = (int32_t)(y + ((y >= 0.0f) ? 0.5f : -0.5f)); /* nearest, |y - n| <= 0.5 */
    const float f = (y - (float)n) * 0.693147181f;                 /* f ln 2, in [-0.347, 0.347] */
    const float p = 1.0f + f * (1.0f + f * (0.5f + f * (1.66666672e-1f + f * (4.16666679e-2f +
                                                   f * (8.33333377e-3f + f * 1.38888892e-3f)))));
    const uint32_t bits = (uint32_t)(n + 127) << 23;
    float scale;
    memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

/* The low 32 bits of t / d for d in [1, 65536], with 32-bit divisions only (the M4's UDIV):
 * a uint64_t division calls libgcc's __udivmoddi4 (700 B, about 40 instructions). The high word's
 * quotient only adds multiples of 2^32; its remainder r < d and the low word then go through two
 * 16-bit long-division digits, each (r 2^16 + digit) < 2^32. Exact: tests/test_math.c. */
static inline uint32_t wmr_div_u64_low(uint64_t t, uint32_t d)
{
    const uint32_t hi = (uint32_t)(t >> 32);
    const uint32_t lo = (uint32_t)t;
    const uint32_t x1 = ((hi % d) << 16) | (lo >> 16);
    const uint32_t x0 = ((x1 % d) << 16) | (lo & 0xFFFFu);
    return ((x1 / d) << 16) + x0 / d;
}

/* ceil(v) as a uint32_t, 0 for v <= 0 or NaN, UINT32_MAX from 2^32 - 256 on (libm's ceilf is
 * 140 B): below 2^24 the truncation and its float are exact, above every float is whole. */
static inline uint32_t wmr_ceil_u32(float v)
{
    if (!(v > 0.0f)) {
        return 0u;
    }
    if (v >= 4294967040.0f) { /* the largest float below 2^32 */
        return UINT32_MAX;
    }
    const uint32_t n = (uint32_t)v;
    return ((float)n < v) ? n + 1u : n;
}

/* Bounded-range trigonometry for the control tick (core/wmr_trig.c; docs/firmware.md): sin and
 * cos of one angle together, about 1 ulp for |x| < WMR_TRIG_RANGE (beyond, x is first reduced by
 * the float 2 pi: see wmr_trig.c); tanh within 2 ulp. libm's versions carry a 3 KB large-argument reduction and cost
 * several times more per call. */
#define WMR_TRIG_RANGE 12800.0f
void wmr_sincosf(float x, float *s, float *c);
float wmr_tanhf(float x);
/* atan2 with IEEE atan2's quadrants, signed zeros and infinities, within 3e-7 rad (libm's atan2f
 * and atanf take 756 B of flash and about 200 instructions a call). */
float wmr_atan2f(float y, float x);

#endif
