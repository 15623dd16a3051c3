"""Where the control tick's instructions go: the tickbench profile build (-DTICKBENCH_PROFILE: one
30 s PROPOSED circle run, each control tick between two marker calls) under QEMU -icount with its
execution trace (-d in_asm,exec,nochain), every executed instruction attributed to its source
line (addr2line of the -g image) and from there to a part of the tick: the MLP's dense layers, its
sigmoid (the inlined activation of core/nn_gains.c), the MRAC, the framing (proto/), libm and the
core's trigonometry, memset/memcpy, and the rest. The counts are QEMU's own instructions, so the
parts add up to the tick exactly."""
from __future__ import annotations

import re
import shutil
import subprocess
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from ..errors import WmrError

PROFILE_TICKS = 300  # TICKBENCH_PROFILE's BENCH_TICKS
PARTS = ("MLP dense", "MLP sigmoid", "MRAC", "framing", "libm and trig", "memset/memcpy", "rest")
TRACE = re.compile(r"^Trace \d+: (0x[0-9a-f]+) \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/[0-9a-f]+\] (\S*)")
INSN = re.compile(r"^0x([0-9a-f]+):")
LIBM_SYMBOL = re.compile(r"^(__ieee754_|__kernel_|__math_|__ieee754|f?\w*f$|__aeabi_[fd]|__.*sf|__.*df)")


class ProfileError(WmrError):
    """The profile could not build, run or attribute the tick; the message says why."""


@dataclass(frozen=True)
class TickProfile:
    ticks: int
    worst: int                   # instructions of the most expensive control tick
    mean: float                  # instructions per control tick
    parts: dict[str, float]      # mean instructions per tick, by PARTS
    functions: dict[str, float]  # mean instructions per tick, by function (the ten largest)


def _activation_lines(nn_gains: Path) -> range:
    """The source lines of core/nn_gains.c's activation() (inlined into the layers)."""
    lines = nn_gains.read_text().splitlines()
    start = next(i for i, t in enumerate(lines, 1) if re.match(r"static .*int16_t activation\(", t))
    end = next(i for i, t in enumerate(lines[start:], start + 1) if t == "}")
    return range(start, end + 1)


def _sigmoid_addresses(elf: Path) -> set[int]:
    """Addresses of the sigmoid in the layers' assembly row loops (core/nn_gains.c), whose
    instructions all carry the line of their asm statement: from each SSAT (the requantised t's
    clamp) to the STRH that stores the activation."""
    tool = shutil.which("arm-none-eabi-objdump")
    if tool is None:
        raise ProfileError("arm-none-eabi-objdump is not installed (run tools/bootstrap)")
    text = subprocess.run([tool, "-d", "--no-show-raw-insn", str(elf)], capture_output=True, text=True,
                          check=True).stdout
    out: set[int] = set()
    inside = False
    for m in re.finditer(r"^\s*([0-9a-f]+):\s+(\S+)", text, re.M):
        mnemonic = m.group(2)
        inside = inside or mnemonic.startswith("ssat")
        if inside:
            out.add(int(m.group(1), 16))
            inside = not mnemonic.startswith("strh")
    return out


def _part(source: str, line: int, symbol: str, activation: range, sigmoid: bool = False) -> str:
    if source.endswith("core/nn_gains.c"):
        return "MLP sigmoid" if line in activation or sigmoid else "MLP dense"
    if source.endswith("arm_acle.h"):  # SMLAWB/SMLAWT, inlined only into the MLP's layer 1
        return "MLP dense"
    if source.endswith("core/mrac.c"):
        return "MRAC"
    if "/proto/" in source:
        return "framing"
    if source.endswith(("core/wmr_trig.c", "core/wmr_math.h")) or (source == "??" and LIBM_SYMBOL.match(symbol)):
        return "libm and trig"
    if symbol in ("memset", "memcpy", "memmove"):
        return "memset/memcpy"
    return "rest"


def _sources(elf: Path, addresses: list[int]) -> dict[int, tuple[str, int]]:
    tool = shutil.which("arm-none-eabi-addr2line")
    if tool is None:
        raise ProfileError("arm-none-eabi-addr2line is not installed (run tools/bootstrap)")
    proc = subprocess.run([tool, "-e", str(elf)], input="\n".join(hex(a) for a in addresses),
                          capture_output=True, text=True, check=True)
    out: dict[int, tuple[str, int]] = {}
    for address, text in zip(addresses, proc.stdout.splitlines()):
        source, _, line = text.partition(":")
        number = re.match(r"\d+", line)
        out[address] = (source, int(number.group()) if number else 0)
    return out


def trace_ticks(elf: Path, ticks: int = PROFILE_TICKS, timeout: float = 300.0) -> tuple[list[int], Counter[tuple[int, str]]]:
    """Run the profile image; per control tick its instructions, and executions per (address, symbol)."""
    qemu = shutil.which("qemu-system-arm")
    if qemu is None:
        raise ProfileError("qemu-system-arm is not installed (run tools/bootstrap)")
    proc = subprocess.Popen([qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-icount", "shift=0",
                             "-serial", "null", "-serial", "null", "-kernel", str(elf),
                             "-d", "in_asm,exec,nochain", "-D", "/dev/stdout"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    blocks: dict[str, tuple[int, ...]] = {}   # host TB pointer -> its guest instruction addresses
    pending: list[int] = []                   # the block just translated (its Trace line follows)
    executed: Counter[tuple[str, str]] = Counter()
    per_tick: list[int] = []
    counting, current = False, 0
    try:
        if proc.stdout is None:
            raise RuntimeError("invariant broken: proc.stdout is None")
        for text in proc.stdout:
            insn = INSN.match(text)
            if insn:
                pending.append(int(insn.group(1), 16))
                continue
            m = TRACE.match(text)
            if not m:
                continue
            host, symbol = m.group(1), m.group(3)
            if pending:
                blocks[host], pending = tuple(pending), []
            if symbol == "tickbench_tick_begin":
                counting, current = True, 0
            elif symbol == "tickbench_tick_end" and counting:
                counting = False
                per_tick.append(current)
                if len(per_tick) == ticks:
                    break
            elif counting:
                current += len(blocks.get(host, ()))
                executed[(host, symbol)] += 1
    finally:
        proc.kill()
        proc.wait(timeout=10)
    if len(per_tick) < ticks:
        raise ProfileError(f"the profile image traced {len(per_tick)} control ticks, not {ticks}")
    by_address: Counter[tuple[int, str]] = Counter()
    for (host, symbol), n in executed.items():
        for address in blocks.get(host, ()):
            by_address[(address, symbol)] += n
    return per_tick, by_address


def profile(fw: Path, build: Path) -> TickProfile:
    """Build the profile image into `build` and attribute its ticks' instructions."""
    cmd = ["make", "-s", "-j2", "-C", str(fw), "stm32f4", "APP=tickbench", "HIL=1", f"BUILD={build}",
           "OPT_STM32=-O2 -DTICKBENCH_PROFILE"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise ProfileError(f"building the tickbench profile image failed: {(proc.stderr or proc.stdout)[-300:]}")
    elf = build / "stm32f4-hil-tickbench" / "wmr.elf"
    per_tick, by_address = trace_ticks(elf)
    sources = _sources(elf, sorted({a for a, _ in by_address}))
    activation = _activation_lines(fw / "core" / "nn_gains.c")
    sigmoid = _sigmoid_addresses(elf)
    parts: Counter[str] = Counter()
    functions: Counter[str] = Counter()
    for (address, symbol), n in by_address.items():
        source, line = sources[address]
        parts[_part(source, line, symbol, activation, address in sigmoid)] += n
        functions[symbol] += n
    n = len(per_tick)
    if sum(parts.values()) != sum(per_tick):
        raise ProfileError("the attributed instructions do not add up to the traced ticks")
    return TickProfile(n, max(per_tick), sum(per_tick) / n, {p: parts[p] / n for p in PARTS},
                       {f: c / n for f, c in functions.most_common(10)})
