"""Task outputs: J and J' v against finite differences along q' = S v, the paper's X reproduced, bad frames named."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from mobman_pin import ScenarioError
from mobman_pin.control.tasks import (
    PAPER_TASKS,
    BasePoint,
    FrameOrientation,
    FramePosition,
    ResolvedTasks,
)
from mobman_pin.dynamics import robots

H = 1e-6  # central differences: truncation ~ h^2 |X'''| ~ 1e-12, rounding ~ 1e-16 / h = 1e-10


def _state(robot, rng):
    q = robots.home(robot)
    q[:3] = rng.uniform(-1, 1, 3)
    lo, hi = np.maximum(robot.joint_lower, -2.0), np.minimum(robot.joint_upper, 2.0)
    q[3:] = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
    return q, rng.normal(size=robot.nv)


def _fd(robot, tasks, q, v):
    """(X', d/dt (J v) at fixed v) by central differences along q' = S v; orientation rows as world angular rates."""
    qdot = robot.S(q) @ v
    plus, minus = tasks.kinematics(q + H * qdot, v), tasks.kinematics(q - H * qdot, v)
    rate = (plus.X - minus.X) / (2 * H)
    k = 0
    for t, sl in zip(tasks.tasks, tasks.slices, strict=True):
        if isinstance(t, FrameOrientation):
            rate[sl] = pin.log3(plus.rotations[k] @ minus.rotations[k].T) / (2 * H)
            k += 1
    return rate, (plus.J @ v - minus.J @ v) / (2 * H)


@pytest.fixture(scope="module")
def tiago():
    pytest.importorskip("example_robot_data")
    return robots.load("tiago")


@pytest.mark.parametrize("which", ["paper", "tiago"])
def test_task_jacobians_against_finite_differences(which, robot, tiago, rng):
    r = robot if which == "paper" else tiago
    task_list = (FramePosition(), FrameOrientation(), BasePoint())
    tasks = ResolvedTasks(r, task_list, kp=1.0, kv=1.0)
    checked = 0
    for _ in range(10):
        q, v = _state(r, rng)
        k = tasks.kinematics(q, v)
        rate, drift = _fd(r, tasks, q, v)
        np.testing.assert_allclose(k.J @ v, rate, atol=1e-7 * max(1.0, np.abs(rate).max()))
        np.testing.assert_allclose(k.Jdot_v, drift, atol=1e-6 * max(1.0, np.abs(drift).max()))
        checked += 1
    assert checked == 10


def test_paper_tasks_are_the_papers_output(robot, rng):
    """The default task list gives exactly the model's X, J and J' v (eq. 4), an independent code path."""
    tasks = ResolvedTasks(robot, PAPER_TASKS, kp=2.0, kv=2.0)
    for _ in range(5):
        q, v = _state(robot, rng)
        X, J, Jdot = robot.output_kinematics_unchecked(q, v)
        k = tasks.kinematics(q, v)
        np.testing.assert_allclose(k.X, X, atol=1e-14)
        np.testing.assert_allclose(k.J, J, atol=1e-13)
        np.testing.assert_allclose(k.Jdot_v, Jdot @ v, atol=1e-12)
    assert tasks.is_paper and tasks.names() == ["A.x", "A.y", "A.z", "L.x", "L.y"]


def test_orientation_error_is_the_rotation_between(robot):
    tasks = ResolvedTasks(robot, (FrameOrientation(),), kp=1.0, kv=1.0)
    R_d = pin.exp3(np.array([0.1, -0.2, 0.3]))
    delta = np.array([0.0, 0.0, 0.05])  # a 0.05 rad turn about world z from the goal
    X = pin.log3(pin.exp3(delta) @ R_d)
    np.testing.assert_allclose(tasks.error(X, pin.log3(R_d)), delta, atol=1e-12)


def test_per_task_gains_and_bad_frames(robot):
    tasks = ResolvedTasks(robot, (FramePosition(kp=3.0), BasePoint(kv=0.5)), kp=2.0, kv=2.0)
    assert tasks.kp.tolist() == [3.0, 3.0, 3.0, 2.0, 2.0] and tasks.kv.tolist() == [2.0, 2.0, 2.0, 0.5, 0.5]
    with pytest.raises(ScenarioError) as err:
        ResolvedTasks(robot, (FramePosition(frame="gripper"),), kp=1.0, kv=1.0)
    assert str(err.value).startswith("task 'position': the robot has no frame 'gripper'; it has ")
    with pytest.raises(ScenarioError, match=r"^task 'base': kp must be a finite number > 0, got -1.0$"):
        ResolvedTasks(robot, (BasePoint(kp=-1.0),), kp=1.0, kv=1.0)
    with pytest.raises(ScenarioError, match=r"^the task list is empty"):
        ResolvedTasks(robot, (), kp=1.0, kv=1.0)
