/* The few things the application needs from a board. Two implementations: targets/stm32f4
 * (registers, interrupts) and targets/native (POSIX file descriptors). The application calls
 * only these functions; it never touches registers or the operating system.
 *
 * Every function returns at once: none blocks except hal_wait, which sleeps at most max_us. */
#ifndef WMR_HAL_H
#define WMR_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* ---- board ---------------------------------------------------------------------------- */

/* One line naming the board and how it came up, e.g. "stm32f405 sysclk 168 MHz (HSE PLL)". */
const char *hal_board_description(void);

/* ---- time ----------------------------------------------------------------------------- */

/* Monotonic time since boot. Both wrap (us after 71.6 min, ms after 49.7 days): compare times
 * by unsigned difference, (uint32_t)(now - then). In lockstep HIL runs the application's clock
 * is the HIL message's time, not this: hal time is wall time (QEMU: see docs/firmware.md). */
uint32_t hal_time_us(void);
uint32_t hal_time_ms(void);

/* A fine free-running counter for measuring short costs (wraps: take unsigned differences),
 * hal_cycles_hz() counts a second. STM32: core clock cycles (DWT CYCCNT); under QEMU, which has
 * no DWT, SysTick-derived counts of its fixed 168 MHz clock, so with `-icount shift=0` (1 ns per
 * instruction) one count is 1/0.168 = 5.95 instructions, deterministically. Native: ns. */
uint32_t hal_cycles(void);
uint32_t hal_cycles_hz(void);

/* Sleep until a port has input or max_us passed, whichever is first (returns at once when a
 * port already has input). Pending output keeps draining meanwhile. */
void hal_wait(uint32_t max_us);

/* ---- byte ports ----------------------------------------------------------------------- */

typedef enum {
    HAL_PORT_LINK = 0, /* to the host: STM32 USART1 (Bluetooth serial), native --link */
    HAL_PORT_HIL = 1,  /* to the plant emulator: STM32 USART2, native --hil */
    HAL_PORT_COUNT = 2
} hal_port_t;

/* Read up to max_len received bytes; returns how many (0 when none). */
size_t hal_port_read(hal_port_t port, uint8_t *buf, size_t max_len);

/* Queue up to len bytes for sending; returns how many were accepted (fewer when the bounded
 * transmit buffer is full: the caller decides whether to drop or retry). */
size_t hal_port_write(hal_port_t port, const uint8_t *buf, size_t len);

/* Bytes hal_port_write would accept right now. */
size_t hal_port_write_space(hal_port_t port);

/* True when the port cannot carry bytes any more (native: not given, or the peer hung up).
 * Never true on the STM32. */
bool hal_port_closed(hal_port_t port);

/* Received bytes lost because the receive buffer was full (a diagnostic counter, wraps). */
uint32_t hal_port_rx_dropped(hal_port_t port);

/* ---- sensors and actuators ------------------------------------------------------------ */

typedef enum {
    HAL_IO_MOTORS = 0, /* PWM duties and encoder counts are real: the motor functions below */
    HAL_IO_HIL = 1     /* no motors: the app exchanges HIL messages over HAL_PORT_HIL instead */
} hal_io_mode_t;

/* Fixed by the build (STM32: the HIL setting; native: always HAL_IO_HIL). */
hal_io_mode_t hal_io_mode(void);

/* Motor duties in [-1, 1] (sign = direction; 0 = brake), clamped; ignored in HIL mode. */
void hal_motor_set_duty(float left, float right);

/* Enable (true) or put the motor driver in standby (false); ignored in HIL mode. */
void hal_motor_enable(bool enable);

/* Encoder counters: unsigned, wrapping, counting up when the wheel drives the robot forward.
 * Both 0 in HIL mode (the counts come in HIL sensor messages). */
void hal_encoder_read(uint32_t *left, uint32_t *right);

/* ---- watchdog ------------------------------------------------------------------------- */

/* Start the watchdog: the board resets (native: the process exits with status 70) unless
 * hal_watchdog_kick is called at least every timeout_ms (STM32: or the board file's shorter
 * watchdog timeout). Cannot be stopped once started. */
void hal_watchdog_start(uint32_t timeout_ms);
void hal_watchdog_kick(void);

/* True when the last reset was the watchdog's (STM32: RCC_CSR IWDGRSTF, read and cleared at
 * boot). Native: always false (its watchdog ends the process). */
bool hal_reset_was_watchdog(void);

/* ---- persistent parameters ------------------------------------------------------------ */

/* Bytes of persistent storage (0: none on this board or build). */
size_t hal_param_capacity(void);

/* Read len bytes stored earlier. False when unsupported, len exceeds the capacity, or nothing
 * of that length was stored (buf is then left unspecified). */
bool hal_param_read(uint8_t *buf, size_t len);

/* Store len bytes (replacing what was there). False when unsupported or on failure. */
bool hal_param_write(const uint8_t *buf, size_t len);

#endif
