"""Batched host simulation throughput (robot-steps/s) of the compiled batched simulator
(batch_sim.run_batch), one core and two: the kinematic controller on the kinematic plant, and on
the dynamic plant (eq. 12, RK4 every 0.02 s) with the paper's disturbances; plus the reference
`simulate` on one core for comparison. A robot-step is one 0.1 s control period of one robot,
controller included."""
from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from ..batch_sim import run_like_simulate
from ..controllers import make_controller
from ..disturbances import parse_disturbance
from ..model import PlantKind, robot_by_name
from ..protocol.messages import CONTROL_PERIOD_S
from ..sim import SimConfig, simulate
from ..trajectories import Circle

CASES = {"kinematic": ("kinematic", "none"), "dynamic": ("dynamic", "paper")}  # plant, disturbance


@dataclass(frozen=True)
class SimThroughput:
    case: str
    one_core: float
    one_core_cpu: float  # robot-steps per CPU-second of that process (what a loaded machine leaves aside)
    two_cores: float
    reference_one_core: float
    n_robots: int
    steps: int


def _config(case: str, n_robots: int, steps: int) -> SimConfig:
    plant, dist = CASES[case]
    robot = robot_by_name("table2")
    return SimConfig(Circle(), robot, plant=PlantKind(plant), disturbance=parse_disturbance(dist),
                     n_robots=n_robots, duration=steps * CONTROL_PERIOD_S)


def batched_rates(case: str, n_robots: int, steps: int) -> tuple[float, float]:
    """Robot-steps per wall second and per CPU second of one process running n_robots at once
    through the batched kernels."""
    cfg = _config(case, n_robots, steps)
    controller = make_controller("kinematic", cfg.robot)
    start, cpu = time.perf_counter(), time.process_time()
    run_like_simulate(cfg, controller, keep_states=False)
    return n_robots * steps / (time.perf_counter() - start), n_robots * steps / (time.process_time() - cpu)


def batched_rate(case: str, n_robots: int, steps: int) -> float:
    return batched_rates(case, n_robots, steps)[0]


def reference_rate(case: str, n_robots: int, steps: int) -> float:
    cfg = _config(case, n_robots, steps)
    controller = make_controller("kinematic", cfg.robot)
    start = time.perf_counter()
    simulate(cfg, controller)
    return n_robots * steps / (time.perf_counter() - start)


def measure_sim(case: str, n_robots: int, steps: int) -> SimThroughput:
    batched_rate(case, 100, 2)  # imports, compilation and first-call costs out of the timing
    one, one_cpu = max(batched_rates(case, n_robots, steps) for _ in range(2))
    reference = reference_rate(case, max(1, n_robots // 10), steps)
    with ProcessPoolExecutor(2) as pool:
        list(pool.map(batched_rate, [case, case], [100, 100], [2, 2]))  # warm both workers
        best = float("inf")
        for _ in range(2):
            start = time.perf_counter()
            list(pool.map(batched_rate, [case, case], [n_robots, n_robots], [steps, steps]))
            best = min(best, time.perf_counter() - start)
    return SimThroughput(case, one, one_cpu, 2 * n_robots * steps / best, reference, n_robots, steps)
