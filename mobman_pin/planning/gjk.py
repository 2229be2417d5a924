"""Distances between convex primitives by GJK, written once as plain numba-compatible functions.

The shapes are the ones of the paper robot's URDF and of the scenes'
obstacles: spheres, boxes, cylinders and triangles (a scan is a set of
triangles). A shape is ``(kind, size, R, t)``: :data:`SPHERE` (size[0] the
radius), :data:`BOX` (size the half extents), :data:`CYLINDER` (size[0] the
radius, size[1] the half height, axis along the local z) or :data:`TRIANGLE`
(the three world vertices as the rows of ``R``, ``t`` unused), placed in the
world by the rotation ``R`` and the translation ``t`` [m].

:func:`distance` is Gilbert-Johnson-Keerthi on the Minkowski difference with
Johnson's sub-algorithm in Voronoi-region form (Ericson, *Real-Time Collision
Detection*, 2005, 9.5), spheres as points with a radius. It returns the
distance and the two closest points in the world frame; shapes that touch or
overlap return distance 0 (the caller's collision), never a depth. The
functions are compiled by numba when it is installed (``COMPILED``) and run
as Python otherwise, with the same results.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is optional: without it the same functions run as Python
    import numba as _nb

    _jit = _nb.njit(cache=True)
    COMPILED = True
except ImportError:  # pragma: no cover

    def _jit(f):  # noqa: D103
        return f

    COMPILED = False

SPHERE, BOX, CYLINDER, TRIANGLE = 0, 1, 2, 3

#: relative tolerance on the GJK gap |v|^2 - v.w: the distance is then within GJK_TOLERANCE |v| of the truth
#: (|v| - gap / |v| is a lower bound), 1e-11 m at 1 m
GJK_TOLERANCE = 1e-11
GJK_MAX_ITERATIONS = 200


def _support(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The point of the shape (its core, for a sphere) farthest along the world direction d."""
    out = np.empty(3)
    if kind == TRIANGLE:
        best, k = -np.inf, 0
        for i in range(3):
            s = R[i, 0] * d[0] + R[i, 1] * d[1] + R[i, 2] * d[2]
            if s > best:
                best, k = s, i
        out[0], out[1], out[2] = R[k, 0], R[k, 1], R[k, 2]
        return out
    # the direction in the shape's frame: R^T d
    lx = R[0, 0] * d[0] + R[1, 0] * d[1] + R[2, 0] * d[2]
    ly = R[0, 1] * d[0] + R[1, 1] * d[1] + R[2, 1] * d[2]
    lz = R[0, 2] * d[0] + R[1, 2] * d[1] + R[2, 2] * d[2]
    px = py = pz = 0.0
    if kind == BOX:
        px = size[0] if lx >= 0.0 else -size[0]
        py = size[1] if ly >= 0.0 else -size[1]
        pz = size[2] if lz >= 0.0 else -size[2]
    elif kind == CYLINDER:
        rho = math.sqrt(lx * lx + ly * ly)
        if rho > 0.0:
            px, py = size[0] * lx / rho, size[0] * ly / rho
        pz = size[1] if lz >= 0.0 else -size[1]
    for i in range(3):
        out[i] = R[i, 0] * px + R[i, 1] * py + R[i, 2] * pz + t[i]
    return out


support = _jit(_support)


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


dot = _jit(_dot)


def _closest_segment(a: np.ndarray, b: np.ndarray, lam: np.ndarray) -> int:
    """Barycentrics (into lam) of the point of segment ab closest to the origin; returns the support size."""
    ab = b - a
    denom = dot(ab, ab)
    t = -dot(a, ab) / denom if denom > 0.0 else 0.0
    if t <= 0.0:
        lam[0], lam[1] = 1.0, 0.0
        return 1
    if t >= 1.0:
        lam[0], lam[1] = 0.0, 1.0
        return 2  # b alone: flagged by lam[0] == 0
    lam[0], lam[1] = 1.0 - t, t
    return 2


closest_segment = _jit(_closest_segment)


def _closest_triangle(a: np.ndarray, b: np.ndarray, c: np.ndarray, lam: np.ndarray) -> None:
    """Barycentrics (into lam) of the point of triangle abc closest to the origin (Ericson 5.1.5)."""
    ab, ac = b - a, c - a
    ap = -a
    d1, d2 = dot(ab, ap), dot(ac, ap)
    if d1 <= 0.0 and d2 <= 0.0:
        lam[0], lam[1], lam[2] = 1.0, 0.0, 0.0
        return
    bp = -b
    d3, d4 = dot(ab, bp), dot(ac, bp)
    if d3 >= 0.0 and d4 <= d3:
        lam[0], lam[1], lam[2] = 0.0, 1.0, 0.0
        return
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        lam[0], lam[1], lam[2] = 1.0 - v, v, 0.0
        return
    cp = -c
    d5, d6 = dot(ab, cp), dot(ac, cp)
    if d6 >= 0.0 and d5 <= d6:
        lam[0], lam[1], lam[2] = 0.0, 0.0, 1.0
        return
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        lam[0], lam[1], lam[2] = 1.0 - w, 0.0, w
        return
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        lam[0], lam[1], lam[2] = 0.0, 1.0 - w, w
        return
    denom = 1.0 / (va + vb + vc)
    v, w = vb * denom, vc * denom
    lam[0], lam[1], lam[2] = 1.0 - v - w, v, w


closest_triangle = _jit(_closest_triangle)


def _reduce(W: np.ndarray, A: np.ndarray, B: np.ndarray, n: int, v: np.ndarray) -> int:
    """Replace the simplex W (n points of A - B) by the smallest face holding its point closest to the origin.

    Writes that point into v and returns the new size (0: the origin is inside the tetrahedron).
    """
    lam = np.zeros(4)
    if n == 1:
        lam[0] = 1.0
    elif n == 2:
        closest_segment(W[0], W[1], lam)
    elif n == 3:
        closest_triangle(W[0], W[1], W[2], lam)
    else:
        # the origin is inside unless it lies beyond a face (seen from the opposite vertex)
        best, faces = np.inf, ((0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 3, 1), (1, 2, 3, 0))
        inside = True
        fl = np.zeros(3)
        for f in faces:
            i, j, k, o = f
            nrm = np.cross(W[j] - W[i], W[k] - W[i])
            s_origin, s_other = -dot(nrm, W[i]), dot(nrm, W[o] - W[i])
            flat = abs(s_other) <= 1e-12 * math.sqrt(dot(nrm, nrm)) * (abs(dot(W[o] - W[i], W[o] - W[i])) ** 0.5 + 1e-300)
            if s_origin * s_other >= 0.0 and not flat:
                continue  # the origin is on the inner side of this face
            inside = False
            closest_triangle(W[i], W[j], W[k], fl)
            p = fl[0] * W[i] + fl[1] * W[j] + fl[2] * W[k]
            d2 = dot(p, p)
            if d2 < best:
                best = d2
                lam[:] = 0.0
                lam[i], lam[j], lam[k] = fl[0], fl[1], fl[2]
        if inside:
            return 0
    m = 0
    for i in range(n):
        if lam[i] > 0.0:
            W[m], A[m], B[m], lam[m] = W[i], A[i], B[i], lam[i]
            m += 1
    v[:] = 0.0
    for i in range(m):
        v += lam[i] * W[i]
    return m


reduce_simplex = _jit(_reduce)


def _distance(
    kind_a: int, size_a: np.ndarray, R_a: np.ndarray, t_a: np.ndarray,
    kind_b: int, size_b: np.ndarray, R_b: np.ndarray, t_b: np.ndarray,
) -> tuple[float, np.ndarray, np.ndarray]:  # fmt: skip
    """The distance [m] between shapes a and b, and their closest points (world); 0 when they touch or overlap."""
    W, A, B = np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3))
    v = np.empty(3)
    # start along the offset of the shapes' centres
    ca = (R_a[0] + R_a[1] + R_a[2]) / 3.0 if kind_a == TRIANGLE else t_a.copy()
    cb = (R_b[0] + R_b[1] + R_b[2]) / 3.0 if kind_b == TRIANGLE else t_b.copy()
    d = cb - ca
    if dot(d, d) == 0.0:
        d[0] = 1.0
    A[0] = support(kind_a, size_a, R_a, t_a, d)
    B[0] = support(kind_b, size_b, R_b, t_b, -d)
    W[0] = A[0] - B[0]
    v[:] = W[0]
    n = 1
    touching = False
    for _ in range(GJK_MAX_ITERATIONS):
        vv = dot(v, v)
        if vv <= 1e-28:  # the cores touch (to 1e-14 m)
            touching = True
            break
        a = support(kind_a, size_a, R_a, t_a, -v)
        b = support(kind_b, size_b, R_b, t_b, v)
        w = a - b
        gap = vv - dot(v, w)
        if gap <= GJK_TOLERANCE * vv:
            break  # no support point is nearer: v is the closest point of A - B
        duplicate = False
        for i in range(n):
            e = W[i] - w
            if dot(e, e) <= 1e-30:
                duplicate = True
        if duplicate:
            break  # no progress left in floating point
        W0, A0, B0, v0, n0 = W.copy(), A.copy(), B.copy(), v.copy(), n
        W[n], A[n], B[n] = w, a, b
        n = reduce_simplex(W, A, B, n + 1, v)
        if (n == 0 and dot(v0, w) > 0.0) or (n > 0 and dot(v, v) >= vv):
            # no progress, or an "inside" that cannot be: every point of the last simplex has
            # v.x >= |v|^2 > 0, so the origin is in the new tetrahedron only if v.w <= 0 (a thin
            # tetrahedron's face tests are rounding noise): the last simplex was the answer
            W[:], A[:], B[:], v[:], n = W0, A0, B0, v0, n0
            break
        if n == 0:  # the origin is inside the tetrahedron: the cores overlap
            touching = True
            break
    pa, pb = np.zeros(3), np.zeros(3)
    if touching:
        return 0.0, pa, pb
    # the closest points, from the barycentrics of v in the final simplex
    lam = np.zeros(4)
    if n == 1:
        lam[0] = 1.0
    elif n == 2:
        closest_segment(W[0], W[1], lam)
    else:
        closest_triangle(W[0], W[1], W[2], lam)
    for i in range(n):
        pa += lam[i] * A[i]
        pb += lam[i] * B[i]
    core = math.sqrt(dot(v, v))
    ra = size_a[0] if kind_a == SPHERE else 0.0
    rb = size_b[0] if kind_b == SPHERE else 0.0
    if core <= ra + rb:
        return 0.0, pa, pb
    if ra > 0.0 or rb > 0.0:  # move the core points out to the spheres' surfaces
        u = (pb - pa) / core
        pa = pa + ra * u
        pb = pb - rb * u
    return core - ra - rb, pa, pb


distance = _jit(_distance)
