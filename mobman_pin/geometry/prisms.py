"""Closed-form distances between vertical prisms: upright cylinders and boxes with a vertical axis.

A mobile manipulator's platform is a box that only yaws, its first link and
the scenes' pillars are upright cylinders, the scenes' boxes only yaw: each
is a 2-D shape (a disk or a rectangle) times a height interval. For two such
prisms the distance separates exactly,

    d^2 = d_xy(S_a, S_b)^2 + d_z(I_a, I_b)^2,

and each part is a closed form: disk-disk, disk-rectangle (a clamp in the
rectangle's frame), rectangle-rectangle (overlap by separating axes, else the
nearest of the eight vertex-to-rectangle distances). This is also the case
GJK handles worst: a flat face parallel to a cylinder's axis has a whole
segment of closest points, GJK's simplex degenerates, and its |v|^2 stops
improving in floating point 1e-8 m short of the distance (coal's too, at its
1e-10 tolerance: ``tests/test_pairs.py``).

Where the closest points are not unique (height intervals that overlap) both
take the middle of the overlap: the force is horizontal there, and for the
shapes above (on joints with vertical axes) the height of its point does not
enter the torques.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf
from .gjk import BOX, CYLINDER

#: how close to vertical (|cos| to 1) a prism's axis must be: the shape is then treated as exactly upright
VERTICAL = 1e-12
DISK, RECT = 0, 1


def _as_prism(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, out: np.ndarray) -> bool:
    """The shape as a vertical prism into ``out`` (9,): [DISK or RECT, cx, cy, r or hx, hy, ux, uy, z0, z1]; False if it is not one.

    A rectangle's half sizes (hx, hy) lie along the horizontal unit u = (ux, uy) and z x u.
    """
    out[1], out[2] = t[0], t[1]
    if kind == CYLINDER:
        if abs(R[2, 2]) < 1.0 - VERTICAL:
            return False
        out[0], out[3], out[4], out[5], out[6] = DISK, size[0], 0.0, 1.0, 0.0
        h = size[1]
    elif kind == BOX:
        c = -1
        for k in range(3):
            if abs(R[2, k]) >= 1.0 - VERTICAL:
                c = k
        if c < 0:
            return False
        a, b = (c + 1) % 3, (c + 2) % 3
        ux, uy = R[0, a], R[1, a]
        n = math.hypot(ux, uy)
        out[0], out[3], out[4], out[5], out[6] = RECT, size[a], size[b], ux / n, uy / n
        h = size[c]
    else:
        return False
    out[7], out[8] = t[2] - h, t[2] + h
    return True


as_prism = leaf(_as_prism)


def _point_rect(px: float, py: float, P: np.ndarray) -> tuple[float, float, float]:
    """The distance from (px, py) to the rectangle P (an :func:`as_prism` row) and its nearest point."""
    ux, uy = P[5], P[6]
    ex, ey = px - P[1], py - P[2]
    lx, ly = ex * ux + ey * uy, -ex * uy + ey * ux
    cx, cy = min(max(lx, -P[3]), P[3]), min(max(ly, -P[4]), P[4])
    qx, qy = P[1] + cx * ux - cy * uy, P[2] + cx * uy + cy * ux
    return math.hypot(px - qx, py - qy), qx, qy


point_rect = leaf(_point_rect)


def _rects_overlap(A: np.ndarray, B: np.ndarray) -> bool:
    """Whether two rectangles overlap (separating axes: the four edge normals)."""
    for P, Q in ((A, B), (B, A)):
        for axis in range(2):
            nx, ny = (P[5], P[6]) if axis == 0 else (-P[6], P[5])
            half_p = P[3] if axis == 0 else P[4]
            # Q's half extent along n
            half_q = Q[3] * abs(nx * Q[5] + ny * Q[6]) + Q[4] * abs(-nx * Q[6] + ny * Q[5])
            if abs((Q[1] - P[1]) * nx + (Q[2] - P[2]) * ny) > half_p + half_q:
                return False
    return True


rects_overlap = leaf(_rects_overlap)


def _xy_distance(A: np.ndarray, B: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> float:
    """The 2-D distance between prisms A and B's sections, closest points into pa[:2], pb[:2] (0 and no points: overlap)."""
    if A[0] == DISK and B[0] == DISK:
        ex, ey = B[1] - A[1], B[2] - A[2]
        n = math.hypot(ex, ey)
        d = n - A[3] - B[3]
        if d <= 0.0 or n == 0.0:
            return 0.0
        pa[0], pa[1] = A[1] + A[3] * ex / n, A[2] + A[3] * ey / n
        pb[0], pb[1] = B[1] - B[3] * ex / n, B[2] - B[3] * ey / n
        return d
    if A[0] == DISK or B[0] == DISK:
        disk_a = A[0] == DISK
        D, P = (A, B) if disk_a else (B, A)
        d0, qx, qy = point_rect(D[1], D[2], P)
        if d0 <= D[3]:
            return 0.0
        sx, sy = D[1] + D[3] * (qx - D[1]) / d0, D[2] + D[3] * (qy - D[2]) / d0
        if disk_a:
            pa[0], pa[1], pb[0], pb[1] = sx, sy, qx, qy
        else:
            pa[0], pa[1], pb[0], pb[1] = qx, qy, sx, sy
        return d0 - D[3]
    if rects_overlap(A, B):
        return 0.0
    best = np.inf
    for which in range(2):
        P, Q = (A, B) if which == 0 else (B, A)
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                vx = P[1] + sx * P[3] * P[5] - sy * P[4] * P[6]
                vy = P[2] + sx * P[3] * P[6] + sy * P[4] * P[5]
                d, qx, qy = point_rect(vx, vy, Q)
                if d < best:
                    best = d
                    if which == 0:
                        pa[0], pa[1], pb[0], pb[1] = vx, vy, qx, qy
                    else:
                        pa[0], pa[1], pb[0], pb[1] = qx, qy, vx, vy
    return best


xy_distance = leaf(_xy_distance)


def _in_section(P: np.ndarray, x: float, y: float) -> bool:
    """Whether (x, y) is in prism P's section (to 1e-12 m)."""
    if P[0] == DISK:
        return math.hypot(x - P[1], y - P[2]) <= P[3] + 1e-12
    return point_rect(x, y, P)[0] <= 1e-12


in_section = leaf(_in_section)


def _rect_vertex(P: np.ndarray, m: int) -> tuple[float, float]:
    """Vertex m (0-3, counter-clockwise from (-hx, -hy)) of the rectangle prism P (:func:`as_prism`)."""
    sx = -1.0 if m == 0 or m == 3 else 1.0
    sy = -1.0 if m < 2 else 1.0
    return P[1] + sx * P[3] * P[5] - sy * P[4] * P[6], P[2] + sx * P[3] * P[6] + sy * P[4] * P[5]


rect_vertex = leaf(_rect_vertex)


def _overlap_point(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """A point of both sections of two overlapping prisms.

    A disk's point nearest the other's centre (or section) lies in both; for two rectangles, a
    vertex of one inside the other, else a crossing of their edges.
    """
    if A[0] == DISK and B[0] == DISK:
        ex, ey = B[1] - A[1], B[2] - A[2]
        n = math.hypot(ex, ey)
        f = min(1.0, A[3] / n) if n > 0.0 else 0.0
        return A[1] + f * ex, A[2] + f * ey
    if B[0] == DISK:
        _, qx, qy = point_rect(B[1], B[2], A)
        return qx, qy
    if A[0] == DISK:
        _, qx, qy = point_rect(A[1], A[2], B)
        return qx, qy
    for w in range(2):
        for m in range(4):
            x, y = rect_vertex(A if w == 0 else B, m)
            if in_section(B if w == 0 else A, x, y):
                return x, y
    for i in range(4):  # no vertex inside the other: two edges cross
        ax, ay = rect_vertex(A, i)
        bx, by = rect_vertex(A, (i + 1) % 4)
        for j in range(4):
            cx, cy = rect_vertex(B, j)
            dx, dy = rect_vertex(B, (j + 1) % 4)
            den = (bx - ax) * (dy - cy) - (by - ay) * (dx - cx)
            if den == 0.0:
                continue
            s = ((cx - ax) * (dy - cy) - (cy - ay) * (dx - cx)) / den
            r = ((cx - ax) * (by - ay) - (cy - ay) * (bx - ax)) / den
            if 0.0 <= s <= 1.0 and 0.0 <= r <= 1.0:
                return ax + s * (bx - ax), ay + s * (by - ay)
    return A[1], A[2]  # not reached for overlapping rectangles


overlap_point = leaf(_overlap_point)


def _prism_distance(
    kind_a: int, size_a: np.ndarray, R_a: np.ndarray, t_a: np.ndarray,
    kind_b: int, size_b: np.ndarray, R_b: np.ndarray, t_b: np.ndarray,
    pa: np.ndarray, pb: np.ndarray, scratch: np.ndarray,
) -> float:  # fmt: skip
    """The distance [m] between shapes a and b if both are vertical prisms (closest points into pa, pb), else -1.

    0 when they touch or overlap. ``scratch``: (2, 9).
    """
    A, B = scratch[0], scratch[1]
    if not (as_prism(kind_a, size_a, R_a, t_a, A) and as_prism(kind_b, size_b, R_b, t_b, B)):
        return -1.0
    dxy = xy_distance(A, B, pa, pb)
    lo, hi = max(A[7], B[7]), min(A[8], B[8])
    if lo <= hi:
        dz, za, zb = 0.0, 0.5 * (lo + hi), 0.5 * (lo + hi)
    elif A[8] < B[7]:
        dz, za, zb = B[7] - A[8], A[8], B[7]
    else:
        dz, za, zb = A[7] - B[8], A[7], B[8]
    if dxy == 0.0:
        if dz == 0.0:
            return 0.0
        # the sections overlap: the closest points are one above the other, over any point of both sections
        cx, cy = overlap_point(A, B)
        pa[0] = pb[0] = cx
        pa[1] = pb[1] = cy
    pa[2], pb[2] = za, zb
    return math.sqrt(dxy * dxy + dz * dz)


prism_distance = leaf(_prism_distance)

__all__ = ["DISK", "RECT", "VERTICAL", "as_prism", "prism_distance", "xy_distance"]
