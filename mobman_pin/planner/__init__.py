"""Planners: what the law is handed before and during a run (the extension point of :mod:`.base`).

* :mod:`.base`: :class:`Planner`, :class:`PlanRequest`, :class:`Plan` and the registry
  (:func:`register_planner`, :func:`planner_named`).
* :mod:`.guided`: the default planner: the base's route (:mod:`.route`), the carrot and the parking (:mod:`.guide`).
* :mod:`.field`: the paper's potential field alone, with the scenario's escape.
"""

from .base import (
           BUILT_IN,
           Plan,
           Planner,
           PlanRequest,
           planner_named,
           planner_names,
           register_planner,
           unregister_planner,
)
from .field import FieldPlanner
from .guide import Guide, GuideState
from .guided import GuidedPlanner
from .route import Route, Unreachable, plan_route

register_planner(GuidedPlanner())
register_planner(FieldPlanner())

__all__ = ["BUILT_IN", "FieldPlanner", "Guide", "GuideState", "GuidedPlanner", "Plan", "PlanRequest", "Planner", "Route", "Unreachable",
           "plan_route", "planner_named", "planner_names", "register_planner", "unregister_planner"]
