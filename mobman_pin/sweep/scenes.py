"""Random scenes, seeded: a start, a reachable goal and an obstacle field between them.

The same ``(seed, SceneSpec)`` gives the same scene on any machine: every draw
comes from ``numpy.random.default_rng(seed)`` (PCG64, which numpy keeps stable
across platforms and versions) in a fixed order.

A scene's layout, in the world frame (z up, the floor at z = -R):

- the base starts at the origin, heading along +x, in the robot's template
  posture (the paper's (0, 60, 120) deg; a named robot's shipped scenario);
- the goal base position lies ``distance`` metres away, within ``spread`` of
  +x, with a heading within 45 deg of the direction of travel; for the paper
  robot the goal joints are drawn from ``GOAL_JOINTS`` (end effector above
  the floor), for a named robot they are its shipped scenario's;
- ``round(density * area)`` obstacles, with ``area`` the corridor of width
  ``corridor`` [m] from start to goal, each a pillar, a box on the floor or a
  ball at arm height (``kinds``), each seen only partly with probability
  ``scanned``: the upper half a sensor at the start has seen (eq. 15);
- an obstacle closer than ``margin`` to the robot at its start or at its
  goal is drawn again (up to 50 times, then left out and counted in
  :attr:`Scene.dropped`), so the start is free and the goal is not buried.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..dynamics.robots import ROBOTS
from ..exceptions import ScenarioError
from ..geometry.obstacles import Box, Cylinder, Obstacle, ScannedObstacle, Sphere
from ..geometry.proximity import RobotProximity
from ..scenario import (
    Scenario,
    build_robot,
    is_description,
    load_scenario,
    paper_scenario,
    scenario_from_dict,
    shipped_scenario,
)

#: obstacle kinds a scene may hold
SCENE_KINDS = ("pillar", "box", "ball")

#: the paper robot's goal joints are drawn from these ranges [deg] (th1, th2, th3)
GOAL_JOINTS = ((-90.0, 90.0), (0.0, 70.0), (-20.0, 60.0))


@dataclass(frozen=True)
class SceneSpec:
    """The distribution of random scenes.

    Attributes:
        robot: a named robot (``mobman_pin.dynamics.robots.ROBOTS``), a scenario file (``.toml``, ``.json``:
            its robot, start and goal joints, gains and tasks are the template; its obstacles are not), or a
            URDF or xacro file (absolute; its home posture 2 m ahead is the template).
        robot_table: a URDF or xacro robot's ``[robot]`` options (``wheel_joints``, ``ee_frame``,
            ``package_dirs``, ``locked_joints``, ``free_joints``, ``wheel_effort``, ``wheel_radius``,
            ``xacro_args``: ``docs/scenario.md``); None for the others.
        density: obstacles per square metre of the corridor, in [0, 2].
        distance: the range of start-to-goal distances of the base [m].
        spread: the largest angle of the goal's direction from +x [deg].
        corridor: the corridor's width [m].
        kinds: the obstacle kinds drawn from, uniformly.
        scanned: the probability that an obstacle is known only from a partial scan.
        margin: the least clearance of an obstacle to the robot at start and goal [m].
        duration, dt: of each run [s].
    """

    robot: str = "paper"
    robot_table: dict[str, Any] | None = None
    density: float = 0.15
    distance: tuple[float, float] = (3.0, 5.0)
    spread: float = 45.0
    corridor: float = 3.0
    kinds: tuple[str, ...] = SCENE_KINDS
    scanned: float = 0.25
    margin: float = 0.3
    duration: float = 20.0
    dt: float = 2e-3

    def __post_init__(self) -> None:

        kind = robot_kind(self.robot)
        if kind is None:
            raise ScenarioError(f"scene robot={self.robot!r}: expected a named robot, one of {sorted(ROBOTS)}, a scenario file "
                                "(.toml, .json) or a URDF or xacro file")  # fmt: skip
        if kind != "named" and not Path(self.robot).is_file():
            raise ScenarioError(f"scene robot={self.robot!r}: no such file")
        if self.robot_table is not None and (kind != "description" or not isinstance(self.robot_table, dict) or "urdf" in self.robot_table
                                             or "name" in self.robot_table):  # fmt: skip
            raise ScenarioError(f"scene robot_table={self.robot_table!r}: expected the options of a URDF or xacro robot (a table "
                                "without urdf or name), and only with robot = such a file")  # fmt: skip
        checks = (
            ("density", self.density, 0.0, 2.0),
            ("spread", self.spread, 0.0, 180.0),
            ("corridor", self.corridor, 0.5, 20.0),
            ("scanned", self.scanned, 0.0, 1.0),
            ("margin", self.margin, 0.0, 5.0),
            ("duration", self.duration, 1e-3, 3600.0),
            ("dt", self.dt, 1e-5, 0.05),
        )
        for name, value, lo, hi in checks:
            if not (isinstance(value, int | float) and lo <= value <= hi):
                raise ScenarioError(f"scene {name}={value!r} is out of range: expected a number in [{lo:g}, {hi:g}]")
        lo_d, hi_d = self.distance
        if not (0.5 <= lo_d <= hi_d <= 50.0):
            raise ScenarioError(f"scene distance={self.distance!r} is out of range: expected 0.5 <= low <= high <= 50 [m]")
        bad = [k for k in self.kinds if k not in SCENE_KINDS]
        if bad or not self.kinds:
            raise ScenarioError(f"scene kinds={list(self.kinds)!r}: expected a non-empty list from {list(SCENE_KINDS)}")


class Scene(NamedTuple):
    """A drawn scene and what it took to draw."""

    seed: int
    spec: SceneSpec
    scenario: Scenario
    dropped: int  #: obstacles left out: no free place within 50 draws


def robot_kind(robot: str) -> str | None:
    """``"named"``, ``"scenario"`` (a .toml or .json file), ``"description"`` (a URDF or xacro file) or None."""
    if robot in ROBOTS:
        return "named"
    if str(robot).lower().endswith((".toml", ".json")):
        return "scenario"
    if is_description(robot):
        return "description"
    return None


def template(robot: str, robot_table: Mapping[str, Any] | None = None) -> Scenario:
    """The scenario whose robot, posture, tasks and gains a random scene starts from (see :class:`SceneSpec`)."""
    kind = robot_kind(robot)
    if robot == "paper":
        return paper_scenario()
    if kind == "named":
        return load_scenario(shipped_scenario(robot))
    if kind == "scenario":
        return load_scenario(robot)
    home = {"x": 0.0, "y": 0.0, "phi_deg": 0.0}
    return scenario_from_dict({"name": Path(robot).name.split(".")[0], "robot": {"urdf": str(robot), **dict(robot_table or {})},
                               "start": home, "goal": {**home, "x": 2.0}}, source=str(robot))  # fmt: skip


def robot_label(robot: str) -> str:
    """A robot's short name in titles: a named robot's name, else the file's name without its suffixes."""
    return robot if robot in ROBOTS else Path(robot).name.split(".")[0]


def _obstacle(rng: np.random.Generator, kind: str, xy: np.ndarray, floor: float, k: int) -> Obstacle:
    if kind == "pillar":
        radius, height = rng.uniform(0.1, 0.3), rng.uniform(0.6, 1.6)
        return Cylinder(center=np.array([xy[0], xy[1], floor + height / 2]), radius=radius, height=height, name=f"pillar {k}")
    if kind == "box":
        size = rng.uniform(0.2, 0.6, 3)
        yaw = rng.uniform(-math.pi, math.pi)
        return Box(center=np.array([xy[0], xy[1], floor + size[2] / 2]), size=tuple(size), yaw=yaw, name=f"box {k}")
    radius, z = rng.uniform(0.1, 0.25), rng.uniform(0.3, 1.1)
    return Sphere(center=np.array([xy[0], xy[1], z]), radius=radius, name=f"ball {k}")


def _scanned(obstacle: Obstacle, sensor: np.ndarray, k: int) -> ScannedObstacle:
    """The part of ``obstacle`` a sensor at ``sensor`` sees above the obstacle's middle (eq. 15)."""
    z_mid = float(obstacle.center[2])  # type: ignore[attr-defined]
    box = ((-1e3, 1e3), (-1e3, 1e3), (z_mid, 1e3))
    return ScannedObstacle(obstacle, sensor=sensor, box=box, resolution=0.08, name=f"{obstacle.name} (scanned)")


def random_scene(seed: int, spec: SceneSpec = SceneSpec(), robot=None) -> Scene:
    """The scene of ``seed`` under ``spec``; ``robot``: the spec's robot, if already built (saves the build).

    Raises:
        ScenarioError: a negative or non-integer seed.
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ScenarioError(f"seed={seed!r}: expected an integer >= 0")
    base = template(spec.robot, spec.robot_table)
    robot = build_robot(base) if robot is None else robot
    rng = np.random.default_rng(int(seed))
    distance = rng.uniform(*spec.distance)
    direction = math.radians(rng.uniform(-spec.spread, spec.spread))
    heading = direction + math.radians(rng.uniform(-45.0, 45.0))
    q_start = np.array(base.q_start, dtype=float)
    q_start[:3] = 0.0
    q_goal = np.array(base.q_goal, dtype=float)
    q_goal[:3] = distance * math.cos(direction), distance * math.sin(direction), heading
    if spec.robot == "paper":
        q_goal[3:6] = np.radians([rng.uniform(lo, hi) for lo, hi in GOAL_JOINTS])
    floor = -robot.drive.R  # the floor is at z = -R (the axle plane is z = 0)
    sensor = np.array([0.2, 0.0, 0.8])  # the paper's sensor above the platform, at the start
    n = int(round(spec.density * distance * spec.corridor))
    along = np.array([math.cos(direction), math.sin(direction)])
    across = np.array([-along[1], along[0]])
    obstacles: list[Obstacle] = []
    dropped = 0
    for k in range(n):
        kind = spec.kinds[int(rng.integers(len(spec.kinds)))]
        scanned = bool(rng.random() < spec.scanned)
        for _ in range(50):
            xy = along * rng.uniform(0.0, distance) + across * rng.uniform(-0.5, 0.5) * spec.corridor
            obstacle = _obstacle(rng, kind, xy, floor, k)
            near = RobotProximity(robot, [obstacle])
            if min(float(near.clearances(near.pairs(q))[0]) for q in (q_start, q_goal)) >= spec.margin:
                break
        else:
            dropped += 1
            continue
        if scanned:
            try:
                scan = _scanned(obstacle, sensor, k)
                near = RobotProximity(robot, [scan])
                # a scan's triangles lie within the obstacle, yet coal's mesh distance to a robot's convex hull can read
                # a penetration where the whole obstacle is 0.3 m clear (TIAGo, Stretch: -0.025 m): known whole then
                if min(float(near.clearances(near.pairs(q))[0]) for q in (q_start, q_goal)) >= spec.margin:
                    obstacle = scan
            except ScenarioError:  # the sensor sees nothing of its upper half: known whole
                pass
        obstacles.append(obstacle)
    scenario = base.replace(
        name=f"random scene {seed} ({robot_label(spec.robot)}, density {spec.density:g}/m^2)",
        q_start=q_start, q_goal=q_goal, X_goal=None, obstacles=tuple(obstacles), duration=spec.duration, dt=spec.dt,
    )  # fmt: skip
    return Scene(int(seed), spec, scenario, dropped)
