/* Consistent Overhead Byte Stuffing (Cheshire & Baker), in its common form: a block of 254
 * non-zero bytes (code 0xFF) carries no implied zero, and no extra code byte follows it when the
 * data ends there. The encoded data holds no 0x00, which then delimits frames. */
#ifndef WMR_COBS_H
#define WMR_COBS_H

#include <stddef.h>
#include <stdint.h>

#define WMR_COBS_MAX_INPUT 32767u /* keeps every length representable as int */

/* Worst-case encoded length of len bytes: one code byte per started 254-byte block. */
#define WMR_COBS_MAX_ENCODED(len) ((len) + (len) / 254u + 1u)

#define WMR_COBS_E_MALFORMED (-1) /* decode: a 0x00 inside, or a block runs past the end */
#define WMR_COBS_E_BUFFER (-2)    /* out is too small (or the input too long) */

/* Encode len bytes of in into out (cap bytes); returns the encoded length (>= 1) or
 * WMR_COBS_E_BUFFER. No delimiter is written. in and out must not overlap. */
int wmr_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

/* Decode len encoded bytes (no delimiter) into out (cap bytes); returns the decoded length or
 * WMR_COBS_E_MALFORMED / WMR_COBS_E_BUFFER. Empty input decodes to nothing (length 0). */
int wmr_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

#endif /* WMR_COBS_H */
