#!/usr/bin/env python3
"""Host simulation throughput: batched robot-steps per second, one and two cores; one 90 s run.

Prints figures, asserts nothing (timing is noisy; the ratios are measured in one run).
Aim (issue 2): 1e6 robot-steps/s for the kinematic controller on this 2-core machine, and a single
90 s `host-tool sim` run in under 1 s.  Usage: tools/bench_sim.py [--quick]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from wmrfil.controllers import make_controller
from wmrfil.model import PlantKind, robot_by_name
from wmrfil.protocol.messages import CONTROL_PERIOD_S
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle, Step


def batched_rate(n_robots: int, steps: int, plant: str = "kinematic", controller: str = "kinematic") -> float:
    """Robot-steps per second of one process running n_robots at once."""
    robot = robot_by_name("table2")
    cfg = SimConfig(Circle(), robot, plant=PlantKind(plant), n_robots=n_robots, duration=steps * CONTROL_PERIOD_S,
                    initial_state=(0.0, 0.0, 0.0, 0.0, 0.0))
    t0 = time.perf_counter()
    simulate(cfg, make_controller(controller, robot))
    return n_robots * steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small batches (CI: keeps the script from rotting)")
    args = ap.parse_args()
    n, steps = (2_000, 20) if args.quick else (20_000, 100)
    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}")
    print(f"{'case':52s} {'robot-steps/s':>14s}")
    for plant, ctrl in (("kinematic", "kinematic"), ("dynamic", "kinematic"), ("dynamic", "adaptive")):
        rate = batched_rate(n, steps, plant, ctrl)
        print(f"{f'{ctrl} controller, {plant} plant, 1 core, n={n}':52s} {rate:14.3g}")
    with ProcessPoolExecutor(2) as pool:
        batched_rate(100, 2)  # warm the imports in this process too
        t0 = time.perf_counter()
        list(pool.map(batched_rate, [n, n], [steps, steps]))
        two = 2 * n * steps / (time.perf_counter() - t0)
    one = batched_rate(n, steps)
    print(f"{f'kinematic controller, kinematic plant, 2 cores, 2 x n={n}':52s} {two:14.3g}"
          f"   (x{two / one:.2f} of 1 core, measured together)")
    aim = 1e6
    print(f"aim 1e6 robot-steps/s (kinematic, 2 cores): {'met' if two >= aim else 'NOT met'} ({two:.3g})")
    # a single 90 s run: in-process and as the command a user types
    robot = robot_by_name("table2")
    t0 = time.perf_counter()
    simulate(SimConfig(Step(), robot), make_controller("kinematic", robot))
    inproc = time.perf_counter() - t0
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "wmrfil", "sim", "step", "--controller", "kinematic"],
                   check=True, capture_output=True)
    cmd = time.perf_counter() - t0
    print(f"single 90 s step-path run, dynamic plant: {inproc:.3f} s in process, {cmd:.2f} s as `host-tool sim` "
          f"(aim < 1 s: {'met' if cmd < 1 else 'NOT met'})")


if __name__ == "__main__":
    main()
