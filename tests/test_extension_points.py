"""The extension points are real: a planner written in a file of its own runs on both engines, held equal per query."""

from __future__ import annotations

import numpy as np
import pytest
from planner_straight import StraightPlanner

from mobman_pin import ScenarioError
from mobman_pin.engine import loop
from mobman_pin.pipeline import build_controller, run_scenario
from mobman_pin.planner import planner_names, register_planner, unregister_planner
from mobman_pin.scenario import build_robot, paper_scenario, scenario_from_dict


@pytest.fixture
def straight():
    planner = register_planner(StraightPlanner())
    yield planner
    unregister_planner("straight")


def test_a_registered_planner_is_a_scenario_choice(straight):
    base = {"start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]},
            "goal": {"x": 2.0, "y": 1.0, "phi_deg": 30.0, "theta_deg": [60, 10, 20]}}  # fmt: skip
    assert "straight" in planner_names()
    assert scenario_from_dict({**base, "planner": "straight"}).planner == "straight"


def test_an_unregistered_planner_is_refused_by_name():
    with pytest.raises(ScenarioError, match=r"^planner='straight' is not a planner; choose one of \['guided', 'field'\]$"):
        paper_scenario().replace(planner="straight")
    with pytest.raises(ScenarioError, match=r"^planner 'guided' is built in; it stays registered$"):
        unregister_planner("guided")
    with pytest.raises(ScenarioError, match=r"^a planner named 'guided' is registered already \(GuidedPlanner\)$"):
        register_planner(type("Other", (), {"name": "guided", "plan": lambda self, r: None})())


def test_a_registered_planner_runs_on_both_engines_equal_per_query(straight, rng):
    """The straight planner on an open floor: the Python law and the compiled loop agree per query, and both arrive."""
    sc = paper_scenario().replace(planner="straight", obstacles=(), q_goal=paper_scenario().q_start + np.array([1.5, 0.8, 0.3, 0.2, 0.1, -0.2]),
                                  duration=25.0)  # fmt: skip
    robot = build_robot(sc)
    controller = build_controller(robot, sc)
    assert controller.guide is not None and controller.guide.path.shape == (2, 3)
    checked = 0
    for _ in range(6):
        q = sc.q_start + rng.normal(0.0, 0.05, robot.nq)
        v = rng.normal(0.0, 0.3, robot.nv)
        controller.guide.reset()
        python = controller(q, v)
        compiled = loop.law_at(controller, q, v)
        np.testing.assert_allclose(compiled.tau, python.tau, rtol=1e-9, atol=1e-9)  # no obstacles: the same leaves, rounding apart
        checked += 1
    assert checked == 6
    for engine in ("pinocchio", "compiled"):
        run = run_scenario(sc, robot=robot, engine=engine)
        assert run.result.status == "converged", (engine, run.result.message)
        assert run.result.goal_reached()["configuration"], engine


@pytest.fixture
def height():
    from task_height import FrameHeight, pinocchio_rows, tree_rows

    from mobman_pin.control.tasks import register_task, unregister_task

    register_task(FrameHeight, axes=("z",), pinocchio_rows=pinocchio_rows, tree_rows=tree_rows)
    yield FrameHeight
    unregister_task("height")


def test_a_registered_task_kind_runs_on_both_engines_equal_per_query(height, rng):
    """The height task of its own file, with the base point: the Python law and the compiled loop agree per query."""
    from mobman_pin.control.tasks import BasePoint

    sc = paper_scenario().replace(tasks=(height(), BasePoint()), planner="field", escape="none", obstacles=(), X_goal=None)
    robot = build_robot(sc)
    controller = build_controller(robot, sc)
    assert controller.tasks.names() == ["A.z", "L.x", "L.y"]
    checked = 0
    for _ in range(6):
        q = sc.q_start + rng.normal(0.0, 0.2, robot.nq)
        v = rng.normal(0.0, 0.5, robot.nv)
        python = controller(q, v)
        compiled = loop.law_at(controller, q, v)
        np.testing.assert_allclose(compiled.X, python.X, rtol=0, atol=1e-12)
        np.testing.assert_allclose(compiled.tau, python.tau, rtol=1e-9, atol=1e-9)
        checked += 1
    assert checked == 6
    data = {"start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]},
            "goal": {"x": 2.0, "y": 1.0, "phi_deg": 30.0, "theta_deg": [60, 10, 20]},
            "tasks": [{"kind": "height"}, {"kind": "base"}], "planner": "field"}  # fmt: skip
    assert type(scenario_from_dict(data).tasks[0]) is height


def test_an_unregistered_task_kind_is_refused_by_name():
    data = {"start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]},
            "goal": {"x": 2.0, "y": 1.0, "phi_deg": 30.0, "theta_deg": [60, 10, 20]}, "tasks": [{"kind": "height"}]}  # fmt: skip
    with pytest.raises(ScenarioError, match=r"^scenario: field 'tasks\[0\]\.kind': expected one of \['position', 'orientation', 'base'\], got 'height'$"):
        scenario_from_dict(data)


def test_a_task_kind_without_tree_rows_takes_the_pinocchio_engine():
    """A kind registered with its Pinocchio rows only: the compiled engine refuses it by name, "auto" runs Pinocchio."""
    from dataclasses import dataclass

    from task_height import pinocchio_rows

    from mobman_pin.control.tasks import BasePoint, register_task, unregister_task

    @dataclass(frozen=True)
    class Height:
        frame: str | None = None
        kp: float | None = None
        kv: float | None = None
        kind = "python_height"
        dim = 1

    register_task(Height, axes=("z",), pinocchio_rows=pinocchio_rows)
    try:
        sc = paper_scenario().replace(tasks=(Height(), BasePoint()), planner="field", escape="none", obstacles=(), duration=0.05)
        with pytest.raises(ScenarioError, match=r"task kind 'python_height' has no rows on the tree \(register_task\(\.\.\., tree_rows=\)\)"):
            run_scenario(sc, engine="compiled")
        assert run_scenario(sc, engine="auto").engine_name == "pinocchio"
    finally:
        unregister_task("python_height")
