"""The closed form of a cylinder beside a pillar, proved per query by a separating-plane certificate.

As in test_prisms.py: the points are in their shapes (the distance is at most
|pb - pa|) and the support planes normal to u = (pb - pa)/|pb - pa| are
|pb - pa| apart (it is at least that), with gjk's supports (held to coal in
test_gjk.py). coal's own GJK is within 1.2e-9 m of the closed form on these
pairs at its 1e-10 tolerance (curved against curved), so the coal check is
2e-9 m; the certificate is 1e-12 m.
"""

from __future__ import annotations

import coal
import numpy as np

from mobman_pin.geometry import gjk, pillars

PILLAR = (gjk.CYLINDER, np.array([0.3, 0.5, 0.0]), np.eye(3), np.array([1.0, 0.5, 0.5]))


def _rotation(rng, horizontal):
    """A random rotation; ``horizontal``: its z axis (the cylinder's) level, as a wheel's."""
    if horizontal:
        a = rng.uniform(-np.pi, np.pi)
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, 0.0, s], [s, 0.0, -c], [0.0, 1.0, 0.0]])  # columns: x, y = up, z = (s, -c, 0)
    Q, Rr = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.diag(Rr))


def _link(rng, horizontal):
    size = np.array([rng.uniform(0.02, 0.15), rng.uniform(0.01, 0.3), 0.0])
    t = PILLAR[3] + rng.normal(size=3) * np.array([0.6, 0.6, 0.4])
    return gjk.CYLINDER, size, _rotation(rng, horizontal), t


def _inside(kind, size, R, t, p, tol=1e-12):
    local = R.T @ (p - t)
    return bool(np.hypot(local[0], local[1]) <= size[0] + tol and abs(local[2]) <= size[1] + tol)


def _coal(a, b):
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-10
    shape = lambda s: coal.Cylinder(s[1][0], 2.0 * s[1][1])  # noqa: E731
    return coal.distance(shape(a), coal.Transform3s(a[2], a[3]), shape(b), coal.Transform3s(b[2], b[3]), req, res)


def test_cylinder_beside_a_pillar_is_certified(rng):
    counted = {True: 0, False: 0}
    for n in range(6000):
        horizontal = n % 3 == 0
        a = _link(rng, horizontal)
        pa, pb = np.zeros(3), np.zeros(3)
        d = pillars.cylinder_pillar(*a, *PILLAR, pa, pb, np.zeros(9))
        if d < 0.0:
            continue  # left to GJK (projections that meet, a closest point above or below the pillar)
        counted[horizontal] += 1
        assert _inside(*a, pa) and _inside(*PILLAR, pb)
        assert abs(np.linalg.norm(pb - pa) - d) <= 1e-12
        u = (pb - pa) / d
        sa, sb = np.zeros(3), np.zeros(3)
        gjk.support(*a, *u, sa)
        gjk.support(*PILLAR, *(-u), sb)
        assert (sb - sa) @ u >= d - 1e-12  # the support planes are d apart: nothing of a and b is nearer
        assert abs(d - _coal(a, PILLAR)) <= 2e-9
    # most poses are the closed form's, level links (wheels, the degenerate end disks) included
    assert counted[True] >= 1000 and counted[False] >= 2000, counted


def test_edge_cases_and_what_is_left_to_gjk():
    pa, pb, scratch = np.zeros(3), np.zeros(3), np.zeros(9)
    level = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    size = np.array([0.1, 0.02, 0.0])
    beside = np.array([1.6, 0.5, 0.5])  # level, 0.3 m from the wall, within the pillar's heights
    assert abs(pillars.cylinder_pillar(gjk.CYLINDER, size, level, beside, *PILLAR, pa, pb, scratch) - 0.2) <= 1e-15
    above = np.array([1.6, 0.5, 1.3])  # its whole projection outside the disk, but above the top (z 1.0)
    assert pillars.cylinder_pillar(gjk.CYLINDER, size, level, above, *PILLAR, pa, pb, scratch) == -1.0
    over = np.array([1.1, 0.5, 1.3])  # over the pillar: the projections meet
    assert pillars.cylinder_pillar(gjk.CYLINDER, size, level, over, *PILLAR, pa, pb, scratch) == -1.0
    upright = np.eye(3)  # the prisms' case
    assert pillars.cylinder_pillar(gjk.CYLINDER, size, upright, beside, *PILLAR, pa, pb, scratch) == -1.0
    # a wheel's face toward the pillar, its centre 5 cm above the top: of the vertical chord of closest
    # points (heights 0.95 to 1.15) the part within the pillar's heights is 0.95 to 1.0, and its middle is taken
    facing = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # the axis along x
    d = pillars.cylinder_pillar(gjk.CYLINDER, size, facing, np.array([1.6, 0.5, 1.05]), *PILLAR, pa, pb, scratch)
    assert abs(d - 0.28) <= 1e-15
    np.testing.assert_allclose(pa, [1.58, 0.5, 0.975], rtol=0, atol=1e-15)
    np.testing.assert_allclose(pb, [1.3, 0.5, 0.975], rtol=0, atol=1e-15)
    box = (gjk.BOX, np.array([0.3, 0.3, 0.5]), np.eye(3), PILLAR[3])
    assert pillars.cylinder_pillar(gjk.CYLINDER, size, level, beside, *box, pa, pb, scratch) == -1.0


def test_ellipse_closest_point_is_the_foot_of_a_normal(rng):
    """x on the ellipse, y - x along its normal (x0 / e0^2, x1 / e1^2), and no sampled point nearer."""
    theta = np.linspace(0.0, 0.5 * np.pi, 200001)
    for _ in range(300):
        e0, e1 = rng.uniform(1e-3, 0.2, 2) if rng.random() < 0.8 else (rng.uniform(1e-9, 1e-6), rng.uniform(0.02, 0.2))
        y0, y1 = rng.uniform(0.0, 1.0, 2)
        if (y0 / e0) ** 2 + (y1 / e1) ** 2 <= 1.0:
            continue
        x0, x1 = pillars.ellipse_closest(e0, e1, y0, y1)
        assert abs((x0 / e0) ** 2 + (x1 / e1) ** 2 - 1.0) <= 1e-12
        nx, ny = x0 / e0**2, x1 / e1**2
        gx, gy = y0 - x0, y1 - x1
        assert abs(gx * ny - gy * nx) <= 1e-9 * np.hypot(gx, gy) * np.hypot(nx, ny)
        d = np.hypot(gx, gy)
        sampled = np.min(np.hypot(y0 - e0 * np.cos(theta), y1 - e1 * np.sin(theta)))
        assert d <= sampled + 1e-15
    assert pillars.ellipse_closest(0.1, 0.2, 0.5, 0.0) == (0.1, 0.0)
    assert pillars.ellipse_closest(0.1, 0.2, 0.0, 0.5) == (0.0, 0.2)
