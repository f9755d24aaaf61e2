"""The Dask cluster a batch runs on (:func:`tlem.pipeline.batch.run_batch`): an existing scheduler's, or a new
LocalCluster of worker processes that start with a trial's imports done."""

from __future__ import annotations

import multiprocessing
import os
import sys
from contextlib import contextmanager

from tlem.errors import TlemError
from tlem.output.batch import one_line

CONNECT_TIMEOUT_S = 20.0
WORKER_TIMEOUT_S = 60.0


def dask_client(workers: int | None, scheduler: str | None):
    """(client, cluster or None): the scheduler's, or a new LocalCluster's (processes, one thread each)."""
    from distributed import Client, LocalCluster  # on first use: 0.6 s, and a rerun that skips every trial needs none

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as error:
            raise TlemError(f"cannot reach the Dask scheduler at {scheduler} ({one_line(error)})") from None
        try:  # a scheduler without workers would hold the tasks for ever
            client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
        except TimeoutError:
            client.close()
            raise TlemError(
                f"the Dask scheduler at {scheduler} has no worker (none joined within "
                f"{WORKER_TIMEOUT_S:g} s): start one with `dask worker {scheduler}`"
            ) from None
        return client, None
    n = workers if workers is not None else max(1, os.cpu_count() or 1)
    if n < 1:
        raise TlemError(f"--workers must be at least 1, got {n}")
    with _workers_forked_warm():
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
    return Client(cluster), cluster


#: what a LocalCluster's worker processes start with already imported (:func:`_workers_forked_warm`): Dask, a trial's
#: stages and writers, matplotlib (the imports of a trial, ~2 s a worker on 2 cores when each did them itself)
WORKER_PRELOAD = ("distributed", "tlem.pipeline.batch", "matplotlib.pyplot")


@contextmanager
def _workers_forked_warm():
    """On Linux, the LocalCluster made inside starts its workers from multiprocessing's fork server, which imports
    :data:`WORKER_PRELOAD` once and forks each worker from it (no thread of this process is copied, unlike a plain
    fork); elsewhere, Dask's default (spawn: each worker imports them on its first trial)."""
    import dask

    if not sys.platform.startswith("linux") or "forkserver" not in multiprocessing.get_all_start_methods():
        yield
        return
    from distributed.utils import get_mp_context

    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        # Dask sets its own preload list on its first call; ours replaces it before the server starts (once a
        # process: a server already running keeps what it imported)
        get_mp_context().set_forkserver_preload(list(WORKER_PRELOAD))
        yield
