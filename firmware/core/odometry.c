#include "odometry.h"

#include <math.h>
#include "wmr_math.h"

int32_t wmr_count_delta(uint32_t now, uint32_t before)
{
    const uint32_t diff = now - before; /* modulo 2^32 */
    if (diff <= (uint32_t)INT32_MAX) {
        return (int32_t)diff;
    }
    /* diff >= 2^31: the value is diff - 2^32 = -(~diff) - 1, computed without overflow. */
    return -(int32_t)(~diff) - 1;
}

void wmr_odometry_init(wmr_odometry_t *odo, float x_c, float y_c, float psi, uint32_t counts_left,
                       uint32_t counts_right)
{
    odo->x_c = x_c;
    odo->y_c = y_c;
    odo->psi = wmr_wrap_angle(psi);
    odo->counts_left = counts_left;
    odo->counts_right = counts_right;
}

wmr_body_vel_t wmr_odometry_update(wmr_odometry_t *odo, const wmr_encoder_config_t *config,
                                   uint32_t counts_left, uint32_t counts_right, float dt)
{
    const float metres_per_count =
        WMR_TWO_PI_F * config->geometry.wheel_radius / config->counts_per_rev;
    const float d_left = metres_per_count * (float)wmr_count_delta(counts_left, odo->counts_left);
    const float d_right =
        metres_per_count * (float)wmr_count_delta(counts_right, odo->counts_right);
    const float ds = (d_right + d_left) * 0.5f;
    const float dpsi = (d_right - d_left) / config->geometry.track;
    const float heading_mid = odo->psi + dpsi * 0.5f;

    float s;
    float c;
    wmr_sincosf(heading_mid, &s, &c);
    odo->x_c += ds * c;
    odo->y_c += ds * s;
    odo->psi = wmr_wrap_angle(odo->psi + dpsi);
    odo->counts_left = counts_left;
    odo->counts_right = counts_right;

    wmr_body_vel_t vel = {0.0f, 0.0f};
    if (dt > 0.0f) {
        vel.u = ds / dt;
        vel.w = dpsi / dt;
    }
    return vel;
}

void wmr_odometry_point_h(const wmr_odometry_t *odo, float a, float *x_h, float *y_h)
{
    float s;
    float c;
    wmr_sincosf(odo->psi, &s, &c);
    *x_h = odo->x_c + a * c;
    *y_h = odo->y_c + a * s;
}
