"""The differential-drive constraint: A S = 0, S^T B = I, rolling without slip."""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import DifferentialDrive, InputError
from mobman_pin.dynamics.nonholonomic import project, task_space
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


def test_other_arms_and_flipped_wheel_axes(rng):
    """Six arm joints, and a left wheel whose URDF axis points inward (sign -1): A S = 0, S^T B = I still,
    and a positive rate of each wheel joint about its own axis drives the base the way its sign says.
    """
    d = DifferentialDrive(R=0.1, D=0.2, n_arm=6, signs=(1.0, -1.0))
    assert (d.nq, d.nv) == (9, 8)
    q = rng.normal(size=9)
    np.testing.assert_allclose(d.constraint_matrix(q) @ d.S(q), 0.0, atol=1e-15)
    np.testing.assert_allclose(d.S(q).T @ d.B(q), np.eye(8), atol=1e-15)
    qd = d.S(q) @ np.array([1.0, -1.0, 0, 0, 0, 0, 0, 0])  # both wheels forward
    assert qd[0] * np.cos(q[2]) + qd[1] * np.sin(q[2]) == pytest.approx(0.1, rel=1e-12) and abs(qd[2]) < 1e-15


def test_task_space_closes_eq8(drive, rng):
    """task_space on a random SPD Mbar and a random J: M X'' + V + G = B tau for X'' = J v' + Jdot v."""
    q, v, tau = random_state(rng)
    A = rng.normal(size=(6, 6))
    M = A @ A.T + 6 * np.eye(6)
    rd = project(M, rng.normal(size=6), rng.normal(size=6), drive.S(q), drive.B(q))
    J, Jdot = rng.normal(size=(5, 5)), rng.normal(size=(5, 5))
    ts = task_space(rd, J, Jdot, v)
    vdot = np.linalg.solve(rd.Mbar, rd.Bbar @ tau - rd.Vbar - rd.Gbar)
    np.testing.assert_allclose(ts.M @ (J @ vdot + Jdot @ v) + ts.V + ts.G, ts.B @ tau, rtol=1e-9, atol=1e-9)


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
