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
    assert (flash_limit, ram_limit) == (28672, 8192)  # the control app, signed link included: issue 14 (firmware/config.mk)
    assert 0 < flash <= flash_limit and 0 < ram <= ram_limit
    elf = FIRMWARE / "build" / build_dir / "wmr.elf"
    emitted = emitted_functions(elf)
    for symbol in ("app_main", "wmr_app_base_tick", "wmr_app_handle_host_frame", "wmr_link_gate_link_frame",
                   "wmr_refbuf_sample", "wmr_decoder_feed_byte"):
        assert symbol in emitted, f"{symbol} missing from {elf}"


def emitted_functions(elf) -> set[str]:  # type: ignore[no-untyped-def]
    """The functions the image has code of: symbols, and (linked with LTO, which inlines most of
    the app into a few functions) the debug information's concrete and inlined instances, whose
    DW_AT_abstract_origin names the function."""
    nm = subprocess.run(["arm-none-eabi-nm", "--defined-only", str(elf)], capture_output=True, text=True,
                        check=True).stdout
    names = {re.sub(r"\..*$", "", p[2]) for p in (line.split() for line in nm.splitlines())
             if len(p) == 3 and p[1] in "tT"}
    info = subprocess.run(["arm-none-eabi-objdump", "--dwarf=info", str(elf)], capture_output=True, text=True,
                          check=True).stdout
    name_at: dict[str, str] = {}
    origins: set[str] = set()
    die, tag = "", ""
    for line in info.splitlines():
        m = re.match(r"\s*<\d+><([0-9a-f]+)>: Abbrev Number: \d+ \((\w+)\)", line)
        if m:
            die, tag = m.groups()
            continue
        if "DW_AT_name" in line:
            name_at[die] = line.rsplit(": ", 1)[-1].strip()
        elif "DW_AT_abstract_origin" in line and tag in ("DW_TAG_subprogram", "DW_TAG_inlined_subroutine"):
            origin = re.search(r"<0x([0-9a-f]+)>", line)
            if origin:
                origins.add(origin.group(1))
    return names | {name_at[o] for o in origins if o in name_at}
