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

import numpy as np

ESCAPES = ("circulation", "detour", "none")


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
        nn = float(np.hypot(normal_xy[0], normal_xy[1]))
        if nn == 0.0:
            return np.zeros(2)
        n = normal_xy / nn
        t = to_goal_xy - (to_goal_xy @ n) * n
        nt, ng = float(np.hypot(t[0], t[1])), float(np.hypot(to_goal_xy[0], to_goal_xy[1]))
        h = np.array([-n[1], n[0]])  # z x n, counter-clockwise
        if self.sense[obstacle] == 0.0:
            self.sense[obstacle] = 1.0 if (h @ t) >= 0.0 else -1.0
        if nt > 0.2 * ng:
            return t / nt
        return self.sense[obstacle] * h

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

    def reset(self) -> None:
        """Forget the state (a new run)."""
        self.sense.reset()
        self.k, self.best, self.best_k = 0, np.inf, 0
        self.offset = np.zeros(2)  #: the current shift of the base goal [m]
        self.until = -1  #: the step at which the active detour ends (-1: none active)
        self.target = np.zeros(2)
        self.count = 0  #: detours started

    @property
    def active(self) -> bool:
        """Whether a detour is under way."""
        return self.until >= 0

    def update(self, error: float, base_xy: np.ndarray, goal_xy: np.ndarray, base_pairs: list[tuple[int, np.ndarray, float]]) -> np.ndarray:
        """One control step: returns the shift (2,) [m] of the base goal (zero when no detour is active).

        ``error``: |X - X_d| of the real goal; ``base_xy``: the base point; ``goal_xy``: its goal;
        ``base_pairs``: (obstacle, horizontal normal, distance) of the obstacles near the base.
        """
        self.k += 1
        if self.active:
            if np.hypot(*(base_xy - self.target)) < 0.1 * self.step or self.k >= self.until:
                self.until, self.offset = -1, np.zeros(2)
                self.best, self.best_k = error, self.k
            return self.offset
        if error < self.best - self.min_progress:
            self.best, self.best_k = error, self.k
        elif (self.k - self.best_k) * self.dt >= self.stall_time and base_pairs:
            obstacle, normal, _ = min(base_pairs, key=lambda p: p[2])
            t = self.sense.tangent(obstacle, normal, goal_xy - base_xy)
            nn = float(np.hypot(*normal))
            away = normal / nn if nn > 0 else np.zeros(2)
            self.target = base_xy + self.step * t + 0.25 * self.step * away
            self.offset = self.target - goal_xy
            self.until = self.k + int(round(self.timeout / self.dt))
            self.count += 1
        return self.offset
