#include "wmr_frame.h"

#include <stdbool.h>
#include <string.h>

#include "wmr_bytes.h"
#include "wmr_crc32c.h"

uint32_t wmr_frame_crc(const uint8_t *body, size_t body_len, uint32_t crc_extra)
{
    uint8_t extra[4];
    uint32_t reg = wmr_crc32c_update(WMR_CRC32C_INIT, body, body_len);
    wmr_put_u32(extra, crc_extra);
    reg = wmr_crc32c_update(reg, extra, sizeof extra);
    return wmr_crc32c_final(reg);
}

int wmr_frame_encode_raw(uint8_t version, uint8_t msg_id, uint8_t seq, const uint8_t *payload,
                         size_t len, uint32_t crc_extra, uint8_t *out, size_t cap)
{
    uint8_t *raw; /* the raw frame is built where COBS leaves it: one place past its code byte */
    size_t body_len;

    if ((payload == NULL && len > 0u) || out == NULL) {
        return WMR_E_ARG;
    }
    if (len > WMR_MAX_PAYLOAD) {
        return WMR_E_LENGTH;
    }
    body_len = WMR_HEADER_SIZE + len;
    /* delimiter, code byte, raw frame, delimiter */
    if (cap < body_len + WMR_CRC_SIZE + 3u) {
        return WMR_E_BUFFER;
    }
    raw = &out[2];
    if (len > 0u) {
        memcpy(&raw[WMR_HEADER_SIZE], payload, len);
    }
    raw[0] = version;
    raw[1] = seq;
    raw[2] = msg_id;
    raw[3] = (uint8_t)len;
    wmr_put_u32(&raw[body_len], wmr_frame_crc(raw, body_len, crc_extra));
    /* A delimiter before the frame too: whatever stray bytes came before it on the line end
     * there, as a chunk of their own, instead of gluing onto this frame and killing it. */
    out[0] = 0u;
    (void)wmr_cobs_encode_in_place(&out[1], body_len + WMR_CRC_SIZE);
    out[body_len + WMR_CRC_SIZE + 2u] = 0u;
    return (int)(body_len + WMR_CRC_SIZE + 3u);
}
#if WMR_FRAME_RAW_MAX > WMR_COBS_IN_PLACE_MAX
#error "a raw frame longer than WMR_COBS_IN_PLACE_MAX needs the general COBS encoder"
#endif

static void wmr_chunk_reset_(wmr_decoder_t *dec)
{
    dec->raw_len = 0;
    dec->block_left = 0;
    dec->block_code = 0;
    dec->in_chunk = 0;
    dec->overflow = 0;
    dec->chunk_len = 0;
}

void wmr_decoder_init(wmr_decoder_t *dec, const wmr_frame_protocol_t *protocol)
{
    if (dec == NULL) {
        return;
    }
    memset(dec, 0, sizeof *dec);
    dec->protocol = protocol;
    wmr_chunk_reset_(dec);
}

static void wmr_append_(wmr_decoder_t *dec, uint8_t byte)
{
    if (dec->raw_len >= WMR_FRAME_RAW_MAX) {
        dec->overflow = 1;
        return;
    }
    dec->raw[dec->raw_len++] = byte;
}

/* Checks a complete COBS-decoded chunk; returns the frame or NULL after counting the error. */
static const wmr_frame_t *wmr_check_chunk_(wmr_decoder_t *dec)
{
    wmr_frame_layout_t layout;
    size_t n = dec->raw_len;
    size_t body_len;
    uint8_t version;
    uint8_t payload_len;

    if (dec->overflow || dec->block_left != 0u || n < WMR_FRAME_RAW_MIN) {
        dec->stats.malformed++;
        return NULL;
    }
    payload_len = dec->raw[3];
    body_len = WMR_HEADER_SIZE + (size_t)payload_len;
    const bool has_trailer = body_len + WMR_FRAME_TRAILER_SIZE + WMR_CRC_SIZE == n;
    if (body_len + WMR_CRC_SIZE != n && !has_trailer) {
        dec->stats.malformed++;
        return NULL;
    }
    if (dec->protocol == NULL || !dec->protocol->layout(dec->raw[2], &layout)) {
        dec->stats.unknown_msg++;
        return NULL;
    }
    if (wmr_frame_crc(dec->raw, n - WMR_CRC_SIZE, layout.crc_extra) !=
        wmr_get_u32(&dec->raw[n - WMR_CRC_SIZE])) {
        dec->stats.crc_errors++;
        return NULL;
    }
    version = dec->raw[0];
    if (version != dec->protocol->version && !layout.frozen) {
        dec->stats.version_errors++;
        return NULL;
    }
    if (payload_len > layout.size) {
        dec->stats.malformed++;
        return NULL;
    }
    dec->frame.version = version;
    dec->frame.seq = dec->raw[1];
    dec->frame.msg_id = dec->raw[2];
    dec->frame.payload_len = payload_len;
    dec->frame.payload = &dec->raw[WMR_HEADER_SIZE];
    dec->frame.body = dec->raw;
    dec->frame.body_len = (uint16_t)body_len;
    dec->frame.trailer = has_trailer ? &dec->raw[body_len] : NULL;
    dec->stats.frames_ok++;
    return &dec->frame;
}

const wmr_frame_t *wmr_decoder_feed_byte(wmr_decoder_t *dec, uint8_t byte)
{
    const wmr_frame_t *frame;
    uint32_t chunk_len;

    if (dec == NULL) {
        return NULL;
    }
    if (byte != 0u) {
        if (dec->chunk_len < UINT32_MAX) {
            dec->chunk_len++;
        }
        if (dec->overflow) {
            return NULL; /* skip to the next delimiter */
        }
        if (dec->block_left == 0u) {
            /* a code byte: the block before it, unless a full 254-byte one, ended in a zero */
            if (dec->in_chunk && dec->block_code != 0xFFu) {
                wmr_append_(dec, 0u);
            }
            dec->block_code = byte;
            dec->block_left = (uint8_t)(byte - 1u);
            dec->in_chunk = 1;
        } else {
            wmr_append_(dec, byte);
            dec->block_left--;
        }
        return NULL;
    }
    /* delimiter */
    if (dec->chunk_len == 0u) {
        return NULL; /* idle delimiter between frames */
    }
    chunk_len = dec->chunk_len;
    frame = wmr_check_chunk_(dec);
    if (frame == NULL) {
        dec->stats.bytes_dropped += chunk_len;
    }
    /* the frame's bytes stay in raw until the next byte arrives */
    wmr_chunk_reset_(dec);
    return frame;
}
