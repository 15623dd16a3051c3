#!/usr/bin/env python3
"""Issue 18's must-show: `host-tool track PATH --robot R --controller C` on the emulated robot of
every shipped robot file, each robot's own build (fil/controller_build.py: its network for
`proposed`, its baseline tuning for `kinematic`), printed as the README's table. A robot the
firmware refuses gets the refusal's one line. IAE and errors are deterministic (lockstep).

    tools/track_table.py [--path circle] [--emulator native|qemu] [--robots R,R] [--controllers C,C]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HOST_TOOL = ROOT / ".venv" / "bin" / "host-tool"
CONTROLLERS = ("proposed", "proposed-paper", "kinematic")


def track(path: str, robot: str, controller: str, emulator: str) -> dict | str:
    proc = subprocess.run([str(HOST_TOOL), "track", path, "--robot", robot, "--controller", controller,
                           "--emulator", emulator, "--json", "--quiet"], capture_output=True, text=True)
    if proc.returncode != 0:
        return proc.stderr.strip().splitlines()[-1]
    return json.loads(proc.stdout)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--path", default="circle")
    parser.add_argument("--emulator", default="native", choices=("native", "qemu"))
    parser.add_argument("--robots", default=None)
    parser.add_argument("--controllers", default=",".join(CONTROLLERS))
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT / "host"))
    from wmrfil.robots import builtin_names
    robots = args.robots.split(",") if args.robots else builtin_names()
    controllers = args.controllers.split(",")
    print(f"`host-tool track {args.path} --robot R --controller C --emulator {args.emulator}`\n")
    print("| robot | emulated as | controller | IAE | final [m] | last-10-s RMS [m] | effort |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    from wmrfil.robots import load_robot
    for robot in robots:
        rf = load_robot(robot)
        kind = "eq. 12 (identified)" if rf.eq12_level else "motor level"
        rows = {c: track(args.path, robot, c, args.emulator) for c in controllers}
        refused = [r for r in rows.values() if isinstance(r, str)]
        if refused:
            print(f"| {robot} | refused | all | `{refused[0]}` | | | |")
            continue
        best = min(r["iae"] for r in rows.values())  # type: ignore[index]
        for c, r in rows.items():
            assert isinstance(r, dict)
            iae = f"**{r['iae']:.3f}**" if r["iae"] == best else f"{r['iae']:.3f}"
            print(f"| {robot} | {kind} | {c} | {iae} | {r['final_error_m']:.4f} | {r['rms_last10_m']:.4f} | "
                  f"{r['control_effort']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
