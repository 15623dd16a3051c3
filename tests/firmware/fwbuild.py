"""Helpers for the firmware tests: running make in firmware/."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"


def run_make(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    """Run make in firmware/ and return the finished process (output captured, not checked)."""
    return subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def make_ok(*args: str, timeout: float = 300.0) -> str:
    """Run make and fail the test with its output when it fails; returns stdout."""
    proc = run_make(*args, timeout=timeout)
    if proc.returncode != 0:
        pytest.fail(f"make {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc.stdout


def require_tool(name: str) -> None:
    if shutil.which(name) is None:
        pytest.fail(f"{name} is not installed (tools/bootstrap installs it)")


def build_dirs(*settings: str) -> tuple[Path, Path]:
    """(native build directory, STM32 build directory) for these make settings."""
    out = make_ok("print-dirs", *settings)
    fields = dict(item.split("=", 1) for item in out.split())
    return FIRMWARE / fields["NATIVE_DIR"], FIRMWARE / fields["STM32_DIR"]
