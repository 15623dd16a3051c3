#!/usr/bin/env python3
"""Generate the wmr wire-protocol codecs from protocol/wmr.toml (standard library only).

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
import hashlib
import json
import keyword
import re
import struct
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from string import Template

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_DEFINITION = ROOT / "protocol" / "wmr.toml"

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
    port: str            # "host" (the link to the host) or "hil" (the emulator's HIL port)
    frozen: bool
    description: str
    fields: tuple[Field, ...]
    size: int
    crc_extra: int
    signed: bool = False  # with a link key set, the firmware acts on it only when signed


@dataclass(frozen=True)
class Param:
    id: int
    name: str
    type: str
    unit: str
    min: float
    max: float
    default: float
    description: str
    locked_while_moving: bool  # PARAM_SET refused (BAD_STATE) in TELEOP and TRACK
    read_only: bool            # PARAM_SET always refused (BAD_STATE)


@dataclass(frozen=True)
class Timing:
    """The protocol's clock facts (docs/timing.md)."""
    control_period_ms: int      # Ts: the firmware's control step; one TELEMETRY per step
    heartbeat_period_ms: int    # the firmware's HEARTBEAT
    heartbeat_max_ms: int       # each side's heartbeat comes at least this often

    @property
    def control_rate_hz(self) -> int:
        return 1000 // self.control_period_ms

    @property
    def heartbeat_every_control_steps(self) -> int:
        return self.heartbeat_period_ms // self.control_period_ms


@dataclass
class Definition:
    name: str
    version: int
    max_payload: int
    timing: Timing = Timing(100, 200, 250)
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
        fields.append(Field(name=name, type=ftype, count=count or 1, is_array=count is not None,
                            unit=rf.get("unit", ""), description=rf.get("description", ""),
                            enum=enum, min=lo, max=hi))
    return tuple(fields)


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


def load_definition(path: Path) -> Definition:
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    proto = _need(raw, "protocol", str(path))
    d = Definition(name=_check_name(_need(proto, "name", "protocol"), "protocol.name"),
                   version=_need(proto, "version", "protocol"),
                   max_payload=_need(proto, "max_payload", "protocol"))
    if not isinstance(d.version, int) or not 1 <= d.version <= 255:
        raise DefinitionError("protocol.version must be 1..255 (it is one header byte)")
    if not isinstance(d.max_payload, int) or not 1 <= d.max_payload <= 245:
        raise DefinitionError("protocol.max_payload must be 1..245 (the whole frame must fit one "
                              "COBS block of 253 bytes)")
    timing = Timing(*(_need(proto, k, "protocol") for k in ("control_period_ms", "heartbeat_period_ms",
                                                             "heartbeat_max_ms")))
    if not all(isinstance(v, int) and v > 0 for v in (timing.control_period_ms, timing.heartbeat_period_ms,
                                                      timing.heartbeat_max_ms)):
        raise DefinitionError("protocol: control_period_ms, heartbeat_period_ms, heartbeat_max_ms must be "
                              "positive integers")
    if 1000 % timing.control_period_ms or timing.heartbeat_period_ms % timing.control_period_ms \
            or timing.heartbeat_period_ms > timing.heartbeat_max_ms:
        raise DefinitionError("protocol: the control period must divide 1 s, the heartbeat period be a "
                              "multiple of it and at most heartbeat_max_ms")
    d.timing = timing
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
        if port not in PORTS:
            raise DefinitionError(f"{where}: port must be one of {PORTS}")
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
        d.messages.append(Message(name, mid, direction, port,
                                  bool(rm.get("frozen", False)), rm.get("description", ""),
                                  fields, size, crc_extra, signed))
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
        lo, hi, df = (f32(_need(rp, k, where)) for k in ("min", "max", "default"))
        if not lo <= df <= hi:
            raise DefinitionError(f"{where}: default {df} outside [{lo}, {hi}]")
        if ptype != "F32":
            if lo < 0 or any(v != int(v) for v in (lo, hi, df)) or hi > 2**24:
                raise DefinitionError(f"{where}: integer parameter limits must be integers in "
                                      "[0, 2^24] (exact in float32)")
        if ptype == "BOOL" and (lo, hi) != (0.0, 1.0):
            raise DefinitionError(f"{where}: BOOL range must be [0, 1]")
        flags = {}
        for key in ("settable_while_moving", "read_only"):
            flags[key] = rp.get(key, False)
            if not isinstance(flags[key], bool):
                raise DefinitionError(f"{where}: {key} must be true or false")
        d.params.append(Param(pid, name, ptype, rp.get("unit", ""), lo, hi, df,
                              rp.get("description", ""),
                              locked_while_moving=not flags["settable_while_moving"],
                              read_only=flags["read_only"]))

    d.definition_hash = _hash32(_semantic(d))
    _check_frozen(d)
    return d


def _semantic(d: Definition) -> dict:
    """Everything that changes meaning on the wire; descriptions and units are left out."""
    return {
        "protocol": [d.name, d.version, d.max_payload, d.timing.control_period_ms, d.timing.heartbeat_period_ms,
                     d.timing.heartbeat_max_ms, d.signature_trailer],
        "enums": [[e.name, e.bitmask, [[v.name, v.value] for v in e.values]] for e in d.enums],
        "messages": [[m.name, m.id, m.crc_extra, [[f.name, f.enum, f.min, f.max] for f in m.fields],
                      m.direction, m.port, m.signed] for m in d.messages],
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
# C: messages


def _c_field_decl(f: Field, structs: dict[str, Struct]) -> str:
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
        sub = _c_leaves((f,), structs, offset, "msg->")
        out.extend(sub)
        offset += _field_size(f, structs)
    return out


C_DEFS_H = Template("""/* $note */
/* The protocol definition's constants. A leaf: it includes nothing, so the fixed runtime below the
 * generated codec (wmr_frame, wmr_cobs, wmr_crc32c) may use it without depending on the codec. */
#ifndef WMR_DEFS_H
#define WMR_DEFS_H

#define WMR_PROTOCOL_VERSION ${version}u
#define WMR_DEFINITION_HASH 0x${hash}u
#define WMR_MAX_PAYLOAD ${max_payload}u
/* Bytes of the signature trailer a signed frame carries between payload and CRC (docs/security.md) */
#define WMR_SIGNATURE_TRAILER_SIZE ${signature_trailer}u

/* Clock (docs/timing.md): the control step, one TELEMETRY per step; the firmware's HEARTBEAT;
 * each side sends its heartbeat at least every WMR_HEARTBEAT_MAX_MS. */
#define WMR_CONTROL_PERIOD_MS ${control_period_ms}u
#define WMR_CONTROL_RATE_HZ ${control_rate_hz}u
#define WMR_CONTROL_PERIOD_S ${control_period_s}
#define WMR_HEARTBEAT_PERIOD_MS ${heartbeat_period_ms}u
#define WMR_HEARTBEAT_EVERY_CONTROL_STEPS ${heartbeat_every}u
#define WMR_HEARTBEAT_MAX_MS ${heartbeat_max_ms}u

/* Array lengths (a batch of REF_POSES carries at most WMR_REF_POSES_SAMPLES_LEN samples) */
$array_lengths

#endif /* WMR_DEFS_H */
""")


def _array_fields(d: Definition) -> list[tuple[Message, Field]]:
    return [(m, f) for m in d.messages for f in m.fields if f.is_array and f.type != "char"]


def gen_c_defs_h(d: Definition) -> str:
    t = d.timing
    return C_DEFS_H.substitute(
        note=HEADER_NOTE, version=d.version, hash=f"{d.definition_hash:08X}", max_payload=d.max_payload,
        signature_trailer=d.signature_trailer,
        control_period_ms=t.control_period_ms, control_rate_hz=t.control_rate_hz,
        control_period_s=c_float(t.control_period_ms / 1000), heartbeat_period_ms=t.heartbeat_period_ms,
        heartbeat_every=t.heartbeat_every_control_steps, heartbeat_max_ms=t.heartbeat_max_ms,
        array_lengths="\n".join(f"#define WMR_{m.name}_{f.name.upper()}_LEN {f.count}u" for m, f in _array_fields(d)))


def gen_c_messages_h(d: Definition) -> str:
    L = [f"/* {HEADER_NOTE} */", "#ifndef WMR_MESSAGES_H", "#define WMR_MESSAGES_H", "",
         "#include <stddef.h>", "#include <stdint.h>", "", '#include "wmr_defs.h"',
         '#include "wmr_frame.h" /* the fixed runtime below: framing, COBS, CRC, WMR_E_* */', "",
         "#ifdef __cplusplus", 'extern "C" {', "#endif", ""]
    L += [f"#define WMR_MSG_COUNT {len(d.messages)}u", ""]
    for e in d.enums:
        L += c_comment(e.description)
        L.append("typedef enum {")
        for v in e.values:
            L.append(f"    WMR_{c_upper(e.name)}_{v.name} = {v.value}u, /* {v.description} */"
                     if e.bitmask else
                     f"    WMR_{c_upper(e.name)}_{v.name} = {v.value}, /* {v.description} */")
        L.append(f"}} {c_struct_name(e.name)};")
        if e.bitmask:
            allbits = 0
            for v in e.values:
                allbits |= v.value
            L.append(f"#define WMR_{c_upper(e.name)}_ALL 0x{allbits:08X}u")
        L.append("")
    L.append("/* Message ids */")
    for m in d.messages:
        L.append(f"#define WMR_MSG_{m.name} 0x{m.id:02X}u")
    L.append("")
    L.append("/* Payload sizes (untrimmed) */")
    for m in d.messages:
        L.append(f"#define WMR_SIZE_{m.name} {m.size}u")
    L.append("")
    L.append("/* Field ranges the receiver checks (validate), for code that needs the same bounds */")
    for m in d.messages:
        for f in m.fields:
            if f.min is None and f.max is None:
                continue
            for side, v in (("MIN", f.min), ("MAX", f.max)):
                if v is not None:
                    val = c_float(v) if PRIMITIVES[f.type][4] else f"{int(v)}"
                    L.append(f"#define WMR_RANGE_{m.name}_{f.name.upper()}_{side} ({val})")
    L.append("")
    for s in d.structs.values():
        L += c_comment(s.description)
        L.append("typedef struct {")
        for f in s.fields:
            L.append(f"    {_c_field_decl(f, d.structs)} /* {f.unit + ': ' if f.unit else ''}{f.description} */")
        L.append(f"}} {c_struct_name(s.name)};")
        L.append("")
    for m in d.messages:
        L += c_comment(f"{m.name} (0x{m.id:02X}, {m.size} bytes): {m.description}")
        L.append("typedef struct {")
        if not m.fields:
            L.append("    uint8_t unused_; /* no fields: C99 needs a member */")
        for f in m.fields:
            note = f.unit + ": " if f.unit else ""
            L.append(f"    {_c_field_decl(f, d.structs)} /* {note}{f.description} */")
        L.append(f"}} {c_struct_name(m.name)};")
        L.append("")
    L.append("/* Any message, tagged by its id. */")
    L.append("typedef struct {\n    uint8_t msg_id;\n    union {")
    for m in d.messages:
        L.append(f"        {c_struct_name(m.name)} {snake(m.name)};")
    L.append("    } u;\n} wmr_msg_t;\n")
    L += ["/* Who sends a message: a receiver ignores frames of its own direction (echoes). */",
          "typedef enum {", "    WMR_DIRECTION_HOST_TO_FW = 0,", "    WMR_DIRECTION_FW_TO_HOST = 1",
          "} wmr_direction_t;", "",
          "/* Which firmware port a message travels on. */",
          "typedef enum {", "    WMR_PORT_HOST = 0, /* the link to the host (UART, Bluetooth SPP, pty) */",
          "    WMR_PORT_HIL = 1   /* the emulator's lockstep HIL port */", "} wmr_port_t;", "",
          "/* Static description of a message. */", "typedef struct {", "    uint8_t id;",
          "    uint8_t size;         /* payload bytes before trimming */",
          "    uint8_t frozen;       /* delivered whatever the frame's protocol version */",
          "    uint8_t direction;    /* wmr_direction_t */",
          "    uint8_t port;         /* wmr_port_t */",
          "    uint8_t must_sign;    /* with a link key set, acted on only when signed */",
          "    uint32_t crc_extra;   /* CRC seed: hash of the message layout */",
          "    const char *name;", "} wmr_msg_info_t;", "",
          "/* The message's description, or NULL for an unknown id. */",
          "const wmr_msg_info_t *wmr_msg_info(uint8_t msg_id);", "",
          "/* This protocol as the framing runtime needs it (wmr_decoder_init). */",
          "extern const wmr_frame_protocol_t wmr_protocol;", "",
          "/* A wire frame (0x00, COBS, 0x00) for a payload of msg_id with this protocol's version and",
          " * the message's CRC seed; returns the number of bytes or WMR_E_UNKNOWN (msg_id),",
          " * WMR_E_LENGTH (len larger than the message), WMR_E_BUFFER, WMR_E_ARG. */",
          "int wmr_frame_encode(uint8_t msg_id, uint8_t seq, const uint8_t *payload, size_t len,",
          "                     uint8_t *out, size_t cap);", ""]
    L += ["/*",
          " * Per message:",
          " *   wmr_encode_<msg>(msg, payload, cap) writes the payload, trailing zero bytes trimmed;",
          " *     returns its length (0..size) or WMR_E_*. cap must be >= the message size.",
          " *   wmr_decode_<msg>(payload, len, msg) reads a payload of len <= size bytes (missing",
          " *     trailing bytes are zero); returns 0 or WMR_E_*.",
          " *   wmr_validate_<msg>(msg, bad_field) checks enum values and ranges; returns",
          " *     WMR_ERROR_CODE_OK, _BAD_RANGE or _BAD_MESSAGE, and the index of the first bad field",
          " *     in *bad_field (if not NULL).",
          " *   wmr_pack_<msg>(msg, seq, out, cap) writes a whole wire frame (0x00, COBS, 0x00);",
          " *     returns its length or WMR_E_*. cap >= WMR_FRAME_WIRE_MAX always suffices.",
          " */"]
    for m in d.messages:
        t, s = c_struct_name(m.name), snake(m.name)
        L.append(f"int wmr_encode_{s}(const {t} *msg, uint8_t *payload, size_t cap);")
        L.append(f"int wmr_decode_{s}(const uint8_t *payload, size_t len, {t} *msg);")
        L.append(f"wmr_error_code_t wmr_validate_{s}(const {t} *msg, uint8_t *bad_field);")
        L.append(f"int wmr_pack_{s}(const {t} *msg, uint8_t seq, uint8_t *out, size_t cap);")
    L += ["", "/* The same on a tagged message (msg->msg_id selects). */",
          "int wmr_msg_encode(const wmr_msg_t *msg, uint8_t *payload, size_t cap);",
          "int wmr_msg_decode(uint8_t msg_id, const uint8_t *payload, size_t len, wmr_msg_t *msg);",
          "wmr_error_code_t wmr_msg_validate(const wmr_msg_t *msg, uint8_t *bad_field);",
          "int wmr_msg_pack(const wmr_msg_t *msg, uint8_t seq, uint8_t *out, size_t cap);", "",
          "/* The firmware's side: packs only what the firmware sends (direction fw_to_host), decodes",
          " * and validates only what it receives (host_to_fw); anything else is WMR_E_UNKNOWN /",
          " * BAD_MESSAGE. A firmware that calls these links no encoder it never uses. */",
          "int wmr_fw_pack(const wmr_msg_t *msg, uint8_t seq, uint8_t *out, size_t cap);",
          "int wmr_fw_decode(uint8_t msg_id, const uint8_t *payload, size_t len, wmr_msg_t *msg);",
          "wmr_error_code_t wmr_fw_validate(const wmr_msg_t *msg, uint8_t *bad_field);", "",
          "#ifdef __cplusplus", "}", "#endif", "#endif /* WMR_MESSAGES_H */", ""]
    return "\n".join(L)


def _c_validate_lines(m: Message, d: Definition) -> list[str]:
    L = []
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
            L += [f"    if ({cond}) {{", f"        return wmr_fail_(bad_field, {i}u, WMR_ERROR_CODE_BAD_MESSAGE);",
                  "    }"]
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
        L += [f"    if ({cond}) {{", f"        return wmr_fail_(bad_field, {i}u, WMR_ERROR_CODE_BAD_RANGE);",
              "    }"]
    return L


C_PROTOCOL_GLUE = """/* What the framing runtime needs of a message (it knows no generated code). */
static int wmr_frame_layout_(uint8_t msg_id, wmr_frame_layout_t *out)
{
    const wmr_msg_info_t *info = wmr_msg_info(msg_id);
    if (info == NULL) {
        return 0;
    }
    out->size = info->size;
    out->frozen = info->frozen;
    out->crc_extra = info->crc_extra;
    return 1;
}

const wmr_frame_protocol_t wmr_protocol = {WMR_PROTOCOL_VERSION, wmr_frame_layout_};

int wmr_frame_encode(uint8_t msg_id, uint8_t seq, const uint8_t *payload, size_t len,
                     uint8_t *out, size_t cap)
{
    wmr_frame_layout_t layout;
    if (!wmr_frame_layout_(msg_id, &layout)) {
        return WMR_E_UNKNOWN;
    }
    if (len > layout.size) {
        return WMR_E_LENGTH;
    }
    return wmr_frame_encode_raw(WMR_PROTOCOL_VERSION, msg_id, seq, payload, len, layout.crc_extra,
                                out, cap);
}
"""


def gen_c_messages_c(d: Definition) -> str:
    L = [f"/* {HEADER_NOTE} */", '#include "wmr_messages.h"', "", "#include <string.h>", "",
         '#include "wmr_bytes.h"', ""]
    L += ["static const wmr_msg_info_t wmr_msg_table_[WMR_MSG_COUNT] = {"]
    for m in d.messages:
        direction = "WMR_DIRECTION_" + m.direction.upper()
        port = "WMR_PORT_" + m.port.upper()
        L.append(f"    {{0x{m.id:02X}u, {m.size}u, {int(m.frozen)}u, (uint8_t){direction}, (uint8_t){port}, "
                 f"{int(m.signed)}u, 0x{m.crc_extra:08X}u, \"{m.name}\"}},")
    L += ["};", "", "const wmr_msg_info_t *wmr_msg_info(uint8_t msg_id)", "{",
          "    size_t i;", "    for (i = 0; i < WMR_MSG_COUNT; ++i) {",
          "        if (wmr_msg_table_[i].id == msg_id) {", "            return &wmr_msg_table_[i];",
          "        }", "    }", "    return NULL;", "}", "",
          C_PROTOCOL_GLUE,
          "static wmr_error_code_t wmr_fail_(uint8_t *bad_field, uint8_t index, wmr_error_code_t code)",
          "{", "    if (bad_field != NULL) {", "        *bad_field = index;", "    }", "    return code;",
          "}", "",
          "/* Length of the payload once its trailing zero bytes are dropped. */",
          "static int wmr_trimmed_(const uint8_t *payload, size_t size)", "{",
          "    while (size > 0u && payload[size - 1u] == 0u) {", "        --size;", "    }",
          "    return (int)size;", "}", ""]
    for m in d.messages:
        t, s = c_struct_name(m.name), snake(m.name)
        leaves = _c_copy_leaves(m.fields, d.structs)
        # encode
        L += [f"int wmr_encode_{s}(const {t} *msg, uint8_t *payload, size_t cap)", "{",
              "    if (msg == NULL || payload == NULL) {", "        return WMR_E_ARG;", "    }",
              *([f"    if (cap < WMR_SIZE_{m.name}) {{", "        return WMR_E_BUFFER;", "    }"]
                if m.size else ["    (void)cap;"])]
        for ty, lv, off, _dn, n in leaves:
            if ty == "char":
                L.append(f"    memcpy(&payload[{off}], {lv}, {n}u);")
            else:
                L.append(f"    wmr_put_{ty}(&payload[{off}], {lv});")
        L += [f"    return wmr_trimmed_(payload, WMR_SIZE_{m.name});", "}", ""]
        # decode
        if m.size == 0:
            L += [f"int wmr_decode_{s}(const uint8_t *payload, size_t len, {t} *msg)", "{",
                  "    (void)payload;", "    if (msg == NULL) {", "        return WMR_E_ARG;", "    }",
                  "    if (len > 0u) {", "        return WMR_E_LENGTH;", "    }",
                  "    memset(msg, 0, sizeof *msg);", "    return 0;", "}", ""]
        else:
            L += [f"int wmr_decode_{s}(const uint8_t *payload, size_t len, {t} *msg)", "{",
                f"    uint8_t full[WMR_SIZE_{m.name} + 1u]; /* +1: C99 has no zero-length arrays */",
                "    if (msg == NULL || (payload == NULL && len > 0u)) {", "        return WMR_E_ARG;",
                "    }", f"    if (len > WMR_SIZE_{m.name}) {{", "        return WMR_E_LENGTH;", "    }",
                "    memset(full, 0, sizeof full);", "    if (len > 0u) {",
                "        memcpy(full, payload, len);", "    }", "    memset(msg, 0, sizeof *msg);"]
            for ty, lv, off, _dn, n in leaves:
                if ty == "char":
                    L.append(f"    memcpy({lv}, &full[{off}], {n}u);")
                else:
                    L.append(f"    {lv} = wmr_get_{ty}(&full[{off}]);")
            L += ["    return 0;", "}", ""]
        # validate
        vlines = _c_validate_lines(m, d)
        L += [f"wmr_error_code_t wmr_validate_{s}(const {t} *msg, uint8_t *bad_field)", "{",
              "    if (msg == NULL) {", "        return wmr_fail_(bad_field, 0u, WMR_ERROR_CODE_BAD_MESSAGE);",
              "    }"]
        L += vlines
        if not vlines:
            L.append("    (void)bad_field;")
        L += ["    return WMR_ERROR_CODE_OK;", "}", ""]
        # pack
        L += [f"int wmr_pack_{s}(const {t} *msg, uint8_t seq, uint8_t *out, size_t cap)", "{",
              f"    uint8_t payload[WMR_SIZE_{m.name} + 1u]" + (";" if m.size else " = {0};"),
              f"    int len = wmr_encode_{s}(msg, payload, sizeof payload);", "    if (len < 0) {",
              "        return len;", "    }",
              f"    return wmr_frame_encode(WMR_MSG_{m.name}, seq, payload, (size_t)len, out, cap);",
              "}", ""]
    sent_by_fw = [m for m in d.messages if m.direction == "fw_to_host"]
    received_by_fw = [m for m in d.messages if m.direction == "host_to_fw"]
    for prefix, which in (("msg", d.messages), ("fw", None)):
        for op, sig, call, ret_err in (
            ("encode", "int wmr_{p}_encode(const wmr_msg_t *msg, uint8_t *payload, size_t cap)",
             "wmr_encode_{s}(&msg->u.{s}, payload, cap)", "WMR_E_UNKNOWN"),
            ("validate", "wmr_error_code_t wmr_{p}_validate(const wmr_msg_t *msg, uint8_t *bad_field)",
             "wmr_validate_{s}(&msg->u.{s}, bad_field)", "WMR_ERROR_CODE_BAD_MESSAGE"),
            ("pack", "int wmr_{p}_pack(const wmr_msg_t *msg, uint8_t seq, uint8_t *out, size_t cap)",
             "wmr_pack_{s}(&msg->u.{s}, seq, out, cap)", "WMR_E_UNKNOWN"),
        ):
            if prefix == "fw" and op == "encode":
                continue  # the firmware packs whole frames
            messages = which if which is not None else (received_by_fw if op == "validate" else sent_by_fw)
            null_ret = "WMR_ERROR_CODE_BAD_MESSAGE" if op == "validate" else "WMR_E_ARG"
            L += [sig.format(p=prefix), "{", "    if (msg == NULL) {", f"        return {null_ret};", "    }",
                  "    switch (msg->msg_id) {"]
            for m in messages:
                s = snake(m.name)
                L += [f"    case WMR_MSG_{m.name}:", f"        return {call.format(s=s)};"]
            L += ["    default:", "        break;", "    }"]
            if op == "validate":
                L.append("    (void)wmr_fail_(bad_field, 0u, WMR_ERROR_CODE_BAD_MESSAGE);")
            L += [f"    return {ret_err};", "}", ""]
        L += [f"int wmr_{prefix}_decode(uint8_t msg_id, const uint8_t *payload, size_t len, wmr_msg_t *msg)",
              "{", "    if (msg == NULL) {", "        return WMR_E_ARG;", "    }",
              "    memset(msg, 0, sizeof *msg);", "    msg->msg_id = msg_id;", "    switch (msg_id) {"]
        for m in (which if which is not None else received_by_fw):
            s = snake(m.name)
            L += [f"    case WMR_MSG_{m.name}:", f"        return wmr_decode_{s}(payload, len, &msg->u.{s});"]
        L += ["    default:", "        break;", "    }", "    return WMR_E_UNKNOWN;", "}", ""]
    return "\n".join(L)


# ----------------------------------------------------------------------------------------------
# C: parameters


def _param_ctype(p: Param) -> str:
    return {"F32": "float", "U32": "uint32_t", "BOOL": "uint8_t", "ENUM": "uint8_t"}[p.type]


def gen_c_params_h(d: Definition) -> str:
    L = [f"/* {HEADER_NOTE} */", "#ifndef WMR_PARAMS_H", "#define WMR_PARAMS_H", "",
         "#include <stdint.h>", "", '#include "wmr_messages.h"', "", "#ifdef __cplusplus",
         'extern "C" {', "#endif", "",
         f"#define WMR_PARAM_COUNT {len(d.params)}u", "#define WMR_PARAM_ID_ALL 255u", ""]
    for p in d.params:
        L.append(f"#define WMR_PARAM_{p.name.upper()} {p.id}u /* {p.unit}: {p.description} */")
    L += ["", "/* One row of the parameter table (ranges inclusive, values as float32). */",
          "typedef struct {", "    uint8_t id;", "    uint8_t type; /* wmr_param_type_t */",
          "    const char *name;", "    const char *unit;", "    float min;", "    float max;",
          "    float default_value;",
          "    uint8_t locked_while_moving; /* PARAM_SET refused (BAD_STATE) in TELEOP and TRACK */",
          "    uint8_t read_only;           /* PARAM_SET always refused (BAD_STATE) */",
          "} wmr_param_info_t;", "",
          "/* The table, ordered by index (what PARAM_VALUE.index reports). */",
          "extern const wmr_param_info_t wmr_param_table[WMR_PARAM_COUNT];", "",
          "/* All parameters as typed values, for the firmware's state. */", "typedef struct {"]
    for p in d.params:
        L.append(f"    {_param_ctype(p)} {p.name}; /* {p.unit} */")
    L += ["} wmr_params_t;", "",
          "/* Row of parameter id, or NULL. */",
          "const wmr_param_info_t *wmr_param_find(uint8_t id);",
          "/* Index of parameter id in wmr_param_table, or -1. */",
          "int wmr_param_index(uint8_t id);",
          "/* WMR_ERROR_CODE_OK, _UNKNOWN_PARAM, or _BAD_RANGE (outside [min, max], not finite, or",
          "   not integral for U32 / BOOL / ENUM). */",
          "wmr_error_code_t wmr_param_check(uint8_t id, float value);",
          "void wmr_params_defaults(wmr_params_t *params);",
          "/* Reads parameter id as a float32. */",
          "wmr_error_code_t wmr_params_get(const wmr_params_t *params, uint8_t id, float *value);",
          "/* Checks, then stores; params is unchanged unless WMR_ERROR_CODE_OK is returned. */",
          "wmr_error_code_t wmr_params_set(wmr_params_t *params, uint8_t id, float value);",
          "/* Fills a PARAM_VALUE for parameter id from params; UNKNOWN_PARAM if there is none. */",
          "wmr_error_code_t wmr_params_describe(const wmr_params_t *params, uint8_t id,",
          "                                     wmr_param_value_t *out);",
          "", "#ifdef __cplusplus", "}", "#endif", "#endif /* WMR_PARAMS_H */", ""]
    return "\n".join(L)


def gen_c_params_c(d: Definition) -> str:
    L = [f"/* {HEADER_NOTE} */", '#include "wmr_params.h"', "", "#include <stddef.h>",
         "#include <string.h>", "",
         "const wmr_param_info_t wmr_param_table[WMR_PARAM_COUNT] = {"]
    for p in d.params:
        L.append(f"    {{{p.id}u, WMR_PARAM_TYPE_{p.type}, \"{p.name}\", {c_string(p.unit)}, "
                 f"{c_float(p.min)}, {c_float(p.max)}, {c_float(p.default)}, "
                 f"{int(p.locked_while_moving)}u, {int(p.read_only)}u}},")
    L += ["};", "", "int wmr_param_index(uint8_t id)", "{", "    int i;",
          "    for (i = 0; i < (int)WMR_PARAM_COUNT; ++i) {",
          "        if (wmr_param_table[i].id == id) {", "            return i;", "        }", "    }",
          "    return -1;", "}", "", "const wmr_param_info_t *wmr_param_find(uint8_t id)", "{",
          "    int i = wmr_param_index(id);", "    return i < 0 ? NULL : &wmr_param_table[i];", "}",
          "", "wmr_error_code_t wmr_param_check(uint8_t id, float value)", "{",
          "    const wmr_param_info_t *info = wmr_param_find(id);", "    if (info == NULL) {",
          "        return WMR_ERROR_CODE_UNKNOWN_PARAM;", "    }",
          "    if (!(value >= info->min && value <= info->max)) { /* NaN fails too */",
          "        return WMR_ERROR_CODE_BAD_RANGE;", "    }",
          "    /* integer kinds: the range check bounds value to [0, 2^24], so the cast is exact */",
          "    if (info->type != (uint8_t)WMR_PARAM_TYPE_F32 && (float)(uint32_t)value != value) {",
          "        return WMR_ERROR_CODE_BAD_RANGE;", "    }", "    return WMR_ERROR_CODE_OK;", "}", "",
          "void wmr_params_defaults(wmr_params_t *params)", "{", "    if (params == NULL) {",
          "        return;", "    }"]
    for p in d.params:
        val = c_float(p.default) if p.type == "F32" else f"{int(p.default)}u"
        L.append(f"    params->{p.name} = {val};")
    L += ["}", "",
          "wmr_error_code_t wmr_params_get(const wmr_params_t *params, uint8_t id, float *value)",
          "{", "    if (params == NULL || value == NULL) {", "        return WMR_ERROR_CODE_BAD_MESSAGE;",
          "    }", "    switch (id) {"]
    for p in d.params:
        L += [f"    case WMR_PARAM_{p.name.upper()}:",
              f"        *value = (float)params->{p.name};" if p.type != "F32" else
              f"        *value = params->{p.name};", "        return WMR_ERROR_CODE_OK;"]
    L += ["    default:", "        return WMR_ERROR_CODE_UNKNOWN_PARAM;", "    }", "}", "",
          "wmr_error_code_t wmr_params_set(wmr_params_t *params, uint8_t id, float value)", "{",
          "    wmr_error_code_t check;", "    if (params == NULL) {",
          "        return WMR_ERROR_CODE_BAD_MESSAGE;", "    }",
          "    check = wmr_param_check(id, value);", "    if (check != WMR_ERROR_CODE_OK) {",
          "        return check;", "    }", "    switch (id) {"]
    for p in d.params:
        conv = "value" if p.type == "F32" else f"({_param_ctype(p)})value"
        L += [f"    case WMR_PARAM_{p.name.upper()}:", f"        params->{p.name} = {conv};",
              "        return WMR_ERROR_CODE_OK;"]
    L += ["    default:", "        return WMR_ERROR_CODE_UNKNOWN_PARAM;", "    }", "}", "",
          "wmr_error_code_t wmr_params_describe(const wmr_params_t *params, uint8_t id,",
          "                                     wmr_param_value_t *out)", "{",
          "    const wmr_param_info_t *info;", "    float value = 0.0f;", "    size_t n;",
          "    wmr_error_code_t got;", "    if (out == NULL) {",
          "        return WMR_ERROR_CODE_BAD_MESSAGE;", "    }",
          "    got = wmr_params_get(params, id, &value);", "    if (got != WMR_ERROR_CODE_OK) {",
          "        return got;", "    }", "    info = wmr_param_find(id);", "    if (info == NULL) {",
          "        return WMR_ERROR_CODE_UNKNOWN_PARAM;", "    }", "    memset(out, 0, sizeof *out);",
          "    out->id = id;", "    out->type = info->type;",
          "    out->index = (uint8_t)wmr_param_index(id);", "    out->count = (uint8_t)WMR_PARAM_COUNT;",
          "    out->value = value;", "    out->min = info->min;", "    out->max = info->max;",
          "    n = strlen(info->name);", "    if (n > sizeof out->name) {",
          "        n = sizeof out->name;", "    }", "    memcpy(out->name, info->name, n);",
          "    return WMR_ERROR_CODE_OK;", "}", ""]
    return "\n".join(L)


# ----------------------------------------------------------------------------------------------
# C: reflection (field descriptors for the test driver)

C_KIND = {"u8": 0, "i8": 1, "u16": 2, "i16": 3, "u32": 4, "i32": 5, "u64": 6, "i64": 7, "f32": 8,
          "char": 9}


def gen_c_reflect_h(d: Definition) -> str:
    L = [f"/* {HEADER_NOTE} */",
         "/* Field descriptors of every message, flattened to leaves (struct arrays expanded).",
         "   Used by the C test driver to print and parse any message generically. */",
         "#ifndef WMR_REFLECT_H", "#define WMR_REFLECT_H", "", "#include <stddef.h>",
         "#include <stdint.h>", "", '#include "wmr_messages.h"', "", "typedef enum {"]
    for k, v in C_KIND.items():
        L.append(f"    WMR_KIND_{k.upper()} = {v},")
    L += ["} wmr_kind_t;", "", "typedef struct {",
          "    const char *name;   /* e.g. samples[3].t */", "    uint8_t kind;       /* wmr_kind_t */",
          "    uint16_t offset;    /* byte offset in the message struct */",
          "    uint16_t length;    /* bytes, for WMR_KIND_CHAR */", "} wmr_leaf_t;", "",
          "typedef struct {", "    uint8_t msg_id;", "    const char *name;", "    uint16_t leaf_count;",
          "    const wmr_leaf_t *leaves;", "} wmr_msg_reflect_t;", "",
          "const wmr_msg_reflect_t *wmr_reflect_by_id(uint8_t msg_id);",
          "const wmr_msg_reflect_t *wmr_reflect_by_name(const char *name);", "",
          "#endif /* WMR_REFLECT_H */", ""]
    return "\n".join(L)


def _c_offset_expr(t: str, f: Field, idx: int | None, sub: Field | None, d: Definition) -> str:
    expr = f"offsetof({t}, {f.name})"
    if idx is not None:
        elem = ("sizeof(" + (PRIMITIVES[f.type][1] if f.type in PRIMITIVES
                             else c_struct_name(f.type)) + ")")
        expr += f" + {idx}u * {elem}"
    if sub is not None:
        expr += f" + offsetof({c_struct_name(f.type)}, {sub.name})"
    return expr


def gen_c_reflect_c(d: Definition) -> str:
    L = [f"/* {HEADER_NOTE} */", '#include "wmr_reflect.h"', "", "#include <string.h>", ""]
    for m in d.messages:
        t = c_struct_name(m.name)
        rows = []
        for f in m.fields:
            if f.type == "char":
                rows.append((f.name, "char", _c_offset_expr(t, f, None, None, d), f.count))
                continue
            for i in range(f.count):
                idx = i if f.is_array else None
                iname = f"{f.name}[{i}]" if f.is_array else f.name
                if f.type in PRIMITIVES:
                    rows.append((iname, f.type, _c_offset_expr(t, f, idx, None, d), 0))
                else:
                    for sf in d.structs[f.type].fields:
                        rows.append((f"{iname}.{sf.name}", sf.type,
                                     _c_offset_expr(t, f, idx, sf, d), 0))
        if rows:
            L.append(f"static const wmr_leaf_t leaves_{snake(m.name)}_[{len(rows)}] = {{")
            for name, ty, off, n in rows:
                L.append(f"    {{\"{name}\", WMR_KIND_{ty.upper()}, (uint16_t)({off}), {n}u}},")
            L += ["};", ""]
    L.append("static const wmr_msg_reflect_t reflect_table_[WMR_MSG_COUNT] = {")
    for m in d.messages:
        nleaves = len(_c_leaves(m.fields, d.structs, 0, ""))
        ptr = f"leaves_{snake(m.name)}_" if nleaves else "NULL"
        L.append(f"    {{WMR_MSG_{m.name}, \"{m.name}\", {nleaves}u, {ptr}}},")
    L += ["};", "", "const wmr_msg_reflect_t *wmr_reflect_by_id(uint8_t msg_id)", "{", "    size_t i;",
          "    for (i = 0; i < WMR_MSG_COUNT; ++i) {", "        if (reflect_table_[i].msg_id == msg_id) {",
          "            return &reflect_table_[i];", "        }", "    }", "    return NULL;", "}", "",
          "const wmr_msg_reflect_t *wmr_reflect_by_name(const char *name)", "{", "    size_t i;",
          "    if (name == NULL) {", "        return NULL;", "    }",
          "    for (i = 0; i < WMR_MSG_COUNT; ++i) {",
          "        if (strcmp(reflect_table_[i].name, name) == 0) {", "            return &reflect_table_[i];",
          "        }", "    }", "    return NULL;", "}", ""]
    return "\n".join(L)


# ----------------------------------------------------------------------------------------------
# Python: messages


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


def _py_f32_leaves(fields: tuple[Field, ...], d: Definition) -> list[tuple[int, int]]:
    """(leaf index in the flat tuple, byte offset) of every f32 leaf, in _py_leaf_codes' order."""
    out: list[tuple[int, int]] = []
    codes = _py_leaf_codes(fields, d)
    index = offset = 0
    for code in re.findall(r"\d+s|[A-Za-z]", codes):
        if code == "f":
            out.append((index, offset))
        offset += int(code[:-1]) if code.endswith("s") else struct.calcsize("<" + code)
        index += 1
    return out


def _py_annotation(f: Field) -> str:
    if f.type == "char":
        return "str"
    base = "float" if f.type in PRIMITIVES and PRIMITIVES[f.type][4] else (
        "int" if f.type in PRIMITIVES else f.type)
    return f"tuple[{base}, ...]" if f.is_array else base


def _py_default(f: Field) -> str:
    if f.type == "char":
        return '""'
    if f.type in PRIMITIVES:
        zero = "0.0" if PRIMITIVES[f.type][4] else "0"
    else:
        zero = f"{f.type}()"
    if f.is_array:
        return f"field(default_factory=lambda: ({zero},) * {f.count})"
    return zero


def _py_class(name: str, doc: str, fields: tuple[Field, ...], d: Definition,
              msg: Message | None) -> list[str]:
    cls = camel(name) if msg is not None else name
    codes = _py_leaf_codes(fields, d)
    L = ["@dataclass(frozen=True)", f"class {cls}:"]
    if len(doc) + 10 <= 99:
        L.append(f'    """{doc}"""')
    else:
        L.append('    """')
        L += wrap_comment(doc, "    ", 99)
        L.append('    """')
    L.append("")
    if msg is not None:
        L += [f"    MSG_ID: ClassVar[int] = 0x{msg.id:02X}", f"    NAME: ClassVar[str] = \"{msg.name}\"",
              f"    SIZE: ClassVar[int] = {msg.size}", f"    CRC_EXTRA: ClassVar[int] = 0x{msg.crc_extra:08X}",
              f"    FROZEN: ClassVar[bool] = {msg.frozen}",
              f"    DIRECTION: ClassVar[str] = {msg.direction!r}", f"    PORT: ClassVar[str] = {msg.port!r}",
              f"    SIGNED: ClassVar[bool] = {msg.signed}"]
    L.append(f"    FIELDS: ClassVar[tuple[FieldSpec, ...]] = (")
    for f in fields:
        L.append(f"        FieldSpec({f.name!r}, {f.type!r}, {f.count if f.is_array else 0}, {f.unit!r}, "
                 f"{f.enum!r}, {f.min!r}, {f.max!r}),")
    L.append("    )")
    L.append(f"    _STRUCT: ClassVar[struct.Struct] = struct.Struct(\"<{codes}\")")
    if msg is not None:
        leaves = _py_f32_leaves(fields, d)
        L.append(f"    _F32_AT: ClassVar[tuple[tuple[int, int], ...]] = {tuple(leaves)!r}  # (leaf, byte offset)")
    L.append("")
    for f in fields:
        L.append(f"    {f.name}: {_py_annotation(f)} = {_py_default(f)}")
    if not fields:
        L.append("    # no fields")
    L.append("")
    # flatten
    L.append("    def _flat(self) -> list[Any]:")
    L.append("        out: list[Any] = []")
    for f in fields:
        if f.type == "char":
            L.append(f"        out.append(_str_bytes(self.{f.name}, {f.count}, \"{name}.{f.name}\"))")
        elif f.type in PRIMITIVES:
            if f.is_array:
                zero = "0.0" if PRIMITIVES[f.type][4] else "0"
                L.append(f"        out.extend(_padded(self.{f.name}, {f.count}, {zero}, \"{name}.{f.name}\"))")
            else:
                L.append(f"        out.append(self.{f.name})")
        else:
            sub = f.type
            if f.is_array:
                L.append(f"        for item in _padded(self.{f.name}, {f.count}, {sub}(), \"{name}.{f.name}\"):")
                L.append(f"            out.extend(_as(item, {sub}, \"{name}.{f.name}\")._flat())")
            else:
                L.append(f"        out.extend(_as(self.{f.name}, {sub}, \"{name}.{f.name}\")._flat())")
    L.append("        return out")
    L.append("")
    # unflatten
    L.append("    @classmethod")
    L.append(f"    def _from_flat(cls, v: tuple[Any, ...], k: int = 0) -> \"{cls}\":")
    args = []
    k = 0  # static offsets
    for f in fields:
        if f.type == "char":
            args.append(f"{f.name}=_bytes_str(v[k + {k}])")
            k += 1
        elif f.type in PRIMITIVES:
            if f.is_array:
                args.append(f"{f.name}=tuple(v[k + {k}:k + {k + f.count}])")
                k += f.count
            else:
                args.append(f"{f.name}=v[k + {k}]")
                k += 1
        else:
            sub = f.type
            nsub = len(_py_leaf_codes(d.structs[f.type].fields, d))
            if f.is_array:
                args.append(f"{f.name}=tuple({sub}._from_flat(v, k + {k} + {nsub} * i) "
                            f"for i in range({f.count}))")
                k += nsub * f.count
            else:
                args.append(f"{f.name}={sub}._from_flat(v, k + {k})")
                k += nsub
    if args:
        L.append("        return cls(")
        for a in args:
            L.append(f"            {a},")
        L.append("        )")
    else:
        L.append("        return cls()")
    L.append("")
    if msg is not None:
        L += ["    def encode(self) -> bytes:",
              '        """The payload, trailing zero bytes trimmed (ProtocolError if a value does not fit)."""',
              "        flat = self._flat()",
              "        try:", "            packed = self._STRUCT.pack(*flat)",
              "        except (struct.error, OverflowError, TypeError) as exc:",
              f"            raise ProtocolError(f\"{msg.name}: a field does not fit its type: {{exc}}\") from None",
              "        return _keep_nan_bits(packed, flat, self._F32_AT).rstrip(b\"\\x00\")", "",
              "    @classmethod", f"    def decode(cls, payload: bytes) -> \"{cls}\":",
              '        """Read a (possibly trimmed) payload of at most SIZE bytes."""',
              "        if len(payload) > cls.SIZE:",
              f"            raise ProtocolError(f\"{msg.name}: payload of {{len(payload)}} bytes, at most {{cls.SIZE}}\")",
              "        raw = bytes(payload) + bytes(cls.SIZE - len(payload))",
              "        return cls._from_flat(_nans_from_bits(cls._STRUCT.unpack(raw), raw, cls._F32_AT))",
              "",
              "    def validate(self) -> None:",
              '        """Raise ProtocolError naming the first field outside its enum or range."""',
              "        _validate(self)", ""]
    return L


PY_CONSTANTS = Template("""
# Clock (docs/timing.md): the firmware's control step (one TELEMETRY per step), its HEARTBEAT
# period, and how often each side's heartbeat comes at the least.
CONTROL_PERIOD_S = $control_period_s
CONTROL_RATE_HZ = $control_rate_hz
HEARTBEAT_PERIOD_S = $heartbeat_period_s
HEARTBEAT_EVERY_CONTROL_STEPS = $heartbeat_every
HEARTBEAT_MAX_S = $heartbeat_max_s

# Array lengths (a REF_POSES batch carries at most REF_POSES_SAMPLES_LEN samples)
$array_lengths
""")


def py_constants(d: Definition) -> str:
    t = d.timing
    return PY_CONSTANTS.substitute(
        control_period_s=repr(t.control_period_ms / 1000), control_rate_hz=t.control_rate_hz,
        heartbeat_period_s=repr(t.heartbeat_period_ms / 1000), heartbeat_every=t.heartbeat_every_control_steps,
        heartbeat_max_s=repr(t.heartbeat_max_ms / 1000),
        array_lengths="\n".join(f"{m.name}_{f.name.upper()}_LEN = {f.count}" for m, f in _array_fields(d)))


def gen_py_messages(d: Definition) -> str:
    L = [f'"""Wire messages of the wmr protocol. {HEADER_NOTE}"""', "", "from __future__ import annotations",
         "", "import struct", "from dataclasses import dataclass, field", "from enum import IntEnum, IntFlag",
         "from typing import Any, ClassVar, NamedTuple, Sequence, TypeVar", "",
         "from .errors import ProtocolError", "",
         f"PROTOCOL_VERSION = {d.version}", f"DEFINITION_HASH = 0x{d.definition_hash:08X}",
         f"MAX_PAYLOAD = {d.max_payload}",
         f"SIGNATURE_TRAILER_SIZE = {d.signature_trailer}  # a signed frame's trailer (docs/security.md)",
         py_constants(d), ""]
    for e in d.enums:
        base = "IntFlag" if e.bitmask else "IntEnum"
        L.append(f"class {e.name}({base}):")
        L.append(f'    """{e.description}"""')
        L.append("")
        for v in e.values:
            L.append(f"    {v.name} = 0x{v.value:X}  # {v.description}" if e.bitmask else
                     f"    {v.name} = {v.value}  # {v.description}")
        L += ["", ""]
    L += ["ENUMS: dict[str, type[IntEnum] | type[IntFlag]] = {",
          *[f"    \"{e.name}\": {e.name}," for e in d.enums], "}", "", "",
          "class FieldSpec(NamedTuple):",
          '    """One field as defined: count 0 for a scalar, N for an array or char[N]."""', "",
          "    name: str", "    type: str", "    count: int", "    unit: str", "    enum: str | None",
          "    min: float | None", "    max: float | None", "", "",
          "_T = TypeVar(\"_T\")", "", "",
          "def _padded(items: Sequence[_T], n: int, zero: _T, where: str) -> list[_T]:",
          "    try:", "        out = list(items)", "    except TypeError:",
          "        raise ProtocolError(f\"{where}: expected a sequence of at most {n} items\") from None",
          "    if len(out) > n:",
          "        raise ProtocolError(f\"{where}: {len(out)} items, at most {n}\")",
          "    return out + [zero] * (n - len(out))", "", "",
          "def _as(item: Any, cls: type[_T], where: str) -> _T:", "    if not isinstance(item, cls):",
          "        raise ProtocolError(f\"{where}: expected {cls.__name__}, got {type(item).__name__}\")",
          "    return item", "", "",
          "def _str_bytes(text: Any, n: int, where: str) -> bytes:",
          "    if not isinstance(text, str):", "        raise ProtocolError(f\"{where}: expected str\")",
          "    try:", "        raw = text.encode(\"latin-1\")", "    except UnicodeEncodeError:",
          "        raise ProtocolError(f\"{where}: only characters U+0000..U+00FF fit\") from None",
          "    if len(raw) > n:", "        raise ProtocolError(f\"{where}: {len(raw)} bytes, at most {n}\")",
          "    return raw", "", "",
          "def _bytes_str(raw: bytes) -> str:",
          "    # trailing NULs are padding; everything else maps byte for byte (latin-1)",
          "    return raw.rstrip(b\"\\x00\").decode(\"latin-1\")", "", "",
          "def first_invalid_field(msg: Any) -> tuple[int, bool, str] | None:",
          "    \"\"\"(field index, True if an enum value is invalid else False for a range error, reason),",
          "    or None: the checks of the C wmr_validate_<msg>, in the same order.\"\"\"",
          "    for index, spec in enumerate(msg.FIELDS):",
          "        value = getattr(msg, spec.name)", "        if spec.enum is not None:",
          "            enum = ENUMS[spec.enum]", "            if issubclass(enum, IntFlag):",
          "                allbits = 0", "                for member in enum:", "                    allbits |= int(member)",
          "                ok = (int(value) & ~allbits) == 0", "            else:",
          "                ok = int(value) in {int(member) for member in enum}", "            if not ok:",
          "                return index, True, f\"{msg.NAME}.{spec.name} = {value} is not a valid {spec.enum}\"",
          "        lo, hi = spec.min, spec.max",
          "        if (lo is not None and not value >= lo) or (hi is not None and not value <= hi):",
          "            return index, False, f\"{msg.NAME}.{spec.name} = {value} outside [{lo}, {hi}]\"",
          "    return None", "", "",
          "def _f32_nan_bits(x: float) -> int:",
          "    \"\"\"The binary32 NaN carrying the float64 NaN x's sign and top payload bits (struct would quiet it).\"\"\"",
          "    bits = struct.unpack(\"<Q\", struct.pack(\"<d\", x))[0]",
          "    payload = (bits >> 29) & 0x7FFFFF",
          "    return ((bits >> 63) << 31) | 0x7F800000 | (payload or 0x400000)", "", "",
          "def _keep_nan_bits(packed: bytes, flat: list[Any], f32_at: tuple[tuple[int, int], ...]) -> bytes:",
          "    \"\"\"packed with every NaN f32 leaf written bit for bit (signalling NaNs stay signalling).\"\"\"",
          "    out = None", "    for leaf, offset in f32_at:", "        x = flat[leaf]",
          "        if x != x:", "            out = bytearray(packed) if out is None else out",
          "            out[offset:offset + 4] = _f32_nan_bits(x).to_bytes(4, \"little\")",
          "    return packed if out is None else bytes(out)", "", "",
          "def _nans_from_bits(values: tuple[Any, ...], raw: bytes, f32_at: tuple[tuple[int, int], ...]) -> tuple[Any, ...]:",
          "    \"\"\"values with every NaN f32 leaf rebuilt from its bits: the float64 NaN with the same sign and",
          "    payload, so re-encoding gives the same bytes (the float32 to float64 conversion would quiet it).\"\"\"",
          "    out = None", "    for leaf, offset in f32_at:", "        x = values[leaf]",
          "        if x != x:", "            bits = int.from_bytes(raw[offset:offset + 4], \"little\")",
          "            wide = ((bits >> 31) << 63) | (0x7FF << 52) | ((bits & 0x7FFFFF) << 29)",
          "            out = list(values) if out is None else out",
          "            out[leaf] = struct.unpack(\"<d\", struct.pack(\"<Q\", wide))[0]",
          "    return values if out is None else tuple(out)", "", "",
          "def _validate(msg: Any) -> None:", "    bad = first_invalid_field(msg)", "    if bad is not None:",
          "        raise ProtocolError(bad[2])", "", ""]
    for s in d.structs.values():
        L += _py_class(s.name, s.description, s.fields, d, None)
        L += ["", ""]
    for m in d.messages:
        L += _py_class(m.name, f"{m.name} (0x{m.id:02X}): {m.description}", m.fields, d, m)
        L += ["", ""]
    L.append("Message = " + " | ".join(camel(m.name) for m in d.messages))
    L += ["", "MESSAGES: dict[int, type[Message]] = {",
          *[f"    0x{m.id:02X}: {camel(m.name)}," for m in d.messages], "}",
          "MESSAGES_BY_NAME: dict[str, type[Message]] = {cls.NAME: cls for cls in MESSAGES.values()}",
          ""]
    return "\n".join(L)


def gen_py_params(d: Definition) -> str:
    L = [f'"""Parameter table of the wmr protocol. {HEADER_NOTE}"""', "",
         "from __future__ import annotations", "", "import math", "import struct",
         "from dataclasses import dataclass", "", "from .errors import ProtocolError",
         "from .messages import ErrorCode, ParamType", "", "PARAM_ID_ALL = 255", "", "",
         "@dataclass(frozen=True)", "class ParamSpec:",
         '    """One parameter: limits inclusive, all values exactly representable in float32."""',
         "", "    id: int", "    name: str", "    type: ParamType", "    unit: str", "    min: float",
         "    max: float", "    default: float", "    description: str", "    index: int",
         "    locked_while_moving: bool  # PARAM_SET refused (BAD_STATE) in TELEOP and TRACK",
         "    read_only: bool  # PARAM_SET always refused (BAD_STATE)", "", "",
         "PARAMS: tuple[ParamSpec, ...] = ("]
    for i, p in enumerate(d.params):
        L.append(f"    ParamSpec({p.id}, {p.name!r}, ParamType.{p.type}, {p.unit!r}, {p.min!r}, "
                 f"{p.max!r}, {p.default!r},")
        L.append(f"              {p.description!r}, {i}, {p.locked_while_moving}, {p.read_only}),")
    L += [")", "PARAMS_BY_ID: dict[int, ParamSpec] = {p.id: p for p in PARAMS}",
          "PARAMS_BY_NAME: dict[str, ParamSpec] = {p.name: p for p in PARAMS}", "", "",
          "def _to_f32(value: float) -> float:", "    try:",
          "        return struct.unpack(\"<f\", struct.pack(\"<f\", float(value)))[0]",
          "    except (OverflowError, TypeError, ValueError):", "        return math.nan", "", "",
          "def param_check_code(param_id: int, value: float) -> ErrorCode:",
          '    """What a receiver answers to PARAM_SET(param_id, value), as the firmware does it."""',
          "    spec = PARAMS_BY_ID.get(param_id)", "    if spec is None:",
          "        return ErrorCode.UNKNOWN_PARAM", "    v = _to_f32(value)",
          "    if not (spec.min <= v <= spec.max):", "        return ErrorCode.BAD_RANGE",
          "    if spec.type != ParamType.F32 and v != math.floor(v):", "        return ErrorCode.BAD_RANGE",
          "    return ErrorCode.OK", "", "",
          "def lookup_param(key: int | str) -> ParamSpec:",
          '    """The parameter with this id or name; ProtocolError if there is none."""',
          "    spec = PARAMS_BY_NAME.get(key) if isinstance(key, str) else PARAMS_BY_ID.get(key)",
          "    if spec is None:", "        names = \", \".join(p.name for p in PARAMS)",
          "        raise ProtocolError(f\"unknown parameter {key!r} (known: {names})\")", "    return spec", "", "",
          "def check_param(key: int | str, value: float) -> float:",
          '    """The value as the wire carries it (float32); ProtocolError if the firmware would refuse it."""',
          "    spec = lookup_param(key)", "    code = param_check_code(spec.id, value)",
          "    if code != ErrorCode.OK:", "        kind = \"an integer \" if spec.type != ParamType.F32 else \"\"",
          "        raise ProtocolError(",
          "            f\"parameter {spec.name} = {value} {spec.unit} is not {kind}in [{spec.min:g}, {spec.max:g}]\"",
          "        )", "    return _to_f32(value)", "", "",
          "def default_params() -> dict[str, float]:", '    """Every parameter\'s default, by name."""',
          "    return {p.name: p.default for p in PARAMS}", ""]
    return "\n".join(L)



# ----------------------------------------------------------------------------------------------
# Markdown: the message and parameter tables with byte offsets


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


def gen_markdown(d: Definition) -> str:
    L = [f"<!-- {HEADER_NOTE} -->", "# wmr protocol: messages and parameters", "",
         f"Protocol version {d.version}, definition hash 0x{d.definition_hash:08X}, "
         f"maximum payload {d.max_payload} bytes. Layout rules: protocol/README.md. All fields "
         "little-endian, packed in the order shown (offsets in bytes from the start of the "
         "payload); trailing zero bytes of a payload are not sent.", "",
         "## Messages", "",
         f"`signed`: with a link key set on the robot, it acts on the message only in a signed frame "
         f"(a {d.signature_trailer}-byte trailer between payload and CRC; docs/security.md).", "",
         "| id | name | size | crc_extra | direction | port | frozen | signed |",
         "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for m in d.messages:
        L.append(f"| 0x{m.id:02X} | {m.name} | {m.size} | 0x{m.crc_extra:08X} | {m.direction} | {m.port} | "
                 f"{'yes' if m.frozen else ''} | {'yes' if m.signed else ''} |")
    for m in d.messages:
        L += ["", f"### 0x{m.id:02X} {m.name} ({m.size} bytes)", "", m.description, ""]
        if not m.fields:
            L.append("No fields: the payload is empty.")
            continue
        L += ["| offset | size | field | type | unit | range | meaning |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
        rows, _ = _md_rows(m.fields, d, 0, "")
        L += rows
    L += ["", "## Enums", ""]
    for e in d.enums:
        L += [f"### {e.name}{' (bit flags)' if e.bitmask else ''}", "", e.description, "",
              "| value | name | meaning |", "| --- | --- | --- |"]
        for v in e.values:
            L.append(f"| {('0x%X' % v.value) if e.bitmask else v.value} | {v.name} | {v.description} |")
        L.append("")
    L += ["## Parameters", "",
          "Read with PARAM_GET, set with PARAM_SET (value as float32; the receiver refuses values "
          "outside [min, max], non-finite ones, and non-integers for U32 / BOOL / ENUM). "
          "While moving: `locked` parameters get NACK BAD_STATE in TELEOP and TRACK; "
          "`read-only` ones always.", "",
          "| id | name | type | unit | min | max | default | while moving | meaning |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for p in d.params:
        moving = "read-only" if p.read_only else ("locked" if p.locked_while_moving else "settable")
        L.append(f"| {p.id} | {p.name} | {p.type} | {p.unit} | {p.min:.9g} | {p.max:.9g} | "
                 f"{p.default:.9g} | {moving} | {p.description} |")
    L.append("")
    return "\n".join(L)


# ----------------------------------------------------------------------------------------------


def generate(d: Definition) -> dict[str, str]:
    return {
        "firmware/proto/wmr_defs.h": gen_c_defs_h(d),
        "firmware/proto/wmr_messages.h": gen_c_messages_h(d),
        "firmware/proto/wmr_messages.c": gen_c_messages_c(d),
        "firmware/proto/wmr_params.h": gen_c_params_h(d),
        "firmware/proto/wmr_params.c": gen_c_params_c(d),
        "firmware/proto/wmr_reflect.h": gen_c_reflect_h(d),
        "firmware/proto/wmr_reflect.c": gen_c_reflect_c(d),
        "host/wmrfil/protocol/messages.py": gen_py_messages(d),
        "host/wmrfil/protocol/params.py": gen_py_params(d),
        "protocol/MESSAGES.md": gen_markdown(d),
    }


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
