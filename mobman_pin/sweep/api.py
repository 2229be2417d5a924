"""A sweep: scenes x variants, each simulated to its outcome, with rows stored as they finish.

Scene ``i`` of a sweep has seed ``seed + i`` and density ``densities[i % len(densities)]``,
so a row names everything needed to run it again:
``random_scene(row.seed, SceneSpec(..., density=row.density))`` under the
row's variant.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from ..dynamics.robots import ROBOTS, load
from ..exceptions import ScenarioError, SweepError, SweepWarning
from ..scenario import build_robot
from .backends import BACKENDS, run_dask, run_pool
from .lock import folder_lock
from .runner import ROW_COLUMNS, Task, error_row
from .scenes import SceneSpec, template
from .store import SweepStore
from .variants import Variant

#: the most scenes a sweep draws (each is drawn before the first run: 10^7 took 16 GB and 30 min)
MAX_SCENES = 100_000

#: the sweep format's version: part of the definition, so rows of an older format are never mixed in
SWEEP_VERSION = 2  # 2: the goal_scaling column

#: the coarsest step whose outcomes were checked against dt = 1 ms [s] (docs/planning.md, "The step")
CHECKED_DT = 2e-3


class SweepResult(NamedTuple):
    """What :func:`run_sweep` did."""

    rows: Any  #: every row of the folder (this sweep's definition), a pandas DataFrame
    folder: Path
    ran: int  #: runs done now
    skipped: int  #: runs found done in the folder
    lost: int  #: runs whose worker died (stored as error rows)
    elapsed: float  #: wall time of the runs [s], from the first submission to the last row
    run_time: float  #: the sum of the runs' own wall times [s]
    workers: int
    backend: str

    @property
    def overhead(self) -> float:
        """1 - run_time / (workers x elapsed): what scheduling, start-up and idle workers cost (NaN if nothing ran)."""
        if self.ran == 0 or self.elapsed <= 0:
            return math.nan
        return 1.0 - self.run_time / (self.workers * self.elapsed)


def definition(spec: SceneSpec, densities: Sequence[float], variants: Sequence[Variant], seed: int) -> dict[str, Any]:
    """The JSON-ready definition that identifies a sweep (the scene count is not part of it)."""
    fields = dataclasses.asdict(spec)
    fields.pop("density")
    fields["distance"], fields["kinds"] = list(spec.distance), list(spec.kinds)
    return {
        "version": SWEEP_VERSION,
        "spec": fields,
        "densities": [float(d) for d in densities],
        "variants": [v.key for v in variants],
        "seed": int(seed),
    }


def sweep_tasks(scenes: int, spec: SceneSpec, densities: Sequence[float], variants: Sequence[Variant], seed: int = 0) -> list[Task]:
    """Every (scene, variant) task of a sweep, scene-major.

    Raises:
        ScenarioError: a scene count, density or seed out of range, or no variant.
    """
    if isinstance(scenes, bool) or not isinstance(scenes, int) or not (1 <= scenes <= MAX_SCENES):
        raise ScenarioError(f"scenes={scenes!r}: expected an integer in [1, {MAX_SCENES}] (every scene is drawn before the first run)")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"seed={seed!r}: expected an integer >= 0")
    if seed + scenes > 2**63:
        raise ScenarioError(f"seed={seed!r}: expected at most 2**63 - scenes = {2**63 - scenes} (the scenes' seeds are 64-bit integers)")
    if not densities:
        raise ScenarioError("densities is empty: expected at least one density [obstacles per m^2]")
    for d in densities:
        SceneSpec(**{**dataclasses.asdict(spec), "density": d})  # the spec's own range check
    if not variants:
        raise ScenarioError("no variant to run")
    fields = dataclasses.asdict(spec)
    fields.pop("density")
    return [
        Task(i, seed + i, float(densities[i % len(densities)]), fields, v.fields())
        for i in range(scenes)
        for v in variants
    ]  # fmt: skip


def check_robot(spec: SceneSpec) -> None:
    """Build the spec's robot once, so that a missing robot package or a bad file fails here, before any worker.

    Raises:
        DependencyError: the robot's package is not installed.
        ScenarioError, DescriptionError: a scenario or robot file the package refuses, naming it.
    """
    if spec.robot in ROBOTS:
        load(spec.robot)
    else:
        build_robot(template(spec.robot, spec.robot_table))


def _batches(tasks: Sequence[Task], size: int) -> list[list[Task]]:
    return [list(tasks[i : i + size]) for i in range(0, len(tasks), size)]


def run_sweep(
    *,
    scenes: int,
    out: str | Path,
    spec: SceneSpec = SceneSpec(),
    densities: Sequence[float] = (0.1,),
    variants: Sequence[Variant] = (Variant(),),
    seed: int = 0,
    backend: str = "pool",
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    fmt: str = "parquet",
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Run every scene of the sweep under every variant; rows already in ``out`` are not run again.

    ``backend``: ``"pool"`` (local processes, ``workers`` of them, default every core) or
    ``"dask"`` (the cluster at ``scheduler``, else a LocalCluster of ``workers`` on 127.0.0.1).
    ``batch``: runs per scheduled task (default: about 8 tasks per worker, at most 16 runs each).
    ``progress(done, total)`` is called as rows come back.

    Raises:
        ScenarioError: a bad scene spec, density, count or variant, before anything runs.
        SweepError: a bad backend, batch or worker count, an ``out`` that holds another sweep
            (without ``overwrite``) or is locked by a live one (see :mod:`~mobman_pin.sweep.lock`),
            a scheduler that cannot be reached, or a row file that cannot be written.

    Warns:
        SweepWarning: ``spec.dt`` coarser than the checked 2 ms; a part file moved aside; a stale lock taken over.
    """
    if backend not in BACKENDS:
        raise SweepError(f"backend={backend!r}: expected one of {list(BACKENDS)}")
    if scheduler is not None and backend != "dask":
        raise SweepError("a scheduler address needs backend 'dask'")
    workers = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise SweepError(f"workers={workers!r}: expected an integer >= 1")
    most = 4 * (os.cpu_count() or 1)
    if scheduler is None and workers > most:
        raise SweepError(f"workers={workers}: expected at most {most} on this machine (4 per core; a Dask cluster's scheduler= takes more)")
    tasks = sweep_tasks(scenes, spec, densities, variants, seed)
    if spec.dt > CHECKED_DT * (1 + 1e-9):
        warnings.warn(
            f"dt={spec.dt:g} s is coarser than the checked {1e3 * CHECKED_DT:g} ms: against dt = 1 ms, the outcome "
            "agreed in 97.9 % of 240 runs at 2 ms and in 88 % at 5 ms (docs/planning.md)",
            SweepWarning, stacklevel=2,
        )  # fmt: skip
    check_robot(spec)
    with folder_lock(out):
        store = SweepStore(out, definition(spec, densities, variants, seed), fmt=fmt, overwrite=overwrite, columns=list(ROW_COLUMNS))
        done = store.done()
        todo = [t for t in tasks if (t.scene, Variant(**t.variant).key) not in done]
        if batch is None:
            batch = max(1, min(16, math.ceil(len(todo) / (8 * workers))))
        if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
            raise SweepError(f"batch={batch!r}: expected an integer >= 1")
        columns = list(ROW_COLUMNS)
        counts = {"ran": 0, "lost": 0}
        run_time = [0.0]

        def on_done(batch_tasks: Sequence[Task], rows: list[dict[str, Any]]) -> None:
            store.write(rows, columns)
            counts["ran"] += len(rows)
            run_time[0] += sum(float(r["wall_time"]) for r in rows)
            if progress is not None:
                progress(counts["ran"], len(todo))

        def on_lost(batch_tasks: Sequence[Task], why: str) -> None:
            rows = [error_row(t, why) for t in batch_tasks]
            store.write(rows, columns)
            counts["lost"] += len(rows)
            counts["ran"] += len(rows)
            if progress is not None:
                progress(counts["ran"], len(todo))

        start = time.perf_counter()
        if todo:
            batches = _batches(todo, batch)
            if backend == "pool":
                run_pool(batches, workers, on_done, on_lost)
            else:
                run_dask(batches, workers, on_done, on_lost, scheduler=scheduler)
        elapsed = time.perf_counter() - start
        store.consolidate()
        wanted = {(t.scene, Variant(**t.variant).key) for t in tasks}
        rows = store.read()
        if len(rows):
            keep = [(int(s), str(v)) in wanted for s, v in zip(rows["scene"], rows["variant"], strict=True)]
            rows = rows[keep].reset_index(drop=True)
        return SweepResult(
            rows, store.folder, counts["ran"], len(tasks) - len(todo), counts["lost"], elapsed, run_time[0], workers, backend
        )
