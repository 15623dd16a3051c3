"""An STM32 ROM serial bootloader (ST's AN3155, USART protocol v3.1) on a pty, for tests.

It answers what stm32flash sends: the 0x7F init, GET, GET_VERSION, GET_ID, READ_MEMORY,
WRITE_MEMORY, EXTENDED_ERASE and GO, each command as the byte and its complement, ACK (0x79)
or NACK (0x1F) as the application note says, checksums checked. Behind it is a 1 MB flash with
the STM32F405's sector layout (4 x 16 KB, 64 KB, 7 x 128 KB at 0x08000000): erase sets a
sector to 0xFF, programming can only clear bits (new = old AND data), as on the chip.

Faults to test the flasher with (`Faults`): NACK every write at or past an address, a stuck
byte that never programs (a verify mismatch), another chip id, and the port vanishing (the pty
closed) after a number of written bytes.
"""
from __future__ import annotations

import os
import select
import threading
import tty
from dataclasses import dataclass, field

ACK, NACK = 0x79, 0x1F
INIT = 0x7F
GET, GET_VERSION, GET_ID = 0x00, 0x01, 0x02
READ_MEMORY, GO, WRITE_MEMORY, EXTENDED_ERASE = 0x11, 0x21, 0x31, 0x44
SUPPORTED = (GET, GET_VERSION, GET_ID, READ_MEMORY, GO, WRITE_MEMORY, EXTENDED_ERASE)
BOOTLOADER_VERSION = 0x31

FLASH_BASE = 0x0800_0000
SECTOR_SIZES_KB = (16, 16, 16, 16, 64, 128, 128, 128, 128, 128, 128, 128)  # RM0090 table 5
FLASH_SIZE = sum(SECTOR_SIZES_KB) * 1024  # 1 MB
RAM_BASE, RAM_SIZE = 0x2000_0000, 128 * 1024
SYSTEM_MEMORY = 0x1FFF_0000  # where stm32flash may read the bootloader's own bytes


def sector_starts() -> list[int]:
    starts, at = [], FLASH_BASE
    for kb in SECTOR_SIZES_KB:
        starts.append(at)
        at += kb * 1024
    return starts


@dataclass
class Faults:
    nack_write_from: int | None = None  # NACK every WRITE_MEMORY at or past this address
    stuck_byte: int | None = None  # this flash byte stays 0xA5 whatever is programmed (verify fails)
    chip_id: int = 0x413  # STM32F405/407/415/417
    vanish_after_bytes: int | None = None  # close the port once this many bytes were written


@dataclass
class Bootloader:
    """Runs in a thread on the master side of a pty; `port` is the slave's path."""

    faults: Faults = field(default_factory=Faults)
    flash: bytearray = field(default_factory=lambda: bytearray(b"\xff" * FLASH_SIZE))
    log: list[str] = field(default_factory=list)
    go_address: int | None = None
    written_bytes: int = 0

    def __post_init__(self) -> None:
        self._master, slave = os.openpty()
        tty.setraw(self._master)
        self.port = os.ttyname(slave)
        os.close(slave)  # the flasher opens it by name; the master sees EIO until then (handled)
        self._stop = threading.Event()
        self._buffer = bytearray()
        self._closed = False
        self._thread = threading.Thread(target=self._serve, daemon=True)
        if self.faults.stuck_byte is not None:
            self.flash[self.faults.stuck_byte - FLASH_BASE] = 0xA5

    # -- the port ---------------------------------------------------------------------------
    def start(self) -> "Bootloader":
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self._close_master()

    def __enter__(self) -> "Bootloader":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _close_master(self) -> None:
        if not self._closed:
            self._closed = True
            os.close(self._master)

    class _Gone(Exception):
        pass

    def _read(self, n: int) -> bytes:
        while len(self._buffer) < n:
            if self._stop.is_set() or self._closed:
                raise self._Gone
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                chunk = os.read(self._master, 4096)
            except OSError:  # no one has the slave open (yet, or any more)
                chunk = b""
            if not chunk:
                self._stop.wait(0.02)
            self._buffer += chunk
        out = bytes(self._buffer[:n])
        del self._buffer[:n]
        return out

    def _write(self, data: bytes | int) -> None:
        os.write(self._master, bytes([data]) if isinstance(data, int) else data)

    # -- the protocol -----------------------------------------------------------------------
    def _serve(self) -> None:
        try:
            while self._read(1)[0] != INIT:  # the bootloader waits for 0x7F to set its baud rate
                pass
            self.log.append("init")
            self._write(ACK)
            while True:
                cmd, check = self._read(2)
                if cmd ^ check != 0xFF or cmd not in SUPPORTED:
                    self.log.append(f"bad command 0x{cmd:02X}")
                    self._write(NACK)
                    continue
                self._write(ACK)
                {GET: self._get, GET_VERSION: self._get_version, GET_ID: self._get_id,
                 READ_MEMORY: self._read_memory, GO: self._go, WRITE_MEMORY: self._write_memory,
                 EXTENDED_ERASE: self._extended_erase}[cmd]()
        except self._Gone:
            pass

    def _get(self) -> None:
        self.log.append("GET")
        self._write(bytes([len(SUPPORTED), BOOTLOADER_VERSION, *SUPPORTED, ACK]))

    def _get_version(self) -> None:
        self.log.append("GET_VERSION")
        self._write(bytes([BOOTLOADER_VERSION, 0x00, 0x00, ACK]))

    def _get_id(self) -> None:
        self.log.append("GET_ID")
        pid = self.faults.chip_id
        self._write(bytes([1, pid >> 8, pid & 0xFF, ACK]))

    def _address(self) -> int | None:
        raw = self._read(5)
        if raw[0] ^ raw[1] ^ raw[2] ^ raw[3] != raw[4]:
            self._write(NACK)
            return None
        return int.from_bytes(raw[:4], "big")

    def _memory(self, address: int, length: int) -> tuple[bytearray, int] | None:
        for base, size, mem in ((FLASH_BASE, FLASH_SIZE, self.flash), (RAM_BASE, RAM_SIZE, None)):
            if base <= address and address + length <= base + size:
                return (mem if mem is not None else bytearray(size)), address - base
        return None

    def _read_memory(self) -> None:
        address = self._address()
        if address is None:
            return
        where = self._memory(address, 1) if address != SYSTEM_MEMORY else (bytearray(2048), 0)
        if where is None:
            self._write(NACK)
            return
        self._write(ACK)
        n, check = self._read(2)
        if n ^ check != 0xFF or (address != SYSTEM_MEMORY and self._memory(address, n + 1) is None):
            self._write(NACK)
            return
        self._write(ACK)
        mem, offset = where
        self.log.append(f"READ 0x{address:08X} {n + 1}")
        self._write(bytes(mem[offset:offset + n + 1]))

    def _go(self) -> None:
        address = self._address()
        if address is None:
            return
        if self._memory(address, 4) is None:
            self._write(NACK)
            return
        self.go_address = address
        self.log.append(f"GO 0x{address:08X}")
        self._write(ACK)

    def _write_memory(self) -> None:
        address = self._address()
        if address is None:
            return
        nack_from = self.faults.nack_write_from
        if self._memory(address, 1) is None or (nack_from is not None and address >= nack_from):
            self.log.append(f"WRITE 0x{address:08X} refused")
            self._write(NACK)
            return
        self._write(ACK)
        n = self._read(1)[0]
        data = self._read(n + 1)
        checksum = self._read(1)[0]
        x = n
        for b in data:
            x ^= b
        where = self._memory(address, n + 1)
        if x != checksum or where is None or address % 4 or (n + 1) % 4:
            self._write(NACK)
            return
        mem, offset = where
        for i, b in enumerate(data):
            if self.faults.stuck_byte is not None and address + i == self.faults.stuck_byte:
                continue
            mem[offset + i] &= b  # programming clears bits only
        self.written_bytes += n + 1
        self.log.append(f"WRITE 0x{address:08X} {n + 1}")
        vanish = self.faults.vanish_after_bytes
        if vanish is not None and self.written_bytes >= vanish:
            self.log.append("port closed")
            self._close_master()
            raise self._Gone
        self._write(ACK)

    def _extended_erase(self) -> None:
        head = self._read(2)
        count = int.from_bytes(head, "big")
        if count == 0xFFFF:  # mass erase
            if self._read(1)[0] != 0x00:
                self._write(NACK)
                return
            self.flash[:] = b"\xff" * FLASH_SIZE
            self.log.append("ERASE all")
            self._write(ACK)
            return
        if count >= 0xFFF0:  # bank erases: not on a single-bank F405
            self._read(1)
            self._write(NACK)
            return
        body = self._read(2 * (count + 1))
        checksum = self._read(1)[0]
        x = head[0] ^ head[1]
        for b in body:
            x ^= b
        sectors = [int.from_bytes(body[i:i + 2], "big") for i in range(0, len(body), 2)]
        if x != checksum or any(s >= len(SECTOR_SIZES_KB) for s in sectors):
            self._write(NACK)
            return
        starts = sector_starts()
        for s in sectors:
            lo = starts[s] - FLASH_BASE
            self.flash[lo:lo + SECTOR_SIZES_KB[s] * 1024] = b"\xff" * (SECTOR_SIZES_KB[s] * 1024)
        if self.faults.stuck_byte is not None:
            self.flash[self.faults.stuck_byte - FLASH_BASE] = 0xA5
        self.log.append("ERASE " + ",".join(map(str, sectors)))
        self._write(ACK)
