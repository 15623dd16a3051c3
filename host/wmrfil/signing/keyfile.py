"""Link key files: 32 random bytes, mode 0600, never printed (docs/security.md).

A key file that others can read, or that is not exactly KEY_SIZE bytes, is refused with a
KeyFileError naming the problem (host-tool prints it on one line and exits 2)."""
from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

from ..errors import WmrError

KEY_SIZE = 32


class KeyFileError(WmrError):
    """A key file that is missing, too open or of the wrong size."""


def default_key_path() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "wmr-fil" / "link.key"


def new_key_file(path: Path) -> Path:
    """Write a fresh key to path (which must not exist) with mode 0600; returns the path."""
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise KeyFileError(f"{path} exists; a key is never overwritten (remove it first to replace it)") from None
    with os.fdopen(fd, "wb") as f:
        os.fchmod(f.fileno(), 0o600)  # whatever the umask
        f.write(secrets.token_bytes(KEY_SIZE))
    return path


def load_key(path: Path) -> bytes:
    """The key in path, after checking it is a regular file only its owner can read, of KEY_SIZE bytes."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise KeyFileError(f"key file {path} does not exist (make one with `host-tool keys new --out {path}`)") from None
    if not stat.S_ISREG(st.st_mode):
        raise KeyFileError(f"key file {path} is not a regular file")
    if st.st_mode & 0o077:
        raise KeyFileError(f"key file {path} has mode {stat.S_IMODE(st.st_mode):04o}: others may read it "
                           f"(chmod 600 {path}, and rotate the key if anyone could have copied it)")
    if st.st_size != KEY_SIZE:
        raise KeyFileError(f"key file {path} has {st.st_size} bytes, a key has {KEY_SIZE}")
    key = path.read_bytes()
    if len(key) != KEY_SIZE:
        raise KeyFileError(f"key file {path} changed while being read")
    return key


def key_for_link(path: str | None) -> bytes | None:
    """The key `--key FILE` names, checked (None without --key)."""
    return None if path is None else load_key(Path(path))
