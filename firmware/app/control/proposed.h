/* The PROPOSED controller (gain MLP + eq. 41 kinematic law + MRAC, paper section III) as the
 * application calls it: one control step per call, over an explicit state struct.
 *
 * Implemented by proposed_adaptor.c over core/proposed_ctl.h (the gain MLP of
 * firmware/generated/gain_mlp.h, eq. 41, the MRAC of docs/controller.md). Units and frames:
 * docs/conventions.md. */
#ifndef WMR_PROPOSED_H
#define WMR_PROPOSED_H

#include <stdbool.h>
#include <stdint.h>

#include "proposed_ctl.h"
#include "wmr_params.h"
#include "wmr_types.h"

/* What the controller sees at a control step. */
typedef struct {
    float x_h, y_h;       /* m: the point h from odometry */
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
    float adapt_param_norm; /* |beta| */
    float adapt_error_norm; /* |error to the MRAC reference model| */
    uint32_t fault_flags;   /* NN_INVALID, ADAPT_BOUND, NONFINITE_STATE bits */
} wmr_proposed_output_t;

/* The controller's memory (MRAC estimates, reference model). */
typedef struct {
    wmr_proposed_ctl_state_t ctl;
} wmr_proposed_state_t;

/* True when the firmware has the controller (else TRACK_START PROPOSED gets NACK UNSUPPORTED). */
bool wmr_proposed_available(void);

/* Called on TRACK_START: estimates and reference model back to their initial values. */
void wmr_proposed_reset(wmr_proposed_state_t *state, const wmr_params_t *params);

/* Phase 1 of a control step (docs/controller.md, "the exact discrete update", steps 1-3): the
 * gains from the network, the kinematic law and the adaptive term -> out->command, before the
 * limiter. Uses the old estimates; changes nothing in state. */
void wmr_proposed_step(const wmr_proposed_state_t *state, const wmr_params_t *params,
                       const wmr_proposed_input_t *in, wmr_proposed_output_t *out);

/* Phase 2 (steps 4-8), once the app has limited out->command to `limited`: the hedge from the
 * difference, the reference model and the estimate update. Fills the adaptation norms and fault
 * bits of out. */
void wmr_proposed_update(wmr_proposed_state_t *state, const wmr_params_t *params,
                         const wmr_proposed_input_t *in, wmr_body_vel_t limited,
                         wmr_proposed_output_t *out);

#endif
