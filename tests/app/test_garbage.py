"""Garbage bytes on the link during tracking change nothing: the same duties bit for bit and the
same telemetry as a clean run, except the LINK_ERRORS report bit (which must show up)."""
from __future__ import annotations

import random

import pytest

from wmrfil.protocol import Ack, FaultFlags, Telemetry, encode_frame

from .harness import AppUnderTest, start_plant
from .scenario import CIRCLE_30S, host_heartbeat

IGNORED = int(FaultFlags.LINK_ERRORS | FaultFlags.STEP_OVERRUN)


def garbage_burst(rng: random.Random, k: int) -> bytes:
    kind = k % 4
    if kind == 0:  # random bytes, zeros included
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 60)))
    if kind == 1:  # a valid frame with one bit flipped (CRC catches it)
        frame = bytearray(encode_frame(host_heartbeat(), 7))
        frame[rng.randrange(len(frame) - 1)] ^= 1 << rng.randrange(8)
        return bytes(frame)
    if kind == 2:  # a truncated frame, then its delimiter
        frame = encode_frame(CIRCLE_30S, 9)
        return frame[: rng.randrange(1, len(frame) - 1)] + b"\x00"
    return bytes([0xFF] * 300) + b"\x00"  # an over-long chunk


def run(target: str, binary, garbage: bool) -> list:
    rng = random.Random(1234)
    out = []
    with AppUnderTest(target, binary=binary if target == "native" else None) as app:
        assert isinstance(app.request(CIRCLE_30S)[0], Ack)
        plant = start_plant()
        for k in range(150):
            if garbage and k % 3 == 1:
                app.send_raw(garbage_burst(rng, k // 3))
            app.send(host_heartbeat())  # a burst without a closing 0x00 eats this one: harmless
            res = app.tick(*plant.encoder_counts())
            plant.advance(res.duties[0], res.duties[1], 0.1)
            out.append(res)
    return out


@pytest.mark.parametrize("target", ["native", "python"])
def test_garbage_on_the_link_changes_nothing(target, native_binary) -> None:
    clean, dirty = run(target, native_binary, False), run(target, native_binary, True)
    link_errors = 0
    for k, (a, b) in enumerate(zip(clean, dirty)):
        assert a.duties == b.duties, f"tick {k}"
        ta, tb = a.telemetry, b.telemetry
        assert isinstance(ta, Telemetry) and isinstance(tb, Telemetry)
        assert ta.fault_flags & ~IGNORED == tb.fault_flags & ~IGNORED
        assert tb.mode == ta.mode
        fields = [f for f in ta.__dataclass_fields__ if f not in ("fault_flags", "step_time_us")]
        assert [getattr(ta, f) for f in fields] == [getattr(tb, f) for f in fields], f"tick {k}"
        link_errors += bool(tb.fault_flags & FaultFlags.LINK_ERRORS)
        assert not ta.fault_flags & FaultFlags.LINK_ERRORS
    assert link_errors >= 40, "the decoder's rejections are reported"
    assert {r.telemetry.mode for r in dirty} == {2}
