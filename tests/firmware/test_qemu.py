"""Boot the STM32F405 image under QEMU (netduinoplus2): banner over USART1, bytes echoed back on
USART1 and USART2. QEMU 7.2: the i-th -serial is USART i+1; its USART drops bytes until the
firmware enables it, so nothing is sent before the banner shows the firmware is up."""

from __future__ import annotations

import os
import selectors
import socket
import subprocess
import time
from pathlib import Path

import pytest

from .fwbuild import FIRMWARE, make_ok, require_tool

BOOT_TIMEOUT_S = 20.0


def read_until(read_chunk, wanted: bytes, timeout: float) -> bytes:  # type: ignore[no-untyped-def]
    """Call read_chunk(seconds_left) until wanted appears in what was read, or time runs out."""
    data = b""
    deadline = time.monotonic() + timeout
    while wanted not in data:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        data += read_chunk(left)
    return data


class QemuBoard:
    """qemu-system-arm running an image: USART1 on pipes (stdio), USART2 on a UNIX socket."""

    def __init__(self, elf: Path, hil_socket: Path) -> None:
        require_tool("qemu-system-arm")
        self.proc = subprocess.Popen(
            [
                "qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none",
                "-chardev", f"socket,id=hil,path={hil_socket},server=on,wait=off",
                "-serial", "stdio", "-serial", "chardev:hil", "-kernel", str(elf),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        assert self.proc.stdout is not None and self.proc.stdin is not None
        os.set_blocking(self.proc.stdout.fileno(), False)
        self.selector = selectors.DefaultSelector()
        self.selector.register(self.proc.stdout, selectors.EVENT_READ)
        self.hil_path = hil_socket

    def link_read(self, timeout: float) -> bytes:
        assert self.proc.stdout is not None
        if not self.selector.select(min(timeout, 0.5)):
            return b""
        return self.proc.stdout.read() or b""

    def link_write(self, data: bytes) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def connect_hil(self) -> socket.socket:
        deadline = time.monotonic() + 5.0
        while True:
            try:
                s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                s.connect(str(self.hil_path))
                return s
            except OSError:
                s.close()
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait(timeout=10)


@pytest.fixture
def board(tmp_path: Path, request: pytest.FixtureRequest):  # type: ignore[no-untyped-def]
    hil = request.param
    make_ok("stm32f4", f"HIL={hil}")
    elf = FIRMWARE / "build" / ("stm32f4-hil" if hil else "stm32f4") / "wmr.elf"
    qemu = QemuBoard(elf, tmp_path / "hil.sock")
    yield hil, qemu
    qemu.close()


@pytest.mark.parametrize("board", [0, 1], indirect=True, ids=["motors", "hil"])
def test_qemu_boots_prints_banner_and_echoes(board) -> None:  # type: ignore[no-untyped-def]
    hil, qemu = board
    banner = read_until(qemu.link_read, b"Hz\r\n", BOOT_TIMEOUT_S)
    assert banner.startswith(b"wmr-fil echo firmware; stm32f405 sysclk "), banner
    # QEMU's RCC reads as 0; the firmware notices and assumes QEMU's fixed 168 MHz core clock.
    assert b"sysclk 168 MHz (RCC reads 0: emulator clock assumed)" in banner
    assert (b"; io hil;" if hil else b"; io motors;") in banner
    assert banner.endswith(b"; pd 10 Hz\r\n")

    # USART1: every byte value comes back, in order.
    payload = bytes(range(256)) * 2
    qemu.link_write(payload)
    echoed = read_until(qemu.link_read, payload, BOOT_TIMEOUT_S)
    assert echoed == payload

    # USART2 (the HIL port) echoes too.
    hil_sock = qemu.connect_hil()
    try:
        hil_sock.settimeout(BOOT_TIMEOUT_S)
        hil_sock.sendall(b"\x00hil\xfe")
        got = b""
        while len(got) < 5:
            chunk = hil_sock.recv(64)
            if not chunk:
                break
            got += chunk
        assert got == b"\x00hil\xfe"
    finally:
        hil_sock.close()


def test_qemu_firmware_second_is_a_real_second(tmp_path: Path) -> None:
    """The clock app writes a '.' per second of hal time. Were the clock set-up to assume HSI
    under QEMU (whose SysTick runs at 168 MHz), the dots would come 10.5 times too fast."""
    make_ok("stm32f4", "APP=clock")
    qemu = QemuBoard(FIRMWARE / "build" / "stm32f4-clock" / "wmr.elf", tmp_path / "hil.sock")
    try:
        stamps: list[float] = []
        deadline = time.monotonic() + 15.0
        while len(stamps) < 4 and time.monotonic() < deadline:
            for _ in qemu.link_read(deadline - time.monotonic()):
                stamps.append(time.monotonic())
        assert len(stamps) == 4, "fewer than 4 ticks in 15 s"
        three_seconds = stamps[3] - stamps[0]
        assert 2.0 < three_seconds < 4.5, f"3 firmware seconds took {three_seconds:.2f} s"
    finally:
        qemu.close()
