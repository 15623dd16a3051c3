"""The emulated robot: the firmware (native build, the STM32 image under QEMU, or its Python twin)
with its HIL port wired to the motor-level plant and its link port on a pty any serial client opens,
or, for a Link in this process, on a socket (`link_kind="socket"`: faster, docs/emulator.md).
"""
from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import tempfile
import threading
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..disturbances import Disturbance
from .cpu_share import CpuShare
from .hil import FdPort, HilError, Lockstep
from .link_bridge import LinkBridge, wait_taken
from .eq12_plant import Eq12RobotParams, make_plant
from .motor_plant import MotorPlantState, MotorRobotParams
from ..errors import WmrError
from ..input_limits import PD_RATES_HZ
from ..protocol.messages import CONTROL_PERIOD_S
from ..control_clock import ControlClock, expect_clock, reported_clock
from ..resources import firmware_dir
from ..robots import Robot, load_robot
from .controller_build import FirmwareBuild



class EmulatorError(WmrError):
    """The emulated robot could not start or died; the message says what to install or check."""


def build_firmware(target: str, pd_rate_hz: int | None = None, header_dir: Path | None = None,
                   clock: ControlClock | None = None) -> Path:
    """Build (if needed) and return the native binary or the STM32 HIL image; `pd_rate_hz`: the
    wheel loop's rate (PD_RATE_HZ; default the Makefile's, firmware/config.mk); `header_dir`: the
    folder whose gain_mlp.h and proposed_options.h replace generated/'s (fil/controller_build.py);
    `clock`: the control rate (CONTROL_RATE_HZ; default the definition's)."""
    fw = firmware_dir()
    make_target, dir_key, artefact = {"native": ("native", "NATIVE_DIR", "wmr-native"),
                                      "qemu": ("stm32f4-hil", "STM32_DIR", "wmr.elf")}[target]
    if shutil.which("make") is None:
        raise EmulatorError("make is not installed (run tools/bootstrap)")
    # a controller's own build goes to its folder (BUILD=), beside the committed firmware's
    build = Path(header_dir).resolve() / "build" if header_dir else None
    settings = [*([f"PD_RATE_HZ={pd_rate_hz}"] if pd_rate_hz is not None else []),
                *(clock.make_setting if clock else []),
                *([f"GAIN_HEADER_DIR={Path(header_dir).resolve()}", f"BUILD={build}"] if build else [])]
    proc = subprocess.run(["make", "-s", "-C", str(fw), make_target, *settings], capture_output=True, text=True)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        raise EmulatorError(f"building the {target} firmware failed: {' | '.join(tail)}")
    # where the Makefile put it (the directory names carry HIL and the control rate: it alone knows them)
    dirs = subprocess.run(["make", "-s", "--no-print-directory", "-C", str(fw), "print-dirs",
                           *(["HIL=1"] if target == "qemu" else []), *settings],
                          capture_output=True, text=True).stdout.split()
    found = dict(d.split("=", 1) for d in dirs if "=" in d)
    if dir_key not in found:
        raise EmulatorError(f"make print-dirs named no {dir_key} for the {target} firmware")
    path = Path(found[dir_key])
    path = (path if path.is_absolute() else fw / path) / artefact
    if not path.exists():
        raise EmulatorError(f"the firmware build did not produce {path}")
    return path


def pd_rate_for(robot: Robot, clock: ControlClock, pd_rate_hz: int | None = None) -> int:
    """The wheel-loop rate the firmware of `robot` is built with at this control rate: the one asked
    for, else the robot file's, raised to the control rate when slower (a control step is a whole
    number of base ticks). A raised rate must keep the robot's sampled wheel loop stable
    (robots/wheel_loop.py); a rate asked for below the control rate is refused."""
    if robot.wheel_loop is None:
        raise RuntimeError("invariant broken: robot.wheel_loop is None")
    own = int(robot.wheel_loop.rate_hz)
    if pd_rate_hz is not None:
        if pd_rate_hz < clock.rate_hz or pd_rate_hz % clock.rate_hz:
            raise EmulatorError(f"PD rate {pd_rate_hz} Hz is not a multiple of the {clock.rate_hz} Hz control rate")
        return pd_rate_hz
    if own >= clock.rate_hz:
        return own
    import dataclasses
    from ..robots.wheel_loop import wheel_loop_problems
    problems = wheel_loop_problems(robot.physical, dataclasses.replace(robot.wheel_loop, rate_hz=float(clock.rate_hz))) \
        if robot.physical is not None else []
    if problems:
        raise EmulatorError(f"robot '{robot.name}' at the {clock.rate_hz} Hz control rate: {problems[0]}")
    return clock.rate_hz


# How far a paced emulated robot may fall behind (speed x wall time) before it slips its clock: one
# control period of firmware time, well inside the firmware's link-loss timeout.
PACE_MAX_LAG_FIRMWARE_S = CONTROL_PERIOD_S


class Pacer:
    """Ticks of `period` s of firmware time at `speed` x wall time. A stalled emulator (a loaded
    machine) slips its clock instead of catching up in a burst: a burst runs firmware time in which
    the host cannot answer, which a real robot never sees (it trips the link-loss timeout)."""

    def __init__(self, period: float, speed: float) -> None:
        self.period, self.speed = period, speed
        self.max_lag = PACE_MAX_LAG_FIRMWARE_S / speed  # wall seconds
        self.t0: float | None = None
        self.ticks = 0
        self.slipped_s = 0.0  # firmware time let slip

    def after_tick(self, now: float) -> float:
        """Wall seconds to wait before the next tick (0: run it now)."""
        if self.t0 is None:
            self.t0 = now - self.period / self.speed  # the first tick took no time
        self.ticks += 1
        ahead = self.ticks * self.period / self.speed - (now - self.t0)
        if ahead < -self.max_lag:
            self.t0 += -ahead - self.max_lag
            self.slipped_s += (-ahead - self.max_lag) * self.speed
            ahead = -self.max_lag
        return max(0.0, ahead)


@dataclass
class EmulatedRobot:
    """The emulated robot of a robot file: its motor-level plant, and the firmware built at its
    wheel-loop rate and configured with its parameters (the firmware exported for that robot)."""

    target: str = "native"
    disturbance: Disturbance = field(default_factory=Disturbance)
    robot: Robot = field(default_factory=load_robot)
    plant_params: MotorRobotParams | Eq12RobotParams | None = None  # default: the robot file's
    pd_rate_hz: int | None = None  # default: the robot file's wheel_loop.rate_hz (at least the control rate)
    firmware_path: Path | None = None
    link_fd: int | None = None  # the firmware's link on this fd (one end of a pty pair the caller made)
    # "pty": a pty any serial client opens (link_path is its device); "socket": a socket whose other
    # end is this process's (link_path "fd:N", for Link), without the tty layer's hand-overs and,
    # under QEMU, without the bridge's thread. Under QEMU the Link must then be read at least every
    # control period (TrackSession does): QEMU sends a byte per write, each a socket buffer of its
    # own, and blocks the guest once a few hundred unread bytes fill the socket
    link_kind: str = "pty"
    build: FirmwareBuild | None = None  # the controller's firmware and link parameters (None: as committed)
    # the firmware process and the thread that starts the robot (and ticks it) on one CPU
    # (fil/cpu_share.py); for a lockstep ticked by that thread, not for one of several robots in parallel
    share_cpu: bool = False
    link_key: bytes | None = None  # provisioned over the HIL (debug) port at start: a signed link
    # the firmware's persistent record (parameters, key block), kept across starts (a reboot): the
    # native build's --params FILE; under QEMU loaded into the image's record window at start and
    # saved from it when the robot closes (qemu_record_image); the twin has no storage
    param_path: Path | None = None
    clock: ControlClock = field(default_factory=ControlClock.default)  # its control rate (CONTROL_RATE_HZ)

    def __post_init__(self) -> None:
        if self.target not in FIRMWARES:
            raise EmulatorError(f"unknown emulator target '{self.target}' (known: {', '.join(FIRMWARES)})")
        if self.plant_params is None:
            self.plant_params = self.robot.motor_robot()
        if self.pd_rate_hz is None or self.pd_rate_hz < self.clock.rate_hz:
            self.pd_rate_hz = pd_rate_for(self.robot, self.clock, self.pd_rate_hz)
        if self.param_path is not None and self.target == "python":
            raise EmulatorError("the firmware's Python twin has no parameter storage: use --emulator native or "
                                "qemu for a persistent record")
        if self.pd_rate_hz not in PD_RATES_HZ:
            raise EmulatorError(f"PD rate must be one of {', '.join(map(str, PD_RATES_HZ))} Hz, got {self.pd_rate_hz}")
        if self.link_kind not in LINK_KINDS:
            raise EmulatorError(f"unknown link kind '{self.link_kind}' (known: {', '.join(LINK_KINDS)})")
        self.link_path = ""
        self._proc: subprocess.Popen[bytes] | None = None
        self._thread: threading.Thread | None = None
        self._pacer: threading.Thread | None = None
        self._stop = threading.Event()
        self._fds: list[int] = []
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self.lockstep: Lockstep | None = None
        self.link_bridge: LinkBridge | None = None  # QEMU's link on a pty (fil/link_bridge.py)
        self._before_sample: Callable[[], None] | None = None  # QEMU's link on a socket: wait_taken
        self._cpu_share: CpuShare | None = None
        self._monitor_path: str | None = None  # QEMU's monitor, with a record to save at close
        self.slipped_s = 0.0  # firmware time a paced robot let slip because its host stalled
        self.error: BaseException | None = None

    @property
    def base_period(self) -> float:
        if self.pd_rate_hz is None:
            raise RuntimeError("invariant broken: self.pd_rate_hz is None")
        return 1.0 / self.pd_rate_hz

    @property
    def ticks_per_control(self) -> int:
        """Base ticks per control step: what one control period of lockstep is."""
        if self.pd_rate_hz is None:
            raise RuntimeError("invariant broken: self.pd_rate_hz is None")
        return self.pd_rate_hz // self.clock.rate_hz

    @property
    def _header_dir(self) -> Path | None:
        return self.build.header_dir if self.build is not None else None

    def _configure(self) -> None:
        """Set the firmware's robot parameters from the robot file over the link (the firmware's
        compiled-in defaults are those of protocol/wmr.toml)."""
        from ..link import Link
        from ..params import set_param
        from ..robots.check import configure_firmware
        with Link(self.link_path) as link:
            # the firmware's own period (BUILD_INFO) must be the one it was built for: a stale or
            # foreign binary says so here, not as a track that runs at the wrong rate
            expect_clock(reported_clock(link), self.clock, f"the {self.target} firmware",
                         "a stale or foreign build (make -C firmware clean)")
            configure_firmware(link, self.robot)
            for name, value in (self.build.params if self.build else {}).items():
                set_param(link, name, value)

    # -- life cycle ----------------------------------------------------------------------------
    def start(self) -> "EmulatedRobot":
        # the plant starts with h at the origin, heading +x (the firmware resets its odometry
        # to the same pose on TRACK_START: docs/firmware-app.md)
        if self.plant_params is None or self.pd_rate_hz is None:
            raise RuntimeError("invariant broken: self.plant_params or self.pd_rate_hz is None")
        a = self.plant_params.a
        plant = make_plant(self.plant_params, self.disturbance, MotorPlantState(x_c=-a))
        try:
            hil_fd = FIRMWARES[self.target](self)
            if self.share_cpu and self._proc is not None:
                self._cpu_share = CpuShare(self._proc.pid)
            bridge = self.link_bridge
            self.lockstep = Lockstep(FdPort(hil_fd), plant, self.base_period,
                                     before_sample=bridge.flush if bridge is not None else self._before_sample)
            if self.link_fd is None:
                self._configure()
            if self.link_key is not None:  # after the configuration, which goes unsigned
                from ..signing.provision import PortRequester, provision
                provision(PortRequester(self.lockstep.port, timeout=10.0), self.link_key)
        except BaseException:
            self.close()  # a robot that did not start leaves no process, descriptor or CPU pin behind
            raise
        return self

    def _link_pty(self) -> int:
        """The firmware's end of the link (the caller's --link fd, a socket whose other end is ours
        (`link_path` fd:N), or a new raw pty whose other end is `link_path`)."""
        if self.link_fd is not None:
            link_master = os.dup(self.link_fd)
            self._fds.append(link_master)
            self.link_path = f"fd:{self.link_fd}"
            return link_master
        if self.link_kind == "socket":
            ours, theirs = self._socket_pair()
            self.link_path = f"fd:{ours}"
            return theirs
        link_master, link_slave = os.openpty()
        tty.setraw(link_slave)
        self._fds += [link_master, link_slave]
        self.link_path = os.ttyname(link_slave)
        return link_master

    def _socket_pair(self) -> tuple[int, int]:
        """(our end, the firmware's end) of a byte stream (the HIL port, a socket link)."""
        ours, theirs = socket.socketpair()
        pair = (ours.detach(), theirs.detach())
        self._fds += list(pair)
        return pair

    def _start_native(self) -> int:
        link_fd = self._link_pty()
        hil_fd, theirs_fd = self._socket_pair()
        binary = self.firmware_path or build_firmware("native", self.pd_rate_hz, self._header_dir, self.clock)
        storage = ["--params", str(self.param_path)] if self.param_path is not None else []
        self._proc = subprocess.Popen([str(binary), "--link", f"fd:{link_fd}", "--hil", f"fd:{theirs_fd}", *storage],
                                      pass_fds=(link_fd, theirs_fd), stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE)
        # the child has them now; closing ours lets a dead firmware show as a hang-up
        for fd in (link_fd, theirs_fd):
            os.close(fd)
            self._fds.remove(fd)
        return hil_fd

    def _start_twin(self) -> int:
        from ..controllers.mrac import MracDesign, MracGains
        from .reference_firmware import PythonFirmware
        # the first MRAC design costs ~1.5 s of imports: pay it here, not while the twin handles
        # a TRACK_START the host waits 3 x 1 s for
        MracDesign.from_gains(MracGains())
        link_fd = self._link_pty()
        hil_fd, theirs_fd = self._socket_pair()
        network, options = self.build.twin_controller() if self.build is not None else (None, None)
        mrac = self.build.mrac if self.build is not None else None
        twin = PythonFirmware(link_fd=link_fd, hil_fd=theirs_fd, pd_rate_hz=self.pd_rate_hz, network=network,
                              options=options, clock=self.clock,
                              lqr_q=mrac.lqr_q if mrac is not None else None)
        self._thread = threading.Thread(target=twin.serve, args=(self._stop,), daemon=True)
        self._thread.start()
        return hil_fd

    def _start_qemu(self) -> int:
        qemu = shutil.which("qemu-system-arm")
        if qemu is None:
            raise EmulatorError("qemu-system-arm is not installed (run tools/bootstrap, or apt-get install qemu-system-arm)")
        image = self.firmware_path or build_firmware("qemu", self.pd_rate_hz, self._header_dir, self.clock)
        self._tmp = tempfile.TemporaryDirectory(prefix="wmr-qemu-")
        link_sock, hil_sock = (os.path.join(self._tmp.name, name) for name in ("link.sock", "hil.sock"))
        record: list[str] = ["-monitor", "none"]
        if self.param_path is not None:  # the record window, filled before the first instruction
            window = os.path.join(self._tmp.name, "record.bin")
            stored = self.param_path.read_bytes() if self.param_path.exists() else None
            Path(window).write_bytes(qemu_record_image(stored))
            self._monitor_path = os.path.join(self._tmp.name, "monitor.sock")
            record = ["-monitor", f"unix:{self._monitor_path},server=on,wait=off",
                      "-device", f"loader,file={window},addr={QEMU_RECORD_ADDR:#x},force-raw=on"]
        # USART1 (link) and USART2 (HIL) are sockets; the link reaches the host's clients through
        # a LinkBridge (fil/link_bridge.py: how lockstep stays deterministic under QEMU)
        self._proc = subprocess.Popen(
            [qemu, "-M", "netduinoplus2", "-display", "none", *record, "-kernel", str(image),
             "-chardev", f"socket,id=link,path={link_sock},server=on,wait=off", "-serial", "chardev:link",
             "-chardev", f"socket,id=hil,path={hil_sock},server=on,wait=off", "-serial", "chardev:hil"],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        link_fd = self._connect_qemu_socket(link_sock, "USART1 (link)")
        self._fds.append(link_fd)
        if self.link_kind == "socket":  # this process's Link writes to QEMU's socket itself
            self.link_path = f"fd:{link_fd}"
            self._before_sample = lambda: wait_taken(link_fd)
        else:
            self.link_bridge = LinkBridge(self._link_pty(), link_fd)
        return self._connect_qemu_socket(hil_sock, "USART2 (HIL)")

    def _connect_qemu_socket(self, path: str, what: str) -> int:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if self._proc is None:
                raise RuntimeError("invariant broken: self._proc is None")
            if self._proc.poll() is not None:
                out = self._proc.stdout.read().decode(errors="replace").strip() if self._proc.stdout else ""
                raise EmulatorError(f"QEMU did not start: {out.splitlines()[-1] if out else 'no output'}")
            sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                sock.connect(path)
                return sock.detach()
            except OSError:
                sock.close()
                time.sleep(0.05)
        raise EmulatorError(f"could not connect to QEMU's {what} socket")

    def _save_qemu_record(self) -> None:
        """Stop the guest and save the record in its window to param_path (what flash would have kept)."""
        if self._monitor_path is None or self.param_path is None or self._tmp is None:
            raise RuntimeError("invariant broken: self._monitor_path or self.param_path or self._tmp is None")
        dump = Path(self._tmp.name) / "saved.bin"
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as mon:
            mon.settimeout(10)
            mon.connect(self._monitor_path)

            def command(line: str) -> None:
                if line:
                    mon.sendall(line.encode() + b"\n")
                got = b""
                while not got.endswith(b"(qemu) "):
                    chunk = mon.recv(4096)
                    if not chunk:
                        raise EmulatorError("QEMU's monitor hung up while the record was saved")
                    got += chunk

            command("")  # the banner
            command("stop")
            command(f'pmemsave {QEMU_RECORD_ADDR:#x} 8 "{dump}"')
            header = dump.read_bytes()
            n = int.from_bytes(header[4:8], "little")
            if header[:4] != QEMU_RECORD_MAGIC or n == 0:
                return  # the firmware wrote no record
            command(f'pmemsave {QEMU_RECORD_ADDR + 8:#x} {n} "{dump}"')
        # as the native build writes it: a new file, then renamed over the old one
        tmp = self.param_path.with_name(self.param_path.name + ".tmp")
        tmp.write_bytes(dump.read_bytes())
        tmp.replace(self.param_path)

    def close(self) -> None:
        if self._cpu_share is not None:
            self._cpu_share.release()
        self._stop.set()
        if self._pacer:
            self._pacer.join(timeout=5)
        if self._monitor_path is not None and self._proc and self._proc.poll() is None:
            try:
                self._save_qemu_record()
            finally:
                self._monitor_path = None
        if self._proc and self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
        if self._thread:
            self._thread.join(timeout=5)
        if self.link_bridge:
            self.link_bridge.close()
        for fd in self._fds:
            try:
                os.close(fd)
            except OSError:
                pass
        self._fds.clear()
        if self._tmp:
            self._tmp.cleanup()

    def __enter__(self) -> "EmulatedRobot":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- running -------------------------------------------------------------------------------
    def _check_alive(self) -> None:
        if self._proc and self._proc.poll() is not None:
            err = self._proc.stderr.read().decode(errors="replace").strip() if self._proc.stderr else ""
            raise EmulatorError(f"the {self.target} firmware exited with status {self._proc.returncode}"
                                + (f": {err.splitlines()[-1]}" if err else ""))

    def step(self, ticks: int = 1) -> None:
        """Advance the lockstep by `ticks` base ticks (synchronously)."""
        if self.lockstep is None:
            raise EmulatorError("the emulated robot is not started")
        try:
            self.lockstep.run(ticks)
        except HilError as exc:
            self._check_alive()
            hint = (" (QEMU blocks when its link socket fills: the link was not read for a while?)"
                    if self.target == "qemu" and self.link_kind == "socket" else "")
            raise EmulatorError(f"{exc}{hint}") from None

    def run_paced(self, speed: float = 1.0) -> None:
        """Tick in a background thread at `speed` times real time until close()."""
        if speed <= 0:
            raise EmulatorError(f"speed must be > 0, got {speed}")

        pacer = Pacer(self.base_period, speed)
        if self._cpu_share is not None:  # the pacer thread ticks from now on, not the one pinned
            self._cpu_share.release()

        def loop() -> None:
            try:
                while not self._stop.is_set():
                    self.step(1)
                    wait = pacer.after_tick(time.monotonic())
                    if wait > 0:
                        self._stop.wait(wait)
                    self.slipped_s = pacer.slipped_s
            except BaseException as exc:  # reported to whoever waits on the robot
                self.error = exc

        self._pacer = threading.Thread(target=loop, daemon=True)
        self._pacer.start()


LINK_KINDS = ("pty", "socket")

# The STM32 HIL image's record window under QEMU (targets/stm32f4/hal_stm32.c): past the silicon's
# SRAM, inside QEMU's: "EMUR" | length u32 | the record (the firmware checks it against its capacity)
QEMU_RECORD_ADDR = 0x20020000
QEMU_RECORD_MAGIC = b"EMUR"


def qemu_record_image(stored: bytes | None) -> bytes:
    """The window's bytes for a record file's contents (None: no file yet, storage empty)."""
    data = stored or b""
    return QEMU_RECORD_MAGIC + len(data).to_bytes(4, "little") + data


# The firmware an emulated robot runs, by name: each starts it with its link on `link_path` and
# returns our end of its HIL port.
FIRMWARES: dict[str, Callable[[EmulatedRobot], int]] = {
    "native": EmulatedRobot._start_native,  # the native build (firmware/targets/native)
    "qemu": EmulatedRobot._start_qemu,  # the STM32F405 HIL image under qemu-system-arm
    "python": EmulatedRobot._start_twin,  # the firmware's Python twin (fil/reference_firmware.py)
}
