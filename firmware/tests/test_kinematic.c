#include <math.h>

#include "check.h"
#include "kinematic.h"

static void reference(double x_e, double y_e, double psi, double x_ref_dot, double y_ref_dot, double kx,
                      double ky, double lx, double ly, double a, double *u, double *w)
{
    const double px = x_ref_dot + lx * tanh(kx / lx * x_e);
    const double py = y_ref_dot + ly * tanh(ky / ly * y_e);
    *u = cos(psi) * px + sin(psi) * py;
    *w = (-sin(psi) * px + cos(psi) * py) / a;
}

void test_kinematic(void)
{
    const wmr_kin_gains_t g = {0.8f, 0.6f, 0.5f, 0.4f};
    const float a = 0.2f;

    /* No error, heading along x: pure feed-forward. */
    wmr_body_vel_t c = wmr_kinematic_law(0.0f, 0.0f, 0.0f, 0.3f, 0.1f, &g, a);
    CHECK_NEAR(c.u, 0.3, 1e-7);
    CHECK_NEAR(c.w, 0.1 / 0.2, 1e-6);

    /* Heading +90 degrees, path along +x: no forward speed, turn clockwise (w < 0). */
    c = wmr_kinematic_law(0.0f, 0.0f, 1.5707963f, 1.0f, 0.0f, &g, a);
    CHECK_NEAR(c.u, 0.0, 1e-6);
    CHECK_NEAR(c.w, -1.0 / 0.2, 1e-5);

    /* Large errors saturate at lx, ly; small ones are linear with slope kx, ky. */
    c = wmr_kinematic_law(1e6f, -1e6f, 0.0f, 0.0f, 0.0f, &g, a);
    CHECK_NEAR(c.u, 0.5, 1e-6);
    CHECK_NEAR(c.w, -0.4 / 0.2, 1e-5);
    c = wmr_kinematic_law(1e-4f, 2e-4f, 0.0f, 0.0f, 0.0f, &g, a);
    CHECK_NEAR(c.u, 0.8 * 1e-4, 1e-9);
    CHECK_NEAR(c.w, 0.6 * 2e-4 / 0.2, 1e-8);

    /* Against the double-precision formula over a grid. */
    int worst_ok = 1;
    for (int i = 0; i < 200; i++) {
        const double x_e = -2.0 + 0.02 * i, y_e = 1.5 - 0.015 * i, psi = -3.1 + 0.031 * i;
        const double x_ref_dot = 0.5 * sin(0.1 * i), y_ref_dot = -0.3 * cos(0.07 * i);
        double u, w;
        reference(x_e, y_e, psi, x_ref_dot, y_ref_dot, 0.8, 0.6, 0.5, 0.4, 0.2, &u, &w);
        c = wmr_kinematic_law((float)x_e, (float)y_e, (float)psi, (float)x_ref_dot, (float)y_ref_dot, &g, a);
        if (fabs((double)c.u - u) > 1e-5 * (1.0 + fabs(u)) || fabs((double)c.w - w) > 1e-5 * (1.0 + fabs(w))) {
            worst_ok = 0;
        }
    }
    CHECK(worst_ok);

    /* Invalid parameters give a zero command rather than inf or NaN. */
    wmr_kin_gains_t bad = g;
    bad.lx = 0.0f;
    CHECK(!wmr_kinematic_params_valid(&bad, a));
    c = wmr_kinematic_law(1.0f, 1.0f, 0.0f, 1.0f, 1.0f, &bad, a);
    CHECK(c.u == 0.0f && c.w == 0.0f);
    bad = g;
    bad.ky = NAN;
    CHECK(!wmr_kinematic_params_valid(&bad, a));
    CHECK(!wmr_kinematic_params_valid(&g, 0.0f));
    CHECK(!wmr_kinematic_params_valid(&g, INFINITY));
    CHECK(wmr_kinematic_params_valid(&g, a));
}
