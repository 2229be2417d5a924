"""The law's side of the guided planner: its settings as the kernels read them, its v', and what the law reads of a guide.

The guided planner (:mod:`mobman_pin.planner.guide`) moves the base point's goal along a route and parks the
base; the law it hands those goals to lives here, below the planner: :func:`guided_accel_into` (the wheels serve
the base point, the joints go to the goal's in joint space), :class:`GuideSettings` (the numbers of
:class:`mobman_pin.planner.guide.Guide`, which the law's park servo and the planner's compiled kernels both read),
and :class:`GuideTracker`, what the controller calls of a guide each step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np

from ..jit import leaf


class GuideSettings(NamedTuple):
    """:class:`Guide`'s numbers as the compiled kernels read them (:meth:`Guide.settings`; the units of :class:`Guide`)."""

    lead: float
    tube: float
    park_radius: float
    k_rho: float
    k_alpha: float
    k_beta: float
    servo: float
    v_max: float
    w_max: float
    position_tolerance: float
    heading_tolerance: float
    joint_tolerance: float
    max_replans: float  #: a count, as a float (compared with the state's replan count)


#: the settings of a law without a guide (never read: :attr:`mobman_pin.control.law.Modes.guided` is off)
NO_GUIDE = GuideSettings(*([1.0] * len(GuideSettings._fields)))


class GuideTracker(Protocol):
    """What the controller and the engines read of a guide (:class:`mobman_pin.planner.guide.GuideState` is one)."""

    g: GuideSettings  #: the settings
    q_goal: np.ndarray  #: (nq,) the goal configuration: the parking's and the stop rule's
    path: np.ndarray  #: (n, 3) the route being followed
    state: np.ndarray  #: the carrot's state (:data:`mobman_pin.planner.guide.GUIDE_STATE` slots)
    replan: Callable[[np.ndarray], np.ndarray | None] | None  #: a new route's path from q; None: never replan
    park: np.ndarray  #: (3,) the parking phase's flag and velocity of this step

    def reset(self) -> None:
        """Back to the first route's start (a new run)."""

    def step(self, q: np.ndarray, L: np.ndarray, L_goal: np.ndarray, look_ahead: float) -> tuple[np.ndarray, np.ndarray]:
        """(shift (4,), park (3,)) at configuration q, the base point at L (2,), its goal L_goal (2,)."""
        ...

    def new_route(self, q: np.ndarray) -> np.ndarray | None:
        """When the base point has left the route's tube: a new route from q (taken, and returned), else None."""
        ...

    @property
    def replans(self) -> int:
        """The new routes taken so far."""
        ...


def _guided_accel_into(J: np.ndarray, row: int, bx: float, by: float, v: np.ndarray, q: np.ndarray, q_goal: np.ndarray, gains: tuple,
                       speed: np.ndarray, vdot: np.ndarray) -> None:  # fmt: skip
    """The law's v' (nv,) under the guided planner: the wheels give the base point the acceleration asked of it, the joints go to the goal's.

    (bx, by) is what the base rows ask of J v' (the carrot's attraction minus Jdot v on the route; the
    servo to Astolfi's velocity when parking). L rides on the base, so its Jacobian rows J[row:row + 2] have
    no joint columns, and their wheel block is invertible for a look-ahead l != 0: the wheels' v' solves
    J[row:row + 2, 0:2] v'_w = (bx, by). Each joint servos to a speed: v'_j = kv (q'_j* - q'_j) with
    q'_j* = -(kp / kv) (q_j - q_goal_j) held within +-``fraction`` of its speed limit ``speed[j]`` (the task
    speed servo's form, :mod:`mobman_pin.control.limits`; without limits ``fraction`` is inf and it is the PD law
    -kp (q_j - q_goal_j) - kv q'_j), critically damped: kv = 2 sqrt(kp), so that a goal at the edge of a
    joint's range is not overshot (TIAGo's went 1.6 cm past with the task's kv). ``gains``: (kp [1/s^2],
    fraction [-]). The arm rides to its goal posture in joint space, so the run ends at the goal joints, not
    at another arm solution for A.
    """
    kp, fraction = gains
    kv = 2.0 * math.sqrt(kp)
    a, b, c, d = J[row, 0], J[row, 1], J[row + 1, 0], J[row + 1, 1]
    det = a * d - b * c
    vdot[0] = (d * bx - b * by) / det
    vdot[1] = (-c * bx + a * by) / det
    for i in range(2, v.shape[0]):
        e = q[i + 1] - q_goal[i + 1]
        cap = fraction * speed[i - 2]
        if kv > 0.0 and cap < math.inf:
            vdot[i] = kv * (min(cap, max(-cap, -(kp / kv) * e)) - v[i])
        else:
            vdot[i] = -kp * e - kv * v[i]


guided_accel_into = leaf(_guided_accel_into)


__all__ = ["NO_GUIDE", "GuideSettings", "GuideTracker", "guided_accel_into"]
