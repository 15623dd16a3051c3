"""Batched host simulation throughput (robot-steps/s), one core and two, with tools/bench_sim.py's
batched_rate: the kinematic controller on the kinematic plant, the case issue 2's aim names."""
from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from .tools_import import load_tool


@dataclass(frozen=True)
class SimThroughput:
    one_core: float
    two_cores: float
    n_robots: int
    steps: int


def measure_sim(n_robots: int, steps: int) -> SimThroughput:
    bench_sim = load_tool("bench_sim")
    bench_sim.batched_rate(100, 2)  # imports and first-call costs out of the timing
    one = bench_sim.batched_rate(n_robots, steps)
    with ProcessPoolExecutor(2) as pool:
        list(pool.map(bench_sim.batched_rate, [100, 100], [2, 2]))  # warm both workers
        start = time.perf_counter()
        list(pool.map(bench_sim.batched_rate, [n_robots, n_robots], [steps, steps]))
        two = 2 * n_robots * steps / (time.perf_counter() - start)
    return SimThroughput(one, two, n_robots, steps)
