#include "wmr_crc32c.h"

#include "wmr_bytes.h"

/* Nibble table for the reflected polynomial 0x82F63B78: entry n is the register after shifting
 * the nibble n through four rounds; checked against the bitwise algorithm by
 * proto/tests/test_units.c. Two lookups a byte where a byte table needs one: measured on the
 * control tick (docs/firmware.md), a word-wise loop over this table costs 280 instructions more
 * than over the 1 KB byte table and 75 more than the byte-wise loop over it, for 960 B less
 * flash, which is the scarcer of the two budgets. */
static const uint32_t wmr_crc32c_nibble_[16] = {
    0x00000000u, 0x105EC76Fu, 0x20BD8EDEu, 0x30E349B1u, 0x417B1DBCu, 0x5125DAD3u,
    0x61C69362u, 0x7198540Du, 0x82F63B78u, 0x92A8FC17u, 0xA24BB5A6u, 0xB21572C9u,
    0xC38D26C4u, 0xD3D3E1ABu, 0xE330A81Au, 0xF36E6F75u,
};
#define WMR_CRC_BYTE_ROUND(reg)                                                    \
    do {                                                                           \
        (reg) = ((reg) >> 4) ^ wmr_crc32c_nibble_[(reg) & 0xFu];                   \
        (reg) = ((reg) >> 4) ^ wmr_crc32c_nibble_[(reg) & 0xFu];                   \
    } while (0)

uint32_t wmr_crc32c_update(uint32_t reg, const uint8_t *data, size_t len)
{
    size_t i = 0;
    if (data == NULL) {
        return reg;
    }
    /* a word at a time (one load, one XOR; the register is reflected, so the word is read
     * little-endian), then the tail byte by byte */
    for (; i + 4u <= len; i += 4u) {
        reg ^= wmr_get_u32(&data[i]);
        WMR_CRC_BYTE_ROUND(reg);
        WMR_CRC_BYTE_ROUND(reg);
        WMR_CRC_BYTE_ROUND(reg);
        WMR_CRC_BYTE_ROUND(reg);
    }
    for (; i < len; ++i) {
        reg ^= data[i];
        WMR_CRC_BYTE_ROUND(reg);
    }
    return reg;
}

uint32_t wmr_crc32c(const uint8_t *data, size_t len)
{
    return wmr_crc32c_final(wmr_crc32c_update(WMR_CRC32C_INIT, data, len));
}
