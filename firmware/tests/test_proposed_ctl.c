#include <math.h>
#include <string.h>

#include "check.h"
#include "kinematic.h"
#include "nn_gains.h"
#include "proposed_ctl.h"

static wmr_proposed_ctl_inputs_t inputs(float x_h, float y_h, float psi, float x_ref, float y_ref,
                                        float x_ref_dot, float y_ref_dot)
{
    const wmr_proposed_ctl_inputs_t in = {x_h, y_h, psi, x_ref, y_ref, atan2f(y_ref_dot, x_ref_dot),
                                          x_ref_dot, y_ref_dot};
    return in;
}

/* Final |h - h_ref| of the point h driven by lambda J(psi) (u, w) (a speed shortfall lambda < 1,
 * heading from w) on the line x = 0.5 t, 60 s at 10 Hz. */
static float line_error(const wmr_proposed_ctl_params_t *p, float lambda)
{
    wmr_proposed_ctl_state_t s;
    wmr_proposed_ctl_reset(&s);
    float x = 0.0f;
    float y = 0.3f;
    float psi = 0.0f;
    const float dt = 0.1f;
    float err = 0.0f;
    for (int k = 0; k < 600; k++) {
        const float t = (float)k * dt;
        const wmr_proposed_ctl_inputs_t in = inputs(x, y, psi, 0.5f * t, 0.0f, 0.5f, 0.0f);
        wmr_proposed_ctl_output_t out;
        wmr_proposed_ctl_step(&s, p, &in, dt, &out);
        const float u = lambda * out.command.u;
        const float w = lambda * out.command.w;
        x += dt * (cosf(psi) * u - p->a * sinf(psi) * w);
        y += dt * (sinf(psi) * u + p->a * cosf(psi) * w);
        psi += dt * w;
        err = hypotf(x - 0.5f * (t + dt), y);
    }
    return err;
}

/* The defaults and this test's robot: table 2's a and limits, lx = ly = kx = ky = 0.1. */
static wmr_proposed_ctl_params_t test_robot_params(void)
{
    wmr_proposed_ctl_params_t p;
    wmr_proposed_ctl_default_params(&p);
    p.a = 0.2f;
    p.lx = 0.1f;
    p.ly = 0.1f;
    p.kx_fixed = 0.1f;
    p.ky_fixed = 0.1f;
    p.limits.u_max = 1.75f;
    p.limits.w_max = 1.75f;
    return p;
}

void test_proposed_ctl(void)
{
    wmr_proposed_ctl_params_t unset;
    wmr_proposed_ctl_default_params(&unset);
    CHECK(!wmr_proposed_ctl_params_valid(&unset)); /* the robot's numbers are the caller's */
    wmr_proposed_ctl_params_t p = test_robot_params();
    CHECK(wmr_proposed_ctl_params_valid(&p));
    wmr_proposed_ctl_state_t s;
    wmr_proposed_ctl_reset(&s);

    /* first step: betas are 0, so the command is eq. 41 with the network's gains */
    const wmr_proposed_ctl_inputs_t in = inputs(0.1f, 0.2f, 0.3f, 0.5f, -0.1f, 0.4f, 0.2f);
    wmr_proposed_ctl_output_t out;
    wmr_proposed_ctl_step(&s, &p, &in, 0.1f, &out);
    const float x[6] = {in.x_ref, in.y_ref, in.psi_ref, in.x_h, in.y_h, in.psi};
    float k[2];
    CHECK(wmr_nn_gains_infer(x, k));
    CHECK(out.kx == k[0] && out.ky == k[1]);
    const wmr_kin_gains_t g = {k[0], k[1], p.lx, p.ly};
    const wmr_body_vel_t law = wmr_kinematic_law(0.4f, -0.3f, 0.3f, 0.4f, 0.2f, &g, p.a);
    CHECK_NEAR(out.command.u, law.u, 1e-6);
    CHECK_NEAR(out.command.w, law.w, 1e-5);
    CHECK(!out.faults.nn_invalid && !out.faults.nonfinite && !out.faults.bad_params &&
          !out.faults.adapt_bound && out.mrac_error == 0.0f && s.mrac.started);

    /* without the network: the fixed gains */
    p.nn_enable = false;
    wmr_proposed_ctl_step(&s, &p, &in, 0.1f, &out);
    CHECK(out.kx == p.kx_fixed && out.ky == p.ky_fixed);
    p.nn_enable = true;

    /* a NaN pose: NN_INVALID, the fixed gains, and a reset rather than a NaN state */
    wmr_proposed_ctl_inputs_t nan_in = in;
    nan_in.x_h = NAN;
    wmr_proposed_ctl_step(&s, &p, &nan_in, 0.1f, &out);
    CHECK(out.faults.nn_invalid);
    CHECK(out.kx == p.kx_fixed);
    CHECK(out.faults.nonfinite);
    CHECK(wmr_mrac_state_finite(&s.mrac) && !s.mrac.started);

    /* bad parameters: (0, 0) and no update */
    wmr_proposed_ctl_params_t bad = p;
    bad.a = 0.0f;
    CHECK(!wmr_proposed_ctl_params_valid(&bad));
    wmr_proposed_ctl_step(&s, &bad, &in, 0.1f, &out);
    CHECK(out.faults.bad_params && !out.faults.nn_invalid && out.command.u == 0.0f &&
          out.command.w == 0.0f);
    CHECK(!s.mrac.started);

    /* the MRAC learns a 20 % speed shortfall on the line that the saturated law cannot remove */
    const float with_mrac = line_error(&p, 0.8f);
    p.mrac_enable = false;
    const float without = line_error(&p, 0.8f);
    CHECK(without > 0.5f);
    CHECK(with_mrac < 0.1f);
    CHECK(with_mrac < 0.2f * without);
}

/* The two-phase route with the caller's limiter equals the one-call step. */
void test_proposed_ctl_phases(void)
{
    wmr_proposed_ctl_params_t p = test_robot_params();
    p.limits.du_max = 1.0f;
    p.limits.dw_max = 2.0f;
    wmr_proposed_ctl_state_t one;
    wmr_proposed_ctl_state_t two;
    wmr_proposed_ctl_reset(&one);
    wmr_proposed_ctl_reset(&two);
    wmr_limiter_t app_limiter;
    const wmr_body_vel_t rest = {0.0f, 0.0f};
    wmr_limiter_reset(&app_limiter, rest);
    int equal = 1;
    int limited_steps = 0;
    for (int k = 0; k < 200; k++) {
        const float t = 0.1f * (float)k;
        const wmr_proposed_ctl_inputs_t in =
            inputs(0.3f * sinf(t), 0.2f + 0.1f * cosf(2.0f * t), 0.5f * sinf(0.3f * t), 0.5f * t,
                   0.1f * t, 0.5f, 0.1f);
        wmr_proposed_ctl_output_t a;
        wmr_proposed_ctl_output_t b;
        wmr_proposed_ctl_step(&one, &p, &in, 0.1f, &a);
        wmr_proposed_ctl_command(&two, &p, &in, &b);
        const wmr_body_vel_t lim = wmr_limit_command(&app_limiter, &p.limits, b.command, 0.1f);
        limited_steps += (lim.u != b.command.u || lim.w != b.command.w);
        wmr_proposed_ctl_update(&two, &p, &in, lim, 0.1f, &b);
        equal = equal && memcmp(&a, &b, sizeof a) == 0 && memcmp(&one, &two, sizeof one) == 0;
    }
    CHECK(equal);
    CHECK(limited_steps > 0);
}
