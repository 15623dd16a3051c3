"""Link load at 10 Hz with the codec's real frame sizes (tools/protocol_budget.py's typical
telemetry, encoded by the Python codec), and the highest control rate 115200 baud could carry; at
100 Hz (the firmware built with that CONTROL_RATE_HZ) also with a streamed path (REF_POSES in full batches, as
track.py sends them, each answered by an ACK) and the host's heartbeat every 0.1 s (track.py in
real time: ControlClock.realtime_heartbeat_every)."""
from __future__ import annotations

from dataclasses import dataclass

from ..protocol import Ack, Heartbeat, HostHeartbeat, Mode, RefPoses, RefSample, VelocityCmd, encode_frame
from ..protocol.messages import CONTROL_RATE_HZ, HEARTBEAT_MAX_S, HEARTBEAT_PERIOD_S, REF_POSES_SAMPLES_LEN
from .tools_import import load_tool

CONTROL_HZ = float(CONTROL_RATE_HZ)
HEARTBEAT_HZ = 1.0 / HEARTBEAT_MAX_S  # protocol: a heartbeat at least every heartbeat_max_ms from each side


@dataclass(frozen=True)
class LinkLoad:
    telemetry_frame: float
    heartbeat_frame: float  # the firmware's HEARTBEAT
    command_frame: float
    uart_bytes_per_s: float
    host_heartbeat_frame: float  # the host's HOST_HEARTBEAT
    ref_poses_frame: float = 0.0  # a full REF_POSES batch
    ack_frame: float = 0.0  # the firmware's ACK of it

    def up_streaming(self, control_hz: float) -> float:
        """firmware -> host while a path streams: TELEMETRY each step, the firmware's HEARTBEAT
        (every heartbeat period), an ACK per REF_POSES batch (B/s)."""
        return (control_hz * self.telemetry_frame + self.heartbeat_frame / HEARTBEAT_PERIOD_S
                + control_hz / REF_POSES_SAMPLES_LEN * self.ack_frame)

    def down_streaming(self, control_hz: float) -> float:
        """host -> firmware while a path streams: one sample per control step in full REF_POSES
        batches, and the real-time host's heartbeat every half heartbeat period (B/s)."""
        return (control_hz / REF_POSES_SAMPLES_LEN * self.ref_poses_frame
                + self.host_heartbeat_frame / (HEARTBEAT_PERIOD_S / 2))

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
    n = REF_POSES_SAMPLES_LEN
    ref = mean([encode_frame(RefPoses(first_index=n * i, count=n, final=0, samples=[
        RefSample(t=0.01 * (n * i + j), x_ref=0.3 + 0.001 * j, y_ref=-0.2 + 0.002 * i, x_ref_dot=0.5, y_ref_dot=-0.25)
        for j in range(n)]), i & 0xFF) for i in range(100)])
    ack = mean([encode_frame(Ack(acked_msg_id=RefPoses.MSG_ID, acked_seq=i & 0xFF), i & 0xFF) for i in range(100)])
    return LinkLoad(tel, hb, cmd, float(budget.UART_BYTES_PER_S), host_hb, ref, ack)
