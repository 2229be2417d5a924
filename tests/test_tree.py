"""The packed kinematic tree against Pinocchio: geometry placements and the point-force map (J_p S)^T f."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from mobman_pin.dynamics import robots
from mobman_pin.engine import tree


@pytest.fixture(scope="module", params=("paper", "stretch", "albert"))
def robot(request):
    """The paper robot, Stretch (a prismatic lift and arm) and Albert (a Panda arm)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Stretch's wheel effort
        return robots.load(request.param)


def _random_q(robot, rng):
    q = np.zeros(robot.nq)
    q[:2] = rng.uniform(-3, 3, 2)
    q[2] = rng.uniform(-np.pi, np.pi)
    q[3:] = rng.uniform(np.maximum(np.nan_to_num(robot.joint_lower, nan=-3), -3), np.minimum(np.nan_to_num(robot.joint_upper, nan=3), 3))
    return q


def _tree_placements(robot, T, q):
    nj, ng = len(T.parent), len(T.geom_joint)
    oR, ot, gR, gt = np.zeros((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((ng, 3, 3)), np.zeros((ng, 3))
    tree.placements(q, T, oR, ot, gR, gt)
    return oR, ot, gR, gt


def test_geometry_placements_are_pinocchios(robot, rng):
    T = tree.pack_tree(robot)
    gd = robot.collision_model.createData()
    for _ in range(50):
        q = _random_q(robot, rng)
        _, _, gR, gt = _tree_placements(robot, T, q)
        pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(q))
        pin.updateGeometryPlacements(robot.model, robot.data, robot.collision_model, gd)
        for g, M in enumerate(gd.oMg):
            assert np.abs(gR[g] - M.rotation).max() <= 1e-13 and np.abs(gt[g] - M.translation).max() <= 1e-13  # rounding along a 9-joint chain


def test_point_force_is_the_jacobian_transpose(robot, rng):
    """Gamma = E^T J_p^T f with J_p from getFrameJacobian-style J = Jv - [p]x Jw on the joint's WORLD Jacobian."""
    T = tree.pack_tree(robot)
    checked = 0
    for _ in range(30):
        q = _random_q(robot, rng)
        oR, ot, _, _ = _tree_placements(robot, T, q)
        qm = robot.model_configuration(q)
        pin.computeJointJacobians(robot.model, robot.data, qm)
        E = robot.velocity_map(q)
        for joint in range(1, robot.model.njoints):
            p, f = rng.normal(size=3), rng.normal(size=3)
            Jw = pin.getJointJacobian(robot.model, robot.data, joint, pin.ReferenceFrame.WORLD)
            Jp = Jw[:3] - pin.skew(p) @ Jw[3:]
            ref = E.T @ (Jp.T @ f)
            gamma = np.zeros(robot.nv)
            tree.add_point_force(gamma, joint, tuple(p), tuple(f), q[2], T, oR, ot)
            assert np.abs(gamma - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), joint
            checked += 1
    assert checked == 30 * (robot.model.njoints - 1)
