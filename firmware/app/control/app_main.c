/* The target loop of the control application: link frames in, base ticks (HIL_SENSOR messages
 * in HIL io mode, the microsecond clock otherwise), frames out. Everything the robot decides
 * lives in wmr_app.c; this file only moves bytes, keeps time and kicks the watchdog. */
#include <stdint.h>
#include <string.h>

#include "app.h"
#include "hal.h"
#include "link_gate.h"
#include "param_store.h"
#include "robot_params.h"
#include "wmr_app.h"
#include "wmr_build_config.h"
#include "wmr_frame.h"
#include "wmr_key_block.h"
#include "wmr_messages.h"

#ifndef WMR_BUILD_ID
#define WMR_BUILD_ID "wmr-fil dev"
#endif

#define WATCHDOG_MS 500u
#define READ_CHUNK 128u
#define MAX_CHUNKS_PER_POLL 8u
#define IDLE_WAIT_US 10000u
#define BASE_PERIOD_US (1000000u / (uint32_t)WMR_PD_RATE_HZ)
#define CONTROL_PERIOD_US (1000000u / (uint32_t)WMR_CONTROL_RATE_HZ)
#define PARAM_SETTLE_MS 500u

/* An output port: frames are written whole or dropped (a partial frame would corrupt the
 * stream), with their own sequence numbers. */
typedef struct {
    hal_port_t port;
    uint8_t seq;
    uint32_t dropped;
} out_port_t;

typedef struct {
    wmr_app_t app;
    wmr_decoder_t link_decoder;
    wmr_decoder_t hil_decoder;
    out_port_t link_out;
    out_port_t hil_out;
    wmr_app_sink_t link_sink;
    wmr_app_sink_t hil_sink;
    wmr_link_gate_t gate; /* the signed link: its key, stored after the parameters */
} loop_t;

static void port_send(void *ctx, const wmr_msg_t *msg)
{
    out_port_t *out = (out_port_t *)ctx;
    uint8_t wire[WMR_FRAME_WIRE_MAX];
    const int n = wmr_fw_pack(msg, out->seq, wire, sizeof wire);
    if (n <= 0 || hal_port_write_space(out->port) < (size_t)n) {
        out->dropped++;
        return;
    }
    (void)hal_port_write(out->port, wire, (size_t)n);
    out->seq = (uint8_t)(out->seq + 1u);
}

static uint32_t decoder_errors(const wmr_decoder_t *dec)
{
    return dec->stats.crc_errors + dec->stats.malformed + dec->stats.unknown_msg +
           dec->stats.version_errors;
}

static void stop_motors_if_needed(const loop_t *loop)
{
    if (hal_io_mode() == HAL_IO_MOTORS && wmr_app_motors_stopped(&loop->app)) {
        hal_motor_set_duty(0.0f, 0.0f); /* ESTOP: at once, not at the next tick */
    }
}

/* Everything the link port holds now, in arrival order. */
static void poll_link(loop_t *loop)
{
    for (unsigned c = 0u; c < MAX_CHUNKS_PER_POLL; c++) {
        uint8_t chunk[READ_CHUNK];
        const size_t n = hal_port_read(HAL_PORT_LINK, chunk, sizeof chunk);
        for (size_t i = 0u; i < n; i++) {
            const wmr_frame_t *f = wmr_decoder_feed_byte(&loop->link_decoder, chunk[i]);
            if (f != NULL) {
                wmr_link_gate_link_frame(&loop->gate, &loop->app, f, hal_time_ms(),
                                         &loop->link_sink);
                stop_motors_if_needed(loop);
            }
        }
        loop->app.link_errors_total = decoder_errors(&loop->link_decoder);
        if (n < sizeof chunk) {
            break;
        }
    }
    wmr_msg_t m;
    while (hal_port_write_space(HAL_PORT_LINK) >= WMR_FRAME_WIRE_MAX &&
           wmr_app_next_param_dump(&loop->app, &m)) {
        port_send(&loop->link_out, &m);
    }
}

static wmr_duties_t timed_tick(loop_t *loop, uint64_t time_us, uint32_t left, uint32_t right)
{
    const uint32_t steps_before = loop->app.control_count;
    const uint32_t start = hal_time_us();
    const wmr_duties_t d = wmr_app_base_tick(&loop->app, time_us, left, right, &loop->link_sink);
    if (loop->app.control_count != steps_before) {
        const uint32_t took = hal_time_us() - start;
        loop->app.step_time_us = took; /* reported with the next TELEMETRY */
        if (took > CONTROL_PERIOD_US) {
            loop->app.report_faults |= (uint32_t)WMR_FAULT_FLAGS_STEP_OVERRUN;
        }
    }
    return d;
}

static void write_record(const wmr_params_t *params, const wmr_key_block_t *key);

/* The HIL/debug port (USART2): in HIL io mode each HIL_SENSOR is one base tick, answered with its
 * tick number; in every mode the key frames (link_gate.h), the only way to provision a key.
 * Returns whether a sample came. */
static bool poll_hil(loop_t *loop)
{
    const bool hil = hal_io_mode() == HAL_IO_HIL;
    bool sampled = false;
    for (unsigned c = 0u; c < MAX_CHUNKS_PER_POLL; c++) {
        uint8_t chunk[READ_CHUNK];
        const size_t n = hal_port_read(HAL_PORT_HIL, chunk, sizeof chunk);
        for (size_t i = 0u; i < n; i++) {
            const wmr_frame_t *f = wmr_decoder_feed_byte(&loop->hil_decoder, chunk[i]);
            wmr_hil_sensor_t sensor;
            if (f == NULL) {
                continue;
            }
            if (f->msg_id != WMR_MSG_HIL_SENSOR) {
                if (wmr_link_gate_debug_frame(&loop->gate, &loop->app, f, &loop->hil_sink)) {
                    write_record(&loop->app.params, &loop->gate.key); /* at rest: may stall */
                    wmr_link_gate_key_stored(f, &loop->hil_sink); /* the ACK says "stored" */
                }
                continue;
            }
            if (!hil || wmr_decode_hil_sensor(f->payload, f->payload_len, &sensor) != 0) {
                continue;
            }
            sampled = true;
            /* link frames that arrived before this sensor sample act before its tick */
            poll_link(loop);
            const wmr_duties_t d =
                timed_tick(loop, sensor.time_us, sensor.enc_left, sensor.enc_right);
            wmr_msg_t m;
            memset(&m, 0, sizeof m);
            m.msg_id = WMR_MSG_HIL_ACTUATOR;
            m.u.hil_actuator.tick = sensor.tick;
            m.u.hil_actuator.duty_left = d.left;
            m.u.hil_actuator.duty_right = d.right;
            port_send(&loop->hil_out, &m);
        }
        if (n < sizeof chunk) {
            break;
        }
    }
    return sampled;
}

/* The persistent record: the parameter image, then the link key block (docs/security.md). */
#define RECORD_SIZE (WMR_PARAM_STORE_SIZE + WMR_KEY_BLOCK_SIZE)

static void write_record(const wmr_params_t *params, const wmr_key_block_t *key)
{
    uint8_t image[RECORD_SIZE];
    if (hal_param_capacity() >= sizeof image) {
        wmr_param_store_encode(params, image);
        wmr_key_block_encode(key, &image[WMR_PARAM_STORE_SIZE]);
        (void)hal_param_write(image, sizeof image);
    }
}

/* Parameters and link key from the record (one written before the key block existed has the
 * parameters only). A boot that finds a key steps its epoch and writes it back before any frame
 * is read, so no two boots share an epoch. */
static bool load_params(wmr_params_t *params, wmr_key_block_t *key)
{
    wmr_params_defaults(params);
    wmr_robot_params_defaults(params); /* the robot file's, exported (generated/robot_params.h) */
    uint8_t image[RECORD_SIZE];
    unsigned rejected = 0u;
    const bool storage = hal_param_capacity() >= sizeof image;
    memset(key, 0, sizeof *key); /* no key unless the record holds one */
    if (storage && hal_param_read(image, sizeof image)) {
        (void)wmr_param_store_decode(params, image, &rejected);
        (void)wmr_key_block_decode(key, &image[WMR_PARAM_STORE_SIZE]);
    } else if (storage && hal_param_read(image, WMR_PARAM_STORE_SIZE)) {
        (void)wmr_param_store_decode(params, image, &rejected);
    }
    params->param_storage = storage ? 1u : 0u; /* what this board can do, whatever was stored */
    const bool fresh_epoch = wmr_key_block_next_boot(key);
    if (fresh_epoch) {
        write_record(params, key);
    }
    return fresh_epoch;
}

/* Store the table once it has settled (no PARAM_SET for PARAM_SETTLE_MS) and the wheels are at
 * rest: a flash sector erase stalls the CPU for about a second (hal_stm32.c), which must never
 * happen while the control loop drives the motors, and one write per burst of PARAM_SETs spares
 * the flash. `now` stores whatever is pending (the native build on its way out). */
typedef struct {
    uint32_t seen_sets; /* app.param_set_count at the last look */
    uint32_t last_set_ms;
} param_saver_t;

static void store_params_if_changed(wmr_app_t *app, const wmr_key_block_t *key, param_saver_t *saver,
                                    bool now)
{
    if (app->param_set_count != saver->seen_sets) {
        saver->seen_sets = app->param_set_count;
        saver->last_set_ms = hal_time_ms();
    }
    if (!app->params_dirty) {
        return;
    }
    const bool at_rest = (app->mode == WMR_MODE_IDLE || app->mode == WMR_MODE_ESTOP) &&
                         !app->wheels_active;
    const bool settled = (uint32_t)(hal_time_ms() - saver->last_set_ms) >= PARAM_SETTLE_MS;
    if (!now && !(at_rest && settled)) {
        return;
    }
    app->params_dirty = false;
    write_record(&app->params, key);
}

int app_main(void)
{
    static loop_t loop; /* one instance, static storage: too big for a small stack */
    wmr_params_t params;
    wmr_key_block_t stored_key;
    const bool fresh_epoch = load_params(&params, &stored_key);
    wmr_link_gate_init(&loop.gate, &stored_key, fresh_epoch);
    wmr_app_init(&loop.app, &params, WMR_BUILD_ID, hal_reset_was_watchdog());
    wmr_decoder_init(&loop.link_decoder, &wmr_protocol);
    wmr_decoder_init(&loop.hil_decoder, &wmr_protocol);
    loop.link_out.port = HAL_PORT_LINK;
    loop.hil_out.port = HAL_PORT_HIL;
    loop.link_sink.send = port_send;
    loop.link_sink.ctx = &loop.link_out;
    loop.hil_sink.send = port_send;
    loop.hil_sink.ctx = &loop.hil_out;

    /* WMR_HIL is the build's io mode (hal_io_mode() says the same at run time): with HIL=0 the
     * HIL branch is dead code and the linker drops it (issue 14: flash) */
    const bool hil = WMR_HIL != 0 && hal_io_mode() == HAL_IO_HIL;
    const bool hil_was_open = !hal_port_closed(HAL_PORT_HIL);
    hal_motor_set_duty(0.0f, 0.0f);
    hal_motor_enable(!hil);
    hal_watchdog_start(WATCHDOG_MS);

    uint32_t next_tick_us = hal_time_us();
    uint64_t firmware_time_us = 0u;
    param_saver_t saver = {0u, hal_time_ms()};
    uint32_t hil_alive_ms = hal_time_ms(); /* the last sample, or the last moment at rest */
    for (;;) {
        hal_watchdog_kick();
        poll_link(&loop);
        store_params_if_changed(&loop.app, &loop.gate.key, &saver, false);
        uint32_t wait_us = IDLE_WAIT_US;
        const bool sampled = poll_hil(&loop); /* in every mode: the debug port's key frames */
        if (hil) {
            const uint32_t now_ms = hal_time_ms();
            if (sampled || !wmr_app_may_move(&loop.app)) {
                hil_alive_ms = now_ms;
            } else if ((uint32_t)(now_ms - hil_alive_ms) >= WMR_HIL_SAMPLE_TIMEOUT_MS) {
                /* the board's own clock: HIL_SENSOR is what advances firmware time */
                (void)wmr_app_hil_timeout(&loop.app, &loop.link_sink);
            }
            if ((hil_was_open && hal_port_closed(HAL_PORT_HIL)) ||
                (hal_port_closed(HAL_PORT_HIL) && hal_port_closed(HAL_PORT_LINK))) {
                store_params_if_changed(&loop.app, &loop.gate.key, &saver, true);
                return 0; /* the emulator (or everyone) went away */
            }
        } else {
            const uint32_t now = hal_time_us();
            const int32_t late = (int32_t)(now - next_tick_us);
            if (late >= 0) {
                uint32_t left = 0u;
                uint32_t right = 0u;
                hal_encoder_read(&left, &right);
                const wmr_duties_t d = timed_tick(&loop, firmware_time_us, left, right);
                hal_motor_set_duty(d.left, d.right);
                firmware_time_us += BASE_PERIOD_US;
                /* a tick more than a period late is skipped, not caught up */
                next_tick_us = late > (int32_t)BASE_PERIOD_US ? now + BASE_PERIOD_US
                                                              : next_tick_us + BASE_PERIOD_US;
            }
            const int32_t until = (int32_t)(next_tick_us - hal_time_us());
            wait_us = until <= 0 ? 0u : (uint32_t)until;
            if (wait_us > IDLE_WAIT_US) {
                wait_us = IDLE_WAIT_US;
            }
        }
        if (wait_us > 0u) {
            hal_wait(wait_us);
        }
    }
}
