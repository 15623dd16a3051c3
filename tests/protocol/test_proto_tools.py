"""The C unit tests, the cross build and cppcheck (make test), the fuzzer (briefly), and the
CRC residual tool."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from proto_helpers import PROTO_DIR, make


def test_make_test_units_arm_cppcheck(c_build: Path) -> None:
    result = subprocess.run(["make", "-s", "-C", str(PROTO_DIR), "test", f"BUILD={c_build}"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert re.search(r"wmr proto unit tests: [1-9]\d* checks, 0 failed", result.stdout), result.stdout
    if shutil.which("arm-none-eabi-gcc"):
        assert "arm-none-eabi-gcc: all codec sources build with -Werror" in result.stdout
    if shutil.which("cppcheck"):
        assert "cppcheck: clean" in result.stdout


def test_fuzz_decoder_briefly(c_build: Path, libfuzzer_missing: str | None) -> None:
    if libfuzzer_missing:
        pytest.skip(libfuzzer_missing)
    result = subprocess.run(["make", "-s", "-C", str(PROTO_DIR), "fuzz", f"BUILD={c_build}",
                             "FUZZ_SECONDS=3"], capture_output=True, text=True, timeout=120)
    log = result.stdout + result.stderr
    assert result.returncode == 0, log[-3000:]
    assert "ERROR:" not in log and "deadly signal" not in log
    runs = re.search(r"Done (\d+) runs in (\d+) second", log)
    assert runs is not None, log[-2000:]
    assert int(runs.group(1)) > 1000


def test_crc_residual_tool_quick(c_build: Path) -> None:
    make("residual", c_build)
    result = subprocess.run([str(c_build / "crc_residual"), "20000", "3"], capture_output=True,
                            text=True, check=True)
    rows = [json.loads(line) for line in result.stdout.splitlines()]
    assert {r["model"] for r in rows} == {"ber1e-3", "ber1e-2", "burst", "random", "raw-ber1e-2",
                                          "raw-random"}
    for r in rows:
        assert r["crc32c_trials"] > 19000 and r["crc32c_accepted"] == 0
