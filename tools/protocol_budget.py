#!/usr/bin/env python3
"""Measured figures of the wire protocol, for protocol/README.md.

    PYTHONPATH=host python3 tools/protocol_budget.py            link budget (instant)
    ... --residual 1000000 --ber 1000000 --fuzz 30              also run the C measurement tools

The link budget encodes real frames with the codec and counts their bytes; the C tools are
built by firmware/proto/Makefile (make residual / ber / fuzz).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "host"))

from wmrfil.protocol.messages import CONTROL_PERIOD_S, CONTROL_RATE_HZ, HEARTBEAT_MAX_S  # noqa: E402
from wmrfil.protocol import (  # noqa: E402
    Heartbeat,
    HostHeartbeat,
    Mode,
    Telemetry,
    VelocityCmd,
    encode_frame,
)
from wmrfil.protocol.framing import CRC_SIZE, HEADER_SIZE  # noqa: E402

UART_BYTES_PER_S = 115200 / 10  # 8N1: 10 bits per byte
MAVLINK2_OVERHEAD = 12          # 10 bytes of header (with the magic byte) + 2 bytes of CRC


def typical_telemetry(i: int) -> Telemetry:
    t = CONTROL_PERIOD_S * i
    return Telemetry(time_ms=round(1000 * t), x_c=math.cos(t), y_c=math.sin(t), psi=t % 3.1, x_ref=math.cos(t) + 0.01,
                     y_ref=math.sin(t) - 0.02, psi_ref=(t + 0.05) % 3.1, u_cmd=0.3, w_cmd=0.31,
                     wheel_l=5.4, wheel_r=6.6, kx=0.12, ky=0.11, beta_norm=1.3,
                     mrac_error=0.02, step_time_us=180 + i % 7, fault_flags=0, mode=Mode.TRACK)


def link_budget(telemetry_hz: float, heartbeat_hz: float, teleop_hz: float) -> list[str]:
    tel = [encode_frame(typical_telemetry(i), i & 0xFF) for i in range(100)]
    hb = [encode_frame(Heartbeat(uptime_ms=250 * i + 1, fault_flags=0, mode=Mode.TRACK), i & 0xFF)
          for i in range(100)]
    host_hb = [encode_frame(HostHeartbeat(uptime_ms=250 * i + 1, mode=Mode.TRACK), i & 0xFF) for i in range(100)]
    cmd = [encode_frame(VelocityCmd(u=0.2 + 0.001 * i, w=-0.1), i & 0xFF) for i in range(100)]
    mean = lambda frames: sum(map(len, frames)) / len(frames)  # noqa: E731
    tel_b, hb_b, host_hb_b, cmd_b = mean(tel), mean(hb), mean(host_hb), mean(cmd)
    up = telemetry_hz * tel_b + heartbeat_hz * hb_b
    down = heartbeat_hz * host_hb_b + teleop_hz * cmd_b
    overhead = HEADER_SIZE + CRC_SIZE + 1 + 2  # + COBS code byte + two delimiters (frames < 254 bytes)
    payload_tel = sum(len(typical_telemetry(i).encode()) for i in range(100)) / 100
    lines = [
        "| quantity | value |",
        "| --- | --- |",
        f"| TELEMETRY frame on the wire (payload {payload_tel:.0f} B) | {tel_b:.1f} B |",
        f"| HEARTBEAT frame on the wire | {hb_b:.1f} B |",
        f"| HOST_HEARTBEAT frame on the wire | {host_hb_b:.1f} B |",
        f"| VELOCITY_CMD frame on the wire | {cmd_b:.1f} B |",
        f"| firmware -> host: {telemetry_hz:g} Hz TELEMETRY + {heartbeat_hz:g} Hz HEARTBEAT | "
        f"{up:.0f} B/s = {100 * up / UART_BYTES_PER_S:.2f} % of 115200 baud 8N1 ({UART_BYTES_PER_S:.0f} B/s) |",
        f"| host -> firmware: {heartbeat_hz:g} Hz HOST_HEARTBEAT + {teleop_hz:g} Hz VELOCITY_CMD | "
        f"{down:.0f} B/s = {100 * down / UART_BYTES_PER_S:.2f} % |",
        f"| framing overhead per frame (header {HEADER_SIZE} + CRC {CRC_SIZE} + COBS 1 + delimiters 2) | "
        f"{overhead} B (MAVLink 2: {MAVLINK2_OVERHEAD} B, its start byte included, unsigned) |",
        f"| TELEMETRY as MAVLink 2 would carry it (same payload + 12) | {payload_tel + MAVLINK2_OVERHEAD:.0f} B "
        f"vs {tel_b:.1f} B here |",
    ]
    return lines


def build(target: str, build_dir: Path) -> None:
    subprocess.run(["make", "-s", "-C", str(ROOT / "firmware/proto"), target, f"BUILD={build_dir}"],
                   check=True)


def residual(build_dir: Path, trials: int) -> list[str]:
    build("residual", build_dir)
    rows = []
    for model in ("ber1e-3", "ber1e-2", "burst", "random", "raw-ber1e-2", "raw-random"):
        n = trials * (4 if model == "raw-random" else 1)
        out = subprocess.run([str(build_dir / "crc_residual"), str(n), "2026", model],
                             capture_output=True, text=True, check=True).stdout
        rows.append(json.loads(out))
    lines = ["| corruption model | trials | CRC-32C accepted | CRC-16 accepted | CRC-16 rate |",
             "| --- | --- | --- | --- | --- |"]
    total32 = bad32 = 0
    for r in rows:
        total32 += r["crc32c_trials"]
        bad32 += r["crc32c_accepted"]
        rate16 = r["crc16_accepted"] / r["crc16_trials"]
        lines.append(f"| {r['model']} | {r['crc32c_trials']:,} | {r['crc32c_accepted']} | "
                     f"{r['crc16_accepted']} | {rate16:.2e} |")
    bound = 3.0 / total32 if bad32 == 0 else float("nan")  # 95 % upper bound for 0 events
    lines.append("")
    lines.append(f"CRC-32C: {bad32} corrupted frames accepted in {total32:,} corrupted trials "
                 f"(95 % upper bound on the residual rate {bound:.1e}); mean frame "
                 f"{rows[0]['mean_wire_bytes']:.1f} B on the wire.")
    return lines


def ber(build_dir: Path, frames: int) -> list[str]:
    build("ber", build_dir)
    lines = []
    for rate in (1e-3, 1e-2):
        out = subprocess.run([str(build_dir / "ber_test"), str(frames), str(rate), "7"],
                             capture_output=True, text=True, check=True).stdout
        r = json.loads(out)
        lines.append(f"BER {rate:g}, {r['frames']:,} frames, {r['bits_flipped']:,} bits flipped: "
                     f"{r['accepted']:,} accepted ({r['corrupted_accepted']} corrupted), "
                     f"{r['predicted_exact']:,} untouched (must equal accepted), expected from the "
                     f"frame lengths {r['expected_ok']:,.1f} +- {r['expected_sd']:.1f}; dropped "
                     f"{r['frames'] - r['accepted']:,} (crc {r['crc_errors']:,}, malformed "
                     f"{r['malformed']:,}, unknown id {r['unknown_msg']:,}).")
    return lines


def fuzz(build_dir: Path, seconds: int) -> list[str]:
    result = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware/proto"), "fuzz",
                             f"BUILD={build_dir}", f"FUZZ_SECONDS={seconds}"],
                            capture_output=True, text=True)
    log = result.stdout + result.stderr
    runs = re.search(r"Done (\d+) runs in (\d+) second", log)
    eps = re.search(r"average_exec_per_sec:\s+(\d+)", log)
    units = re.search(r"new_units_added:\s+(\d+)", log)
    crashed = result.returncode != 0 or "ERROR:" in log
    if runs is None:
        return [f"fuzz: no libFuzzer summary (exit {result.returncode}): {log[-400:]}"]
    return [f"libFuzzer, {runs.group(2)} s: {int(runs.group(1)):,} runs, "
            f"{int(eps.group(1)) if eps else 0:,} exec/s, {units.group(1) if units else '?'} new corpus "
            f"units, findings: {'CRASH (see log)' if crashed else 'none'}."]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    # the definition's: TELEMETRY every control step, a heartbeat at the least every heartbeat_max_ms
    ap.add_argument("--telemetry-hz", type=float, default=float(CONTROL_RATE_HZ))
    ap.add_argument("--heartbeat-hz", type=float, default=1.0 / HEARTBEAT_MAX_S)
    ap.add_argument("--teleop-hz", type=float, default=float(CONTROL_RATE_HZ))
    ap.add_argument("--residual", type=int, default=0, help="trials per corruption model")
    ap.add_argument("--ber", type=int, default=0, help="frames for the bit-error runs")
    ap.add_argument("--fuzz", type=int, default=0, help="seconds of fuzzing")
    args = ap.parse_args()
    print("\n".join(link_budget(args.telemetry_hz, args.heartbeat_hz, args.teleop_hz)))
    with tempfile.TemporaryDirectory() as tmp:
        build_dir = Path(tmp)
        for flag, fn in ((args.residual, residual), (args.ber, ber), (args.fuzz, fuzz)):
            if flag:
                print()
                print("\n".join(fn(build_dir, flag)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
