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

import numpy as np
import pinocchio as pin

from .exceptions import DependencyError, InputError
from .planning.control import ControlOutput, PotentialFieldController

try:
    import numba as nb
except ImportError as exc:  # pragma: no cover
    raise DependencyError("the compiled path needs numba: pip install 'mobman-pin[fast]' (or pip install numba)") from exc

from .closed_form import _generated as gen
from .kernels import dls_solve, spd_solve
from .params import PARAM_INDEX

_M_W = PARAM_INDEX["m_w"]

_jit = nb.njit(cache=True, fastmath=False)

mass_matrix = _jit(gen.mass_matrix_corrected)
coriolis = _jit(gen.coriolis_corrected)
gravity = _jit(gen.gravity_corrected)
kinetic_energy = _jit(gen.kinetic_energy_corrected)
potential_energy = _jit(gen.potential_energy)
output = _jit(gen.output_corrected)
output_jacobian_q = _jit(gen.output_jacobian_q_corrected)
output_jacobian_q_dot = _jit(gen.output_jacobian_q_dot_corrected)


@_jit
def _project(M, h, c, s, R, D):
    """S^T M S and S^T h without forming S: the wheel columns are a (c, s, +-k) mix of x, y, phi."""
    a = 0.5 * R
    k = 0.5 * R / D
    # the two wheel columns of S in the (x, y, phi) block: (a c, a s, +k) and (a c, a s, -k)
    u = np.empty((6, 2))
    for j in range(6):
        common = a * (c * M[0, j] + s * M[1, j])
        u[j, 0] = common + k * M[2, j]
        u[j, 1] = common - k * M[2, j]
    Mbar = np.empty((5, 5))
    for i in range(2):
        for j in range(2):
            Mbar[i, j] = a * (c * u[0, j] + s * u[1, j]) + (k if i == 0 else -k) * u[2, j]
        for j in range(3):
            Mbar[i, 2 + j] = u[3 + j, i]
            Mbar[2 + j, i] = u[3 + j, i]
    for i in range(3):
        for j in range(3):
            Mbar[2 + i, 2 + j] = M[3 + i, 3 + j]
    hbar = np.empty(5)
    common = a * (c * h[0] + s * h[1])
    hbar[0] = common + k * h[2]
    hbar[1] = common - k * h[2]
    hbar[2:] = h[3:]
    return Mbar, hbar


@_jit
def qdot(q, v, R, D):
    """q' = S(q) v (eq. 3), (6,), without forming S."""
    c, s = np.cos(q[2]), np.sin(q[2])
    rim = 0.5 * R * (v[0] + v[1])
    out = np.empty(6)
    out[0], out[1], out[2] = rim * c, rim * s, 0.5 * R / D * (v[0] - v[1])
    out[3], out[4], out[5] = v[2], v[3], v[4]
    return out


@_jit
def matvec(A, x):
    """A x for small dense A (a loop: numba's ``@`` calls BLAS, whose call costs more than these products)."""
    m, n = A.shape
    out = np.empty(m)
    for i in range(m):
        t = 0.0
        for j in range(n):
            t += A[i, j] * x[j]
        out[i] = t
    return out


@_jit
def reduced(q, v, p):
    """Eq. 7 at (q, v): (Mbar, Vbar, Gbar); Bbar = S^T B is the identity."""
    R, D = p[0], p[1]
    c, s = np.cos(q[2]), np.sin(q[2])
    a, k = 0.5 * R, 0.5 * R / D
    rim = a * (v[0] + v[1])
    phid = k * (v[0] - v[1])
    qd = np.empty(6)
    qd[0], qd[1], qd[2], qd[3], qd[4], qd[5] = rim * c, rim * s, phid, v[2], v[3], v[4]
    M = mass_matrix(q, p)
    # Sdot v: only x and y vary, with phi
    sd0, sd1 = -rim * s * phid, rim * c * phid
    Vp = coriolis(q, qd, p)
    for i in range(6):
        Vp[i] += M[i, 0] * sd0 + M[i, 1] * sd1
    Mbar, Vbar = _project(M, Vp, c, s, R, D)
    spin = 0.5 * p[_M_W] * R * R  # each wheel's spin inertia, on its own rate only
    Mbar[0, 0] += spin
    Mbar[1, 1] += spin
    G = gravity(q, p)
    Gbar = np.empty(5)
    common = a * (c * G[0] + s * G[1])
    Gbar[0], Gbar[1] = common + k * G[2], common - k * G[2]
    Gbar[2], Gbar[3], Gbar[4] = G[3], G[4], G[5]
    return Mbar, Vbar, Gbar


@_jit
def forward_dynamics(q, v, tau, p):
    """v' from eq. 7, (5,) (Mbar is symmetric positive definite: Cholesky)."""
    Mbar, Vbar, Gbar = reduced(q, v, p)
    return spd_solve(Mbar, tau - Vbar - Gbar)


@_jit
def ahead(x, h, k):
    """x + h k, elementwise (an RK4 stage's state)."""
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]
    return out


@_jit
def rk4_step(q, v, tau, dt, p):
    """One RK4 step of q' = S v, v' = forward dynamics, tau held: (q_next, v_next, integral of v)."""
    R, D = p[0], p[1]
    h = 0.5 * dt
    k1q = qdot(q, v, R, D)
    k1v = forward_dynamics(q, v, tau, p)
    q2, v2 = ahead(q, h, k1q), ahead(v, h, k1v)
    k2q = qdot(q2, v2, R, D)
    k2v = forward_dynamics(q2, v2, tau, p)
    q3, v3 = ahead(q, h, k2q), ahead(v, h, k2v)
    k3q = qdot(q3, v3, R, D)
    k3v = forward_dynamics(q3, v3, tau, p)
    q4, v4 = ahead(q, dt, k3q), ahead(v, dt, k3v)
    k4q = qdot(q4, v4, R, D)
    k4v = forward_dynamics(q4, v4, tau, p)
    qn, vn, vi = np.empty(6), np.empty(5), np.empty(5)
    w = dt / 6.0
    for i in range(6):
        qn[i] = q[i] + w * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
    for i in range(5):
        vn[i] = v[i] + w * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])
        vi[i] = w * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
    return qn, vn, vi


@_jit
def kinematics(q, v, p, L):
    """X, J and Jdot at (q, v) (eq. 4-5 with the look-ahead L), S's structure used instead of products with it."""
    R, D = p[0], p[1]
    c, s = np.cos(q[2]), np.sin(q[2])
    a, k = 0.5 * R, 0.5 * R / D
    qd = qdot(q, v, R, D)
    phid = qd[2]
    Jq = output_jacobian_q(q, p, L)
    Jqd = output_jacobian_q_dot(q, qd, p, L)
    J, Jdot = np.empty((5, 5)), np.empty((5, 5))
    for r in range(5):
        base = a * (c * Jq[r, 0] + s * Jq[r, 1])
        J[r, 0], J[r, 1] = base + k * Jq[r, 2], base - k * Jq[r, 2]
        # Jqd S + Jq Sdot, Sdot's only entries: rows x, y of the wheel columns, (-a s, a c) phid
        based = a * (c * Jqd[r, 0] + s * Jqd[r, 1]) + a * phid * (c * Jq[r, 1] - s * Jq[r, 0])
        Jdot[r, 0], Jdot[r, 1] = based + k * Jqd[r, 2], based - k * Jqd[r, 2]
        for j in range(3):
            J[r, 2 + j] = Jq[r, 3 + j]
            Jdot[r, 2 + j] = Jqd[r, 3 + j]
    return output(q, p, L), J, Jdot


@_jit
def torque_law(q, v, gamma, F_extra, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity):
    """tau = Mbar J#(F_art - Jdot v) + Vbar + Gbar + gamma (see planning/control.py).

    ``gamma`` (5,) is the whole-body repulsion in the reduced space [N m];
    ``F_extra`` (5,) is added to F_art (the paper's repulsion on X).
    Returns (tau, X, Xdot, sigma_min, lambda).
    """
    X, J, Jdot = kinematics(q, v, p, L)
    Xdot = matvec(J, v)
    F = -kp * (X - X_d) - kv * Xdot + F_extra
    b = F - matvec(Jdot, v)
    scale = np.ones(5)
    scale[0] = scale[1] = 1.0 / p[0]  # columns scaled: wheels as rim speed
    vdot, smin, lam = dls_solve(J, b, scale, epsilon, lambda_max)
    Mbar, Vbar, Gbar = reduced(q, v, p)
    tau = matvec(Mbar, vdot) + Vbar + gamma
    if with_gravity:
        tau = tau + Gbar
    return tau, X, Xdot, smin, lam


@_jit
def task_space(q, v, p, L):
    """Eq. 8 (corrected): (M, V, G) = (Mbar J^-1, Vbar - Mbar J^-1 Jdot v, Gbar); B is the identity."""
    Mbar, Vbar, Gbar = reduced(q, v, p)
    _, J, Jdot = kinematics(q, v, p, L)
    MJ = np.linalg.solve(J.T, Mbar.T).T
    return MJ, Vbar - MJ @ (Jdot @ v), Gbar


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


@_jit
def rollout(q0, v0, n_steps, dt, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity):
    """A whole obstacle-free run in one compiled loop: records t, q, v, tau, X, Xdot, sigma_min, energy."""
    q_rec = np.empty((n_steps + 1, 6))
    v_rec = np.empty((n_steps + 1, 5))
    tau_rec = np.empty((n_steps + 1, 5))
    X_rec = np.empty((n_steps + 1, 5))
    Xd_rec = np.empty((n_steps + 1, 5))
    s_rec = np.empty(n_steps + 1)
    e_rec = np.empty(n_steps + 1)
    zero = np.zeros(5)
    q, v = q0.copy(), v0.copy()
    for k in range(n_steps + 1):
        tau, X, Xdot, smin, lam = torque_law(q, v, zero, zero, X_d, kp, kv, epsilon, lambda_max, L, p, with_gravity)
        q_rec[k], v_rec[k], tau_rec[k], X_rec[k], Xd_rec[k] = q, v, tau, X, Xdot
        s_rec[k] = smin
        e_rec[k] = energy(q, v, p)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(tau))):
            return q_rec[: k + 1], v_rec[: k + 1], tau_rec[: k + 1], X_rec[: k + 1], Xd_rec[: k + 1], s_rec[: k + 1], e_rec[: k + 1]
        if k < n_steps:
            q, v, _ = rk4_step(q, v, tau, dt, p)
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
            self.law == "corrected",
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
