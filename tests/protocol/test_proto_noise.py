"""Issue 12 defects 1 and 11 on the codecs: stray bytes between frames cost nothing (the leading
delimiter), and a signalling NaN goes through the Python codec bit for bit, as through the C."""

from __future__ import annotations

import random
import struct

from proto_helpers import CDriver

from wmrfil.protocol import FrameDecoder, HostHeartbeat, Mode, VelocityCmd, decode_frame, encode_frame


def _frames(n: int) -> list[bytes]:
    out = []
    for i in range(n):
        msg = VelocityCmd(u=0.01 * (i % 50), w=-0.2) if i % 2 else HostHeartbeat(uptime_ms=100 * i, mode=Mode.TRACK)
        out.append(encode_frame(msg, i & 0xFF))
    return out


def test_noise_between_frames_loses_no_frame(c_driver: CDriver) -> None:
    """Defect 1: one to three random bytes (0x00 among them) before every frame. Before the
    leading delimiter every noise byte glued onto the next frame and killed it (100 % loss here)."""
    rng = random.Random(12)
    frames = _frames(400)
    stream = b"".join(bytes(rng.randrange(256) for _ in range(rng.randint(1, 3))) + f for f in frames)
    got = FrameDecoder().feed(stream)
    assert [encode_frame(g.message, g.seq) for g in got] == frames
    c_frames, _, stats = c_driver.decode(stream)
    assert len(c_frames) == len(frames) and stats["frames_ok"] == len(frames)


def test_noise_inside_frames_loses_exactly_the_frames_it_hits() -> None:
    """Noise bytes inserted at random stream positions: a frame is lost exactly when a byte lands
    strictly inside it (between its two delimiters); the one after it always survives."""
    rng = random.Random(13)
    frames = _frames(600)
    pieces, hit = [], 0
    for f in frames:
        if rng.random() < 0.2:
            at = rng.randrange(1, len(f) - 1)  # inside: after the leading, before the trailing delimiter
            f = f[:at] + bytes([rng.randrange(1, 256)]) + f[at:]
            hit += 1
        elif rng.random() < 0.3:
            f = bytes([rng.randrange(256)]) + f  # between frames
        pieces.append(f)
    got = FrameDecoder().feed(b"".join(pieces))
    assert len(got) == len(frames) - hit
    assert hit > 80


def test_signalling_nan_is_reencoded_bit_for_bit(c_driver: CDriver) -> None:
    """Defect 11: the float32 -> float64 conversion quieted a signalling NaN (0x7F800001 came
    back as 0x7FC00001), so the Python re-encoding differed from the C's."""
    for bits in (0x7F800001, 0xFF800123, 0x7FA00000, 0x7FC00000, 0xFFFFFFFF, 0x7FBFFFFF):
        payload = struct.pack("<I", bits) + struct.pack("<f", 0.5)
        wire = encode_frame(VelocityCmd.decode(payload), 7)
        msg = decode_frame(wire).message
        assert msg.u != msg.u, "a NaN"
        assert msg.encode() == payload, hex(bits)
        assert encode_frame(msg, 7) == wire
        _, reencoded, stats = c_driver.decode(wire)
        assert stats["frames_ok"] == 1 and reencoded == [wire], hex(bits)
    # a NaN made in Python (quiet, 0x7FF8...) packs as the canonical quiet float32 NaN
    assert VelocityCmd(u=float("nan")).encode()[:4] == struct.pack("<I", 0x7FC00000)
