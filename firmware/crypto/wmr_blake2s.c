#include "wmr_blake2s.h"

#include <string.h>

static const uint32_t blake2s_iv[8] = {0x6A09E667u, 0xBB67AE85u, 0x3C6EF372u, 0xA54FF53Au,
                                       0x510E527Fu, 0x9B05688Cu, 0x1F83D9ABu, 0x5BE0CD19u};

/* The message schedule sigma (RFC 7693, 2.7), two indices to a byte: G number g of round r takes
 * m[sigma[r][2g]] (the low nibble) and m[sigma[r][2g + 1]] (the high one). Packed, the table is
 * 80 bytes instead of 160 (issue 15's flash budget), and a G loads one byte instead of two. */
static const uint8_t blake2s_sigma[10][8] = {
    {0x10u, 0x32u, 0x54u, 0x76u, 0x98u, 0xBAu, 0xDCu, 0xFEu},
    {0xAEu, 0x84u, 0xF9u, 0x6Du, 0xC1u, 0x20u, 0x7Bu, 0x35u},
    {0x8Bu, 0x0Cu, 0x25u, 0xDFu, 0xEAu, 0x63u, 0x17u, 0x49u},
    {0x97u, 0x13u, 0xCDu, 0xEBu, 0x62u, 0xA5u, 0x04u, 0x8Fu},
    {0x09u, 0x75u, 0x42u, 0xFAu, 0x1Eu, 0xCBu, 0x86u, 0xD3u},
    {0xC2u, 0xA6u, 0xB0u, 0x38u, 0xD4u, 0x57u, 0xEFu, 0x91u},
    {0x5Cu, 0xF1u, 0xDEu, 0xA4u, 0x70u, 0x36u, 0x29u, 0xB8u},
    {0xBDu, 0xE7u, 0x1Cu, 0x93u, 0x05u, 0x4Fu, 0x68u, 0xA2u},
    {0xF6u, 0x9Eu, 0x3Bu, 0x80u, 0x2Cu, 0x7Du, 0x41u, 0x5Au},
    {0x2Au, 0x48u, 0x67u, 0x51u, 0xBFu, 0xE9u, 0xC3u, 0x0Du},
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

/* The 8 G applications of a round mix state words (a, b, c, d): four columns (i, 4 + i, 8 + i,
 * 12 + i), then four diagonals (i, 4 + (i + 1) % 4, 8 + (i + 2) % 4, 12 + (i + 3) % 4). One G
 * body in a loop instead of eight inlined copies: the image carries about 300 bytes of
 * compression function instead of 930 (docs/security.md has the cost of both). */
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
            const unsigned i = g & 3u, diag = g >> 2;
            const unsigned a = i, b = 4u + ((i + diag) & 3u), c = 8u + ((i + 2u * diag) & 3u),
                           d = 12u + ((i + 3u * diag) & 3u);
            const unsigned pair = sg[g];
            v[a] = v[a] + v[b] + m[pair & 15u];
            v[d] = rotr32(v[d] ^ v[a], 16u);
            v[c] = v[c] + v[d];
            v[b] = rotr32(v[b] ^ v[c], 12u);
            v[a] = v[a] + v[b] + m[pair >> 4];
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
    memcpy(s->h, blake2s_iv, sizeof s->h);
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
