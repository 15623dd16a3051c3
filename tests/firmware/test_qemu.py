"""Boot the STM32F405 image under QEMU (netduinoplus2): banner over USART1, bytes echoed back on
USART1 and USART2. QEMU 7.2: the i-th -serial is USART i+1; its USART drops bytes until the
firmware enables it, so nothing is sent before the banner shows the firmware is up."""

from __future__ import annotations

import os
import re
import selectors
import socket
import subprocess
import time
from pathlib import Path

import pytest

from .fwbuild import build_dirs, make_ok, require_tool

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
    settings = ("APP=echo", f"HIL={hil}")
    make_ok("stm32f4", *settings)
    elf = build_dirs(*settings)[1] / "wmr.elf"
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
    qemu = QemuBoard(build_dirs("APP=clock")[1] / "wmr.elf", tmp_path / "hil.sock")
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


BENCH_LINE = re.compile(
    rb"corebench ticks=(\d+) pd_steps=(\d+) cycles_min=(\d+) cycles_mean=(\d+) cycles_max=(\d+) "
    rb"cycles_hz=(\d+) late_error_mm=(-?\d+) checksum=(-?\d+)\r\n"
)


def run_bench_under_qemu(elf: Path, extra: list[str]) -> dict[str, int]:
    qemu = subprocess.Popen(
        ["qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none", *extra,
         "-serial", "stdio", "-serial", "null",
         "-kernel", str(elf)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
    )
    try:
        assert qemu.stdout is not None
        line = qemu.stdout.readline()
    finally:
        qemu.kill()
        qemu.wait(timeout=10)
    return parse_bench(line)


def parse_bench(line: bytes) -> dict[str, int]:
    match = BENCH_LINE.search(line)
    assert match, line
    keys = ("ticks", "pd_steps", "min", "mean", "max", "hz", "late_error_mm", "checksum")
    return dict(zip(keys, map(int, match.groups())))


@pytest.mark.parametrize("pd_rate", [10, 100])
def test_core_bench_native_and_qemu_icount(tmp_path: Path, pd_rate: int) -> None:
    """The whole control core in closed loop with a perfect plant, on the native build and on
    the STM32 image under QEMU with -icount shift=0 (1 ns per instruction, so the SysTick-based
    hal_cycles count 0.168 per instruction): both track the circle, agree with each other, and
    the core's part of a 10 Hz tick stays far below issue 8's 20,000-instruction budget."""
    settings = ("APP=corebench", f"PD_RATE_HZ={pd_rate}", "HIL=1")
    native_dir, stm32_dir = build_dirs(*settings)
    make_ok("native", *settings)
    native = subprocess.run(
        [str(native_dir / "wmr-native")],
        input=b"", capture_output=True, timeout=30,
    )
    nat = parse_bench(native.stdout)

    out = make_ok("stm32f4", *settings)
    assert "SIZE flash=" in out
    require_tool("qemu-system-arm")
    arm = run_bench_under_qemu(stm32_dir / "wmr.elf", ["-icount", "shift=0"])
    if pd_rate == 10:
        # Without -icount QEMU's SysTick follows the host clock and its counter wraps before the
        # interrupt is pending: hal_cycles must still never run backwards (a negative cost
        # would show as a huge unsigned one). This caught about one run in six before the fix.
        assert run_bench_under_qemu(stm32_dir / "wmr.elf", [])["max"] < 2**31

    steps = pd_rate // 10
    for run in (nat, arm):
        assert run["ticks"] == 900 and run["pd_steps"] == steps
        assert 0 <= run["late_error_mm"] <= 5, run  # the loop closes on the circle
        assert run["min"] <= run["mean"] <= run["max"]
    assert abs(nat["checksum"] - arm["checksum"]) <= 1  # same float32 computation on both
    assert arm["hz"] == 168_000_000
    instructions_per_tick = arm["mean"] / 0.168
    print(f"core tick at PD {pd_rate} Hz: {instructions_per_tick:.0f} instructions (QEMU -icount), "
          f"{nat['mean']} ns native")
    assert instructions_per_tick < 20_000
