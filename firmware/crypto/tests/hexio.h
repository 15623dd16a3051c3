/* Hex text <-> bytes for the crypto test driver (bounded; "-" is the empty string). */
#ifndef WMR_CRYPTO_HEXIO_H
#define WMR_CRYPTO_HEXIO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static int hex_nibble(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

/* Bytes of hex text into out (cap bytes); the count, or -1 for bad or oversized text. */
static long hex_decode(const char *text, uint8_t *out, size_t cap)
{
    if (strcmp(text, "-") == 0) {
        return 0;
    }
    const size_t n = strlen(text);
    if (n % 2u != 0u || n / 2u > cap) {
        return -1;
    }
    for (size_t i = 0u; i < n / 2u; i++) {
        const int hi = hex_nibble(text[2u * i]);
        const int lo = hex_nibble(text[2u * i + 1u]);
        if (hi < 0 || lo < 0) {
            return -1;
        }
        out[i] = (uint8_t)(hi * 16 + lo);
    }
    return (long)(n / 2u);
}

static void hex_print(const uint8_t *p, size_t n)
{
    for (size_t i = 0u; i < n; i++) {
        printf("%02x", p[i]);
    }
    printf("\n");
}

#endif
