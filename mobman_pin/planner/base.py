"""The planner's extension point: what a planner is asked, what it hands the law, and the registry both engines read.

A planner runs before the simulation: from a :class:`PlanRequest` (the robot, the start, the goal and the known
obstacles) it returns a :class:`Plan`, or raises :class:`~mobman_pin.UnreachableError` with the evidence. The plan
says what the law gets each step and when the run has arrived:

* ``guide``: the per-step goal (:class:`~mobman_pin.control.guided.GuideTracker`: the base point's goal shifted
  along a route, then the parking phase), stepped by the controller and, through its compiled kernels
  (:mod:`.guide`), by the compiled loop; None: the potential field alone, with the plan's ``escape``;
* ``rho0``, ``goal_scaling``: the field the plan needs (the guided planner's only guards the links);
* the stop rule: with a guide, the goal configuration (:func:`.guide.goal_error`); without, |X - X_d|.

A new planner is one file: a class with a ``name`` and a ``plan(request)`` method, registered with
:func:`register_planner`; a scenario's ``planner = "NAME"`` then takes it (:func:`planner_named`). The built-in
planners are :class:`~.guided.GuidedPlanner` (``"guided"``) and :class:`~.field.FieldPlanner` (``"field"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from ..control.guided import GuideTracker
from ..control.modes import Escape
from ..control.potentials import GoalScaling
from ..control.tasks import Task
from ..dynamics.model import MobileManipulator
from ..exceptions import ScenarioError
from ..geometry.obstacles import Obstacle
from .guide import Guide
from .route import Route


class PlanRequest(NamedTuple):
    """What a planner is asked: the robot, where it starts, what it is to reach, what stands in the way."""

    robot: MobileManipulator
    q_start: np.ndarray  #: (nq,) the start configuration
    q_goal: np.ndarray | None  #: (nq,) the goal configuration; None: a task goal alone (X_goal)
    X_goal: np.ndarray | None  #: (m,) a task goal of its own; None: the goal configuration's outputs
    obstacles: Sequence[Obstacle]  #: the known obstacles
    tasks: Sequence[Task]  #: the law's task list
    guide: Guide  #: the guided planner's settings (the scenario's ``guide``)
    rho0: float  #: the scenario's repulsion reach [m]
    goal_scaling: GoalScaling | None  #: the scenario's goal scaling (None: none asked for)
    escape: Escape  #: the scenario's escape from local minima


class Plan(NamedTuple):
    """What a planner hands the run (see the module doc)."""

    guide: GuideTracker | None  #: the per-step goal; None: the field alone
    route: Route | None  #: the base's route as planned (reported in the summary), if any
    rho0: float  #: the repulsion's reach under this plan [m]
    goal_scaling: GoalScaling | None  #: the repulsion faded near the goal, or None
    escape: Escape  #: the law's escape from local minima (none under a guide)
    goal_influence: bool = False  #: each pair's repulsion capped at its distance at the goal (ControllerSettings')


class Planner(Protocol):
    """A planner: registered by its ``name`` (:func:`register_planner`)."""

    name: str  #: what a scenario's ``planner`` field calls it

    def plan(self, request: PlanRequest) -> Plan:
        """The plan for ``request``.

        Raises:
            ScenarioError: a request this planner cannot take (saying which field, and what it needs).
            UnreachableError: no plan exists; its ``evidence`` says why, in numbers.
        """
        ...


_PLANNERS: dict[str, Planner] = {}


def register_planner(planner: Planner) -> Planner:
    """Add ``planner`` to the registry under ``planner.name`` (a new name, or the same object again); returns it.

    Raises:
        ScenarioError: the name is not a non-empty string, or another planner has it already.
    """
    name = getattr(planner, "name", None)
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"a planner needs a non-empty string name, got {name!r}")
    if not callable(getattr(planner, "plan", None)):
        raise ScenarioError(f"planner {name!r} has no plan(request) method")
    if _PLANNERS.get(name, planner) is not planner:
        raise ScenarioError(f"a planner named {name!r} is registered already ({type(_PLANNERS[name]).__name__})")
    _PLANNERS[name] = planner
    return planner


def unregister_planner(name: str) -> None:
    """Remove the planner registered as ``name`` (a test's own, say); the built-in ones stay.

    Raises:
        ScenarioError: ``name`` is a built-in planner, or none is registered under it.
    """
    if name in BUILT_IN:
        raise ScenarioError(f"planner {name!r} is built in; it stays registered")
    if _PLANNERS.pop(name, None) is None:
        raise ScenarioError(f"no planner named {name!r}; registered: {planner_names()}")


def planner_names() -> list[str]:
    """The registered planners' names, the built-in ones first."""
    return [*BUILT_IN, *sorted(n for n in _PLANNERS if n not in BUILT_IN)]


def planner_named(name: object) -> Planner:
    """The planner registered as ``name``.

    Raises:
        ScenarioError: ``"planner='X' is not a planner; choose one of ['guided', 'field', ...]"``.
    """
    planner = _PLANNERS.get(name) if isinstance(name, str) else None
    if planner is None:
        raise ScenarioError(f"planner={name!r} is not a planner; choose one of {planner_names()}")
    return planner


#: the planners the package ships, in their order (the command line's choices)
BUILT_IN = ("guided", "field")

__all__ = ["BUILT_IN", "Plan", "PlanRequest", "Planner", "planner_named", "planner_names", "register_planner", "unregister_planner"]
