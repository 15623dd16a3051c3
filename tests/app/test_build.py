"""The STM32F405 images (motors and HIL io) carry the control application, build clean with
arm-none-eabi-gcc -Werror and fit in 64 KB of flash and 20 KB of RAM."""
from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from .harness import FIRMWARE

SIZE_LINE = re.compile(r"^SIZE flash=(\d+) ram=(\d+) flash_limit=(\d+) ram_limit=(\d+)$", re.M)


@pytest.mark.parametrize("make_target,build_dir", [("stm32f4", "stm32f4"), ("stm32f4-hil", "stm32f4-hil")])
def test_stm32_image_with_the_app_fits(make_target, build_dir, capsys) -> None:
    if shutil.which("arm-none-eabi-gcc") is None:
        pytest.fail("arm-none-eabi-gcc is not installed (tools/bootstrap installs it)")
    proc = subprocess.run(["make", "-C", str(FIRMWARE), "--no-print-directory", make_target], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "warning:" not in proc.stdout + proc.stderr
    m = SIZE_LINE.search(proc.stdout)
    assert m, proc.stdout
    flash, ram, flash_limit, ram_limit = map(int, m.groups())
    with capsys.disabled():
        print(f"\n[app build] {make_target}: flash {flash} B, RAM {ram} B (limits {flash_limit}, {ram_limit})")
    assert (flash_limit, ram_limit) == (65536, 8192)  # the control app: issue 14 (firmware/config.mk)
    assert 0 < flash <= flash_limit and 0 < ram <= ram_limit
    elf = FIRMWARE / "build" / build_dir / "wmr.elf"
    nm = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    for symbol in ("app_main", "wmr_app_base_tick", "wmr_app_handle_host_frame", "wmr_link_gate_link_frame",
                   "wmr_refbuf_sample", "wmr_decoder_feed_byte"):
        assert re.search(rf" T {symbol}$", nm, re.M), f"{symbol} missing from {elf}"
