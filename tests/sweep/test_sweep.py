"""host-tool sweep: a 2-worker local Dask sweep, a killed-and-resumed sweep, bad specs, random paths."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from wmrfil.cli import main
from wmrfil.controllers import make_controller
from wmrfil.disturbances import parse_disturbance
from wmrfil.metrics import integral_errors
from wmrfil.model import Limits, robot_by_name
from wmrfil.sim import SimConfig, simulate
from wmrfil.sweep import parse_spec
from wmrfil.sweep.random_path import RandomPath
from wmrfil.sweep.runs import make_path
from wmrfil.sweep.variation import draw_variation

ROOT = Path(__file__).resolve().parents[2]
SMALL = """
[sweep]
name = "ci"
variations = 6
duration = 8.0
batch_size = 3

[variation]
mass = { normal = 0.15 }
inertia = { uniform = [-0.3, 0.3] }
torque_constant = { normal = 0.05 }
kff = { uniform = [-0.2, 0.2] }
payload_kg = { uniform = [0.0, 0.5] }

[paths]
names = ["circle"]
random = { count = 1, seed = 3 }

[disturbances]
names = ["none", "paper"]
noise_sigma = [0.01]

[controllers]
names = ["kinematic", "proposed"]

[firmware]
variations = 1
controllers = ["proposed"]
"""


def _host_tool(*argv: str, **kw: object) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    return subprocess.Popen([sys.executable, "-m", "wmrfil", *argv], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)  # type: ignore[call-overload]


def _rows(path: Path) -> list[dict[str, str]]:
    import csv
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:  # type: ignore[type-arg]
    tmp = tmp_path_factory.mktemp("sweep")
    spec = tmp / "ci.toml"
    spec.write_text(SMALL)
    out = tmp / "ci.csv"
    proc = _host_tool("sweep", str(spec), "--out", str(out), "--workers", "2", "--json", "--quiet",
                      "--plot", str(tmp / "ci.png"))
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr[-3000:]
    return out, json.loads(stdout)


def test_two_worker_local_sweep(uninterrupted: tuple[Path, dict]) -> None:  # type: ignore[type-arg]
    out, report = uninterrupted
    assert report["workers"] == 2
    rows = _rows(out)
    sim = [r for r in rows if r["engine"] == "sim"]
    firmware = [r for r in rows if r["engine"] == "firmware"]
    assert len(sim) == 2 * 2 * 2 * 6 and len(firmware) == 2 * 2 * 1 == report["runs"] - len(sim)
    assert report["computed"] == report["runs"] and report["resumed"] == 0
    assert (out.parent / "ci.png").stat().st_size > 10_000
    # a row is the run it names: the same robot variation through the reference simulator
    spec = parse_spec(SMALL)
    for r in (x for x in sim if x["variation"] in ("0", "4") and x["disturbance"] == "paper"):
        var = draw_variation(spec, int(r["seed"]), int(r["variation"]))
        dist = parse_disturbance(r["disturbance"], float(r["noise_sigma"]))
        path = make_path(spec, r["path"])
        ref = simulate(SimConfig(path, var.robot(spec, dist.payload_kg), nominal=robot_by_name("table2"),
                                 disturbance=dist, duration=8.0, seed=var.noise_seed),
                       make_controller(r["controller"], robot_by_name("table2")))
        err = ref.distance_error()[:, 0]
        iae, _, _ = integral_errors(err[:-1], 0.1)
        assert abs(float(r["iae"]) - iae) < 1e-9 and abs(float(r["final_error_m"]) - err[-1]) < 1e-9
    # the variations are different robots, and the summary and win rates are there
    assert len({r["alpha_1"] for r in sim}) == 6
    engines = {(g["engine"], g["controller"]) for g in report["groups"]}
    assert engines == {("sim", "kinematic"), ("sim", "proposed"), ("firmware", "proposed")}
    win = [w for w in report["win_rates"] if w["engine"] == "sim"]
    assert len(win) == 1 and win[0]["pairs"] == 2 * 2 * 6 and 0 <= win[0]["low"] <= win[0]["rate"] <= win[0]["high"]
    # the C firmware tracked: an undisturbed circle ends within a few cm (README: 0.097 m at 30 s)
    fw_circle = [r for r in firmware if r["path"] == "circle" and r["disturbance"] == "none"]
    assert fw_circle and float(fw_circle[0]["final_error_m"]) < 0.3


def test_killed_sweep_resumes_to_the_same_table(uninterrupted: tuple[Path, dict],
                                                tmp_path: Path) -> None:  # type: ignore[type-arg]
    full_out, full = uninterrupted
    spec = tmp_path / "ci.toml"
    spec.write_text(SMALL)
    out = tmp_path / "killed.csv"
    proc = _host_tool("sweep", str(spec), "--out", str(out), "--workers", "2", "--quiet", start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists() and out.read_text().count("\n") >= 4:  # header + some batches
            break
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)  # the command and its Dask workers, mid-sweep
    proc.communicate()
    kept = _rows(out)
    assert 3 <= len(kept) < full["runs"], "the sweep was not interrupted"
    resumed = _host_tool("sweep", str(spec), "--out", str(out), "--workers", "2", "--json", "--quiet")
    stdout, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr[-3000:]
    again = json.loads(stdout)
    assert again["resumed"] >= len(kept) - 2 and again["computed"] == full["runs"] - again["resumed"]
    assert again["groups"] == full["groups"] and again["win_rates"] == full["win_rates"]
    key = lambda r: tuple(r[k] for k in ("engine", "path", "disturbance", "controller", "variation"))  # noqa: E731
    assert sorted(_rows(out), key=key) == sorted(_rows(full_out), key=key)


@pytest.mark.parametrize("edit, key", [
    (("[variation]", "[variation]\nmas = { normal = 0.1 }"), "variation.mas: unknown key"),
    (("[sweep]", "[sweep]\nworkers = 3"), "sweep.workers: unknown key"),
    (('inertia = { uniform = [-0.3, 0.3] }', 'inertia = { uniform = [0.2, 0.2] }'),
     "variation.inertia.uniform: empty range [0.2, 0.2]"),
    (('names = ["kinematic", "proposed"]', 'names = ["kinematic", "lqr"]'),
     "controllers.names: unknown controller 'lqr'"),
    (('names = ["none", "paper"]', 'names = ["none", "gale"]'), "disturbances.names: unknown disturbance 'gale'"),
    (('mass = { normal = 0.15 }', 'mass = { normal = -0.1 }'), "variation.mass.normal: sigma must be > 0"),
    (('names = ["circle"]', 'names = ["spiral"]'), "paths.names: unknown path 'spiral'"),
    (("[sweep]", '[sweep]\nrobot = "table2"\nrobots = ["khepera3"]'), "sweep.robots: give robot or robots, not both"),
    (("[sweep]", '[sweep]\nrobots = ["table2", "rover"]'), "sweep.robots: unknown robot 'rover'"),
    (('names = ["kinematic", "proposed"]', 'names = ["kinematic", "proposed"]\nproposed = ["proposed", "pid"]'),
     "controllers.proposed: 'pid' is not among controllers.names"),
])
def test_bad_spec_exits_2_naming_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                         edit: tuple[str, str], key: str) -> None:
    spec = tmp_path / "bad.toml"
    assert edit[0] in SMALL
    spec.write_text(SMALL.replace(edit[0], edit[1], 1))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "r.csv")])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and f"{spec}: {key}" in err, err
    assert not (tmp_path / "r.csv").exists()


def test_random_paths_are_seeded_smooth_and_within_limits() -> None:
    limits = Limits(u_max=1.2, w_max=0.8)
    t = np.arange(0, 30.0 + 1e-9, 0.01)
    for index in range(5):
        p = RandomPath(7, index, 30.0, 0.6, limits=limits)
        r = p.sample(t)
        assert r.x_ref[0] == 0 and r.y_ref[0] == 0
        assert 0.6 * 1.2 * (1 - 1e-4) <= r.speed.max() <= 0.6 * 1.2 * (1 + 1e-6)  # the peak, to the grid
        assert np.abs(r.turn_rate).max() <= 0.6 * 0.8 * (1 + 1e-9)
        # the analytic velocity is the derivative of the position
        assert np.abs(np.gradient(r.x_ref, t)[1:-1] - r.x_ref_dot[1:-1]).max() < 1e-3
        assert np.array_equal(RandomPath(7, index, 30.0, 0.6, limits=limits).sample(t).x_ref, r.x_ref)
    assert not np.allclose(RandomPath(7, 0, limits=limits).sample(t).x_ref, RandomPath(8, 0, limits=limits).sample(t).x_ref)


def test_scheduler_address_runs_on_an_existing_cluster(tmp_path: Path) -> None:
    """`--scheduler ADDRESS`: the sweep connects to a cluster it did not start (here one in this
    process) and gives the rows a local run of the same spec gives."""
    import logging

    from distributed import LocalCluster

    from wmrfil.sweep import run_sweep
    from wmrfil.sweep.engine import run_sim_batch
    from wmrfil.sweep.runs import batches
    text = SMALL.replace('names = ["kinematic", "proposed"]', 'names = ["kinematic"]\nproposed = "kinematic"')
    text = text.replace("variations = 1\n", "variations = 0\n").replace("duration = 8.0", "duration = 2.0")
    spec = parse_spec(text)
    with LocalCluster(n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        report = run_sweep(spec, tmp_path / "r.csv", scheduler=cluster.scheduler_address)
    assert report.workers == 1 and report.runs_computed == report.runs_total == 2 * 2 * 6
    expected = [row for b in batches(spec) for row in run_sim_batch(spec, b)]
    key = lambda r: (r["path"], r["disturbance"], int(r["variation"]))  # noqa: E731
    assert sorted(_rows(tmp_path / "r.csv"), key=key) == sorted(expected, key=key)


SEVERAL = """
[sweep]
robots = ["table2", "khepera3"]
variations = 3
duration = 3.0

[variation]
alpha = { uniform = [-0.1, 0.1] }
payload_kg = { uniform = [0.1, 0.5] }

[paths]
names = ["circle", "line"]

[disturbances]
names = ["none", "paper"]

[controllers]
names = ["pid", "proposed", "proposed-paper"]
proposed = ["proposed", "proposed-paper"]
"""


def test_several_robots_and_proposed_controllers() -> None:
    """Each robot's runs are its nominal robot's controllers on its own variations (checked against
    the reference simulator), and the summary's per-(robot, disturbance) medians and conditions won
    are those of the rows (recomputed here)."""
    from wmrfil.sweep.engine import run_sim_batch
    from wmrfil.sweep.runs import batches
    from wmrfil.sweep.stats import summarise
    spec = parse_spec(SEVERAL)
    rows = [row for b in batches(spec) for row in run_sim_batch(spec, b)]
    assert len(rows) == 2 * 2 * 2 * 3 * 3 and {r["robot"] for r in rows} == {"table2", "khepera3"}
    for r in (x for x in rows if x["variation"] == "1" and x["path"] == "line" and x["disturbance"] == "paper"):
        var = draw_variation(spec, 0, 1)
        true = var.robot(spec, 0.0, r["robot"])
        nominal = robot_by_name(r["robot"])
        if r["robot"] == "khepera3":  # identified alpha: the payload does not act, alpha's factors do
            assert true.alpha == tuple(a * f for a, f in zip(nominal.alpha, var.alpha_factors or ()))
        ref = simulate(SimConfig(make_path(spec, "line", r["robot"]), true, nominal=nominal,
                                 disturbance=parse_disturbance("paper"), duration=3.0, seed=var.noise_seed),
                       make_controller(r["controller"], nominal))
        iae, _, _ = integral_errors(ref.distance_error()[:-1, 0], 0.1)
        assert abs(float(r["iae"]) - iae) < 1e-9
    # table2's payload draw is in its true alpha: its runs differ from khepera3's nominal-only ones
    assert len({r["alpha_1"] for r in rows if r["robot"] == "table2"}) == 3
    summary = summarise(rows, spec.proposed, spec.controllers)
    assert len(summary.conditions) == 4 and {w.proposed for w in summary.wins} == {"proposed", "proposed-paper"}
    for c in summary.conditions:
        robot, dist = c.condition.split(", ")
        for ctrl in spec.controllers:
            mine = [float(r["iae"]) for r in rows if (r["robot"], r["disturbance"], r["controller"]) == (robot, dist, ctrl)]
            assert len(mine) == c.runs == 6 and c.medians[ctrl] == float(np.median(mine))
        assert c.won["proposed"] == (c.medians["proposed"] <= c.medians["pid"])
    for w in summary.conditions_won:
        won = [c for c in summary.conditions if c.won[w.proposed]]
        assert w.won == len(won) and w.conditions == 4 and w.low <= w.won / 4 <= w.high
        assert len(w.lost) == 4 - w.won
