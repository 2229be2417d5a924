"""The smallest singular value of a nearly orthogonal A, certified: Newton on a Schur complement of its Gram matrix.

The guided law records sigma_min(J diag(scale)) and the damping lambda at every step, and needs nothing else of the
SVD (:func:`mobman_pin.control.law.law_guided`). Its A = Js^T U (n, m) comes from the last step's left singular
vectors U, so A's columns are orthogonal but for the change of one step. Then sigma_min^2 is the smallest eigenvalue
of the Gram matrix G = A^T A (m, m), which is nearly diagonal, and it can be found without rotating A:

* let p index G's smallest diagonal entry, b = G[r, p] (r != p) the rest of its column, H(lam) = G[r, r] - lam I;
* lam is an eigenvalue of G where the Schur complement f(lam) = G[p, p] - lam - b^T H(lam)^-1 b is zero, and
  f' = -1 - |H^-1 b|^2;
* Newton from lam_0 = G[p, p] (f(lam_0) = -b^T H^-1 b <= 0) moves left, and since f is decreasing and concave
  where H is positive definite, each step stays right of the root, which it approaches quadratically;
* the same factor brackets the root: with x = H(lam)^-1 b and eps >= 0, b^T H(lam - eps)^-1 b = b^T H^-1 b -
  eps |x|^2 + eps^2 r with 0 <= r <= x^T H^-1 x (the series' rest, exactly, in H's eigenbasis), so the root is
  lam - eps with eps between Newton's step a / (1 + |x|^2), a = -f(lam), and the smaller root of
  (x^T H^-1 x) eps^2 - (1 + |x|^2) eps + a = 0. It stops when that bracket is within :data:`SETTLED` of lam, at
  its middle: one square-root-free L D L^T factor of the (m - 1) x (m - 1) H at 85 % of the paper run's steps,
  two at the rest.

**The certificate.** Every factor's pivots are checked positive: H(lam) is positive definite at the last lam, so G -
lam I has at most one eigenvalue <= 0 (the Schur complement's inertia), and at f(lam) = 0 it is the smallest one.
Where a pivot is not positive, Newton does not settle in :data:`MAX_NEWTON` steps, |H^-1 b|^2 exceeds 1 (another
eigenvalue close), or the smallest column is not within :data:`MAX_COS` of orthogonal to every other, the function
returns -1 and the caller runs the Jacobi SVD (which refreshes U).

**Accuracy.** G's diagonal is A's squared column norms, each to rounding; an off-diagonal entry carries an absolute
error of about eps |a_i| |a_j|, which moves b^T H^-1 b by about eps |cos| sigma_min^2. So sigma_min^2 is as exact,
relative to itself, as the Jacobi's from the same A (``tests/test_warm_sigma.py`` holds the two within 1e-13).
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf

#: the largest |cos| between A's smallest column and any other for which the Newton path is taken (else: -1)
MAX_COS = 0.25
#: Newton steps at most before giving up (the paper run takes one or two)
MAX_NEWTON = 8
#: Newton has settled when the root's bracket is within this fraction of lam
SETTLED = 4.0 * 2.0**-52


def _follow_smallest(U: np.ndarray, p: int, W: np.ndarray, x: int) -> None:
    """U (m, m) <- U R: U's column p turned to the smallest left singular vector, as the next step's warm start.

    R is orthogonal with R e_p = z / |z|, z = e_p - H^-1 b (G's eigenvector for lam; H^-1 b's rows r in W[:, x]).

    R = G_1 G_2 ... G_(m-1), G_k a rotation in the plane (p, r_k) with cos = rho_(k-1) / rho_k, sin = -x_k / rho_k,
    rho_k^2 = 1 + x_1^2 + ... + x_k^2: G_(m-1) takes e_p to (rho_(m-2) e_p - x_(m-1) e_(r_(m-1))) / rho_(m-1), and each
    G_k before it shares out what is left on e_p, so R e_p = (e_p - x) / rho_(m-1). Rotations keep U orthogonal.
    """
    m = U.shape[0]
    rho2, rho = 1.0, 1.0
    for j in range(m - 1):  # U <- U G_1, then G_2, ...
        jj = j + (j >= p)
        rho_prev = rho
        rho2 += W[j, x] * W[j, x]
        rho = math.sqrt(rho2)
        cs, sn = rho_prev / rho, -W[j, x] / rho
        for r in range(m):
            up, uj = U[r, p], U[r, jj]
            U[r, p], U[r, jj] = cs * up + sn * uj, cs * uj - sn * up


follow_smallest = leaf(_follow_smallest)


def _near_orthogonal_sigma_min2(A: np.ndarray, U: np.ndarray, W: np.ndarray) -> float:
    """sigma_min^2 of A (n, m) = Js^T U, m <= n, whose columns are nearly orthogonal; -1.0 where it is not certified.

    Where it is, U's column p (A's smallest) is turned to the smallest left singular vector (:func:`follow_smallest`),
    so that the warm start follows it. ``W`` (m, 2 m + 1) or wider is scratch: G (both triangles) in its first m
    columns, H's factor in the next m - 1 (unit lower L below the diagonal, 1 / D on it), L^-1 b (then L^-1 x) and
    x = H^-1 b in the last two; G is left in place (:mod:`mobman_pin.numerics.warm_dls` reads it).
    """
    n, m = A.shape
    if m == 0 or m > n or W.shape[0] < m or W.shape[1] < 2 * m + 1:
        return -1.0
    for i in range(m):  # G = A^T A, both triangles
        for j in range(i, m):
            t = 0.0
            for r in range(n):
                t += A[r, i] * A[r, j]
            W[i, j] = t
            W[j, i] = t
    p = 0
    for i in range(1, m):
        if W[i, i] < W[p, p]:
            p = i
    gpp = W[p, p]
    if not gpp > 0.0:  # zero or NaN: the Jacobi's
        return -1.0
    limit = MAX_COS * MAX_COS * gpp
    for i in range(m):
        if i != p and not W[i, p] * W[i, p] <= limit * W[i, i]:
            return -1.0
    if m == 1:
        return gpp
    k = m - 1  # H's size; H's index a is G's index a + (a >= p)
    F, y, x = m, 2 * m - 1, 2 * m  # the columns of W: the factor's first (1 / D on its diagonal), y's (then w's), x's
    lam0 = gpp  # right of the root
    for _ in range(MAX_NEWTON):
        s0 = 0.0
        for j in range(k):  # L D L^T of H(lam0) = G[r, r] - lam0 I, row by row, with y = L^-1 b and s0 = y^T D^-1 y
            jj = j + (j >= p)
            for c in range(j):  # L[j, c] D[c] in W[j, F + c] first, then L[j, c]
                cc = c + (c >= p)
                t = W[jj, cc]
                for e in range(c):
                    t -= W[j, F + e] * W[c, F + e]
                W[j, F + c] = t
            d = W[jj, jj] - lam0
            t = W[jj, p]
            for c in range(j):
                ld = W[j, F + c]
                lc = ld * W[c, F + c]
                d -= ld * lc
                t -= lc * W[c, y]
                W[j, F + c] = lc
            if not d > 0.0:
                return -1.0
            inv = 1.0 / d
            W[j, F + j] = inv
            W[j, y] = t
            s0 += t * t * inv
        x2 = 0.0
        for j in range(k - 1, -1, -1):  # x = L^-T D^-1 y = H^-1 b
            t = W[j, y] * W[j, F + j]
            for c in range(j + 1, k):
                t -= W[c, F + j] * W[c, x]
            W[j, x] = t
            x2 += t * t
        if x2 > 1.0:  # another eigenvalue close to the smallest: the Jacobi's
            return -1.0
        c3 = 0.0
        for j in range(k):  # w = L^-1 x, c3 = x^T H^-1 x = b^T H^-3 b
            t = W[j, x]
            for c in range(j):
                t -= W[j, F + c] * W[c, y]
            W[j, y] = t
            c3 += t * t * W[j, F + j]
        a0 = s0 - (gpp - lam0)  # -f(lam0)
        if a0 <= 0.0:  # at the root, to rounding
            follow_smallest(U, p, W, x)
            return lam0
        # the root is lam0 - eps with eps = a0 - eps |x|^2 + eps^2 r, 0 <= r <= c3 (the bracket in the module's notes)
        one = 1.0 + x2
        eps_lo = a0 / one
        disc = one * one - 4.0 * c3 * a0
        if disc > 0.0 and 2.0 * c3 * a0 <= one:  # eps_hi the smaller root, where the quadratic still rises
            eps_hi = 2.0 * a0 / (one + math.sqrt(disc))
            lam = lam0 - 0.5 * (eps_lo + eps_hi)
            if eps_hi - eps_lo <= SETTLED * lam:
                if not lam > 0.0:
                    return -1.0
                follow_smallest(U, p, W, x)
                return lam
        lam0 -= eps_lo  # Newton's step: still right of the root
    return -1.0


near_orthogonal_sigma_min2 = leaf(_near_orthogonal_sigma_min2)

__all__ = ["MAX_COS", "MAX_NEWTON", "SETTLED", "follow_smallest", "near_orthogonal_sigma_min2"]
