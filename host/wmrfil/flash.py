"""Write the STM32 image to the board: ROM serial bootloader (stm32flash), ST-Link (st-flash) or
OpenOCD, each verifying after writing. The library builds and runs the command line;
`host-tool flash` only wraps it. Every failure is a `FlashError` naming what to install or check.

Over the ROM bootloader (ST's AN3155) the chip is asked for its id first (`probe_chip`), and a
chip that is not the board file's MCU is refused before anything is written; stm32flash then
resumes that session (-c), erases, writes, verifies and starts the image. Its failures are told
apart (`explain_stm32flash_failure`): a refused write, a verify mismatch, a port that went away.
"""
from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import serial

from .errors import WmrError

FLASH_BASE = 0x0800_0000
FLASH_SIZE = 1024 * 1024  # STM32F405 (the F411 and F446 have 512 KB: the image keeps to 64 KB anyway)
RAM_RANGES = ((0x2000_0000, 0x2002_0000), (0x1000_0000, 0x1001_0000))  # SRAM, CCM
METHODS = ("serial", "stlink", "openocd")
INSTALL_HINT = {"stm32flash": "apt-get install stm32flash", "st-flash": "apt-get install stlink-tools",
                "openocd": "apt-get install openocd"}


class FlashError(WmrError):
    pass


# AN2606 "product ID" the ROM bootloader's GET_ID answers, by the board files' MCU names
CHIP_IDS = {"STM32F405": 0x413, "STM32F411": 0x431, "STM32F446": 0x421}
KNOWN_CHIPS = {0x413: "STM32F405/407/415/417", 0x431: "STM32F411", 0x421: "STM32F446", 0x423: "STM32F401xB/C",
               0x433: "STM32F401xD/E", 0x419: "STM32F42x/43x", 0x410: "STM32F10x medium-density",
               0x412: "STM32F10x low-density", 0x414: "STM32F10x high-density"}
DEFAULT_BOARD = "wmr_f405"
ACK, NACK = 0x79, 0x1F


def boards_dir() -> Path:
    from .resources import firmware_dir
    return firmware_dir() / "boards"


def board_mcu(board: str) -> str:
    """The MCU named by firmware/boards/BOARD.toml."""
    path = boards_dir() / f"{board}.toml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in boards_dir().glob("*.toml")))
        raise FlashError(f"unknown board '{board}' (boards: {known})")
    mcu = tomllib.loads(path.read_text())["board"]["mcu"]
    if mcu not in CHIP_IDS:
        raise FlashError(f"board {board}: no bootloader chip id known for {mcu}")
    return str(mcu)


def is_pty(port: str) -> bool:
    """A pseudo-terminal (an emulator or a socat bridge): it carries no parity bit."""
    return port.startswith("/dev/pts/")


def serial_mode(port: str) -> str:
    """The ROM bootloader talks 8E1; a pty cannot set parity (Linux clears PARENB), so 8N1 there."""
    return "8n1" if is_pty(port) else "8e1"


@dataclass(frozen=True)
class FlashPlan:
    method: str
    image: Path
    argv: tuple[str, ...]

    @property
    def tool(self) -> str:
        return self.argv[0]


def check_image(path: Path) -> str:
    """'elf', 'bin' or 'hex' if the file is an STM32 (Cortex-M) image for flash at 0x08000000."""
    if not path.exists():
        raise FlashError(f"image {path} not found (build it with `make -C firmware stm32f4`)")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FlashError(f"cannot read image {path}: {exc}") from None
    if data[:4] == b"\x7fELF":
        if len(data) < 52 or data[4] != 1 or data[5] != 1:
            raise FlashError(f"{path} is an ELF file but not a 32-bit little-endian one: not an STM32 image")
        machine = struct.unpack_from("<H", data, 18)[0]
        entry = struct.unpack_from("<I", data, 24)[0]
        if machine != 40:
            raise FlashError(f"{path} is an ELF file for machine {machine}, not ARM (40): not an STM32 image")
        if not FLASH_BASE <= entry < FLASH_BASE + FLASH_SIZE:
            raise FlashError(f"{path}: entry point 0x{entry:08X} is outside the STM32 flash at 0x08000000")
        return "elf"
    if path.suffix.lower() == ".hex":
        return _check_hex(path, data)
    return _check_bin(path, data)


def _check_vectors(path: Path, sp: int, reset: int) -> None:
    if not any(lo < sp <= hi for lo, hi in RAM_RANGES):
        raise FlashError(f"{path}: first word 0x{sp:08X} is not an initial stack pointer in STM32 RAM: "
                         "not an STM32 image")
    if not (reset & 1 and FLASH_BASE <= reset < FLASH_BASE + FLASH_SIZE):
        raise FlashError(f"{path}: reset vector 0x{reset:08X} is not a Thumb address in flash: not an STM32 image")


def _check_bin(path: Path, data: bytes) -> str:
    if len(data) < 8:
        raise FlashError(f"{path} is {len(data)} bytes: too short for a vector table, not an STM32 image")
    if len(data) > FLASH_SIZE:
        raise FlashError(f"{path} is {len(data)} bytes, more than the 1 MB of flash")
    _check_vectors(path, *struct.unpack_from("<II", data, 0))
    return "bin"


def _check_hex(path: Path, data: bytes) -> str:
    base, first = 0, bytearray()
    start_address = None
    for lineno, raw in enumerate(data.decode("ascii", errors="replace").splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        try:
            if not line.startswith(":"):
                raise ValueError
            rec = bytes.fromhex(line[1:])
            if len(rec) < 5 or len(rec) != rec[0] + 5 or sum(rec) & 0xFF:
                raise ValueError
        except ValueError:
            raise FlashError(f"{path}:{lineno}: not a valid Intel HEX record") from None
        kind, addr, payload = rec[3], (rec[1] << 8) | rec[2], rec[4:-1]
        if kind == 4:
            base = int.from_bytes(payload, "big") << 16
        elif kind == 0 and start_address is None:
            start_address = base + addr
            first += payload
        elif kind == 0 and base + addr == (start_address or 0) + len(first) and len(first) < 8:
            first += payload
    if start_address is None:
        raise FlashError(f"{path}: no data records")
    if start_address != FLASH_BASE:
        raise FlashError(f"{path}: data starts at 0x{start_address:08X}, not the flash at 0x08000000")
    if len(first) < 8:
        raise FlashError(f"{path}: too short for a vector table")
    _check_vectors(path, *struct.unpack_from("<II", bytes(first), 0))
    return "hex"


def plan_flash(image: Path, method: str = "serial", port: str | None = None, baud: int = 115200,
               resume: bool = False) -> FlashPlan:
    """The verified-write command line for one method (the image is checked first)."""
    if method not in METHODS:
        raise FlashError(f"unknown flashing method '{method}' (known: {', '.join(METHODS)})")
    kind = check_image(image)
    img = str(image)
    if method == "serial":
        if not port:
            raise FlashError("--via serial needs --port: the USB-serial adapter on USART1 (PA9/PA10), with BOOT0 "
                             "high and a reset so the ROM bootloader answers")
        if not port.startswith(("/dev/", "COM")) or (port.startswith("/dev/") and not Path(port).exists()):
            raise FlashError(f"port {port} does not exist (is the adapter plugged in? ls /dev/ttyUSB* /dev/ttyACM*)")
        if kind == "elf":
            raise FlashError(f"stm32flash writes .bin or .hex images, not ELF: use {image.with_suffix('.bin')}")
        # resume (-c): the session probe_chip opened, so no second 0x7F init is sent
        argv = ("stm32flash", "-b", str(baud), "-m", serial_mode(port), *(("-c",) if resume else ()),
                "-w", img, "-v", "-g", f"0x{FLASH_BASE:08x}", port)
    elif method == "stlink":
        if kind == "elf":
            raise FlashError(f"st-flash writes .bin or .hex images, not ELF: use {image.with_suffix('.bin')}")
        argv = (("st-flash", "--reset", "--format", "ihex", "write", img) if kind == "hex"
                else ("st-flash", "--reset", "write", img, f"0x{FLASH_BASE:08x}"))
    else:
        where = f"{img} 0x{FLASH_BASE:08x}" if kind == "bin" else img
        argv = ("openocd", "-f", "interface/stlink.cfg", "-f", "target/stm32f4x.cfg",
                "-c", f"program {where} verify reset exit")
    return FlashPlan(method, image, argv)


def _expect_ack(port: serial.Serial, what: str) -> None:
    got = port.read(1)
    if got != bytes([ACK]):
        raise FlashError(f"the ROM bootloader on {port.port} answered {got.hex() or 'nothing'} to {what} "
                         "(not ACK): reset the board with BOOT0 high and try again")


def probe_chip(port_name: str, baud: int = 115200, timeout: float = 1.0) -> int:
    """Open a bootloader session (0x7F) and return the chip's product id (GET_ID, 0x02)."""
    parity = serial.PARITY_NONE if is_pty(port_name) else serial.PARITY_EVEN
    try:
        port = serial.Serial(port_name, baud, parity=parity, timeout=timeout)
    except (serial.SerialException, OSError) as exc:
        raise FlashError(f"cannot open {port_name}: {exc}") from None
    with port:
        try:
            port.reset_input_buffer()
            port.write(b"\x7f")
            got = port.read(1)
            if got not in (bytes([ACK]), bytes([NACK])):  # NACK: a session is open already
                raise FlashError(f"no answer from the ROM bootloader on {port_name}: set BOOT0 high, press reset, "
                                 "check the adapter's TX goes to PA10 and RX to PA9, then try again")
            port.write(b"\x02\xfd")
            _expect_ack(port, "GET_ID")
            reply = port.read(4)
            if len(reply) != 4 or reply[0] != 1 or reply[3] != ACK:
                raise FlashError(f"the ROM bootloader on {port_name} sent a malformed GET_ID reply ({reply.hex()}): "
                                 "reset the board with BOOT0 high and try again")
        except (serial.SerialException, OSError) as exc:
            raise FlashError(f"{port_name} failed while asking the chip's id ({exc}): reconnect the adapter and "
                             "try again") from None
    return (reply[1] << 8) | reply[2]


def check_chip(chip_id: int, board: str) -> None:
    mcu = board_mcu(board)
    if chip_id != CHIP_IDS[mcu]:
        found = KNOWN_CHIPS.get(chip_id, "an unknown part")
        raise FlashError(f"the chip answers with id 0x{chip_id:03X} ({found}), but board {board} is an {mcu} "
                         f"(0x{CHIP_IDS[mcu]:03X}): nothing written; connect the right board or pass its --board")


def explain_stm32flash_failure(out: str, port: str) -> str:
    """One line saying what went wrong in a failed stm32flash run, and what to do."""
    gone = not os.path.exists(port)
    verify = re.search(r"Failed to verify at address (0x[0-9a-fA-F]+), expected (0x[0-9a-fA-F]+) and found "
                       r"(0x[0-9a-fA-F]+)", out)
    write = re.search(r"Failed to write memory at address (0x[0-9a-fA-F]+)", out)
    if gone:
        return (f"the port {port} went away while flashing (adapter unplugged?): reconnect it, reset the board "
                "with BOOT0 high and flash again (the board holds a partial image until then)")
    if verify:
        a, e, f = verify.groups()
        return (f"verify failed at {a}: wrote {e}, read back {f}; the flash did not take the image: check the "
                "supply is 2.7-3.6 V (word programming), then flash again")
    if write:
        return (f"the bootloader refused the write at {write.group(1)} (NACK): the flash is write- or "
                "read-protected; remove it with `stm32flash -u PORT` (write) or `-k PORT` (read, erases the chip), "
                "then flash again")
    if "Failed to erase" in out:
        return ("the bootloader refused the erase (NACK): the flash is protected; remove it with "
                "`stm32flash -u PORT` or `-k PORT`, then flash again")
    last = out.strip().splitlines()[-1] if out.strip() else "no output"
    return f"stm32flash failed ({last}): check the port, BOOT0 high and a reset into the bootloader"


def flash_serial(image: Path, port: str | None, baud: int = 115200, board: str = DEFAULT_BOARD,
                 timeout: float = 120.0, on_start: Callable[[tuple[str, ...]], None] | None = None) -> str:
    """Check the image and the chip, then write, verify and start it with stm32flash (on_start
    is told its command line once the chip is known to be the board's)."""
    plan = plan_flash(image, "serial", port, baud, resume=True)
    if port is None:
        raise RuntimeError("invariant broken: port is None")
    if shutil.which("stm32flash") is None:
        raise FlashError(f"stm32flash is not installed: {INSTALL_HINT['stm32flash']}")
    check_chip(probe_chip(port, baud), board)
    if on_start:
        on_start(plan.argv)
    start = time.monotonic()
    try:
        proc = subprocess.run(plan.argv, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise FlashError(f"stm32flash did not finish within {timeout:g} s: reset the board with BOOT0 high "
                         "and flash again") from None
    out = (proc.stdout + proc.stderr).strip()
    if proc.returncode != 0:
        raise FlashError(explain_stm32flash_failure(out, port))
    if "Wrote and verified" not in out and "Done." not in out:
        raise FlashError(f"stm32flash ended without confirming the write ({out.splitlines()[-1] if out else 'no output'})"
                         ": flash again with --verbose")
    return out + f"\n({time.monotonic() - start:.1f} s)"


def run_flash(plan: FlashPlan, timeout: float = 120.0) -> str:
    """Run the tool; returns its output. Missing tool, missing board or failed verify: FlashError."""
    if shutil.which(plan.tool) is None:
        raise FlashError(f"{plan.tool} is not installed: {INSTALL_HINT[plan.tool]}")
    try:
        proc = subprocess.run(plan.argv, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise FlashError(f"{plan.tool} did not finish within {timeout:g} s (is the board connected and powered?)") from None
    out = (proc.stdout + proc.stderr).strip()
    if proc.returncode != 0:
        last = out.splitlines()[-1] if out else f"exit status {proc.returncode}"
        hint = {"serial": "check the port, BOOT0 high and a reset into the bootloader",
                "stlink": "check the ST-Link's USB cable, SWD wiring and the board's power",
                "openocd": "check the ST-Link's USB cable, SWD wiring and the board's power"}[plan.method]
        raise FlashError(f"{plan.tool} failed ({last}): {hint}")
    return out
