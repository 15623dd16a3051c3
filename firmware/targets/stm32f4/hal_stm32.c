/* hal.h on the STM32F4 boards of firmware/boards/ (board.h is generated from the board file). */
#include "hal.h"

#include "board.h"
#include "regs.h"
#include "target.h"
#include "wmr_build_config.h"

#define LINK_PORT 0u
#define HIL_PORT 1u

static clock_config_t clocks;
static bool have_dwt; /* the cycle counter; QEMU has none (and its PPB there is unmapped) */
static char description[64];

static size_t append(char *out, size_t len, const char *text)
{
    while (*text != '\0' && len + 1u < sizeof description) {
        out[len++] = *text++;
    }
    out[len] = '\0';
    return len;
}

static void describe_board(void)
{
    char mhz[4] = {0};
    uint32_t value = clocks.sysclk_hz / 1000000u;
    size_t n = (value >= 100u) ? 3u : 2u;
    for (size_t i = n; i > 0u; i--) {
        mhz[i - 1u] = (char)('0' + (char)(value % 10u));
        value /= 10u;
    }
    size_t len = append(description, 0u, BOARD_MCU " sysclk ");
    len = append(description, len, mhz);
    len = append(description, len, " MHz");
    switch (clocks.source) {
    case CLOCK_SOURCE_PLL_HSE:
        (void)append(description, len, " (PLL from HSE)");
        break;
    case CLOCK_SOURCE_PLL_HSI:
        (void)append(description, len, " (PLL from HSI: no crystal)");
        break;
    case CLOCK_SOURCE_EMULATED:
        (void)append(description, len, " (RCC reads 0: emulator clock assumed)");
        break;
    default:
        (void)append(description, len, " (HSI: PLL did not lock)");
        break;
    }
}

static void status_led(bool lit)
{
#if BOARD_LED_PRESENT
    gpio_write(BOARD_LED_GPIO, BOARD_LED_PIN, lit != (BOARD_LED_ACTIVE_LOW != 0));
#else
    (void)lit;
#endif
}

void board_init(void)
{
    reset_cause_latch();
    clocks = clock_init();
    systick_init(clocks.sysclk_hz);
    have_dwt = clocks.source != CLOCK_SOURCE_EMULATED;
    if (have_dwt) {
        SCB_DEMCR |= SCB_DEMCR_TRCENA;
        DWT_CYCCNT = 0u;
        DWT_CTRL |= DWT_CTRL_CYCCNTENA;
    }
    /* every GPIO port of the board file clocked before its first access; outputs preset to
     * their safe level before they become outputs (motor driver in standby, LED off) */
    RCC_AHB1ENR |= BOARD_AHB1ENR_GPIO;
    motors_preset_pins();
    status_led(false);
    gpio_init_board();
    usart_init(LINK_PORT, clocks.pclk2_hz, BOARD_LINK_BAUD);
    usart_init(HIL_PORT, clocks.pclk1_hz, BOARD_HIL_BAUD);
#if !WMR_HIL
    motors_init(clocks.apb1_timer_hz);
#endif
    describe_board();
    status_led(true); /* lit: the board is up (clock, pins, ports, timers) */
}

const char *hal_board_description(void)
{
    return description;
}

uint32_t hal_time_us(void)
{
    return systick_us();
}

uint32_t hal_time_ms(void)
{
    return systick_ms();
}

uint32_t hal_cycles(void)
{
    return have_dwt ? DWT_CYCCNT : systick_cycles();
}

uint32_t hal_cycles_hz(void)
{
    return clocks.sysclk_hz;
}

void hal_wait(uint32_t max_us)
{
    const uint32_t start = systick_us();
    while (usart_rx_pending(LINK_PORT) == 0u && usart_rx_pending(HIL_PORT) == 0u &&
           (uint32_t)(systick_us() - start) < max_us) {
        wait_for_interrupt(); /* a received byte or the 1 ms SysTick wakes us */
    }
}

static unsigned usart_of(hal_port_t port)
{
    return port == HAL_PORT_HIL ? HIL_PORT : LINK_PORT;
}

size_t hal_port_read(hal_port_t port, uint8_t *buf, size_t max_len)
{
    return usart_read(usart_of(port), buf, max_len);
}

size_t hal_port_write(hal_port_t port, const uint8_t *buf, size_t len)
{
    return usart_write(usart_of(port), buf, len);
}

size_t hal_port_write_space(hal_port_t port)
{
    return usart_write_space(usart_of(port));
}

bool hal_port_closed(hal_port_t port)
{
    (void)port;
    return false;
}

uint32_t hal_port_rx_dropped(hal_port_t port)
{
    return usart_rx_dropped(usart_of(port));
}

hal_io_mode_t hal_io_mode(void)
{
    return WMR_HIL ? HAL_IO_HIL : HAL_IO_MOTORS;
}

void hal_motor_set_duty(float left, float right)
{
#if WMR_HIL
    (void)left;
    (void)right;
#else
    motors_set_duty(left, right);
#endif
}

void hal_motor_enable(bool enable)
{
#if WMR_HIL
    (void)enable;
#else
    motors_enable(enable);
#endif
}

void hal_encoder_read(uint32_t *left, uint32_t *right)
{
#if WMR_HIL
    *left = 0u;
    *right = 0u;
#else
    encoders_read(left, right);
#endif
}

void hal_watchdog_start(uint32_t timeout_ms)
{
    iwdg_start(timeout_ms);
}

void hal_watchdog_kick(void)
{
    iwdg_refresh();
}

bool hal_reset_was_watchdog(void)
{
    return reset_cause_watchdog();
}

/* Persistent parameters in flash (flash_params.c), on silicon only: QEMU does not emulate the
 * flash interface. WMR_FLASH_PARAMS_ON_EMULATOR=1 (register-level tests only) runs the driver under
 * QEMU anyway, so its register sequence can be checked; QEMU's flash is ROM, so the first
 * programmed word does not read back and the write fails there (after locking the flash again).
 *
 * Under QEMU a HIL image keeps the record instead in a RAM window the chip does not have (QEMU's
 * STM32F405 maps 192 KB of SRAM, the silicon 128 KB): the emulator host loads it from its record
 * file before the first instruction and saves it when it stops the emulator
 * (host/wmrfil/fil/emulated_robot.py, param_path), as the native build's --params FILE. The window
 * is "EMUR" | length u32 | the record; without the magic (QEMU's zeroed RAM: no record file
 * given) the capacity is 0, as on an emulator without storage. */
#ifndef WMR_FLASH_PARAMS_ON_EMULATOR
#define WMR_FLASH_PARAMS_ON_EMULATOR 0
#endif

#if WMR_HIL
#define EMU_RECORD_ADDR 0x20020000u /* past the silicon's SRAM; inside QEMU's */
#define EMU_RECORD_MAGIC 0x52554D45u /* "EMUR" */
#define EMU_RECORD ((volatile uint32_t *)EMU_RECORD_ADDR)
#define EMU_RECORD_DATA ((volatile uint8_t *)(EMU_RECORD_ADDR + 8u))

static bool emu_record(void)
{
    return WMR_FLASH_PARAMS_ON_EMULATOR == 0 && clocks.source == CLOCK_SOURCE_EMULATED &&
           EMU_RECORD[0] == EMU_RECORD_MAGIC;
}
#else
static bool emu_record(void)
{
    return false; /* the robot image: flash only */
}
#endif

static bool params_supported(void)
{
    return WMR_FLASH_PARAMS_ON_EMULATOR != 0 || clocks.source != CLOCK_SOURCE_EMULATED;
}

size_t hal_param_capacity(void)
{
    return (params_supported() || emu_record()) ? BOARD_PARAM_CAPACITY : 0u;
}

bool hal_param_read(uint8_t *buf, size_t len)
{
#if WMR_HIL
    if (emu_record()) {
        if (EMU_RECORD[1] != len || len > BOARD_PARAM_CAPACITY) {
            return false;
        }
        for (size_t i = 0u; i < len; i++) {
            buf[i] = EMU_RECORD_DATA[i];
        }
        return true;
    }
#endif
    return params_supported() && flash_params_read(buf, len);
}

bool hal_param_write(const uint8_t *buf, size_t len)
{
#if WMR_HIL
    if (emu_record()) {
        if (len > BOARD_PARAM_CAPACITY) {
            return false;
        }
        for (size_t i = 0u; i < len; i++) {
            EMU_RECORD_DATA[i] = buf[i];
        }
        EMU_RECORD[1] = (uint32_t)len;
        return true;
    }
#endif
    if (!params_supported()) {
        return false;
    }
    /* The sector erase stalls the CPU for up to ~1.1 s: stretch a running watchdog to its
     * longest period (~32 s) for the write, then put it back. */
    iwdg_stretch();
    const bool ok = flash_params_write(buf, len);
    iwdg_restore();
    return ok;
}
