"""host-tool: a thin command line over the wmrfil library.

Every user error (a WmrError: bad option, file, port, robot) ends in one line on stderr and exit
status 2. Anything else is a bug: one line saying so, the traceback in a file it names, exit 1.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import math
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any, Callable, Iterator, NoReturn, Sequence

from . import __version__
from . import input_limits as limits
from .errors import InputError, WmrError
from .protocol.errors import ProtocolError

EXIT_USAGE = 2
EXIT_BUG = 1


class UsageError(InputError):
    """A problem with what the user asked for; the message says what."""


def _warn(message: str) -> None:
    print(f"host-tool: warning: {message}", file=sys.stderr)


class _DeprecatedAlias(argparse.Action):
    """An old spelling of an option: stores into the new one's dest and says what to type instead."""

    def __init__(self, option_strings: Sequence[str], dest: str, use_instead: str = "", **kwargs: Any) -> None:
        self.use_instead = use_instead
        super().__init__(option_strings, dest, help=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        _warn(f"{option_string} is deprecated: use {self.use_instead}")
        setattr(namespace, self.dest, values)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not usage + message
        raise UsageError(message)


def _number(kind: Callable[[str], float], low: float | None = None, strict: bool = False,
            high: float | None = None, why: str = "") -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"not {what}: '{text}'") from None
        except OverflowError:
            raise argparse.ArgumentTypeError(f"too large: '{text}'") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite: '{text}'")
        if low is not None and (value <= low if strict else value < low):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low:g}: '{text}'")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"must be at most {high:g}{why}: '{text}'")
        return value
    return parse


def _port(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("names no port (give a device such as /dev/rfcomm0, or leave --port out "
                                         "for the emulated robot)")
    return text


positive = _number(float, 0.0, strict=True)
non_negative = _number(float, 0.0)
seed_int = _number(int, 0, high=2**32 - 1)  # type: ignore[arg-type]
count = _number(int, 1)  # type: ignore[arg-type]
duration_s = _number(float, limits.MIN_DURATION_S, high=limits.MAX_DURATION_S,
                     why=" s (one hour of robot time)")
noise_m = _number(float, 0.0, high=limits.MAX_NOISE_M, why=" m")
samples = _number(int, 1, high=limits.MAX_SAMPLES)  # type: ignore[arg-type]
epochs = _number(int, 1, high=limits.MAX_EPOCHS)  # type: ignore[arg-type]
workers = _number(int, 1, high=limits.MAX_WORKERS)  # type: ignore[arg-type]
speed_x = _number(float, limits.MIN_SPEED, high=limits.MAX_SPEED, why=" times real time")


def _controllers(spec: str) -> list[str]:
    from .controllers import CONTROLLER_NAMES
    names = list(CONTROLLER_NAMES) if spec == "all" else [s.strip() for s in spec.split(",")]
    for n in names:
        if n not in CONTROLLER_NAMES:
            raise UsageError(f"unknown controller '{n}' (known: {', '.join(CONTROLLER_NAMES)}, or all)")
    return names


def _scenario(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    from .disturbances import parse_disturbance
    from .experiments import Scenario
    from .model import PlantKind
    from .robots import load_robot
    load_robot(args.robot)  # a bad name or file: one line naming the key, exit 2
    return Scenario(plant=PlantKind(args.plant), disturbance=parse_disturbance(args.disturbance, args.noise),
                    robot_name=args.robot, duration=args.duration, seed=int(args.seed))


def _add_robot_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="table2", metavar="NAME|FILE",
                   help="a built-in robot (table2, table2-kpt50, mini, pioneer3dx, pioneer3dx-nolaser, "
                        "pioneer3dx-laut2011, khepera3) or a robot file ROBOT.toml (default %(default)s)")


def _add_scenario_args(p: argparse.ArgumentParser, disturbance: str) -> None:
    p.add_argument("--plant", choices=["dynamic", "kinematic", "emulated"], default="dynamic",
                   help="dynamic: eq. 12; kinematic: the robot follows commanded velocities exactly; emulated: the "
                        "emulator's motor-level robot with the firmware's odometry and wheel loop")
    p.add_argument("--disturbance", default=disturbance,
                   help="none, paper, kinematic, dynamic, slip, payload, sand; join with '+' (default %(default)s)")
    p.add_argument("--noise", type=noise_m, default=None,
                   help="sigma of Gaussian noise on the measured point h (x_h, y_h) [m]")
    _add_robot_arg(p)
    p.add_argument("--duration", type=duration_s, default=None, help="seconds (default: the path's own)")
    p.add_argument("--seed", type=seed_int, default=0)


def cmd_sim(args: argparse.Namespace) -> int:
    from .experiments import run_case, write_log
    from .report import metrics_table
    from .trajectories import trajectory_by_name
    if args.trajectory_option:
        if args.trajectory:
            raise UsageError(f"two paths given: '{args.trajectory}' and --trajectory {args.trajectory_option}")
        args.trajectory = args.trajectory_option
    if not args.trajectory:
        raise UsageError("sim needs a path: host-tool sim circle|lemniscate|line|step|FILE.csv")
    trajectory = trajectory_by_name(args.trajectory)
    scenario = _scenario(args)
    cases = [run_case(name, trajectory, scenario) for name in _controllers(args.controller)]
    if args.log:
        log = Path(args.log)
        for case in cases:
            target = log if len(cases) == 1 else log.with_name(f"{log.stem}-{case.controller}{log.suffix}")
            write_log(case, target)
    if args.plot:
        from .plots import plot_cases  # matplotlib only when asked for
        plot_cases(cases, args.plot)
    print(json.dumps([c.as_dict() for c in cases], indent=1) if args.json else metrics_table(cases))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from .experiments import run_case
    from .plots import plot_cases
    from .report import paper_tables
    from .trajectories import PAPER_PATHS, trajectory_by_name
    scenario = _scenario(args)
    names = _controllers(args.controller)
    cases = []
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for path_name in PAPER_PATHS:
        trajectory = trajectory_by_name(path_name)
        path_cases = [run_case(name, trajectory, scenario) for name in names]
        plot_cases(path_cases, out / f"compare-{path_name}.png")
        cases.extend(path_cases)
    if args.json:
        print(json.dumps([c.as_dict() for c in cases], indent=1))
    else:
        print(paper_tables(cases))
        print(f"\nfigures: {out}/compare-{{{','.join(PAPER_PATHS)}}}.png")
    return 0


def _new_run_dir(prefix: str) -> Path:
    """out/<prefix>-<UTC time>, a directory no earlier run wrote (so the committed model is never
    overwritten unless asked for with --out models)."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    path = Path("out") / f"{prefix}-{stamp}"
    n = 1
    while path.exists():
        n += 1
        path = Path("out") / f"{prefix}-{stamp}-{n}"
    return path


def cmd_train(args: argparse.Namespace) -> int:
    from .learn.train import robot_config, save, train
    from .progress import ProgressDisplay
    from .cluster import dask_client
    config = robot_config(args.robot, args.saturation, mode=args.mode, epochs=int(args.epochs),
                          samples=int(args.samples), seed=int(args.seed))
    out = Path(args.out) if args.out else _new_run_dir("train")
    display = ProgressDisplay()
    try:
        if config.mode.value == "search":  # the gain search runs on Dask (local cluster by default)
            with dask_client(args.scheduler, int(args.workers) if args.workers else None) as client:
                result = train(config, display, client)
        else:
            result = train(config, display)
    finally:
        display.close()
    paths = save(result, out)
    m = result.metadata
    cost = m["test_cost"]
    print(f"trained ({m['mode']}, seed {m['seed']}) in {m['training_time_s']:.1f} s: kept epoch {m['kept_epoch']} "
          f"(validation loss {m['kept_validation_loss']:.4g}; last epoch {m['final_validation_loss']:.4g}); "
          f"test cost {cost['model']:.4g} vs {cost['kinematic_baseline_k0.1']:.4g} with fixed gains 0.1")  # type: ignore[index]
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from .learn.export import export
    from .resources import model_path
    from .robots import load_robot
    from .robots.check import model_warning
    robot_file = load_robot(args.robot)
    robot_file.check_firmware_safe()  # before anything is written
    result = export(Path(args.model) if args.model else None, int(args.bits), Path(args.out) if args.out else None,
                    per_channel=not args.per_tensor)
    scheme = "per-tensor" if args.per_tensor else "per-channel"
    print(f"wrote {result.header} ({result.bits}-bit {scheme} weights, {result.weight_bytes} bytes of weights, "
          f"scales and biases)")
    print(f"quantised C inference vs the float model: {result.error.describe()}")
    from .robots.header import HEADER_NAME, render_robot_header
    robot_header = result.header.parent / HEADER_NAME
    robot_header.write_text(render_robot_header(robot_file))
    print(f"wrote {robot_header} (the firmware's compiled-in parameters of robot '{robot_file.name}')")
    _warn(model_warning(Path(args.model) if args.model else model_path(), robot_file))
    return 0


def _track_progress(display: Any, a: float) -> Callable[[Any, float], None]:
    """The live line of a track: path time, point h (from the odometry) and its reference, the command."""
    def show(tm, fraction: float) -> None:  # type: ignore[no-untyped-def]
        if (tm.time_ms // 100) % 5 and fraction < 1.0:  # twice a robot second is enough to watch
            return
        x_h, y_h = tm.x_c + a * math.cos(tm.psi), tm.y_c + a * math.sin(tm.psi)
        display.show("track", fraction, f"t {tm.time_ms / 1000:6.1f} s  x_h {x_h:6.2f} y_h {y_h:6.2f}  "
                                        f"x_ref {tm.x_ref:6.2f} y_ref {tm.y_ref:6.2f}  "
                                        f"u_cmd {tm.u_cmd:5.2f} w_cmd {tm.w_cmd:5.2f}")
    return show


def _open_robot(args: argparse.Namespace, robot_file, disturbance: str = "none", build=None,  # type: ignore[no-untyped-def]
                reads_every_step: bool = False, key: bytes | None = None):
    """The robot on --port, or the emulated robot of the robot file that --emulator names (not started),
    running `build` (fil/controller_build.py; None: the committed firmware). Its link is a socket (only
    this process talks to it) unless QEMU runs it and the command may leave the link unread for a while
    (`reads_every_step`: TrackSession reads it every step). An emulated one gets the link key, if any,
    when it starts."""
    from .connect import open_robot
    from .disturbances import parse_disturbance
    if args.port:
        robot = open_robot("serial", port=args.port, baud=args.baud)
        robot.clock = _control_clock(args, None)  # expected of the firmware flashed on it: None follows it
        return robot
    link_kind = "socket" if reads_every_step or args.emulator != "qemu" else "pty"
    return _emulated_robot(args, robot_file, disturbance=parse_disturbance(disturbance), link_kind=link_kind,
                           build=build, share_cpu=True, link_key=key)  # this thread steps it (fil/cpu_share.py)


def _control_clock(args: argparse.Namespace, default: Any = None) -> Any:
    """The ControlClock of --control-rate (default: `default`)."""
    from .control_clock import ControlClock
    rate = getattr(args, "control_rate", None)
    return default if rate is None else ControlClock.of_rate(int(rate))


def _sign_link(link: Any, key: bytes | None, say_unsigned: bool) -> None:
    """Sign the link's commands with key as the robot's LINK_STATUS says (signing/session.py)."""
    from .protocol.messages import KeyState
    from .signing.session import UNSIGNED_NOTE, attach_key
    if attach_key(link, key) == KeyState.NONE and say_unsigned:
        _warn(UNSIGNED_NOTE)


def _emulated_robot(args: argparse.Namespace, robot_file, **kwargs: Any):  # type: ignore[no-untyped-def]
    """The emulated robot of a robot file (its motor-level plant, its firmware's wheel-loop rate), not started."""
    from .connect import open_robot
    from .control_clock import ControlClock
    robot_file.motor_robot()  # not emulatable: says why
    rate = int(robot_file.wheel_loop.rate_hz)
    if rate not in limits.PD_RATES_HZ:
        raise UsageError(f"robot '{robot_file.name}': wheel_loop.rate_hz = {rate}: the emulated firmware builds "
                         f"{' or '.join(map(str, limits.PD_RATES_HZ))} Hz")
    # --control-rate: the firmware is built at it (its wheel loop raised to it when slower, fil/emulated_robot.py)
    return open_robot(args.emulator, robot_file=robot_file, clock=_control_clock(args, ControlClock.default()),
                      **kwargs)


def _warn(message: str | None) -> None:
    if message:
        print(f"host-tool: {message}", file=sys.stderr)


def cmd_track(args: argparse.Namespace) -> int:
    from .progress import ProgressDisplay
    from .report import metrics_table_rows
    from .robots import load_robot
    from .resources import model_path
    from .robots.check import mismatch_warning, model_warning
    from .signing.keyfile import key_for_link
    from .track import TrackAborted, TrackSession, last_window_rms, plan_track, track_metrics, write_track_log
    from .fil.controller_build import firmware_build
    if args.controller is None:  # the improved controller, on every emulator (the twin runs its build too)
        args.controller = "proposed"
    plan = plan_track(args.trajectory, args.controller, args.duration)
    key = key_for_link(args.key)
    robot_file = load_robot(args.robot)
    # an emulated robot runs the controller's own firmware build; a real one the firmware flashed on it
    if not args.port:
        robot_file.motor_robot()  # a robot that cannot be emulated says why before its firmware is built
    build = None if args.port else firmware_build(args.controller, robot_file)
    if args.controller != "kinematic":
        _warn(model_warning(build.model if build and build.model else model_path(), robot_file))
    display = ProgressDisplay(enabled=not args.quiet)
    with _open_robot(args, robot_file, args.disturbance, build, reads_every_step=True, key=key) as robot, \
            robot.open_link() as link:
        _sign_link(link, key, say_unsigned=True)
        if not robot.lockstep:  # an emulated robot is configured from the robot file when it starts
            _warn(mismatch_warning(link, robot_file))
        session = TrackSession(link, robot_file.a, step_robot=robot.step if robot.lockstep else None,
                               truth_h_at=robot.truth_h_at if robot.lockstep else None,
                               progress=_track_progress(display, robot_file.a), expect_clock=robot.clock)
        try:
            result = session.run(plan)
        except TrackAborted as exc:
            if args.log:  # what it did track is worth keeping
                write_track_log(exc.result, args.log)
            raise
        finally:
            display.close()
    metrics = track_metrics(result)
    row = {"controller": args.controller, "trajectory": plan.name, **metrics.as_dict(),
           "rms_last10_m": last_window_rms(result, 10.0), "robot": robot_file.name,
           "target": args.port or f"emulated-{args.emulator}", "steps": len(result.telemetry),
           "control_rate_hz": result.clock.rate_hz, "link": result.link_stats}
    if args.log:
        write_track_log(result, args.log)
    if args.plot:
        from .plots import Series, plot_series
        h, ref, cmd = (result.truth_h if result.truth_h is not None else result.estimated_h()), result.reference(), \
            result.commands()
        plot_series([Series(args.controller, result.t, h[:, 0], h[:, 1], ref[:, 0], ref[:, 1], cmd[:, 0], cmd[:, 1])],
                    args.plot, f"{plan.name} on {row['target']}")
    print(json.dumps([row], indent=1) if args.json else metrics_table_rows([(args.controller, plan.name, metrics)]))
    return 0


def cmd_identify(args: argparse.Namespace) -> int:
    from .robots import load_robot
    if args.action == "fit":
        from .identify.fit import fit_log, identified_robot_text, read_identify_log
        if args.log:
            raise UsageError("identify fit reads LOG (positional); --log is identify run's output")
        if not args.fit_log:
            raise UsageError("identify fit needs the LOG (.csv or .mcap) that identify run wrote")
        log = read_identify_log(args.fit_log)
        base_spec = args.base or log.robot or "table2"
        base = load_robot(base_spec)
        result = fit_log(log, base)
        from .identify.motor_fit import truth_of
        compare_motor = args.compare and base.physical is not None
        print(result.table(base.derived_alpha() if args.compare else None, truth_of(base) if compare_motor else None))
        if args.out:
            name = args.name or Path(args.out).stem
            Path(args.out).write_text(identified_robot_text(base, base_spec, result, name, args.fit_log))
            what = "alpha and motor constants" if result.motor is not None else "alpha"
            print(f"wrote {args.out} (robot '{name}': {base.name} with the identified {what})")
        return 0
    from .identify.excitation import CONTROL_PERIOD, Excitation, run_excitation, with_speed_noise, write_identify_log
    from .robots.check import mismatch_warning
    if args.fit_log:
        raise UsageError("identify run takes no LOG argument (write it with --log FILE.csv|FILE.mcap)")
    if args.out:
        raise UsageError("identify run writes its log with --log FILE.csv|FILE.mcap (--out is fit's robot file)")
    robot_file = load_robot(args.robot)
    excitation = Excitation(duration=args.duration, seed=int(args.seed), radius=args.radius)
    from .progress import ProgressDisplay
    display = ProgressDisplay(enabled=not args.quiet)  # the one TTY-aware progress line
    progress = None if args.quiet else (lambda f: display.show("identify", f, f"{f * args.duration:5.1f} s"))
    if args.port and args.noise:
        raise UsageError("--noise is for the emulated robot (a real robot brings its own)")
    from .signing.keyfile import key_for_link
    key = key_for_link(args.key)  # checked before connecting: bad permissions or size exit 2
    with _open_robot(args, robot_file, key=key) as robot, robot.open_link() as link:
        _sign_link(link, key, say_unsigned=True)  # it drives the wheels
        if not robot.lockstep:
            _warn(mismatch_warning(link, robot_file))
        lockstep = bool(robot.lockstep)
        base_period = robot.base_period if lockstep else (1.0 / robot_file.wheel_loop.rate_hz if robot_file.wheel_loop
                                                          else CONTROL_PERIOD)
        try:
            log = run_excitation(link, excitation, robot_file.limits, base_period, robot_file.name,
                                 tick=robot.step if lockstep else None, duty_at=robot.duty_at if lockstep else None,
                                 progress=progress)
        finally:
            display.close()
    log = with_speed_noise(log, args.noise, int(args.seed))
    out = args.log or "identify.csv"
    write_identify_log(log, out, robot_file.a)
    print(f"wrote {out}: {len(log.telemetry)} samples ({len(log.telemetry) * CONTROL_PERIOD:.1f} s) from robot "
          f"'{robot_file.name}'" + (f"; stopped early: {log.stopped}" if log.stopped else ""))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import BenchConfig, run_bench
    from .robots import load_robot
    load_robot(args.robot)
    table = run_bench(BenchConfig(quick=args.quick, robot=args.robot), progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(json.dumps(table.as_dict(), indent=1) if args.json else table.markdown())
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .progress import ProgressDisplay
    from .sweep import load_spec, run_sweep
    spec = load_spec(args.spec)
    out = Path(args.out) if args.out else Path(f"{Path(args.spec).stem}-results.csv")
    display = ProgressDisplay(enabled=not args.quiet)
    try:
        report = run_sweep(spec, out, args.scheduler, int(args.workers) if args.workers else None,
                           lambda done, total, note: display("sweep", done, total, f"runs  {note}"))
    finally:
        display.close()
    if args.plot:
        from .sweep.plot import plot_distributions
        plot_distributions(list(report.summary_rows), spec.controllers, args.plot, spec.name)
    if args.json:
        print(json.dumps({"spec": str(args.spec), "results": str(out), "runs": report.runs_total,
                          "computed": report.runs_computed, "resumed": report.runs_resumed,
                          "wall_s": report.wall_s, "workers": report.workers, **report.summary.as_dict()}, indent=1))
    else:
        print(f"sweep '{spec.name}': {report.runs_total} runs ({report.runs_computed} computed on "
              f"{report.workers} workers, {report.runs_resumed} already in {out}) in {report.wall_s:.1f} s")
        print(report.summary.text())
    return 0


def cmd_emulate(args: argparse.Namespace) -> int:
    from .connect import open_robot
    from .disturbances import parse_disturbance
    link_fd = None
    if args.link:
        if not args.link.startswith("fd:") or not args.link[3:].isdigit():
            raise UsageError(f"--link must be fd:N (an inherited file descriptor), got '{args.link}'")
        link_fd = int(args.link[3:])
        try:
            os.fstat(link_fd)
        except OSError:
            raise UsageError(f"--link {args.link}: no such open file descriptor") from None
    from .robots import load_robot
    from .signing.keyfile import key_for_link
    key = key_for_link(args.key)
    robot_file = load_robot(args.robot)
    rate = {"pd_rate_hz": int(args.pd_rate)} if args.pd_rate is not None else {}
    robot = _emulated_robot(args, robot_file, disturbance=parse_disturbance(args.disturbance), link_fd=link_fd,
                            link_key=key, **rate).start()
    try:
        signed = "signed link, key provisioned" if key is not None else "unsigned link"
        print(f"emulated robot '{robot_file.name}' ({args.emulator} firmware) on {robot.link_path}  "
              f"({signed}; speed x{args.speed:g}; Ctrl-C stops)", flush=True)
        robot.pace(args.speed)
        t_end = time.monotonic() + args.duration if args.duration else None
        while robot.error is None and (t_end is None or time.monotonic() < t_end):
            time.sleep(0.1)
        if robot.error is not None:
            raise robot.error
    finally:
        robot.stop()
        if args.truth_log:
            _write_truth(robot.robot, args.truth_log)
    return 0


def _write_truth(robot, path: str) -> None:  # type: ignore[no-untyped-def]
    """The plant's true axle pose and the duties, every tick, as a run log (logs.py: CSV or MCAP)."""
    import numpy as np

    from .logs import Column, RunLog, write_log
    truth = robot.lockstep.truth if robot.lockstep else []
    col = lambda name, unit, get: Column(name, unit, np.array([get(s) for s in truth], dtype=float))  # noqa: E731
    write_log(RunLog((col("t", "s", lambda s: s.t), col("x_c", "m", lambda s: s.x_c), col("y_c", "m", lambda s: s.y_c),
                      col("psi", "rad", lambda s: s.psi), col("duty_left", "1", lambda s: s.duty_left),
                      col("duty_right", "1", lambda s: s.duty_right))), path)


def cmd_flash(args: argparse.Namespace) -> int:
    from .flash import DEFAULT_BOARD, board_mcu, flash_serial, plan_flash, run_flash
    from .resources import firmware_dir
    board_mcu(args.board)  # an unknown board is refused first
    build = "stm32f4" + ("" if args.board == DEFAULT_BOARD else f"-{args.board}")
    default = firmware_dir() / "build" / build / ("wmr.elf" if args.via == "openocd" else "wmr.bin")
    image = Path(args.file) if args.file else default
    if args.via == "serial":
        out = flash_serial(image, args.port, args.baud, args.board,
                           on_start=lambda argv: print("running: " + " ".join(argv), file=sys.stderr))
        if args.verbose:
            print(out)
        print(f"flashed and verified {image} via serial on {args.port} (board {args.board})")
        return 0
    plan = plan_flash(image, args.via, args.port, args.baud)
    print("running: " + " ".join(plan.argv), file=sys.stderr)
    out = run_flash(plan)
    if args.verbose:
        print(out)
    print(f"flashed and verified {plan.image} via {plan.method}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .logs import plot_series as log_series, read_log
    from .plots import plot_series
    runs = [log_series(read_log(f), Path(f).stem, f) for f in args.logs]
    out = args.out or str(Path(args.logs[0]).with_suffix(".png"))
    plot_series(runs, out, f"{', '.join(s.label for s in runs)}: path vs reference")
    print(f"wrote {out} ({len(runs)} log{'s' if len(runs) > 1 else ''})")
    return 0


@contextlib.contextmanager
def _robot_link(args: argparse.Namespace, commands: bool = False,
                say_unsigned: bool = False) -> Iterator[tuple[Any, Callable[[], None] | None]]:
    """The link to the robot, and its step when the host owns its time (an emulated robot of the
    robot file, configured from it); a real robot's parameters are checked against the robot file.
    commands (or --key): the link signs as the robot's key requires, or refuses (signing/session.py)."""
    from .robots import load_robot
    from .robots.check import mismatch_warning
    from .signing.keyfile import key_for_link
    key = key_for_link(getattr(args, "key", None))  # info commands nothing: no --key
    robot_file = load_robot(getattr(args, "robot", None))
    with _open_robot(args, robot_file, key=key) as robot, robot.open_link() as link:
        if commands or key is not None:
            _sign_link(link, key, say_unsigned)
        if not robot.lockstep:
            _warn(mismatch_warning(link, robot_file))
        yield link, (robot.step if robot.lockstep else None)


def cmd_params(args: argparse.Namespace) -> int:
    from .params import get_param, list_params, set_param, storage_note
    with _robot_link(args, commands=args.action == "set") as (link, tick):
        if args.action == "list":
            for entry in list_params(link, tick):
                print(entry.formatted())
        elif args.action == "get":
            print(get_param(link, args.name).formatted())
        else:
            entry = set_param(link, args.name, args.value)
            print(entry.formatted())
            print(storage_note(link))
    return 0


def cmd_teleop(args: argparse.Namespace) -> int:
    from .params import get_param
    from .teleop import HELP, TeleopState, run_teleop, scripted_keys, terminal_keys
    from .signing.keyfile import key_for_link
    rows: list[Any] = []
    key_for_link(getattr(args, "key", None))  # every input checked before connecting: the key file,
    scripted = scripted_keys(args.keys) if args.keys is not None else None  # the keys, the terminal
    if scripted is None and not sys.stdin.isatty():
        raise UsageError("teleop needs a terminal (or --keys SCRIPT)")
    with _robot_link(args, commands=True, say_unsigned=True) as (link, tick):
        limits_now = {n: get_param(link, n).value for n in ("u_max", "w_max", "a")}
        state = TeleopState(u_max=limits_now["u_max"], w_max=limits_now["w_max"])
        keys = scripted if scripted is not None else terminal_keys(lambda: False)
        print(HELP, file=sys.stderr)
        interactive = args.keys is None
        from .progress import ProgressDisplay
        display = ProgressDisplay()  # the one TTY-aware display; a scripted run prints its states
        show = display.status if interactive else (lambda line: print(line))
        try:
            run_teleop(link, keys, state, show, rows.append, tick, realtime=interactive or tick is None)
        finally:
            display.close()
    if args.log:
        from .logs import telemetry_log, write_log
        write_log(telemetry_log(rows, limits_now["a"]), args.log)
    print("teleop: ESTOP sent", file=sys.stderr)
    return 0


def cmd_stop(args: argparse.Namespace) -> int:
    """ESTOP ENGAGE, signed with --key or unsigned without: a robot with a link key acts on an unsigned
    stop too (it can only stop: protocol/wmr.toml, ESTOP's unsigned_if), so a host that lost the key
    can still stop it. Releasing the stop (or moving again) takes a signed command."""
    from .protocol import Estop, EstopAction, Heartbeat, Mode, Telemetry
    from .robots import load_robot
    from .signing.keyfile import key_for_link
    from .signing.session import attach_key
    key = key_for_link(args.key)
    robot_file = load_robot(args.robot)
    with _open_robot(args, robot_file, key=key) as robot, robot.open_link() as link:
        if key is not None:
            attach_key(link, key)
        if robot.lockstep:
            robot.step()
        link.request(Estop(action=int(EstopAction.ENGAGE)), (), "ESTOP")
        if robot.lockstep:
            robot.step()
        beat = next((m for m in link.messages(0.3) if isinstance(m, (Heartbeat, Telemetry))), None)
    mode = f" (mode {Mode(beat.mode).name})" if beat is not None else ""
    how = "signed" if key is not None else "unsigned: with a link key set, RELEASE needs a signed frame (--key)"
    print(f"ESTOP engaged: the robot acknowledged it{mode}; {how}")
    return 0


def cmd_keys(args: argparse.Namespace) -> int:
    from .signing.keyfile import default_key_path, load_key, new_key_file
    if args.action == "new":
        path = new_key_file(Path(args.out) if args.out else default_key_path())
        print(f"wrote a new link key to {path} (mode 0600, not shown; docs/security.md says how to provision it)")
        return 0
    from .link import Link
    from .signing.provision import provision
    if not args.port:
        raise UsageError("keys provision needs --port: the robot's debug port (USART2, a cable), never its "
                         "Bluetooth link")
    if args.clear and args.key:
        raise UsageError("keys provision: --clear removes the key; give no --key with it")
    path = None if args.clear else Path(args.key) if args.key else default_key_path()
    new_key = load_key(path) if path is not None else None
    old_key = load_key(Path(args.old_key)) if args.old_key else None
    with Link(args.port, args.baud) as link:
        before = provision(link, new_key, old_key)
    done = "cleared the link key" if new_key is None else f"provisioned the link key {path}"
    print(f"{done} on the robot at {args.port} ({'rotation' if before.value else 'it had none'}); "
          f"{'its link is unsigned now' if new_key is None else 'it now acts only on signed commands'}")
    return 0


def _add_control_rate_arg(p: argparse.ArgumentParser, what: str) -> None:
    from .protocol.messages import CONTROL_RATES_HZ
    p.add_argument("--control-rate", type=int, choices=CONTROL_RATES_HZ, default=None, metavar="HZ",
                   help=f"control rate, one of the protocol's {', '.join(map(str, CONTROL_RATES_HZ))} Hz ({what}; "
                        "default the protocol's default)")


def _add_key_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--key", metavar="FILE", help="sign commands with this link key (host-tool keys new)")


def _add_emulator_arg(p: argparse.ArgumentParser) -> None:
    from .connect import EMULATORS
    p.add_argument("--emulator", choices=EMULATORS, default="native",
                   help="firmware of the emulated robot: native build, the STM32 image under QEMU, or the Python twin")


def _add_port_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", type=_port, help="serial device or pyserial URL; without it an emulated robot is started")
    p.add_argument("--baud", type=int, choices=limits.BAUD_RATES, default=115200, metavar="BAUD")
    _add_emulator_arg(p)
    _add_robot_arg(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="host-tool", description="wmr-fil: simulate, train, flash and drive an NN-adaptive WMR")
    parser.add_argument("--version", action="version", version=f"host-tool (wmrfil) {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("sim", help="simulate controllers on one path and print the metrics")
    p.add_argument("trajectory", nargs="?", help="circle, lemniscate, line, step, or FILE.csv (columns t,x,y)")
    p.add_argument("--trajectory", dest="trajectory_option", action=_DeprecatedAlias, use_instead="host-tool sim PATH")
    p.add_argument("--controller", default="all", help="a name, a comma list, or all")
    _add_scenario_args(p, "none")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per run")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--log", metavar="FILE.csv|FILE.mcap", help="per-step run log (one file per controller if several)")
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser("compare", help="every controller on the paper's four paths: tables 3 and 4, figures")
    p.add_argument("--controller", default="all", help=argparse.SUPPRESS)
    _add_scenario_args(p, "paper")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default="out", help="directory for the figures (default %(default)s)")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("train", help="train the gain network; writes torch state, ONNX, metadata, loss plot")
    p.add_argument("--out", help="output directory (default: a new out/train-<time>; `--out models` replaces "
                                 "the committed model)")
    p.add_argument("--epochs", type=epochs, default=200)
    p.add_argument("--samples", type=samples, default=1000, help="situations to train on")
    p.add_argument("--mode", choices=["search", "rollout"], default="search",
                   help="search: targets by gain search; rollout: backpropagate through the closed loop")
    p.add_argument("--seed", type=seed_int, default=0)
    p.add_argument("--saturation", choices=["paper", "limits"], default="paper",
                   help="eq. 41's lx: paper 0.1 m/s (proposed-paper) or from the robot's limits (proposed)")
    p.add_argument("--scheduler", help="search mode: run the gain search on this Dask scheduler (default: a local "
                                       "cluster); the same seed gives the same model either way")
    p.add_argument("--workers", type=count, help="local cluster: worker processes (default: one per core)")
    _add_robot_arg(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("export", help="quantise the gain network into the firmware's C header; prints the C error")
    p.add_argument("--model", help="ONNX gain model (6-50-50-2; default: the committed models/gain_mlp.onnx)")
    p.add_argument("--bits", type=int, choices=[8, 16], default=8, help="weight bits (default %(default)s)")
    p.add_argument("--out", help="header to write (default: the firmware's generated/gain_mlp.h)")
    p.add_argument("--per-tensor", action="store_true", help="one scale per weight tensor (default: per row)")
    _add_robot_arg(p)
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("track", help="track a path on the robot (or, with no --port, on the emulated robot)")
    p.add_argument("trajectory", help="circle, lemniscate, line, step, or FILE.csv (columns t,x,y; streamed)")
    _add_port_args(p)
    p.add_argument("--controller", choices=["proposed", "proposed-paper", "kinematic"], default=None,
                   help="proposed (default): the improved controller, on an emulated robot built with the robot's "
                        "own network (models/ROBOT/); proposed-paper: the paper's, the committed firmware")
    p.add_argument("--disturbance", default="none", help="of the emulated plant (as for sim)")
    p.add_argument("--duration", type=duration_s, default=None)
    p.add_argument("--log", metavar="FILE.csv|FILE.mcap", help="run log: telemetry, the point h (and the true h when emulated)")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--json", action="store_true")
    p.add_argument("--quiet", action="store_true", help="no live progress line")
    _add_control_rate_arg(p, "emulated: the firmware is built at it; --port: the rate the robot's firmware must "
                             "report (default: follow what it reports)")
    _add_key_arg(p)
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("emulate", help="start an emulated robot whose link is a pty any serial client can open")
    _add_emulator_arg(p)
    p.add_argument("--target", dest="emulator", action=_DeprecatedAlias, use_instead="--emulator",
                   choices=["native", "qemu", "python"])
    p.add_argument("--speed", type=speed_x, default=1.0, help="times real time (default 1)")
    p.add_argument("--pd-rate", type=int, choices=limits.PD_RATES_HZ, default=None,
                   help="wheel PD rate of the firmware build, Hz (default: the robot file's, at least "
                        "the control rate)")
    _add_control_rate_arg(p, "the firmware is built at it")
    _add_robot_arg(p)
    p.add_argument("--disturbance", default="none")
    p.add_argument("--duration", type=duration_s, default=None,
                   help="stop after this many seconds, wall clock (default: until Ctrl-C)")
    p.add_argument("--for", dest="duration", type=duration_s, action=_DeprecatedAlias, use_instead="--duration")
    p.add_argument("--truth-log", metavar="FILE.csv|FILE.mcap", help="the plant's true axle pose and the duties, every tick "
                   "(a run log: t, x_c, y_c, psi, duty_left, duty_right; FILE.mcap for MCAP)")
    p.add_argument("--link", metavar="fd:N", help="use this inherited descriptor (e.g. a pty master) as the link")
    p.add_argument("--key", metavar="FILE", help="provision this link key at start: the robot then acts only on "
                                                 "commands signed with it")
    p.set_defaults(func=cmd_emulate)

    p = sub.add_parser("identify", help="system identification: run an excitation and log it, fit eq. 12's alpha")
    p.add_argument("action", choices=["run", "fit"])
    p.add_argument("fit_log", nargs="?", metavar="LOG", help="for fit: the log identify run wrote (.csv or .mcap)")
    _add_port_args(p)
    p.add_argument("--duration", type=duration_s, default=60.0, help="run: seconds of excitation (default 60)")
    p.add_argument("--radius", type=positive, default=2.0, help="run: stop if the robot leaves this circle [m]")
    p.add_argument("--seed", type=seed_int, default=0)
    p.add_argument("--noise", type=non_negative, default=0.0,
                   help="run, emulated: Gaussian noise sigma on the logged wheel speeds [rad/s]")
    p.add_argument("--log", metavar="FILE.csv|FILE.mcap", help="run: the log to write (default identify.csv)")
    p.add_argument("--out", help="fit: the robot file to write")
    p.add_argument("--base", metavar="NAME|FILE", help="fit: the robot the identified one is based on (geometry, "
                   "motors; default: the robot the log names)")
    p.add_argument("--name", help="fit: name of the identified robot (default: the --out file's stem)")
    p.add_argument("--compare", action="store_true", help="fit: also show the base robot's derived alpha and the error")
    p.add_argument("--quiet", action="store_true")
    _add_key_arg(p)
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("bench", help="measure the performance figures (firmware tick, sizes, FIL, sim, link, training)")
    p.add_argument("--quick", action="store_true", help="short runs and small batches (CI); every row still printed")
    p.add_argument("--json", action="store_true")
    _add_robot_arg(p)
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("sweep", help="Monte Carlo study from a TOML spec on Dask (docs/sweep.md); resumable")
    p.add_argument("spec", help="the sweep spec (TOML; examples/sweep/*.toml)")
    p.add_argument("--out", help="results CSV, appended as runs finish and resumed from (default SPEC-results.csv)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=workers, help="local cluster: worker processes (default: one per core)")
    p.add_argument("--plot", help="draw the IAE distributions to this PNG")
    p.add_argument("--json", action="store_true")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("flash", help="write the STM32 image and verify it (ROM bootloader, ST-Link or OpenOCD)")
    p.add_argument("file", nargs="?", help="image (.bin, .hex or .elf; default firmware/build/stm32f4/wmr.bin)")
    p.add_argument("--via", choices=["serial", "stlink", "openocd"], default="serial")
    p.add_argument("--port", type=_port, help="for --via serial: the USB-serial adapter on USART1")
    p.add_argument("--baud", type=int, choices=limits.BAUD_RATES, default=115200, metavar="BAUD")
    p.add_argument("--board", default="wmr_f405", help="board file name (firmware/boards/NAME.toml): its image "
                   "and, over serial, the chip id expected (default wmr_f405)")
    p.add_argument("--verbose", action="store_true", help="print the tool's output")
    p.set_defaults(func=cmd_flash)

    p = sub.add_parser("plot", help="draw path vs reference, error and control history from CSV logs")
    p.add_argument("logs", nargs="+", metavar="LOG", help="run logs (CSV or MCAP) of sim, track or teleop (several: overlaid)")
    p.add_argument("--out", metavar="FILE.png", help="default: the first log's name with .png")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("params", help="list, get or set the firmware's parameters (it range-checks them)")
    # one subcommand each, so their options may come before or after NAME and VALUE
    actions = p.add_subparsers(dest="action", required=True, parser_class=_Parser, metavar="{list,get,set}")
    for action, about in (("list", "every parameter with its value, range and unit"),
                          ("get", "one parameter"), ("set", "one parameter (range-checked by the firmware)")):
        q = actions.add_parser(action, help=about)
        if action != "list":
            q.add_argument("name", metavar="NAME")
        if action == "set":
            q.add_argument("value", metavar="VALUE", type=_number(float))
        _add_port_args(q)
        _add_key_arg(q)
        q.set_defaults(func=cmd_params)

    p = sub.add_parser("teleop", help="drive the robot from the keyboard (arrows/WASD, space stops, q quits)")
    _add_port_args(p)
    _add_key_arg(p)
    p.add_argument("--keys", metavar="SCRIPT", help="scripted keys, one per 0.1 s ('.' = none, <up> etc.)")
    p.add_argument("--log", metavar="FILE.csv|FILE.mcap", help="run log of the telemetry")
    p.set_defaults(func=cmd_teleop)

    p = sub.add_parser("stop", help="emergency stop (ESTOP ENGAGE): needs no key, a robot with one obeys an unsigned "
                                    "stop (docs/security.md)")
    _add_port_args(p)
    p.add_argument("--key", metavar="FILE", help="sign the stop with this link key (not needed to stop)")
    p.set_defaults(func=cmd_stop)

    p = sub.add_parser("info", help="what is on the other end: firmware build, protocol, robot file, key")
    _add_port_args(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("listen", help="print (or log) the robot's telemetry without commanding it")
    _add_port_args(p)
    p.add_argument("--duration", type=duration_s, default=None,
                   help="stop after this many robot seconds (default: until Ctrl-C; 5 s on an emulated robot)")
    p.add_argument("--for", dest="duration", type=duration_s, action=_DeprecatedAlias, use_instead="--duration")
    p.add_argument("--log", metavar="FILE.csv|FILE.mcap", help="write the telemetry here (run log) instead of printing it")
    p.add_argument("--key", metavar="FILE", help="the robot's link key: listen sends no command, but an emulated "
                                                 "robot gets it provisioned, and a real one is checked to have one")
    p.set_defaults(func=cmd_listen)

    p = sub.add_parser("keys", help="link keys for signed commands: new makes one, provision writes it to the "
                                    "robot over its debug port (docs/security.md)")
    p.add_argument("action", choices=["new", "provision"])
    p.add_argument("--out", metavar="FILE", help="new: where to write it (default ~/.config/wmr-fil/link.key); "
                                                 "never overwritten")
    p.add_argument("--port", type=_port, help="provision: the robot's debug port (USART2 over a cable)")
    p.add_argument("--baud", type=int, choices=limits.BAUD_RATES, default=115200, metavar="BAUD")
    p.add_argument("--key", metavar="FILE", help="provision: the new key (default ~/.config/wmr-fil/link.key)")
    p.add_argument("--old-key", metavar="FILE", help="provision: the robot's current key, to sign a rotation")
    p.add_argument("--clear", action="store_true", help="provision: remove the robot's key (signed with --old-key)")
    p.set_defaults(func=cmd_keys)
    return parser


def cmd_info(args: argparse.Namespace) -> int:
    from .info import robot_info
    with _robot_link(args) as (link, tick):
        for key, value in robot_info(link, tick).rows():
            print(f"{key:<18} {value}")
    return 0


def cmd_listen(args: argparse.Namespace) -> int:
    from .info import listen
    from .params import get_param
    seconds = args.duration if args.duration is not None else (None if args.port else 5.0)
    with _robot_link(args) as (link, tick):
        a = get_param(link, "a").value if args.log else 0.0  # the point h of the log
        count = listen(link, tick, seconds, args.log, lambda line: print(line, flush=True), a)
    if args.log:
        print(f"wrote {args.log} ({count} telemetry messages)")
    return 0


def _report_bug(exc: BaseException) -> str:
    """Write the traceback to a file and return its path."""
    fd, path = tempfile.mkstemp(prefix="host-tool-bug-", suffix=".txt")
    with os.fdopen(fd, "w") as f:
        f.write(f"host-tool {__version__}, argv {sys.argv!r}\n")
        f.write("".join(traceback.format_exception(type(exc), exc, exc.__traceback__)))
    return path


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except (WmrError, ProtocolError, OSError) as exc:  # the user can fix these; the message says how
        print(f"host-tool: error: {exc}", file=sys.stderr)
        return int(getattr(exc, "exit_status", EXIT_USAGE))
    except KeyboardInterrupt:
        print("host-tool: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - anything else is a bug in host-tool
        path = _report_bug(exc)
        print(f"host-tool: internal error (a bug, please report it): {type(exc).__name__}: {exc}; "
              f"traceback in {path}", file=sys.stderr)
        return EXIT_BUG


if __name__ == "__main__":
    sys.exit(main())
