"""host-tool: a thin command line over the wmrfil library.

Every user error ends in one line on stderr and exit status 2; tracebacks are for bugs only.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Callable, NoReturn, Sequence

EXIT_USAGE = 2


class UsageError(Exception):
    """A problem with what the user asked for; the message says what."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not usage + message
        raise UsageError(message)


def _number(kind: Callable[[str], float], low: float | None = None, strict: bool = False) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite: '{text}'")
        if low is not None and (value <= low if strict else value < low):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low:g}: '{text}'")
        return value
    return parse


positive = _number(float, 0.0, strict=True)
non_negative = _number(float, 0.0)
seed_int = _number(int, 0)  # type: ignore[arg-type]
count = _number(int, 1)  # type: ignore[arg-type]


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
    from .model import ROBOT_NAMES, PlantKind
    if args.robot not in ROBOT_NAMES:
        raise UsageError(f"unknown robot '{args.robot}' (known: {', '.join(ROBOT_NAMES)})")
    return Scenario(plant=PlantKind(args.plant), disturbance=parse_disturbance(args.disturbance, args.noise),
                    robot_name=args.robot, duration=args.duration, seed=int(args.seed))


def _add_scenario_args(p: argparse.ArgumentParser, disturbance: str) -> None:
    p.add_argument("--plant", choices=["dynamic", "kinematic"], default="dynamic",
                   help="dynamic: eq. 12; kinematic: the robot follows commanded velocities exactly")
    p.add_argument("--disturbance", default=disturbance,
                   help="none, paper, kinematic, dynamic, slip, payload, sand; join with '+' (default %(default)s)")
    p.add_argument("--noise", type=non_negative, default=None, help="sigma of Gaussian noise on measured x, y [m]")
    p.add_argument("--robot", default="table2", help="table2 (eq. 13 from table 2) or a literature set")
    p.add_argument("--duration", type=positive, default=None, help="seconds (default: the path's own)")
    p.add_argument("--seed", type=seed_int, default=0)


def cmd_sim(args: argparse.Namespace) -> int:
    from .experiments import run_case, write_log
    from .plots import plot_cases
    from .report import metrics_table
    from .trajectories import trajectory_by_name
    trajectory = trajectory_by_name(args.trajectory)
    scenario = _scenario(args)
    cases = [run_case(name, trajectory, scenario) for name in _controllers(args.controller)]
    if args.log:
        log = Path(args.log)
        for case in cases:
            target = log if len(cases) == 1 else log.with_name(f"{log.stem}-{case.controller}{log.suffix}")
            write_log(case, target)
    if args.plot:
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


def cmd_train(args: argparse.Namespace) -> int:
    from .learn.progress import ProgressBar
    from .learn.train import TrainConfig, save, train
    config = TrainConfig(mode=args.mode, epochs=int(args.epochs), samples=int(args.samples), seed=int(args.seed))
    result = train(config, ProgressBar())
    paths = save(result, args.out)
    m = result.metadata
    cost = m["test_cost"]
    print(f"trained ({m['mode']}, seed {m['seed']}) in {m['training_time_s']:.1f} s: final loss "  # type: ignore[index]
          f"{m['final_train_loss']:.4g} (validation {m['final_validation_loss']:.4g}); test cost "
          f"{cost['model']:.4g} vs {cost['kinematic_baseline_k0.1']:.4g} with fixed gains 0.1")  # type: ignore[index]
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="host-tool", description="wmr-fil: simulate, train, flash and drive an NN-adaptive WMR")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("sim", help="simulate controllers on one path and print the metrics")
    p.add_argument("--trajectory", required=True, help="circle, lemniscate, line, step, or FILE.csv (columns t,x,y)")
    p.add_argument("--controller", default="all", help="a name, a comma list, or all")
    _add_scenario_args(p, "none")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per run")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--log", metavar="FILE.csv", help="per-step log (one file per controller if several)")
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser("compare", help="every controller on the paper's four paths: tables 3 and 4, figures")
    p.add_argument("--controller", default="all", help=argparse.SUPPRESS)
    _add_scenario_args(p, "paper")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default="out", help="directory for the figures (default %(default)s)")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("train", help="train the gain network; writes torch state, ONNX, metadata, loss plot")
    p.add_argument("--out", default="models", help="output directory (default %(default)s)")
    p.add_argument("--epochs", type=count, default=200)
    p.add_argument("--samples", type=count, default=1000, help="situations to train on")
    p.add_argument("--mode", choices=["search", "rollout"], default="search",
                   help="search: targets by gain search; rollout: backpropagate through the closed loop")
    p.add_argument("--seed", type=seed_int, default=0)
    p.set_defaults(func=cmd_train)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except UsageError as exc:
        print(f"host-tool: error: {exc}", file=sys.stderr)
    except (ValueError, OSError) as exc:  # the library's errors name the problem (file, line, value)
        print(f"host-tool: error: {exc}", file=sys.stderr)
    except KeyboardInterrupt:
        print("host-tool: interrupted", file=sys.stderr)
        return 130
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
