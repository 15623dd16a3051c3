#!/usr/bin/env python3
"""Measure where the firmware's PROPOSED controller stops tracking as the MRAC rate gamma (or the
wheel PD gain kp) grows: the measurement behind the safe envelopes of protocol/wmr.toml
(docs/controller.md, "Safe parameter envelopes"), on every shipped robot.

The Python twin of the firmware (bit-for-bit the C's contract, tests/app), configured for the
robot (its firmware parameters and wheel-loop rate, as the emulated robot is), with the parameter
set directly (outside the envelope PARAM_SET would refuse), in lockstep with the robot's plant: the
motor-level plant of the emulator when the robot file has [body], [motor] and [wheel_loop]; else
(a robot that can be simulated, not emulated) eq. 12 with the file's alpha, driven by the twin's
limited command, its encoders counting the wheel angles. Prints one markdown row per value:

    .venv/bin/python tools/mrac_envelope.py [--robots all|table2,cart] [--param mrac_gamma]
        [--values 0,5,10,20] [--duration 60] [--paths circle,lemniscate] [--control-rate 10|100]

With --control-rate the twin runs that control rate (as the firmware built with that CONTROL_RATE_HZ)
and its wheel loop at least as fast (fil/emulated_robot.py pd_rate_for), as the emulated robot would.
"""
from __future__ import annotations

import argparse
import math
import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "host"))

from wmrfil.fil.motor_plant import MotorLevelPlant, MotorPlantState, MotorRobotParams  # noqa: E402
from wmrfil.fil.reference_firmware import FirmwareApp  # noqa: E402
from wmrfil.protocol import (Controller, FaultFlags, Frame, HostHeartbeat, Mode, PathKind, Telemetry,  # noqa: E402
                             TrackStart)
from wmrfil.control_clock import ControlClock  # noqa: E402
from wmrfil.protocol.messages import CONTROL_RATES_HZ  # noqa: E402
from wmrfil.robots import Robot, builtin_names, load_robot  # noqa: E402
from wmrfil.sim import Plant, SimConfig  # noqa: E402
from wmrfil.trajectories import Circle  # noqa: E402
from wmrfil.wheels import WheelGeometry, wheel_speeds  # noqa: E402

import numpy as np  # noqa: E402

PATHS = {"circle": dict(path=int(PathKind.CIRCLE), scale=1.0, rate=1.0),
         "lemniscate": dict(path=int(PathKind.LEMNISCATE), scale=1.0, rate=1.0)}


class Eq12Plant:
    """A robot file's eq. 12 dynamics (alpha) behind encoders: what the twin drives when the robot
    has no motor model. The command is the twin's limited (u, w) of the step, held over Ts."""

    SUBSTEP = 0.02

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        params = robot.params()
        config = SimConfig(trajectory=Circle(), robot=params, control_period=self.SUBSTEP, plant_step=self.SUBSTEP)
        self.plant = Plant(config)
        self.state = np.zeros((1, 5))  # h at the origin, heading +x, at rest (as TRACK_START puts it)
        self.geometry = WheelGeometry(robot.wheel_radius, robot.track)
        self.angles = [0.0, 0.0]
        self.t = 0.0

    def encoder_counts(self) -> tuple[int, int]:
        cpr = self.robot.counts_per_rev
        return tuple(int(math.floor(angle / (2 * math.pi) * cpr)) & 0xFFFFFFFF for angle in self.angles)  # type: ignore[return-value]

    def advance_command(self, u: float, w: float, seconds: float) -> None:
        n = max(1, int(round(seconds / self.SUBSTEP)))
        h = seconds / n  # at most SUBSTEP (one substep of 10 ms at 100 Hz)
        for _ in range(n):
            before = wheel_speeds(self.state[0, 3], self.state[0, 4], self.geometry)
            self.state = self.plant.advance(self.state, np.array([[u, w]]), self.t, h)
            after = wheel_speeds(self.state[0, 3], self.state[0, 4], self.geometry)
            for i in range(2):  # trapezoid on the wheel speeds of the substep
                self.angles[i] += 0.5 * (float(before[i]) + float(after[i])) * h
            self.t += h

    def point_h(self) -> tuple[float, float]:
        return float(self.state[0, 0]), float(self.state[0, 1])


def configured_twin(robot: Robot, pd_rate_hz: int, clock: ControlClock | None = None) -> FirmwareApp:
    """The firmware exported for the robot: its parameters set as the emulated robot's are."""
    app = FirmwareApp(pd_rate_hz=pd_rate_hz, clock=clock)
    for name, value in robot.firmware_params().items():
        app.params[name] = float(struct.unpack("<f", struct.pack("<f", value))[0])
    return app


def run(robot: Robot, path: str, param: str, value: float, duration: float,
        clock: ControlClock | None = None) -> dict[str, float | str]:
    clock = clock or ControlClock.default()
    emulated = robot.emulatable
    own = int(robot.wheel_loop.rate_hz) if emulated and robot.wheel_loop else clock.rate_hz
    pd_rate = max(own, clock.rate_hz)
    app = configured_twin(robot, pd_rate, clock)
    app.params[param] = float(value)
    plant: MotorLevelPlant | Eq12Plant
    if emulated:
        plant_params: MotorRobotParams = robot.motor_robot()
        plant = MotorLevelPlant(plant_params, None, MotorPlantState(x_c=-plant_params.a))
    else:
        plant = Eq12Plant(robot)
    out: list[Telemetry] = []
    sink = lambda m: out.append(m) if isinstance(m, Telemetry) else None  # noqa: E731
    start = TrackStart(controller=int(Controller.PROPOSED), duration=duration, **PATHS[path])
    app.handle(Frame(1, 0, start.MSG_ID, b"", start), lambda m: None)
    errors, saturated, beta, aborted_at, reason = [], 0, 0.0, math.nan, ""
    ticks, tb = app.ticks_per_control, app.base_period
    rate = clock.rate_hz
    for k in range(clock.steps(duration)):
        hb = HostHeartbeat(mode=int(Mode.TRACK))
        app.handle(Frame(1, 0, hb.MSG_ID, b"", hb), lambda m: None)
        for j in range(ticks):
            duties = app.base_tick(round((k * ticks + j) * tb * 1e6), *plant.encoder_counts(), sink)
            if isinstance(plant, MotorLevelPlant):
                plant.advance(*duties, tb)
        tm = out[-1]
        if isinstance(plant, Eq12Plant):
            plant.advance_command(tm.u_cmd, tm.w_cmd, clock.period_s)
        if tm.mode != Mode.TRACK:
            aborted_at = k / rate
            why = FaultFlags(tm.fault_flags) & (FaultFlags.CONTROL_ENVELOPE | FaultFlags.NONFINITE_STATE)
            reason = why.name or "?"
            break
        hx, hy = plant.point_h()
        errors.append(math.hypot(tm.x_ref - hx, tm.y_ref - hy))
        saturated += bool(tm.fault_flags & FaultFlags.SPEED_LIMITED)
        beta = max(beta, tm.beta_norm) if math.isfinite(tm.beta_norm) else math.inf
    n = max(1, len(errors))
    last = errors[-10 * rate:]
    return {"mean_error": sum(errors) / n, "last_10s": sum(last) / max(1, len(last)),
            "saturated": saturated / n, "beta_max": beta, "aborted_at": aborted_at, "reason": reason}  # type: ignore[dict-item]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="all", help="comma-separated shipped robot names or files (default: all)")
    ap.add_argument("--param", default="mrac_gamma")
    ap.add_argument("--values", default="0,2,5,10,15,20,30,50,200")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--paths", default="circle,lemniscate")
    ap.add_argument("--control-rate", type=int, choices=CONTROL_RATES_HZ, default=None)
    args = ap.parse_args()
    clock = ControlClock.of_rate(args.control_rate)
    names = builtin_names() if args.robots == "all" else args.robots.split(",")
    print(f"| robot | plant | path | {args.param} | mean error [m] | last 10 s [m] | commands speed-limited "
          "| max beta norm | left TRACK at |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for robot in (load_robot(name) for name in names):
        kind = (f"motor, PD {max(robot.wheel_loop.rate_hz, clock.rate_hz):g} Hz" if robot.emulatable and robot.wheel_loop
                else "eq. 12") + f", control {clock.rate_hz} Hz"
        for path in args.paths.split(","):
            for value in (float(v) for v in args.values.split(",")):
                r = run(robot, path, args.param, value, args.duration, clock)
                left = "" if math.isnan(r["aborted_at"]) else f"{r['aborted_at']:.1f} s ({r['reason']})"
                print(f"| {robot.name} | {kind} | {path} | {value:g} | {r['mean_error']:.3f} | {r['last_10s']:.3f} | "
                      f"{100 * r['saturated']:.0f} % | {r['beta_max']:.3g} | {left} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
