"""Link-loss failsafe and ESTOP, in the firmware clock (HIL ticks), for the C build and the twin.

No host frame for cmd_timeout_ms in TRACK or TELEOP: duties 0 and CMD_TIMEOUT at most
cmd_timeout_ms after the frame (on the tick cmd_timeout_ms after the last tick before it), counted
in ticks, whatever the wall clock does. ESTOP: duties 0 on the
very next tick (no ramp), motion refused until RELEASE.
"""
from __future__ import annotations

import pytest

from wmrfil.protocol import (Ack, Estop, EstopAction, ErrorCode, FaultFlags, Mode, Nack, ParamSet, ParamValue,
                             VelocityCmd)

from .harness import AppUnderTest, start_plant
from .scenario import CIRCLE_30S, host_heartbeat

TARGETS = ["native", "python"]


def app_for(target: str, native_binary, pd_rate_hz: int = 10) -> AppUnderTest:
    return AppUnderTest(target, pd_rate_hz=pd_rate_hz, binary=native_binary if target == "native" else None)


def ticks_until_stop(app: AppUnderTest, plant, last_frame_tick: int, start_tick: int, limit: int) -> int:
    """Tick without sending anything; returns the first tick whose duties are both 0 and whose
    control step reported CMD_TIMEOUT (asserting the wheels stay stopped after it)."""
    stopped_at = None
    for k in range(start_tick, limit):
        res = app.tick(*plant.encoder_counts())
        plant.advance(res.duties[0], res.duties[1], 1.0 / app.pd_rate_hz)
        tel = res.telemetry
        if stopped_at is None and res.duties == (0.0, 0.0):
            stopped_at = k
        if stopped_at is not None:
            assert res.duties == (0.0, 0.0), f"wheels restarted at tick {k}"
            if tel is not None:
                assert tel.fault_flags & FaultFlags.CMD_TIMEOUT and tel.mode == Mode.IDLE
    assert stopped_at is not None, "the wheels never stopped"
    return stopped_at


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("timeout_ms", [500, 300])
def test_track_stops_when_the_host_goes_silent(target, timeout_ms, native_binary) -> None:
    with app_for(target, native_binary) as app:
        reply = app.request(ParamSet(id=18, value=float(timeout_ms)))[0]
        assert isinstance(reply, ParamValue) and reply.value == timeout_ms
        assert isinstance(app.request(CIRCLE_30S)[0], Ack)
        plant = start_plant()
        last = 0
        for k in range(30):  # 3 s of tracking with heartbeats
            if k % 2 == 0:
                app.send(host_heartbeat())
                last = k
            res = app.tick(*plant.encoder_counts())
            plant.advance(res.duties[0], res.duties[1], 0.1)
            assert res.duties != (0.0, 0.0) and res.telemetry.mode == Mode.TRACK
        stopped = ticks_until_stop(app, plant, last, 30, 60)
        # the last frame arrived after tick last - 1 and before tick last: the wheels stop on the
        # tick timeout_ms after tick last - 1, so at most timeout_ms after the frame
        assert (stopped - (last - 1)) * 100 == timeout_ms, (stopped, last)


@pytest.mark.parametrize("target", TARGETS)
def test_teleop_command_expires(target, native_binary) -> None:
    with app_for(target, native_binary) as app:
        plant = start_plant()
        assert isinstance(app.request(VelocityCmd(u=0.3, w=0.2))[0], Ack)
        res = app.tick(*plant.encoder_counts())
        assert res.telemetry.mode == Mode.TELEOP and res.duties[0] > 0 and res.duties[1] > res.duties[0]
        plant.advance(res.duties[0], res.duties[1], 0.1)
        stopped = ticks_until_stop(app, plant, 0, 1, 20)
        assert stopped == 4, "the tick 500 ms after the firmware's boot, when the command came"
        # a new command resumes and clears the fault
        assert isinstance(app.request(VelocityCmd(u=0.3, w=0.0))[0], Ack)
        res = app.tick(*plant.encoder_counts())
        assert res.telemetry.mode == Mode.TELEOP and not res.telemetry.fault_flags & FaultFlags.CMD_TIMEOUT


@pytest.mark.parametrize("target", TARGETS)
def test_timeout_counts_firmware_ticks_not_wall_time(target, native_binary) -> None:
    """Ticks 2 s apart in wall time: the command still lives for cmd_timeout_ms of HIL time."""
    import time
    with app_for(target, native_binary) as app:
        plant = start_plant()
        app.request(VelocityCmd(u=0.2, w=0.0))
        for k in range(3):
            res = app.tick(*plant.encoder_counts())
            assert res.telemetry.mode == Mode.TELEOP, k
            time.sleep(0.35)  # > cmd_timeout_ms of wall time across the three ticks


@pytest.mark.parametrize("target", TARGETS)
def test_estop_zeroes_duties_in_the_same_tick(target, native_binary) -> None:
    with app_for(target, native_binary) as app:
        plant = start_plant()
        app.request(CIRCLE_30S)
        for k in range(20):
            app.send(host_heartbeat())
            res = app.tick(*plant.encoder_counts())
            plant.advance(res.duties[0], res.duties[1], 0.1)
        assert res.duties != (0.0, 0.0)
        assert isinstance(app.request(Estop(action=EstopAction.ENGAGE))[0], Ack)
        res = app.tick(*plant.encoder_counts())
        assert res.duties == (0.0, 0.0)
        assert res.telemetry.mode == Mode.ESTOP and res.telemetry.fault_flags & FaultFlags.ESTOP_ACTIVE
        assert res.telemetry.u_cmd == 0.0 and res.telemetry.w_cmd == 0.0
        for msg in (VelocityCmd(u=0.1, w=0.0), CIRCLE_30S):
            nack = app.request(msg)[0]
            assert isinstance(nack, Nack) and nack.error == ErrorCode.BAD_STATE
        assert isinstance(app.request(Estop(action=EstopAction.RELEASE))[0], Ack)
        res = app.tick(*plant.encoder_counts())
        assert res.telemetry.mode == Mode.IDLE and not res.telemetry.fault_flags & FaultFlags.ESTOP_ACTIVE
        assert res.duties == (0.0, 0.0)


def test_estop_at_100_hz_stops_on_the_next_pd_tick(native_binary_pd100) -> None:
    """At PD_RATE_HZ 100 the ESTOP does not wait for the next control step."""
    with AppUnderTest("native", pd_rate_hz=100, binary=native_binary_pd100) as app:
        plant = start_plant()
        app.request(CIRCLE_30S)
        for k in range(25):  # ends mid control period (ticks 20..29)
            if k % 10 == 0:
                app.send(host_heartbeat())
            res = app.tick(*plant.encoder_counts())
            plant.advance(res.duties[0], res.duties[1], 0.01)
        assert res.duties != (0.0, 0.0)
        app.request(Estop(action=EstopAction.ENGAGE))
        res = app.tick(*plant.encoder_counts())
        assert res.telemetry is None and res.duties == (0.0, 0.0)
