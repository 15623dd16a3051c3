#!/usr/bin/env python3
"""Print docs/identification.md's tables: identify run + fit on the emulated robots of three robot
files, with encoder quantisation and added wheel-speed noise; the error of each alpha against the
robot file's (eq. 13 from its body, motors and wheel loop) and the held-out NRMSE; then the same for
the motor-level constants fitted from the duties (g, c, I_e against the robot file's motor).

    .venv/bin/python tools/identify_table.py
"""
from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path

import numpy as np

from wmrfil.cli import main
from wmrfil.identify.fit import fit_log, read_identify_log
from wmrfil.identify.motor_fit import truth_of
from wmrfil.robots import load_robot

ROBOTS = ("table2", "mini", "cart")
NOISES = (0.0, 0.1, 0.3)  # rad/s on the logged wheel speeds


def main_table() -> None:
    print("| robot | wheel-speed noise [rad/s] | alpha1 | alpha2 | alpha3 | alpha4 | alpha5 | alpha6 | "
          "NRMSE left / right (held out) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    motor_rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ROBOTS:
            robot = load_robot(name)
            truth = np.array(robot.derived_alpha())
            for noise in NOISES:
                log = Path(tmp) / f"{name}-{noise}.csv"
                with contextlib.redirect_stdout(io.StringIO()):
                    assert main(["identify", "run", "--robot", name, "--noise", str(noise), "--quiet",
                                 "--log", str(log)]) == 0
                result = fit_log(read_identify_log(log), robot)
                err = (result.alpha - truth) / truth
                cells = " | ".join(f"{e:+.1%}" for e in err)
                print(f"| {name} | {noise:g} | {cells} | {result.nrmse['wheel_l']:.2%} / "
                      f"{result.nrmse['wheel_r']:.2%} |", flush=True)
                m = result.motor
                assert m is not None, result.motor_note
                motor_truth = np.array(truth_of(robot))
                errors = " | ".join(f"{(v - t) / t:+.1%} (+-{c / t:.1%})" for v, t, c in zip(m.values, motor_truth, m.ci95))
                motor_rows.append(f"| {name} | {noise:g} | {errors} | {m.nrmse['wheel_l']:.2%} / {m.nrmse['wheel_r']:.2%} |")
    print()
    print("| robot | wheel-speed noise [rad/s] | g = K_a V_s / R_a (95 % CI) | c = K_a K_b / R_a + B_e | I_e | "
          "NRMSE left / right (held out, from the duties) |")
    print("| --- | --- | --- | --- | --- | --- |")
    print("\n".join(motor_rows))


if __name__ == "__main__":
    main_table()
