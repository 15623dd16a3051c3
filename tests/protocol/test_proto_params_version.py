"""Parameter range checks agree between C and Python; version mismatches are refused clearly."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from proto_helpers import CDriver

from wmrfil.protocol import (
    DEFINITION_HASH,
    PARAMS,
    PROTOCOL_VERSION,
    ErrorCode,
    ProtocolError,
    Version,
    check_param,
    check_version,
    lookup_param,
    our_version,
    param_check_code,
)


def bits(x: float) -> str:
    return struct.pack("<f", x)[::-1].hex()


def test_defaults_are_valid_and_checked() -> None:
    from wmrfil.fil.reference_firmware import compiled_robot_params
    robot = compiled_robot_params()  # the robot's parameters: the robot file's values
    for p in PARAMS:
        default = robot[p.name] if p.default is None else p.default
        assert param_check_code(p.id, default) == ErrorCode.OK
        assert check_param(p.name, default) == default
    assert param_check_code(200, 1.0) == ErrorCode.UNKNOWN_PARAM
    assert param_check_code(0, math.nan) == ErrorCode.BAD_RANGE
    with pytest.raises(ProtocolError, match="kx = 7"):
        check_param("kx", 7)
    with pytest.raises(ProtocolError, match="unknown parameter 'kz'"):
        lookup_param("kz")
    with pytest.raises(ProtocolError, match="integer"):
        check_param("cmd_timeout_ms", 100.5)


@given(st.integers(0, 25), st.one_of(st.floats(width=32), st.integers(-5, 70000).map(float)))
@settings(max_examples=400, deadline=None)
def test_param_check_same_in_c(c_driver: CDriver, pid: int, value: float) -> None:
    py = param_check_code(pid, value)
    (line,) = c_driver.call(f"P {pid} {bits(value)}")
    assert line == f"P {int(py)}"


def test_check_version() -> None:
    check_version(our_version("fw-1"))
    with pytest.raises(ProtocolError, match="protocol mismatch.*fw-9.*v7"):
        check_version(Version(protocol_version=7, definition_hash=DEFINITION_HASH, build_id="fw-9"))
    with pytest.raises(ProtocolError, match="definition hash"):
        check_version(Version(protocol_version=PROTOCOL_VERSION, definition_hash=DEFINITION_HASH ^ 1))
    with pytest.raises(ProtocolError):
        check_version("VERSION")  # type: ignore[arg-type]
