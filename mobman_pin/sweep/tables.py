"""Manipulation scenes, seeded: a target above a table, pillars on the way, the base placed by the planner.

The same ``(seed, TableSpec)`` gives the same scene on any machine (``numpy.random.default_rng(seed)``, in a
fixed order). A scene, in the world frame (z up, the floor at z = -R):

- the robot starts at the origin heading along +x, in its template posture (:func:`.scenes.template`);
- a table (a box standing on the floor) whose centre lies ``distance`` metres away within ``spread`` of +x, its
  sides ``size`` [m], its top ``height`` above the floor, turned by any yaw;
- the target: a point ``above`` [m] over the table's top, ``inset`` [m] inside the table's edge nearest the
  start (a cup on the near side of the table), as an end-effector position goal (:class:`EEGoal`): the planner
  chooses where the base stands and the arm's posture;
- ``pillars`` upright cylinders drawn in the corridor between the start and the table, each kept ``margin``
  [m] from the robot at its start and from the table (drawn again up to 50 times, then left out).

The scene's goal is the user's: reaching it means the frame within the goal's tolerance at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..exceptions import ScenarioError
from ..geometry.obstacles import Box, Cylinder, Obstacle
from ..planner.placement import EEGoal
from ..scenario import Scenario, build_robot
from .scenes import template


@dataclass(frozen=True)
class TableSpec:
    """The distribution of table scenes (see the module doc); lengths in metres, angles in degrees."""

    robot: str = "paper"
    distance: tuple[float, float] = (2.5, 4.5)
    spread: float = 30.0
    size: tuple[float, float] = (0.5, 1.0)
    height: tuple[float, float] = (0.35, 0.75)  #: the top above the floor
    above: tuple[float, float] = (0.08, 0.15)
    inset: tuple[float, float] = (0.08, 0.2)
    pillars: tuple[int, int] = (1, 4)
    pillar_radius: tuple[float, float] = (0.1, 0.25)
    margin: float = 0.4
    duration: float = 40.0
    dt: float = 2e-3

    def __post_init__(self) -> None:
        for name in ("distance", "size", "height", "above", "inset", "pillar_radius"):
            lo, hi = getattr(self, name)
            if not (0.0 <= lo <= hi < 100.0):
                raise ScenarioError(f"table scene {name}={getattr(self, name)!r}: expected 0 <= low <= high < 100")
        if not (0 <= self.pillars[0] <= self.pillars[1] <= 50):
            raise ScenarioError(f"table scene pillars={self.pillars!r}: expected 0 <= low <= high <= 50")


class TableScene(NamedTuple):
    """A drawn table scene."""

    seed: int
    spec: TableSpec
    scenario: Scenario
    table: Box
    dropped: int  #: pillars left out: no free place within 50 draws


def _near_edge_point(table: Box, inset: float, lateral: float) -> np.ndarray:
    """The point of the table's top footprint ``inset`` inside the edge that faces the origin, ``lateral`` along it."""
    c, s = math.cos(table.yaw), math.sin(table.yaw)
    ax = (np.array([c, s]), np.array([-s, c]))  # the table's x and y axes on the floor
    to_origin = -table.center[:2]
    k = int(np.argmax([abs(a @ to_origin) * 2 / table.size[i] for i, a in enumerate(ax)]))  # the side the origin faces
    sign = 1.0 if ax[k] @ to_origin > 0 else -1.0
    half = table.size[k] / 2
    other = ax[1 - k]
    along = np.clip(lateral, -table.size[1 - k] / 2 + inset, table.size[1 - k] / 2 - inset)
    return table.center[:2] + sign * (half - inset) * ax[k] + along * other


def table_scene(seed: int, spec: TableSpec = TableSpec()) -> TableScene:
    """The scene of ``seed`` (see the module doc)."""
    rng = np.random.default_rng(seed)
    base = template(spec.robot, getattr(spec, "robot_table", None))
    robot = build_robot(base)
    floor = -robot.drive.R
    d = rng.uniform(*spec.distance)
    a = math.radians(rng.uniform(-spec.spread, spec.spread))
    sx, sy = rng.uniform(*spec.size, 2)
    top = rng.uniform(*spec.height)
    yaw = rng.uniform(-math.pi, math.pi)
    table = Box(center=np.array([d * math.cos(a), d * math.sin(a), floor + top / 2]), size=(sx, sy, top), yaw=yaw, name="table")
    xy = _near_edge_point(table, rng.uniform(*spec.inset), rng.uniform(-0.5, 0.5) * min(sx, sy))
    target = np.array([xy[0], xy[1], floor + top + rng.uniform(*spec.above)])
    obstacles: list[Obstacle] = [table]
    dropped = 0
    n = int(rng.integers(spec.pillars[0], spec.pillars[1] + 1))
    for k in range(n):
        for _ in range(50):
            t = rng.uniform(0.15, 0.85)
            p = t * table.center[:2] + rng.uniform(-1.0, 1.0) * np.array([-math.sin(a), math.cos(a)])
            r = rng.uniform(*spec.pillar_radius)
            far_start = np.hypot(*p) > r + spec.margin + 0.5
            far_table = table.distance_to_point(np.array([p[0], p[1], floor + 0.1]), r).distance > spec.margin
            if far_start and far_table:
                obstacles.append(Cylinder(center=np.array([p[0], p[1], floor + 0.6]), radius=r, height=1.2, name=f"pillar {k}"))
                break
        else:
            dropped += 1
    scenario = base.replace(name=f"table {seed}", obstacles=tuple(obstacles), q_goal=None, X_goal=None, ee_goal=EEGoal(target),
                            duration=spec.duration, dt=spec.dt)  # fmt: skip
    return TableScene(seed, spec, scenario, table, dropped)


__all__ = ["TableScene", "TableSpec", "table_scene"]
