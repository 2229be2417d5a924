"""Geometry: the obstacles, the robot's link shapes and their distances.

* :mod:`.obstacles`: spheres, boxes, cylinders and scanned surfaces (:class:`ScannedObstacle`).
* :class:`RobotProximity`: link-obstacle pairs with coal (the reference), and the links and obstacles as
  arrays (:class:`ShapeArrays`) for the compiled kernels.
* :mod:`.hulls`: a mesh link as its convex hull; :mod:`.pieces`: as convex pieces where the hull stands far off.
* :mod:`.gjk`, :mod:`.prisms`, :mod:`.pillars`, :mod:`.facets`: GJK and the closed-form distances, plain
  numba-compatible functions; :mod:`.pairs`: a step's pairs with temporal coherence.
"""

from .obstacles import Box, Cylinder, Obstacle, ScannedObstacle, Sphere
from .proximity import Pair, RobotProximity, ShapeArrays

__all__ = ["Box", "Cylinder", "Obstacle", "Pair", "RobotProximity", "ScannedObstacle", "ShapeArrays", "Sphere"]
