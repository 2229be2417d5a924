"""Scenario to result: build the model and the controller, simulate, keep partial results."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .exceptions import ScenarioError, SimulationError
from .model import MobileManipulator
from .planning.control import DampedInverse, PotentialFieldController
from .planning.potentials import Attractive, Firas
from .scenario import Scenario
from .simulation import PinocchioEngine, SimulationResult, StopCriteria, simulate


@dataclass(frozen=True)
class Run:
    """A finished (or failed) run of a scenario."""

    scenario: Scenario
    robot: MobileManipulator
    controller: PotentialFieldController
    result: SimulationResult
    error: SimulationError | None  #: why it ended early, if it did
    engine: str = "pinocchio"  #: "pinocchio" or "compiled"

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
    compiled: bool = False,
) -> PotentialFieldController:
    """The torque law of section 4 for ``scenario`` on ``robot`` (``compiled``: the numba one)."""
    cls = PotentialFieldController
    if compiled:
        from .fast import CompiledController as cls
    return cls(
        robot,
        Attractive(robot.output(scenario.q_goal), scenario.kp, scenario.kv),
        Firas(scenario.k0, scenario.rho0),
        scenario.obstacles,
        repulsion=repulsion,
        law=law,
        inverse=inverse,
    )


ENGINES = ("auto", "pinocchio", "compiled")


def choose_engine(engine: str, robot: MobileManipulator) -> str:
    """``auto`` is ``compiled`` for the paper robot when numba is installed, else ``pinocchio``."""
    if engine not in ENGINES:
        raise ScenarioError(f"engine={engine!r} is not an engine; choose one of {list(ENGINES)}")
    if engine != "auto":
        return engine
    if robot.params is None:
        return "pinocchio"
    try:
        import numba  # noqa: F401
    except ImportError:
        return "pinocchio"
    return "compiled"


def run_scenario(
    scenario: Scenario,
    law: str = "corrected",
    repulsion: str = "whole-body",
    stop: StopCriteria = StopCriteria(),
    progress: Callable[[int], None] | None = None,
    robot: MobileManipulator | None = None,
    engine: str = "auto",
) -> Run:
    """Simulate ``scenario``; a run that diverges, collides or stalls keeps its partial result.

    ``engine``: ``"pinocchio"`` (the reference: Pinocchio calls from Python),
    ``"compiled"`` (the closed forms compiled with numba; the paper robot only)
    or ``"auto"`` (compiled where it can be).
    """
    robot = MobileManipulator.from_params(scenario.params) if robot is None else robot
    engine = choose_engine(engine, robot)
    if engine == "compiled":
        from . import fast

        controller = build_controller(robot, scenario, law, repulsion, compiled=True)
        stepper: PinocchioEngine = fast.CompiledEngine(robot)  # type: ignore[assignment]
        # compile (or load from numba's cache) before the clock of the run starts
        tau = controller(scenario.q_start, np.zeros(robot.nv)).tau
        stepper.step(scenario.q_start, np.zeros(robot.nv), tau, scenario.dt)
        stepper.energy(scenario.q_start, np.zeros(robot.nv))
    else:
        controller = build_controller(robot, scenario, law, repulsion)
        stepper = PinocchioEngine(robot)
    try:
        result = simulate(
            robot, controller, scenario.q_start, None, scenario.duration, scenario.dt,
            X_d=controller.attractive.X_d, stop=stop, obstacle_names=[o.name for o in scenario.obstacles],
            progress=progress, engine=stepper,
        )  # fmt: skip
        error = None
    except SimulationError as exc:
        result, error = exc.result, exc
    return Run(scenario, robot, controller, result, error, engine)
