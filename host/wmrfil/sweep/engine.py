"""What a worker runs: one batch of simulator runs through the batched kernel, or one run on the
emulated robot (the firmware itself). Returns one result row (a dict of text) per run."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ..batch_sim import BatchPlant, noise_per_run, run_batch
from ..controllers import make_controller
from ..disturbances import parse_disturbance
from ..fil.controller_build import FirmwareBuild
from ..model import robot_by_name
from ..protocol.messages import CONTROL_PERIOD_S as CONTROL_PERIOD
from ..robots import load_robot
from .runs import FIRMWARE, Batch, make_path, path_label, run_key, KEY_FIELDS
from .spec import SweepSpec
from .variation import Variation, draw_variation

METRIC_FIELDS = ("iae", "ise", "mae", "final_error_m", "max_error_m", "control_effort")
ALPHA_FIELDS = tuple(f"alpha_{i}" for i in range(1, 7))


def parameter_fields(spec: SweepSpec) -> tuple[str, ...]:
    """The drawn values, one column each: relative factors (payload in kg), then the true alpha."""
    fields: list[str] = []
    for key in sorted(spec.variation):
        fields += [f"factor_alpha_{i}" for i in range(1, 7)] if key == "alpha" else \
            ["payload_kg" if key == "payload_kg" else f"factor_{key}"]
    return (*fields, *ALPHA_FIELDS)


def result_fields(spec: SweepSpec) -> tuple[str, ...]:
    return (*KEY_FIELDS, *parameter_fields(spec), *METRIC_FIELDS)


def _parameter_values(spec: SweepSpec, var: Variation, alpha: tuple[float, ...] | None) -> list[str]:
    values: list[str] = []
    for key in sorted(spec.variation):
        if key == "alpha":
            values += [repr(f) for f in (var.alpha_factors or ())]
        else:
            values.append(repr(var.factors[key]))
    return values + ([repr(float(a)) for a in alpha] if alpha is not None else [""] * 6)


def _row(spec: SweepSpec, batch: Batch, var: Variation, alpha: tuple[float, ...] | None,
         metrics: tuple[float, ...]) -> dict[str, str]:
    key = run_key(batch.engine, batch.robot, batch.seed, path_label(batch.path), batch.disturbance, batch.noise_sigma,
                  batch.controller, var.index)
    values = [*key, *_parameter_values(spec, var, alpha), *(repr(float(m)) for m in metrics)]
    return dict(zip(result_fields(spec), (str(v) for v in values)))


def run_sim_batch(spec: SweepSpec, batch: Batch) -> list[dict[str, str]]:
    variations = [draw_variation(spec, batch.seed, v) for v in range(batch.start, batch.stop)]
    dist = parse_disturbance(batch.disturbance, batch.noise_sigma)
    robots = [var.robot(spec, dist.payload_kg, batch.robot) for var in variations]
    nominal = robot_by_name(batch.robot)  # the controllers' model: its network, its baselines' tuning
    path = make_path(spec, batch.path, batch.robot)
    steps = int(round((spec.duration or path.default_duration) / CONTROL_PERIOD))
    noise = noise_per_run([v.noise_seed for v in variations], [batch.noise_sigma] * len(variations), steps)
    result = run_batch(make_controller(batch.controller, nominal), path.sample(np.arange(steps + 1) * CONTROL_PERIOD),
                       BatchPlant.of(spec.plant, robots, [dist] * len(robots)), nominal.limits, steps,
                       CONTROL_PERIOD, noise=noise)
    e = np.abs(result.error[:-1])  # metrics.tracking_metrics' samples k = 0..K-1, final error at K
    iae, ise, mae = e.sum(0) * CONTROL_PERIOD, (e * e).sum(0) * CONTROL_PERIOD, e.mean(0)
    final, peak = result.error[-1], e.max(0)
    return [_row(spec, batch, var, robot.alpha,
                 (iae[j], ise[j], mae[j], final[j], peak[j], result.effort[j]))
            for j, (var, robot) in enumerate(zip(variations, robots))]


def run_firmware(spec: SweepSpec, batch: Batch, firmware: tuple[str, FirmwareBuild] | None = None) -> list[dict[str, str]]:
    """One run of the C firmware (native build or the STM32 image under QEMU) on the emulated robot
    whose motor-level plant has this variation's physical parameters; the firmware keeps its own
    nominal constants (wheel radius, track), as a real robot's would. `firmware`: the controller's
    build (fil/controller_build.py) and its binary, made by the client; None: built here."""
    from ..fil.emulated_robot import EmulatedRobot
    from ..link import Link
    from ..track import TrackSession, track_metrics
    from .firmware_plan import firmware_plan

    var = draw_variation(spec, batch.seed, batch.start)
    dist = parse_disturbance(batch.disturbance)
    base = load_robot(batch.robot)
    motor = base.motor_robot()  # a robot file that cannot be emulated: its error says why
    params = replace(motor, physical=var.physical(motor.physical))  # the plant adds dist's payload
    plan = firmware_plan(spec, batch.path, batch.controller)
    if firmware is None:
        from ..fil.controller_build import firmware_build
        build, binary = firmware_build(batch.controller, base), None
    else:
        binary, build = Path(firmware[0]), firmware[1]
    robot = EmulatedRobot(target=spec.firmware.target, disturbance=dist, robot=base, plant_params=params,
                          firmware_path=binary, build=build, link_kind="socket").start()
    try:
        lockstep = robot.lockstep
        if lockstep is None:
            raise RuntimeError("invariant broken: lockstep is None")
        ticks = robot.ticks_per_control
        with Link(robot.link_path) as link:
            result = TrackSession(link, a=params.a, step_robot=lambda: robot.step(ticks),
                                  truth_h_at=lockstep.truth_h_at).run(plan)
    finally:
        robot.close()
    m = track_metrics(result)
    return [_row(spec, batch, var, None, (m.iae, m.ise, m.mae, m.final_error_m, m.max_error_m, m.control_effort))]


def execute(spec: SweepSpec, batch: Batch, firmware: tuple[str, FirmwareBuild] | None = None) -> list[dict[str, str]]:
    """The task a Dask worker runs; firmware runs use the image the client built (workers never run make)."""
    return run_firmware(spec, batch, firmware) if batch.engine == FIRMWARE else run_sim_batch(spec, batch)
