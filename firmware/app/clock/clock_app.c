/* Bring-up check of the board's clock: writes one '.' on the link port per second of hal time,
 * so a host can compare the firmware's idea of a second with its own (tests/firmware/test_qemu). */
#include "app.h"
#include "hal.h"

int app_main(void)
{
    uint32_t last = hal_time_ms();
    hal_watchdog_start(500u);
    for (;;) {
        hal_watchdog_kick();
        const uint32_t now = hal_time_ms();
        if ((uint32_t)(now - last) >= 1000u) {
            last += 1000u;
            const uint8_t dot = '.';
            (void)hal_port_write(HAL_PORT_LINK, &dot, 1u);
        }
        if (hal_port_closed(HAL_PORT_LINK)) {
            return 0;
        }
        hal_wait(1000u);
    }
}
