/* Build settings (set from the Makefile: make PD_RATE_HZ=100 HIL=1 ...). */
#ifndef WMR_BUILD_CONFIG_H
#define WMR_BUILD_CONFIG_H

/* The application's control tick: WMR_CONTROL_RATE_HZ of the protocol definition (the paper's
 * sampling time Ts). */
#include "wmr_defs.h"

/* Wheel PD loop rate: 10 (default) or 100 Hz; any multiple of the control rate up to 1 kHz. */
#ifndef WMR_PD_RATE_HZ
#define WMR_PD_RATE_HZ 10
#endif
#if (WMR_PD_RATE_HZ % WMR_CONTROL_RATE_HZ) != 0 || WMR_PD_RATE_HZ < WMR_CONTROL_RATE_HZ || \
    WMR_PD_RATE_HZ > 1000
#error "WMR_PD_RATE_HZ must be a multiple of the control rate, at most 1000 (a CONTROL_RATE_HZ needs a PD_RATE_HZ at least as fast)"
#endif
#define WMR_PD_STEPS_PER_TICK (WMR_PD_RATE_HZ / WMR_CONTROL_RATE_HZ)

/* 1: sensors and actuators go over the HIL port as HIL messages (QEMU, native);
 * 0: real PWM timers and encoder timers (STM32 on a robot). */
#ifndef WMR_HIL
#define WMR_HIL 0
#endif
#if WMR_HIL != 0 && WMR_HIL != 1
#error "WMR_HIL must be 0 or 1"
#endif

#endif
