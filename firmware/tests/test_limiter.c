#include <math.h>

#include "check.h"
#include "limiter.h"

void test_limiter(void)
{
    const wmr_body_vel_t rest = {0.0f, 0.0f};
    wmr_limiter_t lim;

    /* Speed only (acceleration limits disabled by 0 and by infinity). */
    const wmr_limits_t speed_only = {1.0f, 2.0f, 0.0f, INFINITY};
    wmr_limiter_reset(&lim, rest);
    wmr_body_vel_t in = {5.0f, -5.0f};
    wmr_body_vel_t out = wmr_limit_command(&lim, &speed_only, in, 0.1f);
    CHECK_NEAR(out.u, 1.0, 0.0);
    CHECK_NEAR(out.w, -2.0, 0.0);
    in.u = 0.25f;
    in.w = 1.5f;
    out = wmr_limit_command(&lim, &speed_only, in, 0.1f);
    CHECK_NEAR(out.u, 0.25, 0.0);
    CHECK_NEAR(out.w, 1.5, 0.0);

    /* Acceleration: 0.3 m/s^2 and 1.745 rad/s^2 at dt = 0.1 s from rest. */
    const wmr_limits_t both = {0.75f, 1.745f, 0.3f, 1.745f};
    wmr_limiter_reset(&lim, rest);
    in.u = 0.75f;
    in.w = -1.0f;
    out = wmr_limit_command(&lim, &both, in, 0.1f);
    CHECK_NEAR(out.u, 0.03, 1e-7);
    CHECK_NEAR(out.w, -0.1745, 1e-7);
    float prev_u = out.u;
    int steps = 1;
    while (out.u < 0.75f && steps < 100) {
        out = wmr_limit_command(&lim, &both, in, 0.1f);
        CHECK(out.u - prev_u <= 0.03f + 1e-6f);
        prev_u = out.u;
        steps++;
    }
    CHECK(steps == 25 || steps == 26); /* 0.75 / 0.03, give or take one float rounding */
    CHECK(out.u == 0.75f);
    CHECK_NEAR(out.w, -1.0, 1e-6);

    /* Braking is limited too, and dt <= 0 allows no change. */
    in.u = -0.75f;
    out = wmr_limit_command(&lim, &both, in, 0.1f);
    CHECK_NEAR(out.u, 0.72, 1e-6);
    out = wmr_limit_command(&lim, &both, in, 0.0f);
    CHECK_NEAR(out.u, 0.72, 1e-6);

    /* NaN is a stop request, never passed on. */
    wmr_limiter_reset(&lim, rest);
    in.u = NAN;
    in.w = NAN;
    out = wmr_limit_command(&lim, &speed_only, in, 0.1f);
    CHECK(out.u == 0.0f && out.w == 0.0f);
}
