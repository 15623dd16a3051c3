/* TB6612-class motor driver (PWM on TIM3 CH3/CH4 at 20 kHz, direction on four GPIOs, standby
 * on one) and the two wheel encoders on the 32-bit timers TIM2 and TIM5 in encoder mode. */
#include <math.h>

#include "board.h"
#include "regs.h"
#include "target.h"

static uint32_t pwm_period_counts;

static void pwm_channel_init(uint32_t tim, unsigned channel)
{
    /* PWM mode 1 (OCxM = 110) with preload (OCxPE) on channel 3 or 4 (CCMR2) */
    const uint32_t shift = (channel == 3u) ? 0u : 8u;
    TIM_CCMR2(tim) = (TIM_CCMR2(tim) & ~(0xFFu << shift)) | ((0x6u << 4 | 1u << 3) << shift);
    TIM_CCER(tim) |= 1u << (4u * (channel - 1u)); /* CCxE, active high */
    TIM_CCR(tim, channel) = 0u;
}

static void encoder_timer_init(uint32_t tim)
{
    TIM_CR1(tim) = 0u;
    TIM_PSC(tim) = 0u;
    TIM_ARR(tim) = 0xFFFFFFFFu; /* full 32-bit count: the counter wraps like the odometry expects */
    /* CC1S = 01 (TI1), CC2S = 01 (TI2), input filter 0b0011 (8 samples) on both */
    TIM_CCMR1(tim) = (1u << 0) | (0x3u << 4) | (1u << 8) | (0x3u << 12);
    TIM_CCER(tim) = 0u; /* both edges polarity: non-inverted */
    TIM_SMCR(tim) = TIM_SMCR_SMS_ENCODER3; /* count on both edges of both inputs (x4) */
    TIM_CNT(tim) = 0u;
    TIM_CR1(tim) = TIM_CR1_CEN;
}

void motors_init(uint32_t timer_hz)
{
    RCC_AHB1ENR |= RCC_AHB1ENR_GPIOA | RCC_AHB1ENR_GPIOB | RCC_AHB1ENR_GPIOC;
    RCC_APB1ENR |= RCC_APB1ENR_TIM2 | RCC_APB1ENR_TIM3 | RCC_APB1ENR_TIM5;

    /* Direction and standby pins: outputs, driver in standby, both motors braked. */
    const unsigned dir_pins[5] = {BOARD_AIN1_PIN, BOARD_AIN2_PIN, BOARD_BIN1_PIN, BOARD_BIN2_PIN,
                                  BOARD_STBY_PIN};
    for (unsigned i = 0u; i < 5u; i++) {
        gpio_write(BOARD_DIR_GPIO, dir_pins[i], false);
        gpio_set_mode(BOARD_DIR_GPIO, dir_pins[i], GPIO_MODE_OUTPUT);
    }

    /* PWM timer */
    const uint32_t tim = BOARD_PWM_TIMER;
    pwm_period_counts = timer_hz / BOARD_PWM_HZ;
    TIM_CR1(tim) = 0u;
    TIM_PSC(tim) = 0u;
    TIM_ARR(tim) = pwm_period_counts - 1u;
    pwm_channel_init(tim, BOARD_PWM_LEFT_CHANNEL);
    pwm_channel_init(tim, BOARD_PWM_RIGHT_CHANNEL);
    TIM_EGR(tim) = TIM_EGR_UG;
    TIM_CR1(tim) = TIM_CR1_ARPE | TIM_CR1_CEN;
    gpio_set_af(BOARD_PWM_GPIO, BOARD_PWM_LEFT_PIN, BOARD_PWM_AF);
    gpio_set_af(BOARD_PWM_GPIO, BOARD_PWM_RIGHT_PIN, BOARD_PWM_AF);

    /* Encoders */
    gpio_set_af(BOARD_ENC_LEFT_A_GPIO, BOARD_ENC_LEFT_A_PIN, BOARD_ENC_LEFT_AF);
    gpio_set_af(BOARD_ENC_LEFT_B_GPIO, BOARD_ENC_LEFT_B_PIN, BOARD_ENC_LEFT_AF);
    gpio_set_pull(BOARD_ENC_LEFT_A_GPIO, BOARD_ENC_LEFT_A_PIN, GPIO_PULL_UP);
    gpio_set_pull(BOARD_ENC_LEFT_B_GPIO, BOARD_ENC_LEFT_B_PIN, GPIO_PULL_UP);
    gpio_set_af(BOARD_ENC_RIGHT_GPIO, BOARD_ENC_RIGHT_A_PIN, BOARD_ENC_RIGHT_AF);
    gpio_set_af(BOARD_ENC_RIGHT_GPIO, BOARD_ENC_RIGHT_B_PIN, BOARD_ENC_RIGHT_AF);
    gpio_set_pull(BOARD_ENC_RIGHT_GPIO, BOARD_ENC_RIGHT_A_PIN, GPIO_PULL_UP);
    gpio_set_pull(BOARD_ENC_RIGHT_GPIO, BOARD_ENC_RIGHT_B_PIN, GPIO_PULL_UP);
    encoder_timer_init(BOARD_ENC_LEFT_TIMER);
    encoder_timer_init(BOARD_ENC_RIGHT_TIMER);
}

/* One TB6612 channel: IN1/IN2 pick the direction (both high = short brake), PWM the duty. */
static void set_channel(unsigned in1_pin, unsigned in2_pin, unsigned pwm_channel, float duty,
                        bool reversed)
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
        gpio_write(BOARD_DIR_GPIO, in1_pin, true);
        gpio_write(BOARD_DIR_GPIO, in2_pin, true);
    } else {
        gpio_write(BOARD_DIR_GPIO, in1_pin, duty > 0.0f);
        gpio_write(BOARD_DIR_GPIO, in2_pin, duty < 0.0f);
    }
    TIM_CCR(BOARD_PWM_TIMER, pwm_channel) = counts;
}

void motors_set_duty(float left, float right)
{
    set_channel(BOARD_AIN1_PIN, BOARD_AIN2_PIN, BOARD_PWM_LEFT_CHANNEL, left,
                BOARD_LEFT_REVERSED != 0);
    set_channel(BOARD_BIN1_PIN, BOARD_BIN2_PIN, BOARD_PWM_RIGHT_CHANNEL, right,
                BOARD_RIGHT_REVERSED != 0);
}

void motors_enable(bool enable)
{
    gpio_write(BOARD_DIR_GPIO, BOARD_STBY_PIN, enable);
}

void encoders_read(uint32_t *left, uint32_t *right)
{
    const uint32_t raw_left = TIM_CNT(BOARD_ENC_LEFT_TIMER);
    const uint32_t raw_right = TIM_CNT(BOARD_ENC_RIGHT_TIMER);
    *left = (BOARD_LEFT_REVERSED != 0) ? 0u - raw_left : raw_left;
    *right = (BOARD_RIGHT_REVERSED != 0) ? 0u - raw_right : raw_right;
}
