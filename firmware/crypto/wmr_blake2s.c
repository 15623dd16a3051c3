#include "wmr_blake2s.h"

#include <string.h>

static const uint32_t blake2s_iv[8] = {0x6A09E667u, 0xBB67AE85u, 0x3C6EF372u, 0xA54FF53Au,
                                       0x510E527Fu, 0x9B05688Cu, 0x1F83D9ABu, 0x5BE0CD19u};

static const uint8_t blake2s_sigma[10][16] = {
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15},
    {14, 10, 4, 8, 9, 15, 13, 6, 1, 12, 0, 2, 11, 7, 5, 3},
    {11, 8, 12, 0, 5, 2, 15, 13, 10, 14, 3, 6, 7, 1, 9, 4},
    {7, 9, 3, 1, 13, 12, 11, 14, 2, 6, 5, 10, 4, 0, 15, 8},
    {9, 0, 5, 7, 2, 4, 10, 15, 14, 1, 11, 12, 6, 8, 3, 13},
    {2, 12, 6, 10, 0, 11, 8, 3, 4, 13, 7, 5, 15, 14, 1, 9},
    {12, 5, 1, 15, 14, 13, 4, 10, 0, 7, 6, 3, 9, 2, 8, 11},
    {13, 11, 7, 14, 12, 1, 3, 9, 5, 0, 15, 4, 8, 6, 2, 10},
    {6, 15, 14, 9, 11, 3, 0, 8, 12, 2, 13, 7, 1, 4, 10, 5},
    {10, 2, 8, 4, 7, 6, 1, 5, 15, 11, 9, 14, 3, 12, 13, 0},
};

static uint32_t load32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}

static uint32_t rotr32(uint32_t x, unsigned n)
{
    return (x >> n) | (x << (32u - n));
}

/* The 8 G applications of a round, as the state words (a, b, c, d) they mix, one nibble each:
 * four columns, then four diagonals. One G body in a loop instead of eight inlined copies: the
 * image carries about 300 bytes of compression function instead of 930 (docs/security.md has
 * the cost of both). */
static const uint16_t blake2s_lanes[8] = {0x048Cu, 0x159Du, 0x26AEu, 0x37BFu,
                                          0x05AFu, 0x16BCu, 0x278Du, 0x349Eu};

static void blake2s_compress(wmr_blake2s_t *s, const uint8_t block[WMR_BLAKE2S_BLOCK], bool last)
{
    uint32_t m[16];
    uint32_t v[16];
    for (unsigned i = 0u; i < 16u; i++) {
        m[i] = load32(&block[4u * i]);
    }
    for (unsigned i = 0u; i < 8u; i++) {
        v[i] = s->h[i];
        v[i + 8u] = blake2s_iv[i];
    }
    v[12] ^= s->t0;
    if (last) {
        v[14] = ~v[14];
    }
    for (unsigned r = 0u; r < 10u; r++) {
        const uint8_t *sg = blake2s_sigma[r];
        for (unsigned g = 0u; g < 8u; g++) {
            const unsigned lane = blake2s_lanes[g];
            const unsigned a = lane >> 12, b = (lane >> 8) & 15u, c = (lane >> 4) & 15u,
                           d = lane & 15u;
            v[a] = v[a] + v[b] + m[sg[2u * g]];
            v[d] = rotr32(v[d] ^ v[a], 16u);
            v[c] = v[c] + v[d];
            v[b] = rotr32(v[b] ^ v[c], 12u);
            v[a] = v[a] + v[b] + m[sg[2u * g + 1u]];
            v[d] = rotr32(v[d] ^ v[a], 8u);
            v[c] = v[c] + v[d];
            v[b] = rotr32(v[b] ^ v[c], 7u);
        }
    }
    for (unsigned i = 0u; i < 8u; i++) {
        s->h[i] ^= v[i] ^ v[i + 8u];
    }
}

bool wmr_blake2s_init(wmr_blake2s_t *s, size_t outlen, const uint8_t *key, size_t keylen,
                      const uint8_t *personal)
{
    if (outlen == 0u || outlen > WMR_BLAKE2S_OUT_MAX || keylen > WMR_BLAKE2S_KEY_MAX ||
        (keylen > 0u && key == NULL)) {
        return false;
    }
    memset(s, 0, sizeof *s);
    for (unsigned i = 0u; i < 8u; i++) {
        s->h[i] = blake2s_iv[i];
    }
    /* parameter block: digest length, key length, fanout 1, depth 1, rest 0 but the salt
     * (zero) and the personalisation in words 6 and 7 */
    s->h[0] ^= 0x01010000u ^ ((uint32_t)keylen << 8) ^ (uint32_t)outlen;
    if (personal != NULL) {
        s->h[6] ^= load32(&personal[0]);
        s->h[7] ^= load32(&personal[4]);
    }
    s->outlen = (uint8_t)outlen;
    if (keylen > 0u) {
        memcpy(s->buf, key, keylen); /* the key block: key, zero padded, hashed as block 0 */
        s->buflen = (uint8_t)WMR_BLAKE2S_BLOCK;
    }
    return true;
}

void wmr_blake2s_prekey(wmr_blake2s_t *s)
{
    if (s->buflen == WMR_BLAKE2S_BLOCK) {
        s->t0 += WMR_BLAKE2S_BLOCK;
        blake2s_compress(s, s->buf, false);
        s->buflen = 0u;
        memset(s->buf, 0, sizeof s->buf); /* the key's bytes are not kept beside its state */
    }
}

void wmr_blake2s_update(wmr_blake2s_t *s, const uint8_t *in, size_t len)
{
    while (len > 0u) {
        if (s->buflen == WMR_BLAKE2S_BLOCK) {
            /* a full block is compressed only once more input shows it is not the last */
            s->t0 += WMR_BLAKE2S_BLOCK;
            blake2s_compress(s, s->buf, false);
            s->buflen = 0u;
        }
        size_t take = WMR_BLAKE2S_BLOCK - s->buflen;
        take = take < len ? take : len;
        memcpy(&s->buf[s->buflen], in, take);
        s->buflen = (uint8_t)(s->buflen + take);
        in += take;
        len -= take;
    }
}

void wmr_blake2s_final(wmr_blake2s_t *s, uint8_t *out)
{
    s->t0 += s->buflen;
    memset(&s->buf[s->buflen], 0, WMR_BLAKE2S_BLOCK - s->buflen);
    blake2s_compress(s, s->buf, true);
    for (unsigned i = 0u; i < s->outlen; i++) {
        out[i] = (uint8_t)(s->h[i / 4u] >> (8u * (i % 4u)));
    }
    memset(s, 0, sizeof *s); /* no key-derived state left behind */
}

bool wmr_ct_equal(const uint8_t *a, const uint8_t *b, size_t len)
{
    uint8_t diff = 0u;
    for (size_t i = 0u; i < len; i++) {
        diff |= (uint8_t)(a[i] ^ b[i]);
    }
    return diff == 0u;
}
