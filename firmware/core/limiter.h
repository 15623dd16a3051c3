/* Command limiting, applied to every (u, w) command before it reaches the wheels
 * (docs/conventions.md):
 *   1. speed: u to [-u_max, u_max], w to [-w_max, w_max];
 *   2. acceleration: the change from the previous limited command to [-du_max dt, du_max dt]
 *      and [-dw_max dt, dw_max dt]; du_max or dw_max equal to 0 or infinity disables that limit.
 * A NaN component of the command is treated as 0 (a safe stop request), never passed on. */
#ifndef WMR_LIMITER_H
#define WMR_LIMITER_H

#include "wmr_types.h"

typedef struct {
    float u_max;  /* m/s, >= 0 */
    float w_max;  /* rad/s, >= 0 */
    float du_max; /* m/s^2, 0 or +inf: no acceleration limit on u */
    float dw_max; /* rad/s^2, 0 or +inf: no acceleration limit on w */
} wmr_limits_t;

typedef struct {
    wmr_body_vel_t previous; /* the last limited command */
} wmr_limiter_t;

/* Start from a known command (normally (0, 0): the robot at rest). */
void wmr_limiter_reset(wmr_limiter_t *limiter, wmr_body_vel_t previous);

/* Limit cmd, dt seconds after the previous call (dt <= 0 allows no change at all when an
 * acceleration limit is set). Returns the limited command and remembers it. */
wmr_body_vel_t wmr_limit_command(wmr_limiter_t *limiter, const wmr_limits_t *limits,
                                 wmr_body_vel_t cmd, float dt);

#endif
