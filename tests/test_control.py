"""The torque law: DLS inverse, whole-body repulsion as a gradient, printed vs corrected."""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import ScenarioError
from mobman_pin.control.controller import (
    ControllerSettings,
    DampedInverse,
    PotentialFieldController,
)
from mobman_pin.control.potentials import Attractive, Firas
from mobman_pin.geometry.obstacles import Box, Cylinder
from mobman_pin.scenario import paper_configuration
from mobman_pin.verify import random_state


def test_dls_is_the_exact_inverse_away_from_singularities(rng):
    dls = DampedInverse(epsilon=0.03, lambda_max=0.03)
    for _ in range(20):
        J = rng.normal(size=(5, 5)) + 3 * np.eye(5)
        b = rng.normal(size=5)
        scale = rng.uniform(0.5, 10, 5)
        x, smin, lam = dls.solve(J, b, scale)
        assert smin > 0.03 and lam == 0.0
        np.testing.assert_allclose(J @ x, b, rtol=1e-10, atol=1e-12)


def test_dls_bounded_at_a_singularity():
    dls = DampedInverse(epsilon=0.03, lambda_max=0.03)
    J = np.diag([1.0, 1.0, 1.0, 1.0, 0.0])
    x, smin, lam = dls.solve(J, np.ones(5), np.ones(5))
    assert smin == 0.0 and lam == pytest.approx(0.03)
    np.testing.assert_allclose(x, [1 / (1 + 0.03**2)] * 4 + [0])  # the singular direction gets nothing
    J[4, 4] = 0.015  # halfway: lambda^2 = lambda_max^2 (1 - 1/4)
    x, smin, lam = dls.solve(J, np.ones(5), np.ones(5))
    assert lam**2 == pytest.approx(0.03**2 * 0.75)
    assert x[4] == pytest.approx(0.015 / (0.015**2 + lam**2))


def _controller(robot, obstacles, repulsion="whole-body", law="corrected", k0=1.0):
    X_d = robot.output(paper_configuration(5, 4, 30, (60, 10, 20)))
    return PotentialFieldController(robot, Attractive(X_d, 2.0, 2.0), obstacles, ControllerSettings(firas=Firas(k0, 1.0), repulsion=repulsion, law=law))


def test_whole_body_repulsion_is_minus_gradient_of_the_barrier(robot):
    """Gamma_rep = -S^T d/dq sum phi_o(rho_pair(q)), by central differences along the columns of S."""
    obstacles = [Cylinder(center=np.array([1.05, 0.55, 0.4]), radius=0.15, height=1.0, name="c"),
                 Box(center=np.array([0.35, -0.6, 0.3]), size=(0.3, 0.3, 0.3), name="b")]  # fmt: skip
    with_rep = _controller(robot, obstacles)
    without = _controller(robot, obstacles, k0=0.0)
    q = np.array([0.0, 0.0, 0.1, 0.3, 0.5, 0.4])
    v = np.zeros(5)
    pairs = with_rep.proximity.pairs(q)
    assert sum(p.distance < 1.0 for p in pairs) >= 6  # several links inside rho0 ...
    assert min(p.distance for p in pairs) > 0.1  # ... and none touching
    gamma = with_rep(q, v).tau - without(q, v).tau  # the repulsion's share of the torque

    def barrier(qq):
        return sum(with_rep.firas.potential(p.distance) for p in with_rep.proximity.pairs(qq))

    S = robot.S(q)
    h = 1e-6
    fd = -np.array([(barrier(q + h * S[:, j]) - barrier(q - h * S[:, j])) / (2 * h) for j in range(5)])
    np.testing.assert_allclose(gamma, fd, rtol=1e-4, atol=1e-6)


def test_corrected_law_holds_the_goal_printed_law_falls(robot):
    """At the goal at rest F_art = 0: the corrected tau = Gbar keeps v' = 0; the printed law lets it fall (E13)."""
    q = paper_configuration(5, 4, 30, (60, 10, 20))
    v = np.zeros(5)
    tau_c = _controller(robot, [], law="corrected")(q, v).tau
    tau_p = _controller(robot, [], law="printed")(q, v).tau
    np.testing.assert_allclose(robot.forward_dynamics(q, v, tau_c), 0.0, atol=1e-12)
    np.testing.assert_allclose(tau_c - tau_p, robot.reduced_dynamics(q, v).Gbar, atol=1e-12)
    assert np.abs(robot.forward_dynamics(q, v, tau_p)).max() > 1.0  # rad/s^2: the arm drops


def test_law_gives_commanded_output_acceleration(robot, rng):
    """Away from singularities, Xdd = F_art exactly (eq. 8 with tau = Bbar^-1 (M F + V + G))."""
    c = _controller(robot, [])
    checked = 0
    for _ in range(20):
        q, v, _ = random_state(rng)
        out = c(q, v)
        if out.damping > 0:
            continue  # near a singularity the DLS law trades exactness for bounded torque
        vdot = robot.forward_dynamics(q, v, out.tau)
        Xdd = robot.output_jacobian(q) @ vdot + robot.output_jacobian_dot(q, v) @ v
        np.testing.assert_allclose(Xdd, c.attractive.force(out.X, out.Xdot), rtol=1e-8, atol=1e-8)
        checked += 1
    assert checked >= 15


def test_paper_repulsion_pushes_A_and_the_base_away(robot):
    """Paper mode (eq. 10, sign corrected): the repulsion adds to X'' exactly the FIRAS acceleration away from
    the obstacle, k0 (1/rho - 1/rho0) / rho^2 along the outward normal, at A (3-D) and at the base point (2-D).

    A tall pillar at x = 1.2 (radius 0.2) beside A at x = 0.855: rho_A = 0.145 m and the normal is -x by
    geometry; the base point is at x = 0.2, its disc of radius base_radius closer still.
    """
    obstacle = [Cylinder(center=np.array([1.2, 0.0, 0.4]), radius=0.2, height=2.0, name="c")]
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.5, 0.5])
    v = np.zeros(5)
    paper = _controller(robot, obstacle, repulsion="paper")
    free = _controller(robot, [], repulsion="paper")
    a, b = paper(q, v), free(q, v)
    assert a.damping == 0.0  # the exact inverse: X'' = F_art
    J, _Jdot = robot.output_jacobian(q), robot.output_jacobian_dot(q, v)
    dXdd = J @ (robot.forward_dynamics(q, v, a.tau) - robot.forward_dynamics(q, v, b.tau))
    A = robot.end_effector(q)
    rho_A = 1.2 - 0.2 - A[0]
    rho_base = 1.2 - 0.2 - robot.look_ahead - paper.base_radius
    assert 0.1 < rho_A < 1.0 and 0.0 < rho_base < 1.0  # both inside rho0 = 1 m
    push = lambda rho: 1.0 * (1.0 / rho - 1.0) / rho**2  # noqa: E731  k0 = 1, rho0 = 1
    np.testing.assert_allclose(dXdd, [-push(rho_A), 0.0, 0.0, -push(rho_base), 0.0], rtol=1e-9, atol=1e-9)
    assert paper.base_radius > robot.look_ahead  # the platform's extent about the base point


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"law": "exact"}, "law='exact' is not a torque law; choose one of ['corrected', 'printed']"),
        ({"repulsion": "links"}, "repulsion='links' is not a repulsion model; choose one of ['whole-body', 'inertial', 'paper']"),
    ],
)
def test_bad_choices(robot, kwargs, message):
    with pytest.raises(ScenarioError) as err:
        PotentialFieldController(robot, Attractive(np.zeros(5)), [], ControllerSettings(**kwargs))
    assert str(err.value) == message


def test_goal_of_wrong_size(robot):
    with pytest.raises(ScenarioError, match=r"^X_d must have 5 entries \(the task rows \['A.x', 'A.y', 'A.z', 'L.x', 'L.y'\]\), got 3$"):
        PotentialFieldController(robot, Attractive(np.zeros(3)))


def test_broad_phase_keeps_every_pair_that_matters(robot, rng):
    """With a cutoff, every pair within it and every obstacle's exact clearance are still computed."""
    from mobman_pin.scenario import paper_scenario

    prox = _controller(robot, paper_scenario().obstacles).proximity
    for _ in range(100):
        q = np.concatenate([rng.uniform(-0.5, 5.5, 2), rng.uniform(-np.pi, np.pi, 4)])
        full = prox.pairs(q)
        culled = prox.pairs(q, cutoff=0.5)
        assert len(full) == 12 and len(culled) <= 12
        np.testing.assert_array_equal(prox.clearances(full), prox.clearances(culled))
        kept = {(p.obstacle, p.link): p.distance for p in culled}
        for p in full:
            if p.distance < 0.5:
                assert kept[(p.obstacle, p.link)] == p.distance


def test_the_law_follows_a_guide_replaced_after_a_call():
    """The controller keeps its law between calls, and builds it again when its guide is replaced."""
    from mobman_pin.pipeline import build_controller
    from mobman_pin.scenario import build_robot, paper_scenario

    sc = paper_scenario()
    robot = build_robot(sc)
    guided, plain = build_controller(robot, sc), build_controller(robot, sc)
    q, v = sc.q_start + 0.05, np.full(robot.nv, 0.1)
    before = guided(q, v).tau
    guided.guide = plain.guide = None
    after, expected = guided(q, v).tau, plain(q, v).tau
    assert np.abs(before - after).max() > 1e-3  # the guided law differs from the field's
    np.testing.assert_array_equal(after, expected)
