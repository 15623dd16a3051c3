#include <string.h>

#include "check.h"
#include "param_record.h"

void test_param_record(void)
{
    /* The standard check value of CRC-32/ISO-HDLC (zlib) */
    CHECK(wmr_crc32(0u, (const uint8_t *)"123456789", 9u) == 0xCBF43926u);
    CHECK(wmr_crc32(0u, NULL, 0u) == 0u);
    /* continuing a CRC equals one pass */
    const uint8_t *digits = (const uint8_t *)"123456789";
    CHECK(wmr_crc32(wmr_crc32(0u, digits, 4u), digits + 4, 5u) == 0xCBF43926u);

    uint8_t record[WMR_PARAM_RECORD_HEADER_SIZE + 8u];
    const uint8_t data[6] = {1, 2, 3, 4, 5, 6};
    wmr_param_record_header(record, data, sizeof data);
    memcpy(record + WMR_PARAM_RECORD_HEADER_SIZE, data, sizeof data);
    CHECK(record[0] == 'W' && record[1] == 'P' && record[2] == 'R' && record[3] == '1');
    CHECK(wmr_param_record_valid(record, sizeof record, 6u));
    CHECK(!wmr_param_record_valid(record, sizeof record, 5u)); /* another length: not it */
    CHECK(!wmr_param_record_valid(record, sizeof record, 9u)); /* longer than the buffer */
    CHECK(!wmr_param_record_valid(record, 4u, 0u));
    record[WMR_PARAM_RECORD_HEADER_SIZE + 2u] ^= 0x10u; /* one flipped bit */
    CHECK(!wmr_param_record_valid(record, sizeof record, 6u));

    /* Erased flash (all 0xFF) holds nothing. */
    uint8_t erased[64];
    memset(erased, 0xFF, sizeof erased);
    CHECK(!wmr_param_record_valid(erased, sizeof erased, 0u));
    CHECK(!wmr_param_record_valid(erased, sizeof erased, 16u));
    /* An empty record is valid for length 0 only. */
    wmr_param_record_header(record, NULL, 0u);
    CHECK(wmr_param_record_valid(record, sizeof record, 0u));
    CHECK(!wmr_param_record_valid(record, sizeof record, 1u));
}
