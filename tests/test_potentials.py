"""Potentials (eq. 11-14) against finite differences of their own potentials."""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import ScenarioError
from mobman_pin.control.potentials import Attractive, Firas, pair_push
from mobman_pin.geometry.obstacles import Sphere


def test_attractive_force_is_minus_gradient_plus_damping(rng):
    att = Attractive(rng.normal(size=5), kp=2.0, kv=1.5)
    h = 1e-6
    for _ in range(20):
        X, Xdot = rng.normal(size=5), rng.normal(size=5)
        grad = np.array([(att.potential(X + h * e) - att.potential(X - h * e)) / (2 * h) for e in np.eye(5)])
        np.testing.assert_allclose(att.force(X, np.zeros(5)), -grad, atol=1e-7)
        np.testing.assert_allclose(att.force(X, Xdot) - att.force(X, np.zeros(5)), -1.5 * Xdot, atol=1e-14)


def test_firas_force_is_minus_gradient_of_eq13(rng):
    """F = -d/dx phi_o(rho(x)) for a point x near a sphere (rho by coal), tolerance 1e-5 relative."""
    obs = Sphere(center=np.array([1.0, 2.0, 0.5]), radius=0.4)
    firas = Firas(k0=1.3, rho0=0.8)
    h = 1e-6

    def phi(x):
        return firas.potential(obs.distance_to_point(x).distance)

    for _ in range(20):
        direction = rng.normal(size=3)
        x = obs.center + (0.4 + rng.uniform(0.05, 0.75)) * direction / np.linalg.norm(direction)
        pr = obs.distance_to_point(x)
        F = firas.force(pr.distance, pr.gradient)
        fd = -np.array([(phi(x + h * e) - phi(x - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(F, fd, rtol=1e-5, atol=1e-8)
        assert F @ (x - obs.center) > 0  # eq. 14 pushes away from the obstacle


def test_firas_outside_influence_is_zero():
    firas = Firas(k0=1.0, rho0=0.5)
    assert firas.magnitude(0.5000001) == 0.0 and firas.potential(0.6) == 0.0
    assert firas.magnitude(0.5) == 0.0  # continuous at rho0
    assert firas.magnitude(0.25) == pytest.approx((4.0 - 2.0) / 0.0625)
    assert firas.potential(0.0) == np.inf and firas.magnitude(-0.1) == np.inf
    assert Firas(k0=0.0).magnitude(-0.1) == 0.0  # no repulsion at all: never inf * 0


def test_critical_damping():
    assert Attractive.critical_damping(4.0) == 4.0


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: Attractive(np.zeros(5), kp=0.0), "kp must be a finite number > 0, got 0.0"),
        (lambda: Attractive(np.zeros(5), kp=1.0, kv=-1.0), "kv must be a finite number >= 0, got -1.0"),
        (lambda: Attractive([0.0, np.nan]), "X_d must be a finite vector, got [0.0, nan]"),
        (lambda: Firas(k0=-1.0), "k0 must be a finite number >= 0, got -1.0"),
        (lambda: Firas(rho0=0.0), "rho0 must be a finite number > 0, got 0.0"),
        (lambda: Firas(rho0=np.inf), "rho0 must be a finite number > 0, got inf"),
    ],
)
def test_bad_gains(build, message):
    with pytest.raises(ScenarioError) as err:
        build()
    assert str(err.value) == message


def test_a_pairs_push_is_firas_along_its_offset_and_nothing_at_contact():
    """By hand: k0 = 2, rho0 = 0.5, d = 0.1: |F| = 2 (10 - 2) / 0.01 = 1600 along an offset of length 0.5, so f = 3200.

    At and beyond rho0, at contact or penetration (d <= 0: no normal) and for a zero offset, no push.
    """
    assert pair_push(0.1, 0.3, 0.4, 0.0, 2.0, 0.5) == pytest.approx(3200.0, rel=1e-15)
    assert pair_push(0.1, 0.0, 0.0, -0.2, 2.0, 0.5) == pytest.approx(8000.0, rel=1e-15)
    for d, e in ((0.5, (0.3, 0.4, 0.0)), (0.7, (0.3, 0.4, 0.0)), (0.0, (0.3, 0.4, 0.0)), (-0.01, (0.3, 0.4, 0.0)), (0.1, (0.0, 0.0, 0.0))):
        assert pair_push(d, *e, 2.0, 0.5) == 0.0, (d, e)
