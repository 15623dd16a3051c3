"""The control clock a host runs at: the period the firmware reports (BUILD_INFO.control_period_ms),
one of the periods the protocol definition allows (protocol/wmr.toml control_periods_ms).

The definition's default period (CONTROL_PERIOD_S) is what the simulator and a firmware built without
CONTROL_RATE_HZ use; a host talking to a firmware never assumes it: `reported_clock(link)` asks, and
everything that counts control steps (track, the lockstep, the twin, logs, metrics) takes the
ControlClock it returns (docs/timing.md, T6).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import InputError
from .protocol.messages import (CONTROL_PERIODS_MS, CONTROL_RATES_HZ, HEARTBEAT_MAX_S,
                                HEARTBEAT_PERIOD_MS)

if TYPE_CHECKING:
    from .link import Link


@dataclass(frozen=True)
class ControlClock:
    """One of the definition's control periods, in whole milliseconds."""

    period_ms: int

    def __post_init__(self) -> None:
        if self.period_ms not in CONTROL_PERIODS_MS:
            raise InputError(f"control period {self.period_ms} ms is not one of the protocol's "
                             f"({', '.join(f'{p} ms' for p in CONTROL_PERIODS_MS)})")

    @staticmethod
    def default() -> "ControlClock":
        return ControlClock(CONTROL_PERIODS_MS[0])

    @staticmethod
    def of_rate(rate_hz: int | None) -> "ControlClock":
        """The clock of a control rate in Hz (None: the definition's default)."""
        if rate_hz is None:
            return ControlClock.default()
        if rate_hz not in CONTROL_RATES_HZ:
            raise InputError(f"control rate {rate_hz} Hz is not one of the protocol's "
                             f"({', '.join(f'{r} Hz' for r in CONTROL_RATES_HZ)})")
        return ControlClock(1000 // rate_hz)

    @property
    def period_s(self) -> float:
        return self.period_ms / 1000

    @property
    def rate_hz(self) -> int:
        return 1000 // self.period_ms

    @property
    def is_default(self) -> bool:
        return self.period_ms == CONTROL_PERIODS_MS[0]

    @property
    def make_setting(self) -> list[str]:
        """The firmware build setting (firmware/config.mk) for this rate: none for the default."""
        return [] if self.is_default else [f"CONTROL_RATE_HZ={self.rate_hz}"]

    def steps(self, seconds: float) -> int:
        """Control steps in `seconds`."""
        return int(round(seconds / self.period_s))

    @property
    def lockstep_heartbeat_every(self) -> int:
        """Telemetries between host heartbeats in lockstep: the firmware's own heartbeat period in
        firmware time (0.2 s: every 2nd step at 10 Hz, every 20th at 100 Hz)."""
        return max(1, HEARTBEAT_PERIOD_MS // self.period_ms)

    @property
    def realtime_heartbeat_every(self) -> int:
        """Telemetries between host heartbeats in real time: every half of the firmware's heartbeat
        period (0.1 s: each telemetry at 10 Hz, every 10th at 100 Hz), so one late or lost frame still
        leaves the next within HEARTBEAT_MAX_S and far inside cmd_timeout_ms."""
        every = max(1, HEARTBEAT_PERIOD_MS // 2 // self.period_ms)
        if not every * self.period_s < HEARTBEAT_MAX_S:
            raise RuntimeError("invariant broken: the host heartbeat interval reaches HEARTBEAT_MAX_S")
        return every

    def __str__(self) -> str:
        return f"{self.rate_hz} Hz ({self.period_ms} ms)"


def reported_clock(link: "Link") -> ControlClock:
    """The control period the firmware on `link` reports (BUILD_INFO.control_period_ms)."""
    from .link import LinkError
    from .protocol import BuildInfo, BuildInfoRequest
    build = link.ask(BuildInfoRequest(), BuildInfo, "BUILD_INFO_REQUEST")
    try:
        return ControlClock(build.control_period_ms)
    except InputError:
        raise LinkError(f"the robot on {link.port_name} reports a control period of {build.control_period_ms} ms, "
                        f"not one of the protocol's ({', '.join(f'{p} ms' for p in CONTROL_PERIODS_MS)})") from None


def expect_clock(reported: ControlClock, expected: ControlClock | None, where: str, hint: str | None = None) -> ControlClock:
    """The reported clock, or a one-line error when the host was told to expect another."""
    from .link import LinkError
    if expected is not None and reported != expected:
        raise LinkError(f"{where} runs its control loop at {reported} (BUILD_INFO), not the {expected} asked for: "
                        + (hint or f"flash a firmware built with CONTROL_RATE_HZ={expected.rate_hz}, or leave "
                                   "--control-rate out to follow the robot"))
    return reported
