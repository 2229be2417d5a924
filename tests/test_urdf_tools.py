"""Bad URDFs and bad options: each raises a MobmanError subclass naming the value and what was expected."""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest

from mobman_pin import (
    DependencyError,
    DescriptionError,
    MobileManipulator,
    ParameterError,
    ScenarioError,
)
from mobman_pin.dynamics import description, packages, robots
from mobman_pin.exceptions import InertiaWarning

#: link3's collision cylinder: a missing collision mesh is an error (a missing visual one only warns)
CYLINDER = '<cylinder length="0.4" radius="0.048"/>'
COLLISION = CYLINDER + "\n      </geometry>\n    </collision>"


def _variant(tmp_path, old: str, new: str, count: int = 1):
    text = description.default_urdf_path().read_text()
    assert text.count(old) >= count, old  # the edit applies
    path = tmp_path / "variant.urdf"
    path.write_text(text.replace(old, new, count))
    return path


def test_one_wheel(tmp_path):
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(description.default_urdf_path(), wheel_joints=("right_wheel_joint",))
    assert str(err.value) == "wheel_joints must name the right and the left wheel joint, got ['right_wheel_joint']"


def test_wheel_joint_not_a_revolute(tmp_path):
    path = _variant(tmp_path, '<joint name="left_wheel_joint" type="continuous">', '<joint name="left_wheel_joint" type="fixed">')
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == f"wheel joint 'left_wheel_joint' of {path} is fixed; expected continuous or revolute"


def test_wheel_axes_not_parallel(tmp_path):
    text = description.default_urdf_path().read_text()
    i = text.index('<joint name="left_wheel_joint"')
    j = text.index('<axis xyz="0 1 0"/>', i)
    path = tmp_path / "skew.urdf"
    path.write_text(text[:j] + '<axis xyz="0.1 1 0"/>' + text[j + len('<axis xyz="0 1 0"/>') :])
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        "the wheel axes of ('right_wheel_joint', 'left_wheel_joint') are not parallel: 5.71 deg apart (at most 0.0573 deg)"
    )


def test_wheel_axis_tilt_within_tolerance_is_accepted(tmp_path):
    """Stretch's rpy of -1.5708 tilts its axes by 3.7e-6 rad: well inside the stated 1e-3 rad."""
    path = _variant(tmp_path, '<origin rpy="0 0 0" xyz="0 0.25 0"/>', '<origin rpy="3.7e-6 0 0" xyz="0 0.25 0"/>')
    MobileManipulator.from_urdf(path)


def test_wheel_com_off_its_axis(tmp_path):
    path = _variant(
        tmp_path, '<mass value="0"/>', '<mass value="1.0"/>', count=2
    )
    text = path.read_text().replace(
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>', '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>'
    )
    text = text.replace('<origin rpy="0 0 0" xyz="0 0 0"/>\n      <mass value="1.0"/>', '<origin rpy="0 0 0" xyz="0.01 0 0"/>\n      <mass value="1.0"/>', 1)
    path.write_text(text)
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        "wheel link 'right_wheel': its centre of mass is 0.01 m off its axis (at most 0.0001 m): "
        "the dynamics would depend on the wheel angle"
    )


def test_wheel_inertia_not_symmetric(tmp_path):
    path = _variant(tmp_path, '<mass value="0"/>', '<mass value="1.0"/>', count=2)
    path.write_text(
        path.read_text().replace(
            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.012"/>',
        )
    )
    with pytest.raises(DescriptionError, match=re.escape("wheel link 'right_wheel': its inertia is not symmetric about its axis (asymmetry 0.1 of")):
        MobileManipulator.from_urdf(path)


def test_missing_mesh_names_the_file_and_the_folders(tmp_path):
    path = _variant(tmp_path, COLLISION, COLLISION.replace(CYLINDER, '<mesh filename="package://nowhere_pkg/meshes/caster.stl"/>'))
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    msg = str(err.value)
    assert msg.startswith("mesh 'package://nowhere_pkg/meshes/caster.stl' not found: looked for package 'nowhere_pkg' in [")
    assert str(tmp_path) in msg and msg.endswith("pass package_dirs= (--package-dir) with the folder that holds the package")


def test_relative_mesh_missing(tmp_path):
    path = _variant(tmp_path, COLLISION, COLLISION.replace(CYLINDER, '<mesh filename="meshes/caster.stl"/>'))
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        f"mesh 'meshes/caster.stl' not found: looked for {tmp_path / 'meshes/caster.stl'} (relative to the URDF's folder {tmp_path})"
    )


def test_package_dirs_finds_meshes(tmp_path):
    import shutil

    tiago = robots.spec("tiago")
    if not robots.available()["tiago"]:
        pytest.skip(tiago.install)
    src = tiago.urdf()
    # a copy of TIAGo far from its package: found only through package_dirs
    copy = tmp_path / "tiago.urdf"
    shutil.copy(src, copy)
    share = src.parents[3]  # .../share, holding example-robot-data/
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        robot = MobileManipulator.from_urdf(copy, wheel_joints=tiago.wheel_joints, ee_frame=tiago.ee_frame, package_dirs=str(share))
        with pytest.raises(DescriptionError, match="package_dirs must be a path or a list of paths, got 3"):
            MobileManipulator.from_urdf(copy, wheel_joints=tiago.wheel_joints, ee_frame=tiago.ee_frame, package_dirs=3)
    assert robot.nv == 12


def test_unknown_robot_and_missing_package(monkeypatch):
    with pytest.raises(DescriptionError) as err:
        robots.load("wall-e")
    assert str(err.value) == "unknown robot 'wall-e'; the named robots are ['paper', 'tiago', 'stretch', 'albert']"
    monkeypatch.setattr(packages, "module_dir", lambda module: None)
    with pytest.raises(DependencyError) as err:
        robots.load("stretch")
    assert str(err.value) == "robot 'stretch' needs its URDF package: pip install hello-robot-stretch-urdf"
    assert robots.available() == {"paper": True, "tiago": False, "stretch": False, "albert": False}


def test_locked_joints_checked():
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(description.default_urdf_path(), locked_joints={"theta9": 0.0})
    assert str(err.value) == f"locked_joints names 'theta9', which is not a movable joint of {description.default_urdf_path()}"
    with pytest.raises(DescriptionError, match="locked_joints names the wheel joint 'right_wheel_joint'; the wheels cannot be locked"):
        MobileManipulator.from_urdf(description.default_urdf_path(), locked_joints={"right_wheel_joint": 0.0})
    with pytest.raises(DescriptionError, match=r"locked_joints\['theta2'\] must be a finite number \(or None\), got 'up'"):
        MobileManipulator.from_urdf(description.default_urdf_path(), locked_joints={"theta2": "up"})
    locked = MobileManipulator.from_urdf(description.default_urdf_path(), locked_joints={"theta3": 0.5})
    assert locked.joint_names == ("theta1", "theta2") and locked.locked_joints == {"theta3": 0.5}
    free = MobileManipulator.from_params()
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.6, 0.5])
    np.testing.assert_allclose(locked.end_effector(q[:5]), free.end_effector(q), atol=1e-14)


def test_tiago_inertia_warning_and_strict():
    if not robots.available()["tiago"]:
        pytest.skip(robots.spec("tiago").install)
    with pytest.warns(InertiaWarning, match=r"5 link\(s\) with unphysical inertia: base_antenna_left_link \(not positive definite, by -3.53e-08 kg m\^2\)"):
        robots.load("tiago")
    with pytest.raises(DescriptionError, match=r"link\(s\) with unphysical inertia: .* \(strict=True\)$"):
        robots.load("tiago", strict=True)


def test_default_look_ahead_is_ahead_of_P():
    """TIAGo's base centre of mass is 1.1 cm behind its axle: the rule takes D / 2 instead."""
    if not robots.available()["tiago"]:
        pytest.skip(robots.spec("tiago").install)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        robot = robots.load("tiago", look_ahead=None)
    assert robot.look_ahead == pytest.approx(0.5 * 0.2022, rel=1e-12)


# ---------------------------------------------------------------- broken URDFs, read from their text (issue 21)
LINK3_INERTIAL = '<mass value="1.0"/>\n      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>'


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<mass value="1.0"/>', '<mass value="nan"/>', "link 'link3': mass value='nan': expected a finite number"),
        ('<mass value="1.0"/>', '<mass value="abc"/>', "link 'link3': mass value='abc' is not a number"),
        ('<mass value="1.0"/>', '<mass value="-1.0"/>', "link 'link3': mass value='-1.0': expected a mass >= 0 [kg]"),
        ('ixx="0.05"', 'ixx="inf"', "link 'link2': inertia ixx='inf': expected a finite number"),
        ('<joint name="theta3"', '<joint name="theta2"', "two joints are named 'theta2'; joint names must be unique"),
        ('<link name="A">', '<link name="caster"/>\n  <link name="A">', "two links are named 'caster'; link names must be unique"),
        ("</robot>", '<joint name="loop" type="fixed"><parent link="link1"/><child link="link3"/></joint>\n</robot>',
         "link 'link3' is the child of two joints, 'theta3' and 'loop': a kinematic loop, which a URDF cannot describe (keep one joint)"),
        ('<child link="A"/>', '<child link="nowhere"/>', "joint 'A_joint' names the child link 'nowhere', which the URDF does not define"),
        ('<parent link="link3"/>\n    <child link="A"/>', '<child link="A"/>',
         "joint 'A_joint' needs a <parent link=...> and a <child link=...>"),
    ],
    ids=["nan mass", "text mass", "negative mass", "inf inertia", "duplicate joint", "duplicate link", "loop", "missing link",
         "no parent"],
)
def test_broken_urdf_text_is_refused_naming_it(tmp_path, old, new, message):
    path = _variant(tmp_path, old, new)
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == f"{path}: {message}"


def test_a_body_with_a_negative_moment_is_refused(tmp_path):
    path = _variant(tmp_path, LINK3_INERTIAL, LINK3_INERTIAL.replace('izz="0.02"', 'izz="-0.5"'))
    with pytest.raises(DescriptionError) as err, warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        f"{path}: the body moved by joint 'theta3' (links ['link3', 'A']) has a negative principal moment of inertia, "
        "-0.5 kg m^2 about its centre of mass: the mass matrix is not positive definite; fix those links' <inertia>"
    )


def test_a_joint_that_moves_no_mass_is_refused(tmp_path):
    path = _variant(tmp_path, LINK3_INERTIAL, '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>')
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        f"{path}: joint 'theta3' moves no mass or inertia (its column of the reduced mass matrix is zero): give the links "
        "it carries an <inertial>, or lock it (locked_joints=)"
    )


def test_swapped_wheel_joints_are_refused_with_the_fix():
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(description.default_urdf_path(), wheel_joints=("left_wheel_joint", "right_wheel_joint"))
    assert str(err.value) == (
        "wheel_joints=['left_wheel_joint', 'right_wheel_joint'] are swapped: 'left_wheel_joint' is on the left of the root "
        "link and 'right_wheel_joint' on its right, so the robot would be built facing backwards; pass "
        "wheel_joints=['right_wheel_joint', 'left_wheel_joint'] (the right wheel first)"
    )


def test_a_sphere_wheel_takes_its_radius_from_the_primitive(tmp_path):
    """tiago_dual's wheels are collision spheres (0.0985 m) whose visual mesh reaches 0.09831 m: the primitive wins."""
    cyl = '<collision>\n      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>\n      <geometry>\n        <cylinder length="0.04000000000000001" radius="0.1"/>'
    sphere = '<collision>\n      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>\n      <geometry>\n        <sphere radius="0.11"/>'
    path = _variant(tmp_path, cyl, sphere, count=2)
    assert path.read_text().count('<sphere radius="0.11"/>') == 2
    assert MobileManipulator.from_urdf(path).drive.R == 0.11


# ---------------------------------------------------------------- which joints are locked, and why (issue 19, point 5)
_BODY = '<inertial><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>'
_EXTRA = f"""
  <link name="swivel">{_BODY}</link><link name="caster_wheel">{_BODY}</link>
  <link name="head">{_BODY}</link><link name="finger">{_BODY}</link>
  <joint name="caster_swivel" type="continuous"><parent link="base_link"/><child link="swivel"/><origin xyz="-0.3 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="caster_spin" type="continuous"><parent link="swivel"/><child link="caster_wheel"/><axis xyz="0 1 0"/></joint>
  <joint name="head_pan" type="continuous"><parent link="link1"/><child link="head"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit effort="5" velocity="1"/></joint>
  <joint name="finger_joint" type="prismatic"><parent link="A"/><child link="finger"/><axis xyz="0 1 0"/><limit effort="10" lower="0" upper="0.04" velocity="0.1"/></joint>
</robot>"""


def _arm_with_roll_casters_and_hand(tmp_path):
    return _variant(tmp_path, '<joint name="theta3" type="revolute">', '<joint name="theta3" type="continuous">').read_text()


def test_casters_are_off_the_arm_and_hands_are_locked(tmp_path):
    """A continuous joint on the arm (a roll joint) stays actuated; casters hang from the base; hands are locked."""
    text = _arm_with_roll_casters_and_hand(tmp_path).replace("</robot>", _EXTRA)
    path = tmp_path / "roll.urdf"
    path.write_text(text)
    robot = MobileManipulator.from_urdf(path)
    assert robot.joint_names == ("theta1", "head_pan", "theta2", "theta3")  # Pinocchio's depth-first order
    assert robot.joint_types[3] == "continuous"
    assert robot.lock_reasons == {
        "caster_swivel": "caster (continuous, on the base, off the arm)",
        "caster_spin": "caster (continuous, on the base, off the arm)",
        "finger_joint": "below the end effector (hand)",
    }
    assert repr(robot).endswith(
        "locked={'caster (continuous, on the base, off the arm)': ['caster_swivel', 'caster_spin'], "
        "'below the end effector (hand)': ['finger_joint']})"
    )
    freed = MobileManipulator.from_urdf(path, locked_joints={"finger_joint": None, "theta2": 0.5})
    assert freed.joint_names == ("theta1", "head_pan", "theta3", "finger_joint")
    assert freed.lock_reasons["theta2"] == "locked_joints" and "finger_joint" not in freed.lock_reasons


def test_a_missing_mesh_in_a_found_package_names_the_file(tmp_path):
    """The package is there but not the file: saying 'package not found' sent users looking for the wrong thing."""
    (tmp_path / "pkgs" / "my_robot" / "meshes").mkdir(parents=True)
    path = _variant(tmp_path, COLLISION, COLLISION.replace(CYLINDER, '<mesh filename="package://my_robot/meshes/caster.stl"/>'))
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path, package_dirs=tmp_path / "pkgs")
    assert str(err.value) == (
        f"mesh 'package://my_robot/meshes/caster.stl' not found: package 'my_robot' is at '{tmp_path / 'pkgs' / 'my_robot'}', "
        "but it has no 'meshes/caster.stl'"
    )


def test_without_wheel_joints_the_error_names_the_option(tmp_path):
    path = _variant(tmp_path, '<joint name="right_wheel_joint"', '<joint name="r_drive"')
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        f"URDF file {path} has no joint 'right_wheel_joint'; its movable joints are ['r_drive', 'left_wheel_joint', 'theta1', "
        "'theta2', 'theta3']: name the wheels with wheel_joints=(RIGHT, LEFT) (--wheel-joints RIGHT LEFT)"
    )


def test_scenarios_and_the_command_line_free_and_lock_joints(tmp_path, capsys):
    from mobman_pin import run as cli
    from mobman_pin.scenario import build_robot, load_scenario

    urdf = tmp_path / "roll.urdf"
    urdf.write_text(_arm_with_roll_casters_and_hand(tmp_path).replace("</robot>", _EXTRA))
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        f'[robot]\nurdf = "{urdf.name}"\nfree_joints = ["finger_joint"]\nlocked_joints = {{ theta2 = 0.5 }}\n'
        '[start]\nx = 0.0\ny = 0.0\nphi_deg = 0.0\n[goal]\nx = 2.0\ny = 0.0\nphi_deg = 0.0\n'
    )
    robot = build_robot(load_scenario(scenario))
    assert robot.joint_names == ("theta1", "head_pan", "theta3", "finger_joint")
    assert robot.lock_reasons == {"caster_swivel": "caster (continuous, on the base, off the arm)",
                                  "caster_spin": "caster (continuous, on the base, off the arm)", "theta2": "locked_joints"}  # fmt: skip
    both = tmp_path / "both.toml"
    both.write_text(scenario.read_text().replace("theta2 = 0.5", "finger_joint = 0.01"))
    with pytest.raises(ScenarioError) as err:
        load_scenario(both)
    assert str(err.value) == f"{both}: field 'robot.free_joints': ['finger_joint'] are in locked_joints too, got ['finger_joint']"
    args = ["--robot", str(urdf), "--free", "finger_joint", "--lock", "theta2=0.5", "--duration", "0.01", "--out", str(tmp_path / "o"), "--quiet"]
    cli.main(args)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["joint_names"] == ["theta1", "head_pan", "theta3", "finger_joint"]
    assert summary["locked_joints"] == {
        "caster_swivel": {"value": 0.0, "reason": "caster (continuous, on the base, off the arm)"},
        "caster_spin": {"value": 0.0, "reason": "caster (continuous, on the base, off the arm)"},
        "theta2": {"value": 0.5, "reason": "locked_joints"},
    }
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--robot", str(urdf), "--lock", "theta2", "--out", str(tmp_path / "o")])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "python -m mobman_pin.run: error: argument --lock: expected JOINT=VALUE with VALUE a number [rad or m], got 'theta2'"
    )


def test_a_named_robot_s_locks_are_merged_with_the_caller_s():
    if not robots.available()["albert"]:
        pytest.skip(robots.spec("albert").install)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        albert = robots.load("albert", locked_joints={"mmrobot_joint7": 0.0})
    assert albert.locked_joints["mmrobot_finger_joint1"] == albert.locked_joints["mmrobot_finger_joint2"] == 0.02  # the spec's
    assert "mmrobot_joint7" not in albert.joint_names


def test_wheels_without_an_effort_limit_warn_and_take_the_scenario_s(tmp_path):
    """Stretch's URDF gives its wheels no effort limit: they ran with unbounded torque, silently."""
    from mobman_pin.exceptions import DescriptionWarning

    path = _variant(tmp_path, '<limit effort="60" velocity="30"/>', '', count=2)
    assert '<limit effort="60" velocity="30"/>' not in path.read_text()
    with pytest.warns(DescriptionWarning) as caught:
        unbounded = MobileManipulator.from_urdf(path)
    assert [str(w.message) for w in caught] == [
        f"{path}: the wheel joints ['right_wheel_joint', 'left_wheel_joint'] have no effort limit, so their torque is unbounded; "
        "give one with wheel_effort= [N m] (a scenario's robot.wheel_effort)"
    ]
    assert np.isinf(unbounded.effort_limit[:2]).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)
        bounded = MobileManipulator.from_urdf(path, wheel_effort=12.5)
    assert bounded.effort_limit[:2].tolist() == [12.5, 12.5] and bounded.effort_limit[2:].tolist() == [200.0, 200.0, 200.0]
    with pytest.raises(ParameterError) as err:
        MobileManipulator.from_urdf(path, wheel_effort=-1.0)
    assert str(err.value) == "wheel_effort=-1.0: expected a finite number > 0 [N m]"


def test_tiago_dual_s_hand_below_the_end_effector_is_locked():
    """tiago_dual: the right arm's tool is the end effector; its hand's 36 joints are locked as a hand's, the arm is free."""
    if not robots.available()["tiago"]:
        pytest.skip(robots.spec("tiago").install)
    path = robots.spec("tiago").urdf().parent / "tiago_dual.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        robot = MobileManipulator.from_urdf(path, wheel_joints=("wheel_right_joint", "wheel_left_joint"), ee_frame="arm_right_tool_link")
    hand = robot.locked_by_reason()["below the end effector (hand)"]
    assert len(hand) == 36 and all(n.startswith("hand_right_") for n in hand)
    assert {f"arm_right_{i}_joint" for i in range(1, 8)} <= set(robot.joint_names)
    assert robot.drive.R == 0.0985  # its wheels' collision spheres


def test_two_joints_on_one_axis_are_refused(tmp_path):
    """theta3 and a twin on the same axis through the same point, a massless link between: each column of the reduced
    mass matrix is nonzero, but their difference moves nothing (M singular), so every step would fail.
    """
    twin = '<joint name="theta3" type="revolute">\n    <parent link="link2"/>\n    <child link="mid"/>'
    path = _variant(tmp_path, '<joint name="theta3" type="revolute">\n    <parent link="link2"/>\n    <child link="link3"/>', twin)
    text = path.read_text().replace(
        "</robot>",
        '<link name="mid"/><joint name="twin" type="revolute"><parent link="mid"/><child link="link3"/><axis xyz="0 -1 0"/>'
        '<limit effort="200" lower="-6" upper="6" velocity="10"/></joint></robot>',
    )
    path.write_text(text)
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    m = re.fullmatch(
        re.escape(f"{path}: the reduced mass matrix is singular at the neutral configuration (smallest eigenvalue ")
        + r"(\S+)" + re.escape("): some motion of the joints moves no mass"),
        str(err.value),
    )
    assert m is not None, str(err.value)
    assert abs(float(m.group(1))) < 1e-9  # zero but for rounding: theta3 - twin moves no mass
