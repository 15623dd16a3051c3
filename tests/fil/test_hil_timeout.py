"""HIL_TIMEOUT (issue 12, listed by issue 13 as defined and never raised): in HIL builds nothing but
HIL_SENSOR advances the firmware clock, so an emulator that stops sending samples also stops the
link timer. The target loop therefore bounds the time between samples on the board's own clock
while the wheels may turn (protocol/wmr.toml hil_sample_timeout_ms): past it the wheels stop (mode IDLE,
duties 0 on the next sample), HIL_TIMEOUT is latched until the next motion command, and a
HEARTBEAT tells the host at once. At rest nothing happens, however long no sample comes."""
from __future__ import annotations

import re
import time

import pytest

from wmrfil.fil.emulated_robot import EmulatedRobot
from wmrfil.fil.hil import HIL_SAMPLE_TIMEOUT_S
from wmrfil.link import Link
from wmrfil.protocol import Ack, FaultFlags, Heartbeat, Mode, Telemetry, VelocityCmd
from wmrfil.track import TrackAborted, TrackSession, plan_track

# How late the HEARTBEAT may come: the loop looks every 10 ms, but under QEMU on a loaded machine
# the guest's SysTick clock falls behind the host's (measured 2.03 s and 3.37 s for the 2 s bound)
LATE_S = 3.0


def last_telemetry(link: Link) -> Telemetry:
    got = [m for m in link.messages(0.3) if isinstance(m, Telemetry)]
    assert got, "no TELEMETRY"
    return got[-1]


@pytest.mark.parametrize("target", ["native", "qemu", "python"])
def test_no_sample_while_moving_stops_the_wheels_and_raises_hil_timeout(target: str) -> None:
    with EmulatedRobot(target=target) as robot, Link(robot.link_path) as link:
        robot.step(2)
        # at rest, no sample for longer than the bound: nothing to stop, nothing raised
        time.sleep(HIL_SAMPLE_TIMEOUT_S + 0.2)
        assert not [m for m in link.messages(0.1) if isinstance(m, Heartbeat) and m.fault_flags & FaultFlags.HIL_TIMEOUT]
        robot.step(1)
        assert not last_telemetry(link).fault_flags & FaultFlags.HIL_TIMEOUT

        link.request(VelocityCmd(u=0.3, w=0.0), (Ack,), "VELOCITY_CMD")
        robot.step(3)
        moving = last_telemetry(link)
        assert moving.mode == Mode.TELEOP and moving.u_cmd == pytest.approx(0.3)
        assert robot.lockstep is not None and robot.lockstep.truth[-1].duty_left > 0
        last_sample = time.monotonic()

        # the emulator stalls with the wheels turning
        seen: Heartbeat | None = None
        while seen is None and time.monotonic() - last_sample < HIL_SAMPLE_TIMEOUT_S + LATE_S:
            seen = next((m for m in link.poll(0.05) if isinstance(m, Heartbeat) and m.mode != Mode.TELEOP), None)
        waited = time.monotonic() - last_sample
        assert seen is not None, f"{target}: no HEARTBEAT within {HIL_SAMPLE_TIMEOUT_S + LATE_S:g} s of the last sample"
        assert waited >= HIL_SAMPLE_TIMEOUT_S - 0.05, f"{target}: raised after {waited:.2f} s"
        assert seen.fault_flags & FaultFlags.HIL_TIMEOUT and seen.mode == Mode.IDLE
        print(f"[hil timeout {target}] HEARTBEAT with HIL_TIMEOUT {waited:.2f} s after the last sample")

        # the emulator comes back: the wheels are off from its first sample on, the bit latched
        robot.step(2)
        assert robot.lockstep.truth[-2].duty_left == 0.0 and robot.lockstep.truth[-2].duty_right == 0.0
        after = last_telemetry(link)
        assert after.mode == Mode.IDLE and after.u_cmd == 0.0 and after.fault_flags & FaultFlags.HIL_TIMEOUT
        # a motion command clears it
        link.request(VelocityCmd(u=0.1, w=0.0), (Ack,), "VELOCITY_CMD")
        robot.step(1)
        assert not last_telemetry(link).fault_flags & FaultFlags.HIL_TIMEOUT


def test_a_track_whose_emulator_stalls_ends_with_the_reason() -> None:
    """The emulator stalls for longer than the bound 2 s into a track and then carries on: the
    host's track ends there (TrackAborted, exit 1) and says it was the HIL sample timeout."""
    with EmulatedRobot(target="native") as robot, Link(robot.link_path) as link:
        lockstep = robot.lockstep
        assert lockstep is not None

        def step() -> None:
            if lockstep.tick_count == 20:
                time.sleep(HIL_SAMPLE_TIMEOUT_S + 0.3)
            robot.step(1)

        session = TrackSession(link, robot.plant_params.a, step_robot=step, truth_h_at=lockstep.truth_h_at)
        with pytest.raises(TrackAborted) as aborted:
            session.run(plan_track("circle", "kinematic", 8.0))
    assert re.match(r"the robot stopped tracking after (19|20) of 80 steps .*: its HIL sample timeout", str(aborted.value)), \
        str(aborted.value)
