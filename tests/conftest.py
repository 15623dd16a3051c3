"""Fixtures shared across the test folders."""
from __future__ import annotations

import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def libfuzzer_missing(tmp_path_factory: pytest.TempPathFactory) -> str | None:
    """Why clang cannot build a libFuzzer target here, or None when it can (the fuzz tests skip
    with that reason; tools/bootstrap installs clang with libFuzzer)."""
    clang = shutil.which("clang-14") or shutil.which("clang")
    if clang is None:
        return "clang is not installed"
    tmp = tmp_path_factory.mktemp("libfuzzer_probe")
    src = tmp / "probe.c"
    src.write_text("#include <stdint.h>\n#include <stddef.h>\n"
                   "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n")
    probe = subprocess.run([clang, "-fsanitize=fuzzer", str(src), "-o", str(tmp / "probe")],
                           capture_output=True, text=True)
    return None if probe.returncode == 0 else f"clang lacks libFuzzer: {probe.stderr.strip()[:200]}"
