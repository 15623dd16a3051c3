"""A deterministic lockstep harness for the firmware application: the native binary or the Python
twin, with its link port and HIL port on socketpairs this process holds.

Unlike wmrfil.fil.emulated_robot (link on a pty, host traffic asynchronous to the ticks), every
link frame here is written before the HIL_SENSOR of the tick it belongs to; both firmwares drain
the link before running a tick (docs/firmware-app.md), and a socketpair delivers bytes at once, so
the C binary and the twin see the same inputs in the same order, tick for tick.
"""
from __future__ import annotations

import os
import select
import socket
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from wmrfil.fil.motor_plant import MotorLevelPlant, MotorPlantState, MotorRobotParams
from wmrfil.fil.reference_firmware import PythonFirmware
from wmrfil.protocol import (Ack, BuildInfo, FrameDecoder, HilActuator, HilSensor, Message, Nack, ParamValue, Telemetry, Version,
                             encode_frame)

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"


def build_native(pd_rate_hz: int = 10, sanitize: bool = True) -> Path:
    """make native (with ASan/UBSan unless told otherwise); returns the binary.

    Each PD rate builds in its own tree (build/app-tests-pdN), since the Makefile rebuilds a
    changed PD_RATE_HZ in place and two session fixtures must not overwrite each other."""
    tree = f"build/app-tests-pd{pd_rate_hz}"
    args = ["make", "-s", "-C", str(FIRMWARE), "native", f"PD_RATE_HZ={pd_rate_hz}", f"BUILD={tree}"]
    if sanitize:
        args.append("SANITIZE=1")
    proc = subprocess.run(args, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"make native failed:\n{proc.stdout}\n{proc.stderr}")
    path = FIRMWARE / tree / ("native-san" if sanitize else "native") / "wmr-native"
    assert path.exists(), path
    return path


class _Port:
    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.sock.setblocking(False)
        self.decoder = FrameDecoder()
        self.seq = 0

    def send(self, msg: Message) -> int:
        seq = self.seq
        self.seq = (self.seq + 1) & 0xFF
        self._send_bytes(encode_frame(msg, seq))
        return seq

    def _send_bytes(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            try:
                n = self.sock.send(view)
            except BlockingIOError:
                select.select([], [self.sock], [], 1.0)
                continue
            view = view[n:]

    def drain(self, timeout: float = 0.0) -> list[Message]:
        """What has arrived (waiting up to timeout for the first bytes)."""
        out: list[Message] = []
        ready, _, _ = select.select([self.sock], [], [], timeout)
        while ready:
            try:
                data = self.sock.recv(65536)
            except BlockingIOError:
                break
            if not data:
                raise RuntimeError("the firmware closed its port")
            out += [f.message for f in self.decoder.feed(data)]
            ready, _, _ = select.select([self.sock], [], [], 0)
        return out


@dataclass
class TickResult:
    duties: tuple[float, float]
    messages: list[Message] = field(default_factory=list)

    @property
    def telemetry(self) -> Telemetry | None:
        return next((m for m in self.messages if isinstance(m, Telemetry)), None)


class AppUnderTest:
    """One firmware ('native' or 'python') on socketpairs. Use as a context manager."""

    def __init__(self, target: str, pd_rate_hz: int = 10, binary: Path | None = None,
                 extra_args: tuple[str, ...] = ()) -> None:
        self.target, self.pd_rate_hz = target, pd_rate_hz
        link_ours, link_theirs = socket.socketpair()
        hil_ours, hil_theirs = socket.socketpair()
        self.link, self.hil = _Port(link_ours), _Port(hil_ours)
        self._proc: subprocess.Popen[bytes] | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._theirs = [link_theirs, hil_theirs]
        if target == "native":
            assert binary is not None
            lf, hf = link_theirs.fileno(), hil_theirs.fileno()
            env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
                       UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
            self._proc = subprocess.Popen([str(binary), "--link", f"fd:{lf}", "--hil", f"fd:{hf}", *extra_args],
                                          pass_fds=(lf, hf), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                          env=env)
            for s in self._theirs:
                s.close()
            self._theirs = []
        elif target == "python":
            twin = PythonFirmware(link_theirs.fileno(), hil_theirs.fileno(), pd_rate_hz=pd_rate_hz)
            self._thread = threading.Thread(target=twin.serve, args=(self._stop,), daemon=True)
            self._thread.start()
        else:
            raise ValueError(target)
        self.tick_count = 0
        self.inbox: list[Message] = []  # link messages that arrived outside ticks

    def __enter__(self) -> "AppUnderTest":
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        err = self.close()
        if exc_type is None:  # a clean exit, and no sanitizer report on the way out
            assert self.returncode == 0, f"{self.target} firmware exited with {self.returncode}: {err[-2000:]}"
            assert "Sanitizer" not in err and "runtime error" not in err, err[-2000:]

    def close(self) -> str:
        """Stop the firmware; returns its stderr (native) so sanitizer reports can be checked."""
        err = ""
        self.hil.sock.close()
        self.link.sock.close()
        if self._proc is not None:
            try:
                _, err_b = self._proc.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                _, err_b = self._proc.communicate()
            err = err_b.decode(errors="replace")
            self.returncode = self._proc.returncode
        if self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=5)
            for s in self._theirs:
                s.close()
            self.returncode = 0
        return err

    # -- link ------------------------------------------------------------------------------
    def send(self, msg: Message) -> int:
        return self.link.send(msg)

    def send_raw(self, data: bytes) -> None:
        self.link._send_bytes(data)

    def request(self, msg: Message, replies: int = 1, timeout: float = 5.0) -> list[Message]:
        """Send and wait for `replies` answers (ACK/NACK naming this frame, VERSION, BUILD_INFO, PARAM_VALUE)."""
        seq = self.send(msg)
        got: list[Message] = []
        deadline = time.monotonic() + timeout
        while len(got) < replies:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"{self.target}: no answer to {msg}")
            for m in self.link.drain(min(left, 0.05)):
                if isinstance(m, (Ack, Nack)) and m.acked_msg_id == msg.MSG_ID and m.acked_seq == seq:
                    got.append(m)
                elif isinstance(m, (Version, BuildInfo, ParamValue)):
                    got.append(m)
                else:
                    self.inbox.append(m)
        return got

    # -- HIL -------------------------------------------------------------------------------
    def tick(self, enc_left: int, enc_right: int, timeout: float = 10.0) -> TickResult:
        time_us = int(round(self.tick_count * 1e6 / self.pd_rate_hz))
        self.hil.send(HilSensor(tick=self.tick_count, time_us=time_us, enc_left=enc_left, enc_right=enc_right))
        deadline = time.monotonic() + timeout
        answer: HilActuator | None = None
        while answer is None:
            left = deadline - time.monotonic()
            if left <= 0 or (self._proc is not None and self._proc.poll() is not None):
                raise TimeoutError(f"{self.target}: no HIL_ACTUATOR for tick {self.tick_count}")
            for m in self.hil.drain(min(left, 0.05)):
                if isinstance(m, HilActuator):
                    assert m.tick == self.tick_count, (m.tick, self.tick_count)
                    answer = m
        self.tick_count += 1
        # the firmware wrote this tick's link messages before its HIL answer (both synchronous)
        return TickResult((answer.duty_left, answer.duty_right), self.link.drain(0.0))


def configure_robot(app: "AppUnderTest", robot_spec: str = "table2") -> None:
    """PARAM_SET the robot file's firmware parameters (geometry, encoder, limits, wheel loop), as an
    emulated robot of that file is configured: the plant start_plant() makes is that robot's."""
    from wmrfil.protocol import PARAMS_BY_NAME, ParamSet
    from wmrfil.robots import load_robot
    for name, value in load_robot(robot_spec).firmware_params().items():
        reply = app.request(ParamSet(id=PARAMS_BY_NAME[name].id, value=value))[0]
        assert isinstance(reply, ParamValue), (name, value, reply)


def start_plant(params: MotorRobotParams | None = None) -> MotorLevelPlant:
    """The motor-level plant with h at the origin, heading +x (as the EmulatedRobot starts it);
    default the table2 robot file's (configure_robot's default)."""
    from wmrfil.robots import load_robot
    p = params or load_robot("table2").motor_robot()
    return MotorLevelPlant(p, None, MotorPlantState(x_c=-p.a))
