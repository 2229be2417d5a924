"""Distances between the robot's collision geometry and the obstacles (coal).

Each collision geometry of the URDF (the platform, the wheels, links 1-3) is a
"link" here. For every (link, obstacle) pair that matters, coal gives the
distance and the two closest points, in the world frame. A link given as a mesh
is measured as convex shapes: its convex hull, or where that hull stands off
the mesh by more than 2 cm, its convex pieces (:mod:`.pieces`; each piece is
a geometry of its own, on the same joint). ``meshes="hull"`` keeps one hull
per mesh, ``meshes="exact"`` the mesh itself (the Pinocchio engine only).
Both engines see the same shapes.

A broad phase with bounding spheres keeps the exact queries few: a pair is
computed when its lower bound (centre distance minus both radii) is below the
cutoff (the influence distance rho0: the pair may push), or below the smallest
exact distance found so far for its obstacle (it may be the closest). So every
pair within the cutoff, and the exact clearance of every obstacle, are always
computed; only pairs provably farther than both are skipped.

The pairs come from coal (one Python call per pair; any geometry, meshes
included). The compiled run (:mod:`mobman_pin.engine.loop`) does not use this
class but :mod:`.pairs`, the same rule with temporal coherence, closed forms for
vertical prisms and warm-started GJK (:mod:`.gjk`), over the same shapes from
:meth:`RobotProximity.shape_arrays` (spheres, boxes, cylinders, hulls and scans; an obstacle
shape of :mod:`.shapes` as its hull). The
package's GJK agrees with coal per query to 1e-9 m (``tests/test_gjk.py``, ``tests/test_hulls.py``).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from ..dynamics.model import MobileManipulator
from ..exceptions import DescriptionWarning, InputError
from . import gjk, hulls, pieces
from .obstacles import DISTANCE_REQUEST, Obstacle, ScannedObstacle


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


def _primitive(geometry: coal.CollisionGeometry) -> tuple[int, np.ndarray] | None:
    """(gjk kind, size) of a coal primitive, or None if gjk has no such shape."""
    if isinstance(geometry, coal.Sphere):
        return gjk.SPHERE, np.array([geometry.radius, 0.0, 0.0])
    if isinstance(geometry, coal.Box):
        return gjk.BOX, np.array(geometry.halfSide, dtype=float)
    if isinstance(geometry, coal.Cylinder):
        return gjk.CYLINDER, np.array([geometry.radius, geometry.halfLength, 0.0])
    return None


#: how a mesh link is measured: "pieces" (its hull, or convex pieces where the hull stands far off; both engines),
#: "hull" (its convex hull, both engines) or "exact" (the mesh, coal only); "pieces" is the default
MESH_MODES = ("pieces", "hull", "exact")


class ShapeArrays(NamedTuple):
    """The robot's links and the obstacles as :mod:`.gjk` shapes (:meth:`RobotProximity.shape_arrays`)."""

    link_kind: np.ndarray  #: (nl,) gjk kinds
    link_size: np.ndarray  #: (nl, width): a primitive's sizes (3 entries), a hull packed (hulls.pack), zero-padded
    link_radius: np.ndarray  #: (nl,) bounding sphere radius [m]
    link_center: np.ndarray  #: (nl, 3) bounding sphere centre, in the geometry's frame [m]
    obs_kind: np.ndarray  #: (no,)
    obs_size: np.ndarray  #: (no, width): a primitive's sizes (3 entries) or a polytope's packed hull, zero-padded
    obs_R: np.ndarray  #: (no, 3, 3)
    obs_t: np.ndarray  #: (no, 3) [m]
    obs_center: np.ndarray  #: (no, 3) bounding sphere centre, world [m]
    obs_radius: np.ndarray  #: (no,) [m]
    tri_start: np.ndarray  #: (no + 1,) obstacle k's triangles are tris[tri_start[k]:tri_start[k + 1]]
    tris: np.ndarray  #: (nt, 3, 3) world vertices (rows)
    tri_center: np.ndarray  #: (nt, 3) [m]
    tri_radius: np.ndarray  #: (nt,) [m]


def _convex_model(collision: pin.GeometryModel, meshes: str) -> tuple[pin.GeometryModel, list[hulls.Hull | None]]:
    """``collision`` with each mesh as convex shapes (``meshes``): the model, and each geometry's hull (None: not a hull).

    A mesh cut into k pieces becomes k geometries ``"<name>#<i>"`` on its joint and at its placement.
    """
    if meshes == "exact":
        return collision, [None] * collision.ngeoms
    out, shapes = pin.GeometryModel(), list[hulls.Hull | None]()
    triangles = [pieces.mesh_triangles(g.geometry) for g in collision.geometryObjects]
    cut = [m is not None and meshes == "pieces" and len(m[1]) <= pieces.MAX_FACES and not pieces.is_cached(*m) for m in triangles]
    bar = _pieces_bar(sum(cut))
    for g, mesh, first in zip(collision.geometryObjects, triangles, cut, strict=True):
        if mesh is None:
            out.addGeometryObject(pin.GeometryObject(g))
            shapes.append(None)
            continue
        too_big = len(mesh[1]) > pieces.MAX_FACES
        if meshes == "pieces" and too_big:
            warnings.warn(f"link geometry {g.name!r} has {len(mesh[1])} triangles, more than the {pieces.MAX_FACES} convex pieces are "
                          "cut from: it is measured as its convex hull (simplify the mesh for pieces)", DescriptionWarning, stacklevel=4)  # fmt: skip
        if meshes == "hull" or too_big:
            parts: tuple[hulls.Hull, ...] = (hulls.convex_hull(mesh[0], f"link geometry {g.name!r}"),)
        else:
            parts = pieces.decompose(*mesh, name=f"link geometry {g.name!r}").hulls
            if first and bar is not None:
                bar.update(1)
        for i, h in enumerate(parts):
            name = g.name if len(parts) == 1 else f"{g.name}#{i}"
            out.addGeometryObject(pin.GeometryObject(name, g.parentJoint, g.parentFrame, g.placement, hulls.coal_convex(h)))
            shapes.append(h)
    if bar is not None:
        bar.close()
    return out, shapes


def _pieces_bar(n: int):
    """On a terminal, a progress bar over the ``n`` meshes cut into pieces for the first time (none otherwise)."""
    import sys

    if n == 0 or not sys.stderr.isatty():
        return None
    print(f"cutting {n} mesh link(s) into convex pieces (once: kept in {pieces.cache_dir()}) ...", file=sys.stderr, flush=True)
    from tqdm import tqdm

    return tqdm(total=n, unit="mesh", desc="convex pieces", leave=False, bar_format="{desc}: {n}/{total} |{bar}| [{elapsed}]")


class RobotProximity:
    """Link-to-obstacle distances for one robot and a fixed set of obstacles.

    Pairs come from coal; :meth:`shape_arrays` gives the same shapes to the compiled kernels.
    """

    def __init__(self, robot: MobileManipulator, obstacles: Sequence[Obstacle], *, meshes: str = "pieces") -> None:
        if meshes not in MESH_MODES:
            raise InputError(f"meshes={meshes!r}: expected one of {list(MESH_MODES)} "
                             "(a mesh link as convex pieces where its hull stands far off, as its convex hull, or the mesh itself)")  # fmt: skip
        self.robot = robot
        self.obstacles = list(obstacles)
        self.meshes = meshes
        #: the shapes measured, one per "link": the robot's collision geometries, a mesh replaced by its hull or pieces
        self.geom_model, self.hulls = _convex_model(robot.collision_model, meshes)
        self.geom_data = self.geom_model.createData()
        self.link_names = [g.name for g in self.geom_model.geometryObjects]
        self._geoms = [g.geometry for g in self.geom_model.geometryObjects]
        self._joints = [int(g.parentJoint) for g in self.geom_model.geometryObjects]
        link_spheres = [_bounding_sphere(g) for g in self._geoms]
        self._link_centers = np.array([c for c, _ in link_spheres])  # local frames
        self._link_radii = np.array([r for _, r in link_spheres])
        obs_spheres = [_bounding_sphere(o.geometry) for o in self.obstacles]
        self._obs_centers = np.array([o.transform.transform(c) for o, (c, _) in zip(self.obstacles, obs_spheres, strict=True)]).reshape(-1, 3)
        self._obs_radii = np.array([r for _, r in obs_spheres]).reshape(-1)
        self._req = DISTANCE_REQUEST
        self._res = coal.DistanceResult()

    def _compiled_arrays(self) -> str | None:
        """Pack the shapes for the compiled kernels (:meth:`shape_arrays`); returns why it cannot, or None."""
        if not gjk.COMPILED:
            return "numba is not installed"
        width = max([3] + [hulls.packed_size(h) for h in self.hulls if h is not None])
        link_kinds: list[int] = []
        rows = []
        for name, g, h in zip(self.link_names, self._geoms, self.hulls, strict=True):
            got = _primitive(g)
            if h is not None:
                link_kinds.append(gjk.HULL)
                rows.append(hulls.pack(h, width))
            elif got is not None:
                link_kinds.append(got[0])
                rows.append(np.concatenate([got[1], np.zeros(width - 3)]))
            elif hulls.mesh_points(g) is not None:
                return f"link geometry {name!r} is an exact mesh (meshes='exact'): the compiled distances take its convex hull"
            else:
                return f"link geometry {name!r} is not a sphere, box, cylinder or mesh"
        self._link_kind = np.array(link_kinds, dtype=np.int64)
        self._link_size = np.array(rows).reshape(len(rows), width)
        no = len(self.obstacles)
        obs_hulls = [None if isinstance(o, ScannedObstacle) or _primitive(o.geometry) is not None else o.hull() for o in self.obstacles]
        obs_width = max([3] + [hulls.packed_size(h) for h in obs_hulls if h is not None])
        kinds, sizes = np.zeros(no, dtype=np.int64), np.zeros((no, obs_width))
        Rs, ts = np.zeros((no, 3, 3)), np.zeros((no, 3))
        tri_start, tris = [0], []
        for k, o in enumerate(self.obstacles):
            if isinstance(o, ScannedObstacle):
                kinds[k] = gjk.TRIANGLE
                tris.append(o.points[o.triangles])
                tri_start.append(tri_start[-1] + len(o.triangles))
                continue
            got, hull = _primitive(o.geometry), obs_hulls[k]
            if hull is not None:
                kinds[k], sizes[k] = gjk.HULL, hulls.pack(hull, obs_width)
            elif got is None:
                return f"obstacle {o.name!r} is not a sphere, box, cylinder, convex polytope (its hull()) or scan"
            else:
                kinds[k], sizes[k, :3] = got
            Rs[k], ts[k] = o.transform.getRotation(), o.transform.getTranslation()
            tri_start.append(tri_start[-1])
        self._obs_arrays = (kinds, sizes, Rs, ts)
        tri = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
        centers = tri.mean(axis=1)
        radii = np.linalg.norm(tri - centers[:, None, :], axis=2).max(axis=1) if len(tri) else np.zeros(0)
        self._tri_arrays = (np.array(tri_start, dtype=np.int64), tri, centers, radii)
        return None

    def compiled_unsupported(self) -> str | None:
        """Why the compiled distances cannot hold these shapes (None: they can)."""
        if not hasattr(self, "_obs_arrays"):
            why = self._compiled_arrays()
            if why is not None:
                return why
        return None

    def shape_arrays(self) -> ShapeArrays:
        """The links and obstacles as :mod:`.gjk` shapes, for compiled code.

        Raises:
            InputError: a shape gjk does not hold (:meth:`compiled_unsupported` says which).
        """
        why = self.compiled_unsupported()
        if why is not None:
            raise InputError(f"the compiled proximity cannot run here: {why}")
        kinds, sizes, Rs, ts = self._obs_arrays
        return ShapeArrays(self._link_kind, self._link_size, self._link_radii, self._link_centers, kinds, sizes, Rs, ts,
                           self._obs_centers, self._obs_radii, *self._tri_arrays)  # fmt: skip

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
