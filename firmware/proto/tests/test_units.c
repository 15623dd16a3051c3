/* C unit tests of the wmr codec (built natively under ASan/UBSan by `make test`). */
#include <string.h>

#include "check.h" /* the one C check harness (firmware/tests/check.[ch]) */
#include "wmr_proto.h"

/* The definition, one bit at a time: the word-wise, table-driven code must agree with it. */
static uint32_t crc32c_bitwise(uint32_t reg, const uint8_t *p, size_t n)
{
    size_t i;
    int b;
    for (i = 0; i < n; ++i) {
        reg ^= p[i];
        for (b = 0; b < 8; ++b) reg = (reg >> 1) ^ ((reg & 1u) ? 0x82F63B78u : 0u);
    }
    return reg;
}

static uint32_t lcg_next(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static void test_crc(void)
{
    const uint8_t check[] = "123456789";
    uint8_t buf[300];
    uint32_t seed = 7u;
    size_t n, off;
    CHECK(wmr_crc32c(check, 9) == 0xE3069283u);
    CHECK(wmr_crc32c(NULL, 0) == 0x00000000u);
    for (n = 0; n < sizeof buf; ++n) buf[n] = (uint8_t)lcg_next(&seed);
    /* every length and start offset (alignment) across the word loop and its tail */
    for (off = 0; off < 4; ++off) {
        for (n = 0; n + off <= sizeof buf; ++n) {
            CHECK(wmr_crc32c_update(0x12345678u, &buf[off], n) == crc32c_bitwise(0x12345678u, &buf[off], n));
        }
    }
}

/* COBS from its definition (blocks of up to 254 non-zero bytes, code = 1 + their count, an
 * implied zero after each block but a full one or the last), independent of wmr_cobs.c. */
static size_t cobs_reference(const uint8_t *in, size_t n, uint8_t *out)
{
    size_t i = 0, o = 0;
    for (;;) {
        size_t run = 0;
        while (i + run < n && in[i + run] != 0u && run < 254u) ++run;
        out[o++] = (uint8_t)(run + 1u);
        memcpy(&out[o], &in[i], run);
        o += run;
        i += run;
        if (run == 254u) {
            if (i == n) return o;
            continue; /* no implied zero */
        }
        if (i == n) return o;
        ++i; /* the zero */
    }
}

/* The in-place encoder (the frame encoder's) and wmr_cobs_encode against the definition on
 * inputs dense in zeros, sparse in zeros and without any, at every length and alignment. */
static void test_cobs_in_place(void)
{
    uint8_t in[260], expect[270], buf[270], enc_check[270];
    uint32_t seed = 99u;
    size_t n, off, i;
    unsigned density;
    for (density = 0; density < 4; ++density) {
        for (off = 0; off < 4; ++off) {
            for (n = 0; n <= WMR_COBS_IN_PLACE_MAX; ++n) {
                int e, g;
                for (i = 0; i < n; ++i) {
                    const uint32_t r = lcg_next(&seed);
                    const int zero = density == 0 ? 0 : (density == 3 ? (r & 1u) : (r % (density == 1 ? 40u : 5u)) == 0u);
                    in[i] = zero ? 0u : (uint8_t)(1u + (r >> 4) % 255u);
                }
                e = (int)cobs_reference(in, n, expect);
                CHECK(wmr_cobs_encode(in, n, enc_check, sizeof enc_check) == e &&
                      memcmp(enc_check, expect, (size_t)e) == 0);
                memset(buf, 0xAA, sizeof buf);
                if (n > 0) memcpy(&buf[off + 1u], in, n);
                g = wmr_cobs_encode_in_place(&buf[off], n);
                CHECK(g == (int)n + 1 && e == g && memcmp(&buf[off], expect, n + 1u) == 0);
                CHECK(buf[off + n + 1u] == 0xAAu); /* nothing written past the end */
            }
        }
    }
    CHECK(wmr_cobs_encode_in_place(buf, WMR_COBS_IN_PLACE_MAX + 1u) == WMR_COBS_E_BUFFER);
    CHECK(wmr_cobs_encode_in_place(NULL, 0) == WMR_COBS_E_BUFFER);
}

static void test_cobs(void)
{
    uint8_t in[600], enc[700], dec[700];
    size_t n;
    int e, d;
    /* Wikipedia's examples */
    {
        const uint8_t a[] = {0x00};
        const uint8_t ea[] = {0x01, 0x01};
        e = wmr_cobs_encode(a, 1, enc, sizeof enc);
        CHECK(e == 2 && memcmp(enc, ea, 2) == 0);
    }
    {
        const uint8_t a[] = {0x11, 0x22, 0x00, 0x33};
        const uint8_t ea[] = {0x03, 0x11, 0x22, 0x02, 0x33};
        e = wmr_cobs_encode(a, 4, enc, sizeof enc);
        CHECK(e == 5 && memcmp(enc, ea, 5) == 0);
    }
    for (n = 0; n < 254; ++n) in[n] = (uint8_t)(n + 1);
    e = wmr_cobs_encode(in, 254, enc, sizeof enc);
    CHECK(e == 255 && enc[0] == 0xFF);
    /* round trips over lengths around the block boundaries, with and without zeros */
    for (n = 0; n <= 600; ++n) {
        size_t i;
        for (i = 0; i < n; ++i) in[i] = (uint8_t)((i % 7 == 3 && n % 2) ? 0 : (i % 255) + 1);
        e = wmr_cobs_encode(in, n, enc, sizeof enc);
        CHECK(e > 0 && (size_t)e <= WMR_COBS_MAX_ENCODED(n));
        CHECK(memchr(enc, 0, (size_t)e) == NULL);
        d = wmr_cobs_decode(enc, (size_t)e, dec, sizeof dec);
        CHECK(d == (int)n && memcmp(in, dec, n) == 0);
        /* too small an output buffer is refused, never overrun */
        CHECK(wmr_cobs_encode(in, n, enc, (size_t)e - 1u) == WMR_COBS_E_BUFFER);
        if (n > 0) CHECK(wmr_cobs_decode(enc, (size_t)e, dec, n - 1u) == WMR_COBS_E_BUFFER);
    }
    {
        const uint8_t bad1[] = {0x03, 0x11};       /* block runs past the end */
        const uint8_t bad2[] = {0x03, 0x11, 0x00}; /* zero inside */
        CHECK(wmr_cobs_decode(bad1, 2, dec, sizeof dec) == WMR_COBS_E_MALFORMED);
        CHECK(wmr_cobs_decode(bad2, 3, dec, sizeof dec) == WMR_COBS_E_MALFORMED);
    }
}

static const wmr_frame_t *feed(wmr_decoder_t *dec, const uint8_t *p, size_t n, int *count)
{
    const wmr_frame_t *last = NULL;
    size_t i;
    for (i = 0; i < n; ++i) {
        const wmr_frame_t *f = wmr_decoder_feed_byte(dec, p[i]);
        if (f != NULL) {
            last = f;
            (*count)++;
        }
    }
    return last;
}

static void test_frames(void)
{
    wmr_decoder_t dec;
    uint8_t wire[WMR_FRAME_WIRE_MAX];
    uint8_t garbage[1000];
    wmr_telemetry_t t;
    wmr_msg_t back;
    const wmr_frame_t *f;
    int count = 0;
    int n;
    size_t i;

    memset(&t, 0, sizeof t);
    t.time_ms = 123456u;
    t.x_c = 1.5f;
    t.psi = -3.0f;
    t.mode = WMR_MODE_TRACK;
    t.fault_flags = WMR_FAULT_FLAGS_SPEED_LIMITED;
    n = wmr_pack_telemetry(&t, 42, wire, sizeof wire);
    /* 0x00, COBS bytes (no zero among them), 0x00 */
    CHECK(n > 2 && wire[0] == 0u && wire[n - 1] == 0u && memchr(&wire[1], 0, (size_t)n - 2u) == NULL);
    CHECK(wmr_pack_telemetry(&t, 42, wire, (size_t)n - 1u) == WMR_E_BUFFER);

    wmr_decoder_init(&dec, &wmr_protocol);
    for (i = 0; i < sizeof garbage; ++i) garbage[i] = (uint8_t)((i * 37u + 11u) & 0xFFu);
    (void)feed(&dec, garbage, sizeof garbage, &count);
    CHECK(count == 0);
    /* the garbage ends without delimiter: the frame's leading delimiter ends it, the frame lives */
    f = feed(&dec, wire, (size_t)n, &count);
    CHECK(count == 1 && f != NULL);
    if (f != NULL) {
        CHECK(f->seq == 42 && f->msg_id == WMR_MSG_TELEMETRY && f->version == WMR_PROTOCOL_VERSION);
        CHECK(wmr_msg_decode(f->msg_id, f->payload, f->payload_len, &back) == 0);
        CHECK(back.u.telemetry.time_ms == 123456u && back.u.telemetry.x_c == 1.5f &&
              back.u.telemetry.psi == -3.0f && back.u.telemetry.mode == WMR_MODE_TRACK);
    }
    CHECK(dec.stats.frames_ok == 1 && dec.stats.bytes_dropped > 0);

    /* a flipped bit is caught */
    wmr_decoder_init(&dec, &wmr_protocol);
    count = 0;
    wire[5] ^= 0x10u;
    (void)feed(&dec, wire, (size_t)n, &count);
    CHECK(count == 0 && dec.stats.frames_ok == 0);
    CHECK(dec.stats.crc_errors + dec.stats.malformed + dec.stats.unknown_msg == 1);

    /* other protocol version: dropped, except for the frozen VERSION message */
    {
        uint8_t payload[WMR_SIZE_VERSION];
        wmr_version_t v;
        int len;
        const wmr_msg_info_t *info = wmr_msg_info(WMR_MSG_VERSION);
        memset(&v, 0, sizeof v);
        v.protocol_version = 9;
        len = wmr_encode_version(&v, payload, sizeof payload);
        CHECK(len >= 0 && info != NULL);
        if (info != NULL && len >= 0) {
            wmr_decoder_init(&dec, &wmr_protocol);
            count = 0;
            n = wmr_frame_encode_raw(9, WMR_MSG_VERSION, 1, payload, (size_t)len, info->crc_extra,
                                     wire, sizeof wire);
            (void)feed(&dec, wire, (size_t)n, &count);
            CHECK(count == 1);
            info = wmr_msg_info(WMR_MSG_HEARTBEAT);
            n = wmr_frame_encode_raw(9, WMR_MSG_HEARTBEAT, 1, NULL, 0, info->crc_extra, wire,
                                     sizeof wire);
            (void)feed(&dec, wire, (size_t)n, &count);
            CHECK(count == 1 && dec.stats.version_errors == 1);
        }
    }

    /* an endless run without delimiter never overruns, then resynchronises */
    wmr_decoder_init(&dec, &wmr_protocol);
    count = 0;
    memset(garbage, 0xFF, sizeof garbage);
    (void)feed(&dec, garbage, sizeof garbage, &count);
    (void)feed(&dec, garbage, sizeof garbage, &count);
    n = wmr_pack_telemetry(&t, 1, wire, sizeof wire);
    (void)feed(&dec, wire, (size_t)n, &count);
    CHECK(count == 1 && dec.stats.malformed == 1 && dec.stats.bytes_dropped == 2000u);
    /* without its leading delimiter (the old framing) the frame would have been swallowed */
    (void)feed(&dec, garbage, 10u, &count);
    (void)feed(&dec, &wire[1], (size_t)n - 1u, &count);
    CHECK(count == 1 && dec.stats.malformed == 2);

    /* zero-length messages */
    {
        wmr_estop_t e;
        memset(&e, 0, sizeof e);
        n = wmr_pack_estop(&e, 0, wire, sizeof wire);
        CHECK(n == 11); /* delimiter + 8 raw bytes + 1 COBS + delimiter */
        wmr_decoder_init(&dec, &wmr_protocol);
        count = 0;
        f = feed(&dec, wire, (size_t)n, &count);
        CHECK(count == 1 && f != NULL && f->payload_len == 0u);
    }
}

static void test_params(void)
{
    wmr_params_t p;
    wmr_param_value_t pv;
    float v = 0.0f;
    wmr_params_defaults(&p);
    CHECK(p.kx == 4.0f && p.cmd_timeout_ms == 500u && p.nn_enable == 1u);
    /* the robot's parameters have no protocol default: 0 until generated/robot_params.h applies */
    CHECK(p.counts_per_rev == 0u && p.a == 0.0f &&
          wmr_param_find(WMR_PARAM_COUNTS_PER_REV)->default_from_robot == 1u &&
          wmr_param_find(WMR_PARAM_KX)->default_from_robot == 0u);
    CHECK(wmr_params_set(&p, WMR_PARAM_KX, 6.0f) == WMR_ERROR_CODE_BAD_RANGE && p.kx == 4.0f);
    CHECK(wmr_params_set(&p, WMR_PARAM_KX, 0.0f) == WMR_ERROR_CODE_BAD_RANGE);
    CHECK(wmr_params_set(&p, WMR_PARAM_KX, 2.0f) == WMR_ERROR_CODE_OK && p.kx == 2.0f);
    CHECK(wmr_params_set(&p, WMR_PARAM_COUNTS_PER_REV, 100.5f) == WMR_ERROR_CODE_BAD_RANGE);
    CHECK(wmr_params_set(&p, WMR_PARAM_COUNTS_PER_REV, 2048.0f) == WMR_ERROR_CODE_OK &&
          p.counts_per_rev == 2048u);
    CHECK(wmr_params_set(&p, 200, 1.0f) == WMR_ERROR_CODE_UNKNOWN_PARAM);
    CHECK(wmr_param_check(WMR_PARAM_NN_ENABLE, 2.0f) == WMR_ERROR_CODE_BAD_RANGE);
    {
        volatile float zero = 0.0f;
        CHECK(wmr_param_check(WMR_PARAM_KX, zero / zero) == WMR_ERROR_CODE_BAD_RANGE);
    }
    CHECK(wmr_params_get(&p, WMR_PARAM_COUNTS_PER_REV, &v) == WMR_ERROR_CODE_OK && v == 2048.0f);
    CHECK(wmr_params_describe(&p, WMR_PARAM_MRAC_MODE, &pv) == WMR_ERROR_CODE_OK);
    CHECK(pv.id == WMR_PARAM_MRAC_MODE && pv.count == WMR_PARAM_COUNT && pv.value == 1.0f &&
          pv.max == 2.0f && strncmp(pv.name, "mrac_mode", sizeof pv.name) == 0);
}

static void test_validate(void)
{
    wmr_hil_actuator_t a;
    wmr_telemetry_t t;
    uint8_t bad = 99;
    memset(&a, 0, sizeof a);
    a.duty_left = 1.0f;
    a.duty_right = -1.0f;
    CHECK(wmr_validate_hil_actuator(&a, &bad) == WMR_ERROR_CODE_OK);
    a.duty_right = -1.01f;
    CHECK(wmr_validate_hil_actuator(&a, &bad) == WMR_ERROR_CODE_BAD_RANGE && bad == 2);
    memset(&t, 0, sizeof t);
    t.mode = 7;
    CHECK(wmr_validate_telemetry(&t, &bad) == WMR_ERROR_CODE_BAD_MESSAGE);
    t.mode = 0;
    t.fault_flags = 0x80000000u;
    CHECK(wmr_validate_telemetry(&t, NULL) == WMR_ERROR_CODE_BAD_MESSAGE);
}

int main(void)
{
    test_crc();
    test_cobs();
    test_cobs_in_place();
    test_frames();
    test_params();
    test_validate();
    return check_summary("wmr proto unit tests");
}
