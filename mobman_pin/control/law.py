"""The torque law's parts, for any robot: what the controller and the compiled loop both call.

:meth:`mobman_pin.control.controller.PotentialFieldController.__call__` (Pinocchio's kinematics and dynamics,
coal's pairs) and the compiled loop (:mod:`mobman_pin.engine.loop`: the tree kernels or the closed forms, the
package's GJK) orchestrate the same leaves, for nv reduced velocities and m task rows. They are split so
that the common case allocates nothing and its calls carry no reference counts (:data:`mobman_pin.jit.leaf`):
:func:`law_front` (Xdot, the shifted task error, the attraction, b = F - Jdot v, the joint holds, the
null-space posture), then :func:`law_free` (no joint held: v' = J# b by the warm-started SVD, plus
N v'_posture when m < nv, tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar)), :func:`law_held` or
:func:`law_guided`, then :func:`law_limited` (the torque QP) when tau* is beyond the limits. The law's
numbers travel in one vector ``c`` (the C_* slots), built by
:meth:`~mobman_pin.control.controller.PotentialFieldController.law_arrays`. ``tests/numpy_law.py`` is the
numpy law they are held to.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..dynamics.kernels import (
    cholesky_solve_into,
    dls_solve_into,
    dls_values_into,
    matvec,
    null_space_add,
)
from ..dynamics.warm_dls import dls_warm_into
from ..jit import jit, leaf
from .guide import GV_SERVO, guided_accel_into
from .limits import joint_holds_into, limit_torque_kernel, speed_caps_into
from .tasks import KIND_BASE, KIND_POSITION, speed_limited_attraction_into

#: slots of the law's constants ``c`` (:func:`mobman_pin.engine.loop.pack` fills them)
(C_EPS, C_LMAX, C_K0, C_RHO0, C_PAPER, C_CORRECTED, C_LIMITED, C_TASK_SPEED, C_BRAKE, C_SPEED_FRACTION, C_BUFFER,
 C_DAMPING, C_MU, C_DETOUR, C_DT, C_STEP, C_STALL, C_MIN_PROGRESS, C_TIMEOUT, C_BASE_RADIUS, C_L, C_GOAL_RHO,
 C_GOAL_N, C_CLOSED, C_POSTURE_KP, C_POSTURE_KV, C_WHEEL_DAMPING, C_INERTIAL, C_GUIDED) = range(29)  # fmt: skip
N_CONSTANTS = 29


class LawWork(NamedTuple):
    """Scratch of the law's parts (:func:`law_workspace`)."""

    e: np.ndarray  #: (m,) the task error
    F: np.ndarray  #: (m,) the task acceleration
    b: np.ndarray  #: (m,) F - Jdot v
    vdot: np.ndarray  #: (nv,) v'
    held: np.ndarray  #: (nv - 2,) bool: the joints the limits hold
    a_held: np.ndarray  #: (nv - 2,) their accelerations
    A: np.ndarray  #: (nv, m) the SVD's Js^T U (:func:`mobman_pin.dynamics.kernels.dls_solve_into`)
    posture: np.ndarray  #: (nv,) v'_posture (read when m < nv)
    fold: np.ndarray  #: (nv,) Mbar^-1 Gamma_rep, the repulsion folded into v' where the limits hold a joint
    L: np.ndarray  #: (nv, nv) Mbar's Cholesky factor (scratch)
    rot: np.ndarray  #: (3, 3, 3) an orientation task's rotations (scratch of the task error)
    gram: np.ndarray  #: (m, 2 m + 4) the SVD's Gram matrix, its factors and solves (:func:`mobman_pin.dynamics.warm_dls.dls_warm_into`)


@jit
def law_workspace(m, nv):
    """Scratch of the law's parts for m task rows and nv reduced velocities."""
    return LawWork(np.empty(m), np.empty(m), np.empty(m), np.empty(nv), np.zeros(nv - 2, dtype=np.bool_), np.zeros(nv - 2),
                   np.empty((nv, m)), np.zeros(nv), np.zeros(nv), np.zeros((nv, nv)), np.zeros((3, 3, 3)), np.zeros((m, 2 * m + 4)))  # fmt: skip


@leaf
def torque_request(Mbar, vdot, Vbar, gamma, Gbar, with_gravity, tau_star):
    """tau* = Mbar v' + Vbar (+ Gamma_rep unless None) (+ Gbar), (nv,); Bbar = S^T B is the identity."""
    n = tau_star.shape[0]
    for r in range(n):
        t = 0.0
        for k in range(n):
            t += Mbar[r, k] * vdot[k]
        t = t + Vbar[r]
        if gamma is not None:
            t = t + gamma[r]
        tau_star[r] = t + Gbar[r] if with_gravity else t


@leaf
def send_if_within(law, tau, tau_star):
    """tau = tau* when the limits are off or every |tau*_i| is within its effort limit; returns whether it did.

    Otherwise tau is left for :func:`law_limited` (the torque QP).
    """
    effort = law.effort
    within = True
    for r in range(tau_star.shape[0]):
        if not abs(tau_star[r]) <= effort[r]:
            within = False
    done = law.c[C_LIMITED] == 0.0 or within
    if done:
        for r in range(tau_star.shape[0]):
            tau[r] = tau_star[r]
    return done


@leaf
def fold_and_hold(held, a_held, vdot, fold):
    """Where the limits hold joints: Gamma_rep folded into v' (v' += fold), then the held joints' rows set.

    A repulsion must not drive a held joint past its limit, so it enters as an acceleration and the holds override
    it. ``held``, ``a_held`` (nv - 2,): the joints held and their accelerations; ``fold`` (nv,): Mbar^-1 Gamma_rep,
    which :func:`cap_folded_speeds` computed on this step (NaN when Mbar is not positive definite; the run then
    stops as diverged, by this v' or by the next dynamics solve).
    """
    for i in range(vdot.shape[0]):
        vdot[i] = vdot[i] + fold[i]
    for i in range(held.shape[0]):
        if held[i]:
            vdot[i + 2] = a_held[i]


@leaf
def cap_folded_speeds(Mbar, gamma, v, law, ws):
    """Hold the joints that v' with Gamma_rep folded in would drive out of their speed band (limits on); returns how many.

    :func:`mobman_pin.control.limits.speed_caps_into` on ws.vdot + Mbar^-1 Gamma_rep (into ws.fold, which
    :func:`fold_and_hold` then adds; zero without a repulsion), writing ws.held and ws.a_held. A joint is held only
    with the limits on, so every step that folds has computed ws.fold here first.
    """
    c = law.c
    if c[C_LIMITED] == 0.0:
        return 0
    pushed = False
    for i in range(gamma.shape[0]):
        if gamma[i] != 0.0:
            pushed = True
            break
    if pushed:
        cholesky_solve_into(Mbar, gamma, ws.L, ws.fold)
    else:
        for i in range(ws.fold.shape[0]):
            ws.fold[i] = 0.0
    return speed_caps_into(v, law.speed, c[C_SPEED_FRACTION], c[C_DAMPING], ws.vdot, ws.fold, ws.held, ws.a_held)


@leaf
def torque_with_holds(dyn, gamma, n_held, law, ws, out):
    """tau* from v' (ws.vdot) and, when the limits and tau* allow, tau: the free and the guided law's last part.

    ``dyn``: (Mbar, Vbar, Gbar); ``out``: (tau, tau*), written. With no joint held (``n_held`` = 0) Gamma_rep enters
    as torque; otherwise it is folded into v' and the held rows set first (:func:`fold_and_hold`, ws.fold from
    :func:`cap_folded_speeds`). Returns whether tau was sent (:func:`send_if_within`).
    """
    Mbar, Vbar, Gbar = dyn
    tau, tau_star = out
    with_gravity = law.c[C_CORRECTED] != 0.0
    if n_held == 0:
        torque_request(Mbar, ws.vdot, Vbar, gamma, Gbar, with_gravity, tau_star)
    else:
        fold_and_hold(ws.held, ws.a_held, ws.vdot, ws.fold)
        torque_request(Mbar, ws.vdot, Vbar, None, Gbar, with_gravity, tau_star)
    return send_if_within(law, tau, tau_star)


class Law(NamedTuple):
    """The law's constant arrays (nv reduced velocities, nv - 2 joints, m task rows)."""

    p: np.ndarray  #: the paper robot's parameters (PARAM_INDEX order) when c[C_CLOSED]; unused otherwise
    c: np.ndarray  #: the law's constants (the C_* slots of :mod:`.law`)
    bounds: np.ndarray  #: the task rows' bounds (tasks.bounds)
    effort: np.ndarray  #: (nv,) [N m]
    lower: np.ndarray  #: (nv - 2,) the joints' ranges [rad or m]
    upper: np.ndarray  #: (nv - 2,) [rad or m]
    speed: np.ndarray  #: (nv - 2,) the joints' speed limits [rad/s or m/s]
    scale: np.ndarray  #: (nv,) J's column scales: 1 / R for the wheels (rim speed), 1 for the joints
    frames: np.ndarray  #: (n_tasks,) int: each task's frame in the tree (the base task's: the look-ahead point's)
    guide: np.ndarray  #: the guided planner's settings (:meth:`mobman_pin.control.guide.Guide.vector`; read when c[C_GUIDED])
    kinds: np.ndarray  #: (n_tasks,) int: each task's kind (:data:`mobman_pin.control.tasks.KIND_POSITION` ...)
    base_row: int  #: the base task's first row (the detour, the guide and the inertial repulsion steer it); -1: none


class Goal(NamedTuple):
    """What a run is asked for: the goal output, the gains and the posture (one row per run in a batch)."""

    X_d: np.ndarray  #: (m,) the goal output [m; rad on orientation rows]
    kp: np.ndarray  #: (m,) per row [1/s^2]
    kv: np.ndarray  #: (m,) per row [1/s]
    q_ref: np.ndarray  #: (nv - 2,) the null-space posture's joint reference [rad or m]
    q_goal: np.ndarray  #: (nq,) the goal configuration (the guided planner's parking and stop rule)
    path: np.ndarray  #: (n, 3) the guided planner's route: x, y, s [m] (:meth:`mobman_pin.control.route.Route.as_path`)


@leaf
def law_front(q, v, kin, F_extra, shift, goal, law, Xdot, ws):
    """The law's first part: Xdot, the shifted task error e, F, b = F - Jdot v, the column scales and the joint holds.

    ``ws.e`` holds the task error at X on entry (:func:`mobman_pin.control.tasks.task_error_into`: the caller needs
    its norm first, for the stop rules, the detour and the goal scaling), and is shifted here.
    ``kin``: (X (m,), J (m, nv), Jdot v (m,)) at (q, v); ``F_extra`` (m,): added to F (the paper's or the inertial
    repulsion's task rows); ``shift`` (4,): the detour's or the guide's shift of the base point's goal (0:2) and of
    every position task's (2:4) [m]; ``goal``: :class:`Goal`; ``law``: :class:`Law`.
    Writes Xdot and ws's e, F, b, scale, held and held accelerations; returns how many joints are held.
    """
    _, J, Jdv = kin
    kp, kv, q_ref = goal.kp, goal.kv, goal.q_ref
    c, lower, upper, speed = law.c, law.lower, law.upper, law.speed
    e, F, b, post = ws.e, ws.F, ws.b, ws.posture
    m, nv = J.shape
    for r in range(m):
        t = 0.0
        for k in range(nv):
            t += J[r, k] * v[k]
        Xdot[r] = t
    for task in range(law.kinds.shape[0]):  # every position's goal moves with the base point's (the arm does not stretch)
        a = law.bounds[task]
        if law.kinds[task] == KIND_BASE:
            e[a] -= shift[0]
            e[a + 1] -= shift[1]
        elif law.kinds[task] == KIND_POSITION:
            e[a] -= shift[2]
            e[a + 1] -= shift[3]
    if c[C_LIMITED] == 0.0:
        for r in range(m):
            F[r] = -kp[r] * e[r] - kv[r] * Xdot[r]
    else:
        speed_limited_attraction_into(e, Xdot, kp, kv, law.bounds, c[C_TASK_SPEED], F)
    for r in range(m):
        b[r] = F[r] + F_extra[r] - Jdv[r]
    if m < nv:  # the null-space posture (Posture): the joints toward q_ref, the wheels and joints damped
        post[0], post[1] = -c[C_WHEEL_DAMPING] * v[0], -c[C_WHEEL_DAMPING] * v[1]
        for i in range(2, nv):
            post[i] = -c[C_POSTURE_KP] * (q[i + 1] - q_ref[i - 2]) - c[C_POSTURE_KV] * v[i]
    if c[C_LIMITED] == 0.0:
        return 0
    return joint_holds_into(q[3:], v[2:], lower, upper, speed, c[C_SPEED_FRACTION], c[C_BRAKE], c[C_BUFFER], c[C_DAMPING], ws.held,
                            ws.a_held)  # fmt: skip


@leaf
def law_free(J, Mbar, Vbar, Gbar, gamma, v, law, tau, tau_star, U_svd, ws):
    """The law's rest when no joint is held: v' = J# b (+ N v'_posture), tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar).

    J# b and the posture's null space (when J has fewer rows than columns) come from the warm start U_svd (m, m) by
    one SPD solve (:func:`mobman_pin.dynamics.warm_dls.dls_warm_into`; the Jacobi SVD where it does not certify sigma_min or
    G is too far from diagonal for the solve). When the
    repulsion would drive a joint out of its speed band (:func:`cap_folded_speeds`), Gamma_rep is folded into v' and
    that joint held, as in :func:`law_held`. Writes tau* and, when the limits are off or tau* is within them, tau;
    returns (whether it did, sigma_min, lambda).
    """
    c, scale, vdot = law.c, law.scale, ws.vdot
    m, nv = J.shape
    smin, lam = dls_warm_into(J, ws.b, scale, c[C_EPS], c[C_LMAX], U_svd, ws.A, ws.gram, ws.posture, m < nv, vdot)
    n_held = cap_folded_speeds(Mbar, gamma, v, law, ws)
    return torque_with_holds((Mbar, Vbar, Gbar), gamma, n_held, law, ws, (tau, tau_star)), smin, lam


@jit
def law_held(J, Mbar, Vbar, Gbar, gamma, v, law, tau_star, ws):
    """The law's rest when joints are held: their accelerations fixed, the others by J# b, Gamma_rep folded into v'.

    The posture enters in the free columns' null space. Writes tau*; returns (sigma_min, lambda).
    """
    c, vdot, held_j, a_held = law.c, ws.vdot, ws.held, ws.a_held
    m, nv = J.shape
    held = np.zeros(nv, dtype=np.bool_)
    vdot[:] = 0.0
    nf = 0
    for i in range(nv):
        if i >= 2 and held_j[i - 2]:
            held[i] = True
            vdot[i] = a_held[i - 2]
        else:
            nf += 1
    free = np.empty(nf, dtype=np.int64)
    k = 0
    for i in range(nv):
        if not held[i]:
            free[k] = i
            k += 1
    bh = ws.b - matvec(J, vdot)  # vdot holds the held rows only
    Jf = np.empty((m, nf))
    sf, pf = np.empty(nf), np.empty(nf)
    for a in range(nf):
        Jf[:, a] = J[:, free[a]]
        sf[a], pf[a] = law.scale[free[a]], ws.posture[free[a]]
    Uf, Af, vf = np.eye(m), np.empty((nf, m)), np.empty(nf)
    smin, lam = dls_solve_into(Jf, bh, sf, c[C_EPS], c[C_LMAX], Uf, Af, vf)
    if m < nf:
        null_space_add(Af, sf, lam, pf, vf)
    for a in range(nf):
        vdot[free[a]] = vf[a]
    cap_folded_speeds(Mbar, gamma, v, law, ws)  # ws.fold; and the free joints the repulsion would drive out of their speed band
    fold_and_hold(held_j, a_held, vdot, ws.fold)  # the limits override the repulsion too
    torque_request(Mbar, vdot, Vbar, None, Gbar, c[C_CORRECTED] != 0.0, tau_star)  # Gamma_rep is in v' now
    return smin, lam


@leaf
def law_guided(state, kin, dyn, gamma, park, goal, law, out, U_svd, ws, n_held):
    """The law's rest under the guided planner (:func:`mobman_pin.control.guide.guided_accel_into`).

    ``state``: (q, v); ``kin``: (J, Jdot v, Xdot); ``dyn``: (Mbar, Vbar, Gbar); ``out``: (tau, tau*), written;
    ``n_held``: how many joints the limits hold (:func:`law_front`'s count, ws.held the joints).

    The wheels serve the base point (its rows of b = F - Jdot v on the route; when parking, park[0], the servo to
    Astolfi's velocity park[1:3]); the joints go to the goal's; tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar). When
    the limits hold a joint, or the repulsion would drive one out of its speed band (:func:`cap_folded_speeds`),
    Gamma_rep is folded into v' first and the held rows are overridden after, as in :func:`law_held`: a repulsion
    must not drive a joint past its speed limit (it flung Stretch's wrist to 2.3 rad/s against 1). Only the DLS's SVD
    half runs, for sigma_min and lambda (the records).
    Writes tau* and, when the limits are off or tau* is within them, tau; returns (whether it did, sigma_min, lambda).
    """
    q, v = state
    J, Jdv, Xdot = kin
    Mbar, Vbar, Gbar = dyn
    tau, tau_star = out
    c, vdot, b = law.c, ws.vdot, ws.b
    smin, _, lam2 = dls_values_into(J, law.scale, c[C_EPS], c[C_LMAX], U_svd, ws.A, ws.gram)  # the records (J# b is not used): the values alone
    lam = math.sqrt(lam2)
    r = law.base_row
    bx, by = b[r], b[r + 1]
    if park[0] != 0.0:
        bx = law.guide[GV_SERVO] * (park[1] - Xdot[r]) - Jdv[r]
        by = law.guide[GV_SERVO] * (park[2] - Xdot[r + 1]) - Jdv[r + 1]
    fraction = c[C_SPEED_FRACTION] if c[C_LIMITED] != 0.0 else np.inf
    guided_accel_into(J, r, bx, by, v, q, goal.q_goal, (goal.kp[0], fraction), law.speed, vdot)
    n_held += cap_folded_speeds(Mbar, gamma, v, law, ws)
    return torque_with_holds((Mbar, Vbar, Gbar), gamma, n_held, law, ws, (tau, tau_star)), smin, lam


@jit
def law_limited(J, Mbar, law, tau, tau_star, ws):
    """tau from tau* by the torque QP (:func:`mobman_pin.control.limits.limit_torque_kernel`), the held joints weighted."""
    nv = tau.shape[0]
    held = np.zeros(nv, dtype=np.bool_)
    for i in range(nv - 2):
        held[2 + i] = ws.held[i]
    tau[:] = limit_torque_kernel(tau_star, Mbar, J, law.effort, law.c[C_MU], held, 100.0)[0]


__all__ = ["Goal", "Law", "LawWork", "N_CONSTANTS", "fold_and_hold", "law_free", "law_front", "law_held", "law_guided", "law_limited", "law_workspace",
           "send_if_within", "torque_request", "torque_with_holds"]
