"""Firmware-in-the-loop speed-up over real time: the step path tracked with the PROPOSED
controller by `host-tool track`'s machinery (an emulated robot + TrackSession in lockstep), on the
native build and on the STM32 image under QEMU; simulated seconds / wall seconds."""
from __future__ import annotations

import time
from dataclasses import dataclass

from ..connect import CONTROL_PERIOD, open_robot
from ..fil.emulated_robot import build_firmware
from ..track import TrackSession, plan_track
from .firmware_cost import BenchError


@dataclass(frozen=True)
class FilSpeed:
    target: str
    simulated_s: float
    wall_s: float
    steps: int

    @property
    def speedup(self) -> float:
        return self.simulated_s / self.wall_s


def measure_fil(target: str, duration: float) -> FilSpeed:
    build_firmware("native" if target == "native" else "qemu")  # built before the clock starts
    with open_robot(target) as robot, robot.open_link() as link:
        session = TrackSession(link, step_robot=robot.step, truth_h=robot.truth_h)
        plan = plan_track("step", "proposed", duration)
        start = time.perf_counter()
        result = session.run(plan)
        wall = time.perf_counter() - start
    steps = len(result.telemetry)
    if steps < round(duration / CONTROL_PERIOD) - 1:
        raise BenchError(f"the {target} lockstep run stopped after {steps} control steps of {duration:g} s")
    return FilSpeed(target, steps * CONTROL_PERIOD, wall, steps)
