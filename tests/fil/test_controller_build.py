"""What each host controller name runs on a robot's firmware (fil/controller_build.py): the improved
controller's build carries the robot's MRAC tuning (models/R/mrac.json), the kinematic law the
robot's baseline tuning (models/R/baselines.json), as the simulator's controllers of the same name."""
from __future__ import annotations

import json
import re

import pytest

from wmrfil.controllers import baseline_tuning, improved_tuning, make_controller
from wmrfil.controllers.proposed import robot_model_dir
from wmrfil.fil.controller_build import firmware_build
from wmrfil.model import robot_by_name
from wmrfil.robots import load_robot


@pytest.mark.parametrize("robot", ["pioneer3dx", "cart"])
def test_the_improved_build_carries_the_robots_mrac_tuning(robot):
    tuned = json.loads((robot_model_dir(robot) / "mrac.json").read_text())
    build = firmware_build("proposed", load_robot(robot))
    assert build.params["mrac_gamma"] == tuned["gamma"] and build.mrac is not None
    header = (build.header_dir / "mrac_constants.h").read_text()
    k = tuned["k_lqr"]
    k_lqr = re.search(r"#define WMR_MRAC_DEFAULT_K_LQR \{\{([-0-9.e]+)f, 0.0f\}, \{0.0f, ([-0-9.e]+)f\}\}", header)
    assert k_lqr and float(k_lqr.group(1)) == pytest.approx(k, rel=1e-7) == float(k_lqr.group(2))
    p_lyap = re.search(r"#define WMR_MRAC_DEFAULT_P \{\{([-0-9.e]+)f", header)
    assert p_lyap and float(p_lyap.group(1)) == pytest.approx(1 / (2 * k), rel=1e-6)  # lyap(-K I, I) = I / (2 K)
    assert "#define WMR_MRAC_DEFAULT_EXACT_FEEDFORWARD 1" in header
    options = (build.header_dir / "proposed_options.h").read_text()
    dz = re.search(r"WMR_PROPOSED_DEFAULT_DEAD_ZONE_M ([-0-9.e]+)f", options)
    assert dz and float(dz.group(1)) == pytest.approx(tuned["dead_zone_m"], rel=1e-7)
    # the simulator's `proposed` for the robot is the same design
    sim = make_controller("proposed", robot_by_name(robot))
    mrac, dead_zone = improved_tuning(robot)
    assert sim.design.k_lqr[0, 0] == pytest.approx(k) and sim.options.dead_zone_m == dead_zone == tuned["dead_zone_m"]
    assert build.mrac == mrac


def test_the_kinematic_law_runs_the_robots_baseline_tuning():
    for robot, expected in (("pioneer3dx", (0.264, 2.412)), ("table2", (4.0, 5.0))):
        build = firmware_build("kinematic", load_robot(robot))
        gains = baseline_tuning(robot)[0]
        assert (build.params["kx"], build.params["ky"]) == (gains.kx, gains.ky) == expected
        assert build.params["lx"] == build.params["ly"] == 0.1 and build.header_dir is None
