"""The paper robot's obstacle-free law and rollouts, compiled: references and benchmarks, not the package's engine.

The package's compiled engine is the whole run with obstacles
(:mod:`mobman_pin.engine.loop`). This module holds what the tests and the
benchmarks use beside it, built from the engine's public kernels:

* :func:`torque_law`: the unlimited law at one state (``law_front`` + ``law_free``, as the loop calls them);
* :func:`rollout` and :func:`rollout_batch`: whole obstacle-free runs, one or many at once;
* :class:`CompiledController` and :class:`CompiledEngine`: the compiled law and RK4 behind the
  reference engine's interfaces (:func:`mobman_pin.sim.simulate`), and :func:`compiled_controller`.

``tests/test_fast.py`` holds each to the Pinocchio path; ``bench_rollout.py`` times them.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from mobman_pin import InputError, MobileManipulator, Scenario
from mobman_pin.control import (
    Attractive,
    ControllerSettings,
    ControlOutput,
    Firas,
    PotentialFieldController,
)
from mobman_pin.control.escape import NO_DETOUR
from mobman_pin.control.law import (
    BaseSettings,
    Goal,
    InverseSettings,
    Law,
    Modes,
    PostureSettings,
    law_free,
    law_front,
    law_workspace,
)
from mobman_pin.control.limits import NO_LIMITS
from mobman_pin.control.modes import RepulsionKind, TorqueLaw
from mobman_pin.control.potentials import NO_GOAL_SCALING, FirasSettings
from mobman_pin.control.tasks import KIND_BASE, KIND_POSITION, ResolvedTasks, task_error_into
from mobman_pin.dynamics.robots import home
from mobman_pin.engine.closed_forms import (
    accel_from,
    energy,
    energy_from,
    kinematics,
    kinematics_into,
    output,
    reduced,
    reduced_into,
    rk4_into,
    rk4_step,
    rk4_workspace,
)
from mobman_pin.jit import jit, leaf, parallel, prange
from mobman_pin.pipeline import goal_output
from mobman_pin.planner.guide import Guide

_BOUNDS = np.array([0, 3, 5], dtype=np.int64)  # the paper's tasks' rows: A, then the base point
_KINDS = np.array([KIND_POSITION, KIND_BASE], dtype=np.int64)
_NO_LIMITS = np.full(5, np.inf)  # no effort, range or speed limits (unused by the unlimited law)
_NO_JOINT_LIMITS = np.full(3, np.inf)
_FRAMES = np.zeros(2, dtype=np.int64)  # the tree's frames (unused: the closed forms)
_NO_POSTURE = np.zeros(3)  # the posture's reference (unused: J is square)
_NO_GOAL, _NO_PATH = np.zeros(6), np.zeros((2, 3))  # the guided planner's goal and route (unused: the field alone)
_NO_GUIDE = Guide().settings()  # its settings (unused)
_NO_FIRAS = FirasSettings(0.0, 1.0, np.zeros((0, 0)))  # the whole-body repulsion arrives as gamma (unused)
_NO_POSTURE_GAINS = PostureSettings(0.0, 0.0, 0.0)  # unused: J is square
_BASE = BaseSettings(0.0, 0.0)  # unused: the closed forms take L as an argument
_WHOLE_BODY = int(RepulsionKind.WHOLE_BODY)  # numba takes no int() of an IntEnum member


@jit
def paper_law(p, epsilon, lambda_max, with_gravity):
    """The unlimited law's :class:`~mobman_pin.control.law.Law` of the paper robot without obstacles (p: its parameters)."""
    scale = np.ones(5)
    scale[0], scale[1] = 1.0 / p[0], 1.0 / p[0]  # the wheel columns as rim speed
    modes = Modes(_WHOLE_BODY, with_gravity, False, False, False, False, False)
    return Law(modes, InverseSettings(epsilon, lambda_max), _NO_FIRAS, NO_LIMITS, NO_DETOUR, _NO_POSTURE_GAINS, NO_GOAL_SCALING,
               _NO_GUIDE, _BASE, p, _BOUNDS, _NO_LIMITS, _NO_JOINT_LIMITS, _NO_JOINT_LIMITS, _NO_JOINT_LIMITS, scale, _FRAMES, _KINDS, 3)  # fmt: skip


@jit
def torque_law(q, v, gamma, F_extra, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity, U_svd):
    """tau = Mbar J#(F_art - Jdot v) + Vbar + Gbar + gamma (see planning/control.py): the unlimited law.

    ``gamma`` (5,) is the whole-body repulsion in the reduced space [N m];
    ``F_extra`` (5,) is added to F_art (the paper's repulsion on X); kp, kv scalars or (5,);
    ``U_svd`` (5, 5): the SVD's warm start (the last call's left singular vectors; updated).
    Returns (tau, X, Xdot, sigma_min, lambda). :func:`mobman_pin.control.law.law_front` and
    :func:`~mobman_pin.control.law.law_free`, as the whole-run loop calls them.
    """
    X, J, Jdv = kinematics(q, v, p, L)
    Mbar, Vbar, Gbar = reduced(q, v, p)
    kpa, kva = np.empty(5), np.empty(5)
    kpa[:] = kp
    kva[:] = kv
    tau, tau_star, Xdot = np.empty(5), np.empty(5), np.empty(5)
    ws = law_workspace(5, 5)
    law = paper_law(p, float(epsilon), float(lambda_max), bool(with_gravity))
    task_error_into(X, X_d, law.kinds, law.bounds, ws.rot, ws.e)
    law_front(q, v, (X, J, Jdv), F_extra, np.zeros(4), Goal(X_d, kpa, kva, _NO_POSTURE, _NO_GOAL, _NO_PATH), law, Xdot, ws)
    _, smin, lam = law_free(J, Mbar, Vbar, Gbar, gamma, v, law, tau, tau_star, U_svd, ws)
    return tau, X, Xdot, smin, lam


@leaf
def _record(k, q, v, tau, X, Xdot, q_rec, v_rec, tau_rec, X_rec, Xd_rec):
    """Row k of :func:`rollout`'s records; whether q, v and tau are finite."""
    finite = True
    for i in range(6):
        q_rec[k, i] = q[i]
        finite = finite and math.isfinite(q[i])
    for i in range(5):
        v_rec[k, i], tau_rec[k, i], X_rec[k, i], Xd_rec[k, i] = v[i], tau[i], X[i], Xdot[i]
        finite = finite and math.isfinite(v[i]) and math.isfinite(tau[i])
    return finite


@jit
def rollout(q0, v0, n_steps, dt, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity):
    """A whole obstacle-free run of :func:`torque_law` and RK4 in one compiled loop, allocating nothing per step.

    Records t, q, v, tau, X, Xdot, sigma_min, energy; the SVD warm-started from step to step (as a
    :class:`CompiledController` does).
    """
    q_rec = np.empty((n_steps + 1, 6))
    v_rec = np.empty((n_steps + 1, 5))
    tau_rec = np.empty((n_steps + 1, 5))
    X_rec = np.empty((n_steps + 1, 5))
    Xd_rec = np.empty((n_steps + 1, 5))
    s_rec = np.empty(n_steps + 1)
    e_rec = np.empty(n_steps + 1)
    zero, shift = np.zeros(5), np.zeros(4)
    kpa, kva = np.empty(5), np.empty(5)
    kpa[:] = kp
    kva[:] = kv
    law = paper_law(p, float(epsilon), float(lambda_max), bool(with_gravity))
    X, J, Jdv = np.empty(5), np.empty((5, 5)), np.empty(5)
    Mbar, Vbar, Gbar, a1 = np.empty((5, 5)), np.empty(5), np.empty(5), np.empty(5)
    tau, tau_star, Xdot = np.empty(5), np.empty(5), np.empty(5)
    U_svd, ws, rk = np.eye(5), law_workspace(5, 5), rk4_workspace()
    q, v = q0.copy(), v0.copy()
    q_next, v_next, v_int = np.empty(6), np.empty(5), np.empty(5)
    for k in range(n_steps + 1):
        kinematics_into(q, v, p, L, X, J, Jdv)
        reduced_into(q, v, p, Mbar, Vbar, Gbar)
        task_error_into(X, X_d, law.kinds, law.bounds, ws.rot, ws.e)
        law_front(q, v, (X, J, Jdv), zero, shift, Goal(X_d, kpa, kva, _NO_POSTURE, _NO_GOAL, _NO_PATH), law, Xdot, ws)
        _, smin, _ = law_free(J, Mbar, Vbar, Gbar, zero, v, law, tau, tau_star, U_svd, ws)
        s_rec[k] = smin
        e_rec[k] = energy_from(Mbar, q, v, p)
        if not _record(k, q, v, tau, X, Xdot, q_rec, v_rec, tau_rec, X_rec, Xd_rec):
            return q_rec[: k + 1], v_rec[: k + 1], tau_rec[: k + 1], X_rec[: k + 1], Xd_rec[: k + 1], s_rec[: k + 1], e_rec[: k + 1]
        if k < n_steps:
            accel_from(Mbar, Vbar, Gbar, tau, rk[7], a1)
            rk4_into(q, v, tau, dt, p, a1, rk, q_next, v_next, v_int)
            q[:] = q_next
            v[:] = v_next
    return q_rec, v_rec, tau_rec, X_rec, Xd_rec, s_rec, e_rec


@parallel
def rollout_batch(Q0, V0, n_steps, dt, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity):
    """Many obstacle-free rollouts at once, one per row of Q0/V0/X_d/kp/kv, over every core.

    Returns the final (q, v) of each, (N, 6) and (N, 5).
    """
    N = Q0.shape[0]
    q_end = np.empty((N, 6))
    v_end = np.empty((N, 5))
    for i in prange(N):
        q, v, tau, X, Xdot, s, e = rollout(Q0[i], V0[i], n_steps, dt, X_d[i], kp[i], kv[i], epsilon, lambda_max, L, p, with_gravity)
        q_end[i] = q[-1]
        v_end[i] = v[-1]
    return q_end, v_end


def _check_paper_robot(robot) -> tuple:
    if robot.params is None:
        raise InputError(
            "the compiled engine holds the paper robot's closed forms only; build the robot with "
            "MobileManipulator.from_params, or use engine='pinocchio' for any robot"
        )
    return robot.params.as_tuple()


class CompiledController(PotentialFieldController):
    """The same torque law as :class:`PotentialFieldController`, compiled.

    The obstacles' share (coal distances, whole-body Jacobians) is computed as
    in the Pinocchio path and passed in; the rest is one compiled call.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.p = _check_paper_robot(self.robot)
        self._zero = np.zeros(self.robot.nv)
        self._none = np.zeros(0)
        self._U = np.eye(5)  # the SVD's warm start (the task rows' U): calls along a run are a step apart

    def __call__(self, q: np.ndarray, v: np.ndarray) -> ControlOutput:
        """The torque law at (q, v), as :meth:`PotentialFieldController.__call__`."""
        robot = self.robot
        if self.obstacles:
            # placements and Jacobians for the repulsion
            pin.computeJointJacobians(robot.model, robot.data, robot.model_configuration(q))
            X = output(q, self.p, robot.look_ahead)
            gamma, F_extra, clearance = self.repulsion(q, X)
        else:
            gamma, F_extra, clearance = self._zero, self._zero, self._none
        att, inv = self.attractive, self.inverse
        tau, X, Xdot, smin, lam = torque_law(
            q, v, gamma, F_extra, att.X_d, att.kp, att.kv, inv.epsilon, inv.lambda_max, robot.look_ahead, self.p,
            self.law == "corrected", self._U,
        )  # fmt: skip
        return ControlOutput(tau, X, Xdot, clearance, float(smin), float(lam))


class CompiledEngine:
    """RK4 step and energy from the compiled closed forms (for :func:`mobman_pin.sim.simulate`)."""

    def __init__(self, robot) -> None:
        self.p = _check_paper_robot(robot)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One RK4 step of dt [s] with tau held: (q, v, the integral of v over the step)."""
        return rk4_step(q, v, tau, dt, self.p)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J]."""
        return float(energy(q, v, self.p))


def compiled_controller(robot: MobileManipulator, scenario: Scenario, law: str = "corrected") -> CompiledController:
    """The scenario's unlimited law without escape, compiled (as ``build_controller(compiled=True)`` built it)."""
    tasks = ResolvedTasks(robot, scenario.tasks, scenario.kp, scenario.kv)
    X_d = goal_output(robot, scenario, tasks)
    settings = ControllerSettings(firas=Firas(scenario.k0, scenario.rho0), repulsion=scenario.repulsion, law=TorqueLaw(law))
    return CompiledController(robot, Attractive(X_d, scenario.kp, scenario.kv), scenario.obstacles, settings,
                              q_goal=scenario.q_goal if scenario.q_goal is not None else home(robot))
