"""A link on an open file descriptor (`fd:N`): the socketpair an in-process emulated robot's link
runs on (fil/emulated_robot.py, link_kind="socket"). It offers the part of pyserial's Serial that
Link uses. Against a pty it saves the tty layer's deferred hand-over (a kernel worker wakes for
every write in each direction) and makes a frame written before a HIL_SENSOR readable by the
firmware before that sensor is, so lockstep ordering does not lean on timing.
"""
from __future__ import annotations

import os
import select

PREFIX = "fd:"
READ_CHUNK = 65536  # one read takes all a socket holds in practice (its buffer is ~200 KB)


def is_fd_port(port: str) -> bool:
    return port.startswith(PREFIX) and port[len(PREFIX):].isdigit()


class FdStream:
    """Non-blocking byte stream on a duplicate of descriptor N (the caller keeps its own)."""

    def __init__(self, port: str, write_timeout: float = 2.0) -> None:
        if not is_fd_port(port):
            raise ValueError(f"not an fd:N port: {port!r}")
        self.fd = os.dup(int(port[len(PREFIX):]))
        os.set_blocking(self.fd, False)
        self.write_timeout = write_timeout

    def fileno(self) -> int:
        return self.fd

    def read_available(self) -> tuple[bytes, bool]:
        """What can be read now (b"" if nothing), and whether more may be waiting. A closed peer
        raises OSError, as a serial port that went away does."""
        try:
            data = os.read(self.fd, READ_CHUNK)
        except BlockingIOError:
            return b"", False
        if not data:
            raise OSError("the other end closed the link")
        return data, len(data) == READ_CHUNK

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            try:
                view = view[os.write(self.fd, view):]
            except BlockingIOError:
                if not select.select([], [self.fd], [], self.write_timeout)[1]:
                    raise OSError(f"write timed out after {self.write_timeout:g} s") from None
        return len(data)

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
