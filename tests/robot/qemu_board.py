"""Run an STM32 image under QEMU's netduinoplus2 the way a new user would, with what a test needs:
USART1 on a pty (the robot's link), the monitor on a UNIX socket (registers of the modelled
timers read back with `xp`), and optionally the access log: `-d unimp,guest_errors` plus QEMU's
memory_region_ops trace, which records every MMIO read and write (address, value, device) in
program order, for the unimplemented RCC/GPIO/IWDG/flash interface and the modelled timers and
USARTs alike.
"""
from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import time
import tty
from dataclasses import dataclass
from pathlib import Path

import pytest

TRACE_FLAGS = "unimp,guest_errors,trace:memory_region_ops_read,trace:memory_region_ops_write"
ACCESS = re.compile(r"memory_region_ops_(read|write) .*addr (0x[0-9a-f]+) value (0x[0-9a-f]+) size (\d)")


@dataclass(frozen=True)
class Access:
    write: bool
    addr: int
    value: int


class QemuBoard:
    def __init__(self, image: Path, workdir: Path, trace: bool = False) -> None:
        qemu = shutil.which("qemu-system-arm")
        if qemu is None:
            pytest.fail("qemu-system-arm is not installed (tools/bootstrap installs it)")
        self.monitor_path = workdir / "monitor.sock"
        self.log_path = workdir / "qemu.log"
        argv = [qemu, "-M", "netduinoplus2", "-display", "none", "-kernel", str(image),
                "-serial", "pty", "-serial", "null",
                "-monitor", f"unix:{self.monitor_path},server=on,wait=off"]
        if trace:
            argv += ["-d", TRACE_FLAGS, "-D", str(self.log_path)]
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        assert self.proc.stdout is not None
        self.link_path = ""
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and not self.link_path:
            line = self.proc.stdout.readline()
            m = re.search(rb"char device redirected to (/dev/pts/\d+)", line)
            if m:
                self.link_path = m.group(1).decode()
            elif not line and self.proc.poll() is not None:
                break
        if not self.link_path:
            self.close()
            pytest.fail("QEMU did not start (no pty for USART1)")
        # one end held open so the guest's USART1 never sees a hang-up between clients
        self._hold = os.open(self.link_path, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self._hold)
        self._monitor: socket.socket | None = None

    def monitor(self, command: str) -> str:
        if self._monitor is None:
            for _ in range(100):
                try:
                    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                    s.connect(str(self.monitor_path))
                    self._monitor = s
                    break
                except OSError:
                    time.sleep(0.05)
            else:
                pytest.fail("could not connect to QEMU's monitor")
            self._read_prompt()
        assert self._monitor is not None
        self._monitor.sendall(command.encode() + b"\n")
        return self._read_prompt()

    def _read_prompt(self) -> str:
        assert self._monitor is not None
        data = b""
        self._monitor.settimeout(5)
        while not data.endswith(b"(qemu) "):
            chunk = self._monitor.recv(4096)
            if not chunk:
                break
            data += chunk
        return data.decode(errors="replace")

    def read_word(self, addr: int) -> int:
        """One 32-bit register through the monitor (the device's own read, as the CPU sees it)."""
        out = self.monitor(f"xp /1wx 0x{addr:08x}")
        m = re.search(rf"{addr:016x}: (0x[0-9a-f]+)", out)
        assert m, f"no value in the monitor's answer: {out!r}"
        return int(m.group(1), 16)

    def wait_for_log(self, needle: str, count: int = 1, timeout: float = 15.0) -> None:
        """Until the log holds `needle` count times (QEMU writes it as it runs: the SysTick and
        USART traffic keeps its buffer flushing), or fail after timeout seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.log_path.exists() and self.log_path.read_text(errors="replace").count(needle) >= count:
                return
            time.sleep(0.05)
        pytest.fail(f"QEMU's log did not show {needle!r} {count} times within {timeout:g} s")

    def accesses(self) -> list[Access]:
        """Every logged MMIO access in order (peripheral space only: no SysTick/NVIC)."""
        out = []
        for line in self.log_path.read_text(errors="replace").splitlines():
            m = ACCESS.search(line)
            if m:
                addr = int(m.group(2), 16)
                if 0x4000_0000 <= addr < 0x6000_0000:
                    out.append(Access(m.group(1) == "write", addr, int(m.group(3), 16)))
        return out

    def guest_errors(self) -> list[str]:
        """What -d guest_errors logged (every line that is neither a trace nor an unimp access)."""
        return [ln for ln in self.log_path.read_text(errors="replace").splitlines()
                if ln.strip() and not ln.startswith("memory_region_ops") and "unimplemented device" not in ln]

    def close(self) -> None:
        if self._monitor is not None:
            self._monitor.close()
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if hasattr(self, "_hold"):
            os.close(self._hold)
