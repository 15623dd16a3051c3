"""Flash and RAM of the STM32F405 robot image (APP=control, HIL=0): sections from the ELF,
modules from `make size-report JSON=1` (the linker map), grouped by folder for the table."""
from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .firmware_cost import BenchError

FLASH_SECTIONS = (".isr_vector", ".text", ".rodata", ".ARM.exidx", ".data")
RAM_SECTIONS = (".data", ".bss", ".stack")


@dataclass(frozen=True)
class ImageSize:
    flash: int
    ram: int
    sections: dict[str, int]
    modules: dict[str, dict[str, int]]

    def by_group(self) -> dict[str, dict[str, int]]:
        """Modules summed by folder (core, crypto, app/control, targets/stm32f4, proto); the libraries,
        the gain-MLP weights, the stack and padding keep their own lines."""
        groups: dict[str, dict[str, int]] = {}
        for name, use in self.modules.items():
            parts = name.split("/")
            group = "/".join(parts[:-1]) if len(parts) == 3 or parts[0] in ("core", "crypto", "proto") else name
            g = groups.setdefault(group, {"flash": 0, "ram": 0})
            g["flash"] += use.get("flash", 0)
            g["ram"] += use.get("ram", 0)
        return groups


def measure_size(fw: Path, hil: bool = False, signed: bool = True) -> ImageSize:
    """The control image's sizes (APP=control; `hil`: the HIL=1 image, build/stm32f4-hil; not
    `signed`: the SIGNED_LINK=0 image, build/stm32f4[-hil]-unsigned)."""
    proc = subprocess.run(["make", "-s", "-C", str(fw), "size-report", "JSON=1", f"HIL={int(hil)}",
                           f"SIGNED_LINK={int(signed)}"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise BenchError(f"make size-report failed: {(proc.stderr or proc.stdout).strip()[-300:]}")
    start = proc.stdout.find("{")
    try:
        report = json.loads(proc.stdout[start:])
    except ValueError:
        raise BenchError(f"make size-report JSON=1 printed no JSON: {proc.stdout[-200:]!r}") from None
    size_tool = shutil.which("arm-none-eabi-size")
    if size_tool is None:
        raise BenchError("arm-none-eabi-size is not installed (run tools/bootstrap)")
    build = "stm32f4" + ("-hil" if hil else "") + ("" if signed else "-unsigned")
    out = subprocess.run([size_tool, "-A", str(fw / "build" / build / "wmr.elf")],
                         capture_output=True, text=True, check=True).stdout
    sections = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0] in set(FLASH_SECTIONS) | set(RAM_SECTIONS):
            sections[parts[0]] = int(parts[1])
    return ImageSize(int(report["flash"]), int(report["ram"]), sections, report["modules"])
