/* Bounded text building for banners and reports (no printf on the target). Each function
 * appends to out (capacity cap, always NUL-terminated) and returns the new length. */
#ifndef WMR_APP_TEXT_H
#define WMR_APP_TEXT_H

#include <stddef.h>
#include <stdint.h>

static inline size_t text_append(char *out, size_t len, size_t cap, const char *text)
{
    while (*text != '\0' && len + 1u < cap) {
        out[len++] = *text++;
    }
    out[len] = '\0';
    return len;
}

static inline size_t text_append_uint(char *out, size_t len, size_t cap, uint32_t value)
{
    char digits[10];
    size_t n = 0u;
    do {
        digits[n++] = (char)('0' + (char)(value % 10u));
        value /= 10u;
    } while (value != 0u && n < sizeof digits);
    while (n > 0u && len + 1u < cap) {
        out[len++] = digits[--n];
    }
    out[len] = '\0';
    return len;
}

static inline size_t text_append_int(char *out, size_t len, size_t cap, int32_t value)
{
    if (value < 0) {
        len = text_append(out, len, cap, "-");
        return text_append_uint(out, len, cap, (uint32_t)(-(value + 1)) + 1u);
    }
    return text_append_uint(out, len, cap, (uint32_t)value);
}

#endif
