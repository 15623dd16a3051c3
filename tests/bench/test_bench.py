"""`host-tool bench --quick` (issue 8) in CI: every row is there, every figure is a finite number,
verdicts match their flags, and the firmware bench really ran the PROPOSED tick. No timing is
asserted: the figures depend on the machine."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from wmrfil.bench import BenchTable, Figure
from wmrfil.bench.firmware_cost import BenchError, parse_tick_line

ROOT = Path(__file__).resolve().parents[2]

# (group, a piece of the figure's name) for every row the issue asks for
EXPECTED_ROWS = [
    ("1", "QEMU -icount, float weights"), ("1", "QEMU -icount, 8-bit weights"),
    ("1", "QEMU -icount, 16-bit weights"), ("1", "native build, float weights"),
    ("1", "native build, 8-bit weights"), ("1", "native build, 16-bit weights"),
    ("1", "of which the gain MLP, 8-bit"), ("1", "TELEMETRY packed"),
    ("1", "control tick traced"), ("1", "of which MLP dense"), ("1", "of which MLP sigmoid"),
    ("1", "of which MRAC"), ("1", "of which framing"), ("1", "of which libm"), ("1", "of which rest"),
    ("2", "STM32 image flash"), ("2", "STM32 image RAM"), ("2", "section .text"), ("2", "section .bss"),
    # no libm row: the image links nothing of libm (docs/firmware.md, "The core's trigonometry")
    ("2", "module core"), ("2", "module gain-MLP weights"), ("2", "module libc"),
    ("3", "FIL speed-up, native lockstep"), ("3", "FIL speed-up, QEMU"),
    ("4", "1 core"), ("4", "2 cores"),
    ("5", "firmware -> host"), ("5", "host -> firmware"), ("5", "highest control rate"),
    ("1", "control tick at 100 Hz"), ("5", "firmware -> host at 100 Hz as the tickbench"),
    ("5", "firmware -> host at 100 Hz, path streamed"), ("5", "host -> firmware at 100 Hz, path streamed"),
    ("6", "training time"), ("6", "export time, `host-tool export --bits 8`"),
    ("6", "export time, `host-tool export --bits 16`"),
    ("7", "signed VELOCITY_CMD verified"), ("7", "forged VELOCITY_CMD refused"), ("7", "MAC and verifier code"),
    ("2", "without the signed link"), ("7", "the signed link in the robot image"),
]


@pytest.fixture(scope="module")
def quick_bench() -> dict:  # type: ignore[type-arg]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    proc = subprocess.run([sys.executable, "-m", "wmrfil", "bench", "--quick", "--json"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=900)  # the traced tick: minutes when loaded
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_quick_bench_has_every_row_with_finite_figures(quick_bench: dict) -> None:  # type: ignore[type-arg]
    figures = quick_bench["figures"]
    assert quick_bench["quick"] is True and quick_bench["machine"]
    for group, piece in EXPECTED_ROWS:
        assert any(f["group"] == group and piece in f["name"] for f in figures), (group, piece)
    for f in figures:
        assert isinstance(f["value"], (int, float)) and math.isfinite(f["value"]), f
        assert f["verdict"] == ("" if f["met"] is None else "met" if f["met"] else "NOT met"), f
    # the rows that carry a target say whether it is met
    targeted = [f for f in figures if f["target"]]
    assert {f["group"] for f in targeted} >= {"1", "2", "3", "4", "5"}
    assert all(f["met"] is not None for f in targeted)


def test_quick_bench_measured_the_real_tick(quick_bench: dict) -> None:  # type: ignore[type-arg]
    """The tickbench images tracked in TRACK throughout, native and STM32 agreed on the duties,
    and the counts are plausible instruction counts (not zero, not a wrapped counter)."""
    ticks = [f for f in quick_bench["figures"] if f["name"].startswith("control tick, STM32F405")]
    assert len(ticks) == 3
    for f in ticks:
        assert "WARNING" not in f["note"], f
        assert 1_000 < f["value"] < 1_000_000, f
    # the 100 Hz build ran ten times the ticks of the 90 s circles (4,500 at 10 Hz) and tracked throughout
    fast = next(f for f in quick_bench["figures"] if f["name"].startswith("control tick at 100 Hz"))
    assert "WARNING" not in fast["note"] and "over 45,000 ticks" in fast["note"], fast
    assert 1_000 < fast["value"] < 1_000_000, fast
    # the traced parts add up to the traced mean tick (each instruction counted once)
    figures = {f["name"]: f for f in quick_bench["figures"]}
    traced = next(f for name, f in figures.items() if name.startswith("control tick traced"))
    parts = [f["value"] for name, f in figures.items() if "(traced, mean per tick)" in name]
    mean = float(traced["note"].split()[1].rstrip(";").replace(",", ""))
    assert len(parts) == 7 and abs(sum(parts) - mean) <= 7  # rounding of 7 parts
    sizes = {f["name"]: f["value"] for f in quick_bench["figures"] if f["group"] == "2"}
    assert sizes["module gain-MLP weights"] > 0
    assert sizes["STM32 image flash (APP=control, HIL=0)"] >= sizes["module gain-MLP weights"]


def test_quick_bench_markdown_has_one_line_per_figure(quick_bench: dict) -> None:  # type: ignore[type-arg]
    table = BenchTable(quick_bench["machine"], quick=True)
    for f in quick_bench["figures"]:
        table.add(Figure(**{k: v for k, v in f.items() if k != "verdict"}))
    text = table.markdown()
    assert text.startswith("Machine: ")
    assert sum(line.startswith("| ") for line in text.splitlines()) == len(quick_bench["figures"]) + 2  # + header and rule


def test_table_refuses_a_figure_that_is_not_a_number() -> None:
    table = BenchTable("m")
    with pytest.raises(ValueError, match="not a finite number"):
        table.add(Figure("1", "x", float("nan"), "B"))


def test_tick_line_parse_names_a_missing_result() -> None:
    with pytest.raises(BenchError, match="no result line"):
        parse_tick_line(b"garbage\r\n", "QEMU")
    line = (b"tickbench ticks=4500 runs=5 pd_steps=1 weight_bits=8 cycles_min=1 cycles_mean=2 cycles_max=3 "
            b"cycles_hz=168000000 track_ticks=4500 late_error_mm=19 wire_bytes=7 nn_cycles_mean=5 "
            b"pack_cycles_mean=6 nn_hash=7 checksum=-4\r\n")
    assert parse_tick_line(line, "QEMU")["checksum"] == -4
