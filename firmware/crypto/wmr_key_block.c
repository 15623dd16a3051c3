#include "wmr_key_block.h"

#include <string.h>

#include "param_record.h"

static const uint8_t key_magic[4] = {'W', 'M', 'R', 'K'};

#define KB_FORMAT_AT 4u
#define KB_FLAGS_AT 5u
#define KB_EPOCH_AT 6u
#define KB_KEY_AT 8u
#define KB_CRC_AT (KB_KEY_AT + WMR_SIG_KEY_SIZE)

void wmr_key_block_encode(const wmr_key_block_t *kb, uint8_t out[WMR_KEY_BLOCK_SIZE])
{
    memcpy(out, key_magic, sizeof key_magic);
    out[KB_FORMAT_AT] = (uint8_t)WMR_KEY_BLOCK_FORMAT;
    out[KB_FLAGS_AT] = kb->key_set ? (uint8_t)WMR_KEY_FLAG_SET : 0u;
    out[KB_EPOCH_AT] = (uint8_t)kb->epoch;
    out[KB_EPOCH_AT + 1u] = (uint8_t)(kb->epoch >> 8);
    memcpy(&out[KB_KEY_AT], kb->key, WMR_SIG_KEY_SIZE);
    const uint32_t crc = wmr_crc32(0u, out, KB_CRC_AT);
    for (unsigned i = 0u; i < 4u; i++) {
        out[KB_CRC_AT + i] = (uint8_t)(crc >> (8u * i));
    }
}

/* a byte loop: libc's memcmp would have it for its only caller (96 B) */
static bool has_magic(const uint8_t *in)
{
    for (unsigned i = 0u; i < sizeof key_magic; i++) {
        if (in[i] != key_magic[i]) {
            return false;
        }
    }
    return true;
}

bool wmr_key_block_decode(wmr_key_block_t *kb, const uint8_t in[WMR_KEY_BLOCK_SIZE])
{
    memset(kb, 0, sizeof *kb);
    uint32_t stored = 0u;
    for (unsigned i = 0u; i < 4u; i++) {
        stored |= (uint32_t)in[KB_CRC_AT + i] << (8u * i);
    }
    if (!has_magic(in) || in[KB_FORMAT_AT] != WMR_KEY_BLOCK_FORMAT ||
        stored != wmr_crc32(0u, in, KB_CRC_AT)) {
        return false;
    }
    kb->key_set = (in[KB_FLAGS_AT] & WMR_KEY_FLAG_SET) != 0u;
    kb->epoch = (uint16_t)(in[KB_EPOCH_AT] | (in[KB_EPOCH_AT + 1u] << 8));
    if (kb->key_set) {
        memcpy(kb->key, &in[KB_KEY_AT], WMR_SIG_KEY_SIZE);
    }
    return true;
}

bool wmr_key_block_next_boot(wmr_key_block_t *kb)
{
    if (!kb->key_set || kb->epoch >= WMR_KEY_EPOCH_LAST) {
        return false;
    }
    kb->epoch++;
    return true;
}
