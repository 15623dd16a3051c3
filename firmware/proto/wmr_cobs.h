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

/* Up to this many bytes no block reaches 255 bytes (254 non-zero bytes with nothing after them
 * end the data, as in the general form), so the encoding is the data itself, one place on,
 * with each zero replaced by a code: it can be done in place. */
#define WMR_COBS_IN_PLACE_MAX 254u

/* Encode in place the len bytes at buf[1..len] (len <= WMR_COBS_IN_PLACE_MAX); buf[0] receives
 * the first code byte. Returns len + 1, the same bytes wmr_cobs_encode would write, or
 * WMR_COBS_E_BUFFER (buf NULL, len too long). Word-wise: the frame encoder's fast path. */
int wmr_cobs_encode_in_place(uint8_t *buf, size_t len);

/* Decode len encoded bytes (no delimiter) into out (cap bytes); returns the decoded length or
 * WMR_COBS_E_MALFORMED / WMR_COBS_E_BUFFER. Empty input decodes to nothing (length 0). */
int wmr_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

#endif /* WMR_COBS_H */
