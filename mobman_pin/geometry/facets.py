"""A shape against a triangle's face: the support plane's closed form.

A scan's triangles are small and the links are curved, so a link's closest
point is mostly on a triangle's face, not its edges, and GJK converges to it
only linearly (about ten iterations per call). For a convex shape A wholly on
one side of the triangle's plane, with unit normal n toward A, the point s of
A lowest along n (its support point in -n) bounds every distance to the
plane, and so to the triangle:

    dist(A, T) >= dist(A, plane) = n.(s - v0),

with equality when the foot of s on the plane lies in the triangle. Then s and
its foot are the closest points. Otherwise (the foot outside, A across the
plane, or a degenerate triangle) the caller runs GJK. Where A's lowest points
are not unique (a face or a cylinder's side parallel to the plane) the support
point is one of them; if its foot is outside the triangle, GJK decides.

Near a scan's corners the closest point of the triangle is mostly a vertex
(two thirds of the paper run's scan pairs; the rest are on an edge), where
the face's form fails. :func:`vertex_distance` takes a vertex v, the point a
of a box, cylinder or sphere nearest to v (a closed form), and accepts the
pair when v is also the triangle's point nearest to a (a in v's Voronoi
region: (a - v).(w - v) <= 0 for both other vertices w). Then a - v is normal
to each set at its point, the optimality condition of the convex problem,
and |a - v| is the distance.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf
from .gjk import BOX, CYLINDER, SPHERE, support


def _face_distance(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, tri: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> float:
    """The distance [m] from the shape (kind, size, R, t) to the triangle ``tri`` (3, 3), or -1.

    ``tri``'s rows are its vertices. The distance when the closest point is on the face (the closest
    points into pa, pb); -1 otherwise (see the module doc).
    """
    ax, ay, az = tri[1, 0] - tri[0, 0], tri[1, 1] - tri[0, 1], tri[1, 2] - tri[0, 2]
    bx, by, bz = tri[2, 0] - tri[0, 0], tri[2, 1] - tri[0, 1], tri[2, 2] - tri[0, 2]
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx  # the winding's normal, not unit
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if norm == 0.0:
        return -1.0
    ux, uy, uz = nx / norm, ny / norm, nz / norm
    if ux * (t[0] - tri[0, 0]) + uy * (t[1] - tri[0, 1]) + uz * (t[2] - tri[0, 2]) < 0.0:
        ux, uy, uz = -ux, -uy, -uz  # toward the shape's origin
    support(kind, size, R, t, -ux, -uy, -uz, pa)  # a sphere's: its centre (gjk's convention)
    h = ux * (pa[0] - tri[0, 0]) + uy * (pa[1] - tri[0, 1]) + uz * (pa[2] - tri[0, 2])
    radius = size[0] if kind == SPHERE else 0.0
    if not h - radius > 0.0:
        return -1.0  # the shape reaches the plane
    fx, fy, fz = pa[0] - h * ux, pa[1] - h * uy, pa[2] - h * uz
    # the foot within the triangle: on the inner side of each edge (in the winding's orientation)
    for i in range(3):
        j = (i + 1) % 3
        ex, ey, ez = tri[j, 0] - tri[i, 0], tri[j, 1] - tri[i, 1], tri[j, 2] - tri[i, 2]
        gx, gy, gz = fx - tri[i, 0], fy - tri[i, 1], fz - tri[i, 2]
        if nx * (ey * gz - ez * gy) + ny * (ez * gx - ex * gz) + nz * (ex * gy - ey * gx) < 0.0:
            return -1.0
    pa[0], pa[1], pa[2] = pa[0] - radius * ux, pa[1] - radius * uy, pa[2] - radius * uz
    pb[0], pb[1], pb[2] = fx, fy, fz
    return h - radius


face_distance = leaf(_face_distance)

def _nearest_point(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, x: np.ndarray, out: np.ndarray) -> float:
    """The point of a box, cylinder or sphere (:mod:`.gjk`'s shapes) nearest to x (3,), into out; its distance [m], or -1.

    -1: x within the shape (contact: the caller's GJK decides) or another kind.
    """
    wx, wy, wz = x[0] - t[0], x[1] - t[1], x[2] - t[2]
    if kind == SPHERE:
        n = math.sqrt(wx * wx + wy * wy + wz * wz)
        if not n > size[0]:
            return -1.0
        k = size[0] / n
        out[0], out[1], out[2] = t[0] + k * wx, t[1] + k * wy, t[2] + k * wz
        return n - size[0]
    if kind != BOX and kind != CYLINDER:
        return -1.0
    # x in the shape's frame: R^T (x - t)
    lx = R[0, 0] * wx + R[1, 0] * wy + R[2, 0] * wz
    ly = R[0, 1] * wx + R[1, 1] * wy + R[2, 1] * wz
    lz = R[0, 2] * wx + R[1, 2] * wy + R[2, 2] * wz
    if kind == BOX:
        cx, cy, cz = min(max(lx, -size[0]), size[0]), min(max(ly, -size[1]), size[1]), min(max(lz, -size[2]), size[2])
    else:
        rho = math.sqrt(lx * lx + ly * ly)
        k = size[0] / rho if rho > size[0] else 1.0
        cx, cy, cz = k * lx, k * ly, min(max(lz, -size[1]), size[1])
    if cx == lx and cy == ly and cz == lz:
        return -1.0  # x is within the shape
    for i in range(3):
        out[i] = R[i, 0] * cx + R[i, 1] * cy + R[i, 2] * cz + t[i]
    ex, ey, ez = x[0] - out[0], x[1] - out[1], x[2] - out[2]
    return math.sqrt(ex * ex + ey * ey + ez * ez)


nearest_point = leaf(_nearest_point)


def _vertex_distance(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, tri: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> float:
    """The distance [m] from a box, cylinder or sphere to the triangle ``tri`` (3, 3) when its closest point is a vertex, or -1.

    The closest points into pa (the shape's) and pb (the vertex); -1 when no vertex passes the test of the module
    doc (the closest point is on an edge or the face, or the shape reaches a vertex) or for another kind.
    """
    for i in range(3):
        d = nearest_point(kind, size, R, t, tri[i], pa)
        if d < 0.0:
            continue
        inside = True
        for j in range(3):
            if j != i and (pa[0] - tri[i, 0]) * (tri[j, 0] - tri[i, 0]) + (pa[1] - tri[i, 1]) * (tri[j, 1] - tri[i, 1]) \
                    + (pa[2] - tri[i, 2]) * (tri[j, 2] - tri[i, 2]) > 0.0:  # fmt: skip
                inside = False
        if inside:
            pb[0], pb[1], pb[2] = tri[i, 0], tri[i, 1], tri[i, 2]
            return d
    return -1.0


vertex_distance = leaf(_vertex_distance)

__all__ = ["face_distance", "nearest_point", "vertex_distance"]
