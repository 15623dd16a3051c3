/* The app's proposed.h over core/proposed_ctl.h, in two phases (docs/export.md): the command
 * before the app's limiter, then the MRAC update with the command the limiter let through. The
 * parameter table is read at every step, so a PARAM_SET acts at the next control step. */
#include "proposed.h"

#include <math.h>

#include "wmr_messages.h"

bool wmr_proposed_available(void)
{
    return true;
}

static void ctl_params(const wmr_params_t *p, wmr_proposed_ctl_params_t *c)
{
    wmr_proposed_ctl_default_params(c); /* A_m, P, beta_max, normalise, hedge: compile time */
    c->a = p->a;
    c->lx = p->lx;
    c->ly = p->ly;
    c->kx_fixed = p->kx;
    c->ky_fixed = p->ky;
    c->nn_enable = p->nn_enable != 0u;
    c->limits.u_max = p->u_max;
    c->limits.w_max = p->w_max;
    c->limits.du_max = p->du_max;
    c->limits.dw_max = p->dw_max;
    c->mrac.gamma_w = p->mrac_gamma;
    c->mrac.gamma_r = p->mrac_gamma;
    c->mrac.sigma = p->mrac_sigma;
    c->mrac.mode = (wmr_mrac_mode_t)p->mrac_mode;
}

static wmr_proposed_ctl_inputs_t ctl_inputs(const wmr_proposed_input_t *in)
{
    const wmr_proposed_ctl_inputs_t ci = {in->x_h, in->y_h, in->psi, in->xd, in->yd,
                                          atan2f(in->yd_dot, in->xd_dot), in->xd_dot, in->yd_dot};
    return ci;
}

static uint32_t fault_bits(uint32_t faults)
{
    uint32_t out = 0u;
    if ((faults & WMR_PROPOSED_CTL_NN_INVALID) != 0u) {
        out |= (uint32_t)WMR_FAULT_FLAGS_NN_INVALID;
    }
    if ((faults & (WMR_PROPOSED_CTL_NONFINITE | WMR_PROPOSED_CTL_BAD_PARAMS)) != 0u) {
        out |= (uint32_t)WMR_FAULT_FLAGS_NONFINITE_STATE;
    }
    if ((faults & WMR_PROPOSED_CTL_ADAPT_BOUND) != 0u) {
        out |= (uint32_t)WMR_FAULT_FLAGS_ADAPT_BOUND;
    }
    return out;
}

void wmr_proposed_reset(wmr_proposed_state_t *state, const wmr_params_t *params)
{
    (void)params;
    wmr_proposed_ctl_reset(&state->ctl);
}

void wmr_proposed_step(const wmr_proposed_state_t *state, const wmr_params_t *params,
                       const wmr_proposed_input_t *in, wmr_proposed_output_t *out)
{
    wmr_proposed_ctl_params_t c;
    ctl_params(params, &c);
    const wmr_proposed_ctl_inputs_t ci = ctl_inputs(in);
    wmr_proposed_ctl_output_t o;
    wmr_proposed_ctl_command(&state->ctl, &c, &ci, &o);
    out->command = o.command;
    out->kx = o.kx;
    out->ky = o.ky;
    out->adapt_param_norm = 0.0f;
    out->adapt_error_norm = 0.0f;
    out->fault_flags = fault_bits(o.faults);
}

void wmr_proposed_update(wmr_proposed_state_t *state, const wmr_params_t *params,
                         const wmr_proposed_input_t *in, wmr_body_vel_t limited,
                         wmr_proposed_output_t *out)
{
    wmr_proposed_ctl_params_t c;
    ctl_params(params, &c);
    const wmr_proposed_ctl_inputs_t ci = ctl_inputs(in);
    wmr_proposed_ctl_output_t o = {out->command, out->kx, out->ky, 0.0f, 0.0f, 0u};
    wmr_proposed_ctl_update(&state->ctl, &c, &ci, limited, in->dt, &o);
    out->adapt_param_norm = o.beta_norm;
    out->adapt_error_norm = o.mrac_error;
    out->fault_flags |= fault_bits(o.faults);
}
