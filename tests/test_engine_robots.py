"""The compiled engine on the named robots (tree kernels, hulls), held to the Pinocchio engine per query.

Two comparisons at random states around each shipped scenario's obstacle:

* distances: the loop's pair search (:func:`mobman_pin.geometry.pairs.coherent_pairs`, over the same convex
  hulls) against coal's, per obstacle, to 1e-9 m (the two GJKs' tolerances);
* the law: the Python law (:class:`PotentialFieldController`: Pinocchio's dynamics and Jacobians, numpy's
  pinv in the inertial repulsion) against the loop's first step (:func:`mobman_pin.engine.loop.law_at`: the
  tree kernels), both given the loop's pairs, to 2e-4 relative (the issue's bound; rounding only, 1e-8 is
  typical). Both call the same law leaves (:mod:`mobman_pin.control.law`), which ``test_law_reference.py``
  holds to a numpy law.

The law is fed the same pairs because a pair's closest points are often not unique (a box link's face over
the crate's top, a wheel's rim along its edge: a patch or a segment of them). coal and the package's GJK (or
its closed form for two vertical prisms, which takes the patch's middle) then pick different points, both
right, and the torques differ by the lever arm; the inertial repulsion's Lambda_p, near its pseudo-inverse's
cutoff, amplifies that (97 % seen on TIAGo).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mobman_pin.control.tasks import KIND_ORIENTATION, BasePoint, FrameOrientation, FramePosition
from mobman_pin.engine import loop, tree
from mobman_pin.geometry import gjk, pairs
from mobman_pin.geometry.proximity import Pair
from mobman_pin.pipeline import build_controller, choose_engine, run_scenario
from mobman_pin.scenario import build_robot, load_scenario, shipped_scenario

NAMES = ("tiago", "stretch", "albert")


@pytest.fixture(scope="module", params=NAMES)
def shipped(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # inertia and wheel-effort warnings of the URDFs
        sc = load_scenario(shipped_scenario(request.param)).replace(planner="field")  # the field law per query (the guided: test_guide)
        robot = build_robot(sc)
    return request.param, sc, robot


def _states(robot, sc, controller, rng, n: int):
    """Random states with the base within 1.2 m of the obstacle and no contact."""
    lo = np.where(np.isfinite(robot.joint_lower), robot.joint_lower, -np.pi)
    hi = np.where(np.isfinite(robot.joint_upper), robot.joint_upper, np.pi)
    centre = sc.obstacles[0].center
    out = []
    while len(out) < n:
        q = np.concatenate([centre[:2] + rng.uniform(-1.2, 1.2, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(lo, hi)])
        if np.min(controller.proximity.clearances(controller.proximity.pairs(q))) <= 0.0:
            continue
        out.append((q, rng.normal(0.0, 0.5, robot.nv)))
    return out


def _loop_pairs(controller, q, cutoff: float) -> list[Pair]:
    """The pairs the loop finds at q (a fresh search: no coherence), as the Python law's Pair list."""
    robot, S = controller.robot, controller.proximity.shape_arrays()
    T = tree.pack_tree(robot, controller.proximity.geom_model)
    nj, nl, no, nt = len(T.parent), len(S.link_kind), len(S.obs_kind), len(S.tris)
    oR, ot, gR, gt = np.zeros((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((nl, 3, 3)), np.zeros((nl, 3))
    tree.placements(q, T, oR, ot, gR, gt)
    found = pairs.new_found_pairs(nl, no)
    centers = np.einsum("gab,gb->ga", gR, S.link_center) + gt
    n = pairs.coherent_pairs(S, pairs.LinkPoses(gR, gt, centers, np.zeros(nl)), cutoff, pairs.new_pair_state(no, nl, nt), found,
                             gjk.workspace(), pairs.new_pair_scratch(nl))  # fmt: skip
    return [Pair(int(found.ids[j, 0]), int(found.ids[j, 1]), int(T.geom_joint[found.ids[j, 1]]), float(found.dist[j]),
                 found.points[j, 0].copy(), found.points[j, 1].copy()) for j in range(n)]  # fmt: skip


def _law_per_query(name, sc, robot, controller, rng) -> tuple[int, float]:
    """The compiled law against the Python law at 30 states near the obstacle (same pairs).

    Returns how many states were pushed (within rho0), and the largest orientation task error seen [rad] (0: none).
    """
    controller.detour = None  # law_at starts with no detour under way
    controller.set_goal_configuration(sc.q_goal)
    prox = controller.proximity
    coal_pairs = prox.pairs
    pushed, turned = 0, 0.0
    rows = controller.tasks.kinds.repeat(np.diff(controller.tasks.bounds)) == KIND_ORIENTATION
    for q, v in _states(robot, sc, controller, rng, 30):
        ours = _loop_pairs(controller, q, sc.rho0)
        assert np.abs(prox.clearances(ours) - prox.clearances(coal_pairs(q))).max() <= 1e-9, name
        prox.pairs = lambda q, update_kinematics=True, cutoff=np.inf, ours=ours: ours  # the law given the loop's pairs
        try:
            ref = controller(q, v)
        finally:
            prox.pairs = coal_pairs
        got = loop.law_at(controller, q, v)
        # rotation vectors: Pinocchio's log3 is off the truth by up to 3e-11 rad near pi (test_so3), the loop's by 4e-14
        assert np.all(np.abs(got.X - ref.X) <= np.where(rows, 1e-10, 1e-12)), (name, got.X - ref.X)
        assert got.sigma_min == pytest.approx(ref.sigma_min, rel=1e-9, abs=1e-12)
        scale = max(1.0, float(np.abs(ref.tau_request).max()))
        assert np.abs(got.tau_request - ref.tau_request).max() <= 2e-4 * scale, (name, got.tau_request, ref.tau_request)
        assert np.abs(got.tau - ref.tau).max() <= 2e-4 * scale, name
        pushed += bool(np.min(ref.clearance) < sc.rho0)
        turned = max(turned, float(np.linalg.norm(controller.tasks.error(ref.X, controller.attractive.X_d)[rows])))
    return pushed, turned


@pytest.mark.parametrize("repulsion", ["whole-body", "paper", "inertial"])
def test_compiled_law_per_query_on_the_named_robots(shipped, repulsion, rng):
    name, sc, robot = shipped
    pushed, _ = _law_per_query(name, sc, robot, build_controller(robot, sc, repulsion=repulsion), rng)
    assert pushed >= 15  # most states are within rho0 of the obstacle: the repulsion is compared, not only the attraction


#: the end effector's position and orientation and the base point: 8 rows
POSE_TASKS = (FramePosition(), FrameOrientation(), BasePoint())


@pytest.mark.parametrize("repulsion", ["whole-body", "inertial"])
def test_orientation_tasks_per_query_on_the_named_robots(shipped, repulsion, rng):
    """The end effector's orientation as a task runs compiled (the tree's angular rows, log(R), log(R R_d^T)).

    The goal's orientation is the goal configuration's; the states' errors reach past pi/2 rad, so the rotation
    vectors and their errors are compared far from the identity.
    """
    name, sc, robot = shipped
    sc = sc.replace(tasks=POSE_TASKS)
    assert choose_engine("auto", robot, sc) == "compiled"
    controller = build_controller(robot, sc, repulsion=repulsion)
    assert controller.tasks.dim == 8 and controller.tasks.kinds.tolist() == [0, 1, 2]
    pushed, turned = _law_per_query(name, sc, robot, controller, rng)
    assert pushed >= 15 and turned > np.pi / 2


def _on_both_engines(sc) -> dict:
    """``sc`` run on each engine, by engine name; the compiled one is checked to have run compiled."""
    runs = {engine: run_scenario(sc, engine=engine) for engine in ("compiled", "pinocchio")}
    assert runs["compiled"].engine_name == "compiled" and runs["pinocchio"].engine_name == "pinocchio"
    return runs


def test_orientation_tasks_run_alike_on_both_engines():
    """TIAGo's shipped scene with the pose tasks, 1 s under its guided planner (the carrot on the base task's rows 6, 7):
    the same steps on both engines, and the same states to coal's GJK tolerance (1.7e-4 over a run, test_guide).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = load_scenario(shipped_scenario("tiago")).replace(tasks=POSE_TASKS, duration=1.0)
        runs = _on_both_engines(sc)
    a, b = runs["compiled"].result, runs["pinocchio"].result
    assert a.status == b.status and len(a.t) == len(b.t) == 1001
    assert np.abs(a.q - b.q).max() < 2e-4 and np.abs(a.q[-1, :2] - a.q[0, :2]).max() > 0.01  # and the base moved
    np.testing.assert_allclose(a.task_error, b.task_error, atol=2e-4)


def test_speed_caps_engage_alike_on_both_engines(monkeypatch):
    """Stretch's wrist yaw near its speed cap under a repulsion (study scene 57, where it went 1.7 % past its limit
    before limits.speed_caps_into): at states of the run where the caps hold it, tau agrees per query (the loop's
    pairs given to the Python law), and the caps do change tau there (the law without them differs).
    """
    import numpy_law

    from mobman_pin.pipeline import run_scenario
    from mobman_pin.sweep.scenes import SceneSpec, random_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = random_scene(57, SceneSpec(robot="stretch", density=0.05, duration=0.76)).scenario
        run = run_scenario(sc, engine="compiled")
    c, r = run.controller, run.result
    prox, coal_pairs = c.proximity, c.proximity.pairs
    engaged = 0
    for k in np.flatnonzero((r.t > 0.72) & (r.t < 0.76))[::4]:
        q, v = r.q[k], r.v[k]
        ours = _loop_pairs(c, q, sc.rho0)
        monkeypatch.setattr(prox, "pairs", lambda q, update_kinematics=True, cutoff=np.inf, ours=ours: ours)
        # law_at starts the guide afresh: so must the Python law, whose carrot a previous query has moved on
        # (left as it was, it moved tau by 1.2e-4 relative; reset, the engines agree to 1e-15)
        c.guide.reset()
        ref = c(q, v)
        with monkeypatch.context() as m:  # the law without the caps: the numpy reference's, the caps patched out
            m.setattr(numpy_law, "speed_caps_into", lambda *args: 0)
            uncapped_tau = numpy_law.reference_law(c, q, v)[0]  # it resets the guide itself
        monkeypatch.setattr(prox, "pairs", coal_pairs)
        got = loop.law_at(c, q, v)
        scale = max(1.0, float(np.abs(ref.tau).max()))
        assert np.abs(got.tau - ref.tau).max() <= 1e-9 * scale, (r.t[k], got.tau, ref.tau)
        engaged += np.abs(uncapped_tau - ref.tau).max() > 0.1
    assert engaged == 5


def test_the_paper_robot_with_other_tasks_leaves_its_closed_forms():
    """The closed forms hold the paper's X only: with the pose tasks the paper robot runs on the tree kernels,
    held to the Python law per query (its 8 rows against 5 velocities: the DLS's least squares).
    """
    from mobman_pin.scenario import paper_scenario

    sc = paper_scenario().replace(tasks=POSE_TASKS, planner="field")
    robot = build_robot(sc)
    controller = build_controller(robot, sc)
    assert not loop.pack(controller, 1e-3).law.modes.closed
    _, turned = _law_per_query("paper", sc, robot, controller, np.random.default_rng(5))
    assert turned > 0.5


def test_a_goal_output_runs_alike_on_both_engines():
    """A goal output of its own (X_goal, here 5 cm above the goal configuration's A) runs compiled, as on Pinocchio's
    engine: the same states over 4 s to coal's GJK tolerance, and the same goal.
    """
    from mobman_pin.scenario import paper_scenario

    sc = paper_scenario().replace(planner="field", duration=4.0)
    X_goal = build_robot(sc).output(sc.q_goal) + np.array([0.0, 0.0, 0.05, 0.0, 0.0])
    sc = sc.replace(X_goal=X_goal)
    assert choose_engine("auto", build_robot(sc), sc) == "compiled"
    runs = _on_both_engines(sc)
    a, b = runs["compiled"].result, runs["pinocchio"].result
    assert len(a.t) == len(b.t) == 4001 and np.abs(a.q - b.q).max() < 2e-4
    np.testing.assert_array_equal(runs["compiled"].X_d, X_goal)
