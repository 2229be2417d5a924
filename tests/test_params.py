"""PaperParams: defaults, validation messages, unknown names."""

from __future__ import annotations

import math

import pytest

from mobman_pin import PaperParams, ParameterError


def test_defaults_valid_and_si():
    p = PaperParams()
    assert p.total_mass == pytest.approx(p.m0 + p.m1 + p.m2 + p.m3)
    assert list(p.as_dict()) == "R D d l1 l2 l3 r1 r2 r3 m0 m1 m2 m3 J0 J1 J2 J3 m_w g".split()
    assert all(isinstance(v, float) for v in p.as_dict().values())


def test_parameter_tuple_order_is_the_generated_code_order():
    """p's order is defined once (PARAM_ORDER); the generated closed forms unpack the same order."""
    from mobman_pin.closed_form import _generated
    from mobman_pin.dynamics.params import PARAM_ORDER

    assert _generated.PARAMS == PARAM_ORDER
    p = PaperParams(R=0.11, m_w=1.5)
    assert p.as_tuple()[PARAM_ORDER.index("R")] == 0.11 and p.as_tuple()[PARAM_ORDER.index("m_w")] == 1.5


def test_wheel_mass_validated():
    with pytest.raises(ParameterError) as err:
        PaperParams(m_w=-1.0)
    assert str(err.value) == "parameter m_w=-1.0 is invalid: expected a wheel mass >= 0 [kg]"


def test_frozen():
    with pytest.raises(AttributeError):
        PaperParams().R = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "change, message",
    [
        ({"m2": 0.0}, "parameter m2=0.0 is invalid: expected a mass > 0 [kg]"),
        ({"m0": -1.0}, "parameter m0=-1.0 is invalid: expected a mass > 0 [kg]"),
        ({"l1": 0.0}, "parameter l1=0.0 is invalid: expected a length > 0 [m]"),
        ({"R": -0.1}, "parameter R=-0.1 is invalid: expected a length > 0 [m]"),
        ({"J3": 0.0}, "parameter J3=0.0 is invalid: expected an inertia > 0 [kg m^2]"),
        ({"d": -0.2}, "parameter d=-0.2 is invalid: expected a distance >= 0 [m] from P forward to C"),
        ({"g": -9.81}, "parameter g=-9.81 is invalid: expected a gravitational acceleration >= 0 [m/s^2]"),
        ({"r2": 0.6}, "parameter r2=0.6 must lie in (0, l2] = (0, 0.5] [m]"),
        ({"r1": 0.0}, "parameter r1=0.0 must lie in (0, l1] = (0, 0.4] [m]"),
        ({"D": math.nan}, "parameter D must be finite, got nan"),
        ({"l3": math.inf}, "parameter l3 must be finite, got inf"),
        ({"m1": "3"}, "parameter m1 must be a real number, got '3'"),
        ({"m1": True}, "parameter m1 must be a real number, got True"),
    ],
)
def test_invalid_values(change, message):
    with pytest.raises(ParameterError) as err:
        PaperParams(**change)
    assert str(err.value) == message


def test_r_equal_to_l_is_allowed():
    assert PaperParams(r3=0.4).r3 == 0.4


def test_unknown_names():
    names = list(PaperParams().as_dict())
    with pytest.raises(ParameterError) as err:
        PaperParams.from_dict({"R": 0.2, "mass": 3.0, "Lw": 1.0})
    assert str(err.value) == f"unknown parameter(s) ['Lw', 'mass']; valid names are {names}"
    with pytest.raises(ParameterError) as err:
        PaperParams().replace(l4=1.0)
    assert str(err.value) == f"unknown parameter(s) ['l4']; valid names are {names}"


def test_from_dict_and_replace():
    p = PaperParams.from_dict({"R": 0.2})
    assert p.R == 0.2 and p.D == PaperParams().D
    assert p.replace(D=0.3).D == 0.3
    with pytest.raises(ParameterError, match="parameter D=-0.3 is invalid"):
        p.replace(D=-0.3)
