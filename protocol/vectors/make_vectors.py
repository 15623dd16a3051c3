#!/usr/bin/env python3
"""Write the shared test vectors (frames.json, cobs.json, streams.json, corpus/) from the
Python codec. The C and Python tests decode and re-encode every one of them; regenerate after
changing protocol/wmr.toml:

    PYTHONPATH=host python3 protocol/vectors/make_vectors.py [--out DIR]

Values in frames.json: integers as numbers, strings as strings (each character one byte,
U+0000..U+00FF), float32 as numbers (exact: every float32 is a double), non-finite ones as
"inf" / "-inf"; arrays of structs as lists of objects.
"""

from __future__ import annotations

import json
import math
import struct
import sys
from dataclasses import fields as dc_fields
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent / "host"))

from wmrfil.protocol import wire as framing  # noqa: E402  (the runtime bound to this protocol)
from wmrfil.protocol.cobs import cobs_decode, cobs_encode  # noqa: E402
from wmrfil.protocol.messages import (  # noqa: E402
    MESSAGES,
    PROTOCOL_VERSION,
    FieldSpec,
    RefSample,
)

F32_MAX = struct.unpack("<f", bytes.fromhex("ffff7f7f"))[0]
F32_MIN_SUB = struct.unpack("<f", bytes.fromhex("01000000"))[0]
INT_RANGES = {"u8": (0, 255), "i8": (-128, 127), "u16": (0, 65535), "i16": (-32768, 32767),
              "u32": (0, 2**32 - 1), "i32": (-(2**31), 2**31 - 1), "u64": (0, 2**64 - 1),
              "i64": (-(2**63), 2**63 - 1)}
STRUCTS = {"RefSample": RefSample}


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def to_json(value: Any) -> Any:
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return value
    if isinstance(value, tuple):
        return [to_json(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: to_json(getattr(value, f.name)) for f in dc_fields(value)}
    return value


def scalar(spec_type: str, kind: str, i: int) -> Any:
    """A value of a primitive type: kind is zero / typical / max / min / escape."""
    if spec_type == "f32":
        return {"zero": 0.0, "max": F32_MAX, "min": -F32_MAX,
                "typical": f32(0.25 * (i + 1) - 1.3),
                "escape": f32(1.0 + i / 64.0),  # 0x3F8x0000: zeros inside the value
                "special": [math.inf, -math.inf, -0.0, F32_MIN_SUB, -F32_MIN_SUB][i % 5]}[kind]
    lo, hi = INT_RANGES[spec_type]
    return {"zero": 0, "max": hi, "min": lo, "typical": min(hi, 3 + 7 * i), "escape": 1 << (8 * (i % 2)) if hi > 255 else 1,
            "special": hi if i % 2 else lo}[kind]


def build(cls: type, kind: str) -> Any:
    values: dict[str, Any] = {}
    for i, spec in enumerate(cls.FIELDS):
        spec: FieldSpec
        if spec.type == "char":
            text = {"zero": "", "max": "".join(chr(0x21 + (j % 94)) for j in range(spec.count)),
                    "min": "\u00ff" * spec.count, "typical": "wmr-fil v0.1",
                    "escape": "a\x00b\x00c", "special": "é\x01" + "\x7f" * 3}[kind]
            values[spec.name] = text[:spec.count]
        elif spec.type in STRUCTS:
            sub = STRUCTS[spec.type]
            values[spec.name] = tuple(
                sub(**{sf.name: scalar(sf.type, kind, i + j + k) for k, sf in enumerate(sub.FIELDS)})
                for j in range(spec.count))
        elif spec.count:
            values[spec.name] = tuple(scalar(spec.type, kind, i + j) for j in range(spec.count))
        else:
            values[spec.name] = scalar(spec.type, kind, i)
    return cls(**values)


def frame_vectors() -> list[dict[str, Any]]:
    out = []
    kinds = ["zero", "typical", "max", "min", "escape", "special"]
    for msg_id, cls in sorted(MESSAGES.items()):
        for n, kind in enumerate(kinds):
            if not cls.FIELDS and kind != "zero":
                continue
            msg = build(cls, kind)
            seq = [0, 1, 255, 128, 0x7F, 42][n]
            wire = framing.encode_frame(msg, seq)
            payload = msg.encode()
            out.append({"name": f"{cls.NAME.lower()}_{kind}", "message": cls.NAME, "msg_id": msg_id,
                        "seq": seq, "version": PROTOCOL_VERSION, "fields": to_json(msg),
                        "payload": payload.hex(), "wire": wire.hex()})
    return out


def cobs_vectors() -> list[dict[str, str]]:
    cases = {
        "empty": b"", "zero": b"\x00", "two_zeros": b"\x00\x00", "mixed": b"\x11\x22\x00\x33",
        "no_zero": b"\x11\x22\x33\x44", "trailing_zero": b"\x11\x00\x00\x00",
        "run_253": bytes(range(1, 254)),
        "run_254": bytes(range(1, 255)),
        "run_255": bytes((i % 255) + 1 for i in range(255)),
        "zero_then_254": b"\x00" + bytes(range(1, 255)),
        "run_254_then_zero": bytes(range(1, 255)) + b"\x00",
        "run_508": bytes((i % 255) + 1 for i in range(508)),
        "run_600_zero_run_300": bytes((i % 255) + 1 for i in range(600)) + b"\x00" + b"\x07" * 300,
        "all_zero_300": bytes(300),
    }
    return [{"name": k, "decoded": v.hex(), "encoded": cobs_encode(v).hex()} for k, v in cases.items()]


def stream_vectors(frames: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Byte streams with their expected outcome (decoded frame names and decoder counters)."""
    by_name = {f["name"]: bytes.fromhex(f["wire"]) for f in frames}
    tel = by_name["telemetry_typical"]
    hb = by_name["heartbeat_typical"]
    est = by_name["estop_zero"]
    ver = [f for f in frames if f["message"] == "VERSION"][1]
    from wmrfil.protocol.messages import Heartbeat, Version
    v_payload = Version.decode(bytes.fromhex(ver["payload"])).encode()
    other_version_ver = framing.encode_raw_frame(PROTOCOL_VERSION + 1, 3, Version.MSG_ID, v_payload,
                                                 Version.CRC_EXTRA)
    hb_payload = bytes.fromhex([f for f in frames if f["name"] == "heartbeat_typical"][0]["payload"])
    other_version_hb = framing.encode_raw_frame(PROTOCOL_VERSION + 1, 3, Heartbeat.MSG_ID, hb_payload,
                                                Heartbeat.CRC_EXTRA)
    bad_crc = bytearray(tel)
    bad_crc[10] ^= 0x01 if bad_crc[10] != 0x01 else 0x03
    unknown = framing.encode_raw_frame(PROTOCOL_VERSION, 0, 0x7E, b"\x01\x02", 0)
    too_long = framing.encode_raw_frame(PROTOCOL_VERSION, 0, Heartbeat.MSG_ID, bytes(range(1, 11)),
                                        Heartbeat.CRC_EXTRA)  # 10 bytes > HEARTBEAT's 9
    short = cobs_encode(b"\x01\x02\x03") + b"\x00"
    bad_len = bytearray(cobs_decode(hb[1:-1]))
    bad_len[3] += 1
    bad_len_wire = cobs_encode(bytes(bad_len)) + b"\x00"
    cases: list[tuple[str, bytes, list[str]]] = [
        ("two_frames", tel + hb, ["telemetry_typical", "heartbeat_typical"]),
        ("idle_delimiters", b"\x00\x00" + est + b"\x00\x00\x00" + est, ["estop_zero", "estop_zero"]),
        # the leading delimiter ends the garbage: no frame is lost to it
        ("garbage_then_frame", bytes(range(1, 200)) + tel, ["telemetry_typical"]),
        ("garbage_frame_frame", bytes(range(1, 200)) + tel + tel, ["telemetry_typical", "telemetry_typical"]),
        ("noise_byte_before_each_frame", b"\x5a" + hb + b"\xa5" + tel + b"\x01" + est,
         ["heartbeat_typical", "telemetry_typical", "estop_zero"]),
        # a frame without its leading delimiter (the old framing) is swallowed by garbage before it
        ("garbage_glued_to_undelimited_frame", bytes(range(1, 200)) + tel[1:] + hb, ["heartbeat_typical"]),
        ("garbage_delim_frame", b"\xde\xad\xbe\xef\x00" + hb, ["heartbeat_typical"]),
        ("truncated_then_frame", tel[: len(tel) // 2] + b"\x00" + hb, ["heartbeat_typical"]),
        ("bad_crc", bytes(bad_crc) + hb, ["heartbeat_typical"]),
        ("unknown_msg_id", unknown + hb, ["heartbeat_typical"]),
        ("payload_too_long", too_long + est, ["estop_zero"]),
        ("too_short", short + est, ["estop_zero"]),
        ("length_byte_wrong", bad_len_wire + est, ["estop_zero"]),
        ("oversize_run", b"\xff" * 700 + b"\x00" + hb, ["heartbeat_typical"]),
        ("other_version", other_version_hb + other_version_ver + est, ["<VERSION other>", "estop_zero"]),
        ("no_final_delimiter", hb + tel[:-1], ["heartbeat_typical"]),
    ]
    out = []
    for name, data, expect in cases:
        dec = framing.FrameDecoder()
        got = dec.feed(data)
        out.append({"name": name, "stream": data.hex(),
                    "frames": [framing.encode_frame(f.message, f.seq).hex() if f.version == PROTOCOL_VERSION
                               else "version:%d" % f.version for f in got],
                    "expect_names": expect,
                    "stats": {k: getattr(dec.stats, k) for k in
                              ("frames_ok", "crc_errors", "malformed", "unknown_msg", "version_errors",
                               "bytes_dropped")}})
        names = []
        for f in got:
            hexes = [v["name"] for v in frames if v["wire"] == framing.encode_frame(f.message, f.seq).hex()]
            names.append(hexes[0] if f.version == PROTOCOL_VERSION and hexes else f"<{f.message.NAME} other>")
        if names != expect:
            raise SystemExit(f"stream vector {name}: decoded {names}, meant {expect}")
    return out


def main() -> None:
    out = Path(sys.argv[sys.argv.index("--out") + 1]) if "--out" in sys.argv else HERE
    frames = frame_vectors()
    write(out, frames)
    print(f"wrote {len(frames)} frame vectors, corpus of {len(frames[::3])} seeds to {out}")


def write(out: Path, frames: list[dict[str, Any]]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "frames.json").write_text(json.dumps(
        {"protocol_version": PROTOCOL_VERSION, "vectors": frames}, indent=1) + "\n")
    (out / "cobs.json").write_text(json.dumps({"vectors": cobs_vectors()}, indent=1) + "\n")
    (out / "streams.json").write_text(json.dumps({"vectors": stream_vectors(frames)}, indent=1) + "\n")
    corpus = out / "corpus"
    corpus.mkdir(exist_ok=True)
    for old in corpus.glob("*.bin"):
        old.unlink()
    for v in frames[::3]:
        (corpus / f"{v['name']}.bin").write_bytes(bytes.fromhex(v["wire"]))


if __name__ == "__main__":
    main()
