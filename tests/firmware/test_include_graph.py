"""The firmware's include graph has no cycle, counted by module (x.c and x.h are one module, as a
reader follows them): the generated codec sits above a fixed runtime (framing, COBS, CRC, limits)
and nothing below includes back up (nanopb's pb_encode.c, MAVLink's protocol.h do the same)."""
from __future__ import annotations

import re
from pathlib import Path

from .fwbuild import FIRMWARE

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def module_graph(root: Path) -> dict[str, set[str]]:
    """module (path without suffix, relative to root) -> the modules it includes."""
    files = [p for p in root.rglob("*") if p.suffix in (".c", ".h") and "build" not in p.parts]
    by_name: dict[str, list[Path]] = {}
    for p in files:
        by_name.setdefault(p.name, []).append(p)
    graph: dict[str, set[str]] = {}
    for p in files:
        me = str(p.relative_to(root).with_suffix(""))
        deps = graph.setdefault(me, set())
        for name in INCLUDE.findall(p.read_text(errors="replace")):
            local = p.parent / name
            targets = [local] if local.exists() else by_name.get(Path(name).name, [])
            # a header found in several folders (targets' hal_*.h, boards' board.h): each is a candidate
            deps.update(str(t.relative_to(root).with_suffix("")) for t in targets)
        deps.discard(me)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the path, 2 done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_checker_finds_a_cycle(tmp_path: Path) -> None:
    (tmp_path / "a.h").write_text('#include "b.h"\n')
    (tmp_path / "b.c").write_text('#include "b.h"\n#include "a.h"\n')
    (tmp_path / "b.h").write_text("\n")
    assert find_cycle(module_graph(tmp_path)) in (["a", "b", "a"], ["b", "a", "b"])
    (tmp_path / "b.c").write_text('#include "b.h"\n')
    assert find_cycle(module_graph(tmp_path)) is None


def test_firmware_include_graph_has_no_cycle() -> None:
    graph = module_graph(FIRMWARE)
    assert len(graph) > 50 and "proto/wmr_frame" in graph
    cycle = find_cycle(graph)
    assert cycle is None, "include cycle: " + " -> ".join(cycle or [])
