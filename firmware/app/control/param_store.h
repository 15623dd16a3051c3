/* The parameter table in persistent storage (hal_param_*), where the board has some:
 *
 *   "WMRP" | count u8 | count x (id u8, value f32 LE) | CRC-32C of everything before, u32 LE
 *
 * Loading re-checks every stored value against the current table (wmr_param_check): an unknown
 * id or an out-of-range value keeps the default, so a firmware with a changed table still
 * boots with sane values. */
#ifndef WMR_PARAM_STORE_H
#define WMR_PARAM_STORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wmr_params.h"

#define WMR_PARAM_STORE_SIZE (4u + 1u + 5u * WMR_PARAM_COUNT + 4u)

/* Write the image of params into out (WMR_PARAM_STORE_SIZE bytes). */
void wmr_param_store_encode(const wmr_params_t *params, uint8_t out[WMR_PARAM_STORE_SIZE]);

/* Apply a stored image over params (which should hold the defaults). False, and params
 * unchanged, when the image is not one (magic, count, CRC); else true and *rejected counts the
 * values that were refused. */
bool wmr_param_store_decode(wmr_params_t *params, const uint8_t image[WMR_PARAM_STORE_SIZE],
                            unsigned *rejected);

#endif
