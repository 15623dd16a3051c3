/* What the robot acts on once a link key is set (docs/security.md): the gate between the frame
 * decoder and the application. Pure C over caller state; which messages must be signed comes
 * from the protocol definition, so the caller passes it per frame.
 *
 * With no key: every unsigned frame passes, as before signing existed; a signed frame is
 * dropped (the robot cannot check it, and a host that has a key learns from the robot's status
 * that the link is unsigned). With a key: a message that must be signed passes only with a
 * trailer the verifier accepts; one that need not be (queries, version) passes unsigned or
 * verified. A dropped frame is counted by reason and never reaches the application, so it
 * neither acts nor restarts the link timer; the caller may answer at most one of them per
 * WMR_AUTH_NOTICE_MS (wmr_link_auth_notice) so that a misconfigured host hears why, while a
 * forger's stream cannot make the robot flood the link. */
#ifndef WMR_LINK_AUTH_H
#define WMR_LINK_AUTH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wmr_key_block.h"
#include "wmr_sign.h"

#define WMR_AUTH_NOTICE_MS 1000u

typedef enum {
    WMR_AUTH_PASS = 0,
    WMR_AUTH_DROP_UNSIGNED, /* a key is set and this message must be signed */
    WMR_AUTH_DROP_BAD,      /* bad tag, or a signed frame while no key is set */
    WMR_AUTH_DROP_REPLAY,   /* old epoch or old counter */
    WMR_AUTH_DROP_LOCKED    /* the key's epochs are used up: nothing signed is accepted */
} wmr_auth_result_t;

typedef struct {
    uint32_t unsigned_frames;
    uint32_t bad_frames;
    uint32_t replayed_frames;
    uint32_t locked_frames;
    uint32_t dropped; /* all four together (each saturates on its own) */
} wmr_auth_counts_t;

typedef struct {
    bool key_set;
    bool locked; /* key set but this boot got no fresh epoch */
    wmr_sig_verifier_t verifier;
    wmr_auth_counts_t counts;
    bool notice_armed; /* no notice sent yet, or the last one is WMR_AUTH_NOTICE_MS old */
    uint32_t last_notice_ms;
} wmr_link_auth_t;

/* From the stored key block after this boot's wmr_key_block_next_boot: fresh_epoch is what that
 * returned (false with a key set means the epochs are used up). */
void wmr_link_auth_init(wmr_link_auth_t *a, const wmr_key_block_t *kb, bool fresh_epoch);

/* Judge one decoded frame: raw[0..raw_len) is what its signature covers (header and payload,
 * wmr_frame_t.body) and trailer its WMR_SIG_TRAILER_SIZE signature bytes, or NULL for an unsigned
 * frame. */
wmr_auth_result_t wmr_link_auth_check(wmr_link_auth_t *a, bool must_be_signed, const uint8_t *raw,
                                      size_t raw_len, const uint8_t *trailer);

/* Whether a drop at now_ms may be answered (at most one per WMR_AUTH_NOTICE_MS); true consumes
 * the allowance. */
bool wmr_link_auth_notice(wmr_link_auth_t *a, uint32_t now_ms);

typedef enum {
    WMR_PROVISION_DONE = 0,
    WMR_PROVISION_MOVING,   /* the robot is not at rest */
    WMR_PROVISION_UNSIGNED, /* a key is set: a new one must come signed with it */
    WMR_PROVISION_WEAK_KEY  /* all zero bytes: a mistake, never a key */
} wmr_provision_result_t;

/* Set (new_key) or clear (NULL) the link key on a provisioning request: only at rest, and, when
 * a key is set, only when the request itself was a verified signed frame (signed_ok: its
 * wmr_link_auth_check passed with a trailer). The first key may come unsigned. On
 * WMR_PROVISION_DONE *kb holds the new key at epoch 0 (this boot; the next boot steps it) and
 * the gate uses it from the next frame on; the caller stores *kb. */
wmr_provision_result_t wmr_link_auth_provision(wmr_link_auth_t *a, wmr_key_block_t *kb,
                                               const uint8_t *new_key, bool at_rest,
                                               bool signed_ok);

/* All drops so far (saturating), for the robot's status. */
uint32_t wmr_link_auth_dropped(const wmr_link_auth_t *a);

#endif
