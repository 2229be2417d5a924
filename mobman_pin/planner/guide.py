"""The guided planner's law: a carrot along the global route, then a parking phase (one definition for both engines).

**Carrot.** The base point L's goal moves along the route of :mod:`.route`
(an (n, 3) array of waypoints x, y and arc length s): it lies ``lead`` metres
of arc ahead of L's projection on the route, which only moves forward. Every
position task's goal moves with it, as the detour's does (the arm keeps its
place relative to the base and does not stretch toward the far goal). When the
carrot reaches the route's end the goals are the real ones. L farther than
``tube`` from the route asks for a new route (:attr:`Guide.tube`).

**Parking.** A potential field stops where the tasks converge: for a
differential drive that leaves the heading free (the base point L fixes two of
the base's three coordinates). Within ``park_radius`` of L's goal, with the
carrot at the end, the base's rows follow instead Astolfi's polar-coordinate
pose stabiliser (Astolfi 1999, "Exponential stabilization of a wheeled mobile
robot via discontinuous control"; in the gains of Siegwart & Nourbakhsh's
textbook): with rho the distance of P to its goal, alpha the bearing of the
goal from the heading and beta = phi_goal - (bearing),

    v = k_rho rho,    omega = k_alpha alpha + k_beta beta,
    k_rho > 0, k_beta < 0, k_alpha > k_rho  (and k_alpha + 5/3 k_beta - 2/pi k_rho > 0: no cusp),

driving backward when the goal lies behind (|alpha| > pi/2). (v, omega) is
L's velocity v (cos phi, sin phi) + omega l (-sin phi, cos phi), which the
base point servos to (:func:`guided_accel_into`). Brockett's condition rules out a
smooth static law; this one is discontinuous at rho = 0, where it turns on the
spot to the goal heading.

**The arm.** Throughout, the joints move to their goal values by a PD law in
joint space and the wheels alone serve the base point (:func:`guided_accel_into`):
the task-space law would let the arm end at another solution for A (the paper
robot's run then ends with theta1 off by pi and theta3 by 2 pi), and, with as
many task rows as velocities, it ties the arm's motion to the base's so that
a bend of the route flings the arm (seen on the paper run: sigma_min 1e-5).

``converged`` then means the goal configuration (:func:`goal_error`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..control.guided import GuideSettings
from ..control.potentials import GoalScaling
from ..exceptions import ScenarioError
from ..jit import leaf

#: the slots of the carrot's state vector (:func:`carrot_update`)
G_S, G_SEG, G_AT_END, G_OFF, G_PARK, G_REPLANS, G_TURN, G_NO_ROUTE = range(8)
GUIDE_STATE = 8


@dataclass(frozen=True)
class Guide:
    """The guided planner's settings.

    Attributes:
        margin: added to the base's radius when the route is planned [m] (the arm's reach and the tracking error).
        lead: how far ahead of L, along the route, the carrot goes [m].
        tube: L farther than this from the route asks for a new route [m].
        max_replans: at most this many new routes in a run.
        park_radius: the parking phase starts within this distance of L's goal, the carrot at the end [m];
            it ends beyond twice that.
        k_rho, k_alpha, k_beta: Astolfi's gains [1/s].
        servo: the gain of the base point's velocity servo in the parking phase [1/s].
        v_max, w_max: the parking phase's speed limits [m/s], [rad/s].
        position_tolerance, heading_tolerance, joint_tolerance: the goal configuration [m], [rad], [rad or m].
        rho0: the repulsion's reach under the guided planner, at most [m]: the route keeps the base clear of the
            known obstacles, so the field only guards the links near them (the scenario's rho0 when smaller).
        goal_scaling: the repulsion faded near the goal when the scenario sets none (None: plain FIRAS).
    """

    margin: float = 0.15
    lead: float = 0.6
    tube: float = 0.6
    max_replans: int = 5
    park_radius: float = 0.3
    k_rho: float = 1.0
    k_alpha: float = 3.0
    k_beta: float = -1.0
    servo: float = 8.0
    v_max: float = 0.3
    w_max: float = 0.6
    position_tolerance: float = 0.02
    heading_tolerance: float = math.radians(2.0)
    joint_tolerance: float = 0.05
    rho0: float = 0.4
    goal_scaling: GoalScaling | None = GoalScaling()

    def __post_init__(self) -> None:
        for name in ("margin", "lead", "tube", "park_radius", "k_rho", "k_alpha", "servo", "v_max", "w_max", "position_tolerance",
                     "heading_tolerance", "joint_tolerance", "rho0"):  # fmt: skip
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ScenarioError(f"Guide.{name}={value!r}: expected a finite number > 0")
        if not self.k_beta < 0:
            raise ScenarioError(f"Guide.k_beta={self.k_beta!r}: expected a number < 0 (Astolfi's law)")
        if not self.k_alpha > self.k_rho:
            raise ScenarioError(f"Guide.k_alpha={self.k_alpha!r}: expected more than k_rho={self.k_rho!r} (Astolfi's law)")

    def settings(self) -> GuideSettings:
        """The settings as :func:`carrot_update`, :func:`parking_velocity` and :func:`goal_error` read them."""
        return GuideSettings(*(float(getattr(self, name)) for name in GuideSettings._fields))



def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


wrap = leaf(_wrap)


def _carrot_update(state: np.ndarray, path: np.ndarray, px: float, py: float, g: GuideSettings) -> tuple[float, float]:
    """The carrot (x, y) [m] for L at (px, py); updates ``state`` (G_S, G_SEG, G_AT_END, G_OFF).

    ``path`` (n, 3): x, y, s of the route; ``g``: :meth:`Guide.settings`. The projection searches forward
    from the last segment, no farther than twice the lead past the last progress, and never goes back.
    """
    n = path.shape[0]
    lead = g.lead
    s_cur = state[G_S]
    seg0 = int(state[G_SEG])
    best_d2, best_s, best_seg = math.inf, s_cur, seg0
    for i in range(seg0, n - 1):
        if path[i, 2] > s_cur + 2.0 * lead:
            break
        ax, ay, s0 = path[i, 0], path[i, 1], path[i, 2]
        dx, dy, ds = path[i + 1, 0] - ax, path[i + 1, 1] - ay, path[i + 1, 2] - s0
        l2 = dx * dx + dy * dy
        t = 0.0 if l2 == 0.0 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / l2))
        ex, ey = px - (ax + t * dx), py - (ay + t * dy)
        d2 = ex * ex + ey * ey
        if d2 < best_d2:
            best_d2, best_s, best_seg = d2, s0 + t * ds, i
    if best_s > s_cur:
        state[G_S], state[G_SEG] = best_s, float(best_seg)
    state[G_OFF] = math.sqrt(best_d2) if best_d2 < math.inf else 0.0
    total = path[n - 1, 2]
    s_c = min(state[G_S] + lead, total)
    state[G_AT_END] = 1.0 if s_c >= total else 0.0
    j = int(state[G_SEG])
    while j < n - 2 and path[j + 1, 2] < s_c:
        j += 1
    ds = path[j + 1, 2] - path[j, 2] if n > 1 else 0.0
    t = 0.0 if ds <= 0.0 else min(1.0, max(0.0, (s_c - path[j, 2]) / ds))
    k = min(j + 1, n - 1)
    return path[j, 0] + t * (path[k, 0] - path[j, 0]), path[j, 1] + t * (path[k, 1] - path[j, 1])


carrot_update = leaf(_carrot_update)


def _parking_velocity(state: np.ndarray, q: np.ndarray, q_goal: np.ndarray, look_ahead: float, g: GuideSettings) -> tuple[float, float]:
    """L's desired velocity (2,) [m/s] under Astolfi's law for the base pose q[0:3] toward q_goal[0:3] (see the module doc).

    Near the goal's position (P within the position tolerance and off the goal heading's line by less than
    25 % of it; left beyond twice, or 50 %, ``state[G_TURN]``) the goal's bearing is noise: the base turns to
    the goal heading, correcting only along its heading. What that leaves, the offset across the goal
    heading, is below 25 % of the tolerance.
    """
    x, y, phi = q[0], q[1], q[2]
    dx, dy = q_goal[0] - x, q_goal[1] - y
    rho = math.hypot(dx, dy)
    lateral = abs(-math.sin(q_goal[2]) * dx + math.cos(q_goal[2]) * dy)  # what a turn and a move along the heading leave
    if state[G_TURN] != 0.0 and (rho > 2.0 * g.position_tolerance or lateral > 0.5 * g.position_tolerance):
        state[G_TURN] = 0.0
    elif state[G_TURN] == 0.0 and rho < g.position_tolerance and lateral < 0.25 * g.position_tolerance:
        state[G_TURN] = 1.0
    if state[G_TURN] != 0.0:
        v, w = g.k_rho * (dx * math.cos(phi) + dy * math.sin(phi)), g.k_alpha * wrap(q_goal[2] - phi)
    else:
        bearing = math.atan2(dy, dx)
        alpha = wrap(bearing - phi)
        beta = wrap(q_goal[2] - bearing)
        sign = 1.0
        if abs(alpha) > 0.5 * math.pi:  # the goal is behind: drive backward
            sign, alpha, beta = -1.0, wrap(alpha + math.pi), wrap(beta + math.pi)
        v, w = sign * g.k_rho * rho, g.k_alpha * alpha + g.k_beta * beta
    s = 1.0
    if abs(v) > g.v_max:
        s = g.v_max / abs(v)
    if abs(w) * s > g.w_max:
        s = g.w_max / abs(w)
    v, w = s * v, s * w
    c, sn = math.cos(phi), math.sin(phi)
    return v * c - w * look_ahead * sn, v * sn + w * look_ahead * c


parking_velocity = leaf(_parking_velocity)


def _goal_error(task_error: float, tol: float, q: np.ndarray, q_goal: np.ndarray, g: GuideSettings) -> float:
    """The goal configuration's error as a task error [m]: ``tol`` times the largest of the error/tolerance ratios.

    The ratios: |X - X_d| / tol, |P - P_goal| / position_tolerance, |heading error| / heading_tolerance and
    each joint's |q - q_goal| / joint_tolerance. So the result is below ``tol`` exactly when all of them hold.
    """
    r = task_error / tol
    r = max(r, math.hypot(q[0] - q_goal[0], q[1] - q_goal[1]) / g.position_tolerance)
    r = max(r, abs(wrap(q[2] - q_goal[2])) / g.heading_tolerance)
    for i in range(3, q.shape[0]):
        r = max(r, abs(q[i] - q_goal[i]) / g.joint_tolerance)
    return tol * r


goal_error = leaf(_goal_error)


def _guide_step(state: np.ndarray, path: np.ndarray, q: np.ndarray, q_goal: np.ndarray, L: tuple[float, float],
                L_goal: tuple[float, float], look_ahead: float, g: GuideSettings, shift: np.ndarray, park: np.ndarray) -> None:  # fmt: skip
    """One control step of the guided planner: the goals' ``shift`` (4,) [m] and ``park`` (3,): (on, L' x, L' y).

    shift[0:2] moves L's goal (``L_goal``) to the carrot along ``path``, shift[2:4] the other position tasks'
    by as much (they are not steered in the guided planner: the arm goes to its goal joints, :func:`guided_accel_into`;
    the shift keeps their errors those of the carrot's goal). Then the parking phase within ``park_radius``
    of L's goal, the carrot at the end (it ends beyond twice that).
    """
    cx, cy = carrot_update(state, path, L[0], L[1], g)
    shift[0], shift[1] = cx - L_goal[0], cy - L_goal[1]
    shift[2], shift[3] = shift[0], shift[1]
    near = math.hypot(L[0] - L_goal[0], L[1] - L_goal[1])
    if state[G_PARK] != 0.0:
        if near > 2.0 * g.park_radius or state[G_AT_END] == 0.0:
            state[G_PARK] = 0.0
    elif state[G_AT_END] != 0.0 and near < g.park_radius:
        state[G_PARK] = 1.0
    park[0] = state[G_PARK]
    if park[0] != 0.0:
        park[1], park[2] = parking_velocity(state, q, q_goal, look_ahead, g)


guide_step = leaf(_guide_step)


def _needs_route(state: np.ndarray, g: GuideSettings) -> bool:
    """Whether L has left the route's tube (farther than ``tube`` from it, not parking) with new routes left."""
    return state[G_OFF] > g.tube and state[G_PARK] == 0.0 and state[G_REPLANS] < g.max_replans and state[G_NO_ROUTE] == 0.0


needs_route = leaf(_needs_route)


def _new_route_taken(state: np.ndarray, found: bool, g: GuideSettings) -> None:
    """A new route from where the robot is: back to its start (``found``), or no more tries (none from here)."""
    if found:
        state[G_S], state[G_SEG], state[G_AT_END] = 0.0, 0.0, 0.0
        state[G_REPLANS] += 1.0
    else:
        state[G_NO_ROUTE] = 1.0


new_route_taken = leaf(_new_route_taken)


class GuideState:
    """A run's guide on the Python engine: the route as the carrot kernel reads it, and its state.

    Args:
        route: the route's path (n, 3) (:meth:`mobman_pin.control.route.Route.as_path`).
        q_goal: the goal configuration (nq,).
        guide: the settings.
        replan: a new route's path from a configuration q (None: none from there); None: never replan.
    """

    def __init__(self, path: np.ndarray, q_goal: np.ndarray, guide: Guide, replan: Callable[[np.ndarray], np.ndarray | None] | None = None) -> None:
        self.replan = replan
        self.first_path = np.ascontiguousarray(path, dtype=float)
        self.path = self.first_path
        self.q_goal = np.asarray(q_goal, dtype=float).copy()
        self.guide = guide
        self.g = guide.settings()
        self.state = np.zeros(GUIDE_STATE)
        self.shift, self.park = np.zeros(4), np.zeros(3)

    def reset(self) -> None:
        """A new run: back to the first route's start."""
        self.state[:] = 0.0
        self.path = self.first_path

    def new_route(self, q: np.ndarray) -> np.ndarray | None:
        """When L has left the tube: a new route from q (taken, and returned), else None."""
        if self.replan is None or not needs_route(self.state, self.g):
            return None
        path = self.replan(q)
        new_route_taken(self.state, path is not None, self.g)
        if path is not None:
            self.path = np.ascontiguousarray(path, dtype=float)
        return path

    @property
    def replans(self) -> int:
        """The new routes taken so far."""
        return int(self.state[G_REPLANS])

    def step(self, q: np.ndarray, L: np.ndarray, L_goal: np.ndarray, look_ahead: float) -> tuple[np.ndarray, np.ndarray]:
        """(shift (4,), park (3,)) at configuration q, the base point at L (2,), its goal L_goal (2,)."""
        guide_step(self.state, self.path, q, self.q_goal, (float(L[0]), float(L[1])), (float(L_goal[0]), float(L_goal[1])),
                   float(look_ahead), self.g, self.shift, self.park)  # fmt: skip
        return self.shift, self.park


__all__ = [
    "GUIDE_STATE", "G_AT_END", "G_NO_ROUTE", "G_OFF", "G_PARK", "G_REPLANS", "G_S", "G_SEG", "G_TURN", "Guide", "GuideState", "carrot_update",
    "goal_error", "guide_step", "needs_route", "new_route_taken", "parking_velocity", "wrap",
]
