import json
import math
import subprocess
import sys

import pytest

from wmrfil.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, message", [
    (["sim", "spiral"], "unknown trajectory 'spiral'"),
    (["sim", "circle", "--controller", "lqg"], "unknown controller 'lqg'"),
    (["sim", "circle", "--duration", "abc"], "not a number: 'abc'"),
    (["sim", "circle", "--duration", "0"], "must be >= 0.1"),
    (["sim", "circle", "--noise", "-1"], "must be >= 0"),
    (["sim", "circle", "--seed", "1.5"], "not an integer: '1.5'"),
    (["sim", "circle", "--disturbance", "wind"], "unknown disturbance 'wind'"),
    (["sim", "circle", "--plant", "hover"], "invalid choice: 'hover'"),
    (["sim", "circle", "--robot", "tank"], "unknown robot 'tank'"),
    (["sim", "/nonexistent/p.csv"], "/nonexistent/p.csv: no such file"),
    (["sim"], "sim needs a path"),
    (["fly"], "invalid choice: 'fly'"),
])
def test_every_user_error_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_unreadable_csv_and_unwritable_log(capsys, tmp_path):
    bad = tmp_path / "p.csv"
    bad.write_text("t,x,y\n0,0,0\n1,one,1\n")
    code, _, err = run(capsys, "sim", str(bad))
    assert code == 2 and f"{bad}:3: not a number" in err
    code, _, err = run(capsys, "sim", "line", "--controller", "kinematic", "--duration", "1",
                       "--log", str(tmp_path / "no" / "dir" / "log.csv"))
    assert code == 2 and "No such file or directory" in err and err.count("\n") == 1


def test_errors_from_the_installed_script_have_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "wmrfil", "sim", "nope"], capture_output=True,
                          text=True)
    assert proc.returncode == 2 and proc.stderr.startswith("host-tool: error: unknown trajectory")
    assert "Traceback" not in proc.stderr


def test_sim_json_keys_and_step_metrics(capsys):
    code, out, _ = run(capsys, "sim", "step", "--controller", "kinematic,pid", "--json")
    assert code == 0
    rows = json.loads(out)
    assert [r["controller"] for r in rows] == ["kinematic", "pid"]
    for r in rows:
        for key in ("controller", "trajectory", "iae", "ise", "mae", "control_effort", "final_error_m",
                    "overshoot_pct", "settling_time_s", "oscillates"):
            assert key in r
        assert len(r["overshoot_pct"]) == 2 and r["step_times_s"] == [35.0, 65.0]


def test_sim_writes_log_and_plot(capsys, tmp_path):
    log, png = tmp_path / "run.csv", tmp_path / "run.png"
    code, out, _ = run(capsys, "sim", "circle", "--controller", "kinematic", "--duration", "5",
                       "--log", str(log), "--plot", str(png))
    assert code == 0 and "kinematic" in out
    lines = log.read_text().splitlines()
    assert lines[0].startswith("t[s],x_ref[m],y_ref[m],x_h[m],y_h[m],psi[rad],u[m/s]") and len(lines) == 51
    assert png.stat().st_size > 10_000


def test_compare_json_lists_every_baseline_on_every_paper_path(capsys, tmp_path):
    code, out, _ = run(capsys, "compare", "--json", "--out", str(tmp_path))
    assert code == 0
    rows = json.loads(out)
    seen = {(r["controller"], r["trajectory"]) for r in rows}
    for c in ("pid", "kinematic", "adaptive"):
        for p in ("circle", "lemniscate", "line", "step"):
            assert (c, p) in seen
    for r in rows:
        for key in ("iae", "ise", "mae", "control_effort", "final_error_m"):
            assert math.isfinite(r[key]), (r["controller"], r["trajectory"], key)
    assert sorted(f.name for f in tmp_path.glob("*.png")) == [
        "compare-circle.png", "compare-lemniscate.png", "compare-line.png", "compare-step.png"]


def test_version_names_the_package_version(capsys):
    from wmrfil import __version__
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"host-tool (wmrfil) {__version__}"


def test_a_bug_is_one_line_exit_1_and_its_traceback_in_the_named_file(capsys, monkeypatch):
    import wmrfil.experiments as experiments

    def broken(*_args, **_kwargs):
        return [1, 2][5]  # an IndexError: a bug, not something the user did
    monkeypatch.setattr(experiments, "run_case", broken)
    code, _, err = run(capsys, "sim", "line", "--controller", "kinematic")
    assert code == 1 and err.count("\n") == 1 and "internal error (a bug" in err and "IndexError" in err
    path = err.rsplit("traceback in ", 1)[1].strip()
    text = open(path).read()
    assert "Traceback" in text and "broken" in text


def test_a_value_error_inside_the_library_is_a_bug_not_a_user_error(capsys, monkeypatch):
    import wmrfil.experiments as experiments
    monkeypatch.setattr(experiments, "run_case", lambda *a, **k: float("x"))  # numpy/float ValueError
    code, _, err = run(capsys, "sim", "line", "--controller", "kinematic")
    assert code == 1 and "internal error" in err


def _asserts(source: str) -> list[int]:
    import ast
    return [n.lineno for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Assert)]


def test_production_code_has_no_assert():
    """`python -O` drops an assert: a check the code relies on is an if that raises (issue 13)."""
    from pathlib import Path

    import wmrfil
    assert _asserts("x = 1\nassert x is not None, 'why'\n") == [2]
    package = Path(wmrfil.__file__).parent
    found = [f"{p.relative_to(package)}:{line}" for p in sorted(package.rglob("*.py"))
             for line in _asserts(p.read_text())]
    assert len(list(package.rglob("*.py"))) > 50 and found == []


def test_deprecated_spelling_still_works_and_says_what_to_type(capsys):
    code, out, err = run(capsys, "sim", "--trajectory", "line", "--controller", "kinematic", "--duration", "1")
    assert code == 0 and "kinematic" in out
    assert "--trajectory is deprecated: use host-tool sim PATH" in err
    code, _, err = run(capsys, "sim", "line", "--trajectory", "circle")
    assert code == 2 and "two paths given" in err


def _visible_options() -> dict[str, dict[str, set[str]]]:
    """For every subcommand, dest -> the option strings its --help shows (deprecated aliases hidden)."""
    import argparse

    from wmrfil.cli import build_parser
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    out: dict[str, dict[str, set[str]]] = {}
    for name, parser in sub.choices.items():
        for action in parser._actions:
            if action.option_strings and action.help is not argparse.SUPPRESS and action.dest != "help":
                out.setdefault(name, {}).setdefault(action.dest, set()).update(action.option_strings)
    return out


def test_one_spelling_per_option_across_subcommands():
    """An option that means the same in two subcommands is spelled the same (issue 13): one visible
    spelling per destination, and of each group of synonyms at most one is in use anywhere."""
    spellings: dict[str, set[str]] = {}
    for options in _visible_options().values():
        for dest, flags in options.items():
            spellings.setdefault(dest, set()).update(flags)
    assert {d: f for d, f in spellings.items() if len(f) > 1} == {}
    used = set().union(*spellings.values())
    for synonyms in ({"--duration", "--for", "--seconds", "--time"}, {"--emulator", "--target"},
                     {"--out", "--output"}, {"--log", "--log-file"}, {"--robot", "--robot-file"}):
        assert len(used & synonyms) <= 1, sorted(used & synonyms)
    # the run length is --duration wherever a subcommand has one
    assert all("duration" in o for name, o in _visible_options().items()
               if name in ("sim", "track", "identify", "listen", "emulate"))


@pytest.mark.parametrize("command", ["listen", "emulate"])
def test_for_is_a_hidden_alias_of_duration(capsys, command):
    from wmrfil.cli import build_parser
    args = build_parser().parse_args([command, "--for", "2"])
    assert args.duration == 2.0
    assert "--for is deprecated: use --duration" in capsys.readouterr().err
    assert build_parser().parse_args([command, "--duration", "3"]).duration == 3.0
    assert build_parser().parse_args([command]).duration is None
    assert "--for" not in build_parser()._subparsers._group_actions[0].choices[command].format_help()


def test_train_writes_a_new_directory_by_default(monkeypatch, tmp_path):
    from wmrfil import cli
    monkeypatch.chdir(tmp_path)
    first = cli._new_run_dir("train")
    first.mkdir(parents=True)
    second = cli._new_run_dir("train")
    assert first.parent == second.parent == __import__("pathlib").Path("out") and first != second
    assert cli.build_parser().parse_args(["train"]).out is None  # no --out: never models/
