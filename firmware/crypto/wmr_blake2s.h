/* BLAKE2s (RFC 7693), keyed or not, any digest length 1..32: the MAC of the signed link.
 * C99, no heap, no globals beyond const tables; the state is a plain struct the caller owns, so a
 * keyed state can be prepared once per key and copied per message (wmr_blake2s_prekey).
 *
 * Checked against Python's hashlib.blake2s (tests/crypto): the RFC's "abc" vector, the reference
 * keyed KAT pattern and random keys, lengths, digest sizes and personalisations. */
#ifndef WMR_BLAKE2S_H
#define WMR_BLAKE2S_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define WMR_BLAKE2S_BLOCK 64u
#define WMR_BLAKE2S_OUT_MAX 32u
#define WMR_BLAKE2S_KEY_MAX 32u
#define WMR_BLAKE2S_PERSONAL 8u

typedef struct {
    uint32_t h[8];
    uint32_t t0; /* bytes compressed so far (t1 stays 0: messages here are far below 4 GB) */
    uint8_t buf[WMR_BLAKE2S_BLOCK];
    uint8_t buflen;
    uint8_t outlen;
} wmr_blake2s_t;

/* Start a hash of outlen (1..32) bytes, keyed with key[0..keylen) (keylen 0..32; NULL when 0),
 * personalised with personal[8] (NULL: all zero). False (state unusable) on a bad length. */
bool wmr_blake2s_init(wmr_blake2s_t *s, size_t outlen, const uint8_t *key, size_t keylen,
                      const uint8_t *personal);

/* Compress a keyed state's key block now, so copies of the state skip it. Only for states that
 * will be given at least one more byte (a MAC over a non-empty message), since BLAKE2s marks the
 * last block: hashing an empty message after this gives a wrong result. */
void wmr_blake2s_prekey(wmr_blake2s_t *s);

void wmr_blake2s_update(wmr_blake2s_t *s, const uint8_t *in, size_t len);

/* Finish into out[outlen]; the state is spent. */
void wmr_blake2s_final(wmr_blake2s_t *s, uint8_t *out);

/* Equality of two byte strings in time independent of where they differ. */
bool wmr_ct_equal(const uint8_t *a, const uint8_t *b, size_t len);

#endif
