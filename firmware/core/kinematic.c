#include "kinematic.h"

#include <math.h>

#include "wmr_math.h"

static bool positive_finite(float v)
{
    return isfinite(v) && v > 0.0f;
}

bool wmr_kinematic_params_valid(const wmr_kin_gains_t *gains, float a)
{
    return positive_finite(gains->kx) && positive_finite(gains->ky) &&
           positive_finite(gains->lx) && positive_finite(gains->ly) && positive_finite(a);
}

/* One body for both entry points, inlined into each (no call on the tick's path). */
static inline wmr_body_vel_t law(float x_e, float y_e, float psi, float x_ref_dot, float y_ref_dot,
                                 const wmr_kin_gains_t *gains, float a, float correction[2])
{
    wmr_body_vel_t cmd = {0.0f, 0.0f};
    correction[0] = 0.0f;
    correction[1] = 0.0f;
    if (!wmr_kinematic_params_valid(gains, a)) {
        return cmd;
    }
    correction[0] = gains->lx * wmr_tanhf(gains->kx / gains->lx * x_e);
    correction[1] = gains->ly * wmr_tanhf(gains->ky / gains->ly * y_e);
    const float px = x_ref_dot + correction[0];
    const float py = y_ref_dot + correction[1];
    float s;
    float c;
    wmr_sincosf(psi, &s, &c);
    cmd.u = c * px + s * py;
    cmd.w = (-s * px + c * py) / a;
    return cmd;
}

wmr_body_vel_t wmr_kinematic_law(float x_e, float y_e, float psi, float x_ref_dot, float y_ref_dot,
                                 const wmr_kin_gains_t *gains, float a)
{
    float correction[2];
    return law(x_e, y_e, psi, x_ref_dot, y_ref_dot, gains, a, correction);
}

wmr_body_vel_t wmr_kinematic_law_correction(float x_e, float y_e, float psi, float x_ref_dot, float y_ref_dot,
                                            const wmr_kin_gains_t *gains, float a, float correction[2])
{
    return law(x_e, y_e, psi, x_ref_dot, y_ref_dot, gains, a, correction);
}
