/* wmr framing: header + payload + CRC-32C, COBS-encoded, 0x00-delimited (protocol/README.md).
 *
 *   raw frame  = version u8 | seq u8 | msg_id u8 | len u8 | payload[len] | crc u32 (LE)
 *   crc        = CRC-32C(version .. payload, then crc_extra of msg_id as 4 LE bytes)
 *   wire frame = 0x00 | COBS(raw frame) | 0x00
 *
 * The leading delimiter ends any stray bytes before the frame (noise, a partial frame), so they
 * cannot glue onto it; receivers ignore the empty chunk two delimiters make. No heap, no globals beyond const tables: all state lives in the caller's wmr_decoder_t. */
#ifndef WMR_FRAME_H
#define WMR_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "wmr_cobs.h"
#include "wmr_messages.h"

#ifdef __cplusplus
extern "C" {
#endif

#define WMR_HEADER_SIZE 4u
#define WMR_CRC_SIZE 4u
#define WMR_FRAME_RAW_MIN (WMR_HEADER_SIZE + WMR_CRC_SIZE)
#define WMR_FRAME_RAW_MAX (WMR_HEADER_SIZE + WMR_MAX_PAYLOAD + WMR_CRC_SIZE)
/* Whole frame on the wire, both delimiters included: a buffer of this size always suffices. */
#define WMR_FRAME_WIRE_MAX (WMR_COBS_MAX_ENCODED(WMR_FRAME_RAW_MAX) + 2u)

/* A decoded, checked frame. payload points into the decoder and stays valid until the next
 * wmr_decoder_feed_byte on the same decoder. */
typedef struct {
    uint8_t version;
    uint8_t seq;
    uint8_t msg_id;
    uint8_t payload_len;
    const uint8_t *payload;
} wmr_frame_t;

/* Counters; they wrap at 2^32. bytes_dropped counts the non-delimiter bytes of every rejected
 * chunk (a chunk is what lies between two 0x00). */
typedef struct {
    uint32_t frames_ok;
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
} wmr_decoder_t;

void wmr_decoder_init(wmr_decoder_t *dec);

/* Feed one received byte. Returns the completed frame when byte is the delimiter that ends a
 * valid frame, else NULL. Never reads or writes outside dec. */
const wmr_frame_t *wmr_decoder_feed_byte(wmr_decoder_t *dec, uint8_t byte);

/* Write a wire frame (delimiter, COBS, delimiter) for payload into out (cap bytes) with this protocol's
 * version; returns the number of bytes or WMR_E_UNKNOWN (msg_id), WMR_E_LENGTH (len larger than
 * the message), WMR_E_BUFFER, WMR_E_ARG. */
int wmr_frame_encode(uint8_t msg_id, uint8_t seq, const uint8_t *payload, size_t len,
                     uint8_t *out, size_t cap);

/* The same with every header field and the CRC seed given (tests and tools). */
int wmr_frame_encode_raw(uint8_t version, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                         size_t len, uint32_t crc_extra, uint8_t *out, size_t cap);

/* CRC of a raw frame body (header + payload) with crc_extra appended. */
uint32_t wmr_frame_crc(const uint8_t *body, size_t body_len, uint32_t crc_extra);

#ifdef __cplusplus
}
#endif
#endif /* WMR_FRAME_H */
