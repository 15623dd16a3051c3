/* How the control application uses the signed link (docs/security.md): every frame from the link
 * port goes through the gate (crypto/wmr_link_auth.h) before the app sees it, the robot answers
 * LINK_STATUS_REQUEST from the gate's state on either port (saying which), and the key is
 * provisioned only through the debug port (USART2; the emulator's port on an emulated robot)
 * with KEY_SET. The definition lets an unsigned ESTOP ENGAGE through (wmr_msg_unsigned_ok): it can
 * only stop the wheels, so a host without the key can stop the robot; RELEASE and every command
 * that moves it stay signed-only, and the unsigned stops are counted (LINK_STATUS).
 *
 * A dropped frame never reaches the app (so it never acts and never restarts the link timer); with
 * a key set only a verified signed frame restarts it, so a forger's unsigned queries cannot keep
 * a robot driving after its host went away. At most one drop per WMR_AUTH_NOTICE_MS is answered
 * with a NACK (SIGNATURE_REQUIRED or BAD_SIGNATURE, detail: the wmr_auth_result_t), and the
 * drops are counted into app->link_rejected_total for TELEMETRY. */
#ifndef WMR_LINK_GATE_H
#define WMR_LINK_GATE_H

#include <stdbool.h>
#include <stdint.h>

#include "wmr_app.h"
#include "wmr_frame.h"
#include "wmr_key_block.h"
#include "wmr_link_auth.h"

typedef struct {
    wmr_key_block_t key; /* as stored; its epoch is this boot's */
    wmr_link_auth_t auth;
    uint32_t unsigned_stops; /* unsigned ESTOP ENGAGEs acted on while a key is set (saturating) */
} wmr_link_gate_t;

/* From the stored key block after this boot's wmr_key_block_next_boot (fresh_epoch: what it
 * returned). */
void wmr_link_gate_init(wmr_link_gate_t *g, const wmr_key_block_t *stored, bool fresh_epoch);

/* One frame from the link port: judged, then handed to the app (or answered here). */
void wmr_link_gate_link_frame(wmr_link_gate_t *g, wmr_app_t *app, const wmr_frame_t *f,
                              uint32_t now_ms, const wmr_app_sink_t *sink);

/* One frame from the debug port other than HIL_SENSOR: LINK_STATUS_REQUEST and KEY_SET (only at
 * rest: the app's mode IDLE or ESTOP with the wheels stopped). Returns true when the key
 * changed: the caller stores g->key with the parameters, then calls wmr_link_gate_key_stored,
 * which ACKs the KEY_SET (its ACK says "stored": a host may cut the power after it). Every other
 * outcome is answered here. */
bool wmr_link_gate_debug_frame(wmr_link_gate_t *g, const wmr_app_t *app, const wmr_frame_t *f,
                               const wmr_app_sink_t *sink);

/* ACK the KEY_SET f once the new key is stored. */
void wmr_link_gate_key_stored(const wmr_frame_t *f, const wmr_app_sink_t *sink);

/* Both gates' LINK_STATUS answer (link_status.c): the status of the link the LINK_STATUS_REQUEST
 * f asks about, cleared but for its link id (false once a malformed request is NACKed); then the
 * status they fill, sent. */
bool wmr_link_status_request(const wmr_frame_t *f, const wmr_app_sink_t *sink, wmr_link_status_t *status);
void wmr_link_status_send(const wmr_app_sink_t *sink, const wmr_link_status_t *status);

#endif
