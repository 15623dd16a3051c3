#include "link_gate.h"

/* the verifier's trailer is the one the definition gives the framing */
typedef char wmr_trailer_size_matches_[(WMR_SIG_TRAILER_SIZE == WMR_FRAME_TRAILER_SIZE) ? 1 : -1];

static wmr_error_code_t drop_code(wmr_auth_result_t r)
{
    return r == WMR_AUTH_DROP_UNSIGNED ? WMR_ERROR_CODE_SIGNATURE_REQUIRED
                                       : WMR_ERROR_CODE_BAD_SIGNATURE;
}

static wmr_key_state_t key_state(const wmr_link_gate_t *g)
{
    if (!g->auth.key_set) {
        return WMR_KEY_STATE_NONE;
    }
    return g->auth.locked ? WMR_KEY_STATE_LOCKED : WMR_KEY_STATE_SET;
}

void wmr_link_gate_init(wmr_link_gate_t *g, const wmr_key_block_t *stored, bool fresh_epoch)
{
    g->key = *stored;
    g->unsigned_stops = 0u;
    wmr_link_auth_init(&g->auth, &g->key, fresh_epoch);
}

/* The gate's verdict on a frame. An unsigned frame that the definition lets through unsigned
 * (wmr_msg_unsigned_ok: ESTOP ENGAGE, which can only stop) is judged as a query; one acted on
 * while a key is set is counted. A frame with a trailer is always verified. */
static wmr_auth_result_t judge(wmr_link_gate_t *g, const wmr_frame_t *f, wmr_app_t *app)
{
    const wmr_msg_info_t *info = wmr_msg_info(f->msg_id);
    const bool signed_msg = info != NULL && info->must_sign != 0u;
    const bool unsigned_ok = signed_msg && f->trailer == NULL &&
                             wmr_msg_unsigned_ok(f->msg_id, f->payload, f->payload_len);
    const wmr_auth_result_t r = wmr_link_auth_check(&g->auth, signed_msg && !unsigned_ok, f->body,
                                                    f->body_len, f->trailer);
    if (r == WMR_AUTH_PASS && unsigned_ok && g->auth.key_set &&
        g->unsigned_stops != UINT32_MAX) {
        g->unsigned_stops++;
    }
    if (app != NULL) {
        app->link_rejected_total = wmr_link_auth_dropped(&g->auth);
    }
    return r;
}

/* LINK_STATUS, on the port that asked (the provisioning tool checks that it is the debug port).
 * Its own function, so its two messages are not on the stack of the app's frame handling. */
__attribute__((noinline)) static void send_link_status(const wmr_link_gate_t *g,
                                                       const wmr_frame_t *f,
                                                       const wmr_app_sink_t *sink,
                                                       wmr_status_port_t port)
{
    wmr_link_status_t st;
    if (!wmr_link_status_request(f, sink, &st)) {
        return;
    }
    st.key_state = (uint8_t)key_state(g);
    st.epoch = g->key.epoch;
    st.last_counter = g->auth.key_set ? wmr_sig_last_counter(&g->auth.verifier, st.link_id) : 0u;
    st.rejected = wmr_link_auth_dropped(&g->auth);
    st.unsigned_stops = g->unsigned_stops;
    st.port = (uint8_t)port;
    wmr_link_status_send(sink, &st);
}

void wmr_link_gate_link_frame(wmr_link_gate_t *g, wmr_app_t *app, const wmr_frame_t *f,
                              uint32_t now_ms, const wmr_app_sink_t *sink)
{
    const wmr_auth_result_t r = judge(g, f, app);
    if (r != WMR_AUTH_PASS) {
        const wmr_msg_info_t *info = wmr_msg_info(f->msg_id);
        const bool host_frame =
            info != NULL && info->direction == (uint8_t)WMR_DIRECTION_HOST_TO_FW;
        if (host_frame && wmr_link_auth_notice(&g->auth, now_ms)) {
            wmr_app_reply(sink, f->msg_id, f->seq, drop_code(r), (uint8_t)r);
        }
        return;
    }
    if (f->msg_id == WMR_MSG_LINK_STATUS_REQUEST) {
        send_link_status(g, f, sink, WMR_STATUS_PORT_LINK);
        return;
    }
    /* with a key set only a verified frame shows the real host is there */
    wmr_app_handle_host_frame(app, f->msg_id, f->seq, f->payload, f->payload_len,
                              !g->auth.key_set || f->trailer != NULL, sink);
}

bool wmr_link_gate_debug_frame(wmr_link_gate_t *g, const wmr_app_t *app, const wmr_frame_t *f,
                               const wmr_app_sink_t *sink)
{
    const wmr_msg_info_t *info = wmr_msg_info(f->msg_id);
    if (!wmr_msg_taken_on(info, WMR_PORT_HIL)) {
        return false; /* not for the debug port (app_main has taken its HIL_SENSOR) */
    }
    const wmr_auth_result_t r = judge(g, f, NULL);
    if (r != WMR_AUTH_PASS) {
        /* a wired port: always answered */
        wmr_app_reply(sink, f->msg_id, f->seq, drop_code(r), (uint8_t)r);
        return false;
    }
    if (f->msg_id == WMR_MSG_LINK_STATUS_REQUEST) {
        send_link_status(g, f, sink, WMR_STATUS_PORT_DEBUG);
        return false;
    }
    wmr_key_set_t q;
    uint8_t bad_field = 0u;
    if (wmr_decode_key_set(f->payload, f->payload_len, &q) != 0 ||
        wmr_validate_key_set(&q, &bad_field) != WMR_ERROR_CODE_OK) {
        wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_BAD_MESSAGE, bad_field);
        return false;
    }
    /* the definition's at_rest: KEY_SET is acted on only with the robot at rest */
    const bool at_rest = !info->at_rest || ((app->mode == WMR_MODE_IDLE || app->mode == WMR_MODE_ESTOP) &&
                                            !app->wheels_active);
    const bool set = q.action == (uint8_t)WMR_KEY_ACTION_SET;
    wmr_key_block_t next = g->key;
    switch (wmr_link_auth_provision(&g->auth, &next, set ? q.key : NULL, at_rest,
                                    f->trailer != NULL)) {
    case WMR_PROVISION_DONE:
        g->key = next; /* ACKed by wmr_link_gate_key_stored, once the caller has stored it */
        return true;
    case WMR_PROVISION_MOVING:
        wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_BAD_STATE, 0u);
        return false;
    case WMR_PROVISION_UNSIGNED:
        wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_SIGNATURE_REQUIRED, 0u);
        return false;
    case WMR_PROVISION_WEAK_KEY:
    default:
        wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_BAD_RANGE, 1u);
        return false;
    }
}

void wmr_link_gate_key_stored(const wmr_frame_t *f, const wmr_app_sink_t *sink)
{
    wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_OK, 0u);
}
