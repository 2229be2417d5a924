"""The benchmark scripts run from the installed package and write their JSON (no timing is asserted).

Marked ``bench`` (about a minute): ``pytest -m "not bench"`` skips them while developing; CI runs them.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


def _refuse(name: str):
    raise ValueError(f"{name} is not JSON")


@pytest.mark.bench
@pytest.mark.parametrize("script, keys", [
    ("bench_dynamics.py", {"machine", "per_call", "batch_states_per_s"}),
    ("bench_rollout.py", {"machine", "scenario", "batch"}),
    ("bench_scaling.py", {"machine", "dof", "primitives", "scans"}),
    ("bench_robots.py", {"machine", "robots"}),
    ("bench_sweep.py", {"machine", "cases", "dask_over_pool"}),
    ("bench_named.py", {"machine", "runs", "standoff"}),
])  # fmt: skip
def test_quick_benchmark_writes_json(tmp_path, script, keys):
    pytest.importorskip("numba")
    out = tmp_path / "result.json"
    extra = ["--out", str(tmp_path)] if script == "bench_scaling.py" else []
    run = subprocess.run([sys.executable, str(BENCH / script), "--quick", "--json", str(out), *extra],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    data = json.loads(out.read_text(), parse_constant=_refuse)  # strict: NaN and Infinity are not JSON
    assert keys <= set(data)
    if script == "bench_dynamics.py":  # the closed forms agree with Pinocchio in the benchmark too
        diffs = [r["max_rel_diff_vs_pinocchio"] for r in data["per_call"].values() if r["max_rel_diff_vs_pinocchio"] is not None]
        assert diffs and max(diffs) < 1e-10
    if script == "bench_scaling.py":
        assert (tmp_path / "scaling_dof.png").is_file() and (tmp_path / "scaling_obstacles.png").is_file()


@pytest.mark.bench
def test_the_planner_study_runs_every_robot_and_planner(tmp_path):
    """benchmarks/planner_study.py at a hundredth of a percent of its scenes: every robot and planner, strict JSON."""
    pytest.importorskip("numba")
    out = tmp_path / "study.json"
    run = subprocess.run([sys.executable, str(BENCH / "planner_study.py"), "--scale", "0.003", "--out", str(tmp_path / "s"), "--json", str(out)],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    data = json.loads(out.read_text(), parse_constant=_refuse)
    assert [(o["robot"], o["planner"]) for o in data["overall"]] == [
        ("paper", "guided"), ("paper", "field"), ("tiago", "guided"), ("stretch", "guided"), ("albert", "guided")]
    assert all(o["scenes"] == 3 for o in data["overall"]) and len(data["groups"]) == 15
