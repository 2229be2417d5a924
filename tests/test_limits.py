"""The torque QP and the joint holds: against proxsuite, the unconstrained law kept, limits obeyed."""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import ScenarioError
from mobman_pin.control.limits import Limits, box_qp, limit_torque, speed_caps_into


def _random_qp(rng, n):
    A = rng.normal(size=(n, n))
    H = A @ A.T + 0.1 * np.eye(n)
    x_star = rng.normal(scale=3.0, size=n)
    bound = rng.uniform(0.5, 2.0, n)
    bound[rng.random(n) < 0.2] = np.inf  # some unlimited entries, like wheels without an effort limit
    return H, x_star, -bound, bound


def test_box_qp_matches_proxsuite(rng):
    """The active-set solution equals proxsuite's (a second, independent solver) to its tolerance (1e-9)."""
    proxsuite = pytest.importorskip("proxsuite")
    compared = 0
    for n in (2, 5, 9, 12):
        for _ in range(25):
            H, x_star, lo, hi = _random_qp(rng, n)
            x, iters = box_qp(H, x_star, lo, hi)
            qp = proxsuite.proxqp.dense.QP(n, 0, n)
            qp.settings.eps_abs = 1e-12
            big = 1e20
            qp.init(H, -H @ x_star, None, None, np.eye(n), np.where(np.isfinite(lo), lo, -big), np.where(np.isfinite(hi), hi, big))
            qp.solve()
            ref = qp.results.x
            assert np.abs(x - ref).max() <= 1e-7 * max(1.0, np.abs(ref).max())
            assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12) and iters < 100
            compared += 1
    assert compared == 100


def test_box_qp_returns_a_feasible_target_unchanged(rng):
    H, x_star, _, _ = _random_qp(rng, 6)
    x, iters = box_qp(H, x_star, x_star - 1.0, x_star + 1.0)
    assert np.array_equal(x, x_star) and iters == 1


def test_limit_torque_is_the_law_when_within_limits(rng):
    A = rng.normal(size=(5, 5))
    M = A @ A.T + np.eye(5)
    J = rng.normal(size=(3, 5))
    tau_star = rng.normal(size=5)
    tau, iters = limit_torque(tau_star, M, J, np.full(5, 10.0), 0.1)
    assert np.array_equal(tau, tau_star) and iters == 0


def test_limit_torque_keeps_the_task_better_than_clipping(rng):
    """When limits bind, the QP's task acceleration error J M^-1 (tau - tau*) beats the clipped torque's."""
    better = 0
    for _ in range(50):
        A = rng.normal(size=(6, 6))
        M = A @ A.T + np.eye(6)
        J = rng.normal(size=(3, 6))
        tau_star = rng.normal(scale=5.0, size=6)
        tau_max = np.full(6, 2.0)
        tau, _ = limit_torque(tau_star, M, J, tau_max, 1e-3)
        assert np.all(np.abs(tau) <= tau_max + 1e-12)
        lost = lambda t: np.linalg.norm(J @ np.linalg.solve(M, t - tau_star))  # noqa: E731
        assert lost(tau) <= lost(np.clip(tau_star, -tau_max, tau_max)) * (1 + 1e-9)
        better += lost(tau) < 0.9 * lost(np.clip(tau_star, -tau_max, tau_max))
    assert better > 25  # clipping usually costs the task much more


def test_holds_brake_before_the_range_limit():
    lim = Limits(brake=2.0, damping=20.0, buffer=0.0)
    lower, upper, speed = np.array([-1.0]), np.array([1.0]), np.array([np.inf])
    # 0.5 from the upper limit, sqrt(2 * 2 * 0.5) = 1.41 rad/s may still be used
    held, a = lim.barrier(np.array([0.5]), np.array([1.3]), lower, upper, speed)
    assert not held[0] and a[0] == 0.0
    held, a = lim.barrier(np.array([0.5]), np.array([1.5]), lower, upper, speed)
    assert held[0] and a[0] == pytest.approx(-20.0 * (1.5 - np.sqrt(2.0)) - 2.0)
    # moving away from a limit is never held; past it, the joint is sent back
    assert not lim.barrier(np.array([0.99]), np.array([-2.0]), lower, upper, speed)[0][0]  # 1.99 from the lower limit: 2.8 allowed
    held, a = lim.barrier(np.array([1.02]), np.array([0.0]), lower, upper, speed)
    assert held[0] and a[0] < 0.0


def test_holds_cap_the_speed():
    lim = Limits(speed_fraction=0.9)
    held, a = lim.barrier(np.zeros(2), np.array([1.0, -0.5]), np.full(2, -np.inf), np.full(2, np.inf), np.array([1.0, 1.0]))
    assert held.tolist() == [True, False] and a[0] == pytest.approx(-lim.damping * 0.1)


def test_speed_caps_bound_the_acceleration_the_repulsion_asks():
    """Cap 0.95 rad/s, damping 20/s: a joint at -0.94 may accelerate outward at 20 * 0.01 = 0.2 rad/s^2 at most; a
    fold of -30 rad/s^2 (a repulsion on a light joint) is held at -0.2. Inward, up to 20 * 1.89 = 37.8 rad/s^2. The
    wheels (the first two) and the joints held already are left alone; an unlimited joint is never capped.
    """
    qdot = np.array([5.0, -5.0, -0.94, -0.94, 0.5, 0.0])
    vdot = np.array([100.0, -100.0, 0.0, 0.0, 0.0, 0.0])
    fold = np.array([0.0, 0.0, -30.0, 37.0, 0.0, 1e6])
    speed = np.array([1.0, 1.0, 1.0, np.inf])
    held, out = np.array([False, False, True, False]), np.array([0.0, 0.0, 7.0, 0.0])
    assert speed_caps_into(qdot, speed, 0.95, 20.0, vdot, fold, held, out) == 1
    assert held.tolist() == [True, False, True, False] and out[0] == pytest.approx(-20.0 * (-0.94 + 0.95)) and out[2] == 7.0
    fold[3] = 38.0  # past 37.8 inward
    assert speed_caps_into(qdot, speed, 0.95, 20.0, vdot, fold, held, out) == 1 and out[1] == pytest.approx(-20.0 * (-0.94 - 0.95))


def test_bad_limit_settings():
    with pytest.raises(ScenarioError, match=r"^Limits.brake must be a finite number > 0, got -1.0$"):
        Limits(brake=-1.0)
