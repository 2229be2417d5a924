"""The field planner: the paper's potential field alone, with the scenario's escape (``planner = "field"``).

Nothing is planned before the run: the law's attraction pulls the robot to the goal (a configuration or a
task goal), the repulsion holds it off the obstacles, and the scenario's escape (:mod:`mobman_pin.control.escape`)
works it out of local minima. The stop rule is |X - X_d|.
"""

from __future__ import annotations

from .base import Plan, PlanRequest


class FieldPlanner:
    """The paper's field: no route, no guide; the scenario's rho0, goal scaling and escape as they are."""

    name = "field"

    def plan(self, request: PlanRequest) -> Plan:
        """The field's plan: what the scenario set, unchanged."""
        return Plan(None, None, float(request.rho0), request.goal_scaling, request.escape)


__all__ = ["FieldPlanner"]
