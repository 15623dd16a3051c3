"""Firmware-in-the-loop speed-up over real time: the 30 s circle tracked with the PROPOSED controller
by `host-tool track`'s machinery (EmulatedRobot + TrackSession in lockstep), on the native build
and on the STM32 image under QEMU. Two clocks: the lockstep loop alone (handshake to last
telemetry; the build, the robot's start and the first-call costs outside), and the whole
`host-tool track circle` command as a user types it."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass

from ..fil.emulated_robot import EmulatedRobot, build_firmware
from ..fil.motor_plant import MotorLevelPlant
from ..link import Link
from ..protocol.messages import CONTROL_PERIOD_S
from ..robots import Robot, load_robot
from ..track import TrackSession, plan_track
from .firmware_cost import BenchError

PATH = "circle"


@dataclass(frozen=True)
class FilSpeed:
    target: str
    simulated_s: float
    wall_s: float  # the lockstep loop, best of the repeats
    steps: int
    command_s: float  # the whole `host-tool track circle --emulator TARGET`

    @property
    def speedup(self) -> float:
        return self.simulated_s / self.wall_s


def _lockstep_once(target: str, duration: float, robot_file: Robot) -> tuple[float, int]:
    robot = EmulatedRobot(target=target, robot=robot_file).start()
    try:
        link = Link(robot.link_path)
        session = TrackSession.for_emulated(link, robot)
        plan = plan_track(PATH, "proposed", duration)
        with link:
            start = time.perf_counter()
            result = session.run(plan)
            wall = time.perf_counter() - start
    finally:
        robot.close()
    return wall, len(result.telemetry)


def _command_time(target: str, duration: float, robot_spec: str) -> float:
    env = dict(os.environ)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "wmrfil", "track", PATH, "--emulator", target, "--duration",
                           f"{duration:g}", "--robot", robot_spec, "--quiet"], capture_output=True, text=True, env=env)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise BenchError(f"`host-tool track {PATH} --emulator {target}` failed: {proc.stderr.strip()[-300:]}")
    return elapsed


def measure_fil(target: str, duration: float, robot_spec: str = "table2", repeats: int = 3) -> FilSpeed:
    robot_file = load_robot(robot_spec)
    rate = int(robot_file.wheel_loop.rate_hz) if robot_file.wheel_loop else 10
    build_firmware("native" if target == "native" else "qemu", rate)  # built before the clock starts
    MotorLevelPlant().advance(0.0, 0.0, 0.1)  # the compiled plant loaded before the clock starts
    runs = [_lockstep_once(target, duration, robot_file) for _ in range(repeats)]
    wall, steps = min(runs)
    if steps < round(duration / CONTROL_PERIOD_S) - 1:
        raise BenchError(f"the {target} lockstep run stopped after {steps} control steps of {duration:g} s")
    return FilSpeed(target, steps * CONTROL_PERIOD_S, wall, steps, _command_time(target, duration, robot_spec))
