"""The link-obstacle pairs of one step, with temporal coherence: plain numba-compatible functions.

:func:`mobman_pin.geometry.gjk.link_obstacle_pairs` bounds each pair by
bounding spheres; along a run a much tighter bound is at hand: a pair's last
exact distance, less how far the link can have moved since. A link's points
move by at most |t' - t| + |R' - R|_F r per step (r: the farthest point of the
shape from its origin, :func:`shape_reach`), and the sums of these steps
since each pair was last computed bound the change of its distance. So a
pair is computed exactly when its bound is below the cutoff (it may push) or
below the smallest exact distance of its obstacle found so far (it may be the
closest), as in the coal path: the pairs within the cutoff and every
obstacle's clearance are exact at every step; only pairs provably farther
than both are skipped, now far more of them.

Scans (TRIANGLE obstacles) are a pair per triangle under the same rule: each
(link, triangle) keeps its last exact distance, the last step's nearest
triangle is computed first (with GJK warm-started along the last closest
points' offset), and a triangle is computed again only when its coherent
bound and its geometric one (its centre's distance to the link's core
segment, less both radii) are both below the nearest distance found. Each
(link, triangle) tries the closed forms of :mod:`.facets` (the face, then a
vertex) before GJK.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import jit, leaf
from .facets import face_distance, vertex_distance
from .gjk import (
    BOX,
    CYLINDER,
    HULL,
    SPHERE,
    TRIANGLE,
    core_segment,
    distance_from,
    distance_into,
    point_segment_distance,
)
from .pillars import cylinder_pillar
from .prisms import prism_distance
from .proximity import ShapeArrays


class LinkPoses(NamedTuple):
    """The links' placements at one step and how far they have moved (:func:`track_links`)."""

    R: np.ndarray  #: (nl, 3, 3) world rotations
    t: np.ndarray  #: (nl, 3) world positions [m]
    center: np.ndarray  #: (nl, 3) the bounding spheres' centres, world [m]
    moved: np.ndarray  #: (nl,) each link's summed motion bound since the run began [m]


class Coherence(NamedTuple):
    """What :func:`coherent_pairs` remembers of each pair from step to step (:func:`new_pair_state`)."""

    last_d: np.ndarray  #: (no, nl) the last exact distance (-inf: none yet) [m]
    last_moved: np.ndarray  #: (no, nl) the link's ``moved`` then [m]
    last_dir: np.ndarray  #: (no, nl, 3) the closest points' offset then (GJK's warm start; zero: none)
    last_local: np.ndarray  #: (no, nl, 3) the link's closest point then, in its frame
    last_pb: np.ndarray  #: (no, nl, 3) the obstacle's closest point then, world (NaN: no seed)
    last_tri: np.ndarray  #: (no, nl) int: the nearest triangle of a scan pair (-1: none)
    last_cert: np.ndarray  #: (no, nl, 9) its last certificate (:func:`scan_behind`)
    tri_last_d: np.ndarray  #: (nl, nt) per (link, triangle): the last exact distance [m]
    tri_last_moved: np.ndarray  #: (nl, nt) the link's ``moved`` then [m]


class FoundPairs(NamedTuple):
    """A step's pairs (the first ``count`` rows, :func:`coherent_pairs`) and every obstacle's clearance."""

    ids: np.ndarray  #: (nl no, 2) int: [obstacle, link]
    dist: np.ndarray  #: (nl no,) [m]
    points: np.ndarray  #: (nl no, 2, 3) the closest points [robot, obstacle], world [m]
    clearance: np.ndarray  #: (no,) [m]


def _shape_reach(kind: int, size: np.ndarray) -> float:
    """The largest distance of a point of the shape from its origin [m]."""
    if kind == SPHERE:
        return size[0]
    if kind == BOX:
        return math.sqrt(size[0] * size[0] + size[1] * size[1] + size[2] * size[2])
    if kind == CYLINDER:
        return math.sqrt(size[0] * size[0] + size[1] * size[1])
    if kind == HULL:
        return size[1]
    return 0.0


shape_reach = leaf(_shape_reach)


def _link_motion(R0: np.ndarray, t0: np.ndarray, R1: np.ndarray, t1: np.ndarray, reach: float) -> float:
    """A bound on how far any point of a shape moves from placement (R0, t0) to (R1, t1) [m]."""
    dt2 = dr2 = 0.0
    for a in range(3):
        e = t1[a] - t0[a]
        dt2 += e * e
        for b in range(3):
            f = R1[a, b] - R0[a, b]
            dr2 += f * f
    return math.sqrt(dt2) + math.sqrt(dr2) * reach


link_motion = leaf(_link_motion)


def _track_links(
    R: np.ndarray, t: np.ndarray, prev_R: np.ndarray, prev_t: np.ndarray, moved: np.ndarray, reach: np.ndarray,
    center_local: np.ndarray, centers: np.ndarray, first: bool,
) -> None:  # fmt: skip
    """A step's bookkeeping of the links' placements (R (nl, 3, 3), t (nl, 3)) for :func:`coherent_pairs`.

    moved (nl,) += :func:`link_motion` since prev (unless ``first``), prev := the placements, and
    centers (nl, 3) := the bounding spheres' centres R c + t (``center_local`` (nl, 3) in each link's frame).
    """
    for i in range(R.shape[0]):
        if not first:
            moved[i] += link_motion(prev_R[i], prev_t[i], R[i], t[i], reach[i])
        for a in range(3):
            centers[i, a] = R[i, a, 0] * center_local[i, 0] + R[i, a, 1] * center_local[i, 1] + R[i, a, 2] * center_local[i, 2] + t[i, a]
            prev_t[i, a] = t[i, a]
            for b in range(3):
                prev_R[i, a, b] = R[i, a, b]


track_links = leaf(_track_links)


def _scan_distance(
    link: tuple, j0: int, j1: int, S: ShapeArrays, moved: float, memo: tuple, ws: tuple, buf: tuple, first: int,
    guess: np.ndarray, cert: np.ndarray,
) -> tuple[float, int]:  # fmt: skip
    """The distance from a shape to the triangles tris[j0:j1] of ``S`` (see the module doc), and the nearest one.

    ``link``: the shape (kind, size (3,), R (3, 3), t (3,)); ``moved``: its summed motion bound [m].
    ``memo``: (tri_last_d, tri_last_moved) (nt,), this link's last exact distance to each triangle
    (-inf: none) and its ``moved`` then, updated here. ``buf``: (seg (3, 3), pa, pb, pj, qj (3,)), the
    closest points out in pa (link) and pb (triangle). ``first`` (-1: none): the triangle to compute
    first, GJK starting along ``guess``; ``cert`` (9,): the pair's last certificate of :func:`scan_behind`.
    """
    kind, size, R, t = link
    tris, tri_center, tri_radius = S.tris, S.tri_center, S.tri_radius
    tri_last_d, tri_last_moved = memo
    seg, pa, pb, pj, qj = buf
    d = np.inf
    best = -1
    if first >= 0:
        d = face_distance(kind, size, R, t, tris[first], pa, pb)
        if d < 0.0:
            d = vertex_distance(kind, size, R, t, tris[first], pa, pb)
        if d < 0.0:
            # (a triangle's size and t are unused: seg[0] stands in for them)
            d = distance_from(link, (TRIANGLE, seg[0], tris[first], seg[0]), ws, pa, pb, (guess[0], guess[1], guess[2]), pa, pb, False)
        tri_last_d[first], tri_last_moved[first] = d, moved
        best = first
        if d > 0.0 and scan_behind(tris, j0, j1, first, pa, pb, cert):
            return d, best
    core_segment(kind, size, R, t, seg)
    for j in range(j0, j1):
        if j == first or tri_last_d[j] - (moved - tri_last_moved[j]) >= d:
            continue  # it was farther than d by more than the link has moved since
        if point_segment_distance(tri_center[j], seg) - seg[2, 0] - tri_radius[j] >= d:
            continue  # its geometric bound: it cannot be nearer
        dj = face_distance(kind, size, R, t, tris[j], pj, qj)
        if dj < 0.0:
            dj = vertex_distance(kind, size, R, t, tris[j], pj, qj)
        if dj < 0.0:
            dj = distance_from(link, (TRIANGLE, seg[0], tris[j], seg[0]), ws, pj, qj, (guess[0], guess[1], guess[2]), pj, qj, False)
        tri_last_d[j], tri_last_moved[j] = dj, moved
        if dj < d:
            d, best = dj, j
            for c in range(3):
                pa[c], pb[c] = pj[c], qj[c]
    return d, best


scan_distance = leaf(_scan_distance)


#: the angle [rad] by which every other vertex of a scan must lie behind the separating plane (:func:`scan_behind`);
#: GJK's closest points fix the separating direction to about 1e-5 rad
BEHIND_ANGLE = 1e-4


def _scan_behind(tris: np.ndarray, j0: int, j1: int, first: int, pa: np.ndarray, pb: np.ndarray, cert: np.ndarray) -> bool:
    """Whether the whole scan tris[j0:j1] lies behind the plane through pb normal to pa - pb (then no triangle is nearer).

    pa, pb: the closest points of a shape and of triangle ``first``. The shape lies beyond the plane
    through pa normal to u = (pa - pb)/|pa - pb| (the separating property of a closest pair); if every
    vertex x of the other triangles lies behind the parallel plane through pb, f(x) = u.(x - pb) +
    BEHIND_ANGLE |x - pb| <= 0, so does every point of the scan (it is in the vertices' convex hull), and
    none is nearer than |pa - pb|. A convex scan (a ball's, a box's) passes whenever the nearest triangle
    has not changed; a flat or wrapping one fails and is searched triangle by triangle.

    ``cert`` (9,) [triangle, u (3), pb (3), mu, E] carries the last pass over the vertices: there every
    f(x) <= -mu and |x - pb| <= E. Since f(x) changes by at most |u - u0| E + (1 + BEHIND_ANGLE) |pb - pb0|,
    the same triangle passes again while that is at most mu, without the pass (along a run, most steps).
    """
    ux, uy, uz = pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]
    n = math.sqrt(ux * ux + uy * uy + uz * uz)
    if n == 0.0:
        return False
    ux, uy, uz = ux / n, uy / n, uz / n
    if cert[0] == first:
        du = math.sqrt((ux - cert[1]) ** 2 + (uy - cert[2]) ** 2 + (uz - cert[3]) ** 2)
        dp = math.sqrt((pb[0] - cert[4]) ** 2 + (pb[1] - cert[5]) ** 2 + (pb[2] - cert[6]) ** 2)
        if du * cert[8] + (1.0 + BEHIND_ANGLE) * dp <= cert[7]:
            return True
    mu, far = np.inf, 0.0
    for j in range(j0, j1):
        if j == first:
            continue
        for r in range(3):
            ex, ey, ez = tris[j, r, 0] - pb[0], tris[j, r, 1] - pb[1], tris[j, r, 2] - pb[2]
            if is_vertex(tris, first, tris[j, r]):
                continue  # a vertex shared with the first triangle: on the plane, and harmless
            e = math.sqrt(ex * ex + ey * ey + ez * ez)
            f = ux * ex + uy * ey + uz * ez + BEHIND_ANGLE * e
            if f > 0.0:
                cert[0] = -1.0
                return False
            mu, far = min(mu, -f), max(far, e)
    cert[0], cert[1], cert[2], cert[3], cert[4], cert[5], cert[6], cert[7], cert[8] = first, ux, uy, uz, pb[0], pb[1], pb[2], mu, far
    return True


def _is_vertex(tris: np.ndarray, j: int, x: np.ndarray) -> bool:
    """Whether x is one of triangle j's vertices (exactly: shared vertices are the same numbers)."""
    for r in range(3):
        if tris[j, r, 0] == x[0] and tris[j, r, 1] == x[1] and tris[j, r, 2] == x[2]:
            return True
    return False


is_vertex = leaf(_is_vertex)
scan_behind = leaf(_scan_behind)


def _coherent_pairs(
    S: ShapeArrays, poses: LinkPoses, cutoff: float, co: Coherence, found: FoundPairs, ws: tuple, scratch: tuple
) -> int:
    """The pairs of one step (see the module doc) into ``found``; returns their count.

    ``S``: the shapes; ``poses``: the links' placements this step and their summed motion bounds since the run
    began (:func:`track_links`); ``cutoff`` [m]: pairs nearer are computed exactly (and every obstacle's
    nearest); ``co``: the pairs' coherence (:class:`Coherence`, updated); ``scratch``: :func:`new_pair_scratch`.
    """
    link_kind, link_size, link_radius = S.link_kind, S.link_size, S.link_radius
    obs_kind, obs_size, obs_R, obs_t, obs_center, obs_radius, tri_start = S.obs_kind, S.obs_size, S.obs_R, S.obs_t, S.obs_center, S.obs_radius, S.tri_start
    link_R, link_t, link_center, moved = poses
    last_d, last_moved, last_dir, last_local, last_pb, last_tri, last_cert, tri_last_d, tri_last_moved = co
    index, dist, points, clearance = found
    nl, no = link_kind.shape[0], obs_kind.shape[0]
    points7, lower, order, seg, prism_scratch = scratch
    pa, pb, pj, qj = points7[1], points7[2], points7[3], points7[4]
    count = 0
    for k in range(no):
        for i in range(nl):
            e0 = link_center[i, 0] - obs_center[k, 0]
            e1 = link_center[i, 1] - obs_center[k, 1]
            e2 = link_center[i, 2] - obs_center[k, 2]
            lb = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - link_radius[i] - obs_radius[k]
            coherent = last_d[k, i] - (moved[i] - last_moved[k, i])
            lower[i] = coherent if coherent > lb else lb
            # insertion sort of the links by their bound (a handful of links)
            m = i
            while m > 0 and lower[order[m - 1]] > lower[i]:
                order[m] = order[m - 1]
                m -= 1
            order[m] = i
        best = np.inf
        for m in range(nl):
            i = order[m]
            lb = lower[i]
            if lb >= cutoff and lb >= best:
                break  # sorted: every remaining pair is farther than both
            if obs_kind[k] == TRIANGLE:
                d, last_tri[k, i] = scan_distance((link_kind[i], link_size[i], link_R[i], link_t[i]), tri_start[k], tri_start[k + 1], S,
                                                  moved[i], (tri_last_d[i], tri_last_moved[i]), ws, (seg, pa, pb, pj, qj),
                                                  last_tri[k, i], last_dir[k, i], last_cert[k, i])  # fmt: skip
            else:
                d = prism_distance(link_kind[i], link_size[i], link_R[i], link_t[i], obs_kind[k], obs_size[k], obs_R[k], obs_t[k],
                                   pa, pb, prism_scratch)  # fmt: skip
            seeds = obs_kind[k] != TRIANGLE and d < 0.0  # GJK's and the pillar form's points are of the shapes; a prism pair's not all
            if d < 0.0:  # not two vertical prisms: a cylinder beside a pillar?
                d = cylinder_pillar(link_kind[i], link_size[i], link_R[i], link_t[i], obs_kind[k], obs_size[k], obs_R[k], obs_t[k],
                                    pa, pb, prism_scratch[0])  # fmt: skip
            if d < 0.0:  # none of the closed forms: GJK
                g = last_dir[k, i]
                seeded = last_d[k, i] > 0.0 and link_kind[i] != SPHERE and obs_kind[k] != SPHERE and not math.isnan(last_pb[k, i, 0])
                if seeded:
                    # the last closest points: the link's carried along with it (a point of the link still), the obstacle's as is
                    for c in range(3):
                        pj[c] = link_R[i, c, 0] * last_local[k, i, 0] + link_R[i, c, 1] * last_local[k, i, 1] \
                            + link_R[i, c, 2] * last_local[k, i, 2] + link_t[i, c]  # fmt: skip
                        qj[c] = last_pb[k, i, c]
                d = distance_from((link_kind[i], link_size[i], link_R[i], link_t[i]), (obs_kind[k], obs_size[k], obs_R[k], obs_t[k]), ws,
                                  pa, pb, (g[0], g[1], g[2]), pj, qj, seeded)  # fmt: skip
            if seeds:
                for c in range(3):  # the closest points: the next step's GJK seed
                    last_pb[k, i, c] = pb[c]
                    last_local[k, i, c] = link_R[i, 0, c] * (pa[0] - link_t[i, 0]) + link_R[i, 1, c] * (pa[1] - link_t[i, 1]) \
                        + link_R[i, 2, c] * (pa[2] - link_t[i, 2])  # fmt: skip
            elif obs_kind[k] != TRIANGLE:
                last_pb[k, i, 0] = np.nan  # no seed from a prism pair's points
            last_d[k, i], last_moved[k, i] = d, moved[i]
            for c in range(3):
                last_dir[k, i, c] = pb[c] - pa[c]
            if d < best:
                best = d
            index[count, 0], index[count, 1] = k, i
            dist[count] = d
            for c in range(3):
                points[count, 0, c], points[count, 1, c] = pa[c], pb[c]
            count += 1
        clearance[k] = best
    return count


coherent_pairs = leaf(_coherent_pairs)


def _new_pair_scratch(nl: int) -> tuple:
    """:func:`coherent_pairs`' scratch for nl links: points (7, 3), the links' bounds (nl,) and order (nl,), a segment (3, 3), prisms (2, 9)."""
    return np.empty((7, 3)), np.empty(nl), np.empty(nl, dtype=np.int64), np.empty((3, 3)), np.empty((2, 9))


new_pair_scratch = jit(_new_pair_scratch)


def _new_pair_state(no: int, nl: int, nt: int) -> Coherence:
    """:func:`coherent_pairs`' state at a run's start: nothing computed yet."""
    return Coherence(
        np.full((no, nl), -np.inf), np.zeros((no, nl)), np.zeros((no, nl, 3)), np.zeros((no, nl, 3)), np.zeros((no, nl, 3)),
        np.full((no, nl), -1, dtype=np.int64), np.full((no, nl, 9), -1.0), np.full((nl, nt), -np.inf), np.zeros((nl, nt)),
    )  # fmt: skip


new_pair_state = jit(_new_pair_state)


def _new_found_pairs(nl: int, no: int) -> FoundPairs:
    """Room for a step's pairs of nl links and no obstacles, the clearances at +inf."""
    return FoundPairs(np.empty((nl * no, 2), dtype=np.int64), np.empty(nl * no), np.empty((nl * no, 2, 3)), np.full(no, np.inf))


new_found_pairs = jit(_new_found_pairs)


def _point_distance(
    p: tuple[float, float, float], radius: float, k: int, S: ShapeArrays, ws: tuple, scratch: np.ndarray
) -> tuple[float, float, float, float]:
    """The distance from a ball (centre p (3,) [m], ``radius``; 0: the point) to obstacle k of ``S``, and the unit normal away from it.

    :meth:`mobman_pin.geometry.obstacles.Obstacle.distance_to_point` and its gradient, for the paper's repulsion.
    """
    px, py, pz = p
    obs_kind, obs_size, obs_R, obs_t, tri_start, tris = S.obs_kind, S.obs_size, S.obs_R, S.obs_t, S.tri_start, S.tris
    size, R, t = scratch[5], np.empty((3, 3)), scratch[6]
    size[0], size[1], size[2] = radius, 0.0, 0.0
    t[0], t[1], t[2] = px, py, pz
    for a in range(3):
        for b in range(3):
            R[a, b] = 1.0 if a == b else 0.0
    pa, pb = scratch[1], scratch[2]
    if obs_kind[k] == TRIANGLE:
        seg = np.empty((3, 3))
        nt = tris.shape[0]
        d, _ = scan_distance((SPHERE, size, R, t), tri_start[k], tri_start[k + 1], S, 0.0, (np.full(nt, -np.inf), np.zeros(nt)), ws,
                             (seg, pa, pb, scratch[3], scratch[4]), -1, t * 0.0, np.full(9, -1.0))  # fmt: skip
    else:
        d = distance_into(SPHERE, size, R, t, obs_kind[k], obs_size[k], obs_R[k], obs_t[k], ws, pa, pb)
    ex, ey, ez = pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]
    n = math.sqrt(ex * ex + ey * ey + ez * ez)
    if n == 0.0:
        return d, 0.0, 0.0, 0.0
    return d, ex / n, ey / n, ez / n


point_distance = jit(_point_distance)

__all__ = ["Coherence", "FoundPairs", "LinkPoses", "new_found_pairs", "coherent_pairs", "link_motion", "track_links", "new_pair_scratch", "new_pair_state", "point_distance", "shape_reach"]
