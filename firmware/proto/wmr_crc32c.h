/* CRC-32C (Castagnoli): reflected polynomial 0x82F63B78, initial value 0xFFFFFFFF, final XOR
 * 0xFFFFFFFF; check value over "123456789" is 0xE3069283 (as in iSCSI, ext4, Cyphal). */
#ifndef WMR_CRC32C_H
#define WMR_CRC32C_H

#include <stddef.h>
#include <stdint.h>

#define WMR_CRC32C_INIT 0xFFFFFFFFu

/* Continue a CRC register over data (start from WMR_CRC32C_INIT, finish with
 * wmr_crc32c_final). */
uint32_t wmr_crc32c_update(uint32_t reg, const uint8_t *data, size_t len);

static inline uint32_t wmr_crc32c_final(uint32_t reg) { return reg ^ 0xFFFFFFFFu; }

/* The CRC-32C of one buffer. */
uint32_t wmr_crc32c(const uint8_t *data, size_t len);

#endif /* WMR_CRC32C_H */
