"""The kernels written once: compiled and plain Python agree, and the fast forward dynamics is the Pinocchio path's."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numpy_law import dls_with_null_space

from mobman_pin.control.controller import DampedInverse
from mobman_pin.dynamics import kernels, robots
from mobman_pin.jit import COMPILED


def _robots():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the named robots' InertiaWarnings (tested in test_robots)
        return [robots.load(n) for n, ok in robots.available().items() if ok]


@pytest.fixture(scope="module")
def all_robots():
    return _robots()


def _state(robot, rng):
    q = robots.home(robot)
    q[:3] = rng.normal(size=3)
    q[3:] = np.clip(q[3:] + 0.2 * rng.normal(size=robot.nv - 2), robot.joint_lower, robot.joint_upper)
    return q, rng.normal(size=robot.nv), rng.normal(size=robot.nv)


def test_fast_forward_dynamics_is_the_pinocchio_projection(all_robots, rng):
    """forward_dynamics (crba + rnea + the kernel) against E^T M E, E^T (C E v + M Edot v + G) and numpy's Cholesky."""
    assert len(all_robots) == 4
    for robot in all_robots:
        for _ in range(20):
            q, v, tau = _state(robot, rng)
            a, b = robot.forward_dynamics(q, v, tau), robot.forward_dynamics_unchecked(q, v, tau)
            assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max()), robot.name


def test_model_inputs_are_the_models_maps(all_robots, rng):
    for robot in all_robots:
        q, v, _ = _state(robot, rng)
        lay = kernels.layout(robot.model.nv, robot._wheel_v, robot._arm_v, robot._lin_q, robot._lin_pub, robot._cont_q, robot._cont_pub)
        d = robot.drive
        qm, vm, am = kernels.model_inputs(q, v, robot._q_template, lay, np.array([d.R, d.D, *map(float, d.signs)]))
        np.testing.assert_array_equal(qm, robot.model_configuration(q))
        np.testing.assert_allclose(vm, robot.velocity_map(q) @ v, rtol=0, atol=1e-15)
        np.testing.assert_allclose(am, robot.velocity_map_dot(q, v) @ v, rtol=0, atol=1e-15)


@pytest.mark.skipif(not COMPILED, reason="numba is not installed: the kernels run as Python only")
def test_compiled_kernels_equal_their_python(rng):
    """The same source, compiled by numba and run by Python (the dispatcher's py_func), to rounding."""
    for n in (3, 5, 9):
        A = rng.normal(size=(n, n))
        A = A @ A.T + n * np.eye(n)
        b = rng.normal(size=n)
        np.testing.assert_allclose(kernels.spd_solve(A, b), kernels.spd_solve.py_func(A, b), rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(kernels.spd_solve(A, b), np.linalg.solve(A, b), rtol=1e-11, atol=1e-12)
    np.testing.assert_array_equal(kernels.base_columns(0.3, 0.1, 0.25, 1.0, -1.0), kernels._base_columns(0.3, 0.1, 0.25, 1.0, -1.0))


def test_the_sized_cholesky_solve_is_the_run_time_one_to_the_bit(rng):
    """cholesky_solve_sized (compiled for its literal size, loops unrolled) gives the run-time solve's numbers exactly.

    50 random SPD systems at each size the engine uses (2 wheels only, the paper robot's 5, TIAGo's 12), both
    equal by ==, and numpy's solve to 1e-11; an indefinite matrix gives NaN on both.
    """
    checked = 0
    for n in (2, 5, 12):
        for _ in range(50):
            B = rng.normal(size=(n, n))
            A, b = B @ B.T + 0.1 * np.eye(n), rng.normal(size=n)
            x_run, x_sized, L = np.empty(n), np.empty(n), np.empty((n, n))
            kernels.cholesky_solve_into(A, b, L, x_run)
            kernels.cholesky_solve_sized(A, b, L, x_sized, n)
            np.testing.assert_array_equal(x_sized, x_run)
            np.testing.assert_allclose(x_sized, np.linalg.solve(A, b), rtol=1e-11, atol=1e-11 * np.abs(x_run).max())
            checked += 1
    assert checked == 150
    x = np.empty(2)
    kernels.cholesky_solve_sized(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2), np.empty((2, 2)), x, 2)
    assert np.isnan(x).all()


def test_spd_solve_flags_an_indefinite_matrix():
    assert np.isnan(kernels.spd_solve(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2))).all()


@pytest.mark.parametrize("m, n", [(5, 5), (5, 12), (5, 9), (3, 7), (6, 4)])
def test_damped_inverse_and_null_space_are_the_svds(m, n, rng):
    """dls_solve_into + null_space_add = numpy's SVD (``tests/numpy_law.py``), redundant J included.

    The Jacobi runs on Js^T's m columns. A tall J (m > n) leaves m - n of them at rounding level: they are not singular
    vectors (sigma_min is the smallest of the min(m, n) singular values, as numpy's), undamped or damped. Every
    fifth J is rank-deficient (a row the sum of two others), and the warm start U is carried from trial to trial,
    as the loop carries it from step to step.
    """
    checked = 0
    U = np.eye(m)
    for trial in range(40):
        J, b, scale, p = rng.normal(size=(m, n)), rng.normal(size=m), rng.uniform(0.5, 2.0, n), rng.normal(size=n)
        if trial % 4 == 0:
            J[:, 0] *= 1e-3  # a weak column
        if trial % 5 == 0:
            J[m - 1] = J[0] + J[1]  # a singular J: sigma_min at rounding level, fully damped
        inverse = DampedInverse(epsilon=0.5 if trial % 2 else 0.01, lambda_max=0.3)  # damped, then mostly undamped
        x_ref, smin_ref, lam_ref, N = dls_with_null_space(J, b, scale, inverse.epsilon, inverse.lambda_max)
        A, x = np.empty((n, m)), np.empty(n)
        smin, lam = kernels.dls_solve_into(J, b, scale, inverse.epsilon, inverse.lambda_max, U, A, x)
        assert smin == pytest.approx(smin_ref, abs=1e-13) and lam == pytest.approx(lam_ref, abs=1e-13)
        np.testing.assert_allclose(U @ U.T, np.eye(m), atol=1e-13)
        np.testing.assert_allclose(x, x_ref, atol=1e-11 * max(1.0, np.abs(x_ref).max()))
        kernels.null_space_add(A, scale, lam, p, x)
        np.testing.assert_allclose(x, x_ref + N @ p, atol=1e-11 * max(1.0, np.abs(x_ref).max()))
        checked += 1
    assert checked == 40


def _rutishauser(alpha, beta, gamma):
    """The Jacobi rotation's (cos, sin) by the full formula (the reference of the small-angle shortcut)."""
    zeta = (beta - alpha) / (2.0 * gamma)
    t = np.copysign(1.0, zeta) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
    cs = 1.0 / np.sqrt(1.0 + t * t)
    return cs, cs * t


def test_the_jacobi_angle_shortcut_is_the_full_formula_to_the_bit(rng):
    """Past |zeta| = SMALL_ANGLE_ZETA the shortcut (1, 1 / (2 zeta)) equals Rutishauser's formula exactly.

    400 random (alpha, beta, gamma) with |zeta| from just past the threshold to 1e150, each sign, compared with ==;
    below it (|zeta| from 1e-3 to the threshold) the kernel takes the full formula, compared with == too. (Past
    1e154 zeta^2 overflows and the full formula's sine is 0; the shortcut's is still right, and the rotation rule
    bounds |zeta| by about |beta - alpha| / (2.5e-16 sqrt(alpha beta)) anyway.)
    """
    past = below = 0
    for _ in range(400):
        alpha, beta = rng.uniform(0.1, 10.0, size=2)
        for zeta in (kernels.SMALL_ANGLE_ZETA * 10.0 ** rng.uniform(1e-9, 141.0), 10.0 ** rng.uniform(-3.0, 8.1)):
            gamma = (beta - alpha) / (2.0 * zeta) * rng.choice((-1.0, 1.0))
            z = (beta - alpha) / (2.0 * gamma)
            assert kernels.jacobi_angle(alpha, beta, gamma) == _rutishauser(alpha, beta, gamma), (alpha, beta, gamma)
            past, below = past + (abs(z) > kernels.SMALL_ANGLE_ZETA), below + (abs(z) <= kernels.SMALL_ANGLE_ZETA)
    assert past == 400 and below == 400


def test_the_jacobi_sweeps_stop_at_rounding_along_a_smooth_path(rng):
    """Warm-started from the last step's rotation, as the loop runs it, the Jacobi ends within 8 sweeps at every step (6 seen).

    J(s) moves smoothly (a 5 x 5 and a TIAGo-sized 12 x 5 Js^T, 3000 steps of ds = 1e-3 each). The old rule (rotate
    while |a_i . a_j| > 1e-16 |a_i| |a_j|, below a dot product's rounding) never stopped at some steps: the paper
    run spent the 60-sweep cap at 158 of its 19593 steps. The columns still end orthogonal to rounding.
    """
    worst, cap = 0, 0
    for n in (5, 12):
        base, drift = rng.normal(size=(n, 5)), rng.normal(size=(n, 5))
        U = np.eye(5)
        for k in range(3000):
            s = 1e-3 * k
            A = (base + np.sin(s) * drift) @ U
            sweeps = kernels.jacobi_rotate(A, U)
            worst, cap = max(worst, sweeps), cap + (sweeps >= 60)
            G = A.T @ A
            d = np.sqrt(np.diag(G))
            off = np.abs(G - np.diag(np.diag(G))) / np.outer(d, d)
            assert off.max() <= 1e-14
    assert cap == 0 and worst <= 8, (worst, cap)  # 6 seen; the old rule: the cap at 212 steps
