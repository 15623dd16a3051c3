#!/usr/bin/env python3
"""Worst-case stack depth of the STM32 image from GCC's -fstack-usage files and the call graph in
the disassembly: the deepest chain from Reset_Handler, plus every interrupt handler nested on top
of it (each exception entry pushes 8 words, and 18 more for the FPU context: 104 bytes), plus a
stated margin. Indirect calls (blx) go to the functions named in --indirect (the control app's
sink: port_send). Prints the chain and fails when a frame is dynamic or recursion is found.

usage: stack_depth.py ELF BUILD_DIR [--indirect FN ...] [--objdump TOOL] [--size-tool TOOL]
The reserved stack is the ELF's .stack section; the check fails when the worst case exceeds it.
"""
from __future__ import annotations

import argparse
import functools
import re
import subprocess
import sys
from pathlib import Path

EXCEPTION_FRAME = 4 * (8 + 18)  # basic frame + FPU context (lazy stacking reserves it)
CALL = re.compile(r"\s(?:bl|b\.w|b|b\.n)\s+[0-9a-f]+ <([^>+]+)>")
FUNC = re.compile(r"^[0-9a-f]+ <([^>]+)>:$")


def plain(name: str) -> str:
    """GCC's clone names differ by a number between the .su file and the symbol table."""
    return re.sub(r"\.\d+$", "", name)


def frames(build: Path) -> dict[str, tuple[int, str]]:
    out: dict[str, tuple[int, str]] = {}
    for su in build.rglob("*.su"):
        for line in su.read_text().splitlines():
            where, size, kind = line.split("\t")
            name = plain(where.rsplit(":", 1)[-1])
            out[name] = max(out.get(name, (0, "static")), (int(size), kind))
    return out


def call_graph(elf: Path, objdump: str, indirect: list[str]) -> dict[str, set[str]]:
    text = subprocess.run([objdump, "-d", str(elf)], capture_output=True, text=True, check=True).stdout
    graph: dict[str, set[str]] = {}
    current = ""
    for line in text.splitlines():
        m = FUNC.match(line)
        if m:
            current = plain(m.group(1))
            graph.setdefault(current, set())
            continue
        c = CALL.search(line)
        if c and current and plain(c.group(1)) != current:  # b/bl to another function: a (tail) call
            graph[current].add(plain(c.group(1)))
        elif current and re.search(r"\s(?:blx|bx)\s+(?:r\d+|ip)\b", line):  # indirect (tail) call
            graph[current].update(indirect)
    return graph


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("elf", type=Path)
    ap.add_argument("build", type=Path)
    ap.add_argument("--indirect", nargs="*", default=["port_send"])
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--size-tool", default="arm-none-eabi-size")
    args = ap.parse_args()
    sizes = subprocess.run([args.size_tool, "-A", "-d", str(args.elf)], capture_output=True, text=True,
                           check=True).stdout
    stack = next((int(line.split()[1]) for line in sizes.splitlines() if line.startswith(".stack ")), 0)
    fr = frames(args.build)
    graph = call_graph(args.elf, args.objdump, args.indirect)
    dynamic = sorted(f for f, (_, kind) in fr.items() if "dynamic" in kind and f in graph)
    if dynamic:
        print(f"error: dynamic stack frames: {', '.join(dynamic)}")
        return 1

    @functools.lru_cache(maxsize=None)
    def depth(fn: str, path: tuple[str, ...] = ()) -> tuple[int, tuple[str, ...]]:
        if fn in path:
            raise RecursionError(" -> ".join(path + (fn,)))
        own = fr.get(fn, (0, ""))[0]  # library code without .su: counted 0, listed below
        best: tuple[int, tuple[str, ...]] = (0, ())
        for callee in graph.get(fn, ()):
            best = max(best, depth(callee, path + (fn,)))
        return own + best[0], (fn,) + best[1]

    try:
        main_depth, chain = depth("Reset_Handler")
        handlers = [f for f in graph if f.endswith(("_IRQHandler", "_Handler")) and f != "Reset_Handler"]
        isr = [(depth(h)[0] + EXCEPTION_FRAME, h) for h in handlers]
    except RecursionError as exc:
        print(f"error: recursion: {exc}")
        return 1
    isr_total = sum(d for d, _ in isr)
    worst = main_depth + isr_total
    no_su = sorted({f for f in chain if f not in fr})
    print(f"deepest chain {main_depth} B: " + " -> ".join(f"{f} {fr.get(f, (0, ''))[0]}" for f in chain))
    print("interrupts nested on top: " + ", ".join(f"{h} {d} B" for d, h in sorted(isr, reverse=True)) +
          f" (each with the {EXCEPTION_FRAME}-byte exception frame)")
    if no_su:
        print(f"without -fstack-usage (library code, counted 0): {', '.join(no_su)}")
    print(f"STACK worst={worst} reserved={stack} margin={stack - worst}")
    if worst > stack:
        print(f"error: the worst-case stack {worst} B exceeds the {stack} B reserved")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
