"""Every link-obstacle pair by the package's GJK, without coherence: the compiled check of coal's pairs (test_gjk).

The compiled engine computes its pairs with temporal coherence
(:func:`mobman_pin.geometry.pairs.coherent_pairs`); this is the plain search
that :meth:`mobman_pin.geometry.RobotProximity.pairs` does with coal, over the
same shapes (:meth:`~mobman_pin.geometry.RobotProximity.shape_arrays`), so that
the package's GJK can be held to coal query by query.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from mobman_pin.geometry import RobotProximity
from mobman_pin.geometry.gjk import (
    TRIANGLE,
    core_segment,
    distance_into,
    dot,
    point_segment_distance,
    workspace,
)
from mobman_pin.geometry.proximity import Pair
from mobman_pin.jit import jit


def _link_obstacle_pairs(
    link_kind: np.ndarray, link_size: np.ndarray, link_R: np.ndarray, link_t: np.ndarray, link_radius: np.ndarray,
    link_center: np.ndarray, obs_kind: np.ndarray, obs_size: np.ndarray, obs_R: np.ndarray, obs_t: np.ndarray,
    obs_center: np.ndarray, obs_radius: np.ndarray, tri_start: np.ndarray, tris: np.ndarray, tri_center: np.ndarray,
    tri_radius: np.ndarray, cutoff: float,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Every (link, obstacle) pair within ``cutoff`` [m] or closest to its obstacle, as coal's path computes them.

    Links: ``nl`` shapes at world placements (``link_R`` (nl, 3, 3), ``link_t`` (nl, 3)), each with a bounding
    sphere (world centre ``link_center``, ``link_radius``). Obstacles: ``no`` shapes with bounding spheres; an
    obstacle of kind TRIANGLE is the triangle mesh ``tris[tri_start[k]:tri_start[k + 1]]`` (rows: vertices),
    each triangle with its bounding sphere. Per obstacle the links are taken in order of their lower bound
    (centre distance minus both radii) until it exceeds both the cutoff and the smallest distance found.

    Returns (count, index (count, 2) [obstacle, link], distance (count,), points (count, 2, 3) [robot, obstacle]).
    """
    nl, no = link_kind.shape[0], obs_kind.shape[0]
    index = np.empty((nl * no, 2), dtype=np.int64)
    dist = np.empty(nl * no)
    points = np.empty((nl * no, 2, 3))
    count = 0
    lower = np.empty(nl)
    zero = np.zeros(3)
    ws = workspace()
    pj, qj = np.empty(3), np.empty(3)
    seg = np.empty((3, 3))
    for k in range(no):
        for i in range(nl):
            e = link_center[i] - obs_center[k]
            lower[i] = math.sqrt(dot(e, e)) - link_radius[i] - obs_radius[k]
        order = np.argsort(lower)
        best = np.inf
        for i in order:
            lb = lower[i]
            if lb >= cutoff and lb >= best:
                break  # sorted: every remaining pair is farther than both
            if obs_kind[k] == TRIANGLE:
                # the mesh's triangles nearest first, until none can be nearer: a triangle's bound is the
                # distance from the link's core segment to its bounding sphere, less the core's radius
                d, pa, pb = np.inf, np.zeros(3), np.zeros(3)
                j0, j1 = tri_start[k], tri_start[k + 1]
                tri_lower = np.empty(j1 - j0)
                core_segment(link_kind[i], link_size[i], link_R[i], link_t[i], seg)
                for j in range(j0, j1):
                    tri_lower[j - j0] = point_segment_distance(tri_center[j], seg) - seg[2, 0] - tri_radius[j]
                for jj in np.argsort(tri_lower):
                    if tri_lower[jj] >= d:
                        break
                    j = j0 + jj
                    dj = distance_into(link_kind[i], link_size[i], link_R[i], link_t[i], TRIANGLE, zero, tris[j], zero, ws, pj, qj)
                    if dj < d:
                        d = dj
                        pa[:] = pj
                        pb[:] = qj
            else:
                pa, pb = np.zeros(3), np.zeros(3)
                d = distance_into(link_kind[i], link_size[i], link_R[i], link_t[i], obs_kind[k], obs_size[k], obs_R[k], obs_t[k], ws, pa, pb)
            if d < best:
                best = d
            index[count, 0], index[count, 1] = k, i
            dist[count] = d
            points[count, 0], points[count, 1] = pa, pb
            count += 1
    return count, index, dist, points


link_obstacle_pairs = jit(_link_obstacle_pairs)


def compiled_pairs(prox: RobotProximity, q: np.ndarray, cutoff: float = np.inf) -> list[Pair]:
    """:meth:`RobotProximity.pairs` at q, by :func:`link_obstacle_pairs` over its shape arrays."""
    robot = prox.robot
    pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(q))
    pin.updateGeometryPlacements(robot.model, robot.data, prox.geom_model, prox.geom_data)
    S = prox.shape_arrays()
    link_R = np.array([M.rotation for M in prox.geom_data.oMg])
    link_t = np.array([M.translation for M in prox.geom_data.oMg])
    centers = np.einsum("nij,nj->ni", link_R, S.link_center) + link_t
    n, index, dist, points = link_obstacle_pairs(
        S.link_kind, S.link_size, link_R, link_t, S.link_radius, centers, S.obs_kind, S.obs_size, S.obs_R, S.obs_t,
        S.obs_center, S.obs_radius, S.tri_start, S.tris, S.tri_center, S.tri_radius, float(cutoff),
    )  # fmt: skip
    joints = [int(g.parentJoint) for g in prox.geom_model.geometryObjects]
    return [Pair(int(index[j, 0]), int(index[j, 1]), joints[index[j, 1]], float(dist[j]), points[j, 0], points[j, 1]) for j in range(n)]
