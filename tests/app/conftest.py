"""Fixtures for the firmware application tests: the native binary built with ASan/UBSan."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from .harness import build_native


@pytest.fixture(scope="session")
def native_binary() -> Path:
    if shutil.which("make") is None or shutil.which("gcc") is None:
        pytest.fail("make and gcc are needed (tools/bootstrap installs them)")
    return build_native(10, sanitize=True)


@pytest.fixture(scope="session")
def native_binary_pd100() -> Path:
    return build_native(100, sanitize=True)
