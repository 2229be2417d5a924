"""The extension points are real: a planner written in a file of its own runs on both engines, held equal per query."""

from __future__ import annotations

import numpy as np
import pytest
from planner_straight import StraightPlanner

from mobman_pin import Polytope, ScenarioError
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


@pytest.fixture
def ngon():
    from shape_ngon import SCHEMA, Ngon

    from mobman_pin.geometry.shapes import register_shape, unregister_shape

    register_shape("ngon", Ngon, schema=SCHEMA)
    yield Ngon
    unregister_shape("ngon")


_NGON_SCENE = {
    "start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]},
    "goal": {"x": 3.0, "y": 1.0, "phi_deg": 0.0, "theta_deg": [30, 40, 60]},
    "obstacles": [{"kind": "ngon", "name": "hex", "center": [1.5, 0.5, 0.4], "radius": 0.3, "height": 1.0, "yaw_deg": 15}],
}


def test_a_registered_shape_is_a_scenario_kind(ngon):
    """The schema is read as declared (the default sides, degrees to radians), and its fields are checked by name."""
    hexagon = scenario_from_dict(_NGON_SCENE).obstacles[0]
    assert type(hexagon) is ngon and hexagon.sides == 6 and hexagon.yaw == pytest.approx(np.radians(15.0))
    a = np.radians(15.0) + np.pi / 3 * np.arange(6)  # the outline routes and plots see: the six corners, by hand
    corners = np.column_stack([1.5 + 0.3 * np.cos(a), 0.5 + 0.3 * np.sin(a)])
    outline = hexagon.floor_outline().points
    assert len(outline) == 6 and max(np.min(np.linalg.norm(corners - p, axis=1)) for p in outline) < 1e-12
    bad = {**_NGON_SCENE, "obstacles": [{**_NGON_SCENE["obstacles"][0], "sides": 2}]}
    with pytest.raises(ScenarioError, match=r"^scenario: field 'obstacles\[0\]\.sides': expected an integer from 3 to 1024, got 2$"):
        scenario_from_dict(bad)
    bad = {**_NGON_SCENE, "obstacles": [{**_NGON_SCENE["obstacles"][0], "size": [1, 1, 1]}]}
    with pytest.raises(ScenarioError, match=r"^scenario: field 'obstacles\[0\]\.size': unknown field; valid fields are "
                                            r"\['kind', 'name', 'center', 'radius', 'height', 'sides', 'yaw_deg'\], got \[1, 1, 1\]$"):  # fmt: skip
        scenario_from_dict(bad)


def test_an_unregistered_shape_is_refused_by_name():
    from mobman_pin.geometry.shapes import Field, register_shape, unregister_shape

    with pytest.raises(ScenarioError, match=r"^scenario: field 'obstacles\[0\]\.kind': expected one of \['sphere', 'box', 'cylinder', 'scan'\], got 'ngon'$"):
        scenario_from_dict(_NGON_SCENE)
    with pytest.raises(ScenarioError, match=r"^shape kind 'box' is built in; it stays registered$"):
        unregister_shape("box")
    with pytest.raises(ScenarioError, match=r"^shape kind 'scan' is registered already \(ScannedObstacle\)$"):
        register_shape("scan", Polytope, schema={})
    with pytest.raises(ScenarioError, match=r"^shape kind 'cone': field 'r' must be a Field of a type in \['number', 'positive', 'integer', 'degrees', "
                                            r"'vector3', 'sizes3'\], got Field\(type='float'"):  # fmt: skip
        register_shape("cone", Polytope, schema={"r": Field("float")})


def test_a_registered_shape_runs_on_both_engines_equal_per_query(ngon):
    """The hexagon of its own file: coal's pairs and the package's GJK agree per query, so do the two laws, both arrive.

    The reference is coal on the shape's ``coal.Convex`` (GJK to 1e-10 m); the compiled engine measures the packed hull
    by its own GJK (to 1e-11 relative): per pair within 1e-9 m.
    """
    from gjk_pairs import compiled_pairs

    from mobman_pin.geometry import RobotProximity
    from mobman_pin.geometry.gjk import HULL

    sc = scenario_from_dict(_NGON_SCENE)
    robot = build_robot(sc)
    prox = RobotProximity(robot, sc.obstacles)
    assert prox.shape_arrays().obs_kind.tolist() == [HULL]
    ref = run_scenario(sc, robot=robot, engine="pinocchio")
    assert ref.result.status == "converged", ref.result.message
    assert 0.0 < ref.result.clearance.min() < sc.rho0  # the route passes within the hexagon's reach: it pushes
    controller = build_controller(robot, sc)
    pushed = pairs = 0
    for k in np.linspace(0, len(ref.result.t) - 1, 40).astype(int):
        q, v = ref.result.q[k], ref.result.v[k]
        exact = {(p.obstacle, p.link): p.distance for p in prox.pairs(q)}
        for p in compiled_pairs(prox, q):
            assert abs(p.distance - exact[(p.obstacle, p.link)]) <= 1e-9, (k, p)
            pairs += 1
        controller.guide.reset()
        python, compiled = controller(q, v), loop.law_at(controller, q, v)
        scale = max(1.0, float(np.abs(python.tau_request).max()))
        assert np.abs(compiled.tau - python.tau).max() <= 2e-4 * scale, k
        assert np.abs(compiled.clearance - python.clearance).max() <= 1e-9, k
        pushed += bool(np.min(python.clearance) < sc.rho0)
    assert pairs >= 40 * robot.collision_model.ngeoms and pushed >= 10
    run = run_scenario(sc, robot=robot, engine="compiled")
    assert run.result.status == "converged", run.result.message
    assert abs(run.result.clearance.min() - ref.result.clearance.min()) < 1e-3


def test_a_registered_shape_is_drawn_and_scanned(ngon, tmp_path):
    """The top view fills the shape's outline; a scan of it keeps the faces toward the sensor, nothing behind."""
    pytest.importorskip("matplotlib")
    import matplotlib.patches as mp

    from mobman_pin import ScannedObstacle
    from mobman_pin.plots import _draw_obstacle_outline, pyplot

    hexagon = scenario_from_dict(_NGON_SCENE).obstacles[0]
    fig, ax = pyplot().subplots()
    _draw_obstacle_outline(ax, hexagon, seen=True, label=hexagon.name)
    (patch,) = [p for p in ax.patches if isinstance(p, mp.Polygon)]
    assert len(patch.get_xy()) == 7 and patch.get_label() == "hex"  # six corners, closed
    pyplot().close(fig)
    scan = ScannedObstacle(hexagon, sensor=[0.0, 0.5, 0.4], resolution=0.05)
    far, near = (np.array([1.5 + 0.3 * np.cos(a), 0.5 + 0.3 * np.sin(a)]) for a in np.radians([15.0, 195.0]))
    gap = np.linalg.norm(scan.points[:, :2] - far, axis=1).min()
    assert gap > 0.25 and np.linalg.norm(scan.points[:, :2] - near, axis=1).min() < 1e-12  # the far corner unseen
