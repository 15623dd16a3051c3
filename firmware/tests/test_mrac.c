#include <math.h>

#include "check.h"
#include "mrac.h"

static wmr_vec2_t v2(float x, float y)
{
    const wmr_vec2_t v = {x, y};
    return v;
}

static wmr_mrac_params_t params_of(wmr_mrac_mode_t mode, bool normalise, bool hedge)
{
    wmr_mrac_params_t p;
    wmr_mrac_default_params(&p);
    p.mode = mode;
    p.normalise = normalise;
    p.hedge = hedge;
    return p;
}

void test_mrac(void)
{
    wmr_mrac_params_t p;
    wmr_mrac_default_params(&p);
    /* the Python defaults (MracGains()): K_lqr = 2 I, P = I / 4, gamma 5, sigma 0.02 */
    CHECK_NEAR(p.a_m[0][0], -2.0, 1e-6);
    CHECK_NEAR(p.a_m[1][1], -2.0, 1e-6);
    CHECK_NEAR(p.a_m[0][1], 0.0, 1e-9);
    CHECK_NEAR(p.p[0][0], 0.25, 1e-7);
    CHECK_NEAR(p.gamma_w, 5.0, 1e-7);
    CHECK_NEAR(p.sigma, 0.02, 1e-8);
    CHECK(p.mode == WMR_MRAC_SIGMA && p.normalise && p.hedge);
    CHECK(!p.exact_feedforward); /* the firmware runs the paper's Euler step (ProposedOptions.paper()) */
    CHECK(wmr_mrac_params_valid(&p));

    /* first step: h_m starts at the robot, e = 0, betas only leak (and are 0) */
    wmr_mrac_state_t s;
    wmr_mrac_reset(&s);
    CHECK(!s.started && wmr_mrac_beta_norm(&s) == 0.0f);
    wmr_vec2_t e = wmr_mrac_step(&s, &p, v2(1.0f, 2.0f), v2(0.5f, 1.5f), v2(0.3f, -0.4f),
                                 v2(0.0f, 0.0f), 0.1f);
    CHECK(s.started);
    CHECK(e.x == 0.0f && e.y == 0.0f);
    CHECK(wmr_mrac_beta_norm(&s) == 0.0f);
    /* h_m moves by Ts (r + A_m (h_m - h_ref)) = 0.1 ((0.3, -0.4) - 2 (0.5, 0.5)) */
    CHECK_NEAR(s.h_m.x, 1.0 + 0.1 * (0.3 - 1.0), 1e-6);
    CHECK_NEAR(s.h_m.y, 2.0 + 0.1 * (-0.4 - 1.0), 1e-6);

    /* one hand-worked step: e = (0.2, -0.1), z = (0.5, 0.5), r = (1, 0), no normalisation */
    wmr_mrac_params_t plain = params_of(WMR_MRAC_OFF, false, true);
    wmr_mrac_reset(&s);
    s.started = true;
    s.h_m = v2(0.8f, 1.1f);
    e = wmr_mrac_step(&s, &plain, v2(1.0f, 1.0f), v2(0.5f, 0.5f), v2(1.0f, 0.0f),
                      v2(0.1f, 0.2f), 0.1f);
    CHECK_NEAR(e.x, 0.2, 1e-6);
    CHECK_NEAR(e.y, -0.1, 1e-6);
    /* g = P e = (0.05, -0.025); beta1 = -Ts gamma g z^T; beta2 = -Ts gamma g r^T */
    CHECK_NEAR(s.beta1[0][0], -0.1 * 5.0 * 0.05 * 0.5, 1e-7);
    CHECK_NEAR(s.beta1[1][1], -0.1 * 5.0 * -0.025 * 0.5, 1e-7);
    CHECK_NEAR(s.beta2[0][0], -0.1 * 5.0 * 0.05, 1e-7);
    CHECK_NEAR(s.beta2[0][1], 0.0, 1e-9);
    CHECK_NEAR(s.beta2[1][0], 0.1 * 5.0 * 0.025, 1e-7);
    /* h_m += Ts (r + A_m (h_m - h_ref) + hedge) */
    CHECK_NEAR(s.h_m.x, 0.8 + 0.1 * (1.0 - 2.0 * 0.3 + 0.1), 1e-6);
    CHECK_NEAR(s.h_m.y, 1.1 + 0.1 * (0.0 - 2.0 * 0.6 + 0.2), 1e-6);
    /* u_a = beta1 z + beta2 r */
    const wmr_vec2_t ua = wmr_mrac_adaptive_term(&s, v2(0.5f, 0.5f), v2(1.0f, 0.0f));
    CHECK_NEAR(ua.x, (s.beta1[0][0] + s.beta1[0][1]) * 0.5f + s.beta2[0][0], 1e-7);
    CHECK_NEAR(ua.y, (s.beta1[1][0] + s.beta1[1][1]) * 0.5f + s.beta2[1][0], 1e-7);

    /* exact_feedforward: the model is h_ref + offset; the first step sets offset = h - h_ref, each
     * step advances offset += Ts (A_m offset + hedge) without r, and the next step rebuilds h_m on
     * its own path point, so h_m moves by the path's displacement, not by Ts r */
    wmr_mrac_params_t exact = params_of(WMR_MRAC_OFF, false, true);
    exact.exact_feedforward = true;
    wmr_mrac_reset(&s);
    e = wmr_mrac_step(&s, &exact, v2(1.0f, 2.0f), v2(0.5f, 1.5f), v2(0.3f, -0.4f), v2(0.1f, 0.0f),
                      0.1f);
    CHECK(e.x == 0.0f && e.y == 0.0f);
    CHECK_NEAR(s.offset.x, 0.5 + 0.1 * (-2.0 * 0.5 + 0.1), 1e-6);
    CHECK_NEAR(s.offset.y, 0.5 + 0.1 * (-2.0 * 0.5), 1e-6);
    e = wmr_mrac_step(&s, &exact, v2(1.0f, 1.0f), v2(0.7f, 1.2f), v2(0.3f, -0.4f), v2(0.0f, 0.0f),
                      0.1f);
    CHECK_NEAR(s.h_m.x, 0.7 + 0.41, 1e-6);
    CHECK_NEAR(s.h_m.y, 1.2 + 0.4, 1e-6);
    CHECK_NEAR(e.x, 1.0 - 1.11, 1e-6);
    CHECK_NEAR(e.y, 1.0 - 1.6, 1e-6);

    /* normalisation divides the update by 1 + |z|^2 + |r|^2 = 1.5 + 1 = 2.5 */
    wmr_mrac_params_t norm = params_of(WMR_MRAC_OFF, true, false);
    wmr_mrac_reset(&s);
    s.started = true;
    s.h_m = v2(0.8f, 1.1f);
    (void)wmr_mrac_step(&s, &norm, v2(1.0f, 1.0f), v2(0.5f, 0.5f), v2(1.0f, 0.0f),
                        v2(5.0f, 5.0f), 0.1f);
    CHECK_NEAR(s.beta2[0][0], -0.1 * 5.0 * 0.05 / 2.5, 1e-7);
    CHECK_NEAR(s.h_m.x, 0.8 + 0.1 * (1.0 - 2.0 * 0.3), 1e-6); /* hedge off: ignored */

    /* sigma-modification: with e = 0 the betas decay by (1 - Ts sigma) per step; off: they stay */
    wmr_mrac_params_t sig = params_of(WMR_MRAC_SIGMA, true, true);
    wmr_mrac_params_t off = params_of(WMR_MRAC_OFF, true, true);
    wmr_mrac_state_t a;
    wmr_mrac_state_t b;
    wmr_mrac_reset(&a);
    a.beta1[0][1] = 1.0f;
    a.beta2[1][0] = -2.0f;
    b = a;
    for (int i = 0; i < 10; i++) {
        a.started = false; /* h_m = h every step: e = 0 */
        b.started = false;
        (void)wmr_mrac_step(&a, &sig, v2(1.0f, 0.0f), v2(0.0f, 0.0f), v2(0.0f, 1.0f),
                            v2(0.0f, 0.0f), 0.1f);
        (void)wmr_mrac_step(&b, &off, v2(1.0f, 0.0f), v2(0.0f, 0.0f), v2(0.0f, 1.0f),
                            v2(0.0f, 0.0f), 0.1f);
    }
    CHECK_NEAR(a.beta1[0][1], pow(1.0 - 0.1 * 0.02, 10), 1e-6);
    CHECK_NEAR(a.beta2[1][0], -2.0 * pow(1.0 - 0.1 * 0.02, 10), 1e-6);
    CHECK(b.beta1[0][1] == 1.0f && b.beta2[1][0] == -2.0f);

    /* projection keeps every entry in the box, whatever the error */
    wmr_mrac_params_t proj = params_of(WMR_MRAC_PROJECTION, false, true);
    proj.gamma_w = 1000.0f;
    proj.gamma_r = 1000.0f;
    wmr_mrac_reset(&s);
    s.started = true;
    s.h_m = v2(-10.0f, 10.0f);
    int boxed = 1;
    for (int i = 0; i < 20; i++) {
        (void)wmr_mrac_step(&s, &proj, v2(3.0f, -2.0f), v2(0.0f, 0.0f), v2(1.0f, 1.0f),
                            v2(0.0f, 0.0f), 0.1f);
        for (int r = 0; r < 2; r++) {
            for (int c = 0; c < 2; c++) {
                boxed = boxed && fabsf(s.beta1[r][c]) <= proj.beta_max &&
                        fabsf(s.beta2[r][c]) <= proj.beta_max;
            }
        }
    }
    CHECK(boxed);
    CHECK(wmr_mrac_at_bound(&s, &proj));
    CHECK(!wmr_mrac_at_bound(&s, &sig)); /* only projection has a bound */
    CHECK_NEAR(fabsf(s.beta1[0][0]), proj.beta_max, 1e-6); /* it did reach the box */
    CHECK(wmr_mrac_state_finite(&s));
    s.beta2[1][1] = NAN;
    CHECK(!wmr_mrac_state_finite(&s));

    /* parameter checks */
    wmr_mrac_params_t bad = p;
    bad.gamma_r = -1.0f;
    CHECK(!wmr_mrac_params_valid(&bad));
    bad = p;
    bad.beta_max = 0.0f;
    CHECK(!wmr_mrac_params_valid(&bad));
    bad = p;
    bad.p[1][0] = NAN;
    CHECK(!wmr_mrac_params_valid(&bad));
    bad = p;
    bad.mode = (wmr_mrac_mode_t)7;
    CHECK(!wmr_mrac_params_valid(&bad));
}
