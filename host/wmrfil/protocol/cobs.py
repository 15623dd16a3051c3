"""Consistent Overhead Byte Stuffing, the variant of firmware/proto/wmr_cobs.c: a 254-byte block
(code 0xFF) carries no implied zero, and none follows it when the data ends there."""

from __future__ import annotations

from .errors import ProtocolError


def cobs_encode(data: bytes) -> bytes:
    """Encode data; the result holds no 0x00 (no delimiter is added)."""
    out = bytearray()
    blocks = bytes(data).split(b"\x00")
    for i, block in enumerate(blocks):
        # a zero-separated block longer than 254 bytes becomes 0xFF blocks plus a remainder
        while len(block) >= 254:
            out.append(0xFF)
            out += block[:254]
            block = block[254:]
            if not block and i == len(blocks) - 1:
                return bytes(out)  # data ends right after a full block: no extra code byte
        out.append(len(block) + 1)
        out += block
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    """Decode one COBS chunk (without its delimiter); ProtocolError if it is malformed."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        if code == 0:
            raise ProtocolError("COBS: zero byte inside a chunk")
        end = i + code
        if end > n:
            raise ProtocolError("COBS: block runs past the end of the chunk")
        block = data[i + 1:end]
        if 0 in block:
            raise ProtocolError("COBS: zero byte inside a chunk")
        out += block
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)
