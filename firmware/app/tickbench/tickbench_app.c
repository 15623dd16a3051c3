/* Bench of the whole 10 Hz control tick of the real application (issue 8): the control app's
 * state machine (app/control/wmr_app.c, unchanged) tracks the circle with the PROPOSED
 * controller against a perfect plant (each wheel turns exactly at the app's wheel target; the
 * encoder counts are integrated from that), fed as the HIL inputs a lockstep run gives it. Each
 * timed call is one wmr_app_base_tick on a control tick: odometry, failsafe, the gain MLP, the
 * kinematic law, the MRAC update, the limiter, the wheel PD and the TELEMETRY (and, every 10th
 * step, HEARTBEAT) it emits, packed into wire frames (CRC + COBS) by the sink as the target loop
 * would. The host's heartbeat that keeps the command alive is handled between ticks, untimed
 * (it is link handling, not the control step). Timed with hal_cycles(). Prints one line:
 *
 *   tickbench ticks=.. runs=.. pd_steps=.. weight_bits=.. cycles_min=.. cycles_mean=..
 *             cycles_max=.. cycles_hz=.. track_ticks=.. late_error_mm=.. wire_bytes=.. checksum=..
 *
 * track_ticks: ticks that ended in mode TRACK (all of them when the controller ran);
 * late_error_mm: the largest |h - h_ref| over the last 30 s of a run; wire_bytes: bytes the
 * firmware put on the link per run. Then, for the breakdown, the same counter around two parts
 * run alone BENCH_TICKS times each: nn_cycles_mean (wmr_nn_gains_infer on inputs along the
 * circle) and pack_cycles_mean (one TELEMETRY packed into a wire frame). Then it echoes bytes
 * (so a caller knows it is alive). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "app.h"
#include "bench_idle.h"
#include "control/wmr_app.h"
#include "hal.h"
#include "nn_gains.h"
#include "robot_params.h"
#include "text.h"
#include "wmr_frame.h"
#include "wmr_messages.h"

#ifndef TICKBENCH_PROFILE
#define BENCH_TICKS (90u * (uint32_t)WMR_CONTROL_RATE_HZ) /* the 90 s of the paper's runs */
#define BENCH_RUNS 5u    /* whole runs, each from boot state, for a steadier native mean */
#else
/* the profile build (host/wmrfil/bench/tick_profile.py traces it under QEMU): one 30 s run,
 * each control tick between the two marker calls; the tracer stops after the 300th */
#define BENCH_TICKS 300u
#define BENCH_RUNS 1u
#endif
#ifndef TICKBENCH_PROFILE
#define LATE_TICKS (30u * (uint32_t)WMR_CONTROL_RATE_HZ) /* the last 30 s */
#else
#define LATE_TICKS 300u /* all of its run */
#endif
#define TWO_PI 6.2831853f

typedef struct {
    uint8_t seq;
    uint32_t wire_bytes;
    uint32_t frames;
} bench_sink_t;

/* The firmware's outgoing messages, packed into frames as app_main's port_send does. */
static void pack_send(void *ctx, const wmr_msg_t *msg)
{
    bench_sink_t *s = (bench_sink_t *)ctx;
    uint8_t wire[WMR_FRAME_WIRE_MAX];
    const int n = wmr_fw_pack(msg, s->seq, wire, sizeof wire);
    if (n > 0) {
        s->wire_bytes += (uint32_t)n;
        s->frames++;
        s->seq = (uint8_t)(s->seq + 1u);
    }
}

/* A host frame, decoded the way the target loop hands it over (payload only). */
static void host_frame(wmr_app_t *app, const wmr_msg_t *msg, uint8_t seq,
                       const wmr_app_sink_t *sink)
{
    uint8_t wire[WMR_FRAME_WIRE_MAX];
    const int n = wmr_msg_pack(msg, seq, wire, sizeof wire); /* as the host packs it */
    static wmr_decoder_t dec; /* static: as line in app_main */
    wmr_decoder_init(&dec, &wmr_protocol);
    for (int i = 0; i < n; i++) {
        const wmr_frame_t *f = wmr_decoder_feed_byte(&dec, wire[i]);
        if (f != NULL) {
            wmr_app_handle_frame(app, f->msg_id, f->seq, f->payload, f->payload_len, sink);
        }
    }
}

/* The perfect plant: one wheel turns at its target for dt; whole counts advance the counter. */
static void turn_wheel(uint32_t *counts, float *fraction, float omega, float dt, float cpr)
{
    const float total = *fraction + omega * dt * (cpr / TWO_PI);
    const float whole = floorf(total);
    *fraction = total - whole;
    *counts += (uint32_t)(int32_t)whole; /* modulo 2^32, like the timer */
}

typedef struct {
    uint32_t c_min;
    uint32_t c_max;
    uint64_t c_sum;
    uint32_t track_ticks;
    float worst_late_error;
    float checksum;
    uint32_t wire_bytes;
} bench_totals_t;

/* Markers for the profile's trace: a control tick runs between them (never inlined; their bodies
 * differ, so link-time optimisation cannot fold them into one function, whose one name the trace
 * would see at both ends). */
void tickbench_tick_begin(void);
void tickbench_tick_end(void);
__attribute__((noinline, noipa)) void tickbench_tick_begin(void)
{
    __asm__ volatile("");
}
__attribute__((noinline, noipa)) void tickbench_tick_end(void)
{
    __asm__ volatile("nop");
}

static void bench_run(wmr_app_t *app, bench_totals_t *tot)
{
    wmr_params_t params;
    wmr_params_defaults(&params);
    wmr_robot_params_defaults(&params); /* as app_main boots: the robot file's values */
    wmr_app_init(app, &params, "tickbench", false);
    bench_sink_t out = {0u, 0u, 0u};
    const wmr_app_sink_t sink = {pack_send, &out};

    static wmr_msg_t start; /* static, as the host frames below (stack: stm32f405.ld) */
    memset(&start, 0, sizeof start);
    start.msg_id = WMR_MSG_TRACK_START;
    start.u.track_start.path = (uint8_t)WMR_PATH_KIND_CIRCLE;
    start.u.track_start.controller = (uint8_t)WMR_CONTROLLER_PROPOSED;
    start.u.track_start.scale = 1.0f;
    start.u.track_start.rate = 1.0f;
    start.u.track_start.duration = 0.0f; /* until TRACK_STOP: every tick of the run tracks */
    host_frame(app, &start, 0u, &sink);

    static wmr_msg_t beat;
    memset(&beat, 0, sizeof beat);
    beat.msg_id = WMR_MSG_HOST_HEARTBEAT;
    beat.u.host_heartbeat.mode = (uint8_t)WMR_MODE_TRACK;

    const float dt = 1.0f / (float)WMR_PD_RATE_HZ;
    const float cpr = (float)app->params.counts_per_rev;
    uint32_t counts_left = 0u, counts_right = 0u;
    float fraction_left = 0.0f, fraction_right = 0.0f;
    const uint32_t base_ticks = BENCH_TICKS * (uint32_t)WMR_BASE_TICKS_PER_CONTROL;
    for (uint32_t b = 0u; b < base_ticks; b++) {
        const bool control = wmr_app_is_control_tick(app->base_count);
        if (control && b % 2u == 0u) {
            beat.u.host_heartbeat.uptime_ms = b * (1000u / (uint32_t)WMR_PD_RATE_HZ);
            host_frame(app, &beat, (uint8_t)b, &sink); /* the host's 5 Hz heartbeat */
        }
        const uint64_t time_us = (uint64_t)b * (1000000u / (uint32_t)WMR_PD_RATE_HZ);
        const uint32_t begin = hal_cycles();
#ifdef TICKBENCH_PROFILE
        /* inside the two SysTick reads: the traced tick is the app's, not the bench's clock reads */
        if (control) {
            tickbench_tick_begin();
        }
#endif
        const wmr_duties_t d = wmr_app_base_tick(app, time_us, counts_left, counts_right, &sink);
#ifdef TICKBENCH_PROFILE
        if (control) {
            tickbench_tick_end();
        }
#endif
        const uint32_t cost = hal_cycles() - begin;
        hal_watchdog_kick();
        tot->checksum += d.left + d.right;
        turn_wheel(&counts_left, &fraction_left, app->wheel_targets.left, dt, cpr);
        turn_wheel(&counts_right, &fraction_right, app->wheel_targets.right, dt, cpr);
        if (!control) {
            continue;
        }
        tot->c_min = cost < tot->c_min ? cost : tot->c_min;
        tot->c_max = cost > tot->c_max ? cost : tot->c_max;
        tot->c_sum += cost;
        if (app->mode == WMR_MODE_TRACK) {
            tot->track_ticks++;
        }
        const uint32_t k = b / (uint32_t)WMR_BASE_TICKS_PER_CONTROL;
        if (k + LATE_TICKS >= BENCH_TICKS) {
            float x_h, y_h;
            wmr_odometry_point_h(&app->odometry, app->params.a, &x_h, &y_h);
            const float err = hypotf(app->x_ref - x_h, app->y_ref - y_h);
            tot->worst_late_error = err > tot->worst_late_error ? err : tot->worst_late_error;
        }
    }
    tot->checksum += app->kx_used + app->ky_used;
    tot->wire_bytes = out.wire_bytes;
}

/* Mean cost of the gain MLP alone, on inputs along the unit circle with h a little off it. */
static uint32_t nn_cost_mean(float *checksum)
{
    uint64_t sum = 0u;
    for (uint32_t k = 0u; k < BENCH_TICKS; k++) {
        const float t = 0.1f * (float)k;
        const float in[WMR_NN_GAINS_N_INPUTS] = {cosf(t), sinf(t), 0.5f,
                                                 0.97f * cosf(t - 0.05f), 0.97f * sinf(t - 0.05f),
                                                 0.4f};
        float gains[WMR_NN_GAINS_N_OUTPUTS];
        const uint32_t begin = hal_cycles();
        (void)wmr_nn_gains_infer(in, gains);
        sum += hal_cycles() - begin;
        *checksum += gains[0] + gains[1];
        hal_watchdog_kick();
    }
    return (uint32_t)(sum / BENCH_TICKS);
}

/* The gain MLP on NN_HASH_INPUTS inputs made from integers only (an LCG; values k / 1024 in
 * [-32, 32) m and k / 8192 rad: no float arithmetic, so every build starts from the same floats),
 * hashed (FNV-1a over the gains' bits). The native build, the STM32 image and the Python twin
 * (tests/firmware/test_tick_gate.py) must print the same hash: the kernel is one computation. */
#define NN_HASH_INPUTS 2000u
static uint32_t nn_hash(void)
{
    uint32_t lcg = 12345u;
    uint32_t hash = 2166136261u;
    for (uint32_t k = 0u; k < NN_HASH_INPUTS; k++) {
        float in[WMR_NN_GAINS_N_INPUTS];
        for (size_t j = 0; j < WMR_NN_GAINS_N_INPUTS; j++) {
            lcg = lcg * 1664525u + 1013904223u;
            const int32_t v = (int32_t)(lcg >> 16) - 32768;
            in[j] = (float)v * ((j == 2u || j == 5u) ? (1.0f / 8192.0f) : (1.0f / 1024.0f));
        }
        float gains[WMR_NN_GAINS_N_OUTPUTS];
        (void)wmr_nn_gains_infer(in, gains);
        for (size_t i = 0; i < WMR_NN_GAINS_N_OUTPUTS; i++) {
            uint32_t bits;
            memcpy(&bits, &gains[i], sizeof bits);
            for (unsigned b = 0u; b < 4u; b++) {
                hash = (hash ^ ((bits >> (8u * b)) & 0xffu)) * 16777619u;
            }
        }
        hal_watchdog_kick();
    }
    return hash;
}

/* Mean cost of packing one TELEMETRY (encode, CRC-32C, COBS) as the sink does each tick. */
static uint32_t pack_cost_mean(void)
{
    wmr_msg_t m;
    memset(&m, 0, sizeof m);
    m.msg_id = WMR_MSG_TELEMETRY;
    bench_sink_t out = {0u, 0u, 0u};
    uint64_t sum = 0u;
    for (uint32_t k = 0u; k < BENCH_TICKS; k++) {
        m.u.telemetry.time_ms = (1000u / (uint32_t)WMR_CONTROL_RATE_HZ) * k; /* one control period a frame */
        m.u.telemetry.x_c = 0.001f * (float)k;
        m.u.telemetry.kx = 0.1f + 0.0001f * (float)k;
        const uint32_t begin = hal_cycles();
        pack_send(&out, &m);
        sum += hal_cycles() - begin;
    }
    return (uint32_t)(sum / BENCH_TICKS);
}

static size_t field_uint(char *line, size_t len, size_t cap, const char *name, uint32_t v)
{
    len = text_append(line, len, cap, name);
    return text_append_uint(line, len, cap, v);
}

int app_main(void)
{
    static wmr_app_t app; /* static storage: the streamed-reference buffer is too big a local */
    bench_totals_t tot = {UINT32_MAX, 0u, 0u, 0u, 0.0f, 0.0f, 0u};
    for (uint32_t r = 0u; r < BENCH_RUNS; r++) {
        bench_run(&app, &tot);
    }
    const uint32_t ticks = BENCH_TICKS * BENCH_RUNS;
    const uint32_t nn_mean = nn_cost_mean(&tot.checksum);
    const uint32_t pack_mean = pack_cost_mean();
    const float error_mm = 1000.0f * tot.worst_late_error;

    static char line[400]; /* static: the stack is sized for the control app (stm32f405.ld) */
    size_t len = field_uint(line, 0u, sizeof line, "tickbench ticks=", ticks);
    len = field_uint(line, len, sizeof line, " runs=", BENCH_RUNS);
    len = field_uint(line, len, sizeof line, " pd_steps=", (uint32_t)WMR_BASE_TICKS_PER_CONTROL);
    len = field_uint(line, len, sizeof line, " weight_bits=", (uint32_t)wmr_nn_gains_weight_bits());
    len = field_uint(line, len, sizeof line, " cycles_min=", tot.c_min);
    len = field_uint(line, len, sizeof line, " cycles_mean=", (uint32_t)(tot.c_sum / ticks));
    len = field_uint(line, len, sizeof line, " cycles_max=", tot.c_max);
    len = field_uint(line, len, sizeof line, " cycles_hz=", hal_cycles_hz());
    len = field_uint(line, len, sizeof line, " track_ticks=", tot.track_ticks);
    len = text_append(line, len, sizeof line, " late_error_mm=");
    len = text_append_int(line, len, sizeof line, (int32_t)lroundf(error_mm));
    len = field_uint(line, len, sizeof line, " wire_bytes=", tot.wire_bytes);
    len = field_uint(line, len, sizeof line, " nn_cycles_mean=", nn_mean);
    len = field_uint(line, len, sizeof line, " pack_cycles_mean=", pack_mean);
    len = field_uint(line, len, sizeof line, " nn_hash=", nn_hash());
    len = text_append(line, len, sizeof line, " checksum=");
    len = text_append_int(line, len, sizeof line, (int32_t)lroundf(tot.checksum));
    len = text_append(line, len, sizeof line, "\r\n");
    (void)hal_port_write(HAL_PORT_LINK, (const uint8_t *)line, len);

    return bench_idle_echo();
}
