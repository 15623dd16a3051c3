/* The safety supervisor: it alone decides whether the wheels may move, whatever the controllers
 * compute (docs/firmware-app.md, "Safety supervisor"). Pure and tiny: the app asks it once per
 * base tick and once per control step, and stops the wheels when it says so.
 *
 *   link:   only valid host-to-firmware frames of the host port feed it (wmr_app.c from_host);
 *           the wheels stop on the first base tick at least cmd_timeout_ms after the last tick
 *           before the last such frame: never later than cmd_timeout_ms after the frame itself,
 *           in every mode that moves (TELEOP, TRACK, a ramp-down, any future excitation).
 *   ramp:   a ramp-down (TRACK_STOP, the end of a path) lasts at most cmd_timeout_ms; then the
 *           rest is cut, so no acceleration limit can make it outlast the link timeout.
 *   output: a non-finite command, pose or adaptive state (NONFINITE_STATE), a command beyond
 *           what a host may ask (the VELOCITY_CMD ranges) or an adaptive state outside the box
 *           projection would hold it in (CONTROL_ENVELOPE) stops the wheels in that tick. */
#ifndef WMR_SUPERVISOR_H
#define WMR_SUPERVISOR_H

#include <stdbool.h>
#include <stdint.h>

#include "expiry.h"
#include "wmr_types.h"

typedef struct {
    wmr_expiry_t link; /* base ticks since the last valid host frame */
    wmr_expiry_t ramp; /* base ticks since the current ramp-down began */
} wmr_supervisor_t;

typedef enum {
    WMR_MOTION_ALLOWED = 0,
    WMR_MOTION_LINK_LOST = 1, /* stop now, CMD_TIMEOUT */
    WMR_MOTION_RAMP_OVER = 2  /* stop now: the ramp-down had its cmd_timeout_ms */
} wmr_motion_verdict_t;

/* floor(cmd_timeout_ms * PD_RATE_HZ / 1000), at least 1: base ticks a timeout lasts. */
uint32_t wmr_supervisor_timeout_ticks(uint32_t cmd_timeout_ms);

void wmr_supervisor_init(wmr_supervisor_t *sup, uint32_t cmd_timeout_ms);
void wmr_supervisor_set_timeout(wmr_supervisor_t *sup, uint32_t cmd_timeout_ms);

/* A valid host-to-firmware frame arrived (between two base ticks). */
void wmr_supervisor_host_frame(wmr_supervisor_t *sup);

/* A ramp-down began (TRACK_STOP between ticks, or the end of a path in a control step). */
void wmr_supervisor_ramp_begins(wmr_supervisor_t *sup);

/* One base tick: may the wheels go on? moving: they are commanded or still turning; ramping:
 * the motion is a ramp-down (IDLE with the wheels active). */
wmr_motion_verdict_t wmr_supervisor_tick(wmr_supervisor_t *sup, bool moving, bool ramping);

/* The controller's command and the pose it came from: 0, or the NONFINITE_STATE or
 * CONTROL_ENVELOPE bit that must stop the wheels in this tick. */
uint32_t wmr_supervisor_check_command(wmr_body_vel_t cmd, float x_c, float y_c, float psi);

/* The adaptive state after the update (its norm, the projection box half-width beta_max): 0 or
 * the fault bit, as above. */
uint32_t wmr_supervisor_check_adaptation(float beta_norm, float beta_max);

#endif
