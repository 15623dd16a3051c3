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
    (["sim", "--trajectory", "spiral"], "unknown trajectory 'spiral'"),
    (["sim", "--trajectory", "circle", "--controller", "lqg"], "unknown controller 'lqg'"),
    (["sim", "--trajectory", "circle", "--duration", "abc"], "not a number: 'abc'"),
    (["sim", "--trajectory", "circle", "--duration", "0"], "must be > 0"),
    (["sim", "--trajectory", "circle", "--noise", "-1"], "must be >= 0"),
    (["sim", "--trajectory", "circle", "--seed", "1.5"], "not a number: '1.5'"),
    (["sim", "--trajectory", "circle", "--disturbance", "wind"], "unknown disturbance 'wind'"),
    (["sim", "--trajectory", "circle", "--plant", "hover"], "invalid choice: 'hover'"),
    (["sim", "--trajectory", "circle", "--robot", "tank"], "unknown robot 'tank'"),
    (["sim", "--trajectory", "/nonexistent/p.csv"], "/nonexistent/p.csv: no such file"),
    (["sim"], "required: --trajectory"),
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
    code, _, err = run(capsys, "sim", "--trajectory", str(bad))
    assert code == 2 and f"{bad}:3: not a number" in err
    code, _, err = run(capsys, "sim", "--trajectory", "line", "--controller", "kinematic", "--duration", "1",
                       "--log", str(tmp_path / "no" / "dir" / "log.csv"))
    assert code == 2 and "No such file or directory" in err and err.count("\n") == 1


def test_errors_from_the_installed_script_have_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "wmrfil", "sim", "--trajectory", "nope"], capture_output=True,
                          text=True)
    assert proc.returncode == 2 and proc.stderr.startswith("host-tool: error: unknown trajectory")
    assert "Traceback" not in proc.stderr


def test_sim_json_keys_and_step_metrics(capsys):
    code, out, _ = run(capsys, "sim", "--trajectory", "step", "--controller", "kinematic,pid", "--json")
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
    code, out, _ = run(capsys, "sim", "--trajectory", "circle", "--controller", "kinematic", "--duration", "5",
                       "--log", str(log), "--plot", str(png))
    assert code == 0 and "kinematic" in out
    lines = log.read_text().splitlines()
    assert lines[0].startswith("t,x_ref,y_ref,x,y,psi") and len(lines) == 51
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
