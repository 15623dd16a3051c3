"""The control rate option (issue 14, "100 Hz"): a firmware built with the fast CONTROL_RATE_HZ reports
its 10 ms period in BUILD_INFO, the host runs at what the firmware reports, and the end-to-end FIL
cases hold at 100 Hz: the native build and the STM32 image under QEMU against the Python twin (an
independent implementation), odometry against the emulator's truth at each stamp, the link
timeout when the host dies, and the safety ranges (wheel PD, MRAC gamma) at 10 ms.

A representative subset of tests/fil/test_e2e.py at 100 Hz (CI time): the proposed controller on
the circle; the 10 Hz suite covers the kinematic law, garbage and ESTOP at the default rate."""
from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from wmrfil.control_clock import ControlClock
from host_kill import kill_host_mid_track
from wmrfil.fil.emulated_robot import EmulatedRobot, EmulatorError, pd_rate_for
from wmrfil.link import Link, LinkError
from wmrfil.protocol import BuildInfo, BuildInfoRequest, PARAMS_BY_NAME
from wmrfil.protocol.messages import CONTROL_PERIODS_MS, CONTROL_RATES_HZ
from wmrfil.robots import builtin_names, load_robot
from wmrfil.track import TrackSession, plan_track

FAST = ControlClock.of_rate(max(CONTROL_RATES_HZ))  # 100 Hz
# the bounds of the 10 Hz suite (tests/fil/test_e2e.py): float32 C against the float64 twin. The early
# window, where the two agree to float32 rounding, is shorter in time: at 100 Hz the first encoder
# count that flips one tick earlier in one run comes at 1.9 s on the 30 s circle (measured: commands
# within 2e-6 for the first 1 s, then a count's 1/Tb in the measured wheel speed moves the w command
# by up to 9e-3 rad/s at 3 s); the path gap stays at 0.13 mm and the command RMS at 1.8e-3 rad/s.
PATH_TOLERANCE_M = 0.01
EARLY_S, EARLY_COMMAND_TOLERANCE = 1.5, 1e-3
COMMAND_RMS_TOLERANCE = 0.03


def run_track(target: str, clock: ControlClock, controller: str = "proposed", duration: float | None = None):  # type: ignore[no-untyped-def]
    plan = plan_track("circle", controller, duration)
    with EmulatedRobot(target=target, clock=clock) as robot, Link(robot.link_path) as link:
        assert robot.lockstep is not None
        return TrackSession.for_emulated(link, robot).run(plan)


def test_the_definition_allows_both_rates_and_the_default_is_first() -> None:
    assert CONTROL_PERIODS_MS[0] == 100 and set(CONTROL_PERIODS_MS) == {100, 10}
    assert ControlClock.default().rate_hz == 10 and FAST.period_ms == 10
    with pytest.raises(ValueError, match="not one of the protocol's"):
        ControlClock.of_rate(50)


@pytest.mark.parametrize("target", ["native", "python"])
@pytest.mark.parametrize("rate", CONTROL_RATES_HZ)
def test_build_info_reports_the_period_the_firmware_was_built_with(target: str, rate: int) -> None:
    clock = ControlClock.of_rate(rate)
    with EmulatedRobot(target=target, clock=clock) as robot, Link(robot.link_path) as link:
        info = link.ask(BuildInfoRequest(), BuildInfo, "BUILD_INFO_REQUEST")
        assert info.control_period_ms == 1000 // rate
        assert robot.ticks_per_control * clock.rate_hz == robot.pd_rate_hz


def test_a_host_expecting_another_rate_gets_one_line() -> None:
    """TrackSession(expect_clock=...) refuses a firmware reporting another period (a --port robot
    with --control-rate); without it the session follows what the firmware reports."""
    with EmulatedRobot(target="native") as robot, Link(robot.link_path) as link:
        session = TrackSession(link, robot.plant_params.a, step_robot=lambda: robot.step(1), expect_clock=FAST)
        with pytest.raises(LinkError) as err:
            session.run(plan_track("circle", "kinematic", 1.0))
        text = str(err.value)
        assert "\n" not in text and "10 Hz (100 ms)" in text and "100 Hz (10 ms)" in text, text


@pytest.fixture(scope="module")
def twin_fast():  # type: ignore[no-untyped-def]
    return run_track("python", FAST)


@pytest.mark.parametrize("target", ["native", "qemu"])
def test_firmware_and_twin_are_one_controller_at_100_hz(target: str, twin_fast) -> None:  # type: ignore[no-untyped-def]
    fw, twin = run_track(target, FAST), twin_fast
    steps = int(round(plan_track("circle").duration * FAST.rate_hz))
    assert len(fw.telemetry) == len(twin.telemetry) == steps  # 3,000 steps of the 30 s circle
    assert np.allclose(np.diff(fw.t), FAST.period_s, atol=1e-9)  # one telemetry per 10 ms of firmware time
    gap = np.hypot(*(fw.truth_h - twin.truth_h).T)
    diff = np.abs(fw.commands() - twin.commands())
    early = int(EARLY_S * FAST.rate_hz)
    rms = np.sqrt((diff ** 2).mean(axis=0))
    print(f"[{target} vs twin, 100 Hz] path gap max {gap.max():.2e} m, first {EARLY_S:g} s command "
          f"max {diff[:early].max():.2e}, command RMS {rms}")
    assert gap.max() < PATH_TOLERANCE_M
    assert diff[:early].max() < EARLY_COMMAND_TOLERANCE
    assert rms.max() < COMMAND_RMS_TOLERANCE
    assert np.hypot(*(fw.reference()[-1] - fw.truth_h[-1])) < 0.05  # the circle is tracked


def test_truth_and_telemetry_align_by_time_stamp_at_100_hz() -> None:
    """As at 10 Hz (test_e2e): odometry and truth at the same stamp agree to encoder quantisation;
    one 10 ms period apart they differ by the 1 cm the robot covers in it, so a one-tick shift fails."""
    result = run_track("native", FAST, controller="kinematic", duration=8)
    odometry_h, truth_h = result.estimated_h(), result.truth_h
    aligned = np.hypot(*(odometry_h - truth_h).T).max()
    shifted = np.hypot(*(odometry_h[:-1] - truth_h[1:]).T)[100:].min()
    print(f"[100 Hz] odometry vs truth: same stamp max {aligned * 1e3:.2f} mm, one period apart min "
          f"{shifted * 1e3:.1f} mm")
    assert aligned < 1e-3
    assert shifted > 4e-3


def test_killing_the_host_at_100_hz_stops_the_wheels_within_the_timeout() -> None:
    """A real-time host (--port) on a 100 Hz firmware paced at 2x real time: it heartbeats every
    10th telemetry (0.1 s of firmware time); SIGKILL it; the wheels stop within cmd_timeout_ms
    (0.5 s of firmware time) of its last frame."""
    speed = 2.0
    timeout_s = PARAMS_BY_NAME["cmd_timeout_ms"].default / 1000
    with EmulatedRobot(target="native", clock=FAST) as robot:
        t_kill = kill_host_mid_track(robot, speed, ["--control-rate", str(FAST.rate_hz)], start_timeout_s=60)
        truth = list(robot.lockstep.truth)
    moving_after = [s.t for s in truth if s.t > t_kill and (s.duty_left != 0 or s.duty_right != 0)]
    stopped_at = max(moving_after, default=t_kill)
    # the host's last frame came at most one heartbeat interval (0.1 s of firmware time) before the kill
    assert stopped_at - t_kill <= timeout_s + 0.1 + 0.05, f"wheels ran {stopped_at - t_kill:.2f} s after the kill"
    assert truth[-1].t > t_kill + 1.5 and truth[-1].duty_left == truth[-1].duty_right == 0.0


def test_the_wheel_pd_range_is_stable_at_the_100_hz_wheel_loop() -> None:
    """A 100 Hz control step needs a 100 Hz wheel loop (the emulator raises the robot's to it). The
    firmware's PD range (pd_kp, pd_kd: a safety claim) keeps the sampled loop stable at 10 ms on every
    emulatable robot (robots/wheel_loop.py, the spectral radius over a grid of the range); the
    robots' own gains too, so pd_rate_for raises their rate."""
    from wmrfil.robots.wheel_loop import dc_gain, mode_time_constants, sampled_radius
    kp_max, kd_max = PARAMS_BY_NAME["pd_kp"].max, PARAMS_BY_NAME["pd_kd"].max
    checked = 0
    for name in builtin_names():
        robot = load_robot(name)
        if not robot.emulatable or robot.physical is None:
            continue
        gain, taus = dc_gain(robot.physical), mode_time_constants(robot.physical).values()
        worst = max(sampled_radius(tau, gain, kp, kd, FAST.period_s)
                    for kp in np.linspace(0, kp_max, 15) for kd in np.linspace(0, kd_max, 11) for tau in taus)
        print(f"[{name}] wheel loop at {FAST.rate_hz} Hz over pd_kp <= {kp_max:g}, pd_kd <= {kd_max:g}: "
              f"spectral radius <= {worst:.3f}")
        assert worst < 1.0, name
        assert pd_rate_for(robot, FAST) == FAST.rate_hz
        checked += 1
    assert checked >= 3


def test_a_wheel_loop_slower_than_the_control_rate_is_refused() -> None:
    with pytest.raises(EmulatorError, match="not a multiple of the 100 Hz control rate"):
        EmulatedRobot(target="python", clock=FAST, pd_rate_hz=10)
    # and a robot whose loop is unstable sampled at 10 ms is not run there
    robot = load_robot("table2")
    assert robot.wheel_loop is not None
    loud = dataclasses.replace(robot, wheel_loop=dataclasses.replace(robot.wheel_loop, kp=0.0, kd=0.01))
    with pytest.raises(EmulatorError, match="unstable"):
        pd_rate_for(loud, FAST)


def test_the_mrac_gamma_range_holds_at_100_hz() -> None:
    """mrac_gamma's range (at most 10: a safety claim, docs/controller.md) must not destabilise the
    controller at the 10 ms period: the twin at 100 Hz with gamma at its maximum tracks the circle
    without leaving TRACK, within 2x the error of the default gamma (tools/mrac_envelope.py)."""
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[2] / "tools"))
    import mrac_envelope
    robot = load_robot("table2")
    top = PARAMS_BY_NAME["mrac_gamma"].max
    default = mrac_envelope.run(robot, "circle", "mrac_gamma", PARAMS_BY_NAME["mrac_gamma"].default, 30.0, FAST)
    edge = mrac_envelope.run(robot, "circle", "mrac_gamma", top, 30.0, FAST)
    print(f"[100 Hz] gamma default: {default}; gamma {top:g}: {edge}")
    assert np.isnan(edge["aborted_at"]) and np.isnan(default["aborted_at"])
    assert edge["last_10s"] < max(2 * default["last_10s"], 0.02)


def test_track_on_a_port_with_another_rate_exits_2_with_one_line() -> None:
    """`host-tool track --port P --control-rate 100` against a robot whose firmware reports 10 Hz."""
    with EmulatedRobot(target="native") as robot:
        robot.run_paced(1.0)
        proc = subprocess.run([sys.executable, "-m", "wmrfil", "track", "circle", "--port", robot.link_path,
                               "--controller", "kinematic", "--quiet", "--duration", "1",
                               "--control-rate", str(FAST.rate_hz)], capture_output=True, text=True, timeout=120)
    lines = [line for line in proc.stderr.splitlines() if "link is unsigned" not in line]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "runs its control loop at 10 Hz (100 ms) (BUILD_INFO), not the 100 Hz" in lines[0], lines
