"""Issue 12 defect 10: every CLI input checked before work starts, one line naming the problem and
the limit, exit 2 (today's main gave tracebacks, numpy's internal messages, 28-hour runs, hangs on
a FIFO, or silently used the emulator / ignored a key / rounded 10.5 to 10)."""
from __future__ import annotations

import os
import time

import pytest

from wmrfil.cli import main


def _csv(tmp_path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("argv, message", [
    (["sim", "circle", "--duration", "1e9"], "must be at most 3600 s (one hour of robot time)"),
    (["sim", "circle", "--duration", "1e7"], "must be at most 3600 s"),
    (["sim", "circle", "--duration", "1e-9"], "must be >= 0.1"),
    (["sim", "circle", "--duration", "1e999"], "must be finite"),
    (["sim", "circle", "--noise", "1e300"], "must be at most 10 m"),
    (["track", "circle", "--port", ""], "argument --port: names no port"),
    (["track", "circle", "--duration", "-3"], "must be >= 0.1"),
    (["track", "circle", "--baud", "-5"], "argument --baud: invalid choice: -5"),
    (["teleop", "--keys", "wwxq"], "--keys: unknown key 'x' at position 3"),
    (["emulate", "--pd-rate", "10.5"], "argument --pd-rate: invalid int value: '10.5'"),
    (["emulate", "--pd-rate", "50"], "argument --pd-rate: invalid choice: 50"),
    (["emulate", "--speed", "1e9"], "must be at most 1000 times real time"),
    (["emulate", "--speed", "0.05"], "must be >= 0.1"),  # a tick per second at least: the HIL sample timeout
    (["train", "--samples", "1e9"], "not an integer: '1e9'"),
    (["train", "--samples", "10000000"], "must be at most 1e+06"),
    (["train", "--epochs", "10000000000"], "must be at most 100000"),
])
def test_out_of_range_options_are_refused_at_once(capsys, argv, message) -> None:
    started = time.monotonic()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err, err
    assert time.monotonic() - started < 5, "checked before any work"


@pytest.mark.parametrize("text, message", [
    ("t,x,y\n0,0,0\n10000000,1,1\n", ":3: time 1e+07 s outside [0, 3600] s"),
    ("t,x,y\n0,0,0\n1,3e38,-3e38\n", ":3: coordinate beyond 10000 m"),
    ("t,x,y\n0,0,0\n1e-9,1,1\n", ":3: the path moves faster than 100 m/s"),
    ("t,x,y\n0,0,0\n0.001,0,0\n", "ends at t = 0.001 s, before one control period"),
])
def test_unusable_csv_paths_are_refused(capsys, tmp_path, text, message) -> None:
    assert main(["sim", _csv(tmp_path, "p.csv", text), "--controller", "kinematic"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def test_a_fifo_is_refused_not_waited_on(capsys, tmp_path) -> None:
    fifo = tmp_path / "path.csv"
    os.mkfifo(fifo)
    assert main(["sim", str(fifo)]) == 2  # opening it would block until a writer came
    err = capsys.readouterr().err
    assert "is a FIFO; give a regular CSV path file" in err and err.count("\n") == 1
