/* The tanh-saturated kinematic law (paper eq. 41, Martins et al.), per docs/conventions.md:
 *
 *   px = x_ref_dot + lx tanh(kx / lx * x_e)     py = y_ref_dot + ly tanh(ky / ly * y_e)
 *   u  = cos(psi) px + sin(psi) py           w  = (-sin(psi) px + cos(psi) py) / a
 *
 * x_e = x_ref - x_h, y_e = y_ref - y_h are the errors of the point h that lies a metres ahead of the
 * axle centre. The gains may change every tick (the gain MLP picks them). */
#ifndef WMR_KINEMATIC_H
#define WMR_KINEMATIC_H

#include <stdbool.h>
#include "wmr_types.h"

typedef struct {
    float kx; /* 1/s, > 0 */
    float ky; /* 1/s, > 0 */
    float lx; /* m/s, saturation level of the x correction, > 0 */
    float ly; /* m/s, > 0 */
} wmr_kin_gains_t;

/* True when every gain is finite and > 0 and a is finite and > 0: the law is defined. */
bool wmr_kinematic_params_valid(const wmr_kin_gains_t *gains, float a);

/* The command (u, w) of eq. 41. With invalid parameters (see above) it returns (0, 0). */
wmr_body_vel_t wmr_kinematic_law(float x_e, float y_e, float psi, float x_ref_dot, float y_ref_dot,
                                 const wmr_kin_gains_t *gains, float a);

/* The same, and the saturated correction (lx tanh(kx / lx x_e), ly tanh(ky / ly y_e)) it added to
 * the reference velocity of h, world frame, into correction[2] ((0, 0) with invalid parameters):
 * the improved proposed controller's law hedge (core/proposed_ctl.c). */
wmr_body_vel_t wmr_kinematic_law_correction(float x_e, float y_e, float psi, float x_ref_dot, float y_ref_dot,
                                            const wmr_kin_gains_t *gains, float a, float correction[2]);

#endif
