#include <math.h>

#include "check.h"
#include "wheels.h"

void test_wheels(void)
{
    const wmr_geometry_t geo = {0.05f, 0.30f};

    wmr_body_vel_t body = {1.0f, 0.0f};
    wmr_wheel_speeds_t ws = wmr_wheels_from_body(body, &geo);
    CHECK_NEAR(ws.left, 20.0, 1e-5);
    CHECK_NEAR(ws.right, 20.0, 1e-5);

    /* Counter-clockwise turn: the right wheel runs forward, the left backward. */
    body.u = 0.0f;
    body.w = 1.0f;
    ws = wmr_wheels_from_body(body, &geo);
    CHECK_NEAR(ws.right, 0.15 / 0.05, 1e-5);
    CHECK_NEAR(ws.left, -0.15 / 0.05, 1e-5);

    /* Round trip */
    body.u = 0.37f;
    body.w = -1.2f;
    const wmr_body_vel_t back = wmr_body_from_wheels(wmr_wheels_from_body(body, &geo), &geo);
    CHECK_NEAR(back.u, 0.37, 1e-6);
    CHECK_NEAR(back.w, -1.2, 1e-6);

    /* PD: the first step after reset has no derivative kick. */
    const wmr_pd_gains_t g = {0.05f, 0.1f, 0.02f, 0.1f};
    wmr_pd_state_t s;
    wmr_pd_reset(&s);
    float duty = wmr_pd_step(&s, &g, 5.0f, 1.0f);
    CHECK_NEAR(duty, 0.05 * 5.0 + 0.1 * 4.0, 1e-6);
    CHECK(s.primed);
    CHECK_NEAR(s.e_prev, 4.0, 0.0);
    /* Second step: e = 2, de/dt = (2 - 4) / 0.1 = -20 */
    duty = wmr_pd_step(&s, &g, 5.0f, 3.0f);
    CHECK_NEAR(duty, 0.05 * 5.0 + 0.1 * 2.0 + 0.02 * -20.0, 1e-6);
    /* Saturation both ways */
    CHECK_NEAR(wmr_pd_step(&s, &g, 100.0f, 0.0f), 1.0, 0.0);
    CHECK_NEAR(wmr_pd_step(&s, &g, -100.0f, 0.0f), -1.0, 0.0);
    /* NaN measurement: duty 0 and a clean restart */
    CHECK_NEAR(wmr_pd_step(&s, &g, 5.0f, NAN), 0.0, 0.0);
    CHECK(!s.primed);
    duty = wmr_pd_step(&s, &g, 5.0f, 1.0f);
    CHECK_NEAR(duty, 0.05 * 5.0 + 0.1 * 4.0, 1e-6);
    /* A zero PD period is refused the same way. */
    const wmr_pd_gains_t bad = {0.05f, 0.1f, 0.02f, 0.0f};
    CHECK_NEAR(wmr_pd_step(&s, &bad, 5.0f, 1.0f), 0.0, 0.0);

    /* The pair runs each wheel on its own state. */
    wmr_pd_pair_t pair;
    wmr_pd_pair_reset(&pair);
    const wmr_wheel_speeds_t target = {2.0f, -2.0f};
    const wmr_wheel_speeds_t measured = {0.0f, 0.0f};
    const wmr_duties_t d = wmr_pd_pair_step(&pair, &g, target, measured);
    CHECK_NEAR(d.left, 0.05 * 2.0 + 0.1 * 2.0, 1e-6);
    CHECK_NEAR(d.right, -(0.05 * 2.0 + 0.1 * 2.0), 1e-6);
    CHECK_NEAR(pair.left.e_prev, 2.0, 0.0);
    CHECK_NEAR(pair.right.e_prev, -2.0, 0.0);
}
