"""The controller's law (the compiled leaves of :mod:`mobman_pin.control.law`) held to the numpy reference per query.

The controller and the compiled loop call the same leaves, so the engine comparisons (``test_loop.py``,
``test_engine_robots.py``) hold the kinematics, the dynamics and the pairs. This file holds the law's
composition itself to ``tests/numpy_law.py``: numpy's SVD instead of the warm-started Jacobi, LAPACK's
solves, the held joints removed by index sets. They agree to rounding; 1e-9 relative leaves six orders of
magnitude above the 1e-15 seen, and a wrong sign or a lost term is 1e-2 or more.

Each case counts the states where the branch it is there for ran (joints held, the torque QP active, the
repulsion acting, the null space in use), so that no comparison can pass by skipping.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numpy_law import reference_law

from mobman_pin.control.tasks import BasePoint, FrameOrientation, FramePosition
from mobman_pin.pipeline import build_controller
from mobman_pin.scenario import build_robot, load_scenario, paper_scenario, shipped_scenario


def _states(robot, sc, controller, rng, n, speed):
    """Random states within 1.2 m of an obstacle (any, when there are several), in the joint ranges, no contact."""
    lo = np.where(np.isfinite(robot.joint_lower), robot.joint_lower, -np.pi)
    hi = np.where(np.isfinite(robot.joint_upper), robot.joint_upper, np.pi)
    out = []
    while len(out) < n:
        o = sc.obstacles[rng.integers(len(sc.obstacles))]
        centre = o.center if hasattr(o, "center") else o.points.mean(axis=0)
        q = np.concatenate([centre[:2] + rng.uniform(-1.2, 1.2, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(lo, hi)])
        if np.min(controller.proximity.clearances(controller.proximity.pairs(q))) <= 0.0:
            continue
        out.append((q, rng.normal(0.0, speed, robot.nv)))
    return out


def _compare(controller, states):
    """The controller against the reference at each state; returns the counts of the branches seen."""
    seen = {"held": 0, "qp": 0, "pushed": 0, "parked": 0}
    robot, limits = controller.robot, controller.limits
    for q, v in states:
        if controller.guide is not None:
            controller.guide.reset()  # the reference steps the guide from its reset state
        got = controller(q, v)
        tau, tau_star, smin, lam = reference_law(controller, q, v)
        scale = max(1.0, float(np.abs(tau_star).max()))
        assert np.abs(got.tau_request - tau_star).max() <= 1e-9 * scale, (got.tau_request, tau_star)
        assert np.abs(got.tau - tau).max() <= 1e-9 * scale, (got.tau, tau)
        assert got.sigma_min == pytest.approx(smin, rel=1e-9, abs=1e-12)
        assert got.damping == pytest.approx(lam, rel=1e-9, abs=1e-12)
        if limits is not None:
            seen["held"] += bool(np.any(limits.barrier(q[3:], v[2:], robot.joint_lower, robot.joint_upper, robot.velocity_limit)[0]))
        seen["qp"] += bool(np.any(tau != tau_star))
        seen["pushed"] += bool(len(got.clearance) and np.min(got.clearance) < controller.firas.rho0)
        seen["parked"] += bool(controller.guide is not None and controller.guide.park[0] != 0.0)
    return seen


@pytest.fixture(scope="module")
def paper():
    sc = paper_scenario().replace(planner="field")
    return sc, build_robot(sc)


@pytest.mark.parametrize("repulsion", ["whole-body", "paper"])
def test_the_paper_robots_law_with_limits(paper, repulsion, rng):
    """Square J: the holds (fast joints), the QP (large errors), the repulsion near the pillar and the scan."""
    sc, robot = paper
    controller = build_controller(robot, sc, repulsion=repulsion)
    controller.detour = None  # the reference has no detour under way
    seen = _compare(controller, _states(robot, sc, controller, rng, 80, 2.0))
    assert seen["held"] >= 8 and seen["qp"] >= 3 and seen["pushed"] >= 40, seen  # 15, 7 (22 paper), 73 seen


def test_the_paper_robots_law_unlimited_and_printed(paper, rng):
    """No limits, no Gbarbar: eq. 8 as printed, through the same leaves."""
    sc, robot = paper
    controller = build_controller(robot, sc.replace(limits=False), law="printed")
    controller.detour = None
    seen = _compare(controller, _states(robot, sc, controller, rng, 40, 1.0))
    assert seen["pushed"] >= 20, seen  # 39 seen


def test_the_guided_law_on_the_route_and_parking(paper, rng):
    """The guided planner: the carrot from the route's start, and the parking servo near the goal."""
    sc = paper_scenario()
    robot = paper[1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        controller = build_controller(robot, sc)
    far = _states(robot, sc, controller, rng, 20, 2.0)
    near = [(sc.q_goal + rng.uniform(-0.1, 0.1, 6), rng.normal(0.0, 3.0, 5)) for _ in range(30)]
    seen = _compare(controller, far + near)
    assert seen["parked"] >= 15 and seen["held"] >= 5 and seen["pushed"] >= 5, seen


@pytest.mark.parametrize("name", ["tiago", "stretch"])
@pytest.mark.parametrize("repulsion", ["whole-body", "inertial"])
def test_a_redundant_robots_law(name, repulsion, rng):
    """nv > m: the null-space posture, in the free columns' null space when joints are held; the pose tasks on TIAGo."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the URDFs' inertia and wheel-effort warnings
        sc = load_scenario(shipped_scenario(name)).replace(planner="field")
        if name == "tiago":
            sc = sc.replace(tasks=(FramePosition(), FrameOrientation(), BasePoint()))
        robot = build_robot(sc)
        controller = build_controller(robot, sc, repulsion=repulsion)
    controller.detour = None
    assert controller.redundant
    seen = _compare(controller, _states(robot, sc, controller, rng, 40, 0.5))
    assert seen["held"] >= 15 and seen["pushed"] >= 20, seen  # 36-38 and 38 seen
