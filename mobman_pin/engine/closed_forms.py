"""Compiled closed forms (numba): the reduced dynamics, the torque law and RK4 without Python glue.

The generated closed forms (``closed_form/_generated.py``) are plain Python
with ``math`` and ``numpy``; here numba compiles them together with the
projection through S(q), the damped least-squares torque law of
:mod:`mobman_pin.control.controller` and the RK4 step, so that one call does what
the Pinocchio path does in a dozen. It is the paper robot only (the closed
forms are), with the corrected forms.

Import needs numba (``pip install 'mobman-pin[fast]'``); the first call of each
function compiles it (a few seconds, cached on disk afterwards).
"""

from __future__ import annotations

import math

import numpy as np

from ..closed_form import _generated as gen
from ..dynamics.kernels import task_space_terms
from ..dynamics.params import PARAM_INDEX
from ..jit import jit, leaf, parallel, prange, require_numba
from ..numerics.linalg import cholesky_solve_sized

require_numba()  # the closed forms are only worth compiling

_M_W = PARAM_INDEX["m_w"]
_NO_BOUNDS = np.array([0, 5], dtype=np.int64)  # the law's task rows as one task (unused by the unlimited law)
_NO_LIMITS = np.full(5, np.inf)  # no effort, range or speed limits (unused by the unlimited law)

_leaf = leaf  # allocation-free kernels, without reference counting

mass_matrix = jit(gen.mass_matrix_corrected)
coriolis = jit(gen.coriolis_corrected)
gravity = jit(gen.gravity_corrected)
kinetic_energy = jit(gen.kinetic_energy_corrected)
potential_energy = _leaf(gen.potential_energy)
output = jit(gen.output_corrected)
output_jacobian_q = jit(gen.output_jacobian_q_corrected)
output_jacobian_q_dot = jit(gen.output_jacobian_q_dot_corrected)
#: eq. 7's (Mbar, Vbar, Gbar) written into arrays: the generated reduced form (x, y, phi drop out)
reduced_into = _leaf(gen.reduced_into_corrected)
#: (X, J, Jdot v) written into arrays: the generated reduced form
kinematics_into = _leaf(gen.kinematics_into_corrected)
#: both at once, (X, J, Jdot v, Mbar, Vbar, Gbar): one CSE, the joint angles' sincos taken once
state_into = _leaf(gen.state_into_corrected)


@jit
def qdot(q, v, R, D):
    """q' = S(q) v (eq. 3), (6,), without forming S (allocating :func:`qdot_into`)."""
    out = np.empty(6)
    qdot_into(q, v, R, D, out)
    return out


@jit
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
    cholesky_solve_sized(Mbar, out, L, out, 5)


@jit
def forward_dynamics(q, v, tau, p):
    """v' from eq. 7, (5,) (Mbar is symmetric positive definite: Cholesky)."""
    Mbar, Vbar, Gbar = reduced(q, v, p)
    out = np.empty(5)
    accel_from(Mbar, Vbar, Gbar, tau, np.empty((5, 5)), out)
    return out


@jit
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


@jit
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


@jit
def kinematics(q, v, p, L):
    """(X, J, Jdot v) at (q, v): eq. 4-5 with the look-ahead L, J = dX/dq S (allocating :func:`kinematics_into`)."""
    X, J, Jdv = np.empty(5), np.empty((5, 5)), np.empty(5)
    kinematics_into(q, v, p, L, X, J, Jdv)
    return X, J, Jdv


@jit
def task_space(q, v, p, L):
    """Eq. 8 (corrected): (M, V, G) = (Mbar J^-1, Vbar - Mbar J^-1 Jdot v, Gbar); B is the identity."""
    Mbar, Vbar, Gbar = reduced(q, v, p)
    _, J, Jdv = kinematics(q, v, p, L)
    M, V = task_space_terms(Mbar, Vbar, J, Jdv)
    return M, V, Gbar


@parallel
def forward_dynamics_batch(Q, V, T, p):
    """v' for N states at once, (N, 5), over every core (numba prange)."""
    out = np.empty((Q.shape[0], 5))
    for i in prange(Q.shape[0]):
        out[i] = forward_dynamics(Q[i], V[i], T[i], p)
    return out


@jit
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
