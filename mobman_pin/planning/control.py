"""The potential-field torque law (section 4), corrected, with a singularity-robust inverse.

With the attraction F_d (eq. 12) and the repulsions F_oi (eq. 14) the paper
sets tau = Bbar^-1 (Mbarbar F_art + Vbarbar), which makes Xdd = F_art. The
corrected law adds Gbarbar (errata E13) and uses a damped least-squares inverse
of J near singularities:

    vdot_des = J#(F_art - Jdot v),   tau = Bbar^-1 (Mbar vdot_des + Vbar + Gbar + Gamma_rep)

where J# = J^T (J J^T + lambda^2 I)^-1 is computed on J with its wheel
columns scaled to rim speed (R w), and lambda follows Nakamura's schedule:
lambda^2 = lambda_max^2 (1 - (sigma_min/epsilon)^2) when sigma_min < epsilon,
zero otherwise. Away from singularities J# = J^-1 and the law is eq. 8 exactly.

Repulsion (``repulsion=``):

* ``"whole-body"`` (default; Khatib 1986): every link's closest point to every
  obstacle within rho0 gets the force F = k0 (1/rho - 1/rho0)/rho^2 n [N]
  along the normal n away from the obstacle, mapped into the reduced space by
  that point's Jacobian times S: Gamma_rep = sum (J_p S)^T F.
* ``"paper"``: the FIRAS forces act on A and on the base point only, as
  accelerations added into F_art (eq. 10); A's 3-D force fills X[0:3], the
  base's horizontal force X[3:5]. The base point carries the platform's
  bounding radius, so that rho is the platform's distance, not the point's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..exceptions import ScenarioError
from ..model import MobileManipulator
from .obstacles import Obstacle
from .potentials import Attractive, Firas
from .proximity import RobotProximity

LAWS = ("corrected", "printed")
REPULSIONS = ("whole-body", "paper")


@dataclass(frozen=True)
class DampedInverse:
    """Damped least-squares inverse with Nakamura's schedule (see the module doc).

    Attributes:
        epsilon: singular value below which damping starts (scaled J) [m].
        lambda_max: damping at sigma_min = 0 [m].
    """

    epsilon: float = 0.03
    lambda_max: float = 0.03

    def solve(self, J: np.ndarray, b: np.ndarray, col_scale: np.ndarray) -> tuple[np.ndarray, float, float]:
        """x = J# b for J (n, n) with columns scaled by ``col_scale``; returns (x, sigma_min, lambda)."""
        Js = J * col_scale
        U, s, Vt = np.linalg.svd(Js)
        smin = float(s[-1])
        lam2 = 0.0 if smin >= self.epsilon else self.lambda_max**2 * (1.0 - (smin / self.epsilon) ** 2)
        y = Vt.T @ ((s / (s * s + lam2)) * (U.T @ b))
        return col_scale * y, smin, float(np.sqrt(lam2))


class ControlOutput(NamedTuple):
    """What the controller computed at one state."""

    tau: np.ndarray  #: [tau_r, tau_l, tau_1, tau_2, tau_3] [N m]
    X: np.ndarray  #: the output (5,) [m]
    Xdot: np.ndarray  #: its rate (5,) [m/s]
    clearance: np.ndarray  #: smallest link distance per obstacle (n_obstacles,) [m]
    sigma_min: float  #: smallest singular value of J (wheel columns as rim speed)
    damping: float  #: the DLS lambda in use


class PotentialFieldController:
    """The torque law of section 4 on a :class:`MobileManipulator`.

    Args:
        robot: the model.
        attractive: the goal potential (X_d, kp, kv).
        firas: the FIRAS repulsion (k0, rho0).
        obstacles: the obstacles (primitives and scans).
        repulsion: ``"whole-body"`` (default) or ``"paper"``.
        law: ``"corrected"`` (default) or ``"printed"`` (omits Gbarbar).
        inverse: the singularity-robust inverse.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        attractive: Attractive,
        firas: Firas,
        obstacles: Sequence[Obstacle] = (),
        repulsion: str = "whole-body",
        law: str = "corrected",
        inverse: DampedInverse = DampedInverse(),
    ) -> None:
        if law not in LAWS:
            raise ScenarioError(f"law={law!r} is not a torque law; choose one of {list(LAWS)}")
        if repulsion not in REPULSIONS:
            raise ScenarioError(f"repulsion={repulsion!r} is not a repulsion model; choose one of {list(REPULSIONS)}")
        if attractive.X_d.shape != (robot.nv,):
            raise ScenarioError(f"X_d must have {robot.nv} entries, got {attractive.X_d.shape[0]}")
        self.robot, self.attractive, self.firas = robot, attractive, firas
        self.repulsion_mode, self.law, self.inverse = repulsion, law, inverse
        self.proximity = RobotProximity(robot, obstacles)
        self.obstacles = self.proximity.obstacles
        self._scale = np.ones(robot.nv)
        self._scale[:2] = 1.0 / robot.drive.R  # v_scaled = [R w_r, R w_l, ...]
        self.base_radius = _base_radius(robot)

    def __call__(self, q: np.ndarray, v: np.ndarray) -> ControlOutput:
        """The torque at state (q, v) (unchecked: the simulation's hot path)."""
        robot = self.robot
        X, J, Jdot = robot.output_kinematics_unchecked(q, v)  # also sets the joint placements and Jacobians
        Xdot = J @ v
        gamma, F_extra, clearance = self.repulsion(q, X)
        F = self.attractive.force(X, Xdot) + F_extra
        vdot_des, smin, lam = self.inverse.solve(J, F - Jdot @ v, self._scale)
        rd = robot.reduced_dynamics_unchecked(q, v)
        rhs = rd.Mbar @ vdot_des + rd.Vbar + gamma
        if self.law == "corrected":
            rhs = rhs + rd.Gbar
        tau = np.linalg.solve(rd.Bbar, rhs)
        return ControlOutput(tau, X, Xdot, clearance, smin, lam)

    def repulsion(self, q: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The obstacles' share at q: (Gamma_rep (nv,) [N m], F on X (nv,) [m/s^2], clearances [m]).

        Needs the joint placements and Jacobians of q on ``robot.data``
        (computed by the caller's kinematics).
        """
        robot = self.robot
        gamma = np.zeros(robot.nv)
        F_extra = np.zeros(robot.nv)
        if not self.obstacles:
            return gamma, F_extra, np.zeros(0)
        rho0 = self.firas.rho0
        pairs = self.proximity.pairs(q, update_kinematics=False, cutoff=rho0)
        if self.repulsion_mode == "whole-body":
            # sum (J_p S)^T f over the pairs, with J_p = Jv - [p]x Jw, so J_p^T f = Jv^T f + Jw^T (p x f):
            # one Jacobian per joint carries the summed force and moment of its pairs
            wrench = np.zeros((robot.model.njoints, 6))
            for p in pairs:
                if p.distance < rho0:
                    r = p.robot_point
                    d = r - p.obstacle_point
                    norm = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
                    if norm == 0.0:
                        continue
                    f = (self.firas.magnitude(p.distance) / norm) * d
                    w = wrench[p.joint]
                    w[0] += f[0]
                    w[1] += f[1]
                    w[2] += f[2]
                    w[3] += r[1] * f[2] - r[2] * f[1]  # r x f
                    w[4] += r[2] * f[0] - r[0] * f[2]
                    w[5] += r[0] * f[1] - r[1] * f[0]
            loaded = np.flatnonzero(np.any(wrench != 0.0, axis=1))
            if len(loaded):
                E = robot.velocity_map(q)
                for joint in loaded:
                    Jw = pin.getJointJacobian(robot.model, robot.data, int(joint), pin.ReferenceFrame.WORLD)
                    gamma += E.T @ (Jw.T @ wrench[joint])
        else:
            base = np.array([X[3], X[4], 0.0])
            for obs in self.obstacles:
                for point, radius, sl in ((X[:3], 0.0, slice(0, 3)), (base, self.base_radius, slice(3, 5))):
                    pr = obs.distance_to_point(point, radius)
                    if pr.distance < rho0:
                        F_extra[sl] += self.firas.force(pr.distance, pr.gradient)[: sl.stop - sl.start]
        return gamma, F_extra, self.proximity.clearances(pairs)


def _base_radius(robot: MobileManipulator) -> float:
    """Radius of the circle about the base point that holds the base's geometry (paper mode)."""
    pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(np.zeros(robot.nq)))
    gd = robot.collision_model.createData()
    pin.updateGeometryPlacements(robot.model, robot.data, robot.collision_model, gd)
    r = 0.0
    for g, M in zip(robot.collision_model.geometryObjects, gd.oMg, strict=True):
        if g.parentJoint != 1:
            continue
        g.geometry.computeLocalAABB()
        c = M.act(g.geometry.aabb_center)
        r = max(r, float(np.hypot(c[0] - robot.look_ahead, c[1])) + g.geometry.aabb_radius)
    return r
