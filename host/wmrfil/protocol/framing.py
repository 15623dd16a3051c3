"""Frames on the wire: header + payload + CRC-32C, COBS-encoded, 0x00-delimited.

    raw frame  = version u8 | seq u8 | msg_id u8 | len u8 | payload[len] | crc u32 (LE)
    crc        = CRC-32C(version .. payload, then the message's crc_extra as 4 LE bytes)
    wire frame = 0x00 | COBS(raw frame) | 0x00

A signed frame (docs/security.md) carries a signature trailer (the protocol's trailer_size bytes) between payload
and CRC, and the CRC covers it: ``version | seq | msg_id | len | payload | trailer | crc``. The
framing recognises it by its length and hands it over unjudged (`Frame.trailer`, beside
`Frame.body`, the header and payload it signs); the signer is the caller's (encode_frame's `sign`),
so the framing knows no key. Noise in a signed frame is a CRC error, not a bad signature.

A fixed runtime below the generated code, as nanopb's pb_decode.c or MAVLink's protocol.h: it
imports nothing generated. What it needs of a protocol (version, maximum payload, each message's
size, CRC seed, frozen flag and decoder) comes in a FrameProtocol, which the generated
messages.py builds as PROTOCOL; wire.py binds the two for the package's users.
tests/protocol/test_import_direction.py keeps it so.

The C twin is firmware/proto/wmr_frame.c; both classify rejected chunks the same way, so their
counters agree on any byte stream (protocol/README.md gives the rules).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol

from .cobs import cobs_decode, cobs_encode
from .crc import crc32c_update
from .errors import ProtocolError

HEADER_SIZE = 4
CRC_SIZE = 4
FRAME_RAW_MIN = HEADER_SIZE + CRC_SIZE
# the largest payload the format allows: a whole raw frame fits one COBS block of 253 bytes
FORMAT_MAX_PAYLOAD = 245


class WireMessage(Protocol):
    """What the runtime uses of a message (a generated message class provides it)."""

    MSG_ID: int
    CRC_EXTRA: int
    FROZEN: bool
    SIZE: int

    def encode(self) -> bytes: ...


@dataclass(frozen=True)
class FrameProtocol:
    """One protocol as the framing sees it: its version, maximum payload and message classes by id
    (each with MSG_ID, CRC_EXTRA, FROZEN, SIZE, encode() and a decode(payload) classmethod)."""

    version: int
    max_payload: int
    messages: Mapping[int, Any]
    trailer_size: int = 0  # a signed frame's trailer between payload and CRC (0: no signed frames)

    @property
    def frame_raw_max(self) -> int:
        return HEADER_SIZE + self.max_payload + CRC_SIZE

    @property
    def chunk_max(self) -> int:
        """A chunk longer than this always decodes to more than frame_raw_max bytes."""
        return self.frame_raw_max + self.frame_raw_max // 254 + 1

    @property
    def frame_wire_max(self) -> int:
        return self.chunk_max + 2  # both delimiters


def frame_crc(body: bytes, crc_extra: int) -> int:
    # one pass (one call of the compiled CRC, protocol/ccodec.py) over body and seed
    return crc32c_update(0xFFFFFFFF, bytes(body) + struct.pack("<I", crc_extra)) ^ 0xFFFFFFFF


Sign = Callable[[bytes], bytes]  # header + payload -> header + payload + trailer


def encode_raw_frame(version: int, seq: int, msg_id: int, payload: bytes, crc_extra: int,
                     sign: Sign | None = None, max_payload: int = FORMAT_MAX_PAYLOAD) -> bytes:
    """A wire frame with every header field and the CRC seed chosen by the caller (tests, tools),
    signed by `sign` when given."""
    if not (0 <= version <= 255 and 0 <= seq <= 255 and 0 <= msg_id <= 255):
        raise ProtocolError(f"header fields must be bytes (version {version}, seq {seq}, id {msg_id})")
    if len(payload) > max_payload:
        raise ProtocolError(f"payload of {len(payload)} bytes, at most {max_payload}")
    body = bytes((version, seq, msg_id, len(payload))) + bytes(payload)
    if sign is not None:
        body = sign(body)
    raw = body + struct.pack("<I", frame_crc(body, crc_extra & 0xFFFFFFFF))
    return b"\x00" + cobs_encode(raw) + b"\x00"


def encode_frame(msg: WireMessage, seq: int, protocol: FrameProtocol, sign: Sign | None = None) -> bytes:
    """The wire bytes of msg with sequence number seq (0..255), both delimiters included; with
    `sign`, a signed frame."""
    if protocol.messages.get(getattr(type(msg), "MSG_ID", None)) is not type(msg):
        raise ProtocolError(f"not a protocol message: {type(msg).__name__}")
    if not isinstance(seq, int) or not 0 <= seq <= 255:
        raise ProtocolError(f"sequence number {seq!r} is not in 0..255")
    return encode_raw_frame(protocol.version, seq, msg.MSG_ID, msg.encode(), msg.CRC_EXTRA, sign,
                            protocol.max_payload)


@dataclass
class FrameEncoder:
    """Numbers the frames one sender sends: seq starts at `next_seq` and wraps at 256."""

    protocol: FrameProtocol
    next_seq: int = 0

    def encode(self, msg: WireMessage) -> bytes:
        wire = encode_frame(msg, self.next_seq, self.protocol)
        self.next_seq = (self.next_seq + 1) & 0xFF
        return wire


@dataclass(frozen=True)
class Frame:
    """A checked frame and its decoded message."""

    version: int
    seq: int
    msg_id: int
    payload: bytes
    message: Any  # an instance of one of the protocol's message classes
    body: bytes = b""  # header and payload: what a signature covers
    trailer: bytes | None = None  # the protocol's trailer_size bytes, or None: unsigned


@dataclass
class DecoderStats:
    frames_ok: int = 0
    crc_errors: int = 0
    malformed: int = 0       # bad COBS, too long / short, length byte wrong, payload too long
    unknown_msg: int = 0     # message id not in the definition
    version_errors: int = 0  # other protocol version (frozen messages excepted)
    bytes_dropped: int = 0   # non-delimiter bytes of every rejected chunk


@dataclass
class FrameDecoder:
    """Streaming decoder: feed() any bytes, get the valid frames they complete.

    Never raises on input bytes; memory is bounded by protocol.chunk_max bytes of pending input.
    """

    protocol: FrameProtocol
    stats: DecoderStats = field(default_factory=DecoderStats)
    _pending: bytearray = field(default_factory=bytearray, init=False, repr=False)
    _pending_len: int = field(default=0, init=False, repr=False)  # current chunk so far
    _pending_overflow: bool = field(default=False, init=False, repr=False)

    def feed(self, data: bytes) -> list[Frame]:
        frames: list[Frame] = []
        parts = bytes(data).split(b"\x00")
        for i, part in enumerate(parts):
            self._pending_len += len(part)
            if not self._pending_overflow:
                if self._pending_len > self.protocol.chunk_max:
                    self._pending_overflow = True
                    self._pending.clear()
                else:
                    self._pending += part
            if i == len(parts) - 1:
                break  # no delimiter after this part (yet)
            if self._pending_len:
                if self._pending_overflow:
                    self.stats.malformed += 1
                    frame = None
                else:
                    frame = self._check(bytes(self._pending))
                if frame is None:
                    self.stats.bytes_dropped += self._pending_len
                else:
                    frames.append(frame)
            self._pending.clear()
            self._pending_len = 0
            self._pending_overflow = False
        return frames

    def _check(self, chunk: bytes) -> Frame | None:
        try:
            raw = cobs_decode(chunk)
        except ProtocolError:
            self.stats.malformed += 1
            return None
        n = len(raw)
        body_len = HEADER_SIZE + raw[3] if n >= FRAME_RAW_MIN else 0
        trailer_size = self.protocol.trailer_size
        signed = trailer_size > 0 and body_len + trailer_size + CRC_SIZE == n
        if n < FRAME_RAW_MIN or n > self.protocol.frame_raw_max or (body_len + CRC_SIZE != n and not signed):
            self.stats.malformed += 1
            return None
        cls = self.protocol.messages.get(raw[2])
        if cls is None:
            self.stats.unknown_msg += 1
            return None
        if frame_crc(raw[:-CRC_SIZE], cls.CRC_EXTRA) != int.from_bytes(raw[-CRC_SIZE:], "little"):
            self.stats.crc_errors += 1
            return None
        if raw[0] != self.protocol.version and not cls.FROZEN:
            self.stats.version_errors += 1
            return None
        payload = raw[HEADER_SIZE:body_len]
        if len(payload) > cls.SIZE:
            self.stats.malformed += 1
            return None
        self.stats.frames_ok += 1
        return Frame(raw[0], raw[1], raw[2], payload, cls.decode(payload), raw[:body_len],
                     raw[body_len:body_len + trailer_size] if signed else None)


def decode_frame(wire: bytes, protocol: FrameProtocol) -> Frame:
    """Decode exactly one wire frame (with or without its delimiters); ProtocolError otherwise."""
    data = bytes(wire)
    if data.startswith(b"\x00"):
        data = data[1:]
    if not data.endswith(b"\x00"):
        data += b"\x00"
    decoder = FrameDecoder(protocol)
    frames = decoder.feed(data)
    if len(frames) != 1 or data.count(0) != 1:
        s = decoder.stats
        raise ProtocolError(
            f"not one valid frame: {len(frames)} decoded (crc errors {s.crc_errors}, malformed "
            f"{s.malformed}, unknown id {s.unknown_msg}, version {s.version_errors})"
        )
    return frames[0]
