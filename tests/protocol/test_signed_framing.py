"""The signature trailer in the framing (docs/security.md): header | payload | trailer[13] | crc is a
signed frame, handed over with the bytes it signs; the C and Python decoders agree on which chunks
are signed frames, on the trailer bytes and on what they reject (a wrong length is malformed, a
damaged trailer a CRC error)."""

from __future__ import annotations

import random

from proto_helpers import CDriver

from wmrfil.protocol import FrameDecoder, RefPoses, RefSample, VelocityCmd, encode_frame
from wmrfil.protocol.cobs import cobs_encode
from wmrfil.protocol.wire import FRAME_RAW_MAX, TRAILER_SIZE
from wmrfil.signing import Signer, Verdict, Verifier, split_trailer

KEY = bytes(range(1, 33))


def _raw(wire: bytes) -> bytes:
    from wmrfil.protocol.cobs import cobs_decode
    return cobs_decode(wire.strip(b"\x00"))


def test_signed_frames_decode_with_their_trailer_in_c_and_python(c_driver: CDriver) -> None:
    signer = Signer(KEY, epoch=3, link_id=1)
    msgs = [VelocityCmd(u=0.125 * (i % 4), w=-0.25) for i in range(20)]  # exact in f32
    wires = [encode_frame(m, i, signer.sign if i % 2 else None) for i, m in enumerate(msgs)]
    stream = b"".join(wires)
    got = FrameDecoder().feed(stream)
    assert [g.message for g in got] == msgs
    frames, _, stats, trailers = c_driver.decode_signed(stream)
    assert stats["frames_ok"] == 20 and stats["bytes_dropped"] == 0
    verifier = Verifier(KEY, epoch=3)
    for i, (wire, g) in enumerate(zip(wires, got)):
        if i % 2:
            body, trailer = split_trailer(_raw(wire)[:-4])
            assert g.body == body and g.trailer == trailer == trailers[i]
            assert verifier.verify(g.body, g.trailer) == Verdict.ACCEPTED
        else:
            assert g.trailer is None and i not in trailers and g.body == _raw(wire)[:-4]


def test_the_largest_signed_message_fits_and_other_lengths_are_malformed(c_driver: CDriver) -> None:
    signer = Signer(KEY, epoch=0)
    full = RefPoses(first_index=0, count=11, samples=tuple(RefSample(0.1 * i, 1.0, 1.0, 1.0, 1.0) for i in range(11)))
    big = encode_frame(full, 1, signer.sign)
    assert len(_raw(big)) == 4 + RefPoses.SIZE + 4 + TRAILER_SIZE <= FRAME_RAW_MAX
    raw = _raw(encode_frame(VelocityCmd(u=0.1, w=0.0), 2))
    rng = random.Random(15)
    # a whole frame and a tail: of the trailer's length, a CRC error (the frame's CRC is not the
    # last 4 bytes any more); of any other, malformed
    bad = [b"\x00" + cobs_encode(raw + bytes(rng.randrange(1, 256) for _ in range(n))) + b"\x00"
           for n in (1, TRAILER_SIZE - 1, TRAILER_SIZE, TRAILER_SIZE + 1)]
    damaged = bytearray(_raw(encode_frame(VelocityCmd(u=0.1, w=0.0), 3, signer.sign)))
    damaged[-6] ^= 0x01  # a bit of the tag
    stream = big + b"".join(bad) + b"\x00" + cobs_encode(bytes(damaged)) + b"\x00"
    py = FrameDecoder()
    assert len(py.feed(stream)) == 1 and py.stats.malformed == 3 and py.stats.crc_errors == 2
    frames, _, stats, trailers = c_driver.decode_signed(stream)
    assert len(frames) == 1 and stats["malformed"] == 3 and stats["crc_errors"] == 2 and 0 in trailers


def test_the_framing_and_the_signer_agree_on_the_trailer() -> None:
    """The definition's signature_trailer (framing) is the signer's link_id + timestamp + tag."""
    from wmrfil.protocol.messages import SIGNATURE_TRAILER_SIZE
    from wmrfil.signing import TRAILER_SIZE as SIGNER_TRAILER
    assert TRAILER_SIZE == SIGNATURE_TRAILER_SIZE == SIGNER_TRAILER == 13


def test_a_peer_of_the_version_before_signing_is_told_what_changed() -> None:
    import pytest
    from wmrfil.protocol import ProtocolError, Version, check_version
    from wmrfil.protocol.messages import DEFINITION_HASH, PROTOCOL_VERSION
    assert PROTOCOL_VERSION == 2
    with pytest.raises(ProtocolError, match=r"speaks wmr protocol v1 .*\(v2 added signed frames"):
        check_version(Version(protocol_version=1, definition_hash=DEFINITION_HASH ^ 1, build_id="old"))
    check_version(Version(protocol_version=PROTOCOL_VERSION, definition_hash=DEFINITION_HASH, build_id="new"))
