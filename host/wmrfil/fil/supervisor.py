"""The firmware's safety supervisor (firmware/app/control/supervisor.c), for the Python twin: it
alone decides whether the wheels may move (docs/firmware-app.md, "Safety supervisor")."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

from ..protocol import FaultFlags
from ..protocol.messages import VelocityCmd

_V = next(f for f in VelocityCmd.FIELDS if f.name == "u")
_W = next(f for f in VelocityCmd.FIELDS if f.name == "w")
BOX_NORM_PER_BETA_MAX = math.sqrt(8.0)  # beta1, beta2: 8 entries within [-beta_max, beta_max]


def timeout_ticks(cmd_timeout_ms: int, pd_rate_hz: int) -> int:
    """floor(ms * rate / 1000), at least 1: the wheels stop on the tick this many base periods after the last tick
    before the last host frame, so never later than cmd_timeout_ms after the frame itself."""
    return max(1, int(cmd_timeout_ms) * pd_rate_hz // 1000)


@dataclass
class Expiry:
    """core/expiry.c: stale before the first feed, then once `timeout` ticks have been counted."""

    timeout: int
    count: int = 0
    fed: bool = False

    def feed(self) -> None:
        self.count, self.fed = 0, True

    def tick(self) -> bool:
        self.count = min(self.count + 1, 0xFFFFFFFF)
        return (not self.fed) or self.count >= self.timeout


class Verdict(Enum):
    ALLOWED = 0
    LINK_LOST = 1
    RAMP_OVER = 2


@dataclass
class Supervisor:
    cmd_timeout_ms: int
    pd_rate_hz: int
    link: Expiry = field(init=False)
    ramp: Expiry = field(init=False)

    def __post_init__(self) -> None:
        self.link = Expiry(timeout_ticks(self.cmd_timeout_ms, self.pd_rate_hz))
        self.ramp = Expiry(self.link.timeout)

    def set_timeout(self, cmd_timeout_ms: int) -> None:
        self.link.timeout = self.ramp.timeout = timeout_ticks(cmd_timeout_ms, self.pd_rate_hz)

    def host_frame(self) -> None:
        self.link.feed()

    def ramp_begins(self) -> None:
        self.ramp.feed()

    def tick(self, moving: bool, ramping: bool) -> Verdict:
        link_stale, ramp_over = self.link.tick(), self.ramp.tick()
        if moving and link_stale:
            return Verdict.LINK_LOST
        if ramping and ramp_over:
            return Verdict.RAMP_OVER
        return Verdict.ALLOWED


def check_command(u: float, w: float, x_c: float, y_c: float, psi: float) -> FaultFlags:
    if not all(math.isfinite(v) for v in (u, w, x_c, y_c, psi)):
        return FaultFlags.NONFINITE_STATE
    if abs(u) > float(_V.max) or abs(w) > float(_W.max):
        return FaultFlags.CONTROL_ENVELOPE
    return FaultFlags(0)


def check_adaptation(beta_norm: float, beta_max: float) -> FaultFlags:
    if not math.isfinite(beta_norm):
        return FaultFlags.NONFINITE_STATE
    if beta_norm > BOX_NORM_PER_BETA_MAX * beta_max:
        return FaultFlags.CONTROL_ENVELOPE
    return FaultFlags(0)
