"""The potential-field torque law (section 4), corrected, for any robot and task list.

With the attraction F_d (eq. 12) and the repulsions F_oi (eq. 14) the paper
sets tau = Bbar^-1 (Mbarbar F_art + Vbarbar), which makes Xdd = F_art. The
corrected law adds Gbarbar (errata E13) and uses a damped least-squares inverse
of J near singularities:

    v'_task = J#(F_art - J' v)
    v'*     = v'_task + N v'_posture + v'_limits            (N = I - J# J; zero when J is square)
    tau*    = Bbar^-1 (Mbar v'* + Vbar + Gbar + Gamma_rep)
    tau     = the torque QP of :mod:`.limits` (tau* itself when within the effort limits)

X is the stacked list of tasks (:mod:`.tasks`; the paper's X by default).
J# = J^T (J J^T + lambda^2 I)^-1 is computed on J with its wheel columns
scaled to rim speed (R w), and lambda follows Nakamura's schedule: lambda^2 =
lambda_max^2 (1 - (sigma_min/epsilon)^2) when sigma_min < epsilon, zero
otherwise. Away from singularities J# is the (weighted) pseudo-inverse and,
for a square J, J^-1: the law is eq. 8 exactly.

**Redundancy.** When the robot has more reduced velocities than task rows,
the extra freedom follows a posture task in the null space of J: v'_posture =
-kq (q_j - q_ref) - dq q_j' on the joints and -dw w on the wheels, with q_ref
the goal configuration's joints. With a square J the posture term is absent.

**Limits** (``limits=``, see :mod:`.limits`): joint-range barriers added to
v'*, and the torque QP on the URDF's effort limits. ``limits=None`` is the
paper's unlimited law.

Repulsion (``repulsion=``):

* ``"whole-body"`` (default; Khatib 1986): every link's closest point to every
  obstacle within rho0 gets the force F = k0 (1/rho - 1/rho0)/rho^2 n [N]
  along the normal n away from the obstacle, mapped into the reduced space by
  that point's Jacobian times S: Gamma_rep = sum (J_p S)^T F.
* ``"inertial"``: the same pairs, but FIRAS gives each point an acceleration
  a = k0 (1/rho - 1/rho0)/rho^2 n [m/s^2], applied through the point's
  apparent mass (Khatib's operational-space form): Gamma_rep = sum J_p^T
  Lambda_p a, Lambda_p = (J_p Mbar^-1 J_p^T)^+. A light link (a wrist, a head)
  is then pushed as gently as the heavy base: use it for real robots, whose
  link masses span two orders of magnitude.
* ``"paper"``: the FIRAS forces act on A and on the base point only, as
  accelerations added into F_art (eq. 10); A's 3-D force fills X[0:3], the
  base's horizontal force X[3:5]. The base point carries the platform's
  bounding radius, so that rho is the platform's distance, not the point's.
  It needs the paper's task list.

Escape (``escape=``, :mod:`.escape`): ``"circulation"`` adds a tangential
field around each obstacle that the robot turns about; ``"none"`` is the
plain field.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..dynamics.model import MobileManipulator
from ..exceptions import ScenarioError
from ..geometry.obstacles import Obstacle
from ..geometry.proximity import RobotProximity
from .escape import Circulation, Detour
from .guide import GuideState, guided_accel_into
from .limits import Limits, limit_torque, speed_caps_into
from .modes import Escape, Repulsion, TorqueLaw, resolve
from .potentials import Attractive, Firas, GoalScaling
from .route import Route, base_extent
from .tasks import PAPER_TASKS, ResolvedTasks, Task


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
        """x = J# b for J (m, n), m <= n, with columns scaled by ``col_scale``; returns (x, sigma_min, lambda)."""
        x, smin, lam, _ = self.solve_with_null_space(J, b, col_scale)
        return x, smin, lam

    def solve_with_null_space(
        self, J: np.ndarray, b: np.ndarray, col_scale: np.ndarray
    ) -> tuple[np.ndarray, float, float, np.ndarray]:
        """As :meth:`solve`, plus N = I - J# J (n, n), the projector onto what J# leaves free.

        N is orthogonal in the scaled velocities; it is zero for a square J away from singularities.
        """
        Js = J * col_scale
        U, s, Vt = np.linalg.svd(Js, full_matrices=False)
        smin = float(s[-1])
        lam2 = 0.0 if smin >= self.epsilon else self.lambda_max**2 * (1.0 - (smin / self.epsilon) ** 2)
        y = Vt.T @ ((s / (s * s + lam2)) * (U.T @ b))
        Ns = np.eye(J.shape[1]) - (Vt.T * (s * s / (s * s + lam2))) @ Vt
        N = (col_scale[:, None] * Ns) / col_scale[None, :]
        return col_scale * y, smin, float(np.sqrt(lam2)), N


class ControlOutput(NamedTuple):
    """What the controller computed at one state."""

    tau: np.ndarray  #: the torque sent, (nv,) [N m]: wheels first, then the joints
    X: np.ndarray  #: the output (m,) [m, rad]
    Xdot: np.ndarray  #: its rate (m,) [m/s, rad/s]
    clearance: np.ndarray  #: smallest link distance per obstacle (n_obstacles,) [m]
    sigma_min: float  #: smallest singular value of J (wheel columns as rim speed)
    damping: float  #: the DLS lambda in use
    tau_request: np.ndarray | None = None  #: tau* before the torque limits (None: not computed)


@dataclass(frozen=True)
class Posture:
    """The null-space posture task (redundant robots only).

    Attributes:
        q_ref: the joints' reference (n_joints,) [rad or m]; None: the goal configuration's joints.
        kp: stiffness [1/s^2].
        kv: joint damping [1/s].
        wheel_damping: damping of the wheel rates [1/s].
    """

    q_ref: np.ndarray | None = None
    kp: float = 1.0
    kv: float = 2.0
    wheel_damping: float = 1.0


class PotentialFieldController:
    """The torque law of section 4 on a :class:`MobileManipulator` (see the module doc).

    Args:
        robot: the model.
        attractive: the goal X_d (as the task list's outputs) and the default gains kp, kv.
        firas: the FIRAS repulsion (k0, rho0).
        obstacles: the obstacles (primitives and scans).
        repulsion: ``"whole-body"`` (default) or ``"paper"``.
        law: ``"corrected"`` (default) or ``"printed"`` (omits Gbarbar).
        inverse: the singularity-robust inverse.
        tasks: the task list (default: the paper's X, :data:`~.tasks.PAPER_TASKS`).
        posture: the null-space posture task (used when J has fewer rows than nv).
        limits: joint-range barriers and the torque QP; None for the unlimited law.
        escape: ``"circulation"`` or ``"none"`` (:mod:`.escape`).
        goal_scaling: the repulsion scaled down near the goal (:class:`~.potentials.GoalScaling`); None: plain FIRAS.
        guide: the guided planner's route and state (:class:`~.guide.GuideState`): the base goal as a carrot along
            the route, then the parking phase; None: the field alone (with ``escape``). It needs a base task.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        attractive: Attractive,
        firas: Firas,
        obstacles: Sequence[Obstacle] = (),
        repulsion: str = Repulsion.WHOLE_BODY,
        law: str = TorqueLaw.CORRECTED,
        inverse: DampedInverse = DampedInverse(),
        *,
        tasks: Sequence[Task] = PAPER_TASKS,
        posture: Posture = Posture(),
        limits: Limits | None = None,
        escape: str = Escape.NONE,
        dt: float = 1e-3,
        goal_scaling: GoalScaling | None = None,
        guide: GuideState | None = None,
        meshes: str = "pieces",
    ) -> None:
        law = resolve(TorqueLaw, law, "law", "a torque law")
        repulsion = resolve(Repulsion, repulsion, "repulsion", "a repulsion model")
        escape = resolve(Escape, escape, "escape", "an escape method")
        self.tasks = ResolvedTasks(robot, tasks, attractive.kp, attractive.kv)
        if attractive.X_d.shape != (self.tasks.dim,):
            raise ScenarioError(
                f"X_d must have {self.tasks.dim} entries (the task rows {self.tasks.names()}), got {attractive.X_d.shape[0]}"
            )
        if repulsion is Repulsion.PAPER and not self.tasks.is_paper:
            raise ScenarioError("repulsion='paper' acts on the paper's outputs (A, then the base point); use repulsion='whole-body' with other tasks")
        self.robot, self.attractive, self.firas = robot, attractive, firas
        self.repulsion_mode, self.law, self.inverse = repulsion, law, inverse
        self.posture, self.limits, self.escape = posture, limits, escape
        self.goal_scaling, self.guide = goal_scaling, guide
        self.route: Route | None = None  #: the guided planner's route, set by whoever planned it
        n_joints = robot.nv - 2
        if posture.q_ref is not None and np.shape(posture.q_ref) != (n_joints,):
            raise ScenarioError(f"Posture.q_ref must have {n_joints} entries (robot.joint_names), got {np.shape(posture.q_ref)}")
        self.redundant = self.tasks.dim < robot.nv
        self.proximity = RobotProximity(robot, obstacles, meshes=meshes)  # meshes: RobotProximity's
        self.obstacles = self.proximity.obstacles
        self._scale = np.ones(robot.nv)
        self._scale[:2] = 1.0 / robot.drive.R  # v_scaled = [R w_r, R w_l, ...]
        self.base_radius = _base_radius(robot)
        self.circulation = Circulation(len(self.obstacles)) if escape is Escape.CIRCULATION else None
        self.detour = Detour(len(self.obstacles), dt) if escape is Escape.DETOUR else None
        self._base_rows = self.tasks.base_rows
        if escape is not Escape.NONE and self._base_rows is None:
            raise ScenarioError(f"escape={escape.value!r} steers the base point: add a base task (kind 'base'), or use escape='none'")
        if guide is not None and self._base_rows is None:
            raise ScenarioError("the guided planner steers the base point: add a base task (kind 'base'), or use planner='field'")
        self._xy_rows = [sl.start for t, sl in zip(self.tasks.tasks, self.tasks.slices, strict=True) if t.kind in ("position", "base")]
        self._base_pairs: list[tuple[int, np.ndarray, float]] = []

    @property
    def q_ref(self) -> np.ndarray:
        """The posture reference of the joints (n_joints,)."""
        return self.posture.q_ref if self.posture.q_ref is not None else self._q_ref

    def set_goal_configuration(self, q_goal: np.ndarray) -> None:
        """The posture reference (when none is given) and the circulation's goal side, from a goal configuration."""
        self._q_ref = np.asarray(q_goal, dtype=float)[3:].copy()
        self._goal_xy = np.asarray(q_goal, dtype=float)[:2].copy()

    _q_ref = np.zeros(0)
    _goal_xy: np.ndarray | None = None

    def __call__(self, q: np.ndarray, v: np.ndarray) -> ControlOutput:
        """The torque at state (q, v) (unchecked: the simulation's hot path)."""
        robot = self.robot
        X, J, Jdv, _ = self.tasks.kinematics(q, v)  # also sets the joint placements and Jacobians
        Xdot = J @ v
        rd = robot.reduced_dynamics_unchecked(q, v)
        gamma, F_extra, clearance = self.repulsion(q, X, rd.Mbar)
        e = self.tasks.error(X, self.attractive.X_d)
        if self.goal_scaling is not None:  # of the real goal's distance, as the compiled loop's
            s = self.goal_scaling.scale(math.sqrt(float(e @ e)))
            gamma, F_extra = s * gamma, s * F_extra
        park = None
        if self.guide is not None and self._base_rows is not None:
            sl = self._base_rows
            shift, park = self.guide.step(q, X[sl], self.attractive.X_d[sl], robot.look_ahead)
            if self.guide.new_route(q) is not None:  # L left the route's tube: a new route from here, at this step
                shift, park = self.guide.step(q, X[sl], self.attractive.X_d[sl], robot.look_ahead)
            for row in self._xy_rows:  # every position task's goal moves with the carrot, as with the detour
                e[row : row + 2] -= shift[:2]
        elif self.detour is not None and self._base_rows is not None:
            sl = self._base_rows
            shift = self.detour.update(float(np.linalg.norm(e)), X[sl], self.attractive.X_d[sl], self._base_pairs if self.obstacles else [])
            if shift[0] != 0.0 or shift[1] != 0.0:
                for row in self._xy_rows:  # every position task's goal moves with the base's: the arm does not stretch
                    e[row : row + 2] -= shift
        speed = np.inf if self.limits is None else self.limits.task_speed
        if self.limits is None:
            F = -self.tasks.kp * e - self.tasks.kv * Xdot + F_extra
        else:
            F = self.tasks.speed_limited_attraction(e, Xdot, speed) + F_extra
        if self.circulation is not None and self._base_rows is not None and self.obstacles and self.repulsion_mode is not Repulsion.WHOLE_BODY:
            F[self._base_rows] += self._circulation(q, X, e, speed)
        limits = self.limits
        held = None
        if park is not None:  # the guided planner (guide.guided_accel_into): the same in the compiled loop
            return self._guided(q, v, X, Xdot, J, F - Jdv, Jdv, rd, gamma, clearance, park)
        if limits is None:
            vdot, smin, lam, N = self.inverse.solve_with_null_space(J, F - Jdv, self._scale)
            if self.redundant:
                vdot += N @ self.posture_acceleration(q, v)
        else:
            held_j, a_held = limits.barrier(q[3:], v[2:], robot.joint_lower, robot.joint_upper, robot.velocity_limit)
            held = np.concatenate([[False, False], held_j])
            vdot = np.zeros(robot.nv)
            vdot[held] = a_held[held_j]
            free = ~held
            Jf = J[:, free]
            vf, smin, lam, Nf = self.inverse.solve_with_null_space(Jf, F - Jdv - J[:, held] @ vdot[held], self._scale[free])
            if Jf.shape[0] < Jf.shape[1]:
                vf += Nf @ self.posture_acceleration(q, v)[free]
            vdot[free] = vf
            vdot, gamma, held = self._fold_and_hold(v, vdot, gamma, rd.Mbar, held_j, a_held)
        rhs = rd.Mbar @ vdot + rd.Vbar + gamma
        if self.law is TorqueLaw.CORRECTED:
            rhs = rhs + rd.Gbar
        tau_star = np.linalg.solve(rd.Bbar, rhs)
        tau = tau_star
        if limits is not None:
            tau, _ = limit_torque(tau_star, rd.Mbar, J, robot.effort_limit, limits.mu, held)
        return ControlOutput(tau, X, Xdot, clearance, smin, lam, tau_star)

    def _guided(self, q, v, X, Xdot, J, b, Jdv, rd, gamma, clearance, park) -> ControlOutput:
        """The guided planner's torque: v' of :func:`~.guide.guided_accel_into`, the held joints' rows overridden, Gamma_rep as torque.

        ``b`` = F - Jdot v of the task rows; the base rows' is the carrot's, or when parking (park[0]) the servo
        to Astolfi's velocity park[1:3].
        """
        robot, limits, guide = self.robot, self.limits, self.guide
        assert guide is not None and self._base_rows is not None
        _, smin, lam = self.inverse.solve(J, b, self._scale)  # sigma_min and lambda for the records only
        r = self._base_rows.start
        bx, by = float(b[r]), float(b[r + 1])
        if park[0] != 0.0:
            bx = guide.guide.servo * (park[1] - Xdot[r]) - Jdv[r]
            by = guide.guide.servo * (park[2] - Xdot[r + 1]) - Jdv[r + 1]
        vdot = np.empty(robot.nv)
        fraction = math.inf if limits is None else limits.speed_fraction
        guided_accel_into(J, r, bx, by, v, q, guide.q_goal, (float(self.tasks.kp[0]), fraction), robot.velocity_limit.astype(float), vdot)
        held = None
        if limits is not None:
            held_j, a_held = limits.barrier(q[3:], v[2:], robot.joint_lower, robot.joint_upper, robot.velocity_limit)
            vdot, gamma, held = self._fold_and_hold(v, vdot, gamma, rd.Mbar, held_j, a_held)
        rhs = rd.Mbar @ vdot + rd.Vbar + gamma
        if self.law is TorqueLaw.CORRECTED:
            rhs = rhs + rd.Gbar
        tau_star = np.linalg.solve(rd.Bbar, rhs)
        tau = tau_star
        if limits is not None:
            tau, _ = limit_torque(tau_star, rd.Mbar, J, robot.effort_limit, limits.mu, held)
        return ControlOutput(tau, X, Xdot, clearance, smin, lam, tau_star)

    def _fold_and_hold(self, v, vdot, gamma, Mbar, held_j, a_held) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Both planners' holds (limits on): (v', Gamma_rep, held (nv,) bool) once the joints are held.

        The joints that v' with Gamma_rep folded in would drive out of their speed band are held too
        (:func:`~.limits.speed_caps_into`, which writes ``held_j``, ``a_held``). Where any joint is held, the limits
        override the repulsion too: Gamma_rep is folded into v' (and returned as zero), then the held rows set.
        The compiled law's :func:`mobman_pin.engine.law.cap_folded_speeds` and ``fold_and_hold``.
        """
        limits = self.limits
        assert limits is not None
        fold = np.linalg.solve(Mbar, gamma) if np.any(gamma) else np.zeros(len(vdot))
        speed_caps_into(v, self.robot.velocity_limit.astype(float), limits.speed_fraction, limits.damping, vdot, fold, held_j, a_held)
        held = np.concatenate([[False, False], held_j])
        if np.any(held):
            vdot = vdot + fold
            vdot[held] = a_held[held_j]
            gamma = np.zeros_like(gamma)
        return vdot, gamma, held

    def _circulation(self, q: np.ndarray, X: np.ndarray, e: np.ndarray, speed: float) -> np.ndarray:
        """The circulation's share of the base point's acceleration (2,) [m/s^2] (:mod:`.escape`)."""
        sl = self._base_rows
        assert sl is not None and self.circulation is not None
        kp, kv = float(self.tasks.kp[sl.start]), float(self.tasks.kv[sl.start])
        e_b = e[sl]
        gain = kv if kv > 0.0 else kp
        v_goal = min(float(np.linalg.norm(e_b)) * (kp / kv if kv > 0.0 else 1.0), speed)
        to_goal = -e_b
        out = np.zeros(2)
        for obstacle, normal, distance in self._base_pairs:
            out += gain * self.circulation.velocity(obstacle, normal, distance, self.firas.rho0, to_goal, v_goal)
        return out

    def posture_acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """v'_posture (nv,): the joints toward q_ref, the wheels and joints damped."""
        p = self.posture
        a = np.empty(self.robot.nv)
        a[:2] = -p.wheel_damping * v[:2]
        a[2:] = -p.kp * (q[3:] - self.q_ref) - p.kv * v[2:]
        return a

    def repulsion(self, q: np.ndarray, X: np.ndarray, Mbar: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The obstacles' share at q: (Gamma_rep (nv,) [N m], F on X (m,) [m/s^2], clearances [m]).

        Needs the joint placements and Jacobians of q on ``robot.data``
        (computed by the caller's kinematics), and for ``"inertial"`` the reduced mass matrix.
        """
        robot = self.robot
        gamma = np.zeros(robot.nv)
        F_extra = np.zeros(self.tasks.dim)
        if not self.obstacles:
            return gamma, F_extra, np.zeros(0)
        rho0 = self.firas.rho0
        pairs = self.proximity.pairs(q, update_kinematics=False, cutoff=rho0)
        if self.circulation is not None or self.detour is not None:
            self._base_pairs = _nearest_base_pairs(pairs, len(self.obstacles), rho0)
        if self.repulsion_mode is Repulsion.WHOLE_BODY:
            # sum (J_p S)^T f over the pairs, with J_p = Jv - [p]x Jw, so J_p^T f = Jv^T f + Jw^T (p x f):
            # one Jacobian per joint carries the summed force and moment of its pairs
            wrench = np.zeros((robot.model.njoints, 6))
            goal_xy = self._goal_xy if self._goal_xy is not None else q[:2]
            for p in pairs:
                # contact or penetration (distance <= 0) has no defined normal: the run stops there as a collision
                if 0.0 < p.distance < rho0:
                    r = p.robot_point
                    d = r - p.obstacle_point
                    norm = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
                    if norm == 0.0:
                        continue
                    f = (self.firas.magnitude(p.distance) / norm) * d
                    if self.circulation is not None and p.joint == 1:
                        # the base's links: the repulsion bent along the tangent, toward the base's goal
                        f = f + self.circulation.bend(p.obstacle, f, goal_xy - q[:2])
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
        elif self.repulsion_mode is Repulsion.INERTIAL:
            assert Mbar is not None
            E = robot.velocity_map(q)
            Minv = np.linalg.inv(Mbar)
            for p in pairs:
                if 0.0 < p.distance < rho0:
                    d = p.robot_point - p.obstacle_point
                    norm = float(np.linalg.norm(d))
                    if norm == 0.0:
                        continue
                    a = (self.firas.magnitude(p.distance) / norm) * d  # [m/s^2]
                    if p.joint == 1 and self._base_rows is not None:
                        # the base's links push the base point L, the one point of the platform that can move
                        # sideways (a sideways force on a link only turns a differential drive on the spot)
                        F_extra[self._base_rows] += a[:2]
                        continue
                    Jp = robot.joint_jacobian_unchecked(p.joint, p.robot_point, E)
                    # Lambda_p = (J_p Mbar^-1 J_p^T)^+ : the point's apparent mass (directions it cannot move in dropped)
                    Lam = np.linalg.pinv(Jp @ Minv @ Jp.T, rcond=1e-2, hermitian=True)
                    gamma += Jp.T @ (Lam @ a)
        else:
            base = np.array([X[3], X[4], 0.0])
            for obs in self.obstacles:
                for point, radius, sl in ((X[:3], 0.0, slice(0, 3)), (base, self.base_radius, slice(3, 5))):
                    pr = obs.distance_to_point(point, radius)
                    if 0.0 < pr.distance < rho0:
                        F_extra[sl] += self.firas.force(pr.distance, pr.gradient)[: sl.stop - sl.start]
        return gamma, F_extra, self.proximity.clearances(pairs)


def _nearest_base_pairs(pairs: Sequence, n_obstacles: int, rho0: float) -> list[tuple[int, np.ndarray, float]]:
    """Per obstacle within rho0 of the base's links: (obstacle, horizontal normal away from it, distance)."""
    best: dict[int, tuple[int, np.ndarray, float]] = {}
    for p in pairs:
        if p.joint == 1 and 0.0 < p.distance < rho0 and (p.obstacle not in best or p.distance < best[p.obstacle][2]):
            best[p.obstacle] = (p.obstacle, (p.robot_point - p.obstacle_point)[:2], p.distance)
    return list(best.values())


def _base_radius(robot: MobileManipulator) -> float:
    """Radius of the circle about the base point that holds the base's geometry (paper mode): the route's own measure."""
    return base_extent(robot).radius_L
