"""A mesh as convex pieces: they hold the whole surface (so they never read farther than the mesh).

They stand off it less than its one hull where cuts help, the standoff measure matches a hand derivation, and the disk
cache survives.
"""

from __future__ import annotations

import warnings

import coal
import numpy as np
import pytest
from named_meshes import mesh_links, named_robots  # tests/

from mobman_pin.dynamics import robots
from mobman_pin.exceptions import InputError
from mobman_pin.geometry import hulls, pieces
from mobman_pin.geometry.obstacles import DISTANCE_REQUEST
from mobman_pin.geometry.proximity import RobotProximity


def _box(lo, hi, first: int = 0):
    """A closed box surface: 8 vertices, 12 outward triangles (indices from ``first``)."""
    V = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], dtype=float)
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6],
                  [0, 6, 4], [1, 5, 7], [1, 7, 3]])  # fmt: skip
    return V, F + first


def _ell():
    """An L of two 0.2 m square bars, 1 m long, along x and along y, overlapping in the corner."""
    V1, F1 = _box([0, 0, 0], [1, 0.2, 0.2])
    V2, F2 = _box([0, 0, 0], [0.2, 1, 0.2], first=8)
    return np.vstack([V1, V2]), np.vstack([F1, F2])


@pytest.fixture(autouse=True)
def _own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MOBMAN_PIN_CACHE", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def cut_meshes():
    """The named robots' meshes the default proximity cuts: (name, vertices, triangles, pieces, the coal mesh)."""
    out = []
    for name, robot in named_robots():
        for g, mesh in mesh_links(robot):
            p = pieces.decompose(*mesh, cache=False)
            if len(p.hulls) > 1:
                out.append((f"{name}/{g.name}", *mesh, p, g.geometry))
    assert len(out) >= 3  # TIAGo's torso and shoulder, Stretch's gripper body
    return out


def test_the_hulls_standoff_is_the_derivation():
    """The L's hull has a diagonal face from (1, 0.2) to (0.2, 1); its farthest point from the L is the face's middle
    (0.6, 0.6), 0.4 m above the x bar's top, which the face's edge midpoints hold. The two bars are two pieces with no
    standoff.
    """
    V, F = _ell()
    assert pieces.standoff([hulls.convex_hull(V)], V, F) == pytest.approx(0.4, abs=1e-12)
    p = pieces.decompose(V, F, cache=False)
    assert p.hull_standoff == pytest.approx(0.4, abs=1e-12)
    assert len(p.hulls) == 2 and p.standoff <= 1e-12


def test_faces_where_pieces_meet_inside_the_solid_are_no_standoff():
    """A 1 x 0.2 x 0.2 m bar as its two halves: the face they share at x = 0.5 lies inside the bar (winding number 1),
    0.1 m from its surface, and is not standoff. A box 0.3 m longer than the bar stands off it by 0.3 m (its end).
    """
    V, F = _box([0, 0, 0], [1, 0.2, 0.2])
    halves = [hulls.convex_hull(_box([0, 0, 0], [0.5, 0.2, 0.2])[0]), hulls.convex_hull(_box([0.5, 0, 0], [1, 0.2, 0.2])[0])]
    assert pieces.standoff(halves, V, F) <= 1e-12
    longer = [hulls.convex_hull(_box([0, 0, 0], [1.3, 0.2, 0.2])[0])]  # 0.3 m past the bar's end
    assert pieces.standoff(longer, V, F) == pytest.approx(0.3, abs=1e-12)


def test_pieces_hold_every_point_of_the_surface(cut_meshes, rng):
    """Points drawn on every mesh triangle lie inside (or on) at least one piece: the union holds the surface."""
    for name, V, F, p, *_ in cut_meshes + [("L", *_ell(), pieces.decompose(*_ell(), cache=False))]:
        u, w = rng.random((len(F), 20)), rng.random((len(F), 20))
        flip = u + w > 1.0
        u[flip], w[flip] = 1.0 - u[flip], 1.0 - w[flip]
        a, b, c = (V[F[:, k]][:, None, :] for k in range(3))
        P = (a + u[..., None] * (b - a) + w[..., None] * (c - a)).reshape(-1, 3)
        behind = np.full(len(P), np.inf)
        for h in p.hulls:
            A, B, C = (h.vertices[h.triangles[:, k]] for k in range(3))
            n = np.cross(B - A, C - A)
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            behind = np.minimum(behind, (P @ n.T - (n * A).sum(axis=1)).max(axis=1))  # > 0: outside this piece
        assert behind.max() <= 1e-9, name


def test_pieces_never_read_farther_than_the_mesh(cut_meshes, rng):
    """Per query, against coal's distance to the mesh itself: the nearest piece is never farther (coal's tolerance)."""
    probe, identity, res = coal.Sphere(0.02), coal.Transform3s(), coal.DistanceResult()
    closer = 0
    for name, V, _, p, mesh in cut_meshes:
        shapes = [hulls.coal_convex(h) for h in p.hulls]
        centre, size = 0.5 * (V.max(axis=0) + V.min(axis=0)), float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
        for x in centre + rng.uniform(-size, size, (40, 3)):
            tf = coal.Transform3s(np.eye(3), x)
            res.clear()
            d_mesh = coal.distance(mesh, identity, probe, tf, DISTANCE_REQUEST, res)
            d_pieces = []
            for s in shapes:
                res.clear()
                d_pieces.append(coal.distance(s, identity, probe, tf, DISTANCE_REQUEST, res))
            if d_mesh <= 0.0:
                continue
            assert min(d_pieces) <= d_mesh + 1e-9, (name, x, min(d_pieces), d_mesh)
            closer += min(d_pieces) < d_mesh - 1e-4
    assert closer >= 10  # the pieces do stand off the meshes somewhere: the comparison is not between equal shapes


def test_cutting_brings_the_standoff_down(cut_meshes):
    """Each cut mesh stands off less than its hull, by the independent measure of its own kept pieces."""
    for name, V, F, p, _ in cut_meshes:
        assert p.standoff < p.hull_standoff - 0.005, name
        assert pieces.standoff(p.hulls, V, F) == pytest.approx(p.standoff, abs=1e-15), name


def test_the_proximity_measures_the_pieces():
    """By default TIAGo's torso lift link becomes '<name>#i' geometries on its joint; meshes='hull' keeps one hull."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robots.load("tiago")
    pieced, single = RobotProximity(robot, []), RobotProximity(robot, [], meshes="hull")
    cut = [g for g in pieced.geom_model.geometryObjects if g.name.startswith("torso_lift_link_0#")]
    assert len(cut) >= 2 and "torso_lift_link_0" in single.link_names and "torso_lift_link_0" not in pieced.link_names
    joint = next(g.parentJoint for g in robot.collision_model.geometryObjects if g.name == "torso_lift_link_0")
    assert {g.parentJoint for g in cut} == {joint}
    assert pieced.geom_model.ngeoms == single.geom_model.ngeoms + sum(len(pieces.decompose(*mesh).hulls) - 1 for _, mesh in mesh_links(robot))


def test_the_cache_is_reused_and_survives_a_corrupt_file(monkeypatch):
    monkeypatch.setattr(pieces, "_MEMO", {})  # this test is about the files: what the process remembers is cleared
    V, F = _ell()
    first = pieces.decompose(V, F)
    assert not first.hulls[0].vertices.flags.writeable  # shared: read-only
    pieces._MEMO.clear()
    files = list(pieces.cache_dir().glob("*.npz"))
    assert len(files) == 1 and not list(pieces.cache_dir().glob("*.tmp"))
    with monkeypatch.context() as m:
        m.setattr(pieces, "_decompose", None)  # the second call must come from the file
        again = pieces.decompose(V, F)
    assert [h.vertices.tolist() for h in again.hulls] == [h.vertices.tolist() for h in first.hulls]
    files[0].write_bytes(b"half a file")  # a killed writer cannot leave this (rename), but another tool can
    pieces._MEMO.clear()
    mended = pieces.decompose(V, F)
    assert [h.vertices.tolist() for h in mended.hulls] == [h.vertices.tolist() for h in first.hulls]
    assert files[0].read_bytes()[:2] == b"PK"  # written again, whole
    edited = pieces.cache_dir().parent / "pieces_edited.py"  # the code changed: its files are not read
    edited.write_bytes(pieces._SOURCES[0].read_bytes() + b"# an edit\n")
    monkeypatch.setattr(pieces, "_SOURCES", (edited, pieces._SOURCES[1]))
    pieces._MEMO.clear()
    monkeypatch.setattr(pieces, "_decompose", lambda *args: pieces.Pieces((hulls.convex_hull(V),), 0.4, 0.4))
    assert len(pieces.decompose(V, F).hulls) == 1 and len(list(pieces.cache_dir().glob("*.npz"))) == 2


def test_a_cache_that_cannot_be_written_only_costs_time(tmp_path, monkeypatch):
    (tmp_path / "a file").write_text("")
    monkeypatch.setenv("MOBMAN_PIN_CACHE", str(tmp_path / "a file" / "cache"))  # no folder can be made under a file
    V, F = _ell()
    assert len(pieces.decompose(V, F).hulls) == 2


def test_bad_parameters_are_named():
    V, F = _ell()
    with pytest.raises(InputError, match=r"^tolerance=-0\.01: expected a positive number of metres$"):
        pieces.decompose(V, F, tolerance=-0.01)
    with pytest.raises(InputError, match=r"^max_pieces=0: expected an integer >= 1$"):
        pieces.decompose(V, F, max_pieces=0)
    assert len(pieces.decompose(V, F, max_pieces=1, cache=False).hulls) == 1


def test_both_engines_measure_the_pieces_alike(rng):
    """The package's GJK over the packed pieces against coal over the same pieces, per query.

    Each obstacle's clearance within 1e-9 m (coal's GJK tolerance), with TIAGo's torso and shoulder cut; and, per query,
    the hulls' clearance <= the pieces' <= the meshes' (coal on each), which places the pieces where their links are.
    """
    from mobman_pin.geometry import gjk
    from mobman_pin.geometry.obstacles import Box, Cylinder

    if not gjk.COMPILED:
        pytest.skip("numba is not installed")
    from gjk_pairs import compiled_pairs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robots.load("tiago")
    obstacles = [Box(center=np.array([0.9, 0.1, 0.8]), size=(0.4, 0.6, 0.8), name="box"),
                 Cylinder(center=np.array([-0.3, 0.8, 0.6]), radius=0.15, height=1.2, name="pillar")]  # fmt: skip
    prox = RobotProximity(robot, obstacles)
    hull, mesh = RobotProximity(robot, obstacles, meshes="hull"), RobotProximity(robot, obstacles, meshes="exact")
    assert any("#" in n for n in prox.link_names)
    lo = np.where(np.isfinite(robot.joint_lower), robot.joint_lower, -np.pi)
    hi = np.where(np.isfinite(robot.joint_upper), robot.joint_upper, np.pi)
    checked = 0
    for _ in range(40):
        q = np.concatenate([rng.uniform(-0.3, 0.3, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(lo, hi)])
        ref = prox.clearances(prox.pairs(q))
        if ref.min() <= 0.0:
            continue  # in contact: coal gives a depth, the package's GJK 0
        got = prox.clearances(compiled_pairs(prox, q))
        assert np.abs(got - ref).max() <= 1e-9, (q, got, ref)
        # in the world, where the links are: the pieces lie within the hulls and hold the meshes
        assert np.all(prox.clearances(hull.pairs(q)) <= ref + 1e-9) and np.all(ref <= prox.clearances(mesh.pairs(q)) + 1e-9)
        checked += 1
    assert checked >= 20


def test_the_compiled_tree_places_the_pieces_as_pinocchio_does(rng):
    """tree.pack_tree(robot, prox.geom_model): every piece's world placement is Pinocchio's oMg for it."""
    from mobman_pin.engine import tree
    from mobman_pin.geometry import gjk

    if not gjk.COMPILED:
        pytest.skip("numba is not installed")
    import pinocchio as pin

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robots.load("tiago")
    prox = RobotProximity(robot, [])
    T = tree.pack_tree(robot, prox.geom_model)
    nj, ng = len(T.parent), prox.geom_model.ngeoms
    assert len(T.geom_joint) == ng > robot.collision_model.ngeoms
    oR, ot, gR, gt = np.zeros((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((ng, 3, 3)), np.zeros((ng, 3))
    for _ in range(10):
        q = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi, robot.nq - 2)])
        tree.placements(q, T, oR, ot, gR, gt)
        pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(q))
        pin.updateGeometryPlacements(robot.model, robot.data, prox.geom_model, prox.geom_data)
        for g, M in enumerate(prox.geom_data.oMg):
            assert np.abs(gR[g] - M.rotation).max() <= 1e-13 and np.abs(gt[g] - M.translation).max() <= 1e-13
