"""Track a path on a robot (real or emulated) over the link, and measure how well it did.

The library API under `host-tool track`: `plan_track` turns a path name into the TRACK_START the
firmware understands (plus the samples to stream for a CSV path), `TrackSession.run` drives it
and collects telemetry, `track_metrics` scores it with the simulator's metrics.
"""
from __future__ import annotations

from collections import deque
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from .fil.hil import HIL_SAMPLE_TIMEOUT_S
from .errors import InputError
from .link import Link, LinkError
from .logs import Column, telemetry_log, write_log
from .metrics import TrackingMetrics, step_response, tracking_metrics
from .protocol import FaultFlags, HostHeartbeat, Mode, PathKind, RefPoses, RefSample, Telemetry, TrackStart, TrackStop
from .control_clock import ControlClock, expect_clock, reported_clock
from .protocol.messages import REF_POSES_SAMPLES_LEN as REF_BATCH, Controller
from .trajectories import CsvPath, Step, Trajectory, trajectory_by_name

if TYPE_CHECKING:
    from .fil.emulated_robot import EmulatedRobot

REF_AHEAD = 40  # samples streamed ahead of the robot's path time (0.4 s at 100 Hz, 4 s at 10 Hz)


@dataclass(frozen=True)
class TrackPlan:
    name: str
    trajectory: Trajectory
    start: TrackStart
    duration: float
    stream: bool = False


def plan_track(path: str, controller: str = "proposed", duration: float | None = None) -> TrackPlan:
    """The TRACK_START for one of the paper's paths (eq. 44-47, paper parameters) or a CSV file."""
    from .fil.controller_build import FIRMWARE_CONTROLLERS, wire_controller
    if controller not in FIRMWARE_CONTROLLERS:
        raise InputError(f"unknown controller '{controller}' (the firmware runs: {', '.join(FIRMWARE_CONTROLLERS)})")
    ctrl = Controller[wire_controller(controller)]
    traj = trajectory_by_name(path)
    dur = float(duration if duration is not None else traj.default_duration)
    if not dur > 0:
        raise InputError(f"duration must be > 0 s, got {dur}")
    common = dict(controller=int(ctrl), duration=dur, t_offset=0.0)
    kinds = {"circle": dict(path=int(PathKind.CIRCLE), scale=1.0, rate=1.0),
             "lemniscate": dict(path=int(PathKind.LEMNISCATE), scale=1.0, rate=1.0),
             "line": dict(path=int(PathKind.LINE), speed=1.0, slope=1.0),
             "step": dict(path=int(PathKind.STEP), speed=1.0, scale=1.0, step_t1=35.0, step_t2=65.0)}
    if isinstance(traj, CsvPath):
        return TrackPlan(traj.name, traj, TrackStart(path=int(PathKind.STREAMED), **common), dur, stream=True)
    return TrackPlan(traj.name, traj, TrackStart(**kinds[traj.name], **common), dur)


@dataclass
class TrackResult:
    plan: TrackPlan
    telemetry: list[Telemetry]
    a: float
    truth_h: np.ndarray | None = None  # (K, 2) true h at each telemetry's time stamp, when emulated
    link_stats: dict[str, int] = field(default_factory=dict)
    clock: ControlClock = field(default_factory=ControlClock.default)  # the firmware's (BUILD_INFO)

    @property
    def t(self) -> np.ndarray:
        return np.array([m.time_ms for m in self.telemetry], dtype=float) / 1000.0

    def estimated_h(self) -> np.ndarray:
        tm = self.telemetry
        return np.array([(m.x_c + self.a * math.cos(m.psi), m.y_c + self.a * math.sin(m.psi)) for m in tm])

    def reference(self) -> np.ndarray:
        return np.array([(m.x_ref, m.y_ref) for m in self.telemetry])

    def commands(self) -> np.ndarray:
        return np.array([(m.u_cmd, m.w_cmd) for m in self.telemetry])


def track_metrics(result: TrackResult) -> TrackingMetrics:
    """The simulator's metrics: on the emulator's true pose when there is one, else on odometry."""
    if not result.telemetry:
        raise LinkError("the robot sent no telemetry while tracking")
    h = result.truth_h if result.truth_h is not None else result.estimated_h()
    err = np.hypot(*(result.reference() - h).T)
    # as the simulator: the integrals over the K control instants t_0 .. t_(K-1) (each telemetry
    # is one, with the command computed there); final error at the last of them
    ts = result.clock.period_s
    m = tracking_metrics(result.t, err, result.commands(), ts, err[-1])
    traj = result.plan.trajectory
    if isinstance(traj, Step):
        t = result.t - result.t[0]
        ends = (*traj.times[1:], float(t[-1]) + ts)
        m.steps.extend(step_response(t, h[:, 1], t0, t1, traj.levels[i], traj.levels[i + 1])
                       for i, (t0, t1) in enumerate(zip(traj.times, ends)) if t0 < t[-1])
    return m


# Why a robot leaves TRACK before the path ends, by its fault bits, most telling first.
ABORT_REASONS = (
    (FaultFlags.ESTOP_ACTIVE, "an emergency stop (ESTOP)"),
    (FaultFlags.NONFINITE_STATE, "a non-finite value in the controller (NONFINITE_STATE)"),
    (FaultFlags.CONTROL_ENVELOPE, "the controller left its safe envelope (CONTROL_ENVELOPE)"),
    (FaultFlags.CMD_TIMEOUT, "its link timeout: no valid frame from the host for cmd_timeout_ms "
                             "(a lossy, echoing or stalled link)"),
    (FaultFlags.HIL_TIMEOUT, f"its HIL sample timeout: the emulator sent no sensor sample for "
                             f"{HIL_SAMPLE_TIMEOUT_S:g} s (HIL_TIMEOUT)"),
)


STOPPING_FAULTS = FaultFlags.ESTOP_ACTIVE | FaultFlags.NONFINITE_STATE | FaultFlags.CONTROL_ENVELOPE | \
    FaultFlags.CMD_TIMEOUT | FaultFlags.HIL_TIMEOUT


def stopped_early(left: Telemetry, tracked: list[Telemetry], plan: TrackPlan) -> bool:
    """Did the robot leave TRACK before its path ended? Only a fault that stops it (or ESTOP) says
    so: without one the firmware ended the path itself (its duration, a streamed path's final
    sample), and the host merely lost a telemetry frame or two on the way (a real-time link)."""
    return bool(left.fault_flags & STOPPING_FAULTS) or left.mode == Mode.ESTOP or not tracked


class TrackAborted(LinkError):
    """The robot stopped tracking before the path ended; `result` holds what it tracked."""

    exit_status = 1  # the run failed (not a usage error)

    def __init__(self, result: TrackResult, steps: int, last: Telemetry) -> None:
        self.result = result
        why = next((text for bit, text in ABORT_REASONS if last.fault_flags & bit), None)
        if why is None:
            try:
                mode = Mode(last.mode).name
            except ValueError:
                mode = f"mode {last.mode}"
            why = f"it went to {mode} (fault flags 0x{last.fault_flags:X})"
        done = len(result.telemetry)
        super().__init__(f"the robot stopped tracking after {done} of {steps} steps "
                         f"({done * result.clock.period_s:.1f} of {result.plan.duration:g} s): {why}")


class TrackSession:
    """Runs one TRACK on a link. With `step_robot` (an in-process emulated robot) the session and
    the emulator alternate in lockstep: one control period of firmware ticks, then the telemetry
    it produced and the host's heartbeat, so runs are deterministic and faster than real time.
    Without it the session runs in real time against whatever is on the port."""

    def __init__(self, link: Link, a: float, step_robot: Callable[[], None] | None = None,
                 truth_h_at: Callable[[int], tuple[float, float] | None] | None = None,
                 progress: Callable[[Telemetry, float], None] | None = None,
                 heartbeat_every: int | None = None, expect_clock: ControlClock | None = None) -> None:
        """a: the robot's point h ahead of the axle (its robot file's, or its firmware's `a` parameter;
        no default). heartbeat_every: telemetries between host heartbeats (default: the firmware's heartbeat
        period in lockstep, 2 at 10 Hz; half of it in real time, 1 at 10 Hz; the fault campaign asks
        for 1 in lockstep too, to send what the real-time host sends). The session runs at the
        control period the firmware reports (BUILD_INFO); `expect_clock`: refuse any other."""
        self.link, self.a, self.step_robot, self.truth_h_at, self.progress = link, a, step_robot, truth_h_at, progress
        self._heartbeat_every = heartbeat_every
        self.expected_clock = expect_clock
        self.clock: ControlClock | None = None  # the firmware's, known once run() has asked
        self._telemetry_backlog: deque[Telemetry] = deque()

    @staticmethod
    def for_emulated(link: Link, robot: "EmulatedRobot",
                     progress: Callable[[Telemetry, float], None] | None = None) -> "TrackSession":
        """A lockstep session on an in-process emulated robot: one control period of base ticks per
        step, and the emulator's truth looked up by the time stamp of each telemetry."""
        lockstep = robot.lockstep
        if lockstep is None:
            raise RuntimeError("start the emulated robot first")
        ticks = robot.ticks_per_control
        return TrackSession(link, robot.plant_params.a, step_robot=lambda: robot.step(ticks),
                            truth_h_at=lockstep.truth_h_at, progress=progress, expect_clock=robot.clock)

    def run(self, plan: TrackPlan) -> TrackResult:
        link = self.link
        link.handshake()
        clock = self.clock = expect_clock(reported_clock(link), self.expected_clock, f"the robot on {link.port_name}")
        heartbeat_every = self._heartbeat_every or (clock.lockstep_heartbeat_every if self.step_robot
                                                    else clock.realtime_heartbeat_every)
        sent_before, received_before = link.bytes_sent, link.bytes_received  # the track's own link load
        stream_total = clock.steps(plan.duration) + 1
        ref_sent = self._stream(plan, 0, REF_AHEAD) if plan.stream else 0
        link.request(plan.start, (), "TRACK_START")
        steps = clock.steps(plan.duration)
        telemetry: list[Telemetry] = []
        started = time.monotonic()
        while len(telemetry) < steps:
            if self.step_robot is not None:
                self.step_robot()
            tm = self._next_telemetry(timeout=2.0 if self.step_robot else max(2.0, 3 * link.timing.reply_timeout))
            if tm.mode != Mode.TRACK and not telemetry:
                continue  # a telemetry sent before TRACK_START took effect
            if tm.mode != Mode.TRACK:
                break  # the robot left TRACK (duration over, link timeout, ESTOP)
            telemetry.append(tm)
            # samples at the firmware's period (not the file's knots), in whole batches: a REF_POSES
            # (and its ACK) once a batch has room ahead, not a one-sample frame every step (at 100 Hz
            # that is 100 frames a second each way)
            if plan.stream and ref_sent < stream_total and ref_sent + REF_BATCH <= len(telemetry) + REF_AHEAD:
                ref_sent = self._stream(plan, ref_sent, len(telemetry) + REF_AHEAD)
            # heartbeats counted in telemetries, i.e. in firmware time, so the link-loss timeout keeps
            # its meaning whatever the speed of an emulated robot: in lockstep every 0.2 s of firmware
            # time (within the protocol's "at least every 0.25 s"), in real time every 0.1 s
            if len(telemetry) % heartbeat_every == 0:
                link.send(HostHeartbeat(uptime_ms=int((time.monotonic() - started) * 1000) & 0xFFFFFFFF,
                                        mode=int(Mode.TRACK)))
            if self.progress:
                self.progress(tm, len(telemetry) / steps)
        left_track = tm if len(telemetry) < steps and stopped_early(tm, telemetry, plan) else None
        try:
            link.send(TrackStop())
        except LinkError:
            pass
        stats = link.decoder_stats
        wire = {"bytes_down": link.bytes_sent - sent_before, "bytes_up": link.bytes_received - received_before}
        truth = self._aligned_truth(telemetry) if self.truth_h_at and telemetry else None
        result = TrackResult(plan, telemetry, self.a, truth,
                             {**{k: getattr(stats, k) for k in ("frames_ok", "crc_errors", "malformed", "bytes_dropped")},
                              **wire}, clock)
        if left_track is not None:
            raise TrackAborted(result, steps, left_track)
        return result

    def _aligned_truth(self, telemetry: list[Telemetry]) -> np.ndarray:
        """The emulator's true h at each telemetry's own time stamp (never by loop position: the
        plant has advanced past a telemetry's instant by the time the host reads it)."""
        if self.truth_h_at is None:
            raise RuntimeError("invariant broken: self.truth_h_at is None")
        rows = []
        for tm in telemetry:
            h = self.truth_h_at(tm.time_ms * 1000)
            if h is None:
                raise LinkError(f"no emulator truth stamped t = {tm.time_ms / 1000:.3f} s: telemetry and truth "
                                "cannot be aligned (is the firmware's base period a whole number of ms?)")
            rows.append(h)
        return np.array(rows)

    def _next_telemetry(self, timeout: float) -> Telemetry:
        """The oldest telemetry not yet consumed: one read can bring several (a slow or loaded host),
        and each is a control step of its own."""
        deadline = time.monotonic() + timeout
        while True:
            if self._telemetry_backlog:
                return self._telemetry_backlog.popleft()
            wait = min(0.05, max(0.0, deadline - time.monotonic()))
            self._telemetry_backlog.extend(m for m in self.link.messages(wait) if isinstance(m, Telemetry))
            if self._telemetry_backlog:
                continue
            if time.monotonic() >= deadline:
                raise LinkError(f"the robot on {self.link.port_name} stopped sending telemetry "
                                f"(nothing for {timeout:g} s)")

    def _stream(self, plan: TrackPlan, first: int, upto: int) -> int:
        """Send CSV samples [first, upto) in REF_POSES batches (resampled at the control period)."""
        traj = plan.trajectory
        if self.clock is None:
            raise RuntimeError("invariant broken: self.clock is None")
        ts = self.clock.period_s
        n_total = self.clock.steps(plan.duration) + 1
        upto = min(upto, n_total)
        i = first
        while i < upto:
            idx = np.arange(i, min(i + REF_BATCH, upto))
            ref = traj.sample(idx * ts)
            samples = [RefSample(t=float(ref.t[j]), x_ref=float(ref.x_ref[j]), y_ref=float(ref.y_ref[j]),
                                 x_ref_dot=float(ref.x_ref_dot[j]), y_ref_dot=float(ref.y_ref_dot[j]))
                       for j in range(len(idx))]
            samples += [RefSample()] * (REF_BATCH - len(samples))
            self.link.request(RefPoses(first_index=i, count=len(idx), final=int(idx[-1] == n_total - 1),
                                       samples=samples), (), "REF_POSES")
            i += len(idx)
        return upto


def write_track_log(result: TrackResult, path: str | Path) -> None:
    """The run log (logs.py) of the telemetry, plus the emulator's true h (docs/timing.md R3), one
    row per control step at the firmware's time of that step."""
    truth = result.truth_h
    extra = [] if truth is None else [Column("x_h_true", "m", truth[:, 0]), Column("y_h_true", "m", truth[:, 1])]
    write_log(telemetry_log(result.telemetry, result.a, extra), path)


def last_window_rms(result: TrackResult, window_s: float) -> float:
    """RMS distance error of h over the last `window_s` seconds of the run (truth when emulated)."""
    h = result.truth_h if result.truth_h is not None else result.estimated_h()
    err = np.hypot(*(result.reference() - h).T)
    t = result.t
    keep = t > t[-1] - window_s + 1e-9
    return float(np.sqrt(np.mean(err[keep] ** 2)))
