"""Scenario to result: build the model and the controller, simulate, keep partial results."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .control.controller import ControllerSettings, DampedInverse, PotentialFieldController
from .control.limits import Limits
from .control.modes import Escape, Repulsion, TorqueLaw, resolve
from .control.potentials import Attractive, Firas
from .control.tasks import ResolvedTasks
from .dynamics.model import MobileManipulator
from .dynamics.robots import home
from .engine import capability
from .exceptions import (
    DependencyError,
    InputError,
    ScenarioError,
    SimulationError,
)
from .planner import Plan, PlanRequest, planner_named
from .planner.placement import Placement, ee_error, place
from .scenario import Scenario, build_robot
from .sim.reference import PinocchioEngine, simulate
from .sim.result import record_steps, row_floats

if TYPE_CHECKING:  # pragma: no cover
    from .engine.loop import Packed
from .sim.result import SimulationResult
from .sim.stop import StopCriteria


@dataclass(frozen=True)
class Run:
    """A finished (or failed) run of a scenario."""

    scenario: Scenario
    robot: MobileManipulator
    controller: PotentialFieldController
    result: SimulationResult
    error: SimulationError | None  #: why it ended early, if it did
    engine_name: str = "pinocchio"  #: the engine that stepped it: "pinocchio" or "compiled"
    plan: Plan | None = None  #: what the planner handed the run (its route, its guide)
    placement: Placement | None = None  #: the goal configuration chosen for an end-effector target, if one was

    @property
    def final_ee_error(self) -> tuple[float, float] | None:
        """The end-effector target's error at the run's last state: (position [m], angle [rad]); None: no target."""
        goal = self.scenario.ee_goal
        return None if goal is None else ee_error(self.robot, goal, self.result.q[-1])

    @property
    def X_s(self) -> np.ndarray:
        """The start output, from forward kinematics (the printed X_s is unreachable, errata E14)."""
        return self.controller.tasks.targets(self.scenario.q_start)

    @property
    def X_d(self) -> np.ndarray:
        """The goal output: ``scenario.X_goal``, or forward kinematics of the goal configuration."""
        return self.controller.attractive.X_d

    @property
    def path_rows(self) -> tuple[int | None, int | None]:
        """The first rows of X holding the end effector's position and the base point (None if no such task)."""
        ee = base = None
        for t, sl in zip(self.controller.tasks.tasks, self.controller.tasks.slices, strict=True):
            if t.kind == "position" and ee is None:
                ee = sl.start
            if t.kind == "base" and base is None:
                base = sl.start
        return ee, base


def goal_output(robot: MobileManipulator, scenario: Scenario, tasks: ResolvedTasks) -> np.ndarray:
    """X_d: the scenario's ``X_goal``, else the task outputs at ``q_goal``."""
    if scenario.X_goal is not None:
        X_d = np.asarray(scenario.X_goal, dtype=float)
        if X_d.shape != (tasks.dim,):
            raise ScenarioError(f"X_goal must have {tasks.dim} entries (the task rows {tasks.names()}), got {X_d.shape}")
        return X_d
    if scenario.q_goal is None:
        raise ScenarioError("the scenario has neither a goal configuration (q_goal) nor a task goal (X_goal)")
    return tasks.targets(scenario.q_goal)


def resolve_goal(robot: MobileManipulator, scenario: Scenario) -> tuple[Scenario, Placement | None]:
    """The scenario with its goal configuration: an end-effector target without one is placed (:func:`place`).

    Raises:
        UnreachableError: the target has no placement; the message says why in numbers.
    """
    goal = scenario.ee_goal
    if goal is None or scenario.q_goal is not None:
        return scenario, None
    placement = place(robot, goal, scenario.q_start, scenario.obstacles, meshes=scenario.meshes, margin=scenario.guide.margin)
    return scenario.replace(q_goal=placement.q), placement


def build_plan(robot: MobileManipulator, scenario: Scenario) -> Plan:
    """The plan of the scenario's planner (:func:`mobman_pin.planner.planner_named`) for ``scenario`` on ``robot``.

    Raises:
        ScenarioError: a scenario the planner cannot take.
        UnreachableError: no way to the goal exists; ``evidence`` holds the proof.
    """
    request = PlanRequest(robot, scenario.q_start, scenario.q_goal, scenario.X_goal, scenario.obstacles, scenario.tasks, scenario.guide,
                          scenario.rho0, scenario.goal_scaling, resolve(Escape, scenario.escape, "escape", "an escape method"))  # fmt: skip
    return planner_named(scenario.planner).plan(request)


def build_controller(
    robot: MobileManipulator,
    scenario: Scenario,
    law: str = "corrected",
    repulsion: str | None = None,
    inverse: DampedInverse = DampedInverse(),
    plan: Plan | None = None,
) -> PotentialFieldController:
    """The torque law for ``scenario`` on ``robot``: its tasks, limits and the plan's field and guide.

    ``repulsion``: None takes the scenario's; ``plan``: None plans now (:func:`build_plan`).
    """
    repulsion = scenario.repulsion if repulsion is None else repulsion
    tasks = ResolvedTasks(robot, scenario.tasks, scenario.kp, scenario.kv)
    X_d = goal_output(robot, scenario, tasks)
    plan = build_plan(robot, scenario) if plan is None else plan
    settings = ControllerSettings(
        firas=Firas(scenario.k0, plan.rho0), repulsion=resolve(Repulsion, repulsion, "repulsion", "a repulsion model"),
        law=resolve(TorqueLaw, law, "law", "a torque law"), inverse=inverse, tasks=scenario.tasks,
        limits=Limits() if scenario.limits else None, escape=plan.escape, dt=scenario.dt, goal_scaling=plan.goal_scaling,
        meshes=scenario.meshes, goal_influence=plan.goal_influence,
    )  # fmt: skip
    return PotentialFieldController(robot, Attractive(X_d, scenario.kp, scenario.kv), scenario.obstacles, settings,
                                    q_goal=scenario.q_goal if scenario.q_goal is not None else home(robot), guide=plan.guide)  # fmt: skip


ENGINES = ("auto", "pinocchio", "compiled")


def compiled_unsupported(robot: MobileManipulator, scenario: Scenario) -> str | None:
    """Why the compiled engine cannot run ``scenario`` on ``robot`` (None: it can)."""
    return capability.law_unsupported(robot, scenario.repulsion, scenario.escape)


def _refused(why: str) -> ScenarioError:
    """The error of ``engine="compiled"`` where it cannot run: why, and what to use."""
    return ScenarioError(f"engine 'compiled': {why}; use engine 'pinocchio' (any robot, any law)")


def choose_engine(engine: str, robot: MobileManipulator, scenario: Scenario | None = None) -> str:
    """``auto`` is ``compiled`` where it can run the scenario and numba is installed, else ``pinocchio``.

    Raises:
        ScenarioError: ``engine="compiled"`` where it cannot run; the message says why and what to use.
    """
    if engine not in ENGINES:
        raise ScenarioError(f"engine={engine!r} is not an engine; choose one of {list(ENGINES)}")
    why = compiled_unsupported(robot, scenario) if scenario is not None else (
        None if robot.params is not None else f"the compiled engine has the paper robot's closed forms only (this robot is {robot.name!r})"
    )  # fmt: skip
    if engine == "compiled":
        if why is not None:
            raise _refused(why)
        return engine
    if engine == "pinocchio" or why is not None:
        return "pinocchio"
    try:
        import numba  # noqa: F401
    except ImportError:
        return "pinocchio"
    return "compiled"


def check_start(robot: MobileManipulator, scenario: Scenario, controller: PotentialFieldController) -> None:
    """Refuse a start outside the joint ranges or in collision, before any simulation.

    Raises:
        ScenarioError: naming the joint or the obstacle and by how much.
    """
    q = np.asarray(scenario.q_start, dtype=float)
    if q.shape != (robot.nq,):
        raise ScenarioError(f"q_start must have {robot.nq} entries for robot {robot.name!r}, got {q.shape}")
    for which, qq in (("start", q), ("goal", scenario.q_goal)):
        if qq is None:
            continue
        qq = np.asarray(qq, dtype=float)
        if qq.shape != (robot.nq,):
            raise ScenarioError(f"q_{which} must have {robot.nq} entries for robot {robot.name!r}, got {qq.shape}")
        for i, name in enumerate(robot.joint_names):
            lo, hi = robot.joint_lower[i], robot.joint_upper[i]
            if not (lo - 1e-9 <= qq[3 + i] <= hi + 1e-9):
                raise ScenarioError(f"the {which} puts joint {name!r} at {qq[3 + i]:.6g}, outside its range [{lo:.6g}, {hi:.6g}]")
    if controller.obstacles:
        for which, qq in (("start", q), ("goal", scenario.q_goal)):
            if qq is None:
                continue
            clear = controller.proximity.clearances(controller.proximity.pairs(np.asarray(qq, dtype=float)))
            i = int(np.argmin(clear))
            if clear[i] <= 0.0:
                raise ScenarioError(
                    f"the {which} is in collision with obstacle {controller.obstacles[i].name!r} "
                    f"(clearance {clear[i]:.3g} m); move the {which} or the obstacle"
                )


def _pack_compiled(controller: PotentialFieldController, dt: float, *, required: bool) -> Packed | None:
    """The compiled engine's arrays for ``controller`` (None: it cannot run it): the run's one capability check and pack.

    Raises:
        ScenarioError: ``required`` and the compiled engine cannot run it; the message says why and what to use.
    """
    try:
        from .engine import (
            loop,  # numba: an optional dependency, loaded only for the compiled engine
        )

        return loop.pack(controller, dt)
    except (InputError, DependencyError) as exc:
        if required:
            raise _refused(str(exc)) from None
        return None


def run_scenario(
    scenario: Scenario,
    law: str = "corrected",
    repulsion: str | None = None,
    stop: StopCriteria = StopCriteria(),
    progress: Callable[[int], None] | None = None,
    robot: MobileManipulator | None = None,
    engine: str = "auto",
    should_stop: Callable[[], bool] | None = None,
) -> Run:
    """Simulate ``scenario``; a run that diverges, collides or stalls keeps its partial result.

    ``engine``: ``"pinocchio"`` (the reference: Pinocchio calls from Python; any robot and law),
    ``"compiled"`` (the whole run in one numba loop, :mod:`mobman_pin.engine.loop`: any robot, any task
    list, limits on or off, the detour or no escape; :mod:`mobman_pin.engine.capability` lists what it
    refuses) or ``"auto"`` (compiled where it can be). ``progress(0)`` comes once the simulation starts
    (after placement, routing and compiling), then ``progress(k)`` as it goes. ``should_stop()`` is asked at step boundaries
    (every 100 steps, or every simulated second compiled); true ends the run there as ``interrupted``.

    Raises:
        ScenarioError: bad input (a start in collision or outside the joint ranges, an engine that
            cannot run the scenario), before any simulation.
    """
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario must be a Scenario (paper_scenario(), load_scenario(path)), got {type(scenario).__name__} {scenario!r}")
    if repulsion is not None:
        scenario = scenario.replace(repulsion=repulsion)
    if engine not in ENGINES:
        raise ScenarioError(f"engine={engine!r} is not an engine; choose one of {list(ENGINES)}")
    robot = build_robot(scenario) if robot is None else robot
    # the run's length against its records' memory, before any compiling or stepping
    record_steps(scenario.duration, scenario.dt, row_floats(robot.nq, robot.nv, sum(t.dim for t in scenario.tasks), len(scenario.obstacles)))
    scenario, placement = resolve_goal(robot, scenario)
    plan = build_plan(robot, scenario)
    controller = build_controller(robot, scenario, law, plan=plan)  # the scenario holds the repulsion now
    check_start(robot, scenario, controller)
    names = [o.name or f"obstacles[{i}]" for i, o in enumerate(scenario.obstacles)]  # unique: the scenario checks
    packed = None if engine == "pinocchio" else _pack_compiled(controller, scenario.dt, required=engine == "compiled")
    engine = "pinocchio" if packed is None else "compiled"
    try:
        if packed is not None:
            from .engine import (
                loop,  # numba: an optional dependency, loaded only for the compiled engine
            )

            loop.warm_up(packed, scenario.q_start, scenario.dt)  # compile (or load numba's cache) before the run's clock starts
            if progress is not None:
                progress(0)  # the simulation starts (the reference engine says so at its step 0)
            result = loop.simulate_compiled(
                controller, scenario.q_start, duration=scenario.duration, dt=scenario.dt, stop=stop, obstacle_names=names,
                progress=progress, q_goal=scenario.q_goal, packed=packed, should_stop=should_stop,
            )  # fmt: skip
        else:
            result = simulate(
                robot, controller, scenario.q_start, None, scenario.duration, scenario.dt,
                X_d=controller.attractive.X_d, stop=stop, obstacle_names=names,
                progress=progress, engine=PinocchioEngine(robot), q_goal=scenario.q_goal, should_stop=should_stop,
            )  # fmt: skip
        error = None
    except SimulationError as exc:
        result, error = exc.result, exc
    return Run(scenario, robot, controller, result, error, engine, plan, placement)
