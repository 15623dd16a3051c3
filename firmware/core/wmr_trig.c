#include "wmr_math.h"

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

/* Cody-Waite pieces of pi/2 (Cephes sinf's DP1-3, doubled): PIO2_1 has 8 significant bits and
 * PIO2_2 11, so k PIO2_1 and k PIO2_2 are exact in float for |k| < 2^13, i.e. |x| < 12,867. */
#define PIO2_1 1.5703125f
#define PIO2_2 4.837512969970703125e-4f
#define PIO2_3 7.54978995489188216e-8f
#define TWO_OVER_PI 0.636619772367581343f

float wmr_fmod_two_pi(float x)
{
    /* The remainder of x = mx 2^ex by 2 pi = my 2^ey (24-bit significands) is (mx 2^(ex-ey) mod
     * my) 2^ey: shift-and-subtract one bit a step (at most 125 steps), every step exact in
     * integers, and the remainder (below my, so 24 bits) converts to float exactly. */
    const float two_pi = WMR_TWO_PI_F;
    uint32_t ux;
    uint32_t uy;
    memcpy(&ux, &x, sizeof ux);
    memcpy(&uy, &two_pi, sizeof uy);
    const uint32_t sign = ux & 0x80000000u;
    ux ^= sign;
    if (ux >= 0x7F800000u) {
        return x - x; /* inf or NaN: NaN, as fmodf */
    }
    if (ux < uy) {
        return x; /* |x| < 2 pi (zero and subnormals too) */
    }
    const uint32_t ey = uy >> 23;
    const uint32_t my = (uy & 0x7FFFFFu) | 0x800000u;
    uint32_t r = (ux & 0x7FFFFFu) | 0x800000u; /* |x| >= 2 pi: normal */
    for (uint32_t n = (ux >> 23) - ey; n > 0u; n--) {
        r = ((r >= my) ? r - my : r) << 1;
    }
    r = (r >= my) ? r - my : r;
    /* r 2^(ey - 150): the scale, built in the exponent field, is 2^-21 for 2 pi */
    const uint32_t scale_bits = (ey - 23u) << 23;
    float scale;
    memcpy(&scale, &scale_bits, sizeof scale);
    const float m = (float)r * scale;
    return sign ? -m : m;
}

void wmr_sincosf(float x, float *s, float *c)
{
    if (isnan(x) || isinf(x)) {
        *s = *c = NAN;
        return;
    }
    if (!(x > -WMR_TRIG_RANGE && x < WMR_TRIG_RANGE)) {
        /* beyond the exact reduction: the exact remainder by the float 2 pi, which is 1.7e-7
         * short, so the angle is off by |x| / 2 pi 1.7e-7 (3.5e-4 rad at 12,800: 3.5 h of a
         * 1 rad/s path); libm's exact reduction would cost 3 KB of flash */
        x = wmr_fmod_two_pi(x);
    }
    const float kf = x * TWO_OVER_PI;
    const int32_t k = (int32_t)(kf + ((kf >= 0.0f) ? 0.5f : -0.5f)); /* nearest quadrant */
    const float kq = (float)k;
    const float r = ((x - kq * PIO2_1) - kq * PIO2_2) - kq * PIO2_3; /* |r| <= pi/4 (+ rounding) */
    const float z = r * r;
    /* Cephes sinf / cosf minimax polynomials on [-pi/4, pi/4] (about 1 ulp) */
    const float sr = r + r * z * (-1.6666654611e-1f + z * (8.3321608736e-3f + z * -1.9515295891e-4f));
    const float cr = 1.0f - 0.5f * z + z * z * (4.166664568298827e-2f + z * (-1.388731625493765e-3f +
                                                                           z * 2.443315711809948e-5f));
    switch ((uint32_t)k & 3u) {
    case 0u:
        *s = sr;
        *c = cr;
        break;
    case 1u:
        *s = cr;
        *c = -sr;
        break;
    case 2u:
        *s = -sr;
        *c = -cr;
        break;
    default:
        *s = -cr;
        *c = sr;
        break;
    }
}

float wmr_tanhf(float x)
{
    const float a = fabsf(x);
    if (!(a < 9.0f)) { /* tanh(9) = 1 - 3e-8: 1.0f; a NaN stays NaN */
        return (a > 0.0f) ? copysignf(1.0f, x) : x;
    }
    if (a < 0.625f) { /* Cephes tanhf: x + x z P(z), z = x^2 */
        const float z = x * x;
        return x + x * z * ((((-5.70498872745e-3f * z + 2.06390887954e-2f) * z - 5.37397155531e-2f) * z +
                             1.33314422036e-1f) * z - 3.33332819422e-1f);
    }
    const float t = 1.0f - 2.0f / (wmr_expf(2.0f * a) + 1.0f);
    return copysignf(t, x);
}

/* atan(t) for t in [0, 1]: Cephes atanf (above tan(pi/8), pi/4 + atan((t - 1) / (t + 1))), its
 * degree-4 polynomial in t^2 on [-tan(pi/8), tan(pi/8)] (about 2 ulp). */
static float atan_unit(float t)
{
    float base = 0.0f;
    if (t > 0.414213562f) {
        base = 0.785398163f;
        t = (t - 1.0f) / (t + 1.0f);
    }
    const float z = t * t;
    return base + t + t * z * (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z -
                               3.33329491539e-1f);
}

float wmr_atan2f(float y, float x)
{
    if (isnan(x) || isnan(y)) {
        return x + y;
    }
    const float ax = fabsf(x);
    const float ay = fabsf(y);
    /* the angle of (|x|, |y|) in [0, pi/2] from atan of the smaller over the larger (both zero:
     * 0; both infinite: pi/4): one polynomial site, so the function stays small */
    const bool steep = ay > ax;
    const float num = steep ? ax : ay;
    const float den = steep ? ay : ax;
    float a = atan_unit((num == den) ? ((den > 0.0f) ? 1.0f : 0.0f) : num / den);
    if (steep) {
        a = 1.57079633f - a;
    }
    if (signbit(x)) { /* x < 0, or -0: the left half-plane, as IEEE atan2 */
        a = WMR_PI_F - a;
    }
    return signbit(y) ? -a : a;
}
