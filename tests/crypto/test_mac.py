"""firmware/crypto against Python's hashlib and host/wmrfil/signing (two implementations of one
rule): BLAKE2s on random keys, lengths, digest sizes and personalisations; the link's tag; the
verifier's verdicts on a random mix of real, forged, replayed and old-epoch frames. Plus the C
unit tests (make test), forgeries at volume, and a short libFuzzer run."""
from __future__ import annotations

import hashlib
import random
import re
import subprocess
from pathlib import Path
from typing import Iterator

import pytest

from wmrfil.signing import Signer, Verdict, Verifier, sign_frame, split_trailer, tag, timestamp

CRYPTO = Path(__file__).resolve().parents[2] / "firmware" / "crypto"


def _make(build: Path, *targets: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(["make", "-s", "-C", str(CRYPTO), *targets, f"BUILD={build}"], capture_output=True,
                          text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


@pytest.fixture(scope="module")
def build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("crypto_build")


class Driver:
    def __init__(self, path: Path) -> None:
        self.proc = subprocess.Popen([str(path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask_many(self, lines: list[str], batch: int = 20) -> list[str]:
        """Answers in order; a few lines at a time, so neither pipe fills while the other waits."""
        assert self.proc.stdin is not None and self.proc.stdout is not None
        answers = []
        for at in range(0, len(lines), batch):
            part = lines[at:at + batch]
            self.proc.stdin.write("".join(line + "\n" for line in part))
            self.proc.stdin.flush()
            answers += [self.proc.stdout.readline().strip() for _ in part]
        return answers

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        assert self.proc.wait(timeout=30) == 0


@pytest.fixture(scope="module")
def driver(build: Path) -> Iterator[Driver]:
    _make(build, "driver")
    d = Driver(build / "crypto_driver")
    yield d
    d.close()


def _hex(b: bytes) -> str:
    return b.hex() if b else "-"


def test_make_test_units_arm_cppcheck(build: Path) -> None:
    out = _make(build, "test").stdout
    assert re.search(r"crypto unit tests: \d+ checks, 0 failed", out), out
    assert "arm-none-eabi-gcc: all crypto sources build with -Werror" in out
    assert "cppcheck: clean" in out


def test_blake2s_matches_hashlib_on_random_inputs(driver: Driver) -> None:
    rng = random.Random(15)
    cases, want = [], []
    for i in range(3000):
        outlen = rng.randint(1, 32)
        key = rng.randbytes(rng.randint(0, 32))
        person = rng.randbytes(8) if rng.random() < 0.5 else b""
        msg = rng.randbytes(rng.choice([0, 1, 55, 63, 64, 65, 127, 128, 129, rng.randint(0, 700)]))
        chunk = rng.choice([0, 1, 7, 64, rng.randint(1, 200)])
        prekey = bool(key) and bool(msg) and i % 2 == 0
        cases.append(f"{'P' if prekey else 'H'} {outlen} {_hex(key)} {_hex(person)} {chunk} {_hex(msg)}")
        want.append(hashlib.blake2s(msg, digest_size=outlen, key=key, person=person).hexdigest())
    assert driver.ask_many(cases) == want


def test_link_tag_matches_python(driver: Driver) -> None:
    rng = random.Random(16)
    cases, want = [], []
    for _ in range(1000):
        key, frame = rng.randbytes(32), rng.randbytes(rng.randint(8, 248))
        link, ts = rng.randrange(256), rng.randrange(1 << 48)
        cases.append(f"T {key.hex()} {link} {ts} {frame.hex()}")
        want.append(tag(key, frame, link, ts).hex())
    assert driver.ask_many(cases) == want
    # and the tag is BLAKE2s as documented, computed here without the module
    key, frame = bytes(range(32)), bytes(8)
    direct = hashlib.blake2s(frame + bytes([3]) + (5).to_bytes(6, "little"), key=key, digest_size=6,
                             person=b"wmr-sig1").digest()
    assert tag(key, frame, 3, 5) == direct


def test_verifier_verdicts_match_python(driver: Driver) -> None:
    """A random session: real frames on several links, forgeries, replays, old epochs, a fifth link."""
    rng = random.Random(17)
    key, epoch = rng.randbytes(32), 41
    py = Verifier(key, epoch)
    signers = {link: Signer(key, epoch, link) for link in (0, 1, 2, 3, 9)}
    sent: list[bytes] = []
    lines = [f"K {key.hex()} {epoch}"]
    want = ["ok"]
    for _ in range(3000):
        frame = rng.randbytes(rng.randint(8, 60))
        roll = rng.random()
        link = rng.choice([0, 0, 0, 1, 2, 3, 9])
        if roll < 0.5:
            signed = signers[link].sign(frame)
        elif roll < 0.65 and sent:
            signed = rng.choice(sent)                                      # replay
        elif roll < 0.75:
            signed = sign_frame(key, frame, link, timestamp(epoch - 1, 10**6))  # older boot
        elif roll < 0.85:
            signed = sign_frame(rng.randbytes(32), frame, link, timestamp(epoch, 10**6))  # wrong key
        else:
            good = bytearray(signers[link].sign(frame))
            good[rng.randrange(len(good))] ^= 1 << rng.randrange(8)            # a bit flipped
            signed = bytes(good)
        sent.append(signed)
        body, trailer = split_trailer(signed)
        lines.append(f"V {body.hex()} {trailer.hex()}")
        want.append(str(int(py.verify(body, trailer))))
    lines.append("S")
    c = {Verdict.ACCEPTED: "accepted", Verdict.BAD_TAG: "bad_tag", Verdict.OLD_EPOCH: "old_epoch",
         Verdict.REPLAYED: "replayed", Verdict.NO_LINK_SLOT: "no_link_slot"}
    want.append(" ".join(f"{c[v]}={py.counts[v]}" for v in Verdict))
    assert driver.ask_many(lines) == want
    # every kind of verdict happened, so the comparison covered them all
    assert all(py.counts[v] > 0 for v in Verdict), py.counts


def test_million_forgeries_none_accepted(build: Path) -> None:
    """1e6 forged or replayed frames (125,000 of each of 8 kinds) against the C verifier, with the
    real host's frames in between: every forgery refused, every real frame accepted."""
    _make(build, "forge")
    out = subprocess.run([str(build / "forge_test"), "125000", "15"], capture_output=True, text=True,
                         check=True, timeout=300).stdout
    rows = {parts[0]: (int(parts[1]), int(parts[2])) for parts in (line.split() for line in out.splitlines())
            if len(parts) == 3}
    kinds = ("random_tag", "wrong_key", "flip_frame", "flip_timestamp", "flip_tag", "flip_link", "replay",
             "old_epoch")
    assert sum(rows[k][0] for k in kinds) == 1_000_000
    assert all(rows[k][1] == 0 for k in kinds), rows
    valid_sent, valid_accepted = rows["valid"]
    assert valid_sent >= 1_000_000 and valid_accepted == valid_sent


def test_fuzz_verifier_briefly(build: Path, libfuzzer_missing: str | None) -> None:
    if libfuzzer_missing:
        pytest.skip(libfuzzer_missing)
    proc = subprocess.run(["make", "-s", "-C", str(CRYPTO), "fuzz", f"BUILD={build}", "FUZZ_SECONDS=3"],
                          capture_output=True, text=True, timeout=180)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log[-3000:]
    assert "ERROR:" not in log and "deadly signal" not in log
    runs = re.search(r"Done (\d+) runs in (\d+) second", log)
    assert runs is not None and int(runs.group(1)) > 1000, log[-2000:]


def test_link_auth_twin_follows_the_c_rules() -> None:
    """The cases of firmware/crypto/tests/test_crypto.c's test_link_auth, on the Python twin."""
    from wmrfil.signing.key_block import KeyBlock
    from wmrfil.signing.link_auth import AuthResult, LinkAuth
    key, raw = bytes(3 * i + 1 for i in range(32)), bytes([1, 5, 0x11, 0, 0xAA, 0xBB, 0xCC, 0xDD])
    keyless = LinkAuth(KeyBlock(None, 0), fresh_epoch=False)
    signed = split_trailer(sign_frame(key, raw, 0, timestamp(0, 1)))[1]
    assert keyless.check(True, raw, None) == AuthResult.PASS
    assert keyless.check(True, raw, signed) == AuthResult.DROP_BAD
    a = LinkAuth(KeyBlock(key, 5), fresh_epoch=True)
    assert a.check(True, raw, None) == AuthResult.DROP_UNSIGNED
    assert a.check(False, raw, None) == AuthResult.PASS
    assert a.check(True, raw, signed) == AuthResult.DROP_REPLAY  # epoch 0, robot at 5
    good = split_trailer(sign_frame(key, raw, 0, timestamp(5, 1)))[1]
    assert a.check(True, raw, good) == AuthResult.PASS
    assert a.check(True, raw, good) == AuthResult.DROP_REPLAY
    assert a.check(True, raw[:5] + bytes([raw[5] ^ 1]) + raw[6:], good) == AuthResult.DROP_BAD
    assert a.dropped() == 4
    locked = LinkAuth(KeyBlock(key, 5), fresh_epoch=False)
    assert locked.check(True, raw, split_trailer(sign_frame(key, raw, 0, timestamp(5, 9)))[1]) == AuthResult.DROP_LOCKED
    t0 = 0xFFFFFF00
    assert a.notice(t0) and not a.notice(t0 + 1) and not a.notice(t0 + 999) and a.notice(t0 + 1000)
    assert sum(a.notice(t0 + 2000 + t) for t in range(10_000)) == 10


def test_provisioning_twin_follows_the_c_rules() -> None:
    """The cases of test_crypto.c's test_provision on the Python twin."""
    from wmrfil.signing.key_block import KeyBlock
    from wmrfil.signing.link_auth import AuthResult, LinkAuth, ProvisionResult
    k1, k2, raw = bytes(range(1, 33)), bytes(200 - i for i in range(32)), bytes([1, 2, 0x11, 0, 1, 2, 3, 4])
    a = LinkAuth(KeyBlock(None, 0), fresh_epoch=False)
    assert a.provision(k1, at_rest=False, signed_ok=False) == ProvisionResult.MOVING and a.block.key is None
    assert a.provision(bytes(32), at_rest=True, signed_ok=False) == ProvisionResult.WEAK_KEY
    assert a.provision(k1, at_rest=True, signed_ok=False) == ProvisionResult.DONE and a.block == KeyBlock(k1, 0)
    assert a.check(True, raw, None) == AuthResult.DROP_UNSIGNED
    assert a.check(True, raw, split_trailer(sign_frame(k1, raw, 0, timestamp(0, 1)))[1]) == AuthResult.PASS
    assert a.provision(k2, at_rest=True, signed_ok=False) == ProvisionResult.UNSIGNED and a.block.key == k1
    assert a.provision(k2, at_rest=False, signed_ok=True) == ProvisionResult.MOVING
    assert a.provision(k2, at_rest=True, signed_ok=True) == ProvisionResult.DONE and a.block == KeyBlock(k2, 0)
    assert a.check(True, raw, split_trailer(sign_frame(k1, raw, 0, timestamp(0, 2)))[1]) == AuthResult.DROP_BAD
    assert a.counts[AuthResult.DROP_UNSIGNED] == 1 and a.counts[AuthResult.DROP_BAD] == 1
    assert a.provision(None, at_rest=True, signed_ok=True) == ProvisionResult.DONE and a.block.key is None
    assert a.check(True, raw, None) == AuthResult.PASS
