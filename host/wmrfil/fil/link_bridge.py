"""The QEMU guest's link port, bridged so that lockstep keeps its promise under QEMU.

Lockstep promises (docs/timing.md, section 2) that a link frame written before a HIL_SENSOR acts
on that sensor's tick. The native build keeps it: it drains its link pty when the sample arrives.
QEMU does not: it moves bytes into each emulated USART one at a time, as fast as the guest reads
them, and the two chardevs (link pty, HIL socket) are served side by side, so a sample written
after a link write can be complete in the guest before the link bytes are. Measured (issue 12,
docs/firmware-app.md "Fault campaign"): 11 bytes written before a sample always made that tick,
22 bytes missed it in 13 of 20 trials, 33 bytes in 20 of 20.

So the guest's USART1 is a socket chardev, and this bridge moves bytes between it and the pty the
host's clients open. `flush()`, which the lockstep calls before each sample, forwards everything
the host wrote and waits until QEMU has taken all of it into the guest (the socket's send queue is
empty: SIOCOUTQ); the sample's bytes can then only come after the link's last byte, whose receive
interrupt is already pending in the guest. Between samples a thread forwards both ways, so a
host that talks before the first tick (handshake, parameters) is answered.
"""
from __future__ import annotations

import fcntl
import os
import select
import struct
import termios
import threading
import time

from .hil import HilError

TAKE_TIMEOUT_S = 5.0  # QEMU takes a byte per guest read (microseconds); this long means it hangs
HOST_WRITE_WAIT_S = 0.1  # a host pty that takes nothing for this long loses the guest's bytes


def read_available(fd: int, size: int = 4096) -> bytes | None:
    """The bytes a non-blocking fd has (b'' when none yet), None when the peer is gone (EOF, or
    the EIO of a pty master whose slave closed)."""
    try:
        data = os.read(fd, size)
    except BlockingIOError:
        return b""
    except OSError:
        return None
    return data if data else None


def write_all(fd: int, data: bytes, give_up_after: float | None = None) -> None:
    """Every byte to a non-blocking fd, waiting while it is full; with `give_up_after` (seconds)
    what it has not taken by then is dropped, and so is the rest when the peer is gone (OSError)."""
    view = memoryview(data)
    deadline = None if give_up_after is None else time.monotonic() + give_up_after
    while view and (deadline is None or time.monotonic() < deadline):
        try:
            view = view[os.write(fd, view):]
        except BlockingIOError:
            select.select([], [fd], [], 0.1)
        except OSError:
            return


def _unsent(sock_fd: int) -> int:
    """Bytes written to the socket that the peer has not read yet."""
    return int(struct.unpack("i", fcntl.ioctl(sock_fd, termios.TIOCOUTQ, b"\0\0\0\0"))[0])


def wait_taken(sock_fd: int) -> None:
    """Until QEMU has read every byte written to its link socket (its USART1 then has them, or the
    last one's receive interrupt pending). Also what an in-process Link on that socket needs before
    each sample (EmulatedRobot link_kind="socket"), with no bridge in between."""
    deadline = time.monotonic() + TAKE_TIMEOUT_S
    while _unsent(sock_fd) > 0:
        if time.monotonic() > deadline:
            raise HilError(f"QEMU did not take the link bytes into the guest within {TAKE_TIMEOUT_S:g} s")
        time.sleep(20e-6)


class LinkBridge:
    """pty master (the host's side) <-> the stream socket of QEMU's link chardev."""

    def __init__(self, pty_master: int, sock_fd: int) -> None:
        self.pty_master, self.sock_fd = pty_master, sock_fd
        os.set_blocking(pty_master, False)
        os.set_blocking(sock_fd, False)
        self._to_guest = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)

    def _forward_host_bytes(self) -> None:
        """Whatever the host wrote so far, into the socket (the lock is held)."""
        while True:
            try:
                data = os.read(self.pty_master, 4096)
            except (BlockingIOError, OSError):
                return
            if not data:
                return
            write_all(self.sock_fd, data)

    def flush(self) -> None:
        """Everything the host wrote before this call is in the guest when it returns."""
        with self._to_guest:
            self._forward_host_bytes()
            wait_taken(self.sock_fd)

    def _loop(self) -> None:
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self.pty_master, self.sock_fd], [], [], 0.05)
            except (OSError, ValueError):
                return
            if self.pty_master in ready:
                with self._to_guest:
                    self._forward_host_bytes()
            if self.sock_fd in ready:
                data = read_available(self.sock_fd)
                if data is None:
                    return  # QEMU went away
                if data:
                    self._to_host(data)

    def _to_host(self, data: bytes) -> None:
        """The guest's bytes to the host's pty; what it cannot take within a moment is lost, as on
        a serial line nobody reads (waiting longer would stop the host-to-guest direction too)."""
        write_all(self.pty_master, data, give_up_after=HOST_WRITE_WAIT_S)
