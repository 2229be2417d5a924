"""Distances between convex primitives by GJK, written once as plain numba-compatible functions.

The shapes are the ones of the robots' URDFs and of the scenes' obstacles:
spheres, boxes, cylinders, convex hulls (a mesh link) and triangles (a scan is
a set of triangles). A shape is ``(kind, size, R, t)``: :data:`SPHERE` (size[0]
the radius), :data:`BOX` (size the half extents), :data:`CYLINDER` (size[0] the
radius, size[1] the half height, axis along the local z), :data:`HULL` (size
the packed hull of :func:`mobman_pin.geometry.hulls.pack`) or :data:`TRIANGLE`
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

from ..jit import COMPILED as COMPILED  # re-exported: whether these functions are compiled
from ..jit import jit, leaf

SPHERE, BOX, CYLINDER, TRIANGLE, HULL = 0, 1, 2, 3, 4
_HULL_HEADER = 8  # mobman_pin.geometry.hulls.HEADER (that module imports scipy and coal; this one only numpy)

#: relative tolerance on the GJK gap |v|^2 - v.w: the distance is then within GJK_TOLERANCE |v| of the truth
#: (|v| - gap / |v| is a lower bound), 1e-11 m at 1 m
GJK_TOLERANCE = 1e-11
GJK_MAX_ITERATIONS = 200
#: a distance below this reads as contact [m]: from a warm start into an overlap, GJK's v shrinks toward the
#: origin and can stop a few 1e-14 m short of it (seen at the first step of a collision)
CONTACT_DISTANCE = 1e-11


def _support(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, dx: float, dy: float, dz: float, out: np.ndarray) -> None:
    """Write into ``out`` the point of the shape (its core, for a sphere) farthest along the world direction d."""
    if kind == TRIANGLE:
        best, k = -np.inf, 0
        for i in range(3):
            s = R[i, 0] * dx + R[i, 1] * dy + R[i, 2] * dz
            if s > best:
                best, k = s, i
        out[0], out[1], out[2] = R[k, 0], R[k, 1], R[k, 2]
        return
    # the direction in the shape's frame: R^T d
    lx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
    ly = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
    lz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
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
    elif kind == HULL:
        px, py, pz = hull_support(size, lx, ly, lz)
    for i in range(3):
        out[i] = R[i, 0] * px + R[i, 1] * py + R[i, 2] * pz + t[i]


def _hull_support(h: np.ndarray, lx: float, ly: float, lz: float) -> tuple[float, float, float]:
    """The vertex of the packed hull ``h`` farthest along the local direction l: hill-climbing on its edges.

    From the best of the six axis-extreme vertices, move to a neighbour while one is strictly farther along l
    (each move raises l.x, so it ends; on a convex polytope it ends at the farthest vertex).
    """
    n = int(h[0])
    V = _HULL_HEADER
    E = V + 3 * n
    best, cur = -np.inf, 0
    for k in range(6):
        i = int(h[2 + k])
        s = h[V + 3 * i] * lx + h[V + 3 * i + 1] * ly + h[V + 3 * i + 2] * lz
        if s > best:
            best, cur = s, i
    moved = True
    while moved:
        moved = False
        for e in range(int(h[E + cur]), int(h[E + cur + 1])):
            j = int(h[E + n + 1 + e])
            s = h[V + 3 * j] * lx + h[V + 3 * j + 1] * ly + h[V + 3 * j + 2] * lz
            if s > best:
                best, cur, moved = s, j, True
    return h[V + 3 * cur], h[V + 3 * cur + 1], h[V + 3 * cur + 2]


hull_support = leaf(_hull_support)
support = leaf(_support)


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


dot = leaf(_dot)


def _closest_segment(W: np.ndarray, i: int, j: int, lam: np.ndarray) -> None:
    """Barycentrics (lam[0], lam[1]) of the point of segment W[i] W[j] closest to the origin."""
    abx, aby, abz = W[j, 0] - W[i, 0], W[j, 1] - W[i, 1], W[j, 2] - W[i, 2]
    denom = abx * abx + aby * aby + abz * abz
    t = -(W[i, 0] * abx + W[i, 1] * aby + W[i, 2] * abz) / denom if denom > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    lam[0], lam[1] = 1.0 - t, t


closest_segment = leaf(_closest_segment)


def _closest_triangle(W: np.ndarray, i: int, j: int, k: int, lam: np.ndarray) -> None:
    """Barycentrics (lam[0:3]) of the point of triangle W[i] W[j] W[k] closest to the origin (Ericson 5.1.5)."""
    ax, ay, az = W[i, 0], W[i, 1], W[i, 2]
    abx, aby, abz = W[j, 0] - ax, W[j, 1] - ay, W[j, 2] - az
    acx, acy, acz = W[k, 0] - ax, W[k, 1] - ay, W[k, 2] - az
    d1 = -(abx * ax + aby * ay + abz * az)
    d2 = -(acx * ax + acy * ay + acz * az)
    if d1 <= 0.0 and d2 <= 0.0:
        lam[0], lam[1], lam[2] = 1.0, 0.0, 0.0
        return
    bx, by, bz = W[j, 0], W[j, 1], W[j, 2]
    d3 = -(abx * bx + aby * by + abz * bz)
    d4 = -(acx * bx + acy * by + acz * bz)
    if d3 >= 0.0 and d4 <= d3:
        lam[0], lam[1], lam[2] = 0.0, 1.0, 0.0
        return
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        lam[0], lam[1], lam[2] = 1.0 - v, v, 0.0
        return
    cx, cy, cz = W[k, 0], W[k, 1], W[k, 2]
    d5 = -(abx * cx + aby * cy + abz * cz)
    d6 = -(acx * cx + acy * cy + acz * cz)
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


closest_triangle = leaf(_closest_triangle)

#: the tetrahedron's faces (i, j, k) and the vertex o opposite each
_FACES = np.array([[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]])


def _reduce(W: np.ndarray, A: np.ndarray, B: np.ndarray, n: int, v: np.ndarray, lam: np.ndarray, fl: np.ndarray) -> int:
    """Replace the simplex W (n points of A - B) by the smallest face holding its point closest to the origin.

    Writes that point into v and returns the new size (0: the origin is inside the tetrahedron).
    ``lam`` (4,) and ``fl`` (3,) are scratch.
    """
    lam[:] = 0.0
    if n == 1:
        lam[0] = 1.0
    elif n == 2:
        closest_segment(W, 0, 1, lam)
    elif n == 3:
        closest_triangle(W, 0, 1, 2, lam)
    else:
        # the origin is inside unless it lies beyond a face (seen from the opposite vertex)
        best = np.inf
        inside = True
        for f in range(4):
            i, j, k, o = _FACES[f, 0], _FACES[f, 1], _FACES[f, 2], _FACES[f, 3]
            ux, uy, uz = W[j, 0] - W[i, 0], W[j, 1] - W[i, 1], W[j, 2] - W[i, 2]
            wx, wy, wz = W[k, 0] - W[i, 0], W[k, 1] - W[i, 1], W[k, 2] - W[i, 2]
            nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
            s_origin = -(nx * W[i, 0] + ny * W[i, 1] + nz * W[i, 2])
            s_other = nx * (W[o, 0] - W[i, 0]) + ny * (W[o, 1] - W[i, 1]) + nz * (W[o, 2] - W[i, 2])
            if s_origin * s_other > 0.0:
                continue  # the origin is on the inner side of this face
            inside = False
            closest_triangle(W, i, j, k, fl)
            px = fl[0] * W[i, 0] + fl[1] * W[j, 0] + fl[2] * W[k, 0]
            py = fl[0] * W[i, 1] + fl[1] * W[j, 1] + fl[2] * W[k, 1]
            pz = fl[0] * W[i, 2] + fl[1] * W[j, 2] + fl[2] * W[k, 2]
            d2 = px * px + py * py + pz * pz
            if d2 < best:
                best = d2
                lam[:] = 0.0
                lam[i], lam[j], lam[k] = fl[0], fl[1], fl[2]
        if inside:
            return 0
    m = 0
    for i in range(n):
        if lam[i] > 0.0:
            for c in range(3):
                W[m, c], A[m, c], B[m, c] = W[i, c], A[i, c], B[i, c]
            lam[m] = lam[i]
            m += 1
    v[:] = 0.0
    for i in range(m):
        for c in range(3):
            v[c] += lam[i] * W[i, c]
    return m


reduce_simplex = leaf(_reduce)


def _workspace() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Scratch for :func:`distance_into`: simplices (6, 4, 3), vectors (4, 3), barycentrics (4,) and (3,)."""
    return np.empty((6, 4, 3)), np.empty((4, 3)), np.empty(4), np.empty(3)


workspace = jit(_workspace)


def _gjk(
    shape_a: tuple, shape_b: tuple, ws: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], pa: np.ndarray, pb: np.ndarray,
    guess: tuple[float, float, float], seed_a: np.ndarray, seed_b: np.ndarray, seeded: bool,
) -> tuple[float, bool]:  # fmt: skip
    """:func:`distance_from`'s GJK: (distance, whether it stopped on the tolerance or a contact).

    :func:`distance_into` warm-started: from the points ``seed_a`` of a and ``seed_b`` of b, or a direction.

    ``seeded``: the first simplex point is seed_a - seed_b, which must be points of the shapes
    (of a sphere's core: its centre); the last step's closest points, carried along with the
    link, are within the square of the step's motion of this step's, and GJK only polishes them.
    Otherwise the first search direction is (gx, gy, gz), from a toward b (zero: the centres'
    offset). The result is the same to the tolerance; only the iterations differ.

    ``shape_a``, ``shape_b``: (kind, size (3,), R (3, 3), t (3,)) as :func:`support` reads them; ``guess``: (gx, gy, gz).
    """
    kind_a, size_a, R_a, t_a = shape_a
    kind_b, size_b, R_b, t_b = shape_b
    gx, gy, gz = guess
    simplex, vectors, lam, fl = ws
    W, A, B, W0, A0, B0 = simplex[0], simplex[1], simplex[2], simplex[3], simplex[4], simplex[5]
    v, v0, a, b = vectors[0], vectors[1], vectors[2], vectors[3]
    v0[0], v0[1], v0[2] = gx, gy, gz
    if seeded:
        for c in range(3):
            a[c], b[c] = seed_a[c], seed_b[c]
    elif gx == 0.0 and gy == 0.0 and gz == 0.0:
        # start along the offset of the shapes' centres
        for c in range(3):
            ca = (R_a[0, c] + R_a[1, c] + R_a[2, c]) / 3.0 if kind_a == TRIANGLE else t_a[c]
            cb = (R_b[0, c] + R_b[1, c] + R_b[2, c]) / 3.0 if kind_b == TRIANGLE else t_b[c]
            v0[c] = cb - ca
    if v0[0] == 0.0 and v0[1] == 0.0 and v0[2] == 0.0:
        v0[0] = 1.0
    if not seeded:
        support(kind_a, size_a, R_a, t_a, v0[0], v0[1], v0[2], a)
        support(kind_b, size_b, R_b, t_b, -v0[0], -v0[1], -v0[2], b)
    for c in range(3):
        A[0, c], B[0, c] = a[c], b[c]
        W[0, c] = v[c] = a[c] - b[c]
    n = 1
    touching = converged = False
    for _ in range(GJK_MAX_ITERATIONS):
        vv = dot(v, v)
        if vv <= 1e-28:  # the cores touch (to 1e-14 m)
            touching = True
            break
        support(kind_a, size_a, R_a, t_a, -v[0], -v[1], -v[2], a)
        support(kind_b, size_b, R_b, t_b, v[0], v[1], v[2], b)
        wx, wy, wz = a[0] - b[0], a[1] - b[1], a[2] - b[2]
        vw = v[0] * wx + v[1] * wy + v[2] * wz
        if vv - vw <= GJK_TOLERANCE * vv:
            converged = True
            break  # no support point is nearer: v is the closest point of A - B
        duplicate = False
        for i in range(n):
            ex, ey, ez = W[i, 0] - wx, W[i, 1] - wy, W[i, 2] - wz
            if ex * ex + ey * ey + ez * ez <= 1e-30:
                duplicate = True
        if duplicate:
            break  # no progress left in floating point
        n0 = n
        for i in range(n):
            for c in range(3):
                W0[i, c], A0[i, c], B0[i, c] = W[i, c], A[i, c], B[i, c]
        for c in range(3):
            v0[c] = v[c]
        W[n, 0], W[n, 1], W[n, 2] = wx, wy, wz
        for c in range(3):
            A[n, c], B[n, c] = a[c], b[c]
        n = reduce_simplex(W, A, B, n + 1, v, lam, fl)
        if (n == 0 and vw > 0.0) or (n > 0 and dot(v, v) >= vv):
            # no progress, or an "inside" that cannot be: every point of the last simplex has
            # v.x >= |v|^2 > 0, so the origin is in the new tetrahedron only if v.w <= 0 (a thin
            # tetrahedron's face tests are rounding noise): the last simplex was the answer
            n = n0
            for i in range(n):
                for c in range(3):
                    W[i, c], A[i, c], B[i, c] = W0[i, c], A0[i, c], B0[i, c]
            for c in range(3):
                v[c] = v0[c]
            break
        if n == 0:  # the origin is inside the tetrahedron: the cores overlap
            touching = True
            break
    pa[:] = 0.0
    pb[:] = 0.0
    if touching:
        return 0.0, True
    # the closest points, from the barycentrics of v in the final simplex
    lam[:] = 0.0
    if n == 1:
        lam[0] = 1.0
    elif n == 2:
        closest_segment(W, 0, 1, lam)
    else:
        closest_triangle(W, 0, 1, 2, lam)
    for i in range(n):
        for c in range(3):
            pa[c] += lam[i] * A[i, c]
            pb[c] += lam[i] * B[i, c]
    core = math.sqrt(dot(v, v))
    ra = size_a[0] if kind_a == SPHERE else 0.0
    rb = size_b[0] if kind_b == SPHERE else 0.0
    if core <= ra + rb + CONTACT_DISTANCE:
        return 0.0, True
    if ra > 0.0 or rb > 0.0:  # move the core points out to the spheres' surfaces
        for c in range(3):
            u = (pb[c] - pa[c]) / core
            pa[c] += ra * u
            pb[c] -= rb * u
    return core - ra - rb, converged


gjk = leaf(_gjk)


def _distance_from(
    shape_a: tuple, shape_b: tuple, ws: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], pa: np.ndarray, pb: np.ndarray,
    guess: tuple[float, float, float], seed_a: np.ndarray, seed_b: np.ndarray, seeded: bool,
) -> float:  # fmt: skip
    """:func:`distance_into` warm-started: from the points ``seed_a`` of a and ``seed_b`` of b, or a direction.

    ``seeded``: the first simplex point is seed_a - seed_b, which must be points of the shapes
    (of a sphere's core: its centre); the last step's closest points, carried along with the
    link, are within the square of the step's motion of this step's, and GJK only polishes them.
    A seeded run that stops short of the tolerance (on its no-progress guard: a flat face against
    a curved one, where |v|^2 cannot improve in floating point) is run again cold, from the
    centres, which stalls nearer the truth (4e-10 m against coal at 1e-14). Otherwise the first search direction is
    ``guess`` = (gx, gy, gz), from a toward b (zero: the centres' offset). The result is the same to the tolerance;
    only the iterations differ. ``shape_a``, ``shape_b``: (kind, size, R, t) as :func:`support` reads them.
    """
    d, converged = gjk(shape_a, shape_b, ws, pa, pb, guess, seed_a, seed_b, seeded)
    if seeded and not converged:
        d, _ = gjk(shape_a, shape_b, ws, pa, pb, (0.0, 0.0, 0.0), seed_a, seed_b, False)
    return d


distance_from = leaf(_distance_from)


def _distance_into(
    kind_a: int, size_a: np.ndarray, R_a: np.ndarray, t_a: np.ndarray,
    kind_b: int, size_b: np.ndarray, R_b: np.ndarray, t_b: np.ndarray,
    ws: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], pa: np.ndarray, pb: np.ndarray,
) -> float:  # fmt: skip
    """:func:`distance` without allocating: the closest points go into ``pa``, ``pb``; ``ws`` from :func:`workspace`."""
    return distance_from((kind_a, size_a, R_a, t_a), (kind_b, size_b, R_b, t_b), ws, pa, pb, (0.0, 0.0, 0.0), pa, pb, False)


distance_into = leaf(_distance_into)


def _distance(
    kind_a: int, size_a: np.ndarray, R_a: np.ndarray, t_a: np.ndarray,
    kind_b: int, size_b: np.ndarray, R_b: np.ndarray, t_b: np.ndarray,
) -> tuple[float, np.ndarray, np.ndarray]:  # fmt: skip
    """The distance [m] between shapes a and b, and their closest points (world); 0 when they touch or overlap."""
    pa, pb = np.zeros(3), np.zeros(3)
    d = distance_into(kind_a, size_a, R_a, t_a, kind_b, size_b, R_b, t_b, workspace(), pa, pb)
    return d, pa, pb


distance = jit(_distance)


def _core_segment(kind: int, size: np.ndarray, R: np.ndarray, t: np.ndarray, seg: np.ndarray) -> None:
    """A segment (seg[0], seg[1], world) and a radius seg[2, 0] [m] such that every point of the shape is that close to it.

    A sphere: its centre and radius; a cylinder: its axis and radius; a box: its longest axis and the
    half diagonal of its cross-section; a hull: its origin and its reach.
    """
    m, h, r = 2, 0.0, size[0]
    if kind == HULL:
        r = size[1]  # every vertex within its reach of the origin: a point and that radius
    elif kind == CYLINDER:
        h = size[1]
    elif kind == BOX:
        m = 0
        for c in range(1, 3):
            if size[c] > size[m]:
                m = c
        h = size[m]
        r2 = 0.0
        for c in range(3):
            if c != m:
                r2 += size[c] * size[c]
        r = math.sqrt(r2)
    for c in range(3):
        seg[0, c] = t[c] - h * R[c, m]
        seg[1, c] = t[c] + h * R[c, m]
    seg[2, 0] = r


core_segment = leaf(_core_segment)


def _point_segment_distance(p: np.ndarray, seg: np.ndarray) -> float:
    """The distance [m] from point p to the segment seg[0] seg[1]."""
    ux, uy, uz = seg[1, 0] - seg[0, 0], seg[1, 1] - seg[0, 1], seg[1, 2] - seg[0, 2]
    wx, wy, wz = p[0] - seg[0, 0], p[1] - seg[0, 1], p[2] - seg[0, 2]
    uu = ux * ux + uy * uy + uz * uz
    s = (wx * ux + wy * uy + wz * uz) / uu if uu > 0.0 else 0.0
    s = min(max(s, 0.0), 1.0)
    dx, dy, dz = wx - s * ux, wy - s * uy, wz - s * uz
    return math.sqrt(dx * dx + dy * dy + dz * dz)


point_segment_distance = leaf(_point_segment_distance)

