/* Interfaces between the STM32F4 target's own modules (not for the application). */
#ifndef STM32F4_TARGET_H
#define STM32F4_TARGET_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* hal_stm32.c: reset cause, clocks, SysTick, pins, USARTs and (HIL=0) motors; main calls it first */
void board_init(void);

/* clock.c */
typedef enum {
    CLOCK_SOURCE_HSI = 0,
    CLOCK_SOURCE_PLL_HSE = 1,
    CLOCK_SOURCE_PLL_HSI = 2,
    CLOCK_SOURCE_EMULATED = 3 /* RCC reads as 0 (QEMU): the emulator's fixed clock is assumed */
} clock_source_t;
typedef struct {
    clock_source_t source;
    uint32_t sysclk_hz;
    uint32_t pclk1_hz; /* APB1: USART2, TIM2..5 (timer clock = 2 x pclk1 when divided) */
    uint32_t pclk2_hz; /* APB2: USART1 */
    uint32_t apb1_timer_hz;
} clock_config_t;
clock_config_t clock_init(void);

/* systick.c */
void systick_init(uint32_t hclk_hz);
uint32_t systick_ms(void);
uint32_t systick_us(void);
uint32_t systick_cycles(void); /* core clock ticks: ms * ticks_per_ms + the count within the ms */

/* usart.c: port 0 = USART1 (link), 1 = USART2 (HIL) */
void usart_init(unsigned port, uint32_t pclk_hz, uint32_t baud);
size_t usart_read(unsigned port, uint8_t *buf, size_t max_len);
size_t usart_write(unsigned port, const uint8_t *buf, size_t len);
size_t usart_write_space(unsigned port);
size_t usart_rx_pending(unsigned port);
uint32_t usart_rx_dropped(unsigned port);

/* motors.c: TB6612 PWM and direction, encoder timers */
void motors_preset_pins(void); /* direction and standby outputs low, before the pins are set up */
void motors_init(uint32_t timer_hz);
void motors_set_duty(float left, float right);
void motors_enable(bool enable);
void encoders_read(uint32_t *left, uint32_t *right);

/* flash_params.c: the parameter record in BOARD_PARAM_SECTOR (silicon only: QEMU does not
 * emulate the flash interface) */
bool flash_params_read(uint8_t *buf, size_t len);
bool flash_params_write(const uint8_t *buf, size_t len);

/* gpio.c: every pin of the board file at once (the GPIO ports' clocks must be on) */
void gpio_init_board(void);
void gpio_write(uint32_t port_base, unsigned pin, bool high);

/* watchdog.c: the independent watchdog (IWDG) and the reset cause in RCC_CSR */
void reset_cause_latch(void); /* read and clear RCC_CSR's reset flags; call once, first */
bool reset_cause_watchdog(void);
void iwdg_start(uint32_t timeout_ms);
void iwdg_refresh(void);
void iwdg_stretch(void); /* the longest period (~32 s) for a flash erase; iwdg_restore undoes it */
void iwdg_restore(void);

/* Interrupt masking for short critical sections (PRIMASK). */
static inline uint32_t irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}

static inline void irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}

static inline void wait_for_interrupt(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

/* Handlers the vector table (startup.c) points at. */
void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void);
void USART1_IRQHandler(void);
void USART2_IRQHandler(void);
int main(void);

#endif
