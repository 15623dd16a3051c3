/* The link key as the robot keeps it: a block stored with the parameter table in the board's
 * persistent record (hal_param_*), with its own magic and CRC so that a record without one
 * (never provisioned, or written by older firmware) reads as "no key":
 *
 *   "WMRK" | format u8 (1) | flags u8 (bit 0: key set) | epoch u16 LE | key[32] | CRC-32 u32 LE
 *
 * CRC-32 as core/param_record.h's (zlib's), over everything before it. epoch is the boot counter
 * of the signed link (wmr_sign.h): stepped and written back at every boot that finds a key, so no
 * two boots with one key share an epoch. It saturates at WMR_KEY_EPOCH_LAST: a robot that got
 * there refuses signed frames (wmr_key_block_next_boot) until a new key is provisioned, which
 * starts again at epoch 0. */
#ifndef WMR_KEY_BLOCK_H
#define WMR_KEY_BLOCK_H

#include <stdbool.h>
#include <stdint.h>

#include "wmr_sign.h"

#define WMR_KEY_BLOCK_SIZE 44u
#define WMR_KEY_BLOCK_FORMAT 1u
#define WMR_KEY_FLAG_SET 0x01u
#define WMR_KEY_EPOCH_LAST 0xFFFFu

typedef struct {
    bool key_set;
    uint16_t epoch;
    uint8_t key[WMR_SIG_KEY_SIZE];
} wmr_key_block_t;

void wmr_key_block_encode(const wmr_key_block_t *kb, uint8_t out[WMR_KEY_BLOCK_SIZE]);

/* False (and *kb cleared: no key) when the bytes are not a key block of this format. */
bool wmr_key_block_decode(wmr_key_block_t *kb, const uint8_t in[WMR_KEY_BLOCK_SIZE]);

/* Step the epoch for a new boot. False when the epochs are used up (the block is unchanged then
 * and this boot must refuse signed frames), or when no key is set (nothing to step). */
bool wmr_key_block_next_boot(wmr_key_block_t *kb);

#endif
