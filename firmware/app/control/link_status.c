/* The LINK_STATUS answer both link gates give (link_gate.c and, SIGNED_LINK=0,
 * unsigned/link_gate_none.c): the request's decoding and the reply's framing, written once. */
#include <string.h>

#include "link_gate.h"

bool wmr_link_status_request(const wmr_frame_t *f, const wmr_app_sink_t *sink, wmr_link_status_t *status)
{
    wmr_link_status_request_t q;
    if (wmr_decode_link_status_request(f->payload, f->payload_len, &q) != 0) {
        wmr_app_reply(sink, f->msg_id, f->seq, WMR_ERROR_CODE_BAD_MESSAGE, 0u);
        return false;
    }
    memset(status, 0, sizeof *status);
    status->link_id = q.link_id;
    return true;
}

void wmr_link_status_send(const wmr_app_sink_t *sink, const wmr_link_status_t *status)
{
    wmr_msg_t m; /* only the member sent is set: the union is REF_POSES-sized */
    m.msg_id = WMR_MSG_LINK_STATUS;
    m.u.link_status = *status;
    wmr_app_send(sink, &m);
}
