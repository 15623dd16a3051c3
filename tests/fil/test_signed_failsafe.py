"""Issue 12 with issue 15's signed link: once a key is set, only frames that pass the link-auth gate
(firmware/app/control/link_gate.c, before the supervisor) and carry a verified signature restart
the link timer. The host drives signed, then leaves; a forger goes on at 100 frames per control
period (forged tags, a wrong key, flipped bytes, unsigned frames, the host's own signed frames
replayed): the wheels are at rest 0.5 s after the host's last frame, as with a silent link.
Measured from the truth of the lockstep: the last signed frame is written before tick n, so it
counts from tick n - 1 (docs/timing.md, T5)."""
from __future__ import annotations

import random

import pytest

from wmrfil.connect import EmulatedTarget
from wmrfil.protocol import FaultFlags, HostHeartbeat, Mode, Telemetry, VelocityCmd
from wmrfil.protocol.messages import LinkStatus, LinkStatusRequest
from wmrfil.signing import Signer
from wmrfil.signing.campaign import _body, _sync, forgeries, wire
from wmrfil.signing.session import HOST_LINK_ID, attach_key

KEY = bytes(range(7, 39))
DRIVE_PERIODS = 15
FORGED_PER_PERIOD = 100
AFTER_PERIODS = 10
STOP_BOUND_S = 0.5


@pytest.mark.parametrize("target", ["native", "qemu"])
def test_forged_and_replayed_frames_do_not_keep_the_wheels_going(target: str) -> None:
    rng = random.Random(12)
    with EmulatedTarget(target, link_key=KEY) as robot, robot.open_link() as link:
        attach_key(link, KEY)
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        signer = Signer(KEY, status.epoch, HOST_LINK_ID, status.last_counter)
        lockstep = robot.robot.lockstep
        assert lockstep is not None
        sent: list[bytes] = []
        for i in range(DRIVE_PERIODS):
            frames = [wire(signer.sign(_body(msg, i)), msg.CRC_EXTRA)
                      for msg in (VelocityCmd(u=0.3, w=0.2), HostHeartbeat(uptime_ms=100 * i, mode=Mode.TELEOP))]
            last_host_tick = lockstep.tick_count  # these frames act on this tick: they came after tick - 1
            link.write_raw(b"".join(frames))
            sent += frames
            _sync(link, robot)
        assert any(d != 0.0 for d in (lockstep.truth[-1].duty_left, lockstep.truth[-1].duty_right))

        telemetry: list[Telemetry] = []
        for i in range(AFTER_PERIODS):
            forged = [f for _, f in forgeries(KEY, status.epoch, HOST_LINK_ID, signer.last_counter + 1 + i * 200,
                                              FORGED_PER_PERIOD - 10, rng)]
            forged += [rng.choice(sent) for _ in range(10)]  # the host's own frames, replayed
            rng.shuffle(forged)
            link.write_raw(b"".join(forged))
            telemetry += [m for m in _sync(link, robot) if isinstance(m, Telemetry)]

        moving = [k for k, s in enumerate(lockstep.truth) if s.duty_left != 0.0 or s.duty_right != 0.0]
        rest_from = moving[-1] + 1
        stop_after = (rest_from - (last_host_tick - 1)) * robot.base_period
        print(f"[signed failsafe {target}] at rest {stop_after:.1f} s after the host's last signed frame; "
              f"rejected {telemetry[-1].link_rejected}")
        assert stop_after <= STOP_BOUND_S + 1e-9
        assert telemetry[-1].mode == Mode.IDLE and telemetry[-1].fault_flags & FaultFlags.CMD_TIMEOUT
        assert telemetry[-1].link_rejected >= (AFTER_PERIODS - 1) * (FORGED_PER_PERIOD - 10)
