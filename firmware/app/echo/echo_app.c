/* Placeholder application for board bring-up: prints a banner over the link port, then echoes
 * every byte received on each port back to that port. The 10 Hz control application replaces
 * it (make APP=<name> picks app/<name>/); this one stays for bring-up tests. */
#include <stdint.h>

#include "app.h"
#include "hal.h"
#include "text.h"
#include "wmr_build_config.h"

#define ECHO_CHUNK 64u
#define ECHO_WATCHDOG_MS 500u
#define ECHO_IDLE_WAIT_US 10000u

static void write_all_or_drop(hal_port_t port, const uint8_t *bytes, size_t len)
{
    /* Bounded: what does not fit in the transmit buffer is dropped, never waited for. */
    (void)hal_port_write(port, bytes, len);
}

int app_main(void)
{
    char banner[160];
    size_t len = 0u;
    len = text_append(banner, len, sizeof banner, "wmr-fil echo firmware; ");
    len = text_append(banner, len, sizeof banner, hal_board_description());
    len = text_append(banner, len, sizeof banner, "; io ");
    len = text_append(banner, len, sizeof banner, hal_io_mode() == HAL_IO_HIL ? "hil" : "motors");
    len = text_append(banner, len, sizeof banner, "; pd ");
    len = text_append_uint(banner, len, sizeof banner, WMR_PD_RATE_HZ);
    len = text_append(banner, len, sizeof banner, " Hz\r\n");
    write_all_or_drop(HAL_PORT_LINK, (const uint8_t *)banner, len);

    hal_motor_set_duty(0.0f, 0.0f);
    hal_watchdog_start(ECHO_WATCHDOG_MS);
    for (;;) {
        hal_watchdog_kick();
        bool moved = false;
        for (int p = 0; p < (int)HAL_PORT_COUNT; p++) {
            const hal_port_t port = (hal_port_t)p;
            uint8_t chunk[ECHO_CHUNK];
            const size_t n = hal_port_read(port, chunk, sizeof chunk);
            if (n > 0u) {
                write_all_or_drop(port, chunk, n);
                moved = true;
            }
        }
        if (hal_port_closed(HAL_PORT_LINK)) {
            return 0;
        }
        if (!moved) {
            hal_wait(ECHO_IDLE_WAIT_US);
        }
    }
}
