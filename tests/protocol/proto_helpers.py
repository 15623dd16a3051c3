"""Helpers of the protocol tests: building the C tools, the C driver over a pipe, field text."""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
from pathlib import Path
from typing import Any

import pytest

from wmrfil.protocol.messages import FieldSpec

ROOT = Path(__file__).resolve().parents[2]
PROTO_DIR = ROOT / "firmware" / "proto"
VECTORS = ROOT / "protocol" / "vectors"


def make(target: str, build: Path, **env: str) -> None:
    if shutil.which("make") is None or shutil.which("gcc") is None:
        pytest.fail("make and gcc are needed to build the C codec tests (tools/bootstrap)")
    extra = [f"{k}={v}" for k, v in env.items()]
    result = subprocess.run(["make", "-s", "-C", str(PROTO_DIR), target, f"BUILD={build}", *extra],
                            capture_output=True, text=True)
    if result.returncode != 0:
        pytest.fail(f"make {target} failed:\n{result.stdout}\n{result.stderr}")


class CDriver:
    """firmware/proto/tests/proto_driver.c over a pipe: one command line in, lines until '.'."""

    def __init__(self, path: Path) -> None:
        env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
                   UBSAN_OPTIONS="print_stacktrace=1")
        self.proc = subprocess.Popen([str(path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, env=env)

    def call(self, line: str) -> list[str]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        out = []
        while True:
            reply = self.proc.stdout.readline()
            if reply == "":
                err = self.proc.stderr.read() if self.proc.stderr else ""
                raise AssertionError(f"C driver died on {line[:80]!r}:\n{err}")
            reply = reply.rstrip("\n")
            if reply == ".":
                return out
            out.append(reply)

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        code = self.proc.wait(timeout=30)
        err = self.proc.stderr.read() if self.proc.stderr else ""
        assert code == 0, f"C driver exited with {code}:\n{err}"

    # -- helpers ---------------------------------------------------------------------------
    def decode(self, data: bytes) -> tuple[list[tuple[int, int, str, dict[str, str]]], list[bytes], dict[str, int]]:
        """Frames (version, seq, name, fields), their re-encodings, and the decoder counters
        (signature trailers: `decode_signed`)."""
        frames, reencoded, stats, _ = self.decode_signed(data)
        return frames, reencoded, stats

    def decode_signed(self, data: bytes) -> tuple[list[tuple[int, int, str, dict[str, str]]], list[bytes],
                                                  dict[str, int], dict[int, bytes]]:
        """As `decode`, plus the trailer of each signed frame by its index."""
        frames, reencoded, stats, trailers = [], [], {}, {}
        for line in self.call("D " + data.hex()):
            kind, _, rest = line.partition(" ")
            if kind == "F":
                parts = rest.split(" ")
                fields = dict(p.split("=", 1) for p in parts[3:])
                frames.append((int(parts[0]), int(parts[1]), parts[2], fields))
            elif kind == "R":
                reencoded.append(bytes.fromhex(rest))
            elif kind == "G":
                trailers[len(frames) - 1] = bytes.fromhex(rest)
            elif kind == "S":
                keys = ("frames_ok", "crc_errors", "malformed", "unknown_msg", "version_errors",
                        "bytes_dropped")
                stats = dict(zip(keys, map(int, rest.split())))
            else:
                raise AssertionError(f"C driver: {line}")
        return frames, reencoded, stats, trailers

    def encode(self, name: str, seq: int, fields: dict[str, str]) -> tuple[bytes, int, int]:
        tokens = " ".join(f"{k}={v}" for k, v in fields.items())
        lines = self.call(f"E {name} {seq} {tokens}")
        if len(lines) != 2 or not lines[0].startswith("W ") or not lines[1].startswith("V "):
            raise AssertionError(f"C driver: {lines}")
        code, bad = lines[1].split()[1:]
        return bytes.fromhex(lines[0][2:]), int(code), int(bad)


def flat_fields(msg: Any) -> dict[str, str]:
    """A message's fields in the driver's text form (f32 as bits, char[N] as 2N hex digits)."""
    out: dict[str, str] = {}

    def walk(obj: Any, prefix: str) -> None:
        for spec in obj.FIELDS:
            spec: FieldSpec
            value = getattr(obj, spec.name)
            name = prefix + spec.name
            if spec.type == "char":
                out[name] = value.encode("latin-1").ljust(spec.count, b"\x00").hex()
            elif spec.count:
                for i, item in enumerate(value):
                    if hasattr(item, "FIELDS"):
                        walk(item, f"{name}[{i}].")
                    else:
                        out[f"{name}[{i}]"] = scalar_text(spec.type, item)
            else:
                out[name] = scalar_text(spec.type, value)

    walk(msg, "")
    return out


def scalar_text(ftype: str, value: Any) -> str:
    if ftype == "f32":
        return struct.pack("<f", value)[::-1].hex()
    return str(int(value))
