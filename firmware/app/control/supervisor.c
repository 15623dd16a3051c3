#include "supervisor.h"

#include <math.h>

#include "wmr_build_config.h"
#include "wmr_math.h"
#include "wmr_messages.h"

/* sqrt(8): beta1 and beta2 hold 8 entries, each within [-beta_max, beta_max] under projection */
#define BOX_NORM_PER_BETA_MAX 2.82842712f

uint32_t wmr_supervisor_timeout_ticks(uint32_t cmd_timeout_ms)
{
    /* The frame came after the last tick that ran, at firmware time t0; the wheels stop on the
     * tick t0 + k / rate with k = floor(ms * rate / 1000): at most cmd_timeout_ms after the
     * frame (never late), at most two base periods early. */
    const uint32_t k = wmr_div_u64_low((uint64_t)cmd_timeout_ms * (uint64_t)WMR_PD_RATE_HZ, 1000u);
    return k > 0u ? k : 1u;
}

void wmr_supervisor_init(wmr_supervisor_t *sup, uint32_t cmd_timeout_ms)
{
    wmr_expiry_init(&sup->link, wmr_supervisor_timeout_ticks(cmd_timeout_ms));
    wmr_expiry_init(&sup->ramp, wmr_supervisor_timeout_ticks(cmd_timeout_ms));
}

void wmr_supervisor_set_timeout(wmr_supervisor_t *sup, uint32_t cmd_timeout_ms)
{
    sup->link.timeout_ticks = wmr_supervisor_timeout_ticks(cmd_timeout_ms);
    sup->ramp.timeout_ticks = sup->link.timeout_ticks;
}

void wmr_supervisor_host_frame(wmr_supervisor_t *sup)
{
    wmr_expiry_feed(&sup->link);
}

void wmr_supervisor_ramp_begins(wmr_supervisor_t *sup)
{
    wmr_expiry_feed(&sup->ramp);
}

wmr_motion_verdict_t wmr_supervisor_tick(wmr_supervisor_t *sup, bool moving, bool ramping)
{
    const bool link_stale = wmr_expiry_tick(&sup->link);
    const bool ramp_over = wmr_expiry_tick(&sup->ramp);
    if (moving && link_stale) {
        return WMR_MOTION_LINK_LOST;
    }
    if (ramping && ramp_over) {
        return WMR_MOTION_RAMP_OVER;
    }
    return WMR_MOTION_ALLOWED;
}

uint32_t wmr_supervisor_check_command(wmr_body_vel_t cmd, float x_c, float y_c, float psi)
{
    if (!(isfinite(cmd.u) && isfinite(cmd.w) && isfinite(x_c) && isfinite(y_c) && isfinite(psi))) {
        return (uint32_t)WMR_FAULT_FLAGS_NONFINITE_STATE;
    }
    if (fabsf(cmd.u) > WMR_RANGE_VELOCITY_CMD_U_MAX || fabsf(cmd.w) > WMR_RANGE_VELOCITY_CMD_W_MAX) {
        return (uint32_t)WMR_FAULT_FLAGS_CONTROL_ENVELOPE;
    }
    return 0u;
}

uint32_t wmr_supervisor_check_adaptation(float beta_norm, float beta_max)
{
    if (!isfinite(beta_norm)) {
        return (uint32_t)WMR_FAULT_FLAGS_NONFINITE_STATE;
    }
    if (beta_norm > BOX_NORM_PER_BETA_MAX * beta_max) {
        return (uint32_t)WMR_FAULT_FLAGS_CONTROL_ENVELOPE;
    }
    return 0u;
}
