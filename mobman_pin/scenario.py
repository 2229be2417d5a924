"""Scenarios: robot, start, goal, tasks, gains, limits, obstacles, duration and step.

:func:`paper_scenario` is the paper's (section 5). :func:`load_scenario`
reads a TOML or JSON file; the format is documented, with tested examples, in
``docs/scenario.md``. A bad file raises :class:`~mobman_pin.ScenarioError`
naming the field, before any simulation.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .control.modes import ESCAPES, REPULSIONS, Escape, Repulsion, resolve
from .control.potentials import DEFAULT_RHO0, GoalScaling
from .control.tasks import PAPER_TASKS, Task, task_kind, task_kinds
from .dynamics import robots
from .dynamics.model import MobileManipulator
from .dynamics.params import PaperParams
from .dynamics.robots import home
from .exceptions import MobmanError, ScenarioError
from .geometry.obstacles import Cylinder, Obstacle, ScannedObstacle, Sphere
from .geometry.proximity import MESH_MODES
from .geometry.shapes import Field, shape_kind, shape_kinds
from .planner import Guide, planner_named, planner_names
from .planner.placement import EEGoal

#: defaults of a scenario (the paper's section 5), defined once
DEFAULTS: dict[str, float] = {"kp": 2.0, "k0": 1.0, "rho0": DEFAULT_RHO0, "duration": 20.0, "dt": 1e-3}



#: the longest name a scenario or an obstacle may have [characters] (it titles plots and legends)
MAX_NAME = 200
#: the largest magnitude of any number in a scenario file (a coordinate [m], a gain, a time [s]): beyond it the
#: run would overflow (a gain of 1e300 makes the torque infinite at the first step)
MAX_MAGNITUDE = 1e6
#: the most obstacles a scenario may list: each is measured at every step, and the route planner's visibility graph
#: grows with their corners (:data:`mobman_pin.planner.route.MAX_CORNERS`)
MAX_OBSTACLES = 10_000


def paper_configuration(x: float, y: float, phi_deg: float, theta_deg: tuple[float, float, float]) -> np.ndarray:
    """q = [x, y, phi, th1, th2, th3] from metres and degrees."""
    return np.array([x, y, *np.radians([phi_deg, *theta_deg])], dtype=float)


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the robot model.

    Attributes:
        q_start, q_goal: configurations (nq,) of the robot [m, rad]; X_s and X_d
            follow from forward kinematics (unless ``X_goal`` is given).
        kp, kv, k0, rho0: gains (eq. 11-14); rho0 [m].
        obstacles: the obstacles.
        duration, dt: [s].
        params: the paper robot's physical parameters.
        robot: a named robot (``mobman_pin.dynamics.robots.ROBOTS``) or a URDF file.
        robot_options: keyword arguments of the robot's constructor (wheel_joints,
            ee_frame, look_ahead, locked_joints, package_dirs) for a URDF file, or overrides
            (a named robot's locked_joints are merged with its own; None frees a joint).
        tasks: the task list (the paper's X by default).
        X_goal: the task outputs' goal, when it is not the goal configuration's.
        limits: obey the URDF's effort and joint limits (False: the paper's unlimited law).
        escape: the local-minimum escape, ``"circulation"`` or ``"none"``.
        repulsion: where and how the obstacles push: ``"whole-body"`` (forces [N] on every
            link), ``"inertial"`` (accelerations of every link's closest point; for real
            robots) or ``"paper"`` (A and the base point only).
        goal_scaling: the repulsion faded near the goal (:class:`~mobman_pin.control.potentials.GoalScaling`;
            a file's ``goal_scaling = true`` or ``{ rho_s = 1.0, n = 2.0 }``); None: plain FIRAS.
        planner: ``"guided"`` (a route for the base, a carrot along it, then parking at the goal pose:
            :mod:`mobman_pin.planner.guide`; the escape is not used) or ``"field"`` (the paper's field
            with ``escape``).
        guide: the guided planner's settings.
        ee_goal: an end-effector target (:class:`~mobman_pin.planner.placement.EEGoal`); with no ``q_goal`` the
            run's placement (:func:`mobman_pin.pipeline.resolve_goal`) chooses the goal configuration.
        meshes: how a mesh link is measured: ``"pieces"`` (its convex hull, or convex pieces where the hull stands
            off the mesh by more than 2 cm), ``"hull"`` (its convex hull) or ``"exact"`` (the mesh itself: the
            Pinocchio engine only).
    """

    name: str
    q_start: np.ndarray
    q_goal: np.ndarray
    kp: float = DEFAULTS["kp"]
    kv: float = DEFAULTS["kp"]  # the paper: kv = kp
    k0: float = DEFAULTS["k0"]
    rho0: float = DEFAULTS["rho0"]
    obstacles: tuple[Obstacle, ...] = ()
    duration: float = DEFAULTS["duration"]
    dt: float = DEFAULTS["dt"]
    params: PaperParams = field(default_factory=PaperParams)
    robot: str = "paper"
    robot_options: Mapping[str, Any] = field(default_factory=dict)
    tasks: tuple[Task, ...] = PAPER_TASKS
    X_goal: np.ndarray | None = None
    limits: bool = True
    escape: str = Escape.DETOUR
    repulsion: str = Repulsion.WHOLE_BODY
    goal_scaling: GoalScaling | None = None
    planner: str = "guided"
    guide: Guide = field(default_factory=Guide)
    meshes: str = "pieces"
    ee_goal: EEGoal | None = None

    def __post_init__(self) -> None:
        if self.ee_goal is not None and not isinstance(self.ee_goal, EEGoal):
            raise ScenarioError(f"scenario: field 'ee_goal': expected an EEGoal, got {type(self.ee_goal).__name__} {self.ee_goal!r}")
        if self.meshes not in MESH_MODES:
            raise ScenarioError(f"scenario: field 'meshes': expected one of {list(MESH_MODES)}, got {self.meshes!r}")
        # the modes, resolved once here (strings in, members kept: a member equals its string)
        object.__setattr__(self, "escape", resolve(Escape, self.escape, "escape", "an escape method"))
        object.__setattr__(self, "repulsion", resolve(Repulsion, self.repulsion, "repulsion", "a repulsion model"))
        object.__setattr__(self, "planner", planner_named(self.planner).name)
        for name in ("kp", "kv", "k0", "rho0", "q_start", "q_goal", "X_goal"):  # gains and places within physical ranges
            value = getattr(self, name)
            if value is None or isinstance(value, str):
                continue
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ScenarioError(f"scenario: field {name!r}: expected numbers, got {value!r}") from None
            flat = arr.ravel()
            wrong = flat[~(np.abs(flat) <= MAX_MAGNITUDE)]  # NaN compares False: wrong too
            if len(wrong):
                bad = wrong[0]
                raise ScenarioError(f"scenario: field {name!r}: expected finite numbers of magnitude at most {MAX_MAGNITUDE:g}, got {bad:g}")
        if len(self.obstacles) > MAX_OBSTACLES:
            raise ScenarioError(f"scenario: field 'obstacles': expected at most {MAX_OBSTACLES} obstacles (merge small ones into fewer "
                                f"shapes), got {len(self.obstacles)}")  # fmt: skip
        first: dict[str, int] = {}
        for i, o in enumerate(self.obstacles):  # the names key the clearances, the summaries and the legends
            if o.name and o.name in first:  # (an unnamed obstacle is reported as obstacles[i])
                raise ScenarioError(f"obstacles[{i}] has the name of obstacles[{first[o.name]}], {o.name!r}: obstacle names must be unique")
            first[o.name] = i

    def replace(self, **changes: Any) -> Scenario:
        """A copy with the given fields changed."""
        return dataclasses.replace(self, **changes)


def paper_scenario(params: PaperParams | None = None) -> Scenario:
    """Section 5: (0, 0, 0 deg; 0, 60, 120 deg) to (5, 4, 30 deg; 60, 10, 20 deg), kp = 2, k0 = 1.

    The paper's obstacles are not given; these are placed so that without
    repulsion the robot collides (tests/test_scenario.py): a pillar on the
    base's straight path and a ball in the arm's path, of which the robot's
    sensor at the start has scanned only the upper, facing part.
    """
    params = PaperParams() if params is None else params
    pillar = Cylinder(center=np.array([2.55, 2.15, 0.4]), radius=0.3, height=1.0, name="pillar")
    ball = Sphere(center=np.array([3.75, 3.65, 0.7]), radius=0.22, name="ball")
    scan = ScannedObstacle(
        ball, sensor=[0.2, 0.0, 0.8], box=((-10.0, 10.0), (-10.0, 10.0), (0.55, 10.0)), resolution=0.08, name="ball (scanned)"
    )
    return Scenario(
        name="Guo & Hu 2005, section 5",
        q_start=paper_configuration(0.0, 0.0, 0.0, (0.0, 60.0, 120.0)),
        q_goal=paper_configuration(5.0, 4.0, 30.0, (60.0, 10.0, 20.0)),
        obstacles=(pillar, scan),
        params=params,
        duration=30.0,  # within its limits the robot is slower than the paper's unlimited law (10.6 s)
    )


# ---------------------------------------------------------------- files
def read_scenario_file(path: str | Path) -> dict[str, Any]:
    """The parsed contents of a TOML (``.toml``) or JSON (``.json``) scenario file."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        if path.suffix == ".toml":
            return tomllib.loads(path.read_text())
        if path.suffix == ".json":
            data = json.loads(path.read_text())
            if not isinstance(data, dict):
                raise ScenarioError(f"scenario file {path}: expected a JSON object at the top level")
            return data
    except RecursionError:
        raise ScenarioError(f"scenario file {path} is malformed: nested too deeply") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, ValueError) as exc:  # ValueError: JSON's, and integers too long to read
        raise ScenarioError(f"scenario file {path} is malformed: {exc}") from None
    raise ScenarioError(f"scenario file {path}: unknown format {path.suffix!r}; expected .toml or .json")


def load_scenario(path: str | Path, robot: MobileManipulator | None = None) -> Scenario:
    """Read a scenario file (``docs/scenario.md``); ``robot``: the file's robot, if already built."""
    return scenario_from_dict(read_scenario_file(path), source=str(path), robot=robot)


def shipped_scenario(name: str) -> Path:
    """The scenario file shipped for a named robot (``mobman_pin/scenarios/NAME.toml``)."""
    path = Path(__file__).resolve().parent / "scenarios" / f"{name}.toml"
    if not path.is_file():
        shipped = sorted(p.stem for p in path.parent.glob("*.toml"))
        raise ScenarioError(f"no scenario is shipped for robot {name!r}; the shipped ones are {shipped}")
    return path


def build_robot(scenario: Scenario) -> MobileManipulator:
    """The scenario's robot: the paper robot with ``params``, a named robot, or a URDF file."""
    return _build_robot(scenario.robot, scenario.robot_options, scenario.params)


def is_description(path: str | Path) -> bool:
    """Whether ``path`` names a robot description file: a URDF (``.urdf``) or a xacro (``.xacro``, ``.urdf.xacro``)."""
    return str(path).lower().endswith((".urdf", ".xacro"))


def _build_robot(name: str, options: Mapping[str, Any], params: PaperParams) -> MobileManipulator:

    if name == "paper":
        return robots.load("paper", params=params, **dict(options))
    if name in robots.ROBOTS:
        return robots.load(name, **dict(options))
    path = Path(name)
    if not is_description(path) or not path.is_file():
        raise ScenarioError(f"robot {name!r} is neither a named robot {list(robots.ROBOTS)} nor a URDF or xacro file that exists")
    return MobileManipulator.from_urdf(path, **dict(options))


TOP_LEVEL = ("name", "robot", "duration", "dt", "start", "goal", "gains", "params", "obstacles", "tasks", "limits", "escape", "repulsion",
             "goal_scaling", "planner", "meshes")  # fmt: skip
ROBOT_FIELDS = ("name", "urdf", "wheel_joints", "ee_frame", "look_ahead", "locked_joints", "free_joints", "package_dirs", "wheel_effort",
                "wheel_radius", "xacro_args")


def scenario_from_dict(data: Mapping[str, Any], source: str = "scenario", robot: MobileManipulator | None = None) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML/JSON data (``docs/scenario.md``); errors name the field.

    ``robot``: the robot already built from the file's ``robot`` table (else it is built here,
    to resolve joint names and check them against the joint ranges).
    """
    r = _Reader(source)
    r.mapping("", data)
    r.only("", data, TOP_LEVEL)
    base = DEFAULTS
    params_data = data.get("params", {})
    r.mapping("params", params_data)
    try:
        params = PaperParams.from_dict(params_data)
    except MobmanError as exc:
        raise ScenarioError(f"{source}: field 'params': {exc}") from exc
    robot_name, options = r.robot_table(data.get("robot", {"name": "paper"}))
    if params_data and robot_name != "paper":
        r.fail("params", "only the paper robot takes params", params_data)
    if robot is None:
        try:
            robot = _build_robot(robot_name, options, params)
        except ScenarioError:
            raise
        except MobmanError as exc:
            if str(exc).startswith(f"{source}: "):  # --robot FILE.urdf: the file is the source, named once
                raise ScenarioError(str(exc)) from exc
            raise ScenarioError(f"{source}: field 'robot': {exc}") from exc
    gains = data.get("gains", {})
    r.mapping("gains", gains)
    r.only("gains", gains, ("kp", "kv", "k0", "rho0"))
    kp = r.number("gains.kp", gains.get("kp", base["kp"]), positive=True)
    obstacles_data = data.get("obstacles", [])
    if not isinstance(obstacles_data, list):
        r.fail("obstacles", "expected a list of tables", obstacles_data)
    if len(obstacles_data) > MAX_OBSTACLES:
        r.fail("obstacles", f"expected at most {MAX_OBSTACLES} obstacles (merge small ones into fewer shapes)", f"{len(obstacles_data)} obstacles")
    tasks = r.tasks("tasks", data.get("tasks")) if "tasks" in data else PAPER_TASKS
    goal = data.get("goal")
    X_goal = None
    ee_goal = None
    if isinstance(goal, Mapping) and "ee" in goal:
        ee_goal = r.ee_goal("goal", goal, robot)
        goal = None
    elif isinstance(goal, Mapping) and "task" in goal:
        X_goal = r.vector("goal.task", goal["task"], sum(t.dim for t in tasks))
        goal = {k: v for k, v in goal.items() if k != "task"}
        if not goal:
            goal = None
    elif goal is None:
        r.fail("goal", "missing; expected a table with x, y, phi_deg and the joints, or task", None)
    limits = data.get("limits", True)
    if not isinstance(limits, bool):
        r.fail("limits", "expected true or false", limits)
    escape = data.get("escape", "detour")
    if escape not in ESCAPES:
        r.fail("escape", f"expected one of {list(ESCAPES)}", escape)
    repulsion = data.get("repulsion", "whole-body")
    if repulsion not in REPULSIONS:
        r.fail("repulsion", f"expected one of {list(REPULSIONS)}", repulsion)
    scaling = data.get("goal_scaling", False)
    if scaling is True:
        goal_scaling: GoalScaling | None = GoalScaling()
    elif scaling is False:
        goal_scaling = None
    else:
        r.mapping("goal_scaling", scaling)
        r.only("goal_scaling", scaling, ("rho_s", "n"))
        default = GoalScaling()
        goal_scaling = GoalScaling(
            r.number("goal_scaling.rho_s", scaling.get("rho_s", default.rho_s), positive=True),
            r.number("goal_scaling.n", scaling.get("n", default.n), positive=True),
        )
    planner = data.get("planner", "guided")
    if planner not in planner_names():
        r.fail("planner", f"expected one of {planner_names()}", planner)
    meshes = data.get("meshes", "pieces")
    if meshes not in MESH_MODES:
        r.fail("meshes", f"expected one of {list(MESH_MODES)}", meshes)
    q_start = r.configuration("start", data.get("start"), robot)
    q_goal = r.configuration("goal", goal, robot) if goal is not None else None
    return Scenario(
        name=r.name("name", data.get("name", Path(source).stem)),
        q_start=q_start,
        q_goal=q_goal,  # type: ignore[arg-type]
        kp=kp,
        kv=r.number("gains.kv", gains.get("kv", kp), nonnegative=True),
        k0=r.number("gains.k0", gains.get("k0", base["k0"]), nonnegative=True),
        rho0=r.number("gains.rho0", gains.get("rho0", base["rho0"]), positive=True),
        obstacles=r.obstacles(obstacles_data),
        duration=r.number("duration", data.get("duration", base["duration"]), positive=True),
        dt=r.number("dt", data.get("dt", base["dt"]), positive=True),
        params=params,
        robot=robot_name,
        robot_options=options,
        tasks=tasks,
        X_goal=X_goal,
        limits=limits,
        escape=escape,
        repulsion=repulsion,
        goal_scaling=goal_scaling,
        planner=planner,
        meshes=meshes,
        ee_goal=ee_goal,
    )


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, name: str, expected: str, got: Any) -> None:
        raise ScenarioError(f"{self.source}: field {name!r}: {expected}, got {got!r}")

    def mapping(self, name: str, value: Any) -> None:
        if not isinstance(value, Mapping):
            self.fail(name or "<top level>", "expected a table", value)

    def only(self, name: str, value: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            where = f"{name}." if name else ""
            self.fail(f"{where}{unknown[0]}", f"unknown field; valid fields are {list(allowed)}", value[unknown[0]])

    def number(self, name: str, value: Any, positive: bool = False, nonnegative: bool = False) -> float:
        too_big = isinstance(value, int) and abs(value) > 1e308  # an integer beyond a float's range: math.isfinite overflows
        if isinstance(value, bool) or not isinstance(value, (int, float)) or too_big or not math.isfinite(value):
            self.fail(name, "expected a finite number", value)
        if abs(value) > MAX_MAGNITUDE:
            self.fail(name, f"expected a number of magnitude at most {MAX_MAGNITUDE:g} (no robot, room or gain is larger)", value)
        if positive and value <= 0:
            self.fail(name, "expected a number > 0", value)
        if nonnegative and value < 0:
            self.fail(name, "expected a number >= 0", value)
        return float(value)

    def vector(self, name: str, value: Any, n: int) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            self.fail(name, f"expected a list of {n} numbers", value)
        return np.array([self.number(f"{name}[{i}]", x) for i, x in enumerate(value)])

    def name(self, name: str, value: Any) -> str:
        """A name: a string of at most :data:`MAX_NAME` characters (a title, a legend's entry)."""
        if not isinstance(value, str):
            self.fail(name, "expected a string", value)
        if len(value) > MAX_NAME:
            self.fail(name, f"expected at most {MAX_NAME} characters", f"{len(value)} characters")
        return value

    def shape_field(self, name: str, value: Any, field: Field) -> Any:
        """A shape's field by its schema's type (:data:`mobman_pin.geometry.shapes.FIELD_TYPES`)."""
        if value is None and not field.required:
            return field.default
        if field.type == "vector3":
            return self.vector(name, value, 3)
        if field.type == "sizes3":
            size = self.vector(name, value, 3)
            if np.any(size <= 0):
                self.fail(name, "expected positive sizes", value)
            return tuple(size)
        if field.type == "integer":
            if isinstance(value, bool) or not isinstance(value, int) or not 3 <= value <= 1024:
                self.fail(name, "expected an integer from 3 to 1024", value)
            return int(value)
        x = self.number(name, value, positive=field.type == "positive")
        return math.radians(x) if field.type == "degrees" else x

    def ee_goal(self, name: str, goal: Mapping[str, Any], robot: MobileManipulator) -> EEGoal:
        """``[goal.ee]`` (the target) and what else ``[goal]`` gives: the coordinates the placement holds."""
        self.only(name, goal, ("ee", "x", "y", "phi_deg", "joints", "joints_deg"))
        where, ee = f"{name}.ee", goal["ee"]
        self.mapping(where, ee)
        self.only(where, ee, ("position", "rpy_deg", "quat_wxyz", "frame", "tolerance"))
        if "position" not in ee:
            self.fail(f"{where}.position", "missing; expected [x, y, z] [m] in the world frame", None)
        position = self.vector(f"{where}.position", ee["position"], 3)
        if "rpy_deg" in ee and "quat_wxyz" in ee:
            self.fail(where, "expected one of rpy_deg or quat_wxyz, not both", dict(ee))
        rotation = None
        if "rpy_deg" in ee:
            rotation = pin.rpy.rpyToMatrix(*np.radians(self.vector(f"{where}.rpy_deg", ee["rpy_deg"], 3)))
        elif "quat_wxyz" in ee:
            wxyz = self.vector(f"{where}.quat_wxyz", ee["quat_wxyz"], 4)
            norm = float(np.linalg.norm(wxyz))
            if not 0.99 < norm < 1.01:
                self.fail(f"{where}.quat_wxyz", f"expected a unit quaternion [w, x, y, z] (its norm is {norm:.4g})", ee["quat_wxyz"])
            rotation = pin.Quaternion(*(wxyz / norm)).toRotationMatrix()
        frame = ee.get("frame")
        if frame is not None and not isinstance(frame, str):
            self.fail(f"{where}.frame", "expected a frame name", frame)
        tolerance = ee.get("tolerance", {})
        self.mapping(f"{where}.tolerance", tolerance)
        self.only(f"{where}.tolerance", tolerance, ("position", "angle_deg"))
        pos_tol = self.number(f"{where}.tolerance.position", tolerance.get("position", 0.01), positive=True)
        ang_tol = math.radians(self.number(f"{where}.tolerance.angle_deg", tolerance.get("angle_deg", 3.0), positive=True))
        held: dict[str, float] = {}
        for key, coordinate, scale in (("x", "x", 1.0), ("y", "y", 1.0), ("phi_deg", "phi", math.pi / 180.0)):
            if key in goal:
                held[coordinate] = self.number(f"{name}.{key}", goal[key]) * scale
        names = list(robot.joint_names)
        for joint, value in self.joints(name, goal, names).items():
            i = names.index(joint)
            held[joint] = value
            lo, hi = robot.joint_lower[i], robot.joint_upper[i]
            if not (lo - 1e-9 <= value <= hi + 1e-9):
                self.fail(f"{name}.{joint}", f"outside the joint's range [{lo:.6g}, {hi:.6g}]", value)
        if frame is not None and not robot.model.existFrame(frame):
            self.fail(f"{where}.frame", "the robot has no such frame", frame)
        return EEGoal(position, rotation, frame, pos_tol, ang_tol, held)

    def joints(self, name: str, value: Mapping[str, Any], names: Sequence[str]) -> dict[str, float]:
        """The joints table ``name``'s ``joints`` (SI: rad or m) and ``joints_deg`` by name: {joint: value} in SI."""
        out: dict[str, float] = {}
        for key, scale in (("joints", 1.0), ("joints_deg", math.pi / 180.0)):
            table = value.get(key, {})
            self.mapping(f"{name}.{key}", table)
            for joint, x in table.items():
                if joint not in names:
                    self.fail(f"{name}.{key}.{joint}", f"the robot has no such joint; its joints are {list(names)}", x)
                if joint in out:
                    self.fail(f"{name}.{key}.{joint}", "given in both joints and joints_deg; give it once", x)
                out[joint] = self.number(f"{name}.{key}.{joint}", x) * scale
        return out

    def configuration(self, name: str, value: Any, robot: MobileManipulator) -> np.ndarray:
        """The configuration table ``name``: q (nq,).

        x, y, phi_deg and the joints: ``joints`` (SI: rad or m) and/or ``joints_deg`` by name, or
        the paper's ``theta_deg``; joints not given take the robot's home posture.
        """
        if value is None:
            self.fail(name, "missing; expected a table with x, y, phi_deg and the joints", value)
        self.mapping(name, value)
        self.only(name, value, ("x", "y", "phi_deg", "theta_deg", "joints", "joints_deg"))
        for key in ("x", "y", "phi_deg"):
            if key not in value:
                self.fail(f"{name}.{key}", "missing", None)
        q = home(robot)
        q[0], q[1] = self.number(f"{name}.x", value["x"]), self.number(f"{name}.y", value["y"])
        q[2] = math.radians(self.number(f"{name}.phi_deg", value["phi_deg"]))
        names = list(robot.joint_names)
        if "theta_deg" in value:
            theta = self.vector(f"{name}.theta_deg", value["theta_deg"], len(names))
            q[3:] = np.radians(theta)
        for joint, x in self.joints(name, value, names).items():
            q[3 + names.index(joint)] = x
        for i, joint in enumerate(names):
            lo, hi = robot.joint_lower[i], robot.joint_upper[i]
            if not (lo - 1e-9 <= q[3 + i] <= hi + 1e-9):
                self.fail(f"{name}.{joint}", f"outside the joint's range [{lo:.6g}, {hi:.6g}]", float(q[3 + i]))
        return q

    def robot_table(self, value: Any) -> tuple[str, dict[str, Any]]:
        """The ``robot`` table: ``name`` (a named robot) or ``urdf`` (a file) with its options."""
        self.mapping("robot", value)
        self.only("robot", value, ROBOT_FIELDS)
        if ("name" in value) == ("urdf" in value):
            self.fail("robot", "expected exactly one of name (a named robot) or urdf (a file)", dict(value))
        options: dict[str, Any] = {}
        if "wheel_joints" in value:
            w = value["wheel_joints"]
            if not (isinstance(w, list) and len(w) == 2 and all(isinstance(x, str) for x in w)):
                self.fail("robot.wheel_joints", "expected [right, left] joint names", w)
            options["wheel_joints"] = tuple(w)
        if "ee_frame" in value:
            if not isinstance(value["ee_frame"], str):
                self.fail("robot.ee_frame", "expected a frame name", value["ee_frame"])
            options["ee_frame"] = value["ee_frame"]
        if "look_ahead" in value:
            options["look_ahead"] = self.number("robot.look_ahead", value["look_ahead"], positive=True)
        if "locked_joints" in value:
            self.mapping("robot.locked_joints", value["locked_joints"])
            options["locked_joints"] = {k: self.number(f"robot.locked_joints.{k}", x) for k, x in value["locked_joints"].items()}
        if "free_joints" in value:  # TOML has no null: the joints a default lock (caster, hand...) would hold
            free = value["free_joints"]
            if not (isinstance(free, list) and all(isinstance(x, str) for x in free)):
                self.fail("robot.free_joints", "expected a list of joint names", free)
            both = sorted(set(free) & set(options.get("locked_joints", {})))
            if both:
                self.fail("robot.free_joints", f"{both} are in locked_joints too", free)
            options["locked_joints"] = {**options.get("locked_joints", {}), **dict.fromkeys(free)}
        if "wheel_effort" in value:
            options["wheel_effort"] = self.number("robot.wheel_effort", value["wheel_effort"], positive=True)
        if "wheel_radius" in value:  # both wheels' (default: each wheel's own, from its geometry)
            options["wheel_radius"] = self.number("robot.wheel_radius", value["wheel_radius"], positive=True)
        if "package_dirs" in value:
            dirs = value["package_dirs"]
            if not (isinstance(dirs, list) and all(isinstance(x, str) for x in dirs)):
                self.fail("robot.package_dirs", "expected a list of folders", dirs)
            here = Path(self.source).parent if Path(self.source).is_file() else Path()
            options["package_dirs"] = [str(here / d) if not Path(d).is_absolute() else d for d in dirs]
        if "xacro_args" in value:  # a xacro's <xacro:arg> values, as strings
            xargs = value["xacro_args"]
            self.mapping("robot.xacro_args", xargs)
            bad = [k for k, x in xargs.items() if isinstance(x, bool) or not isinstance(x, (str, int, float))]
            if bad:
                self.fail(f"robot.xacro_args.{bad[0]}", "expected a string or a number", xargs[bad[0]])
            if not str(value.get("urdf", "")).lower().endswith(".xacro"):
                self.fail("robot.xacro_args", "expected only with urdf = a .xacro file", dict(xargs))
            options["xacro_args"] = {k: str(x) for k, x in xargs.items()}
        if "name" in value:
            if value["name"] not in robots.ROBOTS:
                self.fail("robot.name", f"expected one of {list(robots.ROBOTS)}", value["name"])
            return str(value["name"]), options
        path = Path(str(value["urdf"]))
        if not path.is_absolute():
            path = (Path(self.source).parent / path) if Path(self.source).exists() else path
        if not path.is_file():
            self.fail("robot.urdf", "no such file", str(path))
        return str(path), options

    def tasks(self, name: str, value: Any) -> tuple[Task, ...]:
        """The ``tasks`` list: tables with kind (position, orientation, base, or a registered kind), frame, kp, kv."""
        if not isinstance(value, list) or not value:
            self.fail(name, "expected a non-empty list of tables", value)
        out = []
        for i, t in enumerate(value):
            where = f"{name}[{i}]"
            self.mapping(where, t)
            kind = t.get("kind")
            kinds = [k.kind for k in task_kinds()]
            if kind not in kinds:
                self.fail(f"{where}.kind", f"expected one of {kinds}", kind)
            allowed = ("kind", "kp", "kv") if kind == "base" else ("kind", "frame", "kp", "kv")
            self.only(where, t, allowed)
            kw: dict[str, Any] = {}
            for g in ("kp", "kv"):
                if g in t:
                    kw[g] = self.number(f"{where}.{g}", t[g], positive=(g == "kp"), nonnegative=True)
            if "frame" in t:
                if not isinstance(t["frame"], str):
                    self.fail(f"{where}.frame", "expected a frame name", t["frame"])
                kw["frame"] = t["frame"]
            out.append(task_kind(kind).cls(**kw))
        return tuple(out)

    def obstacles(self, data: Sequence[Any]) -> tuple[Obstacle, ...]:
        out: list[Obstacle] = []
        first: dict[str, int] = {}  # each name's first index: one lookup an obstacle (10^4 obstacles took 6.7 s pairwise)
        for i, value in enumerate(data):
            o = self.obstacle(f"obstacles[{i}]", value)
            if o.name in first:
                self.fail(f"obstacles[{i}].name", f"the name of obstacles[{first[o.name]}] too; obstacle names must be unique", o.name)
            first[o.name] = i
            out.append(o)
        return tuple(out)

    def obstacle(self, name: str, value: Any) -> Obstacle:
        self.mapping(name, value)
        kind = value.get("kind")
        kinds = [k.kind for k in shape_kinds()] + ["scan"]
        if kind not in kinds:
            self.fail(f"{name}.kind", f"expected one of {kinds}", kind)
        label = value.get("name", f"{kind} {name}")
        if not isinstance(label, str) or len(label) > MAX_NAME:
            self.fail(f"{name}.name", f"expected a name of at most {MAX_NAME} characters", label if isinstance(label, str) and len(label) < 80
                      else f"{type(label).__name__} of {len(label) if hasattr(label, '__len__') else '?'}")  # fmt: skip
        try:
            if kind == "scan":
                self.only(name, value, ("kind", "name", "source", "sensor", "box", "resolution"))
                if not isinstance(value.get("source"), Mapping):
                    self.fail(f"{name}.source", "expected a table: the shape that was scanned", value.get("source"))
                if value["source"].get("kind") == "scan":
                    self.fail(f"{name}.source.kind", f"expected a shape ({', '.join(kinds[:-1])})", "scan")
                source = self.obstacle(f"{name}.source", value.get("source"))
                box = value.get("box")
                if box is not None:
                    if not isinstance(box, list) or len(box) != 3:
                        self.fail(f"{name}.box", "expected [[a1, b1], [a2, b2], [a3, b3]]", box)
                    box = tuple(tuple(self.vector(f"{name}.box[{i}]", b, 2)) for i, b in enumerate(box))
                return ScannedObstacle(
                    source, self.vector(f"{name}.sensor", value.get("sensor"), 3), box,
                    self.number(f"{name}.resolution", value.get("resolution", 0.05), positive=True), name=label,
                )  # fmt: skip
            spec = shape_kind(kind)
            self.only(name, value, ("kind", "name", *spec.schema))
            kw = {f.argument or field: self.shape_field(f"{name}.{field}", value.get(field), f) for field, f in spec.schema.items()
                  if field in value or f.required}  # fmt: skip
            return spec.cls(**kw, name=label)
        except ScenarioError as exc:
            if str(exc).startswith(self.source):
                raise
            raise ScenarioError(f"{self.source}: field {name!r}: {exc}") from exc
