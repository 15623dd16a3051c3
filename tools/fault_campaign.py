#!/usr/bin/env python3
"""Issue 12's fault campaign, measured: the tables of docs/firmware-app.md ("Fault campaign").

    .venv/bin/python tools/fault_campaign.py [--emulator native|qemu]

Noise rate vs loss (host-to-firmware frames the firmware saw intact, and the track's outcome),
the time from the last valid host frame to rest per fault (the host also vanishing mid-path),
and the parameters the firmware refuses (asked over the link of the emulated robot)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "host"))

from wmrfil.fil.emulated_robot import EmulatedRobot  # noqa: E402
from wmrfil.fil.fault_campaign import run_faulty_track  # noqa: E402
from wmrfil.fil.faults import BASE_PERIOD_S, Fault  # noqa: E402
from wmrfil.fil.reference_firmware import compiled_robot_params  # noqa: E402
from wmrfil.errors import WmrError  # noqa: E402
from wmrfil.link import Link  # noqa: E402
from wmrfil.protocol import Ack, ErrorCode, Nack, ParamSet, TrackStart, lookup_param  # noqa: E402
from wmrfil.track import plan_track  # noqa: E402

NOISE_RATES = (10.0, 100.0, 300.0, 1000.0, 3000.0)
FAULTS = (Fault("none"), Fault("echo"), Fault("noise", rate=100.0), Fault("drop", rate=0.3),
          Fault("duplicate", rate=0.3), Fault("delay", rate=0.3, delay_ticks=3), Fault("reorder", rate=0.3),
          Fault("partial", rate=0.3), Fault("silence", after_ticks=30), Fault("silence", after_ticks=30, echo=True))
REFUSED = (("cmd_timeout_ms", 60000.0), ("cmd_timeout_ms", 501.0), ("mrac_gamma", 20.0), ("mrac_gamma", 1000.0),
           ("mrac_sigma", 100.0), ("pd_kp", 0.2), ("pd_kd", 0.01), ("param_storage", 1.0))
LOCKED_IN_TRACK = ("cmd_timeout_ms", "mrac_gamma", "du_max", "u_max", "pd_kp", "a", "counts_per_rev")


def outcome(run) -> str:  # type: ignore[no-untyped-def]
    return f"failed ({run.steps} of 80 steps): {run.failure.split(': ', 1)[-1]}" if run.failure else \
        f"completed, IAE {run.metrics.iae:.3f}"


def name(f: Fault) -> str:
    text = f.kind + (f" {f.rate:g}" + (" B/s" if f.kind == "noise" else "") if f.rate else "")
    text += f" from {f.after_ticks * BASE_PERIOD_S:g} s" if f.after_ticks else ""
    return text + (" + echo" if f.echo else "")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--emulator", "--target", dest="target", default="native", choices=["native", "qemu", "python"])
    target = ap.parse_args().target

    print(f"Noise on the host-to-firmware direction ({target}, 8 s circle, kinematic law):\n")
    print("| noise | host frames | seen intact | lost | track |")
    print("| --- | --- | --- | --- | --- |")
    for fault in [Fault("noise", rate=rate) for rate in NOISE_RATES] + \
            [Fault("noise", rate=rate, between_frames=True) for rate in (1000.0, 11520.0)]:
        r = run_faulty_track(fault, target)
        lost = 1 - r.counts.forwarded_intact / max(1, r.counts.host_frames)
        where = " between frames" if fault.between_frames else ""
        print(f"| {fault.rate:g} B/s{where} | {r.counts.host_frames} | {r.counts.forwarded_intact} | {100 * lost:.1f} % | "
              f"{outcome(r)} |", flush=True)

    print(f"\nPer fault ({target}): the whole track, then the host vanishing at 4 s on top of the fault:\n")
    print("| fault | track | at rest after the last valid host frame | host gone at 4 s: at rest after it "
          "| ... after the host wrote it |")
    print("| --- | --- | --- | --- | --- |")
    for f in FAULTS:
        r = run_faulty_track(f, target)
        g = run_faulty_track(f, target, host_leaves_at=40)
        print(f"| {name(f)} | {outcome(r)} | {r.stop_after_s:.1f} s | {g.stop_after_s:.1f} s | "
              f"{g.stop_after_write_s:.1f} s |", flush=True)

    print("\nPARAM_SET the firmware refuses (its answers over the emulated robot's link):\n")
    print("| parameter | value | answer |")
    print("| --- | --- | --- |")
    with EmulatedRobot(target=target) as robot, Link(robot.link_path) as link:
        for pname, value in REFUSED:
            print(f"| {pname} | {value:g} | {answer(link, pname, value)} |")
        start: TrackStart = plan_track("circle", "kinematic", 30.0).start
        link.request(start, (), "TRACK_START")
        robot.step(1)
        booted = compiled_robot_params()  # a robot parameter's default is the robot file's
        for pname in LOCKED_IN_TRACK:
            spec = lookup_param(pname)
            value = spec.default if spec.default is not None else booted[pname]
            print(f"| {pname} (in TRACK) | {value:g} | {answer(link, pname, value)} |")
    return 0


def answer(link: Link, pname: str, value: float) -> str:
    spec = lookup_param(pname)
    seq = link.send(ParamSet(id=spec.id, value=value))
    reply = link.wait_for(lambda m: isinstance(m, (Ack, Nack)) and m.acked_seq == seq or
                          (not isinstance(m, (Ack, Nack)) and getattr(m, "id", None) == spec.id), 2.0)
    if isinstance(reply, Nack):
        return f"NACK {ErrorCode(reply.error).name}"
    return "accepted" if reply is not None else "no answer"


if __name__ == "__main__":
    try:
        sys.exit(main())
    except WmrError as exc:
        print(f"fault_campaign: {exc}", file=sys.stderr)
        sys.exit(2)
