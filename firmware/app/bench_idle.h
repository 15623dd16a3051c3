/* What a bench app does once it has reported: echo the link until the host hangs up, kicking the
 * watchdog (shared by corebench and tickbench). */
#ifndef WMR_BENCH_IDLE_H
#define WMR_BENCH_IDLE_H

#include <stddef.h>
#include <stdint.h>

#include "hal.h"

static inline int bench_idle_echo(void)
{
    for (;;) {
        hal_watchdog_kick();
        uint8_t chunk[64];
        const size_t n = hal_port_read(HAL_PORT_LINK, chunk, sizeof chunk);
        if (n > 0u) {
            (void)hal_port_write(HAL_PORT_LINK, chunk, n);
        }
        if (hal_port_closed(HAL_PORT_LINK)) {
            return 0;
        }
        hal_wait(10000u);
    }
}

#endif
