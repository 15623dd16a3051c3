"""Robot files: the built-in robots load, bad files exit 2 with one line naming the key, and the
robot file reaches the simulator, the emulator and the firmware's parameters."""
from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from wmrfil.cli import main
from wmrfil.model import alpha_eq13
from wmrfil.robots import RobotFileError, builtin_names, load_robot

TABLE2 = load_robot("table2")


def test_every_builtin_robot_loads_and_the_identified_sets_keep_their_published_alpha():
    names = builtin_names()
    assert {"table2", "table2-kpt50", "pioneer3dx", "pioneer3dx-nolaser", "pioneer3dx-laut2011", "khepera3"} <= set(names)
    for name in names:
        robot = load_robot(name)
        assert robot.name == name and len(robot.alpha()) == 6
    # Martins' Simulink library th1..th6, as published (references.md)
    assert load_robot("pioneer3dx").alpha() == (0.2604, 0.2509, -0.000499, 0.9965, 0.00263, 1.0768)
    assert load_robot("khepera3").alpha() == (0.0228, 0.0568, -0.0001, 1.0030, 0.0732, 0.9981)


def test_default_robot_alpha4_by_hand_and_the_earlier_robot_is_eq13_with_kpt_50():
    # feed-forward kff = K_b / V_s, kp = 0: alpha4 = 1 + R_a B_e / (K_a K_b) = 1 + 5 * 0.001 / 0.09
    assert TABLE2.alpha()[3] == pytest.approx(1 + 5 * 0.001 / 0.09, rel=1e-12)
    old = load_robot("table2-kpt50")
    assert old.physical is not None
    eq13 = alpha_eq13(old.physical, 50.0, 5.0, 50.0, 5.0)
    assert np.allclose(old.alpha(), eq13, rtol=1e-6)  # the file's [dynamics] is eq. 13 with K_PT = K_PR = 50
    assert old.alpha()[3] == pytest.approx(1.1533, abs=1e-4)


def _write(tmp_path, text: str):
    path = tmp_path / "bot.toml"
    path.write_text(text)
    return path


BASE = resources.files("wmrfil.robots").joinpath("table2.toml").read_text()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("mass = 3.0", "mass = 3.0\nmas = 2"), "unknown key 'body.mas'"),
    (lambda t: t.replace("track = 0.30             # m, table 2\n", ""), "missing value geometry.track [m]"),
    (lambda t: t.replace("wheel_radius = 0.05 ", "wheel_radius = 5.0 "), "geometry.wheel_radius = 5.0 m is out of range"),
    (lambda t: t.replace("counts_per_rev = 1320", "counts_per_rev = 13.5"), "encoder.counts_per_rev must be a whole"),
    (lambda t: t.replace("u_max = 1.75", "u_max = \"fast\""), "limits.u_max must be a number [m/s]"),
    (lambda t: t + "\n[wheels]\nn = 2\n", "unknown key 'wheels'"),
    (lambda t: t.replace("[motor]", "[motr]"), "unknown key 'motr'"),
    (lambda t: t.replace("[limits]", "[limits"), "not valid TOML"),
])
def test_bad_robot_files_exit_2_with_one_line_naming_the_key(tmp_path, capsys, edit, message):
    path = _write(tmp_path, edit(BASE))
    with pytest.raises(RobotFileError, match=message.replace("[", r"\[").replace("(", r"\(")):
        load_robot(str(path))
    assert main(["sim", "circle", "--robot", str(path), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(path) in err


def test_unknown_robot_name_and_an_unemulatable_robot_exit_2(capsys, tmp_path):
    assert main(["sim", "circle", "--robot", "tank"]) == 2
    assert "unknown robot 'tank'" in capsys.readouterr().err
    # an identified set without a [wheel_loop] (the shipped ones have one: eq.-12-level emulation)
    text = load_robot("pioneer3dx").source and (resources_text("pioneer3dx").split("[wheel_loop]")[0])
    path = tmp_path / "bare.toml"
    path.write_text(text.replace('name = "pioneer3dx"', 'name = "bare"'))
    assert main(["track", "circle", "--robot", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "not emulated" in err and "bare" in err


def resources_text(name: str) -> str:
    from importlib import resources
    return (resources.files("wmrfil.robots") / f"{name}.toml").read_text()


def test_robot_option_on_every_command_that_involves_a_robot():
    from wmrfil.cli import build_parser
    parser = build_parser()
    for argv in (["sim", "circle"], ["compare"], ["train"], ["export"], ["emulate"], ["track", "circle"],
                 ["bench"], ["identify", "run"], ["teleop"], ["params", "list"]):
        assert parser.parse_args([*argv, "--robot", "mini"]).robot == "mini", argv


def test_the_emulated_firmware_is_configured_from_the_robot_file(capsys):
    assert main(["params", "get", "wheel_radius", "--robot", "mini"]) == 0
    assert "0.03" in capsys.readouterr().out
    assert main(["params", "get", "counts_per_rev", "--robot", "cart"]) == 0
    assert "2048" in capsys.readouterr().out


def test_track_warns_when_the_gain_model_was_trained_for_another_robot(capsys):
    from wmrfil.resources import model_path
    from wmrfil.robots.check import model_robot
    trained_for = model_robot(model_path())
    assert trained_for is not None  # the committed model's metadata names its robot
    other = "mini" if trained_for != "mini" else "cart"
    # proposed-paper runs the committed network whatever the robot; proposed the robot's own (models/<robot>/)
    assert main(["track", "circle", "--robot", other, "--controller", "proposed-paper", "--duration", "1",
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert f"trained for robot '{trained_for}', not '{other}'" in err
    assert main(["track", "circle", "--robot", trained_for, "--controller", "proposed-paper", "--duration", "1",
                 "--quiet"]) == 0
    assert "trained for" not in capsys.readouterr().err
    assert main(["track", "circle", "--robot", other, "--duration", "1", "--quiet"]) == 0
    assert "trained for" not in capsys.readouterr().err  # its own network


@pytest.mark.parametrize("robot", ["khepera3", "pioneer3dx"])
def test_a_robot_network_from_before_the_robot_record_is_known_as_its_robots(robot, capsys):
    # these networks' metadata names their robot only in its training situations
    from wmrfil.controllers.proposed import robot_model_path
    from wmrfil.robots.check import model_robot
    model = robot_model_path(robot)
    assert model.parent.name == robot
    assert model_robot(model) == robot
    assert main(["track", "circle", "--robot", robot, "--duration", "1", "--quiet"]) == 0
    assert "trained for" not in capsys.readouterr().err


def test_a_model_whose_metadata_names_no_robot_is_unnamed(tmp_path):
    from wmrfil.robots.check import model_robot
    (tmp_path / "m.json").write_text('{"format": "wmrfil-gain-mlp/1", "situations": {"horizon_s": 3.0}}')
    assert model_robot(tmp_path / "m.onnx") is None
    (tmp_path / "m.json").write_text("[1, 2]")
    assert model_robot(tmp_path / "m.onnx") is None


def test_the_committed_robot_header_is_the_default_robot_files():
    """firmware/generated/robot_params.h is generated (export --robot), never hand-edited: drift check,
    and what the twin reads from it is the robot file's firmware parameters (float32)."""
    from wmrfil.resources import generated_header
    from wmrfil.robots.header import HEADER_NAME, read_robot_header, render_robot_header
    path = generated_header(HEADER_NAME)
    assert path.read_text() == render_robot_header(TABLE2), "run host-tool export --robot table2"
    compiled = read_robot_header(path)
    for name, value in TABLE2.firmware_params().items():
        assert compiled[name] == pytest.approx(value, rel=1e-7), name


def test_a_robot_the_firmware_cannot_take_is_refused_at_export():
    from wmrfil.robots.header import render_robot_header
    with pytest.raises(RobotFileError, match=r"pd_kp = 0.208333 is outside the firmware's range \[0, 0.07\]"):
        render_robot_header(load_robot("table2-kpt50"))
