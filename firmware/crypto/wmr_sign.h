/* Signed frames: authentication and freshness of the commands on the link (docs/security.md).
 *
 * A signed frame carries a 13-byte trailer between its payload and its CRC (firmware/proto/
 * wmr_frame.h; the CRC covers the trailer, so noise is a CRC error, never a bad signature), as
 * MAVLink 2 signs its frames:
 *
 *   link_id u8 | timestamp u48 LE | tag[6]
 *   tag = BLAKE2s(key = the 32-byte link key, digest 6 bytes, personal "wmr-sig1",
 *                 header and payload || link_id || timestamp)
 *
 * Below, "frame" is what the tag covers: the header and payload (version .. payload).
 *
 * timestamp = epoch << 32 | counter: epoch is the robot's boot counter (16 bits, persisted in the
 * key block and stepped at every boot with a key), counter the host's frame counter on that link,
 * starting at 1. The verifier accepts a frame only when the tag is right, the epoch is this boot's
 * and the counter is above the last one accepted on that link id (strictly: a serial link never
 * reorders). So a frame recorded in an earlier boot carries an old epoch and one recorded in this
 * boot an old counter: neither is ever accepted again.
 *
 * The tag is checked first, in constant time, and only a verified frame takes one of the
 * WMR_SIG_LINKS link slots, so forgeries can neither fill the slots nor move a counter. */
#ifndef WMR_SIGN_H
#define WMR_SIGN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wmr_blake2s.h"

#define WMR_SIG_KEY_SIZE 32u
#define WMR_SIG_TAG_SIZE 6u
#define WMR_SIG_TIMESTAMP_SIZE 6u
#define WMR_SIG_TRAILER_SIZE (1u + WMR_SIG_TIMESTAMP_SIZE + WMR_SIG_TAG_SIZE) /* 13 */
#define WMR_SIG_LINKS 4u
#define WMR_SIG_TIMESTAMP_MAX 0xFFFFFFFFFFFFull

/* A key ready to sign or verify: the BLAKE2s state after its key block, copied per frame. */
typedef struct {
    wmr_blake2s_t keyed;
} wmr_sig_key_t;

typedef enum {
    WMR_SIG_ACCEPTED = 0,
    WMR_SIG_BAD_TAG,     /* wrong key, or any byte of frame or trailer changed */
    WMR_SIG_OLD_EPOCH,   /* signed in another boot of the robot (a replay across a reboot) */
    WMR_SIG_REPLAYED,    /* counter not above the last accepted on its link (a replay) */
    WMR_SIG_NO_LINK_SLOT /* valid, but WMR_SIG_LINKS other link ids are in use this boot */
} wmr_sig_verdict_t;

typedef struct {
    uint8_t link_id;
    bool used;
    uint32_t last_counter;
} wmr_sig_link_t;

typedef struct {
    uint32_t accepted;
    uint32_t bad_tag;
    uint32_t old_epoch;
    uint32_t replayed;
    uint32_t no_link_slot;
} wmr_sig_stats_t;

typedef struct {
    wmr_sig_key_t key;
    uint16_t epoch;
    wmr_sig_link_t links[WMR_SIG_LINKS];
    wmr_sig_stats_t stats;
} wmr_sig_verifier_t;

void wmr_sig_key_init(wmr_sig_key_t *k, const uint8_t key[WMR_SIG_KEY_SIZE]);

uint64_t wmr_sig_timestamp(uint16_t epoch, uint32_t counter);

/* The 6-byte tag of raw frame[0..frame_len) sent on link_id with timestamp (48 bits). */
void wmr_sig_tag(const wmr_sig_key_t *k, const uint8_t *frame, size_t frame_len, uint8_t link_id,
                 uint64_t timestamp, uint8_t tag[WMR_SIG_TAG_SIZE]);

/* Append the trailer to the raw frame in buf[0..frame_len) (buf holds cap bytes); returns the
 * signed length, or 0 when it does not fit or the timestamp is over 48 bits. */
size_t wmr_sig_sign(const wmr_sig_key_t *k, uint8_t *buf, size_t frame_len, size_t cap,
                    uint8_t link_id, uint64_t timestamp);

/* A verifier with no link seen yet, for this boot's epoch. */
void wmr_sig_verifier_init(wmr_sig_verifier_t *v, const uint8_t key[WMR_SIG_KEY_SIZE],
                           uint16_t epoch);

/* Check raw frame[0..frame_len) and its trailer[WMR_SIG_TRAILER_SIZE]; counts the verdict in
 * v->stats and, when accepted, moves that link's counter. */
wmr_sig_verdict_t wmr_sig_verify(wmr_sig_verifier_t *v, const uint8_t *frame, size_t frame_len,
                                 const uint8_t trailer[WMR_SIG_TRAILER_SIZE]);

/* The last counter accepted on link_id this boot (0: none), for a host resuming a link. */
uint32_t wmr_sig_last_counter(const wmr_sig_verifier_t *v, uint8_t link_id);

#endif
