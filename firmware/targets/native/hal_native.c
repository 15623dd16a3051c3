/* hal.h on a POSIX system: ports on file descriptors, time from CLOCK_MONOTONIC, the watchdog
 * as an interval timer, parameters in a file. Always HIL: no motors here. */
#define _XOPEN_SOURCE 700

#include "hal.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include "hal_native.h"
#include "native_ports.h"

#define PARAM_CAPACITY 4096u

static native_port_t ports[HAL_PORT_COUNT];
static struct timespec boot_time;
static bool watchdog_enabled = true;
static bool watchdog_running;
static struct itimerval watchdog_period;
static const char *param_path;

static native_port_t *port_of(hal_port_t port)
{
    return &ports[(unsigned)port < (unsigned)HAL_PORT_COUNT ? (unsigned)port : 0u];
}

bool native_hal_open(const native_options_t *options, char *err, size_t err_len)
{
    (void)clock_gettime(CLOCK_MONOTONIC, &boot_time);
    (void)signal(SIGPIPE, SIG_IGN); /* a vanished peer shows up as EPIPE, not a signal */
    watchdog_enabled = options->watchdog;
    param_path = options->param_path;
    for (unsigned i = 0u; i < (unsigned)HAL_PORT_COUNT; i++) {
        native_port_init_closed(&ports[i]);
    }
    return native_port_open(&ports[HAL_PORT_LINK], "link", options->link_spec, err, err_len) &&
           native_port_open(&ports[HAL_PORT_HIL], "hil", options->hil_spec, err, err_len);
}

void native_hal_close(uint32_t flush_timeout_ms)
{
    const uint32_t start = hal_time_ms();
    while ((native_port_has_pending_tx(&ports[0]) || native_port_has_pending_tx(&ports[1])) &&
           (uint32_t)(hal_time_ms() - start) < flush_timeout_ms) {
        hal_wait(1000u);
    }
    for (unsigned i = 0u; i < (unsigned)HAL_PORT_COUNT; i++) {
        native_port_close(&ports[i]);
    }
}

const char *hal_board_description(void)
{
    return "native (POSIX)";
}

static uint64_t elapsed_us(void)
{
    struct timespec now;
    (void)clock_gettime(CLOCK_MONOTONIC, &now);
    const int64_t sec = (int64_t)now.tv_sec - (int64_t)boot_time.tv_sec;
    const int64_t nsec = (int64_t)now.tv_nsec - (int64_t)boot_time.tv_nsec;
    return (uint64_t)(sec * 1000000 + nsec / 1000);
}

uint32_t hal_time_us(void)
{
    return (uint32_t)elapsed_us();
}

uint32_t hal_time_ms(void)
{
    return (uint32_t)(elapsed_us() / 1000u);
}

uint32_t hal_cycles(void)
{
    struct timespec now;
    (void)clock_gettime(CLOCK_MONOTONIC, &now);
    return (uint32_t)((uint64_t)now.tv_sec * 1000000000u + (uint64_t)now.tv_nsec);
}

uint32_t hal_cycles_hz(void)
{
    return 1000000000u;
}

void hal_wait(uint32_t max_us)
{
    const uint64_t start = elapsed_us();
    for (;;) {
        struct pollfd fds[2 * HAL_PORT_COUNT];
        nfds_t n = 0u;
        for (unsigned i = 0u; i < (unsigned)HAL_PORT_COUNT; i++) {
            native_port_t *p = &ports[i];
            if (p->closed) {
                continue;
            }
            fds[n].fd = p->read_fd;
            fds[n].events = POLLIN;
            fds[n].revents = 0;
            n++;
            if (native_port_has_pending_tx(p)) {
                fds[n].fd = p->write_fd;
                fds[n].events = POLLOUT;
                fds[n].revents = 0;
                n++;
            }
        }
        const uint64_t spent = elapsed_us() - start;
        if (spent >= max_us && max_us > 0u) {
            return;
        }
        const uint64_t left_us = max_us > spent ? max_us - spent : 0u;
        const int timeout_ms = (int)((left_us + 999u) / 1000u);
        const int ready = poll(fds, n, timeout_ms);
        if (ready <= 0) {
            return; /* timed out, or interrupted */
        }
        bool input = false;
        for (nfds_t i = 0u; i < n; i++) {
            if ((fds[i].revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL)) != 0 &&
                fds[i].events == POLLIN) {
                input = true;
            }
        }
        for (unsigned i = 0u; i < (unsigned)HAL_PORT_COUNT; i++) {
            native_port_flush(&ports[i]);
        }
        if (input || max_us == 0u) {
            return;
        }
    }
}

size_t hal_port_read(hal_port_t port, uint8_t *buf, size_t max_len)
{
    return native_port_read(port_of(port), buf, max_len);
}

size_t hal_port_write(hal_port_t port, const uint8_t *buf, size_t len)
{
    return native_port_write(port_of(port), buf, len);
}

size_t hal_port_write_space(hal_port_t port)
{
    native_port_t *p = port_of(port);
    return p->closed ? 0u : wmr_ring_free(&p->tx);
}

bool hal_port_closed(hal_port_t port)
{
    return port_of(port)->closed;
}

uint32_t hal_port_rx_dropped(hal_port_t port)
{
    return port_of(port)->rx_dropped; /* the kernel buffers: nothing is dropped here */
}

hal_io_mode_t hal_io_mode(void)
{
    return HAL_IO_HIL;
}

void hal_motor_set_duty(float left, float right)
{
    (void)left;
    (void)right;
}

void hal_motor_enable(bool enable)
{
    (void)enable;
}

void hal_encoder_read(uint32_t *left, uint32_t *right)
{
    *left = 0u;
    *right = 0u;
}

static void watchdog_expired(int signum)
{
    (void)signum;
    static const char message[] = "wmr-native: watchdog expired (no kick in time)\n";
    (void)write(STDERR_FILENO, message, sizeof message - 1u);
    _exit(70);
}

void hal_watchdog_start(uint32_t timeout_ms)
{
    if (!watchdog_enabled || watchdog_running || timeout_ms == 0u) {
        return;
    }
    struct sigaction action;
    memset(&action, 0, sizeof action);
    action.sa_handler = watchdog_expired;
    (void)sigemptyset(&action.sa_mask);
    (void)sigaction(SIGALRM, &action, NULL);
    watchdog_period.it_interval.tv_sec = 0;
    watchdog_period.it_interval.tv_usec = 0;
    watchdog_period.it_value.tv_sec = (time_t)(timeout_ms / 1000u);
    watchdog_period.it_value.tv_usec = (suseconds_t)((timeout_ms % 1000u) * 1000u);
    watchdog_running = true;
    hal_watchdog_kick();
}

void hal_watchdog_kick(void)
{
    if (watchdog_running) {
        (void)setitimer(ITIMER_REAL, &watchdog_period, NULL);
    }
}

bool hal_reset_was_watchdog(void)
{
    return false; /* the native watchdog ends the process: a new one starts from nothing */
}

size_t hal_param_capacity(void)
{
    return param_path != NULL ? PARAM_CAPACITY : 0u;
}

bool hal_param_read(uint8_t *buf, size_t len)
{
    if (param_path == NULL || len > PARAM_CAPACITY) {
        return false;
    }
    FILE *f = fopen(param_path, "rb");
    if (f == NULL) {
        return false;
    }
    const size_t n = fread(buf, 1u, len, f);
    const bool at_end = fgetc(f) == EOF;
    (void)fclose(f);
    return n == len && at_end;
}

bool hal_param_write(const uint8_t *buf, size_t len)
{
    if (param_path == NULL || len > PARAM_CAPACITY) {
        return false;
    }
    char tmp[4096];
    if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp", param_path) >= sizeof tmp) {
        return false;
    }
    FILE *f = fopen(tmp, "wb");
    if (f == NULL) {
        return false;
    }
    const bool written = fwrite(buf, 1u, len, f) == len;
    const bool closed = fclose(f) == 0;
    return written && closed && rename(tmp, param_path) == 0;
}
