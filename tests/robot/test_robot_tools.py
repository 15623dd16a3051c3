"""host-tool teleop, params and track over real serial ports against the emulated robot, and the
one-line failures: a port that does not open, a robot that does not answer, a protocol mismatch."""
from __future__ import annotations

import csv
import json
import os
import queue
import select
import subprocess
import sys
import threading
import tty

import pytest

from wmrfil.cli import main
from wmrfil.protocol import FrameDecoder, Mode, Version, encode_frame


def test_teleop_scripted_keys_on_the_emulated_robot(tmp_path, capsys):
    log = tmp_path / "teleop.csv"
    # 4 x forward, 10 periods of driving, 2 x left turn, 5 periods, space (stop), 5 periods, then q
    keys = "wwww" + "." * 10 + "aa" + "." * 5 + " " + "." * 5
    assert main(["teleop", "--keys", keys, "--log", str(log)]) == 0
    out = capsys.readouterr()
    assert "ESTOP sent" in out.err and "x_c " in out.out
    rows = list(csv.DictReader(open(log)))
    v = [float(r["u_cmd[m/s]"]) for r in rows]
    w = [float(r["w_cmd[rad/s]"]) for r in rows]
    modes = [int(r["mode[1]"]) for r in rows]
    assert max(v) == pytest.approx(0.2, abs=1e-6)  # 4 x 0.05 m/s
    assert max(w) == pytest.approx(0.5, abs=1e-6)  # 2 x 0.25 rad/s
    assert Mode.TELEOP in modes and modes[-1] == Mode.ESTOP
    assert v[-1] == 0.0 and w[-1] == 0.0
    x_end = float(rows[-1]["x_c[m]"]) - float(rows[0]["x_c[m]"])
    assert x_end > 0.1  # it drove forward


def test_teleop_respects_the_robot_speed_limit(capsys, tmp_path):
    log = tmp_path / "t.csv"
    assert main(["teleop", "--keys", "w" * 60 + "." * 5, "--log", str(log)]) == 0
    v = [float(r["u_cmd[m/s]"]) for r in csv.DictReader(open(log))]
    assert max(v) == pytest.approx(1.75, abs=1e-6)  # u_max of the firmware's parameter table


def test_params_list_get_set_and_range_error(capsys):
    assert main(["params", "list"]) == 0
    listing = capsys.readouterr().out
    assert "kx" in listing and "cmd_timeout_ms" in listing and len(listing.strip().splitlines()) >= 20
    assert main(["params", "get", "u_max"]) == 0
    assert "1.75" in capsys.readouterr().out
    assert main(["params", "set", "kx", "2.5"]) == 0
    assert "2.5" in capsys.readouterr().out
    assert main(["params", "set", "kx", "99"]) == 2
    err = capsys.readouterr().err
    assert "BAD_RANGE" in err and "kx accepts" in err and err.count("\n") == 1
    assert main(["params", "get", "nope"]) == 2
    assert "unknown parameter 'nope'" in capsys.readouterr().err
    # the options may come before NAME as well as after it
    assert main(["params", "get", "--emulator", "native", "u_max"]) == 0
    assert "1.75" in capsys.readouterr().out


def test_track_over_a_pty_pair_the_test_opened(tmp_path):
    """The test makes the pty pair, an emulator process serves one end, host-tool track the other."""
    master, slave = os.openpty()
    tty.setraw(slave)
    port = os.ttyname(slave)
    # real time (speed 1): the host's heartbeats then have the firmware's whole link timeout (0.5 s) to
    # arrive, as on a robot; at speed 10 that is 50 ms of wall time, which a loaded machine misses
    emulator = subprocess.Popen([sys.executable, "-m", "wmrfil", "emulate", "--link", f"fd:{master}", "--speed", "1",
                                 "--duration", "60"], pass_fds=(master,), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    os.close(master)
    try:
        # the emulator says it is up once its firmware runs (building and importing take seconds)
        assert emulator.stdout is not None and select.select([emulator.stdout], [], [], 60)[0], "emulator did not start"
        assert b"emulated robot" in emulator.stdout.readline()
        proc = subprocess.run([sys.executable, "-m", "wmrfil", "track", "circle", "--port", port, "--controller",
                               "kinematic", "--duration", "4", "--json", "--quiet"], capture_output=True, text=True,
                              timeout=120)
        assert proc.returncode == 0, proc.stderr
        row = json.loads(proc.stdout)[0]
        # every one of the 40 control steps: telemetry that arrives in one read is not dropped
        assert row["steps"] == 40 and row["target"] == port
        assert row["final_error_m"] < 0.5
    finally:
        emulator.terminate()
        emulator.wait(timeout=10)
        os.close(slave)


def test_a_port_that_cannot_be_opened(capsys):
    assert main(["params", "list", "--port", "/dev/ttyNOPE"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("host-tool: error: cannot open port /dev/ttyNOPE") and err.count("\n") == 1


def test_a_robot_that_does_not_answer(capsys):
    master, slave = os.openpty()
    tty.setraw(slave)
    try:
        assert main(["track", "circle", "--port", os.ttyname(slave), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "no answer from the robot" in err and err.count("\n") == 1
    finally:
        os.close(master)
        os.close(slave)


def test_a_protocol_mismatch_is_refused(capsys):
    master, slave = os.openpty()
    tty.setraw(slave)
    stop = threading.Event()

    def old_firmware() -> None:  # answers every frame with a VERSION of another definition
        decoder = FrameDecoder()
        os.set_blocking(master, False)
        while not stop.is_set():
            try:
                data = os.read(master, 256)
            except BlockingIOError:
                stop.wait(0.005)
                continue
            for _ in decoder.feed(data):
                os.write(master, encode_frame(Version(protocol_version=1, definition_hash=0xDEADBEEF,
                                                      build_id="wmr-old"), 0))

    thread = threading.Thread(target=old_firmware, daemon=True)
    thread.start()
    try:
        assert main(["params", "list", "--port", os.ttyname(slave)]) == 2
        err = capsys.readouterr().err
        assert "protocol mismatch" in err and "wmr-old" in err and err.count("\n") == 1
    finally:
        stop.set()
        thread.join()
        os.close(master)
        os.close(slave)


def test_params_set_says_whether_the_board_keeps_it(capsys):
    # the emulated robot (native, no --params file) has no storage: the tool says so
    assert main(["params", "set", "ky", "3.0"]) == 0
    out = capsys.readouterr().out
    assert "NOT stored" in out and "lost at reset" in out
    assert main(["params", "set", "param_storage", "1"]) == 2
    assert "BAD_STATE" in capsys.readouterr().err


def test_pyserial_urls_are_ports(capsys):
    # loop:// echoes our own frames back: a port that opens but where no robot answers
    assert main(["params", "list", "--port", "loop://"]) == 2
    assert "no answer from the robot on loop://" in capsys.readouterr().err
    assert main(["params", "list", "--port", "socket://127.0.0.1:9"]) == 2  # nothing listens on port 9
    assert "cannot open port socket://127.0.0.1:9" in capsys.readouterr().err


def test_teleop_in_a_plain_terminal(tmp_path):
    """teleop with a real terminal on stdin (a pty): keys typed, arrows as escape sequences, q quits."""
    import time
    master, slave = os.openpty()
    log = tmp_path / "term.csv"
    proc = subprocess.Popen([sys.executable, "-m", "wmrfil", "teleop", "--log", str(log)], stdin=slave,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    os.close(slave)
    # Type only once teleop shows its first telemetry line: by then the terminal is in cbreak mode.
    # Keys typed earlier are discarded by design (setcbreak flushes typed-ahead input, so a key
    # pressed while connecting never moves the robot), and a fixed wait was flaky under load.
    stderr_lines: "queue.Queue[bytes]" = queue.Queue()
    threading.Thread(target=lambda: [stderr_lines.put(chunk) for chunk in iter(lambda: proc.stderr.read1(4096), b"")],
                     daemon=True).start()
    seen = b""
    try:
        deadline = time.monotonic() + 120.0
        while b"x_c " not in seen:
            assert proc.poll() is None, f"teleop exited early: {seen.decode(errors='replace')}"
            assert time.monotonic() < deadline, f"no telemetry line from teleop in 120 s: {seen.decode(errors='replace')}"
            try:
                seen += stderr_lines.get(timeout=0.5)
            except queue.Empty:
                pass
        os.write(master, b"ww")  # two keys in one read
        time.sleep(0.3)
        for key in (b"\x1b[A", b"\x1b[D"):  # faster, left: arrow keys
            os.write(master, key)
            time.sleep(0.3)
        time.sleep(0.5)
        os.write(master, b"q")
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    while not stderr_lines.empty():
        seen += stderr_lines.get()
    assert proc.returncode == 0, seen.decode(errors="replace")
    rows = list(csv.DictReader(open(log)))
    assert max(float(r["u_cmd[m/s]"]) for r in rows) == pytest.approx(0.15, abs=1e-6)
    assert max(float(r["w_cmd[rad/s]"]) for r in rows) == pytest.approx(0.25, abs=1e-6)
    assert int(rows[-1]["mode[1]"]) == Mode.ESTOP


def test_info_reports_the_firmware_build_and_protocol(capsys):
    from wmrfil.protocol.messages import DEFINITION_HASH
    assert main(["info", "--emulator", "python"]) == 0
    out = capsys.readouterr().out
    assert f"0x{DEFINITION_HASH:08X} (host: " in out and ": same)" in out
    from wmrfil.robots import load_robot
    assert f"robot file         table2 (hash 0x{load_robot('table2').text_hash:08X}: same as this host's)" in out
    assert "key                none" in out


def test_listen_prints_and_logs_telemetry_in_robot_time(capsys, tmp_path):
    assert main(["listen", "--emulator", "python", "--duration", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert 10 <= len(lines) <= 12 and all(" IDLE " in line for line in lines)  # 10 Hz for 1 s of robot time
    log = tmp_path / "listen.csv"
    assert main(["listen", "--emulator", "python", "--duration", "2", "--log", str(log)]) == 0
    rows = log.read_text().splitlines()
    assert rows[0].startswith("t[s],x_c[m],y_c[m],psi[rad],x_ref[m]") and 20 <= len(rows) - 1 <= 22
    t = [float(r.split(",")[0]) for r in rows[1:]]
    assert all(abs(b - a - 0.1) < 1e-9 for a, b in zip(t, t[1:]))  # one row per control period
