"""The robot's key storage (native build, `--params FILE`, under ASan/UBSan): the key block after
the parameter image in the one persistent record; every boot that finds a key steps its epoch
and writes it back, keeping key and parameters; no key, no write; a record from before the key
block (parameters only) is not rewritten; the epoch stops at its last value."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from wmrfil.protocol import PARAMS
from wmrfil.signing.key_block import SIZE as KEY_BLOCK_SIZE
from wmrfil.signing.key_block import KeyBlock

FIRMWARE = Path(__file__).resolve().parents[2] / "firmware"
PARAM_IMAGE_SIZE = 4 + 1 + 5 * len(PARAMS) + 4  # app/control/param_store.h
KEY = bytes(range(100, 132))


@pytest.fixture(scope="module")
def native(tmp_path_factory: pytest.TempPathFactory) -> Path:
    build = tmp_path_factory.mktemp("keystore") / "build"
    proc = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "native", "SANITIZE=1", f"BUILD={build}"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return build / "native-san" / "wmr-native"


def boot(native: Path, record: Path) -> None:
    """One boot with no link and no emulator: the firmware loads the record and exits."""
    proc = subprocess.run([str(native), "--link", "none", "--hil", "none", "--params", str(record),
                           "--no-watchdog"], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr


def test_each_boot_with_a_key_steps_the_epoch_and_keeps_key_and_parameters(native: Path, tmp_path: Path) -> None:
    record = tmp_path / "params.bin"
    record.write_bytes(b"\xff" * PARAM_IMAGE_SIZE + KeyBlock(KEY, 7).encode())  # erased parameters, a key
    boot(native, record)
    first = record.read_bytes()
    assert len(first) == PARAM_IMAGE_SIZE + KEY_BLOCK_SIZE
    assert first[:4] == b"WMRP"  # the defaults, written with the key block
    assert KeyBlock.decode(first[PARAM_IMAGE_SIZE:]) == KeyBlock(KEY, 8)
    for epoch in (9, 10):
        boot(native, record)
        now = record.read_bytes()
        assert now[:PARAM_IMAGE_SIZE] == first[:PARAM_IMAGE_SIZE]
        assert KeyBlock.decode(now[PARAM_IMAGE_SIZE:]) == KeyBlock(KEY, epoch)


def test_no_key_no_write_and_old_records_still_load(native: Path, tmp_path: Path) -> None:
    record = tmp_path / "params.bin"
    record.write_bytes(b"\xff" * PARAM_IMAGE_SIZE + KeyBlock(None, 3).encode())
    before = record.stat().st_mtime_ns, record.read_bytes()
    boot(native, record)
    assert (record.stat().st_mtime_ns, record.read_bytes()) == before
    legacy = tmp_path / "legacy.bin"
    legacy.write_bytes(first_param_image(native, tmp_path))  # parameters only, as older firmware wrote
    boot(native, legacy)
    assert len(legacy.read_bytes()) == PARAM_IMAGE_SIZE  # read, nothing to step, not rewritten


def first_param_image(native: Path, tmp_path: Path) -> bytes:
    scratch = tmp_path / "scratch.bin"
    scratch.write_bytes(b"\xff" * PARAM_IMAGE_SIZE + KeyBlock(KEY, 0).encode())
    boot(native, scratch)
    return scratch.read_bytes()[:PARAM_IMAGE_SIZE]


def test_the_last_epoch_is_kept_not_wrapped(native: Path, tmp_path: Path) -> None:
    record = tmp_path / "params.bin"
    record.write_bytes(b"\xff" * PARAM_IMAGE_SIZE + KeyBlock(KEY, 0xFFFE).encode())
    boot(native, record)
    assert KeyBlock.decode(record.read_bytes()[PARAM_IMAGE_SIZE:]) == KeyBlock(KEY, 0xFFFF)
    boot(native, record)
    assert KeyBlock.decode(record.read_bytes()[PARAM_IMAGE_SIZE:]) == KeyBlock(KEY, 0xFFFF)
