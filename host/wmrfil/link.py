"""A framed session with a robot over any serial port pyserial opens (device path or URL).

Device paths (/dev/ttyUSB0, /dev/rfcomm0 for an HC-05 after `rfcomm bind`, /dev/pts/N of an
emulated robot, COM3), pyserial URLs (socket://host:port, rfc2217://host:port, loop://) and `fd:N`, an
open descriptor of this process (an in-process emulated robot's socketpair: fd_stream.py).
`LinkError` is the one exception: its message says what failed and what to check.
"""
from __future__ import annotations

import select
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable, Iterable, TypeVar

import serial

from .fd_stream import FdStream, is_fd_port
from .protocol import (Ack, FrameDecoder, Message, Nack, ProtocolError, Version, VersionRequest, check_version,
                       encode_frame)
from .protocol.framing import Sign
from .protocol.messages import ErrorCode
from .errors import WmrError

M = TypeVar("M", bound=Message)


class LinkError(WmrError):
    """The port, the robot or the protocol failed; the message names which and what to check.
    `nack_error`: the ErrorCode when the robot refused a request with a NACK."""

    def __init__(self, message: str, nack_error: int | None = None) -> None:
        super().__init__(message)
        self.nack_error = nack_error


NACK_HINTS = {
    ErrorCode.SIGNATURE_REQUIRED: ": the robot has a link key, so this command must be signed (--key FILE)",
    ErrorCode.BAD_SIGNATURE: ": the signature was refused (detail 2: not the robot's key, or an altered frame; "
                             "3: replayed; 4: the key's boot counter is used up: provision a new key)",
}


@dataclass(frozen=True)
class LinkTiming:
    """Timeouts that tolerate a Bluetooth SPP link (HC-05: tens of ms latency, bursts of ~100 ms)."""

    reply_timeout: float = 1.0  # s to wait for an answer to a request
    retries: int = 2  # resends of a request that got no answer


class Link:
    def __init__(self, port: str, baudrate: int = 115200, timing: LinkTiming | None = None) -> None:
        self.port_name = port
        self.timing = timing or LinkTiming()
        self._serial: serial.Serial | FdStream
        try:
            if is_fd_port(port):
                self._serial = FdStream(port)
            else:
                self._serial = serial.serial_for_url(port, baudrate=baudrate, timeout=0, write_timeout=2.0)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise LinkError(f"cannot open port {port}: {exc}") from None
        self._decoder = FrameDecoder()
        self._seq = 0
        self._inbox: deque[Message] = deque()
        self.on_message: Callable[[Message], None] | None = None
        self.echoed = 0  # our own (host-to-firmware) frames that came back: ignored
        self.bytes_sent = self.bytes_received = 0  # on the wire, each way (the link load: bench, track --json)
        # signs the messages the definition marks signed (signing/session.py sets it up)
        self.signer: Sign | None = None
        self._fd = self._descriptor()

    def _descriptor(self) -> int | None:
        """The port's file descriptor, to wait on with select; None for ports without one (some URLs)."""
        try:
            fd = self._serial.fileno()
        except (AttributeError, ValueError, OSError, serial.SerialException):
            return None
        return fd if isinstance(fd, int) and fd >= 0 else None

    def _wait_readable(self, timeout: float) -> None:
        """Until a byte can be read or `timeout` passes: select on the descriptor, so a reply wakes
        the host at once; a port without one is polled every 0.5 ms."""
        if self._fd is None:
            time.sleep(min(timeout, 0.0005))
            return
        try:
            select.select([self._fd], [], [], timeout)
        except (OSError, ValueError):  # closed under us: the next read reports it
            time.sleep(min(timeout, 0.0005))

    # -- bytes ---------------------------------------------------------------------------------
    def close(self) -> None:
        try:
            self._serial.close()
        except (serial.SerialException, OSError):
            pass

    def __enter__(self) -> "Link":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def decoder_stats(self):  # type: ignore[no-untyped-def]
        return self._decoder.stats

    def send(self, msg: Message, sign: Sign | None = None) -> int:
        """Send one message, signed by `sign` or, for a message the definition marks signed, by
        the link's signer if it has one; returns its sequence number."""
        if sign is None and msg.SIGNED:
            sign = self.signer
        seq = self._seq
        self._seq = (self._seq + 1) & 0xFF
        data = encode_frame(msg, seq, sign)
        try:
            self._serial.write(data)
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"port {self.port_name}: write failed: {exc}") from None
        self.bytes_sent += len(data)
        return seq

    def write_raw(self, data: bytes) -> None:
        """Bytes as they are (tests inject garbage with it)."""
        try:
            self._serial.write(data)
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"port {self.port_name}: write failed: {exc}") from None

    def _read_available(self) -> tuple[bytes, bool]:
        """What the port holds now, and whether more may be waiting behind it."""
        port = self._serial
        if isinstance(port, FdStream):
            return port.read_available()  # one read: a socket hands over all it holds
        data = port.read(max(1, port.in_waiting))
        return data, bool(data)

    def poll(self, timeout: float = 0.0) -> list[Message]:
        """Messages that arrived, waiting up to `timeout` seconds for the first byte."""
        deadline = time.monotonic() + timeout
        out: list[Message] = []
        while True:
            try:
                data, more = self._read_available()
            except (serial.SerialException, OSError) as exc:
                raise LinkError(f"port {self.port_name}: read failed (robot gone?): {exc}") from None
            if data:
                self.bytes_received += len(data)
                for frame in self._decoder.feed(data):
                    if frame.message.DIRECTION != "fw_to_host":  # an echoing port returns our frames
                        self.echoed += 1
                        continue
                    out.append(frame.message)
                    if self.on_message:
                        self.on_message(frame.message)
                if more:
                    continue
            remaining = deadline - time.monotonic()
            if out or remaining <= 0:
                return out
            self._wait_readable(remaining)

    def messages(self, timeout: float = 0.0) -> list[Message]:
        """Everything received so far (including what arrived while waiting for replies)."""
        out = list(self._inbox)
        self._inbox.clear()
        return out + self.poll(timeout)

    # -- requests ------------------------------------------------------------------------------
    def wait_for(self, match: Callable[[Message], bool], timeout: float) -> Message | None:
        """The first message (already received or arriving within `timeout`) that matches; every
        other message stays in the inbox for `messages()`."""
        for i, msg in enumerate(self._inbox):
            if match(msg):
                del self._inbox[i]
                return msg
        deadline = time.monotonic() + timeout
        while True:
            batch = self.poll(max(0.0, min(0.02, deadline - time.monotonic())))
            for i, msg in enumerate(batch):
                if match(msg):
                    self._inbox.extend(batch[i + 1:])
                    return msg
                self._inbox.append(msg)
            if time.monotonic() >= deadline:
                return None

    def request(self, msg: Message, reply: Iterable[type[Message]] = (), what: str = "",
                sign: Sign | None = None) -> Message:
        """Send and wait for the reply of a given type, or the ACK/NACK naming this frame.

        A NACK raises LinkError with its error code; no answer after the retries raises too. A late
        answer to an earlier copy of this request counts (a slow robot is not a lost frame).
        """
        reply_types = tuple(reply)
        sent: set[int] = set()
        for _ in range(self.timing.retries + 1):
            sent.add(self.send(msg, sign))

            def matches(m: Message) -> bool:
                if isinstance(m, (Ack, Nack)):
                    return m.acked_msg_id == msg.MSG_ID and m.acked_seq in sent
                return isinstance(m, reply_types)

            got = self.wait_for(matches, self.timing.reply_timeout)
            if got is None:
                continue
            if isinstance(got, Nack):
                try:
                    code = ErrorCode(got.error).name
                except ValueError:
                    code = f"error {got.error}"
                raise LinkError(f"robot refused {what or msg.NAME}: {code} (detail {got.detail})"
                                f"{NACK_HINTS.get(got.error, '')}", got.error)
            return got
        raise LinkError(f"no answer from the robot on {self.port_name} to {what or msg.NAME} within "
                        f"{self.timing.reply_timeout:g} s ({self.timing.retries + 1} tries): is it powered and "
                        f"running wmr firmware, and is the baud rate right?")

    def ask(self, msg: Message, reply: type[M], what: str = "") -> M:
        """`request` for a message whose answer is a `reply` (an ACK in its place is an error)."""
        got = self.request(msg, (reply,), what)
        if not isinstance(got, reply):
            raise LinkError(f"the robot answered {what or msg.NAME} with {got.NAME}, not {reply.NAME}")
        return got

    def handshake(self) -> Version:
        """Ask for VERSION and refuse a firmware that speaks another protocol."""
        reply = self.ask(VersionRequest(), Version, "VERSION_REQUEST")
        try:
            check_version(reply)
        except ProtocolError as exc:
            raise LinkError(str(exc)) from None
        return reply
