"""`host-tool sim --plant emulated` against `host-tool track` on the emulated robot: the table of
how well the simulator predicts the firmware in the loop (README, tests/fil/test_agreement.py)."""
from __future__ import annotations

from dataclasses import dataclass

from .experiments import Scenario, run_case
from .model import PlantKind
from .robots import load_robot
from .trajectories import trajectory_by_name


@dataclass(frozen=True)
class Agreement:
    path: str
    controller: str
    sim_iae: float
    track_iae: float
    sim_final_m: float
    track_final_m: float

    @property
    def iae_gap(self) -> float:
        return abs(self.sim_iae - self.track_iae) / self.track_iae

    @property
    def final_gap_m(self) -> float:
        return abs(self.sim_final_m - self.track_final_m)

    def row(self) -> str:
        return (f"| {self.path} | {self.controller} | {self.sim_iae:.3f} | {self.track_iae:.3f} | {self.iae_gap:.2%} | "
                f"{self.sim_final_m * 1e3:.1f} | {self.track_final_m * 1e3:.1f} | {self.final_gap_m * 1e3:.2f} |")


HEADER = ("| path | controller | IAE sim | IAE track | gap | final sim [mm] | final track [mm] | gap [mm] |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- |")


def measure(path: str, controller: str, robot: str = "table2", target: str = "native") -> Agreement:
    from .fil.emulated_robot import EmulatedRobot
    from .link import Link
    from .track import TrackSession, plan_track, track_metrics
    from .fil.controller_build import firmware_build
    robot_file = load_robot(robot)
    # the same name on both sides: `proposed` is the improved controller with the robot's network
    # (its own firmware build), `proposed-paper` the committed firmware (fil/controller_build.py)
    case = run_case(controller, trajectory_by_name(path), Scenario(plant=PlantKind.EMULATED, robot_name=robot))
    with EmulatedRobot(target=target, robot=robot_file, build=firmware_build(controller, robot_file),
                       link_kind="socket", share_cpu=True) as emulated:
        with Link(emulated.link_path) as link:
            result = TrackSession.for_emulated(link, emulated).run(plan_track(path, controller))
    fil = track_metrics(result)
    # the track's last sample is the last control instant t_(K-1); the simulator's final error is at
    # t_K = the duration, so compare at the instant both have
    sim_last = float(case.sim.distance_error()[-2, 0])
    return Agreement(path, controller, case.metrics.iae, fil.iae, sim_last, fil.final_error_m)
