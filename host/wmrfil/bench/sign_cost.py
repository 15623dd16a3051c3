"""Cost of the signed link's verification (firmware/app/signbench): instructions per verified
frame on the STM32F405 image under QEMU -icount shift=0 and ns natively, for a VELOCITY_CMD-sized
frame and the largest signed message (REF_POSES), a forged frame, signing, and MAVLink 2's
truncated SHA-256 on the same frames as the baseline; the flash the MAC code takes in that image
(make size-report). Built into a temporary folder, like firmware_cost."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .firmware_cost import ICOUNT_NS_PER_INSN, STM32_HZ, BenchError, run_native, run_qemu

SIGN_LINE = re.compile(
    rb"signbench runs=(\d+) cycles_hz=(\d+) verify_cmd_mean=(\d+) verify_cmd_max=(\d+) verify_ref_mean=(\d+) "
    rb"forged_cmd_mean=(\d+) sign_cmd_mean=(\d+) sha_cmd_mean=(\d+) sha_ref_mean=(\d+) accepted=(\d+) "
    rb"refused=(\d+) checksum=(\d+)\r?\n")
SIGN_KEYS = ("runs", "hz", "verify_cmd", "verify_cmd_max", "verify_ref", "forged_cmd", "sign_cmd", "sha_cmd",
             "sha_ref", "accepted", "refused", "checksum")
COST_KEYS = ("verify_cmd", "verify_cmd_max", "verify_ref", "forged_cmd", "sign_cmd", "sha_cmd", "sha_ref")


def parse_sign_line(out: bytes, where: str) -> dict[str, int]:
    m = SIGN_LINE.search(out)
    if not m:
        raise BenchError(f"signbench on {where} printed no result line: {out[-200:]!r}")
    return dict(zip(SIGN_KEYS, map(int, m.groups())))


@dataclass(frozen=True)
class SignCost:
    instructions: dict[str, float]  # COST_KEYS -> instructions, STM32 image under QEMU -icount
    native_ns: dict[str, float]     # COST_KEYS -> ns, native build
    accepted: int                   # real frames accepted (2 per run)
    refused: int                    # forged and replayed frames refused (2 per run)
    runs: int
    mac_flash: int                  # bytes of crypto/ in the signbench image
    checksums_agree: bool


def _make(fw: Path, build: Path, target: str) -> None:
    proc = subprocess.run(["make", "-s", "-j2", "-C", str(fw), target, "APP=signbench", "HIL=1", f"BUILD={build}"],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
        raise BenchError(f"building signbench ({target}) failed: {tail}")


def crypto_flash(fw: Path, build: Path) -> int:
    proc = subprocess.run(["make", "-s", "-C", str(fw), "size-report", "APP=signbench", "HIL=1", "JSON=1",
                           f"BUILD={build}"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise BenchError(f"make size-report APP=signbench failed: {(proc.stderr or proc.stdout).strip()[-300:]}")
    modules = json.loads(proc.stdout[proc.stdout.find("{"):])["modules"]
    return sum(use.get("flash", 0) for name, use in modules.items() if name.startswith("crypto/"))


def measure_signing(fw: Path, tmp: Path) -> SignCost:
    build = tmp / "signbench" / "build"  # size_by_module names modules by the path after "build/"
    for target in ("native", "stm32f4"):
        _make(fw, build, target)
    nat = run_native(build / "native-signbench" / "wmr-native", parse_sign_line)
    arm = run_qemu(build / "stm32f4-hil-signbench" / "wmr.elf", parse=parse_sign_line)
    if arm["hz"] != STM32_HZ:
        raise BenchError(f"the STM32 image counts at {arm['hz']} Hz, not QEMU's {STM32_HZ}")
    counts_per_insn = STM32_HZ * ICOUNT_NS_PER_INSN * 1e-9
    return SignCost({k: arm[k] / counts_per_insn for k in COST_KEYS},
                    {k: float(nat[k]) for k in COST_KEYS}, arm["accepted"], arm["refused"], arm["runs"],
                    crypto_flash(fw, build), arm["checksum"] == nat["checksum"])


# The generated codec's functions for the messages only the signed link uses (protocol/wmr.toml).
SIGNING_MESSAGES = ("link_status", "key_set", "unsigned_ok")


@dataclass(frozen=True)
class SignedImage:
    """What the signed link adds to the robot image (APP=control, HIL=0): the MAC and gate
    (crypto/, from the linker map), how the app calls it (app/control/link_gate.c, by the line table) and the codec of
    its messages (LINK_STATUS*, KEY_SET, wmr_msg_unsigned_ok; symbols of the ELF). Not counted: a few
    dozen bytes elsewhere (app_main's calls, TELEMETRY.link_rejected, the decoder's trailer check)."""
    crypto: int
    gate: int
    codec: int

    @property
    def total(self) -> int:
        return self.crypto + self.gate + self.codec


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise BenchError(f"{name} is not installed (run tools/bootstrap)")
    return path


def signed_image(fw: Path, modules: dict[str, dict[str, int]]) -> SignedImage:
    build = fw / "build" / "stm32f4"
    crypto = sum(use.get("flash", 0) for name, use in modules.items() if name.startswith("crypto/"))
    # the image is linked with LTO: the gate is what the line table puts in link_gate.c (code the
    # optimiser inlined into app_main is not counted), the codec its messages' symbols
    nm = subprocess.run([_tool("arm-none-eabi-nm"), "-S", "-l", "--defined-only", str(build / "wmr.elf")],
                        capture_output=True, text=True, check=True).stdout
    rows = [line.split() for line in nm.splitlines()]  # an address once: identical functions are folded
    gate = sum({p[0]: int(p[1], 16) for p in rows
                if len(p) == 5 and p[2] in "tT" and p[4].rsplit(":", 1)[0].endswith("app/control/link_gate.c")}.values())
    codec = sum({p[0]: int(p[1], 16) for p in rows
                 if len(p) >= 4 and p[3].startswith("wmr_") and any(f"_{m}" in p[3] for m in SIGNING_MESSAGES)}.values())
    return SignedImage(crypto, gate, codec)

