"""Where a sweep's batches run: a local process pool (the default) or a Dask cluster.

Both take the same batches of :class:`~mobman_pin.sweep.runner.Task` and hand
each batch's rows to ``on_done`` as it finishes, in completion order; the
rows themselves do not depend on the backend.

Dask workers execute code the client sends them (pickled functions and
arguments): use a scheduler you trust. Without ``scheduler`` a
``LocalCluster`` is started on 127.0.0.1 with its dashboard off, and closed
at the end.
"""

from __future__ import annotations

import os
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


def _note_pid(pids) -> None:
    """A worker's initializer: tell the client its pid (so that an interrupt can stop it)."""
    pids.put(os.getpid())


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
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_note_pid, initargs=(pids,))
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


def _dask_client(scheduler: str | None, workers: int, timeout: float):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise DependencyError("--backend dask needs dask.distributed: pip install 'mobman-pin[sweep]' (or pip install 'dask[distributed]')") from exc
    if scheduler is not None:
        try:
            return Client(scheduler, timeout=timeout), None
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise SweepError(f"cannot reach the Dask scheduler at {scheduler!r} within {timeout:g} s: {exc}") from exc
    with _single_threaded_children():
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
            silence_logs=40,  # logging.ERROR
        )  # fmt: skip
    return Client(cluster), cluster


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
