#include "refbuf.h"

#include <math.h>
#include <string.h>

static const wmr_ref_sample_t *at(const wmr_refbuf_t *buf, uint16_t i)
{
    return &buf->samples[(buf->head + i) % WMR_REFBUF_CAPACITY];
}

void wmr_refbuf_reset(wmr_refbuf_t *buf)
{
    memset(buf, 0, sizeof *buf);
}

uint16_t wmr_refbuf_free(const wmr_refbuf_t *buf)
{
    return (uint16_t)(WMR_REFBUF_CAPACITY - buf->count);
}

static bool sample_finite(const wmr_ref_sample_t *s)
{
    return isfinite(s->t) && isfinite(s->x_ref) && isfinite(s->y_ref) && isfinite(s->x_ref_dot) &&
           isfinite(s->y_ref_dot);
}

wmr_error_code_t wmr_refbuf_push(wmr_refbuf_t *buf, const wmr_ref_poses_t *batch,
                                 uint8_t *bad_sample)
{
    *bad_sample = 0u;
    const bool restart = batch->first_index == 0u;
    if (!restart && (batch->first_index != buf->next_index || buf->final)) {
        return WMR_ERROR_CODE_REF_SEQUENCE;
    }
    if (batch->count > WMR_REF_POSES_SAMPLES_LEN) {
        return WMR_ERROR_CODE_BAD_RANGE;
    }
    /* check everything before storing anything: a batch is taken whole or not at all */
    bool have_prev = restart ? false : buf->any;
    float prev_t = buf->last.t;
    for (uint8_t i = 0u; i < batch->count; i++) {
        const wmr_ref_sample_t *s = &batch->samples[i];
        if (!sample_finite(s) || (have_prev && !(s->t > prev_t))) {
            *bad_sample = i;
            return WMR_ERROR_CODE_BAD_RANGE;
        }
        have_prev = true;
        prev_t = s->t;
    }
    const uint16_t room = restart ? (uint16_t)WMR_REFBUF_CAPACITY : wmr_refbuf_free(buf);
    if (batch->count > room) {
        return WMR_ERROR_CODE_REF_OVERFLOW;
    }
    if (restart) {
        wmr_refbuf_reset(buf);
    }
    for (uint8_t i = 0u; i < batch->count; i++) {
        buf->samples[(buf->head + buf->count) % WMR_REFBUF_CAPACITY] = batch->samples[i];
        buf->count++;
        buf->last = batch->samples[i];
        buf->any = true;
    }
    buf->next_index = batch->first_index + batch->count;
    buf->final = batch->final != 0u;
    return WMR_ERROR_CODE_OK;
}

static wmr_ref_sample_t hold(const wmr_ref_sample_t *s)
{
    wmr_ref_sample_t out = *s;
    out.x_ref_dot = 0.0f;
    out.y_ref_dot = 0.0f;
    return out;
}

wmr_ref_status_t wmr_refbuf_sample(wmr_refbuf_t *buf, float tau, wmr_ref_sample_t *out)
{
    if (!buf->any) {
        memset(out, 0, sizeof *out);
        return WMR_REF_EMPTY;
    }
    /* drop samples the path time has passed, keeping the one just before tau */
    while (buf->count >= 2u && at(buf, 1u)->t <= tau) {
        buf->head = (uint16_t)((buf->head + 1u) % WMR_REFBUF_CAPACITY);
        buf->count--;
    }
    if (buf->count >= 2u) {
        const wmr_ref_sample_t *s0 = at(buf, 0u);
        const wmr_ref_sample_t *s1 = at(buf, 1u);
        if (tau <= s0->t) {
            *out = *s0;
            return WMR_REF_OK;
        }
        const float f = (tau - s0->t) / (s1->t - s0->t);
        out->t = tau;
        out->x_ref = s0->x_ref + f * (s1->x_ref - s0->x_ref);
        out->y_ref = s0->y_ref + f * (s1->y_ref - s0->y_ref);
        out->x_ref_dot = s0->x_ref_dot + f * (s1->x_ref_dot - s0->x_ref_dot);
        out->y_ref_dot = s0->y_ref_dot + f * (s1->y_ref_dot - s0->y_ref_dot);
        return WMR_REF_OK;
    }
    /* one sample (or none left): tau before it, or past the newest */
    if (buf->count == 1u && tau < at(buf, 0u)->t) {
        *out = *at(buf, 0u);
        return WMR_REF_OK;
    }
    *out = hold(&buf->last);
    return buf->final ? WMR_REF_ENDED : WMR_REF_UNDERRUN;
}
