"""The framing runtime (framing.py) bound to this package's protocol (the generated PROTOCOL):
what the rest of wmrfil calls. The runtime takes the protocol as an argument, so it imports
nothing generated; this module sits above both."""

from __future__ import annotations

from dataclasses import dataclass, field

from . import framing
from .framing import DecoderStats, Frame, FrameProtocol, Sign
from .messages import PROTOCOL, Message

FRAME_RAW_MAX = PROTOCOL.frame_raw_max
FRAME_WIRE_MAX = PROTOCOL.frame_wire_max
TRAILER_SIZE = PROTOCOL.trailer_size  # a signed frame's trailer (the definition's signature_trailer)

__all__ = ["FRAME_RAW_MAX", "FRAME_WIRE_MAX", "TRAILER_SIZE", "DecoderStats", "Frame", "FrameDecoder",
           "FrameEncoder", "Sign", "decode_frame", "encode_frame", "encode_raw_frame"]


def encode_frame(msg: Message, seq: int, sign: Sign | None = None) -> bytes:
    """The wire bytes of msg with sequence number seq (0..255), both delimiters included; with
    `sign`, a signed frame."""
    return framing.encode_frame(msg, seq, PROTOCOL, sign)


def encode_raw_frame(version: int, seq: int, msg_id: int, payload: bytes, crc_extra: int,
                     sign: Sign | None = None) -> bytes:
    """A wire frame with every header field and the CRC seed chosen by the caller (tests, tools),
    signed by `sign` when given."""
    return framing.encode_raw_frame(version, seq, msg_id, payload, crc_extra, sign, PROTOCOL.max_payload)


def decode_frame(wire: bytes) -> Frame:
    """Decode exactly one wire frame (with or without its delimiters); ProtocolError otherwise."""
    return framing.decode_frame(wire, PROTOCOL)


@dataclass
class FrameEncoder(framing.FrameEncoder):
    protocol: FrameProtocol = field(default=PROTOCOL)


@dataclass
class FrameDecoder(framing.FrameDecoder):
    protocol: FrameProtocol = field(default=PROTOCOL)
