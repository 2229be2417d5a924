"""The compiled SO(3) maps (mobman_pin.numerics.so3) against Pinocchio's exp3 and log3, per query."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from mobman_pin.numerics import so3


def _log(R: np.ndarray) -> np.ndarray:
    w = np.empty(3)
    so3.log_into(np.ascontiguousarray(R), w)
    return w


def _exp(w: np.ndarray) -> np.ndarray:
    R = np.empty((3, 3))
    so3.exp_into(float(w[0]), float(w[1]), float(w[2]), R)
    return R


def _axes(rng, n):
    k = rng.normal(size=(n, 3))
    return k / np.linalg.norm(k, axis=1, keepdims=True)


# angles from 1e-9 rad to pi - 1e-7: the series near 0, the generic branch, the symmetric part near pi
ANGLES = [1e-9, 1e-6, 5e-5, 2e-4, 0.3, 1.0, 2.5, math.pi - 0.05, math.pi - 5e-3, math.pi - 1e-4, math.pi - 1e-7]


@pytest.mark.parametrize("angle", ANGLES)
def test_log_and_exp_are_pinocchios(angle):
    rng = np.random.default_rng(int(angle * 1e6) % 2**32)
    checked = 0
    for k in _axes(rng, 20):
        w = angle * k
        R_pin = pin.exp3(w)
        np.testing.assert_allclose(_exp(w), R_pin, rtol=0, atol=1e-15)
        np.testing.assert_allclose(_log(R_pin), w, rtol=0, atol=1e-13)  # the truth: w itself
        # Pinocchio's own log3 is off the truth by up to 2.8e-11 rad at pi - 5e-3 (this module's: 4e-14)
        np.testing.assert_allclose(_log(R_pin), pin.log3(R_pin), rtol=0, atol=1e-10)
        checked += 1
    assert checked == 20


def test_log_at_pi_is_pi_about_the_axis_up_to_its_sign():
    """At pi the rotation vector's sign is open (R = R^T): either is pi k."""
    for k in _axes(np.random.default_rng(3), 20):
        w = _log(pin.exp3(math.pi * k))
        assert np.linalg.norm(w) == pytest.approx(math.pi, abs=1e-7)
        assert min(np.linalg.norm(w - math.pi * k), np.linalg.norm(w + math.pi * k)) < 1e-7
        np.testing.assert_allclose(_exp(w), pin.exp3(math.pi * k), atol=1e-12)


def test_error_is_the_world_rotation_from_the_goal():
    rng = np.random.default_rng(7)
    R, Rd, E, e = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    for _ in range(50):
        w, w_d = rng.uniform(-2.0, 2.0, 3), rng.uniform(-2.0, 2.0, 3)
        so3.error_into(w, w_d, R, Rd, E, e)
        np.testing.assert_allclose(e, pin.log3(pin.exp3(w) @ pin.exp3(w_d).T), atol=1e-12)
