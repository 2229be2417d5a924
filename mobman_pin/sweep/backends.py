"""Where a sweep's batches run: a local process pool (the default) or a Dask cluster.

Both take the same batches of :class:`~mobman_pin.sweep.runner.Task` and hand
each batch's rows to ``on_done`` as it finishes, in completion order; the
rows themselves do not depend on the backend.

Every worker exits when its client dies, however it dies (SIGKILL
included): a pool worker watches its parent's pid, and Dask's worker
processes watch a pipe from their nanny, which runs in the client.

Dask workers execute code the client sends them (pickled functions and
arguments), so a cluster must not accept strangers:

- Without ``scheduler``, a ``LocalCluster`` is started on 127.0.0.1 over TLS
  with temporary credentials (``Security.temporary()``: a fresh key pair held
  in this process's memory, never written to disk). A local process without
  them is refused at the handshake. Dask always starts an HTTP server on the
  scheduler and on each worker (even with the dashboard off, it serves
  ``/json/identity.json``); here they get no route and are closed as soon as
  the cluster is up.
- With ``scheduler``, the security settings are Dask's own configuration
  (``distributed.comm.tls.*``, e.g. ``DASK_DISTRIBUTED__COMM__TLS__CA_FILE``),
  through ``Security()``. A ``tcp://`` scheduler is unauthenticated: use one
  you trust.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from typing import Any

from ..exceptions import DependencyError, SweepError
from .runner import Task, run_batch

BACKENDS = ("pool", "dask")

Rows = list[dict[str, Any]]
OnDone = Callable[[Sequence[Task], Rows], None]
OnLost = Callable[[Sequence[Task], str], None]

#: one thread per worker for BLAS and numba: the parallelism is the workers
_SINGLE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


@contextmanager
def _single_threaded_children():
    """Children started inside inherit one-thread settings; the parent's environment is restored after."""
    saved = {k: os.environ.get(k) for k in _SINGLE_THREAD}
    os.environ.update(_SINGLE_THREAD)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run_pool(batches: Sequence[Sequence[Task]], workers: int, on_done: OnDone, on_lost: OnLost, fn=None) -> None:
    """Run ``batches`` on ``workers`` local processes (spawned: no state shared with the caller).

    A worker that dies breaks the pool, and every batch not back yet fails with it. Those batches
    are run again, split into single tasks, in a fresh pool; what fails again runs once more, each
    task alone in its own process, so that a task that kills its worker loses only itself
    (``on_lost``). ``fn``: what a worker runs on a batch (default :func:`run_batch`).
    """
    fn = run_batch if fn is None else fn
    pending = [list(b) for b in batches]
    for attempt in range(3):
        if not pending:
            return
        groups = [pending] if attempt < 2 else [[b] for b in pending]  # last attempt: one process per task
        failed: list[list[Task]] = []
        for group in groups:
            failed += _pool_round(group, workers if attempt < 2 else 1, fn, on_done)
        pending = [[t] for b in failed for t in b]
    for b in pending:
        on_lost(b, "the worker process died while running it (three times)")


#: how often a pool worker checks that its client is alive [s]
WATCH_PERIOD = 0.5


def _watch_parent(parent: int) -> None:
    """Exit this process (at once, without cleanup) when ``parent`` is no longer its parent."""
    while os.getppid() == parent:
        time.sleep(WATCH_PERIOD)
    os._exit(1)  # the client is gone: nobody will read this worker's rows


def _worker_start(pids, parent: int) -> None:
    """A pool worker's initializer: tell the client its pid (so that an interrupt can stop it), and watch it."""
    pids.put(os.getpid())
    threading.Thread(target=_watch_parent, args=(parent,), name="watch-client", daemon=True).start()


def _pool_round(batches: list[list[Task]], workers: int, fn, on_done: OnDone) -> list[list[Task]]:
    """One pool over ``batches``; returns the batches lost to a broken pool."""
    import signal
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool
    from multiprocessing import get_context

    ctx = get_context("spawn")
    pids = ctx.SimpleQueue()
    failed = []
    with _single_threaded_children():
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_start, initargs=(pids, os.getpid()))
    try:
        futures = {pool.submit(fn, b): b for b in batches}
        for fut in as_completed(futures):
            try:
                rows = fut.result()
            except BrokenProcessPool:
                failed.append(futures[fut])
                continue
            on_done(futures[fut], rows)
    except BaseException:
        # Ctrl-C: stop the workers (they may not have had the signal: ``kill -INT`` reaches the client
        # alone) and drop what has not started, instead of waiting for the whole sweep; the rows
        # written so far stay
        pool.shutdown(wait=False, cancel_futures=True)
        while not pids.empty():
            try:
                os.kill(pids.get(), signal.SIGTERM)
            except ProcessLookupError:
                pass
        raise
    pool.shutdown(wait=True)
    return failed


def _stop_http_server(dask_worker=None, dask_scheduler=None) -> None:
    """Close a Dask server's HTTP server (run on its event loop by ``Client.run``)."""
    server = dask_worker if dask_worker is not None else dask_scheduler
    server.http_server.stop()
    server.services.pop("dashboard", None)


def _no_http_plugin():
    """A worker plugin that closes each worker's HTTP server when it joins (distributed is imported late)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class NoHttp(WorkerPlugin):
        name = "mobman-no-http"

        def setup(self, worker) -> None:
            _stop_http_server(dask_worker=worker)

    return NoHttp()


def local_cluster(workers: int):
    """A LocalCluster of ``workers`` processes on 127.0.0.1, over TLS with temporary credentials, without HTTP.

    Returns ``(client, cluster)``; the client holds the credentials (``client.security``).
    """
    import dask
    from dask.distributed import Client, LocalCluster
    from distributed.security import Security

    security = Security.temporary()
    no_routes: dict[str, list[str]] = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}
    with _single_threaded_children(), dask.config.set(no_routes):
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", protocol="tls", security=security,
            dashboard_address=None, worker_dashboard_address=None, silence_logs=40,  # logging.ERROR
        )  # fmt: skip
    client = Client(cluster, security=security)
    client.run_on_scheduler(_stop_http_server)
    client.register_plugin(_no_http_plugin())  # every worker, including one the nanny restarts
    return client, cluster


def _dask_client(scheduler: str | None, workers: int, timeout: float):
    try:
        from dask.distributed import Client
        from distributed.security import Security
    except ImportError as exc:
        raise DependencyError("--backend dask needs dask.distributed: pip install 'mobman-pin[sweep]' (or pip install 'dask[distributed]')") from exc
    if scheduler is None:
        return local_cluster(workers)
    try:
        return Client(scheduler, timeout=timeout, security=Security()), None  # Security(): Dask's configuration
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SweepError(f"cannot reach the Dask scheduler at {scheduler!r} within {timeout:g} s: {exc}") from exc


def run_dask(
    batches: Sequence[Sequence[Task]], workers: int, on_done: OnDone, on_lost: OnLost, scheduler: str | None = None,
    timeout: float = 5.0,
) -> None:  # fmt: skip
    """Run ``batches`` on a Dask cluster: the one at ``scheduler``, else a LocalCluster of ``workers`` processes.

    A batch whose worker dies is retried by Dask (``distributed.scheduler.allowed-failures``); one that still
    fails, or raises, reaches ``on_lost`` with the reason.

    Raises:
        SweepError: the scheduler cannot be reached within ``timeout`` [s].
        DependencyError: dask.distributed is not installed.
    """
    from dask.distributed import as_completed

    client, cluster = _dask_client(scheduler, workers, timeout)
    try:
        futures = client.map(run_batch, [list(b) for b in batches], pure=False)
        index = {f.key: b for f, b in zip(futures, batches, strict=True)}
        for fut in as_completed(futures):
            batch = index[fut.key]
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker, a lost connection: the batch is lost, not the sweep
                on_lost(batch, f"the Dask task failed: {type(exc).__name__}: {exc}")
                continue
            on_done(batch, rows)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
