"""One log schema for every run (`host-tool sim|track|teleop|listen --log`), docs/conventions.md:

* one time column `t[s]`, then one column per signal, named from the signal vocabulary with its
  unit in brackets (`x_h[m]`, `u_cmd[m/s]`, `kx[1/s]`; `[1]` for a plain number);
* values printed with the precision they have: float32 signals (everything the firmware sends) as
  the shortest text that reads back to the same float32, float64 (the simulator) likewise for
  float64, integers as integers, the time with the firmware's millisecond resolution;
* `FILE.csv` writes CSV, `FILE.mcap` the same channels as MCAP (JSON messages on one topic, log
  time = t), which Foxglove and PlotJuggler open directly;
* what a run says about itself (the robot, how a signal was measured: `RunLog.meta`, key=value
  words) is a first line `# wmr-run robot=table2 base_period_s=0.01` in CSV, a metadata record
  named wmr-run in MCAP.

Every log has the columns `host-tool plot` draws: t, x_h, y_h (the point h), x_ref, y_ref (its
reference), u_cmd, w_cmd (the limited command).
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Sequence

import numpy as np

from .errors import InputError, WmrError
from .plots import Series

if TYPE_CHECKING:
    from .protocol import Telemetry

MCAP_TOPIC = "/wmr/run"
META = "wmr-run"  # the CSV comment's first word, the MCAP metadata record's name
TIME = "t"
# The signals `host-tool plot` needs from every log.
PLOT_SIGNALS = ("x_h", "y_h", "x_ref", "y_ref", "u_cmd", "w_cmd")


class LogError(WmrError):
    pass


@dataclass(frozen=True)
class Column:
    name: str
    unit: str  # "1" for a plain number
    values: np.ndarray  # its dtype says how precisely it prints

    @property
    def header(self) -> str:
        return f"{self.name}[{self.unit}]"

    def text(self) -> list[str]:
        v = self.values
        if self.name == TIME:
            return [f"{x:.3f}" for x in v]
        if v.dtype.kind in "iub":
            return [str(int(x)) for x in v]
        if v.dtype == np.float32:
            return [str(x) for x in v]  # numpy prints the shortest text that reads back to this float32
        return [repr(float(x)) for x in v]


@dataclass(frozen=True)
class RunLog:
    """The columns of one run, time first, and what the run says about itself (key=value words)."""

    columns: tuple[Column, ...]
    meta: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.columns or self.columns[0].name != TIME:
            raise ValueError("a run log starts with its time column")
        n = len(self.columns[0].values)
        bad = [c.name for c in self.columns if len(c.values) != n]
        if bad:
            raise ValueError(f"log columns of another length than t: {', '.join(bad)}")
        if any(not k or any(ch.isspace() or ch == "=" for ch in k + v) for k, v in self.meta.items()):
            raise ValueError("log metadata keys and values are single words without '='")

    def __getitem__(self, name: str) -> np.ndarray:
        for c in self.columns:
            if c.name == name:
                return c.values
        raise KeyError(name)

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.columns]


def write_log(log: RunLog, path: str | Path) -> None:
    """CSV, or MCAP when the file name ends in .mcap."""
    path = Path(path)
    if path.suffix.lower() == ".mcap":
        _write_mcap(log, path)
        return
    texts = [c.text() for c in log.columns]
    with open(path, "w", newline="") as f:
        if log.meta:
            f.write(" ".join(["#", META, *(f"{k}={v}" for k, v in log.meta.items())]) + "\n")
        w = csv.writer(f)
        w.writerow([c.header for c in log.columns])
        w.writerows(zip(*texts))


def _write_mcap(log: RunLog, path: Path) -> None:
    from mcap.writer import Writer
    schema = {"type": "object", "title": "wmr run sample",
              "properties": {c.name: {"type": "number", "description": f"[{c.unit}]"} for c in log.columns}}
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="wmrfil")
        schema_id = writer.register_schema(name="wmr.RunSample", encoding="jsonschema",
                                           data=json.dumps(schema).encode())
        channel = writer.register_channel(topic=MCAP_TOPIC, message_encoding="json", schema_id=schema_id,
                                          metadata={c.name: c.unit for c in log.columns})
        if log.meta:
            writer.add_metadata(META, dict(log.meta))
        values = [c.values.tolist() for c in log.columns]
        names = log.names
        for row in zip(*values):
            stamp = int(round(row[0] * 1e9))
            writer.add_message(channel_id=channel, log_time=stamp, publish_time=stamp,
                               data=json.dumps(dict(zip(names, row))).encode())
        writer.finish()


def _split_header(cell: str) -> tuple[str, str]:
    cell = cell.strip()
    if cell.endswith("]") and "[" in cell:
        name, unit = cell[:-1].split("[", 1)
        return name, unit
    return cell, ""


def read_log(path: str | Path, what: str = "run log") -> RunLog:
    """A CSV or MCAP log (float64 values); LogError names the file and line of any problem."""
    from .input_limits import regular_file
    try:
        path = regular_file(path, what)  # exists, a regular file (not a FIFO), of a sane size
    except InputError as exc:
        raise LogError(str(exc)) from None
    if path.suffix.lower() == ".mcap":
        return _read_mcap(path)
    try:
        with open(path, newline="") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise LogError(f"{path}: cannot read: {exc}") from None
    lines = text.splitlines()
    meta: dict[str, str] = {}
    first = 1
    if lines and lines[0].startswith("#"):
        words = lines[0][1:].split()
        if not words or words[0] != META or not all("=" in w for w in words[1:]):
            raise LogError(f"{path}:1: not a wmr log: a first comment line is '# {META} key=value ...'")
        meta = dict(w.split("=", 1) for w in words[1:])
        lines, first = lines[1:], 2
    rows = list(csv.reader(lines))
    if len(rows) < 2:
        raise LogError(f"{path}: no data (a header and at least one row expected)")
    header = [_split_header(c) for c in rows[0]]
    names = [n for n, _ in header]
    if not names or names[0] != TIME:
        raise LogError(f"{path}:{first}: not a wmr log: the first column must be t[s]")
    data = []
    for lineno, row in enumerate(rows[1:], start=first + 1):
        if not row:
            continue
        try:
            values = [float(x) for x in row]
        except ValueError:
            raise LogError(f"{path}:{lineno}: missing or non-numeric value") from None
        if len(values) != len(names):
            raise LogError(f"{path}:{lineno}: missing or non-numeric value ({len(values)} of {len(names)} columns)")
        if not all(math.isfinite(v) for v in values):
            raise LogError(f"{path}:{lineno}: non-finite value")
        data.append(values)
    a = np.array(data, dtype=np.float64).reshape(-1, len(names))
    return RunLog(tuple(Column(n, u, a[:, i]) for i, (n, u) in enumerate(header)), meta)


def _read_mcap(path: Path) -> RunLog:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            meta = next((dict(m.metadata) for m in reader.iter_metadata() if m.name == META), {})
            rows, units = [], None
            for _schema, channel, message in reader.iter_messages(topics=[MCAP_TOPIC]):
                units = units or dict(channel.metadata)
                rows.append(json.loads(message.data))
    except (OSError, McapError, ValueError, AttributeError) as exc:
        raise LogError(f"{path}: not a readable MCAP log: {exc}") from None
    names = list(rows[0]) if rows else []  # JSON keeps the writer's column order
    if not names or names[0] != TIME or units is None or set(names) - set(units):
        raise LogError(f"{path}: no data on {MCAP_TOPIC} (or its first field is not t, or a field has no unit)")
    try:
        a = np.array([[float(r[n]) for n in names] for r in rows], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        raise LogError(f"{path}: a message lacks a field or has a non-numeric value") from None
    if not np.all(np.isfinite(a)):
        raise LogError(f"{path}: non-finite value")
    return RunLog(tuple(Column(n, units[n], a[:, i]) for i, n in enumerate(names)), meta)


def plot_series(log: RunLog, label: str, path: str | Path = "") -> Series:
    """The columns `host-tool plot` draws, from any run log."""
    missing = [n for n in PLOT_SIGNALS if n not in log.names]
    if missing:
        raise LogError(f"{path}:1: not a wmr log: no column {', '.join(missing)} "
                       f"(needs t, {', '.join(PLOT_SIGNALS)})")
    return Series(label, log[TIME], *(log[n] for n in PLOT_SIGNALS))


# ---- the runs' logs --------------------------------------------------------------------------

def telemetry_log(messages: Sequence[Telemetry], a: float,
                  extra: Iterable[Column] = (), meta: dict[str, str] | None = None) -> RunLog:
    """TELEMETRY messages: t from the firmware time, every field under its signal name and unit
    (protocol/wmr.toml), and the point h from the odometry (x_c + a cos psi, ...)."""
    from .protocol import Telemetry
    fields = [f for f in Telemetry.FIELDS if f.name != "time_ms"]
    t = np.array([m.time_ms for m in messages], dtype=np.float64) / 1000.0
    cols = [Column(TIME, "s", t)]
    for f in fields:
        dtype = np.float32 if f.type == "f32" else np.int64
        cols.append(Column(f.name, f.unit or "1",
                           np.array([getattr(m, f.name) for m in messages], dtype=dtype)))
    log = RunLog(tuple(cols))
    x_c, y_c, psi = (log[n].astype(np.float64) for n in ("x_c", "y_c", "psi"))
    h = [Column("x_h", "m", (x_c + a * np.cos(psi)).astype(np.float32)),
         Column("y_h", "m", (y_c + a * np.sin(psi)).astype(np.float32))]
    return RunLog((*cols, *h, *extra), dict(meta or {}))
