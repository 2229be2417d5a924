"""Mesh links as convex hulls: the hull's support, its distances against coal's, and that it never reads farther than the mesh."""

from __future__ import annotations

import coal
import numpy as np
import pytest
from named_meshes import mesh_links, named_robots  # tests/

from mobman_pin.exceptions import DescriptionError
from mobman_pin.geometry import gjk, hulls
from mobman_pin.geometry.obstacles import DISTANCE_REQUEST


@pytest.fixture(scope="module")
def meshes():
    """Every mesh link of TIAGo, Stretch and Albert: (name, coal mesh, its hull)."""
    out = [(f"{name}/{g.name}", g.geometry, hulls.convex_hull(V, g.name)) for name, robot in named_robots() for g, (V, _) in mesh_links(robot)]
    assert len(out) >= 60  # 12 + 34 + 20 mesh links
    return out


def _rotation(rng):
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


def test_hill_climbing_finds_the_farthest_vertex(meshes, rng):
    """gjk.hull_support = the brute-force maximum of d . v over the hull's vertices, for random directions."""
    for name, _, h in meshes:
        row = hulls.pack(h)
        for d in rng.normal(size=(50, 3)):
            got = np.array(gjk.hull_support(row, d[0], d[1], d[2]))
            assert got @ d == pytest.approx(np.max(h.vertices @ d), abs=1e-15), name


def test_hull_faces_point_out_and_edges_are_neighbours(meshes):
    """Each face is counter-clockwise seen from outside: every hull vertex lies on or behind its plane; and a vertex's
    neighbours are exactly the vertices it shares a face edge with (from the faces, by hand).
    """
    for name, _, h in meshes:
        V, F = h.vertices, h.triangles
        n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        height = np.einsum("fk,fvk->fv", n, V[None, :, :] - V[F[:, 0]][:, None, :])
        assert height.max() <= 1e-9 * max(1.0, np.abs(V).max()), name
        expected = [set() for _ in range(len(V))]
        for a, b, c in F:
            expected[a] |= {b, c}
            expected[b] |= {a, c}
            expected[c] |= {a, b}
        assert [sorted(s) for s in expected] == [list(x) for x in h.neighbours], name


def _obstacle(rng):
    kind = rng.integers(3)
    if kind == 0:
        size = np.array([rng.uniform(0.05, 0.3), 0.0, 0.0])
        return gjk.SPHERE, size, coal.Sphere(size[0])
    if kind == 1:
        size = rng.uniform(0.05, 0.4, 3)
        return gjk.BOX, size, coal.Box(*(2 * size))
    size = np.array([rng.uniform(0.05, 0.3), rng.uniform(0.05, 0.5), 0.0])
    return gjk.CYLINDER, size, coal.Cylinder(size[0], 2 * size[1])


def test_hull_distances_are_coals_on_the_same_hull(meshes, rng):
    """The package's GJK on the packed hull = coal's on its coal.Convex, per query, to 1e-9 m (the two GJKs' tolerances)."""
    res = coal.DistanceResult()
    worst, checked = 0.0, 0
    for name, _, h in meshes:
        row, convex = hulls.pack(h), hulls.coal_convex(h)
        for _ in range(6):
            kind, size, shape = _obstacle(rng)
            Ra, Rb = _rotation(rng), _rotation(rng)
            ta, tb = rng.normal(scale=0.2, size=3), rng.normal(scale=0.2, size=3)
            tb += rng.normal(size=3) / np.sqrt(3) * rng.uniform(0.3, 1.5)
            res.clear()
            ref = coal.distance(convex, coal.Transform3s(Ra, ta), shape, coal.Transform3s(Rb, tb), DISTANCE_REQUEST, res)
            d, pa, pb = gjk.distance(gjk.HULL, row, Ra, ta, kind, size, Rb, tb)
            if ref <= 0.0:
                assert d == 0.0, name
                continue
            worst = max(worst, abs(d - ref))
            assert abs(d - ref) <= 1e-9, (name, d, ref)
            assert abs(np.linalg.norm(pa - pb) - d) <= 1e-9
            checked += 1
    assert checked >= 200


def test_a_hull_never_reads_farther_than_its_mesh(meshes, rng):
    """Conservative: coal's distance to the hull <= coal's distance to the mesh itself, per query."""
    res = coal.DistanceResult()
    closer = checked = 0
    for name, mesh, h in meshes:
        convex = hulls.coal_convex(h)
        for _ in range(5):
            _, _, shape = _obstacle(rng)
            R, t = _rotation(rng), rng.normal(size=3) / np.sqrt(3) * rng.uniform(0.2, 1.0)
            tf = coal.Transform3s(R, t)
            res.clear()
            to_hull = coal.distance(convex, coal.Transform3s(), shape, tf, DISTANCE_REQUEST, res)
            res.clear()
            to_mesh = coal.distance(mesh, coal.Transform3s(), shape, tf, DISTANCE_REQUEST, res)
            if to_mesh <= 0.0:
                continue
            assert to_hull <= to_mesh + 1e-9, (name, to_hull, to_mesh)
            closer += to_hull < to_mesh - 1e-6
            checked += 1
    assert checked >= 200 and closer >= 3  # and the hull is not the mesh itself: some queries read nearer (5 of 267 here)


def test_a_flat_mesh_has_no_hull():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    with pytest.raises(DescriptionError, match=r"^link geometry 'plate': its 4 vertices have no convex hull with a volume \(flat or too few\)"):
        hulls.convex_hull(square, "link geometry 'plate'")
