"""The paper's closed forms for the three-link mobile manipulator.

:class:`ClosedFormModel` mirrors the API of :class:`~mobman_pin.MobileManipulator`
term by term, computed from the generated closed forms (``_generated.py``,
derived by ``_generate.py`` from eq. 16-20 and eq. 4) instead of Pinocchio.
It serves as an independent check of the Pinocchio path and as a fast path.

Forms (``form=``):

* ``"corrected"``: every misprint corrected (see ``docs/errata.md``);
* ``"printed"``: as printed: y_A of eq. 4 with cos(phi + th1), y_3 of eq. 18
  with r2, eq. 19 without the z-velocities, dU/dth2 with its stray term, and
  B(q) without its phi row (then S^T B is singular);
* ``"eq19"``: only eq. 19 as printed (the z-velocities omitted).
"""

from __future__ import annotations

import numpy as np

from .._validation import as_vector
from ..dynamics.nonholonomic import (
    DifferentialDrive,
    ReducedDynamics,
    TaskSpaceDynamics,
    project,
    task_space,
)
from ..dynamics.params import PaperParams
from ..exceptions import InputError, ParameterError
from . import _generated as gen

FORMS = ("corrected", "printed", "eq19")


class ClosedFormModel:
    """Closed-form M, V, G, S, B, X, J and the projected dynamics of the paper robot (wheel mass m_w included).

    Args:
        params: physical parameters (defaults if None).
        look_ahead: the base output point ahead of P [m]; defaults to ``params.d``.
        form: ``"corrected"`` (default), ``"printed"`` or ``"eq19"`` (see module doc).
    """

    def __init__(self, params: PaperParams | None = None, look_ahead: float | None = None, form: str = "corrected") -> None:
        self.params = PaperParams() if params is None else params
        if form not in FORMS:
            raise ParameterError(f"form={form!r} is not a closed form; choose one of {list(FORMS)}")
        self.form = form
        self.look_ahead = self.params.d if look_ahead is None else float(look_ahead)
        if not np.isfinite(self.look_ahead) or self.look_ahead == 0.0:
            raise ParameterError(f"look_ahead={self.look_ahead!r} is invalid: it must be non-zero and finite (errata E8)")
        self.p = self.params.as_tuple()
        self.drive = DifferentialDrive(self.params.R, self.params.D, 3)
        geo = "printed" if form == "printed" else "corrected"  # eq. 4, 18 and dU/dth2 are corrected in "eq19"
        self._M = getattr(gen, f"mass_matrix_{form}")
        self._V = getattr(gen, f"coriolis_{form}")
        self._T = getattr(gen, f"kinetic_energy_{form}")
        self._G = getattr(gen, f"gravity_{geo}")
        self._com = getattr(gen, f"com_positions_{geo}")
        self._X = getattr(gen, f"output_{geo}")
        self._Jq = getattr(gen, f"output_jacobian_q_{geo}")
        self._dJq = getattr(gen, f"output_jacobian_q_dot_{geo}")

    nq = 6
    nv = 5

    def _qv(self, q: object, v: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = as_vector("q", q, 6)
        v = as_vector("v", v, 5)
        return q, v, self.drive.S(q) @ v

    # full model
    def mass_matrix(self, q: object) -> np.ndarray:
        """M(q), (6, 6), from T (eq. 19)."""
        return self._M(as_vector("q", q, 6), self.p)

    def coriolis(self, q: object, qdot: object) -> np.ndarray:
        """V(q, qdot), (6,), by Christoffel symbols of M."""
        return self._V(as_vector("q", q, 6), as_vector("qdot", qdot, 6), self.p)

    def gravity(self, q: object) -> np.ndarray:
        """G(q) = dU/dq, (6,) (eq. 20; appendix)."""
        return self._G(as_vector("q", q, 6), self.p)

    def nonlinear_effects(self, q: object, qdot: object) -> np.ndarray:
        """V(q, qdot) + G(q), (6,)."""
        return self.coriolis(q, qdot) + self.gravity(q)

    def kinetic_energy(self, q: object, v: object) -> float:
        """T (eq. 19) [J] at qdot = S v."""
        q, v, qdot = self._qv(q, v)
        return float(self._T(q, qdot, self.p)) + 0.5 * self.params.wheel_spin_inertia * float(v[0] ** 2 + v[1] ** 2)

    def potential_energy(self, q: object) -> float:
        """U (eq. 20) [J]."""
        return float(gen.potential_energy(as_vector("q", q, 6), self.p))

    def com_positions(self, q: object) -> np.ndarray:
        """Centres of mass of links 1, 2, 3 (eq. 16-18), rows, (3, 3) [m], world frame."""
        return self._com(as_vector("q", q, 6), self.p)

    # constraint
    def constraint_matrix(self, q: object) -> np.ndarray:
        """A(q) = [sin phi, -cos phi, 0, 0, 0, 0] (eq. 2)."""
        return self.drive.constraint_matrix(as_vector("q", q, 6))

    def S(self, q: object) -> np.ndarray:
        """S(q) (eq. 3), with D the half track."""
        return self.drive.S(as_vector("q", q, 6))

    def S_dot(self, q: object, v: object) -> np.ndarray:
        """dS/dt at (q, v)."""
        q, v, _ = self._qv(q, v)
        return self.drive.S_dot(q, v)

    def B(self, q: object) -> np.ndarray:
        """B(q); the printed form lacks the phi row (a zero row here)."""
        B = self.drive.B(as_vector("q", q, 6))
        if self.form == "printed":
            B[2, :] = 0.0
        return B

    # projected dynamics
    def reduced_dynamics(self, q: object, v: object) -> ReducedDynamics:
        """Eq. 7: Mbar = S^T M S + I_spin on the wheel rates, Vbar = S^T (V + M Sdot v), Gbar = S^T G, Bbar = S^T B.

        The wheels' spin inertia m_w R^2 / 2 acts on their own rates and on
        nothing else (an axisymmetric wheel), so it adds to Mbar's wheel diagonal
        and leaves Vbar unchanged.
        """
        q, v, qdot = self._qv(q, v)
        M = self._M(q, self.p)
        V_plus = self._V(q, qdot, self.p) + M @ (self.drive.S_dot(q, v) @ v)
        rd = project(M, V_plus, self._G(q, self.p), self.drive.S(q), self.B(q))
        Mbar = rd.Mbar.copy()
        Mbar[0, 0] += self.params.wheel_spin_inertia
        Mbar[1, 1] += self.params.wheel_spin_inertia
        return rd._replace(Mbar=Mbar)

    def forward_dynamics(self, q: object, v: object, tau: object) -> np.ndarray:
        """v' from eq. 7, (5,)."""
        tau = as_vector("tau", tau, 5)
        rd = self.reduced_dynamics(q, v)
        return np.linalg.solve(rd.Mbar, rd.Bbar @ tau - rd.Vbar - rd.Gbar)

    # output
    def end_effector(self, q: object) -> np.ndarray:
        """Position of A (eq. 4), (3,) [m]."""
        return self.output(q)[:3]

    def output(self, q: object) -> np.ndarray:
        """X = [x_A, y_A, z_A, x_L, y_L] (eq. 5 with the look-ahead point), (5,) [m]."""
        return self._X(as_vector("q", q, 6), self.p, self.look_ahead)

    def output_jacobian(self, q: object) -> np.ndarray:
        """J = (dX/dq) S, (5, 5)."""
        q = as_vector("q", q, 6)
        return self._Jq(q, self.p, self.look_ahead) @ self.drive.S(q)

    def output_jacobian_dot(self, q: object, v: object) -> np.ndarray:
        """dJ/dt = (d/dt dX/dq) S + (dX/dq) Sdot, (5, 5)."""
        q, v, qdot = self._qv(q, v)
        return self._dJq(q, qdot, self.p, self.look_ahead) @ self.drive.S(q) + self._Jq(
            q, self.p, self.look_ahead
        ) @ self.drive.S_dot(q, v)

    def task_space_dynamics(self, q: object, v: object) -> TaskSpaceDynamics:
        """Eq. 8 (corrected): M = Mbar J^-1, V = Vbar - Mbar J^-1 Jdot v, G = Gbar, B = Bbar."""
        q, v, _ = self._qv(q, v)
        try:
            return task_space(self.reduced_dynamics(q, v), self.output_jacobian(q), self.output_jacobian_dot(q, v), v)
        except np.linalg.LinAlgError as exc:
            raise InputError(f"the output Jacobian J is singular at q={q.tolist()}: eq. 8 cannot be formed") from exc


__all__ = ["ClosedFormModel", "FORMS"]
