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
