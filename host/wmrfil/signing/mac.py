"""Signed frames, the Python side of firmware/crypto/wmr_sign.h (same bytes, same verdicts).

A signed frame carries the 13-byte trailer ``link_id u8 | timestamp u48 LE | tag[6]`` between its
payload and its CRC (protocol/framing.py), with
``tag = BLAKE2s(key, digest_size=6, person=b"wmr-sig1", header+payload || link_id || timestamp)``;
"frame" below is that header and payload.
timestamp = epoch << 32 | counter: epoch is the robot's boot counter, counter the sender's frame
counter on that link id (from 1). The verifier wants the right tag, this boot's epoch and a
counter above the last accepted on the link; only verified frames take one of LINK_SLOTS slots.
"""
from __future__ import annotations

import enum
import hashlib
import hmac
from dataclasses import dataclass, field

from .keyfile import KEY_SIZE

TAG_SIZE = 6
TIMESTAMP_SIZE = 6
TRAILER_SIZE = 1 + TIMESTAMP_SIZE + TAG_SIZE
PERSON = b"wmr-sig1"
LINK_SLOTS = 4
TIMESTAMP_MAX = (1 << 48) - 1
EPOCH_MAX = 0xFFFF
COUNTER_MAX = 0xFFFFFFFF


class Verdict(enum.IntEnum):
    """wmr_sig_verdict_t, value for value."""
    ACCEPTED = 0
    BAD_TAG = 1
    OLD_EPOCH = 2
    REPLAYED = 3
    NO_LINK_SLOT = 4


def timestamp(epoch: int, counter: int) -> int:
    if not (0 <= epoch <= EPOCH_MAX and 0 <= counter <= COUNTER_MAX):
        raise ValueError(f"timestamp needs epoch 0..{EPOCH_MAX} and counter 0..{COUNTER_MAX}")
    return epoch << 32 | counter


def _check_key(key: bytes) -> None:
    if len(key) != KEY_SIZE:
        raise ValueError(f"a link key is {KEY_SIZE} bytes, not {len(key)}")


def tag(key: bytes, frame: bytes, link_id: int, ts: int) -> bytes:
    """The 6-byte tag of raw frame sent on link_id with 48-bit timestamp ts."""
    _check_key(key)
    if not (0 <= link_id <= 255 and 0 <= ts <= TIMESTAMP_MAX):
        raise ValueError("link_id is a byte and the timestamp 48 bits")
    mac = hashlib.blake2s(key=key, digest_size=TAG_SIZE, person=PERSON)
    mac.update(frame)
    mac.update(bytes([link_id]) + ts.to_bytes(TIMESTAMP_SIZE, "little"))
    return mac.digest()


def sign_frame(key: bytes, frame: bytes, link_id: int, ts: int) -> bytes:
    """raw frame + trailer."""
    return frame + bytes([link_id]) + ts.to_bytes(TIMESTAMP_SIZE, "little") + tag(key, frame, link_id, ts)


def split_trailer(signed: bytes) -> tuple[bytes, bytes]:
    if len(signed) < TRAILER_SIZE:
        raise ValueError(f"a signed frame ends in a {TRAILER_SIZE}-byte trailer; this one has {len(signed)} bytes")
    return signed[:-TRAILER_SIZE], signed[-TRAILER_SIZE:]


@dataclass
class Signer:
    """Signs a host's frames on one link id with a rising counter. `last_counter` is where the
    robot's verifier stands (0 on a fresh boot); the next frame carries last_counter + 1."""
    key: bytes
    epoch: int
    link_id: int = 0
    last_counter: int = 0

    def __post_init__(self) -> None:
        _check_key(self.key)

    def sign(self, frame: bytes) -> bytes:
        if self.last_counter >= COUNTER_MAX:
            raise ValueError("this link's counter is used up for this boot of the robot")
        self.last_counter += 1
        return sign_frame(self.key, frame, self.link_id, timestamp(self.epoch, self.last_counter))


@dataclass
class Verifier:
    """wmr_sig_verifier_t: the robot's rules, for tests and the firmware's Python twin."""
    key: bytes
    epoch: int
    links: dict[int, int] = field(default_factory=dict)  # link_id -> last accepted counter
    counts: dict[Verdict, int] = field(default_factory=lambda: {v: 0 for v in Verdict})

    def __post_init__(self) -> None:
        _check_key(self.key)

    def _judge(self, frame: bytes, trailer: bytes) -> Verdict:
        link_id = trailer[0]
        ts = int.from_bytes(trailer[1:1 + TIMESTAMP_SIZE], "little")
        if not hmac.compare_digest(tag(self.key, frame, link_id, ts), trailer[1 + TIMESTAMP_SIZE:]):
            return Verdict.BAD_TAG
        if ts >> 32 != self.epoch:
            return Verdict.OLD_EPOCH
        if link_id not in self.links:
            if len(self.links) >= LINK_SLOTS:
                return Verdict.NO_LINK_SLOT
            self.links[link_id] = 0
        counter = ts & COUNTER_MAX
        if counter <= self.links[link_id]:
            return Verdict.REPLAYED
        self.links[link_id] = counter
        return Verdict.ACCEPTED

    def verify(self, frame: bytes, trailer: bytes) -> Verdict:
        if len(trailer) != TRAILER_SIZE:
            raise ValueError(f"a trailer is {TRAILER_SIZE} bytes")
        verdict = self._judge(frame, trailer)
        self.counts[verdict] += 1
        return verdict
