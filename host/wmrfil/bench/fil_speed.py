"""Firmware-in-the-loop speed-up over real time: the step path tracked with the PROPOSED
controller by `host-tool track`'s machinery (EmulatedRobot + TrackSession in lockstep), on the
native build and on the STM32 image under QEMU; simulated seconds / wall seconds."""
from __future__ import annotations

import time
from dataclasses import dataclass

from ..fil.emulated_robot import EmulatedRobot, build_firmware
from ..link import Link
from ..robots import load_robot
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


def measure_fil(target: str, duration: float, robot_spec: str = "table2") -> FilSpeed:
    robot_file = load_robot(robot_spec)
    robot = EmulatedRobot(target=target, robot=robot_file)
    assert robot.pd_rate_hz is not None
    build_firmware("native" if target == "native" else "qemu", robot.pd_rate_hz)  # built before the clock starts
    robot.start()
    try:
        link = Link(robot.link_path)
        session = TrackSession.for_emulated(link, robot)
        plan = plan_track("step", "proposed", duration)
        with link:
            start = time.perf_counter()
            result = session.run(plan)
            wall = time.perf_counter() - start
    finally:
        robot.close()
    steps = len(result.telemetry)
    if steps < round(duration / 0.1) - 1:
        raise BenchError(f"the {target} lockstep run stopped after {steps} control steps of {duration:g} s")
    return FilSpeed(target, steps * 0.1, wall, steps)
