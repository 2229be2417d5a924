"""The mobile manipulator on Pinocchio: full-model terms, frames, projected dynamics.

:class:`MobileManipulator` wraps a Pinocchio model whose root is a composite
PX-PY-RZ joint at the axle midpoint P, so that ``q = [x, y, phi, arm...]`` and
``qdot`` is the world-frame time derivative of q (eq. 1 holds literally). The
wheel joints of the URDF are locked: the wheels are massless and are not
coordinates of the dynamic model. Everything here is computed by Pinocchio
(CRBA, RNEA, frame Jacobians); the closed forms in :mod:`mobman_pin.closed_form`
are an independent check.

Not thread-safe: each instance owns one ``pinocchio.Data``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from . import description
from ._validation import as_vector
from .exceptions import DescriptionError, InputError, ParameterError
from .nonholonomic import DifferentialDrive, ReducedDynamics, TaskSpaceDynamics, project, task_space
from .params import PaperParams

WHEEL_JOINTS = ("right_wheel_joint", "left_wheel_joint")
LOOK_AHEAD_FRAME = "look_ahead"


def _root_joint() -> pin.JointModelComposite:
    root = pin.JointModelComposite(3)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


class MobileManipulator:
    """A differential-drive mobile manipulator: Pinocchio dynamics projected through S(q).

    Build it with :meth:`from_params` (the paper robot) or :meth:`from_urdf`.

    Attributes:
        model: the Pinocchio model with the wheels locked (nq = nv = 3 + n_arm).
        full_model: the Pinocchio model with the wheel joints (for visualisation).
        drive: the :class:`DifferentialDrive` (R, D, n_arm) of the base.
        look_ahead: distance of the base output point ahead of P [m].
        urdf_path: the URDF file the model was built from.
        params: the :class:`PaperParams`, when built with :meth:`from_params`.
    """

    def __init__(
        self,
        urdf_path: str | os.PathLike[str],
        *,
        wheel_joints: Sequence[str] = WHEEL_JOINTS,
        ee_frame: str = "A",
        look_ahead: float | None = None,
        wheel_radius: float | None = None,
        half_track: float | None = None,
        gravity: float = 9.81,
        params: PaperParams | None = None,
    ) -> None:
        self.urdf_path = Path(urdf_path)
        self.params = params
        parsed = description.validate_urdf(self.urdf_path)
        try:
            full = pin.buildModelFromUrdf(str(self.urdf_path), _root_joint(), "root_joint")
        except Exception as exc:
            raise DescriptionError(f"Pinocchio cannot load URDF file {self.urdf_path}: {exc}") from exc
        if len(wheel_joints) != 2:
            raise DescriptionError(f"wheel_joints must name the right and the left wheel joint, got {list(wheel_joints)}")
        missing = [n for n in wheel_joints if not full.existJointName(n)]
        if missing:
            raise DescriptionError(
                f"URDF file {self.urdf_path} has no joint(s) {missing}; its joints are {list(full.names)[1:]}"
            )
        if not full.existFrame(ee_frame):
            raise DescriptionError(
                f"URDF file {self.urdf_path} has no frame {ee_frame!r} for the end effector; "
                f"its frames are {[f.name for f in full.frames][1:]}"
            )
        wheel_ids = [full.getJointId(n) for n in wheel_joints]
        self.full_model = full
        self.wheel_joints = tuple(wheel_joints)
        R_urdf, D_urdf = _wheel_geometry(self.urdf_path, parsed, full, wheel_ids, wheel_joints)
        R = R_urdf if wheel_radius is None else wheel_radius
        D = D_urdf if half_track is None else half_track
        if R is None:
            raise DescriptionError(
                f"cannot read the wheel radius from {self.urdf_path}: the wheel links have no cylinder; "
                "pass wheel_radius="
            )

        model = pin.buildReducedModel(full, wheel_ids, pin.neutral(full))
        if model.nq != model.nv:
            bad = [n for j, n in zip(model.joints, model.names) if j.nq != j.nv]
            raise DescriptionError(
                f"joints {bad} of {self.urdf_path} have nq != nv (continuous joints?); "
                "use revolute joints so that q has one angle per joint"
            )
        n_arm = model.nv - 3
        self.drive = DifferentialDrive(R, D, n_arm)
        model.gravity = pin.Motion(np.array([0.0, 0.0, -float(gravity), 0.0, 0.0, 0.0]))

        if look_ahead is None:
            look_ahead = float(model.inertias[1].lever[0])  # the platform's centre of mass, d for the paper robot
        look_ahead = float(look_ahead)
        if not np.isfinite(look_ahead) or look_ahead == 0.0:
            raise ParameterError(
                f"look_ahead={look_ahead!r} is invalid: the base output point must lie off the axle "
                "(a non-zero finite distance ahead of P). At P itself the velocity is always along the "
                "heading, the x and y rows of J are proportional and rank J <= 4 (errata E8)"
            )
        self.look_ahead = look_ahead
        base_frame = model.getFrameId("root_joint")
        model.addFrame(
            pin.Frame(LOOK_AHEAD_FRAME, 1, base_frame, pin.SE3(np.eye(3), np.array([look_ahead, 0.0, 0.0])), pin.FrameType.OP_FRAME)
        )
        self.model = model
        self.data = model.createData()
        try:
            #: collision geometry on the dynamic model (wheels attached to the base), for distances
            self.collision_model = pin.buildGeomFromUrdf(model, str(self.urdf_path), pin.GeometryType.COLLISION)
            #: visual geometry on the model with wheel joints, for viewers
            self.visual_model = pin.buildGeomFromUrdf(full, str(self.urdf_path), pin.GeometryType.VISUAL)
        except Exception as exc:
            raise DescriptionError(f"Pinocchio cannot read the geometry of {self.urdf_path}: {exc}") from exc
        self.ee_frame = ee_frame
        self._ee_id = model.getFrameId(ee_frame)
        self._la_id = model.getFrameId(LOOK_AHEAD_FRAME)

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_params(cls, params: PaperParams | None = None, look_ahead: float | None = None) -> "MobileManipulator":
        """The paper robot: render the packaged xacro with ``params`` and build the model.

        Args:
            params: physical parameters (the defaults of :class:`PaperParams` if None).
            look_ahead: base output point ahead of P [m]; defaults to ``params.d``.
        """
        params = PaperParams() if params is None else params
        if not isinstance(params, PaperParams):
            raise ParameterError(f"params must be a PaperParams, got {type(params).__name__}")
        path = description.write_temp_urdf(description.render(params))
        try:
            return cls(
                path,
                look_ahead=params.d if look_ahead is None else look_ahead,
                gravity=params.g,
                params=params,
            )
        finally:
            path.unlink(missing_ok=True)

    @classmethod
    def from_urdf(cls, path: str | os.PathLike[str], **kwargs: object) -> "MobileManipulator":
        """Any differential-drive URDF whose root link is the base, with P at its origin.

        Keyword args: ``wheel_joints`` (right, left), ``ee_frame``, ``look_ahead``
        [m], ``wheel_radius`` [m] and ``half_track`` [m] (read from the URDF's
        wheel cylinders and joint origins if omitted), ``gravity`` [m/s^2].
        """
        path = Path(path)
        if not path.is_file():
            raise DescriptionError(f"URDF file not found: {path}")
        return cls(path, **kwargs)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ sizes
    @property
    def nq(self) -> int:
        """Length of q and qdot (3 + n_arm; 6 for the paper robot)."""
        return self.drive.nq

    @property
    def nv(self) -> int:
        """Length of v and tau (2 + n_arm; 5 for the paper robot)."""
        return self.drive.nv

    def _q(self, q: object) -> np.ndarray:
        return as_vector("q", q, self.nq)

    def _qv(self, q: object, v: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = self._q(q)
        v = as_vector("v", v, self.nv)
        return q, v, self.drive.S(q) @ v

    # ------------------------------------------------------------------ full model
    def mass_matrix(self, q: object) -> np.ndarray:
        """M(q), (nq, nq), full and symmetric [kg, kg m, kg m^2] (eq. 6)."""
        q = self._q(q)
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q: object, qdot: object) -> np.ndarray:
        """V(q, qdot) + G(q), (nq,) [N, N m] (eq. 6)."""
        q = self._q(q)
        qdot = as_vector("qdot", qdot, self.nq)
        return pin.nonLinearEffects(self.model, self.data, q, qdot).copy()

    def gravity(self, q: object) -> np.ndarray:
        """G(q), (nq,) [N, N m] (eq. 6; appendix)."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._q(q)).copy()

    def kinetic_energy(self, q: object, v: object) -> float:
        """T [J] at qdot = S v (eq. 19, corrected)."""
        q, v, qdot = self._qv(q, v)
        return float(pin.computeKineticEnergy(self.model, self.data, q, qdot))

    def potential_energy(self, q: object) -> float:
        """U [J], zero at z = 0 (eq. 20, corrected; constants included)."""
        return float(pin.computePotentialEnergy(self.model, self.data, self._q(q)))

    # ------------------------------------------------------------------ constraint
    def constraint_matrix(self, q: object) -> np.ndarray:
        """A(q), (1, nq) (eq. 2)."""
        return self.drive.constraint_matrix(self._q(q))

    def S(self, q: object) -> np.ndarray:
        """S(q), (nq, nv), qdot = S v (eq. 3)."""
        return self.drive.S(self._q(q))

    def S_dot(self, q: object, v: object) -> np.ndarray:
        """dS/dt at (q, v), (nq, nv)."""
        q = self._q(q)
        return self.drive.S_dot(q, as_vector("v", v, self.nv))

    def B(self, q: object) -> np.ndarray:
        """B(q), (nq, nv), corrected with its phi row (errata E6)."""
        return self.drive.B(self._q(q))

    # ------------------------------------------------------------------ dynamics
    def reduced_dynamics(self, q: object, v: object) -> ReducedDynamics:
        """Eq. 7 at (q, v): Mbar, Vbar, Gbar, Bbar.

        Vbar = S^T (V + M Sdot v) is one RNEA call with acceleration Sdot v,
        minus gravity.
        """
        q, v, qdot = self._qv(q, v)
        return self._reduced(q, v, qdot)

    def _reduced(self, q: np.ndarray, v: np.ndarray, qdot: np.ndarray) -> ReducedDynamics:
        """Unchecked eq. 7 (the hot path of simulations)."""
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        G = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        a = self.drive.S_dot(q, v) @ v
        V_plus = pin.rnea(self.model, self.data, q, qdot, a) - G
        return project(M, V_plus, G, self.drive.S(q), self.drive.B(q))

    def forward_dynamics(self, q: object, v: object, tau: object) -> np.ndarray:
        """v' from eq. 7: Mbar v' = Bbar tau - Vbar - Gbar, (nv,) [rad/s^2]."""
        tau = as_vector("tau", tau, self.nv)
        rd = self.reduced_dynamics(q, v)
        return np.linalg.solve(rd.Mbar, rd.Bbar @ tau - rd.Vbar - rd.Gbar)

    # ------------------------------------------------------------------ output X
    def _frames(self, q: np.ndarray) -> None:
        pin.framesForwardKinematics(self.model, self.data, q)

    def end_effector(self, q: object) -> np.ndarray:
        """Position of A, (3,) [m], in the world frame (eq. 4, corrected)."""
        self._frames(self._q(q))
        return self.data.oMf[self._ee_id].translation.copy()

    def base_point(self, q: object) -> np.ndarray:
        """The base output point P + L (cos phi, sin phi), (2,) [m], world frame."""
        self._frames(self._q(q))
        return self.data.oMf[self._la_id].translation[:2].copy()

    def output(self, q: object) -> np.ndarray:
        """X = [x_A, y_A, z_A, x_L, y_L], (5,) [m] (eq. 5, with the look-ahead point)."""
        self._frames(self._q(q))
        return np.concatenate([self.data.oMf[self._ee_id].translation, self.data.oMf[self._la_id].translation[:2]])

    def _point_jacobian_q(self, q: np.ndarray) -> np.ndarray:
        """dX/dq, (nv + 0, nq): rows of the classical point Jacobians of A and L."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        JA = pin.getFrameJacobian(self.model, self.data, self._ee_id, rf)[:3]
        JL = pin.getFrameJacobian(self.model, self.data, self._la_id, rf)[:2]
        return np.vstack([JA, JL])

    def output_jacobian(self, q: object) -> np.ndarray:
        """J(q), (5, nv), with X' = J v (eq. 5)."""
        q = self._q(q)
        return self._point_jacobian_q(q) @ self.drive.S(q)

    def output_jacobian_dot(self, q: object, v: object) -> np.ndarray:
        """dJ/dt at (q, v), (5, nv), exact (no finite difference).

        Pinocchio's Jacobian time variation in the WORLD frame is the true time
        derivative of the spatial Jacobian; the point Jacobian Jp = Jv - [p]x Jw
        then has d/dt Jp = dJv - [p']x Jw - [p]x dJw. (LOCAL_WORLD_ALIGNED's
        time variation is not d/dt of the point Jacobian.)
        """
        q, v, qdot = self._qv(q, v)
        return self._output_kinematics(q, v, qdot)[2]

    def _output_kinematics(
        self, q: np.ndarray, v: np.ndarray, qdot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unchecked X, J and Jdot at (q, v); leaves data.oMi and the joint Jacobians set."""
        Jq, dJq = self._point_jacobian_q_dot(q, qdot)
        S = self.drive.S(q)
        X = np.concatenate([self.data.oMf[self._ee_id].translation, self.data.oMf[self._la_id].translation[:2]])
        return X, Jq @ S, dJq @ S + Jq @ self.drive.S_dot(q, v)

    def point_jacobian(self, q: object, joint_id: int, point: object) -> np.ndarray:
        """Classical Jacobian (3, nq) of the world point ``point`` [m] moving with joint ``joint_id`` at q.

        Multiply by S(q) for the reduced velocities: the point's velocity is J S v.
        """
        q = self._q(q)
        if not 0 < int(joint_id) < self.model.njoints:
            raise InputError(f"joint_id must be in 1..{self.model.njoints - 1}, got {joint_id!r}")
        pin.computeJointJacobians(self.model, self.data, q)
        return self._point_jacobian(int(joint_id), as_vector("point", point, 3))

    def _point_jacobian(self, joint_id: int, point: np.ndarray) -> np.ndarray:
        """Unchecked: uses the joint Jacobians of the last kinematics call."""
        Jw = pin.getJointJacobian(self.model, self.data, joint_id, pin.ReferenceFrame.WORLD)
        return Jw[:3] - _skew(point) @ Jw[3:]

    def _point_jacobian_q_dot(self, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, qdot)
        pin.updateFramePlacements(self.model, self.data)
        rows, drows = [], []
        for fid, n in ((self._ee_id, 3), (self._la_id, 2)):
            Jw = pin.getFrameJacobian(self.model, self.data, fid, pin.ReferenceFrame.WORLD)
            dJw = pin.getFrameJacobianTimeVariation(self.model, self.data, fid, pin.ReferenceFrame.WORLD)
            # The world-frame columns of the root's x and y translations are the
            # constant unit twists, so their time variation is zero. Pinocchio 4.1
            # reports a spurious phi_dot term there, because its time variation
            # ignores the q-dependence of the composite joint's motion subspace
            # (tests/test_model.py checks Jdot against finite differences).
            dJw[:, :2] = 0.0
            p = self.data.oMf[fid].translation
            Jp = Jw[:3] - _skew(p) @ Jw[3:]
            pdot = Jp @ qdot
            dJp = dJw[:3] - _skew(pdot) @ Jw[3:] - _skew(p) @ dJw[3:]
            rows.append(Jp[:n])
            drows.append(dJp[:n])
        return np.vstack(rows), np.vstack(drows)

    def task_space_dynamics(self, q: object, v: object) -> TaskSpaceDynamics:
        """Eq. 8 (corrected) at (q, v): M = Mbar J^-1, V = Vbar - Mbar J^-1 Jdot v, G, B."""
        q, v, qdot = self._qv(q, v)
        rd = self._reduced(q, v, qdot)
        _, J, Jdot = self._output_kinematics(q, v, qdot)
        try:
            return task_space(rd, J, Jdot, v)
        except np.linalg.LinAlgError as exc:
            raise InputError(f"the output Jacobian J is singular at q={q.tolist()}: eq. 8 cannot be formed") from exc


def _wheel_geometry(
    path: Path, robot, full: pin.Model, wheel_ids: list[int], names: Sequence[str]
) -> tuple[float | None, float]:
    """Wheel radius (from the wheel links' collision cylinders) and half track."""
    pr = full.jointPlacements[wheel_ids[0]].translation
    pl = full.jointPlacements[wheel_ids[1]].translation
    for i, n in zip(wheel_ids, names):
        if full.parents[i] != 1:
            raise DescriptionError(f"wheel joint {n!r} in {path} must be a child of the root link")
    if abs(pr[0]) > 1e-9 or abs(pl[0]) > 1e-9 or abs(pr[1] + pl[1]) > 1e-9 or pr[1] >= 0.0:
        raise DescriptionError(
            f"the wheel joints {list(names)} of {path} must sit at (0, -D) and (0, +D) in the root link frame "
            f"(P is the axle midpoint), got {pr[:2].tolist()} and {pl[:2].tolist()}"
        )
    radius = None
    for n in names:
        child = robot.joint_map[n].child
        for c in list(robot.link_map[child].collisions) + list(robot.link_map[child].visuals):
            if c.geometry.cylinder is not None:
                radius = float(c.geometry.cylinder.radius)
                break
    return radius, float(pl[1])
