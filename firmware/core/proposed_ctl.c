#include "proposed_ctl.h"

#include <math.h>
#include <string.h>

#include "kinematic.h"
#include "nn_gains.h"
#include "proposed_options.h"
#include "wmr_math.h"

void wmr_proposed_ctl_default_params(wmr_proposed_ctl_params_t *params)
{
    const wmr_proposed_ctl_params_t cleared = {.a = 0.0f}; /* word stores, not nano's byte memset */
    /* the robot's (a, lx, ly, kx_fixed, ky_fixed, u_max, w_max) stay 0, unset; du_max = dw_max = 0:
     * no acceleration limit */
    *params = cleared;
    params->nn_enable = true;
    params->mrac_enable = true;
    params->law_hedge = WMR_PROPOSED_DEFAULT_LAW_HEDGE != 0;
    wmr_mrac_default_params(&params->mrac);
}

bool wmr_proposed_ctl_params_valid(const wmr_proposed_ctl_params_t *params)
{
    const wmr_kin_gains_t fixed = {params->kx_fixed, params->ky_fixed, params->lx, params->ly};
    return wmr_kinematic_params_valid(&fixed, params->a) && wmr_mrac_params_valid(&params->mrac);
}

void wmr_proposed_ctl_reset(wmr_proposed_ctl_state_t *state)
{
    const wmr_body_vel_t rest = {0.0f, 0.0f};
    wmr_mrac_reset(&state->mrac);
    wmr_limiter_reset(&state->limiter, rest);
}

void wmr_proposed_ctl_command(const wmr_proposed_ctl_state_t *state,
                              const wmr_proposed_ctl_params_t *params,
                              const wmr_proposed_ctl_inputs_t *in, wmr_proposed_ctl_output_t *out)
{
    const wmr_proposed_ctl_output_t cleared = {.kx = 0.0f}; /* word stores, not nano's byte memset */
    *out = cleared;
    if (!wmr_proposed_ctl_params_valid(params)) {
        out->faults.bad_params = true;
        return;
    }
    float k[WMR_NN_GAINS_N_OUTPUTS] = {params->kx_fixed, params->ky_fixed};
    if (params->nn_enable) {
        const float x[WMR_NN_GAINS_N_INPUTS] = {in->x_ref, in->y_ref, wmr_wrap_angle(in->psi_ref),
                                                in->x_h, in->y_h, wmr_wrap_angle(in->psi)};
        float nn[WMR_NN_GAINS_N_OUTPUTS];
        if (wmr_nn_gains_infer(x, nn)) {
            k[0] = nn[0];
            k[1] = nn[1];
        } else {
            out->faults.nn_invalid = true;
        }
    }
    out->kx = k[0];
    out->ky = k[1];
    const wmr_kin_gains_t gains = {k[0], k[1], params->lx, params->ly};
    float correction[2];
    wmr_body_vel_t cmd = wmr_kinematic_law_correction(in->x_ref - in->x_h, in->y_ref - in->y_h, in->psi,
                                                      in->x_ref_dot, in->y_ref_dot, &gains, params->a, correction);
    out->law_correction.x = correction[0];
    out->law_correction.y = correction[1];
    if (params->mrac_enable) {
        const wmr_vec2_t z = {in->x_h - in->x_ref, in->y_h - in->y_ref};
        const wmr_vec2_t r = {in->x_ref_dot, in->y_ref_dot};
        float s;
        float c;
        wmr_sincosf(in->psi, &s, &c);
        const wmr_vec2_t u_a = wmr_mrac_adaptive_term(&state->mrac, z, r);
        cmd.u += c * u_a.x + s * u_a.y; /* J(psi)^-1 u_a */
        cmd.w += (-s * u_a.x + c * u_a.y) / params->a;
    }
    out->command = cmd;
}

void wmr_proposed_ctl_update(wmr_proposed_ctl_state_t *state, const wmr_proposed_ctl_params_t *params,
                             const wmr_proposed_ctl_inputs_t *in, wmr_body_vel_t limited, float dt,
                             wmr_proposed_ctl_output_t *out)
{
    wmr_limiter_reset(&state->limiter, limited);
    if (!params->mrac_enable || out->faults.bad_params) {
        return;
    }
    const wmr_vec2_t h = {in->x_h, in->y_h};
    const wmr_vec2_t h_ref = {in->x_ref, in->y_ref};
    const wmr_vec2_t r = {in->x_ref_dot, in->y_ref_dot};
    float s;
    float c;
    wmr_sincosf(in->psi, &s, &c);
    const float a = params->a;
    const float du = limited.u - out->command.u;
    const float dw = limited.w - out->command.w;
    wmr_vec2_t hedge = {c * du - a * s * dw, s * du + a * c * dw}; /* J(psi) */
    if (params->law_hedge) { /* + c - K_lqr (h_ref - h) = c - A_m z  (A_m = -K_lqr, z = h - h_ref) */
        const float zx = in->x_h - in->x_ref;
        const float zy = in->y_h - in->y_ref;
        const float (*a_m)[2] = params->mrac.a_m;
        hedge.x += out->law_correction.x - (a_m[0][0] * zx + a_m[0][1] * zy);
        hedge.y += out->law_correction.y - (a_m[1][0] * zx + a_m[1][1] * zy);
    }
    const wmr_vec2_t e = wmr_mrac_step(&state->mrac, &params->mrac, h, h_ref, r, hedge, dt);
    if (!wmr_mrac_state_finite(&state->mrac)) {
        out->faults.nonfinite = true;
        wmr_proposed_ctl_reset(state);
    }
    if (wmr_mrac_at_bound(&state->mrac, &params->mrac)) {
        out->faults.adapt_bound = true;
    }
    out->beta_norm = wmr_mrac_beta_norm(&state->mrac);
    out->mrac_error = sqrtf(e.x * e.x + e.y * e.y);
}

void wmr_proposed_ctl_step(wmr_proposed_ctl_state_t *state, const wmr_proposed_ctl_params_t *params,
                           const wmr_proposed_ctl_inputs_t *in, float dt,
                           wmr_proposed_ctl_output_t *out)
{
    wmr_proposed_ctl_command(state, params, in, out);
    if (out->faults.bad_params) {
        return;
    }
    if (!params->mrac_enable) {
        return; /* as ProposedController(use_mrac=False): no limiter copy, no update */
    }
    wmr_limiter_t copy = state->limiter;
    const wmr_body_vel_t limited = wmr_limit_command(&copy, &params->limits, out->command, dt);
    wmr_proposed_ctl_update(state, params, in, limited, dt, out);
}
