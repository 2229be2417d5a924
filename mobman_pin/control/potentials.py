"""Artificial potentials on the output X (eq. 9-14).

* :class:`Attractive`: phi_d = kp/2 |X - X_d|^2 (eq. 11); its force is
  -grad phi_d = -kp (X - X_d), to which the controller adds the damping
  -kv Xdot (eq. 12 prints both as "the gradient", with kv = kp; errata E12).
* :class:`Firas`: Khatib's FIRAS barrier phi_o = k0/2 (1/rho - 1/rho0)^2 for
  rho <= rho0, zero beyond (eq. 13); its force -grad phi_o = k0 (1/rho -
  1/rho0) / rho^2 grad rho (eq. 14) pushes away from the obstacle. (Eq. 10
  prints F_oi = +grad phi_oi, which would pull the robot in; errata E11.)
* :class:`GoalScaling`: the repulsion scaled by s = min(1, rho_g / rho_s)^n, rho_g
  the distance to the goal |X - X_d| (after Ge & Cui 2000): near the goal the
  repulsion fades, so that an obstacle within rho0 of the goal no longer holds
  the robot off it. The scaled field keeps Ge & Cui's first term only: the
  second, -phi_o grad s (an extra pull to the goal), is left out, so the field
  is not a gradient; the goal is its equilibrium all the same, since s = 0
  there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..exceptions import ScenarioError
from ..jit import jit


def _firas_magnitude(rho: float, k0: float, rho0: float) -> float:
    """|F_o| = k0 (1/rho - 1/rho0) / rho^2 for 0 < rho <= rho0, 0 beyond, inf at contact (eq. 14; the one definition)."""
    if rho > rho0 or k0 == 0.0:
        return 0.0
    if rho <= 0.0:
        return np.inf
    return k0 * (1.0 / rho - 1.0 / rho0) / (rho * rho)


firas_magnitude = jit(_firas_magnitude)


def _pair_push(d: float, ex: float, ey: float, ez: float, k0: float, rho0: float) -> float:
    """The factor f that makes f (ex, ey, ez) a link-obstacle pair's FIRAS push (eq. 14) along its offset.

    ``d`` [m]: the pair's distance; (ex, ey, ez) [m]: the robot's closest point less the obstacle's. f = |F_o(d)| / |e|
    for 0 < d < rho0, so that the push has FIRAS's magnitude, away from the obstacle; 0 otherwise, and for a zero
    offset (contact or penetration has no defined normal: the run stops there as a collision). The one pair rule of
    the whole-body and the inertial repulsion, in the controller and in the compiled loop.
    """
    if not (0.0 < d < rho0):
        return 0.0
    norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    if norm == 0.0:
        return 0.0
    return firas_magnitude(d, k0, rho0) / norm


pair_push = jit(_pair_push)


def _goal_scale(rho_g: float, rho_s: float, n: float) -> float:
    """s = min(1, rho_g / rho_s)^n, the repulsion's factor at distance rho_g from the goal; 1 when rho_s = 0 (off)."""
    if rho_s <= 0.0 or rho_g >= rho_s:
        return 1.0
    return (rho_g / rho_s) ** n


goal_scale = jit(_goal_scale)


def _check(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ScenarioError(f"{name} must be a finite number {bound}, got {value!r}")
    return value


@dataclass(frozen=True)
class Attractive:
    """Attraction to X_d with stiffness ``kp`` [1/s^2] and damping ``kv`` [1/s] (eq. 11-12)."""

    X_d: np.ndarray
    kp: float = 2.0
    kv: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", _check("kp", self.kp))
        object.__setattr__(self, "kv", _check("kv", self.kv, allow_zero=True))
        X_d = np.asarray(self.X_d, dtype=float)
        if X_d.ndim != 1 or not np.all(np.isfinite(X_d)):
            raise ScenarioError(f"X_d must be a finite vector, got {self.X_d!r}")
        object.__setattr__(self, "X_d", X_d)

    def potential(self, X: np.ndarray) -> float:
        """phi_d = kp/2 |X - X_d|^2 (eq. 11)."""
        e = X - self.X_d
        return 0.5 * self.kp * float(e @ e)

    def force(self, X: np.ndarray, Xdot: np.ndarray) -> np.ndarray:
        """F_d = -kp (X - X_d) - kv Xdot (eq. 12, with the damping named as such)."""
        return -self.kp * (X - self.X_d) - self.kv * Xdot

    @staticmethod
    def critical_damping(kp: float) -> float:
        """kv = 2 sqrt(kp): a critically damped unit-mass response."""
        return 2.0 * float(np.sqrt(kp))


class GoalScalingSettings(NamedTuple):
    """:class:`GoalScaling`'s numbers as the compiled law reads them (:meth:`GoalScaling.settings`)."""

    rho_s: float  #: [m, or the task rows' units]
    n: float  #: [-]


#: the settings of plain FIRAS (never read: :attr:`mobman_pin.control.law.Modes.goal_scaled` is off)
NO_GOAL_SCALING = GoalScalingSettings(0.0, 0.0)


class FirasSettings(NamedTuple):
    """:class:`Firas`' numbers as the compiled law reads them (:meth:`Firas.settings`)."""

    k0: float  #: the gain
    rho0: float  #: the influence distance [m]
    influence: np.ndarray  #: (no, nl) each (obstacle, link) pair's own influence distance [m], at most rho0 (:func:`goal_influence`)


@dataclass(frozen=True)
class GoalScaling:
    """The repulsion scaled by min(1, |X - X_d| / rho_s)^n near the goal (see the module doc).

    ``rho_s`` [m, or the task rows' units]: the distance to the goal below which the repulsion fades;
    ``n``: how fast (2: the repulsion vanishes faster than the attraction, so the goal stays attractive).
    """

    rho_s: float = 1.0
    n: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "rho_s", _check("goal_scaling.rho_s", self.rho_s))
        object.__setattr__(self, "n", _check("goal_scaling.n", self.n))

    def settings(self) -> GoalScalingSettings:
        """The numbers as the compiled law reads them."""
        return GoalScalingSettings(float(self.rho_s), float(self.n))

    def scale(self, rho_g: float) -> float:
        """s(rho_g) in [0, 1]."""
        return _goal_scale(float(rho_g), self.rho_s, self.n)


def goal_influence(rho0: float, goal_distance: np.ndarray) -> np.ndarray:
    """Each pair's influence distance capped at its distance at the goal: min(rho0, max(d_goal, 0)) (no, nl) [m].

    With it, no pair pushes at the goal configuration, so the goal stays the field's minimum however near an
    obstacle it lies (a gripper 5 cm over a table); a pair pushes where its link comes nearer the obstacle than
    it will be at the goal, with FIRAS's barrier at contact as before. Far from the goal the pairs the goal keeps
    far (d_goal >= rho0) act as plain FIRAS.
    """
    return np.minimum(float(rho0), np.maximum(np.asarray(goal_distance, dtype=float), 0.0))


#: the influence distance of the paper scenario and of Firas() [m] (not printed in the paper; chosen here)
DEFAULT_RHO0 = 1.0


@dataclass(frozen=True)
class Firas:
    """Khatib's FIRAS repulsion with gain ``k0`` and influence distance ``rho0`` [m] (eq. 13-14)."""

    k0: float = 1.0
    rho0: float = DEFAULT_RHO0

    def __post_init__(self) -> None:
        object.__setattr__(self, "k0", _check("k0", self.k0, allow_zero=True))
        object.__setattr__(self, "rho0", _check("rho0", self.rho0))

    def settings(self, influence: np.ndarray | None = None) -> FirasSettings:
        """The numbers as the compiled law reads them; ``influence`` (no, nl): the pairs' own influence distances (None: none)."""
        return FirasSettings(float(self.k0), float(self.rho0), np.zeros((0, 0)) if influence is None else np.asarray(influence, dtype=float))

    def potential(self, rho: float) -> float:
        """phi_o(rho) (eq. 13); +inf for rho <= 0."""
        if rho <= 0.0:
            return np.inf
        if rho > self.rho0:
            return 0.0
        return 0.5 * self.k0 * (1.0 / rho - 1.0 / self.rho0) ** 2

    def magnitude(self, rho: float) -> float:
        """|F_o| = k0 (1/rho - 1/rho0) / rho^2 for 0 < rho <= rho0, else 0 (eq. 14)."""
        return _firas_magnitude(float(rho), self.k0, self.rho0)

    def force(self, rho: float, grad_rho: np.ndarray) -> np.ndarray:
        """F_o = k0 (1/rho - 1/rho0) / rho^2 grad rho (eq. 14): away from the obstacle."""
        return self.magnitude(rho) * np.asarray(grad_rho, dtype=float)
