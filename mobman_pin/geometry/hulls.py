"""A mesh link as its convex hull: the shape both engines measure distances to.

A link given as a mesh becomes the convex hull of its vertices (qhull, by
scipy). The hull holds the mesh, so the distance to it is never larger than
the distance to the mesh: the repulsion sees a link a little early, never
late (``tests/test_hulls.py`` holds that per query, against coal's distance
to the mesh itself). The excess of each named robot's hulls over their meshes
is measured by ``benchmarks/bench_hulls.py``.

Both engines use the same hull: the Pinocchio engine as a ``coal.Convex``
(:func:`coal_convex`), the compiled one through :func:`mobman_pin.geometry.gjk.support`,
which reads a hull packed into one float row (:func:`pack`) and finds the
vertex farthest along a direction by hill-climbing on the hull's edges from
the best of its six axis-extreme vertices: on a convex polytope a vertex that
no neighbour beats is the farthest (the simplex method's argument).

The row (:data:`HEADER` entries, then the vertices, then the edges), all floats:
``[n, reach, e0 .. e5, x_0, y_0, z_0, .., x_{n-1}, .., o_0 .. o_n, nb_0, ..]``:
n the vertex count, reach the largest vertex norm [m], e the axis-extreme
vertices (+x, -x, +y, -y, +z, -z), then the vertices in the geometry's frame
[m], then vertex i's neighbours nb[o_i:o_{i+1}].
"""

from __future__ import annotations

from typing import NamedTuple

import coal
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..exceptions import DescriptionError

#: the entries before a packed hull's vertices
HEADER = 8


class Hull(NamedTuple):
    """A convex hull: its vertices, its triangles (outward) and each vertex's neighbours along the edges."""

    vertices: np.ndarray  #: (n, 3) in the geometry's frame [m]
    triangles: np.ndarray  #: (f, 3) int, indices into vertices, counter-clockwise seen from outside
    neighbours: tuple[np.ndarray, ...]  #: n int arrays


def convex_hull(points: np.ndarray, name: str = "mesh") -> Hull:
    """The convex hull of ``points`` (k, 3) [m].

    Raises:
        DescriptionError: fewer than four points, or all of them in one plane (no hull with a volume).
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    try:
        h = ConvexHull(P)
    except (QhullError, ValueError) as exc:
        raise DescriptionError(f"{name}: its {len(P)} vertices have no convex hull with a volume (flat or too few): {exc}".split("\n")[0]) from None
    index = np.full(len(P), -1, dtype=np.int64)
    index[h.vertices] = np.arange(len(h.vertices))
    V = P[h.vertices]
    tris = index[h.simplices].astype(np.int64)
    centre = V.mean(axis=0)
    # qhull's facets are not oriented: make each face's normal point out
    a, b, c = V[tris[:, 0]], V[tris[:, 1]], V[tris[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) < 0.0
    tris[inward] = tris[inward][:, [0, 2, 1]]
    # each vertex's neighbours along the edges, sorted: the faces' directed edges both ways, once each
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    edges = np.unique(np.concatenate([edges, edges[:, ::-1]]), axis=0)  # sorted by vertex, then neighbour
    starts = np.searchsorted(edges[:, 0], np.arange(len(V) + 1))
    return Hull(V, tris, tuple(edges[starts[i] : starts[i + 1], 1].copy() for i in range(len(V))))


def packed_size(h: Hull) -> int:
    """The length of :func:`pack`'s row for ``h``."""
    return HEADER + 3 * len(h.vertices) + len(h.vertices) + 1 + sum(len(s) for s in h.neighbours)


def pack(h: Hull, width: int | None = None) -> np.ndarray:
    """``h`` as one float row (the module doc's layout), zero-padded to ``width``."""
    V = h.vertices
    n = len(V)
    row = np.zeros(packed_size(h) if width is None else width)
    row[0], row[1] = n, float(np.linalg.norm(V, axis=1).max())
    for k, (axis, sign) in enumerate(((0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1))):
        row[2 + k] = int(np.argmax(sign * V[:, axis]))
    row[HEADER : HEADER + 3 * n] = V.reshape(-1)
    offsets = np.concatenate([[0], np.cumsum([len(s) for s in h.neighbours])])
    o = HEADER + 3 * n
    row[o : o + n + 1] = offsets
    if n:
        row[o + n + 1 : o + n + 1 + offsets[-1]] = np.concatenate(h.neighbours)
    return row


def coal_convex(h: Hull) -> coal.Convex:
    """``h`` as coal's convex shape (the Pinocchio engine's), with the same vertices and triangles."""
    points = coal.StdVec_Vec3s()
    for v in h.vertices:
        points.append(np.asarray(v, dtype=float))
    tris = coal.StdVec_Triangle()
    for a, b, c in h.triangles:
        tris.append(coal.Triangle(int(a), int(b), int(c)))
    return coal.Convex(points, tris)


def mesh_points(geometry: coal.CollisionGeometry) -> np.ndarray | None:
    """The vertices (k, 3) of a coal mesh (a BVH model) in its frame [m], or None for another shape."""
    if not isinstance(geometry, coal.BVHModelBase):
        return None
    return np.array(geometry.vertices(), dtype=float).reshape(-1, 3)


__all__ = ["HEADER", "Hull", "coal_convex", "convex_hull", "mesh_points", "pack", "packed_size"]
