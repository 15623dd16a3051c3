/* Wheel mapping and the per-wheel PD speed loop (docs/conventions.md).
 *
 *   omega_R = (u + w d / 2) / r      omega_L = (u - w d / 2) / r
 *   u = r (omega_R + omega_L) / 2    w = r (omega_R - omega_L) / d
 *
 * PD, per wheel, at the PD rate (dt_pd = 1 / PD_RATE_HZ):
 *   e = omega_t - omega_m
 *   duty = clamp(kff omega_t + kp e + kd (e - e_prev) / dt_pd, -1, 1);  e_prev = e
 * On the first step after a reset e_prev = e (no derivative kick). */
#ifndef WMR_WHEELS_H
#define WMR_WHEELS_H

#include <stdbool.h>
#include "wmr_types.h"

/* Body velocity -> wheel speeds (rad/s). */
wmr_wheel_speeds_t wmr_wheels_from_body(wmr_body_vel_t body, const wmr_geometry_t *geometry);

/* Wheel speeds (rad/s) -> body velocity. */
wmr_body_vel_t wmr_body_from_wheels(wmr_wheel_speeds_t wheels, const wmr_geometry_t *geometry);

typedef struct {
    float kff;   /* feed-forward, s/rad: 1 / wheel no-load speed at full duty */
    float kp;    /* s/rad */
    float kd;    /* s/rad (the derivative is of e over dt_pd) */
    float dt_pd; /* PD period in s, > 0 */
} wmr_pd_gains_t;

typedef struct {
    float e_prev;
    bool primed; /* false after a reset: the next step takes e_prev = e */
} wmr_pd_state_t;

typedef struct {
    wmr_pd_state_t left;
    wmr_pd_state_t right;
} wmr_pd_pair_t;

typedef struct {
    float left;  /* duty in [-1, 1], sign = direction */
    float right;
} wmr_duties_t;

void wmr_pd_reset(wmr_pd_state_t *state);

/* One PD step of one wheel; returns the duty in [-1, 1]. A non-finite result (NaN input,
 * dt_pd <= 0) gives duty 0 and leaves the state reset, so the next step starts clean. */
float wmr_pd_step(wmr_pd_state_t *state, const wmr_pd_gains_t *gains, float omega_target,
                  float omega_measured);

void wmr_pd_pair_reset(wmr_pd_pair_t *pair);

/* Both wheels with the same gains. */
wmr_duties_t wmr_pd_pair_step(wmr_pd_pair_t *pair, const wmr_pd_gains_t *gains,
                              wmr_wheel_speeds_t target, wmr_wheel_speeds_t measured);

#endif
