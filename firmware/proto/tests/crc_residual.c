/* Measures how often a corrupted frame still passes the frame checks, for the frame's CRC-32C
 * and, on the same frames and corruptions, for a 16-bit CRC (CRC-16/CCITT-FALSE over the same
 * bytes plus crc_extra) in its place.
 *
 *   crc_residual <trials per model> <seed>
 *
 * For each channel model it makes random frames, corrupts the COBS-encoded bytes (never the
 * delimiter), discards trials the corruption left unchanged, and counts the trials in which
 * the receiver accepts a frame different from the one sent:
 *   ber1e-3 / ber1e-2  independent bit flips at that rate (at least one flip per trial)
 *   burst              1..16 consecutive bytes replaced by random bytes
 *   random             every byte replaced by a random byte (a frame of pure noise)
 *   raw-ber1e-2 / raw-random  the same inside the frame, behind the header (payload and CRC
 *                      bytes), then COBS-encoded: errors the COBS and length checks cannot see,
 *                      so the CRC alone decides (this is where a 16-bit CRC shows its 2^-16)
 * CRC-32C trials run through the real decoder (wmr_decoder_feed_byte); CRC-16 trials through
 * the same COBS decode and length checks with the 16-bit CRC. One JSON line per model.
 *
 *   crc_residual <trials> <seed> [model]      (all models when none is named) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame_gen.h"
#include "wmr_bytes.h"

static uint16_t crc16_ccitt(uint16_t reg, const uint8_t *p, size_t n)
{
    size_t i;
    int b;
    for (i = 0; i < n; ++i) {
        reg ^= (uint16_t)(p[i] << 8);
        for (b = 0; b < 8; ++b) {
            reg = (reg & 0x8000u) ? (uint16_t)((reg << 1) ^ 0x1021u) : (uint16_t)(reg << 1);
        }
    }
    return reg;
}

typedef enum { BER3, BER2, BURST, RANDOM, RAW_BER2, RAW_RANDOM, MODELS } model_t;
static const char *const model_names[MODELS] = {"ber1e-3", "ber1e-2", "burst", "random",
                                                "raw-ber1e-2", "raw-random"};

/* corrupt n bytes in place; returns 1 if anything changed */
static int corrupt(rng_t *r, model_t m, uint8_t *p, size_t n)
{
    size_t i;
    int changed = 0;
    if (m == BER3 || m == BER2 || m == RAW_BER2) {
        uint32_t thresh = m == BER3 ? 4194u : 41943u; /* p * 2^22 */
        do {
            for (i = 0; i < n * 8u; ++i) {
                if ((uint32_t)(rng_next(r) >> 42) < thresh) { /* 22-bit uniform */
                    p[i / 8u] ^= (uint8_t)(1u << (i % 8u));
                    changed = 1;
                }
            }
        } while (!changed);
        return 1;
    }
    if (m == BURST) {
        size_t len = 1u + rng_below(r, 16), at = rng_below(r, (uint32_t)n);
        for (i = at; i < at + len && i < n; ++i) {
            uint8_t b = (uint8_t)rng_below(r, 256);
            changed |= b != p[i];
            p[i] = b;
        }
        return changed;
    }
    for (i = 0; i < n; ++i) {
        uint8_t b = (uint8_t)rng_below(r, 256);
        changed |= b != p[i];
        p[i] = b;
    }
    return changed;
}

/* receiver with the 16-bit check: split at zeros, COBS-decode, check length and CRC-16 */
static int crc16_accepts_other(const uint8_t *wire, size_t n, const uint8_t *sent_raw, size_t sent_len)
{
    size_t start = 0, i;
    int other = 0;
    for (i = 0; i <= n; ++i) {
        if (i == n || wire[i] == 0u) {
            uint8_t raw[WMR_FRAME_RAW_MAX + 8];
            int d = wmr_cobs_decode(wire + start, i - start, raw, sizeof raw);
            start = i + 1u;
            if (d < 6 || raw[3] + 6 != d) continue;
            {
                const wmr_msg_info_t *info = wmr_msg_info(raw[2]);
                uint8_t extra[4];
                uint16_t reg;
                size_t body = (size_t)d - 2u;
                if (info == NULL) continue;
                wmr_put_u32(extra, info->crc_extra);
                reg = crc16_ccitt(0xFFFFu, raw, body);
                reg = crc16_ccitt(reg, extra, 4);
                if (reg != (uint16_t)(raw[body] | (raw[body + 1u] << 8))) continue;
                if ((size_t)d != sent_len || memcmp(raw, sent_raw, sent_len) != 0) other = 1;
            }
        }
    }
    return other;
}

int main(int argc, char **argv)
{
    unsigned long trials;
    rng_t rng;
    int m;
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: crc_residual <trials per model> <seed> [model]\n");
        return 2;
    }
    trials = strtoul(argv[1], NULL, 10);
    rng.s = strtoull(argv[2], NULL, 10);
    for (m = 0; m < MODELS; ++m) {
        if (argc == 4 && strcmp(argv[3], model_names[m]) != 0) {
            continue;
        }
        unsigned long t, done32 = 0, bad32 = 0, done16 = 0, bad16 = 0;
        double bytes = 0.0;
        for (t = 0; t < trials; ++t) {
            uint8_t payload[WMR_MAX_PAYLOAD], wire[WMR_FRAME_WIRE_MAX], raw16[WMR_FRAME_RAW_MAX];
            uint8_t wire16[WMR_FRAME_WIRE_MAX], extra[4];
            size_t len, i;
            uint8_t seq;
            const wmr_msg_info_t *info = random_frame(&rng, payload, &len, &seq);
            int n = wmr_frame_encode(info->id, seq, payload, len, wire, sizeof wire);
            int n16;
            int changed;
            uint16_t reg;
            wmr_decoder_t dec;
            int other = 0;
            bytes += n;
            /* corrupt the COBS bytes and the trailing delimiter: drop the leading delimiter */
            memmove(wire, wire + 1, (size_t)n - 1u);
            n -= 1;
            if (m == RAW_BER2 || m == RAW_RANDOM) {
                /* corrupt behind the header, re-encode: the decoder's structure checks pass */
                uint8_t raw[WMR_FRAME_RAW_MAX];
                int d = wmr_cobs_decode(wire, (size_t)n - 1u, raw, sizeof raw);
                changed = corrupt(&rng, m == RAW_BER2 ? BER2 : RANDOM, raw + 4, (size_t)d - 4u);
                n = wmr_cobs_encode(raw, (size_t)d, wire, sizeof wire - 1u) + 1;
                wire[n - 1] = 0u;
            } else {
                changed = corrupt(&rng, (model_t)m, wire, (size_t)n - 1u);
            }
            /* CRC-32C through the real decoder */
            if (changed) {
                wmr_decoder_init(&dec, &wmr_protocol);
                for (i = 0; i < (size_t)n; ++i) {
                    const wmr_frame_t *f = wmr_decoder_feed_byte(&dec, i + 1u == (size_t)n ? 0u : wire[i]);
                    if (f != NULL && (f->seq != seq || f->msg_id != info->id || f->payload_len != len ||
                                      memcmp(f->payload, payload, len) != 0)) {
                        other = 1;
                    }
                }
                done32++;
                bad32 += (unsigned long)other;
            }
            /* the same frame with a 16-bit CRC */
            raw16[0] = WMR_PROTOCOL_VERSION;
            raw16[1] = seq;
            raw16[2] = info->id;
            raw16[3] = (uint8_t)len;
            memcpy(raw16 + 4, payload, len);
            wmr_put_u32(extra, info->crc_extra);
            reg = crc16_ccitt(0xFFFFu, raw16, 4u + len);
            reg = crc16_ccitt(reg, extra, 4);
            raw16[4u + len] = (uint8_t)(reg & 0xFFu);
            raw16[5u + len] = (uint8_t)(reg >> 8);
            if (m == RAW_BER2 || m == RAW_RANDOM) {
                uint8_t bad[WMR_FRAME_RAW_MAX];
                memcpy(bad, raw16, 6u + len);
                changed = corrupt(&rng, m == RAW_BER2 ? BER2 : RANDOM, bad + 4, 2u + len);
                n16 = wmr_cobs_encode(bad, 6u + len, wire16, sizeof wire16);
            } else {
                n16 = wmr_cobs_encode(raw16, 6u + len, wire16, sizeof wire16);
                changed = corrupt(&rng, (model_t)m, wire16, (size_t)n16);
            }
            if (changed) {
                done16++;
                bad16 += (unsigned long)crc16_accepts_other(wire16, (size_t)n16, raw16, 6u + len);
            }
        }
        printf("{\"model\": \"%s\", \"crc32c_trials\": %lu, \"crc32c_accepted\": %lu, "
               "\"crc16_trials\": %lu, \"crc16_accepted\": %lu, \"mean_wire_bytes\": %.1f}\n",
               model_names[m], done32, bad32, done16, bad16, bytes / (double)trials);
        fflush(stdout);
    }
    return 0;
}
