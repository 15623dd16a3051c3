/* Random frames for the error-injection tools: a random message, a payload of random length up
 * to the message's size whose bytes are zero a quarter of the time (so COBS has work to do). */
#ifndef WMR_TEST_FRAME_GEN_H
#define WMR_TEST_FRAME_GEN_H

#include "rng.h"
#include "wmr_proto.h"

static inline const wmr_msg_info_t *random_frame(rng_t *r, uint8_t *payload, size_t *len,
                                                 uint8_t *seq)
{
    const wmr_msg_info_t *info = NULL;
    size_t i;
    while (info == NULL) {
        info = wmr_msg_info((uint8_t)rng_below(r, 256));
    }
    *len = info->size == 0u ? 0u : (size_t)rng_below(r, (uint32_t)info->size + 1u);
    for (i = 0; i < *len; ++i) {
        uint32_t x = rng_below(r, 1024);
        payload[i] = x < 256u ? 0u : (uint8_t)(x & 0xFFu);
    }
    *seq = (uint8_t)rng_below(r, 256);
    return info;
}

#endif
