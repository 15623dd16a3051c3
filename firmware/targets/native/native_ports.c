#define _XOPEN_SOURCE 700

#include "native_ports.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

void native_port_init_closed(native_port_t *port)
{
    port->read_fd = -1;
    port->write_fd = -1;
    port->keep_fd = -1;
    port->closed = true;
    port->saved_flags[0] = -1;
    port->saved_flags[1] = -1;
    port->rx_dropped = 0u;
    (void)wmr_ring_init(&port->tx, port->tx_storage, sizeof port->tx_storage);
}

static bool set_nonblocking(int fd, int *saved)
{
    const int flags = fcntl(fd, F_GETFL);
    if (flags < 0) {
        return false;
    }
    *saved = flags;
    return fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

/* Raw mode: no echo, no line editing, no CR/LF translation, 8 bits. */
static void make_raw(int fd)
{
    struct termios t;
    if (tcgetattr(fd, &t) != 0) {
        return;
    }
    t.c_iflag &= ~(tcflag_t)(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON);
    t.c_oflag &= ~(tcflag_t)OPOST;
    t.c_lflag &= ~(tcflag_t)(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
    t.c_cflag &= ~(tcflag_t)(CSIZE | PARENB);
    t.c_cflag |= (tcflag_t)CS8;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    (void)tcsetattr(fd, TCSANOW, &t);
}

static bool parse_fd(const char *text, int *fd)
{
    char *end = NULL;
    errno = 0;
    const long value = strtol(text, &end, 10);
    if (errno != 0 || end == text || value < 0 || value > 65535) {
        return false;
    }
    *fd = (int)value;
    return *end == '\0' || *end == ',';
}

static bool open_pty(native_port_t *port, const char *name, char *err, size_t err_len)
{
    const int master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
        (void)snprintf(err, err_len, "%s: cannot create a pty: %s", name, strerror(errno));
        return false;
    }
    const char *slave_path = ptsname(master);
    const int slave = slave_path ? open(slave_path, O_RDWR | O_NOCTTY) : -1;
    if (slave < 0) {
        (void)snprintf(err, err_len, "%s: cannot open the pty slave: %s", name, strerror(errno));
        (void)close(master);
        return false;
    }
    make_raw(slave);
    port->read_fd = master;
    port->write_fd = master;
    port->keep_fd = slave;
    (void)fprintf(stderr, "wmr-native: %s pty %s\n", name, slave_path);
    (void)fflush(stderr);
    return true;
}

static bool open_unix(native_port_t *port, const char *name, const char *path, char *err,
                      size_t err_len)
{
    struct sockaddr_un addr;
    memset(&addr, 0, sizeof addr);
    if (strlen(path) >= sizeof addr.sun_path) {
        (void)snprintf(err, err_len, "%s: socket path too long: %s", name, path);
        return false;
    }
    addr.sun_family = AF_UNIX;
    (void)strcpy(addr.sun_path, path);
    const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    if (fd < 0 || connect(fd, (const struct sockaddr *)&addr, sizeof addr) != 0) {
        (void)snprintf(err, err_len, "%s: cannot connect to %s: %s", name, path, strerror(errno));
        if (fd >= 0) {
            (void)close(fd);
        }
        return false;
    }
    port->read_fd = fd;
    port->write_fd = fd;
    return true;
}

bool native_port_open(native_port_t *port, const char *name, const char *spec, char *err,
                      size_t err_len)
{
    native_port_init_closed(port);
    if (strcmp(spec, "none") == 0) {
        return true;
    } else if (strcmp(spec, "stdio") == 0) {
        port->read_fd = STDIN_FILENO;
        port->write_fd = STDOUT_FILENO;
    } else if (strncmp(spec, "fd:", 3) == 0) {
        const char *comma = strchr(spec + 3, ',');
        bool ok = parse_fd(spec + 3, &port->read_fd);
        port->write_fd = port->read_fd;
        if (ok && comma != NULL) {
            ok = parse_fd(comma + 1, &port->write_fd);
        }
        if (ok && (fcntl(port->read_fd, F_GETFL) < 0 || fcntl(port->write_fd, F_GETFL) < 0)) {
            (void)snprintf(err, err_len, "%s: %s is not an open file descriptor", name, spec);
            return false;
        }
        if (!ok) {
            (void)snprintf(err, err_len, "%s: bad descriptor in '%s' (want fd:N or fd:R,W)",
                           name, spec);
            return false;
        }
    } else if (strcmp(spec, "pty") == 0) {
        if (!open_pty(port, name, err, err_len)) {
            return false;
        }
    } else if (strncmp(spec, "unix:", 5) == 0) {
        if (!open_unix(port, name, spec + 5, err, err_len)) {
            return false;
        }
    } else if (spec[0] == '/') {
        const int fd = open(spec, O_RDWR | O_NOCTTY);
        if (fd < 0) {
            (void)snprintf(err, err_len, "%s: cannot open %s: %s", name, spec, strerror(errno));
            return false;
        }
        if (isatty(fd)) {
            make_raw(fd);
        }
        port->read_fd = fd;
        port->write_fd = fd;
    } else {
        (void)snprintf(err, err_len,
                       "%s: unknown port '%s' (want stdio, fd:N, fd:R,W, pty, unix:PATH, "
                       "/dev/PATH or none)",
                       name, spec);
        return false;
    }
    if (!set_nonblocking(port->read_fd, &port->saved_flags[0]) ||
        !set_nonblocking(port->write_fd, &port->saved_flags[1])) {
        (void)snprintf(err, err_len, "%s: cannot make %s non-blocking: %s", name, spec,
                       strerror(errno));
        return false;
    }
    port->closed = false;
    return true;
}

void native_port_close(native_port_t *port)
{
    if (port->saved_flags[0] >= 0 && port->read_fd >= 0) {
        (void)fcntl(port->read_fd, F_SETFL, port->saved_flags[0]);
    }
    if (port->saved_flags[1] >= 0 && port->write_fd >= 0) {
        (void)fcntl(port->write_fd, F_SETFL, port->saved_flags[1]);
    }
    port->closed = true;
}

size_t native_port_read(native_port_t *port, uint8_t *buf, size_t max_len)
{
    if (port->closed || max_len == 0u) {
        return 0u;
    }
    const ssize_t n = read(port->read_fd, buf, max_len);
    if (n > 0) {
        return (size_t)n;
    }
    if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        port->closed = true; /* end of file or a hang-up (EIO on a pty) */
    }
    return 0u;
}

void native_port_flush(native_port_t *port)
{
    uint8_t chunk[1024];
    while (!port->closed) {
        const size_t n = wmr_ring_peek(&port->tx, chunk, sizeof chunk);
        if (n == 0u) {
            return;
        }
        const ssize_t written = write(port->write_fd, chunk, n);
        if (written < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                port->closed = true; /* EPIPE: the peer went away */
            }
            return;
        }
        wmr_ring_skip(&port->tx, (size_t)written);
        if ((size_t)written < n) {
            return;
        }
    }
}

size_t native_port_write(native_port_t *port, const uint8_t *buf, size_t len)
{
    if (port->closed) {
        return 0u;
    }
    const size_t queued = wmr_ring_write(&port->tx, buf, len);
    native_port_flush(port);
    return queued;
}

bool native_port_has_pending_tx(const native_port_t *port)
{
    return !port->closed && wmr_ring_used(&port->tx) > 0u;
}
