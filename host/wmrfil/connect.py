"""The robot a command talks to, behind one small interface, chosen by name: a real robot on a
serial port (`serial`), or an emulated one running the native build (`native`), the STM32 image
under QEMU (`qemu`) or the firmware's Python twin (`python`).

    with open_robot("native") as robot:       # start
        with robot.open_link() as link:       # link
            robot.step()                      # one control period, when the host owns time
        ...                                   # stop (leaving the with)

`robot.lockstep` says who owns time (docs/timing.md): True for an emulated robot, which advances
only when the host calls `step()`; False for a real robot (or a paced emulator), which runs in
real time and whose `step()` does nothing.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from .disturbances import Disturbance
from .errors import InputError
from .link import Link
from .control_clock import ControlClock

if TYPE_CHECKING:
    from .fil.controller_build import FirmwareBuild
    from .robots import Robot as RobotFile

EMULATORS = ("native", "qemu", "python")
SERIAL = "serial"


class Robot(Protocol):
    name: str
    lockstep: bool
    clock: ControlClock | None  # the control rate it was built with, when the host built it (else: ask it)

    def start(self) -> "Robot": ...
    def open_link(self) -> Link: ...
    def step(self) -> None: ...
    def truth_h(self) -> tuple[float, float] | None: ...
    def truth_h_at(self, time_us: int) -> tuple[float, float] | None: ...
    def stop(self) -> None: ...
    def __enter__(self) -> "Robot": ...
    def __exit__(self, *exc: object) -> None: ...


@dataclass
class SerialRobot:
    """A robot on a serial device or pyserial URL; it keeps its own time."""

    port: str
    baud: int = 115200
    name: str = SERIAL
    lockstep: bool = False
    clock: ControlClock | None = None  # the firmware flashed on it reports its own (BUILD_INFO)

    def start(self) -> "SerialRobot":
        return self

    def open_link(self) -> Link:
        return Link(self.port, self.baud)

    def step(self) -> None:
        return None

    def truth_h(self) -> tuple[float, float] | None:
        return None  # a real robot's true pose is not known

    def truth_h_at(self, time_us: int) -> tuple[float, float] | None:
        return None

    def stop(self) -> None:
        return None

    def __enter__(self) -> "SerialRobot":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


@dataclass
class EmulatedTarget:
    """An emulated robot (fil/emulated_robot.py) stepped in lockstep by the host, one control
    period per `step()`; `pace(speed)` instead lets it run on its own at `speed` x real time."""

    name: str = "native"
    disturbance: Disturbance = field(default_factory=Disturbance)
    pd_rate_hz: int | None = None  # default: the robot file's wheel-loop rate
    link_fd: int | None = None
    lockstep: bool = True
    robot_file: RobotFile | None = None  # default: the default robot
    link_kind: str = "pty"  # "socket" when only this process's Link talks to it (EmulatedRobot)
    build: FirmwareBuild | None = None  # the controller's firmware (fil/controller_build.py); None: as committed
    share_cpu: bool = False  # the firmware on the CPU of the thread that steps it (EmulatedRobot)
    link_key: bytes | None = None  # provisioned at start: the emulated robot's link is signed
    param_path: Path | None = None  # native, QEMU: its persistent record, kept across starts (a reboot)
    clock: ControlClock | None = None  # its control rate (firmware CONTROL_RATE_HZ); default the definition's

    def __post_init__(self) -> None:
        from .fil.emulated_robot import EmulatedRobot
        from .robots import load_robot
        self.robot = EmulatedRobot(target=self.name, disturbance=self.disturbance, pd_rate_hz=self.pd_rate_hz,
                                   link_fd=self.link_fd, robot=self.robot_file or load_robot(),
                                   link_kind=self.link_kind, build=self.build, share_cpu=self.share_cpu,
                                   link_key=self.link_key, param_path=self.param_path,
                                   clock=self.clock or ControlClock.default())
        self.clock = self.robot.clock

    @property
    def link_path(self) -> str:
        return self.robot.link_path

    def start(self) -> "EmulatedTarget":
        self.robot.start()
        return self

    def open_link(self) -> Link:
        return Link(self.robot.link_path)

    def step(self) -> None:
        if self.lockstep:
            self.robot.step(self.robot.ticks_per_control)

    def pace(self, speed: float) -> None:
        """Run on its own at `speed` x real time from now on (`step()` then does nothing)."""
        self.lockstep = False
        self.robot.run_paced(speed)

    def truth_h(self) -> tuple[float, float] | None:
        """The plant's h now (after the last step: one control period past the last telemetry)."""
        lockstep = self.robot.lockstep
        return lockstep.plant.point_h() if lockstep is not None else None

    def truth_h_at(self, time_us: int) -> tuple[float, float] | None:
        """The true h at exactly this emulator time (a telemetry's stamp): how recorders align."""
        lockstep = self.robot.lockstep
        return lockstep.truth_h_at(time_us) if lockstep is not None else None

    def duty_at(self, time_us: int) -> tuple[float, float] | None:
        """The duties the firmware answered at exactly this emulator time."""
        lockstep = self.robot.lockstep
        s = lockstep.truth_at(time_us) if lockstep is not None else None
        return None if s is None else (s.duty_left, s.duty_right)

    @property
    def base_period(self) -> float:
        return self.robot.base_period

    @property
    def error(self) -> BaseException | None:
        """What stopped a paced robot, if anything did."""
        return self.robot.error

    def stop(self) -> None:
        self.robot.close()

    def __enter__(self) -> "EmulatedTarget":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def open_robot(name: str, port: str | None = None, baud: int = 115200,
               disturbance: Disturbance | None = None, pd_rate_hz: int | None = None,
               link_fd: int | None = None, robot_file: RobotFile | None = None,
               link_kind: str = "pty", build: FirmwareBuild | None = None,
               share_cpu: bool = False, link_key: bytes | None = None,
               clock: ControlClock | None = None) -> SerialRobot | EmulatedTarget:
    """The robot called `name` (not started): `serial` (needs `port`) or one of EMULATORS, the
    emulated robot of `robot_file` (default: the default robot; `link_kind` "socket" when its link
    is opened only by `open_link()` in this process; `share_cpu` when this thread steps it; with
    `link_key` provisioned at start; built at the control rate of `clock`, default the definition's)."""
    if name == SERIAL:
        if not port:
            raise InputError("the serial robot needs a port (--port DEVICE or a pyserial URL)")
        return SerialRobot(port, baud)
    if name not in EMULATORS:
        raise InputError(f"unknown robot '{name}' (known: {', '.join((*EMULATORS, SERIAL))})")
    return EmulatedTarget(name, disturbance or Disturbance(), pd_rate_hz, link_fd, robot_file=robot_file,
                          link_kind=link_kind, build=build, share_cpu=share_cpu, link_key=link_key, clock=clock)
