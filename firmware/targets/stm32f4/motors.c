/* TB6612-class motor driver (a PWM timer's two channels at the board's frequency, direction on
 * four GPIOs, standby on one) and the two wheel encoders on 32-bit timers in encoder mode. Pins,
 * timers, channels and polarities come from the board file (board.h); the pins themselves are
 * set up by gpio_init_board. */
#include <math.h>

#include "board.h"
#include "regs.h"
#include "target.h"

static uint32_t pwm_period_counts;

static void pwm_channel_init(uint32_t tim, unsigned channel)
{
    /* PWM mode 1 (OCxM = 110) with preload (OCxPE): channels 1-2 in CCMR1, 3-4 in CCMR2 */
    const uint32_t shift = ((channel - 1u) & 1u) * 8u;
    volatile uint32_t *ccmr = (channel <= 2u) ? &TIM_CCMR1(tim) : &TIM_CCMR2(tim);
    *ccmr = (*ccmr & ~(0xFFu << shift)) | ((0x6u << 4 | 1u << 3) << shift);
    TIM_CCR(tim, channel) = 0u;
    TIM_CCER(tim) |= 1u << (4u * (channel - 1u)); /* CCxE, active high */
}

static void encoder_timer_init(uint32_t tim, bool reversed)
{
    TIM_CR1(tim) = 0u;
    TIM_PSC(tim) = 0u;
    TIM_ARR(tim) = 0xFFFFFFFFu; /* full 32-bit count: the counter wraps like the odometry expects */
    /* CC1S = 01 (TI1), CC2S = 01 (TI2), input filter 0b0011 (8 samples) on both */
    TIM_CCMR1(tim) = (1u << 0) | (0x3u << 4) | (1u << 8) | (0x3u << 12);
    /* TI1 inverted (CC1P) reverses the count: a reversed encoder counts up going forward */
    TIM_CCER(tim) = reversed ? TIM_CCER_CC1P : 0u;
    TIM_SMCR(tim) = TIM_SMCR_SMS_ENCODER3; /* count on both edges of both inputs (x4) */
    TIM_CNT(tim) = 0u;
    TIM_CR1(tim) = TIM_CR1_CEN;
}

void motors_preset_pins(void)
{
    /* Before the pins become outputs: driver in standby, both inputs low (coast). */
    gpio_write(BOARD_STBY_GPIO, BOARD_STBY_PIN, false);
    gpio_write(BOARD_AIN1_GPIO, BOARD_AIN1_PIN, false);
    gpio_write(BOARD_AIN2_GPIO, BOARD_AIN2_PIN, false);
    gpio_write(BOARD_BIN1_GPIO, BOARD_BIN1_PIN, false);
    gpio_write(BOARD_BIN2_GPIO, BOARD_BIN2_PIN, false);
}

void motors_init(uint32_t timer_hz)
{
    RCC_APB1ENR |= BOARD_APB1ENR_TIMERS; /* the PWM and both encoder timers */

    const uint32_t tim = BOARD_PWM_TIMER;
    pwm_period_counts = timer_hz / BOARD_PWM_HZ;
    TIM_CR1(tim) = 0u;
    TIM_PSC(tim) = 0u;
    TIM_ARR(tim) = pwm_period_counts - 1u;
    pwm_channel_init(tim, BOARD_PWM_LEFT_CHANNEL);
    pwm_channel_init(tim, BOARD_PWM_RIGHT_CHANNEL);
    TIM_EGR(tim) = TIM_EGR_UG;
    TIM_CR1(tim) = TIM_CR1_ARPE | TIM_CR1_CEN;

    encoder_timer_init(BOARD_ENC_LEFT_TIMER, BOARD_ENC_LEFT_REVERSED != 0);
    encoder_timer_init(BOARD_ENC_RIGHT_TIMER, BOARD_ENC_RIGHT_REVERSED != 0);
}

/* One TB6612 channel: IN1/IN2 pick the direction (both high = short brake), PWM the duty.
 * A reversed (mirrored) motor swaps IN1 and IN2. */
static void set_channel(uint32_t in1_gpio, unsigned in1_pin, uint32_t in2_gpio, unsigned in2_pin,
                        unsigned pwm_channel, float duty, bool reversed)
{
    if (isnan(duty)) {
        duty = 0.0f;
    }
    if (reversed) {
        duty = -duty;
    }
    float magnitude = fabsf(duty);
    if (magnitude > 1.0f) {
        magnitude = 1.0f;
    }
    const uint32_t counts = (uint32_t)(magnitude * (float)pwm_period_counts + 0.5f);
    if (counts == 0u) {
        gpio_write(in1_gpio, in1_pin, true);
        gpio_write(in2_gpio, in2_pin, true);
    } else {
        gpio_write(in1_gpio, in1_pin, duty > 0.0f);
        gpio_write(in2_gpio, in2_pin, duty < 0.0f);
    }
    TIM_CCR(BOARD_PWM_TIMER, pwm_channel) = counts;
}

void motors_set_duty(float left, float right)
{
    set_channel(BOARD_AIN1_GPIO, BOARD_AIN1_PIN, BOARD_AIN2_GPIO, BOARD_AIN2_PIN,
                BOARD_PWM_LEFT_CHANNEL, left, BOARD_LEFT_REVERSED != 0);
    set_channel(BOARD_BIN1_GPIO, BOARD_BIN1_PIN, BOARD_BIN2_GPIO, BOARD_BIN2_PIN,
                BOARD_PWM_RIGHT_CHANNEL, right, BOARD_RIGHT_REVERSED != 0);
}

void motors_enable(bool enable)
{
    gpio_write(BOARD_STBY_GPIO, BOARD_STBY_PIN, enable);
}

void encoders_read(uint32_t *left, uint32_t *right)
{
    *left = TIM_CNT(BOARD_ENC_LEFT_TIMER);
    *right = TIM_CNT(BOARD_ENC_RIGHT_TIMER);
}
