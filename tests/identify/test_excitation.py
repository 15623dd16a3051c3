"""identify run's excitation (issue 11, Deliver 5): within the robot's limits, in a bounded area, and
ESTOP at the end, on Ctrl-C and on leaving the area; the truth is the emulator's plant and duties."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wmrfil.connect import open_robot
from wmrfil.identify.excitation import Excitation, run_excitation
from wmrfil.robots import load_robot

ROBOT = load_robot("table2")


def excite(excitation: Excitation, interrupt_at: float | None = None):  # type: ignore[no-untyped-def]
    """Run the excitation on the emulated default robot; then one more second with nothing sent.
    Returns the log and the duties the firmware answered over that last second."""
    def progress(fraction: float) -> None:
        if interrupt_at is not None and fraction >= interrupt_at:
            raise KeyboardInterrupt
    with open_robot("native", robot_file=ROBOT, link_kind="socket") as robot, robot.open_link() as link:
        log = run_excitation(link, excitation, ROBOT.limits, robot.base_period, ROBOT.name, tick=robot.step,
                             duty_at=robot.duty_at, progress=progress)
        lockstep = robot.robot.lockstep
        start = len(lockstep.truth)
        for _ in range(10):
            robot.step()
        after = [(s.duty_left, s.duty_right) for s in lockstep.truth[start:]]
    return log, np.array(after)


def test_the_commands_stay_inside_the_limits_and_the_robot_inside_its_area():
    log, after = excite(Excitation(duration=40.0, seed=3, radius=2.0))
    assert log.stopped == "" and len(log.telemetry) >= 395
    u = np.array([m.u_cmd for m in log.telemetry])
    w = np.array([m.w_cmd for m in log.telemetry])
    assert np.abs(u).max() <= 0.6 * ROBOT.limits.u_max + 1e-6 and np.abs(w).max() <= 0.8 * ROBOT.limits.w_max + 1e-6
    assert np.abs(u).max() > 0.3 * ROBOT.limits.u_max  # it does excite
    reach = max(math.hypot(m.x_c, m.y_c) for m in log.telemetry)
    assert reach < 2.0
    assert np.all(after == 0.0)  # ESTOP at the end: the wheels get no duty afterwards


def test_ctrl_c_stops_the_run_with_estop():
    log, after = excite(Excitation(duration=40.0, seed=3), interrupt_at=0.25)
    assert log.stopped == "interrupted (Ctrl-C)"
    assert 90 <= len(log.telemetry) <= 110  # a quarter of the 400 periods, then nothing more
    assert np.all(after == 0.0)


@pytest.mark.parametrize("radius", [0.3])
def test_leaving_the_area_stops_the_run_with_estop(radius):
    log, after = excite(Excitation(duration=40.0, seed=3, radius=radius))
    assert log.stopped.startswith(f"left the {radius:g} m area")
    assert math.hypot(log.telemetry[-1].x_c, log.telemetry[-1].y_c) > radius
    assert np.all(after == 0.0)
