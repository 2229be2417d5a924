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

from ..jit import jit
from ..numerics.linalg import jacobi_rotate, min_column_norm2, spd_solve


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


__all__ = ["base_columns", "layout", "model_inputs", "output_terms", "project_vector", "reduced_project", "reduced_solve", "reduced_terms", "sigma_min", "task_space_terms"]
