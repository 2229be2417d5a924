"""The compiled GJK distances, per query: against closed forms, against coal, and the same compiled or not.

coal is run with gjk_tolerance 1e-10 (the package's DISTANCE_REQUEST): its own distances are good to about
that, so the comparison holds each query to 1e-9 m. The closed forms are exact, and hold GJK to 1e-10 m.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
from gjk_pairs import compiled_pairs  # tests/: the plain compiled pair search

from mobman_pin.geometry import gjk
from mobman_pin.geometry.gjk import BOX, CYLINDER, SPHERE, TRIANGLE
from mobman_pin.geometry.obstacles import DISTANCE_REQUEST

I3, Z3 = np.eye(3), np.zeros(3)


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _shape(rng: np.random.Generator, kind: int):
    """(kind, size, R, t) for gjk and (geometry, transform) for coal, at a random pose."""
    R, t = _rotation(rng), rng.uniform(-1.0, 1.0, 3)
    if kind == TRIANGLE:
        V = t + rng.uniform(-0.4, 0.4, (3, 3))
        mesh = coal.BVHModelOBBRSS()
        mesh.beginModel(1, 3)
        mesh.addVertices(V)
        mesh.addTriangles(np.array([[0, 1, 2]]))
        mesh.endModel()
        return (kind, np.zeros(3), V, Z3), (mesh, coal.Transform3s())
    if kind == SPHERE:
        size = np.array([rng.uniform(0.05, 0.4), 0.0, 0.0])
        geom = coal.Sphere(size[0])
    elif kind == BOX:
        size = rng.uniform(0.05, 0.5, 3)
        geom = coal.Box(*(2.0 * size))
    else:
        size = np.array([rng.uniform(0.03, 0.3), rng.uniform(0.05, 0.5), 0.0])
        geom = coal.Cylinder(size[0], 2.0 * size[1])
    return (kind, size, R, t), (geom, coal.Transform3s(R, t))


def _signed_distance(shape, p: np.ndarray) -> float:
    """The exact signed distance of point p to a shape's surface (negative inside); a triangle: to its plane."""
    kind, size, R, t = shape
    if kind == TRIANGLE:
        n = np.cross(R[1] - R[0], R[2] - R[0])
        return float(abs((p - R[0]) @ n) / np.linalg.norm(n))
    x = R.T @ (p - t)
    if kind == SPHERE:
        return float(np.linalg.norm(x) - size[0])
    if kind == BOX:
        q = np.abs(x) - size
        return float(np.linalg.norm(np.maximum(q, 0.0)) + min(q.max(), 0.0))
    q = np.array([math.hypot(x[0], x[1]) - size[0], abs(x[2]) - size[1]])
    return float(np.linalg.norm(np.maximum(q, 0.0)) + min(q.max(), 0.0))


PAIRS = [(a, b) for a in (BOX, CYLINDER) for b in (SPHERE, BOX, CYLINDER, TRIANGLE)] + [(SPHERE, SPHERE), (SPHERE, TRIANGLE)]
NAMES = {SPHERE: "sphere", BOX: "box", CYLINDER: "cylinder", TRIANGLE: "triangle"}


@pytest.mark.parametrize("ka, kb", PAIRS, ids=[f"{NAMES[a]}-{NAMES[b]}" for a, b in PAIRS])
def test_random_queries_match_coal(ka, kb):
    rng = np.random.default_rng(100 * ka + kb)
    separated = contacts = 0
    for _ in range(1500):
        a, (ga, ta) = _shape(rng, ka)
        b, (gb, tb) = _shape(rng, kb)
        res = coal.DistanceResult()
        d_coal = coal.distance(ga, ta, gb, tb, DISTANCE_REQUEST, res)
        d, pa, pb = gjk.distance(*a, *b)
        if d_coal <= 0.0:  # coal: in contact or overlapping (its depth); ours reads as zero
            assert d == 0.0
            contacts += 1
            continue
        assert abs(d - d_coal) <= 1e-9, (d, d_coal)
        # the witnesses: as far apart as the distance, each on its own shape's surface
        assert abs(np.linalg.norm(pa - pb) - d) <= 1e-9
        assert abs(_signed_distance(a, pa)) <= 1e-9 and abs(_signed_distance(b, pb)) <= 1e-9
        separated += 1
    assert separated >= 1000 and (SPHERE in (ka, kb) or contacts >= 20)


def test_closed_forms():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(300):
        # a sphere against a box and a cylinder: the exact point-to-solid distance minus the radius
        p, r = rng.uniform(-1.5, 1.5, 3), rng.uniform(0.01, 0.2)
        R, t, h = _rotation(rng), rng.uniform(-0.2, 0.2, 3), rng.uniform(0.1, 0.5, 3)
        for kind, size in ((BOX, h), (CYLINDER, np.array([h[0], h[1], 0.0]))):
            exact = _signed_distance((kind, size, R, t), p) - r
            d, pa, pb = gjk.distance(kind, size, R, t, SPHERE, np.array([r, 0.0, 0.0]), I3, p)
            if exact > 1e-6:
                assert abs(d - exact) <= 1e-10
                checked += 1
        # two spheres
        c1, c2, r1, r2 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), 0.1, 0.2
        exact = np.linalg.norm(c1 - c2) - r1 - r2
        d = gjk.distance(SPHERE, np.array([r1, 0, 0]), I3, c1, SPHERE, np.array([r2, 0, 0]), I3, c2)[0]
        assert d == pytest.approx(max(exact, 0.0), abs=1e-12)
    assert checked >= 300


def test_degenerate_cases():
    # parallel vertical cylinders side by side (coal at gjk_tolerance 1e-12 calls this a collision)
    cyl = np.array([0.3, 0.5, 0.0])
    for gap in (1e-6, 1e-3, 0.37):
        d, pa, pb = gjk.distance(CYLINDER, cyl, I3, Z3, CYLINDER, np.array([0.2, 0.4, 0.0]), I3, np.array([0.5 + gap, 0.0, 0.1]))
        assert d == pytest.approx(gap, abs=1e-10)
    # coaxial cylinders stacked: cap to cap
    d = gjk.distance(CYLINDER, cyl, I3, Z3, CYLINDER, cyl, I3, np.array([0.0, 0.0, 1.25]))[0]
    assert d == pytest.approx(0.25, abs=1e-12)
    # a box resting on a box: touching is contact (zero), a hair apart is the hair
    box = np.array([0.5, 0.5, 0.5])
    assert gjk.distance(BOX, box, I3, Z3, BOX, box, I3, np.array([0.3, 0.2, 1.0]))[0] <= 1e-12
    assert gjk.distance(BOX, box, I3, Z3, BOX, box, I3, np.array([0.3, 0.2, 1.0 - 1e-9]))[0] == 0.0
    assert gjk.distance(BOX, box, I3, Z3, BOX, box, I3, np.array([0.3, 0.2, 1.0 + 1e-7]))[0] == pytest.approx(1e-7, abs=1e-12)
    # a point (tiny sphere) nearest an edge and a vertex of a box
    tiny = np.array([1e-9, 0.0, 0.0])
    d = gjk.distance(BOX, box, I3, Z3, SPHERE, tiny, I3, np.array([0.8, 0.9, 0.0]))[0]
    assert d == pytest.approx(math.hypot(0.3, 0.4) - 1e-9, abs=1e-12)
    d = gjk.distance(BOX, box, I3, Z3, SPHERE, tiny, I3, np.array([0.6, 0.7, 0.8]))[0]
    assert d == pytest.approx(math.sqrt(0.01 + 0.04 + 0.09) - 1e-9, abs=1e-12)
    # a triangle lying on a box's face, and the same lifted 1 mm
    tri = np.array([[-0.2, -0.2, 0.5], [0.3, -0.1, 0.5], [0.0, 0.3, 0.5]])
    assert gjk.distance(BOX, box, I3, Z3, TRIANGLE, Z3, tri, Z3)[0] <= 1e-12
    tri[:, 2] += 1e-3
    assert gjk.distance(BOX, box, I3, Z3, TRIANGLE, Z3, tri, Z3)[0] == pytest.approx(1e-3, abs=1e-12)


def test_compiled_equals_python():
    if not gjk.COMPILED:
        pytest.skip("numba is not installed: only the Python path exists")
    rng = np.random.default_rng(3)
    for ka, kb in PAIRS:
        for _ in range(50):
            a, _ = _shape(rng, ka)
            b, _ = _shape(rng, kb)
            d_c, pa_c, pb_c = gjk.distance(*a, *b)
            d_p, pa_p, pb_p = gjk.distance.py_func(*a, *b)
            assert abs(d_c - d_p) <= 1e-12
            np.testing.assert_allclose(pa_c, pa_p, atol=1e-9)


def test_compiled_proximity_finds_coal_s_pairs_in_the_paper_scenario():
    from mobman_pin.dynamics import robots
    from mobman_pin.geometry.proximity import RobotProximity
    from mobman_pin.scenario import paper_scenario

    if not gjk.COMPILED:
        pytest.skip("numba is not installed")
    robot, sc = robots.load("paper"), paper_scenario()
    ref = RobotProximity(robot, sc.obstacles)
    rng = np.random.default_rng(0)
    compared = 0
    for _ in range(300):
        q = np.array([rng.uniform(0, 5), rng.uniform(0, 4), rng.uniform(-3, 3), *rng.uniform(-2, 2, 3)])
        a, b = ref.pairs(q, cutoff=1.0), compiled_pairs(ref, q, cutoff=1.0)
        assert [(p.obstacle, p.link) for p in a] == [(p.obstacle, p.link) for p in b]
        for x, y in zip(a, b, strict=True):
            if x.distance > 0.0:
                assert abs(x.distance - y.distance) <= 1e-9
                np.testing.assert_allclose(np.linalg.norm(y.robot_point - y.obstacle_point), y.distance, atol=1e-9)
                compared += 1
            else:
                assert y.distance == 0.0
    assert compared >= 1500


def test_compiled_shapes_name_what_they_lack():
    from mobman_pin import InputError
    from mobman_pin.dynamics import robots
    from mobman_pin.geometry.proximity import RobotProximity

    if not gjk.COMPILED or not robots.available()["tiago"]:
        pytest.skip("numba or TIAGo's URDF package is not installed")
    prox = RobotProximity(robots.load("tiago"), [], meshes="exact")
    name = next(g.name for g in prox.geom_model.geometryObjects if "BVH" in type(g.geometry).__name__)
    with pytest.raises(InputError, match=rf"^the compiled proximity cannot run here: link geometry '{name}' is an exact mesh \(meshes='exact'\): "
                                         r"the compiled distances take its convex hull$"):  # fmt: skip
        prox.shape_arrays()
    with pytest.raises(InputError, match=r"^meshes='convex': expected one of \['pieces', 'hull', 'exact'\] \(a mesh link as convex pieces "
                                         r"where its hull stands far off, as its convex hull, or the mesh itself\)$"):  # fmt: skip
        RobotProximity(robots.load("tiago"), [], meshes="convex")
