"""Fixtures for the firmware tests."""

from __future__ import annotations

import ctypes

import pytest

from .fwbuild import FIRMWARE, make_ok, require_tool


@pytest.fixture(scope="session")
def corelib() -> ctypes.CDLL:
    """firmware/core built as a shared library without sanitizers (make corelib)."""
    require_tool("gcc")
    make_ok("corelib")
    return ctypes.CDLL(str(FIRMWARE / "build" / "lib" / "libwmrcore.so"))
