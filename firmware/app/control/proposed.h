/* The PROPOSED controller (gain MLP + eq. 41 kinematic law + MRAC, paper section III) as the
 * application calls it: one control step per call, over an explicit state struct.
 *
 * Not ported yet: proposed_stub.c says so (wmr_proposed_available() is false), and TRACK_START
 * with controller PROPOSED is refused with NACK UNSUPPORTED. The port (branch `controller`)
 * replaces proposed_stub.c with the real step and fills in wmr_proposed_state_t; the app does
 * not change. Units and frames: docs/conventions.md. */
#ifndef WMR_PROPOSED_H
#define WMR_PROPOSED_H

#include <stdbool.h>
#include <stdint.h>

#include "wmr_params.h"
#include "wmr_types.h"

/* What the controller sees at a control step. */
typedef struct {
    float x_e, y_e;       /* m: reference minus the point h (world frame) */
    float psi;            /* rad: odometry heading */
    float xd, yd;         /* m: reference position of h */
    float xd_dot, yd_dot; /* m/s: reference velocity (feed-forward) */
    wmr_body_vel_t measured; /* (u, w) measured by odometry over the last base period */
    wmr_body_vel_t previous; /* the last limited command sent to the wheels */
    float dt;             /* s: control period */
} wmr_proposed_input_t;

/* What it reports besides the command. */
typedef struct {
    wmr_body_vel_t command; /* (u, w) before the limiter */
    float kx, ky;           /* gains in use */
    float adapt_param_norm; /* |theta_hat| */
    float adapt_error_norm; /* |error to the MRAC reference model| */
    uint32_t fault_flags;   /* NN_INVALID, ADAPT_BOUND, NONFINITE_STATE bits */
} wmr_proposed_output_t;

/* The controller's memory (MRAC estimates, reference model). Placeholder size until the port. */
typedef struct {
    float theta_hat[6];
    float model_state[2];
} wmr_proposed_state_t;

/* False while the controller is not ported (then TRACK_START PROPOSED gets NACK UNSUPPORTED). */
bool wmr_proposed_available(void);

/* Called on TRACK_START: estimates and reference model back to their initial values. */
void wmr_proposed_reset(wmr_proposed_state_t *state, const wmr_params_t *params);

/* One control step. */
void wmr_proposed_step(wmr_proposed_state_t *state, const wmr_params_t *params,
                       const wmr_proposed_input_t *in, wmr_proposed_output_t *out);

#endif
