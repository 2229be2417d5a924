"""The benchmark scripts that run sweeps and named robots, from the installed package (no timing is asserted).

The other scripts' smoke runs are in ``test_benchmarks.py``, split so that pytest-xdist can give the two
files to two workers. Marked ``bench``: ``pytest -m "not bench"`` skips them while developing; CI runs them.
"""

from __future__ import annotations

import pytest
from bench_scripts import read_strict, run_script


@pytest.mark.bench
@pytest.mark.parametrize("script, keys", [
    ("bench_sweep.py", {"machine", "cases", "dask_over_pool"}),
    ("bench_named.py", {"machine", "runs", "standoff"}),
])  # fmt: skip
def test_quick_benchmark_writes_json(tmp_path, script, keys):
    pytest.importorskip("numba")
    out = tmp_path / "result.json"
    run_script(script, "--quick", "--json", str(out))
    assert keys <= set(read_strict(out))


@pytest.mark.bench
def test_the_planner_study_runs_every_robot_and_planner(tmp_path):
    """benchmarks/planner_study.py at a hundredth of a percent of its scenes: every robot and planner, strict JSON."""
    pytest.importorskip("numba")
    out = tmp_path / "study.json"
    run_script("planner_study.py", "--scale", "0.003", "--out", str(tmp_path / "s"), "--json", str(out))
    data = read_strict(out)
    assert [(o["robot"], o["planner"]) for o in data["overall"]] == [
        ("paper", "guided"), ("paper", "field"), ("tiago", "guided"), ("stretch", "guided"), ("albert", "guided")]
    assert all(o["scenes"] == 3 for o in data["overall"]) and len(data["groups"]) == 15
