"""The potential-field torque law (section 4), corrected, for any robot and task list.

With the attraction F_d (eq. 12) and the repulsions F_oi (eq. 14) the paper
sets tau = Bbar^-1 (Mbarbar F_art + Vbarbar), which makes Xdd = F_art. The
corrected law adds Gbarbar (errata E13) and uses a damped least-squares inverse
of J near singularities:

    v'_task = J#(F_art - J' v)
    v'*     = v'_task + N v'_posture + v'_limits            (N = I - J# J; zero when J is square)
    tau*    = Bbar^-1 (Mbar v'* + Vbar + Gbar + Gamma_rep)
    tau     = the torque QP of :mod:`.limits` (tau* itself when within the effort limits)

Bbar = S^T B is the identity (each reduced velocity, wheels first, has its own actuator), so tau* is the
right-hand side itself. The controller orchestrates: Pinocchio gives X, J, J' v and the reduced dynamics,
coal the link-obstacle pairs, and the law's arithmetic is the compiled leaves of :mod:`.law` that the
compiled loop calls too (``tests/numpy_law.py`` is the numpy law they are held to).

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

**Limits** (``ControllerSettings.limits``, see :mod:`.limits`): joint-range barriers added to
v'*, and the torque QP on the URDF's effort limits. ``limits=None`` is the
paper's unlimited law.

Repulsion (``ControllerSettings.repulsion``):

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

Escape (``ControllerSettings.escape``, :mod:`.escape`): ``"circulation"`` adds a tangential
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
from ..geometry.footprint import base_extent
from ..geometry.obstacles import Obstacle
from ..geometry.proximity import RobotProximity
from ..numerics.linalg import dls_solve
from .escape import NO_DETOUR, Circulation, Detour
from .guided import NO_GUIDE, GuideTracker
from .law import (  # fmt: skip
    SENT,
    BaseSettings,
    Goal,
    InverseSettings,
    Law,
    Modes,
    PostureSettings,
    law_finish,
    law_step,
    law_workspace,
)
from .limits import NO_LIMITS, Limits
from .modes import Escape, Repulsion, RepulsionKind, TorqueLaw, resolve
from .potentials import NO_GOAL_SCALING, Attractive, Firas, GoalScaling, goal_influence, pair_push
from .tasks import PAPER_TASKS, ResolvedTasks, Task, task_error_into


@dataclass(frozen=True)
class DampedInverse:
    """Damped least-squares inverse with Nakamura's schedule (see the module doc).

    Attributes:
        epsilon: singular value below which damping starts (scaled J) [m].
        lambda_max: damping at sigma_min = 0 [m].
    """

    epsilon: float = 0.03
    lambda_max: float = 0.03

    def settings(self) -> InverseSettings:
        """The numbers as the compiled law reads them."""
        return InverseSettings(float(self.epsilon), float(self.lambda_max))

    def solve(self, J: np.ndarray, b: np.ndarray, col_scale: np.ndarray) -> tuple[np.ndarray, float, float]:
        """x = J# b for J (m, n), m <= n, with columns scaled by ``col_scale``; returns (x, sigma_min, lambda).

        :func:`mobman_pin.dynamics.linalg.dls_solve` (a Jacobi SVD), the solve the law's leaves make.
        """
        x, smin, lam = dls_solve(np.ascontiguousarray(J, dtype=float), np.ascontiguousarray(b, dtype=float),
                                 np.ascontiguousarray(col_scale, dtype=float), float(self.epsilon), float(self.lambda_max))  # fmt: skip
        return x, float(smin), float(lam)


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

    def settings(self) -> PostureSettings:
        """The gains as the compiled law reads them (q_ref travels in :class:`~.law.Goal`)."""
        return PostureSettings(float(self.kp), float(self.kv), float(self.wheel_damping))


@dataclass(frozen=True)
class ControllerSettings:
    """How the torque law is set up: every option of :class:`PotentialFieldController`, checked once here.

    Attributes:
        firas: the FIRAS repulsion (k0, rho0).
        repulsion: ``"whole-body"`` (default), ``"inertial"`` or ``"paper"``.
        law: ``"corrected"`` (default) or ``"printed"`` (omits Gbarbar).
        inverse: the singularity-robust inverse.
        tasks: the task list (default: the paper's X, :data:`~.tasks.PAPER_TASKS`).
        posture: the null-space posture task (used when J has fewer rows than nv).
        limits: joint-range barriers and the torque QP; None for the unlimited law.
        escape: ``"circulation"``, ``"detour"`` or ``"none"`` (:mod:`.escape`).
        dt: the control period the detour's timers count [s].
        goal_scaling: the repulsion scaled down near the goal (:class:`~.potentials.GoalScaling`); None: plain FIRAS.
        meshes: how mesh links enter the distances (:class:`~mobman_pin.geometry.proximity.RobotProximity`'s).
        goal_influence: each (obstacle, link) pair's influence capped at its distance at the goal configuration
            (:func:`~.potentials.goal_influence`), so that no obstacle holds the robot off a goal that is free; the guided
            planner asks for it. Off: every pair reaches rho0 (the paper's field).

    Raises:
        ScenarioError: a mode that is not one (``law='exact' is not a torque law; choose one of [...]``).
    """

    firas: Firas = Firas()
    repulsion: Repulsion = Repulsion.WHOLE_BODY
    law: TorqueLaw = TorqueLaw.CORRECTED
    inverse: DampedInverse = DampedInverse()
    tasks: tuple[Task, ...] = PAPER_TASKS
    posture: Posture = Posture()
    limits: Limits | None = None
    escape: Escape = Escape.NONE
    dt: float = 1e-3
    goal_scaling: GoalScaling | None = None
    meshes: str = "pieces"
    goal_influence: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "law", resolve(TorqueLaw, self.law, "law", "a torque law"))
        object.__setattr__(self, "repulsion", resolve(Repulsion, self.repulsion, "repulsion", "a repulsion model"))
        object.__setattr__(self, "escape", resolve(Escape, self.escape, "escape", "an escape method"))
        object.__setattr__(self, "tasks", tuple(self.tasks))


class PotentialFieldController:
    """The torque law of section 4 on a :class:`MobileManipulator` (see the module doc).

    Args:
        robot: the model.
        attractive: the goal X_d (as the task list's outputs) and the default gains kp, kv.
        obstacles: the obstacles (primitives and scans).
        settings: the law's options (:class:`ControllerSettings`).
        q_goal: the goal configuration (nq,): the posture's reference when ``settings.posture`` gives none, and the
            circulation's goal side; None: set later by :meth:`set_goal_configuration` (or none).
        guide: the guided planner's per-step goal (:class:`~.guided.GuideTracker`, such as
            :class:`mobman_pin.planner.guide.GuideState`): the base goal as a carrot along the route, then the
            parking phase; None: the field alone (with ``settings.escape``). It needs a base task.

    Raises:
        ScenarioError: X_d of the wrong size, a mode the task list cannot take (the paper's repulsion without the
            paper's tasks, an escape or a guide without a base task), a posture reference of the wrong size.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        attractive: Attractive,
        obstacles: Sequence[Obstacle] = (),
        settings: ControllerSettings = ControllerSettings(),
        *,
        q_goal: np.ndarray | None = None,
        guide: GuideTracker | None = None,
    ) -> None:
        if not isinstance(settings, ControllerSettings):
            raise ScenarioError(f"settings must be a ControllerSettings, got {type(settings).__name__} {settings!r}")
        law, repulsion, escape, posture, dt = settings.law, settings.repulsion, settings.escape, settings.posture, settings.dt
        self.settings = settings
        self.tasks = ResolvedTasks(robot, settings.tasks, attractive.kp, attractive.kv)
        if attractive.X_d.shape != (self.tasks.dim,):
            raise ScenarioError(
                f"X_d must have {self.tasks.dim} entries (the task rows {self.tasks.names()}), got {attractive.X_d.shape[0]}"
            )
        if repulsion is Repulsion.PAPER and not self.tasks.is_paper:
            raise ScenarioError("repulsion='paper' acts on the paper's outputs (A, then the base point); use repulsion='whole-body' with other tasks")
        self.robot, self.attractive, self.firas = robot, attractive, settings.firas
        self.repulsion_mode, self.law, self.inverse = repulsion, law, settings.inverse
        self.posture, self.limits, self.escape = posture, settings.limits, escape
        self.goal_scaling, self.guide, self.dt = settings.goal_scaling, guide, dt
        n_joints = robot.nv - 2
        if posture.q_ref is not None and np.shape(posture.q_ref) != (n_joints,):
            raise ScenarioError(f"Posture.q_ref must have {n_joints} entries (robot.joint_names), got {np.shape(posture.q_ref)}")
        self.redundant = self.tasks.dim < robot.nv
        self.proximity = RobotProximity(robot, obstacles, meshes=settings.meshes)  # meshes: RobotProximity's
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
        self._base_pairs: list[tuple[int, np.ndarray, float]] = []
        self._influence = np.full((len(self.obstacles), len(self.proximity.link_names)), float(self.firas.rho0))
        if q_goal is not None:
            self.set_goal_configuration(q_goal)

    @property
    def q_ref(self) -> np.ndarray:
        """The posture reference of the joints (n_joints,)."""
        return self.posture.q_ref if self.posture.q_ref is not None else self._q_ref

    def set_goal_configuration(self, q_goal: np.ndarray) -> None:
        """The posture reference (when none is given) and the circulation's goal side, from a goal configuration."""
        self._q_ref = np.asarray(q_goal, dtype=float)[3:].copy()
        self._goal_xy = np.asarray(q_goal, dtype=float)[:2].copy()
        if self.settings.goal_influence and self.obstacles:
            d = np.full(self._influence.shape, np.inf)
            for p in self.proximity.pairs(np.asarray(q_goal, dtype=float)):
                d[p.obstacle, p.link] = p.distance
            self._influence = goal_influence(self.firas.rho0, d)

    @property
    def influence(self) -> np.ndarray:
        """Each (obstacle, link) pair's influence distance (n_obstacles, n_links) [m]: rho0, or capped at the goal."""
        return self._influence

    _q_ref = np.zeros(0)
    _goal_xy: np.ndarray | None = None

    def law_arrays(self, dt: float | None = None) -> tuple[Law, Goal]:
        """The law's numbers as the compiled leaves read them: (:class:`~.law.Law`, :class:`~.law.Goal`).

        ``dt``: the control step the detour's timers count [s] (default: the controller's). Built afresh on each
        call, from the controller's settings as they are then (a test may set ``detour`` to None, a planner the
        route). The paper robot's closed forms are off (``modes.closed``): :func:`mobman_pin.engine.loop.pack`
        turns them on for its own tree.
        """
        robot, lim, d, g, gs = self.robot, self.limits, self.detour, self.guide, self.goal_scaling
        modes = Modes(int(RepulsionKind.of(self.repulsion_mode)), self.law is TorqueLaw.CORRECTED, lim is not None, d is not None,
                      g is not None, gs is not None, False)  # fmt: skip
        detour = (NO_DETOUR if d is None else d.settings())._replace(dt=float(self.dt if dt is None else dt))  # the timers count at dt
        p = np.zeros(1) if robot.params is None else np.asarray(robot.params.as_tuple(), dtype=float)
        tasks = self.tasks
        base_row = -1 if tasks.base_rows is None else tasks.base_rows.start
        law = Law(modes, self.inverse.settings(), self.firas.settings(self._influence.copy()), NO_LIMITS if lim is None else lim.settings(), detour,
                  self.posture.settings(), NO_GOAL_SCALING if gs is None else gs.settings(), NO_GUIDE if g is None else g.g,
                  BaseSettings(float(self.base_radius), float(robot.look_ahead)), p, tasks.bounds.copy(),
                  robot.effort_limit.astype(float), robot.joint_lower.astype(float), robot.joint_upper.astype(float),
                  robot.velocity_limit.astype(float), self._scale.copy(), np.array(tasks.frame_ids, dtype=np.int64), tasks.kinds.copy(),
                  base_row)  # fmt: skip
        n_joints = robot.nv - 2
        q_ref = np.asarray(self.q_ref if len(self.q_ref) == n_joints else np.zeros(n_joints), dtype=float).copy()
        q_goal = np.zeros(robot.nq) if g is None else g.q_goal.copy()
        path = np.zeros((2, 3)) if g is None else g.path.copy()
        goal = Goal(self.attractive.X_d.astype(float), tasks.kp.copy(), tasks.kv.copy(), q_ref, q_goal, path)
        return law, goal

    def _law(self) -> tuple[Law, Goal]:
        """:meth:`law_arrays`, built again only when the detour, the guide or the goal configuration was replaced.

        Built on every call, they cost 7 us of the reference engine's 200 us step (the paper robot).
        """
        key = (self.detour, self.guide, self._q_ref, self._goal_xy)
        cached = self._law_cache
        if cached is None or any(a is not b for a, b in zip(cached[0], key, strict=True)):
            cached = self._law_cache = (key, *self.law_arrays())
        return cached[1], cached[2]

    _law_cache: tuple[tuple, Law, Goal] | None = None

    def __call__(self, q: np.ndarray, v: np.ndarray) -> ControlOutput:
        """The torque at state (q, v) (unchecked: the simulation's hot path).

        Pinocchio gives the task kinematics and the reduced dynamics, coal the pairs (:meth:`repulsion`); the
        guide and the detour take their step; the law itself is :func:`~.law.law_step` and (when it leaves a rest)
        :func:`~.law.law_finish`: the one step the compiled loop takes too. The SVD starts cold on each call.
        """
        robot = self.robot
        nv = robot.nv
        X, J, Jdv, _ = self.tasks.kinematics(q, v)  # also sets the joint placements and Jacobians
        X, J, Jdv = np.ascontiguousarray(X), np.ascontiguousarray(J), np.ascontiguousarray(Jdv)
        q, v = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(v, dtype=float)
        rd = robot.reduced_dynamics_unchecked(q, v)
        Mbar, Vbar, Gbar = np.ascontiguousarray(rd.Mbar), np.ascontiguousarray(rd.Vbar), np.ascontiguousarray(rd.Gbar)
        gamma, F_extra, clearance = self.repulsion(q, X, Mbar)
        law, goal = self._law()
        m = X.shape[0]
        ws = law_workspace(m, nv)
        task_error_into(X, goal.X_d, law.kinds, law.bounds, ws.rot, ws.e)  # law_front shifts it in place
        err = math.sqrt(float(ws.e @ ws.e))  # |X - X_d| of the real goal: the goal scaling's and the detour's input
        if self.goal_scaling is not None:  # fade_push's scaling, without a compiled call's typing of the law from Python
            s = self.goal_scaling.scale(err)
            gamma, F_extra = s * gamma, s * F_extra
        shift, park = np.zeros(4), None
        sl = self._base_rows
        if self.guide is not None and sl is not None:
            shift, park = self.guide.step(q, X[sl], goal.X_d[sl], robot.look_ahead)
            if self.guide.new_route(q) is not None:  # L left the route's tube: a new route from here, at this step
                shift, park = self.guide.step(q, X[sl], goal.X_d[sl], robot.look_ahead)
        elif self.detour is not None and sl is not None:
            offset = self.detour.update(err, X[sl], goal.X_d[sl], self._base_pairs if self.obstacles else [])
            shift[0:2] = shift[2:4] = offset  # every position task's goal moves with the base's: the arm does not stretch
        if self.circulation is not None and sl is not None and self.obstacles and self.repulsion_mode is not Repulsion.WHOLE_BODY:
            F_extra[sl] += self._circulation(ws.e[sl] - shift[:2])
        Xdot, tau, tau_star = np.empty(m), np.empty(nv), np.empty(nv)
        state, kin, dyn, torques, push = (q, v), (J, Jdv, Xdot), (Mbar, Vbar, Gbar), (tau, tau_star), (gamma, F_extra)
        status, smin, lam = law_step(state, (X, J, Jdv), kin, dyn, torques, push, (shift, np.zeros(3) if park is None else park), goal,
                                     law, np.eye(m), ws)  # fmt: skip
        if status != SENT:  # the joints the limits hold, the torque QP
            smin, lam = law_finish(status, smin, lam, state, kin, dyn, torques, push, law, ws)
        return ControlOutput(tau, X, Xdot, clearance, float(smin), float(lam), tau_star)

    def _circulation(self, e_b: np.ndarray) -> np.ndarray:
        """The circulation's share of the base point's acceleration (2,) [m/s^2] (:mod:`.escape`); ``e_b``: its shifted error."""
        sl = self._base_rows
        assert sl is not None and self.circulation is not None
        kp, kv = float(self.tasks.kp[sl.start]), float(self.tasks.kv[sl.start])
        speed = np.inf if self.limits is None else self.limits.task_speed
        gain = kv if kv > 0.0 else kp
        v_goal = min(float(np.linalg.norm(e_b)) * (kp / kv if kv > 0.0 else 1.0), speed)
        to_goal = -e_b
        out = np.zeros(2)
        for obstacle, normal, distance in self._base_pairs:
            out += gain * self.circulation.velocity(obstacle, normal, distance, self.firas.rho0, to_goal, v_goal)
        return out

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
            k0 = self.firas.k0
            influence = self._influence
            for p in pairs:
                r = p.robot_point
                d = r - p.obstacle_point
                push = pair_push(float(p.distance), float(d[0]), float(d[1]), float(d[2]), k0, float(influence[p.obstacle, p.link]))
                if push != 0.0:
                    f = push * d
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
                d = p.robot_point - p.obstacle_point
                push = pair_push(float(p.distance), float(d[0]), float(d[1]), float(d[2]), self.firas.k0, float(self._influence[p.obstacle, p.link]))
                if push != 0.0:
                    a = push * d  # [m/s^2]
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
