#include "wmr_cobs.h"

#include <string.h>

#include "wmr_bytes.h"

#if defined(__ARM_FEATURE_SIMD32) && defined(__GNUC__)
/* Bit 7 of each byte of the result is set where that byte of w is 0x00, nowhere else (as the
 * portable form below): UADD8 of 0xFF to every byte sets its GE flag exactly when the byte is
 * not zero (it carries), SEL takes 0x00 from the first operand for those bytes and 0x80 from the
 * second for the others: two instructions where the portable form takes five. */
static inline uint32_t wmr_zero_bytes_(uint32_t w)
{
    uint32_t sum;
    uint32_t mask;
    __asm__("uadd8 %0, %2, %3\n\t"
            "sel %1, %4, %5"
            : "=&r"(sum), "=r"(mask)
            : "r"(w), "r"(0xFFFFFFFFu), "r"(0u), "r"(0x80808080u)
            : "cc");
    (void)sum;
    return mask;
}
#else
/* Bit 7 of each byte of the result is set where that byte of w is 0x00, nowhere else: exact for
 * every byte, unlike (w - 0x01010101) & ~w, whose borrow can mark a 0x01 above a zero. */
static inline uint32_t wmr_zero_bytes_(uint32_t w)
{
    const uint32_t t = ((w & 0x7F7F7F7Fu) + 0x7F7F7F7Fu) | w;
    return ~(t | 0x7F7F7F7Fu);
}
#endif

/* Position (0-3, from the lowest address) of the lowest zero byte a wmr_zero_bytes_ mask marks. */
static inline unsigned wmr_first_marked_(uint32_t mask)
{
#if defined(__GNUC__)
    return (unsigned)__builtin_ctz(mask) >> 3;
#else
    unsigned k = 0;
    while ((mask & 0x80u) == 0u) {
        mask >>= 8;
        ++k;
    }
    return k;
#endif
}

int wmr_cobs_encode_in_place(uint8_t *buf, size_t len)
{
    size_t last = 0; /* the open block's code byte */
    size_t i = 1;

    if (buf == NULL || len > WMR_COBS_IN_PLACE_MAX) {
        return WMR_COBS_E_BUFFER;
    }
    /* Every block is shorter than 255 bytes here, so COBS only replaces each zero by the
     * distance to the next one (or to the end): a word at a time, 4 bytes per zero test. */
    for (; i + 3u <= len; i += 4u) {
        uint32_t zeros = wmr_zero_bytes_(wmr_get_u32(&buf[i]));
        while (zeros != 0u) {
            const size_t at = i + wmr_first_marked_(zeros);
            buf[last] = (uint8_t)(at - last);
            last = at;
            zeros &= zeros - 1u;
        }
    }
    for (; i <= len; ++i) {
        if (buf[i] == 0u) {
            buf[last] = (uint8_t)(i - last);
            last = i;
        }
    }
    buf[last] = (uint8_t)(len + 1u - last);
    return (int)(len + 1u);
}

/* The general form (any length, blocks of 254 bytes without an implied zero), byte by byte. */
static int wmr_cobs_encode_blocks_(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t code_at = 0; /* where the code byte of the open block goes */
    size_t o = 1;       /* next output position */
    size_t i;
    uint8_t code = 1;   /* 1 + data bytes in the open block */
    int open = 1;

    for (i = 0; i < len; ++i) {
        if (in[i] == 0u) {
            out[code_at] = code;
            if (o >= cap) {
                return WMR_COBS_E_BUFFER;
            }
            code_at = o++;
            code = 1;
        } else {
            if (o >= cap) {
                return WMR_COBS_E_BUFFER;
            }
            out[o++] = in[i];
            ++code;
            if (code == 0xFFu) {
                out[code_at] = code;
                if (i + 1u < len) {
                    if (o >= cap) {
                        return WMR_COBS_E_BUFFER;
                    }
                    code_at = o++;
                    code = 1;
                } else {
                    open = 0;
                }
            }
        }
    }
    if (open) {
        out[code_at] = code;
    }
    return (int)o;
}

int wmr_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    if ((in == NULL && len > 0u) || out == NULL || cap < 1u || len > WMR_COBS_MAX_INPUT) {
        return WMR_COBS_E_BUFFER;
    }
    if (len <= WMR_COBS_IN_PLACE_MAX) {
        /* encodes to exactly len + 1 bytes */
        if (cap < len + 1u) {
            return WMR_COBS_E_BUFFER;
        }
        if (len > 0u) {
            memcpy(&out[1], in, len);
        }
        return wmr_cobs_encode_in_place(out, len);
    }
    return wmr_cobs_encode_blocks_(in, len, out, cap);
}

int wmr_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t i = 0;
    size_t o = 0;

    if ((in == NULL && len > 0u) || (out == NULL && cap > 0u) || len > WMR_COBS_MAX_INPUT) {
        return WMR_COBS_E_BUFFER;
    }
    while (i < len) {
        uint8_t code = in[i++];
        uint8_t k;
        if (code == 0u) {
            return WMR_COBS_E_MALFORMED;
        }
        for (k = 1; k < code; ++k) {
            if (i >= len || in[i] == 0u) {
                return WMR_COBS_E_MALFORMED;
            }
            if (o >= cap) {
                return WMR_COBS_E_BUFFER;
            }
            out[o++] = in[i++];
        }
        if (code != 0xFFu && i < len) {
            if (o >= cap) {
                return WMR_COBS_E_BUFFER;
            }
            out[o++] = 0u;
        }
    }
    return (int)o;
}
