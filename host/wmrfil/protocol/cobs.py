"""Consistent Overhead Byte Stuffing, the variant of firmware/proto/wmr_cobs.c: a 254-byte block
(code 0xFF) carries no implied zero, and none follows it when the data ends there.

`cobs_encode` / `cobs_decode` run the firmware's C (ccodec.py) when it loads, else the pure-Python
reference below (`cobs_encode_py` / `cobs_decode_py`); the two give the same bytes and the same errors."""

from __future__ import annotations

from .ccodec import load as _load_compiled
from .errors import ProtocolError


def cobs_encode_py(data: bytes) -> bytes:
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


def cobs_decode_py(data: bytes) -> bytes:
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


_compiled = _load_compiled()[0]

if _compiled is None:
    cobs_encode = cobs_encode_py
    cobs_decode = cobs_decode_py
else:
    _c_encode, _c_decode = _compiled.cobs_encode, _compiled.cobs_decode

    # The reference costs about a quarter of a microsecond per zero-separated block and the C call
    # a microsecond and a half whatever the size (measured): short frames with few zeros (HIL_SENSOR,
    # HIL_ACTUATOR) are quicker in Python, TELEMETRY (about 40 zeros in 80 bytes) in C.
    C_ENCODE_FROM_ZEROS = 8
    C_DECODE_FROM_BYTES = 24

    def cobs_encode(data: bytes) -> bytes:
        """Encode data; the result holds no 0x00 (no delimiter is added)."""
        out = _c_encode(data) if data.count(0) >= C_ENCODE_FROM_ZEROS else None
        return cobs_encode_py(data) if out is None else out

    def cobs_decode(data: bytes) -> bytes:
        """Decode one COBS chunk (without its delimiter); ProtocolError if it is malformed."""
        out = _c_decode(data) if len(data) >= C_DECODE_FROM_BYTES else None
        # the C says only "malformed": the reference names the fault (and raises it)
        return cobs_decode_py(data) if out is None else out
