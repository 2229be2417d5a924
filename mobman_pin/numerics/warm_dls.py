"""The damped least squares from a warm start: J# b (and the posture's null space) by one SPD solve, certified.

The plain law needs J# b = S Js^T (Js Js^T + lambda^2 I)^-1 b (Js = J diag(scale), S = diag(scale); eq. 15's
inverse with Nakamura's damping) and, when J is wide, the damped null space N_s = I - Js^T (Js Js^T + lambda^2 I)^-1 Js.
:func:`mobman_pin.dynamics.linalg.dls_solve_into` takes both from a Jacobi SVD; here they come from the Gram matrix
G = A^T A = U^T Js Js^T U that :func:`mobman_pin.numerics.warm_sigma.near_orthogonal_sigma_min2` forms for sigma_min:

    J# b = S A (G + lambda^2 I)^-1 U^T b,    N_s p' = p' - A (G + lambda^2 I)^-1 A^T p',

one m x m L D L^T (:func:`mobman_pin.dynamics.linalg.cholesky_solve_n`) per right-hand side, no rotations.

**Accuracy.** From the warm start G is nearly diagonal, and then the solve is as accurate as the SVD, not eps
times G's condition (up to (sigma_max / sigma_min)^2): an L D L^T's backward error is within eps sqrt(G_ii G_jj) of
each entry, and such errors move the solution, relative to itself in the scale of G's diagonal, by eps times the
condition of the diagonally scaled G_hat = D^-1/2 (G + lambda^2 I) D^-1/2 only (Demmel and Veselic, 1992). The solve
is taken where |G_hat - I|_F <= :data:`MAX_OFF`, so cond(G_hat) <= 3; against 50-digit J^-1 b, undamped J with
kappa to 6e8 from warm starts turned by up to 1e-3 rad came within 0.3 eps kappa (``tests/test_warm_dls.py``).
Elsewhere, where sigma_min is not certified, and for a tall J (m > n), it is the Jacobi's, as before.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf
from .linalg import cholesky_solve_n, damping, dls_solve_into, null_space_add, scaled_rotated_into
from .warm_sigma import near_orthogonal_sigma_min2

#: the largest |G_hat - I|_F (G + lambda^2 I scaled to a unit diagonal) at which the solve is taken: cond(G_hat) <= 3
MAX_OFF = 0.5


def _gram_solve_into(
    J: np.ndarray, b: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float, U: np.ndarray, A: np.ndarray,
    W: np.ndarray, posture: np.ndarray, with_posture: bool, x: np.ndarray,
) -> tuple[float, float]:  # fmt: skip
    """:func:`dls_warm_into`'s solve for J (m, n), m <= n: (sigma_min, lambda), or (0, -1) where it does not take it."""
    m, n = J.shape
    c, rhs, sol = 2 * m + 1, 2 * m + 2, 2 * m + 3  # W's columns: U^T b (before U turns), a right-hand side, its solution
    for i in range(m):
        t = 0.0
        for r in range(m):
            t += U[r, i] * b[r]
        W[i, c] = t
    scaled_rotated_into(J, scale, U, A)
    smin2 = near_orthogonal_sigma_min2(A, U, W)
    if smin2 < 0.0:
        return 0.0, -1.0
    smin, _, lam2 = damping(smin2, m, epsilon, lambda_max)
    off2 = 0.0  # |G_hat - I|_F^2 / 2
    for i in range(m):
        for j in range(i + 1, m):
            off2 += W[i, j] * W[i, j] / ((W[i, i] + lam2) * (W[j, j] + lam2))
    if not 2.0 * off2 <= MAX_OFF * MAX_OFF:
        return 0.0, -1.0
    G, L = W[:, :m], W[:, m : 2 * m]
    for i in range(m):
        W[i, i] += lam2  # G + lambda^2 I (G is not read again)
    cholesky_solve_n(G, W[:, c], L, W[:, sol], m)
    for r in range(n):  # x = S A y
        t = 0.0
        for i in range(m):
            t += A[r, i] * W[i, sol]
        x[r] = t
    if with_posture:  # + S (p' - A (G + lambda^2 I)^-1 A^T p'), p' = S^-1 posture
        for i in range(m):
            t = 0.0
            for r in range(n):
                t += A[r, i] * posture[r] / scale[r]
            W[i, rhs] = t
        cholesky_solve_n(G, W[:, rhs], L, W[:, sol], m)
        for r in range(n):
            t = posture[r] / scale[r] + x[r]
            for i in range(m):
                t -= A[r, i] * W[i, sol]
            x[r] = t
    for r in range(n):
        x[r] *= scale[r]
    return (smin, math.sqrt(lam2)) if math.isfinite(x[0]) else (0.0, -1.0)


gram_solve_into = leaf(_gram_solve_into)


def _dls_warm_into(
    J: np.ndarray, b: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float, U: np.ndarray, A: np.ndarray,
    W: np.ndarray, posture: np.ndarray, with_posture: bool, x: np.ndarray,
) -> tuple[float, float]:  # fmt: skip
    """x (n,) = J# b (+ N posture when ``with_posture``); returns (sigma_min, lambda), as dls_solve_into and null_space_add.

    J (m, n); ``U`` (m, m): the warm start, turned (:func:`mobman_pin.numerics.warm_sigma.follow_smallest`) or
    rotated by the Jacobi; ``A`` (n, m) scratch; ``W`` (m, 2 m + 4) scratch: G and its factors (the first 2 m + 1
    columns), U^T b, the solve's right-hand side and its solution.
    """
    m, n = J.shape
    if m <= n and W.shape[1] >= 2 * m + 4:  # not a tall J, whose m - n extra columns of A are not singular vectors
        res = gram_solve_into(J, b, scale, epsilon, lambda_max, U, A, W, posture, with_posture and m < n, x)
        if res[1] >= 0.0:
            return res
    # not certified, G too far from diagonal for the solve, the solve failed, or a tall J: the Jacobi's, from A = Js^T U
    smin, lam = dls_solve_into(J, b, scale, epsilon, lambda_max, U, A, x)
    if with_posture and m < n:
        null_space_add(A, scale, lam, posture, x)
    return smin, lam


dls_warm_into = leaf(_dls_warm_into)

__all__ = ["MAX_OFF", "dls_warm_into"]
