/* libFuzzer target for the wmr decoder: arbitrary bytes must never crash, overrun (ASan) or hit
 * undefined behaviour (UBSan), and every frame the decoder accepts must decode to a message
 * whose re-encoding gives back the same (trimmed) payload and frame. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wmr_proto.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    wmr_decoder_t dec;
    size_t i;
    wmr_decoder_init(&dec, &wmr_protocol);
    for (i = 0; i < size; ++i) {
        const wmr_frame_t *f = wmr_decoder_feed_byte(&dec, data[i]);
        wmr_msg_t msg;
        uint8_t payload[WMR_MAX_PAYLOAD];
        int len;
        size_t trimmed;
        if (f == NULL) {
            continue;
        }
        if (f->payload_len > WMR_MAX_PAYLOAD || wmr_msg_decode(f->msg_id, f->payload, f->payload_len, &msg) != 0) {
            abort();
        }
        (void)wmr_msg_validate(&msg, NULL);
        len = wmr_msg_encode(&msg, payload, sizeof payload);
        trimmed = f->payload_len;
        while (trimmed > 0u && f->payload[trimmed - 1u] == 0u) {
            --trimmed;
        }
        if (len < 0 || (size_t)len != trimmed || memcmp(payload, f->payload, trimmed) != 0) {
            abort();
        }
    }
    /* the batch COBS decoder on the same bytes: a round trip through encode is stable */
    {
        uint8_t dec1[512], enc[600], dec2[512];
        size_t n = size < 400u ? size : 400u;
        int d1 = wmr_cobs_decode(data, n, dec1, sizeof dec1);
        if (d1 >= 0) {
            int e = wmr_cobs_encode(dec1, (size_t)d1, enc, sizeof enc);
            int d2 = e < 0 ? -1 : wmr_cobs_decode(enc, (size_t)e, dec2, sizeof dec2);
            if (d2 != d1 || memcmp(dec1, dec2, (size_t)d1) != 0) {
                abort();
            }
        }
    }
    return 0;
}
