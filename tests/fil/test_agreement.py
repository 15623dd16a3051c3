"""The simulator predicts the emulated robot: `host-tool sim --plant emulated` against `host-tool
track` on the native build, the four paper paths, the default robot, both Python reference
controllers the firmware runs. README table "Does sim predict track?"."""
from __future__ import annotations

import pytest

from wmrfil.agreement import measure

IAE_GAP = 0.05  # relative
FINAL_GAP_M = 0.005


@pytest.mark.parametrize("controller", ["proposed", "kinematic"])
@pytest.mark.parametrize("path", ["circle", "lemniscate", "line", "step"])
def test_sim_predicts_track_on_the_emulated_robot(path, controller):
    a = measure(path, controller)
    print(a.row())
    assert a.iae_gap < IAE_GAP and a.final_gap_m < FINAL_GAP_M


def test_improved_controller_in_the_firmware_of_a_second_robot():
    """`proposed` on the emulated `mini` robot is the firmware built with mini's own network and the
    improved options (fil/controller_build.py), and the simulator's improved controller predicts it."""
    from wmrfil.controllers.proposed import robot_model_path
    from wmrfil.fil.controller_build import firmware_build
    from wmrfil.robots import load_robot
    robot = load_robot("mini")
    build = firmware_build("proposed", robot)
    assert build.header_dir is not None and build.model == robot_model_path("mini") != robot_model_path("custom")
    import hashlib
    sha = hashlib.sha256(build.model.read_bytes()).hexdigest()
    assert f"sha256 {sha}" in (build.header_dir / "gain_mlp.h").read_text()
    options = (build.header_dir / "proposed_options.h").read_text()
    assert "WMR_PROPOSED_DEFAULT_LAW_HEDGE 1" in options and "WMR_PROPOSED_DEFAULT_DEAD_ZONE_M 0.0199999996f" in options
    assert abs(build.params["lx"] - 3 * min(robot.limits.u_max, robot.a * robot.limits.w_max)) < 1e-12
    a = measure("circle", "proposed", "mini")
    print(a.row())
    assert a.iae_gap < IAE_GAP and a.final_gap_m < FINAL_GAP_M
