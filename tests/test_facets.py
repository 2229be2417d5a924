"""A shape against a triangle's face in closed form, proved per query by a separating-plane certificate.

As in test_prisms.py: both points in their shapes (the distance is at most
|pb - pa|), and the support planes normal to u = (pb - pa)/|pb - pa| are
|pb - pa| apart (it is at least that), with gjk's supports. GJK agrees to its
own tolerance (1e-9 m here: it converges linearly toward a curved shape).
"""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin.geometry import facets, gjk


def _rotation(rng):
    Q, Rr = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.diag(Rr))


def _shape(rng, kind):
    size = {gjk.SPHERE: np.array([rng.uniform(0.02, 0.2), 0.0, 0.0]), gjk.BOX: rng.uniform(0.02, 0.2, 3),
            gjk.CYLINDER: np.array([rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.3), 0.0])}[kind]  # fmt: skip
    return kind, size, _rotation(rng), rng.normal(size=3) * 0.3 + np.array([0.0, 0.0, 0.5])


def _in_triangle(tri, p, tol=1e-12):
    n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
    if abs(n @ (p - tri[0])) > tol * max(1.0, np.linalg.norm(n)):
        return False
    return all(np.cross(tri[(i + 1) % 3] - tri[i], p - tri[i]) @ n >= -tol for i in range(3))


def _inside(kind, size, R, t, p, tol=1e-12):
    local = R.T @ (p - t)
    if kind == gjk.SPHERE:
        return bool(np.linalg.norm(local) <= size[0] + tol)
    if kind == gjk.BOX:
        return bool(np.all(np.abs(local) <= size + tol))
    return bool(np.hypot(local[0], local[1]) <= size[0] + tol and abs(local[2]) <= size[1] + tol)


def _assert_certified(a, tri, pa, pb, d):
    """pa in shape a, |pb - pa| = d, the support planes normal to pb - pa d apart (so d is the distance), GJK agreeing."""
    assert _inside(*a, pa)
    assert abs(np.linalg.norm(pb - pa) - d) <= 1e-12
    u = (pb - pa) / d
    sa, sb = np.zeros(3), np.zeros(3)
    gjk.support(*a, *u, sa)
    gjk.support(gjk.TRIANGLE, np.zeros(3), tri, np.zeros(3), *(-u), sb)
    radius = a[1][0] if a[0] == gjk.SPHERE else 0.0  # gjk's sphere support is its centre
    assert (sb - sa) @ u - radius >= d - 1e-12  # the support planes are d apart
    ref, _, _ = gjk.distance(*a, gjk.TRIANGLE, np.zeros(3), tri, np.zeros(3))
    assert abs(d - ref) <= 1e-9


@pytest.mark.parametrize("kind", [gjk.SPHERE, gjk.BOX, gjk.CYLINDER])
def test_face_distance_is_certified(rng, kind):
    counted = refused = 0
    for _ in range(3000):
        a = _shape(rng, kind)
        # large, nearly level triangles around the shapes' feet, tilted by up to ~0.3 rad
        angles = 2.0 * np.pi * (np.arange(3) + rng.uniform(-0.3, 0.3, 3)) / 3.0
        tri = np.column_stack([np.cos(angles), np.sin(angles), rng.uniform(-0.3, 0.3, 3)]) * rng.uniform(0.4, 1.2)
        pa, pb = np.zeros(3), np.zeros(3)
        d = facets.face_distance(*a, tri, pa, pb)
        if d < 0.0:
            refused += 1
            continue
        counted += 1
        assert _in_triangle(tri, pb)
        _assert_certified(a, tri, pa, pb, d)
    assert counted >= 500 and refused >= 500, (counted, refused)  # both branches taken, many times


def test_face_distance_refuses_what_is_not_a_face_case():
    box = (gjk.BOX, np.array([0.1, 0.1, 0.1]), np.eye(3))
    tri = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    pa, pb = np.zeros(3), np.zeros(3)
    assert abs(facets.face_distance(*box, np.array([0.2, 0.2, 0.5]), tri, pa, pb) - 0.4) <= 1e-15  # above the face
    np.testing.assert_allclose(pb, [0.3, 0.3, 0.0], rtol=0, atol=1e-15)  # the foot of the support point (a corner)
    # the other winding (its normal away from the box): the same face
    assert abs(facets.face_distance(*box, np.array([0.2, 0.2, 0.5]), tri[::-1].copy(), pa, pb) - 0.4) <= 1e-15
    assert facets.face_distance(*box, np.array([0.2, 0.2, 0.05]), tri, pa, pb) == -1.0  # across the plane
    assert facets.face_distance(*box, np.array([2.0, 2.0, 0.5]), tri, pa, pb) == -1.0  # beyond the edge: GJK's
    flat = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    assert facets.face_distance(*box, np.array([0.2, 0.2, 0.5]), flat, pa, pb) == -1.0  # a degenerate triangle


@pytest.mark.parametrize("kind", [gjk.SPHERE, gjk.BOX, gjk.CYLINDER])
def test_vertex_distance_is_certified(rng, kind):
    """Accepted pairs: pa in the shape, pb a vertex, and the support planes normal to pb - pa are |pb - pa| apart.

    Small triangles scattered around the shapes, so that a vertex, an edge or the face is nearest; GJK agrees to its
    tolerance (1e-9 m). Where the vertex is not the nearest point (an edge's or the face's case, or a vertex inside
    the shape) the form refuses: counted too.
    """
    counted = refused = 0
    for _ in range(3000):
        a = _shape(rng, kind)
        centre = a[3] + rng.normal(size=3) * 0.4
        tri = centre + rng.normal(size=(3, 3)) * rng.uniform(0.02, 0.3)
        pa, pb = np.zeros(3), np.zeros(3)
        d = facets.vertex_distance(*a, tri, pa, pb)
        if d < 0.0:
            refused += 1
            continue
        counted += 1
        assert any(np.array_equal(pb, v) for v in tri)
        _assert_certified(a, tri, pa, pb, d)
    assert counted >= 500 and refused >= 500, (counted, refused)  # both branches taken, many times


def test_vertex_distance_refuses_what_is_not_a_vertex_case():
    box = (gjk.BOX, np.array([0.1, 0.1, 0.1]), np.eye(3), np.zeros(3))
    pa, pb = np.zeros(3), np.zeros(3)
    corner = np.array([[0.3, 0.0, 0.0], [1.0, 0.5, 0.0], [1.0, -0.5, 0.0]])  # a vertex toward the box's face
    assert abs(facets.vertex_distance(*box, corner, pa, pb) - 0.2) <= 1e-15
    np.testing.assert_allclose(pa, [0.1, 0.0, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(pb, corner[0])
    edge = np.array([[0.3, -1.0, 0.0], [0.3, 1.0, 0.0], [1.0, 0.0, 0.0]])  # the edge x = 0.3 is nearest
    assert facets.vertex_distance(*box, edge, pa, pb) == -1.0
    inside = np.array([[0.05, 0.0, 0.0], [1.0, 0.5, 0.0], [1.0, -0.5, 0.0]])  # a vertex within the box: contact, GJK's
    assert facets.vertex_distance(*box, inside, pa, pb) == -1.0
    assert facets.vertex_distance(gjk.HULL, np.zeros(3), np.eye(3), np.zeros(3), corner, pa, pb) == -1.0  # not a kind it knows
