"""docs/timing.md, section 2: in lockstep, a link frame written before a HIL_SENSOR acts on that
sensor's tick. Under QEMU it did not (issue 12's delay row measured 0.6 s to rest): QEMU moves
bytes into each USART as fast as the guest reads them and serves the link and HIL chardevs side by
side, so a sample written after 22 bytes of link traffic completed first in 13 of 20 trials, after
33 bytes in 20 of 20. fil/link_bridge.py makes the lockstep wait until the guest has the link bytes.

The probe: before the sample of tick k, n HOST_HEARTBEATs and then a marker, a firmware HEARTBEAT
frame (as an echoing port would return it): the firmware ignores it and reports LINK_ECHO in the
next TELEMETRY, so TELEMETRY k carries LINK_ECHO exactly when the marker acted on tick k."""
from __future__ import annotations

import time

import pytest

from wmrfil.fil.emulated_robot import EmulatedRobot
from wmrfil.link import Link
from wmrfil.protocol import FaultFlags, Heartbeat, HostHeartbeat, Telemetry, encode_frame

HEARTBEATS_BEFORE_MARKER = (0, 1, 3, 6)  # up to 77 bytes before the sample
TRIALS = 4


def telemetry_flags(link: Link, tick: int) -> int:
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline:
        for m in link.messages(0.1):
            if isinstance(m, Telemetry) and round(m.time_ms / 100) == tick:
                return m.fault_flags
    raise AssertionError(f"no TELEMETRY for tick {tick}")


@pytest.mark.parametrize("link_kind", ["pty", "socket"])  # the socket: an in-process Link (test_socket_link.py)
@pytest.mark.parametrize("target", ["native", "qemu"])
def test_a_link_frame_written_before_a_sample_acts_on_its_tick(target: str, link_kind: str) -> None:
    marker = encode_frame(Heartbeat(uptime_ms=1, fault_flags=0, mode=0), 0)
    heartbeat = encode_frame(HostHeartbeat(uptime_ms=1, mode=0), 1)
    late = []
    with EmulatedRobot(target=target, link_kind=link_kind) as robot, Link(robot.link_path) as link:
        lockstep = robot.lockstep
        assert lockstep is not None
        robot.step(2)
        link.messages(0.2)
        for n in HEARTBEATS_BEFORE_MARKER:
            for _ in range(TRIALS):
                k = lockstep.tick_count
                link.write_raw(heartbeat * n + marker)
                robot.step(1)
                on_its_tick = bool(telemetry_flags(link, k) & FaultFlags.LINK_ECHO)
                robot.step(1)  # a clean tick between trials: the report bit of k + 1 is the marker's if late
                if not on_its_tick:
                    assert telemetry_flags(link, k + 1) & FaultFlags.LINK_ECHO, "the marker never arrived"
                    late.append(n * len(heartbeat) + len(marker))
    assert not late, f"{target} ({link_kind} link): frames ending {late} bytes after the last sample acted one tick late"
