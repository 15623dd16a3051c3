/* Bench of the signed link's verification (issue 15): hal_cycles() around wmr_sig_verify on
 * the signed bytes (header and payload) of a VELOCITY_CMD (the 10 Hz command, 12 bytes) and of a
 * full REF_POSES (the largest signed message, 230 bytes), each with a fresh counter so every one
 * is accepted; the same frames with one bit flipped (a forger's frame: must be refused, and costs
 * what a real one does); signing one command; and, as the baseline the MAC was chosen against,
 * MAVLink 2's truncated SHA-256(key || frame || link_id || timestamp) on the same frames.
 * The payload bytes are arbitrary: the MAC's cost depends on their length only. Prints one line:
 *
 *   signbench runs=.. cycles_hz=.. verify_cmd_mean=.. verify_cmd_max=.. verify_ref_mean=..
 *             forged_cmd_mean=.. sign_cmd_mean=.. sha_cmd_mean=.. sha_ref_mean=.. accepted=..
 *             refused=.. checksum=..
 *
 * then echoes bytes (so a caller knows it is alive). */
#include <stdint.h>
#include <string.h>

#include "app.h"
#include "bench_idle.h"
#include "hal.h"
#include "sha256_ref.h"
#include "text.h"
#include "wmr_frame.h"
#include "wmr_sign.h"

#define BENCH_RUNS 500u
#define CMD_PAYLOAD 8u    /* VELOCITY_CMD: u, w as f32 */
#define REF_PAYLOAD 226u  /* REF_POSES with 11 samples */

typedef struct {
    uint64_t sum;
    uint32_t max;
} cost_t;

static void cost_add(cost_t *c, uint32_t cycles)
{
    c->sum += cycles;
    c->max = cycles > c->max ? cycles : c->max;
}

/* What a signature covers: the header and payload (the CRC follows the trailer, wmr_frame.h). */
static size_t make_frame(uint8_t *buf, uint8_t msg_id, size_t payload_len, uint8_t seed)
{
    buf[0] = (uint8_t)WMR_PROTOCOL_VERSION;
    buf[1] = seed;
    buf[2] = msg_id;
    buf[3] = (uint8_t)payload_len;
    for (size_t i = 0u; i < payload_len; i++) {
        buf[WMR_HEADER_SIZE + i] = (uint8_t)(seed + 31u * i);
    }
    return WMR_HEADER_SIZE + payload_len;
}

/* MAVLink 2's signature: SHA-256(key || frame || link_id || timestamp), first 6 bytes. */
static bool sha_verify(const uint8_t key[WMR_SIG_KEY_SIZE], const uint8_t *frame, size_t len,
                       const uint8_t trailer[WMR_SIG_TRAILER_SIZE])
{
    sha256_ref_t s;
    uint8_t digest[32];
    sha256_ref_init(&s);
    sha256_ref_update(&s, key, WMR_SIG_KEY_SIZE);
    sha256_ref_update(&s, frame, len);
    sha256_ref_update(&s, trailer, 1u + WMR_SIG_TIMESTAMP_SIZE);
    sha256_ref_final(&s, digest);
    return wmr_ct_equal(digest, &trailer[1u + WMR_SIG_TIMESTAMP_SIZE], WMR_SIG_TAG_SIZE);
}

static size_t field_uint(char *line, size_t len, size_t cap, const char *name, uint32_t v)
{
    len = text_append(line, len, cap, name);
    return text_append_uint(line, len, cap, v);
}

int app_main(void)
{
    static const uint8_t key[WMR_SIG_KEY_SIZE] = {
        0x3b, 0x91, 0x0e, 0x57, 0xc2, 0x6d, 0xa4, 0x18, 0xf0, 0x29, 0x7e, 0xb5, 0x44, 0xd3, 0x8a, 0x61,
        0x0c, 0xe7, 0x52, 0x9f, 0x36, 0xbb, 0x05, 0x78, 0xcd, 0x13, 0xa0, 0x6e, 0xf9, 0x24, 0x87, 0x4a};
    static wmr_sig_verifier_t verifier;
    wmr_sig_verifier_init(&verifier, key, 1u);
    cost_t verify_cmd = {0u, 0u}, verify_ref = {0u, 0u}, forged_cmd = {0u, 0u};
    cost_t sign_cmd = {0u, 0u}, sha_cmd = {0u, 0u}, sha_ref = {0u, 0u};
    uint32_t accepted = 0u, refused = 0u, checksum = 0u, counter = 0u;
    uint8_t cmd[WMR_FRAME_RAW_MAX + WMR_SIG_TRAILER_SIZE];
    uint8_t ref[WMR_FRAME_RAW_MAX + WMR_SIG_TRAILER_SIZE];
    for (uint32_t r = 0u; r < BENCH_RUNS; r++) {
        hal_watchdog_kick();
        const size_t cmd_len = make_frame(cmd, 0x11u, CMD_PAYLOAD, (uint8_t)r);
        const size_t ref_len = make_frame(ref, 0x14u, REF_PAYLOAD, (uint8_t)(r + 7u));

        uint32_t begin = hal_cycles();
        (void)wmr_sig_sign(&verifier.key, cmd, cmd_len, sizeof cmd, 0u,
                           wmr_sig_timestamp(1u, ++counter));
        cost_add(&sign_cmd, hal_cycles() - begin);
        (void)wmr_sig_sign(&verifier.key, ref, ref_len, sizeof ref, 0u,
                           wmr_sig_timestamp(1u, ++counter));
        /* the command is signed with the lower counter: verify it after a copy of the bigger */
        uint8_t cmd_copy[sizeof cmd];
        memcpy(cmd_copy, cmd, cmd_len + WMR_SIG_TRAILER_SIZE);
        (void)wmr_sig_sign(&verifier.key, cmd, cmd_len, sizeof cmd, 0u,
                           wmr_sig_timestamp(1u, ++counter));

        uint8_t forged[sizeof cmd];
        memcpy(forged, cmd, cmd_len + WMR_SIG_TRAILER_SIZE);
        forged[WMR_HEADER_SIZE + r % CMD_PAYLOAD] ^= (uint8_t)(1u << (r % 8u));
        begin = hal_cycles();
        const wmr_sig_verdict_t f = wmr_sig_verify(&verifier, forged, cmd_len, &forged[cmd_len]);
        cost_add(&forged_cmd, hal_cycles() - begin);
        refused += (uint32_t)(f != WMR_SIG_ACCEPTED);

        begin = hal_cycles();
        const wmr_sig_verdict_t a = wmr_sig_verify(&verifier, ref, ref_len, &ref[ref_len]);
        cost_add(&verify_ref, hal_cycles() - begin);
        begin = hal_cycles();
        const wmr_sig_verdict_t b = wmr_sig_verify(&verifier, cmd, cmd_len, &cmd[cmd_len]);
        cost_add(&verify_cmd, hal_cycles() - begin);
        accepted += (uint32_t)(a == WMR_SIG_ACCEPTED) + (uint32_t)(b == WMR_SIG_ACCEPTED);
        refused += (uint32_t)(wmr_sig_verify(&verifier, cmd_copy, cmd_len, &cmd_copy[cmd_len]) ==
                              WMR_SIG_REPLAYED); /* older counter: a replay */

        begin = hal_cycles();
        checksum += (uint32_t)sha_verify(key, cmd, cmd_len, &cmd[cmd_len]);
        cost_add(&sha_cmd, hal_cycles() - begin);
        begin = hal_cycles();
        checksum += (uint32_t)sha_verify(key, ref, ref_len, &ref[ref_len]);
        cost_add(&sha_ref, hal_cycles() - begin);
        checksum += cmd[cmd_len + WMR_SIG_TRAILER_SIZE - 1u];
    }

    char line[400];
    size_t len = field_uint(line, 0u, sizeof line, "signbench runs=", BENCH_RUNS);
    len = field_uint(line, len, sizeof line, " cycles_hz=", hal_cycles_hz());
    len = field_uint(line, len, sizeof line, " verify_cmd_mean=", (uint32_t)(verify_cmd.sum / BENCH_RUNS));
    len = field_uint(line, len, sizeof line, " verify_cmd_max=", verify_cmd.max);
    len = field_uint(line, len, sizeof line, " verify_ref_mean=", (uint32_t)(verify_ref.sum / BENCH_RUNS));
    len = field_uint(line, len, sizeof line, " forged_cmd_mean=", (uint32_t)(forged_cmd.sum / BENCH_RUNS));
    len = field_uint(line, len, sizeof line, " sign_cmd_mean=", (uint32_t)(sign_cmd.sum / BENCH_RUNS));
    len = field_uint(line, len, sizeof line, " sha_cmd_mean=", (uint32_t)(sha_cmd.sum / BENCH_RUNS));
    len = field_uint(line, len, sizeof line, " sha_ref_mean=", (uint32_t)(sha_ref.sum / BENCH_RUNS));
    len = field_uint(line, len, sizeof line, " accepted=", accepted);
    len = field_uint(line, len, sizeof line, " refused=", refused);
    len = field_uint(line, len, sizeof line, " checksum=", checksum);
    len = text_append(line, len, sizeof line, "\r\n");
    (void)hal_port_write(HAL_PORT_LINK, (const uint8_t *)line, len);
    return bench_idle_echo();
}
