#include <math.h>
#include <stdint.h>

#include "check.h"
#include "odometry.h"
#include "wheels.h"

void test_odometry(void)
{
    /* Signed deltas of wrapping counters */
    CHECK(wmr_count_delta(10u, 3u) == 7);
    CHECK(wmr_count_delta(3u, 10u) == -7);
    CHECK(wmr_count_delta(0x10u, 0xFFFFFFF0u) == 32);
    CHECK(wmr_count_delta(0xFFFFFFF0u, 0x10u) == -32);
    CHECK(wmr_count_delta(0x7FFFFFFFu, 0u) == INT32_MAX);
    CHECK(wmr_count_delta(0x80000000u, 0u) == INT32_MIN);

    const wmr_encoder_config_t cfg = {{0.05f, 0.30f}, 1320.0f};
    const double circumference = 2.0 * 3.14159265358979 * 0.05;
    wmr_odometry_t odo;

    /* One wheel revolution on both sides: straight ahead by the circumference. */
    wmr_odometry_init(&odo, 0.0f, 0.0f, 0.0f, 100u, 200u);
    wmr_body_vel_t v = wmr_odometry_update(&odo, &cfg, 100u + 1320u, 200u + 1320u, 0.1f);
    CHECK_NEAR(odo.x_c, circumference, 1e-6);
    CHECK_NEAR(odo.y_c, 0.0, 1e-7);
    CHECK_NEAR(odo.psi, 0.0, 0.0);
    CHECK_NEAR(v.u, circumference / 0.1, 1e-5);
    CHECK_NEAR(v.w, 0.0, 0.0);

    /* The same across the 2^32 wrap of both counters. */
    wmr_odometry_init(&odo, 0.0f, 0.0f, 0.0f, 0xFFFFFF00u, 0xFFFFFF00u);
    (void)wmr_odometry_update(&odo, &cfg, 0xFFFFFF00u + 1320u, 0xFFFFFF00u + 1320u, 0.1f);
    CHECK_NEAR(odo.x_c, circumference, 1e-6);

    /* Backwards at heading 90 degrees: y decreases. */
    wmr_odometry_init(&odo, 1.0f, 2.0f, 1.5707963f, 5000u, 5000u);
    (void)wmr_odometry_update(&odo, &cfg, 5000u - 660u, 5000u - 660u, 0.1f);
    CHECK_NEAR(odo.x_c, 1.0, 1e-6);
    CHECK_NEAR(odo.y_c, 2.0 - circumference / 2.0, 1e-6);

    /* Spin in place: dpsi = (dR - dL) / d, no translation. */
    wmr_odometry_init(&odo, 0.0f, 0.0f, 0.0f, 0u, 0u);
    v = wmr_odometry_update(&odo, &cfg, (uint32_t)-132, 132u, 0.1f);
    const double dpsi = 2.0 * circumference * 0.1 / 0.30;
    CHECK_NEAR(odo.psi, dpsi, 1e-6);
    CHECK_NEAR(odo.x_c, 0.0, 0.0);
    CHECK_NEAR(v.w, dpsi / 0.1, 1e-5);
    CHECK_NEAR(v.u, 0.0, 0.0);

    /* Heading wraps into (-pi, pi]. */
    wmr_odometry_init(&odo, 0.0f, 0.0f, 3.1f, 0u, 0u);
    (void)wmr_odometry_update(&odo, &cfg, (uint32_t)-132, 132u, 0.1f);
    CHECK(odo.psi > -3.14159266f && odo.psi <= 3.14159266f);
    CHECK_NEAR(odo.psi, 3.1 + dpsi - 2.0 * 3.14159265358979, 1e-5);
    wmr_odometry_init(&odo, 0.0f, 0.0f, 7.0f, 0u, 0u);
    CHECK_NEAR(odo.psi, 7.0 - 2.0 * 3.14159265358979, 1e-6);

    /* Constant wheel speeds trace a circle: after one full turn the robot is back. */
    const wmr_geometry_t geo = cfg.geometry;
    const wmr_body_vel_t body = {0.2f, 0.5f}; /* radius 0.4 m, period 4 pi s */
    const wmr_wheel_speeds_t ws = wmr_wheels_from_body(body, &geo);
    const double counts_per_rad = 1320.0 / (2.0 * 3.14159265358979);
    const int steps = 1257; /* 4 pi / 0.01 s */
    wmr_odometry_init(&odo, 0.0f, 0.0f, 0.0f, 0u, 0u);
    double max_radius_error = 0.0;
    for (int k = 1; k <= steps; k++) {
        const double t = 0.01 * k;
        const uint32_t cl = (uint32_t)(int64_t)llround((double)ws.left * t * counts_per_rad);
        const uint32_t cr = (uint32_t)(int64_t)llround((double)ws.right * t * counts_per_rad);
        (void)wmr_odometry_update(&odo, &cfg, cl, cr, 0.01f);
        const double r = hypot((double)odo.x_c, (double)odo.y_c - 0.4);
        if (fabs(r - 0.4) > max_radius_error) {
            max_radius_error = fabs(r - 0.4);
        }
    }
    CHECK(max_radius_error < 2e-3);
    CHECK_NEAR(odo.x_c, 0.0, 5e-3);
    CHECK_NEAR(odo.y_c, 0.0, 5e-3);

    float x_h, y_h;
    wmr_odometry_init(&odo, 1.0f, 1.0f, 1.5707963f, 0u, 0u);
    wmr_odometry_point_h(&odo, 0.2f, &x_h, &y_h);
    CHECK_NEAR(x_h, 1.0, 1e-6);
    CHECK_NEAR(y_h, 1.2, 1e-6);
}
