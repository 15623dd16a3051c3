#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "wmr_math.h"

/* wmr_div_u64_low against the compiler's 64-bit division (natively a single instruction): the
 * edges of each word and digit, the app's 1000 and the largest divisor, and a pseudo-random
 * sweep over the whole uint64_t range. */
void test_math(void)
{
    static const uint64_t edges[] = {0u, 1u, 999u, 1000u, 65535u, 65536u, 0xFFFFFFFFu,
                                     0x100000000u, 0x1000003E7u, 0xFFFFFFFFFFFFFFFFu,
                                     0x8000000000000000u, 3600000000000u};
    static const uint32_t divisors[] = {1u, 3u, 10u, 1000u, 65535u, 65536u};
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++) {
        for (size_t j = 0; j < sizeof divisors / sizeof divisors[0]; j++) {
            CHECK(wmr_div_u64_low(edges[i], divisors[j]) == (uint32_t)(edges[i] / divisors[j]));
        }
    }
    uint64_t x = 88172645463325252u;
    int wrong = 0;
    for (int k = 0; k < 100000; k++) {
        x ^= x << 13; /* xorshift64 */
        x ^= x >> 7;
        x ^= x << 17;
        const uint32_t d = 1u + (uint32_t)(x >> 48);
        const uint64_t t = (k % 2 == 0) ? x : (x >> (k % 64));
        wrong += wmr_div_u64_low(t, d) != (uint32_t)(t / d);
        wrong += wmr_div_u64_low(t, 1000u) != (uint32_t)(t / 1000u);
    }
    CHECK(wrong == 0);
}

/* wmr_atan2f against double atan2: a sweep of directions and magnitudes within 3e-7 rad, and the
 * IEEE special cases exactly (signed zeros, infinities, NaN). */
void test_atan2(void)
{
    double worst = 0.0;
    for (int i = 0; i < 20000; i++) {
        const double angle = -3.14159265 + 6.2831853 * (double)i / 20000.0;
        const double r = pow(10.0, (double)(i % 13) - 6.0);
        const float x = (float)(r * cos(angle));
        const float y = (float)(r * sin(angle));
        const double err = fabs((double)wmr_atan2f(y, x) - atan2((double)y, (double)x));
        worst = err > worst ? err : worst;
    }
    CHECK(worst < 3e-7);
    const float inf = INFINITY;
    CHECK(wmr_atan2f(0.0f, 0.0f) == 0.0f && !signbit(wmr_atan2f(0.0f, 0.0f)));
    CHECK(wmr_atan2f(-0.0f, 0.0f) == 0.0f && signbit(wmr_atan2f(-0.0f, 0.0f)));
    CHECK(wmr_atan2f(0.0f, -0.0f) == WMR_PI_F);
    CHECK(wmr_atan2f(-0.0f, -0.0f) == -WMR_PI_F);
    CHECK(wmr_atan2f(0.0f, -1.0f) == WMR_PI_F && wmr_atan2f(-0.0f, -1.0f) == -WMR_PI_F);
    CHECK(fabsf(wmr_atan2f(1.0f, 0.0f) - 1.57079633f) == 0.0f);
    CHECK(fabsf(wmr_atan2f(-1.0f, -0.0f) + 1.57079633f) == 0.0f);
    CHECK(fabsf(wmr_atan2f(inf, inf) - 0.785398163f) < 1e-7f);
    CHECK(fabsf(wmr_atan2f(-inf, -inf) + 2.35619449f) < 3e-7f);
    CHECK(wmr_atan2f(1.0f, inf) == 0.0f && wmr_atan2f(1.0f, -inf) == WMR_PI_F);
    CHECK(fabsf(wmr_atan2f(inf, 1.0f) - 1.57079633f) == 0.0f);
    CHECK(isnan(wmr_atan2f(NAN, 1.0f)) && isnan(wmr_atan2f(1.0f, NAN)));
}

/* wmr_ceil_u32 against ceilf over whole numbers, halves and their float neighbours. */
void test_ceil_u32(void)
{
    int wrong = 0;
    for (uint32_t k = 0u; k < 100000u; k++) {
        const float v = (float)k * 0.37f;
        const float probes[3] = {v, nextafterf(v, 0.0f), nextafterf(v, 1e30f)};
        for (int i = 0; i < 3; i++) {
            wrong += wmr_ceil_u32(probes[i]) != (uint32_t)ceilf(probes[i]);
        }
    }
    CHECK(wrong == 0);
    CHECK(wmr_ceil_u32(-0.5f) == 0u && wmr_ceil_u32(NAN) == 0u && wmr_ceil_u32(0.0f) == 0u);
    CHECK(wmr_ceil_u32(16777217.0f) == 16777216u); /* the float is 2^24 */
    CHECK(wmr_ceil_u32(3.0e9f) == 3000000000u && wmr_ceil_u32(1e12f) == UINT32_MAX);
}

/* wmr_fmod_two_pi against libm's fmodf (both exact, so equal bit for bit): every float exponent
 * from 2^-149 to 2^127 with pseudo-random significands and both signs, multiples of 2 pi and
 * their neighbours, and the special cases. */
void test_fmod_two_pi(void)
{
    int wrong = 0;
    uint32_t s = 2463534242u;
    for (int k = 0; k < 200000; k++) {
        s ^= s << 13; /* xorshift32 */
        s ^= s >> 17;
        s ^= s << 5;
        float x;
        memcpy(&x, &s, sizeof x);
        if (isnan(x) || isinf(x)) {
            continue;
        }
        const float a = wmr_fmod_two_pi(x);
        const float b = fmodf(x, WMR_TWO_PI_F);
        wrong += memcmp(&a, &b, sizeof a) != 0;
    }
    for (int k = -3000; k <= 3000; k++) {
        const float m = (float)k * WMR_TWO_PI_F;
        const float probes[3] = {m, nextafterf(m, -1e30f), nextafterf(m, 1e30f)};
        for (int i = 0; i < 3; i++) {
            const float a = wmr_fmod_two_pi(probes[i]);
            const float b = fmodf(probes[i], WMR_TWO_PI_F);
            wrong += memcmp(&a, &b, sizeof a) != 0;
        }
    }
    CHECK(wrong == 0);
    CHECK(isnan(wmr_fmod_two_pi(NAN)) && isnan(wmr_fmod_two_pi(INFINITY)) &&
          isnan(wmr_fmod_two_pi(-INFINITY)));
    CHECK(signbit(wmr_fmod_two_pi(-0.0f)) && wmr_fmod_two_pi(-0.0f) == 0.0f);
    CHECK(wmr_fmod_two_pi(-WMR_TWO_PI_F) == 0.0f && signbit(wmr_fmod_two_pi(-WMR_TWO_PI_F)));
    CHECK(wmr_fmod_two_pi(FLT_MAX) == fmodf(FLT_MAX, WMR_TWO_PI_F));
}
