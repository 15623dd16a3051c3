"""Scripted sessions shared by the application tests: what the host sends, tick by tick."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from wmrfil.fil.motor_plant import MotorLevelPlant
from wmrfil.protocol import Controller, HostHeartbeat, Mode, PathKind, Telemetry, TrackStart

from .harness import AppUnderTest, TickResult, start_plant

CIRCLE_30S = TrackStart(path=PathKind.CIRCLE, controller=Controller.KINEMATIC, scale=1.0, rate=1.0, duration=30.0)
TELEMETRY_FLOATS = ("x_c", "y_c", "psi", "x_ref", "y_ref", "psi_ref", "u_cmd", "w_cmd", "wheel_l", "wheel_r", "kx", "ky",
                    "beta_norm", "mrac_error")


def host_heartbeat() -> HostHeartbeat:
    return HostHeartbeat(uptime_ms=0, mode=int(Mode.TRACK))


@dataclass
class Trace:
    """Per base tick: duties, telemetry (control ticks), the truth of h."""

    duties: list[tuple[float, float]] = field(default_factory=list)
    telemetry: list[Telemetry | None] = field(default_factory=list)
    results: list[TickResult] = field(default_factory=list)
    h: list[tuple[float, float]] = field(default_factory=list)


def run_closed_loop(app: AppUnderTest, ticks: int, plant: MotorLevelPlant | None = None,
                    host_beat_ticks: int = 2) -> tuple[Trace, MotorLevelPlant]:
    """Tick `app` against its own plant, a host heartbeat every `host_beat_ticks` ticks."""
    plant = plant or start_plant()
    trace = Trace()
    period = 1.0 / app.pd_rate_hz
    for k in range(ticks):
        if host_beat_ticks and k % host_beat_ticks == 0:
            app.send(host_heartbeat())
        res = app.tick(*plant.encoder_counts())
        plant.advance(res.duties[0], res.duties[1], period)
        trace.duties.append(res.duties)
        trace.telemetry.append(res.telemetry)
        trace.results.append(res)
        trace.h.append(plant.point_h())
    return trace, plant


def max_abs(pairs: list[tuple[float, float]]) -> float:
    return max((abs(a - b) for a, b in pairs), default=0.0)


def angle_diff(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))
