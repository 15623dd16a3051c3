/* libFuzzer target for the signed-link verifier and BLAKE2s: arbitrary bytes must never crash,
 * overrun (ASan) or hit undefined behaviour (UBSan), and
 *   - the input's first 32 bytes as key, the rest as frame + trailer: a verdict, never a crash;
 *     when accepted, the very same bytes again are a replay;
 *   - the frame signed with that key is accepted once, then replayed; with one bit flipped
 *     (position from the input) or with another key it is refused;
 *   - BLAKE2s in pieces of any size equals BLAKE2s in one call (lengths from the input). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wmr_blake2s.h"
#include "wmr_sign.h"

#define FRAME_MAX 261u

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < WMR_SIG_KEY_SIZE + WMR_SIG_TRAILER_SIZE + 1u) {
        return 0;
    }
    const uint8_t *key = data;
    const uint8_t *rest = data + WMR_SIG_KEY_SIZE;
    size_t rest_len = size - WMR_SIG_KEY_SIZE;
    if (rest_len > FRAME_MAX) {
        rest_len = FRAME_MAX;
    }
    const size_t frame_len = rest_len - WMR_SIG_TRAILER_SIZE;

    wmr_sig_verifier_t v;
    wmr_sig_verifier_init(&v, key, (uint16_t)(rest[frame_len + 5u] | (rest[frame_len + 6u] << 8)));
    if (wmr_sig_verify(&v, rest, frame_len, rest + frame_len) == WMR_SIG_ACCEPTED &&
        wmr_sig_verify(&v, rest, frame_len, rest + frame_len) != WMR_SIG_REPLAYED) {
        abort();
    }

    uint8_t buf[FRAME_MAX];
    memcpy(buf, rest, frame_len);
    const uint16_t epoch = v.epoch;
    const uint64_t ts = wmr_sig_timestamp(epoch, 0x80000000u);
    if (wmr_sig_sign(&v.key, buf, frame_len, sizeof buf, rest[0], ts) != rest_len) {
        abort();
    }
    wmr_sig_verifier_t fresh;
    wmr_sig_verifier_init(&fresh, key, epoch);
    uint8_t flipped[FRAME_MAX];
    memcpy(flipped, buf, rest_len);
    const size_t bit = (size_t)rest[1] * 8u + rest[2] % 8u;
    flipped[(bit / 8u) % rest_len] ^= (uint8_t)(1u << (bit % 8u));
    if (wmr_sig_verify(&fresh, flipped, frame_len, flipped + frame_len) == WMR_SIG_ACCEPTED ||
        wmr_sig_verify(&fresh, buf, frame_len, buf + frame_len) != WMR_SIG_ACCEPTED ||
        wmr_sig_verify(&fresh, buf, frame_len, buf + frame_len) != WMR_SIG_REPLAYED) {
        abort();
    }
    uint8_t other_key[WMR_SIG_KEY_SIZE];
    memcpy(other_key, key, sizeof other_key);
    other_key[rest[3] % WMR_SIG_KEY_SIZE] ^= (uint8_t)(1u << (rest[4] % 8u));
    wmr_sig_verifier_t other;
    wmr_sig_verifier_init(&other, other_key, epoch);
    if (wmr_sig_verify(&other, buf, frame_len, buf + frame_len) != WMR_SIG_BAD_TAG) {
        abort();
    }

    /* streaming equals one-shot, for a digest length, key length and piece size from the input */
    const size_t outlen = 1u + rest[5] % WMR_BLAKE2S_OUT_MAX;
    const size_t keylen = rest[6] % (WMR_BLAKE2S_KEY_MAX + 1u);
    const size_t piece = 1u + rest[7] % 70u;
    wmr_blake2s_t a, b;
    uint8_t da[WMR_BLAKE2S_OUT_MAX], db[WMR_BLAKE2S_OUT_MAX];
    if (!wmr_blake2s_init(&a, outlen, keylen ? key : NULL, keylen, NULL) ||
        !wmr_blake2s_init(&b, outlen, keylen ? key : NULL, keylen, NULL)) {
        abort();
    }
    wmr_blake2s_update(&a, rest, rest_len);
    for (size_t at = 0u; at < rest_len; at += piece) {
        wmr_blake2s_update(&b, rest + at, rest_len - at < piece ? rest_len - at : piece);
    }
    wmr_blake2s_final(&a, da);
    wmr_blake2s_final(&b, db);
    if (memcmp(da, db, outlen) != 0) {
        abort();
    }
    return 0;
}
