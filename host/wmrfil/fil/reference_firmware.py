"""The Python twin of the firmware application (firmware/app/control): the same steps in the same
order (docs/firmware-app.md), in float64, over the same two byte streams (link and HIL).

`FirmwareApp` is the state machine (frames in, base ticks in, messages out), line for line the C
`wmr_app.c`; `RefBuffer` is `refbuf.c`; `track_reference` is `track_ref.c`. `PythonFirmware` is
the target loop (`app_main.c` in HIL io mode): a select loop over a link fd and a HIL fd, each
HIL_SENSOR one base tick, answered by HIL_ACTUATOR with the same tick.

The control pieces are the host references the C core is held equal to: wmrfil.control_law
(kinematic law, limiter), wmrfil.wheels (wheel mapping, PD, odometry), wmrfil.protocol (codec,
parameter table). Differences from the C build, on purpose: float64 arithmetic; no parameter
persistence (a provisioned link key lives until the twin stops, at epoch 0); a PARAM_GET 255 answers all parameters at once (the C paces them by transmit space).
"""
from __future__ import annotations

import math
import os
import select
import struct
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

if TYPE_CHECKING:
    from ..robots.header import RobotHeader

from ..control_law import kinematic_law, limit_command
from ..model import Limits
from ..protocol import (PARAM_ID_ALL, PARAMS, PARAMS_BY_ID, Ack, BuildInfo, BuildInfoRequest, ErrorCode, Estop, EstopAction, FaultFlags, Frame,
                        FrameDecoder, Heartbeat, HilActuator, HostHeartbeat, HilSensor, Message, Mode, Nack, ParamGet, ParamSet,
                        ParamValue, PathKind, RefPoses, RefSample, Telemetry, TrackStart, TrackStop, VelocityCmd,
                        Version, VersionRequest, encode_frame, param_check_code)
from ..control_clock import ControlClock
from ..protocol.messages import (DEFINITION_HASH, PROTOCOL_VERSION, REF_POSES_SAMPLES_LEN, Controller,
                                 KeyAction, KeySet, LinkStatus, LinkStatusRequest, StatusPort, first_invalid_field,
                                 signature_required)
from ..signing.key_block import KeyBlock
from ..signing.link_auth import AuthResult, LinkAuth, ProvisionResult
from .hil import HIL_SAMPLE_TIMEOUT_S
from .link_bridge import read_available
from .supervisor import Supervisor, Verdict, check_adaptation, check_command
from ..wheels import EncoderConfig, OdometryState, PDGains, PDState, WheelGeometry, odometry_step, pd_step, wheel_speeds

REFBUF_CAPACITY = 64  # WMR_REFBUF_CAPACITY (tests/firmware/test_budget.py checks they agree)
BUILD_ID = "python-twin"
NO_END_STEP = 0xFFFFFFFF
MOTION_CLEARS = (FaultFlags.CMD_TIMEOUT | FaultFlags.REF_UNDERRUN | FaultFlags.NONFINITE_STATE
                 | FaultFlags.CONTROL_ENVELOPE | FaultFlags.WATCHDOG_RESET | FaultFlags.HIL_TIMEOUT)


def compiled_robot_header() -> "RobotHeader":
    """The robot file the firmware has compiled in (firmware/generated/robot_params.h)."""
    from ..resources import generated_header
    from ..robots.header import HEADER_NAME, read_robot_header_info
    return read_robot_header_info(generated_header(HEADER_NAME))


def compiled_robot_params() -> dict[str, float]:
    """The robot parameters the firmware has compiled in (firmware/generated/robot_params.h)."""
    return compiled_robot_header().params


def validate_code(msg: Message) -> tuple[ErrorCode, int]:
    """(error, field index) as the C wmr_validate_<msg> gives them: enum -> BAD_MESSAGE, range -> BAD_RANGE."""
    bad = first_invalid_field(msg)
    if bad is None:
        return ErrorCode.OK, 0
    return (ErrorCode.BAD_MESSAGE if bad[1] else ErrorCode.BAD_RANGE), bad[0]


# ---- streamed reference (refbuf.c) --------------------------------------------------------------

class RefStatus:
    OK, UNDERRUN, ENDED, EMPTY = range(4)


@dataclass
class RefBuffer:
    """Bounded FIFO of REF_POSES samples, linear interpolation at the path time (refbuf.h)."""

    samples: list[RefSample] = field(default_factory=list)
    next_index: int = 0
    final: bool = False
    any: bool = False
    last: RefSample = field(default_factory=RefSample)

    def reset(self) -> None:
        self.samples.clear()
        self.next_index, self.final, self.any, self.last = 0, False, False, RefSample()

    def push(self, batch: RefPoses) -> tuple[ErrorCode, int]:
        restart = batch.first_index == 0
        if not restart and (batch.first_index != self.next_index or self.final):
            return ErrorCode.REF_SEQUENCE, 0
        if batch.count > REF_POSES_SAMPLES_LEN:
            return ErrorCode.BAD_RANGE, 0
        have_prev = False if restart else self.any
        prev_t = self.last.t
        new = list(batch.samples[:batch.count])
        for i, s in enumerate(new):
            finite = all(math.isfinite(v) for v in (s.t, s.x_ref, s.y_ref, s.x_ref_dot, s.y_ref_dot))
            if not finite or (have_prev and not s.t > prev_t):
                return ErrorCode.BAD_RANGE, i
            have_prev, prev_t = True, s.t
        room = REFBUF_CAPACITY if restart else REFBUF_CAPACITY - len(self.samples)
        if len(new) > room:
            return ErrorCode.REF_OVERFLOW, 0
        if restart:
            self.reset()
        for s in new:
            self.samples.append(s)
            self.last = s
            self.any = True
        self.next_index = batch.first_index + batch.count
        self.final = batch.final != 0
        return ErrorCode.OK, 0

    def sample(self, tau: float) -> tuple[int, tuple[float, float, float, float]]:
        """(status, (x_ref, y_ref, x_ref_dot, y_ref_dot)) at path time tau."""
        if not self.any:
            return RefStatus.EMPTY, (0.0, 0.0, 0.0, 0.0)
        while len(self.samples) >= 2 and self.samples[1].t <= tau:
            self.samples.pop(0)
        if len(self.samples) >= 2:
            s0, s1 = self.samples[0], self.samples[1]
            if tau <= s0.t:
                return RefStatus.OK, (s0.x_ref, s0.y_ref, s0.x_ref_dot, s0.y_ref_dot)
            f = (tau - s0.t) / (s1.t - s0.t)
            return RefStatus.OK, (s0.x_ref + f * (s1.x_ref - s0.x_ref), s0.y_ref + f * (s1.y_ref - s0.y_ref),
                                  s0.x_ref_dot + f * (s1.x_ref_dot - s0.x_ref_dot), s0.y_ref_dot + f * (s1.y_ref_dot - s0.y_ref_dot))
        if len(self.samples) == 1 and tau < self.samples[0].t:
            s0 = self.samples[0]
            return RefStatus.OK, (s0.x_ref, s0.y_ref, s0.x_ref_dot, s0.y_ref_dot)
        hold = (self.last.x_ref, self.last.y_ref, 0.0, 0.0)
        return (RefStatus.ENDED if self.final else RefStatus.UNDERRUN), hold


# ---- on-board paths (track_ref.c) ---------------------------------------------------------------

def track_reference(cfg: TrackStart, tau: float) -> tuple[float, float, float, float, float]:
    """(x_ref, y_ref, x_ref_dot, y_ref_dot, psi_ref) of h for an on-board path (PathKind CIRCLE .. STEP) at path time tau."""
    path = cfg.path
    if path in (PathKind.CIRCLE, PathKind.LEMNISCATE):
        t = cfg.rate * tau
        if path == PathKind.CIRCLE:
            px, py, vx, vy = math.cos(t), math.sin(t), -math.sin(t), math.cos(t)
        else:
            px, py = 0.5 * math.sin(2 * t), 0.5 * math.cos(t) - 0.5
            vx, vy = math.cos(2 * t), -0.5 * math.sin(t)
        x_ref, y_ref, x_ref_dot, y_ref_dot = cfg.scale * px, cfg.scale * py, cfg.scale * cfg.rate * vx, cfg.scale * cfg.rate * vy
    elif path == PathKind.LINE:
        t = cfg.speed * tau
        x_ref, y_ref, x_ref_dot, y_ref_dot = t, cfg.slope * t, cfg.speed * 1.0, cfg.speed * cfg.slope
    elif path == PathKind.STEP:
        level = -cfg.scale if tau >= cfg.step_t2 else (cfg.scale if tau >= cfg.step_t1 else 0.0)
        x_ref, y_ref, x_ref_dot, y_ref_dot = cfg.speed * tau, level, cfg.speed, 0.0
    else:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    return x_ref, y_ref, x_ref_dot, y_ref_dot, math.atan2(y_ref_dot, x_ref_dot)


# ---- the application (wmr_app.c) ----------------------------------------------------------------

def make_proposed(p: dict[str, float], network, options=None, lqr_q=None):  # type: ignore[no-untyped-def]
    """The Python controller that computes what the firmware's PROPOSED computes (docs/export.md):
    `network` (the model as the committed header quantises it), the parameter table's MRAC settings,
    `lqr_q` the reference model the build compiled in (None: the committed MracGains())."""
    from ..controllers.mrac import MracGains
    from ..controllers.proposed import FixedGains, ProposedController
    inf = math.inf
    gains = network if p["nn_enable"] else FixedGains(p["kx"], p["ky"])
    ctrl = ProposedController(
        p["a"], Limits(p["u_max"], p["w_max"], p["du_max"] or inf, p["dw_max"] or inf), gain_model=gains,
        mrac=MracGains(gamma_w=p["mrac_gamma"], gamma_r=p["mrac_gamma"], sigma=p["mrac_sigma"],
                       modification=("off", "sigma", "projection")[int(p["mrac_mode"])],
                       **({"lqr_q": lqr_q} if lqr_q is not None else {})),
        lx=p["lx"], ly=p["ly"], options=options)
    ctrl.reset(1)
    return ctrl


Sink = Callable[[Message], None]


class FirmwareApp:
    """The control application's state machine. `handle(frame, sink)` and `base_tick(...)`."""

    def __init__(self, pd_rate_hz: int, params: dict[str, float] | None = None, build_id: str = BUILD_ID,
                 watchdog_reset: bool = False, network=None, options=None,  # type: ignore[no-untyped-def]
                 clock: ControlClock | None = None, lqr_q=None) -> None:
        """pd_rate_hz: the wheel loop's (base tick's) rate the C is built with (PD_RATE_HZ: the
        emulated robot's pd_rate_for, no default here; the Makefile's is firmware/config.mk's).
        network, options, lqr_q: a controller build's (fil/controller_build.py: the robot's network as its
        header quantises it, the improved ProposedOptions, its MRAC reference model); default the
        committed firmware's.
        clock: the control period it is "built" with (the C's CONTROL_RATE_HZ; default the definition's)."""
        self.clock = clock or ControlClock.default()
        rate = self.clock.rate_hz
        if pd_rate_hz % rate or not rate <= pd_rate_hz <= 1000:
            raise ValueError(f"PD rate must be a multiple of the {rate} Hz control rate up to 1000, got {pd_rate_hz}")
        self.control_period = self.clock.period_s
        self.heartbeat_every = self.clock.lockstep_heartbeat_every  # WMR_HEARTBEAT_EVERY_CONTROL_STEPS
        self.pd_rate_hz = pd_rate_hz
        self.ticks_per_control = pd_rate_hz // rate
        self.base_period = 1.0 / pd_rate_hz
        # the protocol's defaults, then the robot file's (generated/robot_params.h) as the C applies them at boot
        self.robot = compiled_robot_header()
        self.params: dict[str, float] = {p.name: p.default if p.default is not None else 0.0 for p in PARAMS}
        self.params.update(self.robot.params)
        for name, value in (params or {}).items():
            spec = next((p for p in PARAMS if p.name == name), None)
            if spec is None or param_check_code(spec.id, value) != ErrorCode.OK:
                raise ValueError(f"parameter {name} = {value} is unknown or out of range")
            self.params[name] = float(struct.unpack("<f", struct.pack("<f", value))[0])
        self.build_id = build_id[:32]
        # the network the firmware has compiled in, read once (reading it and importing the
        # controller take seconds on a loaded machine, longer than a host waits for an ACK)
        from ..learn.export import firmware_gain_model
        self.network = network if network is not None else firmware_gain_model()
        self.options = options
        self.lqr_q = lqr_q
        # and the first PROPOSED controller built now: its reference-model design imports
        # python-control, seconds on a loaded machine, which must not fall in a TRACK_START
        make_proposed(self.params, self.network, self.options, self.lqr_q)
        self.mode = Mode.IDLE
        self.sticky_faults = FaultFlags(0)
        self.report_faults = FaultFlags(0)
        self.link_errors_total = 0
        self.link_rejected_total = 0  # frames the signed-link gate dropped (set by PythonFirmware)
        self.link_rejected_reported = 0
        self.link_errors_reported = 0
        self.step_time_us = 0
        self.time_us = 0
        self.base_count = 0
        self.control_count = 0
        self.odometry = OdometryState.start(0.0, 0.0, 0.0, 0, 0)
        self.odometry_primed = False
        self.measured = (0.0, 0.0)
        self.measured_wheels = (0.0, 0.0)
        self.supervisor = Supervisor(int(self.params["cmd_timeout_ms"]), pd_rate_hz)
        if watchdog_reset:
            self.sticky_faults |= FaultFlags.WATCHDOG_RESET
        self.proposed_pending = False
        self.teleop = (0.0, 0.0)
        self.track = TrackStart()
        self.track_step = 0
        self.track_end_step = NO_END_STEP
        self.x_ref = self.y_ref = self.psi_ref = 0.0
        self.kx_used, self.ky_used = self.params["kx"], self.params["ky"]
        self.beta_norm = self.mrac_error = 0.0
        self.refbuf = RefBuffer()
        self.proposed = None  # the PROPOSED controller of the current track (make_proposed)
        self._stop_wheels_now()

    # -- helpers ---------------------------------------------------------------------------
    def _geometry(self) -> WheelGeometry:
        return WheelGeometry(self.params["wheel_radius"], self.params["track"])

    def _stop_wheels_now(self) -> None:
        self.limiter_prev = (0.0, 0.0)
        self.limited = (0.0, 0.0)
        self.wheel_targets = (0.0, 0.0)
        self.wheels_active = False
        self.pd = PDState.reset((2,))
        self.duties = (0.0, 0.0)

    def may_move(self) -> bool:
        """TELEOP, TRACK, or a ramp-down under way (wmr_app_may_move)."""
        return self.mode in (Mode.TELEOP, Mode.TRACK) or self.wheels_active

    def hil_timeout(self, sink: Sink) -> bool:
        """No HIL_SENSOR for HIL_SAMPLE_TIMEOUT_S while the wheels may turn (wmr_app_hil_timeout):
        mode IDLE, wheels off, HIL_TIMEOUT latched, a HEARTBEAT at once. False when at rest."""
        if not self.may_move():
            return False
        self._stop_on_fault(FaultFlags.HIL_TIMEOUT)
        sink(Heartbeat(uptime_ms=(self.time_us // 1000) & 0xFFFFFFFF,
                       fault_flags=int(self.sticky_faults | self.report_faults), mode=int(self.mode)))
        return True

    def _stop_on_fault(self, fault: FaultFlags) -> None:
        """The supervisor's verdict on a control step's output: latch the fault, wheels off now."""
        self.sticky_faults |= fault
        if self.mode != Mode.ESTOP:
            self.mode = Mode.IDLE
        self._stop_wheels_now()

    @staticmethod
    def _ack(sink: Sink, frame: Frame) -> None:
        sink(Ack(acked_msg_id=frame.msg_id, acked_seq=frame.seq))

    @staticmethod
    def _nack(sink: Sink, frame: Frame, error: ErrorCode, detail: int = 0) -> None:
        sink(Nack(acked_msg_id=frame.msg_id, acked_seq=frame.seq, error=int(error), detail=detail))

    def _param_value(self, param_id: int) -> ParamValue:
        spec = PARAMS_BY_ID[param_id]
        return ParamValue(id=spec.id, type=int(spec.type), index=spec.index, count=len(PARAMS),
                          value=float(self.params[spec.name]), min=spec.min, max=spec.max, name=spec.name)

    # -- link frames -----------------------------------------------------------------------
    def handle(self, frame: Frame, sink: Sink, proves_host: bool = True) -> None:
        """proves_host: whether the frame restarts the link timer (with a key set only a verified
        signed frame does: link_gate.c)."""
        msg = frame.message
        if msg.DIRECTION != "host_to_fw" or "host" not in msg.PORTS:
            # its own frames echoed back, or HIL frames: ignored, never answered (wmr_app.c from_host)
            self.report_faults |= FaultFlags.LINK_ECHO
            return
        code, bad_field = validate_code(msg)
        if code != ErrorCode.OK:
            self._nack(sink, frame, code, bad_field)
            return
        if proves_host:
            self.supervisor.host_frame()  # a valid host frame restarts the link timer
        if isinstance(msg, HostHeartbeat):
            return
        if isinstance(msg, VersionRequest):
            sink(Version(protocol_version=PROTOCOL_VERSION, definition_hash=DEFINITION_HASH, build_id=self.build_id))
        elif isinstance(msg, BuildInfoRequest):
            sink(BuildInfo(robot_name=self.robot.name[:32], robot_hash=self.robot.text_hash,
                           control_period_ms=self.clock.period_ms))
        elif isinstance(msg, Estop):
            if msg.action == EstopAction.ENGAGE:
                self.mode = Mode.ESTOP
                self.sticky_faults |= FaultFlags.ESTOP_ACTIVE
                self._stop_wheels_now()
            elif self.mode == Mode.ESTOP:
                self.mode = Mode.IDLE
                self.sticky_faults &= ~FaultFlags.ESTOP_ACTIVE
            self._ack(sink, frame)
        elif isinstance(msg, VelocityCmd):
            if self.mode == Mode.ESTOP:
                self._nack(sink, frame, ErrorCode.BAD_STATE)
                return
            self.teleop = (msg.u, msg.w)
            self.sticky_faults &= ~MOTION_CLEARS
            self.mode = Mode.TELEOP
            self._ack(sink, frame)
        elif isinstance(msg, TrackStart):
            if self.mode == Mode.ESTOP:
                self._nack(sink, frame, ErrorCode.BAD_STATE)
            else:
                self._track_start(msg)
                self._ack(sink, frame)
        elif isinstance(msg, TrackStop):
            if self.mode in (Mode.TELEOP, Mode.TRACK):
                self.mode = Mode.IDLE  # ramps to rest within the acceleration limits ...
                self.supervisor.ramp_begins()  # ... for cmd_timeout_ms at most
            self._ack(sink, frame)
        elif isinstance(msg, RefPoses):
            code, bad = self.refbuf.push(msg)
            if code == ErrorCode.OK:
                self._ack(sink, frame)
            else:
                self._nack(sink, frame, code, bad)
        elif isinstance(msg, ParamGet):
            if msg.id == PARAM_ID_ALL:
                for spec in PARAMS:
                    sink(self._param_value(spec.id))
            elif msg.id not in PARAMS_BY_ID:
                self._nack(sink, frame, ErrorCode.UNKNOWN_PARAM, msg.id)
            else:
                sink(self._param_value(msg.id))
        elif isinstance(msg, ParamSet):
            check = param_check_code(msg.id, msg.value)
            if check != ErrorCode.OK:
                self._nack(sink, frame, check, msg.id)
                return
            spec = PARAMS_BY_ID[msg.id]
            moving = self.mode in (Mode.TELEOP, Mode.TRACK) or self.wheels_active
            if spec.read_only or (spec.locked_while_moving and moving):
                self._nack(sink, frame, ErrorCode.BAD_STATE, msg.id)
                return
            self.params[spec.name] = float(msg.value)
            if self.proposed is not None:  # the C reads the table every step: rebuild, keep the MRAC's memory
                memory = self.proposed.mrac
                self.proposed = make_proposed(self.params, self.network, self.options, self.lqr_q)
                self.proposed.mrac = memory
            self.supervisor.set_timeout(int(self.params["cmd_timeout_ms"]))
            sink(self._param_value(msg.id))

    def _track_start(self, msg: TrackStart) -> None:
        self.track = msg
        self.track_step = 0
        self.track_end_step = NO_END_STEP
        if msg.duration > 0:
            self.track_end_step = int(math.ceil(msg.duration * self.clock.rate_hz - 1e-3))
        o = self.odometry
        self.odometry = OdometryState.start(-self.params["a"], 0.0, 0.0, o.counts_left, o.counts_right)
        self.sticky_faults &= ~MOTION_CLEARS
        self.mode = Mode.TRACK
        self.proposed = make_proposed(self.params, self.network, self.options, self.lqr_q) if msg.controller == Controller.PROPOSED else None

    # -- the control step ------------------------------------------------------------------
    def _track_command(self) -> tuple[float, float] | None:
        if self.track_step >= self.track_end_step:
            return None
        tau = self.track.t_offset + self.track_step * self.control_period
        if self.track.path == PathKind.STREAMED:
            status, (x_ref, y_ref, x_ref_dot, y_ref_dot) = self.refbuf.sample(tau)
            if status == RefStatus.ENDED:
                return None
            if status != RefStatus.OK:
                self.sticky_faults |= FaultFlags.REF_UNDERRUN
            self.psi_ref = math.atan2(y_ref_dot, x_ref_dot)
        else:
            x_ref, y_ref, x_ref_dot, y_ref_dot, self.psi_ref = track_reference(self.track, tau)
        self.x_ref, self.y_ref = x_ref, y_ref
        p = self.params
        x_h, y_h = self.odometry.point_h(p["a"])
        psi = float(self.odometry.psi)
        self.track_step += 1
        if self.proposed is not None:
            from ..controllers.base import Observation
            from ..trajectories import Reference
            one = lambda v: np.array([float(v)])  # noqa: E731
            self.proposed.set_previous_command(*self.limiter_prev)
            cmd = self.proposed.step(tau, Observation(one(x_h), one(y_h), one(psi), one(0.0), one(0.0)),
                                     Reference(one(tau), one(x_ref), one(y_ref), one(x_ref_dot), one(y_ref_dot), one(0.0),
                                               one(0.0)), self.control_period)
            d = cmd.diagnostics
            self.kx_used, self.ky_used = float(d["kx"][0]), float(d["ky"][0])
            self.beta_norm, self.mrac_error = float(d["beta_norm"][0]), float(d["mrac_error"][0])
            self.proposed_pending = True
            return float(cmd.u[0]), float(cmd.w[0])
        u, w = kinematic_law(x_ref - float(x_h), y_ref - float(y_h), psi, x_ref_dot, y_ref_dot, p["kx"], p["ky"], p["lx"], p["ly"],
                             p["a"])
        self.kx_used, self.ky_used = p["kx"], p["ky"]
        return float(u), float(w)

    def _emit_reports(self, sink: Sink) -> None:
        faults = self.sticky_faults | self.report_faults
        if self.link_errors_total != self.link_errors_reported:
            faults |= FaultFlags.LINK_ERRORS
        if self.link_rejected_total != self.link_rejected_reported:
            faults |= FaultFlags.AUTH_REJECTED
        time_ms = (self.time_us // 1000) & 0xFFFFFFFF
        tracking = self.mode == Mode.TRACK
        o = self.odometry
        sink(Telemetry(time_ms=time_ms, x_c=float(o.x_c), y_c=float(o.y_c), psi=float(o.psi),
                       x_ref=self.x_ref if tracking else 0.0, y_ref=self.y_ref if tracking else 0.0,
                       psi_ref=self.psi_ref if tracking else 0.0, u_cmd=self.limited[0], w_cmd=self.limited[1],
                       wheel_l=self.measured_wheels[0], wheel_r=self.measured_wheels[1], kx=self.kx_used,
                       ky=self.ky_used, beta_norm=self.beta_norm,
                       mrac_error=self.mrac_error, step_time_us=min(self.step_time_us, 0xFFFFFFFF),
                       fault_flags=int(faults), mode=int(self.mode), link_rejected=self.link_rejected_total))
        if self.control_count % self.heartbeat_every == 0:
            sink(Heartbeat(uptime_ms=time_ms, fault_flags=int(faults), mode=int(self.mode)))
        self.report_faults = FaultFlags(0)
        self.link_errors_reported = self.link_errors_total
        self.link_rejected_reported = self.link_rejected_total

    def _control_step(self, sink: Sink) -> None:
        cmd = (0.0, 0.0)
        self.proposed_pending = False
        if self.mode == Mode.TELEOP:
            cmd = self.teleop
        elif self.mode == Mode.TRACK:
            tracked = self._track_command()
            if tracked is None:
                self.mode = Mode.IDLE  # end of the path: ramp to rest ...
                self.supervisor.ramp_begins()  # ... for cmd_timeout_ms at most
            else:
                cmd = tracked
        o = self.odometry
        fault = check_command(cmd[0], cmd[1], float(o.x_c), float(o.y_c), float(o.psi))
        if fault:
            self._stop_on_fault(fault)
        elif self.mode == Mode.ESTOP:
            self._stop_wheels_now()
        else:
            p = self.params
            u_speed = min(max(cmd[0], -p["u_max"]), p["u_max"])
            w_speed = min(max(cmd[1], -p["w_max"]), p["w_max"])
            if u_speed != cmd[0] or w_speed != cmd[1]:
                self.report_faults |= FaultFlags.SPEED_LIMITED
            # 0 disables an acceleration limit (wmr.toml), as inf does for control_law
            limits = Limits(p["u_max"], p["w_max"], p["du_max"] or math.inf, p["dw_max"] or math.inf)
            u, w = limit_command(np.float64(cmd[0]), np.float64(cmd[1]), np.float64(self.limiter_prev[0]),
                                 np.float64(self.limiter_prev[1]), limits, self.control_period)
            self.limited = self.limiter_prev = (float(u), float(w))
            if self.limited[0] != u_speed or self.limited[1] != w_speed:
                self.report_faults |= FaultFlags.ACCEL_LIMITED
            if self.proposed_pending:
                fault = check_adaptation(self.beta_norm, self.proposed.design.gains.beta_max)
                if fault:
                    self._stop_on_fault(fault)  # this tick's duties are 0
                    self._emit_reports(sink)
                    self.control_count += 1
                    return
            left, right = wheel_speeds(self.limited[0], self.limited[1], self._geometry())
            self.wheel_targets = (float(left), float(right))
            active = self.mode in (Mode.TELEOP, Mode.TRACK) or self.limited != (0.0, 0.0)
            if active and not self.wheels_active:
                self.pd = PDState.reset((2,))
            self.wheels_active = active
        self._emit_reports(sink)
        self.control_count += 1

    # -- the base tick ---------------------------------------------------------------------
    def base_tick(self, time_us: int, enc_left: int, enc_right: int, sink: Sink) -> tuple[float, float]:
        """One base tick (docs/firmware-app.md): odometry, failsafe, control step, wheel PD; returns duties."""
        self.time_us = int(time_us)
        p = self.params
        if not self.odometry_primed:
            o = self.odometry
            self.odometry = OdometryState.start(o.x_c, o.y_c, o.psi, enc_left, enc_right)
            self.odometry_primed = True
            self.measured = (0.0, 0.0)
        else:
            config = EncoderConfig(self._geometry(), float(p["counts_per_rev"]))
            self.odometry, u_m, w_m = odometry_step(self.odometry, config, enc_left, enc_right, self.base_period)
            self.measured = (float(u_m), float(w_m))
        left, right = wheel_speeds(self.measured[0], self.measured[1], self._geometry())
        self.measured_wheels = (float(left), float(right))

        moving = self.mode in (Mode.TELEOP, Mode.TRACK) or self.wheels_active
        ramping = self.mode == Mode.IDLE and self.wheels_active
        verdict = self.supervisor.tick(moving, ramping)
        if verdict == Verdict.LINK_LOST:
            if self.mode != Mode.ESTOP:
                self.mode = Mode.IDLE
            self.sticky_faults |= FaultFlags.CMD_TIMEOUT
            self._stop_wheels_now()
        elif verdict == Verdict.RAMP_OVER:
            self._stop_wheels_now()

        if self.base_count % self.ticks_per_control == 0:
            self._control_step(sink)

        if self.mode == Mode.ESTOP or not self.wheels_active:
            self.pd = PDState.reset((2,))
            self.duties = (0.0, 0.0)
        else:
            gains = PDGains(p["pd_kff"], p["pd_kp"], p["pd_kd"], self.base_period)
            duty, self.pd = pd_step(self.pd, gains, np.array(self.wheel_targets), np.array(self.measured_wheels))
            self.duties = (float(duty[0]), float(duty[1]))
            if abs(self.duties[0]) >= 1.0 or abs(self.duties[1]) >= 1.0:
                self.report_faults |= FaultFlags.DUTY_SATURATED
        self.base_count += 1
        return self.duties


# ---- the target loop (app_main.c, HIL io mode) --------------------------------------------------

class _FdOut:
    """Frames to a non-blocking fd through a bounded transmit buffer (the native port's 8 KB ring):
    whole frames or nothing, so a peer that stops reading costs frames, never a stall."""

    CAPACITY = 8192

    def __init__(self, fd: int) -> None:
        self.fd, self.seq, self.dropped = fd, 0, 0
        self.pending = bytearray()

    def flush(self) -> None:
        while self.pending:
            try:
                n = os.write(self.fd, self.pending)
            except BlockingIOError:
                return
            except OSError:  # the peer is gone: nothing will be read any more
                self.pending.clear()
                return
            del self.pending[:n]

    def send(self, msg: Message) -> None:
        data = encode_frame(msg, self.seq)
        if len(self.pending) + len(data) > self.CAPACITY:
            self.flush()
            if len(self.pending) + len(data) > self.CAPACITY:
                self.dropped += 1
                return
        self.seq = (self.seq + 1) & 0xFF
        self.pending += data
        self.flush()


class PythonFirmware:
    """The twin as a process would run it: `serve(stop_event)` until stopped or the HIL peer hangs up."""

    def __init__(self, link_fd: int, hil_fd: int, pd_rate_hz: int, params: dict[str, float] | None = None,
                 build_id: str = BUILD_ID, watchdog_reset: bool = False, network=None,  # type: ignore[no-untyped-def]
                 options=None, clock: ControlClock | None = None, lqr_q=None) -> None:
        self.app = FirmwareApp(pd_rate_hz, params, build_id, watchdog_reset, network, options, clock, lqr_q)
        self.link_fd, self.hil_fd = link_fd, hil_fd
        self.link_decoder, self.hil_decoder = FrameDecoder(), FrameDecoder()
        self.link_out, self.hil_out = _FdOut(link_fd), _FdOut(hil_fd)
        self.link_open = True
        self.sampled = False  # a HIL_SENSOR came since the serve loop last looked
        # the signed-link gate (app/control/link_gate.c), its rules the host's own twin of
        # crypto/wmr_link_auth.c (signing/link_auth.py); the key is provisioned over the HIL port
        # (KEY_SET) and kept in memory: the twin has no storage, so this "boot" is epoch 0
        self.auth = LinkAuth(KeyBlock(None), fresh_epoch=False)
        self.unsigned_stops = 0  # unsigned ESTOP ENGAGEs acted on while a key is set
        for fd in (link_fd, hil_fd):
            os.set_blocking(fd, False)

    def _errors(self) -> int:
        s = self.link_decoder.stats
        return s.crc_errors + s.malformed + s.unknown_msg + s.version_errors

    def poll_link(self) -> None:
        while self.link_open:
            data = read_available(self.link_fd)
            if data is None:
                self.link_open = False
                return
            if not data:
                return
            for frame in self.link_decoder.feed(data):
                if self._gate(frame):
                    # with a key set only a verified frame shows the real host is there
                    proves_host = self.auth.block.key is None or frame.trailer is not None
                    self.app.handle(frame, self.link_out.send, proves_host)
            self.app.link_errors_total = self._errors()

    def _gate(self, frame: Frame) -> bool:
        """link_gate.c's wmr_link_gate_link_frame: whether the app acts on the frame."""
        msg = frame.message
        result = self._judge(frame)
        self.app.link_rejected_total = self.auth.dropped()
        if result != AuthResult.PASS:
            if msg.DIRECTION == "host_to_fw" and self.auth.notice(int(time.monotonic() * 1000)):
                error = ErrorCode.SIGNATURE_REQUIRED if result == AuthResult.DROP_UNSIGNED else ErrorCode.BAD_SIGNATURE
                self.link_out.send(Nack(acked_msg_id=frame.msg_id, acked_seq=frame.seq, error=int(error),
                                        detail=int(result)))
            return False
        if isinstance(msg, LinkStatusRequest):
            self.link_out.send(self._link_status(msg.link_id, StatusPort.LINK))
            return False
        return True

    def _judge(self, frame: Frame) -> AuthResult:
        """link_gate.c's judge: an unsigned frame the definition lets through (ESTOP ENGAGE) is judged
        as a query, and counted when acted on with a key set; a trailer is always verified."""
        msg = frame.message
        unsigned_ok = msg.SIGNED and frame.trailer is None and not signature_required(msg)
        result = self.auth.check(msg.SIGNED and not unsigned_ok, frame.body, frame.trailer)
        if result == AuthResult.PASS and unsigned_ok and self.auth.block.key is not None:
            self.unsigned_stops = min(self.unsigned_stops + 1, 0xFFFFFFFF)
        return result

    def _link_status(self, link_id: int, port: StatusPort) -> LinkStatus:
        return LinkStatus(link_id=link_id, key_state=self.auth.key_state(), epoch=self.auth.block.epoch,
                          last_counter=self.auth.last_counter(link_id), rejected=self.auth.dropped(),
                          unsigned_stops=self.unsigned_stops, port=port)

    def _debug_frame(self, frame: Frame) -> None:
        """link_gate.c's wmr_link_gate_debug_frame: provisioning on the HIL (debug) port."""
        msg = frame.message
        if msg.DIRECTION != "host_to_fw" or "hil" not in msg.PORTS:
            return  # not for the debug port (poll_hil has taken its HilSensor)
        reply = self.hil_out.send
        result = self._judge(frame)
        if result != AuthResult.PASS:
            error = ErrorCode.SIGNATURE_REQUIRED if result == AuthResult.DROP_UNSIGNED else ErrorCode.BAD_SIGNATURE
            reply(Nack(acked_msg_id=frame.msg_id, acked_seq=frame.seq, error=int(error), detail=int(result)))
            return
        code, bad_field = validate_code(msg)
        if code != ErrorCode.OK:
            reply(Nack(acked_msg_id=frame.msg_id, acked_seq=frame.seq, error=int(ErrorCode.BAD_MESSAGE),
                       detail=bad_field))
            return
        if isinstance(msg, LinkStatusRequest):
            reply(self._link_status(msg.link_id, StatusPort.DEBUG))
            return
        if not isinstance(msg, KeySet):
            return  # a debug-port message this firmware has no handler for
        app = self.app
        at_rest = not msg.AT_REST or (app.mode in (Mode.IDLE, Mode.ESTOP) and not app.wheels_active)
        new_key = bytes(msg.key) if msg.action == KeyAction.SET else None
        done = self.auth.provision(new_key, at_rest, frame.trailer is not None)
        error = {ProvisionResult.DONE: ErrorCode.OK, ProvisionResult.MOVING: ErrorCode.BAD_STATE,
                 ProvisionResult.UNSIGNED: ErrorCode.SIGNATURE_REQUIRED}.get(done, ErrorCode.BAD_RANGE)
        if error == ErrorCode.OK:
            reply(Ack(acked_msg_id=frame.msg_id, acked_seq=frame.seq))
        else:
            reply(Nack(acked_msg_id=frame.msg_id, acked_seq=frame.seq, error=int(error),
                       detail=1 if error == ErrorCode.BAD_RANGE else 0))

    def poll_hil(self) -> bool:
        """False when the emulator hung up."""
        data = read_available(self.hil_fd)
        if data is None:
            return False
        for frame in self.hil_decoder.feed(data):
            msg = frame.message
            if not isinstance(msg, HilSensor):
                self._debug_frame(frame)
                continue
            self.sampled = True
            self.poll_link()  # link frames that arrived before this sample act before its tick
            steps_before = self.app.control_count
            start = time.perf_counter_ns()
            duty_left, duty_right = self.app.base_tick(msg.time_us, msg.enc_left, msg.enc_right, self.link_out.send)
            if self.app.control_count != steps_before:
                took = (time.perf_counter_ns() - start) // 1000
                self.app.step_time_us = int(took)
                if took > 1_000_000 // self.app.clock.rate_hz:
                    self.app.report_faults |= FaultFlags.STEP_OVERRUN
            self.hil_out.send(HilActuator(tick=msg.tick, duty_left=duty_left, duty_right=duty_right))
        return True

    def serve(self, stop_event: threading.Event) -> None:
        hil_alive = time.monotonic()  # the last sample, or the last moment at rest (app_main.c)
        while not stop_event.is_set():
            now = time.monotonic()
            if self.sampled or not self.app.may_move():
                hil_alive = now
            elif now - hil_alive >= HIL_SAMPLE_TIMEOUT_S:
                self.app.hil_timeout(self.link_out.send)
            self.sampled = False
            fds = [self.hil_fd] + ([self.link_fd] if self.link_open else [])
            outs = [o.fd for o in (self.link_out, self.hil_out) if o.pending]
            try:
                ready, writable, _ = select.select(fds, outs, [], 0.05)
            except (OSError, ValueError):
                return
            for out in (self.link_out, self.hil_out):
                if out.fd in writable:
                    out.flush()
            if self.link_fd in ready:
                self.poll_link()
            if self.hil_fd in ready and not self.poll_hil():
                return
