"""Runs every measurement and fills the one table (rows 1-6 of issue 8)."""
from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..protocol.messages import CONTROL_PERIOD_S
from ..resources import firmware_dir
from .table import BenchTable, Figure, machine_line

TICK_AIM = 20_000          # instructions per 10 Hz tick (issue 8)
FIL_AIM = 100.0            # native lockstep speed-up over real time (issue 6)
SIM_AIMS = {"kinematic": 1e7, "dynamic": 3e6}  # robot-steps/s on two cores (issue 16)
FLASH_LIMIT, RAM_LIMIT = 65536, 20480  # firmware/config.mk


@dataclass(frozen=True)
class BenchConfig:
    quick: bool = False

    @property
    def sim_batch(self) -> tuple[int, int]:
        return (2_000, 20) if self.quick else (20_000, 300)

    @property
    def fil_durations(self) -> tuple[float, float]:  # native, QEMU (s of the step path)
        return (30.0, 10.0) if self.quick else (90.0, 90.0)

    @property
    def inference_time(self) -> float:
        return 0.05 if self.quick else 0.5


def run_bench(cfg: BenchConfig, progress: Callable[[str], None] | None = None) -> BenchTable:
    from .firmware_cost import export_header, measure_ticks
    from .fil_speed import measure_fil
    from .host_sim import measure_sim
    from .link_load import CONTROL_HZ, HEARTBEAT_HZ, measure_link
    from .sizes import measure_size
    from .training import measure_training

    say: Callable[[str], None] = progress or (lambda _msg: None)
    start = time.perf_counter()
    table = BenchTable(machine_line(), quick=cfg.quick)
    fw = firmware_dir()
    with tempfile.TemporaryDirectory(prefix="wmr-bench-") as tmp:
        say("1/6 control tick: building float, 8-bit and 16-bit tickbench images, QEMU -icount and native")
        ticks, export16_s = measure_ticks(fw, Path(tmp))
        export8_s = export_header(8, Path(tmp) / "gain_mlp_8.h")
    for r in ticks:
        ms = r.instructions / 168e6 * 1e3
        note = (f"{ms:.3f} ms at 168 MHz = {100 * ms / (CONTROL_PERIOD_S * 1e3):.2f} % of the 100 ms period; "
                f"max {r.instructions_max:,.0f}")
        if not r.tracked:
            note += "; WARNING: left TRACK during the run"
        if not r.checksums_agree:
            note += "; WARNING: native and STM32 duties differ"
        table.add(Figure("1", f"control tick, STM32F405 under QEMU -icount, {r.weights} weights",
                         round(r.instructions), "instructions", f"<= {TICK_AIM:,}", r.instructions <= TICK_AIM, note))
    for r in ticks:
        table.add(Figure("1", f"of which the gain MLP, {r.weights} weights (timed alone, QEMU -icount)",
                         round(r.nn_instructions), "instructions",
                         note=f"{100 * r.nn_instructions / r.instructions:.0f} % of the tick"))
    table.add(Figure("1", "of which one TELEMETRY packed into a frame (timed alone, QEMU -icount)",
                     round(ticks[1].pack_instructions), "instructions"))
    for r in ticks:
        table.add(Figure("1", f"control tick, native build, {r.weights} weights", r.native_ns, "ns",
                         note="mean of 4,500 ticks"))

    say("2/6 flash and RAM: make size-report")
    size = measure_size(fw)
    table.add(Figure("2", "STM32 image flash (APP=control, HIL=0)", size.flash, "B", f"<= {FLASH_LIMIT:,}",
                     size.flash <= FLASH_LIMIT))
    table.add(Figure("2", "STM32 image RAM", size.ram, "B", f"<= {RAM_LIMIT:,}", size.ram <= RAM_LIMIT))
    for name, n in size.sections.items():
        table.add(Figure("2", f"section {name}", n, "B"))
    for group, use in sorted(size.by_group().items(), key=lambda kv: -kv[1]["flash"] - kv[1]["ram"]):
        table.add(Figure("2", f"module {group}", use["flash"], "B flash", note=f"{use['ram']:,} B RAM"))

    native_s, qemu_s = cfg.fil_durations
    say(f"3/6 firmware in the loop: the step path, {native_s:g} s native and {qemu_s:g} s under QEMU")
    nat = measure_fil("native", native_s)
    table.add(Figure("3", f"FIL speed-up, native lockstep, step path {nat.simulated_s:g} s, proposed",
                     nat.speedup, "x real time", f">= {FIL_AIM:g}x", nat.speedup >= FIL_AIM,
                     f"{nat.wall_s:.2f} s wall"))
    qemu = measure_fil("qemu", qemu_s)
    table.add(Figure("3", f"FIL speed-up, QEMU STM32F405 lockstep, step path {qemu.simulated_s:g} s, proposed",
                     qemu.speedup, "x real time", note=f"{qemu.wall_s:.2f} s wall"))

    n, steps = cfg.sim_batch
    say(f"4/6 host simulation: {n} robots x {steps} steps, one and two cores, kinematic and dynamic plants")
    for case, what in (("kinematic", "kinematic plant"), ("dynamic", "dynamic plant (eq. 12, RK4), paper disturbances")):
        sim = measure_sim(case, n, steps)
        aim = SIM_AIMS[case]
        table.add(Figure("4", f"batched sim, {what}, 1 core, n={n}", sim.one_core, "robot-steps/s",
                         note=f"{sim.one_core_cpu:.3g} per CPU-second; reference `simulate`: "
                              f"{sim.reference_one_core:.3g}"))
        table.add(Figure("4", f"batched sim, {what}, 2 cores, 2 x n={n}", sim.two_cores, "robot-steps/s",
                         f">= {aim:.0e}", sim.two_cores >= aim, f"x{sim.two_cores / sim.one_core:.2f} of 1 core"))

    say("5/6 link load")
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

    say("6/6 training and export")
    tr = measure_training(cfg.inference_time)
    table.add(Figure("6", f"training time of the committed model ({tr.samples} samples, {tr.epochs} epochs)",
                     tr.training_s, "s", note="recorded in models/gain_mlp.json when trained"))
    table.add(Figure("6", "gain-MLP inference, numpy, one sample per call", tr.inference_us, "us"))
    table.add(Figure("6", "export time, `host-tool export --bits 8`", export8_s, "s", note="whole command"))
    table.add(Figure("6", "export time, `host-tool export --bits 16`", export16_s, "s", note="whole command"))
    table.elapsed_s = time.perf_counter() - start
    return table
