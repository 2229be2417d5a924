"""Geometry: the obstacles, the robot's link shapes and their distances.

* :mod:`.obstacles`: spheres, boxes, cylinders and scanned surfaces (:class:`ScannedObstacle`).
* :mod:`.shapes`: what a shape gives each part, the registry scenarios read (:func:`register_shape`) and
  :class:`Polytope`, any convex shape from its vertices.
* :class:`RobotProximity`: link-obstacle pairs with coal (the reference), and the links and obstacles as
  arrays (:class:`ShapeArrays`) for the compiled kernels.
* :mod:`.hulls`: a mesh link as its convex hull; :mod:`.pieces`: as convex pieces where the hull stands far off.
* :mod:`.gjk`, :mod:`.prisms`, :mod:`.pillars`, :mod:`.facets`: GJK and the closed-form distances, plain
  numba-compatible functions; :mod:`.pairs`: a step's pairs with temporal coherence.
"""

from .obstacles import Box, Cylinder, Drawing, Obstacle, Outline, ScannedObstacle, Sphere
from .proximity import Pair, RobotProximity, ShapeArrays
from .shapes import (
           Field,
           Polytope,
           ShapeKind,
           register_shape,
           shape_kind,
           shape_kinds,
           unregister_shape,
)

__all__ = ["Box", "Cylinder", "Drawing", "Field", "Obstacle", "Outline", "Pair", "Polytope", "RobotProximity", "ScannedObstacle",
           "ShapeArrays", "ShapeKind", "Sphere", "register_shape", "shape_kind", "shape_kinds", "unregister_shape"]
