"""Firmware-in-the-loop speed-up over real time: the 30 s circle tracked with the PROPOSED controller
by `host-tool track`'s machinery (EmulatedRobot + TrackSession in lockstep), on the native build
and on the STM32 image under QEMU. Two clocks: the lockstep loop alone (handshake to last
telemetry; the build, the robot's start and the first-call costs outside), and the whole
`host-tool track circle` command as a user types it. The machine's load average is recorded with
them: on a shared machine wall-clock figures move with it."""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

from ..fil.emulated_robot import EmulatedRobot, build_firmware
from ..fil.eq12_plant import make_plant
from ..link import Link
from ..protocol.ccodec import backend as codec_backend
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
    median_wall_s: float = 0.0  # the lockstep loop, median of the repeats
    repeats: int = 1
    load: float = 0.0  # 1-minute load average when the loops ran
    codec: str = ""  # which frame codec the host ran (protocol/ccodec.py)

    @property
    def speedup(self) -> float:
        return self.simulated_s / self.wall_s

    @property
    def median_speedup(self) -> float:
        return self.simulated_s / self.median_wall_s if self.median_wall_s else self.speedup

    def note(self) -> str:
        codec = "compiled C codec" if self.codec.startswith("compiled") else self.codec
        return (f"lockstep loop {self.wall_s:.3f} s wall for {self.steps} steps, best of {self.repeats} "
                f"(median {self.median_speedup:.0f}x); whole `host-tool track {PATH} --emulator {self.target}` "
                f"{self.command_s:.2f} s = {self.simulated_s / self.command_s:.0f}x; link on a socket, host and "
                f"firmware on one CPU, {codec}; "
                f"load average {self.load:.2f}")


def _lockstep_once(target: str, duration: float, robot_file: Robot) -> tuple[float, int]:
    robot = EmulatedRobot(target=target, robot=robot_file, link_kind="socket", share_cpu=True).start()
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


def measure_fil(target: str, duration: float, robot_spec: str = "table2", repeats: int = 5) -> FilSpeed:
    robot_file = load_robot(robot_spec)
    rate = int(robot_file.wheel_loop.rate_hz) if robot_file.wheel_loop else None  # None: the Makefile's
    build_firmware("native" if target == "native" else "qemu", rate)  # built before the clock starts
    make_plant(robot_file.motor_robot()).advance(0.0, 0.0, CONTROL_PERIOD_S)  # the robot's compiled plant loaded before the clock starts
    load = os.getloadavg()[0]
    runs = [_lockstep_once(target, duration, robot_file) for _ in range(repeats)]
    load = max(load, os.getloadavg()[0])
    wall, steps = min(runs)
    if steps < round(duration / CONTROL_PERIOD_S) - 1:
        raise BenchError(f"the {target} lockstep run stopped after {steps} control steps of {duration:g} s")
    return FilSpeed(target, steps * CONTROL_PERIOD_S, wall, steps, _command_time(target, duration, robot_spec),
                    statistics.median(w for w, _ in runs), repeats, load, codec_backend())
