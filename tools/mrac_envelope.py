#!/usr/bin/env python3
"""Measure where the firmware's PROPOSED controller stops tracking as the MRAC rate gamma (or the
wheel PD gain kp) grows: the measurement behind the safe envelopes of protocol/wmr.toml
(docs/controller.md, "Safe parameter envelopes").

The Python twin of the firmware (bit-for-bit the C's contract, tests/app) on the motor-level
plant of the emulated robot, in lockstep, with the parameter set directly (outside the
envelope PARAM_SET would refuse). Prints one markdown row per value:

    .venv/bin/python tools/mrac_envelope.py [--param mrac_gamma] [--values 0,5,10,20] [--duration 60]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "host"))

from wmrfil.fil.motor_plant import MotorLevelPlant, MotorPlantState, MotorRobotParams  # noqa: E402
from wmrfil.fil.reference_firmware import FirmwareApp  # noqa: E402
from wmrfil.protocol import (Controller, FaultFlags, Frame, HostHeartbeat, Mode, PathKind, Telemetry,  # noqa: E402
                             TrackStart)

PATHS = {"circle": dict(path=int(PathKind.CIRCLE), scale=1.0, rate=1.0),
         "lemniscate": dict(path=int(PathKind.LEMNISCATE), scale=1.0, rate=1.0)}


def run(path: str, param: str, value: float, duration: float) -> dict[str, float]:
    app = FirmwareApp(pd_rate_hz=10)
    app.params[param] = float(value)
    plant_params = MotorRobotParams()
    plant = MotorLevelPlant(plant_params, None, MotorPlantState(x=-plant_params.a))
    out: list[Telemetry] = []
    sink = lambda m: out.append(m) if isinstance(m, Telemetry) else None  # noqa: E731
    start = TrackStart(controller=int(Controller.PROPOSED), duration=duration, **PATHS[path])
    app.handle(Frame(1, 0, start.MSG_ID, b"", start), lambda m: None)
    errors, saturated, beta, aborted_at = [], 0, 0.0, math.nan
    for k in range(int(round(duration * 10))):
        hb = HostHeartbeat(mode=int(Mode.TRACK))
        app.handle(Frame(1, 0, hb.MSG_ID, b"", hb), lambda m: None)
        duties = app.base_tick(k * 100_000, *plant.encoder_counts(), sink)
        plant.advance(*duties, 0.1)
        tm = out[-1]
        if tm.mode != Mode.TRACK:
            aborted_at = k / 10
            break
        hx, hy = plant.point_h()
        errors.append(math.hypot(tm.x_ref - hx, tm.y_ref - hy))
        saturated += bool(tm.fault_flags & FaultFlags.SPEED_LIMITED)
        beta = max(beta, tm.beta_norm) if math.isfinite(tm.beta_norm) else math.inf
    n = max(1, len(errors))
    return {"mean_error": sum(errors) / n, "last_10s": sum(errors[-100:]) / max(1, len(errors[-100:])),
            "saturated": saturated / n, "beta_max": beta, "aborted_at": aborted_at}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--param", default="mrac_gamma")
    ap.add_argument("--values", default="0,2,5,10,15,20,30,50,200")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--paths", default="circle,lemniscate")
    args = ap.parse_args()
    print(f"| path | {args.param} | mean error [m] | last 10 s [m] | commands speed-limited | max beta norm | left TRACK at |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for path in args.paths.split(","):
        for value in (float(v) for v in args.values.split(",")):
            r = run(path, args.param, value, args.duration)
            left = "" if math.isnan(r["aborted_at"]) else f"{r['aborted_at']:.1f} s"
            print(f"| {path} | {value:g} | {r['mean_error']:.3f} | {r['last_10s']:.3f} | {100 * r['saturated']:.0f} % | "
                  f"{r['beta_max']:.3g} | {left} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
