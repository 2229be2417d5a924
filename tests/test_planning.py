"""Issue 'planning for any robot', end to end: every shipped scenario converges within its robot's limits,
the paper's with its obstacles where they are; the unlimited plain law is today's run; bad input is refused
before any simulation.

The six long runs (about 4 minutes of simulation in all) share one process pool over the machine's cores.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from mobman_pin import ScenarioError
from mobman_pin.control.potentials import Attractive
from mobman_pin.dynamics import robots
from mobman_pin.geometry.obstacles import Sphere
from mobman_pin.pipeline import choose_engine, run_scenario
from mobman_pin.scenario import build_robot, load_scenario, paper_scenario, shipped_scenario

ROBOT_RUNS = [name for name, ok in robots.available().items() if ok and name != "paper"]
PAPER_RUNS = {
    "default": {},
    "critical": {"kv": Attractive.critical_damping(2.0)},
    "unlimited plain": {"limits": False, "escape": "none", "planner": "field"},
    "limited plain": {"escape": "none", "planner": "field"},
}


def _run(job: tuple[str, str]) -> dict:
    kind, name = job
    warnings.simplefilter("ignore")  # the named robots' URDFs carry InertiaWarnings (tested in test_robots)
    sc = paper_scenario().replace(**PAPER_RUNS[name]) if kind == "paper" else load_scenario(shipped_scenario(name))
    run = run_scenario(sc)
    s = run.result.summary()
    s["X_final"] = run.result.X[-1].tolist()
    s["engine_name"] = run.engine_name
    return s


@pytest.fixture(scope="module")
def runs() -> dict:
    jobs = [("paper", n) for n in PAPER_RUNS] + [("robot", n) for n in ROBOT_RUNS]
    with ProcessPoolExecutor(max_workers=2) as pool:
        return dict(zip(jobs, pool.map(_run, jobs), strict=True))


def _within_limits(s: dict) -> None:
    lim = s["limits"]
    assert lim["max_torque_ratio"] and max(lim["max_torque_ratio"].values()) <= 1.0 + 1e-9, lim["max_torque_ratio"]
    assert lim["position_violations"] == {} and lim["velocity_violations"] == {}, lim


@pytest.mark.parametrize("name", ["default", "critical"])
def test_paper_run_converges_within_its_limits(runs, name):
    s = runs[("paper", name)]
    assert s["status"] == "converged" and s["configuration_reached"] is True, s["message"]
    _within_limits(s)
    assert min(s["min_clearance"].values()) > 0.2  # past the pillar and the ball, which stay where they are
    assert s["engine_name"] == "compiled"  # the default law runs in the compiled loop (mobman_pin.engine.loop)


def test_unlimited_plain_law_is_todays_paper_run(runs):
    """--no-limits --escape none: the run of the previous release (converged at 10.558 s, recorded then)."""
    s = runs[("paper", "unlimited plain")]
    assert s["status"] == "converged" and s["message"].startswith("converged at t = 10.558 s")
    assert s["engine_name"] == "compiled"
    assert s["limits"]["max_torque_ratio"]["theta2"] > 6.0  # 1343 N m on a 200 N m joint, as the issue measured


def test_plain_field_within_limits_stalls_at_the_pillar(runs):
    """The comparison the escape is for: the same limits without it stop in front of the pillar."""
    s = runs[("paper", "limited plain")]
    assert s["status"] == "local minimum", s["message"]
    assert s["final_task_error"] > 5.0


#: Under planner 'field', Stretch's shipped run on the compiled engine passes a singular configuration at 10.07 s
#: (sigma_min 0, the wrist pitch held at its limit) and its wrist yaw reaches 1.022 rad/s against 1.0 (issue 20,
#: point 4). The guided planner (the default) moves the arm in joint space and stays within the limits.
@pytest.mark.parametrize("name", ROBOT_RUNS)
def test_shipped_robot_scenario_converges_within_its_limits(runs, name):
    s = runs[("robot", name)]
    assert s["status"] == "converged" and s["configuration_reached"] is True, s["message"]
    _within_limits(s)
    assert s["robot"] if "robot" in s else True
    assert all(v > 0.1 for v in s["min_clearance"].values())


def test_every_named_robot_has_a_scenario_run():
    assert sorted(ROBOT_RUNS) == ["albert", "stretch", "tiago"]  # a missing package would skip silently otherwise


def test_summary_names_the_joints_and_their_urdf_limits(runs):
    """tau_names and effort_limit against the URDF read independently (ElementTree)."""
    robot = robots.load("paper")
    s = runs[("paper", "default")]
    assert s["tau_names"] == ["right_wheel_joint", "left_wheel_joint", "theta1", "theta2", "theta3"]
    efforts = {j.get("name"): float(j.find("limit").get("effort")) for j in ET.parse(robot.urdf_path).getroot().iter("joint") if j.find("limit") is not None}
    assert s["effort_limit"] == [efforts[n] for n in s["tau_names"]]
    cfg = s["final_configuration_error"]
    assert set(cfg["joints"]) == {"theta1", "theta2", "theta3"} and abs(cfg["heading_deg"]) <= 180.0


def test_start_in_collision_is_refused_before_simulating(robot):
    sc = paper_scenario().replace(obstacles=(Sphere(center=np.array([0.0, 0.0, 0.3]), radius=0.3, name="onstart"),))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy RuntimeWarning on the way to the message
        with pytest.raises(ScenarioError) as err:
            run_scenario(sc, robot=robot)
    assert str(err.value).startswith("the start is in collision with obstacle 'onstart' (clearance -0.")
    assert str(err.value).endswith(" m); move the start or the obstacle")


def test_goal_in_collision_is_refused_before_simulating(robot):
    goal_xy = paper_scenario().q_goal[:2]
    sc = paper_scenario().replace(obstacles=(Sphere(center=np.array([*goal_xy, 0.3]), radius=0.3, name="ongoal"),))
    with pytest.raises(ScenarioError) as err:
        run_scenario(sc, robot=robot)
    assert str(err.value).startswith("the goal is in collision with obstacle 'ongoal' (clearance -0.")
    assert str(err.value).endswith(" m); move the goal or the obstacle")


def test_start_outside_a_joint_range_is_refused(robot):
    q = paper_scenario().q_start.copy()
    q[4] = 7.0
    with pytest.raises(ScenarioError, match=r"^the start puts joint 'theta2' at 7, outside its range \[-6.28319, 6.28319\]$"):
        run_scenario(paper_scenario().replace(q_start=q), robot=robot)


def test_compiled_engine_says_why_it_cannot(robot):
    with pytest.raises(ScenarioError) as err:
        choose_engine("compiled", robot, paper_scenario().replace(escape="circulation"))
    assert str(err.value) == (
        "engine 'compiled': the compiled engine has the detour and no escape (pass --escape detour or none); "
        "use engine 'pinocchio' (any robot, any law)"
    )
    assert choose_engine("auto", robot, paper_scenario().replace(escape="circulation")) == "pinocchio"
    assert choose_engine("auto", robot, paper_scenario()) == "compiled"


def test_the_compiled_engine_runs_other_robots_and_refuses_their_circulation():
    pytest.importorskip("example_robot_data")
    sc = load_scenario(shipped_scenario("tiago"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tiago = build_robot(sc)
    assert choose_engine("auto", tiago, sc) == "compiled"
    with pytest.raises(ScenarioError, match=r"^engine 'compiled': the compiled engine has the detour and no escape"):
        choose_engine("compiled", tiago, sc.replace(escape="circulation"))


def test_saturated_joint_is_named_when_the_run_stalls():
    """A goal that needs more torque than theta2 has (5 N m against the arm's weight): the stall says which joint."""
    robot = robots.load("paper")
    robot.effort_limit[3] = 5.0
    sc = paper_scenario().replace(obstacles=(), duration=30.0)
    run = run_scenario(sc, robot=robot)
    assert run.result.status == "local minimum", run.result.message  # measured: at t = 24.4 s, 0.6 m from the goal
    assert run.result.message.endswith("; saturated: theta2 (5 N m)")
