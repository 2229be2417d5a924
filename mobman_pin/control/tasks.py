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
from collections.abc import Sequence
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

TASK_KINDS = {"position": FramePosition, "orientation": FrameOrientation, "base": BasePoint}
_KIND_CODES = {"position": KIND_POSITION, "orientation": KIND_ORIENTATION, "base": KIND_BASE}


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
        self.kinds = np.array([_KIND_CODES[t.kind] for t in self.tasks], dtype=np.int64)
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
        for t, fid, sl in zip(self.tasks, self.frame_ids, self.slices, strict=True):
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
        for t, fid in zip(self.tasks, self.frame_ids, strict=True):
            frame = self.robot.model.frames[fid].name
            axes = {"position": ("x", "y", "z"), "orientation": ("rx", "ry", "rz"), "base": ("x", "y")}[t.kind]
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
