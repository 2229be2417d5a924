"""The model's terms for the compiled loop, from either source: the paper robot's closed forms or any robot's tree.

One switch, ``law.modes.closed`` (:attr:`Terms.closed`), resolved by :func:`mobman_pin.engine.loop.pack`: the paper robot's
generated closed forms (:mod:`.closed_forms`, 5x faster than the tree for its 5 velocities:
``benchmarks/bench_robots.py``) or the tree kernels (:mod:`.rigid`) for every other robot. Both
give, at the public (q, v):

* :func:`state_into`: the task outputs (X, J, Jdot v: on the closed forms the paper's, X = [A, the
  look-ahead point's x, y]; on the tree any task list), eq. 7's (Mbar, Vbar, Gbar), and the joints'
  world placements;
* :func:`rk4_into`: one RK4 step of q' = S(q) v, v' = Mbar^-1 (tau - Vbar - Gbar), tau held;
* :func:`energy_at`: T + U [J].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..control.law import Law
from ..control.modes import RepulsionKind
from ..control.tasks import BUILT_IN_TASKS, KIND_BASE, KIND_ORIENTATION, KIND_POSITION
from ..jit import jit, leaf
from ..numerics.linalg import cholesky_solve_into
from . import closed_forms, rigid, task_rows
from .tree import Tree, joint_placements

#: the built-in task kinds' count: a registered kind's code less it indexes the kernels
N_BUILT_IN = len(BUILT_IN_TASKS)


class StepWork(NamedTuple):
    """Scratch of the model's terms (:func:`step_workspace`)."""

    tree: rigid.TreeWork  #: the tree pass (its oR, ot: the joints' placements at the law's state)
    kq: np.ndarray  #: (4, nq) RK4's stage rates of q
    kv: np.ndarray  #: (4, nv) and of v
    qs: np.ndarray  #: (nq,) a stage's state
    vs: np.ndarray  #: (nv,)
    Mbar: np.ndarray  #: (nv, nv) a stage's terms
    Vbar: np.ndarray  #: (nv,)
    Gbar: np.ndarray  #: (nv,)
    L: np.ndarray  #: (nv, nv) the Cholesky factor
    R: np.ndarray  #: (3, 3) a frame's rotation
    t: np.ndarray  #: (3,) its origin [m]
    Jp: np.ndarray  #: (3, nv) a point's Jacobian
    dp: np.ndarray  #: (3,) its drift
    w: np.ndarray  #: (3,) a task's output: a point [m] or a rotation vector [rad]


@jit
def step_workspace(T: Tree, nq: int, nv: int) -> StepWork:
    """Scratch for a robot of nq coordinates and nv reduced velocities on tree T."""
    return StepWork(rigid.new_work(T), np.empty((4, nq)), np.empty((4, nv)), np.empty(nq), np.empty(nv), np.empty((nv, nv)),
                    np.empty(nv), np.empty(nv), np.empty((nv, nv)), np.empty((3, 3)), np.empty(3), np.empty((3, nv)),
                    np.empty(3), np.empty(3))  # fmt: skip


class Terms(NamedTuple):
    """What the model's terms read of the law (:func:`terms_of`): a few words, not the law's whole tuple.

    Every leaf call copies its tuple arguments' fields: with the whole :class:`Law` (its settings as NamedTuples)
    passed to the terms' calls, the TIAGo run took 9.87 us a step, with this 8.88 (medians of five runs a process,
    in processes alternating with the code before the settings had names: 8.8 there).
    """

    closed: bool  #: the paper robot's generated closed forms (law.modes.closed)
    tree_pass: bool  #: on the closed forms, the tree pass too (the inertial repulsion's point Jacobians)
    p: np.ndarray  #: the paper robot's parameters (read when closed)
    look_ahead: float  #: l [m]
    frames: np.ndarray  #: (n_tasks,) the tasks' frames in the tree
    kinds: np.ndarray  #: (n_tasks,) their kinds' codes
    bounds: np.ndarray  #: their first rows
    task_rows: tuple | None  #: the registered kinds' tree kernels, by code - 3 (None: built-in kinds only; :mod:`.task_rows`)


@jit
def terms_of(law: Law, extra) -> Terms:
    """The :class:`Terms` of ``law``, with the registered task kinds' tree kernels ``extra`` (or None)."""
    return Terms(law.modes.closed, law.modes.repulsion == RepulsionKind.INERTIAL, law.p, law.base.look_ahead, law.frames, law.kinds,
                 law.bounds, extra)  # fmt: skip


@leaf
def _tree_outputs(T: Tree, law: Terms, ws: StepWork, X: np.ndarray, J: np.ndarray, Jdv: np.ndarray, extra) -> None:
    """X, J, Jdot v of the task list from the tree pass (:mod:`mobman_pin.control.tasks`).

    Per task, at its rows ``law.bounds[t]`` on: a frame's origin (3 rows) or the look-ahead point's x, y (2 rows)
    [m], or a frame's rotation vector log(R) [rad] with the world angular velocity as its rate (3 rows) (the
    built-in kinds, :mod:`.task_rows`); a registered kind's rows from its kernel, ``extra[kind - 3]`` (numba
    first-class functions). ``extra`` is None when the list has built-in kinds only: numba then prunes the
    dispatch; the tuple passed through the loop, even unused, made the paper run 3.66 us a step against 3.28.
    """
    W, Jp, dp, R, t, w = ws.tree, ws.Jp, ws.dp, ws.R, ws.t, ws.w
    nv = J.shape[1]
    for task in range(law.kinds.shape[0]):
        joint = rigid.frame_placement(T, W, law.frames[task], R, t)
        off, kind = law.bounds[task], law.kinds[task]
        if kind == KIND_POSITION:
            rows = task_rows.position_rows(T, W, joint, R, t, ws)
        elif kind == KIND_BASE:
            rows = task_rows.base_rows(T, W, joint, R, t, ws)
        elif kind == KIND_ORIENTATION:
            rows = task_rows.orientation_rows(T, W, joint, R, t, ws)
        elif extra is not None:
            rows = extra[kind - N_BUILT_IN](T, W, joint, R, t, ws)  # a registered kind's rows into w, Jp, dp
        else:
            rows = 0
        for r in range(rows):
            X[off + r], Jdv[off + r] = w[r], dp[r]
            for a in range(nv):
                J[off + r, a] = Jp[r, a]


@leaf
def closed_state_into(q, v, p, look_ahead, T: Tree, oR, ot, kin, dyn) -> None:
    """:func:`state_into` on the paper robot's closed forms (parameters ``p``, the look-ahead [m]), the placements into oR, ot.

    ``kin``: (X, J, Jdot v) and ``dyn``: (Mbar, Vbar, Gbar), written.

    The compiled loop calls it directly (:func:`uses_closed_forms`): through :func:`state_into`, whose arguments
    carry the whole tree, the law and the workspace, the same work took 0.17 us more a step.
    """
    X, J, Jdv = kin
    Mbar, Vbar, Gbar = dyn
    closed_forms.state_into(q, v, p, look_ahead, X, J, Jdv, Mbar, Vbar, Gbar)  # kinematics_into and reduced_into in one
    joint_placements(q, T, oR, ot)


@leaf
def uses_closed_forms(terms: Terms) -> bool:
    """Whether a step's terms come from the closed forms alone (:func:`closed_state_into`, ``closed_forms.rk4_into``).

    The inertial repulsion needs the tree pass's columns as well, so it takes :func:`state_into`.
    """
    return terms.closed and not terms.tree_pass


@leaf
def state_into(q, v, terms: Terms, T: Tree, ws: StepWork, X, J, Jdv, Mbar, Vbar, Gbar) -> None:
    """At (q, v): X (m,), J (m, nv), Jdot v (m,); Mbar, Vbar, Gbar; the joints' placements in ws.tree (oR, ot).

    On the tree (and for the inertial repulsion on the closed forms too) ws.tree holds the whole pass of
    :func:`mobman_pin.engine.rigid.forward_into` at (q, v).
    """
    W = ws.tree
    if terms.closed:
        if terms.tree_pass:  # the inertial repulsion's point Jacobians need the tree pass's columns
            closed_forms.state_into(q, v, terms.p, terms.look_ahead, X, J, Jdv, Mbar, Vbar, Gbar)
            rigid.forward_into(q, v, T, W)
        else:
            closed_state_into(q, v, terms.p, terms.look_ahead, T, W.oR, W.ot, (X, J, Jdv), (Mbar, Vbar, Gbar))
        return
    rigid.forward_into(q, v, T, W)
    rigid.reduced_dynamics_into(T, W, v, Mbar, Vbar, Gbar)
    _tree_outputs(T, terms, ws, X, J, Jdv, terms.task_rows)


@leaf
def accel_from(Mbar, Vbar, Gbar, tau, L, out):
    """v' = Mbar^-1 (tau - Vbar - Gbar) into out (nv,), L scratch (nv, nv)."""
    for i in range(out.shape[0]):
        out[i] = tau[i] - Vbar[i] - Gbar[i]
    cholesky_solve_into(Mbar, out, L, out)


@leaf
def qdot_into(q, v, drive, out):
    """q' = S(q) v (eq. 3, each wheel's sign) into out (nq,); drive = [R, D, sign_r, sign_l]."""
    R, D, sr, sl = drive[0], drive[1], drive[2], drive[3]
    wr, wl = sr * v[0], sl * v[1]
    rim = 0.5 * R * (wr + wl)
    out[0], out[1], out[2] = rim * math.cos(q[2]), rim * math.sin(q[2]), 0.5 * R / D * (wr - wl)
    for i in range(2, v.shape[0]):
        out[i + 1] = v[i]


@leaf
def rk4_into(q, v, tau, dt, a1, terms: Terms, T: Tree, ws: StepWork, q_next, v_next, v_int) -> None:
    """One RK4 step of q' = S v, v' = forward dynamics, tau held, without allocating.

    ``a1`` (nv,): v' at (q, v) (the law has Mbar, Vbar, Gbar there: :func:`accel_from`). Writes q_next (nq,),
    v_next (nv,) and the integral of v over the step (nv,). Overwrites ws.tree's placements.

    On the closed forms it is :func:`mobman_pin.engine.closed_forms.rk4_into`, the same steps (the paper robot's
    wheel signs are +1).
    """
    if terms.closed:
        closed_forms.rk4_into(q, v, tau, dt, terms.p, a1, (ws.kq, ws.kv, ws.qs, ws.vs, ws.Mbar, ws.Vbar, ws.Gbar, ws.L), q_next, v_next, v_int)
        return
    kq, kv, qs, vs, W = ws.kq, ws.kv, ws.qs, ws.vs, ws.tree
    nq, nv = q.shape[0], v.shape[0]
    qdot_into(q, v, T.drive, kq[0])
    for i in range(nv):
        kv[0, i] = a1[i]
    for s in range(1, 4):
        h = dt if s == 3 else 0.5 * dt
        for i in range(nq):
            qs[i] = q[i] + h * kq[s - 1, i]
        for i in range(nv):
            vs[i] = v[i] + h * kv[s - 1, i]
        qdot_into(qs, vs, T.drive, kq[s])
        # the stage inline: a stage function taking (law, T, ws) cost 0.14 us more a stage (paper robot, measured)
        rigid.forward_into(qs, vs, T, W)
        rigid.reduced_dynamics_into(T, W, vs, ws.Mbar, ws.Vbar, ws.Gbar)
        accel_from(ws.Mbar, ws.Vbar, ws.Gbar, tau, ws.L, kv[s])
    w = dt / 6.0
    for i in range(nq):
        q_next[i] = q[i] + w * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
    for i in range(nv):
        v_next[i] = v[i] + w * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])
        # the stages' v are v + (dt/2) k1, v + (dt/2) k2, v + dt k3: their weighted sum, without keeping them
        v_int[i] = w * (6.0 * v[i] + dt * (kv[0, i] + kv[1, i] + kv[2, i]))


@leaf
def energy_at(q, v, Mbar, terms: Terms, T: Tree, ws: StepWork) -> float:
    """T + U [J] at the state of the last :func:`state_into` (Mbar its)."""
    if terms.closed:
        return closed_forms.energy_from(Mbar, q, v, terms.p)
    return rigid.energy_from(T, ws.tree, Mbar, v)


__all__ = ["StepWork", "accel_from", "closed_state_into", "energy_at", "qdot_into", "rk4_into", "state_into", "step_workspace", "uses_closed_forms"]
