"""The torque law's compiled parts, shared by the whole-run loop (:mod:`.loop`) and :mod:`.fast`.

The law of :meth:`mobman_pin.control.controller.PotentialFieldController.__call__` for the paper robot,
in parts so that the common case allocates nothing and its calls carry no reference counts
(:data:`mobman_pin.jit.leaf`): :func:`law_front` (Xdot, the task error, the attraction, b = F -
Jdot v, the joint holds), then :func:`law_free` (no joint held: v' = J# b by the warm-started SVD,
tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar)) or :func:`law_held`, then :func:`law_limited` (the torque
QP) when tau* is beyond the limits. The law's numbers travel in one vector ``c`` (the C_* slots).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..control.limits import joint_holds_into, limit_torque_kernel
from ..control.tasks import speed_limited_attraction_into
from ..dynamics.kernels import dls_solve, dls_solve_into, matvec, spd_solve
from ..jit import jit, leaf

#: slots of the law's constants ``c`` (:func:`mobman_pin.engine.loop.pack` fills them)
(C_EPS, C_LMAX, C_K0, C_RHO0, C_PAPER, C_CORRECTED, C_LIMITED, C_TASK_SPEED, C_BRAKE, C_SPEED_FRACTION, C_BUFFER,
 C_DAMPING, C_MU, C_DETOUR, C_DT, C_STEP, C_STALL, C_MIN_PROGRESS, C_TIMEOUT, C_BASE_RADIUS, C_L, C_GOAL_RHO,
 C_GOAL_N) = range(23)  # fmt: skip
N_CONSTANTS = 23


@jit
def law_workspace():
    """Scratch of the law's parts: e, F, b, v', the column scales, the held flags and accelerations, and the SVD's A."""
    return np.empty(5), np.empty(5), np.empty(5), np.empty(5), np.empty(5), np.zeros(3, dtype=np.bool_), np.zeros(3), np.empty((5, 5))


@leaf
def torque_request(Mbar, vdot, Vbar, gamma, Gbar, with_gravity, tau_star):
    """tau* = Mbar v' + Vbar (+ Gamma_rep unless None) (+ Gbar), (5,); Bbar = S^T B is the identity."""
    for r in range(5):
        t = 0.0
        for k in range(5):
            t += Mbar[r, k] * vdot[k]
        t = t + Vbar[r]
        if gamma is not None:
            t = t + gamma[r]
        tau_star[r] = t + Gbar[r] if with_gravity else t


class Law(NamedTuple):
    """The law's constant arrays (shapes for the paper robot: nv = 5, three arm joints)."""

    p: np.ndarray  #: the paper robot's parameters (PARAM_INDEX order)
    c: np.ndarray  #: the law's constants (the C_* slots of :mod:`.law`)
    bounds: np.ndarray  #: the task rows' bounds (tasks.bounds)
    effort: np.ndarray  #: (5,) [N m]
    lower: np.ndarray  #: (3,) the joints' ranges [rad]
    upper: np.ndarray  #: (3,) [rad]
    speed: np.ndarray  #: (3,) the joints' speed limits [rad/s]


class Goal(NamedTuple):
    """What a run is asked for: the goal output and the gains (one row per run in a batch)."""

    X_d: np.ndarray  #: (5,) the goal output [m]
    kp: np.ndarray  #: (5,) per row [1/s^2]
    kv: np.ndarray  #: (5,) per row [1/s]


@leaf
def law_front(q, v, kin, F_extra, shift, goal, law, Xdot, ws):
    """The law's first part: Xdot, the task error e, F, b = F - Jdot v, the column scales and the joint holds.

    ``kin``: (X (5,), J (5, 5), Jdot v (5,)) at (q, v); ``F_extra`` (5,): added to F (the paper's repulsion);
    ``shift`` (2,): the detour's shift of the base goal [m]; ``goal``: :class:`Goal`; ``law``: :class:`Law`.
    Writes Xdot and ws's e, F, b, scale, held and held accelerations; returns how many joints are held.
    """
    X, J, Jdv = kin
    X_d, kp, kv = goal
    p, c, bounds, effort, lower, upper, speed = law
    e, F, b, vdot, scale, held_j, a_held, A = ws
    for r in range(5):
        t = 0.0
        for k in range(5):
            t += J[r, k] * v[k]
        Xdot[r] = t
        e[r] = X[r] - X_d[r]
    e[0] -= shift[0]
    e[1] -= shift[1]
    e[3] -= shift[0]
    e[4] -= shift[1]
    if c[C_LIMITED] == 0.0:
        for r in range(5):
            F[r] = -kp[r] * e[r] - kv[r] * Xdot[r]
    else:
        speed_limited_attraction_into(e, Xdot, kp, kv, bounds, c[C_TASK_SPEED], F)
    for r in range(5):
        b[r] = F[r] + F_extra[r] - Jdv[r]
        scale[r] = 1.0 / p[0] if r < 2 else 1.0  # columns scaled: wheels as rim speed
    if c[C_LIMITED] == 0.0:
        return 0
    return joint_holds_into(q[3:], v[2:], lower, upper, speed, c[C_SPEED_FRACTION], c[C_BRAKE], c[C_BUFFER], c[C_DAMPING], held_j,
                            a_held)  # fmt: skip


@leaf
def law_free(J, Mbar, Vbar, Gbar, gamma, c, effort, tau, tau_star, V_svd, ws):
    """The law's rest when no joint is held: v' = J# b (the SVD warm-started), tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar).

    Writes tau* and, when the limits are off or tau* is within them, tau; returns (whether it did, sigma_min, lambda).
    """
    e, F, b, vdot, scale, held_j, a_held, A = ws
    smin, lam = dls_solve_into(J, b, scale, c[C_EPS], c[C_LMAX], V_svd, A, vdot)
    torque_request(Mbar, vdot, Vbar, gamma, Gbar, c[C_CORRECTED] != 0.0, tau_star)
    within = True
    for r in range(5):
        if not abs(tau_star[r]) <= effort[r]:
            within = False
    done = c[C_LIMITED] == 0.0 or within
    if done:
        for r in range(5):
            tau[r] = tau_star[r]
    return done, smin, lam


@jit
def law_held(J, Mbar, Vbar, Gbar, gamma, c, tau_star, ws):
    """The law's rest when joints are held: their accelerations fixed, the others by J# b, Gamma_rep folded into v'.

    Writes tau*; returns (sigma_min, lambda).
    """
    e, F, b, vdot, scale, held_j, a_held, A = ws
    held = np.zeros(5, dtype=np.bool_)
    vdot[:] = 0.0
    nf = 0
    for i in range(5):
        if i >= 2 and held_j[i - 2]:
            held[i] = True
            vdot[i] = a_held[i - 2]
        else:
            nf += 1
    free = np.empty(nf, dtype=np.int64)
    m = 0
    for i in range(5):
        if not held[i]:
            free[m] = i
            m += 1
    bh = b - matvec(J, vdot)  # vdot holds the held rows only
    Jf = np.empty((5, nf))
    sf = np.empty(nf)
    for a in range(nf):
        Jf[:, a] = J[:, free[a]]
        sf[a] = scale[free[a]]
    vf, smin, lam = dls_solve(Jf, bh, sf, c[C_EPS], c[C_LMAX])
    for a in range(nf):
        vdot[free[a]] = vf[a]
    # the limits override the repulsion too: fold Gamma_rep into v' and hold the held joints' rows
    fold = spd_solve(Mbar, gamma)
    for i in range(5):
        vdot[i] = a_held[i - 2] if held[i] else vdot[i] + fold[i]
    torque_request(Mbar, vdot, Vbar, None, Gbar, c[C_CORRECTED] != 0.0, tau_star)  # Gamma_rep is in v' now
    return smin, lam


@jit
def law_limited(J, Mbar, c, effort, tau, tau_star, ws):
    """tau from tau* by the torque QP (:func:`mobman_pin.control.limits.limit_torque_kernel`), the held joints weighted."""
    held = np.zeros(5, dtype=np.bool_)
    for i in range(3):
        held[2 + i] = ws[5][i]
    tau[:] = limit_torque_kernel(tau_star, Mbar, J, effort, c[C_MU], held, 100.0)[0]


__all__ = ["Goal", "Law", "N_CONSTANTS", "law_free", "law_front", "law_held", "law_limited", "law_workspace", "torque_request"]
