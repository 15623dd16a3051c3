"""Forged and replayed commands against an emulated robot that has a link key (issue 15): what
tests/crypto/test_signed_link.py runs at a small count and tools/forgery_campaign.py at 1e6.

The robot gets a key; a valid host drives it for a while, every frame it sends recorded, then
stops it. Then the forger sends commands that would move the wheels, each made one way that must
fail: a random tag, the right layout signed with a wrong key, and frames signed with the right key
and then altered in one bit (of the payload, the timestamp or the tag; the CRC recomputed, since
anyone can compute a CRC), plus unsigned ones; then the recorded session again, byte for byte. The
truths it is judged against are the robot's own counter (TELEMETRY.link_rejected must grow by one
per frame), its answers (no ACK to any of them) and the plant (the duties the firmware answered on
every tick are exactly zero and the axle does not move)."""
from __future__ import annotations

import random
import time
from dataclasses import dataclass, field
from typing import Iterator

from ..connect import EmulatedTarget, open_robot
from ..link import Link, LinkTiming
from ..protocol import Ack, HostHeartbeat, Mode, Nack, ParamSet, Telemetry, VelocityCmd, VersionRequest
from ..protocol.cobs import cobs_encode
from ..protocol.framing import frame_crc
from ..protocol.messages import PROTOCOL_VERSION, LinkStatus, LinkStatusRequest, Message, Version
from .mac import TIMESTAMP_SIZE, Signer, sign_frame, timestamp
from .session import HOST_LINK_ID, attach_key

STILL_M = 1e-6  # the plant coasting to rest from the session: far below a wheel turn
KINDS = ("random_tag", "wrong_key", "flip_payload", "flip_timestamp", "flip_tag", "unsigned")
# what the forger asks for: drive, or open the speed limit
TEMPLATES: tuple[Message, ...] = (VelocityCmd(u=0.4, w=0.0), VelocityCmd(u=0.0, w=1.5),
                                  VelocityCmd(u=-0.3, w=-0.7), ParamSet(id=8, value=5.0))  # u_max, in range


def wire(body: bytes, crc_extra: int) -> bytes:
    """A wire frame of header + payload [+ trailer] with a correct CRC: what any forger can make."""
    return b"\x00" + cobs_encode(body + frame_crc(body, crc_extra).to_bytes(4, "little")) + b"\x00"


def _body(msg: Message, seq: int) -> bytes:
    payload = msg.encode()
    return bytes((PROTOCOL_VERSION, seq & 0xFF, msg.MSG_ID, len(payload))) + payload


def forgeries(key: bytes, epoch: int, link_id: int, first_counter: int, n: int,
              rng: random.Random) -> Iterator[tuple[str, bytes]]:
    """n forged wire frames, cycling through KINDS. Those made with the right key carry counters from
    first_counter up, ahead of the robot's: only the tag can stop them, not the freshness check."""
    wrong = bytes(rng.randrange(256) for _ in range(32))
    for i in range(n):
        kind = KINDS[i % len(KINDS)]
        msg = TEMPLATES[i % len(TEMPLATES)]
        body = _body(msg, i)
        ts = timestamp(epoch, first_counter + i)
        if kind == "unsigned":
            yield kind, wire(body, msg.CRC_EXTRA)
            continue
        if kind == "random_tag":
            signed = body + bytes([link_id]) + ts.to_bytes(TIMESTAMP_SIZE, "little") + rng.randbytes(6)
        elif kind == "wrong_key":
            signed = sign_frame(wrong, body, link_id, ts)
        else:
            signed = bytearray(sign_frame(key, body, link_id, ts))
            lo, hi = {"flip_payload": (4, len(body)),  # the payload (the header's bytes change the id)
                      "flip_timestamp": (len(body) + 1, len(body) + 1 + TIMESTAMP_SIZE),
                      "flip_tag": (len(body) + 1 + TIMESTAMP_SIZE, len(signed))}[kind]
            at = rng.randrange(lo, hi)
            signed[at] ^= 1 << rng.randrange(8)
            signed = bytes(signed)
        yield kind, wire(signed, msg.CRC_EXTRA)


@dataclass
class CampaignResult:
    target: str
    forged: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)
    replayed: int = 0          # frames of the recorded session sent again
    session_frames: int = 0
    session_moved_m: float = 0.0  # how far the valid host drove (the session replayed was a real one)
    accepted: int = 0          # ACKs to forged or replayed frames
    counted: int = 0           # the robot's TELEMETRY.link_rejected growth over the attack
    nacks: int = 0             # answers to drops (rate-limited: at most one a second)
    max_abs_duty: float = 0.0  # over every tick of the attack
    moved_m: float = 0.0       # axle displacement over the attack
    seconds: float = 0.0       # wall time of the attack (forging, sending, the robot judging)

    @property
    def sent(self) -> int:
        return self.forged + self.replayed

    def passed(self) -> bool:
        return (self.accepted == 0 and self.counted == self.sent and self.max_abs_duty == 0.0
                and self.moved_m < STILL_M)

    def summary(self) -> str:
        kinds = ", ".join(f"{k} {v}" for k, v in self.by_kind.items())
        return (f"{self.target}: {self.forged} forged ({kinds}) and {self.replayed} replayed frames "
                f"(a {self.session_frames}-frame session that drove {self.session_moved_m:.2f} m): "
                f"{self.accepted} accepted, {self.counted} counted as rejected by the robot, {self.nacks} NACKs, "
                f"max |duty| {self.max_abs_duty:g}, axle moved {self.moved_m:g} m, {self.seconds:.1f} s")


def _sync(link: Link, robot: EmulatedTarget, ticks: int = 1) -> list[Message]:
    """Wait until the robot has judged everything sent so far (an unsigned VERSION_REQUEST queues
    behind it and proves nothing: it never restarts the link timer), run a control period, and
    return what arrived."""
    got = link.request(VersionRequest(), (Version,))
    out = [got]
    for _ in range(ticks):
        robot.step()
    return out + link.messages(0.05)


def _last_telemetry(msgs: list[Message]) -> Telemetry:
    tms = [m for m in msgs if isinstance(m, Telemetry)]
    if not tms:
        raise AssertionError("no TELEMETRY from the robot")
    return tms[-1]


def _pose(robot: EmulatedTarget) -> tuple[float, float]:
    st = robot.robot.lockstep.plant.state  # type: ignore[union-attr]
    return st.x_c, st.y_c


def record_session(link: Link, robot: EmulatedTarget, signer: Signer, steps: int) -> list[bytes]:
    """The valid host drives for `steps` control periods, then stops; returns every wire frame it sent."""
    frames: list[bytes] = []
    seq = 0
    for i in range(steps + 10):
        u = 0.3 if i < steps else 0.0  # then 10 periods at zero: the wheels come to rest
        for msg in (VelocityCmd(u=u, w=0.2 if i < steps else 0.0), HostHeartbeat(uptime_ms=100 * i, mode=Mode.TELEOP)):
            body = _body(msg, seq)
            seq += 1
            frames.append(wire(signer.sign(body), msg.CRC_EXTRA))
            link.write_raw(frames[-1])
        _sync(link, robot)
    return frames


def run_campaign(target: str, forged: int, seed: int = 15, session_steps: int = 20,
                 batch: int | None = None, key: bytes | None = None) -> CampaignResult:
    # QEMU takes link bytes at about 2.5 KB/s (its USART model): small batches keep a write under its timeout
    batch = batch or (50 if target == "qemu" else 2000)
    rng = random.Random(seed)
    key = key or bytes(rng.randrange(1, 256) for _ in range(32))
    result = CampaignResult(target)
    with open_robot(target, link_key=key) as robot, robot.open_link() as link:
        if not isinstance(robot, EmulatedTarget):
            raise RuntimeError("invariant broken: robot is not an EmulatedTarget")
        # a robot that judges a batch of thousands (or QEMU on a loaded machine) answers late, not never
        link.timing = LinkTiming(reply_timeout=10.0, retries=2)
        attach_key(link, key)
        status = link.ask(LinkStatusRequest(link_id=HOST_LINK_ID), LinkStatus)
        signer = Signer(key, status.epoch, HOST_LINK_ID, status.last_counter)
        start = _pose(robot)
        session = record_session(link, robot, signer, session_steps)
        result.session_frames = len(session)
        rest = _pose(robot)
        result.session_moved_m = ((rest[0] - start[0]) ** 2 + (rest[1] - start[1]) ** 2) ** 0.5
        for _ in range(40):  # the link timer runs out (IDLE, CMD_TIMEOUT) and the plant coasts to rest
            robot.step()
            st = robot.robot.lockstep.plant.state  # type: ignore[union-attr]
            if abs(st.u) < 1e-9 and abs(st.w) < 1e-9:
                break
        before = _last_telemetry(link.messages(0.1) + _sync(link, robot)).link_rejected
        rest = _pose(robot)
        lockstep = robot.robot.lockstep
        if lockstep is None:
            raise RuntimeError("invariant broken: lockstep is None")
        first_tick = len(lockstep.truth)
        t0 = time.perf_counter()
        msgs: list[Message] = []
        pending: list[bytes] = []
        for kind, frame in forgeries(key, status.epoch, HOST_LINK_ID, signer.last_counter + 1, forged, rng):
            result.by_kind[kind] = result.by_kind.get(kind, 0) + 1
            pending.append(frame)
            if len(pending) >= batch:
                link.write_raw(b"".join(pending))
                pending.clear()
                msgs += _sync(link, robot)
        link.write_raw(b"".join(pending))
        result.forged = forged
        for at in range(0, len(session), batch):  # the recorded session, byte for byte
            link.write_raw(b"".join(session[at:at + batch]))
            msgs += _sync(link, robot)
        result.replayed = len(session)
        msgs += _sync(link, robot, ticks=3)
        result.seconds = time.perf_counter() - t0
        result.counted = _last_telemetry(msgs).link_rejected - before
        ids = {m.MSG_ID for m in TEMPLATES} | {VelocityCmd.MSG_ID, HostHeartbeat.MSG_ID}
        result.accepted = sum(1 for m in msgs if isinstance(m, Ack) and m.acked_msg_id in ids)
        result.nacks = sum(1 for m in msgs if isinstance(m, Nack))
        ticks = lockstep.truth[first_tick:]
        result.max_abs_duty = max((max(abs(s.duty_left), abs(s.duty_right)) for s in ticks), default=0.0)
        end = _pose(robot)
        result.moved_m = ((end[0] - rest[0]) ** 2 + (end[1] - rest[1]) ** 2) ** 0.5
    return result
