"""What is on the other end of a link (`host-tool info`), and its telemetry as it comes
(`host-tool listen`)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from . import __version__
from .link import Link
from .logs import telemetry_log, write_log
from .protocol import FaultFlags, HostHeartbeat, Mode, Telemetry
from .protocol.messages import DEFINITION_HASH, PROTOCOL_VERSION, KeyState, LinkStatus, LinkStatusRequest

Tick = Callable[[], None] | None


@dataclass(frozen=True)
class RobotInfo:
    build_id: str
    protocol_version: int
    definition_hash: int
    robot_file: str
    key_status: str
    control_rate: str = "(not asked: the firmware speaks another protocol)"

    def rows(self) -> list[tuple[str, str]]:
        return [("firmware build", self.build_id or "(none reported)"),
                ("protocol", f"v{self.protocol_version}, definition hash 0x{self.definition_hash:08X} "
                             f"(host: v{PROTOCOL_VERSION}, 0x{DEFINITION_HASH:08X}: "
                             f"{'same' if self.definition_hash == DEFINITION_HASH else 'DIFFERENT'})"),
                ("robot file", self.robot_file),
                ("control rate", self.control_rate),
                ("key", self.key_status),
                ("host-tool", __version__)]


def robot_file_line(name: str, text_hash: int) -> str:
    """The robot file a firmware reports (BUILD_INFO), compared with the host's file of that name."""
    from .robots import RobotFileError, load_robot
    try:
        host_hash: int | None = load_robot(name).text_hash if name else None
    except (RobotFileError, OSError):
        host_hash = None
    if host_hash is None:
        verdict = "no robot file of that name on this host"
    else:
        verdict = "same as this host's" if host_hash == text_hash else "DIFFERENT from this host's"
    return f"{name or '(none reported)'} (hash 0x{text_hash:08X}: {verdict})"


def robot_info(link: Link, tick: Tick = None) -> RobotInfo:
    """Ask the firmware for its VERSION (the handshake refuses another protocol, so ask raw), then its
    BUILD_INFO: the robot file whose parameters it boots with."""
    from .protocol import BuildInfo, BuildInfoRequest, Version, VersionRequest
    if tick is not None:
        tick()
    reply = link.ask(VersionRequest(), Version, "VERSION_REQUEST")
    robot_file = "(not asked: the firmware speaks another protocol)"
    key_status = "(not asked: the firmware speaks another protocol)"
    if reply.definition_hash == DEFINITION_HASH:
        if tick is not None:
            tick()
        build = link.ask(BuildInfoRequest(), BuildInfo, "BUILD_INFO_REQUEST")
        robot_file = robot_file_line(build.robot_name, build.robot_hash)
        from .control_clock import ControlClock
        from .errors import InputError
        try:
            control_rate = f"{ControlClock(build.control_period_ms)} (BUILD_INFO)"
        except InputError as exc:
            control_rate = f"{build.control_period_ms} ms: {exc}"
        st = link.ask(LinkStatusRequest(link_id=1), LinkStatus, "LINK_STATUS_REQUEST")
        key_status = {KeyState.NONE: "none: the link is unsigned (docs/security.md)",
                      KeyState.SET: f"set: commands must be signed (epoch {st.epoch})",
                      KeyState.LOCKED: "set but its boot counter is used up: provision a new key"}[KeyState(st.key_state)]
        key_status += f"; {st.rejected} frames rejected since boot"
        if st.unsigned_stops:
            key_status += f"; {st.unsigned_stops} unsigned stops (ESTOP without the key) acted on"
    return RobotInfo(reply.build_id, reply.protocol_version, reply.definition_hash,
                     robot_file=robot_file, key_status=key_status,
                     **({"control_rate": control_rate} if reply.definition_hash == DEFINITION_HASH else {}))


def telemetry_line(tm: Telemetry) -> str:
    faults = [f.name for f in FaultFlags if tm.fault_flags & f] or ["none"]
    return (f"t {tm.time_ms / 1000:8.1f} s  {Mode(tm.mode).name:<6} x_c {tm.x_c:7.3f} y_c {tm.y_c:7.3f} "
            f"psi {tm.psi:6.3f}  u_cmd {tm.u_cmd:6.3f} w_cmd {tm.w_cmd:6.3f}  "
            f"wheel_l {tm.wheel_l:6.2f} wheel_r {tm.wheel_r:6.2f} rad/s  faults {','.join(faults)}")


def listen(link: Link, tick: Tick, seconds: float | None, log: str | Path | None,
           show: Callable[[str], None], a: float) -> int:
    """Print each TELEMETRY (or write them to `log` as CSV) for `seconds` of robot time (None: until
    interrupted); returns how many came. `a`: the robot's point h ahead of the axle, for the log (the
    firmware's `a` parameter, as cmd_listen reads it). With `tick` (an emulated robot) the host steps
    it one control period at a time, and sends the heartbeat a listening host owes the firmware."""
    received: list[Telemetry] = []
    first_ms: int | None = None
    started = time.monotonic()
    try:
        while True:
            if tick is not None:
                tick()
            for msg in link.messages(0.05 if tick is None else 0.5):
                if not isinstance(msg, Telemetry):
                    continue
                first_ms = msg.time_ms if first_ms is None else first_ms
                received.append(msg)
                if log is None:
                    show(telemetry_line(msg))
            link.send(HostHeartbeat(uptime_ms=int((time.monotonic() - started) * 1000) & 0xFFFFFFFF,
                                    mode=int(Mode.IDLE)))
            if seconds is not None and received and (received[-1].time_ms - (first_ms or 0)) / 1000 >= seconds:
                return len(received)
    finally:
        if log is not None:
            write_log(telemetry_log(received, a), log)
