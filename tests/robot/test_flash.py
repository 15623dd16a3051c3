import os
import stat
import struct
from pathlib import Path

import pytest

from wmrfil.cli import main
from wmrfil.flash import FlashError, check_image, plan_flash, run_flash


def stm32_bin(path: Path) -> Path:
    path.write_bytes(struct.pack("<II", 0x2002_0000, 0x0800_0101) + bytes(504))
    return path


def to_hex(data: bytes, base: int = 0x0800_0000) -> str:
    def rec(kind: int, addr: int, payload: bytes) -> str:
        body = bytes([len(payload), addr >> 8, addr & 0xFF, kind]) + payload
        return ":" + (body + bytes([(-sum(body)) & 0xFF])).hex().upper()
    lines = [rec(4, 0, (base >> 16).to_bytes(2, "big"))]
    lines += [rec(0, i, data[i:i + 16]) for i in range(0, len(data), 16)]
    return "\n".join(lines + [":00000001FF"]) + "\n"


def elf_header(machine: int, entry: int) -> bytes:
    h = bytearray(52)
    h[:6] = b"\x7fELF\x01\x01"
    struct.pack_into("<HHI", h, 16, 2, machine, 1)
    struct.pack_into("<I", h, 24, entry)
    return bytes(h)


def test_command_lines_for_each_tool(tmp_path):
    img = stm32_bin(tmp_path / "wmr.bin")
    port = tmp_path / "ttyUSB0"
    port.touch()
    # (a file in /dev is what the check wants; use a real one that always exists)
    assert plan_flash(img, "serial", "/dev/null").argv == (
        "stm32flash", "-b", "115200", "-m", "8e1", "-w", str(img), "-v", "-g", "0x08000000", "/dev/null")
    assert plan_flash(img, "stlink").argv == ("st-flash", "--reset", "write", str(img), "0x08000000")
    assert plan_flash(img, "openocd").argv == (
        "openocd", "-f", "interface/stlink.cfg", "-f", "target/stm32f4x.cfg", "-c",
        f"program {img} 0x08000000 verify reset exit")
    hexf = tmp_path / "wmr.hex"
    hexf.write_text(to_hex(img.read_bytes()))
    assert plan_flash(hexf, "stlink").argv == ("st-flash", "--reset", "--format", "ihex", "write", str(hexf))
    elf = tmp_path / "wmr.elf"
    elf.write_bytes(elf_header(40, 0x0800_0189))
    assert plan_flash(elf, "openocd").argv[-1] == f"program {elf} verify reset exit"


@pytest.mark.parametrize("content, message", [
    (struct.pack("<II", 0x1234, 0x0800_0101), "not an initial stack pointer"),
    (struct.pack("<II", 0x2001_0000, 0x0800_0100), "not a Thumb address"),
    (b"\x01\x02", "too short"),
])
def test_not_an_stm32_bin(tmp_path, content, message):
    f = tmp_path / "x.bin"
    f.write_bytes(content)
    with pytest.raises(FlashError, match=message):
        check_image(f)


def test_not_an_stm32_elf_or_hex(tmp_path):
    elf = tmp_path / "x.elf"
    elf.write_bytes(elf_header(62, 0x401000))  # x86-64
    with pytest.raises(FlashError, match="not ARM"):
        check_image(elf)
    hexf = tmp_path / "x.hex"
    hexf.write_text(":10000000ZZ\n")
    with pytest.raises(FlashError, match=r"x.hex:1: not a valid Intel HEX"):
        check_image(hexf)
    hexf.write_text(to_hex(struct.pack("<II", 0x2002_0000, 0x0800_0101) + bytes(8), base=0x0000_0000))
    with pytest.raises(FlashError, match="not the flash at 0x08000000"):
        check_image(hexf)


def test_missing_file_port_and_method(tmp_path):
    with pytest.raises(FlashError, match="not found"):
        plan_flash(tmp_path / "none.bin", "stlink")
    img = stm32_bin(tmp_path / "wmr.bin")
    with pytest.raises(FlashError, match="needs --port"):
        plan_flash(img, "serial")
    with pytest.raises(FlashError, match="/dev/ttyNOPE does not exist"):
        plan_flash(img, "serial", "/dev/ttyNOPE")
    with pytest.raises(FlashError, match="unknown flashing method"):
        plan_flash(img, "jtag")


def fake_tool(tmp_path: Path, name: str, script: str) -> None:
    bindir = tmp_path / "bin"
    bindir.mkdir(exist_ok=True)
    tool = bindir / name
    tool.write_text("#!/bin/sh\n" + script + "\n")
    tool.chmod(tool.stat().st_mode | stat.S_IEXEC)


def test_tool_missing_and_board_missing(tmp_path, monkeypatch):
    img = stm32_bin(tmp_path / "wmr.bin")
    monkeypatch.setenv("PATH", str(tmp_path / "bin"))
    with pytest.raises(FlashError, match="st-flash is not installed: apt-get install stlink-tools"):
        run_flash(plan_flash(img, "stlink"))
    fake_tool(tmp_path, "st-flash", "echo 'Could not find any ST-Link devices' >&2; exit 255")
    with pytest.raises(FlashError, match="ST-Link devices.*check the ST-Link's USB cable"):
        run_flash(plan_flash(img, "stlink"))
    fake_tool(tmp_path, "st-flash", "echo \"$@\" > " + str(tmp_path / "args") + "; echo 'Flash written and verified!'")
    assert "verified" in run_flash(plan_flash(img, "stlink"))
    assert (tmp_path / "args").read_text().split() == ["--reset", "write", str(img), "0x08000000"]


def test_cli_flash_errors_are_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path / "bin") + os.pathsep + "/usr/bin:/bin")
    img = stm32_bin(tmp_path / "wmr.bin")
    assert main(["flash", str(tmp_path / "none.bin"), "--via", "stlink"]) == 2
    assert main(["flash", str(img), "--via", "serial"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("host-tool: error: image") and "needs --port" in err[-1]
