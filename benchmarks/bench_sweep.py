"""Sweeps: runs per second on the local cores (paper robot, TIAGo), and Dask's cost against the process pool.

For each case the same sweep (same seeds, same variant) runs into a fresh
folder; the figures are medians over ``--repeats`` sweeps:

- ``runs_per_s``: runs / elapsed wall time, every worker's start-up included;
- ``overhead``: 1 - (sum of the runs' own times) / (workers x elapsed): start-up,
  scheduling, storing rows and idle workers at the end, as a fraction;
- ``startup_s``: the elapsed time of a sweep of one near-empty run per worker
  (spawning the workers, importing Pinocchio, building the robot, loading
  numba's cache), for scale: part of it is paid inside each worker's first
  run, so it is not subtracted from the overhead.

    python benchmarks/bench_sweep.py [--quick] [--json FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import machine, table, write_json  # noqa: E402

from mobman_pin.dynamics import robots  # noqa: E402
from mobman_pin.sweep import SceneSpec, Variant, run_sweep  # noqa: E402


def _sweep(backend: str, spec: SceneSpec, variant: Variant, scenes: int, workers: int, batch: int | None, seed: int = 0):
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # TIAGo's URDF inertias (tested in test_robots)
        return run_sweep(scenes=scenes, out=Path(tmp) / "s", spec=spec, densities=[0.15, 0.3], variants=[variant],
                         backend=backend, workers=workers, batch=batch, seed=seed)  # fmt: skip


def case(name: str, backend: str, spec: SceneSpec, variant: Variant, scenes: int, workers: int, repeats: int, batch: int | None = None) -> dict:
    """Median figures of ``repeats`` identical sweeps, and the start-up of that backend."""
    tiny = dataclasses.replace(spec, duration=0.01)
    startup = float(np.median([_sweep(backend, tiny, variant, workers, workers, 1).elapsed for _ in range(repeats)]))
    results = [_sweep(backend, spec, variant, scenes, workers, batch) for _ in range(repeats)]
    elapsed = float(np.median([r.elapsed for r in results]))
    run_time = float(np.median([r.run_time for r in results]))
    statuses = results[0].rows["status"].value_counts().to_dict()
    return {
        "case": name, "backend": backend, "robot": spec.robot, "variant": variant.key, "runs": results[0].ran,
        "workers": workers, "batch": batch, "elapsed_s": elapsed, "run_time_s": run_time,
        "runs_per_s": results[0].ran / elapsed, "mean_run_s": run_time / results[0].ran,
        "overhead": float(np.median([r.overhead for r in results])), "startup_s": startup, "statuses": statuses,
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs, one repeat")
    ap.add_argument("--json", help="write the results to this file")
    ap.add_argument("--workers", type=int, default=2)
    ns = ap.parse_args(argv)
    repeats = 1 if ns.quick else 3
    duration = 1.0 if ns.quick else 20.0
    scenes = 2 if ns.quick else 40
    plain = Variant(limits=False, escape="none")
    paper = SceneSpec(duration=duration)
    cases = [
        case("paper, plain law (compiled), pool", "pool", paper, plain, scenes, ns.workers, repeats),
        case("paper, plain law (compiled), pool, 1 run per task", "pool", paper, plain, scenes, ns.workers, repeats, batch=1),
        case("paper, default law (limits, detour), pool", "pool", paper, Variant(), max(2, scenes // 2), ns.workers, repeats),
    ]
    try:
        import distributed  # noqa: F401

        cases.append(case("paper, plain law (compiled), dask LocalCluster", "dask", paper, plain, scenes, ns.workers, repeats))
    except ImportError:
        print("dask.distributed is not installed: no Dask case")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        have_tiago = robots.available().get("tiago", False)
    if have_tiago:
        # TIAGo's links are meshes (coal's mesh distances): a run costs minutes, so a few scenes, once
        tiago = SceneSpec(robot="tiago", duration=duration)
        cases.append(case("tiago, its default law, pool", "pool", tiago, Variant(), max(2, scenes // 10), ns.workers, 1))
    print(table([(c["case"], c["runs"], f"{c['runs_per_s']:.2f}", f"{c['mean_run_s']:.2f}", f"{100 * c['overhead']:.1f} %",
                  f"{c['startup_s']:.1f}") for c in cases],
                ("case", "runs", "runs/s", "mean run [s]", "overhead", "start-up [s]")))  # fmt: skip
    pool = next(c for c in cases if c["case"] == "paper, plain law (compiled), pool")
    dask = next((c for c in cases if c["backend"] == "dask"), None)
    ratio = None if dask is None else dask["elapsed_s"] / pool["elapsed_s"]
    if ratio is not None:
        print(f"dask / pool elapsed, same sweep: {ratio:.3f}")
    write_json(ns.json, {"machine": machine(), "duration_s": duration, "repeats": repeats, "cases": cases, "dask_over_pool": ratio})
    return 0


if __name__ == "__main__":
    sys.exit(main())
