"""Distances between the robot's collision geometry and the obstacles (coal).

Each collision geometry of the URDF (the platform, the wheels, links 1-3) is a
"link" here. For every (link, obstacle) pair that matters, coal gives the
distance and the two closest points, in the world frame.

A broad phase with bounding spheres keeps the exact queries few: a pair is
computed when its lower bound (centre distance minus both radii) is below the
cutoff (the influence distance rho0: the pair may push), or below the smallest
exact distance found so far for its obstacle (it may be the closest). So every
pair within the cutoff, and the exact clearance of every obstacle, are always
computed; only pairs provably farther than both are skipped.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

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


def _bounding_sphere(geometry: coal.CollisionGeometry) -> tuple[np.ndarray, float]:
    geometry.computeLocalAABB()
    return np.array(geometry.aabb_center, dtype=float), float(geometry.aabb_radius)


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
        link_spheres = [_bounding_sphere(g) for g in self._geoms]
        self._link_centers = np.array([c for c, _ in link_spheres])  # local frames
        self._link_radii = np.array([r for _, r in link_spheres])
        obs_spheres = [_bounding_sphere(o.geometry) for o in self.obstacles]
        self._obs_centers = np.array([o.transform.transform(c) for o, (c, _) in zip(self.obstacles, obs_spheres, strict=True)]).reshape(-1, 3)
        self._obs_radii = np.array([r for _, r in obs_spheres])
        self._req = DISTANCE_REQUEST
        self._res = coal.DistanceResult()

    def pairs(self, q: np.ndarray, update_kinematics: bool = True, cutoff: float = np.inf) -> list[Pair]:
        """The pairs at configuration q that are within ``cutoff`` [m] or closest to their obstacle.

        With the default cutoff every pair is computed. With
        ``update_kinematics=False`` the joint placements of the last
        kinematics call on ``robot.data`` are reused.
        """
        model, data = self.robot.model, self.robot.data
        if update_kinematics:
            pin.forwardKinematics(model, data, self.robot.model_configuration(q))
        pin.updateGeometryPlacements(model, data, self.geom_model, self.geom_data)
        placements = [(M.rotation, M.translation) for M in self.geom_data.oMg]
        centers = np.array([R @ c + t for (R, t), c in zip(placements, self._link_centers, strict=True)])
        gaps = np.linalg.norm(centers[:, None, :] - self._obs_centers[None, :, :], axis=2)
        lower_all = gaps - self._link_radii[:, None] - self._obs_radii[None, :]
        tfs: list[coal.Transform3s | None] = [None] * len(placements)
        out = []
        res, req, geoms, joints = self._res, self._req, self._geoms, self._joints
        for k, obs in enumerate(self.obstacles):
            lower = lower_all[:, k]
            og, otf = obs.geometry, obs.transform
            best = np.inf
            for i in np.argsort(lower):
                lb = lower[i]
                if lb >= cutoff and lb >= best:
                    break  # sorted: every remaining pair is farther than both
                tf = tfs[i]
                if tf is None:
                    tf = tfs[i] = coal.Transform3s(*placements[i])
                res.clear()
                d = coal.distance(geoms[i], tf, og, otf, req, res)
                if d < best:
                    best = d
                out.append(Pair(k, int(i), joints[i], d, res.getNearestPoint1().copy(), res.getNearestPoint2().copy()))
        return out

    def clearances(self, pairs: Sequence[Pair]) -> np.ndarray:
        """The smallest link distance to each obstacle, (n_obstacles,) [m]."""
        c = np.full(len(self.obstacles), np.inf)
        for p in pairs:
            c[p.obstacle] = min(c[p.obstacle], p.distance)
        return c
