"""CRC-32C (Castagnoli), as used by the frame check (reflected 0x82F63B78, init and xorout
0xFFFFFFFF; crc32c(b"123456789") == 0xE3069283).

`crc32c_update` runs the firmware's C (ccodec.py) when it loads, else the pure-Python reference
below (`crc32c_update_py`); the two give the same register."""

from __future__ import annotations

from .ccodec import load as _load_compiled

_POLY = 0x82F63B78


def _make_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        reg = byte
        for _ in range(8):
            reg = (reg >> 1) ^ _POLY if reg & 1 else reg >> 1
        table.append(reg)
    return tuple(table)


_TABLE = _make_table()


def crc32c_update_py(reg: int, data: bytes) -> int:
    """Continue a CRC register (start at 0xFFFFFFFF; the CRC is the register ^ 0xFFFFFFFF)."""
    table = _TABLE
    for byte in data:
        reg = (reg >> 8) ^ table[(reg ^ byte) & 0xFF]
    return reg


_compiled = _load_compiled()[0]
crc32c_update = crc32c_update_py if _compiled is None else _compiled.crc32c_update


def crc32c(data: bytes) -> int:
    return crc32c_update(0xFFFFFFFF, data) ^ 0xFFFFFFFF
