"""The fail-safe experiment both FIL suites run: a real-time host (`host-tool track circle --port`)
drives a paced emulated robot, is SIGKILLed mid-track, and the recorded truth says when the wheels
came to rest (tests/fil/test_e2e.py at 10 Hz, tests/fil/test_control_rate.py at 100 Hz)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from wmrfil.fil.emulated_robot import EmulatedRobot


def kill_host_mid_track(robot: EmulatedRobot, speed: float, host_args: list[str], start_timeout_s: float) -> float:
    """Paces `robot` at `speed`, starts the host, kills it once the robot tracks (duty > 0.05 after
    4 s of firmware time), waits 2 s of firmware time, and returns the firmware time of the kill;
    the truth is in robot.lockstep.truth."""
    robot.run_paced(speed)
    host = subprocess.Popen([sys.executable, "-m", "wmrfil", "track", "circle", "--port", robot.link_path,
                             "--controller", "kinematic", "--quiet", *host_args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    lockstep = robot.lockstep
    assert lockstep is not None
    deadline = time.monotonic() + start_timeout_s
    while time.monotonic() < deadline and not (lockstep.truth and abs(lockstep.truth[-1].duty_left) > 0.05
                                                and lockstep.plant.state.t > 4.0):
        time.sleep(0.05)
    assert lockstep.truth and abs(lockstep.truth[-1].duty_left) > 0.05, \
        f"the robot never started tracking: {host.poll()} {host.stderr.read() if host.poll() is not None else ''}"
    os.kill(host.pid, signal.SIGKILL)
    t_kill = lockstep.plant.state.t
    host.wait()
    time.sleep(2.0 / speed + 0.5)
    assert robot.error is None
    return t_kill
