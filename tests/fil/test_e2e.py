"""Firmware in the loop, end to end: `host-tool track` on the emulated robot (native build, the
STM32 image under QEMU, the Python twin), the failsafe when the host dies, garbage on the link."""
from __future__ import annotations

import json

import numpy as np
import pytest

from wmrfil.cli import main
from host_kill import kill_host_mid_track
from wmrfil.fil.emulated_robot import EmulatedRobot
from wmrfil.link import Link
from wmrfil.protocol import FaultFlags, Mode, Telemetry
from wmrfil.track import TrackSession, plan_track

# The C firmware computes in float32, the twin in float64. For the first seconds the two agree to
# float32 rounding; then an encoder count that flips one tick earlier in one run than in the other
# (1 count = 0.24 mm of wheel travel, 0.8 mrad of heading) makes them drift apart slowly, and the
# high-gain tanh law amplifies the heading difference into the w command. Measured over the 30 s
# circle (native and QEMU alike, default robot): kinematic law: path gap max 0.54 mm, w command RMS
# difference 0.005 rad/s; proposed controller: path gap max 1.25 mm, w command RMS difference 0.004 rad/s.
PATH_TOLERANCE_M = 0.01
EARLY_STEPS, EARLY_COMMAND_TOLERANCE = 40, 1e-3
COMMAND_RMS_TOLERANCE = 0.03


def run_track(target: str, path: str = "circle", controller: str = "kinematic", duration: float | None = None,
              garbage: bytes = b"", build=None):  # type: ignore[no-untyped-def]
    plan = plan_track(path, controller, duration)
    with EmulatedRobot(target=target, build=build) as robot:
        with Link(robot.link_path) as link:
            lockstep = robot.lockstep
            assert lockstep is not None

            def step() -> None:
                if garbage:
                    link.write_raw(garbage)
                robot.step(1)

            result = TrackSession(link, robot.plant_params.a, step_robot=step,
                                  truth_h_at=lockstep.truth_h_at).run(plan)
    return result


@pytest.fixture(scope="module")
def twin_circle():
    return {c: run_track("python", controller=c) for c in ("kinematic", "proposed")}


def test_track_circle_json_on_the_native_emulated_robot(capsys):
    assert main(["track", "circle", "--json", "--quiet"]) == 0  # the proposed controller, by default
    row = json.loads(capsys.readouterr().out)[0]
    for key in ("controller", "trajectory", "iae", "ise", "mae", "control_effort", "final_error_m"):
        assert key in row
    assert row["steps"] == 300 and row["target"] == "emulated-native"
    assert row["final_error_m"] < 0.2 and row["link"]["crc_errors"] == 0


@pytest.mark.parametrize("controller", ["kinematic", "proposed"])
@pytest.mark.parametrize("target", ["native", "qemu"])
def test_firmware_and_python_reference_are_one_controller(target, controller, twin_circle):
    fw, twin = run_track(target, controller=controller), twin_circle[controller]
    assert len(fw.telemetry) == len(twin.telemetry) == 300
    gap = np.hypot(*(fw.truth_h - twin.truth_h).T)
    assert gap.max() < PATH_TOLERANCE_M, f"{target} vs twin: max {gap.max():.2e} m"
    diff = np.abs(fw.commands() - twin.commands())
    assert diff[:EARLY_STEPS].max() < EARLY_COMMAND_TOLERANCE, f"{target} vs twin, first 4 s: {diff[:EARLY_STEPS].max():.2e}"
    rms = np.sqrt((diff**2).mean(axis=0))
    print(f"[{target} vs twin, {controller}] path gap max {gap.max():.2e} m, command RMS {rms}")
    assert rms.max() < COMMAND_RMS_TOLERANCE, f"{target} vs twin: command RMS difference {rms}"
    # and the circle is tracked: the error at the end is that of the kinematic law on this plant
    assert np.hypot(*(fw.reference()[-1] - fw.truth_h[-1])) < 0.2


def test_the_improved_controller_build_and_its_twin_are_one_controller():
    """`proposed` as `host-tool track` runs it (the firmware built for table2: its network, the
    improved options, lx from its limits) against the Python twin given the same build."""
    from wmrfil.fil.controller_build import firmware_build
    from wmrfil.robots import load_robot
    build = firmware_build("proposed", load_robot("table2"))
    fw, twin = (run_track(t, controller="proposed", build=build) for t in ("native", "python"))
    gap = np.hypot(*(fw.truth_h - twin.truth_h).T)
    diff = np.abs(fw.commands() - twin.commands())
    rms = np.sqrt((diff**2).mean(axis=0))
    print(f"[native vs twin, improved build] path gap max {gap.max():.2e} m, command RMS {rms}")
    assert gap.max() < PATH_TOLERANCE_M and diff[:EARLY_STEPS].max() < EARLY_COMMAND_TOLERANCE
    assert rms.max() < COMMAND_RMS_TOLERANCE
    # it is the improved controller: 6 mm at the end where the committed firmware leaves 16 mm
    assert np.hypot(*(fw.reference()[-1] - fw.truth_h[-1])) < 0.01


@pytest.mark.parametrize("target", ["native", "python"])
def test_truth_and_telemetry_align_by_time_stamp(target):
    """Slip-free: the firmware's odometry and the emulator's truth, taken at the same time stamp,
    agree to encoder quantisation (1 count = 0.24 mm of wheel travel). Read one control period
    apart (the bug this replaced: truth read after the plant had advanced) they differ by the path
    covered in 0.1 s, about 0.1 m on the circle."""
    result = run_track(target, duration=8)  # odometry drifts by counts: 0.8 mm at 8 s, 1.15 mm at 12 s
    odometry_h, truth_h = result.estimated_h(), result.truth_h
    aligned = np.hypot(*(odometry_h - truth_h).T).max()
    shifted = np.hypot(*(odometry_h[:-1] - truth_h[1:]).T)[10:].min()
    print(f"[{target}] odometry vs truth: same stamp max {aligned * 1e3:.2f} mm, one period apart min {shifted:.3f} m")
    assert aligned < 1e-3
    assert shifted > 0.01
    t = result.t
    assert np.allclose(np.diff(t), 0.1)  # one telemetry per control period, stamped in firmware time


def test_garbage_on_the_link_does_not_disturb_tracking():
    clean = run_track("native", duration=10)
    noisy = run_track("native", duration=10, garbage=bytes(np.random.default_rng(1).integers(1, 256, 37, dtype=np.uint8))
                      + b"\x00\xff\x00")
    assert len(noisy.telemetry) == len(clean.telemetry) == 100
    assert np.abs(noisy.truth_h - clean.truth_h).max() < 1e-9
    assert noisy.link_stats["crc_errors"] == 0  # what the host received was clean


def test_killing_the_host_mid_track_stops_the_wheels_within_the_timeout(tmp_path):
    """host-tool track runs as its own process against an emulated robot paced at 2x real time;
    SIGKILL it mid-track; the firmware must stop the wheels within cmd_timeout (0.5 s firmware time)."""
    speed = 2.0
    with EmulatedRobot(target="native") as robot:
        t_kill = kill_host_mid_track(robot, speed, [], start_timeout_s=30)
        truth = list(robot.lockstep.truth)
    moving_after = [s.t for s in truth if s.t > t_kill and (s.duty_left != 0 or s.duty_right != 0)]
    stopped_at = max(moving_after, default=t_kill)
    # the host's last frame came at most one heartbeat period (0.1 s real = 0.2 s firmware) before the kill
    assert stopped_at - t_kill <= 0.5 + 0.1 + 0.05, f"wheels ran {stopped_at - t_kill:.2f} s after the kill"
    assert truth[-1].t > t_kill + 1.5 and truth[-1].duty_left == truth[-1].duty_right == 0.0


def test_estop_stops_the_wheels_at_once():
    from wmrfil.protocol import Estop, EstopAction, HostHeartbeat
    plan = plan_track("circle", "kinematic", 30)
    with EmulatedRobot(target="native") as robot, Link(robot.link_path) as link:
        link.handshake()
        link.request(plan.start, (), "TRACK_START")
        for _ in range(30):
            link.send(HostHeartbeat(uptime_ms=0, mode=int(Mode.TRACK)))
            robot.step(1)
        assert robot.lockstep is not None and abs(robot.lockstep.truth[-1].duty_left) > 0.05
        link.request(Estop(action=int(EstopAction.ENGAGE)), (), "ESTOP")
        robot.step(1)
        assert robot.lockstep.truth[-1].duty_left == robot.lockstep.truth[-1].duty_right == 0.0
        tel = [m for m in link.messages(0.3) if isinstance(m, Telemetry)]
        assert tel[-1].mode == Mode.ESTOP and tel[-1].fault_flags & FaultFlags.ESTOP_ACTIVE
