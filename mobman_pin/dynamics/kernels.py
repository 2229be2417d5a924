"""Small numerical kernels, written once: plain numpy functions that numba compiles when it is installed.

Each function here is the one definition of its computation. With numba
(``pip install 'mobman-pin[fast]'``) the module compiles them (cached on disk);
without it they run as the plain Python they are, with the same results
(``tests/test_kernels.py`` holds the two equal).

* :func:`model_inputs`: Pinocchio's (q, v, a) of the public (q, v): the
  configuration with wheel angles 0, E v and Edot v (E the velocity map,
  :meth:`mobman_pin.MobileManipulator.velocity_map`).
* :func:`reduced_solve`: v' of eq. 7 from Pinocchio's M (upper triangle, as
  ``crba`` leaves it) and h = C E v + M Edot v + G (one ``rnea``): Mbar =
  E^T M E and E^T h without forming E, then a Cholesky solve.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import inline_leaf, jit, leaf, literally
from .warm_sigma import near_orthogonal_sigma_min2


def _base_columns(phi: float, R: float, D: float, sr: float, sl: float) -> np.ndarray:
    """Rows x, y, phi of S(q) for the wheel rates (3, 2) (eq. 3; signs: each wheel axis's)."""
    c, s = math.cos(phi), math.sin(phi)
    h, k = R / 2.0, R / (2.0 * D)
    out = np.empty((3, 2))
    out[0, 0], out[0, 1] = h * c * sr, h * c * sl
    out[1, 0], out[1, 1] = h * s * sr, h * s * sl
    out[2, 0], out[2, 1] = k * sr, -k * sl
    return out


base_columns = jit(_base_columns)


def layout(template_nv: int, wheel_v, arm_v, lin_q, lin_pub, cont_q, cont_pub) -> np.ndarray:
    """Pack a robot's index maps into one int array for :func:`model_inputs` and :func:`reduced_solve`.

    [nv_model, n_arm, n_lin, n_cont, wheel_v (2), arm_v, lin_q, lin_pub, cont_q, cont_pub]: one
    argument instead of seven (numba's call overhead grows with the number of arguments).
    """
    parts = [np.array([template_nv, len(arm_v), len(lin_q), len(cont_q)]), wheel_v, arm_v, lin_q, lin_pub, cont_q, cont_pub]
    return np.concatenate([np.asarray(p, dtype=np.int64) for p in parts])


@jit
def model_inputs(q: np.ndarray, v: np.ndarray, template: np.ndarray, lay: np.ndarray, drive: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_model, E v, Edot v) for Pinocchio from the public q (nq,) and v (nv,).

    ``lay``: :func:`layout`; ``drive``: [R, D, sign_r, sign_l].
    """
    nv_model, n_arm, n_lin, n_cont = lay[0], lay[1], lay[2], lay[3]
    o_arm = 6
    o_lin = o_arm + n_arm
    o_cont = o_lin + 2 * n_lin
    qm = template.copy()
    qm[0], qm[1], qm[2] = q[0], q[1], q[2]
    for i in range(n_lin):
        qm[lay[o_lin + i]] = q[lay[o_lin + n_lin + i]]
    for i in range(n_cont):
        c, p = lay[o_cont + i], lay[o_cont + n_cont + i]
        qm[c] = math.cos(q[p])
        qm[c + 1] = math.sin(q[p])
    Sb = base_columns(q[2], drive[0], drive[1], drive[2], drive[3])
    vm = np.zeros(nv_model)
    for r in range(3):
        vm[r] = Sb[r, 0] * v[0] + Sb[r, 1] * v[1]
    vm[lay[4]] = v[0]
    vm[lay[5]] = v[1]
    for j in range(n_arm):
        vm[lay[o_arm + j]] = v[2 + j]
    # Edot v: only the x and y rows of E vary, with phi
    phi_dot = vm[2]
    am = np.zeros(nv_model)
    am[0] = -Sb[1, 0] * phi_dot * v[0] - Sb[1, 1] * phi_dot * v[1]
    am[1] = Sb[0, 0] * phi_dot * v[0] + Sb[0, 1] * phi_dot * v[1]
    return qm, vm, am


@jit
def project_vector(x: np.ndarray, Sb: np.ndarray, lay: np.ndarray) -> np.ndarray:
    """E^T x (nv,) for x over Pinocchio's velocity (model.nv,), without forming E; Sb: :func:`base_columns`."""
    nv = 2 + lay[1]
    out = np.empty(nv)
    for a in range(nv):
        if a < 2:
            out[a] = Sb[0, a] * x[0] + Sb[1, a] * x[1] + Sb[2, a] * x[2] + x[lay[4 + a]]
        else:
            out[a] = x[lay[6 + a - 2]]
    return out


@jit
def reduced_project(M_upper: np.ndarray, h: np.ndarray, phi: float, lay: np.ndarray, drive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(E^T M E, E^T h) without forming E; M given by its upper triangle (Pinocchio's crba)."""
    n_model = M_upper.shape[0]
    M = np.empty((n_model, n_model))
    for i in range(n_model):
        for j in range(i, n_model):
            M[i, j] = M_upper[i, j]
            M[j, i] = M_upper[i, j]
    n_arm = lay[1]
    nv = 2 + n_arm
    wheel = (lay[4], lay[5])
    Sb = base_columns(phi, drive[0], drive[1], drive[2], drive[3])
    # T = M E, column by column: E's wheel columns are S's base rows plus the wheel joint, the others unit vectors
    T = np.empty((n_model, nv))
    for r in range(n_model):
        for w in range(2):
            T[r, w] = M[r, 0] * Sb[0, w] + M[r, 1] * Sb[1, w] + M[r, 2] * Sb[2, w] + M[r, wheel[w]]
        for j in range(n_arm):
            T[r, 2 + j] = M[r, lay[6 + j]]
    Mbar = np.empty((nv, nv))
    for a in range(nv):
        if a < 2:
            for c in range(nv):
                Mbar[a, c] = Sb[0, a] * T[0, c] + Sb[1, a] * T[1, c] + Sb[2, a] * T[2, c] + T[wheel[a], c]
        else:
            for c in range(nv):
                Mbar[a, c] = T[lay[6 + a - 2], c]
    return Mbar, project_vector(h, Sb, lay)


@jit
def reduced_solve(M_upper: np.ndarray, h: np.ndarray, tau: np.ndarray, phi: float, lay: np.ndarray, drive: np.ndarray) -> np.ndarray:
    """v' (nv,) with (E^T M E) v' = tau - E^T h; M given by its upper triangle (Pinocchio's crba)."""
    Mbar, hbar = reduced_project(M_upper, h, phi, lay, drive)
    b = np.empty(hbar.shape[0])
    for a in range(hbar.shape[0]):
        b[a] = tau[a] - hbar[a]
    return spd_solve(Mbar, b)


@jit
def reduced_terms(
    M_upper: np.ndarray, h: np.ndarray, G: np.ndarray, phi: float, lay: np.ndarray, drive: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Eq. 7's (Mbar, Vbar, Gbar, finite) from crba's M, h = rnea(q, E v, Edot v) and G: Vbar = E^T (h - G), Gbar = E^T G.

    ``finite``: whether every entry of the three is finite (the caller's check of its inputs).
    """
    Mbar, hbar = reduced_project(M_upper, h, phi, lay, drive)
    Gbar = project_vector(G, base_columns(phi, drive[0], drive[1], drive[2], drive[3]), lay)
    nv = hbar.shape[0]
    Vbar = np.empty(nv)
    for a in range(nv):
        Vbar[a] = hbar[a] - Gbar[a]
    total = 0.0
    for a in range(nv):
        total += Vbar[a] + Gbar[a]
        for c in range(nv):
            total += Mbar[a, c]
    return Mbar, Vbar, Gbar, math.isfinite(total)


@jit
def output_terms(
    Jw_a: np.ndarray, dJw_a: np.ndarray, p_a: np.ndarray, Jw_b: np.ndarray, dJw_b: np.ndarray, p_b: np.ndarray, vm: np.ndarray,
    phi: float, lay: np.ndarray, drive: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(J, Jdot) (5, nv) of X = [A (3,), the look-ahead point's x, y] from Pinocchio's WORLD frame Jacobians.

    Jw (6, model.nv) and its time variation dJw at the frames' origins p (3,) (a: the end effector,
    b: the look-ahead point), vm = E v. The point Jacobian is Jw[:3] - p x Jw[3:], its rate
    dJw[:3] - pdot x Jw[3:] - p x dJw[3:] with pdot = Jp vm; the root's x and y columns of dJw are
    taken as zero (constant unit twists: Pinocchio 4.1's time variation has a spurious phi-dot term
    there). Then J = Jm E and Jdot = dJm E + Jm Edot, E's products written out as in
    :func:`reduced_project`.
    """
    nm = Jw_a.shape[1]
    Jm, dJm = np.empty((5, nm)), np.empty((5, nm))
    for which in range(2):
        Jw = Jw_a if which == 0 else Jw_b
        dJw = dJw_a if which == 0 else dJw_b
        p = p_a if which == 0 else p_b
        off, rows = (0, 3) if which == 0 else (3, 2)
        Jp = np.empty((3, nm))
        for c in range(nm):
            wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
            Jp[0, c] = Jw[0, c] - (p[1] * wz - p[2] * wy)
            Jp[1, c] = Jw[1, c] - (p[2] * wx - p[0] * wz)
            Jp[2, c] = Jw[2, c] - (p[0] * wy - p[1] * wx)
        pd = np.zeros(3)
        for r in range(3):
            for c in range(nm):
                pd[r] += Jp[r, c] * vm[c]
        for c in range(nm):
            wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
            zero = c < 2
            lx, ly, lz = (0.0, 0.0, 0.0) if zero else (dJw[0, c], dJw[1, c], dJw[2, c])
            ax, ay, az = (0.0, 0.0, 0.0) if zero else (dJw[3, c], dJw[4, c], dJw[5, c])
            d0 = lx - (pd[1] * wz - pd[2] * wy) - (p[1] * az - p[2] * ay)
            d1 = ly - (pd[2] * wx - pd[0] * wz) - (p[2] * ax - p[0] * az)
            d2 = lz - (pd[0] * wy - pd[1] * wx) - (p[0] * ay - p[1] * ax)
            for r in range(rows):
                Jm[off + r, c] = Jp[r, c]
                dJm[off + r, c] = d0 if r == 0 else (d1 if r == 1 else d2)
    n_arm = lay[1]
    nv = 2 + n_arm
    Sb = base_columns(phi, drive[0], drive[1], drive[2], drive[3])
    phi_dot = vm[2]
    J, Jdot = np.empty((5, nv)), np.empty((5, nv))
    for r in range(5):
        for w in range(2):
            wheel = lay[4 + w]
            J[r, w] = Jm[r, 0] * Sb[0, w] + Jm[r, 1] * Sb[1, w] + Jm[r, 2] * Sb[2, w] + Jm[r, wheel]
            # Edot's only entries: rows x, y of the wheel columns, (-Sb[1, w], Sb[0, w]) phi_dot
            Jdot[r, w] = dJm[r, 0] * Sb[0, w] + dJm[r, 1] * Sb[1, w] + dJm[r, 2] * Sb[2, w] + dJm[r, wheel] \
                + (Jm[r, 1] * Sb[0, w] - Jm[r, 0] * Sb[1, w]) * phi_dot  # fmt: skip
        for j in range(n_arm):
            J[r, 2 + j] = Jm[r, lay[6 + j]]
            Jdot[r, 2 + j] = dJm[r, lay[6 + j]]
    return J, Jdot


@jit
def sigma_min(J: np.ndarray, scale: np.ndarray) -> float:
    """The smallest of the min(m, n) singular values of J (m, n), its columns divided by ``scale`` (Jacobi SVD)."""
    m, n = J.shape
    A = np.empty((m, n))
    for r in range(m):
        for c in range(n):
            A[r, c] = J[r, c] / scale[c]
    jacobi_rotate(A, np.eye(n))  # (the rotations are not needed)
    return math.sqrt(min_column_norm2(A))


@jit
def task_space_terms(Mbar: np.ndarray, Vbar: np.ndarray, J: np.ndarray, Jdv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 8's M = Mbar J^-1 and V = Vbar - M Jdot v, given Jdot v (J square and invertible)."""
    M = np.linalg.solve(np.ascontiguousarray(J.T), np.ascontiguousarray(Mbar.T)).T.copy()
    n = Vbar.shape[0]
    V = np.empty(n)
    for r in range(n):
        t = Vbar[r]
        for c in range(J.shape[0]):
            t -= M[r, c] * Jdv[c]
        V[r] = t
    return M, V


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
    :func:`mobman_pin.dynamics.warm_sigma.near_orthogonal_sigma_min2` takes sigma_min^2 from its Gram matrix, with a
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


__all__ = ["SERIES_ZETA", "cholesky_factor_into", "cholesky_factor_n", "cholesky_solve_into", "cholesky_solve_n", "cholesky_solve_sized", "forward_substitute", "forward_substitute_n", "dls_solve", "dls_solve_from", "damping", "dls_sigma_into", "dls_solve_into", "dls_values_into", "jacobi_angle", "jacobi_rotate", "jacobi_svd", "jacobi_svd_from", "base_columns", "layout", "matvec", "model_inputs", "null_space_add", "orthonormalize", "output_terms", "project_vector", "reduced_project", "reduced_solve", "reduced_terms", "scaled_rotated_into", "sigma_min", "task_space_terms", "spd_solve", "symmetric_pinv_apply"]
