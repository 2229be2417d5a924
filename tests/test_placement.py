"""An end-effector target: the placement's goal configuration, its refusals in numbers, and the goal's influence cap.

References: the frame's position by the model's own forward kinematics (``robot.end_effector``), the clearances
by a fresh coal query, the paper arm's highest reach by its link lengths (l1 + l2 + l3 above the axle plane).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from mobman_pin import ScenarioError, UnreachableError
from mobman_pin.control.controller import ControllerSettings, PotentialFieldController
from mobman_pin.control.potentials import Attractive, Firas
from mobman_pin.engine import loop
from mobman_pin.geometry import Box, RobotProximity
from mobman_pin.planner.placement import EEGoal, place
from mobman_pin.scenario import build_robot, paper_scenario, scenario_from_dict
from mobman_pin.sweep.tables import table_scene


@pytest.fixture(scope="module")
def paper():
    sc = paper_scenario()
    return sc, build_robot(sc)


def test_the_placement_puts_the_frame_on_the_target_free_of_the_scene(paper):
    _, robot = paper
    scene = table_scene(1).scenario
    goal = scene.ee_goal
    first = place(robot, goal, scene.q_start, scene.obstacles)
    q = first.q
    assert np.linalg.norm(robot.end_effector(q) - goal.position) <= 1e-4  # the model's own kinematics
    prox = RobotProximity(robot, scene.obstacles)
    assert np.min(prox.clearances(prox.pairs(q))) >= 0.05 - 1e-9  # the clearance asked for, by a fresh coal query
    assert np.all(robot.joint_lower <= q[3:]) and np.all(q[3:] <= robot.joint_upper)
    assert first.route_length > 0.0 and first.free >= 1
    np.testing.assert_array_equal(place(robot, goal, scene.q_start, scene.obstacles).q, q)  # seeded: the same scene, the same placement


def test_held_coordinates_are_kept(paper):
    sc, robot = paper
    known = np.array([1.6, 0.3, 0.7, 0.4, 0.9, 1.0])  # the target is where this configuration puts A: a solution exists
    goal = EEGoal(robot.end_effector(known), held={"x": 1.6, "y": 0.3, "theta3": 1.0})
    q = place(robot, goal, sc.q_start).q
    assert (q[0], q[1], q[5]) == (1.6, 0.3, 1.0)
    assert np.linalg.norm(robot.end_effector(q) - goal.position) <= 1e-4


@pytest.mark.parametrize("target, message", [
    ([2.0, 2.0, 5.0], "unreachable: 'A' reaches at most 1.40 m above the floor; the target is at 5.10 m"),
    ([2.0, 2.0, -0.5], "unreachable: the target is 0.40 m below the floor (z = -0.5 m; the floor is at z = -0.1 m)"),
    ([2.55, 2.15, 0.4], "unreachable: the target [2.55, 2.15, 0.4] is inside obstacle 'pillar'"),
])  # fmt: skip
def test_an_unreachable_target_is_refused_with_the_numbers(paper, target, message):
    """1.40 m: l1 + l2 + l3 = 1.3 m above the axle plane, the floor R = 0.1 m below it (the paper's lengths)."""
    sc, robot = paper
    with pytest.raises(UnreachableError) as err:
        place(robot, EEGoal(np.array(target)), sc.q_start, sc.obstacles)
    assert str(err.value) == message
    assert err.value.evidence.z_range[1] == pytest.approx(1.3, abs=1e-3)


def test_a_walled_in_target_is_refused_naming_why(paper):
    sc, robot = paper
    walls = tuple(Box(center=np.array(c), size=s, name=f"wall {i}") for i, (c, s) in enumerate((
        ([3.0, 1.6, 0.4], (2.4, 0.2, 1.0)), ([3.0, -1.6, 0.4], (2.4, 0.2, 1.0)), ([1.9, 0.0, 0.4], (0.2, 3.4, 1.0)),
        ([4.1, 0.0, 0.4], (0.2, 3.4, 1.0)))))  # fmt: skip
    with pytest.raises(UnreachableError, match=r"^unreachable: \d+ free configurations put 'A' on the target, but no route leads the base"):
        place(robot, EEGoal(np.array([3.0, 0.0, 0.5])), sc.q_start, walls)


_START = {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]}


@pytest.mark.parametrize("ee, message", [
    ({}, "field 'goal.ee.position': missing; expected [x, y, z] [m] in the world frame, got None"),
    ({"position": [1, 2, 0.5], "rpy_deg": [0, 0, 0], "quat_wxyz": [1, 0, 0, 0]}, "field 'goal.ee': expected one of rpy_deg or quat_wxyz, not both"),
    ({"position": [1, 2, 0.5], "quat_wxyz": [2, 0, 0, 0]}, "field 'goal.ee.quat_wxyz': expected a unit quaternion [w, x, y, z] (its norm is 2)"),
    ({"position": [1, 2, 0.5], "frame": "hand"}, "field 'goal.ee.frame': the robot has no such frame, got 'hand'"),
    ({"position": [1, 2, 0.5], "tolerance": {"position": 0}}, "field 'goal.ee.tolerance.position': expected a number > 0, got 0"),
])  # fmt: skip
def test_the_ee_goal_table_is_checked_by_name(ee, message):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict({"start": _START, "goal": {"ee": ee}})
    assert str(err.value).startswith(f"scenario: {message}")


def test_the_ee_goal_table_is_read():
    sc = scenario_from_dict({"start": _START, "goal": {"ee": {"position": [2, 1, 0.5], "rpy_deg": [0, 90, 0]}, "y": 0.4,
                                                       "joints_deg": {"theta1": 10}}})  # fmt: skip
    goal = sc.ee_goal
    assert sc.q_goal is None and goal.held == {"y": 0.4, "theta1": pytest.approx(np.radians(10))}
    np.testing.assert_allclose(goal.rotation @ np.array([1.0, 0.0, 0.0]), [0.0, 0.0, -1.0], atol=1e-12)  # pitch 90 deg: x down
    with pytest.raises(ScenarioError, match=r"given in both joints and joints_deg; give it once"):
        scenario_from_dict({"start": _START, "goal": {"ee": {"position": [2, 1, 0.5]}, "joints": {"theta1": 0.1}, "joints_deg": {"theta1": 5}}})


def _near_box(robot, gap):
    """A goal configuration and a box ``gap`` [m] from the platform's front (found by coal, then the box placed)."""
    q_goal = np.array([2.0, 0.0, 0.0, 0.0, np.radians(60), np.radians(120)])
    probe = Box(center=np.array([3.0, 0.0, 0.0]), size=(0.4, 1.0, 0.4), name="box")
    prox = RobotProximity(robot, (probe,))
    d = np.min(prox.clearances(prox.pairs(q_goal)))
    return q_goal, Box(center=np.array([3.0 - d + gap, 0.0, 0.0]), size=(0.4, 1.0, 0.4), name="box")


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_no_pair_pushes_at_the_goal_under_the_goal_influence(paper, engine):
    """A goal 3 cm from a box: plain FIRAS pushes there; capped at the goal's own distances nothing does."""
    _, robot = paper
    q_goal, box = _near_box(robot, 0.03)
    X_d = np.concatenate([robot.end_effector(q_goal), robot.base_point(q_goal)])
    v = np.zeros(robot.nv)

    def tau(obstacles, capped):
        settings = ControllerSettings(firas=Firas(1.0, 0.4), goal_influence=capped)
        c = PotentialFieldController(robot, Attractive(X_d, 2.0, 2.0), obstacles, settings, q_goal=q_goal)
        out = c(q_goal, v) if engine == "python" else loop.law_at(c, q_goal, v)
        assert not obstacles or np.min(out.clearance) == pytest.approx(0.03, abs=1e-6)
        return out.tau

    free = tau((), False)  # gravity held, no push: the torque at the goal without the box
    assert np.abs(tau((box,), False) - free).max() > 1.0  # plain FIRAS pushes at the goal
    np.testing.assert_allclose(tau((box,), True), free, rtol=0, atol=1e-12)  # capped: the box adds nothing there


def test_the_capped_law_is_the_same_on_both_engines_per_query(paper, rng):
    _, robot = paper
    q_goal, box = _near_box(robot, 0.06)
    X_d = np.concatenate([robot.end_effector(q_goal), robot.base_point(q_goal)])
    c = PotentialFieldController(robot, Attractive(X_d, 2.0, 2.0), (box,), ControllerSettings(firas=Firas(1.0, 0.4), goal_influence=True),
                                 q_goal=q_goal)  # fmt: skip
    assert 0.0 < c.influence.min() < 0.4  # some pairs capped, by their goal distances
    pushed = 0
    for _ in range(12):
        q = q_goal + np.concatenate([rng.normal(0.0, 0.03, 3), rng.normal(0.0, 0.1, 3)])
        v = rng.normal(0.0, 0.2, robot.nv)
        python, compiled = c(q, v), loop.law_at(c, q, v)
        scale = max(1.0, float(np.abs(python.tau_request).max()))
        assert np.abs(compiled.tau_request - python.tau_request).max() <= 1e-6 * scale
        pushed += bool(np.any(python.clearance < c.influence.max(axis=1)))
    assert pushed >= 3


def test_the_cli_takes_an_ee_goal_and_reports_the_placement(tmp_path):
    run = subprocess.run([sys.executable, "-m", "mobman_pin.run", "--ee-goal", "3.0", "1.0", "0.5", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "converged" and summary["final_ee_error"]["position_m"] <= 0.01
    assert set(summary["placement"]) == {"x", "y", "phi_deg", "joints", "route_length_m", "clearance_m"}
    bad = subprocess.run([sys.executable, "-m", "mobman_pin.run", "--ee-goal", "2", "2", "5", "--out", str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1] == "error: unreachable: 'A' reaches at most 1.40 m above the floor; the target is at 5.10 m"


def test_a_target_too_near_a_surface_is_refused_counting_why(paper):
    """A point 2 cm over a box's top: the last link ends there, so every solution keeps less than the 5 cm asked."""
    sc, robot = paper
    box = Box(center=np.array([2.0, 0.0, 0.15]), size=(1.0, 1.0, 0.5), name="box")
    with pytest.raises(UnreachableError) as err:
        place(robot, EEGoal(np.array([1.7, 0.0, 0.42])), sc.q_start, (box,))
    message = str(err.value)
    assert re.fullmatch(r"unreachable: (\d+) of 512 configurations put 'A' on the target, none usable: (\d+) nearer the scene than "
                        r"0.05 m \(the best keeps -?0\.0[0-4]\d m\)", message), message  # fmt: skip
    solved, near = (int(x) for x in re.findall(r"\d+(?= of 512|(?= nearer))", message))
    assert solved == near == err.value.evidence.solved > 0  # every solution counted, and under the one reason
