#!/usr/bin/env python3
"""Generate the wmr wire-protocol codecs from protocol/wmr.toml through the Jinja2 templates in
protocol/templates (one template per generated file; this script parses and checks the definition
and derives the few tables a template should not compute: leaf offsets, range conditions).

Writes, relative to the output root (the repository root by default):

  firmware/proto/wmr_defs.h           the definition's constants (a leaf: no includes), which the
                                      fixed runtime (wmr_frame, wmr_cobs, wmr_crc32c) may use
  firmware/proto/wmr_messages.h, .c   message structs, encode / decode / validate, message table,
                                      and the firmware side's dispatch (wmr_fw_*: only the
                                      messages the firmware sends are packed, receives decoded)
  firmware/proto/wmr_params.h, .c     parameter table, a parameter struct, range-checked get / set
  firmware/proto/wmr_reflect.h, .c    field descriptors (used by the C test driver only)
  host/wmrfil/protocol/messages.py    dataclass per message, enums, message table
  host/wmrfil/protocol/params.py      parameter table and range checks
  protocol/MESSAGES.md                the message, enum and parameter tables with byte offsets

Usage:
  python3 tools/protogen.py                 regenerate in place
  python3 tools/protogen.py --out DIR       write the tree under DIR (the staleness test does this)
  python3 tools/protogen.py --check         exit 1 if any generated file differs from a fresh run
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import keyword
import re
import struct
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import jinja2

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_DEFINITION = ROOT / "protocol" / "wmr.toml"
TEMPLATES = ROOT / "protocol" / "templates"

# type name -> (size in bytes, C type, struct code, signed integer?, is float)
PRIMITIVES: dict[str, tuple[int, str, str, bool, bool]] = {
    "u8": (1, "uint8_t", "B", False, False),
    "i8": (1, "int8_t", "b", True, False),
    "u16": (2, "uint16_t", "H", False, False),
    "i16": (2, "int16_t", "h", True, False),
    "u32": (4, "uint32_t", "I", False, False),
    "i32": (4, "int32_t", "i", True, False),
    "u64": (8, "uint64_t", "Q", False, False),
    "i64": (8, "int64_t", "q", True, False),
    "f32": (4, "float", "f", False, True),
}
INT_LIMITS = {
    "u8": (0, 2**8 - 1), "i8": (-(2**7), 2**7 - 1),
    "u16": (0, 2**16 - 1), "i16": (-(2**15), 2**15 - 1),
    "u32": (0, 2**32 - 1), "i32": (-(2**31), 2**31 - 1),
    "u64": (0, 2**64 - 1), "i64": (-(2**63), 2**63 - 1),
}
PARAM_TYPES = ("F32", "U32", "BOOL", "ENUM")
# Every message has one sender, so a receiver can ignore its own frames echoed back.
DIRECTIONS = ("host_to_fw", "fw_to_host")
PORTS = ("host", "hil")
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
MAX_MSG_ID = 255
ROBOT_DEFAULT = "robot file"  # a parameter's default that the robot file gives (generated/robot_params.h)


class DefinitionError(Exception):
    """The protocol definition is inconsistent; the message says where."""


# ----------------------------------------------------------------------------------------------
# The definition model


@dataclass(frozen=True)
class EnumValue:
    name: str
    value: int
    description: str


@dataclass(frozen=True)
class Enum:
    name: str
    description: str
    bitmask: bool
    values: tuple[EnumValue, ...]


@dataclass(frozen=True)
class Field:
    name: str
    type: str            # primitive, "char" or a struct name
    count: int           # 1 for scalars; N for arrays and char[N]
    is_array: bool       # declared with count (char is always an array of bytes)
    unit: str
    description: str
    enum: str | None
    min: float | None
    max: float | None


@dataclass(frozen=True)
class Struct:
    name: str
    description: str
    fields: tuple[Field, ...]
    size: int


@dataclass(frozen=True)
class Message:
    name: str
    id: int
    direction: str       # "host_to_fw" or "fw_to_host": who may send it
    ports: tuple[str, ...]  # where the receiver takes it: "host" (the link to the host), "hil" (the HIL/debug port)
    frozen: bool
    description: str
    fields: tuple[Field, ...]
    size: int
    crc_extra: int
    signed: bool = False  # with a link key set, the firmware acts on it only when signed
    unsigned_if: "UnsignedIf | None" = None  # ... except when this field has this value
    at_rest: bool = False  # acted on only while the robot is at rest (IDLE or ESTOP, wheels stopped)

    @property
    def port_mask(self) -> int:
        """Bit PORTS.index(p) for each port it is taken on (the C's wmr_msg_info_t.ports)."""
        return sum(1 << PORTS.index(p) for p in self.ports)


@dataclass(frozen=True)
class UnsignedIf:
    """A signed message's frames that are acted on unsigned too: those whose u8 enum field `field`
    (at byte `offset` of the payload) holds `value` (docs/security.md: a stop without the key)."""
    field: str
    offset: int
    value: int
    value_name: str


@dataclass(frozen=True)
class Param:
    id: int
    name: str
    type: str
    unit: str
    min: float
    max: float
    default: float | None      # None: default = "robot file" (the robot's value, not the protocol's)
    description: str
    locked_while_moving: bool  # PARAM_SET refused (BAD_STATE) in TELEOP and TRACK
    read_only: bool            # PARAM_SET always refused (BAD_STATE)


@dataclass(frozen=True)
class Timing:
    """The protocol's clock facts (docs/timing.md)."""
    control_period_ms: int      # Ts of the default build: the firmware's control step; one TELEMETRY per step
    heartbeat_period_ms: int    # the firmware's HEARTBEAT
    heartbeat_max_ms: int       # each side's heartbeat comes at least this often
    hil_sample_timeout_ms: int  # HIL builds: the longest the firmware waits for a HIL_SENSOR
    control_periods_ms: tuple[int, ...] = ()  # every Ts a firmware may be built with (the default first)

    @property
    def control_rate_hz(self) -> int:
        return 1000 // self.control_period_ms

    @property
    def control_rates_hz(self) -> tuple[int, ...]:
        return tuple(1000 // p for p in self.control_periods_ms)

    @property
    def heartbeat_every_control_steps(self) -> int:
        return self.heartbeat_period_ms // self.control_period_ms


@dataclass
class Definition:
    name: str
    version: int
    max_payload: int
    timing: Timing  # protocol/wmr.toml's clock facts, no default here (_load_timing)
    signature_trailer: int = 0  # bytes a signed frame carries between payload and CRC
    enums: list[Enum] = field(default_factory=list)
    structs: dict[str, Struct] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    params: list[Param] = field(default_factory=list)
    definition_hash: int = 0


def f32(value: float) -> float:
    """The float32 nearest to value, as a Python float (limits are compared in float32)."""
    return struct.unpack("<f", struct.pack("<f", float(value)))[0]


def _need(table: dict, key: str, where: str):
    if key not in table:
        raise DefinitionError(f"{where}: missing '{key}'")
    return table[key]


def _check_name(name: object, where: str) -> str:
    if not isinstance(name, str) or not NAME_RE.match(name) or keyword.iskeyword(name.lower()):
        raise DefinitionError(f"{where}: '{name}' is not a usable identifier")
    return name


def _field_size(f: Field, structs: dict[str, Struct]) -> int:
    if f.type == "char":
        return f.count
    if f.type in PRIMITIVES:
        return PRIMITIVES[f.type][0] * f.count
    return structs[f.type].size * f.count


def _parse_fields(raw: list, where: str, structs: dict[str, Struct], enums: dict[str, Enum],
                  allow_structs: bool) -> tuple[Field, ...]:
    fields: list[Field] = []
    seen: set[str] = set()
    for i, rf in enumerate(raw):
        fw = f"{where}.fields[{i}]"
        name = _check_name(_need(rf, "name", fw), fw)
        if name in seen:
            raise DefinitionError(f"{fw}: duplicate field '{name}'")
        seen.add(name)
        ftype = _need(rf, "type", fw)
        if ftype not in PRIMITIVES and ftype != "char":
            if not allow_structs or ftype not in structs:
                raise DefinitionError(f"{fw}: unknown type '{ftype}'")
        count = rf.get("count")
        if ftype == "char" and count is None:
            raise DefinitionError(f"{fw}: char needs a count")
        if count is not None and (not isinstance(count, int) or count < 1 or count > 255):
            raise DefinitionError(f"{fw}: count must be 1..255")
        enum = rf.get("enum")
        if enum is not None:
            if enum not in enums:
                raise DefinitionError(f"{fw}: unknown enum '{enum}'")
            if ftype not in ("u8", "u16", "u32") or count is not None:
                raise DefinitionError(f"{fw}: an enum field must be a scalar u8/u16/u32")
            bits = 8 * PRIMITIVES[ftype][0]
            if any(v.value >= 2**bits for v in enums[enum].values):
                raise DefinitionError(f"{fw}: enum '{enum}' does not fit {ftype}")
        lo, hi = rf.get("min"), rf.get("max")
        if (lo is not None or hi is not None):
            if ftype not in PRIMITIVES or count is not None:
                raise DefinitionError(f"{fw}: min/max only on scalar numeric fields")
            if PRIMITIVES[ftype][4]:
                lo = None if lo is None else f32(lo)
                hi = None if hi is None else f32(hi)
            else:
                tlo, thi = INT_LIMITS[ftype]
                for v in (lo, hi):
                    if v is not None and (not isinstance(v, int) or not tlo <= v <= thi):
                        raise DefinitionError(f"{fw}: integer limit {v} does not fit {ftype}")
            if lo is not None and hi is not None and lo > hi:
                raise DefinitionError(f"{fw}: min > max")
        unit = _field_unit(rf.get("unit"), ftype in structs, fw)
        fields.append(Field(name=name, type=ftype, count=count or 1, is_array=count is not None,
                            unit=unit, description=rf.get("description", ""),
                            enum=enum, min=lo, max=hi))
    return tuple(fields)


def _field_unit(unit: object, is_struct: bool, where: str) -> str:
    """Every field and parameter states its unit (issue 13: one vocabulary with units; logs and MESSAGES.md print
    it): an SI unit, "1" for what has none (counts, ids, enums, flags), "text" for char strings,
    "param" for a value in the unit of the parameter it belongs to. A struct field's members carry
    theirs, so it carries none."""
    if is_struct:
        if unit is not None:
            raise DefinitionError(f"{where}: a struct field has no unit of its own (its members have)")
        return ""
    if not isinstance(unit, str) or not unit.strip():
        raise DefinitionError(f"{where}: unit missing: every field states one (\"1\" when it has none, "
                              "\"text\" for strings, \"param\" for a parameter's value)")
    return unit


def _layout_signature(fields: tuple[Field, ...], structs: dict[str, Struct]) -> list:
    """What the bytes mean, without the prose: names, types, counts, struct layouts expanded."""
    sig = []
    for f in fields:
        entry: list = [f.name, f.type, f.count if f.is_array else 0]
        if f.type in structs:
            entry.append(_layout_signature(structs[f.type].fields, structs))
        sig.append(entry)
    return sig


def _hash32(obj: object) -> int:
    canonical = json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()
    return int.from_bytes(hashlib.sha256(canonical).digest()[:4], "little")


def _load_timing(proto: dict) -> Timing:  # type: ignore[type-arg]
    """The [protocol] table's clock facts, checked."""
    timing_keys = ("control_period_ms", "heartbeat_period_ms", "heartbeat_max_ms", "hil_sample_timeout_ms")
    timing = Timing(*(_need(proto, k, "protocol") for k in timing_keys))
    if not all(isinstance(getattr(timing, k), int) and getattr(timing, k) > 0 for k in timing_keys):
        raise DefinitionError(f"protocol: {', '.join(timing_keys)} must be positive integers")
    periods = proto.get("control_periods_ms", [timing.control_period_ms])
    if not isinstance(periods, list) or not periods or \
            not all(isinstance(p, int) and not isinstance(p, bool) and p > 0 for p in periods) \
            or len(set(periods)) != len(periods) or timing.control_period_ms not in periods:
        raise DefinitionError("protocol.control_periods_ms must be a list of distinct positive integers "
                              "holding control_period_ms")
    # the default first: the generated code names it once, the others after it
    timing = dataclasses.replace(timing, control_periods_ms=(timing.control_period_ms,
                                 *(p for p in periods if p != timing.control_period_ms)))
    for period in timing.control_periods_ms:
        if 1000 % period or timing.heartbeat_period_ms % period or timing.heartbeat_period_ms > timing.heartbeat_max_ms:
            raise DefinitionError(f"protocol: each control period must divide 1 s, the heartbeat period be a "
                                  f"multiple of it and at most heartbeat_max_ms (control period {period} ms)")
    return timing


def load_definition(path: Path) -> Definition:
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    proto = _need(raw, "protocol", str(path))
    d = Definition(name=_check_name(_need(proto, "name", "protocol"), "protocol.name"),
                   version=_need(proto, "version", "protocol"),
                   max_payload=_need(proto, "max_payload", "protocol"), timing=_load_timing(proto))
    if not isinstance(d.version, int) or not 1 <= d.version <= 255:
        raise DefinitionError("protocol.version must be 1..255 (it is one header byte)")
    if not isinstance(d.max_payload, int) or not 1 <= d.max_payload <= 245:
        raise DefinitionError("protocol.max_payload must be 1..245 (the whole frame must fit one "
                              "COBS block of 253 bytes)")
    d.signature_trailer = proto.get("signature_trailer", 0)
    if not isinstance(d.signature_trailer, int) or not 0 <= d.signature_trailer < d.max_payload:
        raise DefinitionError("protocol.signature_trailer must be a byte count below max_payload")

    enums: dict[str, Enum] = {}
    for i, re_ in enumerate(raw.get("enum", [])):
        where = f"enum[{i}]"
        name = _check_name(_need(re_, "name", where), where)
        values = []
        for j, rv in enumerate(_need(re_, "values", where)):
            vw = f"{where}.values[{j}]"
            v = _need(rv, "value", vw)
            if not isinstance(v, int) or v < 0 or v > 0xFFFFFFFF:
                raise DefinitionError(f"{vw}: value must be an unsigned 32-bit integer")
            values.append(EnumValue(_check_name(_need(rv, "name", vw), vw), v,
                                    rv.get("description", "")))
        if len({v.name for v in values}) != len(values) or len({v.value for v in values}) != len(values):
            raise DefinitionError(f"{where}: duplicate names or values")
        if name in enums:
            raise DefinitionError(f"{where}: duplicate enum '{name}'")
        if any(v.value > 0x7FFFFFFF for v in values):
            raise DefinitionError(f"{where}: values above 2^31 - 1 are not valid C enum constants")
        enums[name] = Enum(name, re_.get("description", ""), bool(re_.get("bitmask", False)),
                           tuple(values))
    d.enums = list(enums.values())

    for i, rs in enumerate(raw.get("struct", [])):
        where = f"struct[{i}]"
        name = _check_name(_need(rs, "name", where), where)
        fields = _parse_fields(_need(rs, "fields", where), where, d.structs, enums, False)
        if any(f.is_array for f in fields):
            raise DefinitionError(f"{where}: struct fields must be scalars")
        size = sum(_field_size(f, d.structs) for f in fields)
        d.structs[name] = Struct(name, rs.get("description", ""), fields, size)

    ids: set[int] = set()
    names: set[str] = set()
    for i, rm in enumerate(raw.get("message", [])):
        where = f"message[{i}]"
        name = _check_name(_need(rm, "name", where), where)
        mid = _need(rm, "id", where)
        if not isinstance(mid, int) or not 0 <= mid <= MAX_MSG_ID:
            raise DefinitionError(f"{where}: id must be 0..255")
        if mid in ids or name in names:
            raise DefinitionError(f"{where}: duplicate id {mid} or name {name}")
        ids.add(mid)
        names.add(name)
        fields = _parse_fields(_need(rm, "fields", where), where, d.structs, enums, True)
        size = sum(_field_size(f, d.structs) for f in fields)
        if size > d.max_payload:
            raise DefinitionError(f"{where}: payload of {size} bytes exceeds {d.max_payload}")
        crc_extra = _hash32([name, mid, _layout_signature(fields, d.structs)])
        direction = _need(rm, "direction", where)
        if direction not in DIRECTIONS:
            raise DefinitionError(f"{where}: direction must be one of {DIRECTIONS} (one sender per "
                                  "message, so a receiver recognises its own frames echoed back)")
        port = rm.get("port", "host")
        ports = tuple(port) if isinstance(port, list) else (port,)
        if not ports or len(set(ports)) != len(ports) or any(p not in PORTS for p in ports):
            raise DefinitionError(f"{where}: port must be one of {PORTS} or a list of them")
        at_rest = rm.get("at_rest", False)
        if not isinstance(at_rest, bool) or (at_rest and direction != "host_to_fw"):
            raise DefinitionError(f"{where}: at_rest must be true or false, and only on host_to_fw messages")
        signed = rm.get("signed", False)
        if not isinstance(signed, bool):
            raise DefinitionError(f"{where}: signed must be true or false")
        if signed and direction != "host_to_fw":
            raise DefinitionError(f"{where}: only host_to_fw messages are signed (the firmware signs nothing)")
        if signed and not d.signature_trailer:
            raise DefinitionError(f"{where}: signed, but protocol.signature_trailer is not set")
        if signed and size + d.signature_trailer > d.max_payload:
            raise DefinitionError(f"{where}: signed, so its payload of {size} bytes must leave room for the "
                                  f"{d.signature_trailer}-byte trailer in the frame (at most "
                                  f"{d.max_payload - d.signature_trailer})")
        if signed and rm.get("frozen", False):
            raise DefinitionError(f"{where}: a frozen message is never signed (any peer must read it)")
        unsigned_if = _parse_unsigned_if(rm.get("unsigned_if"), signed, fields, d.structs, enums, where)
        d.messages.append(Message(name, mid, direction, ports,
                                  bool(rm.get("frozen", False)), rm.get("description", ""),
                                  fields, size, crc_extra, signed, unsigned_if, at_rest))
    d.messages.sort(key=lambda m: m.id)

    pids: set[int] = set()
    pnames: set[str] = set()
    for i, rp in enumerate(raw.get("param", [])):
        where = f"param[{i}]"
        pid = _need(rp, "id", where)
        name = _check_name(_need(rp, "name", where), where)
        if not isinstance(pid, int) or not 0 <= pid <= 254:
            raise DefinitionError(f"{where}: id must be 0..254 (255 means all)")
        if pid in pids or name in pnames:
            raise DefinitionError(f"{where}: duplicate id {pid} or name {name}")
        if len(name) > 16:
            raise DefinitionError(f"{where}: name longer than PARAM_VALUE.name (16)")
        pids.add(pid)
        pnames.add(name)
        ptype = _need(rp, "type", where)
        if ptype not in PARAM_TYPES:
            raise DefinitionError(f"{where}: type must be one of {PARAM_TYPES}")
        lo, hi = (f32(_need(rp, k, where)) for k in ("min", "max"))
        raw_default = _need(rp, "default", where)
        df: float | None = None  # None: the robot file's value (firmware/generated/robot_params.h)
        if raw_default != ROBOT_DEFAULT:
            if isinstance(raw_default, bool) or not isinstance(raw_default, (int, float)):
                raise DefinitionError(f"{where}: default must be a number or \"{ROBOT_DEFAULT}\"")
            df = f32(raw_default)
            if not lo <= df <= hi:
                raise DefinitionError(f"{where}: default {df} outside [{lo}, {hi}]")
        if ptype != "F32":
            if lo < 0 or any(v != int(v) for v in (lo, hi, df if df is not None else 0)) or hi > 2**24:
                raise DefinitionError(f"{where}: integer parameter limits must be integers in "
                                      "[0, 2^24] (exact in float32)")
        if ptype == "BOOL" and (lo, hi) != (0.0, 1.0):
            raise DefinitionError(f"{where}: BOOL range must be [0, 1]")
        flags = {}
        for key in ("settable_while_moving", "read_only"):
            flags[key] = rp.get(key, False)
            if not isinstance(flags[key], bool):
                raise DefinitionError(f"{where}: {key} must be true or false")
        d.params.append(Param(pid, name, ptype, _field_unit(rp.get("unit"), False, where), lo, hi, df,
                              rp.get("description", ""),
                              locked_while_moving=not flags["settable_while_moving"],
                              read_only=flags["read_only"]))

    d.definition_hash = _hash32(_semantic(d))
    _check_frozen(d)
    return d


def _parse_unsigned_if(raw: object, signed: bool, fields: tuple[Field, ...], structs: dict[str, Struct],
                       enums: dict[str, Enum], where: str) -> UnsignedIf | None:
    """`unsigned_if = { FIELD = "VALUE" }`: a signed message whose frames with that value of one u8
    enum field are acted on unsigned as well (ESTOP's ENGAGE: it can only stop the wheels)."""
    if raw is None:
        return None
    if not signed:
        raise DefinitionError(f"{where}: unsigned_if is an exception to signed = true; this message is unsigned")
    if not isinstance(raw, dict) or len(raw) != 1:
        raise DefinitionError(f"{where}: unsigned_if must be {{ FIELD = \"VALUE\" }} (one field)")
    ((name, value_name),) = raw.items()
    offset = 0
    for f in fields:
        if f.name == name:
            break
        offset += _field_size(f, structs)
    else:
        raise DefinitionError(f"{where}: unsigned_if names no field '{name}'")
    if f.type != "u8" or f.is_array or f.enum is None:
        raise DefinitionError(f"{where}: unsigned_if's field '{name}' must be a u8 with an enum")
    value = next((v.value for v in enums[f.enum].values if v.name == value_name), None)
    if value is None:
        raise DefinitionError(f"{where}: unsigned_if: '{value_name}' is not a value of {f.enum}")
    return UnsignedIf(name, offset, value, value_name)


def _semantic(d: Definition) -> dict:
    """Everything that changes meaning on the wire; descriptions and units are left out."""
    return {
        "protocol": [d.name, d.version, d.max_payload, d.timing.control_period_ms, d.timing.heartbeat_period_ms,
                     d.timing.heartbeat_max_ms, d.timing.hil_sample_timeout_ms, d.signature_trailer,
                     list(d.timing.control_periods_ms)],
        "enums": [[e.name, e.bitmask, [[v.name, v.value] for v in e.values]] for e in d.enums],
        "messages": [[m.name, m.id, m.crc_extra, [[f.name, f.enum, f.min, f.max] for f in m.fields],
                      m.direction, list(m.ports), m.signed, m.at_rest]
                     + ([[m.unsigned_if.field, m.unsigned_if.value]] if m.unsigned_if else []) for m in d.messages],
        "params": [[p.id, p.name, p.type, p.min, p.max, p.default, p.locked_while_moving, p.read_only]
                   for p in d.params],
    }


# The frozen messages must never change: a host must always be able to ask any firmware for its
# version. These are their ids and crc_extra values as first released (protocol version 1).
FROZEN_LAYOUTS = {"VERSION_REQUEST": (0x02, 0x8684EE1E), "VERSION": (0x03, 0x11CA75BF)}


def _check_frozen(d: Definition) -> None:
    by_name = {m.name: m for m in d.messages}
    for name, (mid, crc_extra) in FROZEN_LAYOUTS.items():
        m = by_name.get(name)
        if m is None or not m.frozen:
            raise DefinitionError(f"message {name} must exist and be marked frozen")
        if m.id != mid or (crc_extra is not None and m.crc_extra != crc_extra):
            raise DefinitionError(f"message {name} is frozen: its id and layout must not change")
    for m in d.messages:
        if m.frozen and m.name not in FROZEN_LAYOUTS:
            raise DefinitionError(f"message {m.name}: only {sorted(FROZEN_LAYOUTS)} are frozen")


# ----------------------------------------------------------------------------------------------
# Naming helpers


def snake(name: str) -> str:
    return name.lower()


def camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.lower().split("_"))


def c_struct_name(name: str) -> str:
    """RefSample -> wmr_ref_sample_t; HEARTBEAT -> wmr_heartbeat_t."""
    s = re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name).lower()
    return f"wmr_{s}_t"


def c_upper(name: str) -> str:
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name).upper()


def c_float(v: float) -> str:
    text = repr(float(v))
    if text in ("inf", "-inf", "nan"):
        raise DefinitionError("limits must be finite")
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "f"


def c_string(s: str) -> str:
    return json.dumps(s, ensure_ascii=True)


def c_comment(text: str, width: int = 99) -> list[str]:
    """A C block comment: '/* ' first line, ' * ' continuations, ' */' last."""
    lines = wrap_comment(text, " * ", width)
    if not lines:
        return []
    return ["/*" + lines[0][2:]] + lines[1:] + [" */"]


def wrap_comment(text: str, prefix: str, width: int = 99) -> list[str]:
    words, lines, cur = text.split(), [], ""
    for w in words:
        if cur and len(prefix) + len(cur) + 1 + len(w) > width:
            lines.append(prefix + cur)
            cur = w
        else:
            cur = f"{cur} {w}" if cur else w
    if cur:
        lines.append(prefix + cur)
    return lines


HEADER_NOTE = "GENERATED by tools/protogen.py from protocol/wmr.toml. Do not edit."


# ----------------------------------------------------------------------------------------------
# What the templates (protocol/templates/*.j2) are given: the definition, plus the few derived
# tables a template cannot compute without becoming a program (leaf offsets, range conditions).


def _c_field_decl(f: Field) -> str:
    if f.type == "char":
        return f"char {f.name}[{f.count}];"
    ctype = PRIMITIVES[f.type][1] if f.type in PRIMITIVES else c_struct_name(f.type)
    return f"{ctype} {f.name}[{f.count}];" if f.is_array else f"{ctype} {f.name};"


def _c_leaves(fields: tuple[Field, ...], structs: dict[str, Struct], offset: int,
              cexpr: str) -> list[tuple[str, str, int, str, int]]:
    """Flatten fields to (type, C lvalue, wire offset, display name, char length)."""
    out = []
    for f in fields:
        size = 0
        if f.type == "char":
            out.append(("char", f"{cexpr}{f.name}", offset, f.name, f.count))
            offset += f.count
            continue
        for i in range(f.count):
            idx = f"[{i}]" if f.is_array else ""
            if f.type in PRIMITIVES:
                out.append((f.type, f"{cexpr}{f.name}{idx}", offset, f"{f.name}{idx}", 0))
                size = PRIMITIVES[f.type][0]
            else:
                sub = _c_leaves(structs[f.type].fields, structs, offset, f"{cexpr}{f.name}{idx}.")
                out.extend((t, lv, off, f"{f.name}{idx}.{dn}", n) for t, lv, off, dn, n in sub)
                size = structs[f.type].size
            offset += size
    return out


def _array_fields(d: Definition) -> list[tuple[Message, Field]]:
    return [(m, f) for m in d.messages for f in m.fields if f.is_array and f.type != "char"]


def _c_ranges(d: Definition) -> list[tuple[str, str]]:
    """(MSG_FIELD_MIN / _MAX, C value) of every range the receiver checks."""
    out = []
    for m in d.messages:
        for f in m.fields:
            for side, v in (("MIN", f.min), ("MAX", f.max)):
                if v is not None:
                    val = c_float(v) if PRIMITIVES[f.type][4] else f"{int(v)}"
                    out.append((f"{m.name}_{f.name.upper()}_{side}", val))
    return out


def _c_checks(m: Message, d: Definition) -> list[tuple[str, int, str]]:
    """(C condition that fails the message, field index, error code) in the order they are checked."""
    out = []
    for i, f in enumerate(m.fields):
        if f.enum is not None:
            e = next(x for x in d.enums if x.name == f.enum)
            if e.bitmask:
                cond = f"(msg->{f.name} & ~(uint32_t)WMR_{c_upper(e.name)}_ALL) != 0u"
            else:
                vals = sorted(v.value for v in e.values)
                if vals == list(range(vals[0], vals[-1] + 1)):
                    cond = (f"msg->{f.name} > {vals[-1]}u" if vals[0] == 0 else
                            f"msg->{f.name} < {vals[0]}u || msg->{f.name} > {vals[-1]}u")
                else:
                    cond = " && ".join(f"msg->{f.name} != {v}u" for v in vals)
            out.append((cond, i, "BAD_MESSAGE"))
        if f.min is None and f.max is None:
            continue
        if PRIMITIVES[f.type][4]:
            parts = []
            if f.min is not None:
                parts.append(f"msg->{f.name} >= {c_float(f.min)}")
            if f.max is not None:
                parts.append(f"msg->{f.name} <= {c_float(f.max)}")
            cond = "!(" + " && ".join(parts) + ")"  # NaN fails
        else:
            tlo, thi = INT_LIMITS[f.type]
            parts = []
            suffix = "" if PRIMITIVES[f.type][3] else "u"
            if f.min is not None and f.min > tlo:
                parts.append(f"msg->{f.name} < {int(f.min)}{suffix}")
            if f.max is not None and f.max < thi:
                parts.append(f"msg->{f.name} > {int(f.max)}{suffix}")
            if not parts:
                continue
            cond = " || ".join(parts)
        out.append((cond, i, "BAD_RANGE"))
    return out


@dataclass(frozen=True)
class DispatchOp:
    name: str            # encode, validate or pack
    signature: str
    call: str            # with {s} for the message's snake name
    null_ret: str
    ret_err: str
    messages: list[Message]


def _c_dispatch(d: Definition) -> list[dict]:
    """The tagged-message switches: every message (wmr_msg_*), and the firmware's side (wmr_fw_*:
    packs what it sends, decodes and validates what it receives)."""
    sent_by_fw = [m for m in d.messages if m.direction == "fw_to_host"]
    received_by_fw = [m for m in d.messages if m.direction == "host_to_fw"]
    ops = (("encode", "int wmr_{p}_encode(const wmr_msg_t *msg, uint8_t *payload, size_t cap)",
            "wmr_encode_{s}(&msg->u.{s}, payload, cap)", "WMR_E_UNKNOWN"),
           ("validate", "wmr_error_code_t wmr_{p}_validate(const wmr_msg_t *msg, uint8_t *bad_field)",
            "wmr_validate_{s}(&msg->u.{s}, bad_field)", "WMR_ERROR_CODE_BAD_MESSAGE"),
           ("pack", "int wmr_{p}_pack(const wmr_msg_t *msg, uint8_t seq, uint8_t *out, size_t cap)",
            "wmr_pack_{s}(&msg->u.{s}, seq, out, cap)", "WMR_E_UNKNOWN"))
    sides = []
    for prefix, every in (("msg", True), ("fw", False)):
        side_ops = []
        for name, sig, call, ret_err in ops:
            if not every and name == "encode":
                continue  # the firmware packs whole frames
            messages = d.messages if every else (received_by_fw if name == "validate" else sent_by_fw)
            side_ops.append(DispatchOp(name, sig.replace("{p}", prefix), call,
                                       "WMR_ERROR_CODE_BAD_MESSAGE" if name == "validate" else "WMR_E_ARG",
                                       ret_err, messages))
        sides.append({"prefix": prefix, "ops": side_ops,
                      "decoded": d.messages if every else received_by_fw})
    return sides


def _param_ctype(p: Param) -> str:
    return {"F32": "float", "U32": "uint32_t", "BOOL": "uint8_t", "ENUM": "uint8_t"}[p.type]


C_KIND = {"u8": 0, "i8": 1, "u16": 2, "i16": 3, "u32": 4, "i32": 5, "u64": 6, "i64": 7, "f32": 8,
          "char": 9}


def _c_offset_expr(t: str, f: Field, idx: int | None, sub: Field | None) -> str:
    expr = f"offsetof({t}, {f.name})"
    if idx is not None:
        elem = ("sizeof(" + (PRIMITIVES[f.type][1] if f.type in PRIMITIVES
                             else c_struct_name(f.type)) + ")")
        expr += f" + {idx}u * {elem}"
    if sub is not None:
        expr += f" + offsetof({c_struct_name(f.type)}, {sub.name})"
    return expr


def _c_reflect_rows(m: Message, d: Definition) -> list[tuple[str, str, str, int]]:
    """(leaf name, kind, C offset expression, char length) of every leaf of the message struct."""
    t = c_struct_name(m.name)
    rows = []
    for f in m.fields:
        if f.type == "char":
            rows.append((f.name, "char", _c_offset_expr(t, f, None, None), f.count))
            continue
        for i in range(f.count):
            idx = i if f.is_array else None
            iname = f"{f.name}[{i}]" if f.is_array else f.name
            if f.type in PRIMITIVES:
                rows.append((iname, f.type, _c_offset_expr(t, f, idx, None), 0))
            else:
                for sf in d.structs[f.type].fields:
                    rows.append((f"{iname}.{sf.name}", sf.type, _c_offset_expr(t, f, idx, sf), 0))
    return rows


def _py_leaf_codes(fields: tuple[Field, ...], d: Definition) -> str:
    codes = ""
    for f in fields:
        if f.type == "char":
            codes += f"{f.count}s"
        elif f.type in PRIMITIVES:
            codes += PRIMITIVES[f.type][2] * f.count
        else:
            codes += _py_leaf_codes(d.structs[f.type].fields, d) * f.count
    return codes


def _py_f32_leaves(fields: tuple[Field, ...], d: Definition) -> tuple[tuple[int, int], ...]:
    """(leaf index in the flat tuple, byte offset) of every f32 leaf, in _py_leaf_codes' order."""
    out: list[tuple[int, int]] = []
    codes = _py_leaf_codes(fields, d)
    index = offset = 0
    for code in re.findall(r"\d+s|[A-Za-z]", codes):
        if code == "f":
            out.append((index, offset))
        offset += int(code[:-1]) if code.endswith("s") else struct.calcsize("<" + code)
        index += 1
    return tuple(out)


def _py_annotation(f: Field) -> str:
    if f.type == "char":
        return "str"
    base = "float" if f.type in PRIMITIVES and PRIMITIVES[f.type][4] else (
        "int" if f.type in PRIMITIVES else f.type)
    return f"tuple[{base}, ...]" if f.is_array else base


def _py_zero(f: Field) -> str:
    if f.type == "char":
        return '""'
    if f.type in PRIMITIVES:
        return "0.0" if PRIMITIVES[f.type][4] else "0"
    return f"{f.type}()"


def _py_default(f: Field) -> str:
    if f.type == "char":
        return '""'
    return f"field(default_factory=lambda: ({_py_zero(f)},) * {f.count})" if f.is_array else _py_zero(f)


@dataclass(frozen=True)
class PyPart:
    """How one field maps to the flat tuple struct packs: its kind and its static position k."""
    name: str
    kind: str            # char, scalar, array, struct, struct_array
    count: int
    k: int
    zero: str = ""
    sub: str = ""
    nsub: int = 0


def _py_class(name: str, doc: str, fields: tuple[Field, ...], d: Definition, msg: Message | None) -> dict:
    parts: list[PyPart] = []
    k = 0
    for f in fields:
        if f.type == "char":
            parts.append(PyPart(f.name, "char", f.count, k))
            k += 1
        elif f.type in PRIMITIVES:
            parts.append(PyPart(f.name, "array" if f.is_array else "scalar", f.count, k, _py_zero(f)))
            k += f.count if f.is_array else 1
        else:
            nsub = len(_py_leaf_codes(d.structs[f.type].fields, d))
            parts.append(PyPart(f.name, "struct_array" if f.is_array else "struct", f.count, k, sub=f.type,
                                nsub=nsub))
            k += nsub * f.count
    return {"name": name, "cls": camel(name) if msg is not None else name, "msg": msg, "fields": fields,
            "doc_lines": [doc] if len(doc) + 10 <= 99 else [ln[4:] for ln in wrap_comment(doc, "    ", 99)],
            "codes": _py_leaf_codes(fields, d), "f32_at": _py_f32_leaves(fields, d), "parts": parts}


def _md_rows(fields: tuple[Field, ...], d: Definition, offset: int, prefix: str) -> tuple[list[str], int]:
    rows = []
    for f in fields:
        size = _field_size(f, d.structs)
        if f.type == "char":
            tname = f"char[{f.count}]"
        elif f.is_array:
            tname = f"{f.type}[{f.count}]"
        else:
            tname = f.type
        rng = ""
        if f.min is not None or f.max is not None:
            rng = f"[{'' if f.min is None else f'{f.min:g}'}, {'' if f.max is None else f'{f.max:g}'}]"
        if f.enum:
            rng = (rng + " " if rng else "") + f"enum {f.enum}"
        rows.append(f"| {offset} | {size} | {prefix}{f.name} | {tname} | {f.unit} | {rng} | {f.description} |")
        if f.type in d.structs:
            st = d.structs[f.type]
            sub, _ = _md_rows(st.fields, d, 0, "")
            rows.append(f"| | | | | | | element i at {offset} + {st.size} i: |")
            rows += ["| +" + r[2:] for r in sub]
        offset += size
    return rows, offset


def _enum_all(e: Enum) -> int:
    allbits = 0
    for v in e.values:
        allbits |= v.value
    return allbits


def _c_copy_leaves(fields: tuple[Field, ...], structs: dict[str, Struct]) -> list[tuple[str, str, int, str, int]]:
    """_c_leaves for the encoder and decoder: a top-level u8 array is one byte copy (like char[N]),
    not N statements (a 32-byte KEY_SET key: 278 -> about 40 bytes of firmware flash)."""
    out = []
    offset = 0
    for f in fields:
        if f.type == "u8" and f.is_array:
            out.append(("char", f"msg->{f.name}", offset, f.name, f.count))
            offset += f.count
            continue
        out.extend(_c_leaves((f,), structs, offset, "msg->"))
        offset += _field_size(f, structs)
    return out


def _environment(d: Definition) -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True, autoescape=False,
                             undefined=jinja2.StrictUndefined)
    env.filters.update({
        "c_float": c_float, "c_string": c_string, "c_upper": c_upper, "c_struct_name": c_struct_name,
        "c_comment": lambda text: "\n".join(c_comment(text)), "c_field_decl": _c_field_decl,
        "c_leaves": lambda m: _c_leaves(m.fields, d.structs, 0, "msg->"),
        "c_copy_leaves": lambda m: _c_copy_leaves(m.fields, d.structs),
        "c_checks": lambda m: _c_checks(m, d), "enum_all": _enum_all, "param_ctype": _param_ctype,
        "snake": snake, "camel": camel, "py_repr": repr, "py_annotation": _py_annotation,
        "py_default": _py_default, "md_rows": lambda m: _md_rows(m.fields, d, 0, "")[0],
    })
    return env


def _context(d: Definition) -> dict:
    return {
        "note": HEADER_NOTE, "d": d, "t": d.timing, "array_fields": _array_fields(d), "ranges": _c_ranges(d),
        "dispatch": _c_dispatch(d), "kinds": C_KIND, "reflect": [(m, _c_reflect_rows(m, d)) for m in d.messages],
        "classes": [_py_class(s.name, s.description, s.fields, d, None) for s in d.structs.values()]
                   + [_py_class(m.name, f"{m.name} (0x{m.id:02X}): {m.description}", m.fields, d, m)
                      for m in d.messages],
    }


# generated file -> its template in protocol/templates
OUTPUTS = {
    "firmware/proto/wmr_defs.h": "wmr_defs.h.j2",
    "firmware/proto/wmr_messages.h": "wmr_messages.h.j2",
    "firmware/proto/wmr_messages.c": "wmr_messages.c.j2",
    "firmware/proto/wmr_params.h": "wmr_params.h.j2",
    "firmware/proto/wmr_params.c": "wmr_params.c.j2",
    "firmware/proto/wmr_reflect.h": "wmr_reflect.h.j2",
    "firmware/proto/wmr_reflect.c": "wmr_reflect.c.j2",
    "host/wmrfil/protocol/messages.py": "messages.py.j2",
    "host/wmrfil/protocol/params.py": "params.py.j2",
    "protocol/MESSAGES.md": "MESSAGES.md.j2",
}


# ----------------------------------------------------------------------------------------------


def generate(d: Definition) -> dict[str, str]:
    env, context = _environment(d), _context(d)
    return {rel: env.get_template(name).render(context) for rel, name in OUTPUTS.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--definition", type=Path, default=DEFAULT_DEFINITION)
    ap.add_argument("--out", type=Path, default=ROOT, help="output root (default: the repository)")
    ap.add_argument("--check", action="store_true", help="only compare; exit 1 when stale")
    args = ap.parse_args(argv)
    try:
        d = load_definition(args.definition)
    except (DefinitionError, tomllib.TOMLDecodeError, OSError) as exc:
        print(f"protogen: {args.definition}: {exc}", file=sys.stderr)
        return 2
    files = generate(d)
    stale = []
    for rel, text in files.items():
        path = args.out / rel
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(rel)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    if stale:
        print("protogen: stale generated files (run python3 tools/protogen.py): " + ", ".join(stale),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
