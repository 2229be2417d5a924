"""Task outputs: what the potential field acts on, as a list of tasks.

The paper's output X = [x_A, y_A, z_A, x_L, y_L] (eq. 4) is the default list
``(FramePosition(ee), BasePoint())``. Each task contributes rows to the
stacked output X, its Jacobian J (X' = J v, v the reduced velocities) and the
drift J' v, and has its own gains (``kp`` [1/s^2], ``kv`` [1/s]; ``None``
takes the scenario's).

* :class:`FramePosition` (3 rows): the world position of a frame's origin [m].
* :class:`FrameOrientation` (3 rows): the frame's orientation. Its rows of X
  are the rotation vector log(R) [rad]; its error is log(R R_d^T) in the world
  frame, and its rate the frame's angular velocity (world).
* :class:`BasePoint` (2 rows): the base's look-ahead point L = P + L (cos
  phi, sin phi) in the floor plane [m] (the paper's X[3:5]).

:func:`task_kinematics` evaluates a list at (q, v) with one Pinocchio pass.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..dynamics.model import MobileManipulator
from ..exceptions import ScenarioError
from ..jit import jit, leaf
from ..numerics import so3

#: the task kinds' codes in the compiled engine (:attr:`ResolvedTasks.kinds`)
KIND_POSITION, KIND_ORIENTATION, KIND_BASE = 0, 1, 2


@dataclass(frozen=True)
class FramePosition:
    """The world position of frame ``frame`` (default: the robot's end effector) [m], 3 rows."""

    frame: str | None = None
    kp: float | None = None
    kv: float | None = None
    kind = "position"
    dim = 3


@dataclass(frozen=True)
class FrameOrientation:
    """The orientation of frame ``frame`` (default: the end effector), 3 rows: see the module doc."""

    frame: str | None = None
    kp: float | None = None
    kv: float | None = None
    kind = "orientation"
    dim = 3


@dataclass(frozen=True)
class BasePoint:
    """The base's look-ahead point in the floor plane [m], 2 rows (the paper's X[3:5])."""

    kp: float | None = None
    kv: float | None = None
    kind = "base"
    dim = 2


Task = FramePosition | FrameOrientation | BasePoint

#: the paper's output (eq. 4): the end effector A, then the base point L
PAPER_TASKS: tuple[Task, ...] = (FramePosition(), BasePoint())



class FrameTerms(NamedTuple):
    """A frame's world terms at (q, v), what a registered task kind's Pinocchio rows are made of (reduced v)."""

    p: np.ndarray  #: (3,) the frame's origin [m]
    R: np.ndarray  #: (3, 3) its rotation
    J_point: np.ndarray  #: (3, nv) the origin's velocity is J_point v [m/s]
    drift_point: np.ndarray  #: (3,) its acceleration at v' = 0 [m/s^2]
    J_angular: np.ndarray  #: (3, nv) the frame's angular velocity (world) is J_angular v [rad/s]
    drift_angular: np.ndarray  #: (3,) its angular acceleration at v' = 0 [rad/s^2]


class TaskKind(NamedTuple):
    """A task kind in the registry (:func:`register_task`)."""

    kind: str  #: the scenario's ``kind``
    cls: type  #: the task's class (a frozen dataclass with ``frame``, ``kp``, ``kv``, and ``kind``, ``dim``)
    code: int  #: its code in the compiled law (:attr:`ResolvedTasks.kinds`)
    axes: tuple[str, ...]  #: a label per row (``names()``)
    pinocchio_rows: Callable[[FrameTerms], tuple[np.ndarray, np.ndarray, np.ndarray]] | None  #: (X, J, Jdot v) rows; None: built in
    tree_rows: Callable | None  #: the compiled engine's rows (:mod:`mobman_pin.engine.task_rows`); None: built in, or none


_KINDS: dict[str, TaskKind] = {
    "position": TaskKind("position", FramePosition, KIND_POSITION, ("x", "y", "z"), None, None),
    "orientation": TaskKind("orientation", FrameOrientation, KIND_ORIENTATION, ("rx", "ry", "rz"), None, None),
    "base": TaskKind("base", BasePoint, KIND_BASE, ("x", "y"), None, None),
}
BUILT_IN_TASKS = tuple(_KINDS)


def register_task(cls: type, *, axes: Sequence[str], pinocchio_rows: Callable[[FrameTerms], tuple[np.ndarray, np.ndarray, np.ndarray]],
                  tree_rows: Callable | None = None) -> TaskKind:  # fmt: skip
    """Add a task kind: its class (``kind`` and ``dim`` class attributes; ``frame``, ``kp``, ``kv`` fields), its rows.

    ``pinocchio_rows(terms: FrameTerms) -> (X (dim,), J (dim, nv), Jdot v (dim,))`` gives its rows on the Pinocchio
    engine; ``tree_rows`` its rows on the compiled engine's tree (a numba-compatible function,
    :mod:`mobman_pin.engine.task_rows`; None: the compiled engine refuses the kind, naming it). A registered
    kind's rows are a vector (error X - X_d) that the planners' shift of the goal does not move.

    Raises:
        ScenarioError: the kind is taken, or the class or the axes do not fit.
    """
    kind, dim = getattr(cls, "kind", None), getattr(cls, "dim", None)
    if not isinstance(kind, str) or not kind:
        raise ScenarioError(f"a task class needs a string attribute 'kind', got {kind!r} on {cls.__name__}")
    if kind in _KINDS:
        raise ScenarioError(f"task kind {kind!r} is registered already ({_KINDS[kind].cls.__name__})")
    if not isinstance(dim, int) or not 1 <= dim <= 3:
        raise ScenarioError(f"task kind {kind!r}: dim must be 1, 2 or 3 rows, got {dim!r}")
    if len(tuple(axes)) != dim:
        raise ScenarioError(f"task kind {kind!r}: {dim} rows need {dim} axes, got {list(axes)}")
    spec = TaskKind(kind, cls, len(_KINDS), tuple(axes), pinocchio_rows, tree_rows)
    _KINDS[kind] = spec
    return spec


def unregister_task(kind: str) -> None:
    """Remove a registered task kind (a test's own); the built-in kinds stay, and so do the codes of the others.

    Raises:
        ScenarioError: a built-in kind, a kind not registered, or not the last one registered.
    """
    if kind in BUILT_IN_TASKS:
        raise ScenarioError(f"task kind {kind!r} is built in; it stays registered")
    if kind not in _KINDS:
        raise ScenarioError(f"no task kind {kind!r}; registered: {list(_KINDS)}")
    if list(_KINDS)[-1] != kind:
        raise ScenarioError(f"task kind {kind!r} is not the last registered ({list(_KINDS)[-1]!r}): the codes after it would move")
    del _KINDS[kind]


def task_kinds() -> list[TaskKind]:
    """The registered task kinds, in code order (the built-in ones first)."""
    return list(_KINDS.values())


def task_kind(kind: object) -> TaskKind:
    """The registered task kind ``kind``.

    Raises:
        ScenarioError: ``"task kind 'X' is not registered; choose one of ['position', ...]"``.
    """
    spec = _KINDS.get(kind) if isinstance(kind, str) else None
    if spec is None:
        raise ScenarioError(f"task kind {kind!r} is not registered; choose one of {list(_KINDS)}")
    return spec


class TaskKinematics(NamedTuple):
    """The stacked tasks at (q, v)."""

    X: np.ndarray  #: the outputs (m,): positions [m], rotation vectors [rad]
    J: np.ndarray  #: X' = J v, (m, nv)
    Jdot_v: np.ndarray  #: J' v, (m,)
    rotations: tuple[np.ndarray, ...]  #: the orientation tasks' rotation matrices, in order


class ResolvedTasks:
    """A task list bound to a robot: frame ids, row slices and gains checked once.

    Raises:
        ScenarioError: a task names a frame the robot does not have, or the list is empty.
    """

    def __init__(self, robot: MobileManipulator, tasks: Sequence[Task], kp: float, kv: float) -> None:
        if not tasks:
            raise ScenarioError("the task list is empty; give at least one task (for example FramePosition())")
        self.robot, self.tasks = robot, tuple(tasks)
        self.frame_ids: list[int] = []
        self.slices: list[slice] = []
        self.kp = np.zeros(sum(t.dim for t in tasks))
        self.kv = np.zeros_like(self.kp)
        row = 0
        for t in self.tasks:
            if isinstance(t, BasePoint):
                fid = robot.look_ahead_frame_id
            else:
                name = t.frame
                if name is None:
                    fid = robot.ee_frame_id
                elif not robot.model.existFrame(name):
                    frames = sorted({f.name for f in robot.model.frames})
                    raise ScenarioError(
                        f"task {t.kind!r}: the robot has no frame {name!r}; it has {len(frames)} frames, "
                        f"for example {frames[:8]}"
                    )
                else:
                    fid = robot.model.getFrameId(name)
            self.frame_ids.append(int(fid))
            sl = slice(row, row + t.dim)
            self.slices.append(sl)
            self.kp[sl] = kp if t.kp is None else _positive(f"task {t.kind!r}: kp", t.kp)
            self.kv[sl] = kv if t.kv is None else _nonnegative(f"task {t.kind!r}: kv", t.kv)
            row += t.dim
        self.dim = row
        #: the rows where each task starts, and the end: (n_tasks + 1,)
        self.bounds = np.array([sl.start for sl in self.slices] + [row], dtype=np.int64)
        #: each task's kind as its KIND_* code: (n_tasks,)
        self.specs = [task_kind(t.kind) for t in self.tasks]  #: each task's registry entry
        self.kinds = np.array([spec.code for spec in self.specs], dtype=np.int64)
        #: the base task's rows (the last base task's, when there are several), or None without one
        self.base_rows: slice | None = next((sl for t, sl in zip(self.tasks[::-1], self.slices[::-1], strict=True) if t.kind == "base"), None)
        self._rot = np.empty((3, 3, 3))
        self.position_rows = np.concatenate([np.arange(sl.start, sl.stop) for t, sl in zip(self.tasks, self.slices, strict=True) if not isinstance(t, FrameOrientation)] or [np.zeros(0, int)])
        self.is_paper = tuple(type(t) for t in self.tasks) == (FramePosition, BasePoint) and self.frame_ids[0] == robot.ee_frame_id

    def kinematics(self, q: np.ndarray, v: np.ndarray) -> TaskKinematics:
        """X, J and J' v at (q, v) (unchecked). Leaves ``robot.data`` with q's joint placements and Jacobians."""
        robot = self.robot
        model, data = robot.model, robot.data
        qm = robot.model_configuration(q)
        E = robot.velocity_map(q)
        vm = E @ v
        am = robot.velocity_map_dot(q, v) @ v  # Pinocchio's acceleration at v' = 0
        pin.computeJointJacobiansTimeVariation(model, data, qm, vm)
        pin.updateFramePlacements(model, data)
        X = np.empty(self.dim)
        J = np.empty((self.dim, robot.nv))
        Jdv = np.empty(self.dim)
        rotations = []
        world = pin.ReferenceFrame.WORLD
        for t, spec, fid, sl in zip(self.tasks, self.specs, self.frame_ids, self.slices, strict=True):
            Jw = pin.getFrameJacobian(model, data, fid, world)
            dJw = pin.getFrameJacobianTimeVariation(model, data, fid, world)
            # the root's x, y columns are constant unit twists: Pinocchio 4.1's spurious phi' term there is dropped
            # (model.output_kinematics_unchecked explains; tests check J' v by finite differences)
            dJw[:, :2] = 0.0
            M = data.oMf[fid]
            if isinstance(t, FrameOrientation):
                X[sl] = pin.log3(M.rotation)
                J[sl] = Jw[3:] @ E
                Jdv[sl] = dJw[3:] @ vm + Jw[3:] @ am
                rotations.append(M.rotation.copy())
                continue
            p = M.translation
            Jp = Jw[:3] - _skew(p) @ Jw[3:]
            pdot = Jp @ vm
            dJp = dJw[:3] - _skew(pdot) @ Jw[3:] - _skew(p) @ dJw[3:]
            if spec.pinocchio_rows is not None:  # a registered kind: its rows of the frame's terms
                terms = FrameTerms(p.copy(), M.rotation.copy(), Jp @ E, dJp @ vm + Jp @ am, Jw[3:] @ E, dJw[3:] @ vm + Jw[3:] @ am)
                X[sl], J[sl], Jdv[sl] = spec.pinocchio_rows(terms)
                continue
            n = t.dim
            X[sl] = p[:n]
            J[sl] = Jp[:n] @ E
            Jdv[sl] = dJp[:n] @ vm + Jp[:n] @ am
        return TaskKinematics(X, J, Jdv, tuple(rotations))

    def targets(self, q_goal: np.ndarray) -> np.ndarray:
        """The outputs at the configuration ``q_goal`` (the goal X_d of a configuration goal)."""
        return self.kinematics(np.asarray(q_goal, dtype=float), np.zeros(self.robot.nv)).X

    def error(self, X: np.ndarray, X_d: np.ndarray) -> np.ndarray:
        """X - X_d, with log(R R_d^T) (world) on the orientation rows (:func:`task_error_into`)."""
        e = np.empty(self.dim)
        task_error_into(np.ascontiguousarray(X, dtype=float), np.ascontiguousarray(X_d, dtype=float), self.kinds, self.bounds, self._rot, e)
        return e

    def speed_limited_attraction(self, e: np.ndarray, Xdot: np.ndarray, speed: float) -> np.ndarray:
        """-kv (X' - X'_d) with X'_d = -(kp/kv) e capped at ``speed`` per task (rows with kv = 0: -kp e)."""
        return speed_limited_attraction(e, Xdot, self.kp, self.kv, self.bounds, float(speed))

    def names(self) -> list[str]:
        """A label per row, e.g. ``A.x`` or ``arm_tool_link.rz`` or ``L.y``."""
        out = []
        for t, spec, fid in zip(self.tasks, self.specs, self.frame_ids, strict=True):
            frame = self.robot.model.frames[fid].name
            axes = spec.axes
            out += [f"{'L' if t.kind == 'base' else frame}.{a}" for a in axes]
        return out


def _task_error_into(X: np.ndarray, X_d: np.ndarray, kinds: np.ndarray, bounds: np.ndarray, rot: np.ndarray, e: np.ndarray) -> None:
    """The task error into e (m,): X - X_d, and on an orientation task's rows log(R R_d^T) (world) [rad].

    ``kinds`` (n_tasks,), ``bounds`` (n_tasks + 1,): :attr:`ResolvedTasks.kinds` and ``bounds``; ``rot`` (3, 3, 3):
    scratch. The one definition, for both engines (:func:`mobman_pin.numerics.so3.error_into`).
    """
    for r in range(e.shape[0]):
        e[r] = X[r] - X_d[r]
    for t in range(kinds.shape[0]):
        if kinds[t] == KIND_ORIENTATION:
            a = bounds[t]
            so3.error_into(X[a : a + 3], X_d[a : a + 3], rot[0], rot[1], rot[2], e[a : a + 3])


task_error_into = leaf(_task_error_into)


def _speed_limited_attraction_into(
    e: np.ndarray, Xdot: np.ndarray, kp: np.ndarray, kv: np.ndarray, bounds: np.ndarray, speed: float, F: np.ndarray
) -> None:
    """:meth:`ResolvedTasks.speed_limited_attraction` on rows split at ``bounds``, into F (the one definition)."""
    for t in range(bounds.shape[0] - 1):
        a, b = bounds[t], bounds[t + 1]
        damped = True
        for r in range(a, b):
            if kv[r] == 0.0:
                damped = False
        if not damped:
            for r in range(a, b):
                F[r] = -kp[r] * e[r] - kv[r] * Xdot[r]
            continue
        n2 = 0.0
        for r in range(a, b):
            vd = -(kp[r] / kv[r]) * e[r]
            n2 += vd * vd
        n = math.sqrt(n2)
        for r in range(a, b):
            vd = -(kp[r] / kv[r]) * e[r]
            if n > speed:
                vd *= speed / n
            F[r] = -kv[r] * (Xdot[r] - vd)


speed_limited_attraction_into = leaf(_speed_limited_attraction_into)


def _speed_limited_attraction(e: np.ndarray, Xdot: np.ndarray, kp: np.ndarray, kv: np.ndarray, bounds: np.ndarray, speed: float) -> np.ndarray:
    """:func:`speed_limited_attraction_into`, allocating F."""
    F = np.empty(e.shape[0])
    speed_limited_attraction_into(e, Xdot, kp, kv, bounds, speed, F)
    return F


speed_limited_attraction = jit(_speed_limited_attraction)


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ScenarioError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _nonnegative(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value >= 0.0):
        raise ScenarioError(f"{name} must be a finite number >= 0, got {value!r}")
    return value
