"""The compiled frame codec (protocol/ccodec.py: the firmware's wmr_cobs.c and wmr_crc32c.c through
ctypes) equals the pure-Python reference (cobs.py, crc.py) on random and edge inputs, and the
framing functions run on it."""

from __future__ import annotations

import os
import random
import subprocess
import sys

import pytest

from wmrfil.protocol import ProtocolError, ccodec, cobs, crc
from wmrfil.protocol.cobs import cobs_decode_py, cobs_encode_py
from wmrfil.protocol.crc import crc32c_update_py


@pytest.fixture(scope="module")
def codec() -> ccodec.CompiledCodec:
    compiled, why = ccodec.load()
    if os.environ.get(ccodec.FORCE_ENV, "").lower() == "python":
        pytest.skip(why)
    assert compiled is not None, why  # a checkout with make and gcc (tools/bootstrap) must build it
    return compiled


def edge_inputs() -> list[bytes]:
    """Empty, all zeros, no zeros, and runs of non-zero bytes around the 254-byte block size, with
    a zero before, after and inside."""
    cases = [b"", b"\x00", b"\x00\x00", b"\x01", b"\xff", bytes(300)]
    for n in (1, 252, 253, 254, 255, 256, 507, 508, 509, 762):
        run = bytes(1 + i % 255 for i in range(n))
        cases += [run, b"\x00" + run, run + b"\x00", run[: n // 2] + b"\x00" + run[n // 2:], run + b"\x00" + run]
    return cases


def random_inputs(count: int = 3000) -> list[bytes]:
    rng = random.Random(16)
    out = []
    for _ in range(count):
        n = rng.choice((rng.randrange(0, 40), rng.randrange(0, 300), rng.randrange(240, 1100)))
        zero_rate = rng.choice((0.0, 0.02, 0.3, 0.9))
        out.append(bytes(0 if rng.random() < zero_rate else rng.randrange(1, 256) for _ in range(n)))
    return out


def test_cobs_encode_and_decode_equal_the_reference(codec: ccodec.CompiledCodec) -> None:
    for data in edge_inputs() + random_inputs():
        encoded = cobs_encode_py(data)
        assert codec.cobs_encode(data) == encoded, data.hex()
        assert cobs.cobs_encode(data) == encoded
        assert codec.cobs_decode(encoded) == data
        assert cobs.cobs_decode(encoded) == data


def test_cobs_decode_rejects_what_the_reference_rejects_with_its_message(codec: ccodec.CompiledCodec) -> None:
    rng = random.Random(7)
    chunks = [b"\x00", b"\x05\x01", b"\x02\x00", b"\x03\x01", b"\xff" + bytes(range(1, 200))]
    chunks += [bytes(rng.randrange(0, 256) for _ in range(rng.randrange(1, 300))) for _ in range(3000)]
    rejected = 0
    for chunk in chunks:
        try:
            want: bytes | str = cobs_decode_py(chunk)
        except ProtocolError as exc:
            want = str(exc)
        try:
            got: bytes | str = cobs.cobs_decode(chunk)
        except ProtocolError as exc:
            got = str(exc)
        assert got == want, chunk.hex()
        assert (codec.cobs_decode(chunk) is None) == isinstance(want, str), chunk.hex()
        rejected += isinstance(want, str)
    assert 100 < rejected < len(chunks)  # both kinds were exercised


def test_crc_equals_the_reference_and_the_check_value(codec: ccodec.CompiledCodec) -> None:
    assert crc.crc32c(b"123456789") == 0xE3069283
    rng = random.Random(3)
    for data in edge_inputs() + random_inputs(500):
        for reg in (0xFFFFFFFF, 0, rng.randrange(1 << 32)):
            want = crc32c_update_py(reg, data)
            assert codec.crc32c_update(reg, data) == want
            assert crc.crc32c_update(reg, bytearray(data)) == want  # any bytes-like input


def test_inputs_past_the_c_limit_take_the_reference_path(codec: ccodec.CompiledCodec) -> None:
    big = bytes(1 + i % 255 for i in range(ccodec.COBS_MAX_INPUT + 10))
    assert codec.cobs_encode(big) is None
    assert cobs.cobs_encode(big) == cobs_encode_py(big)
    assert cobs.cobs_decode(cobs_encode_py(big)) == big


def test_framing_runs_on_the_compiled_codec() -> None:
    from wmrfil.protocol import framing
    assert framing.cobs_encode is cobs.cobs_encode and framing.crc32c_update is crc.crc32c_update
    assert ccodec.backend().startswith("compiled C")


def test_wmr_codec_python_forces_the_reference() -> None:
    code = ("from wmrfil.protocol import cobs, crc, ccodec; "
            "print(cobs.cobs_encode is cobs.cobs_encode_py, crc.crc32c_update is crc.crc32c_update_py, ccodec.backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, ccodec.FORCE_ENV: "python"}).stdout
    assert out.strip() == "True True pure Python (WMR_CODEC=python)"
