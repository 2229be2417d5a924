"""The paper's scenario and scenario files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mobman_pin import CollisionError, ScenarioError
from mobman_pin.geometry.obstacles import Cylinder, ScannedObstacle
from mobman_pin.pipeline import run_scenario
from mobman_pin.scenario import build_robot, load_scenario, paper_scenario, scenario_from_dict


def test_start_and_goal_exactly_as_printed():
    sc = paper_scenario()
    np.testing.assert_array_equal(sc.q_start, [0, 0, 0, 0, np.pi / 3, 2 * np.pi / 3])
    np.testing.assert_allclose(sc.q_goal, [5, 4, np.pi / 6, np.pi / 3, np.radians(10), np.radians(20)])
    assert (sc.kp, sc.k0) == (2.0, 1.0)
    assert any(isinstance(o, Cylinder) for o in sc.obstacles)
    assert any(isinstance(o, ScannedObstacle) for o in sc.obstacles)


def test_without_repulsion_the_robot_collides(robot):
    run = run_scenario(paper_scenario().replace(k0=0.0), robot=robot)
    assert isinstance(run.error, CollisionError)
    assert "pillar" in str(run.error)


def test_obstacles_are_in_the_way_of_the_straight_line(robot):
    """The pillar lies on the straight segment between the base point's start and goal."""
    sc = paper_scenario()
    a, b = robot.output(sc.q_start)[3:], robot.output(sc.q_goal)[3:]
    pillar = next(o for o in sc.obstacles if isinstance(o, Cylinder))
    t = np.clip((pillar.center[:2] - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    assert np.linalg.norm(a + t * (b - a) - pillar.center[:2]) < pillar.radius


TOML = """
name = "file"
duration = 12.0
dt = 0.002
[start]
x = 0.0
y = 0.0
phi_deg = 0.0
theta_deg = [0.0, 60.0, 120.0]
[goal]
x = 5.0
y = 4.0
phi_deg = 30.0
theta_deg = [60.0, 10.0, 20.0]
[gains]
kp = 3.0
k0 = 2.0
[params]
l2 = 0.6
[[obstacles]]
kind = "cylinder"
name = "pillar"
center = [2.55, 2.15, 0.4]
radius = 0.3
height = 1.0
[[obstacles]]
kind = "box"
center = [1.0, -1.0, 0.0]
size = [0.2, 0.3, 0.4]
yaw_deg = 30.0
[[obstacles]]
kind = "scan"
name = "ball"
sensor = [0.2, 0.0, 0.8]
box = [[-10, 10], [-10, 10], [0.55, 10]]
source = { kind = "sphere", center = [3.75, 3.65, 0.7], radius = 0.22 }
"""


def test_toml_and_json_files(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TOML)
    sc = load_scenario(path)
    assert sc.name == "file" and sc.duration == 12.0 and sc.dt == 0.002
    assert (sc.kp, sc.kv, sc.k0, sc.rho0) == (3.0, 3.0, 2.0, paper_scenario().rho0)  # kv defaults to kp
    assert sc.params.l2 == 0.6
    np.testing.assert_allclose(sc.q_goal, paper_scenario().q_goal)
    assert [type(o).__name__ for o in sc.obstacles] == ["Cylinder", "Box", "ScannedObstacle"]
    assert sc.obstacles[1].yaw == pytest.approx(np.pi / 6)
    import tomllib

    jpath = tmp_path / "s.json"
    jpath.write_text(json.dumps(tomllib.loads(TOML)))
    assert load_scenario(jpath).obstacles[2].points.shape == sc.obstacles[2].points.shape


@pytest.mark.parametrize(
    "patch, message",
    [
        ({"goal": None}, "field 'goal': missing; expected a table with x, y, phi_deg and the joints, or task, got None"),
        ({"start": {"x": 0, "y": 0}}, "field 'start.phi_deg': missing, got None"),
        ({"start": {"x": 0, "y": 0, "phi_deg": 0, "joints": {"elbow": 1}}},
         "field 'start.joints.elbow': the robot has no such joint; its joints are ['theta1', 'theta2', 'theta3'], got 1"),
        ({"goal": {"x": 0, "y": 0, "phi_deg": 0, "joints_deg": {"theta2": 400}}},
         "field 'goal.theta2': outside the joint's range [-6.28319, 6.28319], got 6.981317007977318"),
        ({"robot": {"name": "r2d2"}}, "field 'robot.name': expected one of ['paper', 'tiago', 'stretch', 'albert'], got 'r2d2'"),
        ({"escape": "teleport"}, "field 'escape': expected one of ['circulation', 'detour', 'none'], got 'teleport'"),
        ({"meshes": "voxels"}, "field 'meshes': expected one of ['pieces', 'hull', 'exact'], got 'voxels'"),
        ({"tasks": [{"kind": "pose"}]}, "field 'tasks[0].kind': expected one of ['position', 'orientation', 'base'], got 'pose'"),
        ({"start": {"x": 0, "y": 0, "phi_deg": 0, "theta_deg": [1, 2]}}, "field 'start.theta_deg': expected a list of 3 numbers, got [1, 2]"),
        ({"start": {"x": "a", "y": 0, "phi_deg": 0, "theta_deg": [1, 2, 3]}}, "field 'start.x': expected a finite number, got 'a'"),
        ({"gains": {"kp": -2}}, "field 'gains.kp': expected a number > 0, got -2"),
        ({"gains": {"kq": 1}}, "field 'gains.kq': unknown field; valid fields are ['kp', 'kv', 'k0', 'rho0'], got 1"),
        ({"dt": 0}, "field 'dt': expected a number > 0, got 0"),
        ({"duration": True}, "field 'duration': expected a finite number, got True"),
        ({"obstacles": {"kind": "sphere"}}, "field 'obstacles': expected a list of tables"),
        ({"obstacles": [{"kind": "cone"}]}, "field 'obstacles[0].kind': expected one of ['sphere', 'box', 'cylinder', 'scan'], got 'cone'"),
        ({"obstacles": [{"kind": "sphere", "center": [0, 0, 0], "radius": -1}]}, "field 'obstacles[0].radius': expected a number > 0, got -1"),
        ({"obstacles": [{"kind": "sphere", "center": [0, 0], "radius": 1}]}, "field 'obstacles[0].center': expected a list of 3 numbers, got [0, 0]"),
        ({"obstacles": [{"kind": "box", "center": [0, 0, 0], "size": [1, 0, 1]}]}, "field 'obstacles[0].size': expected positive sizes, got [1, 0, 1]"),
        ({"obstacles": [{"kind": "scan", "sensor": [0, 0, 0], "source": {"kind": "sphere", "center": [3, 0, 0], "radius": 1}, "box": [[10, 11], [0, 1], [0, 1]]}]}, "field 'obstacles[0]': the sensor at [0.0, 0.0, 0.0] sees nothing"),
        ({"params": {"m9": 1.0}}, "field 'params': unknown parameter(s) ['m9']"),
        ({"params": {"l2": -1.0}}, "field 'params': parameter l2=-1.0 is invalid"),
        ({"colour": "red"}, "field 'colour': unknown field"),
        ({"obstacles": [{"kind": "sphere", "name": "ball", "center": [3, 0, 0], "radius": 0.2},
                        {"kind": "box", "name": "ball", "center": [3, 2, 0], "size": [1, 1, 1]}]},
         "field 'obstacles[1].name': the name of obstacles[0] too; obstacle names must be unique, got 'ball'"),
    ],
)
def test_bad_files_name_the_field(tmp_path, patch, message):
    import tomllib

    data = tomllib.loads(TOML)
    data.update(patch)
    data = {k: v for k, v in data.items() if v is not None}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert str(err.value).startswith(f"{path}: {message}")


def test_unreadable_files(tmp_path):
    with pytest.raises(ScenarioError, match=f"scenario file not found: {tmp_path / 'x.toml'}"):
        load_scenario(tmp_path / "x.toml")
    bad = tmp_path / "b.toml"
    bad.write_text("start = [")
    with pytest.raises(ScenarioError, match=f"scenario file {bad} is malformed"):
        load_scenario(bad)
    yml = tmp_path / "b.yaml"
    yml.write_text("a: 1")
    with pytest.raises(ScenarioError, match=r"unknown format '.yaml'; expected .toml or .json"):
        load_scenario(yml)


def test_from_dict_defaults():
    sc = scenario_from_dict({"start": {"x": 0, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]},
                             "goal": {"x": 1, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]}})  # fmt: skip
    assert sc.obstacles == () and sc.kp == 2.0 and sc.kv == 2.0


def test_meshes_reach_the_proximity():
    """A file's meshes = "hull" reaches the controller's proximity; the default cuts pieces; a bad value is named."""
    from mobman_pin.pipeline import build_controller

    start = {"x": 0, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]}
    sc = scenario_from_dict({"start": start, "goal": start, "meshes": "hull"})
    assert sc.meshes == "hull" and scenario_from_dict({"start": start, "goal": start}).meshes == "pieces"
    robot = build_robot(sc)
    assert build_controller(robot, sc).proximity.meshes == "hull"
    assert build_controller(robot, sc.replace(meshes="exact")).proximity.meshes == "exact"
    with pytest.raises(ScenarioError, match=r"^scenario: field 'meshes': expected one of \['pieces', 'hull', 'exact'\], got 'voxels'$"):
        sc.replace(meshes="voxels")


def test_obstacle_names_are_unique_in_any_scenario():
    from mobman_pin import Sphere

    twins = (Sphere(name="ball", center=np.array([3.0, 0, 0]), radius=0.2), Sphere(name="ball", center=np.array([3.0, 2, 0]), radius=0.2))
    with pytest.raises(ScenarioError) as err:
        paper_scenario().replace(obstacles=twins)
    assert str(err.value) == "obstacles[1] has the name of obstacles[0], 'ball': obstacle names must be unique"


def test_unnamed_obstacles_are_reported_by_their_index(robot):
    from mobman_pin import Sphere, run_scenario

    far = (Sphere(center=np.array([9.0, 9.0, 0.3]), radius=0.2), Sphere(center=np.array([9.0, -9.0, 0.3]), radius=0.2))
    run = run_scenario(paper_scenario().replace(obstacles=far, duration=0.01), robot=robot)
    assert run.result.obstacle_names == ("obstacles[0]", "obstacles[1]")
    assert sorted(run.result.summary()["min_clearance"]) == ["obstacles[0]", "obstacles[1]"]


def test_parser_limits_are_scenario_errors(tmp_path):
    import tomllib

    data = tomllib.loads(TOML)
    data["duration"] = 424242.0  # a placeholder for the literals below (json cannot write a 5000-digit integer)
    text = json.dumps(data)
    assert text.count("424242.0") == 1
    huge = tmp_path / "huge.json"
    huge.write_text(text.replace("424242.0", "1" + "0" * 400))
    with pytest.raises(ScenarioError) as err:
        load_scenario(huge)
    assert str(err.value) == f"{huge}: field 'duration': expected a finite number, got 1{'0' * 400}"
    longer = tmp_path / "longer.json"
    longer.write_text(text.replace("424242.0", "1" + "0" * 5000))
    with pytest.raises(ScenarioError) as err:
        load_scenario(longer)
    assert str(err.value).startswith(f"scenario file {longer} is malformed: Exceeds the limit (4300 digits) for integer string conversion")
    deep = tmp_path / "deep.json"
    deep.write_text('{"a": ' + "[" * 200_000 + "]" * 200_000 + "}")
    with pytest.raises(ScenarioError) as err:
        load_scenario(deep)
    assert str(err.value) == f"scenario file {deep} is malformed: nested too deeply"
