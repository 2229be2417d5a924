"""The whole run in one compiled loop, held to the Python law and to coal: per query, and over the paper run.

Per query the two paths differ only by the distances (coal's GJK at 1e-10
against ours at 1e-11, both within 1e-9 m of each other, ``test_gjk.py``)
and by rounding (closed forms against Pinocchio; the law's leaves are the same
on both, and ``test_law_reference.py`` holds them to a numpy law). The distances agree to 1e-9 m, but the closest points on two curved
surfaces (a link's cylinder against the pillar) are pinned down only to
about sqrt(tolerance x radius), 1e-6 m: the repulsion's direction and lever
arm, and so the torque, agree to 1e-5 relative (measured), inside the issue's
2e-4. Over a run, near-singular passages amplify rounding, so the run is
compared by its outcome: status, convergence time to 1 ms, clearances, |dq|.
"""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import CollisionError, InputError
from mobman_pin.engine import loop
from mobman_pin.geometry.obstacles import Cylinder
from mobman_pin.pipeline import build_controller, run_scenario
from mobman_pin.scenario import build_robot, paper_scenario


@pytest.fixture(scope="module")
def reference():
    """The Pinocchio run of the paper scenario under the paper's field (limits, detour, whole-body repulsion).

    The guided planner's law per query is tests/test_guide.py's.
    """
    sc = paper_scenario().replace(planner="field")
    robot = build_robot(sc)
    return sc, robot, run_scenario(sc, robot=robot, engine="pinocchio")


def _states(run, n):
    rows = np.linspace(0, len(run.result.t) - 1, n).astype(int)
    return [(run.result.q[k], run.result.v[k]) for k in rows]


def _compare(controller, states, rho0):
    """Per query: the compiled law against the Python one; returns how many states the repulsion acted in."""
    pushed = 0
    for q, v in states:
        ref, got = controller(q, v), loop.law_at(controller, q, v)
        scale = max(1.0, float(np.abs(ref.tau_request).max()))
        assert np.abs(got.tau_request - ref.tau_request).max() <= 2e-4 * scale
        assert np.abs(got.tau - ref.tau).max() <= 2e-4 * scale
        assert np.abs(got.clearance - ref.clearance).max() <= 1e-9
        pushed += bool(np.min(ref.clearance) < rho0)
    return pushed


@pytest.mark.parametrize("repulsion", ["whole-body", "paper"])
def test_law_per_query_against_the_python_law(reference, repulsion):
    """At 150 states of the reference run, with the limits and the repulsion on: the same tau* and tau."""
    sc, robot, run = reference
    controller = build_controller(robot, sc, repulsion=repulsion)
    controller.detour = None  # law_at starts with no detour under way: compare the law itself
    pushed = _compare(controller, _states(run, 150), sc.rho0)
    assert pushed >= 80  # the comparison covers states where the repulsion acts (86 of the 150)


def test_inertial_law_per_query_given_the_loop_pairs(reference):
    """The inertial repulsion on the closed forms (its own branch of ``terms.state_into``, with the tree pass).

    Compared given the loop's pairs: with coal's the torque differs by the closest points of a non-unique patch,
    which Lambda_p amplifies (docs/design.md); given the same pairs, 2e-14 relative was seen.
    """
    from test_engine_robots import _loop_pairs

    sc, robot, run = reference
    controller = build_controller(robot, sc, repulsion="inertial")
    controller.detour = None
    prox, coal_pairs = controller.proximity, controller.proximity.pairs
    pushed = 0
    for q, v in _states(run, 40):
        ours = _loop_pairs(controller, q, sc.rho0)
        prox.pairs = lambda q, update_kinematics=True, cutoff=np.inf, ours=ours: ours
        try:
            ref = controller(q, v)
        finally:
            prox.pairs = coal_pairs
        got = loop.law_at(controller, q, v)
        scale = max(1.0, float(np.abs(ref.tau_request).max()))
        assert np.abs(got.tau_request - ref.tau_request).max() <= 1e-9 * scale
        assert np.abs(got.tau - ref.tau).max() <= 2e-4 * scale
        pushed += bool(np.min(ref.clearance) < sc.rho0)
    assert pushed >= 20


def test_law_per_query_at_random_states_near_the_obstacles(reference, rng):
    """Random configurations and speeds around the pillar and the scan: distances, repulsion, holds and the torque QP."""
    sc, robot, _ = reference
    controller = build_controller(robot, sc)
    controller.detour = None
    states, limited = [], 0
    for _ in range(300):
        q = np.empty(6)
        o = sc.obstacles[rng.integers(len(sc.obstacles))]
        centre = o.center if hasattr(o, "center") else o.points.mean(axis=0)
        q[:2] = centre[:2] + rng.uniform(-1.5, 1.5, 2)
        q[2] = rng.uniform(-np.pi, np.pi)
        q[3:] = rng.uniform(-np.pi, np.pi, 3)
        v = rng.normal(scale=2.0, size=5)
        clear = controller.proximity.clearances(controller.proximity.pairs(q))
        if np.min(clear) <= 0.0:
            continue
        states.append((q, v))
        limited += bool(np.any(np.abs(controller(q, v).tau_request) > robot.effort_limit))
    assert len(states) >= 150 and limited >= 20  # the torque QP is exercised, not only the plain law
    assert _compare(controller, states, sc.rho0) >= 100


def test_clearances_per_query_along_the_run_against_coal(reference):
    """The loop's recorded clearance at every 20th step equals coal's at the same q: coherence skips nothing that matters."""
    sc, robot, _ = reference
    run = run_scenario(sc, robot=robot, engine="compiled")
    prox = run.controller.proximity
    rows = range(0, len(run.result.t), 20)
    for k in rows:
        ref = prox.clearances(prox.pairs(run.result.q[k]))
        assert np.abs(run.result.clearance[k] - ref).max() <= 1e-9, k
    assert len(rows) > 1000


def test_default_run_same_outcome_as_pinocchio(reference):
    """The issue's run-level figures: status, convergence time to 1 ms, clearances within 1e-5 m, |dq| <= 1e-3."""
    sc, robot, ref = reference
    got = run_scenario(sc, robot=robot, engine="compiled")
    a, b = ref.result, got.result
    assert got.engine_name == "compiled" and ref.engine_name == "pinocchio"
    assert a.status == b.status == "converged"
    assert abs(len(a.t) - len(b.t)) <= 1  # converged at the same time, to the step (1 ms)
    n = min(len(a.t), len(b.t))
    assert np.abs(b.q[:n] - a.q[:n]).max() <= 1e-3
    np.testing.assert_allclose(b.clearance.min(axis=0), a.clearance.min(axis=0), rtol=0, atol=1e-5)
    assert b.summary()["limits"]["max_torque_ratio"] == pytest.approx(a.summary()["limits"]["max_torque_ratio"], rel=1e-3)


def test_auto_takes_the_compiled_loop_for_the_default_paper_run(reference):
    from mobman_pin.pipeline import choose_engine

    sc, robot, _ = reference
    assert choose_engine("auto", robot, sc) == "compiled"
    assert choose_engine("auto", robot, sc.replace(escape="circulation")) == "pinocchio"


def test_collision_stops_the_loop_with_the_rows_computed(reference):
    """An obstacle across the path: a CollisionError naming it, with the partial result, as the Python path says it."""
    sc, robot, _ = reference
    wall = Cylinder(center=np.array([1.5, 1.2, 0.5]), radius=0.3, height=1.0, name="wall")  # on the way to the goal
    sc = sc.replace(obstacles=(wall,), k0=0.0, limits=False, escape="none", duration=5.0)
    runs = {e: run_scenario(sc, robot=robot, engine=e) for e in ("pinocchio", "compiled")}
    for run in runs.values():
        assert isinstance(run.error, CollisionError) and run.result.status == "collision"
        assert run.result.message.startswith("collision with obstacle 'wall' at t = ")
        assert len(run.result.t) > 100 and run.result.clearance[-1, 0] <= 0.0
    a, b = runs["pinocchio"].result, runs["compiled"].result
    assert len(a.t) == len(b.t)  # the same step: contact reads as zero distance in both


def test_unsupported_laws_are_refused_with_the_reason(reference):
    sc, robot, _ = reference
    controller = build_controller(robot, sc.replace(escape="circulation"))
    with pytest.raises(InputError) as err:
        loop.simulate_compiled(controller, sc.q_start, duration=1.0, dt=1e-3)
    assert str(err.value) == "the compiled engine has the detour and no escape (pass --escape detour or none)"
    with pytest.raises(InputError, match=r"^duration must be a positive finite number, got -1.0$"):
        loop.simulate_compiled(build_controller(robot, sc), sc.q_start, duration=-1.0, dt=1e-3)


@pytest.mark.parametrize("planner", ["field", "guided"])
def test_batch_equals_the_runs_one_by_one(reference, planner):
    """simulate_batch (one thread per core over the runs) gives each run's outcome exactly as simulate_compiled does."""
    sc, robot, _ = reference
    sc = sc.replace(duration=2.0, planner=planner)
    controller = build_controller(robot, sc)
    kps = np.array([1.0, 2.0, 3.5])
    starts = np.tile(sc.q_start, (3, 1))
    starts[2, 1] = 0.3
    batch = loop.simulate_batch(controller, starts, duration=sc.duration, dt=sc.dt, kp=kps, kv=kps)
    for i in range(3):
        one = run_scenario(sc.replace(kp=kps[i], kv=kps[i], q_start=starts[i]), robot=robot, engine="compiled").result
        assert batch.status[i] == one.status and batch.steps[i] == len(one.t)
        np.testing.assert_array_equal(batch.q[i], one.q[-1])
        np.testing.assert_array_equal(batch.min_clearance[i], one.clearance.min(axis=0))
    assert len(set(map(tuple, batch.q))) == 3  # the gains and starts reached the runs
    with pytest.raises(InputError, match=r"^kp must be finite, of shape \(3,\) or \(3, 5\), got shape \(2,\)$"):
        loop.simulate_batch(controller, starts, duration=1.0, dt=sc.dt, kp=kps[:2])


def test_the_paper_robot_through_the_tree_kernels(reference, rng):
    """The loop on the tree kernels (as for every other robot) = on the closed forms: per query to 1e-9, and the run's outcome."""
    sc, robot, ref = reference
    controller = build_controller(robot, sc)
    controller.detour = None
    for q, v in _states(ref, 40):
        closed, tree = loop.law_at(controller, q, v), loop.law_at(controller, q, v, closed_forms=False)
        scale = max(1.0, float(np.abs(closed.tau_request).max()))
        assert np.abs(tree.tau_request - closed.tau_request).max() <= 1e-9 * scale
        assert np.abs(tree.X - closed.X).max() <= 1e-12
    controller = build_controller(robot, sc)
    P = loop.pack(controller, sc.dt, closed_forms=False)
    got = loop.simulate_compiled(controller, sc.q_start, duration=sc.duration, dt=sc.dt, packed=P)
    assert got.status == ref.result.status == "converged"
    assert abs(len(got.t) - len(ref.result.t)) <= 1
    assert np.abs(got.energy_balance).max() <= 1e-6  # the tree's energy and RK4 balance the torques' work


@pytest.mark.parametrize("limit", [{"max_torque": 2.0}, {"max_speed": 0.5}])
def test_the_loop_stops_on_a_blow_up_where_the_reference_does(reference, limit):
    """The loop's own reductions of |tau| and |v| (stop_check's inputs, written out there) stop it at the reference's step."""
    from mobman_pin.sim.stop import StopCriteria

    sc, robot, _ = reference
    stop = StopCriteria(**limit)
    ref = run_scenario(sc.replace(duration=3.0), robot=robot, engine="pinocchio", stop=stop)
    got = run_scenario(sc.replace(duration=3.0), robot=robot, engine="compiled", stop=stop)
    assert ref.result.status == got.result.status == "diverged", (ref.result.message, got.result.message)
    assert got.result.message == ref.result.message and len(got.result.t) == len(ref.result.t)
