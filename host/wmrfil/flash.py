"""Write the STM32 image to the board: ROM serial bootloader (stm32flash), ST-Link (st-flash) or
OpenOCD, each verifying after writing. The library builds and runs the command line;
`host-tool flash` only wraps it. Every failure is a `FlashError` naming what to install or check.
"""
from __future__ import annotations

import shutil
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .errors import WmrError

FLASH_BASE = 0x0800_0000
FLASH_SIZE = 1024 * 1024  # STM32F405
RAM_RANGES = ((0x2000_0000, 0x2002_0000), (0x1000_0000, 0x1001_0000))  # SRAM, CCM
METHODS = ("serial", "stlink", "openocd")
INSTALL_HINT = {"stm32flash": "apt-get install stm32flash", "st-flash": "apt-get install stlink-tools",
                "openocd": "apt-get install openocd"}


class FlashError(WmrError):
    pass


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


def plan_flash(image: Path, method: str = "serial", port: str | None = None, baud: int = 115200) -> FlashPlan:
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
        argv = ("stm32flash", "-b", str(baud), "-w", img, "-v", "-g", f"0x{FLASH_BASE:08x}", port)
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
