#!/usr/bin/env python3
"""README "Tracking accuracy" and docs/model.md: last-10-s RMS distance error of a 30 s circle, no
disturbance, default robot, and what sets it.

0. Which part of the proposed controller leaves the error: parts switched off on the ideal plant.
1. The reference model alone (the robot held exactly on the path): the steady offset |h_m - h_ref|
   of the MRAC's Euler reference model against the control period Ts and the LQR gain K, beside
   Ts a_c / (2 |K + i w_r|) (docs/model.md derives it), and with `exact_feedforward`.
2. The closed loop: the proposed controller (paper configuration, with `exact_feedforward`, the
   improved `proposed`) and the fixed-gain kinematic law on the ideal kinematic plant, on eq. 12
   and on the emulated robot (`sim --plant emulated`, which predicts `track`) against the
   firmware's wheel-loop rate and gain.
3. What `exact_feedforward` leaves: the last-10-s RMS of longer runs (the start-up transient's
   adaptation decaying).
4. `--fil`: `track circle` (30 s) on the native build and the STM32 image under QEMU, the
   firmware as committed (the paper's Euler step) and built with the option
   (-DWMR_MRAC_DEFAULT_EXACT_FEEDFORWARD=1, into a temporary build directory), beside
   `sim --plant emulated` of the same controller.

    .venv/bin/python tools/tracking_accuracy.py [--quick] [--fil]
"""
from __future__ import annotations

import argparse
import dataclasses
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from wmrfil.controllers import make_controller
from wmrfil.controllers.mrac import MracDesign, MracGains, MracState
from wmrfil.controllers.proposed import FixedGains, ProposedController, ProposedOptions
from wmrfil.experiments import Scenario
from wmrfil.model import PlantKind
from wmrfil.protocol.messages import CONTROL_PERIOD_S
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle

WINDOW_S = 10.0
CIRCLE = Circle()


def rms_last(config: SimConfig, controller) -> float:  # type: ignore[no-untyped-def]
    sim = simulate(config, controller)
    err = sim.distance_error()[:-1, 0]
    t = sim.t[:-1]
    return float(np.sqrt(np.mean(err[t > t[-1] - WINDOW_S + 1e-9] ** 2)))


def model_offset(ts: float, k: float, exact: bool, duration: float = 30.0) -> float:
    """Steady |h_m - h_ref| of the reference model with h = h_ref (a robot exactly on the path): no
    adaptation error from the robot, only the model's discretisation."""
    design = MracDesign.from_gains(MracGains(lqr_q=(k * k, k * k), gamma_w=0.0, gamma_r=0.0))
    state = MracState.zeros(1)
    t = np.arange(int(round(duration / ts)) + 1) * ts
    ref = CIRCLE.sample(t)
    h_ref = np.stack([ref.x_ref, ref.y_ref], axis=-1)
    r = np.stack([ref.x_ref_dot, ref.y_ref_dot], axis=-1)
    for i in range(len(t) - 1):  # after step i the model stands for t[i + 1]
        state.step(h_ref[i:i + 1], h_ref[i:i + 1], r[i:i + 1], np.zeros((1, 2)), design, ts, exact_feedforward=exact)
    offset = state.offset if exact else state.h_m - h_ref[-1:]
    return float(np.hypot(*offset[0]))


def variant(tmp: Path, rate: int, kp: float) -> str:
    text = resources.files("wmrfil.robots").joinpath("table2.toml").read_text()
    lines = [(f"kp = {kp}" if ln.startswith("kp = ") else f"rate_hz = {rate}" if ln.startswith("rate_hz = ") else ln)
             for ln in text.splitlines()]
    path = tmp / f"table2-{rate}hz-kp{kp}.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def controllers(scenario: Scenario) -> dict[str, object]:
    nominal = scenario.nominal_robot()
    exact_paper = dataclasses.replace(ProposedOptions.paper(), exact_feedforward=True)
    return {"proposed-paper": make_controller("proposed-paper", nominal),
            "proposed-paper + exact_feedforward": ProposedController(nominal.a, nominal.limits, options=exact_paper),
            "proposed (improved; exact_feedforward on)": make_controller("proposed", nominal),
            "kinematic law": make_controller("kinematic", nominal)}


def config(scenario: Scenario, ts: float = CONTROL_PERIOD_S, duration: float | None = None) -> SimConfig:
    return SimConfig(trajectory=CIRCLE, robot=scenario.true_robot(), nominal=scenario.nominal_robot(),
                     plant=scenario.plant, control_period=ts, plant_step=min(0.02, ts), duration=duration,
                     robot_file=scenario.robot_file() if scenario.plant is PlantKind.EMULATED else None)


EXACT_DEFINE = "-DWMR_MRAC_DEFAULT_EXACT_FEEDFORWARD=1"
ARTEFACT = {"native": "native/wmr-native", "qemu": "stm32f4-hil/wmr.elf"}


def build_variant(build_dir: Path, target: str, exact: bool) -> Path:
    """The firmware built into build_dir, with the MRAC's exact feed-forward compiled in or not."""
    from wmrfil.resources import firmware_dir
    make_target, opt = {"native": ("native", "OPT_NATIVE=-O2"), "qemu": ("stm32f4-hil", "OPT_STM32=-O2")}[target]
    cmd = ["make", "-s", "-C", str(firmware_dir()), make_target, f"BUILD={build_dir}",
           opt + (f" {EXACT_DEFINE}" if exact else "")]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return build_dir / ARTEFACT[target]


def track_json(target: str, controller: str, duration: float) -> dict[str, float]:
    """`host-tool track circle --json` on the emulated robot (the controller's own firmware build)."""
    import contextlib
    import io
    import json
    from wmrfil.cli import main as host_tool
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert host_tool(["track", "circle", "--controller", controller, "--emulator", target, "--json", "--quiet",
                          "--duration", str(duration)]) == 0
    return json.loads(out.getvalue())[0]


def fil_rows(duration: float = 30.0) -> None:
    from wmrfil.fil.emulated_robot import EmulatedRobot
    from wmrfil.link import Link
    from wmrfil.track import TrackSession, last_window_rms, plan_track, track_metrics
    scenario = Scenario(plant=PlantKind.EMULATED)
    sims = controllers(scenario)
    print("| firmware, circle 30 s, default robot | target | final [mm] | last-10-s RMS [mm] "
          "| sim --plant emulated: last-10-s RMS [mm] |\n| --- | --- | --- | --- | --- |")
    rows = (("`track --controller proposed-paper` (the committed firmware)", "proposed-paper", "proposed-paper"),
            ("proposed-paper built with exact_feedforward", None, "proposed-paper + exact_feedforward"),
            ("`track --controller proposed` (the default: the improved controller's build)", "proposed",
             "proposed (improved; exact_feedforward on)"))
    for label, cli_controller, sim_name in rows:
        sim_rms = rms_last(config(scenario, duration=duration), sims[sim_name])
        for target in ("native", "qemu"):
            if cli_controller is not None:
                row = track_json(target, cli_controller, duration)
                final, rms = row["final_error_m"], row["rms_last10_m"]
            else:
                with tempfile.TemporaryDirectory() as tmp:
                    binary = build_variant(Path(tmp), target, True)
                    with EmulatedRobot(target=target, robot=scenario.robot_file(), firmware_path=binary) as robot:
                        with Link(robot.link_path) as link:
                            result = TrackSession.for_emulated(link, robot).run(plan_track("circle", "proposed-paper",
                                                                                           duration))
                final, rms = track_metrics(result).final_error_m, last_window_rms(result, WINDOW_S)
            print(f"| {label} | {target} | {final * 1e3:.1f} | {rms * 1e3:.1f} | {sim_rms * 1e3:.1f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only the 10 Hz wheel loop rows")
    parser.add_argument("--fil", action="store_true", help="only the firmware-in-the-loop rows (builds the firmware)")
    args = parser.parse_args()
    if args.fil:
        fil_rows()
        return
    ideal = Scenario(plant=PlantKind.KINEMATIC)
    nominal = ideal.nominal_robot()
    paper = ProposedOptions.paper()
    parts = {"proposed-paper (network gains + eq. 41 + MRAC)": {},
             "network gains + eq. 41, no MRAC": {"use_mrac": False},
             "fixed gains (4, 5) + eq. 41 + MRAC": {"gain_model": FixedGains(4.0, 5.0)},
             "MRAC adaptation rates 0 (u_a = 0)": {"mrac": MracGains(gamma_w=0.0, gamma_r=0.0)},
             "MRAC without sigma leakage": {"mrac": MracGains(sigma=0.0)},
             "lx = ly = 1 m/s instead of 0.1": {"lx": 1.0, "ly": 1.0}}
    print("| ideal kinematic plant, circle 30 s | last-10-s RMS [mm] |\n| --- | --- |")
    for label, kwargs in parts.items():
        ctl = ProposedController(nominal.a, nominal.limits, options=paper, **kwargs)  # type: ignore[arg-type]
        print(f"| {label} | {rms_last(config(ideal), ctl) * 1e3:.2f} |", flush=True)
    print()
    a_c, w_r = CIRCLE.radius * CIRCLE.rate ** 2, CIRCLE.rate
    print("| Ts [s] | K_lqr [1/s] | Ts a_c / (2 abs(K + i w_r)) [mm] | Euler model: steady offset from the path [mm] "
          "| exact_feedforward [mm] "
          "| proposed-paper on the ideal plant [mm] |")
    print("| --- | --- | --- | --- | --- | --- |")
    for ts, k in ((0.1, 2.0), (0.05, 2.0), (0.02, 2.0), (0.1, 4.0), (0.1, 8.0)):
        mrac = MracGains(lqr_q=(k * k, k * k))
        closed = rms_last(config(ideal, ts), ProposedController(nominal.a, nominal.limits, mrac=mrac))
        print(f"| {ts:g} | {k:g} | {ts * a_c / (2 * np.hypot(k, w_r)) * 1e3:.1f} | {model_offset(ts, k, False) * 1e3:.1f} "
              f"| {model_offset(ts, k, True) * 1e3:.1f} | {closed * 1e3:.1f} |", flush=True)
    print()
    rows = [("ideal kinematic plant", Scenario(plant=PlantKind.KINEMATIC)),
            ("eq. 12 (alpha of the robot file)", Scenario(plant=PlantKind.DYNAMIC))]
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (10,) if args.quick else (10, 100):
            for kp in (0.0,) if args.quick else (0.0, 0.02, 0.05):
                rows.append((f"emulated, wheel loop {rate} Hz, kp {kp:g}",
                             Scenario(plant=PlantKind.EMULATED, robot_name=variant(Path(tmp), rate, kp))))
        names = list(controllers(rows[0][1]))
        print("| plant | " + " | ".join(f"{n} [mm]" for n in names) + " |")
        print("| --- |" + " --- |" * len(names))
        for label, scenario in rows:
            cells = [f"{rms_last(config(scenario), c) * 1e3:.1f}" for c in controllers(scenario).values()]
            print(f"| {label} | " + " | ".join(cells) + " |", flush=True)
    print()
    durations = (30.0, 60.0, 90.0)
    print("| proposed-paper + exact_feedforward, last 10 s of a run of | " + " | ".join(f"{d:g} s [mm]" for d in durations)
          + " |\n| --- |" + " --- |" * len(durations))
    for label, scenario in (rows[0], ("emulated robot (table2: wheel loop 10 Hz, kp 0)", Scenario(plant=PlantKind.EMULATED))):
        ctl = controllers(scenario)["proposed-paper + exact_feedforward"]
        cells = [f"{rms_last(config(scenario, duration=d), ctl) * 1e3:.1f}" for d in durations]
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
