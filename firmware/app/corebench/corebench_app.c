/* Bench of the control core on the board: the circle tracked in closed loop against a perfect
 * plant (each wheel turns exactly at its PD target; the counts are integrated from that), so
 * every core piece runs each 10 Hz tick: path generation, odometry from wrapping counts, the
 * kinematic law, the limiter, command expiry, the wheel mapping and PD_STEPS_PER_TICK wheel PD
 * steps. Each tick is timed with hal_cycles(). Prints one line on the link port:
 *
 *   corebench ticks=900 pd_steps=1 cycles_min=.. cycles_mean=.. cycles_max=.. cycles_hz=..
 *             late_error_mm=.. checksum=..
 *
 * late_error_mm: the largest |x_e, y_e| the law saw over the last 30 s, in mm.
 *
 * then echoes bytes (so a test knows it is alive). Not the 10 Hz application: no gain MLP,
 * MRAC or telemetry (those come with the application); issue 8 measures the full tick. */
#include <math.h>
#include <stdint.h>

#include "app.h"
#include "bench_idle.h"
#include "expiry.h"
#include "hal.h"
#include "kinematic.h"
#include "limiter.h"
#include "odometry.h"
#include "paths.h"
#include "text.h"
#include "wheels.h"
#include "wmr_build_config.h"

#define BENCH_TICKS 900u /* the 90 s of the paper's runs at 10 Hz */
#define TS 0.1f
#define A_POINT 0.2f
#define CPR 1320.0f

typedef struct {
    wmr_odometry_t odo;
    wmr_limiter_t limiter;
    wmr_expiry_t expiry;
    wmr_pd_pair_t pd;
    wmr_wheel_speeds_t target;
    /* the perfect plant's encoder counters and the fraction of a count not yet reached
     * (float only: the Cortex-M4F has no double-precision FPU) */
    uint32_t counts_left;
    uint32_t counts_right;
    float fraction_left;
    float fraction_right;
} bench_state_t;

/* Turn a wheel by angle (rad): advance its wrapping counter by the whole counts reached. */
static void turn_wheel(uint32_t *counts, float *fraction, float angle)
{
    const float total = *fraction + angle * (CPR / 6.2831853f);
    const float whole = floorf(total);
    *fraction = total - whole;
    *counts += (uint32_t)(int32_t)whole; /* modulo 2^32, like the timer */
}

/* One control tick of the core: the control step (path, point h, law, expiry, limiter, wheel
 * targets), then PD_STEPS_PER_TICK plant + odometry + wheel PD sub-steps. Returns the duty sum
 * (kept so nothing is optimised away) and the error the law saw (|x_e, y_e|, m) in *error. */
static float core_tick(bench_state_t *s, const wmr_path_t *path, uint32_t k,
                       const wmr_encoder_config_t *enc, const wmr_kin_gains_t *gains,
                       const wmr_limits_t *limits, const wmr_pd_gains_t *pd_gains, float *error)
{
    const wmr_path_point_t ref = wmr_path_eval(path, (float)k * TS);
    float x_h, y_h;
    wmr_odometry_point_h(&s->odo, A_POINT, &x_h, &y_h);
    *error = hypotf(ref.x - x_h, ref.y - y_h);
    wmr_expiry_feed(&s->expiry);
    wmr_body_vel_t cmd =
        wmr_kinematic_law(ref.x - x_h, ref.y - y_h, s->odo.psi, ref.x_dot, ref.y_dot, gains, A_POINT);
    if (wmr_expiry_tick(&s->expiry)) {
        cmd.u = 0.0f;
        cmd.w = 0.0f;
    }
    cmd = wmr_limit_command(&s->limiter, limits, cmd, TS);
    s->target = wmr_wheels_from_body(cmd, &enc->geometry);

    const float dt_pd = TS / (float)WMR_PD_STEPS_PER_TICK;
    float duty_sum = 0.0f;
    for (uint32_t j = 0u; j < (uint32_t)WMR_PD_STEPS_PER_TICK; j++) {
        /* the perfect plant: the wheels turn at the targets for one PD period */
        turn_wheel(&s->counts_left, &s->fraction_left, s->target.left * dt_pd);
        turn_wheel(&s->counts_right, &s->fraction_right, s->target.right * dt_pd);
        const wmr_body_vel_t measured =
            wmr_odometry_update(&s->odo, enc, s->counts_left, s->counts_right, dt_pd);
        const wmr_wheel_speeds_t omega_measured = wmr_wheels_from_body(measured, &enc->geometry);
        const wmr_duties_t duties = wmr_pd_pair_step(&s->pd, pd_gains, s->target, omega_measured);
        duty_sum += duties.left + duties.right;
    }
    return duty_sum;
}

int app_main(void)
{
    const wmr_path_t path = wmr_path_default(WMR_PATH_CIRCLE);
    const wmr_encoder_config_t enc = {{0.05f, 0.30f}, CPR};
    const wmr_kin_gains_t gains = {4.0f, 5.0f, 1.0f, 1.0f};
    const wmr_limits_t limits = {1.75f, 1.75f, 0.0f, 0.0f};
    const wmr_pd_gains_t pd_gains = {0.05f, 0.02f, 0.0005f, TS / (float)WMR_PD_STEPS_PER_TICK};

    bench_state_t s;
    /* start with h at the origin heading +x, as after TRACK_START */
    wmr_odometry_init(&s.odo, -A_POINT, 0.0f, 0.0f, 0u, 0u);
    wmr_limiter_reset(&s.limiter, (wmr_body_vel_t){0.0f, 0.0f});
    wmr_expiry_init(&s.expiry, 5u);
    wmr_pd_pair_reset(&s.pd);
    s.target.left = 0.0f;
    s.target.right = 0.0f;
    s.counts_left = 0u;
    s.counts_right = 0u;
    s.fraction_left = 0.0f;
    s.fraction_right = 0.0f;

    uint32_t c_min = UINT32_MAX, c_max = 0u;
    uint32_t c_sum = 0u; /* 900 ticks of < 4.7 M counts each cannot overflow */
    float checksum = 0.0f;
    float worst_late_error = 0.0f; /* over the last 30 s, once the start transient is over */
    for (uint32_t k = 0u; k < BENCH_TICKS; k++) {
        float error = 0.0f;
        const uint32_t start = hal_cycles();
        checksum += core_tick(&s, &path, k, &enc, &gains, &limits, &pd_gains, &error);
        const uint32_t cost = hal_cycles() - start;
        if (k >= BENCH_TICKS - 300u && error > worst_late_error) {
            worst_late_error = error;
        }
        c_min = cost < c_min ? cost : c_min;
        c_max = cost > c_max ? cost : c_max;
        c_sum += cost;
        hal_watchdog_kick();
    }
    const float error_mm = 1000.0f * worst_late_error;

    char line[200];
    size_t len = text_append(line, 0u, sizeof line, "corebench ticks=");
    len = text_append_uint(line, len, sizeof line, BENCH_TICKS);
    len = text_append(line, len, sizeof line, " pd_steps=");
    len = text_append_uint(line, len, sizeof line, WMR_PD_STEPS_PER_TICK);
    len = text_append(line, len, sizeof line, " cycles_min=");
    len = text_append_uint(line, len, sizeof line, c_min);
    len = text_append(line, len, sizeof line, " cycles_mean=");
    len = text_append_uint(line, len, sizeof line, (uint32_t)(c_sum / BENCH_TICKS));
    len = text_append(line, len, sizeof line, " cycles_max=");
    len = text_append_uint(line, len, sizeof line, c_max);
    len = text_append(line, len, sizeof line, " cycles_hz=");
    len = text_append_uint(line, len, sizeof line, hal_cycles_hz());
    len = text_append(line, len, sizeof line, " late_error_mm=");
    len = text_append_int(line, len, sizeof line, (int32_t)lroundf(error_mm));
    len = text_append(line, len, sizeof line, " checksum=");
    len = text_append_int(line, len, sizeof line, (int32_t)lroundf(checksum));
    len = text_append(line, len, sizeof line, "\r\n");
    (void)hal_port_write(HAL_PORT_LINK, (const uint8_t *)line, len);

    return bench_idle_echo();
}
