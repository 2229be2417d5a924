"""The law on a redundant robot (TIAGo, 12 velocities, 5 task rows): the posture lives in the null space,
a square J is today's law, the limits change nothing when none binds, the escapes act where they should.
"""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin.control.controller import ControllerSettings, Posture, PotentialFieldController
from mobman_pin.control.escape import Circulation, Detour
from mobman_pin.control.limits import Limits
from mobman_pin.control.potentials import Attractive
from mobman_pin.control.tasks import PAPER_TASKS, ResolvedTasks
from mobman_pin.dynamics import robots


@pytest.fixture(scope="module")
def tiago():
    pytest.importorskip("example_robot_data")
    return robots.load("tiago")


def _goal(robot, dx=2.0):
    q_goal = robots.home(robot)
    q_goal[0] = dx
    return q_goal, ResolvedTasks(robot, PAPER_TASKS, 1.0, 2.0).targets(q_goal)


def _law(robot, posture=Posture(), limits=None, kp=1.0, kv=2.0):
    q_goal, X_d = _goal(robot)
    return PotentialFieldController(robot, Attractive(X_d, kp, kv), [], ControllerSettings(posture=posture, limits=limits), q_goal=q_goal)


def _state(robot, rng):
    q = robots.home(robot)
    q[:3] = rng.uniform(-0.5, 0.5, 3)
    q[3:] += rng.uniform(-0.05, 0.05, robot.nv - 2)
    q[3:] = np.clip(q[3:], robot.joint_lower + 0.05, robot.joint_upper - 0.05)
    return q, 0.1 * rng.normal(size=robot.nv)


def test_posture_moves_only_the_null_space(tiago, rng):
    """Changing the posture gains changes v' but not the task acceleration J v' + J' v (to 1e-9)."""
    soft, stiff = _law(tiago, Posture(kp=0.0, kv=0.0, wheel_damping=0.0)), _law(tiago, Posture(kp=5.0, kv=3.0))
    moved = 0
    for _ in range(10):
        q, v = _state(tiago, rng)
        a, b = soft(q, v), stiff(q, v)
        va, vb = tiago.forward_dynamics(q, v, a.tau), tiago.forward_dynamics(q, v, b.tau)
        J = soft.tasks.kinematics(q, v).J
        np.testing.assert_allclose(J @ va, J @ vb, atol=1e-9 * max(1.0, np.abs(J @ va).max()))
        moved += np.abs(va - vb).max() > 1e-3  # the posture does act, in the null space
    assert moved == 10


def test_posture_task_brings_the_joints_home(tiago):
    """With the tasks at their goal, the null-space posture pulls a displaced joint back (and no further)."""
    c = _law(tiago, Posture(kp=2.0, kv=3.0))
    q, v = c._q_ref.copy(), np.zeros(tiago.nv)
    q = np.concatenate([[2.0, 0.0, 0.0], q])
    q[3 + 1] += 0.2  # arm_1 off its reference
    vd = tiago.forward_dynamics(q, v, c(q, v).tau)
    assert vd[2 + 1] < -0.05  # back toward the reference


def test_square_J_is_the_paper_law(robot, rng):
    """On the paper robot (J square) the posture is not used: any posture gives the same torque, bit for bit."""
    X_d = robot.output(robots.home(robot))
    base = PotentialFieldController(robot, Attractive(X_d, 2.0, 2.0))
    other = PotentialFieldController(robot, Attractive(X_d, 2.0, 2.0), [], ControllerSettings(posture=Posture(kp=9.0, kv=9.0)),
                                     q_goal=robots.home(robot) + 0.3)
    assert not base.redundant
    for _ in range(5):
        q, v = rng.normal(size=6), rng.normal(size=5)
        assert np.array_equal(base(q, v).tau, other(q, v).tau)


def test_limits_change_nothing_when_none_binds(tiago, rng):
    """Near the goal (attraction below the speed cap), slow, inside the ranges and efforts: tau equals the unlimited law's."""
    free, limited = _law(tiago), _law(tiago, limits=Limits())
    q_goal, _ = _goal(tiago)
    equal = 0
    for _ in range(10):
        q = q_goal.copy()
        q[:3] += rng.uniform(-0.05, 0.05, 3)
        v = 0.01 * rng.normal(size=tiago.nv)
        a, b = free(q, v), limited(q, v)
        assert np.all(np.abs(b.tau) <= tiago.effort_limit)
        np.testing.assert_allclose(b.tau, a.tau, rtol=1e-12, atol=1e-12)
        equal += 1
    assert equal == 10


def test_limited_law_obeys_the_effort_limits_far_from_the_goal(tiago, rng):
    limited = _law(tiago, limits=Limits(), kp=20.0, kv=20.0)
    bound = 0
    for _ in range(10):
        q, v = _state(tiago, rng)
        out = limited(q, 20 * v)  # fast: the speed servo brakes hard
        assert np.all(np.abs(out.tau) <= tiago.effort_limit * (1 + 1e-12))
        bound += np.any(np.abs(out.tau_request) > tiago.effort_limit)
    assert bound >= 5  # the law asked for more than the wheels have, and got the limit


def test_detour_starts_on_a_stall_beside_the_obstacle():
    d = Detour(1, dt=0.01, step=1.0, stall_time=0.5)
    pairs = [(0, np.array([-1.0, 0.0]), 0.3)]  # an obstacle straight ahead (+x) of the base
    base, goal = np.zeros(2), np.array([5.0, 0.0])
    shifts = [d.update(5.0, base, goal, pairs) for _ in range(50)]
    assert not d.active and all(np.all(s == 0) for s in shifts)  # the first call sets the best error; 0.49 s after it: not yet
    shift = d.update(5.0, base, goal, pairs)
    assert d.active and d.count == 1
    target = goal + shift
    assert abs(target[1]) == pytest.approx(1.0) and target[0] == pytest.approx(-0.25)  # sideways, a little back
    assert np.all(d.update(5.0, target, goal, pairs) == 0)  # reached: the real goal again


def test_detour_waits_while_the_robot_makes_progress():
    d = Detour(1, dt=0.01, stall_time=0.5)
    pairs = [(0, np.array([-1.0, 0.0]), 0.3)]
    for k in range(200):
        d.update(5.0 - 0.001 * k, np.zeros(2), np.array([5.0, 0.0]), pairs)  # 0.1 m/s toward the goal
    assert d.count == 0


def test_circulation_turns_toward_the_goal_side():
    c = Circulation(2)
    # base at the origin, obstacle at +x (normal -x), goal up and to the right: go around by +y
    t = c.tangent(0, np.array([-1.0, 0.0]), np.array([4.0, 1.0]))
    assert t[1] > 0 and abs(t[0]) < 1e-12
    # goal straight behind: the horizontal tangent, in the sense chosen the first time, kept
    t1 = c.tangent(1, np.array([-1.0, 0.0]), np.array([4.0, 0.1]))
    t2 = c.tangent(1, np.array([-1.0, 0.0]), np.array([4.0, -0.1]))
    assert np.allclose(t1, t2) and abs(abs(t1[1]) - 1.0) < 1e-12
