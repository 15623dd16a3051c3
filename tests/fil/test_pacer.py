"""The paced emulated robot's clock: on time it waits out each tick; after a stall of the host
machine it slips instead of running the missed firmware time in a burst (which tripped the
firmware's link-loss timeout: the host cannot answer inside a burst)."""
from __future__ import annotations

import pytest

from wmrfil.fil.emulated_robot import PACE_MAX_LAG_FIRMWARE_S, Pacer


def test_on_time_ticks_wait_out_their_period() -> None:
    pacer = Pacer(period=0.01, speed=2.0)
    assert pacer.after_tick(100.0) == pytest.approx(0.0)
    assert pacer.after_tick(100.001) == pytest.approx(0.005 - 0.001)
    assert pacer.after_tick(100.010) == pytest.approx(0.0)  # 1.5 ticks of wall time behind: run at once
    assert pacer.slipped_s == 0.0


def test_a_stall_slips_the_clock_instead_of_bursting() -> None:
    pacer = Pacer(period=0.01, speed=1.0)
    pacer.after_tick(0.0)
    pacer.after_tick(2.0)  # a 2 s stall of the host machine
    assert pacer.slipped_s == pytest.approx(2.0 - 0.01 - PACE_MAX_LAG_FIRMWARE_S)
    # the ticks that follow run back to back only until the lag (one control period) is made up
    burst = 0
    now = 2.0
    while pacer.after_tick(now) == 0.0:
        burst += 1
        now += 1e-6
    assert burst == round(PACE_MAX_LAG_FIRMWARE_S / 0.01)
