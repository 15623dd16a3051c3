"""The parameter table over the link: range errors come back as NACK BAD_RANGE (detail = the
parameter id), unknown ids as UNKNOWN_PARAM, and nothing changes; the same in the C build and the
twin. Field ranges of commands are checked the same way; the native build persists the table."""
from __future__ import annotations

import math
import time

import pytest

from wmrfil.fil.reference_firmware import compiled_robot_params
from wmrfil.protocol import (PARAMS, Ack, Controller, ErrorCode, Nack, ParamGet, ParamSet, ParamType,
                             ParamValue, PathKind, TrackStart, VelocityCmd)

from .harness import AppUnderTest, start_plant
from .scenario import CIRCLE_30S

TARGETS = ["native", "python"]


def app_for(target, native_binary, extra_args=()) -> AppUnderTest:
    return AppUnderTest(target, binary=native_binary if target == "native" else None, extra_args=extra_args)


def bad_values(spec) -> list[float]:
    out = [spec.min - max(1.0, abs(spec.min)), spec.max * 2 + 1, math.nan, math.inf, -math.inf]
    if spec.type != ParamType.F32:
        out.append(spec.min + 0.5)
    return out


def nack_of(replies) -> Nack:
    assert len(replies) == 1 and isinstance(replies[0], Nack), replies
    return replies[0]


@pytest.mark.parametrize("target", TARGETS)
def test_out_of_range_values_are_refused_with_bad_range(target, native_binary) -> None:
    with app_for(target, native_binary) as app:
        for spec in PARAMS:
            for value in bad_values(spec):
                nack = nack_of(app.request(ParamSet(id=spec.id, value=value)))
                assert (nack.error, nack.detail) == (ErrorCode.BAD_RANGE, spec.id), (spec.name, value)
            # the limits themselves are accepted, and nothing changed after the refusals
            now = app.request(ParamGet(id=spec.id))[0]
            if spec.name == "param_storage":  # read-only: what the board can do (no storage here)
                assert isinstance(now, ParamValue) and now.value == 0.0
                nack = nack_of(app.request(ParamSet(id=spec.id, value=spec.max)))
                assert (nack.error, nack.detail) == (ErrorCode.BAD_STATE, spec.id)
                continue
            # a robot parameter (no protocol default): the robot file's, compiled in
            booted = spec.default if spec.default is not None else compiled_robot_params()[spec.name]
            assert isinstance(now, ParamValue) and now.value == pytest.approx(booted, rel=1e-7), spec.name
            for value in (spec.min, spec.max, booted):
                ok = app.request(ParamSet(id=spec.id, value=value))[0]
                assert isinstance(ok, ParamValue) and ok.value == pytest.approx(value, rel=1e-7), spec.name


@pytest.mark.parametrize("target", TARGETS)
def test_unknown_parameters_and_the_full_listing(target, native_binary) -> None:
    with app_for(target, native_binary) as app:
        for pid in (len(PARAMS), len(PARAMS) + 1, 100, 254):
            assert (nack_of(app.request(ParamSet(id=pid, value=1.0))).error,
                    nack_of(app.request(ParamGet(id=pid))).error) == (ErrorCode.UNKNOWN_PARAM,) * 2
        listing = app.request(ParamGet(id=255), replies=len(PARAMS))
        assert [(m.id, m.name, m.index, m.count) for m in listing] == [(p.id, p.name, p.index, len(PARAMS))
                                                                         for p in PARAMS]
        by_name = {m.name: m.value for m in listing}
        # kx, ky: protocol/wmr.toml's defaults; the wheel loop: the default robot file's, compiled in
        # from generated/robot_params.h (feed-forward only: kp 0, kff = K_b / V_s = 0.025)
        assert (by_name["kx"], by_name["ky"], by_name["pd_kp"], by_name["pd_kd"]) == (4.0, 5.0, 0.0, 0.0)
        assert by_name["pd_kff"] == pytest.approx(0.025) and by_name["cmd_timeout_ms"] == 500


@pytest.mark.parametrize("target", TARGETS)
def test_unsafe_parameters_are_locked_while_moving_and_gains_are_not(target, native_binary) -> None:
    """Geometry, limits, wheel PD, MRAC, the link timeout: locked in TRACK (wmr.toml); kx .. ly not."""
    with app_for(target, native_binary) as app:
        assert isinstance(app.request(CIRCLE_30S)[0], Ack)
        app.tick(*start_plant().encoder_counts())
        locked = [s for s in PARAMS if s.locked_while_moving and not s.read_only]
        assert {s.name for s in PARAMS if not s.locked_while_moving} == {"kx", "ky", "lx", "ly"}
        for spec in locked:
            nack = nack_of(app.request(ParamSet(id=spec.id, value=spec.min)))
            assert (nack.error, nack.detail) == (ErrorCode.BAD_STATE, spec.id), spec.name
        for pid, value in ((4, 0.25), (5, 0.06), (6, 0.32), (7, 2048.0)):
            nack = nack_of(app.request(ParamSet(id=pid, value=value)))
            assert (nack.error, nack.detail) == (ErrorCode.BAD_STATE, pid)
        ok = app.request(ParamSet(id=0, value=3.0))[0]
        assert isinstance(ok, ParamValue) and ok.value == 3.0
        assert app.tick(0, 0).telemetry.kx == 3.0


@pytest.mark.parametrize("target", TARGETS)
def test_command_fields_are_range_checked(target, native_binary) -> None:
    with app_for(target, native_binary) as app:
        cases = [
            (VelocityCmd(u=30.0, w=0.0), ErrorCode.BAD_RANGE, 0),
            (VelocityCmd(u=0.0, w=math.nan), ErrorCode.BAD_RANGE, 1),
            (TrackStart(path=PathKind.CIRCLE, controller=Controller.KINEMATIC, scale=1.0, rate=20.0),
             ErrorCode.BAD_RANGE, 3),
            (TrackStart(path=9, controller=Controller.KINEMATIC), ErrorCode.BAD_MESSAGE, 0),
            (TrackStart(path=PathKind.LINE, controller=7), ErrorCode.BAD_MESSAGE, 1),
        ]
        for msg, error, detail in cases:
            nack = nack_of(app.request(msg))
            assert (nack.error, nack.detail) == (error, detail), msg


def test_native_build_persists_parameters(native_binary, tmp_path) -> None:
    store = tmp_path / "params.bin"
    with app_for("native", native_binary, ("--params", str(store))) as app:
        assert app.request(ParamSet(id=0, value=3.5))[0].value == 3.5
        assert app.request(ParamSet(id=18, value=400.0))[0].value == 400.0
        app.tick(0, 0)
        # written by the main loop once the table has settled (0.5 s) with the wheels at rest
        deadline = time.monotonic() + 5
        while not (store.exists() and store.stat().st_size > 0) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert store.exists() and store.stat().st_size > 0, "stored while running"
    with app_for("native", native_binary, ("--params", str(store))) as app:
        listing = {m.name: m.value for m in app.request(ParamGet(id=255), replies=len(PARAMS))}
        assert (listing["kx"], listing["cmd_timeout_ms"], listing["ky"]) == (3.5, 400.0, 5.0)
    store.write_bytes(b"\x00" * store.stat().st_size)  # corrupt: back to the defaults
    with app_for("native", native_binary, ("--params", str(store))) as app:
        assert app.request(ParamGet(id=0))[0].value == 4.0


@pytest.mark.parametrize("target", TARGETS)
def test_build_info_names_the_robot_file_the_firmware_boots_with(target, native_binary) -> None:
    """BUILD_INFO reports generated/robot_params.h's robot: its name, and the hash of the robot
    file's text, which the host computes independently from its own copy."""
    from wmrfil.protocol import BuildInfo, BuildInfoRequest
    from wmrfil.robots import load_robot
    with app_for(target, native_binary) as app:
        replies = app.request(BuildInfoRequest())
    assert len(replies) == 1 and isinstance(replies[0], BuildInfo), replies
    assert replies[0].robot_name == "table2" and replies[0].robot_hash == load_robot("table2").text_hash
    # and the control period it was built with: the definition's default (no CONTROL_RATE_HZ)
    from wmrfil.protocol.messages import CONTROL_PERIODS_MS
    assert replies[0].control_period_ms == CONTROL_PERIODS_MS[0]
