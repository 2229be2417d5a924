"""Scenario to result: build the model and the controller, simulate, keep partial results."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .exceptions import SimulationError
from .model import MobileManipulator
from .planning.control import DampedInverse, PotentialFieldController
from .planning.potentials import Attractive, Firas
from .scenario import Scenario
from .simulation import SimulationResult, StopCriteria, simulate


@dataclass(frozen=True)
class Run:
    """A finished (or failed) run of a scenario."""

    scenario: Scenario
    robot: MobileManipulator
    controller: PotentialFieldController
    result: SimulationResult
    error: SimulationError | None  #: why it ended early, if it did

    @property
    def X_s(self) -> np.ndarray:
        """The start output, from forward kinematics (the printed X_s is unreachable, errata E14)."""
        return self.robot.output(self.scenario.q_start)

    @property
    def X_d(self) -> np.ndarray:
        """The goal output, from forward kinematics of the printed goal angles."""
        return self.robot.output(self.scenario.q_goal)


def build_controller(
    robot: MobileManipulator,
    scenario: Scenario,
    law: str = "corrected",
    repulsion: str = "whole-body",
    inverse: DampedInverse = DampedInverse(),
) -> PotentialFieldController:
    """The torque law of section 4 for ``scenario`` on ``robot``."""
    return PotentialFieldController(
        robot,
        Attractive(robot.output(scenario.q_goal), scenario.kp, scenario.kv),
        Firas(scenario.k0, scenario.rho0),
        scenario.obstacles,
        repulsion=repulsion,
        law=law,
        inverse=inverse,
    )


def run_scenario(
    scenario: Scenario,
    law: str = "corrected",
    repulsion: str = "whole-body",
    stop: StopCriteria = StopCriteria(),
    progress: Callable[[int], None] | None = None,
    robot: MobileManipulator | None = None,
) -> Run:
    """Simulate ``scenario``; a run that diverges, collides or stalls keeps its partial result."""
    robot = MobileManipulator.from_params(scenario.params) if robot is None else robot
    controller = build_controller(robot, scenario, law, repulsion)
    try:
        result = simulate(
            robot, controller, scenario.q_start, None, scenario.duration, scenario.dt,
            X_d=controller.attractive.X_d, stop=stop, obstacle_names=[o.name for o in scenario.obstacles],
            progress=progress,
        )  # fmt: skip
        error = None
    except SimulationError as exc:
        result, error = exc.result, exc
    return Run(scenario, robot, controller, result, error)
