#!/usr/bin/env python3
"""Issue 15's forgery and replay figures, measured: the README's "Signed link" rows.

    .venv/bin/python tools/forgery_campaign.py [--emulator native|qemu] [--frames N] [--seed S]

An emulated robot with a link key; a valid host drives it and stops; then N forged commands (a
random tag, a wrong key, one bit flipped in payload, timestamp or tag with the CRC recomputed,
unsigned) and the recorded session again. Prints how many the robot accepted (ACKs), how many
it counted as rejected (TELEMETRY.link_rejected), the largest duty it answered on any tick and
how far the axle moved, and the wall time (with the machine's load: a shared machine's figure).
Exit status 1 if anything was accepted or the wheels were driven. tests/crypto/test_signed_link.py
runs the same at a small count."""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "host"))

from wmrfil.signing.campaign import run_campaign  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--emulator", "--target", dest="target", default="native", choices=["native", "qemu"])
    ap.add_argument("--frames", type=int, default=1_000_000, help="forged frames (default 1e6)")
    ap.add_argument("--seed", type=int, default=15)
    args = ap.parse_args()
    if args.frames < 6:
        ap.error("--frames must be at least 6 (one of each kind)")
    t0 = time.perf_counter()
    r = run_campaign(args.target, args.frames, args.seed)
    load = os.getloadavg()[0]
    print(r.summary())
    print(f"total {time.perf_counter() - t0:.1f} s including start-up and the session (load {load:.1f})")
    print("PASS: nothing accepted, the wheels never driven" if r.passed() else "FAIL")
    return 0 if r.passed() else 1


if __name__ == "__main__":
    sys.exit(main())
