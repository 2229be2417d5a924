"""Running a benchmark script as a user would, for the smoke tests (test_benchmarks.py, test_bench_studies.py)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


def _refuse(name: str):
    raise ValueError(f"{name} is not JSON")


def run_script(script: str, *args: str) -> None:
    """Run benchmarks/<script> with ``args`` in a fresh interpreter; fail with its stderr's tail unless it exits 0."""
    run = subprocess.run([sys.executable, str(BENCH / script), *args], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]


def read_strict(path: Path) -> dict:
    """A script's JSON, strictly: NaN and Infinity are not JSON."""
    return json.loads(path.read_text(), parse_constant=_refuse)
