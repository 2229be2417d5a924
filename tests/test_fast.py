"""The compiled path gives the same numbers as the Pinocchio path (timings live in benchmarks/)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba", reason="numba is not installed (pip install 'mobman-pin[fast]')")

import compiled_paper as paper  # noqa: E402  (benchmarks/, on the path by conftest.py)

from mobman_pin.engine import closed_forms as fast  # noqa: E402
from mobman_pin.pipeline import build_controller, run_scenario  # noqa: E402

#: the paper's unlimited law with the plain field: what the compiled engine runs
PAPER_LAW = {"limits": False, "escape": "none", "planner": "field"}  # the paper's own law
from mobman_pin.scenario import paper_scenario  # noqa: E402
from mobman_pin.sim.reference import rk4_step  # noqa: E402
from mobman_pin.verify import random_state  # noqa: E402


def test_compiled_terms_match_pinocchio(robot, closed, rng):
    """Reduced dynamics, forward dynamics, kinematics and one RK4 step: <= 1e-10 relative."""
    p = closed.p
    for _ in range(200):
        q, v, tau = random_state(rng)
        Mbar, Vbar, Gbar = fast.reduced(q, v, p)
        rd = robot.reduced_dynamics(q, v)
        for a, b in ((Mbar, rd.Mbar), (Vbar, rd.Vbar), (Gbar, rd.Gbar)):
            assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b))
        vd = robot.forward_dynamics(q, v, tau)
        assert np.max(np.abs(fast.forward_dynamics(q, v, tau, p) - vd)) <= 1e-10 * max(1.0, np.max(np.abs(vd)))
        X, J, Jdv = fast.kinematics(q, v, p, robot.look_ahead)
        np.testing.assert_allclose(X, robot.output(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(J, robot.output_jacobian(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(Jdv, robot.output_jacobian_dot(q, v) @ v, rtol=0, atol=1e-11)
        # the energy from Mbar (the loop's record) against the generated energies
        np.testing.assert_allclose(fast.energy_from(Mbar, q, v, p), fast.energy(q, v, p), rtol=1e-13, atol=1e-12)
        qa, va, wa = fast.rk4_step(q, v, tau, 1e-3, p)
        qb, vb, wb = rk4_step(robot, q, v, tau, 1e-3)
        np.testing.assert_allclose(wa, wb, rtol=0, atol=1e-13)
        np.testing.assert_allclose(qa, qb, rtol=0, atol=1e-12)
        np.testing.assert_allclose(va, vb, rtol=0, atol=1e-10 * max(1.0, np.max(np.abs(vb))))


def test_compiled_law_matches_the_controller(robot, rng):
    sc = paper_scenario().replace(**PAPER_LAW)
    ref = build_controller(robot, sc.replace(obstacles=()))
    att, inv = ref.attractive, ref.inverse
    zero = np.zeros(5)
    for _ in range(100):
        q, v, _ = random_state(rng)
        out = ref(q, v)
        tau, X, Xdot, smin, lam = paper.torque_law(q, v, zero, zero, att.X_d, att.kp, att.kv, inv.epsilon, inv.lambda_max, robot.look_ahead, robot.params.as_tuple(), True, np.eye(5))
        np.testing.assert_allclose(tau, out.tau, rtol=1e-9, atol=1e-9 * max(1.0, np.max(np.abs(out.tau))))
        assert smin == pytest.approx(out.sigma_min, rel=1e-9) and lam == pytest.approx(out.damping, abs=1e-12)


def test_compiled_run_is_the_pinocchio_run(robot):
    """Without obstacles the whole run agrees to <= 1e-9 (measured: 1e-14), converging at the same step."""
    sc = paper_scenario().replace(**PAPER_LAW).replace(obstacles=())
    a = run_scenario(sc, robot=robot, engine="pinocchio").result
    b = run_scenario(sc, robot=robot, engine="compiled").result
    assert a.status == b.status == "converged" and len(a.t) == len(b.t)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.v, a.v, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.tau, a.tau, rtol=0, atol=1e-9)


def test_compiled_controller_per_query_with_obstacles(robot):
    """Per query: at 200 states of the Pinocchio run with obstacles, the compiled law gives the same torque.

    Both paths ask coal the same distance queries, so the difference is the
    closed forms' rounding against Pinocchio's: <= 1e-9 relative to max |tau|.
    """
    sc = paper_scenario().replace(**PAPER_LAW)
    a = run_scenario(sc, robot=robot, engine="pinocchio").result
    ref = build_controller(robot, sc)
    comp = paper.compiled_controller(robot, sc)
    rows = np.linspace(0, len(a.t) - 1, 200).astype(int)
    pushed = 0
    for k in rows:
        x, y = ref(a.q[k], a.v[k]), comp(a.q[k], a.v[k])
        scale = max(1.0, float(np.abs(x.tau).max()))
        assert np.abs(y.tau - x.tau).max() <= 1e-9 * scale, k
        np.testing.assert_array_equal(y.clearance, x.clearance)
        pushed += bool(np.min(x.clearance) < sc.rho0)
    assert pushed >= 50  # the comparison covers states where the repulsion acts


def test_compiled_run_with_obstacles_same_outcome(robot):
    """The whole run with obstacles: the same status and step count, clearances within 1e-5 m, |dq| <= 1e-3.

    Not 1e-9 over the run: near-singular passages amplify rounding (a change from
    LU to Cholesky moves the run by 3e-8), as does coal's own tolerance (1.7e-4).
    """
    a = run_scenario(paper_scenario().replace(**PAPER_LAW), robot=robot, engine="pinocchio").result
    b = run_scenario(paper_scenario().replace(**PAPER_LAW), robot=robot, engine="compiled").result
    assert a.status == b.status == "converged" and len(a.t) == len(b.t)
    assert np.abs(b.q - a.q).max() <= 1e-3
    np.testing.assert_allclose(b.clearance.min(axis=0), a.clearance.min(axis=0), rtol=0, atol=1e-5)


def test_compiled_rollout_is_the_stepwise_run(robot):
    """The whole obstacle-free loop in numba equals the compiled engine driven from Python (step by step)."""
    from mobman_pin.sim.reference import simulate

    sc = paper_scenario().replace(**PAPER_LAW).replace(obstacles=(), duration=2.0)
    controller = paper.compiled_controller(robot, sc)
    ref = simulate(robot, controller, sc.q_start, None, sc.duration, sc.dt, X_d=controller.attractive.X_d, engine=paper.CompiledEngine(robot))
    att = build_controller(robot, sc).attractive
    q, v, tau, X, Xdot, smin, energy = paper.rollout(
        sc.q_start, np.zeros(5), len(ref.t) - 1, sc.dt, att.X_d, att.kp, att.kv, 0.03, 0.03, robot.look_ahead,
        robot.params.as_tuple(), True,
    )  # fmt: skip
    np.testing.assert_array_equal(q, ref.q)
    np.testing.assert_array_equal(tau, ref.tau)
    np.testing.assert_allclose(energy, ref.energy, rtol=1e-12)


def test_compiled_engine_needs_the_paper_robot():
    from mobman_pin import InputError, MobileManipulator
    from mobman_pin.dynamics import description

    other = MobileManipulator.from_urdf(description.default_urdf_path())
    with pytest.raises(InputError, match="the compiled engine holds the paper robot's closed forms only"):
        paper.CompiledEngine(other)


def test_compiled_task_space_and_batch(robot, rng):
    p = robot.params.as_tuple()
    Q = np.array([random_state(rng)[0] for _ in range(50)])
    V, T = rng.normal(size=(50, 5)), rng.normal(size=(50, 5))
    batch = fast.forward_dynamics_batch(Q, V, T, p)
    compared = 0
    for q, v, tau, vd in zip(Q, V, T, batch, strict=True):
        ref = robot.forward_dynamics(q, v, tau)
        assert np.abs(vd - ref).max() <= 1e-10 * max(1.0, np.abs(ref).max())
        if np.linalg.svd(robot.output_jacobian(q), compute_uv=False)[-1] < 1e-3:
            continue  # eq. 8 is ill-conditioned there; the relative comparison says nothing
        ts = robot.task_space_dynamics(q, v)
        M, Vv, G = fast.task_space(q, v, p, robot.look_ahead)
        for a, b in ((M, ts.M), (Vv, ts.V), (G, ts.G)):
            assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max()
        compared += 1
    assert compared >= 40


def test_batch_rollouts_equal_single_rollouts(robot):
    p = robot.params.as_tuple()
    sc = paper_scenario().replace(**PAPER_LAW)
    X_d = np.array([robot.output(sc.q_goal)] * 3)
    kp = np.array([1.0, 2.0, 3.0])
    Q0, V0 = np.array([sc.q_start] * 3), np.zeros((3, 5))
    q_end, v_end = paper.rollout_batch(Q0, V0, 300, 1e-3, X_d, kp, kp, 0.03, 0.03, robot.look_ahead, p, True)
    for i in range(3):
        q, v, *_ = paper.rollout(Q0[i], V0[i], 300, 1e-3, X_d[i], kp[i], kp[i], 0.03, 0.03, robot.look_ahead, p, True)
        np.testing.assert_array_equal(q_end[i], q[-1])
        np.testing.assert_array_equal(v_end[i], v[-1])
