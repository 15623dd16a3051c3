"""Reading the CSV logs that `host-tool sim --log` and `host-tool track|teleop --log` write."""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import WmrError
from .plots import Series

if TYPE_CHECKING:
    from .protocol import Telemetry

# (path of h, reference, commands) column names, per log kind; the first kind that fits wins
LAYOUTS = {
    "track (true pose)": (("x_h_true", "y_h_true"), ("x_ref", "y_ref"), ("v_cmd", "w_cmd")),
    "track": (("x_h", "y_h"), ("x_ref", "y_ref"), ("v_cmd", "w_cmd")),
    "sim": (("x", "y"), ("x_ref", "y_ref"), ("u_cmd", "w_cmd")),
    "teleop": (("x", "y"), ("x_ref", "y_ref"), ("v_cmd", "w_cmd")),  # axle centre; no reference (zeros)
}


class LogError(WmrError):
    pass


def read_log(path: str | Path) -> tuple[str, Series]:
    """The kind of log and its series (h, reference, commands)."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise LogError(f"{path}: cannot read: {exc}") from None
    if len(rows) < 2:
        raise LogError(f"{path}: no data (a header and at least one row expected)")
    header = rows[0]
    for kind, (h, ref, cmd) in LAYOUTS.items():
        names = ("t", *h, *ref, *cmd)
        if all(n in header for n in names):
            break
    else:
        raise LogError(f"{path}:1: not a wmr log: needs the columns t, x_ref, y_ref and x, y, u_cmd, w_cmd (sim) or "
                       "x_h, y_h, v_cmd, w_cmd (track)")
    cols = [header.index(n) for n in names]
    data = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            values = [float(row[c]) for c in cols]
        except (ValueError, IndexError):
            raise LogError(f"{path}:{lineno}: missing or non-numeric value") from None
        if not all(math.isfinite(v) for v in values):
            raise LogError(f"{path}:{lineno}: non-finite value")
        data.append(values)
    a = np.array(data)
    return kind, Series(path.stem, a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5], a[:, 6])


def write_telemetry_log(messages: list[Telemetry], path: str | Path) -> None:
    """TELEMETRY messages as CSV: the robot time in s, then every field (teleop and listen logs)."""
    from .protocol import Telemetry

    names = [f.name for f in Telemetry.FIELDS]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", *names])
        w.writerows([[f"{m.time_ms / 1000:.3f}", *(getattr(m, n) for n in names)] for m in messages])
