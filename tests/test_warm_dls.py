"""The DLS from a warm start (mobman_pin.numerics.warm_dls): numpy's SVD formula, and the Jacobi's where it falls back."""

from __future__ import annotations

import mpmath
import numpy as np
from numpy_law import dls_with_null_space

from mobman_pin.numerics import linalg
from mobman_pin.numerics.warm_dls import MAX_OFF, dls_warm_into


def _orthogonal(rng, n):
    q, r = np.linalg.qr(rng.normal(size=(n, n)))
    return q * np.sign(np.diag(r))


def _call(J, b, scale, eps, lmax, U, posture):
    m, n = J.shape
    x = np.empty(n)
    smin, lam = dls_warm_into(J, b, scale, eps, lmax, U, np.empty((n, m)), np.zeros((m, 2 * m + 4)), posture, True, x)
    return x, smin, lam


def _jacobi_ran(U, P):
    """Whether every column of U is one of J's singular vectors P (the Jacobi rotates them all; the solve turns one)."""
    return bool((np.abs(U.T @ P).max(axis=1) > 1.0 - 1e-12).all())


def _warm(rng, J, scale, angle):
    """The left singular vectors of J diag(scale), turned by about ``angle`` (a step's change)."""
    m = J.shape[0]
    P = np.linalg.svd(J * scale)[0]
    K = angle * rng.normal(size=(m, m))
    Q, _ = np.linalg.qr(np.eye(m) + K - K.T)
    return P @ Q


def test_equals_numpys_svd_formula(rng):
    """J# b + N p against numpy's SVD (tests/numpy_law.py) within 1e-10 of |x|, undamped and damped, wide and square.

    5 x 5, 5 x 12 and 3 x 7 J with singular values from 3 down to 1e-3 (sigma_min below epsilon = 0.03, damped, in
    most; at least 10 of each), scaled columns, warm starts turned by 1e-4 rad. The solve's condition is at most about
    (3 / 0.03)^2 = 1e4, so its rounding is about 1e-12; every case counted, and at least 80 of the 90 by the solve
    (told by U: the Jacobi leaves all of U's columns on J's singular vectors, the solve turns one).
    """
    counted = damped = solved = 0
    for trial in range(90):
        m, n = ((5, 5), (5, 12), (3, 7))[trial % 3]
        sigma = np.sort(np.exp(rng.uniform(np.log(1e-3), np.log(3.0), m)))[::-1]
        P, Q = _orthogonal(rng, m), _orthogonal(rng, n)
        J = P @ np.diag(sigma) @ Q[:, :m].T
        scale = rng.uniform(0.5, 2.0, n)
        b, posture = rng.normal(size=m), rng.normal(size=n)
        U = _warm(rng, J, scale, 1e-4)
        x, smin, lam = _call(J, b, scale, 0.03, 0.03, U, posture)
        solved += not _jacobi_ran(U, np.linalg.svd(J * scale)[0])
        x_ref, smin_ref, lam_ref, N = dls_with_null_space(J, b, scale, 0.03, 0.03)
        if m < n:
            x_ref = x_ref + N @ posture
        assert np.abs(x - x_ref).max() <= 1e-10 * np.abs(x_ref).max(), (trial, np.abs(x - x_ref).max())
        assert abs(smin - smin_ref) <= 1e-12 * smin_ref and abs(lam - lam_ref) <= 1e-12, trial
        damped += lam > 0.0
        counted += 1
    assert counted == 90 and min(damped, counted - damped) >= 10 and solved >= 80, (counted, damped, solved)


def test_undamped_solve_is_as_accurate_as_the_svd(rng):
    """Undamped square J with kappa from 1e4 to 1e10, warm starts turned by 1e-3 / kappa to 0.1 / kappa rad (the
    smallest column's cosines then up to about 0.1; a larger turn is not certified): x = J^-1 b within
    2 eps kappa of 50 digits (mpmath's LU), the SVD's accuracy, not the eps kappa^2 of the normal equations. At least
    30 of the 40 by the solve (told by x differing in its bits from the Jacobi's from the same U).
    """
    mpmath.mp.dps = 50
    solved = 0
    for trial in range(40):
        sigma = np.sort(np.exp(rng.uniform(-np.log(10.0) * (4.0 + 6.0 * trial / 39), 0.0, 5)))[::-1]
        sigma[0], sigma[-1] = 1.0, 10.0 ** -(4.0 + 6.0 * trial / 39)
        P, Q = _orthogonal(rng, 5), _orthogonal(rng, 5)
        J = P @ np.diag(sigma) @ Q.T
        kappa = sigma[0] / sigma[-1]
        U, b = _warm(rng, J, np.ones(5), 10.0 ** rng.uniform(-3.0, -1.0) / kappa), rng.normal(size=5)
        x_jacobi = np.empty(5)
        linalg.dls_solve_into(J, b, np.ones(5), 1e-300, 0.0, U.copy(), np.empty((5, 5)), x_jacobi)
        x, _, lam = _call(J, b, np.ones(5), 1e-300, 0.0, U, np.zeros(5))
        solved += not np.array_equal(x, x_jacobi)
        exact = np.array([float(t) for t in mpmath.lu_solve(mpmath.matrix(J.tolist()), mpmath.matrix(b.tolist()))])
        assert lam == 0.0 and np.abs(x - exact).max() <= 2 * 2.2e-16 * kappa * np.abs(exact).max(), (trial, kappa)
    assert solved >= 30, solved


def test_falls_back_to_the_jacobi_where_it_should(rng):
    """A tall J, a cold start and a G too far from diagonal take dls_solve_into (+ null_space_add): the same x to the bit.

    The third: G = A^T A = [[0.01, 0, 0], [0, 2, 1.2], [0, 1.2, 2]] from U = I. Its smallest column is orthogonal to
    the others (sigma_min^2 = 0.01, certified, and U not turned), but columns 1 and 2 have cosine 0.6: |G_hat - I|_F
    = 0.85 > MAX_OFF.
    """
    G = np.array([[0.01, 0.0, 0.0], [0.0, 2.0, 1.2], [0.0, 1.2, 2.0]])
    assert np.sqrt(2 * 0.6**2) > MAX_OFF
    cases = [
        (rng.normal(size=(6, 4)), np.eye(6)),  # tall: 6 rows, 4 columns
        (rng.normal(size=(5, 7)), np.eye(5)),  # cold: U = I, far from orthogonal
        (np.linalg.cholesky(G), np.eye(3)),  # J = R^T, R^T R = G: A = J^T U = R
    ]
    for k, (J, U0) in enumerate(cases):
        m, n = J.shape
        scale, b, posture = np.ones(n), rng.normal(size=m), rng.normal(size=n)
        x, smin, lam = _call(J, b, scale, 0.03, 0.03, U0.copy(), posture)
        x_ref, U, A = np.empty(n), U0.copy(), np.empty((n, m))
        smin_ref, lam_ref = linalg.dls_solve_into(J, b, scale, 0.03, 0.03, U, A, x_ref)
        if m < n:
            linalg.null_space_add(A, scale, lam_ref, posture, x_ref)
        assert np.array_equal(x, x_ref) and smin == smin_ref and lam == lam_ref, k
