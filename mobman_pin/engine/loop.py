"""The whole run with obstacles in one compiled loop (numba), for any robot.

Per step, inside numba: the model's terms (:mod:`.terms`: the paper robot's
closed forms, or the tree kernels of :mod:`.rigid` for any other robot), the
link placements (:mod:`.tree`), the link-obstacle pairs with temporal
coherence (:mod:`mobman_pin.geometry.pairs`, GJK of :mod:`mobman_pin.geometry.gjk`),
the repulsion (whole-body or the paper's), the detour's state machine
(:mod:`mobman_pin.control.escape`), the torque law with the null-space posture,
the joint holds and the torque QP (:mod:`.law`), the stop rules
(:func:`mobman_pin.sim.stop.stop_check`), the recording and the RK4 step
(:mod:`.terms`). Each of these is the same function the
Python path (:class:`~mobman_pin.control.controller.PotentialFieldController`
with :func:`mobman_pin.sim.simulate`) calls, compiled here; the two
are held equal per query and over the paper run (``tests/test_loop.py``).

Python builds the arrays once (:func:`pack`) and reads the records back. The
loop runs in chunks of simulated time so that the progress bar moves and
Ctrl-C is heard; a run that ends early keeps every row computed.

It runs any robot with any task list (frame positions and orientations, the
base point), the corrected or printed law, whole-body, inertial or paper
repulsion, limits on or off, and escape ``"detour"`` or ``"none"``;
:func:`mobman_pin.engine.capability.unsupported` says why not otherwise (then
:mod:`mobman_pin.pipeline` takes the Pinocchio path).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from .._validation import as_positive, as_vector
from ..control import escape
from ..control.controller import PotentialFieldController
from ..control.law import (  # fmt: skip
    Goal,
    Law,
    fade_push,
    law_free,
    law_front,
    law_guided,
    law_held,
    law_limited,
    law_workspace,
)
from ..control.modes import RepulsionKind
from ..control.potentials import firas_magnitude, pair_push
from ..control.tasks import task_error_into
from ..exceptions import InputError, UnreachableError
from ..geometry import gjk, pairs
from ..geometry.footprint import base_extent
from ..geometry.proximity import ShapeArrays
from ..jit import jit, leaf, thread_count, threaded
from ..numerics.linalg import (
    cholesky_factor_into,
    forward_substitute,
    orthonormalize,
    symmetric_pinv_apply,
)
from ..planner import guide, route
from ..sim.result import SimulationResult, record_steps, row_floats  # fmt: skip
from ..sim.stop import (
    AT_REST,
    BLOWUP,
    COLLISION,
    CONVERGED,
    INTERRUPTED,
    NO_PROGRESS,
    NONFINITE_STATE,
    NONFINITE_TORQUE,
    RUNNING,
    StopCriteria,
    StopSettings,
    new_counters,
    saturation_note,
    stop_check,
    stop_message,
)
from . import capability, closed_forms, rigid, task_rows, terms, tree

#: the SVD's warm start U is made orthonormal again every this many steps (:func:`mobman_pin.dynamics.linalg.orthonormalize`):
#: it drifts by about 2e-16 a step, so sigma_min stays within 4e-15 of J's (at 1 it would cost 0.15 us a step)
ORTHONORMALIZE_EVERY = 16


class Steps(NamedTuple):
    """The steps one :func:`run_chunk` call takes: k0 .. k1 - 1 of a run of n_steps (rows 0 .. n_steps)."""

    k0: int
    k1: int
    n_steps: int
    dt: float  #: [s]
    has_goal: bool  #: whether the stop rules read the goal (False: the per-query checks of :func:`law_at`)
    replan: bool  #: whether the run may stop at a step to take a new route (:data:`REPLAN`; not in a batch)


class Carry(NamedTuple):
    """The state a run carries from chunk to chunk (:func:`new_carry`); every array is written in place."""

    q: np.ndarray  #: (nq,)
    v: np.ndarray  #: (nv,)
    work: np.ndarray  #: (1,) the work of the torques so far [J]
    counters: np.ndarray  #: the stop rules' counters (:func:`mobman_pin.sim.stop.new_counters`)
    detour_state: np.ndarray  #: the detour's state machine (:func:`mobman_pin.control.escape.new_detour_state`)
    sense: np.ndarray  #: (no,) the detour's sense per obstacle
    guide_state: np.ndarray  #: the guided planner's carrot and phase (:data:`mobman_pin.planner.guide.GUIDE_STATE` slots)
    U_svd: np.ndarray  #: (m, m) the SVD's warm start (the task rows' left singular vectors)
    moved: np.ndarray  #: (nl,) the links' summed motion bounds [m]
    coherence: pairs.Coherence  #: the pairs' memory (:func:`mobman_pin.geometry.pairs.new_pair_state`)
    prev_R: np.ndarray  #: (nl, 3, 3) the links' last placements
    prev_t: np.ndarray  #: (nl, 3) [m]


class Records(NamedTuple):
    """The rows a run writes, named as :class:`~mobman_pin.sim.SimulationResult` names them."""

    q: np.ndarray  #: (n, nq)
    v: np.ndarray  #: (n, nv)
    tau: np.ndarray  #: (n, nv) [N m]
    X: np.ndarray  #: (n, m) [m]
    task_error: np.ndarray  #: (n,) [m]; NaN until written
    clearance: np.ndarray  #: (n, no) [m]
    lateral_slip: np.ndarray  #: (n,) [m/s]; 0 at row 0
    sigma_min: np.ndarray  #: (n,)
    energy: np.ndarray  #: (n,) [J]
    energy_balance: np.ndarray  #: (n,) [J]
    tau_request: np.ndarray  #: (n, nv) tau* before the torque QP [N m]


class BasePairs(NamedTuple):
    """The detour's input of one step: per obstacle, the nearest pair of a base link within rho0 (:func:`repulsion`)."""

    obstacle: np.ndarray  #: (no,) int
    normal: np.ndarray  #: (no, 2) the pair's offset in the floor plane, robot minus obstacle [m]
    dist: np.ndarray  #: (no,) [m]


class Packed(NamedTuple):
    """Everything the loop reads, built once per run by :func:`pack`."""

    law: Law
    goal: Goal
    tree: tree.Tree
    shapes: ShapeArrays  #: the links and obstacles as gjk shapes
    reach: np.ndarray  #: (nl,) each link shape's reach [m] (pairs.shape_reach)
    task_rows: tuple | None  #: the registered task kinds' tree kernels, compiled; None: built-in kinds only (:mod:`.task_rows`)


def pack(controller: PotentialFieldController, dt: float, *, closed_forms: bool = True) -> Packed:
    """The arrays of ``controller``'s law for the loop: the compiled engine's one capability check.

    ``closed_forms``: the paper robot's terms from its generated closed forms (5x faster); False takes them from
    the tree kernels, as for every other robot.

    Raises:
        InputError: what the loop cannot run (:func:`mobman_pin.engine.capability.unsupported` says why).
    """
    why = capability.unsupported(controller)
    if why is not None:
        raise InputError(why)
    robot = controller.robot
    law, goal = controller.law_arrays(dt)
    # the closed forms (5x faster than the tree: bench_robots) have the paper's tasks; any other list runs on the tree
    closed = bool(closed_forms and robot.params is not None and controller.tasks.is_paper)
    law = law._replace(modes=law.modes._replace(closed=closed))
    shapes = controller.proximity.shape_arrays()
    reach = np.array([pairs.shape_reach(k, s) for k, s in zip(shapes.link_kind, shapes.link_size, strict=True)])
    T = tree.pack_tree(robot, controller.proximity.geom_model)
    used = tuple(t.kind for t in controller.tasks.tasks)
    rows = task_rows.compiled_task_rows(T, terms.step_workspace(T, robot.nq, robot.nv), used)
    return Packed(law, goal, T, shapes, reach, rows)


@leaf
def repulsion(q, n_pairs, found, T, oR, ot, law, gamma, base):
    """Gamma_rep (nv,) of :meth:`PotentialFieldController.repulsion` from the step's pairs; returns the base pairs' count.

    ``found``: the step's pairs (:class:`mobman_pin.geometry.pairs.FoundPairs`, the first ``n_pairs``); ``T`` the tree
    and (oR, ot) its placements; ``law``: :class:`~mobman_pin.control.law.Law`. Whole-body mode: FIRAS at each pair within rho0,
    (J_p S)^T f, into ``gamma``. ``base`` (:class:`BasePairs`, the detour's input): per obstacle, the nearest
    pair of a base link within rho0. Paper mode: :func:`paper_repulsion`.
    """
    index, dist, points = found.ids, found.dist, found.points
    base_obs, base_normal, base_dist = base
    geom_joint = T.geom_joint
    gamma[:] = 0.0
    k0, rho0, influence = law.firas
    whole_body = law.modes.repulsion == RepulsionKind.WHOLE_BODY
    n_base = 0
    for j in range(n_pairs):
        d = dist[j]
        if not (0.0 < d < rho0):
            continue
        link = index[j, 1]
        joint = geom_joint[link]
        ex = points[j, 0, 0] - points[j, 1, 0]
        ey = points[j, 0, 1] - points[j, 1, 1]
        ez = points[j, 0, 2] - points[j, 1, 2]
        if joint == 1:  # a base link: the nearest per obstacle is the detour's
            k = index[j, 0]
            m = 0
            while m < n_base and base_obs[m] != k:
                m += 1
            if m == n_base or d < base_dist[m]:
                base_obs[m], base_normal[m, 0], base_normal[m, 1], base_dist[m] = k, ex, ey, d
                if m == n_base:
                    n_base += 1
        if not whole_body:
            continue
        f = pair_push(d, ex, ey, ez, k0, influence[index[j, 0], link])  # the pair's own influence (rho0, or capped at the goal)
        if f == 0.0:
            continue
        tree.add_point_force(gamma, joint, (points[j, 0, 0], points[j, 0, 1], points[j, 0, 2]), (f * ex, f * ey, f * ez), q[2], T,
                             oR, ot)  # fmt: skip
    return n_base


class InertialWork(NamedTuple):
    """Scratch of :func:`inertial_repulsion` (nv reduced velocities)."""

    L: np.ndarray  #: (nv, nv) Mbar's Cholesky factor
    Jp: np.ndarray  #: (3, nv) a point's Jacobian
    Y: np.ndarray  #: (3, nv) L^-1 Jp^T, by rows
    G: np.ndarray  #: (3, 3) Jp Mbar^-1 Jp^T
    V: np.ndarray  #: (3, 3) its eigenvectors
    D: np.ndarray  #: (3, 3) its eigenvalues' sweep
    a: np.ndarray  #: (3,) the pair's push [m/s^2]
    f: np.ndarray  #: (3,) Lambda_p a [N]
    dp: np.ndarray  #: (3,) scratch


@jit
def inertial_workspace(nv):
    """Scratch for :func:`inertial_repulsion`."""
    return InertialWork(np.zeros((nv, nv)), np.empty((3, nv)), np.empty((3, nv)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)),
                        np.empty(3), np.empty(3), np.empty(3))  # fmt: skip


@leaf
def inertial_repulsion(n_pairs, found, T, W, Mbar, firas, base_row, gamma, F_extra, iw):
    """The inertial repulsion of :meth:`PotentialFieldController.repulsion` into gamma (nv,) and F_extra (m,).

    Each pair within rho0 asks its link's point for the FIRAS acceleration a [m/s^2] along the pair's offset:
    gamma += J_p^T Lambda_p a with Lambda_p = (J_p Mbar^-1 J_p^T)^+ (rcond 1e-2: the directions the point cannot move
    in are dropped), J_p the point's Jacobian (:func:`mobman_pin.engine.rigid.point_terms_into`, at the state of
    ``W``); with a base task (its first row ``base_row`` >= 0), a base link's pair pushes the base point instead
    (F_extra[base_row : base_row + 2] += a's x, y). Returns False when Mbar is
    not positive definite (gamma is then NaN: the run stops as diverged).
    """
    index, dist, points = found.ids, found.dist, found.points
    gamma[:] = 0.0
    F_extra[:] = 0.0
    k0, rho0, influence = firas
    nv = gamma.shape[0]
    factored = False
    L, Jp, Y, G, a, f = iw.L, iw.Jp, iw.Y, iw.G, iw.a, iw.f
    for j in range(n_pairs):
        d = dist[j]
        if not (0.0 < d < rho0):
            continue
        ex = points[j, 0, 0] - points[j, 1, 0]
        ey = points[j, 0, 1] - points[j, 1, 1]
        ez = points[j, 0, 2] - points[j, 1, 2]
        m = pair_push(d, ex, ey, ez, k0, influence[index[j, 0], index[j, 1]])
        if m == 0.0:
            continue
        a[0], a[1], a[2] = m * ex, m * ey, m * ez
        joint = T.geom_joint[index[j, 1]]
        if joint == 1 and base_row >= 0:  # the base's links push the base point L (a sideways force on a link only turns the platform)
            F_extra[base_row] += a[0]
            F_extra[base_row + 1] += a[1]
            continue
        if not factored:
            if not cholesky_factor_into(Mbar, L):
                gamma[:] = np.nan
                return False
            factored = True
        rigid.point_terms_into(T, W, joint, (points[j, 0, 0], points[j, 0, 1], points[j, 0, 2]), Jp, iw.dp)
        for r in range(3):
            forward_substitute(L, Jp[r], Y[r])
        for r in range(3):
            for s in range(3):
                t = 0.0
                for k in range(nv):
                    t += Y[r, k] * Y[s, k]
                G[r, s] = t
        symmetric_pinv_apply(G, a, 1e-2, iw.V, iw.D, f)
        for k in range(nv):
            gamma[k] += Jp[0, k] * f[0] + Jp[1, k] * f[1] + Jp[2, k] * f[2]
    return True


@jit
def paper_repulsion(X, S, ws, scratch, law, F_extra):
    """The paper's repulsion into F_extra (5,): FIRAS on A (X[0:3]) and on the base point (X[3:5], with the platform's radius).

    ``S``: the shapes (:class:`~mobman_pin.geometry.proximity.ShapeArrays`); ``ws``, ``scratch``: GJK's and the pairs'.
    """
    obs_kind = S.obs_kind
    F_extra[:] = 0.0
    k0, rho0, _ = law.firas
    for k in range(obs_kind.shape[0]):
        for which in range(2):
            if which == 0:
                d, nx, ny, nz = pairs.point_distance((X[0], X[1], X[2]), 0.0, k, S, ws, scratch)
            else:
                d, nx, ny, nz = pairs.point_distance((X[3], X[4], 0.0), law.base.radius, k, S, ws, scratch)
            if 0.0 < d < rho0:
                mag = firas_magnitude(d, k0, rho0)
                if which == 0:
                    F_extra[0] += mag * nx
                    F_extra[1] += mag * ny
                    F_extra[2] += mag * nz
                else:
                    F_extra[3] += mag * nx
                    F_extra[4] += mag * ny


@leaf
def record_row(k, q, v, tau, X, tau_star, clear, rec):
    """Row k of the records (:class:`Records`): q, v, tau, X, tau* and the clearances."""
    r_q, r_v, r_tau, r_X, r_request, r_clear = rec.q, rec.v, rec.tau, rec.X, rec.tau_request, rec.clearance
    for i in range(q.shape[0]):
        r_q[k, i] = q[i]
    for i in range(v.shape[0]):
        r_v[k, i], r_tau[k, i], r_request[k, i] = v[i], tau[i], tau_star[i]
    for i in range(X.shape[0]):
        r_X[k, i] = X[i]
    for i in range(clear.shape[0]):
        r_clear[k, i] = clear[i]


@jit
def run_chunk(steps, crit, law, goal, T, S, reach, task_rows, carry, rec):
    """Steps ``steps.k0`` .. ``steps.k1 - 1`` of a run, writing ``carry`` and the rows of ``rec`` in place.

    ``steps``: :class:`Steps`; ``crit``: :class:`mobman_pin.sim.stop.StopSettings`; ``law``, ``goal``,
    ``T`` (the tree), ``S`` (the shapes), ``reach`` and ``task_rows``: of :class:`Packed`; ``carry``: :class:`Carry`;
    ``rec``: :class:`Records`. Returns (code, k): the stop code of :func:`mobman_pin.sim.stop.stop_check`
    and the last row written.
    """
    k0, k1, n_steps, dt, has_goal, _ = steps
    modes = law.modes
    X_d = goal.X_d
    q, v, work, counters = carry.q, carry.v, carry.work, carry.counters
    detour_state, sense, U_svd, co_moved = carry.detour_state, carry.sense, carry.U_svd, carry.moved
    guide_state = carry.guide_state
    coherence, prev_R, prev_t = carry.coherence, carry.prev_R, carry.prev_t
    r_err, r_slip, r_smin, r_energy, r_balance = rec.task_error, rec.lateral_slip, rec.sigma_min, rec.energy, rec.energy_balance
    link_kind, link_center_local, obs_kind = S.link_kind, S.link_center, S.obs_kind
    nq, nv, m = q.shape[0], v.shape[0], X_d.shape[0]
    nl, no = link_kind.shape[0], obs_kind.shape[0]
    sw = terms.step_workspace(T, nq, nv)
    oR, ot = sw.tree.oR, sw.tree.ot  # the joints' placements at the law's state (terms.state_into)
    gR, gt = np.empty((nl, 3, 3)), np.empty((nl, 3))
    centers = np.empty((nl, 3))
    found = pairs.new_found_pairs(nl, no)
    clear = found.clearance
    ws = gjk.workspace()
    scratch = pairs.new_pair_scratch(nl)
    gamma, F_extra, shift, park = np.zeros(nv), np.zeros(m), np.zeros(4), np.zeros(3)
    base = BasePairs(np.empty(max(no, 1), dtype=np.int64), np.empty((max(no, 1), 2)), np.empty(max(no, 1)))
    base_obs, base_normal, base_dist = base
    tau, tau_star, Xdot = np.empty(nv), np.empty(nv), np.empty(m)
    rho0 = law.firas.rho0
    X, J, Jdv = np.empty(m), np.empty((m, nv)), np.empty(m)
    Mbar, Vbar, Gbar, a1 = np.empty((nv, nv)), np.empty(nv), np.empty(nv), np.empty(nv)
    L_chol = np.empty((nv, nv))
    q_next, v_next, v_int = np.empty(nq), np.empty(nv), np.empty(nv)
    lw = law_workspace(m, nv)
    iw = inertial_workspace(nv)
    # the paper robot's closed forms called directly (terms.uses_closed_forms): through the calls that carry the tree,
    # the law and the workspace, the same state, energy and RK4 took 0.34 us more a step
    model = terms.terms_of(law, task_rows)
    closed = terms.uses_closed_forms(model)
    p_closed, look_ahead = law.p, law.base.look_ahead
    rk = (sw.kq, sw.kv, sw.qs, sw.vs, sw.Mbar, sw.Vbar, sw.Gbar, sw.L)  # closed_forms.rk4_into's scratch
    # the tuples the step passes, built once: a tuple of arrays built in the loop took a reference count (an atomic
    # increment and decrement) per array per step, 0.2 us a step in all; their arrays are written in place
    state, outs, kin, dyn, torques = (q, v), (X, J, Jdv), (J, Jdv, Xdot), (Mbar, Vbar, Gbar), (tau, tau_star)
    poses = pairs.LinkPoses(gR, gt, centers, co_moved)
    kinds, bounds, rot, e, base_row, guide_v, tree_w = law.kinds, law.bounds, lw.rot, lw.e, law.base_row, law.guide, sw.tree
    path, q_goal = goal.path, goal.q_goal
    for k in range(k0, k1):
        # --- the law at (q, v)
        if closed:
            terms.closed_state_into(q, v, p_closed, look_ahead, T, oR, ot, outs, dyn)
        else:
            terms.state_into(q, v, model, T, sw, X, J, Jdv, Mbar, Vbar, Gbar)
        task_error_into(X, X_d, kinds, bounds, rot, e)  # law_front shifts it in place
        err2 = 0.0
        for r in range(m):
            err2 += e[r] ** 2
        err = math.sqrt(err2)  # |X - X_d| of the real goal (log(R R_d^T) on orientation rows): the detour's input and the stop rules'
        nb = base_row
        n_base = 0
        if no > 0:
            tree.geometry_placements(T, oR, ot, gR, gt)
            pairs.track_links(gR, gt, prev_R, prev_t, co_moved, reach, link_center_local, centers, k == 0)
            n_pairs = pairs.coherent_pairs(S, poses, rho0, coherence, found, ws, scratch)
            n_base = repulsion(q, n_pairs, found, T, oR, ot, law, gamma, base)
            if modes.repulsion == RepulsionKind.PAPER:
                paper_repulsion(X, S, ws, scratch[0], law, F_extra)
            elif modes.repulsion == RepulsionKind.INERTIAL:
                inertial_repulsion(n_pairs, found, T, tree_w, Mbar, law.firas, base_row, gamma, F_extra, iw)
            fade_push(err, modes.goal_scaled, law.goal_scaling, gamma, F_extra)  # the repulsion faded near the goal (GoalScaling)
        if modes.detour:
            escape.detour_update(detour_state, sense, err, (X[nb], X[nb + 1]), (X_d[nb], X_d[nb + 1]), base, n_base, law.detour)
            shift[0], shift[1] = detour_state[escape.OFFSET_X], detour_state[escape.OFFSET_Y]
            shift[2], shift[3] = shift[0], shift[1]
        if modes.guided:  # the carrot along the route, then the parking phase (mobman_pin.planner.guide)
            guide.guide_step(guide_state, path, q, q_goal, (X[nb], X[nb + 1]), (X_d[nb], X_d[nb + 1]), look_ahead, guide_v, shift,
                             park)  # fmt: skip
            if steps.replan and guide.needs_route(guide_state, guide_v):
                return REPLAN, k  # L left the tube: Python plans from q and this step runs again on the new route
        # the torque law: the step PotentialFieldController.__call__ takes (law_step)
        if k % ORTHONORMALIZE_EVERY == 0:
            orthonormalize(U_svd)
        # law_step's sequence, its calls written out here: through law_step (a leaf taking the step's tuples),
        # the paper run took 0.2-0.3 us a step more (3.48-3.54 against 3.24-3.32 us, alternating processes);
        # test_loop holds this law to the controller's law_step per query
        done = False
        n_held = law_front(q, v, outs, F_extra, shift, goal, law, Xdot, lw)
        if modes.guided:  # the guided planner: the wheels serve the base point, the joints go to the goal's
            done, smin, _ = law_guided(state, kin, dyn, gamma, park, goal, law, torques, U_svd, lw, n_held)
        elif n_held == 0:
            done, smin, _ = law_free(J, Mbar, Vbar, Gbar, gamma, v, law, tau, tau_star, U_svd, lw)
        else:
            smin, _ = law_held(J, Mbar, Vbar, Gbar, gamma, v, law, tau_star, lw)
        if not done:
            law_limited(J, Mbar, law, tau, tau_star, lw)
        # --- the records of row k
        record_row(k, q, v, tau, X, tau_star, clear, rec)
        r_smin[k] = smin
        r_energy[k] = closed_forms.energy_from(Mbar, q, v, p_closed) if closed else terms.energy_at(q, v, Mbar, model, T, sw)
        r_balance[k] = r_energy[k] - r_energy[0] - work[0]
        # --- the stop rules
        # stop_check's inputs (sim/stop.stop_inputs, the reference engine's), written out: through stop_inputs the
        # paper run took 4.6 % longer inlined (numba IR: reference counts), 5.7 % as a leaf call, 2 % as a jit call
        # (medians of 21 alternating turns); tests/test_loop.py holds the loop's stops to the reference engine's
        v_max = tau_max = 0.0
        finite = True
        for i in range(nq):
            if not math.isfinite(q[i]):
                finite = False
        for i in range(nv):
            if not math.isfinite(v[i]):
                finite = False
            v_max = max(v_max, abs(v[i]))
            tau_max = max(tau_max, abs(tau[i])) if math.isfinite(tau[i]) else np.inf
        speed2 = 0.0
        for r in range(m):
            speed2 += Xdot[r] ** 2
        min_clear = np.inf
        for i in range(no):
            min_clear = min(min_clear, clear[i])
        speed = math.sqrt(speed2)
        err_stop = guide.goal_error(err, crit.goal_tolerance, q, q_goal, guide_v) if modes.guided else err
        code = stop_check(k, finite, v_max, tau_max, min_clear, err_stop, speed, has_goal, counters, crit)
        if has_goal and code != NONFINITE_STATE and code != COLLISION and code != NONFINITE_TORQUE and code != BLOWUP:
            r_err[k] = err
        if code != RUNNING or k == n_steps:
            return code, k
        if closed:  # the closed forms' (their 5 x 5 solve compiled for its size), terms.rk4_into's closed branch
            closed_forms.accel_from(Mbar, Vbar, Gbar, tau, L_chol, a1)
            closed_forms.rk4_into(q, v, tau, dt, p_closed, a1, rk, q_next, v_next, v_int)
        else:
            terms.accel_from(Mbar, Vbar, Gbar, tau, L_chol, a1)
            terms.rk4_into(q, v, tau, dt, a1, model, T, sw, q_next, v_next, v_int)
        for i in range(nv):
            work[0] += tau[i] * v_int[i]
        phi_mid = 0.5 * (q[2] + q_next[2])
        r_slip[k + 1] = abs(math.sin(phi_mid) * (q_next[0] - q[0]) - math.cos(phi_mid) * (q_next[1] - q[1])) / dt
        q[:] = q_next
        v[:] = v_next
    return RUNNING, k1 - 1



class LawAt(NamedTuple):
    """The compiled law at one state (:func:`law_at`)."""

    tau: np.ndarray  #: (nv,) [N m]
    tau_request: np.ndarray  #: (nv,) tau* before the torque QP [N m]
    X: np.ndarray  #: (m,)
    clearance: np.ndarray  #: (no,) [m]
    sigma_min: float


def law_at(controller: PotentialFieldController, q: np.ndarray, v: np.ndarray, *, closed_forms: bool = True) -> LawAt:
    """What the loop's first step computes at (q, v), with a fresh state (no detour under way): per-query checks."""
    P = pack(controller, 1e-3, closed_forms=closed_forms)
    rec = _records(0, P)
    _run(P, np.array(q, dtype=float), np.array(v, dtype=float), 0, 1e-3, StopCriteria(), rec, None, 1.0, has_goal=False)
    return LawAt(rec.tau[0], rec.tau_request[0], rec.X[0], rec.clearance[0], float(rec.sigma_min[0]))


def warm_up(P: Packed, q0: np.ndarray, dt: float) -> None:
    """Compile the loop (or load it from numba's disk cache): one step of ``P`` from (q0 (nq,), 0), its result dropped."""
    _run(P, np.array(q0, dtype=float), np.zeros(_nv(P)), 1, dt, StopCriteria(), _records(1, P), None, dt)


def simulate_compiled(
    controller: PotentialFieldController, q0: np.ndarray, *, duration: float, dt: float, stop: StopCriteria = StopCriteria(),
    obstacle_names: Sequence[str] = (), progress: Callable[[int], None] | None = None, q_goal: np.ndarray | None = None,
    chunk: float = 1.0, packed: Packed | None = None, should_stop: Callable[[], bool] | None = None,
) -> SimulationResult:  # fmt: skip
    """:func:`mobman_pin.sim.simulate` of ``controller`` from (q0, 0), in the compiled loop.

    ``chunk``: the simulated time [s] per compiled call (the progress bar's pace). ``packed``: the
    controller's :func:`pack` at this dt, if the caller made it already. ``should_stop()`` is asked
    after every chunk; when it is true the run ends there as ``interrupted``.

    Raises:
        InputError: a law the loop cannot run (:func:`mobman_pin.engine.capability.unsupported`).
        DivergenceError, CollisionError, LocalMinimumError, RunInterrupted: with ``.result`` holding every step computed.
    """
    robot = controller.robot
    q0 = as_vector("q0", q0, robot.nq)
    duration, dt = as_positive("duration", duration), as_positive("dt", dt)
    n_steps = record_steps(duration, dt, row_floats(robot.nq, robot.nv, controller.tasks.dim, len(controller.obstacles)))
    P = pack(controller, dt) if packed is None else packed
    rec = _records(n_steps, P)
    counters = new_counters()
    start = time.perf_counter()
    g = controller.guide
    if g is not None:
        g.reset()
    code, k = _run(P, np.array(q0, dtype=float), np.zeros(robot.nv), n_steps, dt, stop, rec, progress, chunk, counters=counters,
                   replan=None if g is None else g.replan, guide_state=None if g is None else g.state,
                   should_stop=should_stop)  # fmt: skip
    wall = time.perf_counter() - start
    rows = {name: a[: k + 1] for name, a in rec._asdict().items()}
    obstacle_names = list(obstacle_names) or [o.name for o in controller.obstacles]
    t = np.arange(k + 1) * dt
    status, error, message = "finished", None, f"ran the full {duration:g} s"
    if code != RUNNING:
        v_max, tau_max = float(np.abs(rows["v"][k]).max()), float(np.abs(rows["tau"][k]).max())
        status, error, message = stop_message(code, k * dt, stop, float(rows["task_error"][k]), counters, rows["clearance"][k],
                                              obstacle_names, v_max, tau_max)  # fmt: skip
    if status == "local minimum":
        message += saturation_note(robot, rows["tau"][max(0, k - 100) : k + 1])
    result = SimulationResult(
        t=t, **rows, status=status, message=message, obstacle_names=tuple(obstacle_names), wall_time=wall, X_d=P.goal.X_d,
        tau_names=(*robot.wheel_joints, *robot.joint_names), effort_limit=robot.effort_limit.copy(),
        joint_lower=robot.joint_lower.copy(), joint_upper=robot.joint_upper.copy(), velocity_limit=robot.velocity_limit.copy(),
        q_goal=None if q_goal is None else np.asarray(q_goal, dtype=float),
    )  # fmt: skip
    if error is not None:
        raise error(message, result)
    return result


@jit
def new_carry(q, nv, m, nl, no, nt):
    """The state a run starts with from configuration q (copied; v = 0, nv of them; m task rows): nothing computed, no detour."""
    return Carry(q.copy(), np.zeros(nv), np.zeros(1), new_counters(), escape.new_detour_state(), np.zeros(max(no, 1)),
                 np.zeros(guide.GUIDE_STATE), np.eye(m),
                 np.zeros(nl), pairs.new_pair_state(no, nl, nt), np.zeros((nl, 3, 3)), np.zeros((nl, 3)))  # fmt: skip


@jit
def new_records(n, nq, nv, m, no):
    """Empty records of n rows; the task error NaN and the slip 0 until written."""
    return Records(
        np.empty((n, nq)), np.empty((n, nv)), np.empty((n, nv)), np.empty((n, m)), np.full(n, np.nan), np.empty((n, no)), np.zeros(n),
        np.empty(n), np.empty(n), np.empty(n), np.empty((n, nv)),
    )  # fmt: skip


class BatchOut(NamedTuple):
    """What :func:`rollout_batch` keeps of N runs (one row each, written by :func:`rollout_row`)."""

    code: np.ndarray  #: (N, 2) int: the stop code and the last row
    q: np.ndarray  #: (N, nq) the final configurations
    v: np.ndarray  #: (N, nv)
    clearance: np.ndarray  #: (N, no) the smallest clearance per obstacle [m]
    task_error: np.ndarray  #: (N,) the final |X - X_d| [m]


@threaded
def rollout_row(i, runs, n_steps, dt, crit, law, T, S, reach, task_rows, out):
    """Run ``i`` of a batch (:class:`Runs`' row i) from its start to its stop, its outcome into row i of ``out``.

    Compiled without the GIL (:data:`mobman_pin.jit.threaded`), so that :func:`rollout_batch`'s threads run
    rows side by side. ``crit``: :class:`mobman_pin.sim.stop.StopSettings`; ``law``, ``T``, ``S``, ``reach``:
    of :class:`Packed`; ``out``: :class:`BatchOut`.
    """
    Q0, KP, KV, XD, QR, QG, PATH = runs
    nl, no, nt = S.link_kind.shape[0], S.obs_kind.shape[0], S.tris.shape[0]
    nq, nv, n_rows = Q0.shape[1], law.effort.shape[0], XD.shape[1]
    n = n_steps + 1
    rec = new_records(n, nq, nv, n_rows, no)
    code, k = run_chunk(Steps(0, n, n_steps, dt, True, False), crit, law, Goal(XD[i], KP[i], KV[i], QR[i], QG[i], PATH[i]), T, S, reach,
                        task_rows, new_carry(Q0[i], nv, n_rows, nl, no, nt), rec)  # fmt: skip
    out.code[i, 0], out.code[i, 1] = code, k
    out.q[i], out.v[i] = rec.q[k], rec.v[k]
    for o in range(no):
        m = np.inf
        for r in range(k + 1):
            m = min(m, rec.clearance[r, o])
        out.clearance[i, o] = m
    out.task_error[i] = rec.task_error[k]


def rollout_batch(runs: Runs, n_steps: int, dt: float, crit: StopSettings, law: Law, T: tree.Tree, S: ShapeArrays,
                  reach: np.ndarray, task_rows: tuple | None) -> BatchOut:  # fmt: skip
    """N runs of the loop at once on every core, one per row of ``runs`` (:class:`Runs`), by :func:`rollout_row`.

    One thread per core takes the next row until none is left; each row runs compiled without the GIL. (Not
    numba's prange: its parallel functions take no tuple that holds tuples, and :class:`Law` holds its settings
    as NamedTuples.)
    """
    N, nq = runs.Q0.shape
    nv, no = law.effort.shape[0], S.obs_kind.shape[0]
    out = BatchOut(np.zeros((N, 2), dtype=np.int64), np.empty((N, nq)), np.empty((N, nv)), np.empty((N, no)), np.empty(N))
    if N == 0:
        return out
    rows = iter(range(N))  # shared by the threads: next() on a range iterator holds the GIL
    lock = threading.Lock()

    def work() -> None:
        while True:
            with lock:
                i = next(rows, None)
            if i is None:
                return
            rollout_row(i, runs, n_steps, dt, crit, law, T, S, reach, task_rows, out)

    threads = [threading.Thread(target=work, name=f"rollout-{j}") for j in range(min(N, thread_count()))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return out


class Runs(NamedTuple):
    """The rows of a batch: one run per row (:func:`rollout_batch`)."""

    Q0: np.ndarray  #: (N, nq) the starts
    KP: np.ndarray  #: (N, m) [1/s^2]
    KV: np.ndarray  #: (N, m) [1/s]
    XD: np.ndarray  #: (N, m) the goal outputs
    QR: np.ndarray  #: (N, nv - 2) the posture references
    QG: np.ndarray  #: (N, nq) the guided planner's goal configurations (read when it is on)
    PATH: np.ndarray  #: (N, n, 3) its routes


class BatchResult(NamedTuple):
    """N runs of :func:`simulate_batch`."""

    status: tuple[str, ...]  #: per run: "converged", "finished", "diverged", "collision", "local minimum"
    steps: np.ndarray  #: (N,) the rows each run computed (the stop step + 1)
    q: np.ndarray  #: (N, nq) the final configurations
    v: np.ndarray  #: (N, nv) the final reduced velocities
    min_clearance: np.ndarray  #: (N, n_obstacles) [m]
    task_error: np.ndarray  #: (N,) the final |X - X_d| [m] (NaN when the run stopped on a collision or divergence)
    wall_time: float  #: [s]


def simulate_batch(
    controller: PotentialFieldController, q0: np.ndarray, *, duration: float, dt: float, kp: np.ndarray | None = None,
    kv: np.ndarray | None = None, X_d: np.ndarray | None = None, stop: StopCriteria = StopCriteria(),
) -> BatchResult:  # fmt: skip
    """N runs of ``controller``'s law with its obstacles in one compiled call over every core.

    ``q0`` (N, nq) the starts; ``kp``, ``kv`` (N,) or (N, m) and ``X_d`` (N, m) vary the gains and the
    goal per run (default: the controller's). Only the outcomes are kept, not the trajectories. Under the
    guided planner each start gets its own route (:func:`mobman_pin.planner.route.plan_route`) to the
    controller's goal configuration, which also stays the parking's and the stop rule's.

    Raises:
        InputError: a law the loop cannot run, or arrays of the wrong shape.
        UnreachableError: under the guided planner, a start with no way to the goal (the message names its row).
    """
    P = pack(controller, as_positive("dt", dt))
    Q0 = np.asarray(q0, dtype=float)
    nq, m = controller.robot.nq, controller.tasks.dim
    if Q0.ndim != 2 or Q0.shape[1] != nq or not np.all(np.isfinite(Q0)):
        raise InputError(f"q0 must be a finite array of shape (N, {nq}), got shape {Q0.shape}")
    N = Q0.shape[0]

    def rows(name: str, value: np.ndarray | None, default: np.ndarray) -> np.ndarray:
        if value is None:
            return np.tile(default, (N, 1))
        a = np.asarray(value, dtype=float)
        a = np.repeat(a[:, None], m, axis=1) if a.ndim == 1 else a
        if a.shape != (N, m) or not np.all(np.isfinite(a)):
            raise InputError(f"{name} must be finite, of shape ({N},) or ({N}, {m}), got shape {np.shape(value)}")
        return np.ascontiguousarray(a)

    KP, KV, XD = rows("kp", kp, P.goal.kp), rows("kv", kv, P.goal.kv), rows("X_d", X_d, P.goal.X_d)
    n_steps = record_steps(as_positive("duration", duration), dt, 0)  # only the outcomes are kept: no records to bound
    start = time.perf_counter()
    QR, QG, PATH = np.tile(P.goal.q_ref, (N, 1)), np.tile(P.goal.q_goal, (N, 1)), _routes(controller, Q0, P.goal.path)
    codes, q_end, v_end, clear, err = rollout_batch(Runs(Q0, KP, KV, XD, QR, QG, PATH), n_steps, dt, stop.settings(dt), P.law, P.tree,
                                                    P.shapes, P.reach, P.task_rows)  # fmt: skip
    wall = time.perf_counter() - start
    status = tuple(STATUS[int(code)] for code in codes[:, 0])
    return BatchResult(status, codes[:, 1] + 1, q_end, v_end, clear, err, wall)


#: :func:`run_chunk`'s code for a step that needs a new route (the guided planner's tube left): not a stop
REPLAN = 100

#: a stop code's status
STATUS = {RUNNING: "finished", CONVERGED: "converged", NONFINITE_STATE: "diverged", COLLISION: "collision",
          NONFINITE_TORQUE: "diverged", BLOWUP: "diverged", AT_REST: "local minimum", NO_PROGRESS: "local minimum"}  # fmt: skip


def _routes(controller: PotentialFieldController, Q0: np.ndarray, path: np.ndarray) -> np.ndarray:
    """(N, n, 3): the guided planner's route from each start (padded with its end), or ``path`` for all."""
    g = controller.guide
    if g is None:
        return np.tile(path, (Q0.shape[0], 1, 1))
    if not isinstance(g, guide.GuideState):
        raise InputError(f"a batch plans each start's route with the guided planner's settings: the guide must be a GuideState, "
                         f"got {type(g).__name__}")  # fmt: skip
    base = base_extent(controller.robot)
    paths = []
    for i, q0 in enumerate(Q0):
        found = route.plan_route(q0, g.q_goal, controller.obstacles, base, g.guide.margin)
        if not isinstance(found, route.Route):
            raise UnreachableError(f"q0[{i}]: unreachable: {found.reason}", found)
        paths.append(found.as_path())
    n = max(len(p) for p in paths)
    return np.ascontiguousarray(np.stack([np.vstack([p, np.repeat(p[-1:], n - len(p), axis=0)]) for p in paths]))


def _nv(P: Packed) -> int:
    return len(P.law.effort)


def _records(n_steps: int, P: Packed) -> Records:
    nv = _nv(P)
    return new_records(n_steps + 1, nv + 1, nv, len(P.goal.X_d), len(P.shapes.obs_kind))


def _run(
    P: Packed, q: np.ndarray, v: np.ndarray, n_steps: int, dt: float, stop: StopCriteria, rec: Records,
    progress: Callable[[int], None] | None, chunk: float, *, has_goal: bool = True, counters: np.ndarray | None = None,
    replan: Callable[[np.ndarray], np.ndarray | None] | None = None, guide_state: np.ndarray | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[int, int]:  # fmt: skip
    """Run the loop in chunks of ``chunk`` [s] from (q, v) over n_steps, into ``rec``: (stop code, last row).

    ``replan``: the guided planner's new route from a configuration (:meth:`~mobman_pin.planner.guide.GuideState.new_route`'s);
    the guide's final state is copied into ``guide_state``. ``should_stop()`` true after a chunk that
    ended running: the code is :data:`INTERRUPTED` at that chunk's last row.
    """
    S = P.shapes
    carry = new_carry(q, _nv(P), len(P.goal.X_d), len(S.link_kind), len(S.obs_kind), len(S.tris))
    carry.v[:] = v
    if counters is not None:
        carry = carry._replace(counters=counters)
    crit = stop.settings(dt)
    per_chunk = max(1, int(round(chunk / dt)))
    k0, code, k = 0, RUNNING, 0
    goal = P.goal
    while True:
        k1 = min(k0 + per_chunk, n_steps + 1)
        code, k = run_chunk(Steps(k0, k1, n_steps, float(dt), has_goal, replan is not None), crit, P.law, goal, P.tree, S, P.reach,
                            P.task_rows, carry, rec)  # fmt: skip
        if code == REPLAN and replan is not None:  # row k is not written yet: run it again on the new route
            path = replan(carry.q.copy())
            guide.new_route_taken(carry.guide_state, path is not None, P.law.guide)
            if path is not None:
                goal = goal._replace(path=np.ascontiguousarray(path, dtype=float))
            k0 = k
            continue
        if progress is not None:
            progress(k)
        if code == RUNNING and k < n_steps and should_stop is not None and should_stop():
            code = INTERRUPTED
        if code != RUNNING or k >= n_steps:
            if guide_state is not None:
                guide_state[:] = carry.guide_state
            return code, k
        k0 = k + 1


__all__ = [
    "STATUS", "BasePairs", "BatchOut", "BatchResult", "Carry", "Runs", "Goal", "InertialWork", "Law", "LawAt", "Packed", "Records", "Steps",
    "inertial_repulsion", "inertial_workspace", "law_at", "new_carry", "new_records", "pack", "paper_repulsion", "record_row",
    "repulsion", "rollout_batch", "rollout_row", "run_chunk", "simulate_batch",
    "simulate_compiled", "warm_up",
]
