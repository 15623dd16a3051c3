/* The 10 Hz control application as a pure state machine: no I/O, no globals, no heap. The
 * target loop (app_main.c) feeds it link frames and base ticks and sends what it emits.
 * docs/firmware-app.md is the contract (tick order, clock, modes); the Python twin
 * host/wmrfil/fil/reference_firmware.py runs the same steps in the same order. */
#ifndef WMR_APP_H_STATE
#define WMR_APP_H_STATE

#include <stdbool.h>
#include <stdint.h>

#include "expiry.h"
#include "limiter.h"
#include "odometry.h"
#include "proposed_ctl.h"
#include "refbuf.h"
#include "supervisor.h"
#include "wheels.h"
#include "wmr_build_config.h"
#include "wmr_messages.h"
#include "wmr_params.h"

/* WMR_CONTROL_PERIOD_S, WMR_CONTROL_RATE_HZ, WMR_HEARTBEAT_EVERY_CONTROL_STEPS: the protocol
 * definition's (wmr_defs.h) */
#define WMR_BASE_TICKS_PER_CONTROL (WMR_PD_RATE_HZ / WMR_CONTROL_RATE_HZ)
#define WMR_BUILD_ID_LEN 32u

/* Where the app's messages to the host go (the target packs them into frames). */
typedef struct {
    void (*send)(void *ctx, const wmr_msg_t *msg);
    void *ctx;
} wmr_app_sink_t;

/* One message to the sink (none when the sink or its send is NULL). */
void wmr_app_send(const wmr_app_sink_t *sink, const wmr_msg_t *msg);
/* The answer to frame (msg_id, seq): ACK when error is OK, else NACK with error and detail. */
void wmr_app_reply(const wmr_app_sink_t *sink, uint8_t msg_id, uint8_t seq, wmr_error_code_t error,
                   uint8_t detail);

typedef struct {
    /* configuration */
    wmr_params_t params;
    char build_id[WMR_BUILD_ID_LEN];

    /* mode and faults */
    wmr_mode_t mode;
    uint32_t sticky_faults; /* CMD_TIMEOUT, ESTOP_ACTIVE, REF_UNDERRUN, NONFINITE_STATE,
                               CONTROL_ENVELOPE, WATCHDOG_RESET */
    uint32_t report_faults; /* bits since the last TELEMETRY: limits, duty, overrun */
    uint32_t link_errors_total;    /* decoder rejections so far (set by the target) */
    uint32_t link_errors_reported; /* ... at the last TELEMETRY */
    uint32_t link_rejected_total;  /* frames the signed-link gate dropped (set by link_gate.c) */
    uint32_t link_rejected_reported; /* ... at the last TELEMETRY */
    uint32_t step_time_us;         /* duration of the last control step (set by the target) */

    /* clock */
    uint64_t time_us;    /* firmware time of the current base tick */
    uint32_t base_count; /* base ticks run since boot */
    uint32_t control_count; /* control steps run since boot */

    /* sensing */
    wmr_odometry_t odometry;
    bool odometry_primed; /* the first tick only records the counts */
    wmr_body_vel_t measured;
    wmr_wheel_speeds_t measured_wheels;

    /* commanding */
    wmr_supervisor_t supervisor; /* owns the wheels' permission to move */
    wmr_limiter_t limiter;
    wmr_body_vel_t limited;
    wmr_wheel_speeds_t wheel_targets;
    bool wheels_active; /* false: duties 0 and the PD reset */
    wmr_pd_pair_t pd;
    wmr_duties_t duties;

    /* TELEOP */
    wmr_body_vel_t teleop;

    /* TRACK */
    wmr_track_start_t track;
    uint32_t track_step;     /* k: control steps since TRACK_START */
    uint32_t track_end_step; /* k at which tracking ends (duration > 0), else UINT32_MAX */
    float x_ref, y_ref, psi_ref;
    float kx_used, ky_used;
    float beta_norm, mrac_error; /* the PROPOSED controller's (core/proposed_ctl.h); 0 otherwise */
    wmr_refbuf_t refbuf;
    wmr_proposed_ctl_state_t proposed;
    wmr_proposed_ctl_params_t proposed_params; /* from params, rebuilt on each change */
    wmr_proposed_ctl_inputs_t proposed_in;     /* this step's, for the update after the limiter */
    wmr_proposed_ctl_output_t proposed_out;
    bool proposed_pending; /* phase 2 (wmr_proposed_ctl_update) is due after the limiter */

    /* PARAM_GET 255: next table index to send, or -1 */
    int param_dump_next;
    bool params_dirty; /* a PARAM_SET was accepted since the target last stored them */
    uint32_t param_set_count; /* accepted PARAM_SETs since boot (wraps) */
} wmr_app_t;

/* True when the base tick about to run is a control tick (base ticks 0, N, 2N, ...). */
static inline bool wmr_app_is_control_tick(uint32_t base_count)
{
#if WMR_BASE_TICKS_PER_CONTROL == 1
    (void)base_count;
    return true;
#else
    return base_count % (uint32_t)WMR_BASE_TICKS_PER_CONTROL == 0u;
#endif
}

/* Boot state with these parameters (defaults, or what was stored). */
void wmr_app_init(wmr_app_t *app, const wmr_params_t *params, const char *build_id,
                  bool watchdog_reset);

/* One frame from the link port, already checked by the decoder. Replies go to sink. */
void wmr_app_handle_frame(wmr_app_t *app, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                          uint8_t payload_len, const wmr_app_sink_t *sink);

/* The same after the signed-link gate (link_gate.c): proves_host false keeps a frame that passed
 * unsigned while a key is set (a query) from restarting the link timer. */
void wmr_app_handle_host_frame(wmr_app_t *app, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                               uint8_t payload_len, bool proves_host, const wmr_app_sink_t *sink);

/* One base tick at firmware time time_us with the encoder counters; returns the PWM duties.
 * On control ticks it runs the control step and emits TELEMETRY (and HEARTBEAT). */
wmr_duties_t wmr_app_base_tick(wmr_app_t *app, uint64_t time_us, uint32_t enc_left,
                               uint32_t enc_right, const wmr_app_sink_t *sink);

/* The next PARAM_VALUE of a PARAM_GET 255 still to send; false when none is pending. */
bool wmr_app_next_param_dump(wmr_app_t *app, wmr_msg_t *out);

/* True while the motors must be off whatever the tick says (ESTOP). */
bool wmr_app_motors_stopped(const wmr_app_t *app);

/* True while the wheels may turn: TELEOP, TRACK, or a ramp-down under way. */
bool wmr_app_may_move(const wmr_app_t *app);

/* HIL builds: the emulator sent no HIL_SENSOR for the target loop's bound while the wheels may
 * turn (nothing else advances the firmware clock, so the link timer cannot run out). Mode IDLE,
 * wheels off, HIL_TIMEOUT latched until the next motion command, and a HEARTBEAT sent at once
 * (TELEMETRY waits for a tick). Returns false, doing nothing, when the wheels are at rest. */
bool wmr_app_hil_timeout(wmr_app_t *app, const wmr_app_sink_t *sink);

#endif
