"""The vertical prisms' closed forms, proved per query by a separating-plane certificate.

For closest points pa of a and pb of b, the distance is exactly |pb - pa| when
both points are in their shapes (an upper bound) and the support planes
normal to u = (pb - pa)/|pb - pa| are |pb - pa| apart (a lower bound):
support_b(-u) . u - support_a(u) . u. The supports are gjk's (held to coal
and to closed forms in test_gjk.py). GJK itself stalls up to 2e-8 m short on
these pairs (a face parallel to a cylinder's axis); the closed form may not.
"""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin.geometry import gjk, prisms


def _yaw(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _shape(rng, kind):
    if kind == gjk.CYLINDER:
        size = np.array([rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.6), 0.0])
    else:
        size = rng.uniform(0.05, 0.5, 3)
    R = _yaw(rng.uniform(-np.pi, np.pi))
    if kind == gjk.BOX and rng.random() < 0.3:  # a box lying on its side: its local y is the vertical one
        R = R @ np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    return kind, size, R, rng.uniform(-1.0, 1.0, 3) * np.array([1.0, 1.0, 0.6])


def _inside(kind, size, R, t, p, tol=1e-12):
    local = R.T @ (p - t)
    if kind == gjk.BOX:
        return bool(np.all(np.abs(local) <= size + tol))
    return bool(np.hypot(local[0], local[1]) <= size[0] + tol and abs(local[2]) <= size[1] + tol)


@pytest.mark.parametrize("kinds", [(gjk.CYLINDER, gjk.CYLINDER), (gjk.BOX, gjk.CYLINDER), (gjk.CYLINDER, gjk.BOX), (gjk.BOX, gjk.BOX)])
def test_prism_distance_is_certified(rng, kinds):
    apart = stacked = contact = 0
    for _ in range(2000):
        a, b = _shape(rng, kinds[0]), _shape(rng, kinds[1])
        pa, pb = np.zeros(3), np.zeros(3)
        d = prisms.prism_distance(*a, *b, pa, pb, np.zeros((2, 9)))
        ref, _, _ = gjk.distance(*a, *b)
        if d == 0.0:
            assert ref <= 1e-9  # GJK agrees they touch or overlap
            contact += 1
            continue
        assert _inside(*a, pa) and _inside(*b, pb)
        assert abs(np.linalg.norm(pb - pa) - d) <= 1e-12
        u = (pb - pa) / d
        sa, sb = np.zeros(3), np.zeros(3)
        gjk.support(*a, *u, sa)
        gjk.support(*b, *(-u), sb)
        assert (sb - sa) @ u >= d - 1e-12  # the support planes are d apart: nothing of a and b is nearer
        assert abs(ref - d) <= 5e-8  # and GJK is near (it stalls short on parallel faces)
        apart += 1
        stacked += bool(abs(u[2]) > 0.999)
    assert apart >= 500 and contact >= 100 and stacked >= 10


def test_non_prisms_are_left_to_gjk():
    tilted = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.3), -np.sin(0.3)], [0.0, np.sin(0.3), np.cos(0.3)]])
    pa, pb = np.zeros(3), np.zeros(3)
    cyl = (gjk.CYLINDER, np.array([0.1, 0.2, 0.0]))
    assert prisms.prism_distance(*cyl, tilted, np.zeros(3), *cyl, np.eye(3), np.ones(3), pa, pb, np.zeros((2, 9))) == -1.0
    ball = (gjk.SPHERE, np.array([0.1, 0.0, 0.0]))
    assert prisms.prism_distance(*ball, np.eye(3), np.zeros(3), *cyl, np.eye(3), np.ones(3), pa, pb, np.zeros((2, 9))) == -1.0
