"""wmr-native's port kinds and watchdog, as issue 6's emulator will use them."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

from .fwbuild import build_dirs, make_ok

BANNER_END = b"Hz\r\n"


@pytest.fixture(scope="module")
def exe() -> Path:
    make_ok("native", "APP=echo")
    return build_dirs("APP=echo")[0] / "wmr-native"


def recv_until(sock: socket.socket, wanted: bytes, timeout: float = 10.0) -> bytes:
    sock.settimeout(timeout)
    data = b""
    while wanted not in data:
        chunk = sock.recv(4096)
        if not chunk:
            break
        data += chunk
    return data


def read_fd_until(fd: int, wanted: bytes, timeout: float = 10.0) -> bytes:
    data = b""
    deadline = time.monotonic() + timeout
    os.set_blocking(fd, False)
    while wanted not in data and time.monotonic() < deadline:
        try:
            data += os.read(fd, 4096)
        except BlockingIOError:
            time.sleep(0.01)
    return data


def test_link_and_hil_on_socketpairs(exe: Path) -> None:
    link_host, link_fw = socket.socketpair()
    hil_host, hil_fw = socket.socketpair()
    proc = subprocess.Popen(
        [str(exe), "--link", f"fd:{link_fw.fileno()}", "--hil", f"fd:{hil_fw.fileno()}"],
        pass_fds=(link_fw.fileno(), hil_fw.fileno()),
    )
    link_fw.close()
    hil_fw.close()
    try:
        assert recv_until(link_host, BANNER_END).startswith(b"wmr-fil echo firmware; native")
        blob = os.urandom(6000)  # more than one socket buffer's worth in flight
        hil_host.sendall(blob)
        assert recv_until(hil_host, blob[-64:], timeout=10) == blob
        link_host.sendall(b"link bytes")
        assert recv_until(link_host, b"link bytes") == b"link bytes"
        link_host.close()  # the host hangs up: the echo app ends
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        hil_host.close()


def test_link_on_a_new_pty(exe: Path) -> None:
    proc = subprocess.Popen([str(exe), "--link", "pty"], stderr=subprocess.PIPE)
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline().decode()
        match = re.match(r"wmr-native: link pty (/dev/pts/\d+)$", line.strip())
        assert match, line
        fd = os.open(match.group(1), os.O_RDWR | os.O_NOCTTY)
        try:
            os.write(fd, b"over the pty\r\n\x03")  # raw mode: no echo, no CR/LF or ^C handling
            got = read_fd_until(fd, b"\x03")
            # the banner was written before we opened the pty; only the echo is seen
            assert got.endswith(b"over the pty\r\n\x03"), got
            assert b"over the pty\r\n\x03over the pty" not in got  # no terminal echo on top
        finally:
            os.close(fd)
    finally:
        proc.kill()
        proc.wait(timeout=10)


def test_hil_on_a_unix_socket(exe: Path, tmp_path: Path) -> None:
    path = tmp_path / "hil.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    server.listen(1)
    link_host, link_fw = socket.socketpair()  # the echo app ends when its link closes
    proc = subprocess.Popen(
        [str(exe), "--link", f"fd:{link_fw.fileno()}", "--hil", f"unix:{path}"],
        pass_fds=(link_fw.fileno(),),
    )
    link_fw.close()
    try:
        server.settimeout(10)
        conn, _ = server.accept()
        conn.sendall(b"\x01\x02\x03")
        assert recv_until(conn, b"\x03") == b"\x01\x02\x03"
        conn.close()
    finally:
        proc.kill()
        proc.wait(timeout=10)
        server.close()
        link_host.close()


def test_watchdog_ends_a_stalled_firmware(exe: Path) -> None:
    link_host, link_fw = socket.socketpair()
    proc = subprocess.Popen(
        [str(exe), "--link", f"fd:{link_fw.fileno()}"],
        pass_fds=(link_fw.fileno(),),
        stderr=subprocess.PIPE,
    )
    link_fw.close()
    try:
        assert BANNER_END in recv_until(link_host, BANNER_END)
        time.sleep(0.7)  # kicked all along: still alive past the 500 ms timeout
        assert proc.poll() is None
        proc.send_signal(signal.SIGSTOP)  # the firmware stalls: no kicks for 800 ms
        time.sleep(0.8)
        proc.send_signal(signal.SIGCONT)
        assert proc.wait(timeout=10) == 70
        assert proc.stderr is not None
        assert b"watchdog expired" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
        link_host.close()


def test_no_watchdog_option(exe: Path) -> None:
    link_host, link_fw = socket.socketpair()
    proc = subprocess.Popen(
        [str(exe), "--no-watchdog", "--link", f"fd:{link_fw.fileno()}"], pass_fds=(link_fw.fileno(),)
    )
    link_fw.close()
    try:
        assert BANNER_END in recv_until(link_host, BANNER_END)
        proc.send_signal(signal.SIGSTOP)
        time.sleep(0.8)
        proc.send_signal(signal.SIGCONT)
        link_host.sendall(b"x")
        assert recv_until(link_host, b"x") == b"x"
    finally:
        proc.kill()
        proc.wait(timeout=10)
        link_host.close()
