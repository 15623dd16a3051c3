"""The excitation `host-tool identify run` drives, and the run itself (docs/identification.md).

Random multi-level steps in u and w at once, held 0.3-1.2 s: steps excite alpha1/alpha2 (the
rise), the levels alpha4/alpha6 (the steady state), and u and w together the coupling terms
alpha3 (w^2) and alpha5 (u w). The robot stays in a bounded area: the sign of u alternates from
one step to the next (it shuttles back and forth), and once the odometry is more than half of
`radius` from the start, the next step's u points back towards the start. The run stops (ESTOP)
if the odometry ever leaves `radius`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..link import Link, LinkError
from ..logs import Column, RunLog, telemetry_log, write_log
from ..model import Limits
from ..protocol import Estop, EstopAction, Mode, Telemetry, VelocityCmd
from ..protocol.messages import CONTROL_PERIOD_S as CONTROL_PERIOD



@dataclass(frozen=True)
class Excitation:
    duration: float = 60.0  # s
    u_fraction: tuple[float, float] = (0.15, 0.6)  # |u| levels as fractions of u_max
    w_fraction: tuple[float, float] = (0.0, 0.8)  # |w| levels as fractions of w_max
    hold: tuple[float, float] = (0.3, 1.2)  # s per level
    radius: float = 2.0  # m: stop if the odometry leaves this circle around the start
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.duration > 0 or not self.radius > 0:
            raise ValueError("the excitation needs a duration > 0 s and a radius > 0 m")

    def levels(self, limits: Limits) -> np.ndarray:
        """(K, 2): per control period, |u| and the signed w (the sign of u is chosen while driving)."""
        rng = np.random.default_rng(self.seed)
        steps = int(round(self.duration / CONTROL_PERIOD))
        out = np.zeros((steps, 2))
        k = 0
        while k < steps:
            n = int(round(rng.uniform(*self.hold) / CONTROL_PERIOD))
            out[k:k + n] = (rng.uniform(*self.u_fraction) * limits.u_max,
                            rng.choice([-1.0, 1.0]) * rng.uniform(*self.w_fraction) * limits.w_max)
            k += n
        out[-5:] = 0.0  # come to rest at the end
        return out


def forward_sign(previous: float, x_c: float, y_c: float, psi: float, radius: float) -> float:
    """The sign of u for a new step: alternate; back towards the start when past radius / 2."""
    if math.hypot(x_c, y_c) > radius / 2:
        return -1.0 if math.cos(psi) * x_c + math.sin(psi) * y_c > 0 else 1.0
    return -previous


@dataclass
class IdentifyLog:
    telemetry: list[Telemetry]
    duties: list[tuple[float, float]] | None  # at each telemetry's stamp, when emulated
    base_period: float
    robot: str
    stopped: str = ""  # why the run ended early, if it did


def run_excitation(link: Link, excitation: Excitation, limits: Limits, base_period: float, robot: str,
                   tick: Callable[[], None] | None = None,
                   duty_at: Callable[[int], tuple[float, float] | None] | None = None,
                   progress: Callable[[float], None] | None = None) -> IdentifyLog:
    """Drive the commands (VELOCITY_CMD every period, the keep-alive too), collect the telemetry;
    ESTOP at the end, on Ctrl-C and when the robot leaves the area."""
    link.handshake()
    levels = excitation.levels(limits)
    log = IdentifyLog([], [] if duty_at else None, base_period, robot)
    next_send = time.monotonic()
    sign, pose = -1.0, (0.0, 0.0, 0.0)
    try:
        for k, (speed, w) in enumerate(levels):
            if k == 0 or (speed, w) != tuple(levels[k - 1]):
                sign = forward_sign(sign, *pose, excitation.radius)
            u = sign * speed
            if tick is None:
                time.sleep(max(0.0, next_send - time.monotonic()))
                next_send += CONTROL_PERIOD
            link.send(VelocityCmd(u=float(u), w=float(w)))
            if tick is not None:
                tick()
            for msg in link.messages(0.02 if tick is None else 0.2):
                if isinstance(msg, Telemetry) and msg.mode == Mode.TELEOP:
                    log.telemetry.append(msg)
                    pose = (msg.x_c, msg.y_c, msg.psi)
                    if log.duties is not None and duty_at is not None:
                        log.duties.append(duty_at(msg.time_ms * 1000) or (math.nan, math.nan))
                    if math.hypot(msg.x_c, msg.y_c) > excitation.radius:
                        log.stopped = f"left the {excitation.radius:g} m area at t = {msg.time_ms / 1000:.1f} s"
                        raise StopIteration
            if progress:
                progress((k + 1) / len(levels))
    except StopIteration:
        pass
    except KeyboardInterrupt:
        log.stopped = "interrupted (Ctrl-C)"
    finally:
        try:
            link.request(Estop(action=int(EstopAction.ENGAGE)), (), "ESTOP")
            if tick is not None:
                tick()
        except LinkError:
            pass
    return log


def with_speed_noise(log: IdentifyLog, sigma: float, seed: int = 0) -> IdentifyLog:
    """The log with Gaussian noise (sigma rad/s) on the measured wheel speeds: a noisier sensor."""
    if sigma <= 0:
        return log
    rng = np.random.default_rng(seed)
    noisy = [replace(m, wheel_l=m.wheel_l + float(rng.normal(0, sigma)), wheel_r=m.wheel_r + float(rng.normal(0, sigma)))
             for m in log.telemetry]
    return replace(log, telemetry=noisy)


def identify_run_log(log: IdentifyLog, a: float) -> RunLog:
    """The run in the one log schema (logs.py): the telemetry under its signal names (the command
    after the firmware's limiter, the wheel speeds measured over the last base period, odometry),
    the duties when the robot was emulated and every one is known, and in the metadata the robot and
    the base period the wheel speeds were measured over (what identify fit needs)."""
    extra = []
    if log.duties is not None and log.duties and all(math.isfinite(v) for d in log.duties for v in d):
        duties = np.array(log.duties, dtype=np.float64)
        extra = [Column("duty_left", "1", duties[:, 0]), Column("duty_right", "1", duties[:, 1])]
    return telemetry_log(log.telemetry, a, extra, meta={"robot": log.robot, "base_period_s": f"{log.base_period:g}"})


def write_identify_log(log: IdentifyLog, path: str | Path, a: float) -> None:
    """CSV, or MCAP for a FILE.mcap (logs.write_log)."""
    write_log(identify_run_log(log, a), path)
