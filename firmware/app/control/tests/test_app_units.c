/* C unit tests of the application's pieces that pay for one: the streamed-reference buffer, the
 * on-board path scaling, the parameter store, and the state machine's tick rules. Built under
 * ASan/UBSan by tests/app/test_c_units.py; uses firmware/tests/check.h's macros. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "param_store.h"
#include "refbuf.h"
#include "robot_params.h"
#include "track_ref.h"
#include "wmr_crc32c.h"
#include "wmr_app.h"

static wmr_ref_poses_t batch(uint32_t first, uint8_t count, uint8_t final, float t0, float dt)
{
    wmr_ref_poses_t b;
    memset(&b, 0, sizeof b);
    b.first_index = first;
    b.count = count;
    b.final = final;
    for (uint8_t i = 0u; i < count && i < WMR_REF_POSES_SAMPLES_LEN; i++) {
        const float t = t0 + dt * (float)i;
        b.samples[i].t = t;
        b.samples[i].x_ref = 2.0f * t;
        b.samples[i].y_ref = -t;
        b.samples[i].x_ref_dot = 2.0f;
        b.samples[i].y_ref_dot = -1.0f;
    }
    return b;
}

static void test_refbuf(void)
{
    static wmr_refbuf_t buf;
    wmr_ref_sample_t s;
    uint8_t bad = 0u;
    wmr_refbuf_reset(&buf);
    CHECK(wmr_refbuf_sample(&buf, 0.0f, &s) == WMR_REF_EMPTY);

    wmr_ref_poses_t b = batch(0u, WMR_REF_POSES_SAMPLES_LEN, 0u, 0.0f, 0.5f); /* t = 0 .. 5 */
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_OK);
    b = batch(5u, 3u, 0u, 5.5f, 0.5f);
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_REF_SEQUENCE);
    b = batch(WMR_REF_POSES_SAMPLES_LEN, 3u, 0u, 5.0f, 0.5f); /* t = 5.0 repeats the last time */
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_BAD_RANGE && bad == 0u);
    b = batch(WMR_REF_POSES_SAMPLES_LEN, 3u, 0u, 5.5f, 0.5f);
    b.samples[2].y_ref = NAN;
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_BAD_RANGE && bad == 2u);
    CHECK(buf.count == WMR_REF_POSES_SAMPLES_LEN && buf.next_index == WMR_REF_POSES_SAMPLES_LEN); /* refused batches left no trace */

    /* interpolation, and the hold before the first sample */
    CHECK(wmr_refbuf_sample(&buf, -1.0f, &s) == WMR_REF_OK);
    CHECK_NEAR(s.x_ref, 0.0, 1e-7);
    CHECK(wmr_refbuf_sample(&buf, 1.2f, &s) == WMR_REF_OK);
    CHECK_NEAR(s.x_ref, 2.4, 1e-6);
    CHECK_NEAR(s.y_ref, -1.2, 1e-6);
    CHECK_NEAR(s.x_ref_dot, 2.0, 1e-7);
    CHECK(buf.count == 9u); /* samples at 0 and 0.5 s dropped: tau never goes back */

    /* fill to capacity: 9 stored + 11 per batch until it would overflow */
    uint32_t next = WMR_REF_POSES_SAMPLES_LEN;
    float t = 5.5f;
    wmr_error_code_t e = WMR_ERROR_CODE_OK;
    while (e == WMR_ERROR_CODE_OK) {
        b = batch(next, WMR_REF_POSES_SAMPLES_LEN, 0u, t, 0.5f);
        e = wmr_refbuf_push(&buf, &b, &bad);
        if (e == WMR_ERROR_CODE_OK) {
            next += WMR_REF_POSES_SAMPLES_LEN;
            t += 5.5f;
        }
    }
    CHECK(e == WMR_ERROR_CODE_REF_OVERFLOW);
    CHECK(buf.count <= WMR_REFBUF_CAPACITY && buf.count + WMR_REF_POSES_SAMPLES_LEN > WMR_REFBUF_CAPACITY);

    /* underrun past the newest sample (held, zero velocity), then the end of a final stream */
    const float newest = buf.last.t;
    CHECK(wmr_refbuf_sample(&buf, newest + 1.0f, &s) == WMR_REF_UNDERRUN);
    CHECK_NEAR(s.x_ref, 2.0f * newest, 1e-4);
    CHECK(s.x_ref_dot == 0.0f && s.y_ref_dot == 0.0f);
    b = batch(next, 1u, 1u, newest + 2.0f, 0.5f);
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_OK && buf.final);
    CHECK(wmr_refbuf_sample(&buf, newest + 1.5f, &s) == WMR_REF_OK);
    CHECK(wmr_refbuf_sample(&buf, newest + 2.0f, &s) == WMR_REF_ENDED);
    b = batch(next + 1u, 1u, 0u, newest + 3.0f, 0.5f);
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_REF_SEQUENCE); /* after final */
    b = batch(0u, 2u, 0u, 0.0f, 1.0f); /* first_index 0 restarts */
    CHECK(wmr_refbuf_push(&buf, &b, &bad) == WMR_ERROR_CODE_OK && buf.count == 2u && !buf.final);
}

static void test_track_ref(void)
{
    wmr_track_path_t c = {WMR_TRACK_PATH_CIRCLE, 2.0f, 0.5f, 0.0f, 0.0f, 0.0f, 0.0f};
    wmr_track_ref_t r = wmr_track_ref_eval(&c, 1.0f);
    CHECK_NEAR(r.x_ref, 2.0 * cos(0.5), 1e-6);
    CHECK_NEAR(r.y_ref, 2.0 * sin(0.5), 1e-6);
    CHECK_NEAR(r.x_ref_dot, -1.0 * sin(0.5), 1e-6); /* scale * rate */
    CHECK_NEAR(r.y_ref_dot, 1.0 * cos(0.5), 1e-6);
    CHECK_NEAR(r.psi_ref, atan2(cos(0.5), -sin(0.5)), 1e-6);

    wmr_track_path_t line = {WMR_TRACK_PATH_LINE, 0.0f, 0.0f, 0.5f, 2.0f, 0.0f, 0.0f};
    r = wmr_track_ref_eval(&line, 4.0f);
    CHECK_NEAR(r.x_ref, 2.0, 1e-6);
    CHECK_NEAR(r.y_ref, 4.0, 1e-6);
    CHECK_NEAR(r.x_ref_dot, 0.5, 1e-7);
    CHECK_NEAR(r.y_ref_dot, 1.0, 1e-7);

    wmr_track_path_t step = {WMR_TRACK_PATH_STEP, 0.5f, 0.0f, 0.2f, 0.0f, 10.0f, 20.0f};
    CHECK_NEAR(wmr_track_ref_eval(&step, 9.9f).y_ref, 0.0, 0.0);
    CHECK_NEAR(wmr_track_ref_eval(&step, 10.0f).y_ref, 0.5, 0.0);
    CHECK_NEAR(wmr_track_ref_eval(&step, 25.0f).y_ref, -0.5, 0.0);
    CHECK_NEAR(wmr_track_ref_eval(&step, 25.0f).x_ref, 5.0, 1e-6);

    wmr_track_path_t lem = {WMR_TRACK_PATH_LEMNISCATE, 3.0f, 2.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    r = wmr_track_ref_eval(&lem, 0.3f);
    CHECK_NEAR(r.x_ref, 3.0 * sin(0.6) * cos(0.6), 1e-6);
    CHECK_NEAR(r.y_ref, 3.0 * (0.5 * cos(0.6) - 0.5), 1e-6);
    CHECK_NEAR(r.x_ref_dot, 3.0 * 2.0 * cos(1.2), 1e-5);

    wmr_track_path_t streamed = {4u, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
    r = wmr_track_ref_eval(&streamed, 3.0f);
    CHECK(r.x_ref == 0.0f && r.y_ref == 0.0f && r.x_ref_dot == 0.0f);
}

static void test_param_store(void)
{
    wmr_params_t p;
    wmr_params_t q;
    uint8_t image[WMR_PARAM_STORE_SIZE];
    unsigned rejected = 99u;
    wmr_params_defaults(&p);
    wmr_robot_params_defaults(&p); /* as the firmware boots */
    CHECK(wmr_params_set(&p, WMR_PARAM_KX, 2.5f) == WMR_ERROR_CODE_OK);
    CHECK(wmr_params_set(&p, WMR_PARAM_COUNTS_PER_REV, 2048.0f) == WMR_ERROR_CODE_OK);
    wmr_param_store_encode(&p, image);
    wmr_params_defaults(&q);
    wmr_robot_params_defaults(&q); /* as the firmware boots */
    CHECK(wmr_param_store_decode(&q, image, &rejected) && rejected == 0u);
    CHECK(q.kx == 2.5f && q.counts_per_rev == 2048u && q.ky == p.ky);

    image[10] ^= 0x40u; /* a flipped bit: the CRC refuses the image, nothing changes */
    wmr_params_defaults(&q);
    wmr_robot_params_defaults(&q); /* as the firmware boots */
    CHECK(!wmr_param_store_decode(&q, image, &rejected) && q.kx == 4.0f);
    image[10] ^= 0x40u;

    /* a stored value the current table refuses keeps the default (re-encode with a valid CRC) */
    image[5u + 1u] = 0x00u; /* kx's f32 bytes -> 0x41200000 would be 10: above the max */
    image[5u + 2u] = 0x00u;
    image[5u + 3u] = 0x20u;
    image[5u + 4u] = 0x41u;
    {
        const size_t body = WMR_PARAM_STORE_SIZE - 4u;
        const uint32_t crc = wmr_crc32c(image, body);
        image[body] = (uint8_t)crc;
        image[body + 1u] = (uint8_t)(crc >> 8);
        image[body + 2u] = (uint8_t)(crc >> 16);
        image[body + 3u] = (uint8_t)(crc >> 24);
    }
    wmr_params_defaults(&q);
    wmr_robot_params_defaults(&q); /* as the firmware boots */
    CHECK(wmr_param_store_decode(&q, image, &rejected) && rejected == 1u && q.kx == 4.0f);
    CHECK(q.counts_per_rev == 2048u);
}

typedef struct {
    unsigned telemetry;
    unsigned heartbeats;
    wmr_msg_t last;
} capture_t;

static void capture(void *ctx, const wmr_msg_t *msg)
{
    capture_t *c = (capture_t *)ctx;
    c->telemetry += msg->msg_id == WMR_MSG_TELEMETRY;
    c->heartbeats += msg->msg_id == WMR_MSG_HEARTBEAT;
    c->last = *msg;
}

static void test_state_machine(void)
{
    static wmr_app_t app;
    wmr_params_t p;
    capture_t cap;
    memset(&cap, 0, sizeof cap);
    const wmr_app_sink_t sink = {capture, &cap};
    wmr_params_defaults(&p);
    wmr_robot_params_defaults(&p);
    wmr_app_init(&app, &p, "unit", false);
    /* 25 control steps in IDLE: a TELEMETRY each, a HEARTBEAT every WMR_HEARTBEAT_EVERY_CONTROL_STEPS
     * (from step 0) */
    for (uint32_t k = 0u; k < 25u * WMR_BASE_TICKS_PER_CONTROL; k++) {
        const wmr_duties_t d = wmr_app_base_tick(&app, (uint64_t)k * (1000000u / WMR_PD_RATE_HZ),
                                                 0u, 0u, &sink);
        CHECK(d.left == 0.0f && d.right == 0.0f);
    }
    CHECK(cap.telemetry == 25u &&
          cap.heartbeats == (25u + WMR_HEARTBEAT_EVERY_CONTROL_STEPS - 1u) / WMR_HEARTBEAT_EVERY_CONTROL_STEPS);

    /* VELOCITY_CMD: the supervisor stops the wheels on the tick cmd_timeout_ms after the last
     * tick before the frame (never later than cmd_timeout_ms after the frame itself) */
    uint8_t payload[WMR_SIZE_VELOCITY_CMD + 1u];
    const wmr_velocity_cmd_t v = {0.2f, 0.0f};
    const int len = wmr_encode_velocity_cmd(&v, payload, sizeof payload);
    CHECK(len > 0);
    wmr_app_handle_frame(&app, WMR_MSG_VELOCITY_CMD, 3u, payload, (uint8_t)len, &sink);
    CHECK(cap.last.msg_id == WMR_MSG_ACK && app.mode == WMR_MODE_TELEOP);
    /* the ticks after the frame run at t0 + 1 .. t0 + k periods; the k-th one, 500 ms after t0,
     * already has the wheels off */
    const uint32_t alive = 500u * WMR_PD_RATE_HZ / 1000u - 1u;
    uint32_t moving = 0u;
    for (uint32_t k = 0u; k < alive + 3u; k++) {
        const wmr_duties_t d = wmr_app_base_tick(&app, 0u, 0u, 0u, &sink);
        moving += (d.left != 0.0f) ? 1u : 0u;
    }
    CHECK(moving == alive);
    CHECK(app.mode == WMR_MODE_IDLE &&
          (app.sticky_faults & (uint32_t)WMR_FAULT_FLAGS_CMD_TIMEOUT) != 0u);
}

int main(void)
{
    test_refbuf();
    test_track_ref();
    test_param_store();
    test_state_machine();
    return check_summary("app unit tests");
}
