"""The base's size as a planner sees it: the disc about the base point L, the footprint about P, the top.

:func:`base_extent` reads it from the base's collision geometries (the geometries on the base joint) at the home
configuration. The guided planner's route (:mod:`mobman_pin.planner.route`) inflates the obstacles' footprints by
it, and the paper's repulsion gives the base point its radius.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..dynamics.model import MobileManipulator


class BaseExtent(NamedTuple):
    """The base's size as the route sees it."""

    radius_L: float  #: the disc about L that holds the base's geometry [m]
    inscribed_P: float  #: the largest disc about P within the base's footprint (its bounding box about P) [m]
    top: float  #: the base's highest point, world z [m] (the floor is at z = -R)
    look_ahead: float  #: L's distance ahead of P [m]


def base_extent(robot: MobileManipulator) -> BaseExtent:
    """The base's :class:`BaseExtent` from its links' geometry (the geometries on the base joint, at the home configuration).

    ``radius_L`` is the radius about L of the circle that holds every base geometry's bounding sphere;
    ``inscribed_P`` the half of the bounding box's narrowest side about P (at least 5 cm).
    """
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, robot.model_configuration(np.zeros(robot.nq)))
    gd = robot.collision_model.createData()
    pin.updateGeometryPlacements(model, data, robot.collision_model, gd)
    r, lo, hi = 0.0, np.full(3, np.inf), np.full(3, -np.inf)
    for g, M in zip(robot.collision_model.geometryObjects, gd.oMg, strict=True):
        if g.parentJoint != 1:
            continue
        g.geometry.computeLocalAABB()
        c = M.act(g.geometry.aabb_center)
        r = max(r, float(np.hypot(c[0] - robot.look_ahead, c[1])) + g.geometry.aabb_radius)
        box = g.geometry.aabb_local
        for corner in np.array(np.meshgrid(*zip(box.min_, box.max_, strict=True))).reshape(3, -1).T:
            w = M.act(corner)
            lo, hi = np.minimum(lo, w), np.maximum(hi, w)
    if not np.all(np.isfinite(lo)):
        return BaseExtent(r, 0.05, 0.0, float(robot.look_ahead))
    inscribed = max(0.05, float(min(-lo[0], hi[0], -lo[1], hi[1])))
    return BaseExtent(r, inscribed, float(hi[2]), float(robot.look_ahead))


__all__ = ["BaseExtent", "base_extent"]
