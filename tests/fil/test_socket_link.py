"""The in-process link on a socket (EmulatedRobot(link_kind="socket"), Link("fd:N")) with host and
firmware on one CPU (share_cpu): the same lockstep run as on the pty, message for message, on the
native build and under QEMU; the fd:N port's own behaviour; the CPU share's pin and release."""
from __future__ import annotations

import dataclasses
import os
import socket

import numpy as np
import pytest

from wmrfil.fil.cpu_share import CpuShare
from wmrfil.fil.emulated_robot import EmulatedRobot, EmulatorError
from wmrfil.link import Link, LinkError
from wmrfil.protocol import HostHeartbeat, Mode, Telemetry, encode_frame
from wmrfil.track import TrackSession, plan_track


def track(target: str, link_kind: str, duration: float, share_cpu: bool = False
          ) -> tuple[list[dict[str, object]], np.ndarray]:
    with EmulatedRobot(target=target, link_kind=link_kind, share_cpu=share_cpu) as robot:
        assert robot.link_path.startswith("fd:") == (link_kind == "socket")
        with Link(robot.link_path) as link:
            result = TrackSession.for_emulated(link, robot).run(plan_track("circle", "proposed", duration))
    # step_time_us is the firmware's own wall-clock measure of its previous tick: not deterministic
    rows = [{k: v for k, v in dataclasses.asdict(m).items() if k != "step_time_us"} for m in result.telemetry]
    assert result.truth_h is not None
    return rows, result.truth_h


@pytest.mark.parametrize("target,duration", [("native", 10.0), ("qemu", 3.0)])
def test_socket_and_pty_links_give_the_same_run(target: str, duration: float) -> None:
    pty_rows, pty_truth = track(target, "pty", duration)
    sock_rows, sock_truth = track(target, "socket", duration, share_cpu=True)  # as track and the bench run
    assert len(sock_rows) == round(duration / 0.1)
    assert sock_rows == pty_rows  # every field of every telemetry, bit for bit
    assert np.array_equal(sock_truth, pty_truth)


def test_fd_port_sends_receives_and_reports_a_closed_peer() -> None:
    ours, theirs = socket.socketpair()
    try:
        with Link(f"fd:{ours.fileno()}") as link:
            theirs.sendall(encode_frame(Telemetry(time_ms=1200, mode=int(Mode.TRACK)), 0) * 3)
            got = link.poll(1.0)
            assert [m.time_ms for m in got if isinstance(m, Telemetry)] == [1200, 1200, 1200]
            link.send(HostHeartbeat(uptime_ms=5, mode=int(Mode.TRACK)))
            assert theirs.recv(100) == encode_frame(HostHeartbeat(uptime_ms=5, mode=int(Mode.TRACK)), 0)
            theirs.close()
            with pytest.raises(LinkError, match="read failed"):
                link.poll(0.5)
        os.fstat(ours.fileno())  # the link closed its own duplicate, not the caller's descriptor
    finally:
        ours.close()
        theirs.close()


def test_bad_fd_port_and_link_kind_are_one_line_errors() -> None:
    r, w = os.pipe()
    os.close(r)
    os.close(w)
    with pytest.raises(LinkError, match=f"cannot open port fd:{r}"):
        Link(f"fd:{r}")
    with pytest.raises(EmulatorError, match="unknown link kind 'tcp'"):
        EmulatedRobot(link_kind="tcp")


def test_cpu_share_pins_both_ends_to_the_callers_cpu_and_gives_it_back() -> None:
    allowed = os.sched_getaffinity(0)
    if len(allowed) < 2:
        pytest.skip("one CPU: nothing to share")
    with EmulatedRobot(target="native", link_kind="socket", share_cpu=True) as robot:
        assert robot._proc is not None and robot._cpu_share is not None
        cpu = robot._cpu_share.cpu
        assert cpu is not None and cpu in allowed
        assert os.sched_getaffinity(0) == {cpu} == os.sched_getaffinity(robot._proc.pid)
        robot.step(3)
    assert os.sched_getaffinity(0) == allowed  # close() gave the thread its CPUs back
    only = {min(allowed)}
    os.sched_setaffinity(0, only)
    try:
        share = CpuShare(os.getpid())  # one CPU allowed: nothing to do
        assert share.cpu is None and os.sched_getaffinity(0) == only
    finally:
        os.sched_setaffinity(0, allowed)
