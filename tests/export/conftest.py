"""Fixtures: the core library built with the committed header, quantised and float."""

from __future__ import annotations

import ctypes
import shutil

import pytest

from . import c_abi


@pytest.fixture(scope="session")
def c_compiler() -> None:
    if shutil.which("gcc") is None:
        pytest.fail("gcc is not installed (tools/bootstrap installs it)")


@pytest.fixture(scope="session")
def lib_quantised(c_compiler: None, tmp_path_factory: pytest.TempPathFactory) -> ctypes.CDLL:
    """core with firmware/generated/gain_mlp.h as committed (the firmware's model)."""
    return c_abi.load(tmp_path_factory.mktemp("quantised") / "libcore_q.so")


@pytest.fixture(scope="session")
def lib_float(c_compiler: None, tmp_path_factory: pytest.TempPathFactory) -> ctypes.CDLL:
    """core with the same header's float weights (-DWMR_GAIN_MLP_FLOAT)."""
    return c_abi.load(tmp_path_factory.mktemp("float") / "libcore_f.so", float_weights=True)
