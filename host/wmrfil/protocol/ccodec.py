"""COBS and CRC-32C compiled: the firmware's own C (firmware/proto/wmr_cobs.c, wmr_crc32c.c) as a
shared library (firmware/Makefile's `hostcodec` target), called through ctypes.

The pure-Python codec (cobs.py, crc.py) costs tens of microseconds per frame, most of a lockstep
tick's host time; these calls cost about a microsecond. cobs.py and crc.py bind their public
functions to these when the library loads and keep the pure-Python ones as the reference
(tests/protocol/test_ccodec.py holds the two equal on random and edge inputs).

The library is loaded once per process. When it is missing, or older than a source its make
dependency files list, `make hostcodec` builds it (~1 s, once per checkout); when that cannot run
(no compiler, a read-only install) the pure-Python codec is used and `backend()` says why.
WMR_CODEC=python forces the pure-Python codec.
"""
from __future__ import annotations

import ctypes
import functools
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

LIBRARY = Path("build") / "hostcodec" / "libwmrcodec.so"  # under firmware/ (the Makefile's HOSTCODEC_DIR)
COBS_MAX_INPUT = 32767  # WMR_COBS_MAX_INPUT (wmr_cobs.h): longer inputs take the pure-Python path
FORCE_ENV = "WMR_CODEC"


@dataclass(frozen=True)
class CompiledCodec:
    """The three C functions of the frame codec, with Python's calling conventions."""

    path: Path
    lib: ctypes.CDLL

    def __post_init__(self) -> None:
        lib = self.lib
        lib.wmr_crc32c_update.argtypes = (ctypes.c_uint32, ctypes.c_char_p, ctypes.c_size_t)
        lib.wmr_crc32c_update.restype = ctypes.c_uint32
        for name in ("wmr_cobs_encode", "wmr_cobs_decode"):
            fn = getattr(lib, name)
            fn.argtypes = (ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t)
            fn.restype = ctypes.c_int

    def crc32c_update(self, reg: int, data: bytes) -> int:
        raw = data if type(data) is bytes else bytes(data)
        return int(self.lib.wmr_crc32c_update(reg & 0xFFFFFFFF, raw, len(raw)))

    def cobs_encode(self, data: bytes) -> bytes | None:
        """The encoding, or None when the C refuses the input (longer than COBS_MAX_INPUT)."""
        raw = data if type(data) is bytes else bytes(data)
        n = len(raw)
        if n > COBS_MAX_INPUT:
            return None
        cap = n + n // 254 + 1
        out = (ctypes.c_char * cap)()
        got = self.lib.wmr_cobs_encode(raw, n, out, cap)
        return out[:got] if got > 0 else None

    def cobs_decode(self, data: bytes) -> bytes | None:
        """The decoding, or None for input the C rejects (the caller says why: cobs.py)."""
        raw = data if type(data) is bytes else bytes(data)
        n = len(raw)
        if n == 0:
            return b""
        if n > COBS_MAX_INPUT:
            return None
        out = (ctypes.c_char * n)()  # decoding never lengthens
        got = self.lib.wmr_cobs_decode(raw, n, out, n)
        return out[:got] if got >= 0 else None


def _stale(firmware: Path, library: Path) -> bool:
    """Missing, or older than a file its make dependency files (.d) name."""
    try:
        built = library.stat().st_mtime
    except OSError:
        return True
    deps = list(library.parent.rglob("*.d"))
    if not deps:
        return True
    for dep_file in deps:
        try:
            text = dep_file.read_text()
        except OSError:
            return True
        for word in text.replace("\\\n", " ").split():
            if word.endswith(":"):
                continue
            try:
                if (firmware / word).stat().st_mtime > built:
                    return True
            except OSError:
                return True
    return False


def _firmware_dir() -> Path | None:
    from ..resources import ProjectFilesError, firmware_dir  # the protocol package's one look outside
    try:
        return firmware_dir()
    except ProjectFilesError:
        return None


@functools.lru_cache(maxsize=None)  # once per process: cobs.py and crc.py share the one library
def load() -> tuple[CompiledCodec | None, str]:
    """The compiled codec (building it if needed) and a line saying which codec is in use."""
    if os.environ.get(FORCE_ENV, "").lower() == "python":
        return None, f"pure Python ({FORCE_ENV}=python)"
    firmware = _firmware_dir()
    if firmware is None:
        return None, "pure Python (no firmware sources to build the compiled codec from)"
    library = firmware / LIBRARY
    if _stale(firmware, library):
        if shutil.which("make") is None:
            return None, "pure Python (make is not installed: tools/bootstrap)"
        try:
            proc = subprocess.run(["make", "-s", "-C", str(firmware), "hostcodec"], capture_output=True,
                                  text=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return None, f"pure Python (make hostcodec failed: {exc})"
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
            return None, f"pure Python (make hostcodec failed: {tail[0]})"
    try:
        return CompiledCodec(library, ctypes.CDLL(str(library))), f"compiled C ({library})"
    except (OSError, AttributeError) as exc:
        return None, f"pure Python (cannot load {library}: {exc})"


def backend() -> str:
    """Which COBS/CRC codec this process frames with, e.g. "compiled C (.../libwmrcodec.so)"."""
    return load()[1]
