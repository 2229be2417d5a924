"""The guided planner (issue 20): the route, the carrot, Astolfi's parking, and the scenes each of them is needed for.

References, none of them the code under test: the shortest path around a disc (two tangents and an arc, by
hand), a ring of pillars that no disc passes, a kinematic unicycle integrated here under the parking law
(Astolfi's theorem: it converges), and the Python engine per query against the compiled one.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

from mobman_pin import LocalMinimumError, ScenarioError, UnreachableError
from mobman_pin.control.guided import guided_accel_into
from mobman_pin.engine import loop
from mobman_pin.geometry.footprint import BaseExtent
from mobman_pin.geometry.obstacles import Box, Cylinder
from mobman_pin.pipeline import build_controller, run_scenario
from mobman_pin.planner.guide import (
    G_AT_END,
    G_S,
    GUIDE_STATE,
    Guide,
    carrot_update,
    parking_velocity,
)
from mobman_pin.planner.route import Route, footprints, plan_route, shortest_path
from mobman_pin.scenario import build_robot, paper_scenario, scenario_from_dict

#: a wall across the paper's straight line from start to goal: the field stalls at it
WALL = Box(center=np.array([2.5, 2.0, 0.4]), size=(0.3, 3.0, 1.0), yaw=math.atan2(4.0, 5.0), name="wall")
#: a post 0.3 m in radius beside the paper's goal (test_goal_scaling's): FIRAS holds the robot off the goal
POST = Cylinder(center=[5.6, 3.3, 0.5], radius=0.3, height=1.0, name="post")


def _around_a_disc(a: np.ndarray, b: np.ndarray, c: np.ndarray, R: float) -> float:
    """The shortest path from a to b around the disc (c, R), by hand: tangent, arc, tangent."""
    da, db = np.linalg.norm(a - c), np.linalg.norm(b - c)
    ta, tb = math.sqrt(da**2 - R**2), math.sqrt(db**2 - R**2)
    angle = math.acos(float(np.dot(a - c, b - c)) / (da * db))
    arc = angle - math.acos(R / da) - math.acos(R / db)
    return ta + tb + R * max(arc, 0.0)


def test_the_route_is_the_shortest_way_around_a_pillar():
    """Around a pillar (radius 0.3) for a disc of 0.5: the hand-made length within the polygons' 1 %, never inside the pillar."""
    pillar = Cylinder(center=np.array([2.0, 0.0, 0.5]), radius=0.3, height=1.0, name="p")
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.2])
    path = shortest_path(a, b, footprints([pillar]), 0.5)
    assert path is not None
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    # the footprint is the hull of surface points at 5 cm and the inflation 16 chords a circle: both inscribed,
    # so the route may cut the true disc of 0.8 m by at most 0.8 (1 - cos(pi / 16)) = 15 mm, and be up to 1 % shorter
    exact = _around_a_disc(a, b, np.array([2.0, 0.0]), 0.8)
    assert exact * 0.99 < length <= exact * 1.0001
    seg = np.linspace(0.0, 1.0, 50)[:, None]
    pts = np.vstack([p0 + seg * (p1 - p0) for p0, p1 in zip(path[:-1], path[1:], strict=True)])
    assert np.min(np.hypot(pts[:, 0] - 2.0, pts[:, 1])) > 0.8 * math.cos(math.pi / 16) - 1e-3


def test_a_ring_of_pillars_is_unreachable_and_a_gap_is_a_way():
    """Eight pillars round the goal that no base passes: UnreachableError before any simulation, with the ring named."""
    base = BaseExtent(radius_L=0.42, inscribed_P=0.12, top=0.0, look_ahead=0.2)
    ring = [Cylinder(center=np.array([5.0 + 0.9 * math.cos(t), 0.9 * math.sin(t), 0.4]), radius=0.3, height=1.0, name=f"pillar {k}")
            for k, t in enumerate(np.linspace(0.0, 2 * math.pi, 8, endpoint=False))]  # fmt: skip
    q0, qg = np.zeros(6), np.array([5.0, 0.0, 0.0, 0.0, 1.0, 0.3])
    found = plan_route(q0, qg, ring, base, 0.15)
    assert not isinstance(found, Route)
    assert found.goal_area < 3.0 and math.isinf(found.start_area)  # the goal's pocket is closed, the start's open floor
    assert len(found.blocking) == 8 and "separate the start from the goal" in found.reason
    open_ring = [p for p in ring if p.name != "pillar 4"]  # the pillar at angle pi, on the start's side: a gap of 1.3 m
    way = plan_route(q0, qg, open_ring, base, 0.15)
    assert isinstance(way, Route) and way.tier == 4  # only P's inscribed disc fits the gap
    sc = paper_scenario().replace(obstacles=tuple(ring), q_goal=np.array([5.0, 0.0, 0.0, *np.radians([0.0, 60.0, 20.0])]))
    with pytest.raises(UnreachableError, match=r"^unreachable: the footprints of pillar 0, .* separate the start from the goal$") as info:
        run_scenario(sc)
    assert info.value.evidence.radius == pytest.approx(0.12)


def test_unreachable_names_only_the_obstacles_that_enclose():
    """Issue 37: with the goal walled in and the start on the open floor, the ring is named, not a pillar elsewhere."""
    base = BaseExtent(radius_L=0.42, inscribed_P=0.12, top=0.0, look_ahead=0.2)
    ring = [Cylinder(center=np.array([5.0 + 0.9 * math.cos(t), 0.9 * math.sin(t), 0.4]), radius=0.3, height=1.0, name=f"pillar {k}")
            for k, t in enumerate(np.linspace(0.0, 2 * math.pi, 8, endpoint=False))]  # fmt: skip
    far = Cylinder(center=np.array([1.5, 3.0, 0.4]), radius=0.3, height=1.0, name="far pillar")
    found = plan_route(np.zeros(6), np.array([5.0, 0.0, 0.0, 0.0, 1.0, 0.3]), [far, *ring], base, 0.15)
    assert sorted(found.blocking) == [f"pillar {k}" for k in range(8)]


def test_a_goal_too_close_to_obstacles_names_them_and_by_how_much():
    """The goal's base 0.1 m from two pillars' footprints (P's inscribed disc is 0.12 m), in a 0.2 m gap no base enters:
    the two pillars and their distances are named, a third pillar elsewhere is not.

    The footprint is the hull of points on the surface at 5 cm, inscribed in the circle: 1.0 mm inside it at most
    (0.3 (1 - cos(pi / 38))), so each distance reads 0.100-0.101 m.
    """
    base = BaseExtent(radius_L=0.42, inscribed_P=0.12, top=0.0, look_ahead=0.2)
    pair = [Cylinder(center=np.array([3.0, y, 0.4]), radius=0.3, height=1.0, name=n) for y, n in ((0.4, "left"), (-0.4, "right"))]
    other = Cylinder(center=np.array([1.5, 3.0, 0.4]), radius=0.3, height=1.0, name="other")
    found = plan_route(np.zeros(6), np.array([3.0, 0.0, 0.0, 0.0, 1.0, 0.3]), [other, *pair], base, 0.15)
    assert not isinstance(found, Route)
    assert re.fullmatch(r"the goal's base is closer than the base's inscribed radius 0\.120 m to the footprint of '(left|right)' "
                        r"\(0\.10[01] m\), '(left|right)' \(0\.10[01] m\)", found.reason), found.reason  # fmt: skip
    assert sorted(found.blocking) == ["left", "right"]


def test_the_carrot_leads_along_the_route_and_never_goes_back():
    """On a straight route: lead ahead of L's projection; L stepping back leaves it; at the end it is the goal."""
    path = Route(np.array([[0.0, 0.0], [10.0, 0.0]]), 10.0, 1, 0.5).as_path()
    g = Guide(lead=0.6).settings()
    st = np.zeros(GUIDE_STATE)
    assert carrot_update(st, path, 2.0, 0.3, g) == pytest.approx((2.6, 0.0))
    assert carrot_update(st, path, 1.0, -0.2, g) == pytest.approx((2.6, 0.0))  # back: the progress holds
    assert st[G_S] == pytest.approx(2.0) and st[G_AT_END] == 0.0
    assert carrot_update(st, path, 9.7, 0.0, g) == pytest.approx((10.0, 0.0)) and st[G_AT_END] == 1.0


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, 180.0, -120.0])
def test_astolfi_parks_a_unicycle(heading_deg):
    """A kinematic unicycle (integrated here) under the parking law, from 0.25 m off at four headings, ends at the goal pose."""
    l, g = 0.2, Guide().settings()
    st = np.zeros(GUIDE_STATE)
    goal = np.array([0.0, 0.0, math.radians(30.0)])
    q = np.array([-0.15, 0.2, math.radians(heading_deg)])
    dt = 1e-3
    for _ in range(30000):
        lx, ly = parking_velocity(st, q, goal, l, g)
        c, s = math.cos(q[2]), math.sin(q[2])
        v, w = lx * c + ly * s, (-lx * s + ly * c) / l  # L' = v (c, s) + w l (-s, c), inverted
        q = q + dt * np.array([v * c, v * s, w])
    assert math.hypot(q[0], q[1]) < 0.25 * 0.02 + 1e-4  # what the turn on the spot leaves: within 25 % of the tolerance
    assert abs(math.remainder(q[2] - goal[2], 2 * math.pi)) < 1e-3


def test_the_wheels_serve_the_base_point_and_the_joints_servo_within_their_speed_limits():
    """By hand: the wheels' block of J inverted; a far joint capped at 95 % of its 0.5 rad/s, a near one the PD law, kv = 2 sqrt(kp)."""
    J = np.zeros((5, 5))
    J[3, :2], J[4, :2] = [0.5, 0.5], [0.1, -0.1]  # L' = (0.5 (w_r + w_l), 0.1 (w_r - w_l))
    q, q_goal, v = np.zeros(6), np.array([0.0, 0.0, 0.0, 2.0, -0.1, 0.0]), np.array([0.0, 0.0, 0.1, 0.0, 0.0])
    vdot = np.empty(5)
    kv = 2.0 * math.sqrt(2.0)  # critically damped at kp = 2
    guided_accel_into(J, 3, 0.3, -0.2, v, q, q_goal, (2.0, 0.95), np.array([0.5, 10.0, 10.0]), vdot)
    np.testing.assert_allclose(vdot, [0.3 - 1.0, 0.3 + 1.0, kv * (0.475 - 0.1), -2.0 * 0.1, 0.0], rtol=1e-14)
    guided_accel_into(J, 3, 0.3, -0.2, v, q, q_goal, (2.0, math.inf), np.array([0.5, 10.0, 10.0]), vdot)
    assert vdot[2] == pytest.approx(-2.0 * -2.0 - kv * 0.1)  # no limits: the PD law


@pytest.fixture(scope="module")
def paper_guided():
    return run_scenario(paper_scenario(), engine="compiled")


def test_the_paper_run_reaches_its_printed_goal_configuration(paper_guided):
    """The default planner on the paper's scene: heading 30 deg +- 2, joints 60/10/20 deg +- 3, P within 2 cm, within its limits."""
    r = paper_guided.result
    assert r.status == "converged" and r.goal_reached() == {"tasks": True, "configuration": True}
    q = r.q[-1]
    assert abs(math.degrees(q[2]) - 30.0) < 2.0
    assert np.all(np.abs(np.degrees(q[3:6]) - [60.0, 10.0, 20.0]) < 3.0)
    assert math.hypot(q[0] - 5.0, q[1] - 4.0) < 0.02
    lim = r.limits_report()
    assert max(lim["max_torque_ratio"].values()) <= 1.0 + 1e-9 and not lim["position_violations"] and not lim["velocity_violations"]


def test_the_records_sigma_min_is_j_s_to_rounding_over_the_whole_run(paper_guided):
    """sigma_min at every 10th row of the default run equals numpy's SVD of J(q) diag(R, R, 1, 1, 1)^-1 to 8 eps sigma_max.

    numpy's own error is about eps sigma_max (LAPACK's bidiagonalization). The loop carries the SVD's warm start U from
    step to step: unmended (loop.ORTHONORMALIZE_EVERY) its rounding drift put sigma_min 3e-13 off at the run's end,
    1000 times this bound.
    """
    r, robot = paper_guided.result, paper_guided.controller.robot
    scale = np.ones(robot.nv)
    scale[:2] = 1.0 / robot.drive.R  # the wheel columns as rim speed
    rows = range(0, len(r.t), 10)
    for k in rows:
        s = np.linalg.svd(robot.output_jacobian(r.q[k]) * scale, compute_uv=False)
        assert abs(r.sigma_min[k] - s[-1]) <= 8 * 2.2e-16 * s[0], k
    assert len(rows) > 1900


def test_without_parking_the_heading_is_left_to_the_field():
    """The paper's field on the same scene ends with its tasks converged but 30 deg off heading: parking is what fixes it."""
    r = run_scenario(paper_scenario().replace(planner="field"), engine="compiled").result
    assert r.goal_reached() == {"tasks": True, "configuration": False}
    assert abs(r.configuration_error()["heading_deg"]) > 10.0


def test_the_field_stalls_at_a_wall_and_the_guide_goes_round():
    """A 3 m wall across the straight line: the field stops at it, the guided planner reaches the goal configuration."""
    sc = paper_scenario().replace(obstacles=(WALL,), duration=40.0)
    field = run_scenario(sc.replace(planner="field"), engine="compiled").result
    guided = run_scenario(sc, engine="compiled")
    assert field.status == "local minimum"
    assert guided.result.status == "converged" and guided.result.goal_reached()["configuration"]
    assert guided.plan.route.length > 1.1 * math.hypot(5.0, 4.0)


def test_the_goal_influence_lets_the_guided_planner_park_beside_a_post():
    """A post within the guided field's reach of the goal: each pair capped at its goal distance, the goal configuration
    is reached, with Guide.goal_scaling and without it; the plain field (no cap, no fade) ends in a local minimum.
    """
    from mobman_pin.pipeline import build_plan

    sc = paper_scenario().replace(obstacles=(POST,), duration=40.0)
    assert run_scenario(sc, engine="compiled").result.goal_reached()["configuration"]
    unfaded = sc.replace(guide=Guide(goal_scaling=None))
    assert run_scenario(unfaded, engine="compiled").result.goal_reached()["configuration"]
    robot = build_robot(unfaded)
    plan = build_plan(robot, unfaded)._replace(goal_influence=False)
    with pytest.raises(LocalMinimumError) as stuck:
        loop.simulate_compiled(build_controller(robot, unfaded, plan=plan), unfaded.q_start, duration=40.0, dt=unfaded.dt, q_goal=unfaded.q_goal)
    assert not stuck.value.result.goal_reached()["configuration"]


def test_the_compiled_guided_law_is_the_python_law_per_query():
    """On the route and while parking (a start 0.3 m off the goal: the route shorter than the lead), tau agrees per query."""
    robot = build_robot(paper_scenario())
    rng = np.random.default_rng(3)
    checked = 0
    near = paper_scenario().q_goal + np.array([-0.1, -0.05, 0.3, 0.2, -0.1, 0.3])
    for q_start, parks in ((paper_scenario().q_start, False), (near, True)):
        sc = paper_scenario().replace(q_start=q_start, obstacles=(WALL, POST))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ctl = build_controller(robot, sc)
        for _ in range(3):
            q = q_start + rng.normal(0.0, 0.02, robot.nq)
            v = rng.normal(0.0, 0.5, robot.nv)
            ctl.guide.reset()
            py = ctl(q, v)
            assert bool(ctl.guide.park[0]) is parks
            cc = loop.law_at(ctl, q, v)
            np.testing.assert_allclose(cc.tau, py.tau, rtol=2e-4, atol=1e-9)
            checked += 1
    assert checked == 6


def test_scenario_files_and_guides_check_their_values():
    """planner in a file; a wrong planner and bad Guide values are refused by name."""
    base = {"start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]}, "goal": {"x": 5.0, "y": 4.0, "phi_deg": 30.0,
            "theta_deg": [60, 10, 20]}}  # fmt: skip
    assert scenario_from_dict({**base, "planner": "field"}).planner == "field"
    assert scenario_from_dict(base).planner == "guided"
    with pytest.raises(ScenarioError, match=r"^scenario: field 'planner': expected one of \['guided', 'field'\], got 'rrt'$"):
        scenario_from_dict({**base, "planner": "rrt"})
    with pytest.raises(ScenarioError, match=r"^Guide.k_beta=0.5: expected a number < 0 \(Astolfi's law\)$"):
        Guide(k_beta=0.5)
    with pytest.raises(ScenarioError, match=r"^Guide.lead=0: expected a finite number > 0$"):
        Guide(lead=0)
    with pytest.raises(ScenarioError, match=r"^planner 'guided' parks at the goal configuration: give q_goal, or use planner='field'$"):
        build_controller(build_robot(paper_scenario()), paper_scenario().replace(q_goal=None, X_goal=np.zeros(5)))
    with pytest.raises(ScenarioError, match=r"^planner 'guided' parks at the goal configuration, and a task goal \(X_goal\) of its own"):
        build_controller(build_robot(paper_scenario()), paper_scenario().replace(X_goal=np.zeros(5)))
    assert build_controller(build_robot(paper_scenario()), paper_scenario().replace(X_goal=np.zeros(5), planner="field")).guide is None


@pytest.mark.parametrize("robot, seed, density", [("stretch", 57, 0.05), ("tiago", 58, 0.15)])
def test_a_repulsion_does_not_drive_a_held_joint_past_its_limits(robot, seed, density):
    """Two study scenes where an obstacle near the arm pushed a light joint past a limit: Stretch's wrist yaw at 2.3 rad/s
    against 1 (the case the fold of the repulsion into v' fixes: red without it), TIAGo's joint 1.6 cm past its range
    (before the speed-capped joint servo). Both reach the goal configuration within every limit.
    """
    from mobman_pin.dynamics import robots

    if not robots.available()[robot]:
        pytest.skip(f"robot {robot!r} is not installed")
    from mobman_pin.sweep.scenes import SceneSpec, random_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = random_scene(seed, SceneSpec(robot=robot, density=density, duration=45.0)).scenario
        r = run_scenario(sc, engine="compiled").result
    lim = r.limits_report()
    assert r.goal_reached()["configuration"] and lim["velocity_violations"] == {} and lim["position_violations"] == {}, lim


def test_a_base_off_the_route_takes_a_new_route_on_both_engines(paper_guided):
    """A 1 cm tube on the paper's scene: L leaves it at the bends, so both engines plan again from where it is, at the
    same steps, up to Guide.max_replans; the run still ends at the goal configuration, along another path.
    """
    sc = paper_scenario().replace(guide=Guide(tube=0.01))
    runs = {engine: run_scenario(sc, engine=engine) for engine in ("compiled", "pinocchio")}
    for run in runs.values():
        assert run.controller.guide.replans == 5 and run.result.goal_reached()["configuration"]
    a, b = runs["compiled"].result, runs["pinocchio"].result
    # the same steps; coal's GJK tolerance (1e-9 m per query against the package's) moves a whole run by up to 1.7e-4
    assert len(a.t) == len(b.t) and np.abs(a.q - b.q).max() < 2e-4
    assert np.abs(a.X[: len(paper_guided.result.t)] - paper_guided.result.X[: len(a.t)]).max() > 1e-4  # the new routes were followed
