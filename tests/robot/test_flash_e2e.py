"""Flashing end to end (issue 17): `host-tool flash --via serial` runs the real stm32flash against
an emulated STM32 ROM bootloader (an3155.py) on a pty, the written flash then boots under QEMU
and answers VERSION with the build id of the image; each failure of a broken bootloader or port
exits 2 with one line saying what to do."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from an3155 import FLASH_BASE, Bootloader, Faults
from qemu_board import QemuBoard

from wmrfil.cli import main
from wmrfil.link import Link

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"


@pytest.fixture(scope="module")
def image() -> Path:
    if shutil.which("stm32flash") is None:
        pytest.fail("stm32flash is not installed (tools/bootstrap installs it)")
    proc = subprocess.run(["make", "-C", str(FIRMWARE), "--no-print-directory", "stm32f4"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr
    return FIRMWARE / "build" / "stm32f4" / "wmr.bin"


def flash(bl: Bootloader, image: Path, *extra: str) -> int:
    return main(["flash", str(image), "--via", "serial", "--port", bl.port, *extra])


def test_flash_writes_verifies_and_the_image_boots(image: Path, tmp_path: Path, capsys) -> None:
    data = image.read_bytes()
    with Bootloader() as bl:
        assert flash(bl, image) == 0
    assert "flashed and verified" in capsys.readouterr().out
    assert bytes(bl.flash[:len(data)]) == data
    assert bl.flash[len(data):0x0800_C000 - FLASH_BASE] == b"\xff" * (0xC000 - len(data))  # erased, unwritten
    assert bl.log[:4] == ["init", "GET_ID", "GET_VERSION", "GET"] or bl.log[:2] == ["init", "GET_ID"]
    sectors = -(-len(data) // 0x4000)  # the F4's first four sectors are 16 KB each; the image fits them
    assert sectors <= 4 and f"ERASE {','.join(str(i) for i in range(sectors))}" in bl.log
    assert bl.go_address == FLASH_BASE
    assert sum(1 for e in bl.log if e.startswith("READ 0x08")) >= len(data) // 256  # verified block by block
    # boot what was written: the whole 1 MB flash as QEMU's kernel
    flash_file = tmp_path / "flash.bin"
    flash_file.write_bytes(bytes(bl.flash))
    expected = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=REPO, capture_output=True,
                              text=True, check=True).stdout.strip()[:31]
    qemu = QemuBoard(flash_file, tmp_path)
    try:
        with Link(qemu.link_path) as link:
            version = link.handshake()
    finally:
        qemu.close()
    assert version.build_id == expected


@pytest.mark.parametrize("faults, message", [
    (Faults(nack_write_from=0x0800_4000), "refused the write at 0x08004000"),
    (Faults(stuck_byte=0x0800_1234), "verify failed at 0x08001234"),
    (Faults(chip_id=0x410), "id 0x410 (STM32F10x medium-density), but board wmr_f405 is an STM32F405"),
])
def test_a_broken_bootloader_exits_2_with_what_to_do(image: Path, faults: Faults, message: str, capsys) -> None:
    with Bootloader(faults=faults) as bl:
        assert flash(bl, image) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and "Traceback" not in "\n".join(err), err
    if faults.chip_id != 0x413:  # refused before anything ran or was written: the one line alone
        assert len(err) == 1 and not any(e.startswith(("ERASE", "WRITE")) for e in bl.log)
    else:  # what ran, then what went wrong and what to do
        assert len(err) == 2 and err[0].startswith("running: stm32flash")


def test_a_port_that_vanishes_mid_write_exits_2(image: Path, capsys) -> None:
    with Bootloader(faults=Faults(vanish_after_bytes=8192)) as bl:
        assert flash(bl, image) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "went away while flashing" in err[-1] and "flash again" in err[-1], err
    assert bl.written_bytes == 8192


def test_no_bootloader_on_the_port(image: Path, capsys) -> None:
    """A port where nothing answers (BOOT0 low: the application runs, or nothing is connected)."""
    import os
    import tty
    master, slave = os.openpty()
    tty.setraw(master)
    try:
        assert main(["flash", str(image), "--via", "serial", "--port", os.ttyname(slave)]) == 2
    finally:
        os.close(slave)
        os.close(master)
    assert "no answer from the ROM bootloader" in capsys.readouterr().err
