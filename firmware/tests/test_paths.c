#include <math.h>

#include "check.h"
#include "paths.h"

/* Central differences of the path against its own derivatives. */
static void check_derivatives(const wmr_path_t *path, float t0, float t1, double tol)
{
    const double h = 1e-2;
    double worst = 0.0;
    for (int i = 0; i <= 100; i++) {
        const float t = t0 + (t1 - t0) * (float)i / 100.0f;
        const wmr_path_point_t p = wmr_path_eval(path, t);
        const wmr_path_point_t a = wmr_path_eval(path, t - (float)h);
        const wmr_path_point_t b = wmr_path_eval(path, t + (float)h);
        const double dx = ((double)b.x - (double)a.x) / (2.0 * h);
        const double dy = ((double)b.y - (double)a.y) / (2.0 * h);
        const double ddx = ((double)b.x_dot - (double)a.x_dot) / (2.0 * h);
        const double ddy = ((double)b.y_dot - (double)a.y_dot) / (2.0 * h);
        const double errs[4] = {dx - (double)p.x_dot, dy - (double)p.y_dot, ddx - (double)p.x_ddot,
                                ddy - (double)p.y_ddot};
        for (int k = 0; k < 4; k++) {
            worst = fmax(worst, fabs(errs[k]));
        }
        worst = fmax(worst, fabs(atan2((double)p.y_dot, (double)p.x_dot) - (double)p.psi));
    }
    CHECK(worst < tol);
}

void test_paths(void)
{
    wmr_path_t path = wmr_path_default(WMR_PATH_CIRCLE);
    wmr_path_point_t p = wmr_path_eval(&path, 0.0f);
    CHECK_NEAR(p.x, 1.0, 0.0);
    CHECK_NEAR(p.y, 0.0, 0.0);
    CHECK_NEAR(p.y_dot, 1.0, 0.0);
    CHECK_NEAR(p.psi, 1.5707963, 1e-6);
    p = wmr_path_eval(&path, 3.14159265f);
    CHECK_NEAR(p.x, -1.0, 1e-6);
    CHECK_NEAR(p.x_ddot, 1.0, 1e-6);
    check_derivatives(&path, 0.0f, 20.0f, 1e-3);

    path = wmr_path_default(WMR_PATH_LEMNISCATE);
    p = wmr_path_eval(&path, 0.0f);
    CHECK_NEAR(p.x, 0.0, 0.0);
    CHECK_NEAR(p.y, 0.0, 0.0);
    CHECK_NEAR(p.x_dot, 1.0, 0.0);
    CHECK_NEAR(p.y_dot, 0.0, 0.0);
    p = wmr_path_eval(&path, 3.14159265f); /* the far point: (0, -1) */
    CHECK_NEAR(p.x, 0.0, 1e-6);
    CHECK_NEAR(p.y, -1.0, 1e-6);
    p = wmr_path_eval(&path, 1.0f);
    CHECK_NEAR(p.x, sin(1.0) * cos(1.0), 1e-6);
    CHECK_NEAR(p.y, 0.5 * cos(1.0) - 0.5, 1e-6);
    check_derivatives(&path, 0.0f, 20.0f, 2e-3);

    path = wmr_path_default(WMR_PATH_LINE);
    CHECK_NEAR(path.line_slope, 1.0, 0.0);
    p = wmr_path_eval(&path, 2.5f);
    CHECK_NEAR(p.x, 2.5, 0.0);
    CHECK_NEAR(p.y, 2.5, 0.0);
    CHECK_NEAR(p.psi, 0.78539816, 1e-6);
    path.line_slope = -0.5f;
    p = wmr_path_eval(&path, 2.0f);
    CHECK_NEAR(p.y, -1.0, 0.0);
    CHECK_NEAR(p.y_dot, -0.5, 0.0);
    check_derivatives(&path, 0.0f, 20.0f, 1e-3);

    path = wmr_path_default(WMR_PATH_STEP);
    CHECK_NEAR(wmr_path_eval(&path, 0.0f).y, 0.0, 0.0);
    CHECK_NEAR(wmr_path_eval(&path, 34.99f).y, 0.0, 0.0);
    CHECK_NEAR(wmr_path_eval(&path, 35.0f).y, 1.0, 0.0);
    CHECK_NEAR(wmr_path_eval(&path, 64.99f).y, 1.0, 0.0);
    CHECK_NEAR(wmr_path_eval(&path, 65.0f).y, -1.0, 0.0);
    CHECK_NEAR(wmr_path_eval(&path, 90.0f).y, -1.0, 0.0);
    p = wmr_path_eval(&path, 35.0f); /* the jump is not fed forward */
    CHECK_NEAR(p.x, 35.0, 0.0);
    CHECK_NEAR(p.x_dot, 1.0, 0.0);
    CHECK_NEAR(p.y_dot, 0.0, 0.0);
    CHECK_NEAR(p.y_ddot, 0.0, 0.0);
    CHECK_NEAR(p.psi, 0.0, 0.0);
    check_derivatives(&path, 40.0f, 60.0f, 1e-3); /* away from the jumps */

    path.kind = (wmr_path_kind_t)99;
    p = wmr_path_eval(&path, 1.0f);
    CHECK(p.x == 0.0f && p.y == 0.0f && p.x_dot == 0.0f && p.psi == 0.0f);
}
