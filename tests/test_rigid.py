"""The tree kernels (:mod:`mobman_pin.engine.rigid`) against Pinocchio and finite differences: every named robot, and tiago_dual.

Pinocchio's reference: crba, rnea and computeGeneralizedGravity through the velocity map E
(:meth:`MobileManipulator.reduced_dynamics_unchecked`), and its WORLD frame Jacobians
(:meth:`MobileManipulator.output_kinematics_unchecked`). The kernels share no code with either: a
world-frame composite-rigid-body and Newton-Euler pass in the reduced velocities. Both are exact
up to rounding, so the tolerance is 1e-12 relative (the largest difference seen is 6e-14).
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from mobman_pin import MobileManipulator
from mobman_pin.dynamics import robots
from mobman_pin.engine import rigid, tree

NAMES = ("paper", "tiago", "stretch", "albert", "tiago_dual", "paper_unequal")
N_STATES = 25


@pytest.fixture(scope="module", params=NAMES)
def packed(request, tmp_path_factory):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # TIAGo's inertia warning, Stretch's wheel effort
        if request.param == "paper_unequal":  # wheels of 0.103 and 0.1 m: S's wheel columns each with its own radius
            import unequal_wheels

            robot = unequal_wheels.robot(tmp_path_factory.mktemp("unequal"))
        elif request.param == "tiago_dual":  # a URDF that is no named robot: two arms, a hand actuated, nv = 55
            path = robots.spec("tiago").urdf().parent / "tiago_dual.urdf"
            robot = MobileManipulator.from_urdf(path, wheel_joints=("wheel_right_joint", "wheel_left_joint"), ee_frame="arm_right_tool_link")
        else:
            robot = robots.load(request.param)
    T = tree.pack_tree(robot)
    return robot, T, rigid.new_work(T)


def _states(robot, seed: int):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.joint_lower), robot.joint_lower, -np.pi)
    hi = np.where(np.isfinite(robot.joint_upper), robot.joint_upper, np.pi)
    for _ in range(N_STATES):
        q = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(lo, hi)])
        yield q, rng.normal(0.0, 1.0, robot.nv)


def _relative(a, ref) -> float:
    return float(np.abs(np.asarray(a) - ref).max() / max(1.0, np.abs(ref).max()))


def _dynamics(robot, T, W, q, v):
    nv = robot.nv
    Mbar, Vbar, Gbar = np.zeros((nv, nv)), np.zeros(nv), np.zeros(nv)
    rigid.forward_into(q, v, T, W)
    rigid.reduced_dynamics_into(T, W, v, Mbar, Vbar, Gbar)
    return Mbar, Vbar, Gbar


def _point(robot, T, W, frame: int):
    """(p, J, Jdot v) of frame's origin from the kernels (forward_into called already)."""
    R, p = np.zeros((3, 3)), np.zeros(3)
    joint = rigid.frame_placement(T, W, frame, R, p)
    J, Jdv = np.zeros((3, robot.nv)), np.zeros(3)
    rigid.point_terms_into(T, W, joint, tuple(p), J, Jdv)
    return p, J, Jdv, R, joint


def test_reduced_dynamics_are_pinocchios(packed):
    robot, T, W = packed
    worst = np.zeros(3)
    for q, v in _states(robot, 1):
        Mbar, Vbar, Gbar = _dynamics(robot, T, W, q, v)
        ref = robot.reduced_dynamics_unchecked(q, v)
        worst = np.maximum(worst, [_relative(Mbar, ref.Mbar), _relative(Vbar, ref.Vbar), _relative(Gbar, ref.Gbar)])
    assert worst.max() <= 1e-12, worst


def test_energy_is_pinocchios(packed):
    robot, T, W = packed
    for q, v in _states(robot, 2):
        Mbar, _, _ = _dynamics(robot, T, W, q, v)
        ref = robot.energy_unchecked(q, v)
        assert abs(rigid.energy_from(T, W, Mbar, v) - ref) <= 1e-12 * max(1.0, abs(ref))


def test_frame_points_and_their_drift_are_pinocchios(packed):
    """The end effector and the base's look-ahead point: placement, J and Jdot v, against Pinocchio's WORLD Jacobians."""
    robot, T, W = packed
    for q, v in _states(robot, 3):
        rigid.forward_into(q, v, T, W)
        X, J, Jdot = robot.output_kinematics_unchecked(q, v)
        p, Jp, Jdv, R, _ = _point(robot, T, W, robot.ee_frame_id)
        assert _relative(p, X[:3]) <= 1e-12 and _relative(Jp, J[:3]) <= 1e-12 and _relative(Jdv, Jdot[:3] @ v) <= 1e-12
        pin.framesForwardKinematics(robot.model, robot.data, robot.model_configuration(q))
        assert np.abs(R - robot.data.oMf[robot.ee_frame_id].rotation).max() <= 1e-12
        b, Jb, Jbdv, _, _ = _point(robot, T, W, robot.look_ahead_frame_id)
        assert _relative(b[:2], X[3:5]) <= 1e-12 and _relative(Jb[:2], J[3:5]) <= 1e-12
        assert _relative(Jbdv[:2], Jdot[3:5] @ v) <= 1e-12


def test_angular_terms_are_pinocchios(packed):
    robot, T, W = packed
    model, data = robot.model, robot.data
    world = pin.ReferenceFrame.WORLD
    for q, v in _states(robot, 4):
        rigid.forward_into(q, v, T, W)
        E = robot.velocity_map(q)
        pin.computeJointJacobiansTimeVariation(model, data, robot.model_configuration(q), E @ v)
        for joint in range(1, model.njoints):
            J, Jdv = np.zeros((3, robot.nv)), np.zeros(3)
            rigid.angular_terms_into(T, W, joint, J, Jdv)
            Jw = pin.getJointJacobian(model, data, joint, world)[3:]
            dJw = pin.getJointJacobianTimeVariation(model, data, joint, world)[3:]
            assert _relative(J, Jw @ E) <= 1e-12, model.names[joint]
            # Edot v has x, y entries only, where an angular Jacobian is zero
            assert _relative(Jdv, dJw @ (E @ v)) <= 1e-12, model.names[joint]


def test_point_drift_is_the_rate_of_the_jacobian(packed):
    """Jdot v = (d/dt J) v, by central differences of J along the motion qdot = S(q) v: independent of Pinocchio."""
    robot, T, W = packed
    h = 1e-6
    for q, v in _states(robot, 5):
        rigid.forward_into(q, v, T, W)
        _, _, Jdv, _, joint = _point(robot, T, W, robot.ee_frame_id)
        p_local = T.frame_t[robot.ee_frame_id]  # the same body point at every q
        qd = np.concatenate([robot.S(q)[:3] @ v, v[2:]])
        Js = []
        for sign in (1.0, -1.0):
            rigid.forward_into(q + sign * h * qd, v, T, W)
            p = W.ot[joint] + W.oR[joint] @ p_local
            J, scratch = np.zeros((3, robot.nv)), np.zeros(3)
            rigid.point_terms_into(T, W, joint, tuple(p), J, scratch)
            Js.append(J)
        fd = (Js[0] - Js[1]) / (2 * h) @ v
        assert np.abs(Jdv - fd).max() <= 1e-6 * max(1.0, np.abs(fd).max()), (Jdv, fd)


def test_the_gravity_is_the_gradient_of_the_potential(packed):
    """Gbar = dU/dq S: the potential's change along qdot = S(q) v, by central differences, equals Gbar . v."""
    robot, T, W = packed
    h = 1e-6
    zero = np.zeros(robot.nv)
    for q, v in _states(robot, 6):
        _, _, Gbar = _dynamics(robot, T, W, q, v)
        qd = np.concatenate([robot.S(q)[:3] @ v, v[2:]])
        U = []
        for sign in (1.0, -1.0):
            M, _, _ = _dynamics(robot, T, W, q + sign * h * qd, zero)
            U.append(rigid.energy_from(T, W, M, zero))
        fd = (U[0] - U[1]) / (2 * h)
        assert abs(Gbar @ v - fd) <= 1e-6 * max(1.0, abs(fd))
