"""The coherent pair search against coal, step by step along random walks near primitives and scans.

Every step's clearance must equal coal's (1e-9 m: both GJKs are within
1e-10 m of the truth), however many pairs and triangles coherence skipped.
The scans are of a ball (convex: the separating-plane shortcut applies), of
a box (coplanar triangles: it must fall back to the triangle search) and of a
cylinder.
"""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import MobileManipulator
from mobman_pin.engine import tree
from mobman_pin.geometry import gjk, pairs
from mobman_pin.geometry.obstacles import Box, Cylinder, ScannedObstacle, Sphere
from mobman_pin.geometry.proximity import RobotProximity


def _walk(robot, rng, centre, n):
    """A smooth random walk of configurations around ``centre`` (steps of about 1 cm and 0.6 deg)."""
    q = np.zeros(robot.nq)
    angle = rng.uniform(-np.pi, np.pi)
    q[:2] = np.asarray(centre)[:2] + rng.uniform(0.9, 1.4) * np.array([np.cos(angle), np.sin(angle)])
    q[2:] = rng.uniform(-np.pi, np.pi, robot.nq - 2)
    out = []
    for _ in range(n):
        q = q + np.concatenate([rng.normal(scale=0.01, size=2), rng.normal(scale=0.01, size=robot.nq - 2)])
        out.append(q.copy())
    return out


def _coherent_clearances(robot, prox, qs, cutoff):
    T, S = tree.pack_tree(robot, prox.geom_model), prox.shape_arrays()
    nj, nl, no, nt = len(T.parent), len(S.link_kind), len(S.obs_kind), len(S.tris)
    oR, ot, gR, gt = np.zeros((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((nl, 3, 3)), np.zeros((nl, 3))
    reach = np.array([pairs.shape_reach(k, s) for k, s in zip(S.link_kind, S.link_size, strict=True)])
    state = pairs.new_pair_state(no, nl, nt)
    index, dist, points = np.zeros((nl * no, 2), dtype=np.int64), np.zeros(nl * no), np.zeros((nl * no, 2, 3))
    clear, ws, scratch = np.zeros(no), gjk.workspace(), pairs.new_pair_scratch(nl)
    moved, prev_R, prev_t = np.zeros(nl), None, None
    out = []
    for q in qs:
        tree.placements(q, T, oR, ot, gR, gt)
        if prev_R is not None:
            moved += [pairs.link_motion(prev_R[i], prev_t[i], gR[i], gt[i], reach[i]) for i in range(nl)]
        prev_R, prev_t = gR.copy(), gt.copy()
        centers = np.einsum("gab,gb->ga", gR, S.link_center) + gt
        pairs.coherent_pairs(S, pairs.LinkPoses(gR, gt, centers, moved), cutoff, state, pairs.FoundPairs(index, dist, points, clear), ws,
                             scratch)  # fmt: skip
        out.append(clear.copy())
    return np.array(out)


@pytest.mark.parametrize(
    "obstacle",
    [
        ScannedObstacle(Sphere(center=np.array([0.0, 0.0, 0.5]), radius=0.4), sensor=[-3.0, 0.5, 1.0], name="ball"),
        ScannedObstacle(Box(center=np.array([0.0, 0.0, 0.4]), size=np.array([0.6, 0.8, 0.8])), sensor=[-3.0, -1.0, 1.5], name="box"),
        ScannedObstacle(Cylinder(center=np.array([0.0, 0.0, 0.5]), radius=0.3, height=1.0), sensor=[-2.0, 2.0, 1.0], name="drum"),
    ],
    ids=["ball", "box", "cylinder"],
)
def test_clearance_per_step_equals_coal_along_a_walk(obstacle, rng):
    robot = MobileManipulator.from_params()
    prox = RobotProximity(robot, [obstacle, Cylinder(center=np.array([1.5, 0.5, 0.5]), radius=0.2, name="pillar")])
    checked = 0
    for _ in range(6):
        qs = _walk(robot, rng, (0.0, 0.0), 150)
        ref = np.array([prox.clearances(prox.pairs(q)) for q in qs])
        got = _coherent_clearances(robot, prox, qs, cutoff=1.0)
        apart = ref > 0.0
        assert np.abs(got[apart] - ref[apart]).max() <= 1e-9
        assert np.all(got[~apart] <= 1e-11)  # contact reads as zero distance
        checked += int(apart[:, 0].sum())
    assert checked >= 600  # steps where the scan was apart from the robot


def test_scan_certificate_covers_the_closest_points_motion():
    """The last pass's certificate is reused only while the motion of u and pb is within its margin.

    A small triangle 1e-5 m behind the plane of the first passes the vertex test while pb is within
    1e-5 / BEHIND_ANGLE = 0.1 m of it, and fails from farther; u is unchanged between the two queries.
    """
    x = np.array([0.3, 0.3, -1e-5])
    tris = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [x, x + [0.01, 0.0, 0.0], x + [0.0, 0.01, 0.0]]])
    cert = np.full(9, -1.0)
    near, far = np.array([0.3, 0.25, 0.0]), np.array([0.0, 0.0, 0.0])
    up = np.array([0.0, 0.0, 0.1])
    assert pairs.scan_behind(tris, 0, 2, 0, near + up, near, cert) and cert[0] == 0  # a full pass, certified
    assert not pairs.scan_behind(tris, 0, 2, 0, far + up, far, cert)  # pb moved 0.39 m: the pass again, which fails
    assert cert[0] == -1
    assert pairs.scan_behind(tris, 0, 2, 0, near + up, near, cert)  # the pass once more, which passes
    assert cert[0] == 0
