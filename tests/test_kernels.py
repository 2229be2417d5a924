"""The kernels written once: compiled and plain Python agree, and the fast forward dynamics is the Pinocchio path's."""

from __future__ import annotations

import math
import warnings

import mpmath
import numpy as np
import pytest
from numpy_law import dls_with_null_space

from mobman_pin.control.controller import DampedInverse
from mobman_pin.dynamics import kernels, robots
from mobman_pin.jit import COMPILED
from mobman_pin.numerics import linalg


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
        np.testing.assert_allclose(linalg.spd_solve(A, b), linalg.spd_solve.py_func(A, b), rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(linalg.spd_solve(A, b), np.linalg.solve(A, b), rtol=1e-11, atol=1e-12)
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
            linalg.cholesky_solve_into(A, b, L, x_run)
            linalg.cholesky_solve_sized(A, b, L, x_sized, n)
            np.testing.assert_array_equal(x_sized, x_run)
            np.testing.assert_allclose(x_sized, np.linalg.solve(A, b), rtol=1e-11, atol=1e-11 * np.abs(x_run).max())
            checked += 1
    assert checked == 150
    x = np.empty(2)
    linalg.cholesky_solve_sized(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2), np.empty((2, 2)), x, 2)
    assert np.isnan(x).all()


def test_spd_solve_flags_an_indefinite_matrix():
    assert np.isnan(linalg.spd_solve(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2))).all()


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
        smin, lam = linalg.dls_solve_into(J, b, scale, inverse.epsilon, inverse.lambda_max, U, A, x)
        assert smin == pytest.approx(smin_ref, abs=1e-13) and lam == pytest.approx(lam_ref, abs=1e-13)
        np.testing.assert_allclose(U @ U.T, np.eye(m), atol=1e-13)
        np.testing.assert_allclose(x, x_ref, atol=1e-11 * max(1.0, np.abs(x_ref).max()))
        linalg.null_space_add(A, scale, lam, p, x)
        np.testing.assert_allclose(x, x_ref + N @ p, atol=1e-11 * max(1.0, np.abs(x_ref).max()))
        checked += 1
    assert checked == 40


def _angle_40_digits(alpha, beta, gamma):
    """The Jacobi rotation's (cos, sin) from Rutishauser's formula in 40-digit arithmetic (the reference)."""
    with mpmath.workdps(40):
        zeta = (mpmath.mpf(beta) - mpmath.mpf(alpha)) / (2 * mpmath.mpf(gamma))
        t = mpmath.sign(zeta) / (abs(zeta) + mpmath.sqrt(1 + zeta * zeta))
        cs = 1 / mpmath.sqrt(1 + t * t)
        return cs, cs * t


def _rutishauser(alpha, beta, gamma):
    """The same formula in double precision: the rounding the series must not exceed."""
    zeta = (beta - alpha) / (2.0 * gamma)
    t = np.copysign(1.0, zeta) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
    cs = 1.0 / np.sqrt(1.0 + t * t)
    return cs, cs * t


def test_the_jacobi_angle_s_series_are_as_exact_as_the_formula(rng):
    """From |zeta| = SERIES_ZETA on, the series' (cos, sin) are as close to the 40-digit values as the formula's are.

    800 random (alpha, beta, gamma), each sign of zeta, |zeta| log-uniform from 1e-3 to 1e12 (the paper run's rotations
    are at 2^9 to 2^31). Every angle is within 3.5 ulp (the double-precision formula's own rounding reaches 3.1:
    zeta's division, then t's and cos's), and on the series' range their worst is no worse than the formula's on
    the same cases (2.1 against 3.1 ulp seen). Past 2^27 the series give (1, 1 / (2 zeta)) to the bit.
    """
    series = full = 0
    worst = {"series": 0.0, "formula": 0.0}
    for _ in range(800):
        alpha, beta = rng.uniform(0.1, 10.0, size=2)
        zeta = 10.0 ** rng.uniform(-3.0, 12.0) * rng.choice((-1.0, 1.0))
        gamma = (beta - alpha) / (2.0 * zeta)
        z = (beta - alpha) / (2.0 * gamma)
        cs_ref, sn_ref = _angle_40_digits(alpha, beta, gamma)
        cs, sn = linalg.jacobi_angle(alpha, beta, gamma)
        err = max(abs(cs - cs_ref) / np.spacing(float(cs_ref)), abs(sn - sn_ref) / np.spacing(abs(float(sn_ref))))
        assert err <= 3.5, (alpha, beta, gamma, float(err))
        if abs(z) >= linalg.SERIES_ZETA:
            series += 1
            worst["series"] = max(worst["series"], float(err))
            f_cs, f_sn = _rutishauser(alpha, beta, gamma)
            worst["formula"] = max(worst["formula"], float(max(abs(f_cs - cs_ref) / np.spacing(float(cs_ref)),
                                                               abs(f_sn - sn_ref) / np.spacing(abs(float(sn_ref))))))  # fmt: skip
            if abs(z) > 2.0**27:
                assert (cs, sn) == (1.0, 0.5 / z)
        else:
            full += 1
    assert series >= 400 and full >= 250, (series, full)  # 494 and 306
    assert worst["series"] <= worst["formula"], worst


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
            sweeps = linalg.jacobi_rotate(A, U)
            worst, cap = max(worst, sweeps), cap + (sweeps >= 60)
            G = A.T @ A
            d = np.sqrt(np.diag(G))
            off = np.abs(G - np.diag(np.diag(G))) / np.outer(d, d)
            assert off.max() <= 1e-14
    assert cap == 0 and worst <= 8, (worst, cap)  # 6 seen; the old rule: the cap at 212 steps


def _orthogonal(rng, n):
    q, r = np.linalg.qr(rng.normal(size=(n, n)))
    return q * np.sign(np.diag(r))


def test_values_only_stops_with_the_singular_values_of_the_full_jacobi(rng):
    """jacobi_rotate(values_only=True) leaves the column norms at the singular values, as the full rule does.

    80 J = P diag(sigma) Q^T (5 x 5, 5 x 12 and 5 x 3, scaled columns), cold and warm-started: clustered values
    (1 and 1 + 1e-9, 0.3 twice), a spread to 1e-6, log-uniform ones, and all equal. Against 40-digit singular values
    both rules are within 8 eps sigma_max (5.1 seen for each; normwise: one-sided Jacobi's relative accuracy is the scaled condition
    number's, the same for both), and the two rules' values within 2 eps sigma_max of each other; on the well-conditioned
    sets (sigma_min >= 1e-3) within 2e-13 relative.
    """
    checked = 0
    for trial in range(80):
        m, n = 5, (5, 12, 3, 5)[trial % 4]
        k = min(m, n)
        sets = (np.array([1.0, 1.0 + 1e-9, 0.3, 0.3, 1e-3]), np.array([2.0, 1.0, 0.5, 0.25, 1e-6]), np.exp(rng.uniform(-6.0, 1.0, 5)),
                np.ones(5))  # fmt: skip
        sigma = sets[trial % 4 if trial % 3 else 3][:k]
        P, Q = _orthogonal(rng, m), _orthogonal(rng, n)
        J = P[:, :k] @ np.diag(sigma) @ Q[:, :k].T
        scale = rng.uniform(0.5, 2.0, n)
        exact = np.sort([float(x) for x in mpmath.svd_r(mpmath.matrix((J * scale).tolist()), compute_uv=False)])[::-1][:k]
        U0 = _orthogonal(rng, m) if trial % 2 else np.eye(m)
        values = {}
        for values_only in (True, False):
            U, A = U0.copy(), np.empty((n, m))
            smin, _, _ = linalg.dls_sigma_into(J, scale, 0.01, 0.01, U, A, values_only)
            norms = np.sort(np.sqrt((A**2).sum(axis=0)))[::-1][:k]
            assert np.abs(norms - exact).max() <= 8 * 2.2e-16 * exact[0], (trial, values_only)
            if exact[-1] >= 1e-3:
                assert (np.abs(norms - exact) / exact).max() <= 2e-13, (trial, values_only)
            assert smin == pytest.approx(norms[-1], rel=0, abs=0)
            values[values_only] = norms
        assert np.abs(values[True] - values[False]).max() <= 2 * 2.2e-16 * exact[0], trial
        checked += 1
    assert checked == 80


def test_values_only_rotates_less_along_a_smooth_path(rng):
    """Along the warm-started path of the sweeps test, the second-order rule takes fewer rotations (counted from the sweeps)."""
    sweeps = {}
    for values_only in (True, False):
        r = np.random.default_rng(7)
        base, drift = r.normal(size=(5, 5)), r.normal(size=(5, 5))
        U, total = np.eye(5), 0
        for k in range(1000):
            A = (base + np.sin(1e-3 * k) * drift) @ U
            total += linalg.jacobi_rotate(A, U, values_only)
        sweeps[values_only] = total
    assert sweeps[True] < 0.9 * sweeps[False], sweeps


def test_orthonormalize_restores_a_drifted_warm_start(rng):
    """A U drifted from orthogonal (1e-12, as the warm start drifts over a long run) comes back orthonormal to 1e-15 (U^T U's rounding).

    Modified Gram-Schmidt keeps each column's direction up to the earlier columns' corrections: the result is within
    the drift of the input. An orthonormal U is left to rounding.
    """
    for _ in range(20):
        Q = _orthogonal(rng, 5)
        U = Q + 1e-12 * rng.normal(size=(5, 5))
        assert np.abs(U.T @ U - np.eye(5)).max() > 1e-13
        linalg.orthonormalize(U)
        assert np.abs(U.T @ U - np.eye(5)).max() <= 1e-15
        assert np.abs(U - Q).max() <= 1e-11
    E = np.eye(5)
    linalg.orthonormalize(E)
    assert np.array_equal(E, np.eye(5))


def test_values_only_holds_the_second_order_bound_on_one_pair():
    """Two columns with |a_1|^2 = 1, |a_2|^2 = 1 + delta, a_1 . a_2 = g over a grid of delta and g (1e-18 to 1e-2).

    Their singular values are known in closed form (the 2 x 2 Gram's eigenvalues, here in 40 digits from the float
    columns themselves). Whether the rule skips the pair (g below the rounding of the norms, or g^2 / delta below it)
    or rotates it, the column norms^2 end within 4 eps of them: the skip is never taken where it would show, and
    it is taken where the full rule would rotate.
    """
    skipped = rotated = 0
    for delta in (0.0, 1e-18, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.5):
        for g in (1e-18, 1e-16, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2):
            a1 = np.array([1.0, 0.0, 0.0])
            a2 = np.array([g, math.sqrt(1.0 + delta - g * g), 0.0])
            A = np.column_stack([a1, a2])
            with mpmath.workdps(40):
                G = mpmath.matrix(A.tolist()).T * mpmath.matrix(A.tolist())
                exact = sorted(float(x) for x in mpmath.eigsy(G, eigvals_only=True))
            before, full = A.copy(), A.copy()
            linalg.jacobi_rotate(A, np.eye(2), True)
            linalg.jacobi_rotate(full, np.eye(2))
            skip = np.array_equal(A, before)
            skipped, rotated = skipped + (skip and not np.array_equal(full, before)), rotated + (not skip)
            got = sorted((A**2).sum(axis=0))
            assert np.abs(np.subtract(got, exact)).max() <= 4 * 2.2e-16 * exact[-1], (delta, g)
    assert skipped >= 8 and rotated >= 15, (skipped, rotated)  # skipped where the full rule rotates: 10 of the 72
