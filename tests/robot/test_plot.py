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
    broken.write_text("t[s],x_ref[m],y_ref[m],x_h[m],y_h[m],u_cmd[m/s],w_cmd[rad/s]\n0,1,0,0,0,0,0\n0.1,1,x,0,0,0,0\n")
    assert main(["plot", str(broken)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "missing.csv: no such file" in err[0]
    assert "bad.csv:1: not a wmr log" in err[1]
    assert "broken.csv:3: missing or non-numeric" in err[2]


def test_plot_a_teleop_log(tmp_path, capsys):
    log = tmp_path / "drive.csv"
    assert main(["teleop", "--keys", "www" + "." * 10, "--log", str(log)]) == 0
    assert main(["plot", str(log), "--out", str(tmp_path / "drive.png")]) == 0
    assert "wrote" in capsys.readouterr().out
    assert (tmp_path / "drive.png").stat().st_size > 10_000


def test_one_schema_for_sim_track_and_teleop_logs(tmp_path, capsys):
    """Every run log has t[s] first and the same named, unit-carrying plot columns; plot reads each."""
    logs = {"sim": tmp_path / "sim.csv", "track": tmp_path / "track.csv", "teleop": tmp_path / "teleop.csv"}
    assert main(["sim", "circle", "--controller", "kinematic", "--duration", "2", "--log", str(logs["sim"])]) == 0
    assert main(["track", "circle", "--emulator", "python", "--duration", "2", "--quiet", "--log",
                 str(logs["track"])]) == 0
    assert main(["teleop", "--emulator", "python", "--keys", "ww....", "--log", str(logs["teleop"])]) == 0
    for kind, path in logs.items():
        header = path.read_text().splitlines()[0].split(",")
        assert header[0] == "t[s]" and [h for h in header if h.startswith("t[")] == ["t[s]"], kind
        for column in ("x_h[m]", "y_h[m]", "x_ref[m]", "y_ref[m]", "u_cmd[m/s]", "w_cmd[rad/s]"):
            assert column in header, (kind, column)
    assert main(["plot", *map(str, logs.values()), "--out", str(tmp_path / "all.png")]) == 0
    assert "wrote" in capsys.readouterr().out


def test_float32_telemetry_prints_at_float32_precision(tmp_path):
    import csv

    import numpy as np
    log = tmp_path / "teleop.csv"
    assert main(["teleop", "--emulator", "python", "--keys", "wwww....", "--log", str(log)]) == 0
    rows = list(csv.DictReader(open(log)))
    texts = [r["u_cmd[m/s]"] for r in rows]
    assert "0.2" in texts  # 4 x 0.05 m/s, not 0.20000000298023224
    for text in texts + [r["psi[rad]"] for r in rows]:
        assert str(np.float32(text)) == text  # the shortest text of that float32, and it reads back to it


def test_mcap_log_has_the_csv_channels(tmp_path):
    from mcap.reader import make_reader
    import json
    csv_log, mcap_log = tmp_path / "run.csv", tmp_path / "run.mcap"
    for path in (csv_log, mcap_log):
        assert main(["sim", "line", "--controller", "kinematic", "--duration", "1", "--log", str(path)]) == 0
    header, *rows = [line.split(",") for line in csv_log.read_text().splitlines()]
    with open(mcap_log, "rb") as f:
        messages = list(make_reader(f).iter_messages())
    assert len(messages) == len(rows) == 10
    for (schema, channel, message), row in zip(messages, rows):
        sample = json.loads(message.data)
        assert channel.topic == "/wmr/run" and list(sample) == [h.split("[")[0] for h in header]
        assert message.log_time == round(float(row[0]) * 1e9)
        assert sample["x_h"] == float(row[header.index("x_h[m]")])
        assert channel.metadata["u_cmd"] == "m/s"
