"""Sweeps: seeded scenes, variants, rows that resume, the same rows on the process pool and on Dask, bad input.

The runs here are short (2 s of simulation at dt = 5 ms, compiled engine) so that what is tested is the
sweep's plumbing; the planner's outcomes are tested in test_planning.py.
"""

from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
import pytest

from mobman_pin import ScenarioError, SweepError
from mobman_pin.geometry.obstacles import ScannedObstacle
from mobman_pin.geometry.proximity import RobotProximity
from mobman_pin.scenario import build_robot
from mobman_pin.sweep import (
    SceneSpec,
    Variant,
    random_scene,
    run_sweep,
    summary,
    sweep_tasks,
    variant_grid,
    wilson,
)
from mobman_pin.sweep.backends import run_pool
from mobman_pin.sweep.runner import NONDETERMINISTIC, ROW_COLUMNS, run_task
from mobman_pin.sweep.scenes import GOAL_JOINTS, template

pd = pytest.importorskip("pandas")

SHORT = SceneSpec(duration=2.0, dt=5e-3, density=0.3)
PLAIN = {"limits": False, "escape": "none", "planner": "field"}  # the paper's field, whose repulsion reaches 1 m
VARIANTS = variant_grid({"repulsion": ["whole-body", "paper"]}, PLAIN)


@pytest.fixture(scope="module")
def paper():
    return build_robot(template("paper"))


def _fingerprint(seed: int) -> list:
    sc = random_scene(seed, SHORT).scenario
    return [sc.q_goal.tolist(), [(o.name, np.asarray(getattr(o, "source", o).center).tolist()) for o in sc.obstacles]]


# ---------------------------------------------------------------- scenes
def test_scene_is_a_function_of_its_seed_in_any_process():
    here = [_fingerprint(s) for s in (3, 4)]
    with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as pool:
        there = list(pool.map(_fingerprint, (3, 4)))
    assert here == there
    assert here[0] != here[1]


def test_scenes_are_what_the_spec_says(paper):
    checked = obstacles = scanned = 0
    for seed in range(12):
        scene = random_scene(seed, SHORT, robot=paper)
        sc = scene.scenario
        d = float(np.hypot(*sc.q_goal[:2]))
        assert SHORT.distance[0] <= d <= SHORT.distance[1]
        assert abs(math.degrees(math.atan2(sc.q_goal[1], sc.q_goal[0]))) <= SHORT.spread + 1e-9
        for k, (lo, hi) in enumerate(GOAL_JOINTS):
            assert lo - 1e-9 <= math.degrees(sc.q_goal[3 + k]) <= hi + 1e-9
        assert len(sc.obstacles) + scene.dropped == round(SHORT.density * d * SHORT.corridor)
        near = RobotProximity(paper, sc.obstacles)
        for q in (sc.q_start, sc.q_goal):
            if sc.obstacles:
                # the margin is measured to the whole obstacle; a scan is part of it, so at least as far
                assert near.clearances(near.pairs(q)).min() >= SHORT.margin - 1e-9
        along = sc.q_goal[:2] / d
        for o in sc.obstacles:
            c = np.asarray(getattr(o, "source", o).center)
            assert -1e-9 <= c[:2] @ along <= d + 1e-9
            assert abs(c[0] * along[1] - c[1] * along[0]) <= SHORT.corridor / 2 + 1e-9
            scanned += isinstance(o, ScannedObstacle)
            obstacles += 1
        checked += 1
    assert checked == 12 and obstacles >= 30 and scanned >= 3


def test_scene_spec_refuses_out_of_range_values():
    with pytest.raises(ScenarioError, match=r"^scene density=3\.0 is out of range: expected a number in \[0, 2\]$"):
        SceneSpec(density=3.0)
    with pytest.raises(ScenarioError, match=r"^scene robot='r2d2': expected a named robot, one of \['albert', 'paper', 'stretch', 'tiago'\], a scenario file \(\.toml, \.json\) or a URDF or xacro file$"):
        SceneSpec(robot="r2d2")
    with pytest.raises(ScenarioError, match=r"^scene kinds=\['cone'\]"):
        SceneSpec(kinds=("cone",))
    with pytest.raises(ScenarioError, match=r"^seed=-1: expected an integer >= 0$"):
        random_scene(-1)


# ---------------------------------------------------------------- variants
def test_variant_changes_the_scenario():
    sc = template("paper")
    v = Variant(repulsion="paper", kp=3.0, kv="critical", k0=0.5, rho0=0.8, limits=False, escape="none").apply(sc)
    assert (v.repulsion, v.kp, v.k0, v.rho0, v.limits, v.escape) == ("paper", 3.0, 0.5, 0.8, False, "none")
    assert v.kv == pytest.approx(2.0 * math.sqrt(3.0), rel=1e-15)
    kept = Variant().apply(sc)
    assert (kept.repulsion, kept.kp, kept.kv, kept.limits, kept.escape) == (sc.repulsion, sc.kp, sc.kv, sc.limits, sc.escape)


def test_variant_errors_name_the_field():
    with pytest.raises(ScenarioError, match=r"^unknown variant field 'kd': expected one of \['repulsion', 'kp', 'kv', 'k0', 'rho0', 'limits', 'escape', 'law', 'goal_scaling', 'planner'\]$"):
        variant_grid({"kd": [1.0]})
    with pytest.raises(ScenarioError, match=r"^variant repulsion='magnetic': expected one of \['whole-body', 'inertial', 'paper'\]$"):
        Variant(repulsion="magnetic")
    with pytest.raises(ScenarioError, match=r"^variant kv=-1\.0: expected a number >= 0 and at most 1e\+06, or 'critical'$"):
        Variant(kv=-1.0)
    assert len(variant_grid({"kv": [1.0, "critical"], "repulsion": ["paper", "whole-body"]})) == 4


# ---------------------------------------------------------------- summary
def test_wilson_interval_matches_the_textbook():
    # Wilson (1927) at 95 %: 0/10 -> [0, 0.2775], 5/10 -> [0.2366, 0.7634], 10/10 -> [0.7225, 1]
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)


def test_summary_counts_each_outcome():
    rows = pd.DataFrame(
        {"variant": ["a"] * 4 + ["b"] * 2, "repulsion": ["paper"] * 4 + ["whole-body"] * 2,
         "status": ["converged", "converged", "collision", "local minimum", "converged", "error"],
         "t_converged": [3.0, 5.0, np.nan, np.nan, 7.0, np.nan], "peak_tau_ratio": [0.5, 2.0, 1.0, 3.0, 0.1, np.nan],
         "wall_time": [1.0] * 6}
    )  # fmt: skip
    s = summary(rows).set_index("variant")
    assert s.loc["a", "n"] == 4 and s.loc["a", "converged"] == 0.5 and s.loc["a", "collision"] == 0.25
    assert s.loc["a", "t_converged_median"] == 4.0 and s.loc["a", "over_limit"] == 0.5
    assert s.loc["b", "converged"] == 0.5 and s.loc["b", "error"] == 0.5
    assert s.loc["a", "label"] == "repulsion=paper"


def test_variants_that_resolve_alike_keep_their_own_labels():
    """kv = 2 and kv = 'critical' are one damping where kp = 1: each keeps its own label.

    TurtleBot3's and LoCoBot's scenarios have kp = 1, so the rows' resolved kv is 2.0 for both, and the summary printed
    two rows labelled alike. The label comes from the variants.
    """
    two, crit = Variant(kv=2.0, repulsion="paper"), Variant(kv="critical", repulsion="paper")
    rows = pd.DataFrame({"variant": [two.key, crit.key], "repulsion": ["paper"] * 2, "kv": [2.0, 2.0], "status": ["converged"] * 2,
                         "t_converged": [1.0, 1.0], "peak_tau_ratio": [0.5, 0.5], "wall_time": [1.0, 1.0]})  # fmt: skip
    assert summary(rows)["label"].tolist() == ["kv=2", "kv=critical"]


def test_blow_up_values_stay_out_of_the_medians():
    """A diverged row's peak torque (1e10 x the limit) is how it failed, not what the law asks: it is left out."""
    rows = pd.DataFrame(
        {"variant": ["a"] * 4, "repulsion": ["paper"] * 4, "status": ["converged", "converged", "diverged", "diverged"],
         "t_converged": [3.0, 5.0, np.nan, np.nan], "peak_tau_ratio": [0.5, 0.7, 9.45e10, 3e9], "wall_time": [1.0] * 4}
    )  # fmt: skip
    s = summary(rows).iloc[0]
    assert s["peak_tau_ratio_median"] == pytest.approx(0.6) and s["over_limit"] == 0.0
    assert s["diverged"] == 0.5


# ---------------------------------------------------------------- runs and rows
def test_a_row_is_its_run(paper):
    from mobman_pin.pipeline import run_scenario

    tasks = sweep_tasks(2, SHORT, [0.3], VARIANTS, seed=5)
    rows = [run_task(t) for t in tasks]
    assert [r["variant"] for r in rows] == [v.key for v in VARIANTS] * 2
    for t, row in zip(tasks, rows, strict=True):
        sc = Variant(**t.variant).apply(random_scene(t.seed, SHORT, robot=paper).scenario)
        run = run_scenario(sc, robot=paper)
        assert row["status"] == run.result.status and row["error"] == ""
        assert row["repulsion"] == sc.repulsion and row["engine"] == "compiled"
        assert row["t_end"] == run.result.t[-1] and row["steps"] == len(run.result.t)
        assert row["min_clearance"] == run.result.clearance.min()
        assert row["final_task_error"] == run.result.task_error[-1]
    # the repulsion mode reaches the run: its two variants end in different states
    assert rows[0]["final_task_error"] != rows[1]["final_task_error"]


def test_a_run_that_raises_is_an_error_row():
    task = sweep_tasks(1, SHORT, [0.3], VARIANTS)[0]._replace(spec={**sweep_tasks(1, SHORT, [0.3], VARIANTS)[0].spec, "dt": 1.0})
    row = run_task(task)
    assert row["status"] == "error"
    assert row["error"] == "ScenarioError: scene dt=1.0 is out of range: expected a number in [1e-05, 0.05]"
    assert set(row) == set(ROW_COLUMNS)


def _kill_on_seed_one(batch):
    from mobman_pin.sweep.runner import run_batch

    if any(t.seed == 1 for t in batch):
        os._exit(3)  # the worker dies, as after a segfault
    return run_batch(batch)


def test_a_dead_worker_loses_only_its_own_task():
    tasks = sweep_tasks(3, SHORT.__class__(duration=0.05, dt=5e-3), [0.0], [Variant(**PLAIN)])
    done, lost = [], []
    run_pool(
        [tasks[:2], tasks[2:]], 2, lambda b, rows: done.extend(rows), lambda b, why: lost.extend((t.seed, why) for t in b),
        fn=_kill_on_seed_one,
    )  # fmt: skip
    assert sorted(r["seed"] for r in done) == [0, 2]
    assert lost == [(1, "the worker process died while running it (three times)")]


def _same_rows(a, b) -> None:
    cols = [c for c in ROW_COLUMNS if c not in NONDETERMINISTIC]
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True), check_exact=True)


def test_sweep_resumes_extends_and_refuses_another_definition(tmp_path):
    out = tmp_path / "s"
    first = run_sweep(scenes=2, out=out, spec=SHORT, densities=[0.1, 0.3], variants=VARIANTS, workers=2, batch=1)
    assert (first.ran, first.skipped, first.lost, len(first.rows)) == (4, 0, 0, 4)
    assert list(first.rows["density"]) == [0.1, 0.1, 0.3, 0.3] and (first.rows["status"] != "error").all()
    stale = out / "rows" / ".part-000009-1.parquet.tmp"  # a write cut off by an interrupt
    stale.write_bytes(b"half a parquet file")
    again = run_sweep(scenes=2, out=out, spec=SHORT, densities=[0.1, 0.3], variants=VARIANTS, workers=2)
    assert not stale.exists()
    assert (again.ran, again.skipped) == (0, 4)
    _same_rows(first.rows, again.rows)
    more = run_sweep(scenes=3, out=out, spec=SHORT, densities=[0.1, 0.3], variants=VARIANTS, workers=2)
    assert (more.ran, more.skipped, len(more.rows)) == (2, 4, 6)
    _same_rows(first.rows, more.rows.iloc[:4])
    with pytest.raises(SweepError, match=r"holds rows of a different sweep .* pass overwrite \(--overwrite\) to delete them$"):
        run_sweep(scenes=2, out=out, spec=SHORT, densities=[0.2], variants=VARIANTS)
    fresh = run_sweep(scenes=1, out=out, spec=SHORT, densities=[0.2], variants=VARIANTS[:1], workers=1, overwrite=True)
    assert (fresh.ran, fresh.skipped, len(fresh.rows)) == (1, 0, 1)


def test_dask_gives_the_pool_s_rows(tmp_path):
    pytest.importorskip("distributed")
    kw = dict(scenes=3, spec=SHORT, densities=[0.3], variants=VARIANTS, workers=2, batch=2, fmt="csv")
    pool = run_sweep(out=tmp_path / "pool", backend="pool", **kw)
    dask = run_sweep(out=tmp_path / "dask", backend="dask", **kw)
    assert len(pool.rows) == 6 and (pool.rows["status"] != "error").all()
    _same_rows(pool.rows, dask.rows)


def test_unreachable_scheduler_fails_fast(tmp_path):
    pytest.importorskip("distributed")
    start = time.perf_counter()
    with pytest.raises(SweepError, match=r"^cannot reach the Dask scheduler at 'tcp://127\.0\.0\.1:9' within 5 s"):
        run_sweep(scenes=1, out=tmp_path / "s", spec=SHORT, variants=VARIANTS, backend="dask", scheduler="tcp://127.0.0.1:9")
    assert time.perf_counter() - start < 20.0


# ---------------------------------------------------------------- the command
def _cli(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mobman_pin.sweep", *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_cli_writes_rows_table_and_plots(tmp_path):
    out = tmp_path / "cli"
    args = ("--scenes", "4", "--densities", "0.1,0.3", "--duration", "1", "--dt", "0.005", "--workers", "2",
            "--vary", "kp=1,2", "--vary", "kv=1,critical", "--set", "limits=false", "--set", "escape=none", "--out", str(out))  # fmt: skip
    p = _cli(*args, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "ran 16 runs (0 already done)" in p.stdout
    for name in ("rows.parquet", "summary.csv", "summary.md", "success_vs_density.png", "outcome_map.png", "sweep.json"):
        assert (out / name).is_file(), name
    assert len(pd.read_parquet(out / "rows.parquet")) == 16
    p = _cli(*args, cwd=tmp_path)
    assert p.returncode == 0 and "ran 0 runs (16 already done)" in p.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--densities", "3"), "error: scene density=3.0 is out of range: expected a number in [0, 2]"),
        (("--vary", "kd=1,2"), "error: unknown variant field 'kd': expected one of ['repulsion', 'kp', 'kv', 'k0', 'rho0', 'limits', 'escape', 'law', 'goal_scaling', 'planner']"),
        (("--scenes", "0"), "error: scenes=0: expected an integer in [1, 100000] (every scene is drawn before the first run)"),
        (("--vary", "kv=1,2", "--set", "kv=3"), "error: variant field 'kv' is both swept (--vary) and held (--set)"),
        (("--backend", "pool", "--scheduler", "tcp://127.0.0.1:9"), "error: a scheduler address needs backend 'dask'"),
    ],
)
def test_cli_bad_input_exits_2_with_the_reason(tmp_path, args, message):
    p = _cli(*args, "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1] == message


@pytest.mark.parametrize("group", [True, False], ids=["ctrl-c to the process group", "sigint to the client only"])
def test_ctrl_c_keeps_the_rows_and_the_same_command_resumes(tmp_path, group):
    import signal

    out = tmp_path / "cut"
    # 80 runs of up to 20 s simulated (about half a second each): the rest of the sweep would take 20 s or more
    args = [sys.executable, "-m", "mobman_pin.sweep", "--scenes", "40", "--densities", "0.3", "--duration", "20", "--dt", "0.005",
            "--workers", "2", "--batch", "1", "--vary", "repulsion=whole-body,paper", "--set", "limits=false", "--set", "escape=none",
            "--set", "planner=field", "--out", str(out), "--quiet"]  # fmt: skip  (the field stalls: the guided planner would be done first)
    p = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list((out / "rows").glob("part-*.parquet"))) < 2:
        time.sleep(0.05)
    if group:
        os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C sends: the whole process group
    else:
        p.send_signal(signal.SIGINT)  # the client alone: it must not wait for the rest of the sweep
    signalled = time.monotonic()
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert time.monotonic() - signalled < 12.0  # the runs under way (a few) finish; the others are dropped
    assert err.strip().splitlines()[-1] == f"error: interrupted; the rows written so far are kept in {out}/: run the same command to resume"
    kept = len(list((out / "rows").glob("part-*.parquet")))  # complete parts: one run each
    assert 2 <= kept < 80
    if group:
        done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr
        assert f"ran {80 - kept} runs ({kept} already done)" in done.stdout


def test_outcome_map_keeps_critical_damping_in_one_column():
    from mobman_pin.sweep.report import outcome_grid

    keys = {(kp, kv): Variant(kp=kp, kv=kv).key for kp in (1.0, 4.0) for kv in (1.0, "critical")}
    rows = pd.DataFrame(
        [{"variant": keys[kp, kv], "kp": kp, "kv": 2.0 * math.sqrt(kp) if kv == "critical" else kv, "status": s}
         for (kp, kv), statuses in {(1.0, 1.0): ["converged", "collision"], (1.0, "critical"): ["converged"] * 3,
                                    (4.0, 1.0): ["local minimum"], (4.0, "critical"): ["converged", "local minimum"]}.items()
         for s in statuses]
    )  # fmt: skip
    xs, ys, rate, runs = outcome_grid(rows, "kp", "kv")
    assert xs == [1.0, 4.0] and ys == [1.0, "critical"]
    np.testing.assert_array_equal(runs, [[2, 1], [3, 2]])
    np.testing.assert_array_equal(rate, [[0.5, 0.0], [1.0, 0.5]])


def test_a_diverged_row_keeps_its_message():
    """A run that ends in an error (here a divergence) is a row with the run's status and its message."""
    from types import SimpleNamespace

    from mobman_pin import DivergenceError
    from mobman_pin.pipeline import run_scenario
    from mobman_pin.scenario import paper_scenario
    from mobman_pin.sweep.runner import outcome

    res = run_scenario(paper_scenario().replace(duration=0.01)).result
    ctl = SimpleNamespace(firas=SimpleNamespace(rho0=1.0), goal_scaling=None)
    run = SimpleNamespace(result=res, error=DivergenceError("blow-up at t = 0.934 s", res), engine_name="compiled", controller=ctl, plan=None)
    row = outcome(run)
    assert row["error"] == "DivergenceError: blow-up at t = 0.934 s" and row["engine"] == "compiled"
    assert "error" not in outcome(SimpleNamespace(result=res, error=None, engine_name="compiled", controller=ctl, plan=None))


def test_a_scan_that_reads_in_collision_at_the_start_is_known_whole():
    """TIAGo's scene 37 at 0.15 / m^2: a ball 0.3 m clear of the robot whose scan coal reads at -0.025 m; the scene keeps it whole."""
    pytest.importorskip("example_robot_data")
    from mobman_pin.pipeline import build_controller, check_start
    from mobman_pin.scenario import build_robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # TIAGo's inertia warnings
        sc = random_scene(37, SceneSpec(robot="tiago", density=0.15)).scenario
        robot = build_robot(sc)
        controller = build_controller(robot, sc)
    check_start(robot, sc, controller)  # raised "the start is in collision with obstacle 'ball 1 (scanned)'" before
    assert any(o.name.startswith("ball 1") for o in sc.obstacles)


# ---------------------------------------------------------------- any robot (issue 37)
def _unequal_spec(folder):
    import unequal_wheels

    (folder / "unequal.urdf").write_text(unequal_wheels.urdf_text())
    table = {"wheel_joints": ["right_wheel_joint", "left_wheel_joint"], "ee_frame": "link3"}
    return SceneSpec(robot=str(folder / "unequal.urdf"), robot_table=table, duration=2.0, dt=5e-3, density=0.3)


def test_a_sweep_of_a_urdf_runs_that_robot_on_every_backend(tmp_path):
    import unequal_wheels

    spec = _unequal_spec(tmp_path)
    scene = random_scene(7, spec).scenario
    assert (scene.robot, dict(scene.robot_options)["ee_frame"]) == (spec.robot, "link3")
    assert build_robot(scene).drive.radii == unequal_wheels.RADII  # the file's own robot, not the paper's
    kw = dict(scenes=2, spec=spec, densities=[0.3], variants=VARIANTS[:1], workers=2, batch=1, fmt="csv")
    pool = run_sweep(out=tmp_path / "pool", backend="pool", **kw)
    assert len(pool.rows) == 2 and (pool.rows["status"] != "error").all(), pool.rows["error"].tolist()
    # the workers ran the table's robot (its end effector link3, not the URDF's default A): the rows are the runs drawn here
    from mobman_pin import run_scenario

    for _, row in pool.rows.iterrows():
        sc = Variant(**VARIANTS[0].fields()).apply(random_scene(int(row["seed"]), spec).scenario)
        run = run_scenario(sc)
        assert build_robot(sc).ee_frame == "link3"
        assert (row["steps"], row["final_task_error"]) == (len(run.result.t), pytest.approx(float(run.result.task_error[-1]), rel=1e-9))
    if importlib.util.find_spec("distributed") is not None:
        _same_rows(pool.rows, run_sweep(out=tmp_path / "dask", backend="dask", **kw).rows)
    again = run_sweep(out=tmp_path / "pool", backend="pool", **kw)  # resumes: the definition holds the robot's table
    assert (again.ran, again.skipped) == (0, 2)


def test_a_scenario_file_is_the_scenes_template(tmp_path):
    (tmp_path / "meshless").mkdir()
    import unequal_wheels

    (tmp_path / "meshless" / "u.urdf").write_text(unequal_wheels.urdf_text())
    (tmp_path / "s.toml").write_text(
        'name = "u"\n[robot]\nurdf = "meshless/u.urdf"\nwheel_joints = ["right_wheel_joint", "left_wheel_joint"]\nee_frame = "A"\n'
        "[start]\nx = 0.0\ny = 0.0\nphi_deg = 0.0\ntheta_deg = [10.0, 40.0, 80.0]\n"
        "[goal]\nx = 1.0\ny = 0.0\nphi_deg = 0.0\ntheta_deg = [20.0, 30.0, 50.0]\n[gains]\nkp = 3.0\n"
    )  # fmt: skip
    scene = random_scene(3, SceneSpec(robot=str(tmp_path / "s.toml"), duration=2.0, dt=5e-3)).scenario
    assert np.degrees(scene.q_start[3:]).round(9).tolist() == [10.0, 40.0, 80.0]
    assert np.degrees(scene.q_goal[3:]).round(9).tolist() == [20.0, 30.0, 50.0]  # the file's goal joints, not drawn
    assert (scene.kp, scene.robot) == (3.0, str(tmp_path / "meshless" / "u.urdf"))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"robot": "nope"}, "scene robot='nope': expected a named robot, one of ['albert', 'paper', 'stretch', 'tiago'], a scenario file "
                        "(.toml, .json) or a URDF or xacro file"),
    ({"robot": "/nowhere/r.urdf"}, "scene robot='/nowhere/r.urdf': no such file"),
    ({"robot": "paper", "robot_table": {"ee_frame": "A"}}, "scene robot_table={'ee_frame': 'A'}: expected the options of a URDF or "
                                                           "xacro robot (a table without urdf or name), and only with robot = such a file"),
])  # fmt: skip
def test_scene_spec_names_a_robot_it_cannot_use(kwargs, message):
    with pytest.raises(ScenarioError) as err:
        SceneSpec(**kwargs)
    assert str(err.value) == message
