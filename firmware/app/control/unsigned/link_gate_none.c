/* The link gate of a build without the signed link (SIGNED_LINK=0, config.mk; docs/firmware.md,
 * "Flash"): no MAC, no verifier, no key. Every unsigned frame from the link port goes to the app
 * as it would on a robot with no key set; a signed frame is dropped and counted (this build cannot
 * check it), LINK_STATUS says there is no key (on either port), and KEY_SET is refused (UNSUPPORTED).
 * The same API as link_gate.c (link_gate.h), so app_main is the same in both builds; the stored
 * key block is kept as it was read, so the parameter record keeps it for a signed build. */
#include <string.h>

#include "../link_gate.h"

void wmr_link_gate_init(wmr_link_gate_t *g, const wmr_key_block_t *stored, bool fresh_epoch)
{
    (void)fresh_epoch;
    memset(g, 0, sizeof *g);
    g->key = *stored;
}

/* LINK_STATUS (either port): no key, no counter; the drops of signed frames */
static void send_no_key(const wmr_app_t *app, const wmr_frame_t *f, const wmr_app_sink_t *sink)
{
    wmr_link_status_t st;
    if (!wmr_link_status_request(f, sink, &st)) {
        return;
    }
    st.key_state = (uint8_t)WMR_KEY_STATE_NONE;
    st.rejected = app != NULL ? app->link_rejected_total : 0u;
    wmr_link_status_send(sink, &st);
}

void wmr_link_gate_link_frame(wmr_link_gate_t *g, wmr_app_t *app, const wmr_frame_t *f,
                              uint32_t now_ms, const wmr_app_sink_t *sink)
{
    (void)g;
    (void)now_ms;
    if (f->trailer != NULL) { /* signed: not for this build; dropped, counted, never acted on */
        app->link_rejected_total++;
        return;
    }
    if (f->msg_id == WMR_MSG_LINK_STATUS_REQUEST) {
        send_no_key(app, f, sink);
        return;
    }
    wmr_app_handle_host_frame(app, f->msg_id, f->seq, f->payload, f->payload_len, true, sink);
}

bool wmr_link_gate_debug_frame(wmr_link_gate_t *g, const wmr_app_t *app, const wmr_frame_t *f,
                               const wmr_app_sink_t *sink)
{
    (void)g;
    if (f->msg_id == WMR_MSG_LINK_STATUS_REQUEST) {
        send_no_key(app, f, sink);
    } else if (f->msg_id == WMR_MSG_KEY_SET) {
        wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_UNSUPPORTED, 0u);
    }
    return false; /* the key never changes here */
}

/* never called: the key never changes (app_main calls it after a KEY_SET that did) */
void wmr_link_gate_key_stored(const wmr_frame_t *f, const wmr_app_sink_t *sink)
{
    (void)f;
    (void)sink;
}
