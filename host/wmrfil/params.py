"""The firmware's parameter table over the link: list, get, set (the firmware range-checks)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .link import Link, LinkError
from .protocol import PARAM_ID_ALL, PARAMS_BY_NAME, ParamGet, ParamSet, ParamType, ParamValue


@dataclass(frozen=True)
class ParamEntry:
    id: int
    name: str
    value: float
    min: float
    max: float
    type: str
    unit: str

    def formatted(self) -> str:
        integral = self.type in ("U32", "BOOL", "ENUM")
        fmt = (lambda v: f"{v:.0f}") if integral else (lambda v: f"{v:.6g}")  # noqa: E731
        return f"{self.name:16s} {fmt(self.value):>12s}  [{fmt(self.min)}, {fmt(self.max)}] {self.unit}"


def _entry(pv: ParamValue) -> ParamEntry:
    spec = next((p for p in PARAMS_BY_NAME.values() if p.id == pv.id), None)
    try:
        kind = ParamType(pv.type).name
    except ValueError:
        kind = str(pv.type)
    return ParamEntry(pv.id, pv.name or (spec.name if spec else f"#{pv.id}"), pv.value, pv.min, pv.max, kind,
                      spec.unit if spec else "")


def param_id(name: str) -> int:
    spec = PARAMS_BY_NAME.get(name)
    if spec is None:
        raise LinkError(f"unknown parameter '{name}' (known: {', '.join(sorted(PARAMS_BY_NAME))})")
    return int(spec.id)


def list_params(link: Link, pump: Callable[[], None] | None = None) -> list[ParamEntry]:
    """The whole table. The firmware may spread the replies over its ticks (its transmit buffer
    is small): `pump` advances an in-process emulated robot while waiting."""
    link.handshake()
    first = link.ask(ParamGet(id=PARAM_ID_ALL), ParamValue, "PARAM_GET all")
    found = {first.index: first}
    idle_rounds = 0
    while len(found) < first.count:
        if pump:
            pump()
        msg = link.wait_for(lambda m: isinstance(m, ParamValue), 0.05 if pump else link.timing.reply_timeout)
        if msg is None and pump and idle_rounds < 20:  # 2 s of firmware time without a reply
            idle_rounds += 1
            continue
        if not isinstance(msg, ParamValue):
            raise LinkError(f"the robot sent {len(found)} of {first.count} parameters, then stopped")
        idle_rounds = 0
        found[msg.index] = msg
    return [_entry(found[i]) for i in sorted(found)]


def get_param(link: Link, name: str) -> ParamEntry:
    pid = param_id(name)
    link.handshake()
    reply = link.ask(ParamGet(id=pid), ParamValue, f"PARAM_GET {name}")
    return _entry(reply)


def storage_note(link: Link) -> str:
    """Whether the board keeps a PARAM_SET over a reset (its read-only param_storage)."""
    try:
        stored = get_param(link, "param_storage").value
    except LinkError:
        return "(the robot does not say whether it stores parameters: an older firmware)"
    return ("stored on the board: kept over a reset" if stored else
            "NOT stored: this board has no parameter storage (QEMU, native without --params), lost at reset")


def set_param(link: Link, name: str, value: float) -> ParamEntry:
    """Set and return the value the firmware now holds; a range error comes back as LinkError."""
    pid = param_id(name)
    link.handshake()
    try:
        reply = link.ask(ParamSet(id=pid, value=value), ParamValue, f"PARAM_SET {name}={value:g}")
    except LinkError as exc:
        spec = PARAMS_BY_NAME[name]
        raise LinkError(f"{exc}; {name} accepts [{spec.min:g}, {spec.max:g}] {spec.unit}".rstrip()) from None
    return _entry(reply)
