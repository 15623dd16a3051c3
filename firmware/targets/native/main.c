/* wmr-native: the firmware as a POSIX process. */
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "app.h"
#include "hal_native.h"

static void usage(FILE *out)
{
    (void)fprintf(out,
                  "usage: wmr-native [--link PORT] [--hil PORT] [--params FILE] [--no-watchdog]\n"
                  "                  [--watchdog-reset]\n"
                  "  PORT is one of:\n"
                  "    stdio        standard input and output (the default for --link)\n"
                  "    fd:N         one inherited read-write descriptor (socketpair end)\n"
                  "    fd:R,W       separate read and write descriptors (pipes)\n"
                  "    pty          a new pseudo-terminal; its path is printed on stderr\n"
                  "    unix:PATH    connect to a listening UNIX stream socket\n"
                  "    /dev/...     a tty or pty device (set to raw mode)\n"
                  "    none         no port (the default for --hil)\n"
                  "  --params FILE  persistent parameter storage (else none)\n"
                  "  --no-watchdog  never exit on a missed watchdog kick\n"
                  "  --watchdog-reset  boot as after a watchdog reset (what whoever restarts a\n"
                  "                 process that exited with status 70 passes; the app reports it)\n");
}

int main(int argc, char **argv)
{
    native_options_t options = {"stdio", "none", NULL, true, false};
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        const bool takes_value = strcmp(arg, "--link") == 0 || strcmp(arg, "--hil") == 0 ||
                                 strcmp(arg, "--params") == 0;
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(arg, "--no-watchdog") == 0) {
            options.watchdog = false;
        } else if (strcmp(arg, "--watchdog-reset") == 0) {
            options.watchdog_reset = true;
        } else if (takes_value && i + 1 < argc) {
            const char *value = argv[++i];
            if (strcmp(arg, "--link") == 0) {
                options.link_spec = value;
            } else if (strcmp(arg, "--hil") == 0) {
                options.hil_spec = value;
            } else {
                options.param_path = value;
            }
        } else {
            (void)fprintf(stderr, "wmr-native: %s '%s'\n",
                          takes_value ? "missing value for" : "unknown option", arg);
            usage(stderr);
            return 2;
        }
    }
    char err[256];
    if (!native_hal_open(&options, err, sizeof err)) {
        (void)fprintf(stderr, "wmr-native: %s\n", err);
        return 2;
    }
    const int status = app_main();
    native_hal_close(1000u);
    return status;
}
