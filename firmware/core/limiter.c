#include "limiter.h"

#include <math.h>
#include "wmr_math.h"

void wmr_limiter_reset(wmr_limiter_t *limiter, wmr_body_vel_t previous)
{
    limiter->previous = previous;
}

/* Move from previous towards target by at most rate * dt; rate 0 or inf means no limit. */
static float rate_limit(float previous, float target, float rate, float dt)
{
    if (!(rate > 0.0f) || isinf(rate)) {
        return target;
    }
    const float step = (dt > 0.0f) ? rate * dt : 0.0f;
    return wmr_clampf(target, previous - step, previous + step);
}

wmr_body_vel_t wmr_limit_command(wmr_limiter_t *limiter, const wmr_limits_t *limits,
                                 wmr_body_vel_t cmd, float dt)
{
    const float u_max = fabsf(limits->u_max);
    const float w_max = fabsf(limits->w_max);
    wmr_body_vel_t out;
    out.u = wmr_clampf(cmd.u, -u_max, u_max);
    out.w = wmr_clampf(cmd.w, -w_max, w_max);
    out.u = rate_limit(limiter->previous.u, out.u, limits->du_max, dt);
    out.w = rate_limit(limiter->previous.w, out.w, limits->dw_max, dt);
    limiter->previous = out;
    return out;
}
