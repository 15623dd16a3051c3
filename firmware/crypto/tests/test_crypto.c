/* Unit tests of firmware/crypto under ASan/UBSan: BLAKE2s on the published vectors (RFC 7693
 * appendix B, the reference implementation's keyed KAT), the signer and verifier (tags, every
 * verdict, link slots), the key block. The comparison with hashlib on random inputs is in
 * tests/crypto (pytest, through crypto_driver). */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "signbench/sha256_ref.h"
#include "wmr_blake2s.h"
#include "wmr_key_block.h"
#include "wmr_link_auth.h"
#include "wmr_sign.h"

static bool digest_is(const uint8_t *got, const char *hex, size_t n)
{
    for (size_t i = 0u; i < n; i++) {
        unsigned byte = 0u;
        if (sscanf(&hex[2u * i], "%2x", &byte) != 1 || got[i] != (uint8_t)byte) {
            return false;
        }
    }
    return true;
}

static void hash(const uint8_t *key, size_t keylen, const uint8_t *msg, size_t len, size_t outlen,
                 uint8_t *out)
{
    wmr_blake2s_t s;
    CHECK(wmr_blake2s_init(&s, outlen, key, keylen, NULL));
    wmr_blake2s_update(&s, msg, len);
    wmr_blake2s_final(&s, out);
}

static void test_vectors(void)
{
    uint8_t out[32];
    hash(NULL, 0u, (const uint8_t *)"abc", 3u, 32u, out); /* RFC 7693 appendix B */
    CHECK(digest_is(out, "508c5e8c327c14e2e1a72ba34eeb452f37458b209ed63a294d999b4c86675982", 32u));
    hash(NULL, 0u, NULL, 0u, 32u, out);
    CHECK(digest_is(out, "69217a3079908094e11121d042354a7c1f55b6482ca1a51e1b250dfd1ed0eef9", 32u));
    /* blake2s-kat.txt: key 00..1f, message 00..(n-1) */
    uint8_t key[32], msg[256];
    for (unsigned i = 0u; i < sizeof key; i++) {
        key[i] = (uint8_t)i;
    }
    for (unsigned i = 0u; i < sizeof msg; i++) {
        msg[i] = (uint8_t)i;
    }
    hash(key, 32u, msg, 0u, 32u, out);
    CHECK(digest_is(out, "48a8997da407876b3d79c0d92325ad3b89cbb754d86ab71aee047ad345fd2c49", 32u));
    hash(key, 32u, msg, 1u, 32u, out);
    CHECK(digest_is(out, "40d15fee7c328830166ac3f918650f807e7e01e177258cdc0a39b11f598066f1", 32u));
    hash(key, 32u, msg, 255u, 32u, out);
    CHECK(digest_is(out, "3fb735061abc519dfe979e54c1ee5bfad0a9d858b3315bad34bde999efd724dd", 32u));

    /* the same bytes in uneven pieces, and through prekey, give the same digest */
    uint8_t once[32], pieces[32], pre[32];
    hash(key, 32u, msg, 200u, 32u, once);
    wmr_blake2s_t s;
    CHECK(wmr_blake2s_init(&s, 32u, key, 32u, NULL));
    wmr_blake2s_update(&s, msg, 63u);
    wmr_blake2s_update(&s, &msg[63], 1u);
    wmr_blake2s_update(&s, &msg[64], 0u);
    wmr_blake2s_update(&s, &msg[64], 136u);
    wmr_blake2s_final(&s, pieces);
    CHECK(memcmp(once, pieces, 32u) == 0);
    CHECK(wmr_blake2s_init(&s, 32u, key, 32u, NULL));
    wmr_blake2s_prekey(&s);
    wmr_blake2s_update(&s, msg, 200u);
    wmr_blake2s_final(&s, pre);
    CHECK(memcmp(once, pre, 32u) == 0);

    /* bad lengths are refused */
    CHECK(!wmr_blake2s_init(&s, 0u, NULL, 0u, NULL));
    CHECK(!wmr_blake2s_init(&s, 33u, NULL, 0u, NULL));
    CHECK(!wmr_blake2s_init(&s, 32u, key, 33u, NULL));
    CHECK(!wmr_blake2s_init(&s, 32u, NULL, 4u, NULL));

    CHECK(wmr_ct_equal(key, key, 32u));
    CHECK(!wmr_ct_equal(key, msg + 1, 32u));
}

static void test_sign_verify(void)
{
    uint8_t key[WMR_SIG_KEY_SIZE], other[WMR_SIG_KEY_SIZE];
    for (unsigned i = 0u; i < WMR_SIG_KEY_SIZE; i++) {
        key[i] = (uint8_t)(0xA0u + i);
        other[i] = key[i];
    }
    other[31] ^= 1u;
    /* ESTOP engage, seq 0 (protocol/README.md) */
    const uint8_t estop[8] = {0x01, 0x00, 0x10, 0x00, 0x3C, 0x24, 0x9D, 0xF5};
    uint8_t buf[8 + WMR_SIG_TRAILER_SIZE];
    wmr_sig_key_t k;
    wmr_sig_key_init(&k, key);
    memcpy(buf, estop, sizeof estop);
    CHECK(wmr_sig_sign(&k, buf, 8u, sizeof buf - 1u, 0u, 1u) == 0u); /* no room */
    CHECK(wmr_sig_sign(&k, buf, 8u, sizeof buf, 0u, WMR_SIG_TIMESTAMP_MAX + 1u) == 0u);
    const uint64_t ts = wmr_sig_timestamp(7u, 1u);
    CHECK(ts == 0x700000001ull);
    CHECK(wmr_sig_sign(&k, buf, 8u, sizeof buf, 3u, ts) == sizeof buf);
    CHECK(buf[8] == 3u && buf[9] == 1u && buf[13] == 7u && buf[14] == 0u);

    wmr_sig_verifier_t v;
    wmr_sig_verifier_init(&v, key, 7u);
    CHECK(wmr_sig_verify(&v, buf, 8u, &buf[8]) == WMR_SIG_ACCEPTED);
    CHECK(wmr_sig_last_counter(&v, 3u) == 1u);
    CHECK(wmr_sig_verify(&v, buf, 8u, &buf[8]) == WMR_SIG_REPLAYED);
    /* every single-bit flip of frame or trailer is refused */
    unsigned refused = 0u;
    for (unsigned bit = 0u; bit < 8u * sizeof buf; bit++) {
        uint8_t bad[sizeof buf];
        memcpy(bad, buf, sizeof buf);
        bad[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        refused += wmr_sig_verify(&v, bad, 8u, &bad[8]) != WMR_SIG_ACCEPTED;
    }
    CHECK(refused == 8u * sizeof buf);
    CHECK(v.stats.accepted == 1u && v.stats.replayed == 1u);
    CHECK(v.stats.bad_tag == 8u * sizeof buf);

    /* a wrong key; an old epoch; a newer counter is accepted; link slots */
    wmr_sig_verifier_t w;
    wmr_sig_verifier_init(&w, other, 7u);
    CHECK(wmr_sig_verify(&w, buf, 8u, &buf[8]) == WMR_SIG_BAD_TAG);
    wmr_sig_verifier_init(&w, key, 8u);
    CHECK(wmr_sig_verify(&w, buf, 8u, &buf[8]) == WMR_SIG_OLD_EPOCH);
    CHECK(w.stats.old_epoch == 1u && w.stats.accepted == 0u);
    CHECK(wmr_sig_sign(&k, buf, 8u, sizeof buf, 3u, wmr_sig_timestamp(7u, 2u)) == sizeof buf);
    CHECK(wmr_sig_verify(&v, buf, 8u, &buf[8]) == WMR_SIG_ACCEPTED);
    for (uint8_t link = 10u; link < 10u + WMR_SIG_LINKS; link++) {
        CHECK(wmr_sig_sign(&k, buf, 8u, sizeof buf, link, wmr_sig_timestamp(7u, 5u)) ==
              sizeof buf);
        const wmr_sig_verdict_t got = wmr_sig_verify(&v, buf, 8u, &buf[8]);
        /* link 3 holds one slot already */
        CHECK(got == (link < 10u + WMR_SIG_LINKS - 1u ? WMR_SIG_ACCEPTED : WMR_SIG_NO_LINK_SLOT));
    }
    CHECK(wmr_sig_last_counter(&v, 3u) == 2u && wmr_sig_last_counter(&v, 99u) == 0u);
}

static void test_key_block(void)
{
    wmr_key_block_t kb, back;
    memset(&kb, 0, sizeof kb);
    kb.key_set = true;
    kb.epoch = 0x1234u;
    for (unsigned i = 0u; i < WMR_SIG_KEY_SIZE; i++) {
        kb.key[i] = (uint8_t)(i * 7u);
    }
    uint8_t img[WMR_KEY_BLOCK_SIZE];
    wmr_key_block_encode(&kb, img);
    CHECK(memcmp(img, "WMRK", 4u) == 0 && img[4] == 1u && img[5] == 1u);
    CHECK(img[6] == 0x34u && img[7] == 0x12u);
    CHECK(wmr_key_block_decode(&back, img));
    CHECK(back.key_set && back.epoch == 0x1234u && memcmp(back.key, kb.key, 32u) == 0);
    unsigned refused = 0u;
    for (unsigned bit = 0u; bit < 8u * sizeof img; bit++) {
        uint8_t bad[sizeof img];
        memcpy(bad, img, sizeof img);
        bad[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        refused += !wmr_key_block_decode(&back, bad);
        CHECK(!back.key_set || memcmp(back.key, kb.key, 32u) != 0 ||
              wmr_key_block_decode(&back, bad));
    }
    CHECK(refused == 8u * sizeof img);
    uint8_t erased[WMR_KEY_BLOCK_SIZE];
    memset(erased, 0xFF, sizeof erased);
    CHECK(!wmr_key_block_decode(&back, erased) && !back.key_set);

    CHECK(wmr_key_block_next_boot(&kb) && kb.epoch == 0x1235u);
    kb.epoch = WMR_KEY_EPOCH_LAST - 1u;
    CHECK(wmr_key_block_next_boot(&kb) && kb.epoch == WMR_KEY_EPOCH_LAST);
    CHECK(!wmr_key_block_next_boot(&kb) && kb.epoch == WMR_KEY_EPOCH_LAST);
    kb.key_set = false;
    kb.epoch = 3u;
    CHECK(!wmr_key_block_next_boot(&kb) && kb.epoch == 3u);
}

/* the bench's SHA-256 baseline (app/signbench) is a correct SHA-256: FIPS 180-4 examples */
static void test_sha256_baseline(void)
{
    static const char two_blocks[] = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    uint8_t out[32];
    sha256_ref_t s;
    sha256_ref_init(&s);
    sha256_ref_update(&s, (const uint8_t *)"abc", 3u);
    sha256_ref_final(&s, out);
    CHECK(digest_is(out, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", 32u));
    sha256_ref_init(&s);
    sha256_ref_update(&s, (const uint8_t *)two_blocks, 20u);
    sha256_ref_update(&s, (const uint8_t *)two_blocks + 20, sizeof two_blocks - 21u);
    sha256_ref_final(&s, out);
    CHECK(digest_is(out, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1", 32u));
}

static void test_link_auth(void)
{
    const uint8_t raw[8] = {0x01, 0x05, 0x11, 0x00, 0xAA, 0xBB, 0xCC, 0xDD};
    uint8_t signed_frame[8 + WMR_SIG_TRAILER_SIZE];
    wmr_key_block_t kb;
    memset(&kb, 0, sizeof kb);
    for (unsigned i = 0u; i < WMR_SIG_KEY_SIZE; i++) {
        kb.key[i] = (uint8_t)(3u * i + 1u);
    }
    wmr_sig_key_t k;
    wmr_sig_key_init(&k, kb.key);
    memcpy(signed_frame, raw, sizeof raw);

    /* no key: unsigned frames pass, signed ones are dropped */
    wmr_link_auth_t a;
    wmr_link_auth_init(&a, &kb, false);
    (void)wmr_sig_sign(&k, signed_frame, 8u, sizeof signed_frame, 0u, wmr_sig_timestamp(0u, 1u));
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, NULL) == WMR_AUTH_PASS);
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &signed_frame[8]) == WMR_AUTH_DROP_BAD);

    /* a key, epoch 5 */
    kb.key_set = true;
    kb.epoch = 5u;
    wmr_link_auth_init(&a, &kb, true);
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, NULL) == WMR_AUTH_DROP_UNSIGNED);
    CHECK(wmr_link_auth_check(&a, false, raw, 8u, NULL) == WMR_AUTH_PASS); /* a query */
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &signed_frame[8]) == WMR_AUTH_DROP_REPLAY);
    (void)wmr_sig_sign(&k, signed_frame, 8u, sizeof signed_frame, 0u, wmr_sig_timestamp(5u, 1u));
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &signed_frame[8]) == WMR_AUTH_PASS);
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &signed_frame[8]) == WMR_AUTH_DROP_REPLAY);
    (void)wmr_sig_sign(&k, signed_frame, 8u, sizeof signed_frame, 0u, wmr_sig_timestamp(5u, 2u));
    uint8_t other_raw[8];
    memcpy(other_raw, raw, sizeof other_raw);
    other_raw[5] ^= 1u; /* the trailer was made for raw, not for this */
    CHECK(wmr_link_auth_check(&a, true, other_raw, 8u, &signed_frame[8]) == WMR_AUTH_DROP_BAD);
    CHECK(wmr_link_auth_check(&a, false, raw, 8u, &signed_frame[8]) == WMR_AUTH_PASS);
    CHECK(a.counts.unsigned_frames == 1u && a.counts.replayed_frames == 2u && a.counts.bad_frames == 1u);
    CHECK(wmr_link_auth_dropped(&a) == 4u);

    /* used-up epochs: signed frames are refused, even good ones */
    wmr_link_auth_init(&a, &kb, false);
    (void)wmr_sig_sign(&k, signed_frame, 8u, sizeof signed_frame, 0u, wmr_sig_timestamp(5u, 9u));
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &signed_frame[8]) == WMR_AUTH_DROP_LOCKED);
    CHECK(a.counts.locked_frames == 1u);

    /* at most one notice per WMR_AUTH_NOTICE_MS, whatever the clock's wrap */
    wmr_link_auth_init(&a, &kb, true);
    CHECK(wmr_link_auth_notice(&a, 0xFFFFFF00u));
    CHECK(!wmr_link_auth_notice(&a, 0xFFFFFF00u + 1u));
    CHECK(!wmr_link_auth_notice(&a, 0xFFFFFF00u + WMR_AUTH_NOTICE_MS - 1u));
    CHECK(wmr_link_auth_notice(&a, 0xFFFFFF00u + WMR_AUTH_NOTICE_MS));
    unsigned notices = 0u;
    for (uint32_t t = 0u; t < 10000u; t++) { /* a forger's 1,000 frames/s for 10 s */
        notices += wmr_link_auth_notice(&a, 0xFFFFFF00u + 2u * WMR_AUTH_NOTICE_MS + t);
    }
    CHECK(notices == 10u);
    a.counts.bad_frames = UINT32_MAX;
    a.counts.dropped = UINT32_MAX - 1u;
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &signed_frame[8]) == WMR_AUTH_PASS);
    (void)wmr_link_auth_check(&a, true, other_raw, 8u, &signed_frame[8]);
    CHECK(a.counts.bad_frames == UINT32_MAX && wmr_link_auth_dropped(&a) == UINT32_MAX);
    (void)wmr_link_auth_check(&a, true, other_raw, 8u, &signed_frame[8]);
    CHECK(a.counts.bad_frames == UINT32_MAX && wmr_link_auth_dropped(&a) == UINT32_MAX);
}

static void test_provision(void)
{
    uint8_t k1[WMR_SIG_KEY_SIZE], k2[WMR_SIG_KEY_SIZE], zero[WMR_SIG_KEY_SIZE];
    memset(zero, 0, sizeof zero);
    for (unsigned i = 0u; i < WMR_SIG_KEY_SIZE; i++) {
        k1[i] = (uint8_t)(i + 1u);
        k2[i] = (uint8_t)(200u - i);
    }
    const uint8_t raw[8] = {0x01, 0x02, 0x11, 0x00, 1, 2, 3, 4};
    uint8_t buf[8 + WMR_SIG_TRAILER_SIZE];
    memcpy(buf, raw, sizeof raw);
    wmr_key_block_t kb;
    memset(&kb, 0, sizeof kb);
    wmr_link_auth_t a;
    wmr_link_auth_init(&a, &kb, false);
    /* first key: unsigned is fine, but never while moving, never all zero */
    CHECK(wmr_link_auth_provision(&a, &kb, k1, false, false) == WMR_PROVISION_MOVING && !kb.key_set);
    CHECK(wmr_link_auth_provision(&a, &kb, zero, true, false) == WMR_PROVISION_WEAK_KEY && !kb.key_set);
    CHECK(wmr_link_auth_provision(&a, &kb, k1, true, false) == WMR_PROVISION_DONE);
    CHECK(kb.key_set && kb.epoch == 0u && memcmp(kb.key, k1, sizeof k1) == 0);
    /* the gate now wants k1 at epoch 0 */
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, NULL) == WMR_AUTH_DROP_UNSIGNED);
    wmr_sig_key_t s1;
    wmr_sig_key_init(&s1, k1);
    (void)wmr_sig_sign(&s1, buf, 8u, sizeof buf, 0u, wmr_sig_timestamp(0u, 1u));
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &buf[8]) == WMR_AUTH_PASS);
    /* rotation: unsigned refused, signed with the old key accepted; then the old key is dead */
    CHECK(wmr_link_auth_provision(&a, &kb, k2, true, false) == WMR_PROVISION_UNSIGNED);
    CHECK(memcmp(kb.key, k1, sizeof k1) == 0);
    CHECK(wmr_link_auth_provision(&a, &kb, k2, false, true) == WMR_PROVISION_MOVING);
    CHECK(wmr_link_auth_provision(&a, &kb, k2, true, true) == WMR_PROVISION_DONE);
    CHECK(memcmp(kb.key, k2, sizeof k2) == 0 && kb.epoch == 0u);
    (void)wmr_sig_sign(&s1, buf, 8u, sizeof buf, 0u, wmr_sig_timestamp(0u, 2u));
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, &buf[8]) == WMR_AUTH_DROP_BAD);
    CHECK(a.counts.unsigned_frames == 1u && a.counts.bad_frames == 1u); /* kept across keys */
    /* revocation by the key holder: back to an unsigned robot */
    CHECK(wmr_link_auth_provision(&a, &kb, NULL, true, true) == WMR_PROVISION_DONE && !kb.key_set);
    CHECK(wmr_link_auth_check(&a, true, raw, 8u, NULL) == WMR_AUTH_PASS);
}

int main(void)
{
    test_link_auth();
    test_provision();
    test_vectors();
    test_sha256_baseline();
    test_sign_verify();
    test_key_block();
    return check_summary("crypto unit tests");
}
