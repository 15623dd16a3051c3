#include "wmr_sign.h"

#include <string.h>

static const uint8_t sig_personal[WMR_BLAKE2S_PERSONAL] = {'w', 'm', 'r', '-', 's', 'i', 'g', '1'};

static void put_u48(uint8_t *p, uint64_t v)
{
    for (unsigned i = 0u; i < WMR_SIG_TIMESTAMP_SIZE; i++) {
        p[i] = (uint8_t)(v >> (8u * i));
    }
}

/* little-endian reads of the trailer's timestamp: counter (bytes 0-3) and epoch (4-5), so the
 * verifier needs no 64-bit arithmetic */
static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

void wmr_sig_key_init(wmr_sig_key_t *k, const uint8_t key[WMR_SIG_KEY_SIZE])
{
    (void)wmr_blake2s_init(&k->keyed, WMR_SIG_TAG_SIZE, key, WMR_SIG_KEY_SIZE, sig_personal);
    wmr_blake2s_prekey(&k->keyed); /* every signed input is at least 8 + 7 bytes */
}

uint64_t wmr_sig_timestamp(uint16_t epoch, uint32_t counter)
{
    return ((uint64_t)epoch << 32) | counter;
}

/* The tag over the frame then the trailer's first 7 bytes (link id, timestamp) as they stand:
 * the verifier hashes the received bytes themselves, with no re-encoding. */
static void tag_over(const wmr_sig_key_t *k, const uint8_t *frame, size_t frame_len,
                     const uint8_t tail[1u + WMR_SIG_TIMESTAMP_SIZE], uint8_t tag[WMR_SIG_TAG_SIZE])
{
    wmr_blake2s_t s = k->keyed;
    wmr_blake2s_update(&s, frame, frame_len);
    wmr_blake2s_update(&s, tail, 1u + WMR_SIG_TIMESTAMP_SIZE);
    wmr_blake2s_final(&s, tag);
}

void wmr_sig_tag(const wmr_sig_key_t *k, const uint8_t *frame, size_t frame_len, uint8_t link_id,
                 uint64_t timestamp, uint8_t tag[WMR_SIG_TAG_SIZE])
{
    uint8_t tail[1u + WMR_SIG_TIMESTAMP_SIZE];
    tail[0] = link_id;
    put_u48(&tail[1], timestamp);
    tag_over(k, frame, frame_len, tail, tag);
}

size_t wmr_sig_sign(const wmr_sig_key_t *k, uint8_t *buf, size_t frame_len, size_t cap,
                    uint8_t link_id, uint64_t timestamp)
{
    if (frame_len > cap || cap - frame_len < WMR_SIG_TRAILER_SIZE ||
        timestamp > WMR_SIG_TIMESTAMP_MAX) {
        return 0u;
    }
    uint8_t *trailer = &buf[frame_len];
    trailer[0] = link_id;
    put_u48(&trailer[1], timestamp);
    wmr_sig_tag(k, buf, frame_len, link_id, timestamp, &trailer[1u + WMR_SIG_TIMESTAMP_SIZE]);
    return frame_len + WMR_SIG_TRAILER_SIZE;
}

void wmr_sig_verifier_init(wmr_sig_verifier_t *v, const uint8_t key[WMR_SIG_KEY_SIZE],
                           uint16_t epoch)
{
    memset(v, 0, sizeof *v);
    wmr_sig_key_init(&v->key, key);
    v->epoch = epoch;
}

static wmr_sig_link_t *find_link(wmr_sig_verifier_t *v, uint8_t link_id, bool allocate)
{
    wmr_sig_link_t *free_slot = NULL;
    for (unsigned i = 0u; i < WMR_SIG_LINKS; i++) {
        wmr_sig_link_t *l = &v->links[i];
        if (l->used && l->link_id == link_id) {
            return l;
        }
        if (!l->used && free_slot == NULL) {
            free_slot = l;
        }
    }
    if (!allocate || free_slot == NULL) {
        return NULL;
    }
    free_slot->used = true;
    free_slot->link_id = link_id;
    free_slot->last_counter = 0u;
    return free_slot;
}

wmr_sig_verdict_t wmr_sig_verify(wmr_sig_verifier_t *v, const uint8_t *frame, size_t frame_len,
                                 const uint8_t trailer[WMR_SIG_TRAILER_SIZE])
{
    const uint8_t link_id = trailer[0];
    uint8_t want[WMR_SIG_TAG_SIZE];
    tag_over(&v->key, frame, frame_len, trailer, want);
    if (!wmr_ct_equal(want, &trailer[1u + WMR_SIG_TIMESTAMP_SIZE], WMR_SIG_TAG_SIZE)) {
        v->stats.bad_tag++;
        return WMR_SIG_BAD_TAG;
    }
    const uint32_t counter = get_u32(&trailer[1]);
    if ((uint16_t)(trailer[5] | trailer[6] << 8) != v->epoch) {
        v->stats.old_epoch++;
        return WMR_SIG_OLD_EPOCH;
    }
    wmr_sig_link_t *l = find_link(v, link_id, true);
    if (l == NULL) {
        v->stats.no_link_slot++;
        return WMR_SIG_NO_LINK_SLOT;
    }
    if (counter <= l->last_counter) {
        v->stats.replayed++;
        return WMR_SIG_REPLAYED;
    }
    l->last_counter = counter;
    v->stats.accepted++;
    return WMR_SIG_ACCEPTED;
}

uint32_t wmr_sig_last_counter(const wmr_sig_verifier_t *v, uint8_t link_id)
{
    for (unsigned i = 0u; i < WMR_SIG_LINKS; i++) {
        if (v->links[i].used && v->links[i].link_id == link_id) {
            return v->links[i].last_counter;
        }
    }
    return 0u;
}
