"""Cost of the whole 10 Hz control tick (firmware/app/tickbench): instructions on the STM32F405
image under QEMU with -icount shift=0, and ns per tick on the native build, for float, 8-bit and
16-bit gain-MLP weights. Each variant builds into its own directory under a temporary folder, so
neither the committed header nor the firmware's own build directories are touched."""
from __future__ import annotations

import re
import select
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import WmrError
from ..control_clock import ControlClock

TICK_LINE = re.compile(
    rb"tickbench ticks=(\d+) runs=(\d+) pd_steps=(\d+) weight_bits=(\d+) cycles_min=(\d+) "
    rb"cycles_mean=(\d+) cycles_max=(\d+) cycles_hz=(\d+) track_ticks=(\d+) late_error_mm=(-?\d+) "
    rb"wire_bytes=(\d+) nn_cycles_mean=(\d+) pack_cycles_mean=(\d+) nn_hash=(\d+) checksum=(-?\d+)\r?\n")
KEYS = ("ticks", "runs", "pd_steps", "weight_bits", "min", "mean", "max", "hz", "track_ticks",
        "late_error_mm", "wire_bytes", "nn_mean", "pack_mean", "nn_hash", "checksum")
ICOUNT_NS_PER_INSN = 1.0  # -icount shift=0: 2^0 ns of virtual time per instruction
STM32_HZ = 168_000_000


class BenchError(WmrError):
    """A benchmark could not build or run its subject; the message says which and why."""


@dataclass(frozen=True)
class TickRun:
    weights: str            # "float", "8-bit", "16-bit"
    instructions: float     # per control tick, STM32 image under QEMU -icount shift=0
    instructions_max: float
    ticks: int              # control ticks the max and mean are over
    native_ns: float        # per control tick, native build
    wire_bytes_per_s: float  # firmware -> host bytes per second of the run (TELEMETRY, HEARTBEAT, ACK)
    tracked: bool           # every tick ended in TRACK: the PROPOSED controller ran throughout
    checksums_agree: bool   # native and STM32 computed the same duties (float32 on both)
    weight_bits: int        # what the image reports (32 = float)
    nn_instructions: float  # of which: the gain MLP alone (run apart, same counter)
    pack_instructions: float  # of which: packing one TELEMETRY frame (run apart)


def parse_tick_line(out: bytes, where: str) -> dict[str, int]:
    m = TICK_LINE.search(out)
    if not m:
        raise BenchError(f"tickbench on {where} printed no result line: {out[-200:]!r}")
    return dict(zip(KEYS, map(int, m.groups())))


def _make(fw: Path, build: Path, target: str, extra_flag: str, settings: tuple[str, ...] = ()) -> None:
    cmd = ["make", "-s", "-j2", "-C", str(fw), target, "APP=tickbench", "HIL=1", f"BUILD={build}", *settings]
    if extra_flag:
        cmd.append(f"{'OPT_NATIVE' if target == 'native' else 'OPT_STM32'}=-O2 {extra_flag}")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
        raise BenchError(f"building tickbench ({target}, {extra_flag or 'default'}) failed: {tail}")


def _build_dirs(fw: Path, build: Path, settings: tuple[str, ...]) -> dict[str, Path]:
    """The tickbench build directories of these settings, as the Makefile names them (print-dirs)."""
    out = subprocess.run(["make", "-s", "--no-print-directory", "-C", str(fw), "print-dirs", "APP=tickbench", "HIL=1",
                          f"BUILD={build}", *settings], capture_output=True, text=True).stdout.split()
    dirs = {k: Path(v) for k, v in (d.split("=", 1) for d in out if "=" in d)}
    if set(dirs) != {"NATIVE_DIR", "STM32_DIR"}:
        raise BenchError(f"make print-dirs gave {out!r}")
    return {k: v if v.is_absolute() else fw / v for k, v in dirs.items()}


def export_header(bits: int, out: Path) -> float:
    """`host-tool export --bits N --out FILE` as a user types it; returns its wall time (s)."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "wmrfil", "export", "--bits", str(bits), "--out", str(out)],
                          capture_output=True, text=True)
    took = time.perf_counter() - start
    if proc.returncode != 0:
        raise BenchError(f"host-tool export --bits {bits} failed: {proc.stderr.strip()[-300:]}")
    return took


def run_qemu(elf: Path, timeout: float = 60.0,
             parse: Callable[[bytes, str], dict[str, int]] = parse_tick_line) -> dict[str, int]:
    qemu = shutil.which("qemu-system-arm")
    if qemu is None:
        raise BenchError("qemu-system-arm is not installed (run tools/bootstrap)")
    proc = subprocess.Popen([qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none",
                             "-icount", "shift=0", "-serial", "stdio", "-serial", "null", "-kernel", str(elf)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        if proc.stdout is None:
            raise BenchError("QEMU started without an output pipe")
        ready, _, _ = select.select([proc.stdout], [], [], timeout)
        line = proc.stdout.readline() if ready else b""
    finally:
        proc.kill()
        proc.wait(timeout=10)
    return parse(line, "QEMU")


def run_native(binary: Path, parse: Callable[[bytes, str], dict[str, int]] = parse_tick_line) -> dict[str, int]:
    try:
        proc = subprocess.run([str(binary)], input=b"", capture_output=True, timeout=60)
    except subprocess.TimeoutExpired:
        raise BenchError(f"{binary} printed no result within 60 s") from None
    return parse(proc.stdout, "the native build")


def measure_variant(fw: Path, build: Path, weights: str, extra_flag: str, clock: ControlClock | None = None) -> TickRun:
    """One tickbench variant; `clock`: built at that control rate (CONTROL_RATE_HZ, its wheel loop as
    fast: PD_RATE_HZ = the control rate), default the definition's."""
    clock = clock or ControlClock.default()
    settings = () if clock.is_default else (*clock.make_setting, f"PD_RATE_HZ={clock.rate_hz}")
    for target in ("native", "stm32f4"):
        _make(fw, build, target, extra_flag, settings)
    dirs = _build_dirs(fw, build, settings)
    nat = run_native(dirs["NATIVE_DIR"] / "wmr-native")
    arm = run_qemu(dirs["STM32_DIR"] / "wmr.elf")
    if arm["hz"] != STM32_HZ:
        raise BenchError(f"the STM32 image counts at {arm['hz']} Hz, not QEMU's {STM32_HZ} (RCC detection?)")
    counts_per_insn = STM32_HZ * ICOUNT_NS_PER_INSN * 1e-9
    run_s = arm["ticks"] / arm["runs"] * clock.period_s
    return TickRun(weights, arm["mean"] / counts_per_insn, arm["max"] / counts_per_insn, arm["ticks"], float(nat["mean"]),
                   arm["wire_bytes"] / run_s, arm["track_ticks"] == arm["ticks"] == nat["track_ticks"],
                   abs(arm["checksum"] - nat["checksum"]) <= 1, arm["weight_bits"],
                   arm["nn_mean"] / counts_per_insn, arm["pack_mean"] / counts_per_insn)


def measure_ticks(fw: Path, tmp: Path) -> tuple[list[TickRun], float]:
    """Float, 8-bit (committed header) and 16-bit (exported to tmp) variants; also the export time."""
    header_dir = tmp / "gain16"
    header_dir.mkdir()
    export_s = export_header(16, header_dir / "gain_mlp.h")
    variants = (("float", "-DWMR_GAIN_MLP_FLOAT"), ("8-bit", ""),
                # -iquote dirs come before -I dirs for #include "gain_mlp.h": the temp header wins
                ("16-bit", f"-iquote {header_dir}"))
    runs = [measure_variant(fw, tmp / f"build-{name}", name, flag) for name, flag in variants]
    expected = {"float": 32, "8-bit": 8, "16-bit": 16}
    for r in runs:
        if r.weight_bits != expected[r.weights]:
            raise BenchError(f"the {r.weights} tickbench build reports {r.weight_bits}-bit weights")
    return runs, export_s
