"""Both codecs decode and re-encode every shared vector exactly; an independent reading of the
README's byte layout agrees with them."""

from __future__ import annotations

import struct
from typing import Any

from proto_helpers import CDriver, flat_fields

from wmrfil.protocol import MESSAGES_BY_NAME, FrameDecoder, cobs_decode, cobs_encode, decode_frame, encode_frame
from wmrfil.protocol.messages import MAX_PAYLOAD, MESSAGES, RefSample


def from_json(cls: type, fields: dict[str, Any]) -> Any:
    values = {}
    for spec in cls.FIELDS:
        v = fields[spec.name]
        if spec.type == "RefSample":
            v = tuple(from_json(RefSample, item) for item in v)
        elif spec.type == "f32":
            v = float(v)
        elif spec.count and spec.type != "char":
            v = tuple(v)
        values[spec.name] = v
    return cls(**values)


def crc32c_bitwise(data: bytes) -> int:
    """Straight from the definition of CRC-32C, independent of the codec's table."""
    reg = 0xFFFFFFFF
    for byte in data:
        reg ^= byte
        for _ in range(8):
            reg = (reg >> 1) ^ (0x82F63B78 if reg & 1 else 0)
    return reg ^ 0xFFFFFFFF


def cobs_decode_reference(data: bytes) -> bytes:
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        out += data[i + 1:i + code]
        i += code
        if code < 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def test_every_message_and_edge_is_covered(frame_vectors: list[dict[str, Any]], cobs_vectors: list[dict[str, Any]]) -> None:
    names = {v["message"] for v in frame_vectors}
    assert names == set(MESSAGES_BY_NAME)
    assert any(v["payload"] == "" for v in frame_vectors), "a zero-length payload"
    sizes = {v["message"]: max(len(w["payload"]) // 2 for w in frame_vectors if w["message"] == v["message"])
             for v in frame_vectors}
    assert all(sizes[n] == MESSAGES_BY_NAME[n].SIZE for n in sizes), "every message at full length"
    assert max(sizes.values()) == 226 and 226 <= MAX_PAYLOAD
    # zeros inside the frame that COBS must escape (raw frame has zero bytes, wire has none)
    assert sum(bytes.fromhex(v["wire"])[1:-1].count(0) == 0 and
               cobs_decode(bytes.fromhex(v["wire"])[1:-1]).count(0) > 3 for v in frame_vectors) > 20
    assert any(len(bytes.fromhex(v["decoded"])) >= 508 and 0 not in bytes.fromhex(v["decoded"])[:508]
               for v in cobs_vectors), "runs of 254+ non-zero bytes"


def test_python_decodes_and_reencodes_every_vector(frame_vectors: list[dict[str, Any]]) -> None:
    for v in frame_vectors:
        wire = bytes.fromhex(v["wire"])
        frame = decode_frame(wire)
        cls = MESSAGES_BY_NAME[v["message"]]
        assert (frame.msg_id, frame.seq, frame.version) == (v["msg_id"], v["seq"], v["version"]), v["name"]
        assert frame.message == from_json(cls, v["fields"]), v["name"]
        assert frame.payload.hex() == v["payload"]
        assert encode_frame(frame.message, frame.seq) == wire, v["name"]


def test_c_decodes_and_reencodes_every_vector(c_driver: CDriver, frame_vectors: list[dict[str, Any]]) -> None:
    for v in frame_vectors:
        wire = bytes.fromhex(v["wire"])
        cls = MESSAGES_BY_NAME[v["message"]]
        frames, reencoded, stats = c_driver.decode(wire)
        assert stats["frames_ok"] == 1 and stats["bytes_dropped"] == 0, v["name"]
        version, seq, name, fields = frames[0]
        assert (version, seq, name) == (v["version"], v["seq"], v["message"])
        assert fields == flat_fields(from_json(cls, v["fields"])), v["name"]
        assert reencoded == [wire], v["name"]
        built, _, _ = c_driver.encode(name, seq, fields)
        assert built == wire, v["name"]


def test_vectors_follow_the_readme_layout(frame_vectors: list[dict[str, Any]]) -> None:
    for v in frame_vectors:
        wire = bytes.fromhex(v["wire"])
        assert wire[0] == 0 and wire[-1] == 0 and 0 not in wire[1:-1], "0x00, COBS, 0x00"
        raw = cobs_decode_reference(wire[1:-1])
        version, seq, msg_id, length = raw[:4]
        assert (version, seq, msg_id) == (v["version"], v["seq"], v["msg_id"])
        assert length == len(raw) - 8 and raw[4:4 + length].hex() == v["payload"]
        assert not raw[4:4 + length].endswith(b"\x00"), "payloads are sent trimmed"
        crc_extra = MESSAGES[msg_id].CRC_EXTRA
        assert struct.unpack("<I", raw[-4:])[0] == crc32c_bitwise(raw[:-4] + struct.pack("<I", crc_extra))
        assert len(wire) == len(raw) + 3, "frames fit one COBS block: one byte of overhead, two delimiters"


def test_cobs_vectors_both_sides(c_driver: CDriver, cobs_vectors: list[dict[str, Any]]) -> None:
    for v in cobs_vectors:
        decoded, encoded = bytes.fromhex(v["decoded"]), bytes.fromhex(v["encoded"])
        assert cobs_encode(decoded) == encoded and cobs_decode(encoded) == decoded, v["name"]
        assert cobs_decode_reference(encoded) == decoded
        assert c_driver.call("C " + decoded.hex()) == ["C " + encoded.hex()], v["name"]
        assert c_driver.call("U " + encoded.hex()) == ["U " + decoded.hex()], v["name"]
    # the classic examples (Cheshire & Baker's scheme as commonly published)
    assert cobs_encode(bytes(range(1, 255))) == b"\xff" + bytes(range(1, 255))
    assert cobs_encode(b"\x00" + bytes(range(1, 255))) == b"\x01\xff" + bytes(range(1, 255))
    assert cobs_encode(bytes(range(1, 256))) == b"\xff" + bytes(range(1, 255)) + b"\x02\xff"


def test_stream_vectors_both_sides(c_driver: CDriver, stream_vectors: list[dict[str, Any]]) -> None:
    for v in stream_vectors:
        data = bytes.fromhex(v["stream"])
        dec = FrameDecoder()
        got = dec.feed(data)
        assert {k: getattr(dec.stats, k) for k in v["stats"]} == v["stats"], v["name"]
        assert len(got) == len(v["frames"])
        frames, reencoded, stats = c_driver.decode(data)
        assert stats == v["stats"], v["name"]
        assert [f[2] for f in frames] == [g.message.NAME for g in got], v["name"]
        for wire_hex, again in zip(v["frames"], reencoded):
            if not wire_hex.startswith("version:"):
                assert again.hex() == wire_hex, v["name"]


def test_readme_example_frame() -> None:
    from wmrfil.protocol import Estop
    wire = encode_frame(Estop(), 0)
    assert wire == bytes.fromhex("00 02 02 02 10 05 55 A3 D9 2E 00")
    assert cobs_decode(wire[1:-1]) == bytes.fromhex("02 00 10 00 55 A3 D9 2E")


def test_vectors_are_current(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import subprocess
    import sys
    from proto_helpers import ROOT, VECTORS
    subprocess.run([sys.executable, str(VECTORS / "make_vectors.py"), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    stale = [name for name in ("frames.json", "cobs.json", "streams.json")
             if (tmp_path / name).read_text() != (VECTORS / name).read_text()]
    assert not stale, f"vectors out of date with protocol/wmr.toml: run protocol/vectors/make_vectors.py ({stale})"
    assert sorted(p.name for p in (tmp_path / "corpus").iterdir()) == sorted(p.name for p in (VECTORS / "corpus").iterdir())
