"""A robot's kinematic tree as arrays: link placements and point Jacobians in plain numba-compatible functions.

The compiled run needs, every step, where each collision geometry is and how
a force on one of its points enters the reduced dynamics. Pinocchio knows
both, but each call from a compiled loop is out of reach. :func:`pack_tree`
reads the tree once from the Pinocchio model (a planar root joint x, y, phi,
revolute and prismatic joints along any axis, the wheels' joints at angle 0,
since the public configuration has no wheel angles and a wheel is round, and
every body's inertia, for :mod:`.rigid`); then:

* :func:`placements`: every joint's and every geometry's world placement
  (R (3, 3), t (3,)) at the public q (:func:`joint_placements` and
  :func:`geometry_placements`, its two halves);
* :func:`add_point_force`: Gamma += (J_p S)^T f for a force f [N] at the world
  point p of a body, J_p = d p / d q_model and S the velocity map E of
  :meth:`mobman_pin.MobileManipulator.velocity_map`: per ancestor revolute
  joint a . ((p - o) x f), per prismatic joint a . f, and on the base x, y,
  phi mapped by S's base rows (eq. 3).

``tests/test_tree.py`` holds both to Pinocchio (``updateGeometryPlacements``
and ``getJointJacobian``) at random configurations.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..exceptions import InputError
from ..jit import leaf

ROOT, REVOLUTE, WHEEL, PRISMATIC = 1, 2, 3, 4


class Tree(NamedTuple):
    """The arrays of :func:`pack_tree` (joints indexed as in the Pinocchio model; joint 0, the universe, unused)."""

    parent: np.ndarray  #: (nj,) int
    kind: np.ndarray  #: (nj,) int: ROOT, REVOLUTE (angle q[q_index]), PRISMATIC (q[q_index] [m]), WHEEL (angle 0, rate v[v_index])
    R: np.ndarray  #: (nj, 3, 3) the joint's placement in its parent
    t: np.ndarray  #: (nj, 3) [m]
    axis: np.ndarray  #: (nj, 3) the rotation (REVOLUTE, WHEEL) or translation (PRISMATIC) axis, unit, in the joint's frame
    q_index: np.ndarray  #: (nj,) int: the public q entry of a REVOLUTE or PRISMATIC joint (-1 otherwise)
    v_index: np.ndarray  #: (nj,) int: the public v entry of a REVOLUTE, PRISMATIC or WHEEL joint (-1 otherwise)
    geom_joint: np.ndarray  #: (ng,) int: the joint each collision geometry moves with
    geom_R: np.ndarray  #: (ng, 3, 3) the geometry's placement in its joint's frame
    geom_t: np.ndarray  #: (ng, 3) [m]
    drive: np.ndarray  #: (4,) [R, D, f_r, f_l] of the differential drive (:attr:`DifferentialDrive.factors`)
    mass: np.ndarray  #: (nj,) each joint's body (its links and every link fixed or locked to them) [kg]
    com: np.ndarray  #: (nj, 3) the body's centre of mass in the joint's frame [m]
    inertia: np.ndarray  #: (nj, 3, 3) the body's inertia about its centre of mass, joint frame [kg m^2]
    gravity: np.ndarray  #: (3,) the gravity acceleration, world frame [m/s^2] (0, 0, -g)
    frame_joint: np.ndarray  #: (nf,) int: the joint each of the model's frames moves with (Pinocchio's frame order)
    frame_R: np.ndarray  #: (nf, 3, 3) the frame's placement in its joint's frame
    frame_t: np.ndarray  #: (nf, 3) [m]


def pack_tree(robot, geometry: pin.GeometryModel | None = None) -> Tree:
    """The tree of ``robot`` (a :class:`mobman_pin.MobileManipulator`) as arrays.

    ``geometry``: the collision geometries whose placements the tree carries (``geom_*``), by default the robot's;
    the compiled loop passes its proximity's (``RobotProximity.geom_model``: a mesh's convex pieces are geometries of
    their own).

    Raises:
        InputError: a joint that is neither the planar root, a revolute or prismatic joint nor a wheel.
    """
    model = robot.model
    nj = model.njoints
    parent = np.array(model.parents, dtype=np.int64)
    kind = np.zeros(nj, dtype=np.int64)
    R, t, axis = np.zeros((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((nj, 3))
    q_index, v_index = np.full(nj, -1, dtype=np.int64), np.full(nj, -1, dtype=np.int64)
    data = model.createData()
    qm = robot.model_configuration(np.zeros(robot.nq))
    pin.computeJointJacobians(model, data, qm)
    E = robot.velocity_map(np.zeros(robot.nq))
    for j in range(1, nj):
        joint = model.joints[j]
        R[j], t[j] = model.jointPlacements[j].rotation, model.jointPlacements[j].translation
        if j == 1:
            if joint.nv != 3:
                raise InputError(f"joint {model.names[j]!r}: the root must be the planar (x, y, phi) joint, got nv={joint.nv}")
            if not model.jointPlacements[j].isIdentity():
                raise InputError(f"joint {model.names[j]!r}: the planar root must sit at the world origin")
            kind[j] = ROOT
            continue
        if joint.nv != 1:
            raise InputError(f"joint {model.names[j]!r} has {joint.nv} velocities: the compiled tree holds 1-DoF joints only")
        J = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)[:, joint.idx_v]
        turns, slides = np.abs(J[3:]).max() > 0.5, np.abs(J[:3]).max() > 0.5
        if turns == slides:
            raise InputError(f"joint {model.names[j]!r} ({joint.shortname()}) neither only turns nor only slides: "
                             "the compiled tree holds revolute and prismatic joints")  # fmt: skip
        axis[j] = J[3:] if turns else J[:3]
        public_v = np.flatnonzero(E[joint.idx_v] == 1.0)
        v_index[j] = int(public_v[0]) if len(public_v) else -1
        if v_index[j] in (0, 1):
            kind[j] = WHEEL
        else:
            kind[j] = REVOLUTE if turns else PRISMATIC
            q_index[j] = v_index[j] + 1  # public q = (x, y, phi, joints), v = (wheels, joints)
    geoms = (robot.collision_model if geometry is None else geometry).geometryObjects
    geom_joint = np.array([int(g.parentJoint) for g in geoms], dtype=np.int64)
    geom_R = np.array([g.placement.rotation for g in geoms]).reshape(-1, 3, 3)
    geom_t = np.array([g.placement.translation for g in geoms]).reshape(-1, 3)
    d = robot.drive
    drive = np.array([d.R, d.D, *d.factors])  # each wheel's sign times its radius / R
    inertias = list(model.inertias)
    mass = np.array([float(i.mass) for i in inertias])
    com = np.array([np.array(i.lever) for i in inertias]).reshape(nj, 3)
    inertia = np.array([np.array(i.inertia) for i in inertias]).reshape(nj, 3, 3)
    gravity = np.array(model.gravity.linear, dtype=float)
    frames = list(model.frames)
    frame_joint = np.array([int(f.parentJoint) for f in frames], dtype=np.int64)
    frame_R = np.array([f.placement.rotation for f in frames]).reshape(-1, 3, 3)
    frame_t = np.array([f.placement.translation for f in frames]).reshape(-1, 3)
    return Tree(parent, kind, R, t, axis, q_index, v_index, geom_joint, geom_R, geom_t, drive, mass, com, inertia, gravity,
                frame_joint, frame_R, frame_t)  # fmt: skip


def _rotation(axis: np.ndarray, angle: float, out: np.ndarray) -> None:
    """Rodrigues: the rotation by ``angle`` [rad] about the unit ``axis``, into ``out`` (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    x, y, z = axis[0], axis[1], axis[2]
    C = 1.0 - c
    out[0, 0], out[0, 1], out[0, 2] = c + x * x * C, x * y * C - z * s, x * z * C + y * s
    out[1, 0], out[1, 1], out[1, 2] = y * x * C + z * s, c + y * y * C, y * z * C - x * s
    out[2, 0], out[2, 1], out[2, 2] = z * x * C - y * s, z * y * C + x * s, c + z * z * C


rotation = leaf(_rotation)


def _joint_placements(q: np.ndarray, T: Tree, oR: np.ndarray, ot: np.ndarray) -> None:
    """Every joint's world placement at the public q into (oR (nj, 3, 3), ot (nj, 3)); joint 0 (the universe) untouched."""
    parent, kind, R, t, axis, q_index = T.parent, T.kind, T.R, T.t, T.axis, T.q_index
    nj = parent.shape[0]
    for j in range(1, nj):
        if kind[j] == ROOT:
            c, s = math.cos(q[2]), math.sin(q[2])
            # the planar joint: T(x, y, 0) Rz(phi), after the joint's own placement
            for a in range(3):
                ot[j, a] = t[j, a] + R[j, a, 0] * q[0] + R[j, a, 1] * q[1]
                r0, r1 = R[j, a, 0], R[j, a, 1]
                oR[j, a, 0], oR[j, a, 1], oR[j, a, 2] = r0 * c + r1 * s, -r0 * s + r1 * c, R[j, a, 2]
            continue
        p = parent[j]
        x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
        slide = q[q_index[j]] if kind[j] == PRISMATIC else 0.0
        # the joint's rotation (Rodrigues, as :func:`rotation`) about its axis by its angle (none for a prismatic joint)
        c, s = 1.0, 0.0  # cos 0, sin 0 exactly: a wheel (at angle 0) or a prismatic joint, without the library calls
        if kind[j] == REVOLUTE:
            c, s = math.cos(q[q_index[j]]), math.sin(q[q_index[j]])
        C = 1.0 - c
        k00, k01, k02 = c + x * x * C, x * y * C - z * s, x * z * C + y * s
        k10, k11, k12 = y * x * C + z * s, c + y * y * C, y * z * C - x * s
        k20, k21, k22 = z * x * C - y * s, z * y * C + x * s, c + z * z * C
        for a in range(3):
            # row a of oR_p R_j, then times the joint's rotation; a prismatic joint moves its origin along R_j axis
            m0 = oR[p, a, 0] * R[j, 0, 0] + oR[p, a, 1] * R[j, 1, 0] + oR[p, a, 2] * R[j, 2, 0]
            m1 = oR[p, a, 0] * R[j, 0, 1] + oR[p, a, 1] * R[j, 1, 1] + oR[p, a, 2] * R[j, 2, 1]
            m2 = oR[p, a, 0] * R[j, 0, 2] + oR[p, a, 1] * R[j, 1, 2] + oR[p, a, 2] * R[j, 2, 2]
            ot[j, a] = oR[p, a, 0] * t[j, 0] + oR[p, a, 1] * t[j, 1] + oR[p, a, 2] * t[j, 2] + ot[p, a] + slide * (m0 * x + m1 * y + m2 * z)
            oR[j, a, 0] = m0 * k00 + m1 * k10 + m2 * k20
            oR[j, a, 1] = m0 * k01 + m1 * k11 + m2 * k21
            oR[j, a, 2] = m0 * k02 + m1 * k12 + m2 * k22


joint_placements = leaf(_joint_placements)


def _geometry_placements(T: Tree, oR: np.ndarray, ot: np.ndarray, gR: np.ndarray, gt: np.ndarray) -> None:
    """Every collision geometry's world placement into (gR (ng, 3, 3), gt (ng, 3)) from the joints' (oR, ot)."""
    geom_joint, geom_R, geom_t = T.geom_joint, T.geom_R, T.geom_t
    for g in range(geom_joint.shape[0]):
        j = geom_joint[g]
        for a in range(3):
            gt[g, a] = oR[j, a, 0] * geom_t[g, 0] + oR[j, a, 1] * geom_t[g, 1] + oR[j, a, 2] * geom_t[g, 2] + ot[j, a]
            for b in range(3):
                gR[g, a, b] = oR[j, a, 0] * geom_R[g, 0, b] + oR[j, a, 1] * geom_R[g, 1, b] + oR[j, a, 2] * geom_R[g, 2, b]


geometry_placements = leaf(_geometry_placements)


def _placements(q: np.ndarray, T: Tree, oR: np.ndarray, ot: np.ndarray, gR: np.ndarray, gt: np.ndarray) -> None:
    """The world placements of tree T at the public q: joints into (oR (nj, 3, 3), ot (nj, 3)), geometries into (gR, gt)."""
    joint_placements(q, T, oR, ot)
    geometry_placements(T, oR, ot, gR, gt)


placements = leaf(_placements)


def _add_point_force(
    gamma: np.ndarray, joint: int, point: tuple[float, float, float], force: tuple[float, float, float], phi: float, T: Tree,
    oR: np.ndarray, ot: np.ndarray,
) -> None:  # fmt: skip
    """gamma (nv,) += (J_p S)^T f: the force f [N] at the world point p of the body of ``joint`` (see the module doc).

    ``point`` and ``force``: (x, y, z) in the world frame; ``phi``: the heading; (oR, ot): :func:`placements`.
    """
    px, py, pz = point
    fx, fy, fz = force
    parent, kind, axis, v_index, drive = T.parent, T.kind, T.axis, T.v_index, T.drive
    j = joint
    while j > 0:
        if kind[j] == ROOT:
            mz = (px - ot[j, 0]) * fy - (py - ot[j, 1]) * fx  # the moment about the base's vertical axis
            # S's base rows for the wheel rates (kernels.base_columns, written out: it allocates)
            h, k = 0.5 * drive[0], 0.5 * drive[0] / drive[1]
            c, s = math.cos(phi), math.sin(phi)
            gamma[0] += drive[2] * (h * c * fx + h * s * fy + k * mz)
            gamma[1] += drive[3] * (h * c * fx + h * s * fy - k * mz)
        else:  # a prismatic joint's axis does not turn either
            rx, ry, rz = px - ot[j, 0], py - ot[j, 1], pz - ot[j, 2]
            mx, my, mz = ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx
            a = axis[j]
            # the world axis: oR_j a (the joint's own rotation leaves its axis alone)
            wx = oR[j, 0, 0] * a[0] + oR[j, 0, 1] * a[1] + oR[j, 0, 2] * a[2]
            wy = oR[j, 1, 0] * a[0] + oR[j, 1, 1] * a[1] + oR[j, 1, 2] * a[2]
            wz = oR[j, 2, 0] * a[0] + oR[j, 2, 1] * a[1] + oR[j, 2, 2] * a[2]
            gamma[v_index[j]] += wx * fx + wy * fy + wz * fz if kind[j] == PRISMATIC else wx * mx + wy * my + wz * mz
        j = parent[j]


add_point_force = leaf(_add_point_force)

__all__ = ["PRISMATIC", "REVOLUTE", "ROOT", "WHEEL", "Tree", "add_point_force", "geometry_placements", "joint_placements", "pack_tree",
           "placements", "rotation"]
