"""The differential-drive constraint and the dynamics projected through S(q).

This module knows nothing of the paper robot: a planar base (x, y, phi) driven
by two wheels of radius ``R`` at distance ``D`` either side of the axle
midpoint P, carrying ``n_arm`` joints. It holds the constraint (eq. 1-3), the
input matrix B(q), and the linear algebra of the reduced (eq. 7) and
task-space (eq. 8) dynamics, shared by the Pinocchio path and the closed forms.

Vectors: ``q = [x, y, phi, arm...]`` and ``qdot`` (world-frame rates) have
``3 + n_arm`` entries; ``v = [w_r, w_l, arm rates...]`` and ``tau = [tau_r,
tau_l, arm torques...]`` have ``2 + n_arm``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validation import as_positive
from ..exceptions import InputError


class ReducedDynamics(NamedTuple):
    """Eq. 7, Mbar v' + Vbar + Gbar = Bbar tau, in the reduced velocities v."""

    Mbar: np.ndarray  #: S^T M S, (nv, nv) [kg m^2]
    Vbar: np.ndarray  #: S^T (V + M Sdot v), (nv,) [N m]
    Gbar: np.ndarray  #: S^T G, (nv,) [N m]
    Bbar: np.ndarray  #: S^T B, (nv, nv) (the identity for this B)


class TaskSpaceDynamics(NamedTuple):
    """Eq. 8 (corrected), M X'' + V + G = B tau, on the output X."""

    M: np.ndarray  #: Mbar J^-1, (nv, nv)
    V: np.ndarray  #: Vbar - Mbar J^-1 Jdot v, (nv,) (the paper omits the factor v)
    G: np.ndarray  #: Gbar, (nv,)
    B: np.ndarray  #: Bbar, (nv, nv)


@dataclass(frozen=True)
class DifferentialDrive:
    """Kinematics of a differential-drive base with ``n_arm`` joints on top.

    With wheels of radii r_r and r_l (``radii``) the base's forward speed is (r_r w_r + r_l w_l) / 2
    and its yaw rate (r_r w_r - r_l w_l) / (2 D) (each rate times its wheel's sign): S(q) stays a
    basis of the rolling constraint's null space, with each wheel column scaled by its own radius.

    Attributes:
        R: wheel radius [m]; with unequal wheels, their mean (the axle's height above the floor).
        D: distance from the axle midpoint P to each wheel, half the track [m].
        n_arm: number of arm joints after the three base coordinates.
        signs: (sigma_r, sigma_l), +1 where a positive rate of the wheel joint
            drives the base forward, -1 where its URDF axis points the other way.
        radii: (r_r, r_l) [m], each wheel's own radius; None: both R.
    """

    R: float
    D: float
    n_arm: int
    signs: tuple[float, float] = (1.0, 1.0)
    radii: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "R", as_positive("wheel radius R", self.R))
        object.__setattr__(self, "D", as_positive("half track D", self.D))
        radii = (self.R, self.R) if self.radii is None else self.radii
        if len(radii) != 2:
            raise InputError(f"radii must be the right and the left wheel's radius [m], got {self.radii!r}")
        object.__setattr__(self, "radii", (as_positive("right wheel radius", radii[0]), as_positive("left wheel radius", radii[1])))
        if isinstance(self.n_arm, bool) or not isinstance(self.n_arm, (int, np.integer)) or self.n_arm < 0:
            raise InputError(f"n_arm must be a non-negative integer, got {self.n_arm!r}")
        if len(self.signs) != 2 or any(s not in (1.0, -1.0) for s in self.signs):
            raise InputError(f"signs must be two entries of +1 or -1, got {self.signs!r}")
        object.__setattr__(self, "signs", (float(self.signs[0]), float(self.signs[1])))

    @property
    def factors(self) -> tuple[float, float]:
        """Each wheel's sign times its radius over R: the wheel columns of S are R's, scaled by these (the kernels' drive[2:4])."""
        r_r, r_l = self.radii  # type: ignore[misc]
        return (self.signs[0] * r_r / self.R, self.signs[1] * r_l / self.R)

    @property
    def nq(self) -> int:
        """Number of configuration coordinates, 3 + n_arm."""
        return 3 + self.n_arm

    @property
    def nv(self) -> int:
        """Number of reduced velocities (and actuators), 2 + n_arm."""
        return 2 + self.n_arm

    def constraint_matrix(self, q: np.ndarray) -> np.ndarray:
        """A(q), (1, nq), with A(q) qdot = 0 the no-side-slip constraint (eq. 1-2)."""
        A = np.zeros((1, self.nq))
        A[0, 0] = np.sin(q[2])
        A[0, 1] = -np.cos(q[2])
        return A

    def S(self, q: np.ndarray) -> np.ndarray:
        """S(q), (nq, nv), a basis of the null space of A(q): qdot = S v (eq. 3)."""
        c, s = np.cos(q[2]), np.sin(q[2])
        h, k = self.R / 2.0, self.R / (2.0 * self.D)
        sr, sl = self.factors
        S = np.zeros((self.nq, self.nv))
        S[0, 0], S[0, 1] = h * c * sr, h * c * sl
        S[1, 0], S[1, 1] = h * s * sr, h * s * sl
        S[2, 0], S[2, 1] = k * sr, -k * sl
        S[3:, 2:] = np.eye(self.n_arm)
        return S

    def S_dot(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """dS/dt along qdot = S v, (nq, nv); only the x and y rows vary (with phi)."""
        c, s = np.cos(q[2]), np.sin(q[2])
        h = self.R / 2.0
        sr, sl = self.factors
        phi_dot = self.R / (2.0 * self.D) * (sr * v[0] - sl * v[1])
        Sd = np.zeros((self.nq, self.nv))
        Sd[0, 0], Sd[0, 1] = -h * s * phi_dot * sr, -h * s * phi_dot * sl
        Sd[1, 0], Sd[1, 1] = h * c * phi_dot * sr, h * c * phi_dot * sl
        return Sd

    def B(self, q: np.ndarray) -> np.ndarray:
        """B(q), (nq, nv): generalised forces Q = B tau of wheel and joint torques.

        The paper prints B without its phi row [D/R, -D/R, 0, ...]; then S^T B
        is singular (errata E6). With the row, S^T B = I (virtual work).
        """
        c, s = np.cos(q[2]), np.sin(q[2])
        sr, sl = self.signs
        r_r, r_l = self.radii  # type: ignore[misc]
        B = np.zeros((self.nq, self.nv))
        B[0, 0], B[0, 1] = sr * c / r_r, sl * c / r_l
        B[1, 0], B[1, 1] = sr * s / r_r, sl * s / r_l
        B[2, 0], B[2, 1] = sr * self.D / r_r, -sl * self.D / r_l
        B[3:, 2:] = np.eye(self.n_arm)
        return B

    def qdot(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """qdot = S(q) v, (nq,) [m/s, rad/s]."""
        return self.S(q) @ v


def project(M: np.ndarray, V_plus_MSdv: np.ndarray, G: np.ndarray, S: np.ndarray, B: np.ndarray) -> ReducedDynamics:
    """Eq. 7: project the full dynamics through S (V_plus_MSdv = V + M Sdot v)."""
    St = S.T
    return ReducedDynamics(St @ M @ S, St @ V_plus_MSdv, St @ G, St @ B)


def task_space(reduced: ReducedDynamics, J: np.ndarray, Jdot: np.ndarray, v: np.ndarray) -> TaskSpaceDynamics:
    """Eq. 8 (corrected) from eq. 7 and X' = J v, X'' = J v' + Jdot v.

    Raises:
        numpy.linalg.LinAlgError: if J is exactly singular.
    """
    Minv_J = np.linalg.solve(J.T, reduced.Mbar.T).T  # Mbar J^-1
    return TaskSpaceDynamics(Minv_J, reduced.Vbar - Minv_J @ (Jdot @ v), reduced.Gbar, reduced.Bbar)
