"""Getting past local minima: a circulation field around obstacles.

A potential field stalls where the repulsion of an obstacle cancels the
attraction of the goal behind it (Koren & Borenstein 1991). A circulation
field adds a flow around the obstacle (Singh, Stephanou & Wen 1996,
"Real-time robot motion control with circulatory fields"; Haddadin, Belder &
Albu-Schaeffer 2011, "Dynamic motion planning for robots in partially unknown
environments"). Here it acts on the base's task, the point L ahead of P,
which (unlike P itself, or a force on the base's links) can move sideways: a
sideways force on the base only turns it on the spot.

Within rho0 of an obstacle the base point's desired velocity (the speed servo
of :mod:`.limits`, or eq. 12's -kp/kv (X - X_d) without limits) gains a
component of ``gain`` times its size, scaled by (1 - rho/rho0), along the
obstacle's horizontal tangent: the direction to the goal with its component
along the normal n removed, so that the base slides around the obstacle
toward the goal. When the goal lies straight behind the obstacle that
direction vanishes and the tangent z x n is used, with the sense of rotation
chosen the first time and kept, so that the robot does not chatter between
the two ways around.

``escape="none"`` is the plain field of the paper.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import jit, leaf


def _tangent(sense: np.ndarray, obstacle: int, nx: float, ny: float, gx: float, gy: float) -> tuple[float, float]:
    """The unit tangent around ``obstacle`` for an outward normal (nx, ny) and the direction to the goal (gx, gy).

    The one definition of :meth:`Circulation.tangent` (numba-compatible); ``sense`` (n_obstacles,)
    is updated the first time an obstacle is met.
    """
    nn = math.hypot(nx, ny)
    if nn == 0.0:
        return 0.0, 0.0
    ux, uy = nx / nn, ny / nn
    along = gx * ux + gy * uy
    tx, ty = gx - along * ux, gy - along * uy
    nt, ng = math.hypot(tx, ty), math.hypot(gx, gy)
    hx, hy = -uy, ux  # z x n, counter-clockwise
    if sense[obstacle] == 0.0:
        sense[obstacle] = 1.0 if (hx * tx + hy * ty) >= 0.0 else -1.0
    if nt > 0.2 * ng:
        return tx / nt, ty / nt
    return sense[obstacle] * hx, sense[obstacle] * hy


tangent = leaf(_tangent)

#: the slots of a detour's state vector (:func:`detour_update`)
K, BEST, BEST_K, OFFSET_X, OFFSET_Y, UNTIL, TARGET_X, TARGET_Y, COUNT = range(9)
DETOUR_STATE = 9


class DetourSettings(NamedTuple):
    """A :class:`Detour`'s numbers as :func:`detour_update` reads them (:meth:`Detour.settings`)."""

    dt: float  #: the control period [s]
    step: float  #: how far beside the robot the subgoal lies [m]
    stall_time: float  #: how long without progress starts a detour [s]
    min_progress: float  #: the progress that counts [m]
    timeout: float  #: the longest detour [s]


#: the settings of a law without a detour (never read: :attr:`mobman_pin.control.law.Modes.detour` is off)
NO_DETOUR = DetourSettings(1e-3, 0.0, 0.0, 0.0, 0.0)


def _detour_update(
    state: np.ndarray, sense: np.ndarray, error: float, base: tuple[float, float], goal: tuple[float, float], pairs: tuple,
    n_pairs: int, settings: DetourSettings,
) -> None:  # fmt: skip
    """One control step of :class:`Detour` on its state vector (the one definition; numba-compatible).

    ``state``: the slots K ... COUNT; the shift of the base goal is (state[OFFSET_X], state[OFFSET_Y]).
    ``error``: |X - X_d| [m]; ``base``, ``goal``: the base point and its goal (x, y) [m]. ``pairs``:
    (obstacle (n,), horizontal normal (n, 2), distance (n,)) of the obstacles near the base, the first
    n_pairs of them. ``settings``: :class:`DetourSettings`.
    """
    bx, by = base
    gx, gy = goal
    pair_obstacle, pair_normal, pair_distance = pairs
    dt, step, stall_time, min_progress, timeout = settings.dt, settings.step, settings.stall_time, settings.min_progress, settings.timeout
    state[K] += 1.0
    k = state[K]
    if state[UNTIL] >= 0.0:
        if math.hypot(bx - state[TARGET_X], by - state[TARGET_Y]) < 0.1 * step or k >= state[UNTIL]:
            state[UNTIL] = -1.0
            state[OFFSET_X] = state[OFFSET_Y] = 0.0
            state[BEST], state[BEST_K] = error, k
        return
    if error < state[BEST] - min_progress:
        state[BEST], state[BEST_K] = error, k
    elif (k - state[BEST_K]) * dt >= stall_time and n_pairs > 0:
        j = 0
        for i in range(1, n_pairs):
            if pair_distance[i] < pair_distance[j]:
                j = i
        nx, ny = pair_normal[j, 0], pair_normal[j, 1]
        tx, ty = tangent(sense, pair_obstacle[j], nx, ny, gx - bx, gy - by)
        nn = math.hypot(nx, ny)
        ax, ay = (nx / nn, ny / nn) if nn > 0.0 else (0.0, 0.0)
        state[TARGET_X] = bx + step * tx + 0.25 * step * ax
        state[TARGET_Y] = by + step * ty + 0.25 * step * ay
        state[OFFSET_X], state[OFFSET_Y] = state[TARGET_X] - gx, state[TARGET_Y] - gy
        state[UNTIL] = k + float(round(timeout / dt))
        state[COUNT] += 1.0


detour_update = leaf(_detour_update)


def _new_detour_state() -> np.ndarray:
    """A detour's state vector before the first step: no best error yet, none under way."""
    state = np.zeros(DETOUR_STATE)
    state[BEST], state[UNTIL] = np.inf, -1.0
    return state


new_detour_state = jit(_new_detour_state)


class Circulation:
    """The circulation field's state: the sense chosen for each obstacle (see the module doc).

    Args:
        n_obstacles: the number of obstacles.
        gain: the tangential speed relative to the desired speed toward the goal [-].
    """

    def __init__(self, n_obstacles: int, gain: float = 1.0) -> None:
        self.gain = float(gain)
        self.sense = np.zeros(n_obstacles)  # 0: not chosen yet; +1 counter-clockwise seen from above; -1 clockwise

    def reset(self) -> None:
        """Forget the senses chosen (a new run)."""
        self.sense[:] = 0.0

    def tangent(self, obstacle: int, normal_xy: np.ndarray, to_goal_xy: np.ndarray) -> np.ndarray:
        """The unit tangent (2,) around ``obstacle`` for a base whose outward normal is ``normal_xy``."""
        tx, ty = tangent(self.sense, int(obstacle), float(normal_xy[0]), float(normal_xy[1]), float(to_goal_xy[0]), float(to_goal_xy[1]))
        return np.array([tx, ty])

    def bend(self, obstacle: int, f: np.ndarray, to_goal_xy: np.ndarray) -> np.ndarray:
        """A horizontal force (3,) [N] of |f| times ``gain`` along the tangent, for a repulsion ``f`` on the base's links."""
        t = self.tangent(obstacle, f[:2], to_goal_xy)
        return np.array([t[0], t[1], 0.0]) * (self.gain * float(np.linalg.norm(f)))

    def velocity(self, obstacle: int, normal_xy: np.ndarray, distance: float, rho0: float, to_goal_xy: np.ndarray, speed: float) -> np.ndarray:
        """The tangential velocity (2,) [m/s] added to the base point's desired velocity of size ``speed``."""
        if not (0.0 < distance < rho0):
            return np.zeros(2)
        return (self.gain * speed * (1.0 - distance / rho0)) * self.tangent(obstacle, normal_xy, to_goal_xy)


class Detour:
    """A detour started by a local-minimum detector: a subgoal beside the obstacle.

    When the task error has not dropped by ``min_progress`` for ``stall_time`` while an
    obstacle is within reach of the base, the base point's goal (and, shifted by the same
    amount, every other position task's) moves to a subgoal ``step`` beside the robot along
    the obstacle's tangent (the sense of :class:`Circulation`: the goal's side, kept per
    obstacle). The detour ends when the base point reaches the subgoal (within 10 % of the
    step) or after ``timeout``; a new stall starts the next one, so that the robot works its
    way around (a wall-following of sorts, after Lumelsky & Stepanov's Bug algorithms).

    Args:
        n_obstacles: the number of obstacles.
        dt: the control period [s].
        step: how far beside the robot the subgoal lies [m].
        stall_time: how long without progress starts a detour [s].
        min_progress: the progress that counts [m].
        timeout: the longest detour [s].
    """

    def __init__(self, n_obstacles: int, dt: float, step: float = 0.8, stall_time: float = 1.0,
                 min_progress: float = 0.02, timeout: float = 4.0) -> None:  # fmt: skip
        self.dt, self.step, self.stall_time, self.min_progress, self.timeout = dt, step, stall_time, min_progress, timeout
        self.sense = Circulation(n_obstacles)
        self.reset()

    def settings(self) -> DetourSettings:
        """The numbers as :func:`detour_update` reads them."""
        return DetourSettings(float(self.dt), float(self.step), float(self.stall_time), float(self.min_progress), float(self.timeout))

    def reset(self) -> None:
        """Forget the state (a new run)."""
        self.sense.reset()
        self.state = new_detour_state()

    @property
    def active(self) -> bool:
        """Whether a detour is under way."""
        return bool(self.state[UNTIL] >= 0.0)

    @property
    def count(self) -> int:
        """The detours started."""
        return int(self.state[COUNT])

    @property
    def offset(self) -> np.ndarray:
        """The current shift of the base goal (2,) [m]."""
        return self.state[OFFSET_X : OFFSET_Y + 1].copy()

    def update(self, error: float, base_xy: np.ndarray, goal_xy: np.ndarray, base_pairs: list[tuple[int, np.ndarray, float]]) -> np.ndarray:
        """One control step: returns the shift (2,) [m] of the base goal (zero when no detour is active).

        ``error``: |X - X_d| of the real goal; ``base_xy``: the base point; ``goal_xy``: its goal;
        ``base_pairs``: (obstacle, horizontal normal, distance) of the obstacles near the base.
        """
        n = len(base_pairs)
        obstacle = np.array([p[0] for p in base_pairs], dtype=np.int64)
        normal = np.array([p[1][:2] for p in base_pairs], dtype=float).reshape(n, 2)
        distance = np.array([p[2] for p in base_pairs], dtype=float)
        detour_update(
            self.state, self.sense.sense, float(error), (float(base_xy[0]), float(base_xy[1])), (float(goal_xy[0]), float(goal_xy[1])),
            (obstacle, normal, distance), n, self.settings(),
        )  # fmt: skip
        return self.offset
