"""Compiled closed forms (numba): the reduced dynamics, the torque law and RK4 without Python glue.

The generated closed forms (``closed_form/_generated.py``) are plain Python
with ``math`` and ``numpy``; here numba compiles them together with the
projection through S(q), the damped least-squares torque law of
:mod:`mobman_pin.planning.control` and the RK4 step, so that one call does what
the Pinocchio path does in a dozen. It is the paper robot only (the closed
forms are), with the corrected forms.

Import needs numba (``pip install 'mobman-pin[fast]'``); the first call of each
function compiles it (a few seconds, cached on disk afterwards).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .exceptions import DependencyError, InputError
from .planning.control import ControlOutput, PotentialFieldController

try:
    import numba as nb
except ImportError as exc:  # pragma: no cover
    raise DependencyError("the compiled path needs numba: pip install 'mobman-pin[fast]' (or pip install numba)") from exc

from .closed_form import _generated as gen
from .compiled_law import (
    C_CORRECTED,
    C_EPS,
    C_LMAX,
    N_CONSTANTS,
    law_free,
    law_front,
    law_workspace,
)
from .kernels import cholesky_solve_into, leaf, task_space_terms
from .params import PARAM_INDEX

_M_W = PARAM_INDEX["m_w"]
_NO_BOUNDS = np.array([0, 5], dtype=np.int64)  # the law's task rows as one task (unused by the unlimited law)
_NO_LIMITS = np.full(5, np.inf)  # no effort, range or speed limits (unused by the unlimited law)

_jit = nb.njit(cache=True, fastmath=False)
_leaf = leaf  # allocation-free kernels, without reference counting

mass_matrix = _jit(gen.mass_matrix_corrected)
coriolis = _jit(gen.coriolis_corrected)
gravity = _jit(gen.gravity_corrected)
kinetic_energy = _jit(gen.kinetic_energy_corrected)
potential_energy = _leaf(gen.potential_energy)
output = _jit(gen.output_corrected)
output_jacobian_q = _jit(gen.output_jacobian_q_corrected)
output_jacobian_q_dot = _jit(gen.output_jacobian_q_dot_corrected)
#: eq. 7's (Mbar, Vbar, Gbar) written into arrays: the generated reduced form (x, y, phi drop out)
reduced_into = _leaf(gen.reduced_into_corrected)
#: (X, J, Jdot v) written into arrays: the generated reduced form
kinematics_into = _leaf(gen.kinematics_into_corrected)


@_jit
def qdot(q, v, R, D):
    """q' = S(q) v (eq. 3), (6,), without forming S (allocating :func:`qdot_into`)."""
    out = np.empty(6)
    qdot_into(q, v, R, D, out)
    return out


@_jit
def reduced(q, v, p):
    """Eq. 7 at (q, v): (Mbar, Vbar, Gbar); Bbar = S^T B is the identity (allocating :func:`reduced_into`)."""
    Mbar, Vbar, Gbar = np.empty((5, 5)), np.empty(5), np.empty(5)
    reduced_into(q, v, p, Mbar, Vbar, Gbar)
    return Mbar, Vbar, Gbar


@_leaf
def accel_from(Mbar, Vbar, Gbar, tau, L, out):
    """v' = Mbar^-1 (tau - Vbar - Gbar) into out (5,), L scratch (5, 5)."""
    for i in range(5):
        out[i] = tau[i] - Vbar[i] - Gbar[i]
    cholesky_solve_into(Mbar, out, L, out)


@_jit
def forward_dynamics(q, v, tau, p):
    """v' from eq. 7, (5,) (Mbar is symmetric positive definite: Cholesky)."""
    Mbar, Vbar, Gbar = reduced(q, v, p)
    out = np.empty(5)
    accel_from(Mbar, Vbar, Gbar, tau, np.empty((5, 5)), out)
    return out


@_jit
def rk4_workspace():
    """Scratch of :func:`rk4_into`: stage rates (4, 6) and (4, 5), a stage's state, Mbar, Vbar, Gbar, the factor."""
    return np.empty((4, 6)), np.empty((4, 5)), np.empty(6), np.empty(5), np.empty((5, 5)), np.empty(5), np.empty(5), np.empty((5, 5))


@_leaf
def qdot_into(q, v, R, D, out):
    """q' = S(q) v (eq. 3) into out (6,)."""
    rim = 0.5 * R * (v[0] + v[1])
    out[0], out[1], out[2] = rim * math.cos(q[2]), rim * math.sin(q[2]), 0.5 * R / D * (v[0] - v[1])
    out[3], out[4], out[5] = v[2], v[3], v[4]


@_leaf
def rk4_into(q, v, tau, dt, p, a1, ws, q_next, v_next, v_int):
    """One RK4 step of q' = S v, v' = forward dynamics, tau held, without allocating.

    ``a1`` (5,): v' at (q, v) (the law has Mbar, Vbar, Gbar there: :func:`accel_from`); ``ws``:
    :func:`rk4_workspace`. Writes q_next (6,), v_next (5,) and the integral of v over the step (5,).
    """
    kq, kv, qs, vs, Mbar, Vbar, Gbar, L = ws
    R, D = p[0], p[1]
    qdot_into(q, v, R, D, kq[0])
    for i in range(5):
        kv[0, i] = a1[i]
    for s in range(1, 4):
        h = dt if s == 3 else 0.5 * dt
        for i in range(6):
            qs[i] = q[i] + h * kq[s - 1, i]
        for i in range(5):
            vs[i] = v[i] + h * kv[s - 1, i]
        qdot_into(qs, vs, R, D, kq[s])
        reduced_into(qs, vs, p, Mbar, Vbar, Gbar)
        accel_from(Mbar, Vbar, Gbar, tau, L, kv[s])
    w = dt / 6.0
    for i in range(6):
        q_next[i] = q[i] + w * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
    for i in range(5):
        v_next[i] = v[i] + w * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])
        # the stages' v are v + (dt/2) k1, v + (dt/2) k2, v + dt k3: their weighted sum, without keeping them
        v_int[i] = w * (6.0 * v[i] + dt * (kv[0, i] + kv[1, i] + kv[2, i]))


@_jit
def rk4_step(q, v, tau, dt, p):
    """One RK4 step of q' = S v, v' = forward dynamics, tau held: (q_next, v_next, integral of v)."""
    ws = rk4_workspace()
    Mbar, Vbar, Gbar, L = ws[4], ws[5], ws[6], ws[7]
    a1 = np.empty(5)
    reduced_into(q, v, p, Mbar, Vbar, Gbar)
    accel_from(Mbar, Vbar, Gbar, tau, L, a1)
    qn, vn, vi = np.empty(6), np.empty(5), np.empty(5)
    rk4_into(q, v, tau, dt, p, a1, ws, qn, vn, vi)
    return qn, vn, vi


@_jit
def kinematics(q, v, p, L):
    """(X, J, Jdot v) at (q, v): eq. 4-5 with the look-ahead L, J = dX/dq S (allocating :func:`kinematics_into`)."""
    X, J, Jdv = np.empty(5), np.empty((5, 5)), np.empty(5)
    kinematics_into(q, v, p, L, X, J, Jdv)
    return X, J, Jdv


@_jit
def law_constants(epsilon, lambda_max, with_gravity):
    """The law's constants ``c`` (:mod:`mobman_pin.compiled_law`'s slots) of the unlimited law without obstacles."""
    c = np.zeros(N_CONSTANTS)
    c[C_EPS], c[C_LMAX], c[C_CORRECTED] = epsilon, lambda_max, 1.0 if with_gravity else 0.0
    return c


@_jit
def torque_law(q, v, gamma, F_extra, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity, V_svd):
    """tau = Mbar J#(F_art - Jdot v) + Vbar + Gbar + gamma (see planning/control.py): the unlimited law.

    ``gamma`` (5,) is the whole-body repulsion in the reduced space [N m];
    ``F_extra`` (5,) is added to F_art (the paper's repulsion on X); kp, kv scalars or (5,);
    ``V_svd`` (5, 5): the SVD's warm start (the last call's right singular vectors; updated).
    Returns (tau, X, Xdot, sigma_min, lambda). :func:`mobman_pin.compiled_law.law_front` and
    :func:`~mobman_pin.compiled_law.law_free`, as the whole-run loop calls them.
    """
    X, J, Jdv = kinematics(q, v, p, L)
    Mbar, Vbar, Gbar = reduced(q, v, p)
    kpa, kva = np.empty(5), np.empty(5)
    kpa[:] = kp
    kva[:] = kv
    tau, tau_star, Xdot = np.empty(5), np.empty(5), np.empty(5)
    ws = law_workspace()
    c = law_constants(epsilon, lambda_max, with_gravity)
    law_front(q, v, X, J, Jdv, F_extra, np.zeros(2), X_d, kpa, kva, _NO_BOUNDS, c, p, _NO_LIMITS, _NO_LIMITS, _NO_LIMITS, Xdot, ws)
    _, smin, lam = law_free(J, Mbar, Vbar, Gbar, gamma, c, _NO_LIMITS, tau, tau_star, V_svd, ws)
    return tau, X, Xdot, smin, lam


@_jit
def task_space(q, v, p, L):
    """Eq. 8 (corrected): (M, V, G) = (Mbar J^-1, Vbar - Mbar J^-1 Jdot v, Gbar); B is the identity."""
    Mbar, Vbar, Gbar = reduced(q, v, p)
    _, J, Jdv = kinematics(q, v, p, L)
    M, V = task_space_terms(Mbar, Vbar, J, Jdv)
    return M, V, Gbar


@nb.njit(cache=True, parallel=True)
def forward_dynamics_batch(Q, V, T, p):
    """v' for N states at once, (N, 5), over every core (numba prange)."""
    out = np.empty((Q.shape[0], 5))
    for i in nb.prange(Q.shape[0]):
        out[i] = forward_dynamics(Q[i], V[i], T[i], p)
    return out


@_jit
def energy(q, v, p):
    """T + U [J] at qdot = S v, the wheels' spin included."""
    qd = qdot(q, v, p[0], p[1])
    spin = 0.5 * p[_M_W] * p[0] * p[0]
    return kinetic_energy(q, qd, p) + 0.5 * spin * (v[0] * v[0] + v[1] * v[1]) + potential_energy(q, p)


@_leaf
def energy_from(Mbar, q, v, p):
    """T + U [J] with T = v^T Mbar v / 2 (Mbar at q, the wheels' spin in it): :func:`energy` when Mbar is at hand."""
    t = 0.0
    for i in range(5):
        for j in range(5):
            t += v[i] * Mbar[i, j] * v[j]
    return 0.5 * t + potential_energy(q, p)


@_leaf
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


@_jit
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
    zero, shift = np.zeros(5), np.zeros(2)
    kpa, kva = np.empty(5), np.empty(5)
    kpa[:] = kp
    kva[:] = kv
    c = law_constants(epsilon, lambda_max, with_gravity)
    X, J, Jdv = np.empty(5), np.empty((5, 5)), np.empty(5)
    Mbar, Vbar, Gbar, a1 = np.empty((5, 5)), np.empty(5), np.empty(5), np.empty(5)
    tau, tau_star, Xdot = np.empty(5), np.empty(5), np.empty(5)
    V_svd, ws, rk = np.eye(5), law_workspace(), rk4_workspace()
    q, v = q0.copy(), v0.copy()
    q_next, v_next, v_int = np.empty(6), np.empty(5), np.empty(5)
    for k in range(n_steps + 1):
        kinematics_into(q, v, p, L, X, J, Jdv)
        reduced_into(q, v, p, Mbar, Vbar, Gbar)
        law_front(q, v, X, J, Jdv, zero, shift, X_d, kpa, kva, _NO_BOUNDS, c, p, _NO_LIMITS, _NO_LIMITS, _NO_LIMITS, Xdot, ws)
        _, smin, _ = law_free(J, Mbar, Vbar, Gbar, zero, c, _NO_LIMITS, tau, tau_star, V_svd, ws)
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


@nb.njit(cache=True, parallel=True)
def rollout_batch(Q0, V0, n_steps, dt, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity):
    """Many obstacle-free rollouts at once, one per row of Q0/V0/X_d/kp/kv, over every core.

    Returns the final (q, v) of each, (N, 6) and (N, 5).
    """
    N = Q0.shape[0]
    q_end = np.empty((N, 6))
    v_end = np.empty((N, 5))
    for i in nb.prange(N):
        q, v, tau, X, Xdot, s, e = rollout(Q0[i], V0[i], n_steps, dt, X_d[i], kp[i], kv[i], epsilon, lambda_max, L, p, with_gravity)
        q_end[i] = q[-1]
        v_end[i] = v[-1]
    return q_end, v_end


# ---------------------------------------------------------------- the compiled engine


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
        self._V = np.eye(5)  # the SVD's warm start: calls along a run are a step apart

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
            self.law == "corrected", self._V,
        )  # fmt: skip
        return ControlOutput(tau, X, Xdot, clearance, float(smin), float(lam))


class CompiledEngine:
    """RK4 step and energy from the compiled closed forms (for :func:`mobman_pin.simulation.simulate`)."""

    def __init__(self, robot) -> None:
        self.p = _check_paper_robot(robot)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One RK4 step of dt [s] with tau held: (q, v, the integral of v over the step)."""
        return rk4_step(q, v, tau, dt, self.p)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J]."""
        return float(energy(q, v, self.p))
