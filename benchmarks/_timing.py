"""Timing helpers shared by the benchmark scripts: warm-up, repeated runs, medians."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable

import numpy as np

from mobman_pin import strict_json


def per_call(fn: Callable[[], object], n: int, repeats: int) -> dict[str, float]:
    """Median and spread (interquartile range) of the time per call [us] over ``repeats`` runs of ``n`` calls."""
    for _ in range(max(3, n // 10)):  # warm-up (and JIT compilation)
        fn()
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        runs.append((time.perf_counter() - t) / n * 1e6)
    q1, med, q3 = np.percentile(runs, [25, 50, 75])
    return {"median_us": float(med), "iqr_us": float(q3 - q1), "runs": len(runs)}


def machine() -> dict[str, object]:
    """What the numbers were measured on."""
    import pinocchio

    return {
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
    }


def write_json(path: str | None, payload: dict) -> None:
    if path:
        with open(path, "w") as f:
            f.write(strict_json.dumps(payload, indent=2))  # null, not NaN: every JSON file is strict
        print(f"wrote {path}")


def table(rows: list[tuple], header: tuple) -> str:
    cells = [tuple(str(c) for c in header)] + [tuple(str(c) for c in r) for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
