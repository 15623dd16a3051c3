/* The application's entry point, called by each target's main once the board is up.
 * It uses only hal/hal.h. Returns an exit status (native), or never (STM32). */
#ifndef WMR_APP_H
#define WMR_APP_H

int app_main(void);

#endif
