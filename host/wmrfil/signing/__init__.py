"""The signed link (docs/security.md): the MAC and freshness rules shared with firmware/crypto
(mac.py), the key files (keyfile.py), the robot's stored key block (key_block.py)."""
from .keyfile import KEY_SIZE, KeyFileError, load_key, new_key_file
from .mac import (TAG_SIZE, TRAILER_SIZE, Signer, Verdict, Verifier, sign_frame, split_trailer, tag,
                  timestamp)

__all__ = ["KEY_SIZE", "KeyFileError", "load_key", "new_key_file", "TAG_SIZE", "TRAILER_SIZE", "Signer",
           "Verdict", "Verifier", "sign_frame", "split_trailer", "tag", "timestamp"]
