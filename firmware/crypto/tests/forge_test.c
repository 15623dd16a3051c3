/* Forgery and replay counts of the verifier, at volume (issue 15): N forged frames of each kind
 * against one verifier that also receives a real host's frames in between, so a verifier that
 * refused everything would fail too. Kinds:
 *   random_tag  the real frame and trailer with 6 random tag bytes
 *   wrong_key   signed with a key one random bit away from the robot's
 *   flip_frame / flip_timestamp / flip_tag / flip_link   one random bit of that part flipped
 *   replay      a frame the verifier accepted earlier, sent again
 *   old_epoch   correctly signed in the previous boot's epoch
 * Frames are random raw frames of 8..247 bytes (a frame's content does not matter to the MAC).
 * Prints one line per kind, "kind sent accepted", then "valid sent accepted".
 * usage: forge_test N SEED */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wmr_sign.h"

#define FRAME_MAX 234u
#define KINDS 8u

static uint64_t rng_state;

static uint32_t rng(void) /* xorshift64* */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (uint32_t)((rng_state * 0x2545F4914F6CDD1Dull) >> 32);
}

static void fill(uint8_t *p, size_t n)
{
    for (size_t i = 0u; i < n; i++) {
        p[i] = (uint8_t)rng();
    }
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: forge_test N SEED\n");
        return 2;
    }
    const unsigned long n = strtoul(argv[1], NULL, 10);
    rng_state = strtoull(argv[2], NULL, 10) * 2654435761u + 1u;
    static const char *names[KINDS] = {"random_tag",     "wrong_key", "flip_frame", "flip_timestamp",
                                       "flip_tag",       "flip_link", "replay",     "old_epoch"};
    unsigned long sent[KINDS] = {0}, accepted[KINDS] = {0};
    unsigned long valid_sent = 0u, valid_accepted = 0u;
    uint8_t key[WMR_SIG_KEY_SIZE], wrong[WMR_SIG_KEY_SIZE];
    fill(key, sizeof key);
    const uint16_t epoch = (uint16_t)(1u + rng() % 60000u);
    static wmr_sig_verifier_t v;
    wmr_sig_verifier_init(&v, key, epoch);
    wmr_sig_key_t k, kw;
    wmr_sig_key_init(&k, key);
    uint32_t counter = 0u;
    uint8_t old[FRAME_MAX + WMR_SIG_TRAILER_SIZE];
    size_t old_len = 0u;
    for (unsigned long i = 0u; i < n * KINDS; i++) {
        const unsigned kind = (unsigned)(i % KINDS);
        uint8_t buf[FRAME_MAX + WMR_SIG_TRAILER_SIZE];
        const size_t len = 8u + rng() % (FRAME_MAX - 8u + 1u);
        fill(buf, len);
        const uint8_t link = (uint8_t)(rng() % 2u);
        /* every forgery carries a counter the verifier has not seen yet: only the MAC stops it */
        const uint64_t ts = wmr_sig_timestamp(epoch, counter + 1u + rng() % 1000u);
        (void)wmr_sig_sign(&k, buf, len, sizeof buf, link, ts);
        uint8_t *tr = &buf[len];
        switch (kind) {
        case 0: fill(&tr[7], WMR_SIG_TAG_SIZE); break;
        case 1:
            memcpy(wrong, key, sizeof wrong);
            wrong[rng() % sizeof wrong] ^= (uint8_t)(1u << (rng() % 8u));
            wmr_sig_key_init(&kw, wrong);
            (void)wmr_sig_sign(&kw, buf, len, sizeof buf, link, ts);
            break;
        case 2: buf[rng() % len] ^= (uint8_t)(1u << (rng() % 8u)); break;
        case 3: tr[1u + rng() % 6u] ^= (uint8_t)(1u << (rng() % 8u)); break;
        case 4: tr[7u + rng() % 6u] ^= (uint8_t)(1u << (rng() % 8u)); break;
        case 5: tr[0] ^= (uint8_t)(1u << (rng() % 8u)); break;
        case 6:
            if (old_len == 0u) {
                continue;
            }
            memcpy(buf, old, old_len + WMR_SIG_TRAILER_SIZE);
            break;
        default:
            (void)wmr_sig_sign(&k, buf, len, sizeof buf, link,
                               wmr_sig_timestamp((uint16_t)(epoch - 1u), counter + 1u));
            break;
        }
        const size_t flen = kind == 6u ? old_len : len;
        sent[kind]++;
        accepted[kind] += wmr_sig_verify(&v, buf, flen, &buf[flen]) == WMR_SIG_ACCEPTED;

        /* the real host: one valid frame after every forgery, which becomes the next replay */
        const size_t vlen = 8u + rng() % (FRAME_MAX - 8u + 1u);
        fill(old, vlen);
        counter++;
        (void)wmr_sig_sign(&k, old, vlen, sizeof old, 0u, wmr_sig_timestamp(epoch, counter));
        old_len = vlen;
        valid_sent++;
        valid_accepted += wmr_sig_verify(&v, old, vlen, &old[vlen]) == WMR_SIG_ACCEPTED;
        /* link 1 must move too, or a forged link-1 counter could never be "not yet seen" */
        if (wmr_sig_last_counter(&v, 1u) < counter) {
            uint8_t one[8 + WMR_SIG_TRAILER_SIZE];
            fill(one, 8u);
            (void)wmr_sig_sign(&k, one, 8u, sizeof one, 1u, wmr_sig_timestamp(epoch, counter));
            valid_sent++;
            valid_accepted += wmr_sig_verify(&v, one, 8u, &one[8]) == WMR_SIG_ACCEPTED;
        }
    }
    for (unsigned kind = 0u; kind < KINDS; kind++) {
        printf("%s %lu %lu\n", names[kind], sent[kind], accepted[kind]);
    }
    printf("valid %lu %lu\n", valid_sent, valid_accepted);
    printf("stats accepted=%" PRIu32 " bad_tag=%" PRIu32 " old_epoch=%" PRIu32 " replayed=%" PRIu32
           " no_link_slot=%" PRIu32 "\n",
           v.stats.accepted, v.stats.bad_tag, v.stats.old_epoch, v.stats.replayed,
           v.stats.no_link_slot);
    return 0;
}
