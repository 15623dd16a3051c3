"""The app behind the lead's launcher (wmrfil.fil.emulated_robot: link on a pty, pyserial Link):
handshake, a short circle, the wheels stop once the host goes quiet. Native build and twin."""
from __future__ import annotations

import time

import pytest

from wmrfil.fil.emulated_robot import EmulatedRobot
from wmrfil.link import Link
from wmrfil.protocol import Ack, Controller, FaultFlags, HostHeartbeat, Mode, PathKind, Telemetry, TrackStart


@pytest.mark.parametrize("target", ["native", "python"])
def test_track_over_the_emulated_robot(target) -> None:
    with EmulatedRobot(target=target) as robot:
        link = Link(robot.link_path)
        try:
            version = link.handshake()
            assert version.build_id
            assert isinstance(link.request(TrackStart(path=PathKind.CIRCLE, controller=Controller.KINEMATIC,
                                                      scale=1.0, rate=1.0, duration=20.0)), Ack)
            for k in range(40):
                link.send(HostHeartbeat(uptime_ms=0, mode=int(Mode.TRACK)))
                time.sleep(0.003)  # the pty delivers asynchronously: let the frame land first
                robot.step(1)
            tel = [m for m in link.messages(0.3) if isinstance(m, Telemetry)]
            assert len(tel) >= 38 and tel[-1].mode == Mode.TRACK
            assert robot.lockstep is not None
            assert abs(robot.lockstep.truth[-1].duty_left) > 0.1
            robot.step(10)  # 1 s without a host frame
            tel = [m for m in link.messages(0.3) if isinstance(m, Telemetry)]
            assert tel[-1].mode == Mode.IDLE and tel[-1].fault_flags & FaultFlags.CMD_TIMEOUT
            assert robot.lockstep.truth[-1].duty_left == 0.0 == robot.lockstep.truth[-1].duty_right
        finally:
            link.close()
