"""Obstacle shapes by name: what a shape gives each part of the package, and the registry scenarios read.

A shape is an :class:`~.obstacles.Obstacle` subclass. What each part asks of it:

* the Pinocchio engine: :attr:`~.obstacles.Obstacle.geometry` and ``transform`` (coal measures the distance);
* the compiled engine: a :mod:`.gjk` kind. Spheres, boxes and cylinders are gjk primitives; any other shape
  whose :meth:`~.obstacles.Obstacle.hull` is a convex polytope goes in as a packed hull (gjk's HULL, its support
  by hill-climbing on the edges), so both engines measure the same polytope, to GJK's tolerance;
* the route planner: :meth:`~.obstacles.Obstacle.floor_outline`, its footprint on the floor;
* a scan (eq. 15): :meth:`~.obstacles.Obstacle.surface`, points with outward normals;
* plots and the viewer: :meth:`~.obstacles.Obstacle.drawing`, one :class:`~.obstacles.Drawing` for both (a
  triangle mesh, and its outline on the floor);
* a scenario file: the schema given to :func:`register_shape`, each field's type and its constructor keyword.

:class:`Polytope` gives all of these from a list of vertices: a new convex shape is its ``__init__``
(``tests/shape_ngon.py`` is one, in a file of its own). The scenario's ``scan`` kind is not a shape but what a
sensor saw of one (:class:`~.obstacles.ScannedObstacle`); its source may be any registered shape.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import coal
import numpy as np

from .._validation import as_vector
from ..exceptions import ScenarioError
from . import hulls
from .obstacles import (
    Box,
    Cylinder,
    Drawing,
    Obstacle,
    Outline,
    Placed,
    Sphere,
    outline_of,
    yaw_rotation,
)

#: the types a schema's field may have, as the scenario reads them
FIELD_TYPES = ("number", "positive", "integer", "degrees", "vector3", "sizes3")


class Field(NamedTuple):
    """One field of a shape's scenario table.

    ``type``: one of :data:`FIELD_TYPES`: a finite number, a number > 0, an integer >= 3 (a count of sides),
    an angle in degrees (passed on in radians), 3 numbers [m], 3 numbers > 0 [m].
    """

    type: str
    required: bool = True
    default: object = None
    argument: str | None = None  #: the constructor's keyword (None: the field's own name)


class ShapeKind(NamedTuple):
    """A registered shape: its scenario ``kind``, its class and its scenario schema."""

    kind: str
    cls: type
    schema: Mapping[str, Field]


_KINDS: dict[str, ShapeKind] = {}


def register_shape(kind: str, cls: type, *, schema: Mapping[str, Field]) -> ShapeKind:
    """Add an obstacle shape: scenarios then take ``kind = "<kind>"`` with the fields of ``schema``.

    ``cls(**fields, name=...)`` builds the obstacle from the fields read (each under its ``argument``). For the
    compiled engine the shape must be a sphere, a box, a cylinder or have a convex :meth:`Obstacle.hull`
    (:class:`Polytope` has); otherwise runs with it take the Pinocchio engine, which says why.

    Raises:
        ScenarioError: the kind is taken, or the class or the schema do not fit.
    """
    if not isinstance(kind, str) or not kind.isidentifier():
        raise ScenarioError(f"a shape kind must be a name (letters, digits, underscores), got {kind!r}")
    if kind in _KINDS or kind == "scan":
        raise ScenarioError(f"shape kind {kind!r} is registered already ({_KINDS[kind].cls.__name__ if kind in _KINDS else 'ScannedObstacle'})")
    if not (isinstance(cls, type) and issubclass(cls, Obstacle)):
        raise ScenarioError(f"shape kind {kind!r}: expected a subclass of Obstacle, got {cls!r}")
    for name, f in schema.items():
        if not isinstance(f, Field) or f.type not in FIELD_TYPES:
            raise ScenarioError(f"shape kind {kind!r}: field {name!r} must be a Field of a type in {list(FIELD_TYPES)}, got {f!r}")
        if name in ("kind", "name"):
            raise ScenarioError(f"shape kind {kind!r}: field {name!r} is the scenario's own; choose another name")
    spec = ShapeKind(kind, cls, dict(schema))
    _KINDS[kind] = spec
    return spec


def unregister_shape(kind: str) -> None:
    """Remove a registered shape (a test's own); the built-in ones stay.

    Raises:
        ScenarioError: a built-in shape, or one not registered.
    """
    if kind in BUILT_IN_SHAPES:
        raise ScenarioError(f"shape kind {kind!r} is built in; it stays registered")
    if kind not in _KINDS:
        raise ScenarioError(f"no shape kind {kind!r}; registered: {list(_KINDS)}")
    del _KINDS[kind]


def shape_kinds() -> list[ShapeKind]:
    """The registered shapes, the built-in ones first."""
    return list(_KINDS.values())


def shape_kind(kind: object) -> ShapeKind:
    """The registered shape ``kind``.

    Raises:
        ScenarioError: ``"shape kind 'X' is not registered; choose one of ['sphere', ...]"``.
    """
    spec = _KINDS.get(kind) if isinstance(kind, str) else None
    if spec is None:
        raise ScenarioError(f"shape kind {kind!r} is not registered; choose one of {list(_KINDS)}")
    return spec


def _subdivided(V: np.ndarray, tris: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each triangle cut into k^2 with edges of at most ``resolution``: (vertices, triangles, face normals), faces apart."""
    verts, out, normals = [], [], []
    start = 0
    for a, b, c in V[tris]:
        n = np.cross(b - a, c - a)
        n = n / np.linalg.norm(n)
        k = max(1, int(np.ceil(max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b)) / resolution)))
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = i + j <= k
        i, j = i[keep], j[keep]
        pts = a + np.outer(i / k, b - a) + np.outer(j / k, c - a)
        index = -np.ones((k + 1, k + 1), dtype=np.int64)
        index[i, j] = np.arange(len(i)) + start
        for u in range(k):
            for w in range(k - u):
                out.append((index[u, w], index[u + 1, w], index[u, w + 1]))
                if u + w + 1 < k:
                    out.append((index[u + 1, w], index[u + 1, w + 1], index[u, w + 1]))
        verts.append(pts)
        normals.append(np.tile(n, (len(pts), 1)))
        start += len(pts)
    return np.vstack(verts), np.array(out, dtype=np.int64), np.vstack(normals)


class Polytope(Placed):
    """A convex polytope: the hull of ``vertices`` (k, 3) [m] in its own frame.

    The frame is yawed by ``yaw`` [rad] about z and placed at ``center`` [m] (world). Everything a shape gives (:mod:`.shapes`) follows from the hull: coal's convex shape, the compiled engine's
    packed hull, the floor outline, the scan surface and the drawing. A subclass computes its vertices and calls
    ``super().__init__``.
    """

    def __init__(self, vertices: object, *, center: object, yaw: float = 0.0, name: str = "") -> None:
        self.name = name
        self.center = as_vector(f"{type(self).__name__} center", center, 3)
        self.yaw = float(yaw)
        self._hull = hulls.convex_hull(np.asarray(vertices, dtype=float), f"shape {name or type(self).__name__!r}")
        self._geom = hulls.coal_convex(self._hull)
        self._tf = coal.Transform3s(yaw_rotation(self.yaw), self.center)

    def hull(self) -> hulls.Hull:
        """The hull, in the polytope's own frame (the compiled engine's shape)."""
        return self._hull

    def world_vertices(self) -> np.ndarray:
        """The hull's vertices (k, 3) in the world frame [m]."""
        return self._hull.vertices @ yaw_rotation(self.yaw).T + self.center

    def surface(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The faces cut to edges of at most ``resolution`` [m]: (vertices, triangles, outward normals), world."""
        return _subdivided(self.world_vertices(), self._hull.triangles, resolution)

    def floor_outline(self, resolution: float = 0.05) -> Outline:
        """The convex hull of the vertices seen from above: exact at any ``resolution``."""
        return outline_of(self.world_vertices())

    def drawing(self) -> Drawing:
        """The hull's faces, each with vertices of its own (flat shading), and its outline on the floor."""
        V, tris = self.world_vertices(), self._hull.triangles
        return Drawing(V[tris].reshape(-1, 3), np.arange(3 * len(tris)).reshape(-1, 3), self.floor_outline().points)


#: the shapes built in: their kinds, classes and scenario schemas
BUILT_IN_SHAPES = ("sphere", "box", "cylinder")
register_shape("sphere", Sphere, schema={"center": Field("vector3"), "radius": Field("positive")})
register_shape("box", Box, schema={"center": Field("vector3"), "size": Field("sizes3"),
                                   "yaw_deg": Field("degrees", required=False, default=0.0, argument="yaw")})  # fmt: skip
register_shape("cylinder", Cylinder, schema={"center": Field("vector3"), "radius": Field("positive"), "height": Field("positive")})

__all__ = ["BUILT_IN_SHAPES", "FIELD_TYPES", "Field", "Polytope", "ShapeKind", "register_shape", "shape_kind",
           "shape_kinds", "unregister_shape"]  # fmt: skip
