#include "wmr_link_auth.h"

#include <string.h>

void wmr_link_auth_init(wmr_link_auth_t *a, const wmr_key_block_t *kb, bool fresh_epoch)
{
    memset(a, 0, sizeof *a);
    a->key_set = kb->key_set;
    a->locked = kb->key_set && !fresh_epoch;
    a->notice_armed = true;
    if (kb->key_set) {
        wmr_sig_verifier_init(&a->verifier, kb->key, kb->epoch);
    }
}

static void saturating_inc(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        (*c)++;
    }
}

static void count(wmr_link_auth_t *a, uint32_t *c)
{
    saturating_inc(c);
    saturating_inc(&a->counts.dropped);
}

wmr_auth_result_t wmr_link_auth_check(wmr_link_auth_t *a, bool must_be_signed, const uint8_t *raw,
                                      size_t raw_len, const uint8_t *trailer)
{
    if (!a->key_set) {
        if (trailer != NULL) {
            count(a, &a->counts.bad_frames);
            return WMR_AUTH_DROP_BAD;
        }
        return WMR_AUTH_PASS;
    }
    if (trailer == NULL) {
        if (must_be_signed) {
            count(a, &a->counts.unsigned_frames);
            return WMR_AUTH_DROP_UNSIGNED;
        }
        return WMR_AUTH_PASS;
    }
    if (a->locked) {
        count(a, &a->counts.locked_frames);
        return WMR_AUTH_DROP_LOCKED;
    }
    switch (wmr_sig_verify(&a->verifier, raw, raw_len, trailer)) {
    case WMR_SIG_ACCEPTED:
        return WMR_AUTH_PASS;
    case WMR_SIG_OLD_EPOCH:
    case WMR_SIG_REPLAYED:
        count(a, &a->counts.replayed_frames);
        return WMR_AUTH_DROP_REPLAY;
    case WMR_SIG_BAD_TAG:
    case WMR_SIG_NO_LINK_SLOT:
    default:
        count(a, &a->counts.bad_frames);
        return WMR_AUTH_DROP_BAD;
    }
}

bool wmr_link_auth_notice(wmr_link_auth_t *a, uint32_t now_ms)
{
    if (!a->notice_armed && (uint32_t)(now_ms - a->last_notice_ms) < WMR_AUTH_NOTICE_MS) {
        return false;
    }
    a->notice_armed = false;
    a->last_notice_ms = now_ms;
    return true;
}

wmr_provision_result_t wmr_link_auth_provision(wmr_link_auth_t *a, wmr_key_block_t *kb,
                                               const uint8_t *new_key, bool at_rest,
                                               bool signed_ok)
{
    if (!at_rest) {
        return WMR_PROVISION_MOVING;
    }
    if (kb->key_set && !signed_ok) {
        return WMR_PROVISION_UNSIGNED;
    }
    if (new_key != NULL) {
        uint8_t any = 0u;
        for (unsigned i = 0u; i < WMR_SIG_KEY_SIZE; i++) {
            any |= new_key[i];
        }
        if (any == 0u) {
            return WMR_PROVISION_WEAK_KEY;
        }
    }
    const wmr_auth_counts_t counts = a->counts;
    memset(kb, 0, sizeof *kb);
    if (new_key != NULL) {
        kb->key_set = true;
        memcpy(kb->key, new_key, WMR_SIG_KEY_SIZE);
    }
    wmr_link_auth_init(a, kb, true);
    a->counts = counts; /* the drop counters run on across keys */
    return WMR_PROVISION_DONE;
}

uint32_t wmr_link_auth_dropped(const wmr_link_auth_t *a)
{
    return a->counts.dropped;
}
