"""Obstacles: primitives (sphere, box, cylinder) and partly scanned surfaces (eq. 15).

Every obstacle exposes a coal collision geometry and its placement, so that
distances and closest points to any robot geometry are computed by coal
(:func:`Obstacle.distance`). A :class:`ScannedObstacle` is what a sensor saw of
another obstacle: the part of its surface that faces the sensor and lies inside
the box a1 < x < b1, a2 < y < b2, a3 < z < b3, as a triangle mesh (coal BVH);
distances are measured to the seen part only.

All positions are in metres, in the world frame (z = 0 is the axle plane, the
floor is at z = -R).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import NamedTuple

import coal
import numpy as np

from .._validation import as_positive, as_vector
from ..exceptions import ScenarioError
from .hulls import Hull

#: GJK to 1e-10 [m]: the default 1e-6 is too coarse for finite-difference checks of grad rho
DISTANCE_REQUEST = coal.DistanceRequest()
DISTANCE_REQUEST.gjk_tolerance = 1e-10
_POINT = coal.Sphere(0.0)


class Proximity(NamedTuple):
    """The closest pair between a robot geometry and an obstacle."""

    distance: float  #: rho [m]; negative when penetrating
    robot_point: np.ndarray  #: closest point on the robot geometry, (3,) [m], world
    obstacle_point: np.ndarray  #: closest point on the obstacle, (3,) [m], world

    @property
    def gradient(self) -> np.ndarray:
        """The gradient of rho with respect to the robot point: the unit normal away from the obstacle."""
        d = self.robot_point - self.obstacle_point
        n = float(np.linalg.norm(d))
        return d / n if n > 0.0 else np.zeros(3)


class Outline(NamedTuple):
    """An obstacle's footprint on the floor: the convex outline of what is known of it, seen from above."""

    points: np.ndarray  #: (k, 2) [m], world, counter-clockwise (2 points: a flat scan, seen edge on)
    bottom: float  #: the lowest z of the obstacle [m], world


class Drawing(NamedTuple):
    """How an obstacle is drawn, by the top view (:mod:`mobman_pin.plots`) and the viewer alike."""

    vertices: np.ndarray  #: (n, 3) [m], world
    triangles: np.ndarray  #: (m, 3) int, indices into vertices
    outline: np.ndarray  #: (k, 2) [m], world: the floor outline the top view fills


#: the most surface points a floor outline is computed from (:meth:`Obstacle.floor_outline`)
MAX_OUTLINE_POINTS = 200_000


class Obstacle(ABC):
    """A static obstacle with a coal geometry at a world placement (what a shape gives: :mod:`.shapes`)."""

    name: str

    @property
    @abstractmethod
    def geometry(self) -> coal.CollisionGeometry:
        """The coal geometry, in the obstacle's own frame."""

    @property
    @abstractmethod
    def transform(self) -> coal.Transform3s:
        """The obstacle frame's placement in the world."""

    @abstractmethod
    def surface(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A triangulated surface: vertices (n, 3), triangles (m, 3), outward normals (n, 3), world."""

    def hull(self) -> Hull | None:
        """The shape as a convex polytope in its own frame, for the compiled engine (None: a gjk primitive, or none)."""
        return None

    def floor_outline(self, resolution: float = 0.05) -> Outline:
        """The footprint on the floor: the convex hull of :meth:`surface` at ``resolution`` [m], seen from above.

        A shape that would need more than :data:`MAX_OUTLINE_POINTS` surface points at ``resolution`` (a
        sphere 1 km across) is sampled coarser, to that many: its outline stays convex and within
        the coarser resolution of the exact one.
        """
        size = getattr(self, "surface_size", None)
        n = size(resolution) if size is not None else 0
        if n > MAX_OUTLINE_POINTS:
            resolution *= math.sqrt(n / MAX_OUTLINE_POINTS)  # a surface's points grow as 1 / resolution^2
        return outline_of(self.surface(resolution)[0])

    def drawing(self) -> Drawing:
        """The surface at 5 cm and the floor outline (the built-in shapes draw fewer triangles)."""
        verts, tris, _ = self.surface(0.05)
        return Drawing(verts, tris, self.floor_outline().points)

    def distance(self, geometry: coal.CollisionGeometry, transform: coal.Transform3s) -> Proximity:
        """Distance and closest points between ``geometry`` at ``transform`` and this obstacle (coal)."""
        res = coal.DistanceResult()
        coal.distance(geometry, transform, self.geometry, self.transform, DISTANCE_REQUEST, res)
        return Proximity(res.min_distance, res.getNearestPoint1().copy(), res.getNearestPoint2().copy())

    def distance_to_point(self, point: object, radius: float = 0.0) -> Proximity:
        """Distance from a point (or a sphere of ``radius`` around it) to the obstacle."""
        p = as_vector("point", point, 3)
        geom = _POINT if radius == 0.0 else coal.Sphere(radius)
        return self.distance(geom, coal.Transform3s(np.eye(3), p))


class Placed(Obstacle):
    """An obstacle that keeps its coal geometry in ``_geom`` and its placement in ``_tf`` (the package's shapes do)."""

    _geom: coal.CollisionGeometry
    _tf: coal.Transform3s

    @property
    def geometry(self) -> coal.CollisionGeometry:
        """The coal shape, in the obstacle's own frame."""
        return self._geom

    @property
    def transform(self) -> coal.Transform3s:
        """The obstacle's placement in the world frame."""
        return self._tf


def outline_of(points: np.ndarray) -> Outline:
    """The convex outline on the floor of ``points`` (n, 3) [m], and their lowest z."""
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    xy = pts[:, :2]
    try:
        outline = xy[ConvexHull(xy).vertices]  # counter-clockwise in 2-D
    except QhullError:  # flat or a single point: its extreme points (routing thickens them by its buffer)
        outline = xy[[int(np.argmin(xy[:, 0])), int(np.argmax(xy[:, 0]))]]
    return Outline(outline, float(np.min(pts[:, 2])))


def _circle(radius: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(a), np.sin(a)])


def yaw_rotation(angle: float) -> np.ndarray:
    """The rotation (3, 3) by ``angle`` [rad] about the world z axis."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class _Primitive(Placed):
    center: np.ndarray
    name: str = ""
    _tf: coal.Transform3s = field(init=False, repr=False, compare=False)

    def _finish(self, yaw: float = 0.0) -> None:
        object.__setattr__(self, "center", as_vector(f"{type(self).__name__.lower()} center", self.center, 3))
        object.__setattr__(self, "_tf", coal.Transform3s(yaw_rotation(yaw), self.center))


@dataclass(frozen=True)
class Sphere(_Primitive):
    """A sphere of ``radius`` [m] at ``center`` [m]."""

    radius: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", as_positive("sphere radius", self.radius))
        self._finish()
        object.__setattr__(self, "_geom", coal.Sphere(self.radius))

    def drawing(self) -> Drawing:
        """A UV sphere of 12 x 24 cells and its 48-gon outline."""
        th, ph = np.meshgrid(np.linspace(0.0, np.pi, 13), np.linspace(0.0, 2 * np.pi, 24, endpoint=False), indexing="ij")
        unit = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1).reshape(-1, 3)
        return Drawing(self.center + self.radius * unit, _grid_triangles(13, 24, wrap=True), self.center[:2] + _circle(self.radius))

    def surface_size(self, resolution: float) -> int:
        """The number of vertices :meth:`surface` makes at ``resolution`` [m]."""
        n_lat = max(4, math.ceil(math.pi * self.radius / resolution))
        return (n_lat + 1) * max(8, math.ceil(2 * math.pi * self.radius / resolution))

    def surface(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A triangulation of the surface with edges of about ``resolution`` [m]: (vertices, triangles, normals)."""
        n_lat = max(4, int(np.ceil(np.pi * self.radius / resolution)))
        n_lon = max(8, int(np.ceil(2 * np.pi * self.radius / resolution)))
        th = np.linspace(0.0, np.pi, n_lat + 1)
        ph = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
        T, P = np.meshgrid(th, ph, indexing="ij")
        normals = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], axis=-1).reshape(-1, 3)
        tris = _grid_triangles(n_lat + 1, n_lon, wrap=True)
        return self.center + self.radius * normals, tris, normals


@dataclass(frozen=True)
class Box(_Primitive):
    """An axis-aligned box (yawed by ``yaw`` [rad] about z) of full ``size`` [m] at ``center``."""

    size: tuple[float, float, float] = (1.0, 1.0, 1.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        size = as_vector("box size", self.size, 3)
        if np.any(size <= 0):
            raise ScenarioError(f"box size must be positive in every axis, got {size.tolist()}")
        object.__setattr__(self, "size", tuple(float(s) for s in size))
        self._finish(float(self.yaw))
        object.__setattr__(self, "_geom", coal.Box(*self.size))

    def drawing(self) -> Drawing:
        """The six faces (four vertices each: flat shading) and the four corners on the floor."""
        verts, tris, _ = self.surface(max(self.size) * 2)  # one cell per face
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(self.size[:2]) / 2
        return Drawing(verts, tris, corners @ yaw_rotation(float(self.yaw))[:2, :2].T + self.center[:2])

    def surface_size(self, resolution: float) -> int:
        """The number of vertices :meth:`surface` makes at ``resolution`` [m]."""
        n = [max(2, math.ceil(s / resolution) + 1) for s in self.size]
        return 2 * (n[0] * n[1] + n[1] * n[2] + n[0] * n[2])

    def surface(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A triangulation of the surface with edges of about ``resolution`` [m]: (vertices, triangles, normals)."""
        half = np.array(self.size) / 2
        verts: list[np.ndarray] = []
        tris: list[np.ndarray] = []
        normals: list[np.ndarray] = []
        for axis in range(3):
            for sign in (-1.0, 1.0):
                u, w = [a for a in range(3) if a != axis]
                nu = max(2, int(np.ceil(self.size[u] / resolution)) + 1)
                nw = max(2, int(np.ceil(self.size[w] / resolution)) + 1)
                U, W = np.meshgrid(np.linspace(-half[u], half[u], nu), np.linspace(-half[w], half[w], nw), indexing="ij")
                pts = np.zeros((nu * nw, 3))
                pts[:, u], pts[:, w], pts[:, axis] = U.ravel(), W.ravel(), sign * half[axis]
                n = np.zeros(3)
                n[axis] = sign
                tris.append(_grid_triangles(nu, nw, wrap=False) + sum(len(v) for v in verts))
                verts.append(pts)
                normals.append(np.tile(n, (len(pts), 1)))
        Rz = yaw_rotation(float(self.yaw))
        return np.vstack(verts) @ Rz.T + self.center, np.vstack(tris), np.vstack(normals) @ Rz.T


@dataclass(frozen=True)
class Cylinder(_Primitive):
    """A vertical cylinder of ``radius`` and ``height`` [m], centred at ``center``."""

    radius: float = 0.3
    height: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", as_positive("cylinder radius", self.radius))
        object.__setattr__(self, "height", as_positive("cylinder height", self.height))
        self._finish()
        object.__setattr__(self, "_geom", coal.Cylinder(self.radius, self.height))

    def drawing(self) -> Drawing:
        """The side as 48 quads, the two caps as fans, and the 48-gon outline."""
        ring = _circle(self.radius)
        n = len(ring)
        lo, hi = self.center[2] - self.height / 2, self.center[2] + self.height / 2
        side = np.vstack([np.column_stack([ring, np.full(n, lo)]), np.column_stack([ring, np.full(n, hi)])])
        caps = np.vstack([side, [[0.0, 0.0, lo], [0.0, 0.0, hi]]])
        k = np.arange(n)
        fans = [np.column_stack([np.full(n, 2 * n), (k + 1) % n, k]), np.column_stack([np.full(n, 2 * n + 1), n + k, n + (k + 1) % n])]
        verts = np.vstack([side, caps]) + np.array([self.center[0], self.center[1], 0.0])
        tris = np.vstack([_grid_triangles(2, n, wrap=True)] + [f + 2 * n for f in fans])
        return Drawing(verts, tris, self.center[:2] + ring)

    def surface_size(self, resolution: float) -> int:
        """The number of vertices :meth:`surface` makes at ``resolution`` [m]."""
        return max(8, math.ceil(2 * math.pi * self.radius / resolution)) * max(2, math.ceil(self.height / resolution) + 1)

    def surface(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A triangulation of the surface with edges of about ``resolution`` [m]: (vertices, triangles, normals)."""
        n_lon = max(8, int(np.ceil(2 * np.pi * self.radius / resolution)))
        n_z = max(2, int(np.ceil(self.height / resolution)) + 1)
        ph = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
        Z, P = np.meshgrid(np.linspace(-self.height / 2, self.height / 2, n_z), ph, indexing="ij")
        normals = np.stack([np.cos(P), np.sin(P), np.zeros_like(P)], axis=-1).reshape(-1, 3)
        verts = np.column_stack([self.radius * normals[:, :2], Z.ravel()]) + self.center
        return verts, _grid_triangles(n_z, n_lon, wrap=True), normals  # the side: what a sensor sees of a pillar


def _grid_triangles(n_rows: int, n_cols: int, wrap: bool) -> np.ndarray:
    """Two triangles per cell of a row-major (n_rows, n_cols) vertex grid."""
    cols = n_cols if wrap else n_cols - 1
    i, j = np.meshgrid(np.arange(n_rows - 1), np.arange(cols), indexing="ij")
    a = i * n_cols + j
    b = i * n_cols + (j + 1) % n_cols
    c, d = a + n_cols, b + n_cols
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([b, d, c], -1).reshape(-1, 3)])


#: the most surface points a scan may sample (the memory of the triangulation is checked before it is made)
MAX_SURFACE_POINTS = 2_000_000
#: the memory a surface point costs while a scan is made: vertex, normal, two triangles, mask and temporaries [B]
BYTES_PER_POINT = 160


class ScannedObstacle(Placed):
    """The part of an obstacle's surface a sensor has seen (eq. 15).

    The sensor at ``sensor`` [m] sees the surface points whose outward normal
    faces it; of those, the ones inside ``box = ((a1, b1), (a2, b2), (a3, b3))``
    are kept. The seen triangles form a coal mesh; rho and its gradient are
    measured to it alone.

    Args:
        source: the full obstacle that was scanned (kept for drawing only).
        sensor: the sensor position [m], world frame.
        box: the bounds of eq. 15 [m]; None keeps every visible point.
        resolution: sampling step on the surface [m].
    """

    def __init__(
        self,
        source: Obstacle,
        sensor: object,
        box: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] | None = None,
        resolution: float = 0.05,
        name: str = "",
    ) -> None:
        self.source = source
        self.name = name or f"scan of {source.name}"
        self.sensor = as_vector("sensor", sensor, 3)
        self.resolution = as_positive("scan resolution", resolution)
        self.box = None if box is None else np.asarray(box, dtype=float)
        if self.box is not None and (self.box.shape != (3, 2) or np.any(self.box[:, 0] >= self.box[:, 1])):
            raise ScenarioError(f"scan box must be ((a1, b1), (a2, b2), (a3, b3)) with a_i < b_i, got {box!r}")
        size = source.surface_size(self.resolution) if hasattr(source, "surface_size") else 0
        if size > MAX_SURFACE_POINTS:
            finest = self.resolution * math.sqrt(size / MAX_SURFACE_POINTS) * 1.01
            raise ScenarioError(
                f"scan resolution {self.resolution:g} m would sample {size:,} points on {source.name or type(source).__name__.lower()!r} (about "
                f"{size * BYTES_PER_POINT / 2**30:.3g} GiB), more than the {MAX_SURFACE_POINTS:,} allowed: expected a "
                f"resolution of at least {finest:.2g} m"
            )
        verts, tris, normals = source.surface(self.resolution)
        keep = np.einsum("ij,ij->i", normals, self.sensor - verts) > 0.0
        if self.box is not None:
            keep &= np.all((verts > self.box[:, 0]) & (verts < self.box[:, 1]), axis=1)
        tris = tris[np.all(keep[tris], axis=1)]
        if len(tris) == 0:
            raise ScenarioError(f"the sensor at {self.sensor.tolist()} sees nothing of {source.name!r} inside box {box!r}")
        used = np.unique(tris)
        remap = np.full(len(verts), -1)
        remap[used] = np.arange(len(used))
        self.points = verts[used]  #: the seen surface points, (n, 3) [m], world
        self.triangles = remap[tris]  #: their triangles, (m, 3)
        mesh = coal.BVHModelOBBRSS()
        mesh.beginModel(len(self.triangles), len(self.points))
        mesh.addVertices(self.points)
        mesh.addTriangles(self.triangles)
        mesh.endModel()
        self._geom = mesh
        self._tf = coal.Transform3s()

    def surface(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A triangulation of the surface with edges of about ``resolution`` [m]: (vertices, triangles, normals)."""
        return self.source.surface(resolution)

    def floor_outline(self, resolution: float = 0.05) -> Outline:
        """The footprint of what was seen: the convex hull of the seen points (``resolution`` is the scan's own)."""
        return outline_of(self.points)

    def drawing(self) -> Drawing:
        """The seen triangles and their outline (the source is drawn apart, as unseen)."""
        return Drawing(self.points, self.triangles, self.floor_outline().points)
