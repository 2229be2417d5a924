"""The differential-drive constraint: A S = 0, S^T B = I, rolling without slip."""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import DifferentialDrive, InputError
from mobman_pin.nonholonomic import project, task_space

from mobman_pin.verify import random_state


@pytest.fixture
def drive() -> DifferentialDrive:
    return DifferentialDrive(R=0.12, D=0.3, n_arm=3)


def test_S_spans_the_null_space_of_A(drive, rng):
    for _ in range(100):
        q, _, _ = random_state(rng)
        A, S = drive.constraint_matrix(q), drive.S(q)
        np.testing.assert_allclose(A @ S, 0.0, atol=1e-15)
        assert np.linalg.matrix_rank(S) == 5  # a basis: nq - 1 = 5 independent columns


def test_ST_B_is_identity(drive, rng):
    for _ in range(100):
        q, _, _ = random_state(rng)
        np.testing.assert_allclose(drive.S(q).T @ drive.B(q), np.eye(5), atol=1e-14)


def test_wheels_roll_without_slip(drive, rng):
    """Independent kinematics: the wheel centres at P -+ D n move at R w along the heading."""
    for _ in range(50):
        q, v, _ = random_state(rng)
        qdot = drive.S(q) @ v
        heading = np.array([np.cos(q[2]), np.sin(q[2])])
        left_normal = np.array([-np.sin(q[2]), np.cos(q[2])])
        for sign, w in ((-1.0, v[0]), (1.0, v[1])):  # right wheel at -D, left at +D
            # velocity of the point P + sign D n: Pdot + phidot * d/dphi (sign D n)
            vel = qdot[:2] + qdot[2] * sign * drive.D * (-heading)
            assert vel @ heading == pytest.approx(drive.R * w, abs=1e-12)
            assert vel @ left_normal == pytest.approx(0.0, abs=1e-12)


def test_B_is_the_virtual_work_of_the_torques(drive, rng):
    """tau . v = (B tau) . qdot: the wheel and joint torques' power."""
    for _ in range(50):
        q, v, tau = random_state(rng)
        assert tau @ v == pytest.approx((drive.B(q) @ tau) @ (drive.S(q) @ v), rel=1e-12, abs=1e-12)


def test_sizes_for_other_arms():
    d = DifferentialDrive(R=0.1, D=0.2, n_arm=6)
    assert (d.nq, d.nv) == (9, 8)
    assert d.S(np.zeros(9)).shape == (9, 8) and d.B(np.zeros(9)).shape == (9, 8)


def test_project_and_task_space_shapes(drive, rng):
    q, v, _ = random_state(rng)
    M = np.diag(rng.uniform(1, 2, 6))
    rd = project(M, np.ones(6), np.zeros(6), drive.S(q), drive.B(q))
    ts = task_space(rd, np.eye(5), np.zeros((5, 5)), v)
    np.testing.assert_allclose(ts.M, rd.Mbar)
    np.testing.assert_allclose(ts.V, rd.Vbar)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"R": 0.0, "D": 0.2, "n_arm": 3}, "wheel radius R must be a positive finite number, got 0.0"),
        ({"R": 0.1, "D": -1.0, "n_arm": 3}, "half track D must be a positive finite number, got -1.0"),
        ({"R": 0.1, "D": 0.2, "n_arm": -1}, "n_arm must be a non-negative integer, got -1"),
    ],
)
def test_bad_drive(kwargs, message):
    with pytest.raises(InputError) as err:
        DifferentialDrive(**kwargs)
    assert str(err.value) == message
