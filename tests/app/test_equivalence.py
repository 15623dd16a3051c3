"""The C application (native build, ASan/UBSan) and its Python twin are one firmware.

1. Scripted session: both get the same link frames and the same HIL_SENSOR stream (the encoder
   counts of one MotorLevelPlant in lockstep, driven by the C duties). Replies must be equal;
   duties and TELEMETRY agree to float32 rounding. Tolerances (measured figures in the test
   output): the first 5 s within 1e-5 (duties, absolute; telemetry, relative above 1), except the
   commands (u, w), which the kinematic law makes up to kx / a = 20 times more sensitive to the
   float32 rounding of the pose than the pose itself: 1e-4. Over the whole 31 s the float32
   odometry of the C drifts from the float64 twin by a few 1e-6 m: poses within 5e-5, duties
   within 2e-4, commands within 5e-4.
2. Closed loop: each firmware with its own plant on the 30 s circle; the true paths of h agree
   within 5 mm (the first encoder count that rounds differently makes the plants part slightly).
"""
from __future__ import annotations

import math
from dataclasses import replace

import pytest

from wmrfil.protocol import (PARAMS, Ack, Controller, ErrorCode, FaultFlags, Heartbeat, Mode, Nack, ParamGet, ParamSet, ParamValue,
                             PathKind, RefPoses, RefSample, Telemetry, TrackStart, Version, VersionRequest)
from wmrfil.protocol.messages import CONTROL_PERIOD_S

from .harness import AppUnderTest, configure_robot, start_plant
from .scenario import CIRCLE_30S, TELEMETRY_FLOATS, host_heartbeat, run_closed_loop

STEP_OVERRUN = int(FaultFlags.STEP_OVERRUN)  # wall-clock dependent, not part of the contract
EARLY_TICKS = 50  # the first 5 s


def script(controller: Controller = Controller.KINEMATIC) -> list:
    return [
        VersionRequest(),
        ParamSet(id=8, value=1.5),            # u_max: good
        ParamSet(id=18, value=400.0),         # cmd_timeout_ms: good
        ParamSet(id=0, value=9.0),            # kx above 5: BAD_RANGE
        ParamSet(id=7, value=1320.5),         # counts_per_rev not integral: BAD_RANGE
        ParamSet(id=2, value=float("nan")),   # lx NaN: BAD_RANGE
        ParamSet(id=77, value=1.0),           # UNKNOWN_PARAM
        ParamGet(id=7),
        ParamGet(id=200),                     # UNKNOWN_PARAM
        TrackStart(path=PathKind.CIRCLE, controller=Controller.PROPOSED, scale=1.0, rate=1.0),  # ACK
        TrackStart(path=PathKind.CIRCLE, controller=Controller.KINEMATIC, scale=200.0),  # BAD_RANGE, field 2
        replace(CIRCLE_30S, controller=int(controller)),
    ]


def replies_of(app: AppUnderTest, controller: Controller) -> list:
    out = []
    for msg in script(controller):
        out += app.request(msg)
    out += app.request(ParamGet(id=255), replies=len(PARAMS))
    return out


def lockstep_pair(c: AppUnderTest, py: AppUnderTest, plant, ticks: int,  # type: ignore[no-untyped-def]
                  ticks_per_host_heartbeat: int, period: float):
    """Run the C and the Python firmware side by side on one plant, which the C's duties move; yields
    (tick, C reply, Python reply). Each gets a host heartbeat every `ticks_per_host_heartbeat` ticks."""
    for k in range(ticks):
        if k % ticks_per_host_heartbeat == 0:
            c.send(host_heartbeat())
            py.send(host_heartbeat())
        counts = plant.encoder_counts()
        rc, rp = c.tick(*counts), py.tick(*counts)
        plant.advance(rc.duties[0], rc.duties[1], period)
        yield k, rc, rp


def normalise(msg):  # the build id is the only reply allowed to differ
    return Version(msg.protocol_version, msg.definition_hash, "") if isinstance(msg, Version) else msg


@pytest.mark.parametrize("controller", [Controller.KINEMATIC, Controller.PROPOSED], ids=lambda c: c.name.lower())
def test_scripted_session_agrees(native_binary, capsys, controller) -> None:
    with AppUnderTest("native", binary=native_binary) as c, AppUnderTest("python") as py:
        c_replies, py_replies = replies_of(c, controller), replies_of(py, controller)
        assert [normalise(m) for m in c_replies] == [normalise(m) for m in py_replies]
        codes = [(m.acked_msg_id, ErrorCode(m.error)) for m in c_replies if isinstance(m, Nack)]
        assert codes == [(0x21, ErrorCode.BAD_RANGE)] * 3 + [(0x21, ErrorCode.UNKNOWN_PARAM),
                                                            (0x20, ErrorCode.UNKNOWN_PARAM),
                                                            (0x12, ErrorCode.BAD_RANGE)]
        dump = [m for m in c_replies if isinstance(m, ParamValue)][-len(PARAMS):]
        assert [m.index for m in dump] == list(range(len(PARAMS))) and dump[8].value == 1.5

        plant = start_plant()
        duty_err: list[float] = []
        tel_err: dict[str, list[float]] = {f: [] for f in TELEMETRY_FLOATS}
        n_tel = 0
        for k, rc, rp in lockstep_pair(c, py, plant, 310, ticks_per_host_heartbeat=2, period=CONTROL_PERIOD_S):
            duty_err.append(max(abs(a - b) for a, b in zip(rc.duties, rp.duties)))
            tc, tp = rc.telemetry, rp.telemetry
            assert tc is not None and tp is not None, f"tick {k}: a TELEMETRY every control step"
            n_tel += 1
            assert (tc.time_ms, tc.mode, tc.fault_flags & ~STEP_OVERRUN) == (tp.time_ms, tp.mode,
                                                                             tp.fault_flags & ~STEP_OVERRUN), k
            for f in TELEMETRY_FLOATS:
                a, b = getattr(tc, f), getattr(tp, f)
                tel_err[f].append(abs(a - b) / max(1.0, abs(b)) if f != "psi" and f != "psi_ref"
                                  else abs(math.remainder(a - b, 2 * math.pi)))
            hb_c = [m for m in rc.messages if isinstance(m, Heartbeat)]
            hb_p = [m for m in rp.messages if isinstance(m, Heartbeat)]
            assert hb_c == hb_p and len(hb_c) == (1 if k % 2 == 0 else 0), k
            assert [m for m in rc.messages if not isinstance(m, (Telemetry, Heartbeat))] == []
        assert c.tick(*plant.encoder_counts()).telemetry.mode == Mode.IDLE, "the 30 s circle ended"
        early_duty, late_duty = max(duty_err[:EARLY_TICKS]), max(duty_err)
        early_tel = {f: max(v[:EARLY_TICKS]) for f, v in tel_err.items()}
        late_tel = {f: max(v) for f, v in tel_err.items()}
        with capsys.disabled():
            print(f"\n[app equivalence, {controller.name}] duties: first 5 s max |d| {early_duty:.2e}, 31 s {late_duty:.2e}")
            print("[app equivalence] telemetry first 5 s: " + ", ".join(f"{f} {e:.1e}" for f, e in early_tel.items()))
            print("[app equivalence] telemetry 31 s:      " + ", ".join(f"{f} {e:.1e}" for f, e in late_tel.items()))
        assert early_duty <= 1e-5
        commands = ("u_cmd", "w_cmd")
        assert all(e <= 1e-5 for f, e in early_tel.items() if f not in commands), early_tel
        assert all(early_tel[f] <= 1e-4 for f in commands), early_tel
        assert late_duty <= 2e-4
        assert all(late_tel[f] <= 5e-5 for f in ("x_c", "y_c", "psi", "x_ref", "y_ref", "wheel_l", "wheel_r")), late_tel
        assert late_tel["u_cmd"] <= 5e-4 and late_tel["w_cmd"] <= 5e-4, late_tel
        assert n_tel == 310
    assert c.returncode == 0


def test_closed_loop_circle_paths_match(native_binary, capsys) -> None:
    traces = {}
    for target in ("native", "python"):
        with AppUnderTest(target, binary=native_binary) as app:
            configure_robot(app)  # the firmware for the default robot the plant is
            assert isinstance(app.request(CIRCLE_30S)[0], Ack)
            traces[target], _ = run_closed_loop(app, 305)
        assert app.returncode == 0
    c, p = traces["native"], traces["python"]
    gap = [math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(c.h, p.h)]
    # tracking error of h against the reference, after the approach from the origin
    def track_err(trace) -> float:
        return max(math.hypot(t.x_ref - h[0], t.y_ref - h[1])
                   for t, h in zip(trace.telemetry[101:300], trace.h[100:299]))
    with capsys.disabled():
        print(f"\n[app closed loop] 30 s circle: max |h_C - h_py| {max(gap) * 1e3:.2f} mm; tracking error after 10 s: "
              f"C {track_err(c) * 1e3:.1f} mm, twin {track_err(p) * 1e3:.1f} mm")
    assert max(gap) <= 5e-3
    assert [t.mode for t in c.telemetry[1:300]] == [Mode.TRACK] * 299
    assert c.telemetry[301].mode == Mode.IDLE and p.telemetry[301].mode == Mode.IDLE
    assert c.duties[-1] == (0.0, 0.0)
    assert track_err(c) < 0.15 and abs(track_err(c) - track_err(p)) < 5e-3


def test_streamed_reference_agrees(native_binary) -> None:
    """REF_POSES streaming: interpolation, the underrun fault when the host stops, the same in both."""
    samples = [RefSample(t=0.25 * i, x_ref=0.2 * 0.25 * i, y_ref=0.0, x_ref_dot=0.2, y_ref_dot=0.0) for i in range(40)]
    traces = {}
    for target in ("native", "python"):
        with AppUnderTest(target, binary=native_binary) as app:
            for first in range(0, 22, 11):  # 22 samples: 5.25 s of path, then the host stops streaming
                batch = samples[first:first + 11]
                reply = app.request(RefPoses(first_index=first, count=len(batch), final=0, samples=batch))[0]
                assert isinstance(reply, Ack)
            nack = app.request(RefPoses(first_index=5, count=1, final=0, samples=samples[:1]))[0]
            assert isinstance(nack, Nack) and nack.error == ErrorCode.REF_SEQUENCE
            assert isinstance(app.request(TrackStart(path=PathKind.STREAMED, controller=Controller.KINEMATIC))[0], Ack)
            traces[target], _ = run_closed_loop(app, 70)
    c, p = traces["native"], traces["python"]
    assert max(abs(a - b) for x, y in zip(c.duties, p.duties) for a, b in zip(x, y)) <= 1e-4
    for trace in (c, p):
        tel = trace.telemetry
        assert tel[21].x_ref == pytest.approx(0.2 * 2.1, abs=1e-6)  # tau = 2.1 s, between samples 2.0 and 2.25 s
        underrun = [bool(t.fault_flags & FaultFlags.REF_UNDERRUN) for t in tel]
        assert not any(underrun[:53]) and all(underrun[53:]), "underrun once tau passes the last sample (5.25 s)"
        assert tel[60].x_ref == pytest.approx(samples[21].x_ref, abs=1e-6)  # holds the last sample


def test_pd_rate_100_agrees(native_binary_pd100) -> None:
    """PD_RATE_HZ 100: ten PD ticks per control step, control on ticks 0, 10, 20, ..."""
    with AppUnderTest("native", pd_rate_hz=100, binary=native_binary_pd100) as c, \
            AppUnderTest("python", pd_rate_hz=100) as py:
        for app in (c, py):
            configure_robot(app)
            app.request(CIRCLE_30S)
        plant = start_plant()
        worst = 0.0
        for k, rc, rp in lockstep_pair(c, py, plant, 500, ticks_per_host_heartbeat=20, period=0.01):
            assert (rc.telemetry is not None) == (k % 10 == 0) == (rp.telemetry is not None)
            worst = max(worst, *(abs(a - b) for a, b in zip(rc.duties, rp.duties)))
        assert worst <= 1e-4
        assert math.hypot(*plant.point_h()) > 0.5, "the robot moved onto the circle"
