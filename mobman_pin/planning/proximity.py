"""Distances between the robot's collision geometry and the obstacles (coal).

Each collision geometry of the URDF (the platform, the wheels, links 1-3) is a
"link" here. For every (link, obstacle) pair, coal gives the distance and the
two closest points, in the world frame.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import coal
import numpy as np
import pinocchio as pin

from ..model import MobileManipulator
from .obstacles import DISTANCE_REQUEST, Obstacle


class Pair(NamedTuple):
    """The closest pair between one robot link and one obstacle."""

    obstacle: int  #: index into the obstacle list
    link: int  #: index into the collision model's geometry objects
    joint: int  #: Pinocchio joint the link moves with
    distance: float  #: [m]
    robot_point: np.ndarray  #: (3,) [m], world
    obstacle_point: np.ndarray  #: (3,) [m], world


class RobotProximity:
    """Link-to-obstacle distances for one robot and a fixed set of obstacles."""

    def __init__(self, robot: MobileManipulator, obstacles: Sequence[Obstacle]) -> None:
        self.robot = robot
        self.obstacles = list(obstacles)
        self.geom_model = robot.collision_model
        self.geom_data = self.geom_model.createData()
        self.link_names = [g.name for g in self.geom_model.geometryObjects]
        self._geoms = [g.geometry for g in self.geom_model.geometryObjects]
        self._joints = [int(g.parentJoint) for g in self.geom_model.geometryObjects]
        self._req = DISTANCE_REQUEST
        self._res = coal.DistanceResult()

    def pairs(self, q: np.ndarray, update_kinematics: bool = True) -> list[Pair]:
        """Every (obstacle, link) pair at configuration q.

        With ``update_kinematics=False`` the joint placements of the last
        kinematics call on ``robot.data`` are reused.
        """
        model, data = self.robot.model, self.robot.data
        if update_kinematics:
            pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, self.geom_model, self.geom_data)
        tfs = [coal.Transform3s(M.rotation, M.translation) for M in self.geom_data.oMg]
        out = []
        res = self._res
        for k, obs in enumerate(self.obstacles):
            og, otf = obs.geometry, obs.transform
            for i, (g, tf) in enumerate(zip(self._geoms, tfs)):
                res.clear()
                coal.distance(g, tf, og, otf, self._req, res)
                out.append(Pair(k, i, self._joints[i], res.min_distance, res.getNearestPoint1().copy(), res.getNearestPoint2().copy()))
        return out

    def clearances(self, pairs: Sequence[Pair]) -> np.ndarray:
        """The smallest link distance to each obstacle, (n_obstacles,) [m]."""
        c = np.full(len(self.obstacles), np.inf)
        for p in pairs:
            c[p.obstacle] = min(c[p.obstacle], p.distance)
        return c
