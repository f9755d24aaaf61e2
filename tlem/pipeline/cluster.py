"""The Dask cluster a batch runs on (:func:`tlem.pipeline.batch.run_batch`): an existing scheduler's, or a new
LocalCluster of worker processes that start with a trial's imports done."""

from __future__ import annotations

import multiprocessing
import os
import sys
import warnings
from contextlib import contextmanager
from pathlib import Path

from tlem.errors import TlemError

# tlem's own modules (the pipeline, the writers) are imported where used: `tlem batch` starts the workers' fork
# server (start_worker_server) before it imports them, so that the server's imports and its own run side by side

CONNECT_TIMEOUT_S = 20.0
WORKER_TIMEOUT_S = 60.0
DRAW_TIMEOUT_S = 300.0  # s: a cohort plot a worker has not drawn by then is drawn here


@contextmanager
def session_client(client, workers: int | None, scheduler: str | None):
    """The client a batch runs on: ``client`` when given (left open), else :func:`dask_client`'s, closed with its
    cluster at the end (also on Ctrl-C)."""
    if client is not None:
        yield client
        return
    client, cluster = dask_client(workers, scheduler)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def drawn_on(client):
    """A ``draw`` for :func:`tlem.output.cohort.write_cohort`: the cohort's plots as tasks on the client's workers
    (matplotlib imported there already, the plots at once); a plot whose task fails is drawn in this process."""

    from tlem.output.cohort import draw_here, plot_curves  # pandas: after start_worker_server (module text)

    def draw(jobs) -> None:
        futures = [client.submit(plot_curves, *job, pure=False) for job in jobs]
        failed = []
        for job, future in zip(jobs, futures, strict=True):
            try:
                future.result(timeout=DRAW_TIMEOUT_S)
            except Exception:  # noqa: BLE001 - a lost worker, a failed drawing, no worker left: drawn here instead
                future.cancel()
                failed.append(job)
                continue
            if not Path(job[1]).is_file():  # a worker that does not share this file system drew it elsewhere
                failed.append(job)
        draw_here(failed)

    return draw


def local_workers(workers: int | None) -> int:
    """How many worker processes a LocalCluster gets: ``workers``, by default the CPU count."""
    return workers if workers is not None else max(1, os.cpu_count() or 1)


def dask_client(workers: int | None, scheduler: str | None):
    """(client, cluster or None): the scheduler's, or a new LocalCluster's (processes, one thread each)."""
    from distributed import Client, LocalCluster  # on first use: 0.6 s, and a rerun that skips every trial needs none

    from tlem.output.batch import one_line  # pandas: after start_worker_server (module text)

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
    n = local_workers(workers)
    if n < 1:
        raise TlemError(f"--workers must be at least 1, got {n}")

    def local_cluster():
        # the scheduler's HTTP server (health and metrics; no dashboard here) takes another port when 8787 is taken,
        # and distributed says so in a raw UserWarning: nothing a batch's user can or need do about it
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r"Port \d+ is already in use", category=UserWarning)
            return LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
            )

    try:
        with _workers_forked_warm():
            cluster = local_cluster()
    except Exception:  # noqa: BLE001 - the fork server failed (its preload, no process to be had): Dask's default
        if not _fork_server_here():
            raise
        cluster = local_cluster()  # spawned workers: a failing import then fails each trial in its row
    return Client(cluster), cluster


#: what a LocalCluster's worker processes start with already imported (:func:`_workers_forked_warm`): Dask, a trial's
#: stages and writers, matplotlib (the imports of a trial, ~2 s a worker on 2 cores when each did them itself)
WORKER_PRELOAD = ("distributed", "tlem.pipeline.batch", "tlem.pipeline.gait", "tlem.output.gait", "matplotlib.pyplot")


def _fork_server_here() -> bool:
    return sys.platform.startswith("linux") and "forkserver" in multiprocessing.get_all_start_methods()


def start_worker_server() -> None:
    """Start the fork server a LocalCluster's workers will be forked from (:func:`_workers_forked_warm`) now, so that
    its imports of :data:`WORKER_PRELOAD` (~2.5 s) run beside this process's own work until the cluster is made; a
    no-op where workers are spawned, or where the server runs already. The server starts with the environment Dask
    gives its workers. It ends after this process, once its imports are done (also when no cluster was needed)."""
    if not _fork_server_here():
        return
    from multiprocessing import forkserver

    # the environment Dask's nanny gives a worker it starts (one BLAS thread a worker, the malloc trim): a worker
    # forked from this server has the server's, and numpy's threads are fixed when the preload imports it
    worker_environ = {k: str(v) for k, v in _nanny_environ().items()}
    saved = {k: os.environ.get(k) for k in worker_environ}
    os.environ.update(worker_environ)
    forkserver.set_forkserver_preload(list(WORKER_PRELOAD))
    try:
        forkserver.ensure_running()
    except OSError:  # no process to be had now (limits): the cluster starts it, or falls back, when it is made
        pass
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _nanny_environ() -> dict:
    """distributed's default ``distributed.nanny.pre-spawn-environ`` (one BLAS thread a worker, the malloc trim), read
    from its ``distributed.yaml`` without importing Dask (0.2-0.5 s, which would delay the server and a rerun that
    needs no cluster); {} where it is not found. A user's own Dask configuration of it reaches the workers' environment
    through the nanny, after numpy has set its threads."""
    import importlib.util

    import yaml  # Dask's own dependency

    spec = importlib.util.find_spec("distributed")
    if spec is None or spec.origin is None:
        return {}
    try:
        shipped = yaml.safe_load((Path(spec.origin).parent / "distributed.yaml").read_text(encoding="utf-8"))
        return dict(shipped["distributed"]["nanny"]["pre-spawn-environ"] or {})
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return {}


@contextmanager
def _workers_forked_warm():
    """On Linux, the LocalCluster made inside starts its workers from multiprocessing's fork server, which imports
    :data:`WORKER_PRELOAD` once and forks each worker from it (no thread of this process is copied, unlike a plain
    fork); elsewhere, Dask's default (spawn: each worker imports them on its first trial). A worker the nanny starts
    again later (after it died) is spawned: the configuration is read when a worker starts."""
    import dask

    if not _fork_server_here():
        yield
        return
    from distributed.utils import get_mp_context

    with dask.config.set(
        {
            "distributed.worker.multiprocessing-method": "forkserver",
            # the workers' statistical profiler (the dashboard's; a local cluster here has none) samples every
            # thread's stack every 10 ms
            "distributed.worker.profile.enabled": False,
        }
    ):
        # Dask sets its own preload list on its first call; ours replaces it before the server starts (once a
        # process: a server already running, start_worker_server's, keeps what it imported)
        get_mp_context().set_forkserver_preload(list(WORKER_PRELOAD))
        yield
