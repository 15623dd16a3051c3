#include "param_record.h"

uint32_t wmr_crc32(uint32_t crc, const uint8_t *data, size_t len)
{
    crc = ~crc;
    for (size_t i = 0u; i < len; i++) {
        crc ^= data[i];
        for (unsigned bit = 0u; bit < 8u; bit++) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return ~crc;
}

static void put_u32(uint8_t *out, uint32_t v)
{
    out[0] = (uint8_t)v;
    out[1] = (uint8_t)(v >> 8);
    out[2] = (uint8_t)(v >> 16);
    out[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32(const uint8_t *in)
{
    return (uint32_t)in[0] | ((uint32_t)in[1] << 8) | ((uint32_t)in[2] << 16) |
           ((uint32_t)in[3] << 24);
}

void wmr_param_record_header(uint8_t header[WMR_PARAM_RECORD_HEADER_SIZE], const uint8_t *data,
                             size_t len)
{
    put_u32(&header[0], WMR_PARAM_RECORD_MAGIC);
    put_u32(&header[4], (uint32_t)len);
    put_u32(&header[8], wmr_crc32(0u, data, len));
}

bool wmr_param_record_valid(const uint8_t *record, size_t record_len, size_t want_len)
{
    if (record_len < WMR_PARAM_RECORD_HEADER_SIZE ||
        want_len > record_len - WMR_PARAM_RECORD_HEADER_SIZE) {
        return false;
    }
    return get_u32(&record[0]) == WMR_PARAM_RECORD_MAGIC && get_u32(&record[4]) == want_len &&
           get_u32(&record[8]) == wmr_crc32(0u, &record[WMR_PARAM_RECORD_HEADER_SIZE], want_len);
}
