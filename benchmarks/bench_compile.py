"""The first run's compile time: the main job with an empty numba cache, against the same job warm.

The first ``python -m mobman_pin.run`` after an install compiles the engine
(numba, cached on disk); the run prints a notice with the time measured here.
Each repeat runs the main job twice in fresh processes, sharing a fresh
``NUMBA_CACHE_DIR``: cold (compiling), then warm (loading the cache). The
compile time is their difference; medians over ``--repeats``.

    python benchmarks/bench_compile.py [--repeats N] [--json FILE]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import machine, write_json  # noqa: E402


def _job(cache: Path, out: Path) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "mobman_pin.run", "--quiet", "--out", str(out)], env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if run.returncode != 0:
        raise SystemExit(f"the main job failed (exit {run.returncode}): {run.stderr[-2000:]}")
    return elapsed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=1, help="cold/warm pairs (default 1: each cold run takes a minute or more)")
    p.add_argument("--json", help="write the results here")
    ns = p.parse_args()
    cold, warm = [], []
    for _ in range(ns.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            cold.append(_job(Path(tmp) / "cache", Path(tmp) / "cold"))
            warm.append(_job(Path(tmp) / "cache", Path(tmp) / "warm"))
    c, w = float(np.median(cold)), float(np.median(warm))
    print(f"main job: cold {c:.1f} s, warm {w:.1f} s: compiling costs {c - w:.1f} s (median of {ns.repeats})")
    write_json(ns.json, {"machine": machine(), "repeats": ns.repeats, "cold_s": c, "warm_s": w, "compile_s": c - w})


if __name__ == "__main__":
    main()
