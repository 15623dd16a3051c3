"""TrackSession keeps every telemetry of a read: a loaded host that reads two control steps at once
records both (it used to keep the first and drop the rest, so a track over a real port lost steps)."""
from __future__ import annotations

from wmrfil.protocol import Telemetry
from wmrfil.protocol.messages import CONTROL_PERIOD_S
from wmrfil.robots import load_robot
from wmrfil.track import TrackSession


class _BatchedLink:
    """A link whose every read brings the next batch of messages."""

    port_name = "fake"

    def __init__(self, batches: list[list[object]]) -> None:
        self.batches = batches

    def messages(self, timeout: float = 0.0) -> list[object]:
        return self.batches.pop(0) if self.batches else []


def test_two_telemetries_in_one_read_are_two_steps() -> None:
    frames = [Telemetry(time_ms=round(1000 * CONTROL_PERIOD_S) * k) for k in range(5)]
    link = _BatchedLink([[frames[0], frames[1]], [], [frames[2], object(), frames[3], frames[4]]])
    session = TrackSession(link, load_robot("table2").a)  # type: ignore[arg-type]
    got = [session._next_telemetry(timeout=1.0).time_ms for _ in range(5)]
    assert got == [0, 100, 200, 300, 400]
