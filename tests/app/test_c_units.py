"""The C unit tests of the application pieces (firmware/app/control/tests), under ASan/UBSan at
both PD rates, and cppcheck over the application: both built by firmware/Makefile (the one place
that knows the sources and the flags), as `make test` runs them."""
from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from .harness import FIRMWARE


@pytest.mark.parametrize("pd_rate_hz", [10, 100])
def test_app_unit_tests_pass_under_sanitizers(pd_rate_hz) -> None:
    if shutil.which("gcc") is None:
        pytest.fail("gcc is not installed (tools/bootstrap installs it)")
    run = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "app-unit-tests", f"PD_RATE_HZ={pd_rate_hz}"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "-fsanitize=address,undefined" in (FIRMWARE / "build" / f"app-tests-pd{pd_rate_hz}" / ".flags").read_text()
    m = re.search(r"app unit tests: (\d+) checks, 0 failed", run.stdout)
    assert m and int(m.group(1)) >= 70, run.stdout


def test_cppcheck_clean_on_the_application() -> None:
    if shutil.which("cppcheck") is None:
        pytest.fail("cppcheck is not installed (tools/bootstrap installs it)")
    for pd in ("10", "100"):
        proc = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "cppcheck", "CPPCHECK_DIRS=app/control",
                               f"PD_RATE_HZ={pd}"], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
