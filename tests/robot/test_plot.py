from wmrfil.cli import main


def test_plot_a_sim_log(tmp_path, capsys):
    log = tmp_path / "run.csv"
    assert main(["sim", "circle", "--controller", "kinematic", "--duration", "5", "--log", str(log)]) == 0
    assert main(["plot", str(log)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_plot_errors(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "missing.csv")]) == 2
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    assert main(["plot", str(bad)]) == 2
    broken = tmp_path / "broken.csv"
    broken.write_text("t,x_ref,y_ref,x,y,u_cmd,w_cmd\n0,1,0,0,0,0,0\n0.1,1,x,0,0,0,0\n")
    assert main(["plot", str(broken)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "missing.csv: no such file" in err[0]
    assert "bad.csv:1: not a wmr log" in err[1]
    assert "broken.csv:3: missing or non-numeric" in err[2]


def test_plot_a_teleop_log(tmp_path, capsys):
    log = tmp_path / "drive.csv"
    assert main(["teleop", "--keys", "www" + "." * 10, "--log", str(log)]) == 0
    assert main(["plot", str(log), "--out", str(tmp_path / "drive.png")]) == 0
    assert "teleop log" in capsys.readouterr().out
    assert (tmp_path / "drive.png").stat().st_size > 10_000
