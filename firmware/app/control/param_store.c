#include "param_store.h"

#include "wmr_bytes.h"
#include "wmr_crc32c.h"

static const uint8_t magic[4] = {'W', 'M', 'R', 'P'};

void wmr_param_store_encode(const wmr_params_t *params, uint8_t out[WMR_PARAM_STORE_SIZE])
{
    size_t n = 0u;
    for (size_t i = 0u; i < sizeof magic; i++) {
        out[n++] = magic[i];
    }
    out[n++] = (uint8_t)WMR_PARAM_COUNT;
    for (size_t i = 0u; i < WMR_PARAM_COUNT; i++) {
        const uint8_t id = wmr_param_table[i].id;
        float value = 0.0f;
        (void)wmr_params_get(params, id, &value);
        out[n++] = id;
        wmr_put_f32(&out[n], value);
        n += 4u;
    }
    wmr_put_u32(&out[n], wmr_crc32c(out, n));
}

bool wmr_param_store_decode(wmr_params_t *params, const uint8_t image[WMR_PARAM_STORE_SIZE],
                            unsigned *rejected)
{
    const size_t body = WMR_PARAM_STORE_SIZE - 4u;
    *rejected = 0u;
    for (size_t i = 0u; i < sizeof magic; i++) {
        if (image[i] != magic[i]) {
            return false;
        }
    }
    if (image[4] != (uint8_t)WMR_PARAM_COUNT ||
        wmr_get_u32(&image[body]) != wmr_crc32c(image, body)) {
        return false;
    }
    for (size_t i = 0u; i < WMR_PARAM_COUNT; i++) {
        const uint8_t *entry = &image[5u + 5u * i];
        if (wmr_params_set(params, entry[0], wmr_get_f32(&entry[1])) != WMR_ERROR_CODE_OK) {
            (*rejected)++;
        }
    }
    return true;
}
