/* wmr framing: header + payload + CRC-32C, COBS-encoded, 0x00-delimited (protocol/README.md).
 * Part of the fixed, hand-written runtime (with wmr_cobs and wmr_crc32c) below the generated
 * codec: it includes only the definition's constants (wmr_defs.h, a leaf) and learns each
 * message's layout from the wmr_frame_protocol_t the generated code provides (wmr_protocol).
 *
 *   raw frame  = version u8 | seq u8 | msg_id u8 | len u8 | payload[len] | crc u32 (LE)
 *   crc        = CRC-32C(version .. payload, then crc_extra of msg_id as 4 LE bytes)
 *   wire frame = 0x00 | COBS(raw frame) | 0x00
 *
 * A signed frame (docs/security.md) carries a WMR_FRAME_TRAILER_SIZE-byte signature trailer
 * between payload and CRC, and the CRC covers it too:
 *
 *   signed raw = version | seq | msg_id | len | payload[len] | trailer[13] | crc u32
 *
 * The decoder recognises it by its length (len + 8 + 13) and hands the trailer over beside the
 * bytes the signature covers (header and payload) without judging it: the link gate
 * (firmware/crypto/wmr_link_auth.h) does. With the CRC over the trailer, line noise in a signed
 * frame is a CRC error, never a bad signature, and two frames glued by a lost delimiter do not
 * pass for a signed one.
 *
 * The leading delimiter ends any stray bytes before the frame (noise, a partial frame), so they
 * cannot glue onto it; receivers ignore the empty chunk two delimiters make. No heap, no globals beyond const tables: all state lives in the caller's wmr_decoder_t. */
#ifndef WMR_FRAME_H
#define WMR_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "wmr_cobs.h"
#include "wmr_defs.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Error returns of the codec functions (negative; lengths are >= 0). */
#define WMR_E_ARG (-1)     /* NULL pointer */
#define WMR_E_BUFFER (-2)  /* caller buffer too small */
#define WMR_E_LENGTH (-3)  /* payload longer than the message */
#define WMR_E_UNKNOWN (-4) /* unknown message id */

#define WMR_HEADER_SIZE 4u
#define WMR_CRC_SIZE 4u
#define WMR_FRAME_RAW_MIN (WMR_HEADER_SIZE + WMR_CRC_SIZE)
#define WMR_FRAME_RAW_MAX (WMR_HEADER_SIZE + WMR_MAX_PAYLOAD + WMR_CRC_SIZE)
/* link_id u8 | timestamp u48 | tag[6] (firmware/crypto/wmr_sign.h), the definition's size; a
 * signed message's payload is at most WMR_MAX_PAYLOAD - WMR_FRAME_TRAILER_SIZE (protogen checks). */
#define WMR_FRAME_TRAILER_SIZE WMR_SIGNATURE_TRAILER_SIZE
/* Whole frame on the wire, both delimiters included: a buffer of this size always suffices. */
#define WMR_FRAME_WIRE_MAX (WMR_COBS_MAX_ENCODED(WMR_FRAME_RAW_MAX) + 2u)

/* What the framing needs to know of a message. */
typedef struct {
    uint8_t size;       /* payload bytes before trimming */
    uint8_t frozen;     /* delivered whatever the frame's protocol version */
    uint32_t crc_extra; /* CRC seed */
} wmr_frame_layout_t;

/* A protocol as the framing sees it: its version byte and the layout of each message id (returns
 * 0 for an unknown id). The generated codec defines one: wmr_protocol. */
typedef struct {
    uint8_t version;
    int (*layout)(uint8_t msg_id, wmr_frame_layout_t *out);
} wmr_frame_protocol_t;

/* A decoded, checked frame. payload points into the decoder and stays valid until the next
 * wmr_decoder_feed_byte on the same decoder. */
typedef struct {
    uint8_t version;
    uint8_t seq;
    uint8_t msg_id;
    uint8_t payload_len;
    const uint8_t *payload;
    const uint8_t *body;    /* header and payload: the bytes a signature covers */
    uint16_t body_len;
    const uint8_t *trailer; /* WMR_FRAME_TRAILER_SIZE bytes after the payload, or NULL */
} wmr_frame_t;

/* Counters; they wrap at 2^32. bytes_dropped counts the non-delimiter bytes of every rejected
 * chunk (a chunk is what lies between two 0x00). */
typedef struct {
    uint32_t frames_ok;      /* signed ones included */
    uint32_t crc_errors;     /* CRC mismatch */
    uint32_t malformed;      /* bad COBS, too long, too short, length byte inconsistent, payload
                                longer than the message */
    uint32_t unknown_msg;    /* message id not in the definition */
    uint32_t version_errors; /* other protocol version (frozen messages excepted) */
    uint32_t bytes_dropped;
} wmr_decoder_stats_t;

typedef struct {
    uint8_t raw[WMR_FRAME_RAW_MAX]; /* COBS-decoded bytes of the current chunk */
    uint16_t raw_len;
    uint8_t block_left;  /* data bytes still expected in the current COBS block */
    uint8_t block_code;  /* code byte of the current block */
    uint8_t in_chunk;    /* a code byte has been seen since the last delimiter */
    uint8_t overflow;    /* the chunk decodes to more than WMR_FRAME_RAW_MAX bytes */
    uint32_t chunk_len;  /* encoded bytes since the last delimiter (saturating) */
    wmr_frame_t frame;
    wmr_decoder_stats_t stats;
    const wmr_frame_protocol_t *protocol;
} wmr_decoder_t;

/* A decoder of protocol's frames (the generated codec's: &wmr_protocol). */
void wmr_decoder_init(wmr_decoder_t *dec, const wmr_frame_protocol_t *protocol);

/* Feed one received byte. Returns the completed frame when byte is the delimiter that ends a
 * valid frame, else NULL. Never reads or writes outside dec. */
const wmr_frame_t *wmr_decoder_feed_byte(wmr_decoder_t *dec, uint8_t byte);

/* Write a wire frame (delimiter, COBS, delimiter) with every header field and the CRC seed
 * given; wmr_frame_encode of the generated codec fills them in for a message id. Returns the
 * number of bytes or WMR_E_LENGTH, WMR_E_BUFFER, WMR_E_ARG. The frame is built in out itself
 * (COBS in place), so payload must not lie in out. */
int wmr_frame_encode_raw(uint8_t version, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                         size_t len, uint32_t crc_extra, uint8_t *out, size_t cap);

/* CRC of a raw frame body (header + payload) with crc_extra appended. */
uint32_t wmr_frame_crc(const uint8_t *body, size_t body_len, uint32_t crc_extra);

#ifdef __cplusplus
}
#endif
#endif /* WMR_FRAME_H */
