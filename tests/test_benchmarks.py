"""The benchmark scripts run from the installed package and write their JSON (no timing is asserted).

Marked ``bench`` (about a minute): ``pytest -m "not bench"`` skips them while developing; CI runs them.
The sweeps' and the named robots' scripts are in ``test_bench_studies.py``: pytest-xdist gives each file to one
worker, and the two files take about as long.
"""

from __future__ import annotations

import pytest
from bench_scripts import read_strict, run_script


@pytest.mark.bench
@pytest.mark.parametrize("script, keys", [
    ("bench_dynamics.py", {"machine", "per_call", "batch_states_per_s"}),
    ("bench_rollout.py", {"machine", "scenario", "batch"}),
    ("bench_scaling.py", {"machine", "dof", "primitives", "scans"}),
    ("bench_robots.py", {"machine", "robots"}),
])  # fmt: skip
def test_quick_benchmark_writes_json(tmp_path, script, keys):
    pytest.importorskip("numba")
    out = tmp_path / "result.json"
    extra = ["--out", str(tmp_path)] if script == "bench_scaling.py" else []
    run_script(script, "--quick", "--json", str(out), *extra)
    data = read_strict(out)
    assert keys <= set(data)
    if script == "bench_dynamics.py":  # the closed forms agree with Pinocchio in the benchmark too
        diffs = [r["max_rel_diff_vs_pinocchio"] for r in data["per_call"].values() if r["max_rel_diff_vs_pinocchio"] is not None]
        assert diffs and max(diffs) < 1e-10
    if script == "bench_scaling.py":
        assert (tmp_path / "scaling_dof.png").is_file() and (tmp_path / "scaling_obstacles.png").is_file()


def test_the_paired_benchmark_refuses_a_folder_that_is_no_checkout(tmp_path):
    """bench_pair.py times two checkouts turn by turn (too slow to run here: each worker compiles its engine)."""
    import subprocess
    import sys

    from bench_scripts import BENCH

    run = subprocess.run([sys.executable, str(BENCH / "bench_pair.py"), str(tmp_path), "."], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().endswith(f"error: a={tmp_path}: expected a checkout of mobman_pin (a folder holding mobman_pin/__init__.py)")
