"""The torque law's parts, for any robot: what the controller and the compiled loop both call.

:meth:`mobman_pin.control.controller.PotentialFieldController.__call__` (Pinocchio's kinematics and dynamics,
coal's pairs) and the compiled loop (:mod:`mobman_pin.engine.loop`: the tree kernels or the closed forms, the
package's GJK) orchestrate the same leaves, for nv reduced velocities and m task rows. They are split so
that the common case allocates nothing and its calls carry no reference counts (:data:`mobman_pin.jit.leaf`):
:func:`law_front` (Xdot, the shifted task error, the attraction, b = F - Jdot v, the joint holds, the
null-space posture), then :func:`law_free` (no joint held: v' = J# b by the warm-started SVD, plus
N v'_posture when m < nv, tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar)), :func:`law_held` or
:func:`law_guided`, then :func:`law_limited` (the torque QP) when tau* is beyond the limits. The law's
numbers travel as :class:`Law`: named settings (:class:`Modes` and one NamedTuple per part), built by
:meth:`~mobman_pin.control.controller.PotentialFieldController.law_arrays`. ``tests/numpy_law.py`` is the
numpy law they are held to.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import jit, leaf
from ..numerics.linalg import (
    cholesky_solve_into,
    dls_solve_into,
    dls_values_into,
    matvec,
    null_space_add,
)
from ..numerics.warm_dls import dls_warm_into
from .escape import DetourSettings
from .guided import GuideSettings, guided_accel_into
from .limits import LimitSettings, joint_holds_into, limit_torque_kernel, speed_caps_into
from .potentials import FirasSettings, GoalScalingSettings, goal_scale
from .tasks import KIND_BASE, KIND_POSITION, speed_limited_attraction_into


class Modes(NamedTuple):
    """The law's switches, resolved once where the law is built (never a float compared in the loop).

    :meth:`~mobman_pin.control.controller.PotentialFieldController.law_arrays` sets them from the controller's
    settings; :func:`mobman_pin.engine.loop.pack` sets ``closed`` for its own tree.
    """

    repulsion: int  #: :class:`~mobman_pin.control.modes.RepulsionKind`: whole-body, inertial or the paper's
    corrected: bool  #: Gbar in tau* (the corrected law, errata E13); False: the printed law
    limited: bool  #: the joint holds, the task speed limit and the torque QP (:attr:`Law.limits`)
    detour: bool  #: the detour's subgoals (:attr:`Law.detour`)
    guided: bool  #: the guided planner: the carrot, the parking and the joints' PD (:attr:`Law.guide`)
    goal_scaled: bool  #: the repulsion faded near the goal (:attr:`Law.goal_scaling`)
    closed: bool  #: the paper robot's generated closed forms for the model's terms, not the tree kernels


class InverseSettings(NamedTuple):
    """The damped least-squares inverse (:class:`~mobman_pin.control.controller.DampedInverse`)."""

    epsilon: float  #: sigma_min below which the damping starts (scaled J) [m]
    lambda_max: float  #: the damping at sigma_min = 0 [m]


class PostureSettings(NamedTuple):
    """The null-space posture (:class:`~mobman_pin.control.controller.Posture`; read when m < nv)."""

    kp: float  #: [1/s^2]
    kv: float  #: [1/s]
    wheel_damping: float  #: [1/s]


class BaseSettings(NamedTuple):
    """The base's measures the law reads."""

    radius: float  #: the circle about the base point that holds the base (the paper's repulsion) [m]
    look_ahead: float  #: the base point's distance ahead of the axle, l [m]


class LawWork(NamedTuple):
    """Scratch of the law's parts (:func:`law_workspace`)."""

    e: np.ndarray  #: (m,) the task error
    F: np.ndarray  #: (m,) the task acceleration
    b: np.ndarray  #: (m,) F - Jdot v
    vdot: np.ndarray  #: (nv,) v'
    held: np.ndarray  #: (nv - 2,) bool: the joints the limits hold
    a_held: np.ndarray  #: (nv - 2,) their accelerations
    A: np.ndarray  #: (nv, m) the SVD's Js^T U (:func:`mobman_pin.dynamics.linalg.dls_solve_into`)
    posture: np.ndarray  #: (nv,) v'_posture (read when m < nv)
    fold: np.ndarray  #: (nv,) Mbar^-1 Gamma_rep, the repulsion folded into v' where the limits hold a joint
    L: np.ndarray  #: (nv, nv) Mbar's Cholesky factor (scratch)
    rot: np.ndarray  #: (3, 3, 3) an orientation task's rotations (scratch of the task error)
    gram: np.ndarray  #: (m, 2 m + 4) the SVD's Gram matrix, its factors and solves (:func:`mobman_pin.numerics.warm_dls.dls_warm_into`)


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
    done = not law.modes.limited or within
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
    if not law.modes.limited:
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
    return speed_caps_into(v, law.speed, law.limits.speed_fraction, law.limits.damping, ws.vdot, ws.fold, ws.held, ws.a_held)


@leaf
def torque_with_holds(dyn, gamma, n_held, law, ws, out):
    """tau* from v' (ws.vdot) and, when the limits and tau* allow, tau: the free and the guided law's last part.

    ``dyn``: (Mbar, Vbar, Gbar); ``out``: (tau, tau*), written. With no joint held (``n_held`` = 0) Gamma_rep enters
    as torque; otherwise it is folded into v' and the held rows set first (:func:`fold_and_hold`, ws.fold from
    :func:`cap_folded_speeds`). Returns whether tau was sent (:func:`send_if_within`).
    """
    Mbar, Vbar, Gbar = dyn
    tau, tau_star = out
    with_gravity = law.modes.corrected
    if n_held == 0:
        torque_request(Mbar, ws.vdot, Vbar, gamma, Gbar, with_gravity, tau_star)
    else:
        fold_and_hold(ws.held, ws.a_held, ws.vdot, ws.fold)
        torque_request(Mbar, ws.vdot, Vbar, None, Gbar, with_gravity, tau_star)
    return send_if_within(law, tau, tau_star)


class Law(NamedTuple):
    """What the law reads, built once per run: its settings by name and its constant arrays.

    nv reduced velocities, nv - 2 joints, m task rows. Each part's settings come from its own object
    (:class:`~mobman_pin.control.limits.Limits`, :class:`~mobman_pin.control.potentials.Firas` ...), read only
    where :attr:`modes` turns that part on.
    """

    modes: Modes
    inverse: InverseSettings
    firas: FirasSettings
    limits: LimitSettings  #: read when modes.limited
    detour: DetourSettings  #: read when modes.detour
    posture: PostureSettings  #: read when m < nv
    goal_scaling: GoalScalingSettings  #: read when modes.goal_scaled
    guide: GuideSettings  #: read when modes.guided
    base: BaseSettings
    p: np.ndarray  #: the paper robot's parameters (PARAM_INDEX order) when modes.closed; unused otherwise
    bounds: np.ndarray  #: the task rows' bounds (tasks.bounds)
    effort: np.ndarray  #: (nv,) [N m]
    lower: np.ndarray  #: (nv - 2,) the joints' ranges [rad or m]
    upper: np.ndarray  #: (nv - 2,) [rad or m]
    speed: np.ndarray  #: (nv - 2,) the joints' speed limits [rad/s or m/s]
    scale: np.ndarray  #: (nv,) J's column scales: 1 / R for the wheels (rim speed), 1 for the joints
    frames: np.ndarray  #: (n_tasks,) int: each task's frame in the tree (the base task's: the look-ahead point's)
    kinds: np.ndarray  #: (n_tasks,) int: each task's kind (:data:`mobman_pin.control.tasks.KIND_POSITION` ...)
    base_row: int  #: the base task's first row (the detour, the guide and the inertial repulsion steer it); -1: none


class Goal(NamedTuple):
    """What a run is asked for: the goal output, the gains and the posture (one row per run in a batch)."""

    X_d: np.ndarray  #: (m,) the goal output [m; rad on orientation rows]
    kp: np.ndarray  #: (m,) per row [1/s^2]
    kv: np.ndarray  #: (m,) per row [1/s]
    q_ref: np.ndarray  #: (nv - 2,) the null-space posture's joint reference [rad or m]
    q_goal: np.ndarray  #: (nq,) the goal configuration (the guided planner's parking and stop rule)
    path: np.ndarray  #: (n, 3) the guided planner's route: x, y, s [m] (:meth:`mobman_pin.planner.route.Route.as_path`)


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
    lim, lower, upper, speed = law.limits, law.lower, law.upper, law.speed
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
    if not law.modes.limited:
        for r in range(m):
            F[r] = -kp[r] * e[r] - kv[r] * Xdot[r]
    else:
        speed_limited_attraction_into(e, Xdot, kp, kv, law.bounds, lim.task_speed, F)
    for r in range(m):
        b[r] = F[r] + F_extra[r] - Jdv[r]
    if m < nv:  # the null-space posture (Posture): the joints toward q_ref, the wheels and joints damped
        pose = law.posture
        post[0], post[1] = -pose.wheel_damping * v[0], -pose.wheel_damping * v[1]
        for i in range(2, nv):
            post[i] = -pose.kp * (q[i + 1] - q_ref[i - 2]) - pose.kv * v[i]
    if not law.modes.limited:
        return 0
    return joint_holds_into(q[3:], v[2:], lower, upper, speed, lim.speed_fraction, lim.brake, lim.buffer, lim.damping, ws.held,
                            ws.a_held)  # fmt: skip


@leaf
def law_free(J, Mbar, Vbar, Gbar, gamma, v, law, tau, tau_star, U_svd, ws):
    """The law's rest when no joint is held: v' = J# b (+ N v'_posture), tau* = Mbar v' + Vbar + Gamma_rep (+ Gbar).

    J# b and the posture's null space (when J has fewer rows than columns) come from the warm start U_svd (m, m) by
    one SPD solve (:func:`mobman_pin.numerics.warm_dls.dls_warm_into`; the Jacobi SVD where it does not certify sigma_min or
    G is too far from diagonal for the solve). When the
    repulsion would drive a joint out of its speed band (:func:`cap_folded_speeds`), Gamma_rep is folded into v' and
    that joint held, as in :func:`law_held`. Writes tau* and, when the limits are off or tau* is within them, tau;
    returns (whether it did, sigma_min, lambda).
    """
    inv, scale, vdot = law.inverse, law.scale, ws.vdot
    m, nv = J.shape
    smin, lam = dls_warm_into(J, ws.b, scale, inv.epsilon, inv.lambda_max, U_svd, ws.A, ws.gram, ws.posture, m < nv, vdot)
    n_held = cap_folded_speeds(Mbar, gamma, v, law, ws)
    return torque_with_holds((Mbar, Vbar, Gbar), gamma, n_held, law, ws, (tau, tau_star)), smin, lam


@jit
def law_held(J, Mbar, Vbar, Gbar, gamma, v, law, tau_star, ws):
    """The law's rest when joints are held: their accelerations fixed, the others by J# b, Gamma_rep folded into v'.

    The posture enters in the free columns' null space. Writes tau*; returns (sigma_min, lambda).
    """
    vdot, held_j, a_held = ws.vdot, ws.held, ws.a_held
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
    smin, lam = dls_solve_into(Jf, bh, sf, law.inverse.epsilon, law.inverse.lambda_max, Uf, Af, vf)
    if m < nf:
        null_space_add(Af, sf, lam, pf, vf)
    for a in range(nf):
        vdot[free[a]] = vf[a]
    cap_folded_speeds(Mbar, gamma, v, law, ws)  # ws.fold; and the free joints the repulsion would drive out of their speed band
    fold_and_hold(held_j, a_held, vdot, ws.fold)  # the limits override the repulsion too
    torque_request(Mbar, vdot, Vbar, None, Gbar, law.modes.corrected, tau_star)  # Gamma_rep is in v' now
    return smin, lam


@leaf
def law_guided(state, kin, dyn, gamma, park, goal, law, out, U_svd, ws, n_held):
    """The law's rest under the guided planner (:func:`mobman_pin.control.guided.guided_accel_into`).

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
    vdot, b = ws.vdot, ws.b
    smin, _, lam2 = dls_values_into(J, law.scale, law.inverse.epsilon, law.inverse.lambda_max, U_svd, ws.A, ws.gram)  # the records (J# b is not used): the values alone
    lam = math.sqrt(lam2)
    r = law.base_row
    bx, by = b[r], b[r + 1]
    if park[0] != 0.0:
        bx = law.guide.servo * (park[1] - Xdot[r]) - Jdv[r]
        by = law.guide.servo * (park[2] - Xdot[r + 1]) - Jdv[r + 1]
    fraction = law.limits.speed_fraction if law.modes.limited else np.inf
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
    tau[:] = limit_torque_kernel(tau_star, Mbar, J, law.effort, law.limits.mu, held, 100.0)[0]


@leaf
def fade_push(err, scaled, scaling, gamma, F_extra):
    """The repulsion faded near the goal (:class:`~mobman_pin.control.potentials.GoalScaling`) when ``scaled``.

    ``err``: |X - X_d| of the real goal; ``scaled``: the law's ``modes.goal_scaled``; ``scaling``: its
    ``goal_scaling`` (:class:`~mobman_pin.control.potentials.GoalScalingSettings`); gamma (nv,) and F_extra (m,)
    scaled in place. The compiled loop's; the controller scales by
    :meth:`~mobman_pin.control.potentials.GoalScaling.scale`, the same kernel
    (:func:`~mobman_pin.control.potentials.goal_scale`), since a compiled call from Python types its arguments
    first (the whole law: 5 us). The two settings, not the law: a leaf call copies its tuples' fields.
    """
    if not scaled:
        return
    s = goal_scale(err, scaling.rho_s, scaling.n)
    for r in range(gamma.shape[0]):
        gamma[r] *= s
    for r in range(F_extra.shape[0]):
        F_extra[r] *= s


#: what :func:`law_step` left to do: nothing (tau sent), the torque QP, or the held joints' solve and the QP
SENT, LIMIT, HELD = 0, 1, 2


@leaf
def law_step(state, outs, kin, dyn, torques, push, plan, goal, law, U_svd, ws):
    """The torque law at one state: the one step of both engines (the controller and the compiled loop).

    :func:`law_front`, then :func:`law_guided` (modes.guided) or :func:`law_free` (no joint held). What allocates
    is left to :func:`law_finish`, which the caller runs when the returned status is not :data:`SENT`: the held
    joints' solve (:data:`HELD`) and the torque QP (:data:`LIMIT`, tau* beyond the limits). A leaf, so that the
    common step's call carries no reference counts (as a compiled function with reference counting, its call cost
    the paper run 0.8 us a step).

    ``state``: (q, v); ``outs``: (X, J, Jdot v); ``kin``: (J, Jdot v, Xdot), Xdot written; ``dyn``: (Mbar, Vbar,
    Gbar); ``torques``: (tau, tau*), written; ``push``: (Gamma_rep (nv,), F_extra (m,)) (:func:`fade_push` applied);
    ``plan``: the planner's (shift (4,), park (3,)) of this step (:func:`mobman_pin.planner.guide.guide_step` or the
    detour's shift); ``goal``: :class:`Goal`; ``law``: :class:`Law`; ``U_svd`` (m, m): the SVD's warm start;
    ``ws``: :class:`LawWork`, whose ``e`` holds the task error at X on entry. The caller builds the tuples once
    (a tuple of arrays built per step costs a reference count per array). Returns (status, sigma_min, lambda).
    """
    q, v = state
    J, _, Xdot = kin
    Mbar, Vbar, Gbar = dyn
    tau, tau_star = torques
    gamma, F_extra = push
    shift, park = plan
    n_held = law_front(q, v, outs, F_extra, shift, goal, law, Xdot, ws)
    if law.modes.guided:  # the guided planner: the wheels serve the base point, the joints go to the goal's
        done, smin, lam = law_guided(state, kin, dyn, gamma, park, goal, law, torques, U_svd, ws, n_held)
    elif n_held == 0:
        done, smin, lam = law_free(J, Mbar, Vbar, Gbar, gamma, v, law, tau, tau_star, U_svd, ws)
    else:
        return HELD, math.nan, math.nan
    return (SENT if done else LIMIT), smin, lam


@jit
def law_finish(status, smin, lam, state, kin, dyn, torques, push, law, ws):
    """The rest of :func:`law_step` when it returned ``status`` (not :data:`SENT`); returns (sigma_min, lambda).

    :data:`HELD`: :func:`law_held` (tau*), then the torque QP; :data:`LIMIT`: the torque QP
    (:func:`law_limited`) on tau*. The arguments are :func:`law_step`'s.
    """
    _, v = state
    J = kin[0]
    Mbar, Vbar, Gbar = dyn
    tau, tau_star = torques
    if status == HELD:
        smin, lam = law_held(J, Mbar, Vbar, Gbar, push[0], v, law, tau_star, ws)
    law_limited(J, Mbar, law, tau, tau_star, ws)
    return smin, lam


__all__ = ["HELD", "LIMIT", "SENT", "BaseSettings", "Goal", "fade_push", "law_finish", "law_step", "InverseSettings", "Law", "LawWork", "Modes", "PostureSettings", "fold_and_hold", "law_free", "law_front", "law_held", "law_guided", "law_limited", "law_workspace",
           "send_if_within", "torque_request", "torque_with_holds"]
