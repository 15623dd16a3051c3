"""The gain search of training on a Dask client: the situations in fixed chunks, one task each.

The chunks are cut the same way whatever the cluster (SEARCH_CHUNK situations each, in order), each
is searched by `gain_search.search_gains` with one torch thread, and the answers are put back in
order, so the targets are the same for the same seed on a laptop's local cluster, on a remote one
and without Dask at all (`client=None` runs the same chunks one after the other).
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np
import torch

from .gain_model import GainRange
from .gain_search import SearchResult, search_gains
from .torch_plant import LoopConstants, Situations

SEARCH_CHUNK = 125

Progress = Callable[[str, int, int], None]


def search_chunk(sit: Situations, gain_range: GainRange, loop: LoopConstants, grid_points: int,
                 max_iter: int) -> SearchResult:
    torch.set_num_threads(1)  # one worker per core: no thread oversubscription
    return search_gains(sit, gain_range, loop, grid_points, max_iter)


def search_gains_chunked(sit: Situations, gain_range: GainRange, loop: LoopConstants, grid_points: int = 5,
                         max_iter: int = 30, client: Any = None, progress: Progress | None = None) -> SearchResult:
    n = len(sit)
    parts = [sit.subset(torch.arange(i, min(i + SEARCH_CHUNK, n))) for i in range(0, n, SEARCH_CHUNK)]
    say: Progress = progress or (lambda stage, done, total: None)
    say("chunks", 0, len(parts))
    if client is None:
        results = []
        for part in parts:
            results.append(search_chunk(part, gain_range, loop, grid_points, max_iter))
            say("chunks", len(results), len(parts))
    else:
        from distributed import as_completed
        futures = [client.submit(search_chunk, part, gain_range, loop, grid_points, max_iter, pure=False)
                   for part in parts]
        for done, _ in enumerate(as_completed(futures), start=1):
            say("chunks", done, len(parts))
        results = [f.result() for f in futures]
    return SearchResult(np.concatenate([r.gains for r in results]), np.concatenate([r.cost for r in results]),
                        np.concatenate([r.grid_cost for r in results]), max(r.iterations for r in results))
