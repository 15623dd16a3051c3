"""The core library built with a chosen gain_mlp.h (the export's own compile step, so the tests
run the C the export measures), with the ABI of tests/core_abi.py bound."""

from __future__ import annotations

import ctypes
from pathlib import Path

from core_abi import MRAC_MODES as MODES, Mat2, bind  # noqa: F401  (MODES: the tests' name)
from wmrfil.learn.export import compile_core_library


def load(out: Path, header_dir: Path | None = None, float_weights: bool = False) -> ctypes.CDLL:
    return bind(ctypes.CDLL(str(compile_core_library(out, header_dir, float_weights, target="corelib"))))


def mat2(m) -> Mat2:  # type: ignore[no-untyped-def]
    out = Mat2()
    for i in range(2):
        for j in range(2):
            out[i][j] = float(m[i][j])
    return out


def from_mat2(m: Mat2) -> list[list[float]]:
    return [[m[i][j] for j in range(2)] for i in range(2)]
