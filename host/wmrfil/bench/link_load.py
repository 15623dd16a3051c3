"""Link load at 10 Hz with the codec's real frame sizes (tools/protocol_budget.py's typical
telemetry, encoded by the Python codec), and the highest control rate 115200 baud could carry."""
from __future__ import annotations

from dataclasses import dataclass

from ..protocol import Heartbeat, HostHeartbeat, Mode, VelocityCmd, encode_frame
from .tools_import import load_tool

CONTROL_HZ = 10.0
HEARTBEAT_HZ = 4.0  # protocol: a heartbeat at least every 0.25 s from each side


@dataclass(frozen=True)
class LinkLoad:
    telemetry_frame: float
    heartbeat_frame: float  # the firmware's HEARTBEAT
    command_frame: float
    uart_bytes_per_s: float
    host_heartbeat_frame: float  # the host's HOST_HEARTBEAT

    def up(self, control_hz: float = CONTROL_HZ) -> float:
        """firmware -> host: TELEMETRY each control step + heartbeats (B/s)."""
        return control_hz * self.telemetry_frame + HEARTBEAT_HZ * self.heartbeat_frame

    def down(self, control_hz: float = CONTROL_HZ) -> float:
        """host -> firmware: a VELOCITY_CMD each control step + heartbeats (B/s)."""
        return control_hz * self.command_frame + HEARTBEAT_HZ * self.host_heartbeat_frame

    def max_control_hz(self) -> float:
        """Each direction of the full-duplex UART is its own budget; the fuller one binds."""
        return min((self.uart_bytes_per_s - HEARTBEAT_HZ * self.heartbeat_frame) / self.telemetry_frame,
                   (self.uart_bytes_per_s - HEARTBEAT_HZ * self.host_heartbeat_frame) / self.command_frame)


def measure_link() -> LinkLoad:
    budget = load_tool("protocol_budget")
    mean = lambda frames: sum(map(len, frames)) / len(frames)  # noqa: E731
    tel = mean([encode_frame(budget.typical_telemetry(i), i & 0xFF) for i in range(100)])
    hb = mean([encode_frame(Heartbeat(uptime_ms=250 * i + 1, fault_flags=0, mode=Mode.TRACK), i & 0xFF)
               for i in range(100)])
    host_hb = mean([encode_frame(HostHeartbeat(uptime_ms=250 * i + 1, mode=Mode.TRACK), i & 0xFF)
                    for i in range(100)])
    cmd = mean([encode_frame(VelocityCmd(u=0.2 + 0.001 * i, w=-0.1), i & 0xFF) for i in range(100)])
    return LinkLoad(tel, hb, cmd, float(budget.UART_BYTES_PER_S), host_hb)
