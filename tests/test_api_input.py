"""The API's entry points refuse arguments of the wrong type with InputError, naming the argument (issue 21)."""

from __future__ import annotations

import pytest

from mobman_pin import InputError, MobileManipulator, paper_scenario, run_scenario, simulate
from mobman_pin.dynamics.description import default_urdf_path


def test_from_urdf_needs_a_path():
    with pytest.raises(InputError) as err:
        MobileManipulator.from_urdf(None)
    assert str(err.value) == "path must be the path of a URDF file (str or os.PathLike), got NoneType None"


@pytest.mark.parametrize("value", ["a", True, [0.2]])
def test_look_ahead_must_be_a_number(value):
    with pytest.raises(InputError) as err:
        MobileManipulator.from_urdf(default_urdf_path(), wheel_joints=("right_wheel_joint", "left_wheel_joint"), ee_frame="A",
                                    look_ahead=value)  # fmt: skip
    assert str(err.value) == f"look_ahead must be a number [m] (the base point's distance ahead of P), got {value!r}"


def test_run_scenario_needs_a_scenario():
    with pytest.raises(InputError) as err:
        run_scenario("paper")
    assert str(err.value) == "scenario must be a Scenario (paper_scenario(), load_scenario(path)), got str 'paper'"


def test_simulate_needs_a_callable_controller(robot):
    with pytest.raises(InputError) as err:
        simulate(robot, 42, paper_scenario().q_start, duration=0.01)
    assert str(err.value) == "controller must be None or callable as controller(q, v) -> ControlOutput, got int"


def test_a_negative_dt_is_named_as_dt():
    with pytest.raises(InputError) as err:
        run_scenario(paper_scenario().replace(dt=-1.0))
    assert str(err.value) == "dt must be a positive finite number, got -1.0"
