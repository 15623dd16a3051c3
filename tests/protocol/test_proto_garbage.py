"""Arbitrary bytes: no crash or out-of-bounds access in C (ASan/UBSan), nothing but
ProtocolError from Python, identical counters on both sides, resynchronisation within a frame."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from proto_helpers import CDriver

from wmrfil.protocol import (
    MESSAGES,
    FrameDecoder,
    Heartbeat,
    ProtocolError,
    RefPoses,
    RefSample,
    Telemetry,
    Version,
    VelocityCmd,
    cobs_decode,
    decode_frame,
    encode_frame,
)

TEL = encode_frame(Telemetry(time_ms=77, x_c=1.0, y_c=-2.0, psi=0.5, u_cmd=0.2, mode=2), 9)
HB = encode_frame(Heartbeat(uptime_ms=1000, mode=1), 10)


def py_decode(data: bytes) -> tuple[list[str], dict[str, int]]:
    dec = FrameDecoder()
    frames = dec.feed(data)
    return [f.message.NAME for f in frames], vars(dec.stats).copy()


def check_same(c_driver: CDriver, data: bytes) -> tuple[list[str], dict[str, int]]:
    names, stats = py_decode(data)
    c_frames, _, c_stats = c_driver.decode(data)
    assert c_stats == stats
    assert [f[2] for f in c_frames] == names
    return names, stats


@given(st.binary(max_size=2000))
@settings(max_examples=300, deadline=None)
def test_arbitrary_bytes_both_decoders_agree(c_driver: CDriver, data: bytes) -> None:
    check_same(c_driver, data)


@given(st.lists(st.sampled_from([TEL, HB, b"\x00", b"\xff" * 30, bytes(range(1, 40)), TEL[:20],
                                 TEL[20:], b"\x01\x01\x01", b"\x02"]), max_size=30))
@settings(max_examples=200, deadline=None)
def test_spliced_frames_and_fragments_agree(c_driver: CDriver, parts: list[bytes]) -> None:
    check_same(c_driver, b"".join(parts))


@given(st.binary(min_size=1, max_size=1500))
@settings(max_examples=200, deadline=None)
def test_resynchronises_within_one_frame(c_driver: CDriver, garbage: bytes) -> None:
    # whatever came before, the frame after the next delimiter decodes: the first frame after
    # garbage may be swallowed (it completes the garbage chunk), the second never is
    names, _ = check_same(c_driver, garbage + TEL + HB)
    assert names[-1] == "HEARTBEAT"
    if garbage.endswith(b"\x00"):
        assert names[-2:] == ["TELEMETRY", "HEARTBEAT"]


def test_big_random_stream_with_frames(c_driver: CDriver) -> None:
    rng = random.Random(4)
    chunks = []
    for _ in range(400):
        chunks.append(rng.randbytes(rng.randrange(0, 600)))
        chunks.append(rng.choice([TEL, HB]) * rng.randrange(1, 4))
    data = b"".join(chunks)
    names, stats = check_same(c_driver, data)
    assert stats["frames_ok"] > 300 and stats["malformed"] + stats["crc_errors"] > 300


def test_feed_in_pieces_equals_feed_at_once() -> None:
    rng = random.Random(5)
    data = b"".join(rng.randbytes(rng.randrange(0, 300)) + TEL + HB for _ in range(50))
    whole = py_decode(data)
    dec = FrameDecoder()
    names = []
    i = 0
    while i < len(data):
        n = rng.randrange(1, 40)
        names += [f.message.NAME for f in dec.feed(data[i:i + n])]
        i += n
    assert (names, vars(dec.stats)) == whole


@given(st.binary(max_size=300))
@settings(max_examples=300, deadline=None)
def test_python_raises_only_protocol_error(data: bytes) -> None:
    for cls in MESSAGES.values():
        if len(data) <= cls.SIZE:
            cls.decode(data)  # any bytes of the right length are a message
        else:
            with pytest.raises(ProtocolError):
                cls.decode(data)
    for fn in (decode_frame, cobs_decode):
        try:
            fn(data)
        except ProtocolError:
            pass


@pytest.mark.parametrize("make", [
    lambda: VelocityCmd(u=1e39),
    lambda: VelocityCmd(u="fast"),  # type: ignore[arg-type]
    lambda: Heartbeat(uptime_ms=-1),
    lambda: Heartbeat(mode=256),
    lambda: Version(build_id="x" * 33),
    lambda: Version(build_id="λ"),
    lambda: RefPoses(samples=(RefSample(),) * 12),
    lambda: RefPoses(samples=(1, 2)),  # type: ignore[arg-type]
    lambda: RefPoses(samples=5),  # type: ignore[arg-type]
])
def test_bad_values_raise_protocol_error(make) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ProtocolError):
        encode_frame(make(), 0)


def test_encode_frame_refuses_bad_seq_and_non_messages() -> None:
    with pytest.raises(ProtocolError):
        encode_frame(Heartbeat(), 256)
    with pytest.raises(ProtocolError):
        encode_frame(RefSample(), 0)  # type: ignore[arg-type]


def test_frame_encoder_numbers_frames() -> None:
    from wmrfil.protocol import FrameEncoder
    enc = FrameEncoder(next_seq=254)
    seqs = [f.seq for f in FrameDecoder().feed(b"".join(enc.encode(Heartbeat()) for _ in range(4)))]
    assert seqs == [254, 255, 0, 1]
