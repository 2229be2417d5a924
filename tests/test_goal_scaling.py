"""The repulsion faded near the goal (GoalScaling, after Ge & Cui 2000): its factor, both engines, and the scene it fixes.

An obstacle within rho0 of the goal holds plain FIRAS's robot off the goal: the attraction and the repulsion
balance short of it (issue 20: 390 of 1000 random scenes have one). Scaled by min(1, |X - X_d| / rho_s)^n, the
repulsion vanishes at the goal, which is then the field's equilibrium.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mobman_pin import ScenarioError
from mobman_pin.control.potentials import GoalScaling
from mobman_pin.engine import loop
from mobman_pin.geometry.obstacles import Cylinder
from mobman_pin.pipeline import build_controller, run_scenario
from mobman_pin.scenario import build_robot, paper_scenario, scenario_from_dict


def test_the_factor_is_the_formula():
    """s = (rho_g / rho_s)^n inside rho_s, 1 outside (by hand: 0.5^2 = 0.25, 0.1^1.5 = 0.0316...)."""
    g = GoalScaling(rho_s=2.0, n=2.0)
    assert g.scale(1.0) == 0.25 and g.scale(0.0) == 0.0 and g.scale(2.0) == 1.0 and g.scale(7.0) == 1.0
    assert GoalScaling(rho_s=1.0, n=1.5).scale(0.1) == pytest.approx(0.1**1.5, rel=1e-15)
    with pytest.raises(ScenarioError, match=r"^goal_scaling.rho_s must be a finite number > 0, got 0.0$"):
        GoalScaling(rho_s=0.0)


#: a post 0.3 m in radius beside the paper's goal (the base point's goal is 0.56 m from its axis)
POST = Cylinder(center=[5.6, 3.3, 0.5], radius=0.3, height=1.0, name="post")


@pytest.fixture(scope="module")
def beside_the_goal():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return paper_scenario().replace(obstacles=(POST,), limits=False, escape="none", duration=40.0, planner="field")


def test_plain_firas_stops_short_and_the_scaled_field_arrives(beside_the_goal):
    plain = run_scenario(beside_the_goal)
    scaled = run_scenario(beside_the_goal.replace(goal_scaling=GoalScaling()))
    assert plain.engine_name == scaled.engine_name == "compiled"
    assert plain.result.status == "local minimum" and plain.result.summary()["final_task_error"] > 0.1  # 12.5 cm short
    assert scaled.result.status == "converged" and scaled.result.summary()["final_task_error"] < 0.01
    assert min(scaled.result.summary()["min_clearance"].values()) > 0.2  # it passes the post, it does not cut through it
    ref = run_scenario(beside_the_goal.replace(goal_scaling=GoalScaling()), engine="pinocchio")
    assert ref.result.status == "converged" and abs(ref.result.t[-1] - scaled.result.t[-1]) <= 2e-3


def test_the_compiled_law_scales_as_the_python_law_per_query(beside_the_goal):
    """At 100 states of the run, rho_s = 8 m (every state scaled): the compiled tau* equals the Python one."""
    sc = beside_the_goal.replace(goal_scaling=GoalScaling(rho_s=8.0, n=2.0))
    robot = build_robot(sc)
    run = run_scenario(sc, robot=robot, engine="pinocchio")
    scaled, plain = build_controller(robot, sc), build_controller(robot, sc.replace(goal_scaling=None))
    rows = np.linspace(0, len(run.result.t) - 1, 100).astype(int)
    differ = 0
    for k in rows:
        q, v = run.result.q[k], run.result.v[k]
        ref, got = scaled(q, v), loop.law_at(scaled, q, v)
        scale = max(1.0, float(np.abs(ref.tau_request).max()))
        assert np.abs(got.tau_request - ref.tau_request).max() <= 2e-4 * scale
        differ += bool(np.abs(plain(q, v).tau_request - ref.tau_request).max() > 1e-3 * scale)
    assert differ >= 30  # the scaling acts at these states: the comparison is not of plain FIRAS twice


def test_scenario_files_name_it():
    base = {"start": {"x": 0, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]}, "goal": {"x": 5, "y": 4, "phi_deg": 30, "theta_deg": [60, 10, 20]}}
    assert scenario_from_dict({**base, "goal_scaling": True}).goal_scaling == GoalScaling()
    assert scenario_from_dict({**base, "goal_scaling": {"rho_s": 0.5, "n": 1}}).goal_scaling == GoalScaling(0.5, 1.0)
    assert scenario_from_dict(base).goal_scaling is None
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict({**base, "goal_scaling": {"rho": 0.5}})
    assert str(err.value).startswith("scenario: field 'goal_scaling.rho': unknown field")
