"""The paper's physical parameters (Guo & Hu 2005, sections 2-3 and appendix).

The paper prints no numerical values. The defaults below are *chosen here*:
a 30 kg differential-drive platform with a 0.9 m reach arm, in the proportions
of common research mobile manipulators. Every field is in SI units.

Geometry (see the README's conventions):

* P is the midpoint of the rear axle, the root of the URDF; C is the platform's
  centre of mass and the foot of link 1, a distance ``d`` ahead of P.
* ``D`` is the distance from P to *each* wheel (half the track). The paper calls
  D the distance between the wheels, but its S(q) (eq. 3) needs half of it
  (errata E7).
* ``r_i`` is the distance from the proximal end of link i to its centre of mass.
* The wheels are massless by default, as in the paper. With ``m_w > 0`` each
  wheel is a uniform solid cylinder of radius R and width ``WHEEL_WIDTH_RATIO * R``
  (the xacro's): spin inertia m_w R^2 / 2, diametral m_w (3 R^2 + w^2) / 12.

The order of the fields is the order of the parameter tuple ``p`` that the
generated closed forms and the compiled engine take (:data:`PARAM_ORDER`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from ..exceptions import ParameterError

_LENGTHS = ("R", "D", "l1", "l2", "l3")
_MASSES = ("m0", "m1", "m2", "m3")
_INERTIAS = ("J0", "J1", "J2", "J3")
#: wheel width / wheel radius of the paper robot's wheels (the xacro's)
WHEEL_WIDTH_RATIO = 0.4


@dataclass(frozen=True)
class PaperParams:
    """Physical parameters of the three-link mobile manipulator, in SI units.

    Attributes:
        R: wheel radius [m].
        D: distance from P to each driven wheel, half the track [m].
        d: distance from P forward to the platform's centre of mass C [m] (>= 0).
        l1, l2, l3: link lengths [m].
        r1, r2, r3: distance from the proximal joint of link i to its centre of
            mass [m], in (0, l_i].
        m0: platform mass [kg]; m1, m2, m3: link masses [kg].
        J0: platform yaw inertia about C [kg m^2]; J1: link 1 yaw inertia about
            its axis [kg m^2]; J2, J3: isotropic inertias of links 2 and 3 about
            their centres of mass [kg m^2] (eq. 19 is exact only then).
        m_w: mass of each wheel [kg] (>= 0; 0, massless, is the paper's model).
        g: gravitational acceleration [m/s^2], acting along -z.
    """

    R: float = 0.10
    D: float = 0.25
    d: float = 0.20
    l1: float = 0.40
    l2: float = 0.50
    l3: float = 0.40
    r1: float = 0.20
    r2: float = 0.25
    r3: float = 0.20
    m0: float = 25.0
    m1: float = 3.0
    m2: float = 2.0
    m3: float = 1.0
    J0: float = 0.90
    J1: float = 0.02
    J2: float = 0.05
    J3: float = 0.02
    m_w: float = 0.0
    g: float = 9.81

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"parameter {f.name} must be a real number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f"parameter {f.name} must be finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        for name in _LENGTHS:
            _require(getattr(self, name) > 0.0, name, getattr(self, name), "a length > 0 [m]")
        for name in _MASSES:
            _require(getattr(self, name) > 0.0, name, getattr(self, name), "a mass > 0 [kg]")
        for name in _INERTIAS:
            _require(getattr(self, name) > 0.0, name, getattr(self, name), "an inertia > 0 [kg m^2]")
        _require(self.d >= 0.0, "d", self.d, "a distance >= 0 [m] from P forward to C")
        _require(self.m_w >= 0.0, "m_w", self.m_w, "a wheel mass >= 0 [kg]")
        _require(self.g >= 0.0, "g", self.g, "a gravitational acceleration >= 0 [m/s^2]")
        for i in (1, 2, 3):
            r, l = getattr(self, f"r{i}"), getattr(self, f"l{i}")
            if not 0.0 < r <= l:
                raise ParameterError(f"parameter r{i}={r!r} must lie in (0, l{i}] = (0, {l!r}] [m]")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> PaperParams:
        """Build from a mapping, rejecting unknown names (defaults fill the rest)."""
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ParameterError(f"unknown parameter(s) {unknown}; valid names are {known}")
        return cls(**dict(values))

    def replace(self, **changes: Any) -> PaperParams:
        """A copy with some fields changed, validated; unknown names are rejected."""
        base = self.as_dict()
        unknown = sorted(set(changes) - set(base))
        if unknown:
            raise ParameterError(f"unknown parameter(s) {unknown}; valid names are {list(base)}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The parameters as an ordered ``{symbol: value}`` dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def as_tuple(self) -> tuple[float, ...]:
        """The parameter tuple ``p`` of the closed forms and the compiled engine, in :data:`PARAM_ORDER`."""
        return tuple(getattr(self, n) for n in PARAM_ORDER)

    @property
    def total_mass(self) -> float:
        """M0 = m0 + m1 + m2 + m3 + 2 m_w [kg] (appendix, with the wheels)."""
        return self.m0 + self.m1 + self.m2 + self.m3 + 2.0 * self.m_w

    @property
    def wheel_spin_inertia(self) -> float:
        """Each wheel's moment of inertia about its axle, m_w R^2 / 2 [kg m^2]."""
        return 0.5 * self.m_w * self.R**2

    @property
    def wheel_diametral_inertia(self) -> float:
        """Each wheel's moment of inertia about a diameter, m_w (3 R^2 + w^2) / 12 [kg m^2]."""
        return self.m_w * (3.0 * self.R**2 + (WHEEL_WIDTH_RATIO * self.R) ** 2) / 12.0


#: the order of the parameter tuple ``p`` (the dataclass's field order), defined once
PARAM_ORDER: tuple[str, ...] = tuple(f.name for f in fields(PaperParams))
#: index of each parameter in ``p``
PARAM_INDEX: dict[str, int] = {n: i for i, n in enumerate(PARAM_ORDER)}


def _require(ok: bool, name: str, value: float, expected: str) -> None:
    if not ok:
        raise ParameterError(f"parameter {name}={value!r} is invalid: expected {expected}")
