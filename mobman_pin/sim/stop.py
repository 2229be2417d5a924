"""The stop rules of a run: when it converged, diverged, collided or stalled (one definition for both engines).

:func:`stop_check` is a plain numba-compatible function: the reference engine
(:func:`mobman_pin.sim.simulate`) calls it as Python, the compiled loop
(:mod:`mobman_pin.engine.loop`) compiles it. :func:`stop_message` turns its code
into the status, the exception and the message of the run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..dynamics.model import MobileManipulator
from ..exceptions import (
    CollisionError,
    DivergenceError,
    LocalMinimumError,
    MobmanError,
    RunInterrupted,
)
from ..jit import inline_leaf, jit, leaf


@dataclass(frozen=True)
class StopCriteria:
    """When a run ends.

    Attributes:
        goal_tolerance: |X - X_d| below which the goal is reached [m].
        speed_tolerance: |Xdot| below which the robot is at rest [m/s].
        settle_time: how long both must hold to stop as converged [s].
        stall_time: how long at rest far from the goal means a local minimum [s].
        progress_window: how long without progress means a local minimum [s]:
            the best |X - X_d| so far has not dropped by ``min_progress``, or
            by a tenth of itself near the goal (a robot that chatters against
            an obstacle is never at rest).
        min_progress: the progress that counts far from the goal [m].
        max_speed: |v| above which the run diverged [rad/s].
        max_torque: |tau| above which the run diverged [N m].
    """

    goal_tolerance: float = 0.01
    speed_tolerance: float = 2e-3
    settle_time: float = 0.5
    stall_time: float = 1.0
    progress_window: float = 8.0
    min_progress: float = 5e-3
    max_speed: float = 1e4
    max_torque: float = 1e7

    def settings(self, dt: float) -> StopSettings:
        """The criteria as :func:`stop_check` reads them, the times counted in steps of ``dt`` [s] (at least one)."""
        def steps(t: float) -> int:
            return max(1, int(round(t / dt)))

        return StopSettings(float(self.goal_tolerance), float(self.speed_tolerance), steps(self.settle_time), steps(self.stall_time),
                            steps(self.progress_window), float(self.min_progress), float(self.max_speed), float(self.max_torque))  # fmt: skip


class StopSettings(NamedTuple):
    """:class:`StopCriteria` as :func:`stop_check` reads them (:meth:`StopCriteria.settings`)."""

    goal_tolerance: float  #: [m]
    speed_tolerance: float  #: [m/s]
    settle_steps: int
    stall_steps: int
    progress_steps: int
    min_progress: float  #: [m]
    max_speed: float  #: [rad/s]
    max_torque: float  #: [N m]


#: what :func:`stop_check` returns
RUNNING, CONVERGED, NONFINITE_STATE, COLLISION, NONFINITE_TORQUE, BLOWUP, AT_REST, NO_PROGRESS = range(8)
#: a run stopped from outside (``should_stop()`` true at a step boundary): never returned by :func:`stop_check`
INTERRUPTED = 50
#: the slots of the checks' counters (:func:`stop_check`)
AT_GOAL, AT_REST_STEPS, BEST_ERR, BEST_K = range(4)


def _new_counters() -> np.ndarray:
    """The checks' counters at the start of a run."""
    c = np.zeros(4)
    c[BEST_ERR] = np.inf
    return c


new_counters = jit(_new_counters)


def _stop_check(
    k: int, state_finite: bool, v_max: float, tau_max: float, min_clear: float, err: float, speed: float, has_goal: bool,
    counters: np.ndarray, crit: StopSettings,
) -> int:  # fmt: skip
    """Whether the run ends at step k, and why (RUNNING ... NO_PROGRESS); updates ``counters``.

    The one definition of the stop rules of :class:`StopCriteria`, in this order: a non-finite
    state, a collision (``min_clear`` <= 0), a non-finite or blown-up torque or speed, then,
    with a goal, convergence, rest far from the goal, and no progress. ``err`` = |X - X_d| and
    ``speed`` = |X'| are read only with a goal.
    """
    if not state_finite:
        return NONFINITE_STATE
    if min_clear <= 0.0:
        return COLLISION
    if not math.isfinite(tau_max):
        return NONFINITE_TORQUE
    if v_max > crit.max_speed or tau_max > crit.max_torque:
        return BLOWUP
    if not has_goal:
        return RUNNING
    tol, speed_tol = crit.goal_tolerance, crit.speed_tolerance
    counters[AT_GOAL] = counters[AT_GOAL] + 1.0 if (err < tol and speed < speed_tol) else 0.0
    counters[AT_REST_STEPS] = counters[AT_REST_STEPS] + 1.0 if (err >= tol and speed < speed_tol and k > 0) else 0.0
    best = counters[BEST_ERR]
    if err < best - min(crit.min_progress, 0.1 * best):
        counters[BEST_ERR], counters[BEST_K] = err, float(k)
    if counters[AT_GOAL] >= crit.settle_steps:
        return CONVERGED
    if counters[AT_REST_STEPS] >= crit.stall_steps:
        return AT_REST
    if err >= tol and k - counters[BEST_K] >= crit.progress_steps:
        return NO_PROGRESS
    return RUNNING


stop_check = leaf(_stop_check)


def _stop_inputs(q: np.ndarray, v: np.ndarray, tau: np.ndarray, Xdot: np.ndarray, clear: np.ndarray) -> tuple[bool, float, float, float, float]:
    """What :func:`stop_check` reads of a step: (q and v finite, max |v|, max |tau|, |Xdot|, the smallest clearance).

    max |tau| is inf once a torque is not finite; the smallest clearance is inf without obstacles. The one
    definition for both engines; inlined into the compiled loop (as a call it cost 0.05-0.1 us a step).
    """
    finite = True
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            finite = False
    v_max = tau_max = 0.0
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            finite = False
        v_max = max(v_max, abs(v[i]))
    for i in range(tau.shape[0]):
        tau_max = max(tau_max, abs(tau[i])) if math.isfinite(tau[i]) else math.inf
    speed2 = 0.0
    for r in range(Xdot.shape[0]):
        speed2 += Xdot[r] ** 2
    min_clear = math.inf
    for i in range(clear.shape[0]):
        min_clear = min(min_clear, clear[i])
    return finite, v_max, tau_max, math.sqrt(speed2), min_clear


stop_inputs = inline_leaf(_stop_inputs)


def stop_message(code: int, t: float, stop: StopCriteria, err: float, counters: np.ndarray, clear: np.ndarray,
                 obstacle_names: Sequence[str], v_max: float, tau_max: float) -> tuple[str, type[MobmanError] | None, str]:  # fmt: skip
    """(status, the exception to raise or None, message) of a run that ended with ``code`` at time t [s]."""
    if code == NONFINITE_STATE:
        return "diverged", DivergenceError, f"non-finite state at t = {t:.3f} s"
    if code == COLLISION:
        i = int(np.argmin(clear))
        return "collision", CollisionError, f"collision with obstacle {obstacle_names[i]!r} at t = {t:.3f} s (clearance {clear[i]:.3g} m)"
    if code == NONFINITE_TORQUE:
        return "diverged", DivergenceError, f"non-finite torque at t = {t:.3f} s"
    if code == BLOWUP:
        return "diverged", DivergenceError, (
            f"blow-up at t = {t:.3f} s: max |v| = {v_max:.3g} rad/s (limit {stop.max_speed:g}), "
            f"max |tau| = {tau_max:.3g} N m (limit {stop.max_torque:g})"
        )
    if code == CONVERGED:
        return "converged", None, f"converged at t = {t:.3f} s, |X - X_d| = {err:.2e} m"
    if code == AT_REST:
        return "local minimum", LocalMinimumError, (
            f"local minimum: at rest (|Xdot| < {stop.speed_tolerance:g} m/s for {stop.stall_time:g} s) "
            f"at t = {t:.3f} s, {err:.3f} m from the goal"
        )
    if code == NO_PROGRESS:
        best = counters[BEST_ERR]
        return "local minimum", LocalMinimumError, (
            f"local minimum: no progress (|X - X_d| not below {best - min(stop.min_progress, 0.1 * best):.3f} m "
            f"for {stop.progress_window:g} s) at t = {t:.3f} s, {err:.3f} m from the goal"
        )
    if code == INTERRUPTED:
        return "interrupted", RunInterrupted, f"interrupted at t = {t:.3f} s, {err:.3f} m from the goal"
    return "finished", None, ""


def saturation_note(robot: MobileManipulator, tau: np.ndarray) -> str:
    """'; saturated: NAME (LIMIT N m), ...' for the joints at their effort limit over the last steps, or ''."""
    names = (*robot.wheel_joints, *robot.joint_names)
    lim = robot.effort_limit
    hit = [f"{names[i]} ({lim[i]:g} N m)" for i in range(len(lim)) if np.isfinite(lim[i]) and np.mean(np.abs(tau[:, i]) >= lim[i] * (1 - 1e-6)) > 0.5]
    return f"; saturated: {', '.join(hit)}" if hit else ""


__all__ = [
    "AT_REST", "BLOWUP", "COLLISION", "CONVERGED", "INTERRUPTED", "NONFINITE_STATE", "NONFINITE_TORQUE", "NO_PROGRESS", "RUNNING",
    "StopCriteria", "StopSettings", "new_counters", "saturation_note", "stop_check", "stop_inputs", "stop_message",
]
