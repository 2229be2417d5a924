"""A planner written as a user would, in one file: the base point's goal slides along the straight line to the goal.

No obstacle avoidance (it is for open floors): the route is the segment from the start's base point to the goal's,
tracked by the guided planner's carrot and parking (``GuideState``), with the field of the scenario as it is. It
touches nothing in the package: ``tests/test_extension_points.py`` registers it and runs it on both engines.
"""

from __future__ import annotations

import math

import numpy as np

from mobman_pin.control.modes import Escape
from mobman_pin.exceptions import ScenarioError
from mobman_pin.planner import Plan, PlanRequest
from mobman_pin.planner.guide import GuideState


def _look_ahead_point(q: np.ndarray, look_ahead: float) -> np.ndarray:
    return np.array([q[0] + look_ahead * math.cos(q[2]), q[1] + look_ahead * math.sin(q[2])])


class StraightPlanner:
    """The straight line from the start's base point to the goal's, as a two-point route."""

    name = "straight"

    def plan(self, request: PlanRequest) -> Plan:
        if request.q_goal is None:
            raise ScenarioError("planner 'straight' drives to the goal configuration: give q_goal")
        look = request.robot.look_ahead
        a, b = _look_ahead_point(request.q_start, look), _look_ahead_point(request.q_goal, look)
        path = np.array([[a[0], a[1], 0.0], [b[0], b[1], float(np.hypot(*(b - a)))]])
        return Plan(GuideState(path, request.q_goal, request.guide), None, float(request.rho0), request.goal_scaling, Escape.NONE)
