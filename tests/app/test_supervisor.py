"""Issue 12's reproductions against the safety supervisor, for the C build and the twin: echoed
frames (defect 3), ramp-downs (4), the link timeout's envelope (5), the MRAC rate's envelope (6),
absurd streamed references (7) and a non-finite or out-of-envelope controller (8), and the
watchdog reset report. Times are firmware ticks of 0.1 s; "the frame's tick" is the last tick
before a frame (the frame came after it), so "at most T after the frame" is "on tick frame + T"."""
from __future__ import annotations

import pytest

from wmrfil.protocol import (Ack, Controller, ErrorCode, FaultFlags, Mode, Nack, ParamSet, ParamValue, PathKind,
                             RefPoses, RefSample, TrackStart, TrackStop, VelocityCmd, lookup_param)

from .harness import AppUnderTest, start_plant
from .scenario import CIRCLE_30S, host_heartbeat

TARGETS = ["native", "python"]
TIMEOUT_TICKS = 5  # cmd_timeout_ms 500 at 10 Hz


def app_for(target: str, native_binary, extra_args=()) -> AppUnderTest:
    return AppUnderTest(target, binary=native_binary if target == "native" else None, extra_args=extra_args)


def set_param(app: AppUnderTest, name: str, value: float) -> None:
    reply = app.request(ParamSet(id=lookup_param(name).id, value=value))[0]
    assert isinstance(reply, ParamValue) and reply.value == pytest.approx(value), reply


def drive(app: AppUnderTest, plant, ticks: int, heartbeat: bool = True, echo: bool = False):
    """Tick `ticks` times; returns the results. heartbeat: a host heartbeat before every other
    tick; echo: every frame the firmware sent comes back on its link, as an echoing pty does."""
    out = []
    for k in range(ticks):
        if heartbeat and k % 2 == 0:
            app.send(host_heartbeat())
        res = app.tick(*plant.encoder_counts())
        plant.advance(res.duties[0], res.duties[1], 0.1)
        if echo:
            for m in res.messages:
                app.send(m)
        out.append(res)
    return out


def first_stop(results) -> int:
    """Index of the first result with both duties 0, asserting they stay 0 afterwards."""
    stops = [i for i, r in enumerate(results) if r.duties == (0.0, 0.0)]
    assert stops, "the wheels never stopped"
    assert all(r.duties == (0.0, 0.0) for r in results[stops[0]:]), "the wheels restarted"
    return stops[0]


@pytest.mark.parametrize("target", TARGETS)
def test_echoed_frames_neither_keep_the_wheels_alive_nor_get_answers(target, native_binary) -> None:
    """Defect 3: an echoing link fed the firmware's own frames back; they refreshed the link timer
    and were answered with NACK, a storm that kept the wheels driving 20 s after the host left."""
    with app_for(target, native_binary) as app:
        assert isinstance(app.request(CIRCLE_30S)[0], Ack)
        plant = start_plant()
        drive(app, plant, 20, echo=True)  # the host is there, and the link echoes
        app.send(host_heartbeat())  # the host's last frame, after tick 19
        silent = drive(app, plant, 30, heartbeat=False, echo=True)
        assert 20 + first_stop(silent) == 19 + TIMEOUT_TICKS
        msgs = [m for r in silent for m in r.messages] + app.inbox
        assert not any(isinstance(m, Nack) for m in msgs), "an echoed frame was answered"
        tel = [r.telemetry for r in silent]
        assert tel[-1].mode == Mode.IDLE and tel[-1].fault_flags & FaultFlags.CMD_TIMEOUT
        assert any(t.fault_flags & FaultFlags.LINK_ECHO for t in tel)


@pytest.mark.parametrize("target", TARGETS)
def test_a_slow_ramp_down_ends_within_the_link_timeout(target, native_binary) -> None:
    """Defect 4: du_max = dw_max = 0.01 made the ramp after TRACK_STOP last 150 s with the host gone."""
    with app_for(target, native_binary) as app:
        set_param(app, "du_max", 0.01)
        set_param(app, "dw_max", 0.01)
        set_param(app, "u_max", 0.3)
        assert isinstance(app.request(VelocityCmd(u=0.3, w=0.0))[0], Ack)
        plant = start_plant()
        moving = drive(app, plant, 40)  # 0.01 m/s^2: 0.1 m/s after 10 s of ramping up
        assert moving[-1].telemetry.u_cmd > 0.03
        assert isinstance(app.request(TrackStop())[0], Ack)  # the last host frame, after tick 39
        after = drive(app, plant, 20, heartbeat=False)
        assert first_stop(after) == TIMEOUT_TICKS - 1, "stopped on the tick 0.5 s after the frame"
        # with the host still there the ramp is cut at cmd_timeout_ms too (no fault then)
        assert isinstance(app.request(VelocityCmd(u=0.3, w=0.0))[0], Ack)
        drive(app, plant, 40)
        assert isinstance(app.request(TrackStop())[0], Ack)
        after = drive(app, plant, 20, heartbeat=True)
        assert first_stop(after) == TIMEOUT_TICKS - 1
        assert not after[-1].telemetry.fault_flags & FaultFlags.CMD_TIMEOUT


@pytest.mark.parametrize("target", TARGETS)
def test_unsafe_values_are_refused(target, native_binary) -> None:
    """Defects 5 and 6: cmd_timeout_ms 60,000 was accepted (the wheels ran 60 s after the host
    vanished); mrac_gamma up to 1000, where tracking destabilises from about 20."""
    with app_for(target, native_binary) as app:
        for name, value in (("cmd_timeout_ms", 60000.0), ("cmd_timeout_ms", 501.0), ("mrac_gamma", 20.0),
                            ("mrac_gamma", 200.0), ("mrac_gamma", 1000.0), ("mrac_gamma", 10.5),
                            ("pd_kp", 0.2), ("mrac_sigma", 20.0)):
            nack = app.request(ParamSet(id=lookup_param(name).id, value=value))[0]
            assert isinstance(nack, Nack) and nack.error == ErrorCode.BAD_RANGE, (name, value)
        set_param(app, "cmd_timeout_ms", 500.0)
        set_param(app, "mrac_gamma", 10.0)


def absurd_stream() -> RefPoses:
    far = [RefSample(t=0.1 * i, x_ref=3e38, y_ref=(-3e38 if i % 2 else 3e38)) for i in range(11)]
    return RefPoses(first_index=0, count=11, final=0, samples=far)


@pytest.mark.parametrize("target", TARGETS)
def test_absurd_references_stop_the_wheels_in_the_same_tick(target, native_binary) -> None:
    """Defects 7 and 8: streamed samples x = 3e38, y = +-3e38 (finite, so accepted) drove the gain
    network into undefined behaviour (the sanitizer build now checks float-to-int conversions),
    and NONFINITE_STATE was raised while the wheels still got 0.1 m/s. Now the first faulty step
    has u_cmd 0 and duties 0, mode IDLE, and the fault stays until a host command."""
    with app_for(target, native_binary) as app:
        assert isinstance(app.request(absurd_stream())[0], Ack)
        start = TrackStart(path=int(PathKind.STREAMED), controller=int(Controller.PROPOSED), duration=5.0)
        assert isinstance(app.request(start)[0], Ack)
        results = drive(app, start_plant(), 12)
        faulty = [i for i, r in enumerate(results)
                  if r.telemetry.fault_flags & (FaultFlags.NONFINITE_STATE | FaultFlags.CONTROL_ENVELOPE)]
        assert faulty, [r.telemetry for r in results[:3]]
        first = faulty[0]
        assert faulty == list(range(first, len(results))), "latched"
        tel = results[first].telemetry
        assert tel.mode == Mode.IDLE and tel.u_cmd == 0.0 and tel.w_cmd == 0.0
        assert first_stop(results) <= first
        # a host command clears it
        assert isinstance(app.request(VelocityCmd(u=0.0, w=0.0))[0], Ack)
        tel = app.tick(0, 0).telemetry
        assert not tel.fault_flags & (FaultFlags.NONFINITE_STATE | FaultFlags.CONTROL_ENVELOPE)


def test_a_watchdog_reset_is_reported(native_binary) -> None:
    """WATCHDOG_RESET existed but was never raised; the native build boots as after one with
    --watchdog-reset (the STM32 reads RCC_CSR), and the bit stays until a motion command."""
    with app_for("native", native_binary, ("--watchdog-reset",)) as app:
        tel = app.tick(0, 0).telemetry
        assert tel.fault_flags & FaultFlags.WATCHDOG_RESET and tel.mode == Mode.IDLE
        assert isinstance(app.request(VelocityCmd(u=0.0, w=0.0))[0], Ack)
        assert not app.tick(0, 0).telemetry.fault_flags & FaultFlags.WATCHDOG_RESET
    with app_for("native", native_binary) as app:
        assert not app.tick(0, 0).telemetry.fault_flags & FaultFlags.WATCHDOG_RESET
