"""An independent constrained-dynamics reference: the URDF with its wheel joints, rolling rows, a KKT solve.

It shares nothing with mobman_pin's projection: the model is built here from
the URDF's own root link (not P), with a planar PX-PY-RZ root placed anywhere,
the wheel angles free, and for each wheel the two rows of rolling without
slipping at its contact point c = centre - R z (velocity of the material point
at c: v_centre - R omega x z = 0, horizontally). The constraint forces come
from the KKT system

    [M  Jc^T] [qdd]   [tau - h     ]
    [Jc  0  ] [-l ] = [-Jcdot qdot ],

with Jc reduced to its row space (the two lateral rows are the same
constraint). Only the locked joints and the wheel radius are taken from the
robot under test; ``radii=`` gives each wheel's radius instead (read from the
URDF by the test, for unequal wheels).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


class KKTReference:
    def __init__(self, robot, radii: tuple[float, float] | None = None) -> None:
        root = pin.JointModelComposite(3)
        root.addJoint(pin.JointModelPX())
        root.addJoint(pin.JointModelPY())
        root.addJoint(pin.JointModelRZ())
        full = pin.buildModelFromUrdf(str(robot.urdf_path), root)
        q_lock = pin.neutral(full)
        for name, value in robot.locked_joints.items():
            j = full.joints[full.getJointId(name)]
            if j.nq == 2:
                q_lock[j.idx_q : j.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                q_lock[j.idx_q] = value
        self.model = pin.buildReducedModel(full, [full.getJointId(n) for n in robot.locked_joints], q_lock)
        self.model.gravity = robot.model.gravity
        self.data = self.model.createData()
        self.radii = (robot.drive.R, robot.drive.R) if radii is None else tuple(radii)
        self.wheels = [self.model.getJointId(n) for n in robot.wheel_joints]
        self.frames = [self.model.getFrameId(n) for n in robot.wheel_joints]
        self.active = [self.model.getJointId(n) for n in robot.joint_names]
        self.v_index = [self.model.joints[j].idx_v for j in (*self.wheels, *self.active)]

    def configuration(self, base: np.ndarray, joints: np.ndarray, wheel_angles: np.ndarray) -> np.ndarray:
        """The reference's q from a root pose (x, y, yaw of the URDF root), joint values and wheel angles."""
        q = pin.neutral(self.model)
        q[:3] = base
        for jid, value in zip((*self.wheels, *self.active), (*wheel_angles, *joints), strict=True):
            j = self.model.joints[jid]
            if j.nq == 2:
                q[j.idx_q : j.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                q[j.idx_q] = value
        return q

    def _rows(self, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Jc (4, nv) and the drift Jcdot qdot (4,) of the rolling rows."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, qdot, np.zeros(model.nv))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows, drift = [], []
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for fid, R in zip(self.frames, self.radii, strict=True):
            J = pin.getFrameJacobian(model, data, fid, lwa)
            a = pin.getFrameClassicalAcceleration(model, data, fid, lwa)
            rows += [J[0] - R * J[4], J[1] + R * J[3]]
            drift += [a.linear[0] - R * a.angular[1], a.linear[1] + R * a.angular[0]]
        return np.array(rows), np.array(drift)

    def base_velocity(self, q: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """The full qdot whose wheel and joint rates are ``rates`` and that rolls without slipping."""
        qdot = np.zeros(self.model.nv)
        qdot[self.v_index] = rates
        Jc, _ = self._rows(q, qdot)
        free = [i for i in range(self.model.nv) if i not in self.v_index]  # the root's x, y, yaw rates
        sol, *_ = np.linalg.lstsq(Jc[:, free], -Jc[:, self.v_index] @ rates, rcond=None)
        qdot[free] = sol
        assert np.abs(Jc @ qdot).max() < 1e-12 * max(1.0, np.abs(rates).max())
        return qdot

    def accelerations(self, q: np.ndarray, qdot: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The wheel and joint accelerations (the reduced v') under ``tau`` on the wheel and joint axes."""
        model, data = self.model, self.data
        Jc, drift = self._rows(q, qdot)
        U, s, _ = np.linalg.svd(Jc)
        r = int(np.sum(s > 1e-9 * s[0]))
        Jr, dr = U[:, :r].T @ Jc, U[:, :r].T @ drift
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, qdot)
        tau_full = np.zeros(model.nv)
        tau_full[self.v_index] = tau
        n = model.nv
        K = np.zeros((n + r, n + r))
        K[:n, :n], K[:n, n:], K[n:, :n] = M, Jr.T, Jr
        sol = np.linalg.solve(K, np.concatenate([tau_full - h, -dr]))
        return sol[:n][self.v_index]
