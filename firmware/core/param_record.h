/* The record a board stores its persistent parameter bytes in: a 12-byte header (magic, length,
 * CRC-32 of the data, little-endian) and the data, so that erased or foreign storage reads as
 * "nothing stored" rather than as parameters. Pure functions over caller buffers. */
#ifndef WMR_PARAM_RECORD_H
#define WMR_PARAM_RECORD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define WMR_PARAM_RECORD_MAGIC 0x31525057u /* "WPR1" */
#define WMR_PARAM_RECORD_HEADER_SIZE 12u

/* CRC-32 (IEEE 802.3, reflected, as zlib's crc32) continued from crc (start with 0). */
uint32_t wmr_crc32(uint32_t crc, const uint8_t *data, size_t len);

/* The header for len data bytes, into header[WMR_PARAM_RECORD_HEADER_SIZE]. */
void wmr_param_record_header(uint8_t header[WMR_PARAM_RECORD_HEADER_SIZE], const uint8_t *data,
                             size_t len);

/* Whether record (record_len bytes available) holds exactly want_len data bytes with a good
 * magic and CRC; the data then starts at record + WMR_PARAM_RECORD_HEADER_SIZE. */
bool wmr_param_record_valid(const uint8_t *record, size_t record_len, size_t want_len);

#endif
