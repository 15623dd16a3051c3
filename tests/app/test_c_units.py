"""The C unit tests of the application pieces (firmware/app/control/tests), under ASan/UBSan at
both PD rates, with the firmware's warning set; and cppcheck over the application."""
from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from .harness import FIRMWARE

WARNINGS = ["-Wall", "-Wextra", "-Werror", "-Wshadow", "-Wdouble-promotion", "-Wconversion", "-Wundef",
            "-Wstrict-prototypes", "-Wmissing-prototypes"]
INCLUDES = ["-I.", "-Icore", "-Ihal", "-Iapp", "-Iapp/control", "-Iconfig", "-Igenerated", "-Iproto", "-Itests"]
APP_SOURCES = ["app/control/refbuf.c", "app/control/track_ref.c", "app/control/param_store.c", "app/control/wmr_app.c",
               "app/control/proposed_adaptor.c"]
PROTO_SOURCES = ["proto/wmr_cobs.c", "proto/wmr_crc32c.c", "proto/wmr_frame.c", "proto/wmr_messages.c",
                 "proto/wmr_params.c"]


@pytest.mark.parametrize("pd_rate_hz", [10, 100])
def test_app_unit_tests_pass_under_sanitizers(pd_rate_hz, tmp_path) -> None:
    if shutil.which("gcc") is None:
        pytest.fail("gcc is not installed (tools/bootstrap installs it)")
    exe = tmp_path / "app_units"
    core = sorted(str(p.relative_to(FIRMWARE)) for p in (FIRMWARE / "core").glob("*.c"))
    cmd = ["gcc", "-std=c99", *WARNINGS, *INCLUDES, f"-DWMR_PD_RATE_HZ={pd_rate_hz}", "-O1", "-g",
           "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "app/control/tests/test_app_units.c", "tests/check.c",
           *APP_SOURCES, *core, *PROTO_SOURCES, "-lm", "-o", str(exe)]
    build = subprocess.run(cmd, cwd=FIRMWARE, capture_output=True, text=True, timeout=120)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    m = re.search(r"app unit tests: (\d+) checks, 0 failed", run.stdout)
    assert m and int(m.group(1)) >= 70, run.stdout


def test_cppcheck_clean_on_the_application() -> None:
    if shutil.which("cppcheck") is None:
        pytest.fail("cppcheck is not installed (tools/bootstrap installs it)")
    for pd in ("10", "100"):
        proc = subprocess.run(["cppcheck", "--std=c99", "--enable=warning,style,performance,portability",
                               "--error-exitcode=1", "--inline-suppr", "--quiet", "--suppress=missingIncludeSystem",
                               f"-DWMR_PD_RATE_HZ={pd}", *INCLUDES, "app/control"],
                              cwd=FIRMWARE, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
