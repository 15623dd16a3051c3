"""One track on the emulated robot through a FaultyLink (fil/faults.py), and what came of it:
the host's verdict (metrics or the reason it failed) and, measured from the truth of the
lockstep, how long after the last valid host frame the wheels were at rest."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..link import Link, LinkError
from ..metrics import TrackingMetrics
from ..track import TrackSession, plan_track, track_metrics
from .emulated_robot import EmulatedRobot
from .faults import BASE_PERIOD_S, Fault, FaultCounts, FaultyLink

SILENT_TAIL_TICKS = 15  # after the session: ticks with nothing forwarded (the host is gone)


@dataclass
class FaultRun:
    fault: Fault
    metrics: TrackingMetrics | None  # None when the host reported a failure
    failure: str                     # the host's message, "" when it completed the track
    steps: int                       # TRACK telemetry steps the host received
    stop_after_s: float              # firmware time from the last valid host frame to rest
    stop_after_write_s: float        # ... from the instant the host wrote that frame (a delay adds to it)
    counts: FaultCounts
    link_errors: int                 # chunks the host's decoder dropped


def stop_latency(duties: np.ndarray, last_intact_tick: int) -> float:
    """Seconds of firmware time from the last valid host frame (the firmware took it in after tick
    last_intact_tick - 1: docs/firmware-app.md, rule 2) to the first tick from which both duties
    stay 0. With the tick the host wrote it before instead, the time from the host's write."""
    moving = np.flatnonzero(np.any(duties != 0.0, axis=1))
    rest_from = int(moving[-1]) + 1 if moving.size else 0
    return (rest_from - (last_intact_tick - 1)) * BASE_PERIOD_S


def run_faulty_track(fault: Fault, target: str = "native", path: str = "circle", controller: str = "kinematic",
                     duration: float = 8.0, host_leaves_at: int | None = None) -> FaultRun:
    """host_leaves_at: from this firmware tick on, nothing the host writes reaches the firmware
    (the host vanished mid-path, on top of the fault)."""
    plan = plan_track(path, controller, duration)
    with EmulatedRobot(target=target) as robot:
        lockstep = robot.lockstep
        if lockstep is None:
            raise RuntimeError("invariant broken: lockstep is None")
        with FaultyLink(robot.link_path, fault, lambda: lockstep.tick_count) as proxy, \
                Link(proxy.host_path) as link:
            def step() -> None:
                if host_leaves_at is not None and lockstep.tick_count >= host_leaves_at:
                    proxy.cut()
                proxy.step(lambda: robot.step(1))

            # a heartbeat per telemetry, as the real-time host sends them (lockstep runs default to
            # one per 0.2 s, which two lost frames in a row already turn into a timeout)
            session = TrackSession(link, robot.plant_params.a, step_robot=step, truth_h_at=lockstep.truth_h_at,
                                   heartbeat_every=1)
            metrics, failure, steps = None, "", 0
            try:
                result = session.run(plan)
                metrics, steps = track_metrics(result), len(result.telemetry)
            except LinkError as exc:
                failure = str(exc)
                partial = getattr(exc, "result", None)
                steps = len(partial.telemetry) if partial is not None else 0
            proxy.cut()  # the host is gone: nothing more is forwarded
            for _ in range(SILENT_TAIL_TICKS):
                robot.step(1)
            duties = np.array([(s.duty_left, s.duty_right) for s in lockstep.truth])
            d = link.decoder_stats
            errors = d.crc_errors + d.malformed + d.unknown_msg + d.version_errors
            counts = proxy.counts
            return FaultRun(fault, metrics, failure, steps, stop_latency(duties, counts.last_intact_tick),
                            stop_latency(duties, counts.last_intact_written), counts, errors)
