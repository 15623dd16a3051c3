#include "wmr_app.h"

#include <math.h>
#include <string.h>

#include "kinematic.h"
#include "robot_params.h" /* WMR_ROBOT_NAME, WMR_ROBOT_FILE_HASH: what BUILD_INFO reports */
#include "track_ref.h"
#include "wmr_math.h"

#define BASE_PERIOD_S (1.0f / (float)WMR_PD_RATE_HZ)
#define NO_END_STEP 0xFFFFFFFFu
/* Cleared by a new motion command (VELOCITY_CMD, TRACK_START). */
#define MOTION_CLEARS                                                                     \
    ((uint32_t)WMR_FAULT_FLAGS_CMD_TIMEOUT | (uint32_t)WMR_FAULT_FLAGS_REF_UNDERRUN |     \
     (uint32_t)WMR_FAULT_FLAGS_NONFINITE_STATE | (uint32_t)WMR_FAULT_FLAGS_CONTROL_ENVELOPE | \
     (uint32_t)WMR_FAULT_FLAGS_WATCHDOG_RESET | (uint32_t)WMR_FAULT_FLAGS_HIL_TIMEOUT)

/* ---- small helpers ------------------------------------------------------------------ */

static wmr_geometry_t geometry_of(const wmr_params_t *p)
{
    wmr_geometry_t g = {p->wheel_radius, p->track};
    return g;
}

static wmr_encoder_config_t encoder_of(const wmr_params_t *p)
{
    wmr_encoder_config_t e;
    e.geometry = geometry_of(p);
    e.counts_per_rev = (float)p->counts_per_rev;
    return e;
}

static wmr_pd_gains_t pd_gains_of(const wmr_params_t *p)
{
    wmr_pd_gains_t g = {p->pd_kff, p->pd_kp, p->pd_kd, BASE_PERIOD_S};
    return g;
}

static wmr_limits_t limits_of(const wmr_params_t *p)
{
    wmr_limits_t l = {p->u_max, p->w_max, p->du_max, p->dw_max};
    return l;
}

/* The PROPOSED controller's parameters from the table, built once per change (at boot and on
 * each accepted PARAM_SET, so a PARAM_SET acts at the next step, as when they were rebuilt every
 * step: issue 14); A_m, P, beta_max, normalise and hedge are compile-time (mrac_constants.h). */
static void proposed_params_of(const wmr_params_t *p, wmr_proposed_ctl_params_t *c)
{
    wmr_proposed_ctl_default_params(c);
    c->a = p->a;
    c->lx = p->lx;
    c->ly = p->ly;
    c->kx_fixed = p->kx;
    c->ky_fixed = p->ky;
    c->nn_enable = p->nn_enable != 0u;
    c->limits = limits_of(p);
    c->mrac.gamma_w = p->mrac_gamma;
    c->mrac.gamma_r = p->mrac_gamma;
    c->mrac.sigma = p->mrac_sigma;
    c->mrac.mode = (wmr_mrac_mode_t)p->mrac_mode;
}

void wmr_app_send(const wmr_app_sink_t *sink, const wmr_msg_t *msg)
{
    if (sink != NULL && sink->send != NULL) {
        sink->send(sink->ctx, msg);
    }
}

static void send_heartbeat(const wmr_app_t *app, uint32_t faults, const wmr_app_sink_t *sink)
{
    wmr_msg_t m;
    memset(&m.u.heartbeat, 0, sizeof m.u.heartbeat);
    m.msg_id = WMR_MSG_HEARTBEAT;
    m.u.heartbeat.uptime_ms = wmr_div_u64_low(app->time_us, 1000u);
    m.u.heartbeat.fault_flags = faults;
    m.u.heartbeat.mode = (uint8_t)app->mode;
    wmr_app_send(sink, &m);
}

void wmr_app_reply(const wmr_app_sink_t *sink, uint8_t msg_id, uint8_t seq, wmr_error_code_t error,
                   uint8_t detail)
{
    wmr_msg_t m; /* only the member sent is cleared: the union is REF_POSES-sized */
    if (error == WMR_ERROR_CODE_OK) {
        memset(&m.u.ack, 0, sizeof m.u.ack);
        m.msg_id = WMR_MSG_ACK;
        m.u.ack.acked_msg_id = msg_id;
        m.u.ack.acked_seq = seq;
    } else {
        memset(&m.u.nack, 0, sizeof m.u.nack);
        m.msg_id = WMR_MSG_NACK;
        m.u.nack.acked_msg_id = msg_id;
        m.u.nack.acked_seq = seq;
        m.u.nack.error = (uint8_t)error;
        m.u.nack.detail = detail;
    }
    wmr_app_send(sink, &m);
}

/* Wheels off now: duties 0, PD reset, the limiter back to rest (no ramp). */
static void stop_wheels_now(wmr_app_t *app)
{
    const wmr_body_vel_t zero = {0.0f, 0.0f};
    wmr_limiter_reset(&app->limiter, zero);
    app->limited = zero;
    app->wheel_targets.left = 0.0f;
    app->wheel_targets.right = 0.0f;
    app->wheels_active = false;
    wmr_pd_pair_reset(&app->pd);
    app->duties.left = 0.0f;
    app->duties.right = 0.0f;
}

static bool moving_mode(wmr_mode_t mode)
{
    return mode == WMR_MODE_TELEOP || mode == WMR_MODE_TRACK;
}

/* ---- init --------------------------------------------------------------------------- */

void wmr_app_init(wmr_app_t *app, const wmr_params_t *params, const char *build_id,
                  bool watchdog_reset)
{
    memset(app, 0, sizeof *app);
    app->params = *params;
    if (build_id != NULL) {
        for (size_t i = 0u; i < WMR_BUILD_ID_LEN && build_id[i] != '\0'; i++) {
            app->build_id[i] = build_id[i];
        }
    }
    app->mode = WMR_MODE_IDLE;
    wmr_odometry_init(&app->odometry, 0.0f, 0.0f, 0.0f, 0u, 0u);
    wmr_supervisor_init(&app->supervisor, params->cmd_timeout_ms);
    if (watchdog_reset) {
        app->sticky_faults |= (uint32_t)WMR_FAULT_FLAGS_WATCHDOG_RESET;
    }
    stop_wheels_now(app);
    app->track_end_step = NO_END_STEP;
    app->kx_used = params->kx;
    app->ky_used = params->ky;
    proposed_params_of(&app->params, &app->proposed_params);
    wmr_refbuf_reset(&app->refbuf);
    wmr_proposed_ctl_reset(&app->proposed);
    app->param_dump_next = -1;
}

/* ---- link frames -------------------------------------------------------------------- */

/* Only host-to-firmware messages of the host port are the host's: the firmware's own frames
 * echoed back (a pty or an rfcomm device with echo on) and HIL frames are ignored, never
 * answered (a NACK would echo back too: a storm) and never taken as a sign of the host. */
static bool from_host(uint8_t msg_id)
{
    return wmr_msg_taken_on(wmr_msg_info(msg_id), WMR_PORT_HOST);
}

/* The definition says which parameters may change while the wheels move (wmr.toml): moving is
 * TELEOP, TRACK, or a ramp-down still under way. */
static bool param_locked(const wmr_app_t *app, uint8_t id)
{
    const wmr_param_info_t *info = wmr_param_find(id);
    const bool moving = moving_mode(app->mode) || app->wheels_active;
    return info == NULL || info->read_only != 0u || (info->locked_while_moving != 0u && moving);
}

static void send_param_value(const wmr_app_t *app, uint8_t id, const wmr_app_sink_t *sink)
{
    wmr_msg_t m;
    memset(&m, 0, sizeof m);
    m.msg_id = WMR_MSG_PARAM_VALUE;
    (void)wmr_params_describe(&app->params, id, &m.u.param_value);
    wmr_app_send(sink, &m);
}

static void on_estop(wmr_app_t *app, const wmr_estop_t *msg)
{
    if (msg->action == (uint8_t)WMR_ESTOP_ACTION_ENGAGE) {
        app->mode = WMR_MODE_ESTOP;
        app->sticky_faults |= (uint32_t)WMR_FAULT_FLAGS_ESTOP_ACTIVE;
        stop_wheels_now(app);
    } else if (app->mode == WMR_MODE_ESTOP) {
        app->mode = WMR_MODE_IDLE;
        app->sticky_faults &= ~(uint32_t)WMR_FAULT_FLAGS_ESTOP_ACTIVE;
    }
}

static void on_track_start(wmr_app_t *app, const wmr_track_start_t *msg)
{
    app->track = *msg;
    app->track_step = 0u;
    app->track_end_step = NO_END_STEP;
    if (msg->duration > 0.0f) {
        /* ceil(duration / Ts) with a little slack, so float32 and float64 agree */
        app->track_end_step =
            wmr_ceil_u32(msg->duration * (float)WMR_CONTROL_RATE_HZ - 1.0e-3f);
    }
    /* the point h at the path frame's origin, heading +x (docs/firmware-app.md) */
    wmr_odometry_init(&app->odometry, -app->params.a, 0.0f, 0.0f, app->odometry.counts_left,
                      app->odometry.counts_right);
    wmr_proposed_ctl_reset(&app->proposed);
    app->sticky_faults &= ~MOTION_CLEARS;
    app->mode = WMR_MODE_TRACK;
}

void wmr_app_handle_frame(wmr_app_t *app, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                          uint8_t payload_len, const wmr_app_sink_t *sink)
{
    wmr_app_handle_host_frame(app, msg_id, seq, payload, payload_len, true, sink);
}

void wmr_app_handle_host_frame(wmr_app_t *app, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                               uint8_t payload_len, bool proves_host, const wmr_app_sink_t *sink)
{
    if (!from_host(msg_id)) {
        app->report_faults |= (uint32_t)WMR_FAULT_FLAGS_LINK_ECHO;
        return;
    }
    wmr_msg_t msg;
    if (wmr_fw_decode(msg_id, payload, payload_len, &msg) != 0) {
        wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_BAD_MESSAGE, 0u);
        return;
    }
    uint8_t bad_field = 0u;
    const wmr_error_code_t valid = wmr_fw_validate(&msg, &bad_field);
    if (valid != WMR_ERROR_CODE_OK) {
        wmr_app_reply(sink, msg_id, seq, valid, bad_field);
        return;
    }
    /* a valid host frame shows the host is there: it restarts the link timer */
    if (proves_host) {
        wmr_supervisor_host_frame(&app->supervisor);
    }
    switch (msg_id) {
    case WMR_MSG_HOST_HEARTBEAT:
        break;
    case WMR_MSG_VERSION_REQUEST: {
        wmr_msg_t v;
        memset(&v, 0, sizeof v);
        v.msg_id = WMR_MSG_VERSION;
        v.u.version.protocol_version = (uint16_t)WMR_PROTOCOL_VERSION;
        v.u.version.definition_hash = WMR_DEFINITION_HASH;
        memcpy(v.u.version.build_id, app->build_id, WMR_BUILD_ID_LEN);
        wmr_app_send(sink, &v);
        break;
    }
    case WMR_MSG_BUILD_INFO_REQUEST: {
        static const char robot_name[] = WMR_ROBOT_NAME;
        wmr_msg_t b;
        memset(&b, 0, sizeof b);
        b.msg_id = WMR_MSG_BUILD_INFO;
        memcpy(b.u.build_info.robot_name, robot_name,
               sizeof robot_name - 1u < sizeof b.u.build_info.robot_name ? sizeof robot_name - 1u
                                                                        : sizeof b.u.build_info.robot_name);
        b.u.build_info.robot_hash = WMR_ROBOT_FILE_HASH;
        b.u.build_info.control_period_ms = (uint16_t)WMR_CONTROL_PERIOD_MS;
        wmr_app_send(sink, &b);
        break;
    }
    case WMR_MSG_ESTOP:
        on_estop(app, &msg.u.estop);
        wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_OK, 0u);
        break;
    case WMR_MSG_VELOCITY_CMD:
        if (app->mode == WMR_MODE_ESTOP) {
            wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_BAD_STATE, 0u);
            break;
        }
        app->teleop.u = msg.u.velocity_cmd.u;
        app->teleop.w = msg.u.velocity_cmd.w;
        app->sticky_faults &= ~MOTION_CLEARS;
        app->mode = WMR_MODE_TELEOP;
        wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_OK, 0u);
        break;
    case WMR_MSG_TRACK_START:
        if (app->mode == WMR_MODE_ESTOP) {
            wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_BAD_STATE, 0u);
        } else {
            on_track_start(app, &msg.u.track_start);
            wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_OK, 0u);
        }
        break;
    case WMR_MSG_TRACK_STOP:
        if (moving_mode(app->mode)) {
            app->mode = WMR_MODE_IDLE; /* ramps to rest within the acceleration limits ... */
            wmr_supervisor_ramp_begins(&app->supervisor); /* ... for cmd_timeout_ms at most */
        }
        wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_OK, 0u);
        break;
    case WMR_MSG_REF_POSES: {
        uint8_t bad_sample = 0u;
        const wmr_error_code_t e = wmr_refbuf_push(&app->refbuf, &msg.u.ref_poses, &bad_sample);
        if (e == WMR_ERROR_CODE_OK) {
            wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_OK, 0u);
        } else {
            wmr_app_reply(sink, msg_id, seq, e, bad_sample);
        }
        break;
    }
    case WMR_MSG_PARAM_GET:
        if (msg.u.param_get.id == (uint8_t)WMR_PARAM_ID_ALL) {
            app->param_dump_next = 0;
        } else if (wmr_param_find(msg.u.param_get.id) == NULL) {
            wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_UNKNOWN_PARAM, msg.u.param_get.id);
        } else {
            send_param_value(app, msg.u.param_get.id, sink);
        }
        break;
    case WMR_MSG_PARAM_SET: {
        const uint8_t id = msg.u.param_set.id;
        const wmr_error_code_t check = wmr_param_check(id, msg.u.param_set.value);
        if (check != WMR_ERROR_CODE_OK) {
            wmr_app_reply(sink, msg_id, seq, check, id);
        } else if (param_locked(app, id)) {
            wmr_app_reply(sink, msg_id, seq, WMR_ERROR_CODE_BAD_STATE, id);
        } else {
            (void)wmr_params_set(&app->params, id, msg.u.param_set.value);
            proposed_params_of(&app->params, &app->proposed_params);
            wmr_supervisor_set_timeout(&app->supervisor, app->params.cmd_timeout_ms);
            app->params_dirty = true;
            app->param_set_count++;
            send_param_value(app, id, sink);
        }
        break;
    }
    default:
        break;
    }
}

bool wmr_app_next_param_dump(wmr_app_t *app, wmr_msg_t *out)
{
    if (app->param_dump_next < 0 || app->param_dump_next >= (int)WMR_PARAM_COUNT) {
        app->param_dump_next = -1;
        return false;
    }
    memset(out, 0, sizeof *out);
    out->msg_id = WMR_MSG_PARAM_VALUE;
    (void)wmr_params_describe(&app->params, wmr_param_table[app->param_dump_next].id,
                              &out->u.param_value);
    app->param_dump_next++;
    return true;
}

bool wmr_app_motors_stopped(const wmr_app_t *app)
{
    return app->mode == WMR_MODE_ESTOP;
}

bool wmr_app_may_move(const wmr_app_t *app)
{
    return moving_mode(app->mode) || app->wheels_active;
}

bool wmr_app_hil_timeout(wmr_app_t *app, const wmr_app_sink_t *sink)
{
    if (!wmr_app_may_move(app)) {
        return false;
    }
    app->sticky_faults |= (uint32_t)WMR_FAULT_FLAGS_HIL_TIMEOUT;
    if (app->mode != WMR_MODE_ESTOP) {
        app->mode = WMR_MODE_IDLE;
    }
    stop_wheels_now(app);
    /* TELEMETRY waits for a tick that is not coming: the host hears of it now */
    send_heartbeat(app, app->sticky_faults | app->report_faults, sink);
    return true;
}

/* ---- the control step ------------------------------------------------------------- */

/* The TRACK command of this step, or false when tracking just ended. */
static bool track_command(wmr_app_t *app, wmr_body_vel_t *cmd)
{
    if (app->track_step >= app->track_end_step) {
        return false;
    }
    const float tau = app->track.t_offset + (float)app->track_step * WMR_CONTROL_PERIOD_S;
    float x_ref = 0.0f;
    float y_ref = 0.0f;
    float x_ref_dot = 0.0f;
    float y_ref_dot = 0.0f;
    if (app->track.path == (uint8_t)WMR_PATH_KIND_STREAMED) {
        wmr_ref_sample_t s;
        const wmr_ref_status_t status = wmr_refbuf_sample(&app->refbuf, tau, &s);
        if (status == WMR_REF_ENDED) {
            return false;
        }
        if (status != WMR_REF_OK) {
            app->sticky_faults |= (uint32_t)WMR_FAULT_FLAGS_REF_UNDERRUN;
        }
        x_ref = s.x_ref;
        y_ref = s.y_ref;
        x_ref_dot = s.x_ref_dot;
        y_ref_dot = s.y_ref_dot;
        app->psi_ref = wmr_atan2f(y_ref_dot, x_ref_dot);
    } else {
        const wmr_track_path_t path = {app->track.path,  app->track.scale,   app->track.rate,
                                       app->track.speed, app->track.slope,   app->track.step_t1,
                                       app->track.step_t2};
        const wmr_track_ref_t r = wmr_track_ref_eval(&path, tau);
        x_ref = r.x_ref;
        y_ref = r.y_ref;
        x_ref_dot = r.x_ref_dot;
        y_ref_dot = r.y_ref_dot;
        app->psi_ref = r.psi_ref;
    }
    app->x_ref = x_ref;
    app->y_ref = y_ref;
    float x_h = 0.0f;
    float y_h = 0.0f;
    wmr_odometry_point_h(&app->odometry, app->params.a, &x_h, &y_h);
    const float x_e = x_ref - x_h;
    const float y_e = y_ref - y_h;
    if (app->track.controller == (uint8_t)WMR_CONTROLLER_KINEMATIC) {
        const wmr_kin_gains_t gains = {app->params.kx, app->params.ky, app->params.lx,
                                       app->params.ly};
        *cmd = wmr_kinematic_law(x_e, y_e, app->odometry.psi, x_ref_dot, y_ref_dot, &gains,
                                 app->params.a);
        app->kx_used = gains.kx;
        app->ky_used = gains.ky;
    } else {
        /* psi_ref is atan2(y_ref_dot, x_ref_dot), computed above: one atan2 a tick (issue 14) */
        const wmr_proposed_ctl_inputs_t in = {x_h, y_h, app->odometry.psi, x_ref, y_ref,
                                              app->psi_ref, x_ref_dot, y_ref_dot};
        wmr_proposed_ctl_output_t *out = &app->proposed_out;
        app->proposed_in = in;
        wmr_proposed_ctl_command(&app->proposed, &app->proposed_params, &app->proposed_in, out);
        *cmd = out->command;
        app->kx_used = out->kx;
        app->ky_used = out->ky;
        app->proposed_pending = true;
    }
    app->track_step++;
    return true;
}

/* PROPOSED, phase 2: the MRAC update with the limited command (hedge); the controller's faults
 * as the protocol's bits (NONFINITE_STATE sticky, the others reported once). */
static void proposed_update(wmr_app_t *app)
{
    wmr_proposed_ctl_output_t *out = &app->proposed_out;
    wmr_proposed_ctl_update(&app->proposed, &app->proposed_params, &app->proposed_in, app->limited,
                            WMR_CONTROL_PERIOD_S, out);
    app->beta_norm = out->beta_norm;
    app->mrac_error = out->mrac_error;
    if (out->faults.nn_invalid) {
        app->report_faults |= (uint32_t)WMR_FAULT_FLAGS_NN_INVALID;
    }
    if (out->faults.adapt_bound) {
        app->report_faults |= (uint32_t)WMR_FAULT_FLAGS_ADAPT_BOUND;
    }
}

/* The supervisor's verdict on the control step's output: latch the fault, wheels off now. */
static void stop_on_fault(wmr_app_t *app, uint32_t fault)
{
    app->sticky_faults |= fault;
    if (app->mode != WMR_MODE_ESTOP) {
        app->mode = WMR_MODE_IDLE;
    }
    stop_wheels_now(app);
}

static void emit_reports(wmr_app_t *app, const wmr_app_sink_t *sink)
{
    uint32_t faults = app->sticky_faults | app->report_faults;
    if (app->link_errors_total != app->link_errors_reported) {
        faults |= (uint32_t)WMR_FAULT_FLAGS_LINK_ERRORS;
    }
    if (app->link_rejected_total != app->link_rejected_reported) {
        faults |= (uint32_t)WMR_FAULT_FLAGS_AUTH_REJECTED;
    }
    const uint32_t time_ms = wmr_div_u64_low(app->time_us, 1000u); /* no libgcc 64-bit division */
    wmr_msg_t m; /* only the member sent is cleared: the union is REF_POSES-sized (issue 14) */
    memset(&m.u.telemetry, 0, sizeof m.u.telemetry);
    m.msg_id = WMR_MSG_TELEMETRY;
    wmr_telemetry_t *t = &m.u.telemetry;
    t->time_ms = time_ms;
    t->x_c = app->odometry.x_c;
    t->y_c = app->odometry.y_c;
    t->psi = app->odometry.psi;
    const bool tracking = app->mode == WMR_MODE_TRACK;
    t->x_ref = tracking ? app->x_ref : 0.0f;
    t->y_ref = tracking ? app->y_ref : 0.0f;
    t->psi_ref = tracking ? app->psi_ref : 0.0f;
    t->u_cmd = app->limited.u;
    t->w_cmd = app->limited.w;
    t->wheel_l = app->measured_wheels.left;
    t->wheel_r = app->measured_wheels.right;
    t->kx = app->kx_used;
    t->ky = app->ky_used;
    t->beta_norm = app->beta_norm;
    t->mrac_error = app->mrac_error;
    t->step_time_us = app->step_time_us;
    t->fault_flags = faults;
    t->link_rejected = app->link_rejected_total;
    t->mode = (uint8_t)app->mode;
    wmr_app_send(sink, &m);
    if (app->control_count % WMR_HEARTBEAT_EVERY_CONTROL_STEPS == 0u) {
        send_heartbeat(app, faults, sink);
    }
    app->report_faults = 0u;
    app->link_errors_reported = app->link_errors_total;
    app->link_rejected_reported = app->link_rejected_total;
}

static void control_step(wmr_app_t *app, const wmr_app_sink_t *sink)
{
    wmr_body_vel_t cmd = {0.0f, 0.0f};
    app->proposed_pending = false;
    if (app->mode == WMR_MODE_TELEOP) {
        cmd = app->teleop;
    } else if (app->mode == WMR_MODE_TRACK) {
        if (!track_command(app, &cmd)) {
            app->mode = WMR_MODE_IDLE; /* end of the path: ramp to rest ... */
            wmr_supervisor_ramp_begins(&app->supervisor); /* ... for cmd_timeout_ms at most */
            cmd.u = 0.0f;
            cmd.w = 0.0f;
        }
    }
    const uint32_t fault = wmr_supervisor_check_command(cmd, app->odometry.x_c, app->odometry.y_c,
                                                        app->odometry.psi);
    if (fault != 0u) {
        stop_on_fault(app, fault);
    } else if (app->mode == WMR_MODE_ESTOP) {
        stop_wheels_now(app);
    } else {
        const wmr_limits_t limits = limits_of(&app->params);
        const float u_speed = wmr_clampf(cmd.u, -limits.u_max, limits.u_max);
        const float w_speed = wmr_clampf(cmd.w, -limits.w_max, limits.w_max);
        if (u_speed != cmd.u || w_speed != cmd.w) {
            app->report_faults |= (uint32_t)WMR_FAULT_FLAGS_SPEED_LIMITED;
        }
        app->limited = wmr_limit_command(&app->limiter, &limits, cmd, WMR_CONTROL_PERIOD_S);
        if (app->limited.u != u_speed || app->limited.w != w_speed) {
            app->report_faults |= (uint32_t)WMR_FAULT_FLAGS_ACCEL_LIMITED;
        }
        uint32_t adapt_fault = 0u;
        if (app->proposed_pending) {
            proposed_update(app);
            const wmr_proposed_ctl_faults_t *f = &app->proposed_out.faults;
            adapt_fault = (f->nonfinite || f->bad_params)
                              ? (uint32_t)WMR_FAULT_FLAGS_NONFINITE_STATE
                              : wmr_supervisor_check_adaptation(app->beta_norm,
                                                                app->proposed_params.mrac.beta_max);
        }
        if (adapt_fault != 0u) {
            stop_on_fault(app, adapt_fault); /* this tick's duties are 0 (NONFINITE_STATE) */
            emit_reports(app, sink);
            app->control_count++;
            return;
        }
        const wmr_geometry_t g = geometry_of(&app->params);
        app->wheel_targets = wmr_wheels_from_body(app->limited, &g);
        const bool active = moving_mode(app->mode) || app->limited.u != 0.0f ||
                            app->limited.w != 0.0f;
        if (active && !app->wheels_active) {
            wmr_pd_pair_reset(&app->pd);
        }
        app->wheels_active = active;
    }
    emit_reports(app, sink);
    app->control_count++;
}

/* ---- the base tick ---------------------------------------------------------------- */

wmr_duties_t wmr_app_base_tick(wmr_app_t *app, uint64_t time_us, uint32_t enc_left,
                               uint32_t enc_right, const wmr_app_sink_t *sink)
{
    app->time_us = time_us;
    /* 1. odometry */
    if (!app->odometry_primed) {
        app->odometry.counts_left = enc_left;
        app->odometry.counts_right = enc_right;
        app->odometry_primed = true;
        app->measured.u = 0.0f;
        app->measured.w = 0.0f;
    } else {
        const wmr_encoder_config_t enc = encoder_of(&app->params);
        app->measured = wmr_odometry_update(&app->odometry, &enc, enc_left, enc_right,
                                            BASE_PERIOD_S);
    }
    const wmr_geometry_t g = geometry_of(&app->params);
    app->measured_wheels = wmr_wheels_from_body(app->measured, &g);

    /* 2. the supervisor: link loss and the ramp-down's time, in base ticks of the firmware clock */
    const bool moving = moving_mode(app->mode) || app->wheels_active;
    const bool ramping = app->mode == WMR_MODE_IDLE && app->wheels_active;
    const wmr_motion_verdict_t verdict = wmr_supervisor_tick(&app->supervisor, moving, ramping);
    if (verdict == WMR_MOTION_LINK_LOST) {
        if (app->mode != WMR_MODE_ESTOP) {
            app->mode = WMR_MODE_IDLE;
        }
        app->sticky_faults |= (uint32_t)WMR_FAULT_FLAGS_CMD_TIMEOUT;
        stop_wheels_now(app);
    } else if (verdict == WMR_MOTION_RAMP_OVER) {
        stop_wheels_now(app);
    }

    /* 3. control step on base ticks 0, N, 2N, ... */
    if (wmr_app_is_control_tick(app->base_count)) {
        control_step(app, sink);
    }

    /* 4. wheel PD toward the last control step's targets */
    if (app->mode == WMR_MODE_ESTOP || !app->wheels_active) {
        wmr_pd_pair_reset(&app->pd);
        app->duties.left = 0.0f;
        app->duties.right = 0.0f;
    } else {
        const wmr_pd_gains_t gains = pd_gains_of(&app->params);
        app->duties = wmr_pd_pair_step(&app->pd, &gains, app->wheel_targets, app->measured_wheels);
        if (fabsf(app->duties.left) >= 1.0f || fabsf(app->duties.right) >= 1.0f) {
            app->report_faults |= (uint32_t)WMR_FAULT_FLAGS_DUTY_SATURATED;
        }
    }
    app->base_count++;
    return app->duties;
}
