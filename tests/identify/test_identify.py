"""System identification on the emulated robot: `identify run` then `identify fit` recovers the
robot file's alpha (eq. 13 from its body, motors and wheel loop: an independent truth) and
predicts held-out wheel speeds; bad logs are refused with one line that says why."""
from __future__ import annotations

import numpy as np
import pytest

from wmrfil.cli import main
from wmrfil.identify.fit import fit_log, read_identify_log
from wmrfil.identify.motor_fit import truth_of
from wmrfil.robots import load_robot

NOISE = 0.1  # rad/s of white noise on the logged wheel speeds, on top of encoder quantisation


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    out = {}
    for name in ("table2", "mini", "cart"):
        path = tmp_path_factory.mktemp("id") / f"{name}.csv"
        assert main(["identify", "run", "--robot", name, "--duration", "60", "--noise", str(NOISE), "--quiet",
                     "--log", str(path)]) == 0
        out[name] = path
    return out


@pytest.mark.parametrize("name", ["table2", "mini", "cart"])
def test_fit_recovers_alpha_within_5_percent_and_predicts_held_out_wheel_speeds(logs, name):
    robot = load_robot(name)
    truth = np.array(robot.derived_alpha())
    result = fit_log(read_identify_log(logs[name]), robot)
    rel = np.abs(result.alpha - truth) / np.abs(truth)
    print(f"[{name}] alpha error {np.round(rel * 100, 2)} %, NRMSE {result.nrmse}")
    assert rel.max() < 0.05, f"{name}: {result.table(tuple(truth))}"
    assert max(result.nrmse.values()) < 0.05
    # the confidence intervals are honest enough to contain the truth for the well-excited terms
    for i in (0, 1, 3, 5):
        assert abs(result.alpha[i] - truth[i]) < 3 * result.ci95[i] + 1e-3 * truth[i]


@pytest.mark.parametrize("name", ["table2", "mini", "cart"])
def test_fit_recovers_the_motor_level_constants_from_the_duties(logs, name):
    # the truth: the robot file's g = K_a V_s / R_a, c = K_a K_b / R_a + B_e and I_e, independent of the fit
    robot = load_robot(name)
    truth = np.array(truth_of(robot))
    motor = fit_log(read_identify_log(logs[name]), robot).motor
    assert motor is not None
    rel = np.abs(motor.values - truth) / truth
    print(f"[{name}] motor error {np.round(rel * 100, 2)} %, NRMSE {motor.nrmse}")
    # g and c within 5 %; I_e, a third to two thirds of the rotation's inertia on these robots, within 10 %
    # (the cart's, 33 % of its rotational inertia, is the least excited: measured 8 %, its CI +-21 %)
    assert rel[0] < 0.05 and rel[1] < 0.05 and rel[2] < 0.10, motor.table(tuple(truth))
    assert max(motor.nrmse.values()) < 0.05
    assert np.all(np.abs(motor.values - truth) < 3 * motor.ci95 + 0.01 * truth)
    # K_a = K_b from g with the base's R_a: the robot files' motors are SI-ideal (K_a = K_b)
    assert motor.torque_constant == pytest.approx(robot.physical.motor.torque_constant, rel=0.05)


def test_a_log_without_duties_fits_alpha_and_says_why_not_the_motor(logs, tmp_path):
    head, columns, rows = _rows(logs["table2"])
    keep = [i for i, c in enumerate(columns.split(",")) if not c.startswith("duty_")]
    stripped = tmp_path / "no-duties.csv"
    stripped.write_text("\n".join([head, *(",".join(r.split(",")[i] for i in keep) for r in [columns, *rows])]) + "\n")
    result = fit_log(read_identify_log(stripped), load_robot("table2"))
    assert result.motor is None and "no duty_left, duty_right" in result.motor_note
    assert "not fitted" in result.table()


def test_fit_writes_a_robot_file_that_loads_and_simulates(logs, tmp_path, capsys):
    out = tmp_path / "mine.toml"
    assert main(["identify", "fit", str(logs["mini"]), "--out", str(out)]) == 0
    mine = load_robot(str(out))
    assert mine.name == "mine" and mine.identified_alpha is not None and mine.emulatable
    # its [motor] is the identified one: the emulated robot of the file is the identified motor
    fitted = fit_log(read_identify_log(logs["mini"]), load_robot("mini")).motor
    assert fitted is not None and mine.physical is not None
    assert mine.physical.motor.rotor_gear_inertia == pytest.approx(fitted.values[2], rel=1e-5)
    assert mine.physical.motor.torque_constant == pytest.approx(fitted.torque_constant, rel=1e-5)
    assert main(["sim", "circle", "--robot", str(out), "--controller", "kinematic", "--duration", "2"]) == 0


def _rows(path):
    lines = path.read_text().splitlines()
    return lines[0], lines[1], lines[2:]


@pytest.mark.parametrize("damage, why", [
    (lambda rows: rows[:150], "too few samples: 150"),
    (lambda rows: rows[:300] + rows[305:], "gap in the log"),
    (lambda rows: rows[:200] + [rows[201], rows[200]] + rows[202:], "time is not increasing"),
    (lambda rows: rows[:100] + ["1,2"] + rows[101:], "missing or non-numeric value"),
])
def test_bad_logs_are_refused_with_one_line(logs, tmp_path, capsys, damage, why):
    head, columns, rows = _rows(logs["table2"])
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join([head, columns, *damage(rows)]) + "\n")
    assert main(["identify", "fit", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and why in err


def test_a_log_without_excitation_is_refused(tmp_path, capsys):
    path = tmp_path / "still.csv"
    assert main(["teleop", "--keys", "." * 300, "--log", str(path)]) == 0  # the robot standing still
    capsys.readouterr()
    assert main(["identify", "fit", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "too little excitation in u_cmd" in err


def test_the_identify_log_is_a_run_log_plot_and_fit_read_in_both_formats(logs, tmp_path, capsys):
    """identify run writes the one log schema (t[s] first, name[unit] headers, the robot and base
    period as metadata): `host-tool plot` draws it, and the same run written as MCAP reads back to
    the same samples and metadata."""
    from wmrfil.logs import read_log, write_log
    csv_log = read_log(logs["mini"])
    header = logs["mini"].read_text().splitlines()[:2]
    base_period = 1.0 / load_robot("mini").wheel_loop.rate_hz  # the wheel speeds' measuring period
    assert header[0] == f"# wmr-run robot=mini base_period_s={base_period:g}"
    assert header[1].startswith("t[s],x_c[m],y_c[m],psi[rad],x_ref[m]") and "u_cmd[m/s]" in header[1]
    assert {"x_h", "y_h", "duty_left", "duty_right"} <= set(csv_log.names)
    assert main(["plot", str(logs["mini"]), "--out", str(tmp_path / "id.png")]) == 0
    mcap = tmp_path / "mini.mcap"
    write_log(csv_log, mcap)
    back = read_log(mcap)
    assert back.names == csv_log.names and back.meta == csv_log.meta == {"robot": "mini", "base_period_s": f"{base_period:g}"}
    for name in csv_log.names:
        assert np.array_equal(back[name], csv_log[name]), name
    a, b = read_identify_log(logs["mini"]), read_identify_log(mcap)
    assert a.base_period == b.base_period == pytest.approx(base_period) and a.robot == b.robot == "mini"
    assert np.array_equal(a.wheels, b.wheels) and np.array_equal(a.command, b.command)
