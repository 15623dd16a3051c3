#include "wheels.h"

#include <math.h>
#include "wmr_math.h"

wmr_wheel_speeds_t wmr_wheels_from_body(wmr_body_vel_t body, const wmr_geometry_t *geometry)
{
    const float half_track_w = body.w * geometry->track * 0.5f;
    wmr_wheel_speeds_t wheels;
    wheels.right = (body.u + half_track_w) / geometry->wheel_radius;
    wheels.left = (body.u - half_track_w) / geometry->wheel_radius;
    return wheels;
}

wmr_body_vel_t wmr_body_from_wheels(wmr_wheel_speeds_t wheels, const wmr_geometry_t *geometry)
{
    wmr_body_vel_t body;
    body.u = geometry->wheel_radius * (wheels.right + wheels.left) * 0.5f;
    body.w = geometry->wheel_radius * (wheels.right - wheels.left) / geometry->track;
    return body;
}

void wmr_pd_reset(wmr_pd_state_t *state)
{
    state->e_prev = 0.0f;
    state->primed = false;
}

float wmr_pd_step(wmr_pd_state_t *state, const wmr_pd_gains_t *gains, float omega_target,
                  float omega_measured)
{
    const float e = omega_target - omega_measured;
    const float e_prev = state->primed ? state->e_prev : e;
    const float duty =
        gains->kff * omega_target + gains->kp * e + gains->kd * (e - e_prev) / gains->dt_pd;
    if (!isfinite(duty) || !(gains->dt_pd > 0.0f)) {
        wmr_pd_reset(state);
        return 0.0f;
    }
    state->e_prev = e;
    state->primed = true;
    return wmr_clampf(duty, -1.0f, 1.0f);
}

void wmr_pd_pair_reset(wmr_pd_pair_t *pair)
{
    wmr_pd_reset(&pair->left);
    wmr_pd_reset(&pair->right);
}

wmr_duties_t wmr_pd_pair_step(wmr_pd_pair_t *pair, const wmr_pd_gains_t *gains,
                              wmr_wheel_speeds_t target, wmr_wheel_speeds_t measured)
{
    wmr_duties_t duties;
    duties.left = wmr_pd_step(&pair->left, gains, target.left, measured.left);
    duties.right = wmr_pd_step(&pair->right, gains, target.right, measured.right);
    return duties;
}
