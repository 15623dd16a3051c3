"""Random field values through Python and C: the same bytes, the same fields, the same verdict
of the range checks."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from proto_helpers import CDriver, flat_fields

from wmrfil.protocol import MESSAGES, ProtocolError, decode_frame, encode_frame
from wmrfil.protocol.messages import ENUMS, FieldSpec, RefSample

INT_RANGES = {"u8": (0, 255), "i8": (-128, 127), "u16": (0, 65535), "i16": (-32768, 32767),
              "u32": (0, 2**32 - 1), "i32": (-(2**31), 2**31 - 1), "u64": (0, 2**64 - 1),
              "i64": (-(2**63), 2**63 - 1)}
STRUCTS = {"RefSample": RefSample}


def scalar_strategy(spec: FieldSpec) -> st.SearchStrategy[Any]:
    if spec.type == "f32":
        wide = st.floats(width=32, allow_nan=False, allow_infinity=True)
        if spec.min is not None:  # also near the limits, where validation decides
            near = st.sampled_from([spec.min, spec.max, -spec.max, 0.0]).flatmap(
                lambda x: st.floats(x - 1, x + 1, width=32))
            return st.one_of(wide, near)
        return wide
    lo, hi = INT_RANGES[spec.type]
    ints = st.integers(lo, hi)
    if spec.enum is not None:
        return st.one_of(st.sampled_from([int(m) for m in ENUMS[spec.enum]]), ints)
    return ints


def message_strategy(cls: type) -> st.SearchStrategy[Any]:
    parts: dict[str, st.SearchStrategy[Any]] = {}
    for spec in cls.FIELDS:
        if spec.type == "char":
            parts[spec.name] = st.text(st.characters(min_codepoint=0, max_codepoint=255),
                                       max_size=spec.count).map(lambda s: s.rstrip("\x00"))
        elif spec.type in STRUCTS:
            parts[spec.name] = st.tuples(*[message_strategy(STRUCTS[spec.type])] * spec.count)
        elif spec.count:
            parts[spec.name] = st.tuples(*[scalar_strategy(spec)] * spec.count)
        else:
            parts[spec.name] = scalar_strategy(spec)
    return st.builds(cls, **parts)


@pytest.mark.parametrize("cls", list(MESSAGES.values()), ids=lambda c: c.NAME)
def test_random_messages_agree_byte_for_byte(c_driver: CDriver, cls: type) -> None:
    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(msg=message_strategy(cls), seq=st.integers(0, 255))
    def check(msg: Any, seq: int) -> None:
        wire = encode_frame(msg, seq)
        assert decode_frame(wire).message == msg
        # C decodes the Python frame to the same fields and re-encodes it to the same bytes
        frames, reencoded, stats = c_driver.decode(wire)
        assert stats["frames_ok"] == 1
        assert frames[0][1:3] == (seq, cls.NAME)
        assert frames[0][3] == flat_fields(msg)
        assert reencoded == [wire]
        # C builds the same frame from the field values alone
        c_wire, code, bad = c_driver.encode(cls.NAME, seq, flat_fields(msg))
        assert c_wire == wire
        # and both sides agree on whether the values are in range
        try:
            msg.validate()
            py_ok = True
        except ProtocolError:
            py_ok = False
        assert py_ok == (code == 0), (msg, code, bad)

    check()


@given(st.floats(width=32, allow_nan=False))
@settings(max_examples=50, deadline=None)
def test_values_that_are_not_float32_are_rounded_consistently(x: float) -> None:
    from wmrfil.protocol import VelocityCmd
    msg = decode_frame(encode_frame(VelocityCmd(u=x + 1e-9, w=x), 0)).message
    assert msg.w == x
