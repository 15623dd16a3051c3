"""robots/wheel_loop.py: the sampled wheel loop's stability on a robot's own motors, held against
the emulator, and the robots the firmware must not run refused with one line (issue 11)."""
from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from wmrfil.cli import main
from wmrfil.disturbances import Disturbance
from wmrfil.emulated_plant import EmulatedPlant
from wmrfil.robots import Robot, RobotFileError, builtin_names, load_robot
from wmrfil.robots.wheel_loop import loop_radii, mode_time_constants


def table2_with(tmp_path: Path, kp: float, kd: float = 0.0, rate: int = 10):  # type: ignore[no-untyped-def]
    edits = {"kp = ": f"kp = {kp}", "kd = ": f"kd = {kd}", "rate_hz = ": f"rate_hz = {rate}"}
    text = resources.files("wmrfil.robots").joinpath("table2.toml").read_text()
    lines = [next((new for key, new in edits.items() if ln.startswith(key)), ln) for ln in text.splitlines()]
    path = tmp_path / f"table2-kp{kp}-kd{kd}-{rate}hz.toml"
    path.write_text("\n".join(lines) + "\n")
    return load_robot(str(path))


def test_without_feedback_the_radius_is_the_slower_modes_open_loop_pole():
    robot = load_robot("table2")
    taus = mode_time_constants(robot.physical)
    assert taus["translation"] == pytest.approx(0.25, rel=0.01)  # alpha1 / alpha4 of docs/model.md
    assert taus["rotation"] == pytest.approx(0.0737, rel=0.01)
    radii = loop_radii(robot.physical, robot.wheel_loop)  # kp = kd = 0: the poles exp(-Ts / tau)
    for mode, tau in taus.items():
        assert radii[mode] == pytest.approx(math.exp(-0.1 / tau), rel=1e-9)


def w_swing_after_a_step(robot) -> float:  # type: ignore[no-untyped-def]
    """Peak-to-peak w [rad/s] of the emulated robot over 4-6 s after a step of w_cmd to 0.5 at 1 s."""
    plant = EmulatedPlant(robot, Disturbance(), 1, 0.1)
    state, w = plant.true_state(), []
    for k in range(60):
        plant.sensed(state)
        state = plant.advance(state, np.array([[0.3, 0.0 if k < 10 else 0.5]]), 0.1 * k, 0.1)
        w.append(state[0, 4])
    return float(np.ptp(w[-20:]))


def test_the_predicted_stability_is_the_emulators(tmp_path, monkeypatch):
    # kp 0.05 at 10 Hz: radius 0.74, the rotation settles; kp 0.1 (protocol/wmr.toml accepted up to 0.1
    # before this check; now 0.07): radius 1.05 in rotation, and the emulated robot swings by rad/s
    stable, unstable = table2_with(tmp_path, 0.05), table2_with(tmp_path, 0.1)
    assert max(loop_radii(stable.physical, stable.wheel_loop).values()) < 0.8
    assert loop_radii(unstable.physical, unstable.wheel_loop)["rotation"] > 1.0
    assert w_swing_after_a_step(stable) < 0.1
    with pytest.raises(RobotFileError, match=r"unstable \(spectral radius 1.05 in rotation\)"):
        unstable.motor_robot()
    monkeypatch.setattr(Robot, "check_firmware_safe", lambda self: None)  # run it anyway, to see
    assert w_swing_after_a_step(unstable) > 1.0


def test_every_builtin_physical_robot_is_safe_and_table2_kpt50_is_refused_with_one_line(capsys):
    for name in builtin_names():
        robot = load_robot(name)
        if robot.emulatable and name != "table2-kpt50":
            assert robot.firmware_problems() == [], name
    for argv in (["sim", "circle", "--robot", "table2-kpt50", "--plant", "emulated"],
                 ["track", "circle", "--robot", "table2-kpt50", "--quiet"],
                 ["export", "--robot", "table2-kpt50", "--out", "/nonexistent/never-written.h"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert "pd_kp = 0.208333 is outside" in err[-1] and "unstable (spectral radius 1.29 in translation, 4.44 in " \
            "rotation)" in err[-1] and "can be simulated" in err[-1], argv
    assert main(["sim", "circle", "--robot", "table2-kpt50", "--duration", "1"]) == 0  # eq. 12: its [dynamics]
