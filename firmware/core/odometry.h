/* Differential-drive odometry from wrapping 32-bit encoder counters (docs/conventions.md):
 *
 *   delta = (int32)(counts - counts_prev)          (modulo 2^32: counters may wrap)
 *   dL = 2 pi r delta_L / CPR,  dR = 2 pi r delta_R / CPR
 *   ds = (dR + dL) / 2,         dpsi = (dR - dL) / d
 *   x_c += ds cos(psi + dpsi / 2);  y_c += ds sin(psi + dpsi / 2);  psi = wrap(psi + dpsi)
 *   u_meas = ds / dt,           w_meas = dpsi / dt
 *
 * The pose is that of the axle centre; wmr_odometry_point_h gives the controlled point h. */
#ifndef WMR_ODOMETRY_H
#define WMR_ODOMETRY_H

#include <stdint.h>
#include "wmr_types.h"

typedef struct {
    float x_c; /* m, axle centre */
    float y_c; /* m */
    float psi; /* rad, (-pi, pi] */
    uint32_t counts_left;  /* counter values at the last update */
    uint32_t counts_right;
} wmr_odometry_t;

typedef struct {
    wmr_geometry_t geometry;
    float counts_per_rev; /* CPR, > 0 (1320 = 11 pulses x 4 quadrature x 30:1) */
} wmr_encoder_config_t;

/* Signed difference now - before of two wrapping counters (modulo 2^32, in int32 range). */
int32_t wmr_count_delta(uint32_t now, uint32_t before);

/* Start at a pose with the counters' current values. */
void wmr_odometry_init(wmr_odometry_t *odo, float x_c, float y_c, float psi, uint32_t counts_left,
                       uint32_t counts_right);

/* Integrate one step of dt seconds from the new counter values. Returns the measured body
 * velocity (u_meas, w_meas); with dt <= 0 the pose still updates and the velocity is (0, 0). */
wmr_body_vel_t wmr_odometry_update(wmr_odometry_t *odo, const wmr_encoder_config_t *config,
                                   uint32_t counts_left, uint32_t counts_right, float dt);

/* The controlled point h, a metres ahead of the axle centre on the body x axis. */
void wmr_odometry_point_h(const wmr_odometry_t *odo, float a, float *x_h, float *y_h);

#endif
