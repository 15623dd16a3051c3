"""Runs every measurement and fills the one table (rows 1-6 of issue 8)."""
from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..control_clock import ControlClock
from ..protocol.messages import CONTROL_PERIOD_S, CONTROL_RATES_HZ, HEARTBEAT_PERIOD_S, REF_POSES_SAMPLES_LEN
from ..resources import firmware_dir
from .sign_cost import SignCost, SignedImage
from .table import BenchTable, Figure, machine_line

TICK_AIM = 8_000           # instructions per 10 Hz tick, max over a 30 s PROPOSED circle (issue 14)
FAST = ControlClock.of_rate(max(CONTROL_RATES_HZ))  # the 100 Hz control-rate option's rows (issue 14)
FIL_AIM = 1000.0           # native lockstep speed-up over real time (issue 16)
FIL_QEMU_AIM = 50.0        # QEMU lockstep speed-up (issue 16)
SIM_AIMS = {"kinematic": 1e7, "dynamic": 3e6}  # robot-steps/s on two cores (issue 16)
FLASH_LIMIT, RAM_LIMIT = 28_672, 8192  # firmware/config.mk, APP=control, signed or not (issue 14)
FLASH_AIM, RAM_AIM = 28_672, 8_192     # APP=control HIL=0 (issue 14)
HIL_FLASH_AIM = 32_768                 # APP=control HIL=1 (issue 14)


@dataclass(frozen=True)
class BenchConfig:
    quick: bool = False
    robot: str = "table2"  # the robot file of the emulated robot the FIL rows run

    @property
    def sim_batch(self) -> tuple[int, int]:
        return (2_000, 20) if self.quick else (20_000, 300)

    @property
    def fil_durations(self) -> tuple[float, float]:  # native, QEMU (s of the circle)
        return (10.0, 5.0) if self.quick else (30.0, 30.0)

    @property
    def inference_time(self) -> float:
        return 0.05 if self.quick else 0.5


SIGNED_HZ = 1.0 / CONTROL_PERIOD_S + 1.0 / HEARTBEAT_PERIOD_S  # a VELOCITY_CMD each control step + the host's heartbeat, each signed
FORGER_HZ = 1000.0


SIGNING_FLASH_ALLOWANCE = 2_048  # issue 15: the signed image may exceed issue 14's FLASH_AIM by this much


def _signing_rows(table: BenchTable, cost: SignCost, image: SignedImage | None = None,
                  image_flash: int = 0, unsigned_flash: int = 0) -> None:
    ins, ns = cost.instructions, cost.native_ns
    share = SIGNED_HZ * ins["verify_cmd"] / 168e6
    table.add(Figure("7", "signed VELOCITY_CMD verified (BLAKE2s tag + freshness), QEMU -icount", round(ins["verify_cmd"]),
                     "instructions", "< 1 % CPU at 10 Hz", share < 0.01,
                     f"{SIGNED_HZ:g} signed frames/s = {100 * share:.3f} % of the CPU; native {ns['verify_cmd']:.0f} ns"))
    table.add(Figure("7", "signed REF_POSES (largest signed message) verified, QEMU -icount", round(ins["verify_ref"]),
                     "instructions", note=f"native {ns['verify_ref']:.0f} ns"))
    table.add(Figure("7", "forged VELOCITY_CMD refused, QEMU -icount", round(ins["forged_cmd"]), "instructions",
                     note=f"a forger at {FORGER_HZ:g} frames/s takes "
                          f"{100 * FORGER_HZ * ins['forged_cmd'] / 168e6:.1f} % of the CPU"))
    table.add(Figure("7", "baseline: MAVLink 2's truncated SHA-256 on the same VELOCITY_CMD / REF_POSES",
                     round(ins["sha_cmd"]), "instructions", note=f"REF_POSES {ins['sha_ref']:,.0f}"))
    table.add(Figure("7", "MAC and verifier code (crypto/) in the signbench image", cost.mac_flash, "B flash",
                     "<= 2,048", cost.mac_flash <= 2048,
                     f"{cost.accepted} real frames accepted, {cost.refused} forged or replayed refused"))
    if image is not None:
        aim = FLASH_AIM + SIGNING_FLASH_ALLOWANCE
        link = image_flash - unsigned_flash
        table.add(Figure("7", "the signed link in the robot image: the signed image minus the SIGNED_LINK=0 one",
                         link, "B flash", f"<= {SIGNING_FLASH_ALLOWANCE:,}", 0 < link <= SIGNING_FLASH_ALLOWANCE,
                         f"{image_flash:,} - {unsigned_flash:,}; by symbol (LTO inlines the rest): crypto/ "
                         f"{image.crypto:,}, link_gate.c {image.gate:,}, its messages' codec {image.codec:,}"))
        table.add(Figure("7", "signed robot image flash (APP=control, HIL=0; the row-2 image)", image_flash, "B",
                         f"<= {aim:,}", image_flash <= aim, f"issue 14's {FLASH_AIM:,} + issue 15's {SIGNING_FLASH_ALLOWANCE:,}"))


def run_bench(cfg: BenchConfig, progress: Callable[[str], None] | None = None) -> BenchTable:
    from .firmware_cost import export_header, measure_ticks, measure_variant
    from .fil_speed import measure_fil
    from .host_sim import measure_sim
    from .link_load import CONTROL_HZ, HEARTBEAT_HZ, measure_link
    from .sizes import measure_size
    from .tick_profile import profile
    from .sign_cost import measure_signing, signed_image
    from .training import measure_training

    say: Callable[[str], None] = progress or (lambda _msg: None)
    start = time.perf_counter()
    table = BenchTable(machine_line(), quick=cfg.quick)
    fw = firmware_dir()
    with tempfile.TemporaryDirectory(prefix="wmr-bench-") as tmp:
        say("1/7 control tick: building float, 8-bit and 16-bit tickbench images, QEMU -icount and native")
        ticks, export16_s = measure_ticks(fw, Path(tmp))
        export8_s = export_header(8, Path(tmp) / "gain_mlp_8.h")
        say("1/7 control tick by part: the tickbench profile image traced under QEMU")
        prof = profile(fw, Path(tmp) / "profile")
        say(f"1/7 control tick at {FAST.rate_hz} Hz: the tickbench images built with CONTROL_RATE_HZ={FAST.rate_hz}")
        fast = measure_variant(fw, Path(tmp) / "build-fast", "8-bit", "", FAST)
    for r in ticks:
        ms = r.instructions_max / 168e6 * 1e3
        note = (f"max over {r.ticks:,} ticks (mean {r.instructions:,.0f}); {ms:.3f} ms at 168 MHz = "
                f"{100 * ms / (CONTROL_PERIOD_S * 1e3):.2f} % of the 100 ms period")
        if not r.tracked:
            note += "; WARNING: left TRACK during the run"
        if not r.checksums_agree:
            note += "; WARNING: native and STM32 duties differ"
        table.add(Figure("1", f"control tick, STM32F405 under QEMU -icount, {r.weights} weights",
                         round(r.instructions_max), "instructions", f"<= {TICK_AIM:,}", r.instructions_max <= TICK_AIM,
                         note))
    table.add(Figure("1", f"control tick traced, 8-bit weights: max of a {prof.ticks / 10:g} s circle run",
                     prof.worst, "instructions", f"<= {TICK_AIM:,}", prof.worst <= TICK_AIM,
                     f"mean {prof.mean:,.0f}; every executed instruction attributed to its source line"))
    for part, n in prof.parts.items():
        table.add(Figure("1", f"of which {part} (traced, mean per tick)", round(n), "instructions",
                         note=f"{100 * n / prof.mean:.1f} % of the tick"))
    for r in ticks:
        table.add(Figure("1", f"of which the gain MLP, {r.weights} weights (timed alone, QEMU -icount)",
                         round(r.nn_instructions), "instructions",
                         note=f"{100 * r.nn_instructions / r.instructions:.0f} % of the tick"))
    table.add(Figure("1", "of which one TELEMETRY packed into a frame (timed alone, QEMU -icount)",
                     round(ticks[1].pack_instructions), "instructions"))
    for r in ticks:
        table.add(Figure("1", f"control tick, native build, {r.weights} weights", r.native_ns, "ns",
                         note="mean of 4,500 ticks"))
    per_s = fast.instructions_max * FAST.rate_hz
    note = (f"max over {fast.ticks:,} ticks of 90 s circles (mean {fast.instructions:,.0f}); at most {per_s / 1e6:.2f} M "
            f"instructions/s = {100 * per_s / 168e6:.2f} % of the 168 MHz core at one a cycle")
    if not fast.tracked or not fast.checksums_agree:
        note += "; WARNING: left TRACK or native and STM32 differ"
    table.add(Figure("1", f"control tick at {FAST.rate_hz} Hz (CONTROL_RATE_HZ={FAST.rate_hz}, PD {FAST.rate_hz} Hz), "
                          "STM32F405 under QEMU -icount, 8-bit weights", round(fast.instructions_max), "instructions",
                     f"<= {TICK_AIM:,}", fast.instructions_max <= TICK_AIM, note))

    say("2/7 flash and RAM: make size-report")
    size = measure_size(fw)
    table.add(Figure("2", "STM32 image flash (APP=control, HIL=0)", size.flash, "B", f"<= {FLASH_AIM:,}",
                     size.flash <= FLASH_AIM, f"the build's gate: {FLASH_LIMIT:,}"))
    table.add(Figure("2", "STM32 image RAM", size.ram, "B", f"<= {RAM_AIM:,}", size.ram <= RAM_AIM,
                     f"the build's gate: {RAM_LIMIT:,}"))
    hil_size = measure_size(fw, hil=True)
    table.add(Figure("2", "STM32 HIL image flash (APP=control, HIL=1)", hil_size.flash, "B", f"<= {HIL_FLASH_AIM:,}",
                     hil_size.flash <= HIL_FLASH_AIM, f"RAM {hil_size.ram:,} B"))
    unsigned = measure_size(fw, signed=False)
    table.add(Figure("2", "STM32 image flash without the signed link (APP=control, HIL=0, SIGNED_LINK=0)",
                     unsigned.flash, "B", f"<= {FLASH_AIM:,}", unsigned.flash <= FLASH_AIM,
                     f"the build's gate: {FLASH_LIMIT:,}; RAM {unsigned.ram:,} B"))
    for name, n in size.sections.items():
        table.add(Figure("2", f"section {name}", n, "B"))
    for group, use in sorted(size.by_group().items(), key=lambda kv: -kv[1]["flash"] - kv[1]["ram"]):
        table.add(Figure("2", f"module {group}", use["flash"], "B flash", note=f"{use['ram']:,} B RAM"))

    native_s, qemu_s = cfg.fil_durations
    say(f"3/7 firmware in the loop: the circle, {native_s:g} s native and {qemu_s:g} s under QEMU")
    for target, what, aim in (("native", "native", FIL_AIM), ("qemu", "QEMU STM32F405", FIL_QEMU_AIM)):
        fil = measure_fil(target, native_s if target == "native" else qemu_s, cfg.robot)
        table.add(Figure("3", f"FIL speed-up, {what} lockstep loop, circle {fil.simulated_s:g} s, proposed",
                         fil.speedup, "x real time", f">= {aim:g}x", fil.speedup >= aim, fil.note()))

    n, steps = cfg.sim_batch
    say(f"4/7 host simulation: {n} robots x {steps} steps, one and two cores, kinematic and dynamic plants")
    for case, what in (("kinematic", "kinematic plant"), ("dynamic", "dynamic plant (eq. 12, RK4), paper disturbances")):
        sim = measure_sim(case, n, steps)
        aim = SIM_AIMS[case]
        table.add(Figure("4", f"batched sim, {what}, 1 core, n={n}", sim.one_core, "robot-steps/s",
                         note=f"{sim.one_core_cpu:.3g} per CPU-second; reference `simulate`: "
                              f"{sim.reference_one_core:.3g}"))
        table.add(Figure("4", f"batched sim, {what}, 2 cores, 2 x n={n}", sim.two_cores, "robot-steps/s",
                         f">= {aim:.0e}", sim.two_cores >= aim, f"x{sim.two_cores / sim.one_core:.2f} of 1 core"))

    say("5/7 link load")
    link = measure_link()
    up, down = link.up(), link.down()
    table.add(Figure("5", f"firmware -> host: {CONTROL_HZ:g} Hz TELEMETRY ({link.telemetry_frame:.1f} B) + "
                     f"{HEARTBEAT_HZ:g} Hz HEARTBEAT", up, "B/s", note=f"{100 * up / link.uart_bytes_per_s:.2f} % "
                     f"of 115200 baud 8N1"))
    table.add(Figure("5", f"host -> firmware: {CONTROL_HZ:g} Hz VELOCITY_CMD ({link.command_frame:.1f} B) + "
                     f"{HEARTBEAT_HZ:g} Hz HOST_HEARTBEAT", down, "B/s",
                     note=f"{100 * down / link.uart_bytes_per_s:.2f} % of 115200 baud 8N1"))
    fw_bytes = ticks[1].wire_bytes_per_s
    table.add(Figure("5", "firmware -> host as the tickbench firmware sent it (TRACK, 5 Hz HEARTBEAT)",
                     fw_bytes, "B/s", note=f"{100 * fw_bytes / link.uart_bytes_per_s:.2f} % of 115200 baud"))
    table.add(Figure("5", "highest control rate 115200 baud carries (telemetry-bound)", link.max_control_hz(),
                     "Hz", ">= 10 Hz", link.max_control_hz() >= CONTROL_HZ))
    hz = FAST.rate_hz
    up_fast = fast.wire_bytes_per_s
    table.add(Figure("5", f"firmware -> host at {hz} Hz as the tickbench firmware sent it (TRACK, 5 Hz HEARTBEAT)",
                     up_fast, "B/s", "< 100 % of the UART", up_fast < link.uart_bytes_per_s,
                     f"{100 * up_fast / link.uart_bytes_per_s:.1f} % of 115200 baud 8N1"))
    up_s, down_s = link.up_streaming(hz), link.down_streaming(hz)
    table.add(Figure("5", f"firmware -> host at {hz} Hz, path streamed: TELEMETRY + HEARTBEAT + an ACK per REF_POSES",
                     up_s, "B/s", "< 100 % of the UART", up_s < link.uart_bytes_per_s,
                     f"{100 * up_s / link.uart_bytes_per_s:.1f} % of 115200 baud 8N1"))
    table.add(Figure("5", f"host -> firmware at {hz} Hz, path streamed: REF_POSES ({link.ref_poses_frame:.0f} B, "
                          f"{hz / REF_POSES_SAMPLES_LEN:.1f}/s) + 10 Hz HOST_HEARTBEAT", down_s, "B/s",
                     "< 100 % of the UART", down_s < link.uart_bytes_per_s,
                     f"{100 * down_s / link.uart_bytes_per_s:.1f} % of 115200 baud 8N1"))

    say("6/7 training and export")
    tr = measure_training(cfg.inference_time)
    table.add(Figure("6", f"training time of the committed model ({tr.samples} samples, {tr.epochs} epochs)",
                     tr.training_s, "s", note="recorded in models/gain_mlp.json when trained"))
    table.add(Figure("6", "gain-MLP inference, numpy, one sample per call", tr.inference_us, "us"))
    table.add(Figure("6", "export time, `host-tool export --bits 8`", export8_s, "s", note="whole command"))
    table.add(Figure("6", "export time, `host-tool export --bits 16`", export16_s, "s", note="whole command"))
    say("7/7 signed link: signbench image, QEMU -icount and native")
    with tempfile.TemporaryDirectory(prefix="wmr-bench-") as tmp:
        _signing_rows(table, measure_signing(fw, Path(tmp)), signed_image(fw, size.modules), size.flash,
                      unsigned.flash)
    table.elapsed_s = time.perf_counter() - start
    return table
