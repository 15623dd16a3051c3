"""The benchmark table: one row per measured figure, the machine it ran on, text and JSON forms."""
from __future__ import annotations

import math
import os
import platform
import re
import shutil
import subprocess
import sys
from dataclasses import asdict, dataclass, field


@dataclass(frozen=True)
class Figure:
    """One measured figure. `met` is None when the figure has no target."""
    group: str
    name: str
    value: float
    unit: str
    target: str = ""
    met: bool | None = None
    note: str = ""

    def verdict(self) -> str:
        return "" if self.met is None else ("met" if self.met else "NOT met")


@dataclass
class BenchTable:
    machine: str
    figures: list[Figure] = field(default_factory=list)
    elapsed_s: float = 0.0
    quick: bool = False

    def add(self, fig: Figure) -> None:
        if not math.isfinite(fig.value):
            raise ValueError(f"benchmark figure '{fig.name}' is not a finite number ({fig.value})")
        self.figures.append(fig)

    def as_dict(self) -> dict[str, object]:
        return {"machine": self.machine, "quick": self.quick, "elapsed_s": round(self.elapsed_s, 2),
                "figures": [asdict(f) | {"verdict": f.verdict()} for f in self.figures]}

    def markdown(self) -> str:
        lines = [f"Machine: {self.machine}", "",
                 "| # | figure | measured | target | |", "| --- | --- | --- | --- | --- |"]
        for f in self.figures:
            note = f" ({f.note})" if f.note else ""
            lines.append(f"| {f.group} | {f.name}{note} | {format_value(f.value)} {f.unit} | {f.target} | "
                         f"{f.verdict()} |")
        mode = "quick mode (short runs: figures are rough)" if self.quick else "full mode"
        lines += ["", f"{mode}; the bench took {self.elapsed_s:.0f} s"]
        return "\n".join(lines)


def format_value(v: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 1e6:
        return f"{v:.3g}"
    if abs(v) >= 100 or float(v).is_integer():
        return f"{v:,.0f}"
    return f"{v:.3g}"


def _first_line(cmd: list[str]) -> str:
    if shutil.which(cmd[0]) is None:
        return "absent"
    out = subprocess.run(cmd, capture_output=True, text=True).stdout.strip().splitlines()
    return out[0] if out else "?"


def machine_line() -> str:
    """CPU model, cores, OS, Python, compilers and QEMU: what the figures depend on."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            m = re.search(r"^model name\s*:\s*(.+)$", f.read(), re.M)
            cpu = m.group(1).strip() if m else cpu
    except OSError:
        pass
    gcc = _first_line(["gcc", "-dumpfullversion"])
    arm_ver = _first_line(["arm-none-eabi-gcc", "-dumpfullversion"])
    qemu = _first_line(["qemu-system-arm", "--version"])
    qemu_ver = (re.search(r"version (\S+)", qemu) or re.search(r"(\S+)$", qemu))
    return (f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
            f"Python {sys.version.split()[0]}, gcc {gcc}, arm-none-eabi-gcc {arm_ver}, "
            f"qemu-system-arm {qemu_ver.group(1) if qemu_ver else '?'}")
