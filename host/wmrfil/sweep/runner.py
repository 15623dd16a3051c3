"""Running a sweep on Dask: a local cluster with one single-threaded worker process per core by
default, or an existing cluster (`scheduler` address). Batches are submitted as tasks; their rows
are written to the results file as each finishes; batches whose runs are all in the file already
are not submitted again (resume)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..cluster import dask_client, worker_count
from ..errors import WmrError
from ..fil.controller_build import FirmwareBuild
from .engine import execute, result_fields
from .runs import FIRMWARE, Batch, batches
from .spec import SweepSpec
from .stats import Summary, summarise
from .store import ResultsStore

Progress = Callable[[int, int, str], None]  # runs done, runs in the sweep, note


class SweepError(WmrError):
    """A task failed; the message says which."""


@dataclass(frozen=True)
class SweepReport:
    summary: Summary
    runs_total: int
    runs_computed: int
    runs_resumed: int  # already in the results file
    batches_computed: int
    wall_s: float
    workers: int
    results: Path
    summary_rows: list[dict[str, str]]


def run_sweep(spec: SweepSpec, out: str | Path, scheduler: str | None = None, workers: int | None = None,
              progress: Progress | None = None) -> SweepReport:
    start = time.monotonic()
    store = ResultsStore(out, result_fields(spec))
    every = list(batches(spec))
    total = sum(b.size for b in every)
    todo = [b for b in every if not all(store.has(k) for k in b.keys())]
    resumed = total - sum(b.size for b in todo)
    computed, n_workers = 0, 0
    say: Progress = progress or (lambda done, all_, note: None)
    if todo:
        firmware: dict[str, tuple[str, FirmwareBuild]] = {}
        if any(b.engine == FIRMWARE for b in todo):
            from ..fil.controller_build import firmware_build
            from ..fil.emulated_robot import build_firmware
            from ..robots import load_robot
            for ctrl in spec.firmware.controllers:  # each controller's firmware, once, here: workers never run make
                build = firmware_build(ctrl, load_robot(spec.robot))
                firmware[ctrl] = (str(build_firmware(spec.firmware.target, header_dir=build.header_dir)), build)
        from distributed import as_completed
        with dask_client(scheduler, workers) as client:
            n_workers = worker_count(client)
            say(resumed, total, f"{n_workers} workers, {len(todo)} batches")
            futures = {client.submit(execute, spec, b, firmware.get(b.controller), pure=False): b for b in todo}  # type: ignore[attr-defined]
            for fut in as_completed(futures):
                batch: Batch = futures[fut]
                try:
                    rows = fut.result()
                except WmrError as exc:
                    raise SweepError(f"{batch.engine} batch {batch.path}/{batch.disturbance}/{batch.controller} "
                                     f"variations {batch.start}-{batch.stop - 1} failed: {exc}") from None
                store.append(rows)
                computed += len(rows)
                say(resumed + computed, total, f"{n_workers} workers")
    rows = list(store.rows.values())
    return SweepReport(summarise(rows, spec.proposed, spec.controllers), total, computed, resumed, len(todo),
                       time.monotonic() - start, n_workers, Path(out), rows)
