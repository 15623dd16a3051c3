#!/usr/bin/env python3
"""Flash and RAM of an STM32 image by module, from the GNU ld map file (standard library only).

Modules: each firmware source file (core/kinematic, targets/stm32f4/usart, app/echo, ...), the
gain-MLP weights on their own line (any input section whose name holds "gain_mlp"), libc, libm,
libgcc, the reserved stack and the linker's alignment padding. Flash counts what is loaded into
flash (.isr_vector, .text, .ARM.exidx, .data's initial values); RAM counts .data, .bss and the
stack, as tools/size_check.sh does, so the totals agree with it.

With link-time optimisation (LTO=1) the image's code comes out of one object of the link step
(*.ltrans.o), one section per function and datum (.text.NAME, .rodata.NAME, ...): those are given
to the source file that defines NAME, from the ELF's debug information (--elf; functions by their
line table, data by the compile unit that declares them). Code inlined into a function counts
where that function is defined; what has no name of a source file (merged strings, switch tables)
is "LTO: strings, switch tables".

usage: size_by_module.py MAP [--elf ELF] [--objdump TOOL] [--nm TOOL] [--json]
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

FLASH_ONLY = {".isr_vector", ".text", ".ARM.exidx", ".rodata"}
FLASH_AND_RAM = {".data"}
RAM_ONLY = {".bss", ".stack"}

OUTPUT_SECTION = re.compile(r"^(\.[\w.]+)\s+0x[0-9a-f]+\s+0x([0-9a-f]+)")
INPUT_WITH_NAME = re.compile(r"^ (\.[\w.]+|COMMON)\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+(\S.*)$")
INPUT_NAME_ONLY = re.compile(r"^ (\.[\w.]+|COMMON)\s*$")
INPUT_CONTINUED = re.compile(r"^\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+(\S.*)$")
FILL = re.compile(r"^ \*fill\*\s+0x[0-9a-f]+\s+0x([0-9a-f]+)")


LTRANS = re.compile(r"\.ltrans\d*\.ltrans\.o$|ltrans\d+\.o$")
CLONE = re.compile(r"\.(?:constprop|isra|part|cold|lto_priv|localalias)(?:\.\d+)?")
UNNAMED = "LTO: strings, switch tables"


def source_module(path: str) -> str:
    """core/mrac.c -> core/mrac, app/control/wmr_app.c -> app/control"""
    rel = re.sub(r"^.*?/firmware/", "", path)
    stem = rel.rsplit(".", 1)[0]
    return "/".join(stem.split("/")[:2]) if stem.startswith("app/") else stem


def symbol_sources(elf: Path, objdump: str, nm: str) -> tuple[dict[str, str], dict[str, set[str]]]:
    """({function symbol: its source file} from the line table, {declared name: source files})"""
    functions: dict[str, str] = {}
    out = subprocess.run([nm, "-l", "--defined-only", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[1] in "tTwW":
            functions[parts[2]] = parts[3].rsplit(":", 1)[0]
    declared: dict[str, set[str]] = defaultdict(set)
    info = subprocess.run([objdump, "--dwarf=info", str(elf)], capture_output=True, text=True,
                          check=True).stdout
    unit = None
    tag = None
    for line in info.splitlines():
        if "DW_TAG_" in line and "Abbrev Number" in line:
            tag = line.rsplit("(", 1)[-1].rstrip(")")
            if tag == "DW_TAG_compile_unit":
                unit = ""
            continue
        if "DW_AT_name" in line:
            name = line.rsplit(": ", 1)[-1].strip()
            if tag == "DW_TAG_compile_unit":
                unit = name if "<artificial>" not in name and "newlib" not in name else None
            elif unit and tag in ("DW_TAG_variable", "DW_TAG_subprogram"):
                declared[name].add(unit)
    return functions, declared


def lto_module(section: str, functions: dict[str, str], declared: dict[str, set[str]]) -> str:
    if section == ".isr_vector":
        return "targets/stm32f4/startup"
    m = re.match(r"\.(?:text|rodata|data|bss)\.(.+?)(?:\.str1\.\d+)?$", section)
    if not m:
        return UNNAMED
    name = m.group(1)
    if name in functions:
        return source_module(functions[name])
    base = re.sub(r"\.\d+$", "", CLONE.sub("", name))  # a clone, or a function's static (name.N)
    if base in functions:
        return source_module(functions[base])
    units = declared.get(base, set())
    return " | ".join(sorted({source_module(u) for u in units})) if units else UNNAMED


def module_of(section: str, origin: str, lto: tuple[dict[str, str], dict[str, set[str]]] | None = None) -> str:
    if "gain_mlp" in section:
        return "gain-MLP weights"
    if LTRANS.search(origin):
        return lto_module(section, *lto) if lto else "LTO (give --elf)"
    lib = re.search(r"lib(c_nano|c|m|gcc)\.a\(", origin)
    if lib:
        return {"c_nano": "libc", "c": "libc", "m": "libm", "gcc": "libgcc"}[lib.group(1)]
    obj = re.match(r"(?:.*/)?build/[^/]+/(.+)\.o$", origin)
    if obj:
        path = obj.group(1)
        return "/".join(path.split("/")[:2]) if path.startswith("app/") else path
    return origin


def parse(map_text: str, lto: tuple[dict[str, str], dict[str, set[str]]] | None = None
          ) -> tuple[dict[str, dict[str, int]], dict[str, int]]:
    """Returns ({module: {"flash": n, "ram": n}}, {output section: size})."""
    modules: dict[str, dict[str, int]] = defaultdict(lambda: {"flash": 0, "ram": 0})
    sections: dict[str, int] = {}
    body = map_text.split("Linker script and memory map", 1)[1]
    current = None
    pending_name = None

    def add(module: str, size: int) -> None:
        if current in FLASH_ONLY or current in FLASH_AND_RAM:
            modules[module]["flash"] += size
        if current in FLASH_AND_RAM or current in RAM_ONLY:
            modules[module]["ram"] += size

    for line in body.splitlines():
        out = OUTPUT_SECTION.match(line)
        if out:
            current = out.group(1)
            sections[current] = int(out.group(2), 16)
            pending_name = None
            if current == ".stack":
                add("stack (reserved)", sections[current])
            continue
        if current is None or current == ".stack":
            continue
        fill = FILL.match(line)
        if fill:
            add("alignment padding", int(fill.group(1), 16))
            continue
        full = INPUT_WITH_NAME.match(line)
        if full:
            add(module_of(full.group(1), full.group(3), lto), int(full.group(2), 16))
            pending_name = None
            continue
        name_only = INPUT_NAME_ONLY.match(line)
        if name_only:
            pending_name = name_only.group(1)
            continue
        cont = INPUT_CONTINUED.match(line)
        if cont and pending_name is not None:
            add(module_of(pending_name, cont.group(2), lto), int(cont.group(1), 16))
            pending_name = None
    return {k: v for k, v in modules.items() if v["flash"] or v["ram"]}, sections


def main(argv: list[str]) -> int:
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) >= 2 else 2
    path = Path(argv[1])
    try:
        text = path.read_text()
    except OSError as err:
        print(f"size_by_module: cannot read {path}: {err.strerror}", file=sys.stderr)
        return 2
    if "Linker script and memory map" not in text:
        print(f"size_by_module: {path} is not a GNU ld map file", file=sys.stderr)
        return 2
    opts = argv[2:]

    def opt(flag: str, default: str | None = None) -> str | None:
        return opts[opts.index(flag) + 1] if flag in opts[:-1] else default

    elf = opt("--elf")
    lto = None
    if elf and ".ltrans" in text:
        try:
            lto = symbol_sources(Path(elf), opt("--objdump", "arm-none-eabi-objdump") or "",
                                 opt("--nm", "arm-none-eabi-nm") or "")
        except (OSError, subprocess.CalledProcessError) as err:
            print(f"size_by_module: cannot read the debug information of {elf}: {err}", file=sys.stderr)
            return 2
    modules, sections = parse(text, lto)
    flash_total = sum(sections.get(s, 0) for s in FLASH_ONLY | FLASH_AND_RAM)
    ram_total = sum(sections.get(s, 0) for s in FLASH_AND_RAM | RAM_ONLY)
    if "--json" in opts:
        print(json.dumps({"modules": modules, "flash": flash_total, "ram": ram_total}, indent=2))
        return 0
    print(f"{'module':32} {'flash':>8} {'RAM':>8}")
    for name, use in sorted(modules.items(), key=lambda kv: (-kv[1]["flash"], -kv[1]["ram"])):
        print(f"{name:32} {use['flash']:8d} {use['ram']:8d}")
    print(f"{'total':32} {flash_total:8d} {ram_total:8d}")
    counted_flash = sum(m["flash"] for m in modules.values())
    counted_ram = sum(m["ram"] for m in modules.values())
    if (counted_flash, counted_ram) != (flash_total, ram_total):
        print(
            f"warning: modules sum to {counted_flash} flash / {counted_ram} RAM, the sections to "
            f"{flash_total} / {ram_total}: the map has lines this script does not understand",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
