"""Key files and `host-tool keys new` / `--key`: mode 0600, never printed, never overwritten; a key
file others can read, of the wrong size or missing exits 2 with one line naming the problem."""
from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from wmrfil.signing import KEY_SIZE, KeyFileError, load_key, new_key_file
from wmrfil.signing.key_block import KeyBlock


def host_tool(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "wmrfil", *args], capture_output=True, text=True, timeout=60,
                          cwd=cwd)


def test_keys_new_writes_a_private_random_key_and_never_prints_it(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "link.key"
    proc = host_tool("keys", "new", "--out", str(path))
    assert proc.returncode == 0, proc.stderr
    key = path.read_bytes()
    assert len(key) == KEY_SIZE and stat.S_IMODE(path.stat().st_mode) == 0o600
    assert key.hex() not in proc.stdout + proc.stderr and key.hex().upper() not in proc.stdout + proc.stderr
    other = tmp_path / "other.key"
    assert host_tool("keys", "new", "--out", str(other)).returncode == 0
    assert other.read_bytes() != key  # random, not derived from anything


def test_keys_new_under_a_loose_umask_is_still_0600(tmp_path: Path) -> None:
    old = os.umask(0)
    try:
        path = new_key_file(tmp_path / "k")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_keys_new_refuses_to_overwrite(tmp_path: Path) -> None:
    path = tmp_path / "k"
    path.write_bytes(b"precious")
    proc = host_tool("keys", "new", "--out", str(path))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "exists" in proc.stderr
    assert path.read_bytes() == b"precious"


@pytest.mark.parametrize("mode, size, words", [(0o644, 32, "mode 0644"), (0o640, 32, "mode 0640"),
                                               (0o600, 31, "31 bytes"), (0o600, 33, "33 bytes"),
                                               (0o600, 0, "0 bytes")])
def test_bad_key_files_exit_2_with_one_line(tmp_path: Path, mode: int, size: int, words: str) -> None:
    path = tmp_path / "k"
    path.write_bytes(os.urandom(size))
    path.chmod(mode)
    with pytest.raises(KeyFileError, match=words):
        load_key(path)
    # every command that takes --key reads it through keyfile.key_for_link, before it connects
    for cmd in (["params", "list"], ["teleop"], ["track", "circle"], ["identify", "run"], ["listen"], ["emulate"],
                ["track", "circle", "--emulator", "python"]):
        proc = host_tool(*cmd, "--key", str(path))
        assert proc.returncode == 2, (cmd, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0] and "Traceback" not in proc.stderr, (cmd, proc.stderr)


def test_missing_key_file_and_directory_exit_2(tmp_path: Path) -> None:
    for path in (tmp_path / "none", tmp_path):
        proc = host_tool("params", "list", "--key", str(path))
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_a_good_key_signs_and_is_never_printed(tmp_path: Path) -> None:
    """With --key and no --port the emulated robot gets the key at start, so the set goes signed."""
    path = new_key_file(tmp_path / "k")
    proc = host_tool("params", "set", "u_max", "0.3", "--key", str(path))
    assert proc.returncode == 0, proc.stderr
    assert path.read_bytes().hex() not in proc.stdout + proc.stderr


def test_key_block_layout_matches_the_c_one() -> None:
    """The C unit tests pin the same bytes: magic, format 1, flags, epoch LE, key, zlib CRC-32."""
    block = KeyBlock(bytes(range(0, 32 * 7, 7)), 0x1234).encode()
    assert len(block) == 44 and block[:8] == b"WMRK\x01\x01\x34\x12"
    assert KeyBlock.decode(block) == KeyBlock(bytes(range(0, 32 * 7, 7)), 0x1234)
    for bit in range(8 * len(block)):
        bad = bytearray(block)
        bad[bit // 8] ^= 1 << (bit % 8)
        assert KeyBlock.decode(bytes(bad)) is None
    assert KeyBlock.decode(KeyBlock(None, 3).encode()) == KeyBlock(None, 3)
