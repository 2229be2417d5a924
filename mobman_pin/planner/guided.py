"""The guided planner (``planner = "guided"``, the default): a route for the base, a carrot along it, parking.

Before the run it plans the base point's route through the known obstacles (:func:`.route.plan_route`: the
shortest way on a visibility graph, tier by tier, or the proof that there is none) and hands the law a
:class:`.guide.GuideState` that moves the base point's goal along the route and parks the base at the goal pose
(:mod:`.guide`). Its field only guards the links: the repulsion reaches at most ``Guide.rho0``, no pair reaches farther
than it will be at the goal (``goal_influence``: nothing holds the robot off a free goal), and it fades at the
goal (``Guide.goal_scaling`` unless the scenario sets one), and no escape runs. The stop rule is the goal
configuration (:func:`.guide.goal_error`). ``docs/planning.md`` has the design.
"""

from __future__ import annotations

import numpy as np

from ..control.modes import Escape
from ..exceptions import ScenarioError, UnreachableError
from ..geometry.footprint import base_extent
from .base import Plan, PlanRequest
from .guide import GuideState
from .route import Route, Unreachable, plan_route


class GuidedPlanner:
    """The route, the carrot and the parking (see the module doc)."""

    name = "guided"

    def plan(self, request: PlanRequest) -> Plan:
        """The route from the start to the goal configuration's base and the guide that follows it.

        Raises:
            ScenarioError: no goal configuration, a task goal of its own, or tasks without a base point.
            UnreachableError: no way to the goal exists; ``evidence`` holds the proof (:class:`.route.Unreachable`).
        """
        q_goal = request.q_goal
        if q_goal is None:
            raise ScenarioError("planner 'guided' parks at the goal configuration: give q_goal, or use planner='field'")
        if request.X_goal is not None:
            raise ScenarioError("planner 'guided' parks at the goal configuration, and a task goal (X_goal) of its own could contradict "
                                "it: use planner='field' for a task goal")  # fmt: skip
        if not any(t.kind == "base" for t in request.tasks):
            raise ScenarioError("planner 'guided' steers the base point: add a base task (kind 'base'), or use planner='field'")
        base, guide, obstacles = base_extent(request.robot), request.guide, tuple(request.obstacles)
        found = plan_route(request.q_start, q_goal, obstacles, base, guide.margin)
        if isinstance(found, Unreachable):
            raise UnreachableError(f"unreachable: {found.reason}", found)

        def replan(q: np.ndarray) -> np.ndarray | None:
            again = plan_route(q, q_goal, obstacles, base, guide.margin)
            return again.as_path() if isinstance(again, Route) else None

        goal_scaling = guide.goal_scaling if request.goal_scaling is None else request.goal_scaling
        state = GuideState(found.as_path(), q_goal, guide, replan)
        return Plan(state, found, min(float(request.rho0), guide.rho0), goal_scaling, Escape.NONE, goal_influence=True)


__all__ = ["GuidedPlanner"]
