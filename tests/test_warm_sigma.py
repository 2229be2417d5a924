"""The records' sigma_min from a warm start (mobman_pin.numerics.warm_sigma): 40-digit values, the certificate, U followed."""

from __future__ import annotations

import mpmath
import numpy as np

from mobman_pin.numerics import linalg
from mobman_pin.numerics.warm_sigma import MAX_COS, follow_smallest, near_orthogonal_sigma_min2

EPS = 2.0**-52


def _orthogonal(rng, n):
    q, r = np.linalg.qr(rng.normal(size=(n, n)))
    return q * np.sign(np.diag(r))


def _small_rotation(rng, m, angle):
    """An orthogonal (m, m) matrix exp(K), K skew with entries of about ``angle``."""
    K = angle * rng.normal(size=(m, m))
    K = K - K.T
    w, V = np.linalg.eigh(1j * K)  # 1j K is Hermitian: exp(K) = V exp(-1j w) V^H
    return (V @ np.diag(np.exp(-1j * w)) @ V.conj().T).real


def _sigma_min2_40_digits(Js):
    return float(min(mpmath.svd_r(mpmath.matrix(Js.tolist()), compute_uv=False))) ** 2


def _case(rng, m, n, sigma, angle):
    """Js = P diag(sigma) Q^T (m, n) and a warm start U: its left singular vectors turned by about ``angle``."""
    P, Q = _orthogonal(rng, m), _orthogonal(rng, n)
    Js = P @ np.diag(sigma) @ Q[:, :m].T
    return Js, P @ _small_rotation(rng, m, angle)


def test_warm_start_gives_the_40_digit_sigma_min(rng):
    """Warm starts turned by 1e-6 to 3e-2 rad from the singular vectors: sigma_min^2 within 8 eps kappa^2 of 40 digits.

    kappa = sigma_max / sigma_min (the rounding of A = Js^T U moves sigma_min^2 by about eps kappa^2 of itself, for the
    Jacobi's too). 5 x 5, 5 x 12, 3 x 7 and 1 x 4, singular values log-uniform over three decades. A turn of the
    singular vectors by angle shows in the smallest column's cosines as up to about angle kappa, so a case may be
    refused (the caller's Jacobi) only where angle kappa > 0.01; at least 70 of the 120 are certified and checked.
    """
    counted = refused = 0
    for trial in range(120):
        m, n = ((5, 5), (5, 12), (3, 7), (1, 4))[trial % 4]
        sigma = np.sort(np.exp(rng.uniform(-7.0, 0.0, m)))[::-1]
        angle = 10.0 ** rng.uniform(-6.0, -1.5)
        Js, U = _case(rng, m, n, sigma, angle)
        A = Js.T @ U
        got = near_orthogonal_sigma_min2(A, U.copy(), np.zeros((m, 2 * m + 1)))
        kappa2 = (sigma[0] / sigma[-1]) ** 2
        if got < 0.0:
            assert angle * np.sqrt(kappa2) > 0.01, (trial, angle, kappa2)
            refused += 1
            continue
        exact = _sigma_min2_40_digits(Js)
        assert abs(got - exact) <= 8 * EPS * kappa2 * exact, (trial, got, exact)
        counted += 1
    assert counted + refused == 120 and counted >= 70, (counted, refused)


def test_equals_the_values_only_jacobi_from_the_same_start(rng):
    """From the same A, the Newton path and the values-only Jacobi (linalg.jacobi_rotate) within 1e-13 relative (kappa <= 100)."""
    counted = 0
    for trial in range(60):
        m, n = ((5, 5), (5, 12), (4, 6))[trial % 3]
        sigma = np.sort(np.exp(rng.uniform(-4.5, 0.0, m)))[::-1]
        Js, U = _case(rng, m, n, sigma, 1e-3)
        A = Js.T @ U
        got = near_orthogonal_sigma_min2(A, U.copy(), np.zeros((m, 2 * m + 1)))
        Aj, Uj = A.copy(), U.copy()
        linalg.jacobi_rotate(Aj, Uj, True)
        ref = linalg.min_column_norm2(Aj)
        assert got > 0.0 and abs(got - ref) <= 1e-13 * ref, (trial, got, ref)
        counted += 1
    assert counted == 60


def test_never_certifies_a_value_that_is_not_the_smallest():
    """A Gram matrix whose smallest diagonal is not near its smallest eigenvalue: refused, not a wrong value.

    G = A^T A with diagonal (1, 2, 2): column 0 is orthogonal to the others (its cosines are 0), but columns 1 and 2
    have cosine 0.9, so G's smallest eigenvalue is 2 - 1.8 = 0.2, below G[0, 0] = 1. Newton on column 0's Schur
    complement converges to 1, an eigenvalue, but not the smallest: H(1) = G[1:, 1:] - I is indefinite, and its
    pivot's sign refuses it. The caller's Jacobi gives 0.2.
    """
    G = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 1.8], [0.0, 1.8, 2.0]])
    A = np.linalg.cholesky(G).T  # A^T A = G
    assert near_orthogonal_sigma_min2(A, np.eye(3), np.zeros((3, 7))) == -1.0
    smin, smin2, _ = linalg.dls_values_into(A.T, np.ones(3), 0.01, 0.01, np.eye(3), np.empty((3, 3)), np.zeros((3, 7)))
    assert abs(smin2 - 0.2) <= 1e-15


def test_refuses_a_cold_start_and_takes_two_close_values(rng):
    """A warm start past MAX_COS is refused; two close smallest values are certified.

    U = I on a random J is refused, and on a 2 x 2 G the bound is where it says. Two smallest values 1e-6 apart whose
    vectors the warm start mixes by 0.1 rad leave the columns orthogonal to 1e-8 (G's entry is sin cos (sigma_4^2 - sigma_5^2)):
    certified, and within 4 eps of the 40-digit value.
    """
    J = rng.normal(size=(5, 5))
    A = J.T.copy()
    G = A.T @ A
    p = int(np.argmin(np.diag(G)))
    cos = max(abs(G[i, p]) / np.sqrt(G[i, i] * G[p, p]) for i in range(5) if i != p)
    assert cos > MAX_COS  # the premise: a cold start is far from orthogonal
    assert near_orthogonal_sigma_min2(A, np.eye(5), np.zeros((5, 11))) == -1.0
    for cos, certified in ((0.999 * MAX_COS, True), (1.001 * MAX_COS, False)):  # the bound itself, on a 2 x 2 G
        G = np.array([[1.0, cos * 10.0], [cos * 10.0, 100.0]])
        got = near_orthogonal_sigma_min2(np.linalg.cholesky(G).T, np.eye(2), np.zeros((2, 5)))
        assert (got == np.linalg.eigvalsh(G)[0] or abs(got / np.linalg.eigvalsh(G)[0] - 1.0) <= 4 * EPS) if certified else got == -1.0
    P, Q = _orthogonal(rng, 5), _orthogonal(rng, 5)
    Js = P @ np.diag([1.0, 0.8, 0.6, 0.1 + 1e-6, 0.1]) @ Q.T
    c, s = np.cos(0.1), np.sin(0.1)
    U = P.copy()
    U[:, 3], U[:, 4] = c * P[:, 3] + s * P[:, 4], c * P[:, 4] - s * P[:, 3]
    got = near_orthogonal_sigma_min2(Js.T @ U, U, np.zeros((5, 11)))
    exact = _sigma_min2_40_digits(Js)
    assert abs(got - exact) <= 4 * EPS * exact, (got, exact)


def test_follows_the_smallest_singular_vector(rng):
    """After a certified call, U is orthogonal to rounding and its column p is the smallest left singular vector.

    Against numpy's SVD: |u_p . u_min| within 1e-12 of 1, U^T U as far from I as before, to 4 eps; and from the new U
    the column's cosines are below 1e-6 (from 3e-4 rad: the vector is H^-1 b at the last factor's lam, 2.5e-8 seen;
    without the turn, about 3e-4 kappa). follow_smallest alone maps e_p to z / |z| exactly: checked on a known x.
    """
    for trial in range(30):
        m, n = (5, 5) if trial % 2 else (5, 12)
        sigma = np.sort(np.exp(rng.uniform(-5.0, 0.0, m)))[::-1]
        Js, U = _case(rng, m, n, sigma, 3e-4)
        A = Js.T @ U
        p = int(np.argmin((A**2).sum(axis=0)))
        drift = np.abs(U.T @ U - np.eye(m)).max()  # the input's own rounding
        assert near_orthogonal_sigma_min2(A, U, np.zeros((m, 2 * m + 1))) > 0.0
        u_min = np.linalg.svd(Js)[0][:, -1]
        assert abs(abs(U[:, p] @ u_min) - 1.0) <= 1e-12, trial
        assert np.abs(U.T @ U - np.eye(m)).max() <= drift + 4 * EPS, (trial, drift)
        A2 = Js.T @ U
        G = A2.T @ A2
        cos = max(abs(G[i, p]) / np.sqrt(G[i, i] * G[p, p]) for i in range(m) if i != p)
        assert cos <= 1e-6, (trial, cos)
    W = np.zeros((4, 9))
    W[:3, 8] = [0.3, -0.2, 0.1]  # x = H^-1 b for the rows other than p = 1
    U = np.eye(4)
    follow_smallest(U, 1, W, 8)
    z = np.array([-0.3, 1.0, 0.2, -0.1])  # e_p - x, x's rows at indices 0, 2, 3
    assert np.abs(U[:, 1] - z / np.linalg.norm(z)).max() <= 2 * EPS
    assert np.abs(U.T @ U - np.eye(4)).max() <= 2 * EPS
