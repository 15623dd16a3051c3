/* The proposed controller (paper section III, figure 2), one control period per call; the C
 * port of host/wmrfil/controllers/proposed.py (ProposedController.step), held equal to it by
 * tests/export. Per period (docs/controller.md):
 *
 *   (kx, ky)   = gain MLP(x_ref, y_ref, psi_ref, x_h, y_h, psi)       (nn_enable; else kx_fixed, ky_fixed)
 *   (u_k, w_k) = eq. 41 with those gains, lx, ly                (core/kinematic.h)
 *   u_a        = beta1 (h - h_ref) + beta2 h_ref'                   (core/mrac.h, old betas)
 *   (u, w)     = (u_k, w_k) + J(psi)^-1 u_a                     the output, NOT limited
 *   hedge      = J(psi) (limit(u, w) - (u, w))                  the controller's own limiter copy
 *   law_hedge: hedge += c - K_lqr (h_ref - h), c = eq. 41's saturated correction of h (m/s)
 *   MRAC update (wmr_mrac_step) with that hedge (and mrac.dead_zone_m)
 *
 * J(psi) = [[cos, -a sin], [sin, a cos]], J^-1 = [[cos, sin], [-sin / a, cos / a]]. The caller
 * still limits (u, w) before the wheels (docs/conventions.md); with the same limits and dt the
 * controller's copy of the limited command equals the caller's. No heap, no globals. */
#ifndef WMR_PROPOSED_CTL_H
#define WMR_PROPOSED_CTL_H

#include <stdbool.h>

#include "limiter.h"
#include "mrac.h"
#include "wmr_types.h"

typedef struct {
    float a;                  /* m, the point h ahead of the axle, > 0 */
    float lx, ly;             /* m/s, saturation of eq. 41, > 0 */
    float kx_fixed, ky_fixed; /* 1/s, the gains without the network or when it fails */
    bool nn_enable;           /* true: the gain MLP picks kx, ky */
    bool mrac_enable;         /* false: the NN-gain kinematic law alone (no MRAC term, no update) */
    wmr_limits_t limits;      /* the limits the caller applies after this controller */
    wmr_mrac_params_t mrac;
    bool law_hedge;           /* also hedge the reference model by the law's own tanh cut, so e
                               * measures only what the robot fails to do of what the law asked
                               * (ProposedOptions.law_hedge; false = the paper's) */
} wmr_proposed_ctl_params_t;

typedef struct {
    float x_h, y_h, psi;   /* measured point h (m, world frame) and heading (rad) */
    float x_ref, y_ref, psi_ref; /* reference point (m) and path tangent heading atan2(y_ref_dot, x_ref_dot) */
    float x_ref_dot, y_ref_dot;  /* reference velocity (m/s) */
} wmr_proposed_ctl_inputs_t;

/* What went wrong in a step. The core knows no protocol: the app reports each as the FaultFlags
 * bit of protocol/wmr.toml named here. */
typedef struct {
    bool nn_invalid;  /* NN_INVALID: the network gave no finite gains: fixed gains used */
    bool nonfinite;   /* NONFINITE_STATE: the MRAC state was not finite (it was reset) */
    bool bad_params;  /* NONFINITE_STATE: invalid parameters: (0, 0) commanded, no update */
    bool adapt_bound; /* ADAPT_BOUND: projection: a beta entry is on its bound */
} wmr_proposed_ctl_faults_t;

typedef struct {
    wmr_body_vel_t command; /* (u, w) before the limiter */
    float kx, ky;           /* 1/s, the gains used */
    float beta_norm;        /* (|beta1|_F^2 + |beta2|_F^2)^(1/2) after the update (0 without MRAC) */
    float mrac_error;       /* |e| = |h - h_m| the update used (0 without MRAC) */
    wmr_proposed_ctl_faults_t faults;
    wmr_vec2_t law_correction; /* m/s, eq. 41's saturated correction c (phase 1; the law hedge's) */
} wmr_proposed_ctl_output_t;

typedef struct {
    wmr_mrac_state_t mrac;
    wmr_limiter_t limiter; /* the last limited command, for the hedge; (0, 0) at reset */
} wmr_proposed_ctl_state_t;

/* What does not depend on the robot: network and MRAC on, MracGains()'s MRAC, no acceleration
 * limit, the law hedge from generated/proposed_options.h (the build's controller). The robot's
 * numbers (a, lx, ly, kx_fixed, ky_fixed, u_max, w_max) are left 0, so the parameters are not
 * valid until the caller sets them: the app from its parameter table (robot file, PARAM_SET). */
void wmr_proposed_ctl_default_params(wmr_proposed_ctl_params_t *params);

/* True when the step is defined for these parameters. */
bool wmr_proposed_ctl_params_valid(const wmr_proposed_ctl_params_t *params);

/* Start of a track: betas 0, the reference model restarts at the robot, limiter at (0, 0). */
void wmr_proposed_ctl_reset(wmr_proposed_ctl_state_t *state);

/* One control period of dt seconds, in one call: command, then the controller's own limiter
 * copy (params->limits), then update. Equal to ProposedController.step. */
void wmr_proposed_ctl_step(wmr_proposed_ctl_state_t *state, const wmr_proposed_ctl_params_t *params,
                           const wmr_proposed_ctl_inputs_t *in, float dt,
                           wmr_proposed_ctl_output_t *out);

/* The same period in two phases, for a caller whose own limiter is the one that counts (the
 * control app):
 *   phase 1, wmr_proposed_ctl_command: steps 1-3 (gains, eq. 41, + J^-1 u_a with the old betas)
 *            -> out->command, kx, ky, faults.nn_invalid / bad_params; reads the state only;
 *   phase 2, wmr_proposed_ctl_update, with phase 1's out and the caller's limited command: the
 *            hedge J(psi) (limited - command), the MRAC update -> beta_norm, mrac_error,
 *            faults.nonfinite / adapt_bound. It also sets the limiter copy to `limited`.
 * command + (caller's limiter with params->limits and dt) + update = wmr_proposed_ctl_step. */
void wmr_proposed_ctl_command(const wmr_proposed_ctl_state_t *state,
                              const wmr_proposed_ctl_params_t *params,
                              const wmr_proposed_ctl_inputs_t *in, wmr_proposed_ctl_output_t *out);
void wmr_proposed_ctl_update(wmr_proposed_ctl_state_t *state, const wmr_proposed_ctl_params_t *params,
                             const wmr_proposed_ctl_inputs_t *in, wmr_body_vel_t limited, float dt,
                             wmr_proposed_ctl_output_t *out);

#endif
