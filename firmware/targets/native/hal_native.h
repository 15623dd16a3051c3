/* Native target set-up, called by its main before and after the application. */
#ifndef HAL_NATIVE_H
#define HAL_NATIVE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    const char *link_spec;  /* see wmr-native --help */
    const char *hil_spec;
    const char *param_path; /* NULL: no persistent parameters */
    bool watchdog;          /* false: hal_watchdog_* do nothing (debugging) */
    bool watchdog_reset;    /* hal_reset_was_watchdog() says true (--watchdog-reset) */
} native_options_t;

bool native_hal_open(const native_options_t *options, char *err, size_t err_len);

/* Drain pending output for at most flush_timeout_ms, then restore the descriptors. */
void native_hal_close(uint32_t flush_timeout_ms);

#endif
