"""tests/core_abi.py (the Python side's one description of the core's C ABI) against the headers:
sizeof of every mirrored struct and offsetof of every field, as the compiler lays them out."""
from __future__ import annotations

import subprocess

from core_abi import layout_program, python_layout

from .fwbuild import FIRMWARE, require_tool


def test_every_ctypes_mirror_has_the_c_layout(tmp_path) -> None:
    require_tool("gcc")
    require_tool("make")
    src, exe = tmp_path / "layout.c", tmp_path / "layout"
    src.write_text(layout_program())
    build = subprocess.run(["make", "-C", str(FIRMWARE), "--no-print-directory", "abi-layout", f"LAYOUT_SRC={src}",
                            f"OUT={exe}"], capture_output=True, text=True, timeout=60)  # make knows the flags
    assert build.returncode == 0, build.stdout + build.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True, timeout=10).stdout
    c_layout = {key: int(value) for key, value in (line.split() for line in out.splitlines())}
    py_layout = python_layout()
    assert len(c_layout) == len(py_layout) > 100
    wrong = {k: (c_layout[k], py_layout[k]) for k in py_layout if c_layout[k] != py_layout[k]}
    assert not wrong, f"ctypes mirror differs from the C layout (C, Python): {wrong}"
