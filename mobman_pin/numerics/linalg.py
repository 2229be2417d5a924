"""Small dense linear algebra, written once for both engines: Cholesky (square-root-free), the Jacobi SVD, the DLS.

Plain numpy functions that numba compiles when it is installed (:mod:`mobman_pin.jit`), sized for the law's
matrices (nv up to a few tens): loops, not BLAS, whose call costs more than these products. ``tests/test_kernels.py``
holds them to numpy and LAPACK. :mod:`.warm_sigma` and :mod:`.warm_dls` build the law's warm-started DLS on them.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import inline_leaf, jit, leaf, literally
from .warm_sigma import near_orthogonal_sigma_min2


@jit
def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x for small dense A (a loop: numba's ``@`` calls BLAS, whose call costs more than these products)."""
    m, n = A.shape
    out = np.empty(m)
    for i in range(m):
        t = 0.0
        for j in range(n):
            t += A[i, j] * x[j]
        out[i] = t
    return out


def _cholesky_factor_n(A: np.ndarray, L: np.ndarray, n: int) -> bool:
    """The lower Cholesky factor of a symmetric positive-definite A (n, n) into L (its lower triangle); False if A is not."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        inv = 1.0 / d  # one division per column, not per entry
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t * inv
    return True


cholesky_factor_n = inline_leaf(_cholesky_factor_n)  # inlined into its callers (the inertial repulsion's factor): a call cost 20 ns


def _cholesky_factor_into(A: np.ndarray, L: np.ndarray) -> bool:
    """:func:`cholesky_factor_n` at A's size."""
    return cholesky_factor_n(A, L, A.shape[0])


cholesky_factor_into = leaf(_cholesky_factor_into)


def _forward_substitute_n(L: np.ndarray, b: np.ndarray, x: np.ndarray, n: int) -> None:
    """x = L^-1 b for the lower-triangular L (n, n); x may be b."""
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= L[i, k] * x[k]
        x[i] = t / L[i, i]


forward_substitute_n = inline_leaf(_forward_substitute_n)


def _forward_substitute(L: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """:func:`forward_substitute_n` at L's size."""
    forward_substitute_n(L, b, x, L.shape[0])


forward_substitute = leaf(_forward_substitute)


def _cholesky_solve_n(A: np.ndarray, b: np.ndarray, L: np.ndarray, x: np.ndarray, n: int) -> None:
    """x = A^-1 b for a symmetric positive-definite A (n, n), with the factor in L (n, n): no allocation.

    Cholesky's square-root-free form, A = L D L^T with L unit lower-triangular: one division per column and none
    in the substitutions, where the factor with square roots took n of each in the factor's chain and 2 n more in
    the two substitutions (a 5 x 5 solve 111 -> 73 ns, the loop timed inside numba; for an SPD A as backward stable).
    L holds the factor: L's strict lower triangle, 1 / D on the diagonal and L D above it (the rows the factor reads
    back). x may be b. x is NaN if A is not positive definite.
    """
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[k, j] * L[j, k]  # (L D)_jk L_jk
        if not d > 0.0:
            for i in range(n):
                x[i] = np.nan
            return
        inv = 1.0 / d
        L[j, j] = inv
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= L[k, i] * L[j, k]  # (L D)_ik L_jk
            L[j, i] = t  # (L D)_ij
            L[i, j] = t * inv  # L_ij
    for i in range(n):  # L y = b
        t = b[i]
        for k in range(i):
            t -= L[i, k] * x[k]
        x[i] = t
    for i in range(n):  # D z = y
        x[i] *= L[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = z
        t = x[i]
        for k in range(i + 1, n):
            t -= L[k, i] * x[k]
        x[i] = t


cholesky_solve_n = leaf(_cholesky_solve_n)


def _cholesky_solve_into(A: np.ndarray, b: np.ndarray, L: np.ndarray, x: np.ndarray) -> None:
    """:func:`cholesky_solve_n` at A's size (known at run time)."""
    cholesky_solve_n(A, b, L, x, A.shape[0])


cholesky_solve_into = leaf(_cholesky_solve_into)


def _cholesky_solve_sized(A: np.ndarray, b: np.ndarray, L: np.ndarray, x: np.ndarray, n: int) -> None:
    """:func:`cholesky_solve_n` compiled for the literal size n, its loops unrolled: for callers whose size is fixed.

    ``n`` must be a constant at the call (numba's ``literally``). The same operations in the same order as at a
    run-time size, so the same numbers (with the factor's square roots, before the L D L^T form, a 5 x 5 solve took
    113 ns this way against 143).
    """
    literally(n)
    cholesky_solve_n(A, b, L, x, n)


cholesky_solve_sized = leaf(_cholesky_solve_sized)


@jit
def spd_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A^-1 b for a symmetric positive-definite A (:func:`cholesky_solve_n`; NaN if A is not positive definite)."""
    n = A.shape[0]
    x = np.empty(n)
    cholesky_solve_into(A, b, np.zeros((n, n)), x)
    return x


#: from this |zeta| on, :func:`jacobi_angle` takes its (cos, sin) from their series, without square roots or a second division
SERIES_ZETA = 512.0


def _jacobi_angle(alpha: float, beta: float, gamma: float) -> tuple[float, float]:
    """(cos, sin) of the Jacobi rotation that makes two columns orthogonal: |a_i|^2 = alpha, |a_j|^2 = beta, a_i . a_j = gamma.

    Rutishauser's form: zeta = (beta - alpha) / (2 gamma), t = sign(zeta) / (|zeta| + sqrt(1 + zeta^2)),
    cos = 1 / sqrt(1 + t^2), sin = t cos: two square roots and three divisions in a chain. From |zeta| = 512 on
    (nearly every rotation of the warm-started SVD: the paper run's are at |zeta| ~ 2^9 to 2^30) the two series take
    their place: with u = 1 / (2 zeta), w = u^2, t = u (1 - w + 2 w^2 - 5 w^3 + ...) (Catalan's numbers) and
    cos = 1 - t^2 / 2 + 3 t^4 / 8 - 5 t^6 / 16 + ...; at w <= 2^-20 the first terms left out are below 2^-57 of
    the result, so the series are as exact as the formula's own rounding (``tests/test_kernels.py`` holds both
    to 40-digit values). Past |zeta| = 2^27 they give (1, 1 / (2 zeta)) exactly. ``gamma`` must be nonzero.
    """
    zeta = (beta - alpha) / (2.0 * gamma)
    if abs(zeta) >= SERIES_ZETA:
        u = 0.5 / zeta
        w = u * u
        t = u * (1.0 - w * (1.0 - 2.0 * w))
        s = t * t
        cs = 1.0 - s * (0.5 - 0.375 * s)
        return cs, cs * t
    t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
    cs = 1.0 / math.sqrt(1.0 + t * t)
    return cs, cs * t


jacobi_angle = leaf(_jacobi_angle)


def _jacobi_rotate(A: np.ndarray, V: np.ndarray, values_only: bool = False) -> int:
    """One-sided Jacobi (Hestenes) on A (m, n) in place, V (n, n) rotated alongside, until A's columns are orthogonal.

    With A = J V on entry, A = J V on exit too, and A_i = sigma_i u_i: an SVD of J, accurate to
    rounding also for small singular values. From the last step's V (a warm start) A is nearly
    orthogonal already and one or two sweeps finish it. With more columns than rows (a redundant
    robot) n - m columns go to zero; a pair with a column below 1e-15 of J's norm is left alone, since
    rounding keeps such a column from ever being orthogonal to the others. Returns the sweeps taken (the last
    one rotates nothing; 60 at most).

    ``values_only``: stop once the column norms are the singular values to rounding, not the columns orthogonal.
    A rotation moves |a_i|^2 and |a_j|^2 by t gamma, |t| <= min(1, |gamma| / |beta - alpha|); where that is within
    the dot product's rounding of the smaller norm it is skipped. The remaining |gamma| then shifts the column norms
    from the singular values by second order only (gamma^2 / |beta - alpha|, the pair's own bound), so the values are
    as exact, but the columns are not singular vectors: for sigma alone (the guided law's records), not J# b. The
    paper run takes 2.9 sweeps and 14 rotations a step instead of 3.8 and 20.
    """
    m, n = A.shape
    total = 0.0
    for k in range(m):
        for c in range(n):
            total += A[k, c] * A[k, c]
    negligible = 1e-30 * total
    # LAPACK's dgesvj rule: rotate while |a_i . a_j| > sqrt(m) eps |a_i| |a_j| (eps = 2^-53), the rounding of an
    # m-term dot product; below it a rotation only moves rounding about (at 1e-16 the paper run spent 60 sweeps,
    # the cap, at 158 of its 19593 steps; at this rule 5 at most)
    tol = math.sqrt(m) * 1.1102230246251565e-16
    tol2 = tol * tol
    sweeps = 0
    for _ in range(60):
        sweeps += 1
        rotated = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                alpha = beta = gamma = 0.0
                for k in range(m):
                    alpha += A[k, i] * A[k, i]
                    beta += A[k, j] * A[k, j]
                    gamma += A[k, i] * A[k, j]
                low = min(alpha, beta)
                if gamma == 0.0 or gamma * gamma <= tol2 * (alpha * beta) or low <= negligible:  # |gamma| <= tol sqrt(alpha beta)
                    continue
                if values_only and (abs(gamma) <= tol * low or gamma * gamma <= tol * low * abs(beta - alpha)):
                    continue
                rotated = True
                cs, sn = jacobi_angle(alpha, beta, gamma)
                for k in range(m):
                    ai, aj = A[k, i], A[k, j]
                    A[k, i], A[k, j] = cs * ai - sn * aj, sn * ai + cs * aj
                for k in range(n):
                    vi, vj = V[k, i], V[k, j]
                    V[k, i], V[k, j] = cs * vi - sn * vj, sn * vi + cs * vj
        if not rotated:
            break
    return sweeps


jacobi_rotate = leaf(_jacobi_rotate)


def _min_column_norm2(A: np.ndarray) -> float:
    """sigma_min^2 once :func:`jacobi_rotate` has made A's columns orthogonal.

    The smallest of the min(m, n) largest squared column norms: with more columns than rows, the other n - m are the
    null space's zeros.
    """
    m, n = A.shape
    k = min(m, n)
    if k == n:  # as many rows as columns or more (the law's A = Js^T U): the smallest of the n norms
        best = np.inf
        for c in range(n):
            t = 0.0
            for r in range(m):
                t += A[r, c] * A[r, c]
            best = min(best, t)
        return best
    # the k-th largest of the n norms, by counting: norm c is it when fewer than k are larger and at least k are >= it
    best = 0.0
    for c in range(n):
        t = 0.0
        for r in range(m):
            t += A[r, c] * A[r, c]
        larger = not_smaller = 0
        for d in range(n):
            u = 0.0
            for r in range(m):
                u += A[r, d] * A[r, d]
            if u > t:
                larger += 1
            if u >= t:
                not_smaller += 1
        if larger < k <= not_smaller:
            best = t
    return best if n > 0 else np.inf


min_column_norm2 = leaf(_min_column_norm2)


def _jacobi_svd_from(J: np.ndarray, V0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`jacobi_svd` started from the orthogonal V0 (n, n), a warm start: (A, V) with J V = A."""
    m, n = J.shape
    A = np.zeros((m, n))
    for r in range(m):
        for c in range(n):
            t = 0.0
            for k in range(n):
                t += J[r, k] * V0[k, c]
            A[r, c] = t
    V = V0.copy()
    jacobi_rotate(A, V)
    return A, V


jacobi_svd_from = jit(_jacobi_svd_from)


def _jacobi_svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Jacobi (Hestenes) SVD of J (m, n), n <= m: (A, V) with J V = A, A's columns orthogonal.

    A_i = sigma_i u_i. Accurate to rounding, also for small singular values.
    """
    return jacobi_svd_from(J, np.eye(J.shape[1]))


jacobi_svd = jit(_jacobi_svd)


def _scaled_rotated_into(J: np.ndarray, scale: np.ndarray, U: np.ndarray, A: np.ndarray) -> None:
    """A (n, m) = Js^T U, Js = J diag(scale) (J (m, n), U (m, m)): the SVD's start from the warm U."""
    m, n = J.shape
    for c in range(n):
        for r in range(m):
            t = 0.0
            for k in range(m):
                t += J[k, c] * U[k, r]
            A[c, r] = scale[c] * t


scaled_rotated_into = leaf(_scaled_rotated_into)


def _damping(smin2: float, m: int, epsilon: float, lambda_max: float) -> tuple[float, float, float]:
    """(sigma_min, sigma_min^2, lambda^2) of the DLS from sigma_min^2: lambda^2 = lambda_max^2 (1 - (sigma_min / eps)^2) below eps."""
    smin = math.sqrt(smin2) if m > 0 else 0.0
    lam2 = 0.0
    if smin < epsilon:
        lam2 = lambda_max * lambda_max * (1.0 - (smin / epsilon) ** 2)
    return smin, smin2, lam2


damping = leaf(_damping)


def _dls_sigma_into(
    J: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float, U: np.ndarray, A: np.ndarray,
    values_only: bool = False,
) -> tuple[float, float, float]:  # fmt: skip
    """The SVD half of :func:`dls_solve_into`: A = Js^T U made orthogonal by columns, U updated.

    Returns (sigma_min, sigma_min^2, lambda^2), the squares as :func:`dls_solve_into` goes on with them to J# b.
    ``values_only`` stops the Jacobi once the column norms are the singular values (:func:`jacobi_rotate`), and A's
    columns are then not singular vectors.
    """
    scaled_rotated_into(J, scale, U, A)
    jacobi_rotate(A, U, values_only)
    return damping(min_column_norm2(A), J.shape[0], epsilon, lambda_max)  # the k-th largest, k = min(m, n): below it, a tall J's extra columns


dls_sigma_into = leaf(_dls_sigma_into)


def _dls_values_into(
    J: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float, U: np.ndarray, A: np.ndarray, W: np.ndarray,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`dls_sigma_into`'s (sigma_min, sigma_min^2, lambda^2) for the values alone (the guided law's records).

    From the warm U, A = Js^T U is nearly orthogonal, and
    :func:`mobman_pin.numerics.warm_sigma.near_orthogonal_sigma_min2` takes sigma_min^2 from its Gram matrix, with a
    certificate, and turns U's smallest column after the smallest singular vector; where it does not certify its value
    (a cold or stale U, another singular value close), the values-only Jacobi runs and rotates U. ``W`` (m, 2 m + 1)
    or wider: scratch. Over the paper run's 19593
    Jacobians in a loop inside numba, 384 ns a call against :func:`dls_sigma_into`'s 758 (the Jacobi taken at 214 of
    them; ``docs/design.md``).
    """
    scaled_rotated_into(J, scale, U, A)
    smin2 = near_orthogonal_sigma_min2(A, U, W)
    if smin2 < 0.0:
        jacobi_rotate(A, U, True)
        smin2 = min_column_norm2(A)
    return damping(smin2, J.shape[0], epsilon, lambda_max)


dls_values_into = leaf(_dls_values_into)


def _dls_solve_into(
    J: np.ndarray, b: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float, U: np.ndarray, A: np.ndarray,
    x: np.ndarray,
) -> tuple[float, float]:  # fmt: skip
    """:func:`dls_solve` without allocating: x (n,) = J# b; returns (sigma_min, lambda).

    The SVD is taken by rows: one-sided Jacobi on A = Js^T U (n, m), Js = J diag(scale), whose m columns end
    orthogonal, A = V Sigma, A_i = sigma_i v_i. Then J# b = S sum_i A_i (u_i . b) / (sigma_i^2 + lambda^2). For the
    wide J of a redundant robot (5 x 12) that rotates 10 pairs of rows instead of 66 pairs of columns, and J's null
    space never enters. ``U`` (m, m), orthogonal: the warm start (the last step's left singular vectors), which
    receives the new U; ``A`` (n, m) is scratch, read by :func:`null_space_add`. A tall J (m > n: more rows than free
    joints) leaves m - n columns of A at rounding level: they are not singular vectors and are left out.
    """
    m, n = J.shape
    smin, smin2, lam2 = dls_sigma_into(J, scale, epsilon, lambda_max, U, A)
    for r in range(n):
        x[r] = 0.0
    for i in range(m):
        s2 = 0.0
        for r in range(n):
            s2 += A[r, i] * A[r, i]
        if s2 < smin2 or s2 + lam2 == 0.0:  # not a singular vector (a tall J), or sigma = lambda = 0: nothing to invert
            continue
        t = 0.0
        for r in range(m):
            t += U[r, i] * b[r]
        y = t / (s2 + lam2)
        for r in range(n):
            x[r] += A[r, i] * y
    for r in range(n):
        x[r] *= scale[r]
    return smin, math.sqrt(lam2)


dls_solve_into = leaf(_dls_solve_into)


def _orthonormalize(U: np.ndarray) -> None:
    """U's columns made orthonormal in place (modified Gram-Schmidt), for a U (m, n) that is nearly so.

    The warm start of the SVD is a product of every rotation since the run began: each step's rounding moves it
    from orthogonal by about 2e-16, and the singular values of Js^T U then drift from J's by as much (4e-12 of
    sigma_min after the paper run's 19593 steps). :mod:`mobman_pin.engine.loop` calls this every
    :data:`mobman_pin.engine.loop.ORTHONORMALIZE_EVERY` steps.
    """
    m, n = U.shape
    for j in range(n):
        for i in range(j):
            t = 0.0
            for r in range(m):
                t += U[r, i] * U[r, j]
            for r in range(m):
                U[r, j] -= t * U[r, i]
        t = 0.0
        for r in range(m):
            t += U[r, j] * U[r, j]
        t = 1.0 / math.sqrt(t)
        for r in range(m):
            U[r, j] *= t


orthonormalize = leaf(_orthonormalize)


def _symmetric_pinv_apply(G: np.ndarray, a: np.ndarray, rcond: float, V: np.ndarray, D: np.ndarray, out: np.ndarray) -> None:
    """out (n,) = G^+ a for a symmetric G (n, n): numpy's pinv(G, rcond, hermitian=True) @ a, without allocating.

    Cyclic Jacobi on a copy of G in D (n, n, scratch), its eigenvectors in V (n, n); eigenvalues below rcond times
    the largest in magnitude are dropped. For the 3 x 3 apparent-mass matrices of the inertial repulsion.
    """
    n = G.shape[0]
    for i in range(n):
        for j in range(n):
            D[i, j] = G[i, j]
            V[i, j] = 1.0 if i == j else 0.0
    for _ in range(50):
        off = scale = 0.0
        for i in range(n):
            scale += D[i, i] * D[i, i]
            for j in range(i + 1, n):
                off += D[i, j] * D[i, j]
        if off <= 1e-32 * scale or off == 0.0:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                if D[p, q] == 0.0:
                    continue
                theta = (D[q, q] - D[p, p]) / (2.0 * D[p, q])
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):  # D = J^T D J, by columns then rows
                    dkp, dkq = D[k, p], D[k, q]
                    D[k, p], D[k, q] = c * dkp - s * dkq, s * dkp + c * dkq
                for k in range(n):
                    dpk, dqk = D[p, k], D[q, k]
                    D[p, k], D[q, k] = c * dpk - s * dqk, s * dpk + c * dqk
                for k in range(n):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p], V[k, q] = c * vkp - s * vkq, s * vkp + c * vkq
    largest = 0.0
    for i in range(n):
        largest = max(largest, abs(D[i, i]))
    for i in range(n):
        out[i] = 0.0
    for c2 in range(n):
        w = D[c2, c2]
        if not abs(w) > rcond * largest:
            continue
        t = 0.0
        for k in range(n):
            t += V[k, c2] * a[k]
        t /= w
        for k in range(n):
            out[k] += V[k, c2] * t


symmetric_pinv_apply = leaf(_symmetric_pinv_apply)


def _null_space_add(A: np.ndarray, scale: np.ndarray, lam: float, p: np.ndarray, x: np.ndarray) -> None:
    """x (n,) += N p, N = I - J# J of the damped inverse (:class:`mobman_pin.control.controller.DampedInverse`), from :func:`dls_solve_into`'s A.

    In the scaled velocities N_s = I - V diag(sigma^2 / (sigma^2 + lambda^2)) V^T = I - sum_i A_i A_i^T /
    (sigma_i^2 + lambda^2) (A_i = sigma_i v_i), and N = S N_s S^-1 with S = diag(scale):
    x += p - S sum_i A_i (A_i . S^-1 p) / (sigma_i^2 + lambda^2).
    """
    n, m = A.shape
    lam2 = lam * lam
    smin2 = min_column_norm2(A)
    for r in range(n):
        x[r] += p[r]
    for i in range(m):
        s2 = d = 0.0
        for r in range(n):
            s2 += A[r, i] * A[r, i]
            d += A[r, i] * p[r] / scale[r]
        if s2 < smin2 or s2 + lam2 == 0.0:  # not a singular vector (a tall J), or sigma = 0: N keeps it whole
            continue
        coeff = d / (s2 + lam2)
        for r in range(n):
            x[r] -= scale[r] * A[r, i] * coeff


null_space_add = leaf(_null_space_add)


def _dls_solve_from(
    J: np.ndarray, b: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float, U0: np.ndarray
) -> tuple[np.ndarray, float, float]:
    """:func:`dls_solve` with the SVD warm-started from U0 (m, m) orthogonal, which receives the new U."""
    m, n = J.shape
    x = np.empty(n)
    smin, lam = dls_solve_into(J, b, scale, epsilon, lambda_max, U0, np.empty((n, m)), x)
    return x, smin, lam


dls_solve_from = jit(_dls_solve_from)


def _dls_solve(J: np.ndarray, b: np.ndarray, scale: np.ndarray, epsilon: float, lambda_max: float) -> tuple[np.ndarray, float, float]:
    """x = J# b with J (m, n), its columns scaled by ``scale``: (x, sigma_min, lambda).

    :class:`mobman_pin.control.controller.DampedInverse` (Nakamura's schedule) by the Jacobi SVD of Js^T
    (:func:`dls_solve_into`): J# b = S A diag(1 / (sigma^2 + lambda^2)) U^T b with Js^T U = A.
    """
    return dls_solve_from(J, b, scale, epsilon, lambda_max, np.eye(J.shape[0]))


dls_solve = jit(_dls_solve)


__all__ = ["SERIES_ZETA", "cholesky_factor_into", "cholesky_factor_n", "cholesky_solve_into", "cholesky_solve_n", "cholesky_solve_sized", "damping", "dls_sigma_into", "dls_solve", "dls_solve_from", "dls_solve_into", "dls_values_into", "forward_substitute", "forward_substitute_n", "jacobi_angle", "jacobi_rotate", "jacobi_svd", "jacobi_svd_from", "matvec", "null_space_add", "orthonormalize", "scaled_rotated_into", "spd_solve", "symmetric_pinv_apply"]
