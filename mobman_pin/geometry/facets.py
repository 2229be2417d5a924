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
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf
from .gjk import SPHERE, support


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

__all__ = ["face_distance"]
