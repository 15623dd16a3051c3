/* SHA-256 (FIPS 180-4), the baseline the signed link's MAC was chosen against: MAVLink 2 signs
 * with SHA-256(key || frame || link_id || timestamp) truncated to 48 bits. Bench-only (signbench);
 * checked on the FIPS vectors by firmware/crypto's unit tests. */
#ifndef WMR_SHA256_REF_H
#define WMR_SHA256_REF_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint32_t h[8];
    uint32_t total; /* bytes hashed so far */
    uint8_t buf[64];
    uint8_t buflen;
} sha256_ref_t;

void sha256_ref_init(sha256_ref_t *s);
void sha256_ref_update(sha256_ref_t *s, const uint8_t *in, size_t len);
void sha256_ref_final(sha256_ref_t *s, uint8_t out[32]);

#endif
