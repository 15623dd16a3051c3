"""The bounds on what a user may ask for, checked before any work starts (issue 12): one place for
them, so every command and its error message say the same limit."""
from __future__ import annotations

import stat
from pathlib import Path

from .errors import InputError
from .fil.hil import HIL_SAMPLE_TIMEOUT_S
from .protocol.messages import CONTROL_PERIOD_S

MIN_DURATION_S = CONTROL_PERIOD_S  # one control period: the shortest run that produces a sample
MAX_DURATION_S = 3600.0   # one hour of robot time (sim, track, identify, listen, emulate --duration, a CSV path's end)
MAX_NOISE_M = 10.0        # measurement noise sigma: beyond the size of any arena, metrics mean nothing
MAX_PATH_COORD_M = 1.0e4  # CSV path coordinates
MAX_PATH_SPEED = 100.0    # m/s between two CSV rows (the firmware's commands stop at 20 m/s)
MAX_CSV_BYTES = 64 * 1024 * 1024  # a CSV read whole: 64 MiB is about 2 million rows
MAX_SAMPLES = 1_000_000   # train --samples
MAX_EPOCHS = 100_000      # train --epochs
MAX_SPEED = 1000.0        # emulate --speed, times real time
# ... and at least this: slower, a tick (one control period at the 10 Hz wheel loop) would come less
# often than every half of the firmware's HIL sample timeout, which stops the wheels
MIN_SPEED = CONTROL_PERIOD_S / (HIL_SAMPLE_TIMEOUT_S / 2)
MAX_WORKERS = 256         # sweep --workers
BAUD_RATES = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
PD_RATES_HZ = (10, 100)   # the firmware's supported wheel PD rates (firmware/config.mk)


def regular_file(path: str | Path, what: str = "file") -> Path:
    """The path, if it names a regular file; a FIFO, device or directory would hang or mislead."""
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror}") from None
    if not stat.S_ISREG(mode):
        kind = "a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else "not a regular file"
        raise InputError(f"{p}: is {kind}; give a regular {what}")
    if p.stat().st_size > MAX_CSV_BYTES:
        raise InputError(f"{p}: {p.stat().st_size} bytes, more than the {MAX_CSV_BYTES // 2**20} MiB a {what} may have")
    return p


def read_text_file(path: str | Path, what: str = "file",
                   error: type[InputError] = InputError) -> tuple[Path, str]:
    """A user's text file, whole: refused with one line (`error`) if it is missing, not a regular
    file, too large or unreadable."""
    try:
        p = regular_file(path, what)
        return p, p.read_text()
    except InputError as exc:
        raise error(str(exc)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot read: {exc}") from None
