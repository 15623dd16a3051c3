"""The signed link end to end on the emulated robot (issue 15): forgeries and replays never act and
never move the wheels (native and QEMU; tools/forgery_campaign.py runs the README's 1e6), a valid
host keeps control beside a forger at 1,000 frames/s, a recorded session replays nothing after a
reboot either, provisioning is refused while the robot moves, and host-tool refuses unsigned
commands to a robot with a key with one clear line, while the signed ones work."""
from __future__ import annotations

import os
import random
import select
import subprocess
import sys
import tty
from pathlib import Path

import pytest

from wmrfil.connect import EmulatedTarget
from wmrfil.fil.emulated_robot import EmulatedRobot
from wmrfil.link import LinkError, LinkTiming
from wmrfil.protocol import Ack, Estop, EstopAction, HostHeartbeat, Mode, Telemetry, VelocityCmd
from wmrfil.protocol.messages import KeyState, LinkStatus, LinkStatusRequest
from wmrfil.signing import Signer, new_key_file
from wmrfil.signing.campaign import KINDS, _body, _sync, forgeries, record_session, run_campaign, wire
from wmrfil.signing.provision import PortRequester, ProvisionError, provision
from wmrfil.signing.session import HOST_LINK_ID, SigningError, attach_key

KEY = bytes(range(101, 133))


@pytest.mark.parametrize("target, forged", [("native", 6000), ("qemu", 300), ("python", 1200)])
def test_forged_and_replayed_frames_are_never_acted_on(target: str, forged: int) -> None:
    r = run_campaign(target, forged, seed=15)
    print(f"[forgery] {r.summary()}")
    assert r.session_moved_m > 0.3  # the session replayed was one that drove the robot
    assert r.by_kind == {k: forged // len(KINDS) for k in KINDS}
    assert r.replayed == r.session_frames > 0
    assert r.accepted == 0 and r.max_abs_duty == 0.0 and r.passed()
    assert r.counted == r.forged + r.replayed  # the robot saw and dropped every one, none lost on the way
    assert 1 <= r.nacks <= 1 + r.sent // 100  # answered, rate-limited


def _drive(robot: EmulatedTarget, link, steps: int, forger: random.Random | None, key: bytes) -> list[Telemetry]:  # type: ignore[no-untyped-def]
    """A host at 10 Hz (a signed VELOCITY_CMD and HOST_HEARTBEAT per control period); with a forger,
    100 forged frames per period beside them (1,000 frames/s), the host's own earlier frames among
    them, in random order."""
    status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
    signer = Signer(key, status.epoch, HOST_LINK_ID, status.last_counter)
    telemetry: list[Telemetry] = []
    sent: list[bytes] = []
    for i in range(steps):
        u, w = 0.25 + 0.1 * ((i // 10) % 2), 0.3 * (1 if (i // 25) % 2 else -1)
        frames = []
        for msg in (VelocityCmd(u=u, w=w), HostHeartbeat(uptime_ms=100 * i, mode=Mode.TELEOP)):
            body = _body(msg, i)
            frames.append(wire(signer.sign(body), msg.CRC_EXTRA))
        if forger is not None:
            forged = [f for _, f in forgeries(key, status.epoch, HOST_LINK_ID, signer.last_counter + 1, 90, forger)]
            forged += [forger.choice(sent) for _ in range(10)] if sent else []
            mixed = forged + frames
            forger.shuffle(mixed)
            # the host's frames keep their order (a link never reorders one sender's frames)
            order = iter(frames)
            mixed = [next(order) if f in frames else f for f in mixed]
            link.write_raw(b"".join(mixed))
        else:
            link.write_raw(b"".join(frames))
        sent += frames
        telemetry += [m for m in _sync(link, robot) if isinstance(m, Telemetry)]
    return telemetry


def test_a_valid_host_keeps_control_while_a_forger_sends_1000_frames_per_s() -> None:
    runs = {}
    for name, forger in (("clean", None), ("forged", random.Random(7))):
        with EmulatedTarget("native", link_key=KEY) as robot, robot.open_link() as link:
            attach_key(link, KEY)
            runs[name] = _drive(robot, link, 60, forger, KEY)
            truth = robot.truth_h()
            runs[name + "_truth"] = truth
    clean, forged = runs["clean"], runs["forged"]
    assert len(clean) == len(forged) >= 60
    # the same commands acted on in the same control steps: the forger changed nothing at all
    for a, b in zip(clean, forged):
        assert (a.time_ms, a.u_cmd, a.w_cmd, a.x_c, a.y_c, a.mode) == (b.time_ms, b.u_cmd, b.w_cmd, b.x_c, b.y_c, b.mode)
        assert b.fault_flags & 0x1 == 0  # never a link-loss stop: the real host was never starved
    assert runs["clean_truth"] == runs["forged_truth"]
    assert forged[-1].link_rejected >= 59 * 100 and clean[-1].link_rejected == 0
    assert max(t.u_cmd for t in forged) > 0.3  # it did drive


def _rewind_epoch(record: Path) -> None:
    """Step the stored epoch back by one, so the next boot's step gives it the epoch of the boot
    before: a firmware that did not advance the epoch at boot, as the record sees it."""
    from wmrfil.signing.key_block import SIZE, KeyBlock
    data = record.read_bytes()
    block = KeyBlock.decode(data[-SIZE:])
    assert block is not None and block.key is not None and block.epoch >= 1
    record.write_bytes(data[:-SIZE] + KeyBlock(block.key, block.epoch - 1).encode())


@pytest.mark.parametrize("target", ["native", "qemu"])
@pytest.mark.parametrize("epoch_stepped", [True, False], ids=["reboot", "epoch-not-stepped"])
def test_a_session_recorded_before_a_reboot_replays_nothing_after_it(tmp_path: Path, target: str,
                                                                     epoch_stepped: bool) -> None:
    """A signed session is recorded, the robot rebooted (the firmware restarted on its stored
    record: the native build's --params file; under QEMU the image's record window, saved at exit
    and loaded at the next start), and the session replayed byte for byte: nothing is accepted and
    the wheels never move. The control (`epoch-not-stepped`): the same with the stored epoch set
    back by one before the reboot, i.e. the epoch the recording was made in: then the replay does
    drive the robot, so the first case's bound would catch a firmware that did not step it."""
    record = tmp_path / "params.bin"
    with EmulatedTarget(target, link_key=KEY, param_path=record):  # provisioned (epoch 0) and stored
        pass
    with EmulatedTarget(target, param_path=record) as robot, robot.open_link() as link:  # the recording boot
        link.timing = LinkTiming(reply_timeout=10.0, retries=2)
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        assert status.key_state == KeyState.SET and status.epoch == 1
        session = record_session(link, robot, Signer(KEY, status.epoch, HOST_LINK_ID, status.last_counter), 15)
        epoch_before = status.epoch
    if not epoch_stepped:
        _rewind_epoch(record)
    with EmulatedTarget(target, param_path=record) as robot, robot.open_link() as link:  # the key is stored
        link.timing = LinkTiming(reply_timeout=10.0, retries=2)
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        assert status.key_state == KeyState.SET and status.last_counter == 0
        assert status.epoch == epoch_before + (1 if epoch_stepped else 0)
        msgs: list = []
        for at in range(0, len(session), 10):  # counters 1.. again, which this boot has never seen
            link.write_raw(b"".join(session[at:at + 10]))
            msgs += _sync(link, robot)
        msgs += _sync(link, robot) + _sync(link, robot)
        tm = [m for m in msgs if isinstance(m, Telemetry)][-1]
        accepted = sum(1 for m in msgs if isinstance(m, Ack) and m.acked_msg_id == VelocityCmd.MSG_ID)
        lockstep = robot.robot.lockstep
        assert lockstep is not None
        max_duty = max(max(abs(s.duty_left), abs(s.duty_right)) for s in lockstep.truth)
        print(f"[reboot replay] {target} epoch {epoch_before} -> {status.epoch}: {len(session)} frames replayed, "
              f"{accepted} VELOCITY_CMD ACKed, {tm.link_rejected} rejected, max |duty| {max_duty:g}")
        if not epoch_stepped:  # the control: every command of the session acted on again
            assert accepted == len(session) // 2 and tm.link_rejected == 0 and max_duty > 0.05
            return
        assert accepted == 0 and tm.link_rejected == len(session) and tm.u_cmd == 0.0 and tm.mode == Mode.IDLE
        assert max_duty == 0.0  # only the epoch stops them: every counter is new to this boot
        attach_key(link, KEY)  # while the real host, on this boot's epoch, drives it
        link.request(VelocityCmd(u=0.2, w=0.0))
        robot.step()
        assert any(isinstance(m, Telemetry) and m.u_cmd > 0 for m in link.messages(0.1) + _sync(link, robot))


@pytest.mark.parametrize("target", ["native", "python"])
def test_provisioning_only_at_rest_and_rotation_only_signed_with_the_old_key(target: str) -> None:
    new = bytes(range(201, 233))
    with EmulatedTarget(target) as robot, robot.open_link() as link:
        debug = PortRequester(robot.robot.lockstep.port)  # type: ignore[union-attr]
        assert attach_key(link, None) == KeyState.NONE
        link.request(VelocityCmd(u=0.3, w=0.0))
        robot.step()
        with pytest.raises(ProvisionError, match="not at rest"):
            provision(debug, KEY)
        link.request(Estop(action=EstopAction.ENGAGE))
        robot.step()
        assert provision(debug, KEY) == KeyState.NONE  # the first key, unsigned
        with pytest.raises(SigningError, match="run with --key"):
            attach_key(link, None)
        with pytest.raises(ProvisionError, match="must be signed with it"):
            provision(debug, new)
        with pytest.raises(ProvisionError, match="not its current key"):
            provision(debug, new, old_key=bytes(32 * [7]))
        assert provision(debug, new, old_key=KEY) == KeyState.SET
        attach_key(link, new)
        link.request(Estop(action=EstopAction.RELEASE))  # signed with the new key
        with pytest.raises(ProvisionError, match="all-zero"):
            provision(debug, bytes(32), old_key=new)
        assert provision(debug, None, old_key=new) == KeyState.SET  # cleared: unsigned again
        assert attach_key(link, None) == KeyState.NONE


def _flip_tag(frame: bytes) -> bytes:
    """A signed wire frame with one bit of its tag flipped and the CRC made right again (a forger's
    attempt to pass a stop it did not sign: the gate must still check the tag)."""
    from wmrfil.protocol.cobs import cobs_decode
    raw = bytearray(cobs_decode(frame[1:-1])[:-4])
    raw[-1] ^= 0x10
    return wire(bytes(raw), Estop.CRC_EXTRA)


@pytest.mark.parametrize("target", ["native", "qemu", "python"])
def test_an_unsigned_estop_stops_a_keyed_robot_and_nothing_unsigned_moves_it_again(target: str) -> None:
    """docs/security.md, stopping without the key: ESTOP ENGAGE is acted on unsigned (and counted),
    so a host without the key can stop the robot; a badly signed ENGAGE is still dropped (a trailer
    is always verified); RELEASE and motion stay signed-only, so a forger can stop the robot, never
    move it."""
    from wmrfil.protocol import Nack
    with EmulatedTarget(target, link_key=KEY) as robot, robot.open_link() as link:
        link.timing = LinkTiming(reply_timeout=10.0, retries=2)
        lockstep = robot.robot.lockstep
        assert lockstep is not None
        attach_key(link, KEY)
        signer = link.signer
        link.request(VelocityCmd(u=0.3, w=0.0))
        for _ in range(4):
            link.send(HostHeartbeat(uptime_ms=0, mode=Mode.TELEOP))
            _sync(link, robot)
        assert lockstep.truth[-1].duty_left > 0.05  # driving
        bad = _flip_tag(wire(signer(_body(Estop(action=EstopAction.ENGAGE), 0)), Estop.CRC_EXTRA))
        link.write_raw(bad)
        msgs = _sync(link, robot)
        assert lockstep.truth[-1].duty_left > 0.05 and _last(msgs).mode == Mode.TELEOP  # dropped
        link.signer = None  # the host without the key
        assert isinstance(link.request(Estop(action=EstopAction.ENGAGE)), Ack)
        stopped_at = len(lockstep.truth)
        msgs = _sync(link, robot)
        assert _last(msgs).mode == Mode.ESTOP and _last(msgs).u_cmd == 0.0
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        assert status.unsigned_stops == 1 and status.rejected == 1  # the stop counted; the bad tag rejected
        link.send(Estop(action=EstopAction.RELEASE))  # unsigned: dropped
        link.send(VelocityCmd(u=0.4, w=0.0))
        link.write_raw(b"".join(wire(_body(Estop(action=EstopAction.ENGAGE), i), Estop.CRC_EXTRA) for i in range(20)))
        msgs = _sync(link, robot) + _sync(link, robot)
        assert _last(msgs).mode == Mode.ESTOP
        assert all(s.duty_left == s.duty_right == 0.0 for s in lockstep.truth[stopped_at + 1:])
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        assert status.unsigned_stops == 21 and status.rejected == 3
        assert not any(isinstance(m, Ack) and m.acked_msg_id != Estop.MSG_ID for m in msgs)
        attach_key(link, KEY)  # the real host releases, signed, and drives again
        assert isinstance(link.request(Estop(action=EstopAction.RELEASE)), Ack)
        link.request(VelocityCmd(u=0.3, w=0.0))
        msgs = _sync(link, robot) + _sync(link, robot)
        assert _last(msgs).mode == Mode.TELEOP and lockstep.truth[-1].duty_left > 0.05
        assert not any(isinstance(m, Nack) for m in msgs)


def _last(msgs: list) -> Telemetry:  # type: ignore[type-arg]
    return [m for m in msgs if isinstance(m, Telemetry)][-1]


def _host_tool(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "wmrfil", *args], capture_output=True, text=True, timeout=timeout)


def test_unsigned_teleop_and_params_set_are_refused_and_signed_ones_work(tmp_path: Path) -> None:
    key = new_key_file(tmp_path / "link.key")
    master, slave = os.openpty()
    tty.setraw(slave)
    port = os.ttyname(slave)
    emulator = subprocess.Popen([sys.executable, "-m", "wmrfil", "emulate", "--link", f"fd:{master}", "--key",
                                 str(key), "--duration", "120"], pass_fds=(master,), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE)
    os.close(master)
    try:
        assert emulator.stdout is not None and select.select([emulator.stdout], [], [], 60)[0], "emulator did not start"
        assert b"signed link" in emulator.stdout.readline()
        for argv in (["params", "set", "u_max", "1.5"], ["teleop", "--keys", "<up><up>....q"]):
            refused = _host_tool(*argv, "--port", port)
            assert refused.returncode == 2, refused.stderr
            assert "the robot has a link key" in refused.stderr and "--key FILE" in refused.stderr
            assert refused.stderr.count("\n") == 1
        assert "u_max" in _host_tool("params", "get", "u_max", "--port", port).stdout  # queries stay unsigned

        signed = _host_tool("params", "set", "u_max", "1.5", "--port", port, "--key", str(key))
        assert signed.returncode == 0, signed.stderr
        assert "1.5" in _host_tool("params", "get", "u_max", "--port", port).stdout
        drove = _host_tool("teleop", "--keys", "<up><up><up>.....q", "--port", port, "--key", str(key))
        assert drove.returncode == 0, drove.stderr
        assert "unsigned" not in drove.stderr
        stop = _host_tool("stop", "--port", port)  # no key: a stop is obeyed unsigned
        assert stop.returncode == 0 and "ESTOP engaged" in stop.stdout, stop.stderr
        info = _host_tool("info", "--port", port)
        assert "1 unsigned stops" in info.stdout, info.stdout
        assert "ESTOP" in _host_tool("listen", "--port", port, "--duration", "0.5").stdout
        assert _host_tool("teleop", "--keys", "<up>..q", "--port", port).returncode == 2  # moving: still signed only
    finally:
        emulator.terminate()
        emulator.wait(timeout=10)
        os.close(slave)


def test_track_and_teleop_say_once_that_the_link_is_unsigned(tmp_path: Path) -> None:
    proc = _host_tool("teleop", "--keys", "<up>..q")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("the link is unsigned") == 1


@pytest.mark.parametrize("emulator", ["native", "python"])
def test_with_a_key_the_emulated_robot_tracks_signed_end_to_end(tmp_path: Path, emulator: str) -> None:
    key = new_key_file(tmp_path / "link.key")
    proc = _host_tool("track", "circle", "--key", str(key), "--controller", "kinematic", "--duration", "3", "--quiet",
                      "--emulator", emulator)
    assert proc.returncode == 0, proc.stderr
    assert "unsigned" not in proc.stderr


def test_identify_run_and_listen_take_the_key(tmp_path: Path) -> None:
    """identify run drives the wheels: signed with --key, and it says once when the link is unsigned;
    listen sends no command, and with --key the emulated robot it starts has the key."""
    key = new_key_file(tmp_path / "link.key")
    log = tmp_path / "id.csv"
    signed = _host_tool("identify", "run", "--duration", "3", "--quiet", "--key", str(key), "--log", str(log))
    assert signed.returncode == 0, signed.stderr
    assert "unsigned" not in signed.stderr and log.stat().st_size > 0
    unsigned = _host_tool("identify", "run", "--duration", "1", "--quiet", "--log", str(log))
    assert unsigned.returncode == 0 and unsigned.stderr.count("the link is unsigned") == 1, unsigned.stderr
    heard = _host_tool("listen", "--duration", "1", "--key", str(key))
    assert heard.returncode == 0 and heard.stdout.count("\n") >= 5, heard.stderr


def test_a_key_on_the_host_only_is_refused(tmp_path: Path) -> None:
    key = new_key_file(tmp_path / "link.key")
    with EmulatedTarget("native") as robot, robot.open_link() as link:
        with pytest.raises(SigningError, match="robot has no link key"):
            attach_key(link, key.read_bytes())
        with pytest.raises(LinkError):  # and a signed frame to it is dropped, not acted on
            link.request(VelocityCmd(u=0.2, w=0.0), sign=Signer(key.read_bytes(), 0).sign)


def _native_with_ptys(record: Path) -> tuple[subprocess.Popen[bytes], str, str]:
    """The native firmware with its link and debug (HIL) ports on ptys, as a robot's two cables."""
    from wmrfil.fil.emulated_robot import build_firmware
    import re
    proc = subprocess.Popen([str(build_firmware("native")), "--link", "pty", "--hil", "pty", "--params", str(record),
                             "--no-watchdog"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    assert proc.stderr is not None
    paths: dict[str, str] = {}
    while len(paths) < 2:
        line = proc.stderr.readline().decode()
        m = re.search(r"(link|hil)\S*.*?(/dev/pts/\d+)", line)
        assert line, "wmr-native printed no pty paths"
        if m:
            paths[m.group(1)] = m.group(2)
    return proc, paths["link"], paths["hil"]


def test_keys_provision_over_the_debug_port_and_the_key_survives_a_restart(tmp_path: Path) -> None:
    key, new = new_key_file(tmp_path / "a.key"), new_key_file(tmp_path / "b.key")
    record = tmp_path / "record.bin"
    proc, link, debug = _native_with_ptys(record)
    try:
        wrong_port = _host_tool("keys", "provision", "--port", link, "--key", str(key), timeout=60)
        assert wrong_port.returncode == 2 and "debug port" in wrong_port.stderr  # never over the link
        first = _host_tool("keys", "provision", "--port", debug, "--key", str(key))
        assert first.returncode == 0 and "it had none" in first.stdout, first.stderr
        assert key.read_bytes().hex() not in first.stdout + first.stderr
        assert _host_tool("params", "set", "u_max", "1.25", "--port", link).returncode == 2
        assert _host_tool("params", "set", "u_max", "1.25", "--port", link, "--key", str(key)).returncode == 0
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    proc, link, debug = _native_with_ptys(record)  # a reboot: the key is read back, the epoch steps
    try:
        info = _host_tool("info", "--port", link)
        assert "set: commands must be signed (epoch 1)" in info.stdout, info.stdout + info.stderr
        unsigned = _host_tool("keys", "provision", "--port", debug, "--key", str(new))
        assert unsigned.returncode == 2 and "--old-key" in unsigned.stderr
        rotated = _host_tool("keys", "provision", "--port", debug, "--key", str(new), "--old-key", str(key))
        assert rotated.returncode == 0 and "rotation" in rotated.stdout, rotated.stderr
        assert _host_tool("params", "set", "u_max", "1.5", "--port", link, "--key", str(key)).returncode == 2
        assert _host_tool("params", "set", "u_max", "1.5", "--port", link, "--key", str(new)).returncode == 0
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.mark.parametrize("target", ["native", "python"])
def test_with_a_key_only_verified_frames_restart_the_link_timer(target: str) -> None:
    """The host goes quiet after one signed command; a forger keeps sending forged commands and
    unsigned queries (which the robot answers): the wheels still stop at cmd_timeout_ms (500 ms)."""
    from wmrfil.protocol import FaultFlags, VersionRequest
    with EmulatedTarget(target, link_key=KEY) as robot, robot.open_link() as link:
        attach_key(link, KEY)
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        link.request(VelocityCmd(u=0.3, w=0.0))
        link.signer = None
        rng = random.Random(3)
        telemetry: list[Telemetry] = []
        frames = [f for _, f in forgeries(KEY, status.epoch, HOST_LINK_ID, 100, 600, rng)]
        for step in range(12):
            link.write_raw(b"".join(frames[50 * step:50 * step + 50]))
            link.send(VersionRequest())  # an unsigned query: passes, answered, proves nothing
            robot.step()
            telemetry += [m for m in link.messages(0.02) if isinstance(m, Telemetry)]
        stopped = [i for i, t in enumerate(telemetry) if t.fault_flags & FaultFlags.CMD_TIMEOUT]
        assert telemetry[0].u_cmd > 0 and stopped and stopped[0] <= 5  # 0.5 s after the signed command
        assert all(t.u_cmd == 0.0 for t in telemetry[stopped[0]:])
