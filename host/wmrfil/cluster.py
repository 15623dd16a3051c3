"""The Dask client that sweeps and training share: a local cluster with one single-threaded worker
process per core by default (nothing to start), or an existing cluster by its scheduler address."""
from __future__ import annotations

import contextlib
import logging
import os
from typing import Any, Iterator

from .errors import WmrError


class ClusterError(WmrError):
    """The Dask scheduler could not be reached."""


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A distributed.Client: to `scheduler` (tcp://host:port), or to a local cluster of `workers`
    single-threaded processes (default: one per core)."""
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def worker_count(client: Any) -> int:
    return len(client.scheduler_info().get("workers", {}))
