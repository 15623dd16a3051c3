"""CRC-32C (Castagnoli), as used by the frame check (reflected 0x82F63B78, init and xorout
0xFFFFFFFF; crc32c(b"123456789") == 0xE3069283)."""

from __future__ import annotations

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


def crc32c_update(reg: int, data: bytes) -> int:
    """Continue a CRC register (start at 0xFFFFFFFF; the CRC is the register ^ 0xFFFFFFFF)."""
    table = _TABLE
    for byte in data:
        reg = (reg >> 8) ^ table[(reg ^ byte) & 0xFF]
    return reg


def crc32c(data: bytes) -> int:
    return crc32c_update(0xFFFFFFFF, data) ^ 0xFFFFFFFF
