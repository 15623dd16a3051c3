"""The control app on the STM32F405 image in motors io mode under QEMU (netduinoplus2): base ticks
from SysTick, TELEMETRY every 100 ms of firmware time over USART1, requests answered."""
from __future__ import annotations

import os
import re
import select
import shutil
import subprocess
import time
import tty

import pytest

from wmrfil.protocol import FrameDecoder, Heartbeat, Telemetry, Version, VersionRequest, encode_frame

from .harness import FIRMWARE


def test_motors_mode_ticks_at_10_hz_under_qemu() -> None:
    if shutil.which("qemu-system-arm") is None:
        pytest.fail("qemu-system-arm is not installed (tools/bootstrap installs it)")
    make = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "stm32f4"], capture_output=True, text=True, timeout=300)
    assert make.returncode == 0, make.stdout + make.stderr
    proc = subprocess.Popen(["qemu-system-arm", "-M", "netduinoplus2", "-display", "none", "-monitor", "none",
                             "-kernel", str(FIRMWARE / "build" / "stm32f4" / "wmr.elf"), "-serial", "pty",
                             "-serial", "null"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        assert proc.stdout is not None
        path = None
        deadline = time.monotonic() + 10
        while path is None and time.monotonic() < deadline:
            m = re.search(rb"(/dev/pts/\d+)", proc.stdout.readline())
            path = m.group(1).decode() if m else None
        assert path, "QEMU printed no pty"
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(fd)
        decoder, msgs = FrameDecoder(), []
        asked = False
        t0 = time.monotonic()
        while time.monotonic() - t0 < 3.0:
            ready, _, _ = select.select([fd], [], [], 0.05)
            if ready:
                msgs += [f.message for f in decoder.feed(os.read(fd, 4096))]
            if not asked and any(isinstance(m, Telemetry) for m in msgs):
                os.write(fd, encode_frame(VersionRequest(), 0))  # the board is up: ask
                asked = True
        os.close(fd)
    finally:
        proc.kill()
        proc.wait(timeout=10)
    tel = [m for m in msgs if isinstance(m, Telemetry)]
    assert len(tel) >= 10
    times = [t.time_ms for t in tel]
    assert all(b - a == 100 for a, b in zip(times, times[1:])), times
    assert all(t.mode == 0 and (t.u_cmd, t.w_cmd) == (0.0, 0.0) for t in tel)
    assert sum(isinstance(m, Heartbeat) for m in msgs) >= len(tel) // 10
    assert any(isinstance(m, Version) for m in msgs), "VERSION_REQUEST answered"
    assert decoder.stats.crc_errors == decoder.stats.malformed == 0
