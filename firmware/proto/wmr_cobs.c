#include "wmr_cobs.h"

int wmr_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t code_at = 0; /* where the code byte of the open block goes */
    size_t o = 1;       /* next output position */
    size_t i;
    uint8_t code = 1;   /* 1 + data bytes in the open block */
    int open = 1;

    if ((in == NULL && len > 0u) || out == NULL || cap < 1u || len > WMR_COBS_MAX_INPUT) {
        return WMR_COBS_E_BUFFER;
    }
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
