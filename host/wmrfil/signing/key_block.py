"""The robot's stored key block, as firmware/crypto/wmr_key_block.h lays it out (tests and tools
that write an emulated robot's parameter file).

    "WMRK" | format u8 (1) | flags u8 (bit 0: key set) | epoch u16 LE | key[32] | CRC-32 u32 LE
"""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

from .keyfile import KEY_SIZE

MAGIC = b"WMRK"
FORMAT = 1
SIZE = 44
FLAG_SET = 0x01


@dataclass(frozen=True)
class KeyBlock:
    key: bytes | None  # None: no key set
    epoch: int = 0

    def encode(self) -> bytes:
        key = self.key if self.key is not None else bytes(KEY_SIZE)
        body = MAGIC + struct.pack("<BBH", FORMAT, FLAG_SET if self.key is not None else 0, self.epoch) + key
        return body + struct.pack("<I", zlib.crc32(body))

    @staticmethod
    def decode(data: bytes) -> KeyBlock | None:
        """None when data is not a key block of this format."""
        if len(data) != SIZE or data[:4] != MAGIC or data[4] != FORMAT:
            return None
        if struct.unpack("<I", data[-4:])[0] != zlib.crc32(data[:-4]):
            return None
        flags, epoch = data[5], struct.unpack("<H", data[6:8])[0]
        return KeyBlock(data[8:8 + KEY_SIZE] if flags & FLAG_SET else None, epoch)
