"""Lockstep HIL: sensor message, one firmware tick, actuator message, and only then does time advance.

The emulator owns time. Each `tick()` sends HIL_SENSOR (tick counter, time, encoder counts),
waits for the firmware's HIL_ACTUATOR for that tick, and advances the motor-level plant by one
base period with those duties. Runs are deterministic and as fast as the firmware answers.
"""
from __future__ import annotations

import math
import os
import select
import time
from dataclasses import dataclass, field
from typing import Callable

from ..protocol import FrameDecoder, HilActuator, HilSensor, encode_frame
from ..protocol.messages import HIL_SAMPLE_TIMEOUT_MS
from .eq12_plant import Eq12Plant
from .motor_plant import MotorLevelPlant
from ..errors import WmrError


class HilError(WmrError):
    """The firmware stopped answering or answered out of step."""


class FdPort:
    """A byte stream on a file descriptor (pipe, socket, pty master) with frame decoding."""

    def __init__(self, fd: int, name: str = "HIL") -> None:
        self.fd, self.name = fd, name
        self.decoder = FrameDecoder()
        self._seq = 0
        os.set_blocking(fd, False)

    def send(self, msg, sign=None) -> int:  # type: ignore[no-untyped-def]
        """Write one frame (signed by `sign`, if given); returns its sequence number."""
        seq = self._seq
        data = encode_frame(msg, seq, sign)
        self._seq = (self._seq + 1) & 0xFF
        view = memoryview(data)
        while view:
            try:
                n = os.write(self.fd, view)
            except BlockingIOError:
                select.select([], [self.fd], [], 1.0)
                continue
            except OSError as exc:
                raise HilError(f"{self.name} port: write failed (firmware gone?): {exc}") from None
            view = view[n:]
        return seq

    def receive(self, timeout: float) -> list:  # type: ignore[type-arg]
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if not ready:
            return []
        try:
            data = os.read(self.fd, 4096)
        except BlockingIOError:
            return []
        except OSError as exc:
            raise HilError(f"{self.name} port: read failed (firmware gone?): {exc}") from None
        if not data:
            raise HilError(f"{self.name} port closed by the firmware")
        return [f.message for f in self.decoder.feed(data)]


# The firmware's bound on the wall time between HIL samples while the wheels may turn: past it, it
# stops them and raises HIL_TIMEOUT (protocol/wmr.toml hil_sample_timeout_ms).
HIL_SAMPLE_TIMEOUT_S = HIL_SAMPLE_TIMEOUT_MS / 1000
BOOT_RESEND_S = 0.2  # the first HIL sample is resent this often until the firmware answers


@dataclass
class TruthSample:
    """Ground truth of one tick, stamped with the emulator time the firmware was told (HIL_SENSOR
    time_us): the axle pose when the encoders were read, and the duties the firmware answered,
    held from then until the next tick. What the emulator knows and the firmware can only estimate."""

    time_us: int
    x_c: float
    y_c: float
    psi: float
    duty_left: float
    duty_right: float

    @property
    def t(self) -> float:
        return self.time_us / 1e6


@dataclass
class Lockstep:
    port: FdPort
    plant: MotorLevelPlant | Eq12Plant
    base_period: float  # the wheel loop's (base tick's) period: the emulated robot's 1 / pd_rate_hz
    answer_timeout: float = 5.0
    tick_count: int = 0
    truth: list[TruthSample] = field(default_factory=list)
    record: bool = True
    # called before each sample is sent: a firmware whose link is not drained in order with its HIL
    # port (QEMU) gets there everything the host wrote so far (fil/link_bridge.py)
    before_sample: Callable[[], None] | None = None
    _index_by_time: dict[int, int] = field(default_factory=dict, repr=False)

    def tick(self) -> HilActuator:
        left, right = self.plant.encoder_counts()
        time_us = int(round(self.tick_count * self.base_period * 1e6))
        sample = HilSensor(tick=self.tick_count, time_us=time_us, enc_left=left, enc_right=right)
        if self.before_sample is not None:
            self.before_sample()
        self.port.send(sample)
        sent = time.monotonic()
        deadline = sent + self.answer_timeout
        # Until the firmware has answered once it may still be booting (QEMU's guest sets up its
        # UART after the emulator connects) and lose the sample: resend it. The answers to the
        # copies that did arrive carry an older tick than the one awaited then, and are dropped.
        booting = self.tick_count == 0
        answer: HilActuator | None = None
        while answer is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise HilError(f"firmware did not answer HIL tick {self.tick_count} within {self.answer_timeout:g} s")
            wait = min(remaining, BOOT_RESEND_S) if booting else remaining
            for msg in self.port.receive(wait):
                if isinstance(msg, HilActuator):
                    if msg.tick < self.tick_count and self.tick_count <= 1:
                        continue  # the firmware's answer to a resent first sample
                    if msg.tick != self.tick_count:
                        raise HilError(f"firmware answered tick {msg.tick} to tick {self.tick_count}")
                    answer = msg
            if answer is None and booting and time.monotonic() - sent >= BOOT_RESEND_S:
                self.port.send(sample)
                sent = time.monotonic()
        if self.record:  # the pose the encoders were read at, before the plant moves on
            st = self.plant.state
            self._index_by_time[time_us] = len(self.truth)
            self.truth.append(TruthSample(time_us, st.x_c, st.y_c, st.psi, answer.duty_left, answer.duty_right))
        self.plant.advance(answer.duty_left, answer.duty_right, self.base_period)
        self.tick_count += 1
        return answer

    def truth_at(self, time_us: int) -> TruthSample | None:
        """The truth recorded at exactly this emulator time (None: no tick was stamped with it)."""
        i = self._index_by_time.get(int(time_us))
        return None if i is None else self.truth[i]

    def truth_h_at(self, time_us: int) -> tuple[float, float] | None:
        """The true point h (a ahead of the axle) at exactly this emulator time."""
        s = self.truth_at(time_us)
        if s is None:
            return None
        a = self.plant.params.a
        return s.x_c + a * math.cos(s.psi), s.y_c + a * math.sin(s.psi)

    def run(self, ticks: int) -> None:
        for _ in range(ticks):
            self.tick()
